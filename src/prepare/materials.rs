//! Materials after resolving scene or glTF settings, and their uniform block.

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use tessera_pipelines::gpu::MaterialUniforms;
use tessera_pipelines::NormalMap;
use tessera_vk::AddressMode;

use super::texture::TexSrc;
use crate::scene::{NormalSource, Strength};
use tessera_mesh::gltf::spec_gloss_to_metal_rough;

/// Where a material's normal map comes from.
#[derive(Debug, Clone)]
pub enum NormalDesc {
    None,
    Derive,
    Map(TexSrc),
}

/// A material after resolving scene or glTF settings: what preparing it needs to know.
#[derive(Debug, Clone)]
pub struct MatDesc {
    pub key: String,
    pub albedo: Option<TexSrc>,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub shininess: f32,
    pub ambient: Vec3,
    pub emissive: Vec3,
    /// Times `emissive` (glTF `emissiveTexture`).
    pub emissive_map: Option<TexSrc>,
    pub height: Option<TexSrc>,
    pub height_scale: f32,
    pub midlevel: f32,
    pub displace: bool,
    pub normal: NormalDesc,
    pub normal_space: NormalMap,
    pub kernel: tessera_normalmap::Kernel,
    pub strength: Strength,
    pub normal_scale: f32,
    pub normal_map_size: Option<u32>,
    pub normal_bits: u8,
    pub address: AddressMode,
    /// How the normal map is filtered (`normal_filter`).
    pub normal_filter: tessera_vk::conv::Filter,
    /// How the albedo, emissive, metallic-roughness and occlusion textures are filtered where
    /// the file gives no sampler of its own (`texture_filter`; anisotropic ×16 for glTF).
    pub texture_filter: tessera_vk::conv::Filter,
    pub double_sided: bool,
    /// Back faces flat in this colour (`back_face_color`).
    pub back_face: Option<Vec3>,
    pub normal_green_up: bool,
    pub parallax: Option<crate::scene::ParallaxSpec>,
    /// glTF `alphaMode` with the cutoff (scene materials are opaque), and the base colour
    /// factor's alpha.
    pub alpha_mode: tessera_mesh::gltf::AlphaMode,
    pub alpha: f32,
    /// A glTF texture's own sampler (wrap along u and v, filter) per slot, in [`UvSlot`] order
    /// (`tessera_pipelines::gpu::UV_SLOTS`); `None` uses `address` and the default filters.
    pub samplers: [Option<SamplerState>; UV_SLOTS],
    /// glTF metallic-roughness: factors, maps (linear) and the occlusion strength. Scene
    /// materials shaded with `shading = "pbr"` get metallic 0 and roughness 0.5.
    pub metallic: f32,
    pub roughness: f32,
    pub metal_rough_map: Option<TexSrc>,
    pub occlusion_map: Option<TexSrc>,
    pub occlusion_strength: f32,
    /// Per texture slot (albedo, normal, emissive, metallic-roughness, occlusion): the UV set it
    /// reads and its `KHR_texture_transform` (glTF; scene materials read set 0 as it is).
    pub uv: [UvSlot; UV_SLOTS],
    /// The same for the displacement texture, which is read as set 0 without a transform.
    pub height_uv: UvSlot,
    /// Whether the material came from a glTF file (shaded with the glTF BRDF unless the object
    /// says `shading = "phong"`).
    pub gltf: bool,
    /// `KHR_materials_unlit`: the base colour as it is.
    pub unlit: bool,
    /// The dielectric's F0 (`KHR_materials_ior` times `KHR_materials_specular`'s colour
    /// factor) and the specular weight; the core model's 0.04 and 1 without the extensions.
    pub dielectric_f0: Vec3,
    pub specular_weight: f32,
    /// `KHR_materials_specular`'s textures: A the weight, RGB (sRGB) the F0 tint.
    pub specular_map: Option<TexSrc>,
    pub specular_color_map: Option<TexSrc>,
    pub clearcoat: Option<CoatDesc>,
    /// `specular_aa` (scene materials; glTF objects set it on the object).
    pub specular_aa: tessera_pipelines::SpecularAa,
}

