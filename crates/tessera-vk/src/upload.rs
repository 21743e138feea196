//! Batched staged uploads: data is copied into staging buffers on the CPU, and every copy is
//! recorded into one command buffer, either the caller's (asynchronous preparation) or one this
//! module submits and waits for.

use std::sync::Arc;

use ash::vk;

use crate::commands::{image_barrier, ImageBarrier};
use crate::context::Context;
use crate::conv;
use crate::error::{Error, Result};
use crate::resources::{Buffer, BufferDesc, Image, ImageDesc, MemoryLocation};

enum Op {
    Buffer {
        src: vk::Buffer,
        dst: vk::Buffer,
        size: u64,
    },
    Image {
        src: vk::Buffer,
        dst: vk::Image,
        mip_levels: u32,
        regions: Vec<vk::BufferImageCopy>,
    },
}

/// Uploads waiting to be recorded, and the staging memory they read.
///
/// # Lifetime
/// Images made by [`Uploads::texture`] are in `UNDEFINED` layout until [`Uploads::record`]'s
/// commands run; they end in `SHADER_READ_ONLY_OPTIMAL`. The staging buffers are freed when this
/// value drops, so keep it until the command buffer it was recorded into has completed (after the
/// engine's fence). [`Uploads::submit_and_wait`] does all of this itself.
pub struct Uploads {
    ctx: Arc<Context>,
    staging: Vec<Buffer>,
    ops: Vec<Op>,
    bytes: u64,
}

impl Uploads {
    pub fn new(ctx: &Arc<Context>) -> Self {
        Uploads {
            ctx: ctx.clone(),
            staging: Vec::new(),
            ops: Vec::new(),
            bytes: 0,
        }
    }

    /// Whether nothing is waiting.
    pub fn is_empty(&self) -> bool {
        self.ops.is_empty()
    }

