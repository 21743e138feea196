//! One window frame: wait for the slot, read its numbers, acquire, prepare what is pending,
//! record the scene pass (both halves when split), copy a screenshot, record the overlay,
//! submit and present; then the swapchain is remade where it went stale.

use std::time::Instant;

use tessera::FrameParams;
use tessera_vk::vk;
use winit::event_loop::ActiveEventLoop;

use super::App;
use crate::frame::{self, FRAMES_IN_FLIGHT};
use crate::overlay::{Live, Panel};
use crate::swapchain::{vk_err, Swapchain};
use crate::Result;

impl App {
    /// Draws one frame (a redraw request).
    pub(super) fn frame(&mut self, _el: &ActiveEventLoop) -> Result<()> {
        if self.win.as_ref().is_some_and(|w| w.stale || w.swapchain.is_none()) {
            self.recreate_swapchain()?;
        }
        let Some(extent) = self.win.as_ref().and_then(|w| w.swapchain.as_ref()).map(|s| s.extent) else {
            return Ok(()); // minimised
        };
        let slot = (self.frame_no % FRAMES_IN_FLIGHT as u64) as usize;
        self.wait_slot(slot)?;
        let win = self.win.as_mut().expect("checked above");
        let sc = win.swapchain.as_ref().expect("checked above");
        let Some((image, suboptimal)) = sc.acquire(win.frames.slots[slot].acquired)? else {
            win.stale = true;
            return Ok(());
        };
        let edits = self.build_overlay()?;
        let cmd = self.begin(slot)?;
        self.prepare_pending(cmd)?;
        let shot = self.record_frame(cmd, slot, image, extent)?;
        let win = self.win.as_mut().expect("checked above");
        // SAFETY: cmd is recording and outside any pass.
        unsafe { self.ctx.device().end_command_buffer(cmd) }.map_err(|e| vk_err("vkEndCommandBuffer", e))?;
        let sc = win.swapchain.as_ref().expect("checked above");
        win.frames.submit(slot, sc.rendered[image as usize])?;
        self.frame_no += 1;
        self.slot_frames[slot] = self.frame_no;
        let presented = sc.present(image)?;
        win.stale |= suboptimal || !presented;
        if let Some(path) = shot {
            self.finish_screenshot(slot, &path, extent)?;
        }
        self.apply(edits);
        Ok(())
    }

    /// Waits for `slot`'s last frame, reads its queries into the live numbers and frees what
    /// only frames up to it used.
    fn wait_slot(&mut self, slot: usize) -> Result<()> {
        let win = self.win.as_mut().expect("a window");
        win.frames.wait(slot)?;
        let done = self.slot_frames[slot];
        // Slots alternate: the other slot's frames before this one were waited on already, so
        // every frame up to `done` has completed.
        self.completed = self.completed.max(done);
        let s = &win.frames.slots[slot];
        if s.submitted {
            if let Some(ts) = &s.timestamps {
                let ns = ts.read_ns()?;
                Live::push(&mut self.live.gpu_ms, (ns[1] - ns[0]) / 1e6);
                Live::push(&mut self.live.overlay_gpu_ms, (ns[2] - ns[1]) / 1e6);
            }
            if let Some(q) = &s.statistics {
                let p = q.read(0)?;
                self.live.triangles = p.clipping_invocations;
                self.live.patches = p.tessellation_control_shader_patches;
                self.live.evaluations = p.tessellation_evaluation_shader_invocations;
                self.live.vertices = p.vertex_shader_invocations;
            }
        }
        let completed = self.completed;
        self.garbage.retain(|(f, _)| *f > completed);
        // The allocator's report lists every allocation: read it twice a second, not every frame.
        if self.frame_no % 30 == 0 {
            self.live.gpu_memory_bytes = self.ctx.memory_report().allocated_bytes;
        }
        let now = Instant::now();
        if let Some(last) = self.last_frame.replace(now) {
            let dt = now - last;
            Live::push(&mut self.live.frame_ms, dt.as_secs_f64() * 1e3);
            if self.script.is_none() {
                self.fly(dt.as_secs_f64().min(0.1));
            }
        }
        self.live.frames = self.frame_no;
        Ok(())
    }

    fn build_overlay(&mut self) -> Result<Vec<crate::overlay::Edit>> {
        let samples: Vec<u32> = tessera_vk::conv::map_sample_counts_list(self.ctx.caps().framebuffer_sample_counts);
        let panel = Panel {
            live: &self.live,
            doc: &self.doc,
            scene: &self.scene,
            error: self.error.as_deref(),
            split: self.split.as_deref(),
            samples: &samples,
            device: &self.ctx.caps().device_name,
        };
        let win = self.win.as_mut().expect("a window");
        win.overlay
            .build(&win.window, win.frames.pool, self.frame_no, self.completed, &panel)
    }

