/// Everything that can go wrong building pipelines or recording draws.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Vk(#[from] tessera_vk::Error),

    #[error("{key}: {why}")]
    InvalidLevel { key: String, why: String },

    #[error("the device's maxTessellationPatchSize is {max}, but {needed} control points are needed")]
    PatchTooLarge { needed: u32, max: u32 },

    #[error("unsupported effect combination: {0}")]
    Unsupported(String),
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