    /// Bytes waiting to be copied.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    fn stage(&mut self, name: &str, size: u64) -> Result<usize> {
        self.staging.push(Buffer::new(
            &self.ctx,
            &BufferDesc {
                name: &format!("{name}.staging"),
                size,
                usage: vk::BufferUsageFlags::TRANSFER_SRC,
                location: MemoryLocation::CpuToGpu,
            },
        )?);
        Ok(self.staging.len() - 1)
    }

    /// A buffer holding `data` (`desc.size` is ignored). Host-visible locations are written
    /// directly; `GpuOnly` buffers get a staged copy.
    pub fn buffer(&mut self, desc: &BufferDesc<'_>, data: &[u8]) -> Result<Buffer> {
        let size = data.len() as u64;
        if desc.location != MemoryLocation::GpuOnly {
            let mut b = Buffer::new(&self.ctx, &BufferDesc { size, ..*desc })?;
            b.write(0, data)?;
            return Ok(b);
        }
        let si = self.stage(desc.name, size)?;
        self.staging[si].write(0, data)?;
        let dst = Buffer::new(
            &self.ctx,
            &BufferDesc {
                size,
                usage: desc.usage | vk::BufferUsageFlags::TRANSFER_DST,
                ..*desc
            },
        )?;
        self.ops.push(Op::Buffer {
            src: self.staging[si].raw(),
            dst: dst.raw(),
            size,
        });
        self.bytes += size;
        Ok(dst)
    }

    /// A sampled texture with every mip level supplied (level 0 first, each tightly packed).
    pub fn texture(
        &mut self,
        name: &str,
        format: conv::TextureFormat,
        width: u32,
        height: u32,
        levels: &[&[u8]],
    ) -> Result<Image> {
        self.layered(name, format, width, height, false, levels)
    }

    /// A cube texture (`samplerCube`): each level holds its six faces one after another, in
    /// Vulkan's order (+X, −X, +Y, −Y, +Z, −Z), each `size >> level` square and tightly packed.
    pub fn cube_texture(
        &mut self,
        name: &str,
        format: conv::TextureFormat,
        size: u32,
        levels: &[&[u8]],
    ) -> Result<Image> {
        self.layered(name, format, size, size, true, levels)
    }

    fn layered(
        &mut self,
        name: &str,
        format: conv::TextureFormat,
        width: u32,
        height: u32,
        cube: bool,
        levels: &[&[u8]],
    ) -> Result<Image> {
        let layers = crate::resources::map_layers(cube) as u64;
        let vk_format = conv::map_texture_format(format);
        let texel = conv::format_texel_size(vk_format).unwrap_or(4) as u64;
        if levels.is_empty() || levels.len() as u32 > conv::mip_level_count(width, height) {
            return Err(Error::Invalid {
                what: format!("texture {name:?}"),
                why: format!("{} mip levels for a {width}x{height} image", levels.len()),
            });
        }
        let mut offsets = Vec::with_capacity(levels.len());
        let mut total = 0u64;
        for (i, l) in levels.iter().enumerate() {
            let (w, h) = ((width >> i).max(1) as u64, (height >> i).max(1) as u64);
            if l.len() as u64 != layers * w * h * texel {
                return Err(Error::Invalid {
                    what: format!("texture {name:?} level {i}"),
                    why: format!(
                        "{} bytes given, {} expected for {layers} layer(s) of {w}x{h}",
                        l.len(),
                        layers * w * h * texel
                    ),
                });
            }
            // Copies need texel-aligned offsets; 16 covers every format here.
            total = total.div_ceil(16) * 16;
            offsets.push(total);
            total += l.len() as u64;
        }
        let si = self.stage(name, total)?;
        for (l, &o) in levels.iter().zip(&offsets) {
            self.staging[si].write(o, l)?;
        }
        let image = Image::new(
            &self.ctx,
            &ImageDesc {
                name,
                width,
                height,
                format: vk_format,
                usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
                mip_levels: levels.len() as u32,
                samples: vk::SampleCountFlags::TYPE_1,
                cube,
            },
        )?;
        let regions = offsets
            .iter()
            .enumerate()
            .map(|(i, &o)| {
                vk::BufferImageCopy::default()
                    .buffer_offset(o)
                    .image_subresource(
                        vk::ImageSubresourceLayers::default()
                            .aspect_mask(vk::ImageAspectFlags::COLOR)
                            .mip_level(i as u32)
                            .base_array_layer(0)
                            .layer_count(layers as u32),
                    )
                    .image_extent(vk::Extent3D {
                        width: (width >> i).max(1),
                        height: (height >> i).max(1),
                        depth: 1,
                    })
            })
            .collect();
        self.ops.push(Op::Image {
            src: self.staging[si].raw(),
            dst: image.raw,
            mip_levels: image.mip_levels,
            regions,
        });
        self.bytes += total;
        Ok(image)
    }

    /// Records every copy into `cmd` (outside a render pass), with the barriers that make the
    /// data visible to every later graphics stage. Record once; see the type's lifetime rules.
    pub fn record(&self, cmd: vk::CommandBuffer) {
        let d = self.ctx.device();
        let color = vk::ImageAspectFlags::COLOR;
        let to_dst: Vec<ImageBarrier> = self
            .ops
            .iter()
            .filter_map(|op| match op {
                Op::Image { dst, mip_levels, .. } => Some(ImageBarrier {
                    image: *dst,
                    aspect: color,
                    old_layout: vk::ImageLayout::UNDEFINED,
                    new_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    src_stage: vk::PipelineStageFlags2::NONE,
                    src_access: vk::AccessFlags2::NONE,
                    dst_stage: vk::PipelineStageFlags2::COPY,
                    dst_access: vk::AccessFlags2::TRANSFER_WRITE,
                    mip_levels: *mip_levels,
                }),
                Op::Buffer { .. } => None,
            })
            .collect();
        if !to_dst.is_empty() {
            image_barrier(&self.ctx, cmd, &to_dst);
        }
        for op in &self.ops {
            match op {
                Op::Buffer { src, dst, size } => {
                    let region = vk::BufferCopy::default().size(*size);
                    // SAFETY: both buffers are live and large enough; cmd is recording.
                    unsafe { d.cmd_copy_buffer(cmd, *src, *dst, &[region]) };
                }
                Op::Image { src, dst, regions, .. } => {
                    // SAFETY: regions lie inside the staging buffer and the image; cmd is recording.
                    unsafe {
                        d.cmd_copy_buffer_to_image(cmd, *src, *dst, vk::ImageLayout::TRANSFER_DST_OPTIMAL, regions)
                    };
                }
            }
        }
        let to_read: Vec<ImageBarrier> = to_dst
            .iter()
            .map(|b| ImageBarrier {
                old_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                new_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::COPY,
                src_access: vk::AccessFlags2::TRANSFER_WRITE,
                // Compute too: compute subdivision samples height maps in its split rule.
                dst_stage: vk::PipelineStageFlags2::ALL_GRAPHICS | vk::PipelineStageFlags2::COMPUTE_SHADER,
                dst_access: vk::AccessFlags2::SHADER_SAMPLED_READ,
                ..*b
            })
            .collect();
        if !to_read.is_empty() {
            image_barrier(&self.ctx, cmd, &to_read);
        }
        if self.ops.iter().any(|o| matches!(o, Op::Buffer { .. })) {
            let mb = [vk::MemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COPY)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                // Compute and indirect arguments too: compute subdivision's trees.
                .dst_stage_mask(
                    vk::PipelineStageFlags2::VERTEX_INPUT
                        | vk::PipelineStageFlags2::ALL_GRAPHICS
                        | vk::PipelineStageFlags2::COMPUTE_SHADER
                        | vk::PipelineStageFlags2::DRAW_INDIRECT,
                )
                .dst_access_mask(
                    vk::AccessFlags2::VERTEX_ATTRIBUTE_READ
                        | vk::AccessFlags2::INDEX_READ
                        | vk::AccessFlags2::UNIFORM_READ
                        | vk::AccessFlags2::SHADER_STORAGE_READ
                        | vk::AccessFlags2::SHADER_STORAGE_WRITE
                        | vk::AccessFlags2::INDIRECT_COMMAND_READ,
                )];
            let dep = vk::DependencyInfo::default().memory_barriers(&mb);
            // SAFETY: cmd is recording outside a render pass.
            unsafe { d.cmd_pipeline_barrier2(cmd, &dep) };
        }
        self.ctx.note_upload(self.bytes);
    }

    /// Records everything into one command buffer, submits it and waits; then frees the staging
    /// memory. Does nothing when empty.
    pub fn submit_and_wait(self, name: &str) -> Result<()> {
        if self.is_empty() {
            return Ok(());
        }
        self.ctx.submit_and_wait(name, |cmd| {
            self.record(cmd);
            Ok(())
        })
    }
}

// The synchronous helpers of the resource types: one upload, submitted and waited for.
impl Buffer {
    /// Creates a device-local buffer holding `data`, uploaded through a staging buffer and
    /// waited for. [`Uploads::buffer`] batches instead.
    pub fn with_data(ctx: &Arc<Context>, desc: &BufferDesc<'_>, data: &[u8]) -> Result<Self> {
        let mut uploads = Uploads::new(ctx);
        let b = uploads.buffer(desc, data)?;
        uploads.submit_and_wait(&format!("{}.upload", desc.name))?;
        Ok(b)
    }
}

impl Image {
    /// A sampled texture with every mip level supplied by the caller (level 0 first, each level
    /// tightly packed), uploaded and waited for. It is left in `SHADER_READ_ONLY_OPTIMAL`.
    /// [`Uploads::texture`] batches instead.
    pub fn texture(
        ctx: &Arc<Context>,
        name: &str,
        format: conv::TextureFormat,
        width: u32,
        height: u32,
        levels: &[&[u8]],
    ) -> Result<Self> {
        let mut uploads = Uploads::new(ctx);
        let image = uploads.texture(name, format, width, height, levels)?;
        uploads.submit_and_wait(&format!("{name}.upload"))?;
        Ok(image)
    }
}