/// `KHR_materials_clearcoat` with its textures resolved.
#[derive(Debug, Clone)]
pub struct CoatDesc {
    pub factor: f32,
    pub roughness: f32,
    /// R = strength, G = roughness, and the coat's own tangent-space normals.
    pub map: Option<TexSrc>,
    pub roughness_map: Option<TexSrc>,
    pub normal_map: Option<TexSrc>,
    pub normal_scale: f32,
}

/// The dielectric F0 of an index of refraction (glTF `KHR_materials_ior`; 0 stands for an
/// infinite index, F0 = 1).
pub fn ior_f0(ior: f32) -> f32 {
    if ior == 0.0 {
        return 1.0;
    }
    let r = (ior - 1.0) / (ior + 1.0);
    r * r
}

/// Texture slots with their own UV set and transform, in `MaterialBlock.uv_xform` order.
pub const UV_SLOTS: usize = tessera_pipelines::gpu::UV_SLOTS;

/// The UV set a texture slot reads and its transform.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UvSlot {
    pub set: u32,
    pub transform: Option<tessera_mesh::gltf::UvTransform>,
}

impl UvSlot {
    fn of(t: Option<tessera_mesh::gltf::TextureRef>) -> UvSlot {
        t.map(|t| UvSlot {
            set: t.texcoord,
            transform: t.transform,
        })
        .unwrap_or_default()
    }

    /// Whether reading this slot differs from reading set 0 as it is.
    pub fn is_plain(&self) -> bool {
        self.set == 0 && self.transform.unwrap_or_default() == tessera_mesh::gltf::UvTransform::default()
    }
}

/// A texture's wrap modes along u and v and its filter.
pub type SamplerState = ([AddressMode; 2], tessera_vk::conv::Filter);

/// A glTF texture's sampler as Tessera's. glTF's default (linear, linear mip-mapped) becomes
/// Tessera's default anisotropic filter.
pub fn map_sampler(t: &tessera_mesh::gltf::TextureRef) -> SamplerState {
    use tessera_mesh::gltf::Wrap;
    let a = |w: Wrap| match w {
        Wrap::Repeat => AddressMode::Repeat,
        Wrap::Clamp => AddressMode::Clamp,
        Wrap::MirroredRepeat => AddressMode::MirroredRepeat,
    };
    let f = if t.filter == tessera_mesh::gltf::TexFilter::default() {
        tessera_vk::conv::Filter::Anisotropic(16)
    } else {
        tessera_vk::conv::Filter::Custom {
            mag_linear: t.filter.mag_linear,
            min_linear: t.filter.min_linear,
            mip_linear: t.filter.mip_linear,
        }
    };
    ([a(t.wrap[0]), a(t.wrap[1])], f)
}

impl MatDesc {
    /// The material as a scene file defines it.
    pub fn from_scene(m: &crate::scene::Material) -> MatDesc {
        MatDesc {
            key: format!("materials.{}", m.name),
            albedo: m.albedo.clone().map(TexSrc::File),
            diffuse: m.diffuse,
            specular: m.specular,
            shininess: m.shininess,
            ambient: m.ambient,
            emissive: m.emissive,
            emissive_map: None,
            height: m.height.clone().map(TexSrc::File),
            height_scale: m.height_scale,
            midlevel: m.midlevel,
            displace: m.displace,
            normal: match &m.normal {
                NormalSource::None => NormalDesc::None,
                NormalSource::Derive => NormalDesc::Derive,
                NormalSource::File(p) => NormalDesc::Map(TexSrc::File(p.clone())),
            },
            normal_space: m.normal_space,
            kernel: m.normal_kernel,
            strength: m.normal_strength,
            normal_scale: m.normal_scale,
            normal_map_size: m.normal_map_size,
            normal_bits: m.normal_bits,
            address: m.address,
            normal_filter: m.normal_filter,
            texture_filter: m.texture_filter,
            double_sided: m.double_sided,
            back_face: m.back_face_color,
            normal_green_up: m.normal_green_up,
            parallax: m.parallax,
            alpha_mode: tessera_mesh::gltf::AlphaMode::Opaque,
            alpha: 1.0,
            samplers: [None; UV_SLOTS],
            metallic: m.metallic,
            roughness: m.roughness,
            metal_rough_map: None,
            occlusion_map: None,
            occlusion_strength: 1.0,
            uv: [UvSlot::default(); UV_SLOTS],
            height_uv: UvSlot::default(),
            gltf: false,
            unlit: false,
            dielectric_f0: Vec3::splat(0.04),
            specular_weight: 1.0,
            specular_map: None,
            specular_color_map: None,
            clearcoat: None,
            specular_aa: m.specular_aa,
        }
    }

