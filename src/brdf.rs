//! The glTF 2.0 metallic-roughness BRDF on the CPU: the same formulas as `shaders/brdf.glsl`,
//! so that tests can hold the shader to the specification's Appendix B (Schlick Fresnel, GGX,
//! height-correlated Smith) and to energy conservation.

use glam::Vec3;

use std::f32::consts::PI;

/// Schlick's Fresnel at `v·h`.
pub fn fresnel_schlick(f0: Vec3, vdh: f32) -> Vec3 {
    f0 + (Vec3::ONE - f0) * (1.0 - vdh.clamp(0.0, 1.0)).powi(5)
}

/// GGX distribution and height-correlated Smith visibility: one definition, shared with the
/// environment precomputation that integrates them.
pub use tessera_ibl::{ggx_d, smith_v};

/// The dielectric part of a glTF material: its F0 (`KHR_materials_ior`, tinted by
/// `KHR_materials_specular`'s colour) and its specular weight (`KHR_materials_specular`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dielectric {
    pub f0: Vec3,
    pub weight: f32,
}

impl Dielectric {
    /// The core model: IOR 1.5 (F0 0.04), full weight.
    pub const CORE: Dielectric = Dielectric {
        f0: Vec3::splat(0.04),
        weight: 1.0,
    };
}

fn dielectric_fresnel(d: &Dielectric, x: f32) -> Vec3 {
    d.weight * (d.f0 + (Vec3::ONE - d.f0) * x)
}

/// The BRDF times `n·l` for one light of irradiance `e` (what `gltf_brdf_light` returns),
/// for the core model.
pub fn light(n: Vec3, l: Vec3, v: Vec3, c: Vec3, metallic: f32, roughness: f32, e: Vec3) -> Vec3 {
    light_ext(n, l, v, c, metallic, roughness, &Dielectric::CORE, e)
}

/// [`light`] with the dielectric of `KHR_materials_ior` and `KHR_materials_specular`: the mix
/// of a dielectric (diffuse under what its lobe reflects, `1 − max(F_d)`) and a metal (Fresnel
/// tinted by `c`) by metallic, as the extensions define it.
#[allow(clippy::too_many_arguments)]
pub fn light_ext(n: Vec3, l: Vec3, v: Vec3, c: Vec3, metallic: f32, roughness: f32, d: &Dielectric, e: Vec3) -> Vec3 {
    let ndl = n.dot(l);
    if ndl <= 0.0 {
        return Vec3::ZERO;
    }
    let ndv = n.dot(v).max(1e-4);
    let h = (l + v).try_normalize().unwrap_or(n);
    let a = roughness * roughness;
    let x = (1.0 - v.dot(h).clamp(0.0, 1.0)).powi(5);
    let f_d = dielectric_fresnel(d, x);
    let f = f_d.lerp(c + (Vec3::ONE - c) * x, metallic);
    let diffuse = (1.0 - metallic) * (1.0 - f_d.max_element()) * c / PI;
    let specular = f * ggx_d(n.dot(h).max(0.0), a) * smith_v(ndl, ndv, a);
    (diffuse + specular) * e * ndl
}

/// Karis's analytic split-sum scale and bias: specular reflectance `F0 · x + y`.
pub fn env_brdf(ndv: f32, r: f32) -> (f32, f32) {
    let c0 = [-1.0, -0.0275, -0.572, 0.022];
    let c1 = [1.0, 0.0425, 1.04, -0.04];
    let q: [f32; 4] = std::array::from_fn(|i| r * c0[i] + c1[i]);
    let a004 = (q[0] * q[0]).min((-9.28 * ndv).exp2()) * q[0] + q[1];
    (-1.04 * a004 + q[2], 1.04 * a004 + q[3])
}

/// The dielectric's and the metal's directional albedo (`env_lobes` in `brdf.glsl`).
fn env_lobes(n: Vec3, v: Vec3, c: Vec3, roughness: f32, d: &Dielectric) -> (Vec3, Vec3) {
    let ndv = n.dot(v).clamp(1e-4, 1.0);
    let (x, y) = env_brdf(ndv, roughness);
    let e_d = (d.weight * (d.f0 * x + Vec3::splat(y))).clamp(Vec3::ZERO, Vec3::ONE);
    let e_m = (c * x + Vec3::splat(y)).clamp(Vec3::ZERO, Vec3::ONE);
    (e_d, e_m)
}

