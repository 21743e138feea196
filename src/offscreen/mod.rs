//! The offscreen renderer (what the CLI and the tests use): prepare once, then for each frame
//! record into Tessera's own command buffer and targets, submit, wait, and read the image back.
//! Here: what a render takes and gives; `target` draws one frame, `render` is the loop.

mod render;
mod target;

pub use target::{FrameCost, OffscreenTarget};

use tessera_pipelines::levels;
use tessera_vk::{ColorFormat, PipelineStatistics};

#[cfg(feature = "testing")]
use crate::prepare::TestKnobs;
use crate::prepare::{ObjectEffects, PreparedStats};

/// Per-render options.
#[derive(Debug, Clone)]
pub struct RenderOptions {
    /// Overrides the scene's size.
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub format: ColorFormat,
    /// Frames to render (GPU time is reported for each; the image is the last one). The scene
    /// is prepared once and recorded this many times.
    pub frames: u32,
    /// Upper bound on tessellation-evaluation invocations in one draw.
    pub max_evaluations_per_draw: u64,
    /// See `PrepareOptions::testing`: for positive-control tests only (the `testing` feature).
    #[cfg(feature = "testing")]
    pub testing: TestKnobs,
    /// Overrides the scene's `[render] samples` (MSAA).
    pub samples: Option<u32>,
    /// See [`crate::PrepareOptions::derived_cache`].
    pub derived_cache: Option<std::path::PathBuf>,
    /// See [`crate::PrepareOptions::environment_cache`].
    pub environment_cache: Option<std::path::PathBuf>,
    /// Also read the last frame's depth back into [`Frame::depth`] (single-sampled renders
    /// only: with MSAA the render fails).
    pub read_depth: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: None,
            height: None,
            format: ColorFormat::Rgba8Srgb,
            frames: 1,
            max_evaluations_per_draw: levels::MAX_EVALUATIONS_PER_DRAW,
            #[cfg(feature = "testing")]
            testing: TestKnobs::default(),
            samples: None,
            derived_cache: None,
            environment_cache: None,
            read_depth: false,
        }
    }
}

/// A frame's depth buffer (`RenderOptions::read_depth`).
#[derive(Debug, Clone)]
pub struct Depth {
    /// `D32_SFLOAT` values, rows from the top of the image.
    pub values: Vec<f32>,
    /// What an empty pixel holds (1, or 0 on a reversed-Z target).
    pub far: f32,
}

/// The rendered pixels.
#[derive(Debug, Clone)]
pub enum Pixels {
    /// sRGB-encoded 8-bit RGBA.
    Srgb8(image::RgbaImage),
    /// Linear floats exactly as the shader wrote them.
    Float(image::Rgba32FImage),
}

impl Pixels {
    /// The 8-bit image, if this is one.
    pub fn as_srgb8(&self) -> Option<&image::RgbaImage> {
        match self {
            Pixels::Srgb8(i) => Some(i),
            Pixels::Float(_) => None,
        }
    }
}

/// Wall-clock time of the phases of a render that are not preparation, in milliseconds
/// (`--stats` `phases_ms`, with [`crate::prepare::PhaseTimes`] for the preparation phases).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Phases {
    /// Reading and validating the scene file (filled in by whoever parsed it).
    pub parse: f64,
    /// CPU time recording every frame's commands.
    pub record: f64,
    /// GPU time of every frame (timestamps), summed.
    pub gpu: f64,
    /// Reading the image back.
    pub readback: f64,
    /// The whole render call, plus `parse`.
    pub total: f64,
}

/// What a render did and measured.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    pub width: u32,
    pub height: u32,
    pub device: String,
    pub driver: String,
    pub frames: u32,
    /// GPU time of each frame, from timestamps around its compute passes and rendering pass.
    pub gpu_ms: Vec<f64>,
    /// Of each frame's `gpu_ms`: its compute passes (compute subdivision; about 0 where no
    /// object subdivides).
    pub gpu_compute_ms: Vec<f64>,
    /// CPU time spent preparing the scene (loading, generating, uploading, building pipelines).
    pub prepare_ms: f64,
    /// What preparation made (bytes, textures, pipelines, warnings) and where its time went.
    pub prepared: PreparedStats,
    pub phases_ms: Phases,
    pub pipeline_statistics: Option<PipelineStatistics>,
    pub objects: Vec<ObjectEffects>,
    pub draw_calls: u32,
    pub patches: u64,
    /// Triangles the CPU mirror of the tessellator predicts for fixed-level objects with every
    /// patch visible (`None` if any object is adaptive).
    pub expected_tessellated_triangles: Option<u64>,
    pub static_triangles: u64,
    /// Leaves of each subdivided object after the last frame (empty where nothing subdivides).
    pub subdivision_leaves: Vec<u32>,
}

impl Stats {
    /// The median of `gpu_ms`.
    pub fn median_gpu_ms(&self) -> Option<f64> {
        let mut v = self.gpu_ms.clone();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(if v.len() % 2 == 1 {
            v[v.len() / 2]
        } else {
            0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
        })
    }
}

/// A finished render.
pub struct Frame {
    pub pixels: Pixels,
    pub stats: Stats,
    /// The last frame's depth, when [`RenderOptions::read_depth`] asked for it.
    pub depth: Option<Depth>,
}

/// Every pixel of a float render is finite.
pub fn all_finite(img: &image::Rgba32FImage) -> bool {
    img.pixels().all(|p| p.0.iter().all(|c| c.is_finite()))
}
