//! The texture phase of preparation: which textures each material's effects read, every image
//! among them decoded at once in parallel, then uploaded in material order, each with the view
//! and sampler of its slot in the material's descriptor set.

use std::collections::HashMap;
use std::path::Path;
use std::time::Instant;

use tessera_pipelines::{NormalMap, TextureSlot, MATERIAL_TEXTURES};
use tessera_vk::conv::Filter;
use tessera_vk::{vk, AddressMode, Image, Uploads};

use super::materials::{MatDesc, NormalDesc};
use super::normal_maps::{
    bake_object_space, normal_vectors, upload_derived_normal, upload_normal_file_rgba8, upload_normal_map,
};
use super::parts::Parts;
use super::texture::TexSrc;
use super::texture::{cached_height, height_texture_levels, upload_color, upload_data, Decoded};
use super::{PhaseTimes, PrepareOptions};
use crate::shared::Shared;
use crate::{ms_since, Result};

/// What one material must provide, given the effects of the parts that use it.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct MaterialNeeds {
    pub albedo: bool,
    pub normal: bool,
    pub height: bool,
    /// Height mips, only where a parallax march samples at the pixel's LOD.
    pub height_mips: bool,
    pub emissive: bool,
    pub metal_rough: bool,
    pub occlusion: bool,
    /// glTF extensions' maps: clearcoat, clearcoat roughness, clearcoat normal, specular,
    /// specular colour.
    pub ext: [bool; EXT_MAPS],
    /// World metres per UV unit of the first part using it (for derived normal strength).
    pub texel_world: Option<f32>,
}

/// Every material's needs, in material order.
pub(crate) fn material_needs(p: &Parts) -> Vec<MaterialNeeds> {
    let mut needs = vec![MaterialNeeds::default(); p.materials.len()];
    for part in &p.parts {
        let (e, g, n) = (&part.effects.shading, &part.effects.geometry, &mut needs[part.material]);
        n.albedo |= e.albedo_texture;
        n.emissive |= e.emissive_texture;
        n.metal_rough |= e.metal_rough_texture;
        n.occlusion |= e.occlusion_texture;
        n.normal |= e.normal_map != NormalMap::None && !e.pbr_ext.no_base_normal_texture;
        let x = e.pbr_ext;
        for (need, on) in n.ext.iter_mut().zip([
            x.clearcoat_texture,
            x.clearcoat_roughness_texture,
            x.clearcoat_normal_texture,
            x.specular_texture,
            x.specular_color_texture,
        ]) {
            *need |= on;
        }
        let subdivision_displaces = g.subdivision.is_some() && part.object_data.displacement[0] != 0.0;
        n.height |= g.tessellation.is_some_and(|t| t.displace) || e.parallax.is_some() || subdivision_displaces;
        n.height_mips |= e.parallax.is_some_and(|p| p.precomputed_lod);
        if n.texel_world.is_none() {
            n.texel_world = part.world_per_uv;
        }
    }
    needs
}

/// The glTF extensions' texture slots, in [`MaterialNeeds::ext`] order.
const EXT_MAPS: usize = 5;
const EXT_SLOTS: [TextureSlot; EXT_MAPS] = [
    TextureSlot::Clearcoat,
    TextureSlot::ClearcoatRoughness,
    TextureSlot::ClearcoatNormal,
    TextureSlot::Specular,
    TextureSlot::SpecularColor,
];
const EXT_NAMES: [&str; EXT_MAPS] = [
    "clearcoat",
    "clearcoat_roughness",
    "clearcoat_normal",
    "specular",
    "specular_color",
];

/// A material's extension maps, in [`EXT_SLOTS`] order.
fn ext_maps(m: &MatDesc) -> [Option<TexSrc>; EXT_MAPS] {
    let c = m.clearcoat.as_ref();
    [
        c.and_then(|c| c.map.clone()),
        c.and_then(|c| c.roughness_map.clone()),
        c.and_then(|c| c.normal_map.clone()),
        m.specular_map.clone(),
        m.specular_color_map.clone(),
    ]
}

