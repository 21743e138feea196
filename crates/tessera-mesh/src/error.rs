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

    #[error("{}: {what} refers to {}, which does not exist; keep it beside the glTF file", path.display(), file.display())]
    MissingFile { path: PathBuf, what: String, file: PathBuf },

    #[error("{}: requires extension {ext}, which Tessera does not support; {}", path.display(), extension_hint(ext))]
    UnsupportedExtension { path: PathBuf, ext: String },

    #[error("{}: {what} is {got}, over the limit of {limit}", path.display())]
    TooLarge {
        path: PathBuf,
        what: &'static str,
        got: u64,
        limit: u64,
    },

    /// A work budget ([`crate::gltf::Limits`]) the input asks more of than allowed.
    #[error("{}: {what} is {got}, over the budget of {limit}; if the file is trusted, raise it with `--limit {key}=N` (or `[limits] {key} = N` in a scene)", path.display())]
    OverBudget {
        path: PathBuf,
        what: &'static str,
        got: u64,
        limit: u64,
        /// The scene key and `--limit` name that raise it.
        key: &'static str,
    },

    #[error("invalid mesh: {0}")]
    Invalid(String),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// How to get rid of a required extension Tessera cannot read.
fn extension_hint(ext: &str) -> &'static str {
    match ext {
        "KHR_draco_mesh_compression" | "EXT_meshopt_compression" | "KHR_meshopt_compression" => {
            "decompress it first: npx @gltf-transform/cli copy IN.glb OUT.glb"
        }
        "KHR_texture_basisu" | "EXT_texture_webp" | "EXT_texture_avif" => {
            "re-encode its textures as PNG or JPEG (gltf-transform png IN.glb OUT.glb)"
        }
        _ => "re-export the model without it",
    }
}
