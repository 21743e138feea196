//! Images: 2D textures, cubes and render targets, each owning its memory and view, and their
//! readback.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::buffers::{advise_huge_pages, Buffer, BufferDesc};
use crate::commands::{image_barrier, ImageBarrier};
use crate::context::Context;
use crate::conv;
use crate::error::{Error, Result, VkResultExt};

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

/// Array layers of an image: six for a cube, else one.
pub fn map_layers(cube: bool) -> u32 {
    if cube {
        6
    } else {
        1
    }
}

/// The create info of a 2D, optimally tiled, exclusive image of `desc` with `mip_levels`.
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
