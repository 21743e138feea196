//! `tessera render` and `tessera view`: a scene (or a framed glTF model) to a PNG, with the
//! `--stats` JSON, through the offscreen renderer and an optional on-disk pipeline cache.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use tessera::pipeline_cache::PipelineCacheFile;
use tessera::scene::view::ViewEnvironment;
use tessera::scene::{valid_image_size, Scene, MAX_IMAGE_SIZE};
use tessera::Renderer;
use tessera::{Frame, Pixels, RenderOptions};

use crate::{context, ms_since, user, Failure};

// `tessera render SCENE -o OUT.png`.
#[derive(Args)]
pub struct RenderArgs {
    pub scene: PathBuf,
    #[arg(short, long)]
    pub output: PathBuf,
    /// Image width, 1..=8192 (alone, the height follows the scene's aspect ratio).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height, 1..=8192 (alone, the width follows the scene's aspect ratio).
    #[arg(long)]
    pub height: Option<u32>,
    /// Write GPU time, pipeline statistics and effects as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Render this many frames (timing); the image is the last.
    #[arg(long, default_value_t = 1)]
    pub frames: u32,
    /// Raise (or lower) one work budget, KEY=N: max_objects, max_instances, max_triangles,
    /// max_texels or max_patches (repeatable; over the scene's `[limits]`).
    #[arg(long = "limit", value_name = "KEY=N", value_parser = tessera::scene::Budget::parse_override)]
    pub limit: Vec<(String, u64)>,
}

// `tessera view MODEL -o OUT.png`.
#[derive(Args)]
pub struct ViewArgs {
    pub model: PathBuf,
    #[arg(short, long)]
    pub output: PathBuf,
    #[arg(long, default_value_t = 960)]
    pub width: u32,
    #[arg(long, default_value_t = 720)]
    pub height: u32,
    /// Degrees around the model's up axis; 0 looks at its front (+Z side).
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub azimuth: f64,
    /// Degrees above the horizon (−89..=89).
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub elevation: f64,
    /// Look through the model's own camera N (0-based, in the default scene's node order)
    /// instead of framing its bounds; the image keeps --width and --height.
    #[arg(long)]
    pub camera: Option<usize>,
    /// Show a debug view instead of shading: uv, tangent_normal, world_normal, tangent,
    /// bitangent or tess_level.
    #[arg(long, value_name = "VIEW", value_parser = parse_debug_view)]
    pub debug_view: Option<tessera_pipelines::gpu::DebugView>,
    /// Light PBR materials with an environment too: `procedural` (the default: a sky, ground
    /// and sun made at load), `none` (the uniform ambient only), or a Radiance .hdr file
    /// (equirectangular).
    #[arg(long, value_name = "ENV", default_value = "procedural")]
    pub environment: String,
    /// Write GPU time, pipeline statistics and effects as JSON.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Raise (or lower) one work budget, KEY=N: max_objects, max_instances, max_triangles,
    /// max_texels or max_patches (repeatable; over the scene's `[limits]`).
    #[arg(long = "limit", value_name = "KEY=N", value_parser = tessera::scene::Budget::parse_override)]
    pub limit: Vec<(String, u64)>,
}

pub fn render(a: RenderArgs) -> Result<(), Failure> {
    if a.frames == 0 {
        return Err(user("--frames 0: render at least one frame"));
    }
    let parse = Instant::now();
    let s = Scene::load_with_limits(&a.scene, &a.limit).map_err(tessera::Error::from)?;
    let parse_ms = ms_since(parse);
    let size = output_size(&s, a.width, a.height)?;
    render_to_files(&s, &a.output, size, a.stats.as_deref(), a.frames, parse_ms)
}

