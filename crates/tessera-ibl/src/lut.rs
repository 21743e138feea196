//! The split-sum BRDF table: `∫ f (n·l) dω = F0 · A + F90 · B` for Tessera's GGX lobe, by
//! importance sampling, per (n·v, roughness).

use glam::Vec3;
use rayon::prelude::*;

use crate::sampling::{hammersley, importance_sample_ggx, smith_v};

/// `(A, B)` at `n·v` and roughness, from `samples` GGX samples.
pub fn integrate(ndv: f32, roughness: f32, samples: u32) -> (f32, f32) {
    let ndv = ndv.clamp(1e-4, 1.0);
    let v = Vec3::new((1.0 - ndv * ndv).sqrt(), 0.0, ndv);
    let a = (roughness * roughness).max(1e-4);
    let (mut sa, mut sb) = (0.0f64, 0.0f64);
    for i in 0..samples {
        let h = importance_sample_ggx(hammersley(i, samples), a, Vec3::Z);
        let vdh = v.dot(h);
        let l = 2.0 * vdh * h - v;
        let (ndl, ndh) = (l.z, h.z);
        if ndl <= 0.0 || vdh <= 0.0 {
            continue;
        }
        // pdf(l) = D (n·h) / (4 v·h): the weight f (n·l) / pdf with F factored out.
        let g = smith_v(ndl, ndv, a) * 4.0 * ndl * vdh / ndh;
        let fc = (1.0 - vdh).powi(5);
        sa += ((1.0 - fc) * g) as f64;
        sb += (fc * g) as f64;
    }
    ((sa / samples as f64) as f32, (sb / samples as f64) as f32)
}

/// The `size × size` table, n·v along x and roughness along y at texel centres.
pub fn brdf_lut(size: u32, samples: u32) -> Vec<[f32; 2]> {
    (0..size * size)
        .into_par_iter()
        .map(|i| {
            let (x, y) = (i % size, i / size);
            let (a, b) = integrate((x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32, samples);
            [a, b]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table against quadrature of the same BRDF over the hemisphere (F0 = 1 gives A + B,
    /// F0 = 0 gives B; 1600² steps, which a lobe of roughness 0.2 at grazing view needs): within
    /// 0.01 (0.0042 seen); A + B ≤ 1. Karis's analytic fit (the uniform-ambient
    /// path, `tessera::brdf::env_brdf`) is printed for comparison: it is up to 0.28 off at
    /// grazing, rough corners, fitted as it was to a different visibility term.
    #[test]
    fn the_table_matches_quadrature_and_conserves_energy() {
        let karis = |ndv: f32, r: f32| {
            let c0 = [-1.0, -0.0275, -0.572, 0.022];
            let c1 = [1.0, 0.0425, 1.04, -0.04];
            let q: [f32; 4] = std::array::from_fn(|i| r * c0[i] + c1[i]);
            let a004 = (q[0] * q[0]).min((-9.28 * ndv).exp2()) * q[0] + q[1];
            (-1.04 * a004 + q[2], 1.04 * a004 + q[3])
        };
        let quad = |ndv: f32, r: f32| {
            let a = r * r;
            let v = Vec3::new((1.0 - ndv * ndv).sqrt(), 0.0, ndv);
            let (nt, np) = (1600, 1600);
            let (mut ab, mut b) = (0.0f64, 0.0f64);
            for i in 0..nt {
                let th = (i as f32 + 0.5) / nt as f32 * std::f32::consts::FRAC_PI_2;
                for j in 0..np {
                    let ph = (j as f32 + 0.5) / np as f32 * 2.0 * std::f32::consts::PI;
                    let l = Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                    let h = (l + v).normalize();
                    let dw =
                        th.sin() * (std::f32::consts::FRAC_PI_2 / nt as f32) * (2.0 * std::f32::consts::PI / np as f32);
                    let f = crate::sampling::ggx_d(h.z, a) * smith_v(l.z, ndv, a) * l.z * dw;
                    ab += f as f64;
                    b += (f * (1.0 - v.dot(h).clamp(0.0, 1.0)).powi(5)) as f64;
                }
            }
            ((ab - b) as f32, b as f32)
        };
        let (mut worst, mut worst_fit) = (0.0f32, 0.0f32);
        for ndv in [0.1f32, 0.3, 0.5, 0.8, 1.0] {
            for r in [0.2f32, 0.4, 0.7, 1.0] {
                let (a, b) = integrate(ndv, r, 4096);
                assert!(a >= 0.0 && b >= 0.0 && a + b <= 1.0 + 1e-3, "{ndv} {r}: {a} + {b}");
                let (qa, qb) = quad(ndv, r);
                worst = worst.max((a - qa).abs()).max((b - qb).abs());
                let (ka, kb) = karis(ndv, r);
                worst_fit = worst_fit.max((a - ka).abs()).max((b - kb).abs());
            }
        }
        println!("table vs quadrature: worst {worst:.4}; Karis's fit vs the table: worst {worst_fit:.3}");
        assert!(worst < 0.01, "{worst}");
        // A mirror head-on reflects F0 exactly: A → 1, B → 0.
        let (a, b) = integrate(1.0, 0.01, 256);
        assert!((a - 1.0).abs() < 0.01 && b < 0.01, "{a} {b}");
    }
}
