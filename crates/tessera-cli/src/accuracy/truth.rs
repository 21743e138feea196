//! Each sweep's ground truth: the CPU reference (`tessera::accuracy::truth`) of the surface the
//! sweep's settings approximate, rendered twice with independent jitter (so its own noise can be
//! measured), averaged, and cached on disk by content.

use std::path::PathBuf;
use std::time::Instant;

use tessera::accuracy::truth::{self, TruthDesc};
use tessera::accuracy::{self as acc};
use tessera::scene::Scene;

use crate::{user, Failure};

/// How a sweep's reference was made, for the report.
#[derive(Debug, Clone)]
pub struct ReferenceInfo {
    pub sweep: String,
    /// One line: what the reference is.
    pub how: String,
    /// Seconds spent making it in this run (0 when read from the cache).
    pub seconds: f64,
    pub cached: bool,
    /// FLIP mean between the two independent halves: the noise of one half against the other.
    pub noise: Option<f64>,
}

/// Rays per pixel side of each half: 8 × 8 (64 rays, 128 in all), 3 × 3 in `--quick` (18 in
/// all, to keep it within a minute). At 640×360, 16 rays are within FLIP 0.005 of 64 on the paved ground (0.0040), the
/// quad (0.0049) and the torus (0.0021), not on the terrains (0.0063, 0.0072): they need about
/// 36 (the error falls as 1/√rays), and get 128.
pub fn rays_per_side(quick: bool) -> u32 {
    if quick {
        3
    } else {
        8
    }
}

/// `TESSERA_TRUTH_CACHE`: on (the default: `truth/` in the user's cache folder), `off`, or a
/// folder.
fn cache_dir() -> Option<PathBuf> {
    crate::render::named_cache_dir("TESSERA_TRUTH_CACHE", "truth", true)
}

/// The truth of `scene` at `w × h`, or `None` (with the reason logged) where the tracer does not
/// model the scene.
pub fn reference(
    sweep: &str,
    scene: &Scene,
    w: u32,
    h: u32,
    quick: bool,
    bars: &indicatif::MultiProgress,
) -> Result<Option<(image::RgbaImage, ReferenceInfo)>, Failure> {
    if let Err(e) = truth::supported(scene) {
        log::warn!("{sweep}: no traced reference ({e}); the GPU reference is used");
        return Ok(None);
    }
    let n = rays_per_side(quick);
    let desc = |seed| TruthDesc {
        width: w,
        height: h,
        rays_per_side: n,
        seed,
    };
    let started = Instant::now();
    let mut cached = true;
    let mut halves = Vec::new();
    for seed in [0, 1] {
        let d = desc(seed);
        let key = truth::content_key(scene, &d).map_err(|e| user(format!("{sweep}: reading the scene's maps: {e}")))?;
        let file = cache_dir().map(|c| c.join(format!("{key:016x}.png")));
        if let Some(img) = file.as_ref().and_then(|f| image::open(f).ok()).map(|i| i.to_rgba8()) {
            if img.dimensions() == (w, h) {
                halves.push(img);
                continue;
            }
        }
        cached = false;
        let bar = bars.add(indicatif::ProgressBar::new(h as u64));
        bar.set_style(
            indicatif::ProgressStyle::with_template("{prefix:>22} {bar:30} {pos}/{len} rows {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_prefix(format!("truth {sweep} {}/2", seed + 1));
        let img = truth::render(scene, &d, &|| bar.inc(1)).map_err(|e| user(format!("{sweep}: {e}")))?;
        bar.finish_and_clear();
        bars.remove(&bar);
        if let Some(f) = &file {
            store(f, &img);
        }
        halves.push(img);
    }
    let noise = acc::flip_mean(&halves[0], &halves[1]);
    let image = acc::average(&halves[0], &halves[1]);
    let rays = 2 * n * n;
    let info = ReferenceInfo {
        sweep: sweep.to_string(),
        how: format!(
            "CPU ray tracing of the exact surface ({}), {rays} stratified rays a pixel (two independent halves of {})",
            truth::describe(scene),
            n * n
        ),
        seconds: if cached { 0.0 } else { started.elapsed().as_secs_f64() },
        cached,
        noise: Some(noise),
    };
    Ok(Some((image, info)))
}

/// Writes a cache entry; a cache that cannot be written is only logged.
fn store(file: &std::path::Path, img: &image::RgbaImage) {
    let mut png = Vec::new();
    let written = image::DynamicImage::ImageRgba8(img.clone())
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| e.to_string())
        .and_then(|_| {
            std::fs::create_dir_all(file.parent().unwrap_or(std::path::Path::new(".")))
                .map_err(|e| e.to_string())
                .and_then(|_| crate::output::write_atomic(file, &png).map_err(|e| e.to_string()))
        });
    if let Err(e) = written {
        log::warn!("{}: the reference was not cached: {e}", file.display());
    }
}
