//! A material's texture references: which image, which UV set, the sampler's wrap and filter,
//! and `KHR_texture_transform`; read the same way for core and extension textures.

use serde_json::Value;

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

pub(crate) fn info_ref(t: gltf::texture::Info<'_>) -> TextureRef {
    let tr = t.extension_value("KHR_texture_transform").cloned().or_else(|| {
        t.texture_transform().map(|x| {
            serde_json::json!({
                "offset": x.offset(), "rotation": x.rotation(), "scale": x.scale(), "texCoord": x.tex_coord()
            })
        })
    });
    tex_ref(t.texture(), t.tex_coord(), tr.as_ref())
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
