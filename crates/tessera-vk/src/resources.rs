//! Buffers, images, samplers and descriptor pools: each owns its Vulkan object and memory and frees both on drop.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
pub use gpu_allocator::MemoryLocation;

use crate::commands::{image_barrier, ImageBarrier};
use crate::context::Context;
use crate::conv;
use crate::error::{Error, Result, VkResultExt};

/// A buffer to create.
#[derive(Debug, Clone, Copy)]
pub struct BufferDesc<'a> {
    pub name: &'a str,
    pub size: u64,
    pub usage: vk::BufferUsageFlags,
    pub location: MemoryLocation,
}

/// A buffer and its memory. Freed on drop (see the crate's ownership model).
pub struct Buffer {
    ctx: Arc<Context>,
    raw: vk::Buffer,
    allocation: Option<Allocation>,
    size: u64,
    name: String,
}

/// Host-mapped device memory (all of it on lavapipe, where device memory is host memory) is
/// backed by transparent huge pages where it is large: it is written once, whole, right after
/// it is made, and 4 KiB faults on that first touch cost more than the copy. No-op elsewhere.
fn advise_huge_pages(a: &Allocation) {
    if let Some(p) = a.mapped_ptr() {
        tessera_hugepages::advise(p.as_ptr() as *const u8, a.size() as usize);
    }
}

impl Buffer {
    pub fn new(ctx: &Arc<Context>, desc: &BufferDesc<'_>) -> Result<Self> {
        if desc.size == 0 {
            return Err(Error::Invalid {
                what: format!("buffer {:?}", desc.name),
                why: "size is zero".into(),
            });
        }
        let device = ctx.device();
        let info = vk::BufferCreateInfo::default()
            .size(desc.size)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info on a live device.
        let raw = unsafe { device.create_buffer(&info, None) }.call("vkCreateBuffer")?;
        // SAFETY: raw was just created on this device.
        let requirements = unsafe { device.get_buffer_memory_requirements(raw) };
        let allocation = ctx.allocator().allocate(&AllocationCreateDesc {
            name: desc.name,
            requirements,
            location: desc.location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: raw has no memory bound and is unused.
                unsafe { device.destroy_buffer(raw, None) };
                return Err(Error::Allocation {
                    name: desc.name.into(),
                    source,
                });
            }
        };
        let buffer = Buffer {
            ctx: ctx.clone(),
            raw,
            allocation: Some(allocation),
            size: desc.size,
            name: desc.name.into(),
        };
        let a = buffer.allocation.as_ref().expect("just set");
        advise_huge_pages(a);
        // SAFETY: the allocation satisfies raw's requirements and is not bound elsewhere.
        unsafe { device.bind_buffer_memory(raw, a.memory(), a.offset()) }.call("vkBindBufferMemory")?;
        ctx.set_name(raw, desc.name);
        ctx.note_objects(1);
        ctx.note_allocation();
        Ok(buffer)
    }

    pub fn raw(&self) -> vk::Buffer {
        self.raw
    }
    pub fn size(&self) -> u64 {
        self.size
    }
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Copies `data` into a host-visible buffer at `offset`.
    pub fn write(&mut self, offset: u64, data: &[u8]) -> Result<()> {
        let name = self.name.clone();
        let size = self.size;
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| Error::Invalid {
                what: format!("buffer {name:?}"),
                why: "not host-visible".into(),
            })?;
        let end = offset
            .checked_add(data.len() as u64)
            .filter(|&e| e <= size)
            .ok_or_else(|| Error::Invalid {
                what: format!("write to buffer {name:?}"),
                why: format!("{} bytes at {offset} exceed its {size} bytes", data.len()),
            })?;
        slice[offset as usize..end as usize].copy_from_slice(data);
        Ok(())
    }

    /// A host-visible buffer's memory, to be written in place.
    pub fn mapped_mut(&mut self) -> Result<&mut [u8]> {
        let (name, size) = (&self.name, self.size as usize);
        self.allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .map(|s| &mut s[..size])
            .ok_or_else(|| Error::Invalid {
                what: format!("buffer {name:?}"),
                why: "not host-visible".into(),
            })
    }

    /// The contents of a host-visible buffer.
    pub fn read(&self) -> Result<&[u8]> {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .map(|s| &s[..self.size as usize])
            .ok_or_else(|| Error::Invalid {
                what: format!("buffer {:?}", self.name),
                why: "not host-visible".into(),
            })
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the owner guarantees the GPU no longer uses this buffer (crate ownership model).
        unsafe { self.ctx.device().destroy_buffer(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            if let Err(e) = self.ctx.allocator().free(a) {
                log::error!("freeing {}: {e}", self.name);
            }
        }
    }
}

