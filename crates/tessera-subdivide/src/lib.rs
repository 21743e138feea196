//! Adaptive subdivision in compute: the concurrent binary tree of [`tessera_cbt`] kept on the
//! GPU and split and merged every frame against a screen-space target (Dupuy, HPG 2020), with
//! an indirect draw's arguments written for exactly the leaves.
//!
//! [`Subdivider::record_update`] records, into the caller's command buffer and outside any
//! rendering pass, the passes of one [`tessera_cbt::Subdivision::update`]:
//! copy the bits, split, reduce, write the arguments, copy, merge, reduce, write the arguments,
//! with the barriers between them. Each pass reads the tree as it found it (the copy) and writes
//! bits only with atomic OR and AND, so the leaves do not depend on the order threads run in,
//! and they equal the CPU reference's for the same rule.
//!
//! The shaders are `shaders/cbt*.{glsl,comp}` in the root crate, handed in as a SPIR-V table as
//! [`tessera_vk`]'s other users do.

mod heap;
mod passes;
mod rule;

pub use heap::{map_groups, HeightMap, Readback, Subdivider, SubdivisionDesc, MAX_GROUPS_X};
pub use passes::SHADER_NAMES;
pub use rule::{map_rule, RuleBlock, TerrainRule};

/// Everything that can go wrong building or running the passes.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Vk(#[from] tessera_vk::Error),
    #[error(transparent)]
    Cbt(#[from] tessera_cbt::Error),
    #[error("frame slot {slot} is out of range: the subdivider was made with {frames_in_flight} frames in flight")]
    Slot { slot: u32, frames_in_flight: u32 },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
