//! Tessera: normal mapping and hardware tessellation on raw Vulkan, rendered offscreen and
//! measured. This root crate owns the scene format, the three phases of drawing a scene, the
//! offscreen renderer and test harness, and the embedded SPIR-V; the CLI is behind the `cli`
//! feature.
//!
//! # Three phases
//! 1. [`Scene`] — parsed and validated, CPU only ([`scene`]).
//! 2. [`GpuScene::prepare`] — loads and derives only what the scene's effects need, uploads it
//!    and gets pipelines from the [`Renderer`]'s shared cache ([`prepare`]).
//!    [`GpuScene::prepare_async`] records the uploads into the caller's command buffer instead.
//! 3. [`GpuScene::record`] — records a frame into the caller's command buffer, inside the
//!    caller's rendering pass, allocating and creating nothing ([`record`]).
//!
//! [`Renderer::render`] is those three plus Tessera's own targets, submit and readback
//! ([`offscreen`]); [`testing`] wraps it for golden-image tests.
//!
//! # Embedding
//! An engine wraps its own device with [`tessera_vk::Context::from_external`] (its allocator is
//! shared, nothing of its own is created, its device is never waited on), prepares once and
//! records every frame:
//!
//! ```no_run
//! use std::sync::Arc;
//! use tessera::{FrameParams, GpuScene, PrepareOptions, Renderer, Scene, TargetDesc};
//! use tessera_vk::{vk, Context, ExternalContext};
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
//! let mut params = FrameParams::from_scene(&scene, 1280, 720);
//! params.slot = 1; // the engine's frame-in-flight index
//! params.proj = tessera_pipelines::gpu::projection_reversed_z(0.8, 1280.0 / 720.0, 0.05);
//! gpu.record(cmd, &params)?;
//! // After the engine's fence says the last frame is done:
//! drop(gpu);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! `examples/embed.rs` is a whole engine doing this; the README's "Embedding" section has the
//! lifetime rules.

#[cfg(feature = "testing")]
pub mod accuracy;
pub mod assets;
pub mod brdf;
pub mod offscreen;
pub mod output;
pub mod pipeline_cache;
pub mod prepare;
pub mod record;
mod renderer;
pub mod scene;
pub mod stats;
#[cfg(feature = "testing")]
pub mod testing;

pub use offscreen::{Frame, Pixels, RenderOptions, Stats};
pub use prepare::{GpuScene, PrepareOptions};
pub use record::FrameParams;
pub use renderer::Renderer;
pub use scene::Scene;
pub use tessera_pipelines::TargetDesc;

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

impl Error {
    /// Whether the user can fix this (bad input, missing packages, an unsuitable device): the CLI
    /// exits with code 2 for these and 1 for internal failures.
    pub fn is_user_error(&self) -> bool {
        use tessera_vk::Error as V;
        match self {
            Error::Scene(_) | Error::Mesh(_) | Error::NormalMap(_) | Error::Input(_) | Error::Write { .. } => true,
            Error::Vk(v) | Error::Pipelines(tessera_pipelines::Error::Vk(v)) => matches!(
                v,
                V::Loader(_)
                    | V::ValidationLayerMissing
                    | V::DeviceNotFound { .. }
                    | V::NoSuitableDevice { .. }
                    | V::MissingFeatures { .. }
                    | V::Invalid { .. }
            ),
            Error::Pipelines(p) => matches!(
                p,
                tessera_pipelines::Error::InvalidLevel { .. } | tessera_pipelines::Error::PatchTooLarge { .. }
            ),
        }
    }
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