    /// A glTF material, mapped onto Phong (docs/cli.md lists what is kept).
    pub fn from_gltf(
        file: &Path,
        index: Option<usize>,
        m: Option<&tessera_mesh::gltf::Material>,
        images: &[tessera_mesh::gltf::ImageSource],
    ) -> MatDesc {
        let default = tessera_mesh::gltf::Material::default();
        let m = m.unwrap_or(&default);
        let tex = |t: Option<tessera_mesh::gltf::TextureRef>| {
            t.and_then(|t| images.get(t.image)).map(|s| match s {
                tessera_mesh::gltf::ImageSource::File(p) => TexSrc::File(p.clone()),
                tessera_mesh::gltf::ImageSource::Bytes { data, .. } => {
                    TexSrc::Bytes(Arc::new(data.clone()), format!("{}#image", file.display()))
                }
            })
        };
        let mut desc = Self::from_gltf_core(file, index, m, &tex);
        desc.unlit = m.unlit;
        let sp = m.specular;
        desc.dielectric_f0 = (Vec3::splat(ior_f0(m.ior)) * Vec3::from(sp.color_factor)).min(Vec3::ONE);
        desc.specular_weight = sp.factor;
        desc.specular_map = tex(sp.texture);
        desc.specular_color_map = tex(sp.color_texture);
        desc.clearcoat = m.clearcoat.map(|c| CoatDesc {
            factor: c.factor,
            roughness: c.roughness_factor,
            map: tex(c.texture),
            roughness_map: tex(c.roughness_texture),
            normal_map: tex(c.normal_texture),
            normal_scale: c.normal_scale,
        });
        let ext = [
            m.clearcoat.and_then(|c| c.texture),
            m.clearcoat.and_then(|c| c.roughness_texture),
            m.clearcoat.and_then(|c| c.normal_texture),
            sp.texture,
            sp.color_texture,
        ];
        for (i, t) in ext.into_iter().enumerate() {
            desc.samplers[5 + i] = t.as_ref().map(map_sampler);
            desc.uv[5 + i] = UvSlot::of(t);
        }
        if let Some(g) = m.spec_gloss {
            desc.apply_spec_gloss(&g, &tex);
        }
        desc
    }

