//! The offscreen test harness, public: render a scene file under the validation layer, and
//! compare images with NVIDIA FLIP against golden references (as wgpu's `tests/src/image.rs`).
//!
//! A comparison fails when the FLIP mean or the error at a percentile exceeds its
//! [`Tolerance`]. [`assert_golden`] then writes `<out>/<name>-actual.png` and
//! `<name>-difference.png` (FLIP error in magma colours) and names them. `TESSERA_BLESS=1`
//! rewrites the reference instead; a missing reference always fails.
//!
//! ```no_run
//! use tessera::testing::{assert_golden, render_scene, RenderSceneOptions, DEFAULT};
//!
//! let image = render_scene("assets/scenes/paved_ground.toml".as_ref(), &RenderSceneOptions::default())?;
//! assert_golden("paved_ground_d_shaded", &image, DEFAULT);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::{Path, PathBuf};
use std::sync::Arc;

use tessera_vk::{Context, ContextDesc, Validation};

use crate::offscreen::{Pixels, RenderOptions};
use crate::renderer::Renderer;
use crate::scene::Scene;
use crate::{Error, Result};

/// What an image may differ by: FLIP thresholds (the mean, the error at a percentile, and the
/// share of clearly wrong pixels) and, optionally, a bound on every channel of every pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    pub mean: f32,
    /// Which percentile `percentile_max` bounds, 0..=1 (0.99: the 99th).
    pub percentile: f32,
    pub percentile_max: f32,
    /// Largest fraction of pixels whose FLIP error exceeds [`BAD_PIXEL_FLIP`].
    pub max_bad_fraction: f32,
    /// If set, no channel of any pixel may differ by more than this many LSBs.
    pub max_channel_delta: Option<u8>,
}

/// A pixel with a FLIP error above this is counted as wrong.
pub const BAD_PIXEL_FLIP: f32 = 0.1;

/// FLIP limits for comparing renders that should show the same thing. Set on lavapipe
/// (Mesa 22.3.6, LLVM 15.0.6, 256-bit): at most 0.01% clearly wrong pixels (51 of a 960×540
/// image; a 40-pixel crack in a 256² image fails, see `tests/gpu/render.rs`), a mean of 0.001 and a
/// 99th percentile of 0.02.
pub const DEFAULT: Tolerance = Tolerance {
    mean: 0.001,
    percentile: 0.99,
    percentile_max: 0.02,
    max_bad_fraction: 1e-4,
    max_channel_delta: None,
};

/// The golden references, rendered on the pinned lavapipe ([`PINNED_DRIVER`]): every channel of
/// every pixel within 1 LSB, far stricter than any FLIP limit (FLIP is still reported). lavapipe
/// is deterministic (two runs give the same bytes); the 1 LSB is for builds of the CPU side that
/// vectorise its normal-map and mip arithmetic differently (measured on Mesa 22.3.6: 2 pixels of
/// paved_ground_d_shaded, 1 LSB, between a debug and a release build). On another driver the
/// suite compares at [`golden_tolerance_on`] instead.
pub const GOLDEN: Tolerance = Tolerance {
    mean: 1.0,
    percentile: 0.99,
    percentile_max: 1.0,
    max_bad_fraction: 1.0,
    max_channel_delta: Some(1),
};

/// The driver Tessera's own goldens (`tests/golden`) were blessed on, as the start of Vulkan's
/// `driverInfo`: lavapipe from Mesa 25.0.7 (Debian bookworm-backports), which `make test` and
/// `.ci/run` fetch into `target/lavapipe` (`scripts/lavapipe.sh`). Its full `driverInfo` there is
/// "Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)".
pub const PINNED_DRIVER: &str = "Mesa 25.0.7";

/// What a golden blessed on [`PINNED_DRIVER`] may differ by on another driver, in place of
/// [`GOLDEN`]: the same scene, rasterised and sampled by other code. Set from the largest
/// differences between the pinned lavapipe and Mesa 22.3.6's lavapipe (Debian 12's) over every
/// golden (docs/testing.md, "The pinned driver"). Far looser than [`GOLDEN`]: it catches a scene
/// that renders something else, not a small regression.
pub const OTHER_DRIVER: Tolerance = Tolerance {
    mean: 0.03,
    percentile: 0.99,
    percentile_max: 0.5,
    max_bad_fraction: 0.08,
    max_channel_delta: None,
};

/// Whether `driver_info` (Vulkan's `driverInfo`) is the driver the goldens were blessed on.
pub fn is_pinned_driver(driver_info: &str) -> bool {
    driver_info.starts_with(PINNED_DRIVER)
        && !driver_info[PINNED_DRIVER.len()..].starts_with(|c: char| c.is_ascii_digit())
}

