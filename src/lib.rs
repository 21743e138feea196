//! Tessera: normal mapping and hardware tessellation on raw Vulkan, rendered offscreen and
//! measured. This root crate owns the scene format, the three phases of drawing a scene, the
//! offscreen renderer and test harness, and the embedded SPIR-V. The `tessera` command line is
//! its own crate (`crates/tessera-cli`).
//!
//! # Three phases
//! 1. [`scene::Scene`] — parsed and validated, CPU only ([`scene`]: the scene format's types).
//! 2. [`GpuScene::prepare`] — loads and derives only what the scene's effects need, uploads it
//!    and gets pipelines from the [`Renderer`]'s shared cache.
//!    [`GpuScene::prepare_async`] records the uploads into the caller's command buffer instead.
//! 3. [`GpuScene::record`] — records a frame into the caller's command buffer, inside the
//!    caller's rendering pass, allocating and creating nothing.
//!
//! [`Renderer::render`] is those three plus Tessera's own targets, submit and readback
//! ([`OffscreenTarget`]); [`testing`] wraps it for golden-image tests.
//!
//! # Embedding
//! An engine wraps its own device with [`tessera_vk::Context::from_external`] (its allocator is
//! shared, nothing of its own is created, its device is never waited on), prepares once and
//! records every frame:
//!
//! ```no_run
//! use std::sync::Arc;
//! use tessera::{vk, Context, ExternalContext, FrameParams, GpuScene, PrepareOptions, Renderer, TargetDesc};
//! use tessera::scene::Scene;
//!
//! # fn engine() -> (ExternalContext, vk::CommandBuffer) { unimplemented!() }
//! let (external, cmd) = engine(); // the engine's instance, device, queue, allocator, command buffer
//! let ctx = Arc::new(Context::from_external(external)?);
//! let renderer = Renderer::new(&ctx)?;
//! let scene = Scene::load(std::path::Path::new("assets/scenes/paved_ground.toml"))?;
//! let target = TargetDesc {
//!     samples: vk::SampleCountFlags::TYPE_4,
//!     depth_compare: vk::CompareOp::GREATER, // reversed-Z
//!     ..TargetDesc::new(vk::Format::B8G8R8A8_SRGB, vk::Format::D32_SFLOAT_S8_UINT)
//! };
//! let mut gpu = GpuScene::prepare(&renderer, &scene, &target, &PrepareOptions::default())?;
//! // Every frame, inside the engine's own vkCmdBeginRendering … vkCmdEndRendering:
//! let camera = scene.camera; // or the engine's own, moved every frame
//! let mut params = FrameParams::from_camera(&scene, &camera, 1280, 720);
//! params.slot = 1; // the engine's frame-in-flight index
//! params.proj = camera.projection_reversed_z(1280.0 / 720.0);
//! gpu.record(cmd, &params)?;
//! // After the engine's fence says the last frame is done:
//! drop(gpu);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Everything an engine needs is re-exported here, so `tessera` is its one dependency.
//! `examples/embed/main.rs` is a whole engine doing this; `docs/embedding.md` has the lifetime rules.

#[cfg(feature = "testing")]
pub mod accuracy;
pub mod assets;
mod atomic;
pub mod brdf;
mod offscreen;
pub mod pipeline_cache;
mod prepare;
mod record;
mod renderer;
pub mod scene;
#[cfg(feature = "testing")]
pub mod testing;

pub use offscreen::{all_finite, Depth, Frame, OffscreenTarget, Phases, Pixels, RenderOptions, Stats};
#[doc(hidden)]
pub use prepare::TestKnobs;
pub use prepare::{required_features, GpuScene, ObjectEffects, PhaseTimes, PrepareOptions, PreparedStats};
pub use record::{map_viewport, FrameParams};
pub use renderer::Renderer;
// What an engine meets on the way, so that it needs no other Tessera crate.
pub use tessera_pipelines::draw::DrawCounts;
pub use tessera_pipelines::gpu::{projection, projection_reversed_z, Light};
pub use tessera_pipelines::{viewport, TargetDesc};
pub use tessera_vk::{
    ash, debug_callback, gpu_allocator, vk, Context, ContextDesc, Counters, EnabledFeatures, ExternalContext, Message,
    MessageLog, Severity, Uploads, Validation,
};

/// Every compiled shader variant, embedded at build time by `build.rs`.
pub mod shaders {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

/// Errors from rendering and the tools around it.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Scene(#[from] scene::SceneError),
    #[error(transparent)]
    Vk(#[from] tessera_vk::Error),
    #[error(transparent)]
    Pipelines(#[from] tessera_pipelines::Error),
    #[error(transparent)]
    Mesh(#[from] tessera_mesh::Error),
    #[error(transparent)]
    NormalMap(#[from] tessera_normalmap::Error),
    #[error(transparent)]
    Subdivide(#[from] tessera_subdivide::Error),
    /// The scene needs device features the context was not created with.
    #[error(
        "{}: this scene needs the device feature(s) {}, which the device was not created with; \
         enable them (an engine declares them in ExternalContext::enabled) or pick another device",
        scene.display(),
        missing.join(", ")
    )]
    MissingFeatures {
        scene: std::path::PathBuf,
        /// Vulkan feature names (`tessellationShader`, `fillModeNonSolid`).
        missing: Vec<&'static str>,
    },
    /// [`FrameParams::slot`] at or past the frames in flight the scene was prepared with.
    #[error(
        "FrameParams::slot {slot} is out of range: the scene was prepared with {frames_in_flight} frames in flight"
    )]
    SlotOutOfRange { slot: u32, frames_in_flight: u32 },
    /// [`GpuScene::set_transform`] on an object index the scene does not draw.
    #[error("set_transform: the scene has no drawn object {object} (it has {parts} parts)")]
    UnknownObject { object: usize, parts: usize },
    /// An MSAA sample count the device's framebuffers do not support.
    #[error(
        "render.samples = {samples}: {device} supports {} sample(s) per pixel; use one of those",
        supported.iter().map(u32::to_string).collect::<Vec<_>>().join(", ")
    )]
    UnsupportedSamples {
        samples: u32,
        device: String,
        supported: Vec<u32>,
    },
    /// A render size of 0 or past the device's largest image.
    #[error("--width/--height {width}x{height}: must be 1..={max} on this device")]
    ImageSize { width: u32, height: u32, max: u32 },
    /// Bad input that is not a scene key: a flag, a size, an embedded image.
    #[error("{0}")]
    Input(String),
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Milliseconds since `t`.
pub(crate) fn ms_since(t: std::time::Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
