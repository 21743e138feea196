//! The glTF material extensions that change shading: `KHR_materials_unlit`, `KHR_materials_ior`,
//! `KHR_materials_specular`, `KHR_materials_clearcoat` and `KHR_materials_pbrSpecularGlossiness`
//! (kept as the file gives it; preparation converts it to metallic-roughness, texel by texel where
//! it has textures: [`spec_gloss_to_metal_rough`]).

use serde_json::Value;

use super::texture_ref::{tex_ref, TextureRef};

/// `KHR_materials_specular`: the dielectric's specular weight (A of its texture) and F0 tint
/// (RGB of its colour texture, sRGB). Defaults leave the core BRDF as it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Specular {
    pub factor: f32,
    pub texture: Option<TextureRef>,
    pub color_factor: [f32; 3],
    pub color_texture: Option<TextureRef>,
}

impl Default for Specular {
    fn default() -> Self {
        Specular {
            factor: 1.0,
            texture: None,
            color_factor: [1.0; 3],
            color_texture: None,
        }
    }
}

/// `KHR_materials_clearcoat`: a dielectric layer (IOR 1.5) over the base, with its own
/// strength (R of its texture), roughness (G of its texture) and tangent-space normal map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearcoat {
    pub factor: f32,
    pub texture: Option<TextureRef>,
    pub roughness_factor: f32,
    pub roughness_texture: Option<TextureRef>,
    pub normal_texture: Option<TextureRef>,
    pub normal_scale: f32,
}

/// `KHR_materials_pbrSpecularGlossiness` as the file gives it. Diffuse is sRGB in the texture
/// (A: alpha); specular RGB is sRGB and glossiness (A) linear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpecGloss {
    pub diffuse_factor: [f32; 4],
    pub diffuse_texture: Option<TextureRef>,
    pub specular_factor: [f32; 3],
    pub glossiness_factor: f32,
    pub texture: Option<TextureRef>,
}

/// A texture-info object of an extension (`{"index": i, "texCoord": n, "extensions": ...}`).
fn ext_texture(v: Option<&Value>, document: &gltf::Document) -> Option<TextureRef> {
    let v = v?;
    let t = document.textures().nth(v.get("index")?.as_u64()? as usize)?;
    let tc = v.get("texCoord").and_then(Value::as_u64).unwrap_or(0) as u32;
    Some(tex_ref(
        t,
        tc,
        v.get("extensions").and_then(|e| e.get("KHR_texture_transform")),
    ))
}

fn num(v: &Value, key: &str, default: f32) -> f32 {
    v.get(key).and_then(Value::as_f64).map(|x| x as f32).unwrap_or(default)
}

fn array<const N: usize>(v: &Value, key: &str, default: [f32; N]) -> [f32; N] {
    v.get(key)
        .and_then(Value::as_array)
        .filter(|a| a.len() == N)
        .map(|a| std::array::from_fn(|i| a[i].as_f64().unwrap_or(default[i] as f64) as f32))
        .unwrap_or(default)
}

/// `KHR_materials_unlit` is present.
pub fn unlit(m: &gltf::Material<'_>) -> bool {
    m.extension_value("KHR_materials_unlit").is_some()
}

/// `KHR_materials_ior`'s index (1.5 without it). The extension allows 0 for "infinite"
/// (F0 = 1); other values below 1 are not valid and read as 1.5.
pub fn ior(m: &gltf::Material<'_>) -> f32 {
    let i = m
        .extension_value("KHR_materials_ior")
        .map(|v| num(v, "ior", 1.5))
        .unwrap_or(1.5);
    if i == 0.0 || (i.is_finite() && i >= 1.0) {
        i
    } else {
        1.5
    }
}

