//! Cube maps in Vulkan's face order and orientation (+X, −X, +Y, −Y, +Z, −Z), and the GGX
//! prefilter: each level's texels integrate the radiance under the lobe of its roughness
//! (n = v = r, as the split sum assumes), by importance sampling with samples read from a
//! box-filtered source chain at the mip their solid angle covers (Křivánek and Colbert 2008,
//! "Real-time Shading with Filtered Importance Sampling"), so a bright sun does not sparkle.

use std::f32::consts::PI;

use glam::Vec3;
use rayon::prelude::*;

use crate::equirect::Equirect;
use crate::sampling::{ggx_d, hammersley, importance_sample_ggx};

pub const FACES: usize = 6;

/// Levels of RGBA texels, each 6 faces of `(size >> i)²` texels, face after face, row-major
/// (rows along t).
#[derive(Debug, Clone, PartialEq)]
pub struct Cube {
    pub size: u32,
    pub levels: Vec<Vec<[f32; 4]>>,
}

/// The direction through face `f` at face coordinates `s, t` ∈ [0, 1].
pub fn face_dir(f: usize, s: f32, t: f32) -> Vec3 {
    let (a, b) = (2.0 * s - 1.0, 2.0 * t - 1.0);
    let d = match f {
        0 => Vec3::new(1.0, -b, -a),
        1 => Vec3::new(-1.0, -b, a),
        2 => Vec3::new(a, 1.0, b),
        3 => Vec3::new(a, -1.0, -b),
        4 => Vec3::new(a, -b, 1.0),
        _ => Vec3::new(-a, -b, -1.0),
    };
    d.normalize()
}

/// The face and face coordinates `d` passes through (inverse of [`face_dir`]).
pub fn dir_to_face(d: Vec3) -> (usize, f32, f32) {
    let ad = d.abs();
    let (f, sc, tc, ma) = if ad.x >= ad.y && ad.x >= ad.z {
        if d.x > 0.0 {
            (0, -d.z, -d.y, ad.x)
        } else {
            (1, d.z, -d.y, ad.x)
        }
    } else if ad.y >= ad.z {
        if d.y > 0.0 {
            (2, d.x, d.z, ad.y)
        } else {
            (3, d.x, -d.z, ad.y)
        }
    } else if d.z > 0.0 {
        (4, d.x, -d.y, ad.z)
    } else {
        (5, -d.x, -d.y, ad.z)
    };
    let ma = ma.max(1e-30);
    (f, 0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0))
}

fn face_texels(size: u32) -> usize {
    (size * size) as usize
}