/// The view and sampler bound at each texture slot of one material's set.
pub(crate) type SlotViews = [(vk::ImageView, vk::Sampler); MATERIAL_TEXTURES];

/// The textures preparation made.
pub(crate) struct Textures {
    pub images: Vec<Image>,
    /// Per material, in material order.
    pub views: Vec<SlotViews>,
    pub bytes: u64,
    /// Derived normal maps read from the cache, and derived and stored in it.
    pub cache_hits: u32,
    pub cache_misses: u32,
}

/// Indices into [`MatDesc::samplers`] (a glTF texture's own sampler).
const OWN_ALBEDO: usize = 0;
const OWN_NORMAL: usize = 1;
const OWN_EMISSIVE: usize = 2;
const OWN_METAL_ROUGH: usize = 3;
const OWN_OCCLUSION: usize = 4;
/// The first extension slot (then in [`EXT_SLOTS`] order).
const OWN_EXT: usize = 5;

/// Decodes and uploads every texture the materials need; unused slots get the dummy texture.
/// `opts.knobs().anisotropic_height_sampler` is the crack tests' positive control (see [`PrepareOptions`]).
pub(crate) fn upload_textures(
    shared: &Shared,
    opts: &PrepareOptions,
    p: &mut Parts,
    needs: &[MaterialNeeds],
    up: &mut Uploads,
    warnings: &mut Vec<String>,
    phases: &mut PhaseTimes,
) -> Result<Textures> {
    let t = Instant::now();
    let decoded = Decoded::all(&wanted_images(&p.materials, needs), p.heights.limits());
    phases.decode_ms = ms_since(t);
    phases.load_ms += phases.decode_ms;
    let mut u = Uploader {
        shared,
        up,
        decoded,
        images: Vec::new(),
        bytes: 0,
        albedo_cache: HashMap::new(),
        derived_cache: opts.derived_cache.as_deref(),
        cache_hits: 0,
        cache_misses: 0,
        phases,
    };
    let height_filter = if opts.knobs().anisotropic_height_sampler {
        Filter::Anisotropic(16)
    } else {
        Filter::Trilinear
    };
    let mut views = Vec::with_capacity(needs.len());
    for (mi, n) in needs.iter().enumerate() {
        views.push(u.material(p, mi, n, height_filter, warnings)?);
    }
    u.phases.mips_ms = u.decoded.mips_ms;
    Ok(Textures {
        images: u.images,
        views,
        bytes: u.bytes,
        cache_hits: u.cache_hits,
        cache_misses: u.cache_misses,
    })
}

/// `(owner, source)` of every image file the needed textures read.
fn wanted_images(materials: &[MatDesc], needs: &[MaterialNeeds]) -> Vec<(String, TexSrc)> {
    let mut wanted = Vec::new();
    for (m, n) in materials.iter().zip(needs) {
        let normal_file = match &m.normal {
            NormalDesc::Map(s) => Some(s.clone()),
            _ => None,
        };
        for (need, src) in [
            (n.albedo, &m.albedo),
            (n.emissive, &m.emissive_map),
            (n.metal_rough, &m.metal_rough_map),
            (n.occlusion, &m.occlusion_map),
            (n.normal, &normal_file),
        ] {
            if let (true, Some(s)) = (need, src) {
                wanted.push((m.key.clone(), s.clone()));
            }
        }
        for (need, src) in n.ext.iter().zip(ext_maps(m)) {
            if let (true, Some(s)) = (*need, src) {
                wanted.push((m.key.clone(), s));
            }
        }
    }
    wanted
}

/// Uploads textures and keeps what they cost.
struct Uploader<'a> {
    shared: &'a Shared,
    up: &'a mut Uploads,
    decoded: Decoded,
    images: Vec<Image>,
    bytes: u64,
    /// Materials sharing an albedo file share its texture.
    albedo_cache: HashMap<TexSrc, usize>,
    derived_cache: Option<&'a Path>,
    cache_hits: u32,
    cache_misses: u32,
    phases: &'a mut PhaseTimes,
}

