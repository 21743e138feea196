use std::path::PathBuf;

/// Everything that can go wrong turning images into height and normal maps.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error("{}: not a readable image ({msg}); give a PNG or JPEG file", path.display())]
    Decode { path: PathBuf, msg: String },

    #[error("{}: unsupported pixel format {format}; use 8- or 16-bit grey, RGB or RGBA", path.display())]
    UnsupportedFormat { path: PathBuf, format: String },

    #[error("{}: the image is empty ({width}x{height})", path.display())]
    Empty { path: PathBuf, width: u32, height: u32 },

    #[error(
        "{}: {width}x{height} exceeds the size limit of {limit}x{limit}; raise it with --max-size",
        path.display()
    )]
    TooLarge {
        path: PathBuf,
        width: u32,
        height: u32,
        limit: u32,
    },

    /// Over [`crate::Limits::max_texels`], checked from the header before decoding.
    #[error("{}: {width}x{height} is {texels} texels, over the budget of {limit}; if the image is trusted, raise it with `[limits] max_texels = N` in the scene or `--limit max_texels=N`", path.display())]
    TooManyTexels {
        path: PathBuf,
        width: u32,
        height: u32,
        texels: u64,
        limit: u64,
    },

    #[error("--strength {0}: must be a finite number in 0..={max}", max = crate::MAX_STRENGTH)]
    InvalidStrength(f32),

    #[error("--radius {radius} --directions {directions}: use a radius of 1 to 1024 texels and 1 to 256 directions")]
    InvalidOcclusion { radius: u32, directions: u32 },

    #[error("--kernel {0:?}: unknown kernel; use central, sobel, scharr, prewitt or sobel5")]
    UnknownKernel(String),

    #[error("--channel {0:?}: unknown channel; use luma, r, g, b or a")]
    UnknownChannel(String),

    /// A caller's output buffer of the wrong size (an embedding bug, not bad input).
    #[error("the output holds {given} values; a {width}x{height} map needs {needed}")]
    OutputSize {
        given: usize,
        needed: usize,
        width: u32,
        height: u32,
    },

    #[error("{what}: {width}x{height} is empty")]
    EmptyMap {
        what: &'static str,
        width: u32,
        height: u32,
    },

    #[error("buffer of {got} samples does not match {width}x{height}")]
    SizeMismatch { width: u32, height: u32, got: usize },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
