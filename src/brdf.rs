//! The glTF 2.0 metallic-roughness BRDF on the CPU: the same formulas as `shaders/brdf.glsl`,
//! so that tests can hold the shader to the specification's Appendix B (Schlick Fresnel, GGX,
//! height-correlated Smith) and to energy conservation.

use glam::Vec3;

use std::f32::consts::PI;

/// Schlick's Fresnel at `v·h`.
pub fn fresnel_schlick(f0: Vec3, vdh: f32) -> Vec3 {
    f0 + (Vec3::ONE - f0) * (1.0 - vdh.clamp(0.0, 1.0)).powi(5)
}

/// GGX distribution, `a = roughness²`.
pub fn ggx_d(ndh: f32, a: f32) -> f32 {
    let a2 = a * a;
    let f = ndh * ndh * (a2 - 1.0) + 1.0;
    a2 / (PI * f * f)
}

/// Height-correlated Smith visibility `V = G / (4 |n·l| |n·v|)`.
pub fn smith_v(ndl: f32, ndv: f32, a: f32) -> f32 {
    let a2 = a * a;
    let gl = ndv * (ndl * ndl * (1.0 - a2) + a2).sqrt();
    let gv = ndl * (ndv * ndv * (1.0 - a2) + a2).sqrt();
    let s = gl + gv;
    if s > 0.0 {
        0.5 / s
    } else {
        0.0
    }
}

/// The BRDF times `n·l` for one light of irradiance `e` (what `gltf_brdf_light` returns).
pub fn light(n: Vec3, l: Vec3, v: Vec3, c: Vec3, metallic: f32, roughness: f32, e: Vec3) -> Vec3 {
    let ndl = n.dot(l);
    if ndl <= 0.0 {
        return Vec3::ZERO;
    }
    let ndv = n.dot(v).max(1e-4);
    let h = (l + v).try_normalize().unwrap_or(n);
    let a = roughness * roughness;
    let f0 = Vec3::splat(0.04).lerp(c, metallic);
    let f = fresnel_schlick(f0, v.dot(h));
    let c_diff = c.lerp(Vec3::ZERO, metallic);
    let diffuse = (Vec3::ONE - f) * c_diff / PI;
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

/// Outgoing radiance under a uniform environment `l_env` (what `gltf_brdf_environment` returns).
pub fn environment(n: Vec3, v: Vec3, c: Vec3, metallic: f32, roughness: f32, l_env: Vec3) -> Vec3 {
    let ndv = n.dot(v).clamp(1e-4, 1.0);
    let f0 = Vec3::splat(0.04).lerp(c, metallic);
    let (x, y) = env_brdf(ndv, roughness);
    let spec = (f0 * x + Vec3::splat(y)).clamp(Vec3::ZERO, Vec3::ONE);
    let c_diff = c.lerp(Vec3::ZERO, metallic);
    (c_diff * (Vec3::ONE - spec) + spec) * l_env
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
    let ndv = n.dot(v).clamp(1e-4, 1.0);
    let f0 = Vec3::splat(0.04).lerp(c, metallic);
    let (x, y) = env_brdf(ndv, roughness);
    let spec = (f0 * x + Vec3::splat(y)).clamp(Vec3::ZERO, Vec3::ONE);
    let c_diff = c.lerp(Vec3::ZERO, metallic);
    let r = 2.0 * n.dot(v) * n - v;
    c_diff * (Vec3::ONE - spec) * hemisphere(n.y, 1.0, sky, ground) + spec * hemisphere(r.y, roughness, sky, ground)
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
}
