//! Frames in flight: per slot a command buffer, a fence, an acquire semaphore, depth (and MSAA)
//! attachments the size of the swapchain, and GPU queries; and the barriers and rendering
//! passes one window frame is made of (scene pass, optional screenshot copy, overlay pass).

use std::sync::Arc;

use tessera_vk::{
    vk, Buffer, BufferDesc, Context, Image, ImageBarrier, ImageDesc, PipelineStatisticsQuery, TimestampQueries,
};

use crate::swapchain::vk_err;
use crate::Result;

/// Frames the CPU may record ahead of the GPU.
pub const FRAMES_IN_FLIGHT: u32 = 2;

/// One frame-in-flight slot.
pub struct Slot {
    pub cmd: vk::CommandBuffer,
    pub fence: vk::Fence,
    pub acquired: vk::Semaphore,
    /// Start of the frame, end of the scene pass, end of the overlay pass.
    pub timestamps: Option<TimestampQueries>,
    pub statistics: Option<PipelineStatisticsQuery>,
    /// Whether this slot's queries hold results (it was submitted at least once).
    pub submitted: bool,
    pub depth: Option<Image>,
    pub msaa: Option<Image>,
}

/// The slots, their command pool, and the screenshot readback buffer.
pub struct Frames {
    ctx: Arc<Context>,
    pub pool: vk::CommandPool,
    pub slots: Vec<Slot>,
    pub readback: Option<Buffer>,
}

impl Frames {
    pub fn new(ctx: &Arc<Context>) -> Result<Self> {
        let d = ctx.device();
        let info = vk::CommandPoolCreateInfo::default()
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER)
            .queue_family_index(ctx.queue_family_index());
        // SAFETY: plain object creation on a live device.
        let pool = unsafe { d.create_command_pool(&info, None) }.map_err(|e| vk_err("vkCreateCommandPool", e))?;
        let mut frames = Frames {
            ctx: ctx.clone(),
            pool,
            slots: Vec::new(),
            readback: None,
        };
        for i in 0..FRAMES_IN_FLIGHT {
            let slot = frames.slot(i)?;
            frames.slots.push(slot);
        }
        Ok(frames)
    }

    fn slot(&self, i: u32) -> Result<Slot> {
        let d = self.ctx.device();
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool belongs to this device and only this thread uses it.
        let cmd = unsafe { d.allocate_command_buffers(&alloc) }.map_err(|e| vk_err("vkAllocateCommandBuffers", e))?[0];
        let signalled = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
        // SAFETY: plain object creation on a live device.
        let fence = unsafe { d.create_fence(&signalled, None) }.map_err(|e| vk_err("vkCreateFence", e))?;
        // SAFETY: as above.
        let acquired = unsafe { d.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }
            .map_err(|e| vk_err("vkCreateSemaphore", e))?;
        self.ctx.set_name(cmd, &format!("show.frame{i}"));
        Ok(Slot {
            cmd,
            fence,
            acquired,
            timestamps: TimestampQueries::new(&self.ctx, &format!("show.frame{i}.timestamps"), 3)?,
            statistics: PipelineStatisticsQuery::new(&self.ctx, &format!("show.frame{i}.statistics"), 1)?,
            submitted: false,
            depth: None,
            msaa: None,
        })
    }

    /// Waits until slot `i`'s last frame has completed on the GPU.
    pub fn wait(&self, i: usize) -> Result<()> {
        // SAFETY: the fence belongs to this device.
        unsafe {
            self.ctx
                .device()
                .wait_for_fences(&[self.slots[i].fence], true, u64::MAX)
        }
        .map_err(|e| vk_err("vkWaitForFences", e))
    }

    /// Waits for every slot (before anything they use is destroyed).
    pub fn wait_all(&self) -> Result<()> {
        (0..self.slots.len()).try_for_each(|i| self.wait(i))
    }

    /// Depth (and MSAA colour) attachments of `extent` for every slot; the slots must be idle.
    pub fn make_attachments(
        &mut self,
        extent: vk::Extent2D,
        format: vk::Format,
        samples: vk::SampleCountFlags,
    ) -> Result<()> {
        for (i, s) in self.slots.iter_mut().enumerate() {
            s.depth = Some(Image::depth_target_msaa(
                &self.ctx,
                &format!("show.frame{i}.depth"),
                extent.width,
                extent.height,
                samples,
            )?);
            s.msaa = if samples == vk::SampleCountFlags::TYPE_1 {
                None
            } else {
                Some(Image::new(
                    &self.ctx,
                    &ImageDesc {
                        name: &format!("show.frame{i}.msaa"),
                        width: extent.width,
                        height: extent.height,
                        format,
                        usage: vk::ImageUsageFlags::COLOR_ATTACHMENT,
                        mip_levels: 1,
                        samples,
                        cube: false,
                    },
                )?)
            };
        }
        Ok(())
    }

    /// A host-visible buffer of at least `bytes` for a screenshot.
    pub fn readback(&mut self, bytes: u64) -> Result<&Buffer> {
        if self.readback.as_ref().is_none_or(|b| b.size() < bytes) {
            self.readback = Some(Buffer::new(
                &self.ctx,
                &BufferDesc {
                    name: "show.screenshot",
                    size: bytes,
                    usage: vk::BufferUsageFlags::TRANSFER_DST,
                    location: tessera_vk::gpu_allocator::MemoryLocation::GpuToCpu,
                },
            )?);
        }
        Ok(self.readback.as_ref().expect("made above"))
    }

    /// Submits slot `i`'s command buffer: waits for its acquire semaphore before colour output,
    /// signals `rendered` and the slot's fence.
    pub fn submit(&mut self, i: usize, rendered: vk::Semaphore) -> Result<()> {
        let s = &mut self.slots[i];
        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(s.acquired)
            .stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)];
        let signals = [vk::SemaphoreSubmitInfo::default()
            .semaphore(rendered)
            .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(s.cmd)];
        let submit = vk::SubmitInfo2::default()
            .wait_semaphore_infos(&waits)
            .command_buffer_infos(&cmds)
            .signal_semaphore_infos(&signals);
        let d = self.ctx.device();
        // SAFETY: the fence is unsignalled only between this reset and the submit below.
        unsafe { d.reset_fences(&[s.fence]) }.map_err(|e| vk_err("vkResetFences", e))?;
        let _queue = self.ctx.lock_queue();
        // SAFETY: the queue is locked; cmd has ended recording.
        unsafe { d.queue_submit2(self.ctx.raw_queue(), &[submit], s.fence) }
            .map_err(|e| vk_err("vkQueueSubmit2", e))?;
        s.submitted = true;
        Ok(())
    }
}