impl Cube {
    /// Bilinear radiance along `d` at level `level` (clamped at face edges).
    pub fn sample_level(&self, d: Vec3, level: usize) -> Vec3 {
        let level = level.min(self.levels.len() - 1);
        let n = (self.size >> level).max(1);
        let (f, s, t) = dir_to_face(d);
        let texels = &self.levels[level][f * face_texels(n)..(f + 1) * face_texels(n)];
        let fx = (s * n as f32 - 0.5).clamp(0.0, n as f32 - 1.0);
        let fy = (t * n as f32 - 0.5).clamp(0.0, n as f32 - 1.0);
        let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(n - 1), (y0 + 1).min(n - 1));
        let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
        let at = |x: u32, y: u32| Vec3::from_slice(&texels[(y * n + x) as usize][..3]);
        let a = at(x0, y0).lerp(at(x1, y0), tx);
        let b = at(x0, y1).lerp(at(x1, y1), tx);
        a.lerp(b, ty)
    }

    /// Trilinear: between the two levels around the fractional `lod`.
    pub fn sample(&self, d: Vec3, lod: f32) -> Vec3 {
        let lod = lod.clamp(0.0, (self.levels.len() - 1) as f32);
        let l0 = lod.floor() as usize;
        let t = lod - l0 as f32;
        if t == 0.0 {
            return self.sample_level(d, l0);
        }
        self.sample_level(d, l0).lerp(self.sample_level(d, l0 + 1), t)
    }

    /// `src` resampled onto a cube of `size` with a 2×2 box mip chain down to 1×1.
    pub fn from_equirect(src: &Equirect, size: u32) -> Cube {
        let level0: Vec<[f32; 4]> = (0..FACES * face_texels(size))
            .into_par_iter()
            .map(|i| {
                let (f, j) = (i / face_texels(size), i % face_texels(size));
                let (x, y) = (j as u32 % size, j as u32 / size);
                // 2×2 samples per texel, so a source finer than the cube is averaged.
                let mut c = Vec3::ZERO;
                for (ox, oy) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                    c += src.sample(face_dir(
                        f,
                        (x as f32 + ox) / size as f32,
                        (y as f32 + oy) / size as f32,
                    ));
                }
                (c * 0.25).extend(1.0).to_array()
            })
            .collect();
        let mut levels = vec![level0];
        let mut n = size;
        while n > 1 {
            let m = n / 2;
            let prev = levels.last().expect("level 0");
            let next = (0..FACES * face_texels(m))
                .map(|i| {
                    let (f, j) = (i / face_texels(m), i % face_texels(m));
                    let (x, y) = (j as u32 % m, j as u32 / m);
                    let at = |dx: u32, dy: u32| {
                        Vec3::from_slice(&prev[f * face_texels(n) + ((2 * y + dy) * n + 2 * x + dx) as usize][..3])
                    };
                    ((at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1)) * 0.25)
                        .extend(1.0)
                        .to_array()
                })
                .collect();
            levels.push(next);
            n = m;
        }
        Cube { size, levels }
    }

    /// The prefiltered cube: `levels` levels from `size`, roughness `i / (levels − 1)` at
    /// level `i` (level 0 is the radiance itself), `samples` GGX samples per texel.
    pub fn prefiltered(src: &Equirect, size: u32, levels: u32, samples: u32) -> Cube {
        let source = Cube::from_equirect(src, 2 * size);
        let levels = levels.clamp(1, 32 - size.leading_zeros());
        let texel_angle = 4.0 * PI / (FACES as f32 * (2 * size * 2 * size) as f32);
        let out = (0..levels)
            .map(|i| {
                let n = (size >> i).max(1);
                let r = if levels > 1 {
                    i as f32 / (levels - 1) as f32
                } else {
                    0.0
                };
                let lobe = Lobe::new(r, level_samples(samples, i), texel_angle);
                (0..FACES * face_texels(n))
                    .into_par_iter()
                    .map(|k| {
                        let (f, j) = (k / face_texels(n), k % face_texels(n));
                        let (x, y) = (j as u32 % n, j as u32 / n);
                        let d = face_dir(f, (x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32);
                        if i == 0 {
                            return source.sample_level(d, 1).extend(1.0).to_array();
                        }
                        lobe.gather(&source, d).extend(1.0).to_array()
                    })
                    .collect()
            })
            .collect();
        Cube { size, levels: out }
    }
}

/// Samples per texel at level `i`: `samples` at level 1, doubling per level (a quarter of the
/// texels) up to 4096. Fewer samples read coarser source mips, and a coarse texel that
/// straddles a bright horizon leaks sky into a lobe that sees only ground: with 512 samples at
/// roughness 1 a ground-facing texel read 17% too bright (`prefiltered_levels_match_brute_force_integration`).
fn level_samples(samples: u32, i: u32) -> u32 {
    (samples << (i.saturating_sub(1)).min(8)).min(4096).max(samples)
}

/// One level's GGX samples about +z, computed once for every texel: the reflected direction
/// (n = v = z), its n·l weight and the source mip its solid angle covers.
struct Lobe {
    samples: Vec<(Vec3, f32, f32)>,
}

impl Lobe {
    fn new(r: f32, samples: u32, texel_angle: f32) -> Lobe {
        let a = (r * r).max(1e-4);
        let samples = (0..samples)
            .filter_map(|s| {
                let h = importance_sample_ggx(hammersley(s, samples), a, Vec3::Z);
                let l = 2.0 * h.z * h - Vec3::Z;
                if l.z <= 0.0 {
                    return None;
                }
                // pdf(l) = D (n·h) / (4 v·h) = D / 4 with n = v; each sample stands for
                // 1/(N pdf) sr, read at the mip whose texels cover about that.
                let pdf = ggx_d(h.z, a) * 0.25;
                let omega = 1.0 / (samples as f32 * pdf.max(1e-8));
                let lod = (0.5 * (omega / texel_angle).log2() + 1.0).max(0.0);
                Some((l, l.z, lod))
            })
            .collect();
        Lobe { samples }
    }