/// A 2D image to create.
#[derive(Debug, Clone, Copy)]
pub struct ImageDesc<'a> {
    pub name: &'a str,
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
    pub mip_levels: u32,
    /// Samples per pixel (MSAA); `TYPE_1` for textures and resolved targets.
    pub samples: vk::SampleCountFlags,
    /// Six square layers viewed as a cube (`width == height`), for environment maps.
    pub cube: bool,
}

/// A 2D image, its memory and a view of all its levels. Freed on drop.
pub struct Image {
    ctx: Arc<Context>,
    pub(crate) raw: vk::Image,
    view: vk::ImageView,
    allocation: Option<Allocation>,
    width: u32,
    height: u32,
    format: vk::Format,
    pub(crate) mip_levels: u32,
    name: String,
}

impl Image {
    /// Creates an image with its memory (from the context's allocator) and, for usages that
    /// can have one, a view of every mip level.
    pub fn new(ctx: &Arc<Context>, desc: &ImageDesc<'_>) -> Result<Self> {
        let max = ctx.caps().max_image_dimension_2d;
        if desc.width == 0 || desc.height == 0 || desc.width > max || desc.height > max {
            return Err(Error::Invalid {
                what: format!("image {:?}", desc.name),
                why: format!(
                    "size {}x{} is outside 1..={max} (the device's maxImageDimension2D)",
                    desc.width, desc.height
                ),
            });
        }
        let device = ctx.device();
        let mip_levels = desc.mip_levels.max(1);
        let info = map_image_info(desc, mip_levels);
        // SAFETY: valid create info on a live device.
        let raw = unsafe { device.create_image(&info, None) }.call("vkCreateImage")?;
        let allocation = Self::allocate(ctx, raw, desc.name)?;
        let mut image = Image {
            ctx: ctx.clone(),
            raw,
            view: vk::ImageView::null(),
            allocation: Some(allocation),
            width: desc.width,
            height: desc.height,
            format: desc.format,
            mip_levels,
            name: desc.name.into(),
        };
        let a = image.allocation.as_ref().expect("just set");
        // SAFETY: the allocation satisfies raw's requirements.
        unsafe { device.bind_image_memory(raw, a.memory(), a.offset()) }.call("vkBindImageMemory")?;
        let viewable = vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::STORAGE
            | vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
            | vk::ImageUsageFlags::INPUT_ATTACHMENT;
        ctx.set_name(raw, desc.name);
        ctx.note_objects(1);
        ctx.note_allocation();
        if !desc.usage.intersects(viewable) {
            // Transfer-only images (copy targets) cannot have views.
            return Ok(image);
        }
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(if desc.cube {
                vk::ImageViewType::CUBE
            } else {
                vk::ImageViewType::TYPE_2D
            })
            .format(desc.format)
            .subresource_range(
                vk::ImageSubresourceRange::default()
                    .aspect_mask(conv::map_format_aspect(desc.format))
                    .base_mip_level(0)
                    .level_count(mip_levels)
                    .base_array_layer(0)
                    .layer_count(map_layers(desc.cube)),
            );
        // SAFETY: raw is bound to memory; the view covers existing subresources.
        image.view = unsafe { device.create_image_view(&view_info, None) }.call("vkCreateImageView")?;
        ctx.set_name(image.view, &format!("{}.view", desc.name));
        ctx.note_objects(1);
        Ok(image)
    }

