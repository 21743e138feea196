//! Materials after resolving scene or glTF settings, and their uniform block.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use tessera_pipelines::gpu::MaterialUniforms;
use tessera_pipelines::NormalMap;
use tessera_vk::AddressMode;

use crate::scene::{NormalSource, Strength};

/// Where a texture's encoded bytes come from.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum TexSrc {
    File(PathBuf),
    Bytes(Arc<Vec<u8>>, String),
}

impl TexSrc {
    /// A name for messages and debug labels.
    pub fn name(&self) -> String {
        match self {
            TexSrc::File(p) => p.display().to_string(),
            TexSrc::Bytes(_, n) => n.clone(),
        }
    }
}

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
    /// A glTF texture's own sampler (wrap along u and v, filter) per slot: albedo, normal,
    /// emissive, metallic-roughness, occlusion; `None` uses `address` and the default filters.
    pub samplers: [Option<SamplerState>; 5],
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
            samplers: [None; 5],
            metallic: m.metallic,
            roughness: m.roughness,
            metal_rough_map: None,
            occlusion_map: None,
            occlusion_strength: 1.0,
            uv: [UvSlot::default(); UV_SLOTS],
            height_uv: UvSlot::default(),
            gltf: false,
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
        let bc = m.base_color_factor;
        let normal = tex(m.normal_texture);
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
            samplers: [
                m.base_color_texture,
                m.normal_texture,
                m.emissive_texture,
                m.metallic_roughness_texture,
                m.occlusion_texture,
            ]
            .map(|t| t.as_ref().map(map_sampler)),
            metallic: m.metallic_factor,
            roughness: m.roughness_factor,
            metal_rough_map: tex(m.metallic_roughness_texture),
            occlusion_map: tex(m.occlusion_texture),
            occlusion_strength: m.occlusion_strength,
            uv: [
                m.base_color_texture,
                m.normal_texture,
                m.emissive_texture,
                m.metallic_roughness_texture,
                m.occlusion_texture,
            ]
            .map(UvSlot::of),
            height_uv: UvSlot::of(m.displacement.map(|d| d.texture)),
            gltf: true,
        }
    }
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
        let _ = PathBuf::new();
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