impl Drop for Frames {
    fn drop(&mut self) {
        if let Err(e) = self.wait_all() {
            log::error!("waiting for the last frames: {e}");
        }
        let d = self.ctx.device();
        for s in &self.slots {
            // SAFETY: the fences were waited on above: nothing pending uses these.
            unsafe { d.destroy_fence(s.fence, None) };
            // SAFETY: as above.
            unsafe { d.destroy_semaphore(s.acquired, None) };
        }
        // SAFETY: no command buffer from the pool is pending (waited above).
        unsafe { d.destroy_command_pool(self.pool, None) };
    }
}

/// The swapchain image `from` → `to` layout, waiting for (and making visible to) colour output
/// or transfers as the layouts say.
pub fn colour_barrier(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    from: vk::ImageLayout,
    to: vk::ImageLayout,
) {
    let stage_access = |l: vk::ImageLayout, dst: bool| match l {
        vk::ImageLayout::TRANSFER_SRC_OPTIMAL => (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_READ),
        vk::ImageLayout::PRESENT_SRC_KHR => (vk::PipelineStageFlags2::BOTTOM_OF_PIPE, vk::AccessFlags2::NONE),
        vk::ImageLayout::UNDEFINED => (vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT, vk::AccessFlags2::NONE),
        _ => (
            vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            if dst {
                vk::AccessFlags2::COLOR_ATTACHMENT_WRITE | vk::AccessFlags2::COLOR_ATTACHMENT_READ
            } else {
                vk::AccessFlags2::COLOR_ATTACHMENT_WRITE
            },
        ),
    };
    let (src_stage, src_access) = stage_access(from, false);
    let (dst_stage, dst_access) = stage_access(to, true);
    tessera_vk::image_barrier(
        ctx,
        cmd,
        &[ImageBarrier {
            image,
            aspect: vk::ImageAspectFlags::COLOR,
            old_layout: from,
            new_layout: to,
            src_stage,
            src_access,
            dst_stage,
            dst_access,
            mip_levels: 1,
        }],
    );
}

