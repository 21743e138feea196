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

// Tooling for tests, benches and the CLI (the `testing` feature): the CPU reference renderer,
// the built-in test assets, the CPU BRDF and the golden harness. An engine builds without it.
#[cfg(feature = "testing")]
pub mod accuracy;
#[cfg(feature = "testing")]
pub mod assets;
mod atomic;
#[cfg(feature = "testing")]
pub mod brdf;
mod error;
mod offscreen;
pub mod pipeline_cache;
mod prepare;
mod record;
mod renderer;
pub mod scene;
mod shared;
#[cfg(feature = "testing")]
pub mod testing;

pub use atomic::write_atomic;
pub use error::{Error, Result};
pub use offscreen::{all_finite, Depth, Frame, FrameCost, OffscreenTarget, Pixels, RenderOptions, Stats};
#[cfg(feature = "testing")]
pub use prepare::TestKnobs;
pub use prepare::{required_features, GpuScene, PrepareOptions, PreparedStats};
pub use record::{map_viewport, FrameParams};
pub use renderer::Renderer;
// What an engine meets on the way, so that it needs no other Tessera crate.
pub use tessera_pipelines::gpu::{projection, projection_reversed_z, Light};
pub use tessera_pipelines::TargetDesc;
pub use tessera_vk::{
    ash, debug_callback, gpu_allocator, vk, ColorFormat, Context, ContextDesc, EnabledFeatures, ExternalContext,
    Message, MessageLog, Severity, Uploads, Validation,
};

pub mod stats {
    //! What Tessera measures, one type per question, each holding its parts: [`PreparedStats`]
    //! (what a preparation made and what it cost: its [`PhaseTimes`], [`EnvironmentStats`]),
    //! [`DrawCounts`] (what one [`crate::GpuScene::record`] drew), [`FrameCost`] (what one frame drawn into
    //! an [`crate::OffscreenTarget`] cost: its draws, GPU time, [`PipelineStatistics`]), [`Stats`] (a whole
    //! [`crate::Renderer::render`]: the preparation, the frames, the [`Phases`], each part's
    //! [`ObjectEffects`]) and [`Counters`] (what a context has created, allocated and submitted).
    //! The three questions' types are also at the crate's root.

    pub use crate::offscreen::{FrameCost, Phases, Stats};
    pub use crate::prepare::{EnvironmentStats, ObjectEffects, PhaseTimes, PreparedStats};
    pub use tessera_pipelines::draw::DrawCounts;
    pub use tessera_vk::{Counters, PipelineStatistics};
}

/// Every compiled shader variant, embedded at build time by `build.rs`.
pub mod shaders {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

/// Milliseconds since `t`.
pub(crate) fn ms_since(t: std::time::Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
