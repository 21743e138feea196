//! Tessera's Vulkan device layer. It knows Vulkan and nothing about scenes.
//!
//! It owns (or borrows, for embedding) an instance, a device and one graphics queue, allocates all
//! memory through [`gpu_allocator`], names every object for debuggers, uploads textures through
//! staging buffers, reads render targets back into [`image`] buffers, and wraps timestamp and
//! pipeline-statistics queries in plain Rust structs.
//!
//! # Ownership model
//! * The [`Context`] lives in an [`Arc`](std::sync::Arc). Every resource ([`Buffer`], [`Image`],
//!   [`Sampler`], [`TimestampQueries`], [`PipelineStatisticsQuery`]) holds a clone of that `Arc`
//!   and frees its Vulkan object and its allocation in `Drop`, so the device always outlives them.
//! * Dropping a resource that the GPU may still use is a bug. Owners that submit work (the renderer)
//!   call [`Context::wait_idle`] first and then drop their resources in reverse creation order.
//! * The context itself, when dropped, waits for the device to go idle and then destroys what it
//!   created, in reverse order: command pool, allocator, device, debug messenger, instance. A
//!   context made with [`Context::from_external`] borrows the engine's device, queue and
//!   allocator: it never waits for that device to go idle and destroys only the command pool it
//!   made for synchronous submits (if any). See [`ExternalContext`] for the engine's duties.
//! * [`Uploads`] batches staged copies into one command buffer: the caller's, or one it submits
//!   and waits for. [`Context::counters`] counts allocations, objects, uploads and submits.
//!
//! # Validation
//! With validation on (`TESSERA_VALIDATION=1`, or [`Validation::On`]), the Khronos validation layer
//! is enabled and every warning and error it reports is collected in a [`MessageLog`], which tests
//! inspect after the context is gone (leak reports arrive while the device is destroyed).
//!
//! ```no_run
//! use std::sync::Arc;
//! use tessera_vk::{Context, ContextDesc, Validation};
//!
//! let ctx = Arc::new(Context::new(&ContextDesc {
//!     validation: Validation::On,
//!     ..ContextDesc::from_env()
//! })?);
//! println!("{}", ctx.caps().device_name);
//! let log = ctx.message_log();
//! drop(ctx);
//! assert!(log.problems().is_empty());
//! # Ok::<(), tessera_vk::Error>(())
//! ```

pub use ash;
pub use ash::vk;
pub use gpu_allocator;

mod caps;
mod commands;
mod context;
pub mod conv;
mod error;
mod external;
mod features;
mod messages;
mod query;
mod resources;
mod shader;
mod upload;

pub use caps::DeviceCaps;
pub use commands::{image_barrier, ImageBarrier};
pub use context::{Context, ContextDesc, Counters, MemoryReport, Validation};
pub use conv::{ColorFormat, PipelineStatistics, TextureFormat};
pub use error::{Error, Result};
pub use external::ExternalContext;
pub use features::EnabledFeatures;
pub use messages::{debug_callback, Message, MessageLog, Severity};
pub use query::{PipelineStatisticsQuery, TimestampQueries};
pub use resources::{
    AddressMode, Buffer, BufferDesc, DescriptorPool, Image, ImageDesc, MemoryLocation, Sampler, SamplerDesc,
};
pub use shader::spirv_words;
pub use upload::Uploads;