    fn begin(&mut self, slot: usize) -> Result<vk::CommandBuffer> {
        let win = self.win.as_ref().expect("a window");
        let cmd = win.frames.slots[slot].cmd;
        let d = self.ctx.device();
        // SAFETY: the slot's fence was waited on: cmd is not pending.
        unsafe { d.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty()) }
            .map_err(|e| vk_err("vkResetCommandBuffer", e))?;
        let begin = vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: cmd is in the initial state.
        unsafe { d.begin_command_buffer(cmd, &begin) }.map_err(|e| vk_err("vkBeginCommandBuffer", e))?;
        Ok(cmd)
    }

    /// The scene pass, the screenshot copy, the overlay pass and the layout for present;
    /// returns the screenshot path when one was copied.
    fn record_frame(
        &mut self,
        cmd: vk::CommandBuffer,
        slot: usize,
        image: u32,
        extent: vk::Extent2D,
    ) -> Result<Option<std::path::PathBuf>> {
        let ctx = self.ctx.clone();
        let win = self.win.as_ref().expect("a window");
        let sc = win.swapchain.as_ref().expect("a swapchain");
        let (img, view) = (sc.images[image as usize], sc.views[image as usize]);
        let s = &win.frames.slots[slot];
        if let Some(ts) = &s.timestamps {
            ts.reset(cmd);
        }
        if let Some(q) = &s.statistics {
            q.reset(cmd);
        }
        frame::colour_barrier(
            &ctx,
            cmd,
            img,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        );
        frame::attachment_barriers(&ctx, cmd, s);
        if let Some(ts) = &s.timestamps {
            ts.write(cmd, vk::PipelineStageFlags2::TOP_OF_PIPE, 0);
        }
        if let Some(q) = &s.statistics {
            q.begin(cmd, 0);
        }
        // Compute subdivision before the pass that draws its leaves (nothing where none is).
        self.for_each_side(slot, extent, |gpu, p| gpu.record_compute(cmd, p))?;
        let s = &self.win.as_ref().expect("a window").frames.slots[slot];
        let bg = self.scene.background;
        let far = self.left.as_ref().map_or(1.0, |l| l.gpu.target().far_depth());
        frame::begin_scene_pass(&ctx, cmd, s, view, extent, [bg.x, bg.y, bg.z, 1.0], far);
        let recorded = self.record_scenes(cmd, slot, extent);
        // SAFETY: matches the begin above (also after a recording error, so cmd can end).
        unsafe { ctx.device().cmd_end_rendering(cmd) };
        recorded?;
        let win = self.win.as_ref().expect("a window");
        let s = &win.frames.slots[slot];
        if let Some(q) = &s.statistics {
            q.end(cmd, 0);
        }
        if let Some(ts) = &s.timestamps {
            ts.write(cmd, vk::PipelineStageFlags2::BOTTOM_OF_PIPE, 1);
        }
        let shot = self.pending_shot.take();
        if shot.is_some() {
            self.copy_screenshot(cmd, img, extent)?;
        }
        let win = self.win.as_mut().expect("a window");
        frame::begin_overlay_pass(&ctx, cmd, view, extent);
        let drawn = win.overlay.record(cmd, extent);
        // SAFETY: matches begin_overlay_pass.
        unsafe { ctx.device().cmd_end_rendering(cmd) };
        drawn?;
        if let Some(ts) = &win.frames.slots[slot].timestamps {
            ts.write(cmd, vk::PipelineStageFlags2::BOTTOM_OF_PIPE, 2);
        }
        frame::colour_barrier(
            &ctx,
            cmd,
            img,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            vk::ImageLayout::PRESENT_SRC_KHR,
        );
        Ok(shot)
    }

    /// Records the left half (the whole view unless split) and the right half.
    fn record_scenes(&mut self, cmd: vk::CommandBuffer, slot: usize, extent: vk::Extent2D) -> Result<()> {
        let t = Instant::now();
        self.for_each_side(slot, extent, |gpu, p| gpu.record(cmd, p).map(|_| ()))?;
        self.live.record_ms = t.elapsed().as_secs_f64() * 1e3;
        Ok(())
    }

    /// Calls `f` with each shown scene and its frame parameters: the left half (the whole view
    /// unless split) and the right half, through the one camera.
    fn for_each_side(
        &mut self,
        slot: usize,
        extent: vk::Extent2D,
        mut f: impl FnMut(&mut tessera::GpuScene, &FrameParams<'_>) -> tessera::Result<()>,
    ) -> Result<()> {
        let split = self.right.is_some();
        let half = if split { (extent.width / 2).max(1) } else { extent.width };
        let camera = self.controller.camera;
        let mut halves = [
            (self.left.as_mut(), 0u32, half),
            (self.right.as_mut(), half, extent.width - half),
        ];
        for (side, x, w) in halves.iter_mut() {
            let Some(side) = side else { continue };
            if *w == 0 {
                continue;
            }
            let mut p = FrameParams::from_camera(&side.scene, &camera, *w, extent.height);
            p.slot = slot as u32;
            let area = vk::Rect2D {
                offset: vk::Offset2D { x: *x as i32, y: 0 },
                extent: vk::Extent2D {
                    width: *w,
                    height: extent.height,
                },
            };
            p.viewport = area;
            p.scissor = area;
            f(&mut side.gpu, &p)?;
        }
        Ok(())
    }

    /// Remakes the swapchain (after the device is idle) and, where its format changed, the
    /// scenes.
    pub(super) fn recreate_swapchain(&mut self) -> Result<()> {
        let ctx = self.ctx.clone();
        let win = self.win.as_mut().expect("a window");
        win.frames.wait_all()?;
        // The frames' fences cover their submissions, not the presents that wait on the old
        // swapchain's `rendered` semaphores: only an idle device says those are done (the
        // validation layer reported VUID-vkDestroySemaphore-semaphore-01137 here, now and then,
        // on a resize under Mesa 22.3.6).
        ctx.wait_idle()?;
        let size = win.window.inner_size();
        let old = win.swapchain.take();
        let new = Swapchain::new(&ctx, &win.surface, (size.width, size.height), old.as_ref())?;
        drop(old);
        win.stale = false;
        let format_changed = new.as_ref().map(|s| s.format) != self.left.as_ref().map(|l| l.gpu.target().color_format);
        win.swapchain = new;
        if win.swapchain.is_none() {
            return Ok(()); // minimised: try again on the next redraw
        }
        self.live.swapchains += 1;
        if format_changed && self.left.is_some() {
            self.needs_prepare = true;
        }
        self.make_attachments()
    }

    /// Depth and MSAA attachments for the current swapchain and sample count.
    pub(super) fn make_attachments(&mut self) -> Result<()> {
        let Some(target) = self.target() else { return Ok(()) };
        let win = self.win.as_mut().expect("a window");
        win.frames.wait_all()?;
        let sc = win.swapchain.as_ref().expect("target() saw it");
        let (extent, format) = (sc.extent, sc.format);
        win.frames.make_attachments(extent, format, target.samples)?;
        if self
            .left
            .as_ref()
            .is_some_and(|l| l.gpu.target().samples != target.samples)
        {
            self.needs_prepare = true;
        }
        Ok(())
    }

    fn copy_screenshot(&mut self, cmd: vk::CommandBuffer, img: vk::Image, extent: vk::Extent2D) -> Result<()> {
        let ctx = self.ctx.clone();
        let win = self.win.as_mut().expect("a window");
        let bytes = extent.width as u64 * extent.height as u64 * 4;
        let buffer = win.frames.readback(bytes)?.raw();
        let (att, src) = (
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        );
        frame::colour_barrier(&ctx, cmd, img, att, src);
        frame::copy_to_buffer(&ctx, cmd, img, extent, buffer);
        frame::colour_barrier(&ctx, cmd, img, src, att);
        Ok(())
    }

    fn finish_screenshot(&mut self, slot: usize, path: &std::path::Path, extent: vk::Extent2D) -> Result<()> {
        let win = self.win.as_ref().expect("a window");
        win.frames.wait(slot)?;
        let format = win.swapchain.as_ref().map_or(vk::Format::UNDEFINED, |s| s.format);
        let buf = win.frames.readback.as_ref().expect("made by copy_screenshot");
        let img = crate::shot::map_pixels(format, extent.width, extent.height, buf.read()?)
            .ok_or_else(|| crate::Error::Surface(format!("cannot read back a {format:?} swapchain image")))?;
        crate::shot::write(path, &img, &self.doc, &self.controller.camera)?;
        log::info!(
            "wrote {} and {}",
            path.display(),
            crate::shot::toml_path(path).display()
        );
        Ok(())
    }
}
