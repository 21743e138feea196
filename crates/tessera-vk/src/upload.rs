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
        self.staged_copy(&Shape::new(name, format, width, height, false), levels)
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
        self.staged_copy(&Shape::new(name, format, size, size, true), levels)
    }

    /// A sampled texture of `mip_levels` levels whose texels `fill` writes straight into the
    /// staging memory: one tightly packed slice per level, level 0 first, each `width >> i` ×
    /// `height >> i` (at least 1) texels of `format`. Nothing of the image's size is allocated
    /// or copied on the CPU besides what `fill` itself does; the staging memory is new, so
    /// `fill` must write every byte it is given. An error from `fill` frees the staging memory
    /// and makes no image.
    pub fn texture_with<E>(
        &mut self,
        name: &str,
        format: conv::TextureFormat,
        width: u32,
        height: u32,
        mip_levels: u32,
        fill: impl FnOnce(&mut [&mut [u8]]) -> Result<(), E>,
    ) -> Result<Result<Image, E>> {
        let shape = Shape::new(name, format, width, height, false);
        let lens = shape.level_bytes(mip_levels as usize);
        let (offsets, total) = shape.plan(&lens)?;
        let si = self.stage(name, total)?;
        let filled = {
            let mapped = self.staging[si].mapped_mut()?;
            let mut levels = split_levels(mapped, &offsets, &lens);
            fill(&mut levels)
        };
        if let Err(e) = filled {
            self.staging.pop();
            return Ok(Err(e));
        }
        self.finish(&shape, si, offsets, total).map(Ok)
    }

    /// Copies `levels` (checked against the shape) into new staging memory and queues them.
    fn staged_copy(&mut self, shape: &Shape<'_>, levels: &[&[u8]]) -> Result<Image> {
        let lens = shape.level_bytes(levels.len());
        for (i, (l, &want)) in levels.iter().zip(&lens).enumerate() {
            if l.len() as u64 != want {
                return Err(Error::Invalid {
                    what: format!("texture {:?} level {i}", shape.name),
                    why: format!(
                        "{} bytes given, {want} expected for {} layer(s) of {}x{}",
                        l.len(),
                        crate::resources::map_layers(shape.cube),
                        shape.width.checked_shr(i as u32).unwrap_or(0).max(1),
                        shape.height.checked_shr(i as u32).unwrap_or(0).max(1)
                    ),
                });
            }
        }
        let (offsets, total) = shape.plan(&lens)?;
        let si = self.stage(shape.name, total)?;
        for (l, &o) in levels.iter().zip(&offsets) {
            self.staging[si].write(o, l)?;
        }
        self.finish(shape, si, offsets, total)
    }

    /// Makes the image of a staged texture and queues its copy from staging buffer `si`.
    fn finish(&mut self, shape: &Shape<'_>, si: usize, offsets: Vec<u64>, total: u64) -> Result<Image> {
        let (width, height) = (shape.width, shape.height);
        let image = Image::new(
            &self.ctx,
            &ImageDesc {
                name: shape.name,
                width,
                height,
                format: conv::map_texture_format(shape.format),
                usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
                mip_levels: offsets.len() as u32,
                samples: vk::SampleCountFlags::TYPE_1,
                cube: shape.cube,
            },
        )?;
        let layers = crate::resources::map_layers(shape.cube);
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
                            .layer_count(layers),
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
    /// data visible to every later graphics and compute stage. Record once; see the type's lifetime rules.
    pub fn record(&self, cmd: vk::CommandBuffer) {
        let d = self.ctx.device();
        let to_dst: Vec<ImageBarrier> = self
            .ops
            .iter()
            .filter_map(|op| match op {
                Op::Image { dst, mip_levels, .. } => Some(map_to_transfer_dst(*dst, *mip_levels)),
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
            let mb = [map_buffers_copied()];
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

/// What a staged texture is: its name, format, size and whether it is a cube.
struct Shape<'a> {
    name: &'a str,
    format: conv::TextureFormat,
    width: u32,
    height: u32,
    cube: bool,
}

impl<'a> Shape<'a> {
    fn new(name: &'a str, format: conv::TextureFormat, width: u32, height: u32, cube: bool) -> Self {
        Shape {
            name,
            format,
            width,
            height,
            cube,
        }
    }

    /// The tightly packed bytes of each of the first `levels` levels (all layers).
    fn level_bytes(&self, levels: usize) -> Vec<u64> {
        let texel = conv::format_texel_size(conv::map_texture_format(self.format)).unwrap_or(4) as u64;
        let layers = crate::resources::map_layers(self.cube) as u64;
        (0..levels)
            .map(|i| {
                // Past level 31 (refused by `plan`) a shift would overflow: those levels are 1×1.
                let side = |n: u32| n.checked_shr(i as u32).unwrap_or(0).max(1) as u64;
                layers * side(self.width) * side(self.height) * texel
            })
            .collect()
    }

    /// Each level's offset in one staging buffer (texel-aligned) and the buffer's size.
    fn plan(&self, lens: &[u64]) -> Result<(Vec<u64>, u64)> {
        if lens.is_empty() || lens.len() as u32 > conv::mip_level_count(self.width, self.height) {
            return Err(Error::Invalid {
                what: format!("texture {:?}", self.name),
                why: format!("{} mip levels for a {}x{} image", lens.len(), self.width, self.height),
            });
        }
        let mut offsets = Vec::with_capacity(lens.len());
        let mut total = 0u64;
        for l in lens {
            // Copies need texel-aligned offsets; 16 covers every format here.
            total = total.div_ceil(16) * 16;
            offsets.push(total);
            total += l;
        }
        Ok((offsets, total))
    }
}

/// `mapped` cut into one slice per level at `offsets`, each `lens` bytes long.
fn split_levels<'a>(mapped: &'a mut [u8], offsets: &[u64], lens: &[u64]) -> Vec<&'a mut [u8]> {
    let mut levels = Vec::with_capacity(offsets.len());
    let mut rest = mapped;
    let mut at = 0u64;
    for (&o, &l) in offsets.iter().zip(lens) {
        let (_, r) = rest.split_at_mut((o - at) as usize);
        let (level, r) = r.split_at_mut(l as usize);
        levels.push(level);
        rest = r;
        at = o + l;
    }
    levels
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

/// The barrier that makes a whole image (`mip_levels`, colour) a copy destination, contents
/// discarded.
fn map_to_transfer_dst(image: vk::Image, mip_levels: u32) -> ImageBarrier {
    ImageBarrier {
        image,
        aspect: vk::ImageAspectFlags::COLOR,
        old_layout: vk::ImageLayout::UNDEFINED,
        new_layout: vk::ImageLayout::TRANSFER_DST_OPTIMAL,
        src_stage: vk::PipelineStageFlags2::NONE,
        src_access: vk::AccessFlags2::NONE,
        dst_stage: vk::PipelineStageFlags2::COPY,
        dst_access: vk::AccessFlags2::TRANSFER_WRITE,
        mip_levels,
    }
}

/// The memory barrier after buffer copies: visible to vertex input, every graphics stage,
/// compute and indirect arguments (compute subdivision's trees).
fn map_buffers_copied() -> vk::MemoryBarrier2<'static> {
    vk::MemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::COPY)
        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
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
        )
}
