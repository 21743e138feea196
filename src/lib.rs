//! Tessera: normal mapping and hardware tessellation on raw Vulkan, rendered offscreen and
//! measured. This root crate owns the scene format, the renderer that ties the other crates
//! together, the CLI and the embedded SPIR-V.
//!
//! ```no_run
//! use std::sync::Arc;
//! use tessera::{render::{RenderOptions, Renderer}, scene::Scene};
//! use tessera_vk::{Context, ContextDesc};
//!
//! let scene = Scene::load(std::path::Path::new("assets/scenes/paved_ground.toml"))?;
//! let ctx = Arc::new(Context::new(&ContextDesc::from_env())?);
//! let mut renderer = Renderer::new(&ctx)?;
//! let frame = renderer.render(&scene, &RenderOptions::default())?;
//! println!("{} draw calls, {:?} ms", frame.stats.draw_calls, frame.stats.median_gpu_ms());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod assets;
pub mod output;
pub mod render;
pub mod scene;
pub mod stats;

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