    /// The core metallic-roughness material.
    fn from_gltf_core(
        file: &Path,
        index: Option<usize>,
        m: &tessera_mesh::gltf::Material,
        tex: &dyn Fn(Option<tessera_mesh::gltf::TextureRef>) -> Option<TexSrc>,
    ) -> MatDesc {
        let bc = m.base_color_factor;
        let normal = tex(m.normal_texture);
        let (samplers, uv) = core_slots(m);
        MatDesc {
            key: format!(
                "{}#material{}",
                file.display(),
                index.map(|i| i.to_string()).unwrap_or_default()
            ),
            albedo: tex(m.base_color_texture),
            diffuse: Vec3::new(bc[0], bc[1], bc[2]),
            specular: Vec3::splat(0.25),
            shininess: 32.0,
            ambient: Vec3::new(bc[0], bc[1], bc[2]),
            // KHR_materials_emissive_strength scales the factor.
            emissive: Vec3::from(m.emissive_factor) * m.emissive_strength,
            emissive_map: tex(m.emissive_texture).filter(|_| Vec3::from(m.emissive_factor) != Vec3::ZERO),
            // The draft KHR_materials_displacement: d = factor · h + offset, so scale = factor and
            // midlevel = −offset / factor (it takes effect on tessellated objects).
            height: m.displacement.and_then(|d| tex(Some(d.texture))),
            height_scale: m.displacement.map(|d| d.factor).unwrap_or(0.0),
            midlevel: m
                .displacement
                .filter(|d| d.factor != 0.0)
                .map(|d| -d.offset / d.factor)
                .unwrap_or(0.0),
            displace: m.displacement.is_some(),
            normal: normal.map(NormalDesc::Map).unwrap_or(NormalDesc::None),
            normal_space: NormalMap::Tangent,
            kernel: tessera_normalmap::Kernel::Sobel,
            strength: Strength::Auto,
            normal_scale: m.normal_scale,
            normal_map_size: None,
            normal_bits: 8,
            address: AddressMode::Repeat,
            normal_filter: tessera_vk::conv::Filter::Anisotropic(16),
            texture_filter: tessera_vk::conv::Filter::Anisotropic(16),
            double_sided: m.double_sided,
            back_face: None,
            // glTF normal maps follow the OpenGL convention.
            normal_green_up: true,
            parallax: None,
            alpha_mode: m.alpha_mode,
            alpha: bc[3],
            samplers,
            metallic: m.metallic_factor,
            roughness: m.roughness_factor,
            metal_rough_map: tex(m.metallic_roughness_texture),
            occlusion_map: tex(m.occlusion_texture),
            occlusion_strength: m.occlusion_strength,
            uv,
            height_uv: UvSlot::of(m.displacement.map(|d| d.texture)),
            gltf: true,
            unlit: false,
            dielectric_f0: Vec3::splat(0.04),
            specular_weight: 1.0,
            specular_map: None,
            specular_color_map: None,
            clearcoat: None,
            specular_aa: tessera_pipelines::SpecularAa::None,
        }
    }

    /// `KHR_materials_pbrSpecularGlossiness` in place of the core factors and textures
    /// (docs/scene-format.md, "glTF materials", gives the conversion). Without textures the
    /// factors convert once; with either texture both maps are converted texel by texel
    /// (`texture::convert::spec_gloss`) and the factors are folded into them.
    fn apply_spec_gloss(
        &mut self,
        g: &tessera_mesh::gltf::SpecGloss,
        tex: &dyn Fn(Option<tessera_mesh::gltf::TextureRef>) -> Option<TexSrc>,
    ) {
        let (d, s) = (tex(g.diffuse_texture), tex(g.texture));
        self.alpha = g.diffuse_factor[3];
        if d.is_none() && s.is_none() {
            let df = g.diffuse_factor;
            let (base, metallic, roughness) =
                spec_gloss_to_metal_rough([df[0], df[1], df[2]], g.specular_factor, g.glossiness_factor);
            self.diffuse = Vec3::from(base);
            (self.metallic, self.roughness) = (metallic, roughness);
            self.albedo = None;
            self.metal_rough_map = None;
        } else {
            let (bc, mr) = super::texture::spec_gloss_sources(g, d, s);
            self.albedo = Some(bc);
            self.metal_rough_map = Some(mr);
            (self.diffuse, self.metallic, self.roughness) = (Vec3::ONE, 1.0, 1.0);
            // Both maps read where the diffuse texture reads (else the other one).
            let t = g.diffuse_texture.or(g.texture);
            for slot in [0, 3] {
                self.samplers[slot] = t.as_ref().map(map_sampler);
                self.uv[slot] = UvSlot::of(t);
            }
        }
        self.ambient = self.diffuse;
    }
}

/// The samplers and UV slots of a core material's five textures (base colour, normal,
/// emissive, metallic-roughness, occlusion: the first five slots).
fn core_slots(m: &tessera_mesh::gltf::Material) -> ([Option<SamplerState>; UV_SLOTS], [UvSlot; UV_SLOTS]) {
    let core = [
        m.base_color_texture,
        m.normal_texture,
        m.emissive_texture,
        m.metallic_roughness_texture,
        m.occlusion_texture,
    ];
    let mut samplers = [None; UV_SLOTS];
    let mut uv = [UvSlot::default(); UV_SLOTS];
    for (i, t) in core.into_iter().enumerate() {
        samplers[i] = t.as_ref().map(map_sampler);
        uv[i] = UvSlot::of(t);
    }
    (samplers, uv)
}