/// Outgoing radiance under a uniform environment `l_env` (what `gltf_brdf_environment` returns).
pub fn environment(n: Vec3, v: Vec3, c: Vec3, metallic: f32, roughness: f32, l_env: Vec3) -> Vec3 {
    environment_ext(n, v, c, metallic, roughness, &Dielectric::CORE, l_env)
}

/// [`environment`] with the extensions' dielectric.
pub fn environment_ext(n: Vec3, v: Vec3, c: Vec3, metallic: f32, roughness: f32, d: &Dielectric, l_env: Vec3) -> Vec3 {
    let (e_d, e_m) = env_lobes(n, v, c, roughness, d);
    ((1.0 - metallic) * c * (1.0 - e_d.max_element()) + e_d.lerp(e_m, metallic)) * l_env
}

/// Outgoing radiance under an environment map by the split sum (what `gltf_brdf_ibl` in
/// `shade.frag` returns): `irradiance` is E(n)/π (the SH term), `prefiltered` the GGX-filtered
/// radiance along the reflected direction at this roughness, `(a, b)` the BRDF table's entry
/// at (n·v, roughness).
#[allow(clippy::too_many_arguments)]
pub fn environment_ibl(
    c: Vec3,
    metallic: f32,
    d: &Dielectric,
    irradiance: Vec3,
    prefiltered: Vec3,
    (a, b): (f32, f32),
) -> Vec3 {
    let e_d = (d.weight * (d.f0 * a + Vec3::splat(b))).clamp(Vec3::ZERO, Vec3::ONE);
    let e_m = (c * a + Vec3::splat(b)).clamp(Vec3::ZERO, Vec3::ONE);
    (1.0 - metallic) * c * (1.0 - e_d.max_element()) * irradiance + e_d.lerp(e_m, metallic) * prefiltered
}

/// Where a GGX lobe's reflected radiance mostly comes from (`dominant_dir` in `shade.frag`):
/// from the mirror direction toward `n` as roughness grows (Lagarde and de Rousiers 2014). On
/// a rough metal seen 28° off its normal, looking up along the mirror direction instead read
/// 26% less than a quadrature of the BRDF (`tests/gpu/environment.rs`).
pub fn dominant_dir(n: Vec3, v: Vec3, roughness: f32) -> Vec3 {
    let a = roughness * roughness;
    let mirror = 2.0 * n.dot(v) * n - v;
    n.lerp(mirror, (1.0 - a) * ((1.0 - a).sqrt() + a))
        .try_normalize()
        .unwrap_or(mirror)
}

/// Toksvig's factor on GGX's α² (`toksvig_alpha2` in `shade.frag`): an averaged normal of
/// length `len` < 1 widens a Blinn-Phong lobe of exponent s to s·|n̄| / (|n̄| + s(1 − |n̄|))
/// (Toksvig 2005), with s = 2/α² − 2 (Walter et al. 2007).
pub fn toksvig_alpha2(a2: f32, len: f32) -> f32 {
    let s = 2.0 / a2.max(1e-6) - 2.0;
    // A length that is no number reads as a unit normal (no widening).
    let len = if len.is_finite() { len.clamp(0.0, 1.0) } else { 1.0 };
    let ft = len / (len + s * (1.0 - len)).max(1e-6);
    2.0 / (ft * s + 2.0)
}

/// Geometric specular anti-aliasing on α² (`geometric_alpha2`): the screen-space variance of
/// the normal, 0.15 (|∂n/∂x|² + |∂n/∂y|²), widens α² by twice it, at most 0.2 (Tokuyoshi and
/// Kaplanyan 2019, with Filament's constants).
pub fn geometric_alpha2(a2: f32, dx: Vec3, dy: Vec3) -> f32 {
    let variance = 0.15 * (dx.length_squared() + dy.length_squared());
    (a2 + (2.0 * variance).min(0.2)).clamp(0.0, 1.0)
}