    /// The radiance under the lobe about `n`, weighted by n·l.
    fn gather(&self, source: &Cube, n: Vec3) -> Vec3 {
        let up = if n.z.abs() < 0.999 { Vec3::Z } else { Vec3::X };
        let tx = up.cross(n).normalize();
        let ty = n.cross(tx);
        let (mut sum, mut w) = (Vec3::ZERO, 0.0f32);
        for &(l, ndl, lod) in &self.samples {
            sum += source.sample(tx * l.x + ty * l.y + n * l.z, lod) * ndl;
            w += ndl;
        }
        if w > 0.0 {
            sum / w
        } else {
            source.sample_level(n, 0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::equirect::uv_to_dir;

    #[test]
    fn faces_and_directions_are_inverse() {
        for f in 0..FACES {
            for (s, t) in [(0.5, 0.5), (0.1, 0.9), (0.7, 0.2)] {
                let (g, s2, t2) = dir_to_face(face_dir(f, s, t));
                assert_eq!(g, f);
                assert!((s2 - s).abs() < 1e-5 && (t2 - t).abs() < 1e-5, "{f} {s} {t}");
            }
        }
        assert_eq!(dir_to_face(Vec3::Z).0, 4);
    }

    /// Under a uniform environment every level of the prefiltered cube is that radiance.
    #[test]
    fn a_uniform_environment_prefilters_to_itself() {
        let c = Cube::prefiltered(&Equirect::uniform(Vec3::splat(0.8), 64), 16, 5, 64);
        for l in &c.levels {
            for t in l {
                assert!((t[0] - 0.8).abs() < 1e-4 && (t[2] - 0.8).abs() < 1e-4, "{t:?}");
            }
        }
    }

    /// The prefiltered levels against brute-force integration of the GGX lobe over every texel
    /// of the source map (n = v = r), for a sky with a sun, at several directions and
    /// roughnesses (256 samples at level 1, as the default settings; 4×4 texels at the coarsest
    /// level, as the default's): within 5% of the result plus 0.03 (the sky is about 1, the
    /// sun 60). What is left is the coarse levels' bilinear lookup between texel centres 20°
    /// apart, and horizon leakage in the coarse source mips.
    #[test]
    fn prefiltered_levels_match_brute_force_integration() {
        let src = Equirect::procedural(256);
        let c = Cube::prefiltered(&src, 64, 5, 256);
        let brute = |n: Vec3, r: f32| {
            let a = r * r;
            let (mut sum, mut w) = (Vec3::ZERO, 0.0f64);
            for y in 0..src.height {
                let dw = src.texel_solid_angle(y);
                for x in 0..src.width {
                    let l = uv_to_dir(
                        (x as f32 + 0.5) / src.width as f32,
                        (y as f32 + 0.5) / src.height as f32,
                    );
                    let ndl = n.dot(l);
                    if ndl <= 0.0 {
                        continue;
                    }
                    let h = (n + l).normalize();
                    // The lobe in l: D(h) (n·h) / (4 v·h) (n·l) dω, with v = n.
                    let k = ggx_d(n.dot(h), a) * 0.25 * ndl * dw;
                    sum += src.texels[(y * src.width + x) as usize] * k;
                    w += k as f64;
                }
            }
            sum / w as f32
        };
        let mut worst = 0.0f32;
        for level in 2..5 {
            let r = level as f32 / 4.0;
            for n in [
                Vec3::Y,
                Vec3::new(0.4, 0.3, -0.6).normalize(),
                Vec3::new(-0.7, 0.1, 0.2).normalize(),
                -Vec3::Y,
            ] {
                let got = c.sample_level(n, level);
                let want = brute(n, r);
                let err = (got - want).abs().max_element();
                worst = worst.max(err);
                assert!(
                    (got - want).abs().max_element() <= 0.05 * want.max_element() + 0.03,
                    "r {r} n {n}: {got} vs {want}"
                );
            }
        }
        println!("prefilter vs brute force: worst absolute {worst:.4}");
    }
}