pub fn specular(m: &gltf::Material<'_>, document: &gltf::Document) -> Specular {
    let Some(v) = m.extension_value("KHR_materials_specular") else {
        return Specular::default();
    };
    Specular {
        factor: num(v, "specularFactor", 1.0).clamp(0.0, 1.0),
        texture: ext_texture(v.get("specularTexture"), document),
        color_factor: array(v, "specularColorFactor", [1.0; 3]).map(|c| c.max(0.0)),
        color_texture: ext_texture(v.get("specularColorTexture"), document),
    }
}

pub fn clearcoat(m: &gltf::Material<'_>, document: &gltf::Document) -> Option<Clearcoat> {
    let v = m.extension_value("KHR_materials_clearcoat")?;
    let normal = v.get("clearcoatNormalTexture");
    let c = Clearcoat {
        factor: num(v, "clearcoatFactor", 0.0).clamp(0.0, 1.0),
        texture: ext_texture(v.get("clearcoatTexture"), document),
        roughness_factor: num(v, "clearcoatRoughnessFactor", 0.0).clamp(0.0, 1.0),
        roughness_texture: ext_texture(v.get("clearcoatRoughnessTexture"), document),
        normal_texture: ext_texture(normal, document),
        normal_scale: normal.map(|n| num(n, "scale", 1.0)).unwrap_or(1.0),
    };
    // A factor of 0 turns the layer off, whatever its texture says.
    (c.factor > 0.0).then_some(c)
}

pub fn spec_gloss(m: &gltf::Material<'_>, document: &gltf::Document) -> Option<SpecGloss> {
    let v = m.extension_value("KHR_materials_pbrSpecularGlossiness")?;
    Some(SpecGloss {
        diffuse_factor: array(v, "diffuseFactor", [1.0; 4]),
        diffuse_texture: ext_texture(v.get("diffuseTexture"), document),
        specular_factor: array(v, "specularFactor", [1.0; 3]),
        glossiness_factor: num(v, "glossinessFactor", 1.0),
        texture: ext_texture(v.get("specularGlossinessTexture"), document),
    })
}

/// The dielectric F0 of the metallic-roughness model (IOR 1.5).
const DIELECTRIC_F0: f32 = 0.04;

fn perceived_brightness(c: [f32; 3]) -> f32 {
    (0.299 * c[0] * c[0] + 0.587 * c[1] * c[1] + 0.114 * c[2] * c[2]).sqrt()
}