/// The `MaterialBlock` of `m`, exactly as the shaders read it.
pub fn material_uniforms(m: &MatDesc) -> MaterialUniforms {
    MaterialUniforms {
        diffuse: m.diffuse.extend(m.alpha).to_array(),
        specular: m.specular.extend(m.shininess).to_array(),
        ambient: m.ambient.extend(1.0).to_array(),
        emissive: m.emissive.extend(1.0).to_array(),
        params: [
            m.normal_scale,
            if m.normal_green_up { 1.0 } else { -1.0 },
            match m.alpha_mode {
                tessera_mesh::gltf::AlphaMode::Mask(c) => c,
                _ => 0.0,
            },
            0.0,
        ],
        parallax: match m.parallax {
            Some(p) => [m.height_scale, m.midlevel, p.min_layers as f32, p.max_layers as f32],
            None => [0.0; 4],
        },
        pbr: [m.metallic, m.roughness, m.occlusion_strength, 0.0],
        uv: uv_rows(&m.uv),
        normal_uv_frame: m.uv[1].transform.unwrap_or_default().normal_frame(),
        back_face: m.back_face.map(|c| c.extend(1.0).to_array()).unwrap_or([0.0; 4]),
        specular_ext: m.dielectric_f0.extend(m.specular_weight).to_array(),
        clearcoat: m
            .clearcoat
            .as_ref()
            .map(|c| [c.factor, c.roughness, c.normal_scale, 0.0])
            .unwrap_or([0.0; 4]),
        parallax_options: match m.parallax {
            Some(p) => [
                p.relief_steps as f32,
                (m.address == AddressMode::Clamp) as u32 as f32,
                0.0,
                0.0,
            ],
            None => [0.0; 4],
        },
    }
}

/// `MaterialBlock.uv_xform`: two rows per slot, `(a, b, tx, set)` and `(c, d, ty, 0)`.
pub fn uv_rows(slots: &[UvSlot; UV_SLOTS]) -> [[f32; 4]; 2 * UV_SLOTS] {
    let mut out = [[0.0; 4]; 2 * UV_SLOTS];
    for (i, s) in slots.iter().enumerate() {
        let [r0, r1] = s.transform.unwrap_or_default().rows();
        out[2 * i] = [r0[0], r0[1], r0[2], s.set as f32];
        out[2 * i + 1] = [r1[0], r1[1], r1[2], 0.0];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniforms_carry_shininess_and_the_green_convention() {
        let mut m = MatDesc::from_gltf(Path::new("x.gltf"), None, None, &[]);
        m.shininess = 7.0;
        m.normal_green_up = false;
        let u = material_uniforms(&m);
        assert_eq!(u.specular[3], 7.0);
        assert_eq!(u.params[1], -1.0);
        assert_eq!(m.address, AddressMode::Repeat);
    }

    #[test]
    fn uv_rows_are_the_identity_without_transforms_and_carry_the_set() {
        let mut slots = [UvSlot::default(); UV_SLOTS];
        let id = uv_rows(&slots);
        for i in 0..UV_SLOTS {
            assert_eq!(id[2 * i], [1.0, 0.0, 0.0, 0.0]);
            assert_eq!(id[2 * i + 1], [-0.0, 1.0, 0.0, 0.0]);
        }
        assert!(slots.iter().all(UvSlot::is_plain));
        slots[4] = UvSlot {
            set: 1,
            transform: Some(tessera_mesh::gltf::UvTransform {
                offset: [0.5, 0.25],
                rotation: 0.0,
                scale: [2.0, 3.0],
                tex_coord: Some(1),
            }),
        };
        let r = uv_rows(&slots);
        assert_eq!(r[8], [2.0, 0.0, 0.5, 1.0]);
        assert_eq!(r[9], [-0.0, 3.0, 0.25, 0.0]);
        assert!(!slots[4].is_plain());
    }
}