/// A world direction in an environment's frame, the map turned `rotation_deg` about +y
/// (`env_dir` in `shade.frag`; counter-clockwise seen from above).
pub fn environment_dir(d: Vec3, rotation_deg: f32) -> Vec3 {
    let t = (-rotation_deg).to_radians();
    let (s, c) = t.sin_cos();
    Vec3::new(c * d.x + s * d.z, d.y, -s * d.x + c * d.z)
}

/// A sky/ground hemisphere around +y seen over a lobe about a direction with up component `dy`
/// (what `hemisphere` in `common.glsl` returns): width 1 is the cosine lobe, for which this is
/// the exact irradiance over π; narrower widths approach the sharp horizon a mirror sees.
pub fn hemisphere(dy: f32, width: f32, sky: Vec3, ground: Vec3) -> Vec3 {
    let t = (0.5 + 0.5 * dy / width.max(1e-3)).clamp(0.0, 1.0);
    ground.lerp(sky, t)
}

/// Outgoing radiance under a sky/ground hemisphere (what `gltf_brdf_hemisphere` returns): the
/// diffuse part sees the irradiance about `n`, the specular part the radiance about the
/// reflected direction.
pub fn environment_hemisphere(
    n: Vec3,
    v: Vec3,
    c: Vec3,
    metallic: f32,
    roughness: f32,
    sky: Vec3,
    ground: Vec3,
) -> Vec3 {
    let (e_d, e_m) = env_lobes(n, v, c, roughness, &Dielectric::CORE);
    let r = 2.0 * n.dot(v) * n - v;
    (1.0 - metallic) * c * (1.0 - e_d.max_element()) * hemisphere(n.y, 1.0, sky, ground)
        + e_d.lerp(e_m, metallic) * hemisphere(r.y, roughness, sky, ground)
}

/// The coat's specular lobe for one light, Fresnel included (`clearcoat_light`).
pub fn clearcoat_light(nc: Vec3, l: Vec3, v: Vec3, roughness: f32, e: Vec3) -> Vec3 {
    let ndl = nc.dot(l);
    if ndl <= 0.0 {
        return Vec3::ZERO;
    }
    let ndv = nc.dot(v).max(1e-4);
    let h = (l + v).try_normalize().unwrap_or(nc);
    let a = roughness * roughness;
    let f = 0.04 + 0.96 * (1.0 - v.dot(h).clamp(0.0, 1.0)).powi(5);
    f * ggx_d(nc.dot(h).max(0.0), a) * smith_v(ndl, ndv, a) * e * ndl
}

/// The coat's directional albedo under a uniform environment (`clearcoat_env`).
pub fn clearcoat_env(nc: Vec3, v: Vec3, roughness: f32) -> f32 {
    let (x, y) = env_brdf(nc.dot(v).clamp(1e-4, 1.0), roughness);
    (0.04 * x + y).clamp(0.0, 1.0)
}