/// Specular-glossiness as metallic-roughness, for one texel (every colour linear): returns
/// (base colour, metallic, roughness). The method of the Khronos sample converter (glTF
/// `KHR_materials_pbrSpecularGlossiness` README, "converting"): the metallic is the root of the
/// quadratic that makes both models reflect the same perceived specular and diffuse energy;
/// the base colour blends what the diffuse and the specular colour each imply, by metallic²;
/// roughness is 1 − glossiness. It keeps F0 and the diffuse albedo after each model's
/// specular share (spec-gloss `diffuse · (1 − max(specular))`, metal-rough `base · (1 − F0) ·
/// (1 − metallic)`): exact for pure dielectrics and metals (tests: round trips), and finite for
/// any input.
pub fn spec_gloss_to_metal_rough(diffuse: [f32; 3], specular: [f32; 3], glossiness: f32) -> ([f32; 3], f32, f32) {
    let sanitize = |x: f32| if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.0 };
    let diffuse = diffuse.map(sanitize);
    let specular = specular.map(sanitize);
    let one_minus_spec = 1.0 - specular.iter().fold(0.0f32, |a, &b| a.max(b));
    let pd = perceived_brightness(diffuse);
    let ps = perceived_brightness(specular);
    let metallic = if ps < DIELECTRIC_F0 {
        0.0
    } else {
        let a = DIELECTRIC_F0;
        let b = pd * one_minus_spec / (1.0 - DIELECTRIC_F0) + ps - 2.0 * DIELECTRIC_F0;
        let c = DIELECTRIC_F0 - ps;
        // Guard: c ≤ 0 here (ps ≥ F0), so the discriminant is ≥ b² ≥ 0.
        let d = (b * b - 4.0 * a * c).max(0.0);
        ((-b + d.sqrt()) / (2.0 * a)).clamp(0.0, 1.0)
    };
    let from_diffuse = diffuse.map(|d| d * one_minus_spec / (1.0 - DIELECTRIC_F0) / (1.0 - metallic).max(1e-4));
    let from_specular: [f32; 3] = specular.map(|s| (s - DIELECTRIC_F0 * (1.0 - metallic)) / metallic.max(1e-4));
    let t = metallic * metallic;
    let base = std::array::from_fn(|i| (from_diffuse[i] + (from_specular[i] - from_diffuse[i]) * t).clamp(0.0, 1.0));
    (base, metallic, (1.0 - sanitize(glossiness)).clamp(0.0, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Metallic-roughness → specular-glossiness by the forward definitions: the same F0, and
    /// the same diffuse albedo once each model takes its specular share off (spec-gloss:
    /// `diffuse · (1 − max(specular))`; metal-rough: `base · (1 − F0) · (1 − metallic)`).
    fn to_spec_gloss(base: [f32; 3], metallic: f32) -> ([f32; 3], [f32; 3]) {
        let spec = base.map(|b| DIELECTRIC_F0 + (b - DIELECTRIC_F0) * metallic);
        let max_spec = spec.iter().fold(0.0f32, |a, &b| a.max(b));
        let diff = base.map(|b| b * (1.0 - DIELECTRIC_F0) * (1.0 - metallic) / (1.0 - max_spec));
        (diff, spec)
    }

    #[test]
    fn pure_dielectrics_and_pure_metals_round_trip() {
        for base in [[0.8, 0.2, 0.1], [0.5, 0.5, 0.5], [0.05, 0.3, 0.9]] {
            let (d, s) = to_spec_gloss(base, 0.0);
            let (b, m, r) = spec_gloss_to_metal_rough(d, s, 0.25);
            assert!(m < 1e-3, "{base:?}: metallic {m}");
            assert!((r - 0.75).abs() < 1e-6);
            for i in 0..3 {
                assert!((b[i] - base[i]).abs() < 1e-3, "{base:?} → {b:?}");
            }
        }
        for base in [[0.95, 0.64, 0.54], [0.91, 0.92, 0.92]] {
            let (d, s) = to_spec_gloss(base, 1.0);
            let (b, m, _) = spec_gloss_to_metal_rough(d, s, 1.0);
            assert!(m > 0.999, "{base:?}: metallic {m}");
            for i in 0..3 {
                assert!((b[i] - base[i]).abs() < 1e-3, "{base:?} → {b:?}");
            }
        }
    }

    #[test]
    fn the_conversion_is_finite_and_bounded_for_any_input() {
        let vals = [0.0, 1e-8, 0.04, 0.5, 1.0, 2.0, -1.0, f32::NAN, f32::INFINITY];
        for &a in &vals {
            for &b in &vals {
                let (base, m, r) = spec_gloss_to_metal_rough([a, b, 0.3], [b, a, 0.04], a);
                assert!(base.iter().all(|c| (0.0..=1.0).contains(c)), "{a} {b}: {base:?}");
                assert!((0.0..=1.0).contains(&m) && (0.0..=1.0).contains(&r), "{a} {b}: {m} {r}");
            }
        }
    }

    #[test]
    fn specular_below_the_dielectric_f0_is_not_metal() {
        // The sample model's label: specular 0, glossiness 0 → a rough dielectric whose base
        // colour carries the diffuse's energy (diffuse / (1 − F0)).
        let (b, m, r) = spec_gloss_to_metal_rough([0.48, 0.0, 0.96], [0.0; 3], 0.0);
        assert_eq!((m, r), (0.0, 1.0));
        assert!((b[0] - 0.5).abs() < 1e-6 && (b[2] - 1.0).abs() < 1e-6, "{b:?}");
    }
}
