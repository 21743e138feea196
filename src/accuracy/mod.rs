//! Measuring what accuracy costs: frame-time statistics, honest references (supersampled and
//! downsampled), image error, the geometric error of displaced surfaces from the depth buffer
//! against the exact height field (a CPU ray cast decides coverage), and Pareto fronts with their knees. Used by
//! `tessera bench accuracy`; every function is tested without a GPU.

use glam::{Mat4, Vec2, Vec3, Vec4};

mod field;
mod mesh;
pub mod truth;

pub use field::{HeightField, Hit, Tracer};
pub use mesh::MeshTracer;

/// GPU time of one configuration over several frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
    pub frames: usize,
}

impl Timing {
    /// Spread above which a row is flagged as noisy: (max − min) / median.
    pub const NOISY_SPREAD: f64 = 0.2;

    /// Median, min and max of `ms`; `None` when empty or not finite.
    pub fn from_frames(ms: &[f64]) -> Option<Timing> {
        if ms.is_empty() || ms.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut v = ms.to_vec();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        };
        Some(Timing {
            median_ms: median,
            min_ms: v[0],
            max_ms: v[n - 1],
            frames: n,
        })
    }

    pub fn spread(&self) -> f64 {
        (self.max_ms - self.min_ms) / self.median_ms.max(f64::MIN_POSITIVE)
    }

    pub fn noisy(&self) -> bool {
        self.spread() > Self::NOISY_SPREAD
    }
}

fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear light to an sRGB byte, rounded to nearest.
pub fn linear_to_srgb(l: f32) -> u8 {
    let c = if l <= 0.003_130_8 {
        l * 12.92
    } else {
        1.055 * l.powf(1.0 / 2.4) - 0.055
    };
    (c * 255.0).round().clamp(0.0, 255.0) as u8
}

/// Box-filters an sRGB image down by `factor` in linear light (how a supersampled reference
/// is brought to the measured size).
pub fn downsample(img: &image::RgbaImage, factor: u32) -> image::RgbaImage {
    let f = factor.max(1);
    let n = (f * f) as f32;
    image::RgbaImage::from_fn(img.width() / f, img.height() / f, |x, y| {
        let mut s = [0.0f32; 3];
        for dy in 0..f {
            for dx in 0..f {
                let p = img.get_pixel(f * x + dx, f * y + dy);
                for (acc, &c) in s.iter_mut().zip(&p.0[..3]) {
                    *acc += srgb_to_linear(c) / n;
                }
            }
        }
        image::Rgba([linear_to_srgb(s[0]), linear_to_srgb(s[1]), linear_to_srgb(s[2]), 255])
    })
}

/// The mean of two sRGB images in linear light (two halves of one supersampled image).
pub fn average(a: &image::RgbaImage, b: &image::RgbaImage) -> image::RgbaImage {
    image::RgbaImage::from_fn(a.width(), a.height(), |x, y| {
        let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
        let c = |i: usize| linear_to_srgb(0.5 * (srgb_to_linear(p.0[i]) + srgb_to_linear(q.0[i])));
        image::Rgba([c(0), c(1), c(2), 255])
    })
}

/// FLIP mean of `test` against `reference`.
pub fn flip_mean(reference: &image::RgbaImage, test: &image::RgbaImage) -> f64 {
    let map = crate::testing::flip_map(reference, test).to_vec();
    map.iter().map(|&v| v as f64).sum::<f64>() / map.len().max(1) as f64
}

/// Which of `(error, ms)` points are Pareto-optimal: no other point is at least as good in both
/// and better in one.
pub fn pareto(points: &[(f64, f64)]) -> Vec<bool> {
    points
        .iter()
        .map(|&(e, t)| !points.iter().any(|&(e2, t2)| e2 <= e && t2 <= t && (e2 < e || t2 < t)))
        .collect()
}