/// Depth (and MSAA colour) to attachment layouts, contents discarded.
pub fn attachment_barriers(ctx: &Context, cmd: vk::CommandBuffer, slot: &Slot) {
    let tests = vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
    let depth_rw = vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ;
    let mut barriers = Vec::with_capacity(2);
    if let Some(d) = &slot.depth {
        barriers.push(ImageBarrier {
            image: d.raw(),
            aspect: vk::ImageAspectFlags::DEPTH,
            old_layout: vk::ImageLayout::UNDEFINED,
            new_layout: vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            src_stage: tests,
            src_access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
            dst_stage: tests,
            dst_access: depth_rw,
            mip_levels: 1,
        });
    }
    if let Some(m) = &slot.msaa {
        barriers.push(ImageBarrier {
            image: m.raw(),
            aspect: vk::ImageAspectFlags::COLOR,
            old_layout: vk::ImageLayout::UNDEFINED,
            new_layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            src_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
            dst_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            dst_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
            mip_levels: 1,
        });
    }
    tessera_vk::image_barrier(ctx, cmd, &barriers);
}

/// Begins the scene pass into `view` (through the slot's MSAA image when it has one), colour
/// cleared to `clear`, depth to `far_depth`.
pub fn begin_scene_pass(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    slot: &Slot,
    view: vk::ImageView,
    extent: vk::Extent2D,
    clear: [f32; 4],
    far_depth: f32,
) {
    let clear_color = vk::ClearValue {
        color: vk::ClearColorValue { float32: clear },
    };
    let colour = vk::RenderingAttachmentInfo::default()
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .clear_value(clear_color);
    let colour = [match &slot.msaa {
        None => colour.image_view(view).store_op(vk::AttachmentStoreOp::STORE),
        Some(m) => colour
            .image_view(m.view())
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .resolve_mode(vk::ResolveModeFlags::AVERAGE)
            .resolve_image_view(view)
            .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
    }];
    let depth = vk::RenderingAttachmentInfo::default()
        .image_view(slot.depth.as_ref().map_or(vk::ImageView::null(), |d| d.view()))
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::DONT_CARE)
        .clear_value(vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: far_depth,
                stencil: 0,
            },
        });
    let info = vk::RenderingInfo::default()
        .render_area(full(extent))
        .layer_count(1)
        .color_attachments(&colour)
        .depth_attachment(&depth);
    // SAFETY: the attachments are in the layouts named; cmd is recording outside a pass.
    unsafe { ctx.device().cmd_begin_rendering(cmd, &info) };
}

/// Begins the overlay pass: the swapchain image loaded, no depth.
pub fn begin_overlay_pass(ctx: &Context, cmd: vk::CommandBuffer, view: vk::ImageView, extent: vk::Extent2D) {
    let colour = [vk::RenderingAttachmentInfo::default()
        .image_view(view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::LOAD)
        .store_op(vk::AttachmentStoreOp::STORE)];
    let info = vk::RenderingInfo::default()
        .render_area(full(extent))
        .layer_count(1)
        .color_attachments(&colour);
    // SAFETY: the image is in colour-attachment layout; cmd is recording outside a pass.
    unsafe { ctx.device().cmd_begin_rendering(cmd, &info) };
}

/// Copies the swapchain image (in `TRANSFER_SRC_OPTIMAL`) into `buffer`, tightly packed.
pub fn copy_to_buffer(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    extent: vk::Extent2D,
    buffer: vk::Buffer,
) {
    let region = vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D {
            width: extent.width,
            height: extent.height,
            depth: 1,
        });
    // SAFETY: the image is in TRANSFER_SRC_OPTIMAL; the buffer holds width × height × 4 bytes.
    unsafe {
        ctx.device()
            .cmd_copy_image_to_buffer(cmd, image, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, buffer, &[region])
    };
}

/// The whole of `extent`.
pub fn full(extent: vk::Extent2D) -> vk::Rect2D {
    vk::Rect2D {
        offset: vk::Offset2D { x: 0, y: 0 },
        extent,
    }
}