/// The coat over what lies beneath (`base`, emission included): the coat's directional albedo
/// along `v` (what it reflects of light from everywhere, so what cannot pass it) is taken off
/// the base and the coat's own reflection (`coat_color`) added, by strength `coat`. Schlick's
/// F(n·v) alone, as some viewers take off, lets a white furnace exceed 1 by 1.2% under a
/// smooth coat (the test below found it).
pub fn coated(base: Vec3, coat: f32, nc: Vec3, v: Vec3, roughness: f32, coat_color: Vec3) -> Vec3 {
    base * (1.0 - coat * clearcoat_env(nc, v, roughness)) + coat * coat_color
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The diffuse hemisphere term is the cosine-weighted integral of the environment, checked
    /// by quadrature over the sphere for normals from straight up to straight down.
    #[test]
    fn hemisphere_irradiance_is_the_cosine_weighted_integral() {
        let (sky, ground) = (Vec3::new(1.0, 0.8, 0.6), Vec3::new(0.1, 0.2, 0.05));
        for deg in [0.0f32, 30.0, 75.0, 90.0, 120.0, 180.0] {
            let n = Vec3::new(deg.to_radians().sin(), deg.to_radians().cos(), 0.0);
            let (nt, np) = (400, 800);
            let mut e = Vec3::ZERO;
            for i in 0..nt {
                let th = (i as f32 + 0.5) / nt as f32 * PI;
                for j in 0..np {
                    let ph = (j as f32 + 0.5) / np as f32 * 2.0 * PI;
                    let w = Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin());
                    let l = if w.y > 0.0 { sky } else { ground };
                    e += l * n.dot(w).max(0.0) * th.sin() * (PI / nt as f32) * (2.0 * PI / np as f32);
                }
            }
            let want = e / PI;
            let got = hemisphere(n.y, 1.0, sky, ground);
            assert!(
                (got - want).abs().max_element() < 2e-3,
                "{deg}°: {got} vs quadrature {want}"
            );
        }
    }

    /// How far the specular hemisphere blend is from the radiance a GGX lobe actually gathers
    /// from a sky (1) over a ground (0): the split-sum's prefiltered term, `∫ L D (n·l) / ∫ D (n·l)`
    /// with n = v = r, by quadrature. Exact at roughness 1 (GGX at α = 1 is the cosine lobe); at
    /// most 0.089 of sky − ground in between (worst near roughness 0.5, 30° off the horizon).
    #[test]
    fn the_specular_hemisphere_blend_tracks_the_prefiltered_ggx_lobe() {
        let prefiltered = |theta: f32, rough: f32| {
            let r = Vec3::new(theta.sin(), theta.cos(), 0.0);
            let a = rough * rough;
            let (nt, np) = (100, 200);
            let (mut num, mut den) = (0.0f64, 0.0f64);
            for i in 0..nt {
                let th = (i as f32 + 0.5) / nt as f32 * PI;
                for j in 0..np {
                    let ph = (j as f32 + 0.5) / np as f32 * 2.0 * PI;
                    let l = Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin());
                    let ndl = r.dot(l);
                    if ndl <= 0.0 {
                        continue;
                    }
                    let h = (r + l).normalize();
                    let w = (ggx_d(r.dot(h).max(0.0), a) * ndl * th.sin()) as f64;
                    num += w * if l.y > 0.0 { 1.0 } else { 0.0 };
                    den += w;
                }
            }
            (num / den) as f32
        };
        let mut worst = 0.0f32;
        for rough in [0.1f32, 0.3, 0.5, 0.7, 1.0] {
            for deg in [0.0f32, 30.0, 60.0, 80.0, 90.0, 100.0, 120.0, 150.0, 180.0] {
                let t = deg.to_radians();
                let want = prefiltered(t, rough);
                let got = hemisphere(t.cos(), rough, Vec3::ONE, Vec3::ZERO).x;
                let err = (got - want).abs();
                if rough == 1.0 {
                    assert!(err < 2e-3, "roughness 1, {deg}°: {got} vs {want}");
                }
                worst = worst.max(err);
            }
        }
        println!("worst specular hemisphere error: {worst:.4} of sky − ground");
        assert!(worst < 0.09, "{worst}");
    }

    #[test]
    fn a_hemisphere_of_one_colour_is_the_uniform_environment_and_stays_within_it() {
        let v = Vec3::new(0.3, 0.5, 0.8).normalize();
        let n = Vec3::new(0.1, 0.9, 0.2).normalize();
        let l = Vec3::new(0.4, 0.5, 0.6);
        for (c, m, r) in [
            (Vec3::ONE, 0.0, 1.0),
            (Vec3::new(0.9, 0.6, 0.3), 1.0, 0.2),
            (Vec3::splat(0.5), 0.3, 0.6),
        ] {
            let a = environment_hemisphere(n, v, c, m, r, l, l);
            let b = environment(n, v, c, m, r, l);
            assert!((a - b).abs().max_element() < 1e-6, "{a} vs {b}");
        }
        // White furnace, bounded: a white rough dielectric under sky 1 and ground 0.2 returns at
        // most the brighter half, and at least the darker.
        for deg in [0.0f32, 45.0, 90.0, 135.0, 180.0] {
            let n = Vec3::new(deg.to_radians().sin(), deg.to_radians().cos(), 0.0);
            let out = environment_hemisphere(n, n, Vec3::ONE, 0.0, 1.0, Vec3::ONE, Vec3::splat(0.2));
            assert!(
                out.max_element() <= 1.0 + 1e-6 && out.min_element() >= 0.2 - 1e-6,
                "{deg}°: {out}"
            );
        }
    }

    #[test]
    fn fresnel_at_normal_incidence_is_f0_and_one_at_grazing() {
        let f0 = Vec3::new(0.04, 0.5, 0.9);
        assert_eq!(fresnel_schlick(f0, 1.0), f0);
        assert_eq!(fresnel_schlick(f0, 0.0), Vec3::ONE);
    }

    /// ∫ D(h) (n·h) dω over the hemisphere is 1 for every roughness (GGX is normalised).
    #[test]
    fn the_ggx_lobe_is_normalised() {
        for r in [0.2f32, 0.5, 0.8, 1.0] {
            let a = r * r;
            let steps = 4000;
            let mut sum = 0.0f64;
            for i in 0..steps {
                let theta = (i as f64 + 0.5) / steps as f64 * std::f64::consts::FRAC_PI_2;
                let c = theta.cos() as f32;
                sum += ggx_d(c, a) as f64 * c as f64 * theta.sin() * (std::f64::consts::FRAC_PI_2 / steps as f64);
            }
            let total = sum * 2.0 * std::f64::consts::PI;
            assert!((total - 1.0).abs() < 0.01, "roughness {r}: {total}");
        }
    }

    /// A white furnace: a white, rough dielectric under a uniform environment reflects at most
    /// what arrives, from every view. Both the environment term (every roughness) and the
    /// punctual BRDF integrated over the hemisphere (roughness 1) are held to it. (Smoother
    /// dielectrics integrate to up to 1.12 at roughness 0.3: the specification's mix of diffuse
    /// by 1 − F(v·h) is an approximation that does not conserve energy exactly.)
    #[test]
    fn a_white_furnace_stays_at_or_below_one() {
        let n = Vec3::Z;
        for r in [0.3f32, 0.6, 1.0] {
            for ndv in [0.05f32, 0.3, 0.7, 1.0] {
                let v = Vec3::new((1.0 - ndv * ndv).sqrt(), 0.0, ndv);
                let env = environment(n, v, Vec3::ONE, 0.0, r, Vec3::ONE);
                assert!(env.max_element() <= 1.0 + 1e-6, "r {r} n·v {ndv}: {env}");
                assert!(env.min_element() > 0.9, "a white dielectric is near white: {env}");
                if r < 1.0 {
                    continue;
                }
                // ∫ f(l, v) (n·l) dω under unit radiance from every direction.
                let (nt, np) = (256, 128);
                let mut sum = Vec3::ZERO;
                for i in 0..nt {
                    let theta = (i as f32 + 0.5) / nt as f32 * std::f32::consts::FRAC_PI_2;
                    for j in 0..np {
                        let phi = (j as f32 + 0.5) / np as f32 * 2.0 * PI;
                        let l = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                        let dw = theta.sin() * (std::f32::consts::FRAC_PI_2 / nt as f32) * (2.0 * PI / np as f32);
                        sum += light(n, l, v, Vec3::ONE, 0.0, r, Vec3::ONE) * dw;
                    }
                }
                assert!(sum.max_element() <= 1.0 + 0.01, "r {r} n·v {ndv}: ∫ = {sum}");
            }
        }
    }

    #[test]
    fn metals_have_no_diffuse_and_tint_their_reflection() {
        let n = Vec3::Z;
        let gold = Vec3::new(1.0, 0.77, 0.34);
        let e = environment(n, n, gold, 1.0, 0.4, Vec3::ONE);
        // Head-on, a metal reflects a good part of its F0 (the base colour), tinted, not black.
        assert!(e.x > e.y && e.y > e.z && e.z > 0.2, "{e}");
        assert!((e / gold).min_element() > 0.7, "{e}");
        // Light from behind the surface adds nothing.
        assert_eq!(light(n, -n, n, gold, 1.0, 0.4, Vec3::ONE), Vec3::ZERO);
    }

    /// The extensions' defaults are the core model, and the core's dielectric mix is the
    /// specification's: for a dielectric, diffuse times 1 − F; for a metal, no diffuse.
    #[test]
    fn extension_defaults_are_the_core_model() {
        let n = Vec3::Z;
        let v = Vec3::new(0.3, 0.1, 0.9).normalize();
        let l = Vec3::new(-0.5, 0.2, 0.8).normalize();
        let c = Vec3::new(0.8, 0.4, 0.2);
        for m in [0.0, 1.0] {
            let core = light(n, l, v, c, m, 0.5, Vec3::ONE);
            let h = (l + v).normalize();
            let f0 = Vec3::splat(0.04).lerp(c, m);
            let f = fresnel_schlick(f0, v.dot(h));
            let a = 0.25;
            let want = ((Vec3::ONE - f) * c * (1.0 - m) / PI + f * ggx_d(n.dot(h), a) * smith_v(n.dot(l), n.dot(v), a))
                * n.dot(l);
            assert!((core - want).abs().max_element() < 1e-6, "m {m}: {core} vs {want}");
        }
        assert!((crate::prepare::materials::ior_f0(1.5) - 0.04).abs() < 1e-7);
    }

    /// IOR 1 (F0 0) or a specular weight of 0 leaves a dielectric with no specular lobe: what
    /// it returns is its Lambertian diffuse alone, under lights and environments.
    #[test]
    fn ior_one_and_zero_specular_weight_remove_the_dielectric_lobe() {
        let n = Vec3::Z;
        let v = Vec3::new(0.2, 0.0, 1.0).normalize();
        let l = Vec3::new(-0.2, 0.0, 1.0).normalize();
        let c = Vec3::new(0.5, 0.6, 0.7);
        for d in [
            Dielectric {
                f0: Vec3::splat(crate::prepare::materials::ior_f0(1.0)),
                weight: 1.0,
            },
            Dielectric {
                f0: Vec3::splat(0.04),
                weight: 0.0,
            },
        ] {
            let out = light_ext(n, l, v, c, 0.0, 0.1, &d, Vec3::ONE);
            let diffuse = c / PI * n.dot(l);
            // IOR 1 keeps Schlick's grazing term, small at these angles.
            assert!(
                (out - diffuse).abs().max_element() < 1e-3 * d.weight + 1e-7,
                "{d:?}: {out} vs {diffuse}"
            );
            let env = environment_ext(n, v, c, 0.0, 0.5, &d, Vec3::ONE);
            assert!(env.max_element() <= c.max_element() + 0.02, "{d:?}: {env}");
        }
        // A higher index reflects more head-on.
        let f = |ior: f32| {
            let d = Dielectric {
                f0: Vec3::splat(crate::prepare::materials::ior_f0(ior)),
                weight: 1.0,
            };
            light_ext(n, n, n, Vec3::ZERO, 0.0, 0.3, &d, Vec3::ONE).x
        };
        assert!(f(1.0) < f(1.5) && f(1.5) < f(2.4), "{} {} {}", f(1.0), f(1.5), f(2.4));
    }

    /// A white furnace with the coat on: a white dielectric under a clear coat of any
    /// roughness reflects at most what arrives; with strength 0 the coat changes nothing.
    #[test]
    fn a_coated_white_furnace_stays_at_or_below_one() {
        let n = Vec3::Z;
        for rc in [0.03f32, 0.3, 1.0] {
            for ndv in [0.05f32, 0.5, 1.0] {
                let v = Vec3::new((1.0 - ndv * ndv).sqrt(), 0.0, ndv);
                let base = environment(n, v, Vec3::ONE, 0.0, 0.6, Vec3::ONE);
                let out = coated(base, 1.0, n, v, rc, Vec3::splat(clearcoat_env(n, v, rc)));
                assert!(out.max_element() <= 1.0 + 1e-5, "rc {rc} n·v {ndv}: {out}");
                assert_eq!(coated(base, 0.0, n, v, rc, Vec3::ONE), base);
            }
        }
        // The coat's own lobe is a GGX lobe with Fresnel: at most F0 ≈ 0.04 of what arrives,
        // integrated over the hemisphere at normal view, for a rough coat.
        let (nt, np) = (256, 128);
        let mut sum = Vec3::ZERO;
        for i in 0..nt {
            let theta = (i as f32 + 0.5) / nt as f32 * std::f32::consts::FRAC_PI_2;
            for j in 0..np {
                let phi = (j as f32 + 0.5) / np as f32 * 2.0 * PI;
                let l = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                let dw = theta.sin() * (std::f32::consts::FRAC_PI_2 / nt as f32) * (2.0 * PI / np as f32);
                sum += clearcoat_light(n, l, n, 0.5, Vec3::ONE) * dw;
            }
        }
        let env = clearcoat_env(n, n, 0.5);
        assert!((sum.x - env).abs() < 0.01, "∫ = {sum}, split-sum {env}");
    }

    /// The split sum's white furnace: a white dielectric of any roughness under a uniform
    /// environment (irradiance = prefiltered = 1), with the BRDF table of `tessera-ibl`,
    /// returns at most 1 and at least 0.9, from every view.
    #[test]
    fn the_split_sum_white_furnace_stays_at_or_below_one() {
        let table = tessera_ibl::brdf_lut(32, 256);
        for r in [0.05f32, 0.3, 0.6, 1.0] {
            for ndv in [0.05f32, 0.3, 0.7, 1.0] {
                let x = ((ndv * 32.0 - 0.5).round() as usize).min(31);
                let y = ((r * 32.0 - 0.5).round() as usize).min(31);
                let [a, b] = table[y * 32 + x];
                let out = environment_ibl(Vec3::ONE, 0.0, &Dielectric::CORE, Vec3::ONE, Vec3::ONE, (a, b));
                assert!(
                    out.max_element() <= 1.0 + 1e-5 && out.min_element() >= 0.9,
                    "r {r} n·v {ndv}: {out}"
                );
                // A metal reflects what its lobe's albedo says, never more than arrives.
                let m = environment_ibl(Vec3::ONE, 1.0, &Dielectric::CORE, Vec3::ONE, Vec3::ONE, (a, b));
                assert!(m.max_element() <= 1.0 + 1e-5, "{m}");
            }
        }
        // Rotation: a quarter turn counter-clockwise from above takes the map's +x to world −z
        // (world −z looks up the map's +x), and the opposite turn undoes it.
        let d = environment_dir(Vec3::new(0.0, 0.0, -1.0), 90.0);
        assert!((d - Vec3::X).length() < 1e-6, "{d}");
        let back = environment_dir(environment_dir(Vec3::new(0.3, 0.4, 0.5), 37.0), -37.0);
        assert!((back - Vec3::new(0.3, 0.4, 0.5)).length() < 1e-6);
    }

    /// Toksvig leaves a unit normal's lobe alone, widens it as the averaged normal shortens and
    /// reaches the widest lobe (α² = 1) at length 0; geometric AA adds nothing on a flat surface
    /// and at most 0.2. Both are finite for any input.
    #[test]
    fn specular_aa_widens_the_lobe_only_where_normals_spread() {
        for a2 in [1e-4f32, 0.01, 0.1, 0.5] {
            assert!((toksvig_alpha2(a2, 1.0) - a2).abs() < 1e-5 * a2.max(1e-3), "{a2}");
            let mut last = a2;
            for len in [0.999f32, 0.99, 0.95, 0.8, 0.5, 0.1] {
                let w = toksvig_alpha2(a2, len);
                assert!(w >= last - 1e-6 && w <= 1.0, "{a2} {len}: {w}");
                last = w;
            }
            assert!((toksvig_alpha2(a2, 0.0) - 1.0).abs() < 1e-6);
            assert_eq!(geometric_alpha2(a2, Vec3::ZERO, Vec3::ZERO), a2);
            assert!((geometric_alpha2(a2, Vec3::splat(10.0), Vec3::ZERO) - (a2 + 0.2).min(1.0)).abs() < 1e-6);
        }
        for bad in [f32::NAN, f32::INFINITY, -1.0, 2.0] {
            assert!(toksvig_alpha2(0.1, bad).is_finite(), "{bad}");
        }
        assert!(toksvig_alpha2(0.0, 0.5).is_finite());
    }
}
