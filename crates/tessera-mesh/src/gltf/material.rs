//! glTF materials as Tessera reads them: the metallic-roughness model with every texture slot,
//! its `texCoord`, sampler (wrap and filters) and `KHR_texture_transform`; emissive strength
//! (`KHR_materials_emissive_strength`); alpha modes; the draft `KHR_materials_displacement`;
//! the shading extensions of `material_ext`.

use serde_json::Value;

use super::material_ext::{self, Clearcoat, SpecGloss, Specular};
use super::texture_ref::{info_ref, tex_ref, TextureRef};

/// How a material's alpha is used.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AlphaMode {
    #[default]
    Opaque,
    /// Alpha below the cutoff is discarded.
    Mask(f32),
    Blend,
}

/// The draft `KHR_materials_displacement` (KhronosGroup/glTF #948).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Displacement {
    pub texture: TextureRef,
    /// Metres per unit of height.
    pub factor: f32,
    /// Added after scaling: `d = factor · h + offset`.
    pub offset: f32,
}

/// The parts of a glTF material Tessera shades with.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: Option<String>,
    pub base_color_factor: [f32; 4],
    pub base_color_texture: Option<TextureRef>,
    pub metallic_factor: f32,
    pub roughness_factor: f32,
    /// B = metallic, G = roughness.
    pub metallic_roughness_texture: Option<TextureRef>,
    pub normal_texture: Option<TextureRef>,
    pub normal_scale: f32,
    /// R = occlusion.
    pub occlusion_texture: Option<TextureRef>,
    pub occlusion_strength: f32,
    pub emissive_factor: [f32; 3],
    pub emissive_texture: Option<TextureRef>,
    /// `KHR_materials_emissive_strength` (1 without it).
    pub emissive_strength: f32,
    pub alpha_mode: AlphaMode,
    pub double_sided: bool,
    pub displacement: Option<Displacement>,
    /// `KHR_materials_unlit`: base colour (times `COLOR_0`) as it is, no lighting.
    pub unlit: bool,
    /// `KHR_materials_ior` (1.5 without it; 0: F0 = 1).
    pub ior: f32,
    pub specular: Specular,
    pub clearcoat: Option<Clearcoat>,
    /// `KHR_materials_pbrSpecularGlossiness`, converted to metallic-roughness at preparation.
    pub spec_gloss: Option<SpecGloss>,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: None,
            base_color_factor: [1.0; 4],
            base_color_texture: None,
            metallic_factor: 1.0,
            roughness_factor: 1.0,
            metallic_roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            occlusion_texture: None,
            occlusion_strength: 1.0,
            emissive_factor: [0.0; 3],
            emissive_texture: None,
            emissive_strength: 1.0,
            alpha_mode: AlphaMode::Opaque,
            double_sided: false,
            displacement: None,
            unlit: false,
            ior: 1.5,
            specular: Specular::default(),
            clearcoat: None,
            spec_gloss: None,
        }
    }
}

impl Material {
    /// Every texture the material uses.
    pub fn textures(&self) -> impl Iterator<Item = TextureRef> + '_ {
        [
            self.base_color_texture,
            self.metallic_roughness_texture,
            self.normal_texture,
            self.occlusion_texture,
            self.emissive_texture,
            self.displacement.map(|d| d.texture),
            self.specular.texture,
            self.specular.color_texture,
        ]
        .into_iter()
        .chain(
            self.clearcoat
                .iter()
                .flat_map(|c| [c.texture, c.roughness_texture, c.normal_texture]),
        )
        .chain(self.spec_gloss.iter().flat_map(|g| [g.diffuse_texture, g.texture]))
        .flatten()
    }
}

/// Reads `m`; `document` resolves the draft displacement extension's texture index.
pub fn read(m: gltf::Material<'_>, document: &gltf::Document) -> Material {
    let pbr = m.pbr_metallic_roughness();
    let displacement = m.extension_value("KHR_materials_displacement").and_then(|d| {
        let tex = d.get("displacementGeometryTexture")?;
        let t = document.textures().nth(tex.get("index")?.as_u64()? as usize)?;
        let tc = tex.get("texCoord").and_then(Value::as_u64).unwrap_or(0) as u32;
        Some(Displacement {
            texture: tex_ref(
                t,
                tc,
                tex.get("extensions").and_then(|e| e.get("KHR_texture_transform")),
            ),
            factor: d
                .get("displacementGeometryFactor")
                .and_then(Value::as_f64)
                .unwrap_or(1.0) as f32,
            offset: d
                .get("displacementGeometryOffset")
                .and_then(Value::as_f64)
                .unwrap_or(0.0) as f32,
        })
    });
    Material {
        name: m.name().map(str::to_string),
        base_color_factor: pbr.base_color_factor(),
        base_color_texture: pbr.base_color_texture().map(info_ref),
        metallic_factor: pbr.metallic_factor(),
        roughness_factor: pbr.roughness_factor(),
        metallic_roughness_texture: pbr.metallic_roughness_texture().map(info_ref),
        normal_texture: m
            .normal_texture()
            .map(|t| tex_ref(t.texture(), t.tex_coord(), t.extension_value("KHR_texture_transform"))),
        normal_scale: m.normal_texture().map(|t| t.scale()).unwrap_or(1.0),
        occlusion_texture: m
            .occlusion_texture()
            .map(|t| tex_ref(t.texture(), t.tex_coord(), t.extension_value("KHR_texture_transform"))),
        occlusion_strength: m.occlusion_texture().map(|t| t.strength()).unwrap_or(1.0),
        emissive_factor: m.emissive_factor(),
        emissive_texture: m.emissive_texture().map(info_ref),
        emissive_strength: m.emissive_strength().unwrap_or(1.0),
        alpha_mode: match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask(m.alpha_cutoff().unwrap_or(0.5)),
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        },
        double_sided: m.double_sided(),
        displacement,
        unlit: material_ext::unlit(&m),
        ior: material_ext::ior(&m),
        specular: material_ext::specular(&m, document),
        clearcoat: material_ext::clearcoat(&m, document),
        spec_gloss: material_ext::spec_gloss(&m, document),
    }
}