    /// Device-local memory for `raw`; on failure `raw` is destroyed.
    fn allocate(ctx: &Arc<Context>, raw: vk::Image, name: &str) -> Result<Allocation> {
        let device = ctx.device();
        // SAFETY: raw was just created on this device.
        let requirements = unsafe { device.get_image_memory_requirements(raw) };
        match ctx.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        }) {
            Ok(a) => {
                advise_huge_pages(&a);
                Ok(a)
            }
            Err(source) => {
                // SAFETY: raw has no memory and is unused.
                unsafe { device.destroy_image(raw, None) };
                Err(Error::Allocation {
                    name: name.into(),
                    source,
                })
            }
        }
    }

    /// A colour render target that can be read back.
    pub fn color_target(
        ctx: &Arc<Context>,
        name: &str,
        width: u32,
        height: u32,
        format: conv::ColorFormat,
    ) -> Result<Self> {
        Image::new(
            ctx,
            &ImageDesc {
                name,
                width,
                height,
                format: conv::map_color_format(format),
                usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                mip_levels: 1,
                samples: vk::SampleCountFlags::TYPE_1,
                cube: false,
            },
        )
    }

    /// A multisampled colour target, resolved into a [`Image::color_target`] at the end of each
    /// rendering pass; it is never read back itself.
    pub fn color_target_msaa(
        ctx: &Arc<Context>,
        name: &str,
        width: u32,
        height: u32,
        format: conv::ColorFormat,
        samples: vk::SampleCountFlags,
    ) -> Result<Self> {
        Image::new(
            ctx,
            &ImageDesc {
                name,
                width,
                height,
                format: conv::map_color_format(format),
                usage: vk::ImageUsageFlags::COLOR_ATTACHMENT,
                mip_levels: 1,
                samples,
                cube: false,
            },
        )
    }

    /// A 32-bit float depth target that can be read back ([`Image::read_depth`]).
    pub fn depth_target(ctx: &Arc<Context>, name: &str, width: u32, height: u32) -> Result<Self> {
        Self::depth_target_msaa(ctx, name, width, height, vk::SampleCountFlags::TYPE_1)
    }

    /// A 32-bit float depth target with `samples` per pixel; only a single-sampled one can be
    /// read back.
    pub fn depth_target_msaa(
        ctx: &Arc<Context>,
        name: &str,
        width: u32,
        height: u32,
        samples: vk::SampleCountFlags,
    ) -> Result<Self> {
        let single = samples == vk::SampleCountFlags::TYPE_1;
        Image::new(
            ctx,
            &ImageDesc {
                name,
                width,
                height,
                format: vk::Format::D32_SFLOAT,
                usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                    | if single {
                        vk::ImageUsageFlags::TRANSFER_SRC
                    } else {
                        vk::ImageUsageFlags::empty()
                    },
                mip_levels: 1,
                samples,
                cube: false,
            },
        )
    }

    pub fn raw(&self) -> vk::Image {
        self.raw
    }
    pub fn view(&self) -> vk::ImageView {
        self.view
    }
    pub fn width(&self) -> u32 {
        self.width
    }
    pub fn height(&self) -> u32 {
        self.height
    }
    pub fn format(&self) -> vk::Format {
        self.format
    }
    pub fn mip_levels(&self) -> u32 {
        self.mip_levels
    }
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Copies level 0 into a host buffer. The image must be in `layout` and stays in it.
    fn read_bytes(&self, layout: vk::ImageLayout, stage: vk::PipelineStageFlags2) -> Result<Vec<u8>> {
        let texel = conv::format_texel_size(self.format).ok_or_else(|| Error::Invalid {
            what: format!("readback of {:?}", self.name),
            why: format!("format {:?} is not readable", self.format),
        })? as u64;
        let size = self.width as u64 * self.height as u64 * texel;
        let name = format!("{}.readback", self.name);
        let buffer = Buffer::new(
            &self.ctx,
            &BufferDesc {
                name: &name,
                size,
                usage: vk::BufferUsageFlags::TRANSFER_DST,
                location: MemoryLocation::GpuToCpu,
            },
        )?;
        let aspect = conv::map_format_aspect(self.format);
        self.ctx.submit_and_wait(&name, |cmd| {
            let to_src = ImageBarrier {
                image: self.raw,
                aspect,
                old_layout: layout,
                new_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                src_stage: stage,
                src_access: vk::AccessFlags2::MEMORY_WRITE,
                dst_stage: vk::PipelineStageFlags2::COPY,
                dst_access: vk::AccessFlags2::TRANSFER_READ,
                mip_levels: self.mip_levels,
            };
            image_barrier(&self.ctx, cmd, &[to_src]);
            let region = vk::BufferImageCopy::default()
                .image_subresource(
                    vk::ImageSubresourceLayers::default()
                        .aspect_mask(aspect)
                        .mip_level(0)
                        .base_array_layer(0)
                        .layer_count(1),
                )
                .image_extent(vk::Extent3D {
                    width: self.width,
                    height: self.height,
                    depth: 1,
                });
            // SAFETY: the buffer holds exactly level 0; cmd is recording.
            unsafe {
                self.ctx.device().cmd_copy_image_to_buffer(
                    cmd,
                    self.raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    buffer.raw(),
                    &[region],
                )
            };
            let back = ImageBarrier {
                old_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                new_layout: layout,
                src_stage: vk::PipelineStageFlags2::COPY,
                src_access: vk::AccessFlags2::TRANSFER_READ,
                dst_stage: stage,
                dst_access: vk::AccessFlags2::MEMORY_READ | vk::AccessFlags2::MEMORY_WRITE,
                ..to_src
            };
            image_barrier(&self.ctx, cmd, &[back]);
            Ok(())
        })?;
        Ok(buffer.read()?.to_vec())
    }

    /// Reads an 8-bit RGBA target (sRGB or UNORM: the stored bytes, unconverted).
    pub fn read_rgba8(&self, layout: vk::ImageLayout, stage: vk::PipelineStageFlags2) -> Result<image::RgbaImage> {
        if conv::format_texel_size(self.format) != Some(4) || self.format == vk::Format::D32_SFLOAT {
            return Err(Error::Invalid {
                what: format!("read_rgba8 of {:?}", self.name),
                why: format!("format is {:?}", self.format),
            });
        }
        let bytes = self.read_bytes(layout, stage)?;
        image::RgbaImage::from_raw(self.width, self.height, bytes).ok_or_else(|| Error::Invalid {
            what: format!("readback of {:?}", self.name),
            why: "size mismatch".into(),
        })
    }

    /// Reads a `D32_SFLOAT` depth target, row by row from the top.
    pub fn read_depth(&self, layout: vk::ImageLayout, stage: vk::PipelineStageFlags2) -> Result<Vec<f32>> {
        if self.format != vk::Format::D32_SFLOAT {
            return Err(Error::Invalid {
                what: format!("read_depth of {:?}", self.name),
                why: format!("format is {:?}", self.format),
            });
        }
        let bytes = self.read_bytes(layout, stage)?;
        Ok(bytes
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }

    /// Reads a float RGBA target (16- or 32-bit) as 32-bit floats.
    pub fn read_rgba32f(&self, layout: vk::ImageLayout, stage: vk::PipelineStageFlags2) -> Result<image::Rgba32FImage> {
        let bytes = self.read_bytes(layout, stage)?;
        let floats: Vec<f32> = match self.format {
            vk::Format::R32G32B32A32_SFLOAT => bytes
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect(),
            vk::Format::R16G16B16A16_SFLOAT => bytes
                .chunks_exact(2)
                .map(|c| half::f16::from_le_bytes([c[0], c[1]]).to_f32())
                .collect(),
            f => {
                return Err(Error::Invalid {
                    what: format!("read_rgba32f of {:?}", self.name),
                    why: format!("format is {f:?}"),
                })
            }
        };
        image::Rgba32FImage::from_raw(self.width, self.height, floats).ok_or_else(|| Error::Invalid {
            what: format!("readback of {:?}", self.name),
            why: "size mismatch".into(),
        })
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        let device = self.ctx.device();
        if self.view != vk::ImageView::null() {
            // SAFETY: the owner guarantees the GPU no longer uses this image (crate ownership model).
            unsafe { device.destroy_image_view(self.view, None) };
        }
        // SAFETY: as above; the view on it was destroyed first.
        unsafe { device.destroy_image(self.raw, None) };
        if let Some(a) = self.allocation.take() {
            if let Err(e) = self.ctx.allocator().free(a) {
                log::error!("freeing {}: {e}", self.name);
            }
        }
    }
}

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

/// The create info of a 2D, optimally tiled, exclusive image of `desc` with `mip_levels`.
/// Array layers of an image: six for a cube, else one.
pub fn map_layers(cube: bool) -> u32 {
    if cube {
        6
    } else {
        1
    }
}

fn map_image_info(desc: &ImageDesc<'_>, mip_levels: u32) -> vk::ImageCreateInfo<'static> {
    vk::ImageCreateInfo::default()
        .flags(if desc.cube {
            vk::ImageCreateFlags::CUBE_COMPATIBLE
        } else {
            vk::ImageCreateFlags::empty()
        })
        .image_type(vk::ImageType::TYPE_2D)
        .format(desc.format)
        .extent(vk::Extent3D {
            width: desc.width,
            height: desc.height,
            depth: 1,
        })
        .mip_levels(mip_levels)
        .array_layers(map_layers(desc.cube))
        .samples(if desc.samples.is_empty() {
            vk::SampleCountFlags::TYPE_1
        } else {
            desc.samples
        })
        .tiling(vk::ImageTiling::OPTIMAL)
        .usage(desc.usage)
        .sharing_mode(vk::SharingMode::EXCLUSIVE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
}
