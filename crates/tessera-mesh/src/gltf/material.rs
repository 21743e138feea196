//! glTF materials as Tessera reads them: the metallic-roughness model with every texture slot,
//! its `texCoord`, sampler (wrap and filters) and `KHR_texture_transform`; emissive strength
//! (`KHR_materials_emissive_strength`); alpha modes; the draft `KHR_materials_displacement`;
//! the shading extensions of `material_ext`.

use serde_json::Value;

use super::material_ext;
pub use super::material_ext::{Clearcoat, SpecGloss, Specular};

/// Texture wrap mode of a glTF sampler.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Wrap {
    Repeat,
    Clamp,
    MirroredRepeat,
}

/// Magnification and minification filtering of a glTF sampler (unset: linear with mips).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TexFilter {
    pub mag_linear: bool,
    pub min_linear: bool,
    /// `None`: no mip mapping (`NEAREST` or `LINEAR` minification).
    pub mip_linear: Option<bool>,
}

impl Default for TexFilter {
    fn default() -> Self {
        TexFilter {
            mag_linear: true,
            min_linear: true,
            mip_linear: Some(true),
        }
    }
}

/// `KHR_texture_transform`: `uv' = T · R · S · uv` (offset, rotation counter-clockwise in UV
/// space, scale), and an optional `texCoord` override.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UvTransform {
    pub offset: [f32; 2],
    pub rotation: f32,
    pub scale: [f32; 2],
    pub tex_coord: Option<u32>,
}

impl Default for UvTransform {
    fn default() -> Self {
        UvTransform {
            offset: [0.0; 2],
            rotation: 0.0,
            scale: [1.0; 2],
            tex_coord: None,
        }
    }
}

impl UvTransform {
    /// Applies the transform as the extension's reference matrix does.
    pub fn apply(&self, uv: glam::Vec2) -> glam::Vec2 {
        let (s, c) = self.rotation.sin_cos();
        let p = glam::Vec2::new(uv.x * self.scale[0], uv.y * self.scale[1]);
        glam::Vec2::new(c * p.x + s * p.y, -s * p.x + c * p.y) + glam::Vec2::from(self.offset)
    }

    /// The transform as two rows `(a, b, tx)`, `(c, d, ty)`: `uv' = (a u + b v + tx, c u + d v + ty)`.
    pub fn rows(&self) -> [[f32; 3]; 2] {
        let (s, c) = self.rotation.sin_cos();
        let [sx, sy] = self.scale;
        [[c * sx, s * sy, self.offset[0]], [-s * sx, c * sy, self.offset[1]]]
    }

    /// Where a normal map read through this transform points its x and y axes, in the tangent
    /// frame of the untransformed UVs: `(Tx, Ty, Bx, By)`, each axis unit length, so that
    /// `n_raw.xy = n.x · T + n.y · B`. The frame's bitangent runs along −v (green up), so the
    /// UV matrix is conjugated by `diag(1, −1)` and inverted; a singular transform keeps the
    /// identity.
    pub fn normal_frame(&self) -> [f32; 4] {
        let [[a, b, _], [c, d, _]] = self.rows();
        // M = F A F with F = diag(1, −1); M⁻¹ = [[d, b], [c, a]] / det(A).
        let det = a * d - b * c;
        if det.abs() <= 1e-12 || !det.is_finite() {
            return [1.0, 0.0, 0.0, 1.0];
        }
        let t = glam::Vec2::new(d, c) / det;
        let bt = glam::Vec2::new(b, a) / det;
        match (t.try_normalize(), bt.try_normalize()) {
            (Some(t), Some(bt)) => [t.x, t.y, bt.x, bt.y],
            _ => [1.0, 0.0, 0.0, 1.0],
        }
    }

    fn from_json(v: &Value) -> UvTransform {
        let pair = |k: &str, d: [f32; 2]| -> [f32; 2] {
            v.get(k)
                .and_then(Value::as_array)
                .filter(|a| a.len() == 2)
                .map(|a| [0, 1].map(|i| a[i].as_f64().unwrap_or(d[i] as f64) as f32))
                .unwrap_or(d)
        };
        UvTransform {
            offset: pair("offset", [0.0; 2]),
            rotation: v.get("rotation").and_then(Value::as_f64).unwrap_or(0.0) as f32,
            scale: pair("scale", [1.0; 2]),
            tex_coord: v.get("texCoord").and_then(Value::as_u64).map(|t| t as u32),
        }
    }
}

/// A texture reference from a material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextureRef {
    pub image: usize,
    /// The `TEXCOORD_n` set, after any `KHR_texture_transform` override.
    pub texcoord: u32,
    pub wrap: [Wrap; 2],
    pub filter: TexFilter,
    pub transform: Option<UvTransform>,
}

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

fn wrap(w: gltf::texture::WrappingMode) -> Wrap {
    match w {
        gltf::texture::WrappingMode::ClampToEdge => Wrap::Clamp,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
    }
}

