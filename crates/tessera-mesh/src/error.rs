use std::path::PathBuf;

/// Everything that can go wrong building or importing meshes.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error("{}: not valid glTF: {msg}", path.display())]
    Gltf { path: PathBuf, msg: String },

    #[error("{}: {where_}: {msg}", path.display())]
    Primitive {
        path: PathBuf,
        /// `mesh 0 "name" primitive 1`.
        where_: String,
        msg: String,
    },

    #[error("{}: requires extension {ext}, which Tessera does not support; re-export without it", path.display())]
    UnsupportedExtension { path: PathBuf, ext: String },

    #[error("{}: {what} is {got}, over the limit of {limit}", path.display())]
    TooLarge {
        path: PathBuf,
        what: &'static str,
        got: u64,
        limit: u64,
    },

    #[error("invalid mesh: {0}")]
    Invalid(String),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