/// The tolerance a golden blessed on [`PINNED_DRIVER`] is compared at on the driver whose
/// `driverInfo` is `driver_info`: `wanted` on the pinned driver. Elsewhere a per-channel bound
/// such as [`GOLDEN`]'s becomes [`OTHER_DRIVER`], and FLIP bounds are widened to it where tighter.
pub fn golden_tolerance_on(driver_info: &str, wanted: Tolerance) -> Tolerance {
    if is_pinned_driver(driver_info) {
        return wanted;
    }
    if wanted.max_channel_delta.is_some() {
        return OTHER_DRIVER;
    }
    Tolerance {
        mean: wanted.mean.max(OTHER_DRIVER.mean),
        percentile: wanted.percentile.min(OTHER_DRIVER.percentile),
        percentile_max: wanted.percentile_max.max(OTHER_DRIVER.percentile_max),
        max_bad_fraction: wanted.max_bad_fraction.max(OTHER_DRIVER.max_bad_fraction),
        max_channel_delta: None,
    }
}

/// Exact match: every byte equal.
pub const EXACT: Tolerance = Tolerance {
    mean: 0.0,
    percentile: 1.0,
    percentile_max: 0.0,
    max_bad_fraction: 0.0,
    max_channel_delta: Some(0),
};

/// What a FLIP comparison found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlipReport {
    pub mean: f32,
    /// The error at the tolerance's percentile.
    pub percentile_value: f32,
    pub p99: f32,
    pub max: f32,
    /// Pixels whose FLIP error exceeds [`BAD_PIXEL_FLIP`].
    pub bad_pixels: usize,
    /// The largest difference of any channel of any pixel, in LSBs.
    pub max_channel_delta: u8,
    /// Whether every byte is equal.
    pub identical: bool,
    /// Whether it is within the tolerance it was compared with.
    pub passed: bool,
}

fn to_flip(img: &image::RgbaImage) -> nv_flip::FlipImageRgb8 {
    let rgb: Vec<u8> = img.pixels().flat_map(|p| [p.0[0], p.0[1], p.0[2]]).collect();
    nv_flip::FlipImageRgb8::with_data(img.width(), img.height(), &rgb)
}

/// The FLIP error map of `test` against `reference` (same size) at the default viewing distance.
pub fn flip_map(reference: &image::RgbaImage, test: &image::RgbaImage) -> nv_flip::FlipImageFloat {
    nv_flip::flip(to_flip(reference), to_flip(test), nv_flip::DEFAULT_PIXELS_PER_DEGREE)
}

/// FLIP mean at a given viewing distance, in pixels per degree of visual angle.
pub fn flip_mean_at(reference: &image::RgbaImage, test: &image::RgbaImage, pixels_per_degree: f32) -> f32 {
    let map = nv_flip::flip(to_flip(reference), to_flip(test), pixels_per_degree);
    nv_flip::FlipPool::from_image(&map).mean()
}

/// `(mean, value at percentile)` of the FLIP error.
pub fn flip_stats(reference: &image::RgbaImage, test: &image::RgbaImage, percentile: f32) -> (f32, f32) {
    let mut pool = nv_flip::FlipPool::from_image(&flip_map(reference, test));
    (pool.mean(), pool.get_percentile(percentile, false))
}

fn report(map: &nv_flip::FlipImageFloat, a: &image::RgbaImage, b: &image::RgbaImage, tol: Tolerance) -> FlipReport {
    let identical = a.as_raw() == b.as_raw();
    let mut pool = nv_flip::FlipPool::from_image(map);
    let mean = pool.mean();
    let percentile_value = pool.get_percentile(tol.percentile, false);
    let p99 = pool.get_percentile(0.99, false);
    let max = pool.max_value();
    let bad_pixels = map.to_vec().iter().filter(|&&e| e > BAD_PIXEL_FLIP).count();
    let max_channel_delta = a
        .pixels()
        .zip(b.pixels())
        .flat_map(|(p, q)| (0..3).map(move |c| p.0[c].abs_diff(q.0[c])))
        .max()
        .unwrap_or(0);
    let pixels = (a.width() as usize * a.height() as usize).max(1);
    let passed = if tol.mean == 0.0 && tol.percentile_max == 0.0 {
        identical
    } else {
        mean <= tol.mean
            && percentile_value <= tol.percentile_max
            && bad_pixels as f64 <= tol.max_bad_fraction as f64 * pixels as f64
            && tol.max_channel_delta.is_none_or(|d| max_channel_delta <= d)
    };
    FlipReport {
        mean,
        percentile_value,
        p99,
        max,
        bad_pixels,
        max_channel_delta,
        identical,
        passed,
    }
}