/// The knee of the Pareto front: the front point farthest from the straight line between the
/// front's cheapest and most accurate ends, in log10–log10 space (where the plots draw it).
/// `None` with fewer than three front points.
pub fn knee(points: &[(f64, f64)], front: &[bool]) -> Option<usize> {
    let lg = |v: f64| v.max(1e-9).log10();
    let mut f: Vec<usize> = (0..points.len()).filter(|&i| front[i]).collect();
    if f.len() < 3 {
        return None;
    }
    f.sort_by(|&a, &b| points[a].1.total_cmp(&points[b].1));
    let p = |i: usize| Vec2::new(lg(points[i].1) as f32, lg(points[i].0) as f32);
    let (a, b) = (p(f[0]), p(f[f.len() - 1]));
    let d = (b - a).normalize_or_zero();
    f[1..f.len() - 1]
        .iter()
        .map(|&i| (i, (p(i) - a).perp_dot(d).abs()))
        .max_by(|x, y| x.1.total_cmp(&y.1))
        .map(|x| x.0)
}

/// How far the rendered surface lies from the exact one, per pixel, in world units: the
/// rendered point (unprojected from the depth buffer) measured along the displacement direction
/// (the grid's normal) to the exact surface at the same place. The CPU ray cast decides
/// coverage: pixels where only one of the two has a surface are counted, not measured. (The
/// distance along the ray would blow up at grazing angles, where a millimetre of height moves the
/// hit by metres.)
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GeometricError {
    /// Pixels where both the render and the exact surface have a hit.
    pub pixels: usize,
    /// Pixels where only one of them does (silhouette and coverage differences).
    pub mismatched: usize,
    pub rms: f64,
    pub p99: f64,
    pub max: f64,
}

