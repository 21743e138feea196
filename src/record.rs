//! Record anywhere: [`GpuScene::record`] draws a prepared scene into a command buffer the caller
//! owns, inside a rendering pass the caller began. It allocates, uploads and creates nothing:
//! per-frame data goes into the frame slot's host-visible buffers.

use glam::{DVec3, Mat4, Vec3};
use tessera_pipelines::draw::{self, DrawCounts};
use tessera_pipelines::gpu::{box_outside, frustum_planes, FrameUniforms, Light, MAX_LIGHTS};
use tessera_pipelines::Pass;
use tessera_vk::vk;

use crate::prepare::{map_part_rule, GpuScene};
use crate::scene::{Camera, Scene};
use crate::{Error, Result};

/// What one frame needs: which slot, the camera, the area drawn, and the lighting.
#[derive(Debug, Clone, Copy)]
pub struct FrameParams<'a> {
    /// The frame-in-flight slot, `0..frames_in_flight`. Slot `i` must not be used again until
    /// the frame that last used it has completed on the GPU.
    pub slot: u32,
    /// World to view space for positions relative to [`FrameParams::origin`]: `view · (p −
    /// origin)`. With `origin` at the eye, `view` is a rotation and nothing large reaches the
    /// GPU (camera-relative rendering: a scene 10⁵ m from the world origin keeps its precision).
    /// An engine with its own world-space view matrix leaves `origin` at zero.
    pub view: Mat4,
    /// The world point that `view`'s origin stands for (double precision).
    pub origin: DVec3,
    /// Right-handed, y-up, depth 0..1: [`tessera_pipelines::gpu::projection`], or
    /// [`tessera_pipelines::gpu::projection_reversed_z`] with a `GREATER` target.
    pub proj: Mat4,
    /// The area drawn, in pixels of the attachment. Tessera flips y with a negative viewport
    /// height inside it (see [`tessera_pipelines::viewport`]).
    pub viewport: vk::Rect2D,
    pub scissor: vk::Rect2D,
    /// At most [`tessera_pipelines::gpu::MAX_LIGHTS`] point lights; more are ignored.
    pub lights: &'a [Light],
    /// The ambient light `s_a`: a uniform environment's radiance, or the sky's.
    pub ambient: Vec3,
    /// The ground's radiance for a sky/ground hemisphere environment around +y; `None`: uniform.
    pub ambient_ground: Option<Vec3>,
}

impl<'a> FrameParams<'a> {
    /// The scene's own camera, lights and ambient term, drawing all of a `width × height` target.
    pub fn from_scene(scene: &'a Scene, width: u32, height: u32) -> Self {
        Self::from_camera(scene, &scene.camera, width, height)
    }

    /// The scene's lights and ambient term seen through `camera` (an engine's moving camera:
    /// one per frame), drawing all of a `width × height` target. For a reversed-Z target, set
    /// `proj` to [`Camera::projection_reversed_z`] afterwards.
    pub fn from_camera(scene: &'a Scene, camera: &Camera, width: u32, height: u32) -> Self {
        let area = vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent: vk::Extent2D { width, height },
        };
        FrameParams {
            slot: 0,
            view: camera.view_relative(),
            origin: camera.position,
            proj: camera.projection(width as f32 / height as f32),
            viewport: area,
            scissor: area,
            lights: &scene.lights,
            ambient: scene.ambient,
            ambient_ground: scene.ambient_ground,
        }
    }
}

/// The viewport for `area`, flipped to y-up as [`tessera_pipelines::viewport`] does.
pub fn map_viewport(area: vk::Rect2D) -> vk::Viewport {
    let mut v = tessera_pipelines::viewport(area.extent.width, area.extent.height);
    v.x += area.offset.x as f32;
    v.y += area.offset.y as f32;
    v
}

impl GpuScene {
    /// Records the scene into `cmd`, which must be recording inside a dynamic rendering pass
    /// whose attachments match the [`TargetDesc`](tessera_pipelines::TargetDesc) the scene was
    /// prepared for. It sets the viewport, scissor and every binding it uses; afterwards the
    /// engine must rebind its own state.
    ///
    /// Objects entirely outside the view are skipped on the CPU; patches outside it are culled
    /// in the hull stage.
    pub fn record(&mut self, cmd: vk::CommandBuffer, params: &FrameParams<'_>) -> Result<DrawCounts> {
        let slot = params.slot as usize;
        if slot >= self.slots.len() {
            return Err(Error::SlotOutOfRange {
                slot: params.slot,
                frames_in_flight: self.slots.len() as u32,
            });
        }
        let frame = self.frame_uniforms(params);
        self.write_slot(slot, &frame, params)?;
        self.gather_draws(params);
        Ok(self.bind_and_draw(cmd, slot, params))
    }

