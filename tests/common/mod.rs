//! Shared test support: validated contexts, scene rendering, and the golden-image harness.
//!
//! Golden comparison follows wgpu's `tests/src/image.rs`: NVIDIA FLIP computes a per-pixel
//! perceptual error; a test fails when the mean or a high percentile exceeds its tolerance. On
//! failure `target/golden/<name>-actual.png` and `<name>-difference.png` (FLIP error, magma
//! colours) are written and their paths printed. `TESSERA_BLESS=1` rewrites the references; a
//! missing reference always fails.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::Arc;

use tessera::offscreen::{Frame, Pixels, RenderOptions, Renderer};
use tessera::scene::Scene;
use tessera_vk::{Context, ContextDesc, MessageLog, Validation};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared/assets/<rel>`, or `None` with a printed notice when absent. With
/// `TESSERA_REQUIRE_SHARED=1` (set by `.ci/run`) absence is a failure instead.
pub fn shared_asset(rel: &str) -> Option<PathBuf> {
    let root = std::env::var_os("TESSERA_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join("../shared"));
    let p = root.join("assets").join(rel);
    if p.exists() {
        return Some(p);
    }
    if std::env::var("TESSERA_REQUIRE_SHARED").is_ok_and(|v| v == "1") {
        panic!("TESSERA_REQUIRE_SHARED=1 but {} is missing", p.display());
    }
    eprintln!(
        "skipping: shared asset {} is absent (set TESSERA_SHARED to its folder)",
        p.display()
    );
    None
}

/// A renderer on a fresh context with the validation layer on.
pub struct Gpu {
    pub renderer: Renderer,
    log: Arc<MessageLog>,
}

impl Gpu {
    pub fn new() -> Gpu {
        let _ = env_logger::builder().is_test(true).try_init();
        let desc = ContextDesc {
            validation: Validation::On,
            ..ContextDesc::from_env()
        };
        let ctx =
            Arc::new(Context::new(&desc).expect("a Vulkan 1.3 device with the validation layer (run `make setup`)"));
        let log = ctx.message_log();
        let renderer = Renderer::new(&ctx).expect("renderer");
        Gpu { renderer, log }
    }

    pub fn render(&mut self, scene: &Scene, opts: &RenderOptions) -> Frame {
        self.renderer
            .render(scene, opts)
            .unwrap_or_else(|e| panic!("render of {}: {e}", scene.file.display()))
    }

    pub fn render_file(&mut self, rel: &str) -> Frame {
        let scene = load(rel);
        self.render(&scene, &RenderOptions::default())
    }

    /// Tears everything down and fails on any validation warning or error, leaks included.
    pub fn finish(self) {
        let Gpu { renderer, log } = self;
        drop(renderer);
        let problems = log.take();
        assert!(
            problems.is_empty(),
            "validation layer reported {} problem(s):\n{}",
            problems.len(),
            problems
                .iter()
                .map(|m| format!("- {}", m.text))
                .collect::<Vec<_>>()
                .join("\n")
        );
    }
}

pub fn load(rel: &str) -> Scene {
    let p = repo().join(rel);
    Scene::load(&p).unwrap_or_else(|e| panic!("{e}"))
}

pub fn parse(text: &str) -> Scene {
    Scene::parse(&repo().join("assets/scenes/inline.toml"), text).unwrap_or_else(|e| panic!("{e}"))
}

/// Labels of every pipeline a frame drew with.
pub fn pipelines_used(frame: &Frame) -> Vec<String> {
    let mut v: Vec<String> = frame.stats.objects.iter().flat_map(|o| o.pipelines.clone()).collect();
    v.sort();
    v.dedup();
    v
}

pub fn srgb(frame: &Frame) -> &image::RgbaImage {
    match &frame.pixels {
        Pixels::Srgb8(i) => i,
        Pixels::Float(_) => panic!("expected an sRGB render"),
    }
}

/// FLIP thresholds: the mean error and the error at a percentile of pixels.
#[derive(Debug, Clone, Copy)]
pub struct Tolerance {
    pub mean: f32,
    pub percentile: f32,
    pub percentile_max: f32,
}

/// Set on lavapipe (Mesa 22.3.6, LLVM 15.0.6, 256-bit): its renders are deterministic, so the
/// slack only absorbs harmless rounding between builds. Other drivers filter textures and
/// rasterise edges differently and need their own references.
pub const DEFAULT: Tolerance = Tolerance {
    mean: 0.005,
    percentile: 0.99,
    percentile_max: 0.05,
};

/// Exact match.
pub const EXACT: Tolerance = Tolerance {
    mean: 0.0,
    percentile: 1.0,
    percentile_max: 0.0,
};

fn to_flip(img: &image::RgbaImage) -> nv_flip::FlipImageRgb8 {
    let rgb: Vec<u8> = img.pixels().flat_map(|p| [p.0[0], p.0[1], p.0[2]]).collect();
    nv_flip::FlipImageRgb8::with_data(img.width(), img.height(), &rgb)
}

/// FLIP error map and its pool of `reference` against `test` (same size).
pub fn flip(reference: &image::RgbaImage, test: &image::RgbaImage) -> (nv_flip::FlipImageFloat, nv_flip::FlipPool) {
    let map = nv_flip::flip(to_flip(reference), to_flip(test), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    let pool = nv_flip::FlipPool::from_image(&map);
    (map, pool)
}

/// FLIP mean at a given viewing distance, in pixels per degree of visual angle.
pub fn flip_mean_at(reference: &image::RgbaImage, test: &image::RgbaImage, pixels_per_degree: f32) -> f32 {
    let map = nv_flip::flip(to_flip(reference), to_flip(test), pixels_per_degree);
    nv_flip::FlipPool::from_image(&map).mean()
}

/// `(mean, value at percentile)` of the FLIP error.
pub fn flip_stats(reference: &image::RgbaImage, test: &image::RgbaImage, percentile: f32) -> (f32, f32) {
    let (_, mut pool) = flip(reference, test);
    (pool.mean(), pool.get_percentile(percentile, false))
}

/// Compares `actual` with `images` reference `dir/<name>.png`.
pub fn compare_in(dir: &Path, name: &str, actual: &image::RgbaImage, tol: Tolerance) -> Result<String, String> {
    let reference_path = dir.join(format!("{name}.png"));
    let out_dir = repo().join("target/golden");
    let write_outputs = |diff: Option<&nv_flip::FlipImageFloat>| -> String {
        let _ = std::fs::create_dir_all(&out_dir);
        let a = out_dir.join(format!("{name}-actual.png"));
        let _ = image::DynamicImage::ImageRgba8(actual.clone()).to_rgb8().save(&a);
        let mut msg = format!("actual: {}", a.display());
        if let Some(d) = diff {
            let p = out_dir.join(format!("{name}-difference.png"));
            let rgb = d.apply_color_lut(&nv_flip::magma_lut()).to_vec();
            if let Some(img) = image::RgbImage::from_raw(d.width(), d.height(), rgb) {
                let _ = img.save(&p);
            }
            msg += &format!(", difference: {}", p.display());
        }
        msg
    };
    if std::env::var("TESSERA_BLESS").is_ok_and(|v| v == "1") {
        let rgb = image::DynamicImage::ImageRgba8(actual.clone()).to_rgb8();
        tessera::output::write_png(&reference_path, &image::DynamicImage::ImageRgb8(rgb)).map_err(|e| e.to_string())?;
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
    let (map, mut pool) = flip(&reference, actual);
    let mean = pool.mean();
    let pct = pool.get_percentile(tol.percentile, false);
    let identical = reference.as_raw() == actual.as_raw();
    let ok = if tol.mean == 0.0 && tol.percentile_max == 0.0 {
        identical
    } else {
        mean <= tol.mean && pct <= tol.percentile_max
    };
    if ok {
        Ok(format!(
            "{name}: FLIP mean {mean:.5}, p{} {pct:.5}",
            tol.percentile * 100.0
        ))
    } else {
        Err(format!(
            "{name}: FLIP mean {mean:.5} (limit {}), p{} {pct:.5} (limit {}); {}",
            tol.mean,
            tol.percentile * 100.0,
            tol.percentile_max,
            write_outputs(Some(&map))
        ))
    }
}

/// Compares `actual` with `tests/golden/<name>.png`, panicking with the report on failure.
pub fn golden(name: &str, actual: &image::RgbaImage, tol: Tolerance) {
    match compare_in(&repo().join("tests/golden"), name, actual, tol) {
        Ok(msg) => println!("{msg}"),
        Err(msg) => panic!("{msg}"),
    }
}