/// Compares a depth buffer (`[0, 1]`, far = `far_depth`, rows from the top) rendered with
/// `view_proj` (a y-up projection drawn through a y-flipped viewport, as Tessera does) with the
/// exact surface.
pub fn geometric_error(
    depth: &[f32],
    width: u32,
    height: u32,
    view_proj: Mat4,
    far_depth: f32,
    field: &HeightField<'_>,
) -> GeometricError {
    let inv = view_proj.inverse();
    let unproject = |x: f32, y: f32, z: f32| {
        let p = inv * Vec4::new(x, y, z, 1.0);
        p.truncate() / p.w
    };
    let to_object = field.model.inverse();
    let up_scale = field.model.transform_vector3(Vec3::Y).length();
    let half = field.size * 0.5;
    let mut errs = Vec::new();
    let mut mismatched = 0;
    let tracer = Tracer::new(field);
    for py in 0..height {
        for px in 0..width {
            let nx = (px as f32 + 0.5) / width as f32 * 2.0 - 1.0;
            let ny = 1.0 - (py as f32 + 0.5) / height as f32 * 2.0;
            let near = unproject(nx, ny, 0.0);
            let dir = (unproject(nx, ny, 1.0) - near).normalize();
            let d = depth[(py * width + px) as usize];
            let gpu = (d != far_depth).then(|| to_object.transform_point3(unproject(nx, ny, d)));
            let cpu = tracer.raycast(near, dir);
            match (gpu, cpu) {
                (Some(q), Some(_)) if q.x.abs() <= half.x && q.z.abs() <= half.y => {
                    errs.push(((q.y - field.height_at(q.x, q.z)).abs() * up_scale) as f64);
                }
                (None, None) => {}
                _ => mismatched += 1,
            }
        }
    }
    let n = errs.len();
    if n == 0 {
        return GeometricError {
            mismatched,
            ..Default::default()
        };
    }
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt();
    errs.sort_by(f64::total_cmp);
    GeometricError {
        pixels: n,
        mismatched,
        rms,
        p99: errs[((n as f64 * 0.99) as usize).min(n - 1)],
        max: errs[n - 1],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera_normalmap::HeightMap;

    #[test]
    fn timing_statistics_and_the_noise_flag() {
        let t = Timing::from_frames(&[10.0, 12.0, 11.0, 10.5]).unwrap();
        assert_eq!((t.median_ms, t.min_ms, t.max_ms, t.frames), (10.75, 10.0, 12.0, 4));
        assert!(!t.noisy());
        assert!(Timing::from_frames(&[10.0, 13.0, 10.0]).unwrap().noisy());
        assert!(Timing::from_frames(&[]).is_none());
        assert!(Timing::from_frames(&[1.0, f64::NAN]).is_none());
    }

    #[test]
    fn identical_images_have_zero_flip_and_downsampling_averages_light() {
        let img = image::RgbaImage::from_fn(32, 32, |x, y| image::Rgba([(x * 8) as u8, (y * 8) as u8, 90, 255]));
        assert_eq!(flip_mean(&img, &img), 0.0);
        // Black and white pixels average to linear 0.5, which is sRGB 188, not 128.
        let checker = image::RgbaImage::from_fn(2, 2, |x, y| {
            let v = if (x + y) % 2 == 0 { 255 } else { 0 };
            image::Rgba([v, v, v, 255])
        });
        assert_eq!(downsample(&checker, 2).get_pixel(0, 0).0, [188, 188, 188, 255]);
    }

    #[test]
    fn pareto_front_and_knee() {
        // (error, ms): an L-shaped front with its corner at index 2; index 4 is dominated.
        let pts = [
            (1.0, 1.0),
            (0.5, 1.2),
            (0.1, 1.5),
            (0.09, 10.0),
            (0.5, 5.0),
            (0.08, 100.0),
        ];
        let front = pareto(&pts);
        assert_eq!(front, vec![true, true, true, true, false, true]);
        assert_eq!(knee(&pts, &front), Some(2));
        assert_eq!(knee(&pts[..2], &front[..2]), None);
    }

    #[test]
    fn the_ray_cast_finds_a_flat_and_a_stepped_surface() {
        let flat = HeightMap::from_fn(4, 4, |_, _| 0.5);
        let f = HeightField {
            map: &flat,
            size: Vec2::splat(2.0),
            uv_repeat: Vec2::ONE,
            scale: 0.2,
            midlevel: 0.0,
            model: Mat4::IDENTITY,
        };
        // Straight down from y = 1 onto y = 0.1.
        let t = f.raycast(Vec3::new(0.3, 1.0, -0.2), -Vec3::Y).unwrap();
        assert!((t - 0.9).abs() < 1e-4, "{t}");
        // A 45° ray: t = √2 · 0.9.
        let d = Vec3::new(1.0, -1.0, 0.0).normalize();
        let t = f.raycast(Vec3::new(-0.5, 1.0, 0.0), d).unwrap();
        assert!((t - 0.9 * 2f32.sqrt()).abs() < 1e-3, "{t}");
        // Outside the grid: no hit.
        assert!(f.raycast(Vec3::new(5.0, 1.0, 0.0), -Vec3::Y).is_none());
        // The model matrix moves it.
        let moved = HeightField {
            model: Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0)),
            ..f
        };
        let t = moved.raycast(Vec3::new(0.0, 3.0, 0.0), -Vec3::Y).unwrap();
        assert!((t - 1.9).abs() < 1e-4, "{t}");
    }

    #[test]
    fn a_shifted_depth_buffer_gives_the_shift_as_rms() {
        // An orthographic camera straight down onto a flat field at y = 0.1: every pixel's
        // ray is vertical, so moving the rendered surface by 0.05 gives exactly 0.05.
        let flat = HeightMap::from_fn(8, 8, |_, _| 0.5);
        let f = HeightField {
            map: &flat,
            size: Vec2::splat(4.0),
            uv_repeat: Vec2::ONE,
            scale: 0.2,
            midlevel: 0.0,
            model: Mat4::IDENTITY,
        };
        let view = glam::camera::rh::view::look_at_mat4(Vec3::new(0.0, 2.0, 0.0), Vec3::ZERO, -Vec3::Z);
        let proj = tessera_pipelines::gpu::projection_orthographic(2.0, 1.0, 0.5, 3.5);
        let vp = proj * view;
        let (w, h) = (16u32, 16u32);
        // The eye is at y = 2, near 0.5, far 3.5: depth of y is (2 − y − 0.5) / 3.
        let surface = |y: f32| (2.0 - y - 0.5) / 3.0;
        let exact: Vec<f32> = vec![surface(0.1); (w * h) as usize];
        let e = geometric_error(&exact, w, h, vp, 1.0, &f);
        assert_eq!((e.pixels, e.mismatched), (256, 0));
        assert!(e.rms < 1e-4, "{e:?}");
        let shifted: Vec<f32> = vec![surface(0.15); (w * h) as usize];
        let e = geometric_error(&shifted, w, h, vp, 1.0, &f);
        assert!((e.rms - 0.05).abs() < 1e-4 && (e.max - 0.05).abs() < 1e-4, "{e:?}");
        // A background pixel where the surface is: a mismatch, not an error.
        let mut holed = exact.clone();
        holed[0] = 1.0;
        assert_eq!(geometric_error(&holed, w, h, vp, 1.0, &f).mismatched, 1);
    }
}
