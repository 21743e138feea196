//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong while simplifying or baking. Every variant is the user's input
/// (a mesh, an image, a size) and its message says what to change.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Mesh(#[from] tessera_mesh::Error),
    /// Bad input; the message is complete (what, where, how to fix).
    #[error("{0}")]
    Invalid(String),
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: cannot decode the image: {msg}", path.display())]
    Image { path: PathBuf, msg: String },
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