/// Compares `actual` with `golden` under `tol`. Sizes must match.
pub fn compare(actual: &image::RgbaImage, golden: &image::RgbaImage, tol: Tolerance) -> Result<FlipReport> {
    if actual.dimensions() != golden.dimensions() {
        return Err(Error::Harness(format!(
            "image sizes differ: {:?} against {:?}",
            actual.dimensions(),
            golden.dimensions()
        )));
    }
    Ok(report(&flip_map(golden, actual), golden, actual, tol))
}

/// Writes a FLIP error map as a magma-coloured PNG (atomically).
pub fn write_difference(path: &Path, reference: &image::RgbaImage, test: &image::RgbaImage) -> Result<()> {
    let d = flip_map(reference, test);
    let rgb = d.apply_color_lut(&nv_flip::magma_lut()).to_vec();
    let img = image::RgbImage::from_raw(d.width(), d.height(), rgb)
        .ok_or_else(|| Error::Harness("FLIP map has an unexpected size".into()))?;
    crate::atomic::write_png(path, &image::DynamicImage::ImageRgb8(img))
}

/// Where `-actual`/`-difference` images go: `$CARGO_TARGET_DIR/golden`, else `target/golden`.
pub fn output_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target"))
        .join("golden")
}

/// Compares `actual` with the reference `dir/<name>.png`; `Ok` carries a one-line summary and
/// `Err` the failure with the paths of the images it wrote.
pub fn compare_golden_in(dir: &Path, name: &str, actual: &image::RgbaImage, tol: Tolerance) -> Result<String, String> {
    let reference_path = dir.join(format!("{name}.png"));
    let out_dir = output_dir();
    let write_outputs = |reference: Option<&image::RgbaImage>| -> String {
        let _ = std::fs::create_dir_all(&out_dir);
        let a = out_dir.join(format!("{name}-actual.png"));
        let rgb = image::DynamicImage::ImageRgba8(actual.clone()).to_rgb8();
        let _ = crate::atomic::write_png(&a, &image::DynamicImage::ImageRgb8(rgb));
        let mut msg = format!("actual: {}", a.display());
        if let Some(r) = reference {
            let p = out_dir.join(format!("{name}-difference.png"));
            if write_difference(&p, r, actual).is_ok() {
                msg += &format!(", difference: {}", p.display());
            }
        }
        msg
    };
    if blessing() {
        let rgb = image::DynamicImage::ImageRgba8(actual.clone()).to_rgb8();
        crate::atomic::write_png(&reference_path, &image::DynamicImage::ImageRgb8(rgb)).map_err(|e| e.to_string())?;
        BLESSED.with(|b| b.set(b.get() + 1));
        return Ok(format!("blessed {}", reference_path.display()));
    }
    let Ok(reference) = image::open(&reference_path) else {
        return Err(format!(
            "golden {} is missing; look at the render ({}) and bless it with TESSERA_BLESS=1",
            reference_path.display(),
            write_outputs(None)
        ));
    };
    let reference = reference.to_rgba8();
    if reference.dimensions() != actual.dimensions() {
        return Err(format!(
            "{name}: size {:?} differs from the golden's {:?}; {}",
            actual.dimensions(),
            reference.dimensions(),
            write_outputs(None)
        ));
    }
    let r = report(&flip_map(&reference, actual), &reference, actual, tol);
    let pct = tol.percentile * 100.0;
    let summary = format!(
        "FLIP mean {:.5} (limit {}), p{pct} {:.5} (limit {}), {} pixels over {BAD_PIXEL_FLIP} (limit {:.0}), \
         largest channel difference {} (limit {})",
        r.mean,
        tol.mean,
        r.percentile_value,
        tol.percentile_max,
        r.bad_pixels,
        (tol.max_bad_fraction as f64 * (actual.width() * actual.height()) as f64).floor(),
        r.max_channel_delta,
        tol.max_channel_delta
            .map(|d| d.to_string())
            .unwrap_or_else(|| "none".into())
    );
    if r.passed {
        Ok(format!("{name}: {summary}"))
    } else {
        Err(format!("{name}: {summary}; {}", write_outputs(Some(&reference))))
    }
}

