//! Shared test support: validated contexts, scene rendering, and the golden-image harness.
//!
//! Golden comparison follows wgpu's `tests/src/image.rs`: NVIDIA FLIP computes a per-pixel
//! perceptual error; a test fails when the mean or a high percentile exceeds its tolerance. On
//! failure `target/golden/<name>-actual.png` and `<name>-difference.png` (FLIP error, magma
//! colours) are written and their paths printed. `TESSERA_BLESS=1` rewrites the references; a
//! missing reference always fails.
#![allow(dead_code)]

pub mod gltf_build;
pub mod holes;
pub mod soak;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use tessera::scene::Scene;
use tessera::Renderer;
use tessera::{Frame, Pixels, RenderOptions};
use tessera_vk::{Context, ContextDesc, MessageLog, Validation};

/// The repository root (the workspace's, also from `crates/tessera-cli`'s tests).
pub fn repo() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .ancestors()
        .find(|p| p.join("Cargo.lock").is_file())
        .unwrap_or(manifest)
        .to_path_buf()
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
    ctx: std::sync::Weak<Context>,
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
        Gpu {
            renderer,
            log,
            ctx: Arc::downgrade(&ctx),
        }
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
        let Gpu { renderer, log, ctx } = self;
        drop(renderer);
        // Without this, a leaked Arc<Context> would mean no vkDestroyDevice and no leak report.
        assert!(
            ctx.upgrade().is_none(),
            "the Context outlived the test: something still holds an Arc<Context>"
        );
        tessera::testing::fail_if_blessed();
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

// The golden harness is Tessera's public one (`tessera::testing`); these names keep the tests short.
#[allow(unused_imports)]
pub use tessera::testing::{flip_mean_at, flip_stats, Tolerance, DEFAULT, EXACT, GOLDEN};

/// Compares `actual` with `images` reference `dir/<name>.png`.
pub fn compare_in(dir: &Path, name: &str, actual: &image::RgbaImage, tol: Tolerance) -> Result<String, String> {
    tessera::testing::compare_golden_in(dir, name, actual, tol)
}

/// The device's driver as `(driverName, driverInfo)`, probed once per process on a context
/// without validation.
pub fn driver() -> &'static (String, String) {
    static DRIVER: std::sync::OnceLock<(String, String)> = std::sync::OnceLock::new();
    DRIVER.get_or_init(|| {
        let desc = ContextDesc {
            validation: Validation::Off,
            ..ContextDesc::from_env()
        };
        let ctx = Context::new(&desc).unwrap_or_else(|e| panic!("no Vulkan device: {e}"));
        let c = ctx.caps();
        (c.driver_name.clone(), c.driver_info.clone())
    })
}

/// The tolerance a golden in `tests/golden` is compared at on this process's driver: `wanted` on
/// the pinned lavapipe they were blessed on ([`tessera::testing::PINNED_DRIVER`]), else
/// [`tessera::testing::OTHER_DRIVER`], with one notice per process written past the test
/// harness's capture. `TESSERA_REQUIRE_PINNED_DRIVER=1` (`.ci/run`) makes another driver a failure.
pub fn golden_tolerance(wanted: Tolerance) -> Tolerance {
    static NOTICE: std::sync::Once = std::sync::Once::new();
    let (name, info) = driver();
    if !tessera::testing::is_pinned_driver(info) {
        if std::env::var("TESSERA_REQUIRE_PINNED_DRIVER").is_ok_and(|v| v == "1") {
            panic!(
                "TESSERA_REQUIRE_PINNED_DRIVER=1 but the device's driver is {name} {info}, not {}; \
                 run `sh scripts/lavapipe.sh` and the suite through `make test`",
                tessera::testing::PINNED_DRIVER
            );
        }
        if tessera::testing::blessing() {
            panic!(
                "TESSERA_BLESS=1 on {name} {info}: the goldens are blessed on the pinned lavapipe \
                 ({}) only; bless through `make bless`",
                tessera::testing::PINNED_DRIVER
            );
        }
        NOTICE.call_once(|| {
            use std::io::Write;
            let o = tessera::testing::OTHER_DRIVER;
            let _ = writeln!(
                std::io::stderr(),
                "goldens: on {name} {info}, not the pinned lavapipe ({}) they were blessed on: \
                 compared at FLIP mean <= {}, p99 <= {}, <= {}% of pixels over 0.1 instead of 1 LSB",
                tessera::testing::PINNED_DRIVER,
                o.mean,
                o.percentile_max,
                o.max_bad_fraction * 100.0
            );
        });
    }
    tessera::testing::golden_tolerance_on(info, wanted)
}

/// Compares `actual` with `tests/golden/<name>.png` at [`golden_tolerance`] of `tol`, panicking
/// with the report on failure.
pub fn golden(name: &str, actual: &image::RgbaImage, tol: Tolerance) {
    let tol = golden_tolerance(tol);
    match compare_in(&repo().join("tests/golden"), name, actual, tol) {
        Ok(msg) => println!("{msg}"),
        Err(msg) => panic!("{msg}"),
    }
}
