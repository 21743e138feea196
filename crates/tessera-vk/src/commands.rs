//! Barriers and the synchronous submit path (record, submit, wait on a fence).

use ash::vk;

use crate::context::Context;
use crate::error::{Result, VkResultExt};

/// One image layout transition (synchronization2).
#[derive(Debug, Clone, Copy)]
pub struct ImageBarrier {
    pub image: vk::Image,
    pub aspect: vk::ImageAspectFlags,
    pub old_layout: vk::ImageLayout,
    pub new_layout: vk::ImageLayout,
    pub src_stage: vk::PipelineStageFlags2,
    pub src_access: vk::AccessFlags2,
    pub dst_stage: vk::PipelineStageFlags2,
    pub dst_access: vk::AccessFlags2,
    pub mip_levels: u32,
}

/// Records `barriers` into `cmd`.
pub fn image_barrier(ctx: &Context, cmd: vk::CommandBuffer, barriers: &[ImageBarrier]) {
    let raw: Vec<vk::ImageMemoryBarrier2> = barriers
        .iter()
        .map(|b| {
            vk::ImageMemoryBarrier2::default()
                .image(b.image)
                .old_layout(b.old_layout)
                .new_layout(b.new_layout)
                .src_stage_mask(b.src_stage)
                .src_access_mask(b.src_access)
                .dst_stage_mask(b.dst_stage)
                .dst_access_mask(b.dst_access)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .subresource_range(
                    vk::ImageSubresourceRange::default()
                        .aspect_mask(b.aspect)
                        .base_mip_level(0)
                        .level_count(b.mip_levels.max(1))
                        .base_array_layer(0)
                        .layer_count(vk::REMAINING_ARRAY_LAYERS),
                )
        })
        .collect();
    let dep = vk::DependencyInfo::default().image_memory_barriers(&raw);
    // SAFETY: cmd is in the recording state and the images are live.
    unsafe { ctx.device().cmd_pipeline_barrier2(cmd, &dep) };
}

impl Context {
    /// Records commands with `record`, submits them to the queue and waits for completion.
    ///
    /// This is the synchronous path used for uploads, readback and offscreen frames: nothing
    /// submitted here is still running when it returns.
    pub fn submit_and_wait<T>(&self, name: &str, record: impl FnOnce(vk::CommandBuffer) -> Result<T>) -> Result<T> {
        let device = self.device();
        let pool_guard = self.command_pool()?;
        let pool = (*pool_guard).expect("created by command_pool()");
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool belongs to this device and is locked for this thread.
        let cmd = unsafe { device.allocate_command_buffers(&alloc) }.call("vkAllocateCommandBuffers")?[0];
        self.set_name(cmd, name);
        let result = self.record_and_submit(cmd, record);
        // SAFETY: the fence wait in record_and_submit (or a failed submit) means cmd is not pending.
        unsafe { device.free_command_buffers(pool, &[cmd]) };
        result
    }

    fn record_and_submit<T>(
        &self,
        cmd: vk::CommandBuffer,
        record: impl FnOnce(vk::CommandBuffer) -> Result<T>,
    ) -> Result<T> {
        let device = self.device();
        let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: cmd was just allocated and is in the initial state.
        unsafe { device.begin_command_buffer(cmd, &begin) }.call("vkBeginCommandBuffer")?;
        let value = record(cmd);
        // SAFETY: cmd is recording; ending it even after a recording error returns it to a known state.
        let end = unsafe { device.end_command_buffer(cmd) }.call("vkEndCommandBuffer");
        let value = value?;
        end?;
        // SAFETY: creating a fence on a live device.
        let fence = unsafe { device.create_fence(&vk::FenceCreateInfo::default(), None) }.call("vkCreateFence")?;
        self.set_name(fence, "tessera.submit_fence");
        let cmds = [cmd];
        let submit = vk::SubmitInfo::default().command_buffers(&cmds);
        let submitted = {
            let _queue = self.lock_queue();
            self.note_submit();
            // SAFETY: the queue is externally synchronised by the lock; cmd is executable.
            unsafe { device.queue_submit(self.raw_queue(), &[submit], fence) }.call("vkQueueSubmit")
        };
        let waited = submitted.and_then(|_| {
            // SAFETY: the fence was submitted above.
            unsafe { device.wait_for_fences(&[fence], true, u64::MAX) }.call("vkWaitForFences")
        });
        // SAFETY: the fence is either signalled or was never submitted.
        unsafe { device.destroy_fence(fence, None) };
        waited?;
        Ok(value)
    }
}