pub fn view(a: ViewArgs) -> Result<(), Failure> {
    for (flag, v) in [("--width", a.width), ("--height", a.height)] {
        check_size(flag, v, "")?;
    }
    if !a.azimuth.is_finite() {
        return Err(user(format!("--azimuth {}: give degrees, e.g. 30", a.azimuth)));
    }
    if !(a.elevation.is_finite() && a.elevation.abs() <= 89.0) {
        return Err(user(format!("--elevation {}: must be -89..=89 degrees", a.elevation)));
    }
    let ext = a
        .model
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("gltf" | "glb")) {
        return Err(user(format!(
            "{}: tessera view reads .gltf or .glb files; for a scene use tessera render",
            a.model.display()
        )));
    }
    let parse = Instant::now();
    let desc = tessera::scene::view::ViewDesc {
        width: a.width,
        height: a.height,
        azimuth_deg: a.azimuth,
        elevation_deg: a.elevation,
        camera: a.camera,
        limits: limits_over_default(&a.limit)?,
        debug_view: a.debug_view,
        environment: match a.environment.as_str() {
            "none" => ViewEnvironment::None,
            "procedural" => ViewEnvironment::Procedural,
            file => ViewEnvironment::File(PathBuf::from(file)),
        },
    };
    let s = Scene::view(&a.model, &desc).map_err(tessera::Error::from)?;
    let parse_ms = ms_since(parse);
    render_to_files(&s, &a.output, (None, None), a.stats.as_deref(), 1, parse_ms)
}

/// `--debug-view NAME`.
fn parse_debug_view(s: &str) -> Result<tessera_pipelines::gpu::DebugView, String> {
    use tessera_pipelines::gpu::DebugView;
    DebugView::ALL
        .iter()
        .find(|(n, _)| *n == s)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = DebugView::ALL.iter().map(|(n, _)| *n).collect();
            format!("{s:?} is not a debug view; use one of {}", names.join(", "))
        })
}

/// The default budget with `--limit` overrides applied (each was checked when parsed).
fn limits_over_default(overrides: &[(String, u64)]) -> Result<tessera::scene::Budget, Failure> {
    let mut b = tessera::scene::Budget::default();
    for (k, v) in overrides {
        b.set(k, *v).map_err(user)?;
    }
    Ok(b)
}

/// `--width`/`--height` within the scene format's limit; one of them alone keeps the scene's
/// aspect.
fn output_size(s: &Scene, width: Option<u32>, height: Option<u32>) -> Result<(Option<u32>, Option<u32>), Failure> {
    for (flag, v) in [("--width", width), ("--height", height)] {
        if let Some(v) = v {
            check_size(flag, v, ", as in the scene format")?;
        }
    }
    let aspect =
        |a: u32, from: u32, to: u32| ((a as f64 * to as f64 / from as f64).round() as u32).clamp(1, MAX_IMAGE_SIZE);
    Ok(match (width, height) {
        (Some(w), None) => (Some(w), Some(aspect(w, s.width, s.height))),
        (None, Some(h)) => (Some(aspect(h, s.height, s.width)), Some(h)),
        wh => wh,
    })
}

/// Refuses an image size outside the scene format's range.
pub(crate) fn check_size(flag: &str, v: u32, note: &str) -> Result<(), Failure> {
    if valid_image_size(v) {
        return Ok(());
    }
    Err(user(format!("{flag} {v}: must be 1..={MAX_IMAGE_SIZE} pixels{note}")))
}

/// `TESSERA_PIPELINE_CACHE`: off (the default), `on` for the user's cache folder
/// (`$XDG_CACHE_HOME/tessera`, else `~/.cache/tessera`), or a folder.
fn pipeline_cache_dir() -> Option<PathBuf> {
    cache_dir_from_env("TESSERA_PIPELINE_CACHE", "")
}

/// `TESSERA_DERIVED_CACHE`: off (the default), `on` for `derived/` in the user's cache folder,
/// or a folder: derived normal maps are kept there and read back by the next render.
pub(crate) fn derived_cache_dir() -> Option<PathBuf> {
    cache_dir_from_env("TESSERA_DERIVED_CACHE", "derived")
}

/// `TESSERA_ENV_CACHE`: on (the default: `environment/` in the user's cache folder), `off`, or
/// a folder: precomputed environments are kept there, keyed by their source's bytes.
pub(crate) fn environment_cache_dir() -> Option<PathBuf> {
    named_cache_dir("TESSERA_ENV_CACHE", "environment", true)
}