fn filter(s: &gltf::texture::Sampler<'_>) -> TexFilter {
    use gltf::texture::{MagFilter, MinFilter};
    let mag_linear = !matches!(s.mag_filter(), Some(MagFilter::Nearest));
    let (min_linear, mip_linear) = match s.min_filter() {
        None | Some(MinFilter::LinearMipmapLinear) => (true, Some(true)),
        Some(MinFilter::Nearest) => (false, None),
        Some(MinFilter::Linear) => (true, None),
        Some(MinFilter::NearestMipmapNearest) => (false, Some(false)),
        Some(MinFilter::LinearMipmapNearest) => (true, Some(false)),
        Some(MinFilter::NearestMipmapLinear) => (false, Some(true)),
    };
    TexFilter {
        mag_linear,
        min_linear,
        mip_linear,
    }
}

pub(crate) fn tex_ref(t: gltf::texture::Texture<'_>, texcoord: u32, transform: Option<&Value>) -> TextureRef {
    let s = t.sampler();
    let transform = transform.map(UvTransform::from_json);
    TextureRef {
        image: t.source().index(),
        texcoord: transform.and_then(|x| x.tex_coord).unwrap_or(texcoord),
        wrap: [wrap(s.wrap_s()), wrap(s.wrap_t())],
        filter: filter(&s),
        transform,
    }
}

fn info_ref(t: gltf::texture::Info<'_>) -> TextureRef {
    let tr = t.extension_value("KHR_texture_transform").cloned().or_else(|| {
        t.texture_transform().map(|x| {
            serde_json::json!({
                "offset": x.offset(), "rotation": x.rotation(), "scale": x.scale(), "texCoord": x.tex_coord()
            })
        })
    });
    tex_ref(t.texture(), t.tex_coord(), tr.as_ref())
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_transforms_follow_the_extension() {
        let t = UvTransform::from_json(
            &serde_json::json!({"offset": [0.5, 0.0], "rotation": std::f32::consts::FRAC_PI_2, "scale": [2.0, 1.0], "texCoord": 1}),
        );
        assert_eq!(t.tex_coord, Some(1));
        // (1, 0) scaled to (2, 0), rotated a quarter turn to (0, −2), offset to (0.5, −2).
        let p = t.apply(glam::Vec2::new(1.0, 0.0));
        assert!((p - glam::Vec2::new(0.5, -2.0)).length() < 1e-6, "{p}");
        assert_eq!(
            UvTransform::default().apply(glam::Vec2::new(0.3, 0.7)),
            glam::Vec2::new(0.3, 0.7)
        );
    }

    #[test]
    fn rows_are_the_same_transform_as_apply() {
        let t = UvTransform {
            offset: [0.25, -0.5],
            rotation: 0.7,
            scale: [2.0, -3.0],
            tex_coord: None,
        };
        let [r0, r1] = t.rows();
        for uv in [
            glam::Vec2::new(0.0, 0.0),
            glam::Vec2::new(1.0, 0.0),
            glam::Vec2::new(0.3, 0.9),
        ] {
            let m = glam::Vec2::new(r0[0] * uv.x + r0[1] * uv.y + r0[2], r1[0] * uv.x + r1[1] * uv.y + r1[2]);
            assert!((m - t.apply(uv)).length() < 1e-6, "{uv}: {m} vs {}", t.apply(uv));
        }
    }

    /// The normal frame of a transform, checked against finite differences: T must point where
    /// u' grows along the surface, B where v' falls (green up), for rotations, mirrors and
    /// non-uniform scales.
    #[test]
    fn normal_frames_follow_the_transformed_uv_axes() {
        assert_eq!(UvTransform::default().normal_frame(), [1.0, 0.0, 0.0, 1.0]);
        for (rot, scale) in [
            (0.0, [1.0, 1.0]),
            (1.2, [1.0, 1.0]),
            (0.0, [-1.0, 1.0]),
            (0.5, [2.0, 0.5]),
            (3.0, [1.0, -2.0]),
        ] {
            let t = UvTransform {
                offset: [0.1, 0.2],
                rotation: rot,
                scale,
                tex_coord: None,
            };
            let [[a, b, _], [c, d, _]] = t.rows();
            // Surface coordinates (x along T, y along B) with u = x, v = −y. Moving along the
            // frame's T' must change u' and not v'; along B', −v' and not u'.
            let [tx, ty, bx, by] = t.normal_frame();
            let du = |x: f32, y: f32| a * x + b * -y;
            let dv = |x: f32, y: f32| c * x + d * -y;
            assert!(
                dv(tx, ty).abs() < 1e-5 && du(tx, ty) > 0.0,
                "{rot} {scale:?}: T' = ({tx}, {ty})"
            );
            assert!(
                du(bx, by).abs() < 1e-5 && -dv(bx, by) > 0.0,
                "{rot} {scale:?}: B' = ({bx}, {by})"
            );
            assert!(((tx * tx + ty * ty) - 1.0).abs() < 1e-5 && ((bx * bx + by * by) - 1.0).abs() < 1e-5);
        }
    }
}
