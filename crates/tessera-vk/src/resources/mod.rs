//! Buffers, images, samplers and descriptor pools: each owns its Vulkan object and memory and
//! frees both on drop.

mod buffers;
mod images;
mod samplers;

pub use buffers::{Buffer, BufferDesc};
pub use gpu_allocator::MemoryLocation;
pub use images::{map_layers, Image, ImageDesc};
pub use samplers::{AddressMode, DescriptorPool, Sampler, SamplerDesc};