    /// Records the compute passes of every subdivided object for this frame's camera into
    /// `cmd`, which must be recording outside any rendering pass, before the pass that
    /// [`GpuScene::record`]s the same `params`. It splits and merges each tree against the
    /// camera and writes the leaf draw's arguments, with the barriers the draw needs after it.
    /// For a scene with nothing subdivided it records nothing. It binds compute pipelines and
    /// sets; afterwards the engine must rebind its own compute state.
    ///
    /// Trees carry over from frame to frame, so frames must reach the GPU in the order they
    /// were recorded, on one queue.
    pub fn record_compute(&mut self, cmd: vk::CommandBuffer, params: &FrameParams<'_>) -> Result<()> {
        if self.trees.trees.is_empty() {
            return Ok(());
        }
        if params.slot as usize >= self.slots.len() {
            return Err(Error::SlotOutOfRange {
                slot: params.slot,
                frames_in_flight: self.slots.len() as u32,
            });
        }
        let frame = self.frame_uniforms(params);
        for t in &mut self.trees.trees {
            let part = &self.parts[t.part];
            let rule = map_part_rule(&frame, part, part.model_relative(params.origin), t.target_px);
            t.subdivider.record_update(cmd, params.slot, &rule)?;
        }
        Ok(())
    }

    /// Brings every tree to the fixed point of `params`' camera, waiting for the GPU: as many
    /// updates as the deepest tree has levels (each update splits a leaf at most one level),
    /// in one submission. For a still camera (offscreen renders, tests) before the frames;
    /// a moving camera instead converges over frames, one update each.
    pub fn settle_subdivision(&mut self, params: &FrameParams<'_>) -> Result<()> {
        let Some(levels) = self.trees.trees.iter().map(|t| t.subdivider.max_depth()).max() else {
            return Ok(());
        };
        let ctx = self.ctx.clone();
        let mut failed = None;
        ctx.submit_and_wait("tessera.subdivision.settle", |cmd| {
            for _ in 0..levels {
                if let Err(e) = self.record_compute(cmd, params) {
                    failed = Some(e);
                    break;
                }
            }
            Ok(())
        })?;
        failed.map_or(Ok(()), Err)
    }

    /// Leaves per subdivided object, as the GPU holds them now (waits for the queue; for
    /// `--stats` and tests), in part order.
    pub fn subdivision_leaves(&self) -> Result<Vec<u32>> {
        let mut out = Vec::with_capacity(self.trees.trees.len());
        for t in &self.trees.trees {
            out.push(t.subdivider.read_back()?.draw_vertices / 3);
        }
        Ok(out)
    }

    /// The frame block: camera, lights moved with the origin, ambient and tone map.
    fn frame_uniforms(&self, params: &FrameParams<'_>) -> FrameUniforms {
        let extent = params.viewport.extent;
        // Lights move with the origin too (on the stack: recording does not allocate).
        let mut lights = [Light::point(Vec3::ZERO, Vec3::ZERO, Vec3::ZERO); MAX_LIGHTS];
        let n_lights = params.lights.len().min(MAX_LIGHTS);
        for (l, given) in lights.iter_mut().zip(params.lights) {
            *l = *given;
            l.position = (given.position.as_dvec3() - params.origin).as_vec3();
        }
        let mut frame = FrameUniforms::from_matrices(
            params.view,
            params.proj,
            extent.width,
            extent.height,
            params.ambient,
            &lights[..n_lights],
            self.wire_color,
        );
        frame.tone = self.tone;
        frame.ground_light = match params.ambient_ground {
            Some(g) => g.extend(1.0).to_array(),
            None => [0.0; 4],
        };
        frame
    }

