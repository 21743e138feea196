//! `tessera show`: a window onto a scene or a glTF model, on the same prepare/record path an
//! engine uses. Orbit, pan, zoom and fly; turn every knob live in an egui overlay and watch
//! GPU time, triangles and patches change; compare two settings side by side; edit the scene
//! file and see it reload. `--script` replays a run (keys, drags, knobs, screenshots), which is
//! how the tests drive it under Xvfb.
//!
//! The data flow is the library's: [`knobs::SceneDoc`] (the TOML) → [`tessera::scene::Scene`]
//! → [`tessera::GpuScene::prepare_async`] once → [`tessera::GpuScene::record`] every frame into
//! the swapchain image ([`frame`], [`swapchain`]); the overlay ([`overlay`]) is a second pass.
//! A knob that only changes uniforms ([`knobs::classify`]) never prepares again.

use std::path::PathBuf;

pub mod camera;
pub mod frame;
pub mod knobs;
pub mod overlay;
pub mod reload;
pub mod script;
pub mod shot;
pub mod swapchain;
mod viewer;

/// What `tessera show` opens.
#[derive(Debug, Clone)]
pub enum Source {
    /// A scene file.
    Scene(PathBuf),
    /// A `.gltf` or `.glb` model, framed as `tessera view` frames it.
    Model(PathBuf),
}

/// How to open the window.
#[derive(Debug, Clone)]
pub struct ShowDesc {
    pub source: Source,
    /// The window's inner size; `None`: the scene's `[render]` size.
    pub width: Option<u32>,
    pub height: Option<u32>,
    /// A scripted run ([`script`]); `None`: interactive.
    pub script: Option<PathBuf>,
    /// The device layer's options (validation, device filter).
    pub context: tessera_vk::ContextDesc,
}

/// What a run ended with.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    pub frames: u64,
    /// Validation messages (warnings and errors) the run produced.
    pub validation_messages: Vec<String>,
}

/// The viewer's errors.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("cannot open a window: {0}; set DISPLAY to a running X server (or run under xvfb-run), or render to a file with `tessera render`")]
    NoDisplay(String),
    #[error("cannot present to the window: {0}; render to a file with `tessera render` instead")]
    Surface(String),
    #[error("{}:{line}: {message}", file.display())]
    Script {
        file: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{0}")]
    Tessera(#[from] tessera::Error),
    #[error("{0}")]
    Vk(#[from] tessera_vk::Error),
    #[error("the overlay: {0}")]
    Overlay(String),
    #[error("{}: {message}", path.display())]
    Write { path: PathBuf, message: String },
}

impl Error {
    /// Whether the user can fix it (exit code 2): no display, no presenting device, a bad
    /// script or scene, a file that cannot be written.
    pub fn is_user_error(&self) -> bool {
        match self {
            Error::NoDisplay(_) | Error::Surface(_) | Error::Script { .. } | Error::Write { .. } => true,
            Error::Vk(tessera_vk::Error::MissingExtensions { .. }) => true,
            Error::Vk(v) => matches!(
                v,
                tessera_vk::Error::Loader(_)
                    | tessera_vk::Error::ValidationLayerMissing
                    | tessera_vk::Error::DeviceNotFound { .. }
                    | tessera_vk::Error::NoSuitableDevice { .. }
                    | tessera_vk::Error::MissingFeatures { .. }
            ),
            Error::Tessera(_) | Error::Overlay(_) => false,
        }
    }
}

/// The viewer's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Opens the window and runs until the user (or the script) quits.
pub fn run(desc: ShowDesc) -> Result<Outcome> {
    viewer::run(desc)
}
