//! Samplers and descriptor pools, each owning its Vulkan object.

use std::sync::Arc;

use ash::vk;

use crate::context::Context;
use crate::conv;
use crate::error::{Result, VkResultExt};

/// Texture addressing outside [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AddressMode {
    Repeat,
    Clamp,
    MirroredRepeat,
}

/// A sampler to create: its address modes along u and v, and its [`conv::Filter`].
#[derive(Debug, Clone, Copy)]
pub struct SamplerDesc<'a> {
    pub name: &'a str,
    pub address: [AddressMode; 2],
    pub filter: conv::Filter,
}

/// A sampler. Freed on drop.
pub struct Sampler {
    ctx: Arc<Context>,
    raw: vk::Sampler,
}

impl Sampler {
    pub fn new(ctx: &Arc<Context>, desc: &SamplerDesc<'_>) -> Result<Self> {
        let map = |a: AddressMode| match a {
            AddressMode::Repeat => vk::SamplerAddressMode::REPEAT,
            AddressMode::Clamp => vk::SamplerAddressMode::CLAMP_TO_EDGE,
            AddressMode::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        };
        let (mode, mode_v) = (map(desc.address[0]), map(desc.address[1]));
        let f = conv::map_filter(
            desc.filter,
            ctx.caps().enabled.sampler_anisotropy,
            ctx.caps().max_sampler_anisotropy,
        );
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(f.mag)
            .min_filter(f.min)
            .mipmap_mode(f.mipmap)
            .address_mode_u(mode)
            .address_mode_v(mode_v)
            .address_mode_w(mode)
            .anisotropy_enable(f.max_anisotropy > 1.0)
            .max_anisotropy(f.max_anisotropy)
            .min_lod(0.0)
            .max_lod(f.max_lod);
        // SAFETY: valid create info on a live device.
        let raw = unsafe { ctx.device().create_sampler(&info, None) }.call("vkCreateSampler")?;
        ctx.set_name(raw, desc.name);
        ctx.note_objects(1);
        Ok(Sampler { ctx: ctx.clone(), raw })
    }

    pub fn raw(&self) -> vk::Sampler {
        self.raw
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no pending work uses this sampler.
        unsafe { self.ctx.device().destroy_sampler(self.raw, None) };
    }
}

/// A descriptor pool whose sets live exactly as long as it does. Freed on drop.
pub struct DescriptorPool {
    ctx: Arc<Context>,
    raw: vk::DescriptorPool,
}

impl DescriptorPool {
    pub fn new(ctx: &Arc<Context>, name: &str, max_sets: u32, sizes: &[vk::DescriptorPoolSize]) -> Result<Self> {
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(max_sets.max(1))
            .pool_sizes(sizes);
        // SAFETY: valid create info on a live device.
        let raw = unsafe { ctx.device().create_descriptor_pool(&info, None) }.call("vkCreateDescriptorPool")?;
        ctx.set_name(raw, name);
        ctx.note_objects(1);
        Ok(DescriptorPool { ctx: ctx.clone(), raw })
    }

    /// Allocates one set with `layout`.
    pub fn allocate(&self, name: &str, layout: vk::DescriptorSetLayout) -> Result<vk::DescriptorSet> {
        let layouts = [layout];
        let info = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(self.raw)
            .set_layouts(&layouts);
        // SAFETY: the pool and layout belong to this device.
        let set = unsafe { self.ctx.device().allocate_descriptor_sets(&info) }.call("vkAllocateDescriptorSets")?[0];
        self.ctx.set_name(set, name);
        self.ctx.note_objects(1);
        Ok(set)
    }

    pub fn raw(&self) -> vk::DescriptorPool {
        self.raw
    }
}

impl Drop for DescriptorPool {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees no pending work uses sets from this pool; destroying the
        // pool frees them.
        unsafe { self.ctx.device().destroy_descriptor_pool(self.raw, None) };
    }
}