thread_local! {
    static BLESSED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// Whether `TESSERA_BLESS=1` asks comparisons to rewrite their references.
pub fn blessing() -> bool {
    std::env::var("TESSERA_BLESS").is_ok_and(|v| v == "1")
}

/// References this thread (one test) has rewritten so far. A test that blessed must still fail:
/// [`assert_golden`] and Tessera's own harness panic with "blessed N goldens; re-run without
/// TESSERA_BLESS", so a blessing run never passes.
pub fn blessed_count() -> usize {
    BLESSED.with(|b| b.get())
}

/// Panics if this test blessed anything (see [`blessed_count`]).
pub fn fail_if_blessed() {
    let n = blessed_count();
    if n > 0 {
        panic!(
            "blessed {n} golden{}; look at them, then re-run without TESSERA_BLESS",
            if n == 1 { "" } else { "s" }
        );
    }
}

/// Compares `image` with `tests/golden/<name>.png` (under `TESSERA_GOLDEN_DIR` if set, else the
/// current folder, which is the package root under `cargo test`), panicking with the report on
/// failure, and after blessing.
pub fn assert_golden(name: &str, image: &image::RgbaImage, tol: Tolerance) {
    let dir = std::env::var_os("TESSERA_GOLDEN_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("tests/golden"));
    match compare_golden_in(&dir, name, image, tol) {
        Ok(msg) => println!("{msg}"),
        Err(msg) => panic!("{msg}"),
    }
    fail_if_blessed();
}

/// Options for [`render_scene`].
#[derive(Debug, Clone)]
pub struct RenderSceneOptions {
    pub render: RenderOptions,
    /// Run under `VK_LAYER_KHRONOS_validation` and fail on any message (leaks included).
    pub validation: bool,
}

impl Default for RenderSceneOptions {
    fn default() -> Self {
        RenderSceneOptions {
            render: RenderOptions::default(),
            validation: true,
        }
    }
}

/// Loads the scene at `path`, renders it offscreen on a fresh context (validated unless turned
/// off) and returns the sRGB image. Any validation message is an error.
pub fn render_scene(path: &Path, options: &RenderSceneOptions) -> Result<image::RgbaImage> {
    let scene = Scene::load(path)?;
    let desc = ContextDesc {
        validation: if options.validation {
            Validation::On
        } else {
            Validation::Off
        },
        ..ContextDesc::from_env()
    };
    let ctx = Arc::new(Context::new(&desc)?);
    let log = ctx.message_log();
    let mut renderer = Renderer::new(&ctx)?;
    let frame = renderer.render(&scene, &options.render);
    drop(renderer);
    drop(ctx);
    let frame = frame?;
    let problems = log.take();
    if !problems.is_empty() {
        return Err(Error::Harness(format!(
            "{}: the validation layer reported {} problem(s), first: {}",
            path.display(),
            problems.len(),
            problems[0].text
        )));
    }
    match frame.pixels {
        Pixels::Srgb8(i) => Ok(i),
        Pixels::Float(_) => Err(Error::Harness(
            "render_scene returns sRGB images; use an 8-bit RenderOptions::format".into(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pinned_driver_is_recognised_by_its_driver_info() {
        assert!(is_pinned_driver("Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)"));
        assert!(is_pinned_driver("Mesa 25.0.7"));
        assert!(!is_pinned_driver("Mesa 25.0.70"));
        assert!(!is_pinned_driver("Mesa 22.3.6 (LLVM 15.0.6)"));
        assert!(!is_pinned_driver("575.57.08"));
        assert!(!is_pinned_driver(""));
    }

    #[test]
    fn other_drivers_compare_goldens_at_the_other_driver_tolerance() {
        let pinned = "Mesa 25.0.7-2~bpo12+1 (LLVM 15.0.6)";
        assert_eq!(golden_tolerance_on(pinned, GOLDEN), GOLDEN);
        assert_eq!(golden_tolerance_on(pinned, EXACT), EXACT);
        assert_eq!(golden_tolerance_on("Mesa 22.3.6", GOLDEN), OTHER_DRIVER);
        assert_eq!(golden_tolerance_on("Mesa 22.3.6", EXACT), OTHER_DRIVER);
        let widened = golden_tolerance_on("Mesa 22.3.6", DEFAULT);
        assert_eq!(widened.mean, OTHER_DRIVER.mean);
        assert_eq!(widened.percentile_max, OTHER_DRIVER.percentile_max);
        assert_eq!(widened.max_channel_delta, None);
        // Already looser than the other-driver bounds: kept.
        let loose = Tolerance { mean: 0.5, ..DEFAULT };
        assert_eq!(golden_tolerance_on("Mesa 22.3.6", loose).mean, 0.5);
    }
}
