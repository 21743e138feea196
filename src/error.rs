//! The library's errors, each in an engine's words ([`Error`]), and its [`Result`].

use std::path::PathBuf;

use crate::scene;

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
    /// [`crate::FrameParams::slot`] at or past the frames in flight the scene was prepared with.
    #[error(
        "FrameParams::slot {slot} is out of range: the scene was prepared with {frames_in_flight} frames in flight"
    )]
    SlotOutOfRange { slot: u32, frames_in_flight: u32 },
    /// [`crate::GpuScene::set_transform`] on an object index the scene does not draw.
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
    /// A render size of 0 or past the device's largest image (the CLI names its flags).
    #[error("render size {width}x{height}: must be 1..={max} on this device")]
    ImageSize { width: u32, height: u32, max: u32 },
    /// An image a material names (a glTF file's image URI) that is not there.
    #[error("{owner}: image {} does not exist; keep the images beside the file that names them", path.display())]
    ImageMissing { owner: String, path: PathBuf },
    /// An image embedded in a glTF file that cannot be decoded.
    #[error("{name}: cannot decode embedded image: {reason}")]
    ImageUndecodable { name: String, reason: String },
    /// An embedded image over the scene's image limits (`over` says which and by how much).
    #[error("{name}: {over}")]
    ImageOverLimits { name: String, over: String },
    /// A normal map that is grey in every texel: a height map given where a normal map belongs.
    #[error(
        "{material}.normal_map: {image} is grey (R = G = B in every texel), so it looks like a height map; \
         use `height = \"…\"` with normal_map = \"derive\""
    )]
    GreyNormalMap { material: String, image: String },
    /// `[render] environment` that cannot be read.
    #[error("{}: cannot read the environment map: {source}", path.display())]
    EnvironmentUnreadable {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// `[render] environment` that cannot be decoded.
    #[error(transparent)]
    Environment(#[from] tessera_ibl::Error),
    /// A mesh over the scene's `[limits]` (`over` says which and by how much).
    #[error("{}: objects[{object}].{field}: {over}", file.display())]
    OverLimits {
        file: PathBuf,
        object: usize,
        field: String,
        over: String,
    },
    /// [`crate::GpuScene::set_tessellation_levels`] on an object that is not tessellated.
    #[error("objects[{object}] is not tessellated: it has no levels")]
    NotTessellated { object: usize },
    /// [`crate::GpuScene::set_tessellation_levels`] changing between fixed and adaptive levels, which the pipeline fixes.
    #[error("objects[{object}]: the level mode is part of the pipeline; a new mode needs a new prepare")]
    LevelModeChange { object: usize },
    /// [`crate::GpuScene::set_height_scale`] with a scale that is not a finite number.
    #[error("objects[{object}]: height scale {scale} must be a finite number of metres")]
    HeightScale { object: usize, scale: f32 },
    /// [`crate::GpuScene::set_height_scale`] on an object whose material does not displace.
    #[error("objects[{object}] does not displace: set displace = true and prepare again")]
    NotDisplaced { object: usize },
    /// [`crate::OffscreenTarget::read_depth`] of a multisampled target.
    #[error("depth readback needs a single-sampled target: render with samples = 1")]
    DepthNeedsSingleSample,
    /// The golden harness's own failures (`testing`): sizes that differ, validation messages.
    #[cfg(feature = "testing")]
    #[error("{0}")]
    Harness(String),
    /// Bad input found by a tool built on the library (the CLI, the window), in its own words;
    /// the library itself never returns it.
    #[error("{0}")]
    Input(String),
    #[error("{}: cannot write: {source}", path.display())]
    Write {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