    /// Writes the frame block and every object's origin-relative model matrix into `slot`.
    fn write_slot(&mut self, slot: usize, frame: &FrameUniforms, params: &FrameParams<'_>) -> Result<()> {
        for (od, part) in self.objects.iter_mut().zip(&self.parts) {
            od.model = part.model_relative(params.origin).to_cols_array_2d();
        }
        let s = &mut self.slots[slot];
        s.frame.write(0, bytemuck::bytes_of(frame))?;
        if !self.objects.is_empty() {
            s.objects.write(0, bytemuck::cast_slice(&self.objects))?;
        }
        Ok(())
    }

    /// The frame's draws into the scratch lists, without allocating: parts outside the view
    /// culled on the CPU; opaque draws by pipeline rank, blended ones farthest first, overlays
    /// last.
    fn gather_draws(&mut self, params: &FrameParams<'_>) {
        let planes = frustum_planes(params.proj * params.view);
        // The eye in the origin-relative space the parts are placed in.
        let eye = params.view.inverse().w_axis.truncate();
        self.scratch.clear();
        self.scratch_overlay.clear();
        self.scratch_blend.clear();
        for (i, (part, pd)) in self.parts.iter().zip(&self.part_draws).enumerate() {
            let culled = pd.never_seen
                || part
                    .bounds_relative(params.origin)
                    .is_some_and(|(lo, hi)| box_outside(&planes, lo, hi));
            self.culled[i] = culled;
            if culled {
                continue;
            }
            let blended = part.effects.shading.alpha == tessera_pipelines::Alpha::Blend;
            for (pass, d) in &pd.draws {
                if *pass == Pass::WireOverlay {
                    self.scratch_overlay.push(*d);
                } else if blended {
                    let centre = part
                        .bounds_relative(params.origin)
                        .map(|(lo, hi)| 0.5 * (lo + hi))
                        .unwrap_or(Vec3::ZERO);
                    self.scratch_blend.push((centre.distance(eye), *d));
                } else {
                    self.scratch.push(*d);
                }
            }
        }
        // Draw in pipeline order so each pipeline is bound once, and in part order within one
        // (an in-place sort: recording must not allocate); overlays last, over the surfaces.
        // Keys stable from run to run (never the raw handle, a heap address): the same scene
        // draws in the same order, so overlapping objects give the same pixels every run.
        let rank = &self.pipeline_rank;
        self.scratch.sort_unstable_by_key(|d| {
            (
                rank.get(&d.pipeline).copied().unwrap_or(u32::MAX),
                d.object_index,
                d.first_index,
            )
        });
        // Blended parts after every opaque one, farthest first (glTF BLEND: per primitive).
        self.scratch_blend
            .sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.object_index.cmp(&b.1.object_index)));
        self.scratch.extend(self.scratch_blend.iter().map(|(_, d)| *d));
        self.scratch.extend_from_slice(&self.scratch_overlay);
    }

    /// Sets viewport, scissor and set 0, then records the gathered draws.
    fn bind_and_draw(&self, cmd: vk::CommandBuffer, slot: usize, params: &FrameParams<'_>) -> DrawCounts {
        let d = self.ctx.device();
        let shared = self.shared.clone();
        let pipelines = shared.pipelines();
        let layouts = pipelines.layouts();
        // SAFETY: the pipelines declare viewport and scissor as dynamic state; cmd is recording.
        unsafe { d.cmd_set_viewport(cmd, 0, &[map_viewport(params.viewport)]) };
        // SAFETY: as above.
        unsafe { d.cmd_set_scissor(cmd, 0, &[params.scissor]) };
        // SAFETY: the slot's set matches set 0 of the shared layout and lives as long as the scene.
        unsafe {
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                layouts.pipeline,
                0,
                &[self.slots[slot].set],
                &[],
            )
        };
        if let Some(e) = &self.environment {
            // SAFETY: the set matches set 3 of the shared layout and lives as long as the scene.
            unsafe {
                d.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, layouts.pipeline, 3, &[e.set], &[])
            };
        }
        draw::record(&self.ctx, cmd, layouts, &self.scratch, self.max_evaluations_per_draw)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viewports_flip_inside_their_area() {
        let v = map_viewport(vk::Rect2D {
            offset: vk::Offset2D { x: 10, y: 20 },
            extent: vk::Extent2D { width: 100, height: 50 },
        });
        assert_eq!((v.x, v.y, v.width, v.height), (10.0, 70.0, 100.0, -50.0));
        assert_eq!((v.min_depth, v.max_depth), (0.0, 1.0));
    }
}