/// A cache folder named by the environment variable `var` (`on`, `off` or a folder), with
/// `sub` in the user's cache folder when it is on, and when it is unset if `default_on`.
pub(crate) fn named_cache_dir(var: &str, sub: &str, default_on: bool) -> Option<PathBuf> {
    if default_on && std::env::var_os(var).is_none() {
        return user_cache(sub);
    }
    cache_dir_from_env(var, sub)
}

/// `sub` in `$XDG_CACHE_HOME/tessera`, else `~/.cache/tessera`.
fn user_cache(sub: &str) -> Option<PathBuf> {
    Some(
        std::env::var_os("XDG_CACHE_HOME")
            .map(PathBuf::from)
            .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?
            .join("tessera")
            .join(sub),
    )
}

fn cache_dir_from_env(var: &str, sub: &str) -> Option<PathBuf> {
    let v = std::env::var(var).ok()?;
    match v.to_ascii_lowercase().as_str() {
        "" | "off" | "0" | "no" | "false" => None,
        "on" | "1" | "yes" | "true" => user_cache(sub),
        _ => Some(PathBuf::from(v)),
    }
}

/// Renders `s` and writes the PNG (and `--stats` JSON) atomically, printing what was written.
fn render_to_files(
    s: &Scene,
    output: &Path,
    (width, height): (Option<u32>, Option<u32>),
    stats: Option<&Path>,
    frames: u32,
    parse_ms: f64,
) -> Result<(), Failure> {
    let ctx = context()?;
    let cache = pipeline_cache_dir().map(|d| PipelineCacheFile::in_dir(&d, &ctx));
    let mut r = match cache.as_ref().and_then(|c| c.load()) {
        Some(data) => Renderer::with_pipeline_cache(&ctx, &data)?,
        None if cache.is_some() => Renderer::with_pipeline_cache(&ctx, &[])?,
        None => Renderer::new(&ctx)?,
    };
    let opts = RenderOptions {
        width,
        height,
        frames,
        derived_cache: derived_cache_dir(),
        environment_cache: environment_cache_dir(),
        ..RenderOptions::default()
    };
    let mut frame = r.render(s, &opts)?;
    frame.stats.phases_ms.parse = parse_ms;
    frame.stats.phases_ms.total += parse_ms;
    if let Some(c) = &cache {
        if let Ok(Some(data)) = r.pipeline_cache_data() {
            c.save(&data);
        }
    }
    drop(r);
    drop(ctx);
    write_frame(&frame, output, stats)?;
    println!(
        "wrote {} ({}x{}{})",
        output.display(),
        frame.stats.width,
        frame.stats.height,
        gpu_summary(&frame, frames)
    );
    Ok(())
}

/// Writes the frame's PNG and, when asked, its `--stats` JSON.
fn write_frame(frame: &Frame, output: &Path, stats: Option<&Path>) -> Result<(), Failure> {
    let Pixels::Srgb8(img) = &frame.pixels else {
        unreachable!("the CLI renders to sRGB")
    };
    let rgb = image::DynamicImage::ImageRgba8(img.clone()).to_rgb8();
    crate::output::write_png(output, &image::DynamicImage::ImageRgb8(rgb))?;
    if let Some(p) = stats {
        let json = serde_json::to_vec_pretty(&crate::stats_json::to_json(&frame.stats)).map_err(|e| Failure {
            user: false,
            err: e.into(),
        })?;
        crate::output::write_atomic(p, &json)?;
    }
    Ok(())
}

/// `, GPU … ms …` for the summary line (empty without timestamps).
fn gpu_summary(frame: &Frame, frames: u32) -> String {
    frame
        .stats
        .median_gpu_ms()
        .map(|m| match frames {
            // Drivers that compile shaders at first use (lavapipe) spend that in frame 1.
            1 => format!(", GPU {m:.2} ms for 1 frame, first-use shader compilation included; use --frames 10 to time"),
            _ => format!(", GPU {m:.2} ms median of {frames}"),
        })
        .unwrap_or_default()
}