impl Uploader<'_> {
    /// Keeps an uploaded image and returns its view.
    fn keep(&mut self, (img, bytes): (Image, u64)) -> vk::ImageView {
        self.bytes += bytes;
        self.images.push(img);
        self.images.last().expect("pushed").view()
    }

    /// A material's own sampler for a glTF slot, else the shared one for its address mode.
    fn sampler(&self, m: &MatDesc, own: usize, filter: Filter) -> Result<vk::Sampler> {
        match m.samplers[own] {
            Some((address, filter)) => self.shared.sampler_for(address, filter),
            None => Ok(self.shared.sampler(m.address, filter)),
        }
    }

    /// One material's slots, uploading in a fixed order: emissive, metallic-roughness,
    /// occlusion, the extension maps, albedo, normal, height.
    fn material(
        &mut self,
        p: &mut Parts,
        mi: usize,
        n: &MaterialNeeds,
        height_filter: Filter,
        warnings: &mut Vec<String>,
    ) -> Result<SlotViews> {
        let m = p.materials[mi].clone();
        if let Some(img) = m.height.as_ref().and_then(|src| self.decoded.peek(src)) {
            p.heights.prime(m.height.as_ref().expect("peeked"), &img)?;
        }
        let dummy = (
            self.shared.dummy.view(),
            self.shared.sampler(AddressMode::Repeat, Filter::Trilinear),
        );
        let mut slots = [dummy; MATERIAL_TEXTURES];
        self.surface_maps(&m, n, &mut slots)?;
        self.extension_maps(&m, n, &mut slots)?;
        if n.albedo {
            let src = m.albedo.as_ref().expect("albedo effect implies a texture");
            let view = self.albedo(&m.key, src)?;
            slots[TextureSlot::Albedo as usize] = (view, self.sampler(&m, OWN_ALBEDO, m.texture_filter)?);
        }
        if n.normal {
            let t = Instant::now();
            let view = self.normal_map(p, mi, n.texel_world, warnings)?;
            self.phases.derive_ms += ms_since(t);
            slots[TextureSlot::Normal as usize] = (view, self.sampler(&m, OWN_NORMAL, m.normal_filter)?);
        }
        if n.height {
            let t = Instant::now();
            let view = self.height_map(p, &m, n.height_mips)?;
            self.phases.load_ms += ms_since(t);
            slots[TextureSlot::Height as usize] = (view, self.shared.sampler(m.address, height_filter));
        }
        Ok(slots)
    }

    /// Uploads and keeps one colour (sRGB) or data (linear) map, timed as load.
    fn map_slot(&mut self, m: &MatDesc, src: &TexSrc, what: &str, color: bool) -> Result<vk::ImageView> {
        let t = Instant::now();
        let name = format!("{}.{what}", m.key);
        let uploaded = if color {
            upload_color(self.up, &mut self.decoded, &name, src)?
        } else {
            upload_data(self.up, &mut self.decoded, &name, src)?
        };
        self.phases.load_ms += ms_since(t);
        Ok(self.keep(uploaded))
    }

    /// Emissive (sRGB), metallic-roughness and occlusion (data), where the material needs them.
    fn surface_maps(&mut self, m: &MatDesc, n: &MaterialNeeds, slots: &mut SlotViews) -> Result<()> {
        for (need, src, what, slot, own) in [
            (
                n.emissive,
                &m.emissive_map,
                "emissive",
                TextureSlot::Emissive,
                OWN_EMISSIVE,
            ),
            (
                n.metal_rough,
                &m.metal_rough_map,
                "metallic_roughness",
                TextureSlot::MetallicRoughness,
                OWN_METAL_ROUGH,
            ),
            (
                n.occlusion,
                &m.occlusion_map,
                "occlusion",
                TextureSlot::Occlusion,
                OWN_OCCLUSION,
            ),
        ] {
            if need {
                let src = src.as_ref().expect("the effect implies a texture");
                let view = self.map_slot(m, src, what, slot == TextureSlot::Emissive)?;
                slots[slot as usize] = (view, self.sampler(m, own, m.texture_filter)?);
            }
        }
        Ok(())
    }

    /// The extension maps (specular, clearcoat) the material needs, in [`EXT_SLOTS`] order.
    fn extension_maps(&mut self, m: &MatDesc, n: &MaterialNeeds, slots: &mut SlotViews) -> Result<()> {
        for (i, src) in ext_maps(m).into_iter().enumerate() {
            if n.ext[i] {
                let src = src.expect("the effect implies a texture");
                // The specular colour is sRGB; the coat's normals are data: averaged, not
                // renormalised, in their mips.
                let view = self.map_slot(m, &src, EXT_NAMES[i], EXT_SLOTS[i] == TextureSlot::SpecularColor)?;
                let filter = if EXT_SLOTS[i] == TextureSlot::ClearcoatNormal {
                    m.normal_filter
                } else {
                    m.texture_filter
                };
                slots[EXT_SLOTS[i] as usize] = (view, self.sampler(m, OWN_EXT + i, filter)?);
            }
        }
        Ok(())
    }

    /// The albedo texture of `src`, uploaded once however many materials use it.
    fn albedo(&mut self, key: &str, src: &TexSrc) -> Result<vk::ImageView> {
        if let Some(&i) = self.albedo_cache.get(src) {
            return Ok(self.images[i].view());
        }
        let t = Instant::now();
        let uploaded = upload_color(self.up, &mut self.decoded, &format!("{key}.albedo"), src)?;
        self.phases.load_ms += ms_since(t);
        let view = self.keep(uploaded);
        self.albedo_cache.insert(src.clone(), self.images.len() - 1);
        Ok(view)
    }

    /// The material's normal map: decoded or derived, baked to object space where it asks.
    fn normal_map(
        &mut self,
        p: &mut Parts,
        mi: usize,
        texel_world: Option<f32>,
        warnings: &mut Vec<String>,
    ) -> Result<vk::ImageView> {
        let m = &p.materials[mi];
        if m.normal_space != NormalMap::Object && matches!(m.normal, NormalDesc::Derive) {
            let (image, bytes, hit) =
                upload_derived_normal(self.up, m, texel_world, &mut p.heights, self.derived_cache, warnings)?;
            match hit {
                Some(true) => self.cache_hits += 1,
                Some(false) => self.cache_misses += 1,
                None => {}
            }
            return Ok(self.keep((image, bytes)));
        }
        if let Some(uploaded) = upload_normal_file_rgba8(self.up, &mut self.decoded, m, warnings)? {
            return Ok(self.keep(uploaded));
        }
        let (w, h, normals) = normal_vectors(m, texel_world, &mut p.heights, &mut self.decoded, warnings)?;
        let normals = if m.normal_space == NormalMap::Object && matches!(m.normal, NormalDesc::Derive) {
            // A derived map is tangent-space; bake it onto the first mesh using the material.
            let part = p.parts.iter().find(|q| q.material == mi).expect("a part uses it");
            bake_object_space(&p.meshes[part.mesh_index], w, h, &normals)
        } else {
            normals
        };
        let uploaded = upload_normal_map(self.up, m, w, h, normals)?;
        Ok(self.keep(uploaded))
    }

    /// The material's height map, with a mip chain where parallax samples at the pixel's LOD.
    fn height_map(&mut self, p: &mut Parts, m: &MatDesc, mips: bool) -> Result<vk::ImageView> {
        let src = m.height.as_ref().expect("displacement implies a height map");
        let hm = cached_height(&mut p.heights, src)?;
        let (fmt, levels) = height_texture_levels(&hm, mips);
        let bytes = levels.iter().map(|l| l.len() as u64).sum::<u64>();
        let level_refs: Vec<&[u8]> = levels.iter().map(|l| &l[..]).collect();
        let img = self
            .up
            .texture(&format!("{}.height", m.key), fmt, hm.width(), hm.height(), &level_refs)?;
        Ok(self.keep((img, bytes)))
    }
}
