//! An engine of its own that embeds Tessera. It owns its ash instance, device, queue,
//! gpu-allocator, debug messenger, command buffers, fences, two frames in flight, and its own
//! colour (R8G8B8A8_SRGB) and depth/stencil (D32_SFLOAT_S8_UINT) targets in its own dynamic
//! rendering pass, where it draws a box of its own depth-tested against Tessera's displaced
//! ground. Tessera only prepares the scene once and records into the engine's command buffers.
//!
//! `cargo run --example embed [SCENE.toml]` writes `target/embed/frame{0,1,2}.png`.
//! `tests/gpu/embed.rs` runs it and checks every frame against `tessera render`.
//!
//! The glue to Tessera is [`Tessera::new`], [`Tessera::record_compute`] and [`Tessera::record`]
//! in this file; everything else is the engine (`engine.rs`), which depends on nothing but
//! `tessera` (ash and gpu-allocator are re-exported).
#![allow(dead_code)]

use std::sync::Arc;

use glam::{Mat4, Vec3};
use tessera::vk;

mod engine;

use engine::{barrier, begin_pass, BoxDraw, Engine, Frames, COLOR_ASPECT, DEPTH_ASPECT, MESSAGES};

type AnyResult<T> = Result<T, Box<dyn std::error::Error>>;

// The engine's own shaders (`engine_box.vert`, `engine_box.frag` beside this file), compiled by
// the crate's build script into a table of their own: the library's table does not carry them.
include!(concat!(env!("OUT_DIR"), "/example_shaders.rs"));

/// How the engine draws.
#[derive(Debug, Clone, Copy)]
pub struct EngineOptions {
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    /// Draw the engine's own box.
    pub own_object: bool,
    /// Let Tessera draw the ground (off: the box alone, for its silhouette).
    pub tessera: bool,
    /// Depth cleared to 0, compare GREATER, infinite reversed projection.
    pub reversed_z: bool,
    /// 1 or 4 (resolved into a single-sample image before readback).
    pub samples: u32,
}

impl Default for EngineOptions {
    fn default() -> Self {
        EngineOptions {
            width: 320,
            height: 180,
            frames: 3,
            own_object: true,
            tessera: true,
            reversed_z: false,
            samples: 1,
        }
    }
}

/// What the engine saw.
pub struct EngineReport {
    pub frames: Vec<image::RgbaImage>,
    /// The camera position of each frame.
    pub cameras: Vec<Vec3>,
    /// Messages the engine's own debug messenger received (validation included), over the whole run.
    pub messages: Vec<String>,
    /// Tessera's counters and the engine allocator's live allocations, after frame 1 and after the last.
    pub counters_after_first: (tessera::stats::Counters, usize),
    pub counters_after_last: (tessera::stats::Counters, usize),
}

/// The camera of frame `i`: moving around the ground's centre.
pub fn camera_for_frame(base: Vec3, target: Vec3, i: u32) -> Vec3 {
    let r = base - target;
    (Mat4::from_rotation_y(0.12 * i as f32).transform_vector3(r)) + target + Vec3::new(0.0, -0.3 * i as f32, 0.0)
}

/// The engine's box: a unit box scaled and placed half below the ground.
pub fn box_model() -> Mat4 {
    Mat4::from_translation(Vec3::new(0.6, 0.05, 0.8)) * Mat4::from_scale(Vec3::new(0.9, 0.3, 0.6))
}

/// The glue: Tessera on the engine's device, the scene prepared once (its uploads recorded into
/// the engine's first command buffer), recorded into the engine's pass every frame.
struct Tessera {
    // Field order is drop order: the scene and its uploads before the renderer and context.
    gpu_scene: tessera::GpuScene,
    uploads: tessera::Uploads,
    renderer: tessera::Renderer,
    renderer_uploads: tessera::Uploads,
    ctx: Arc<tessera::Context>,
    reversed_z: bool,
}

impl Tessera {
    /// Wraps the engine's handles and prepares `scene`; `cmd` is recording (the first frame's).
    fn new(
        e: &Engine,
        f: &Frames,
        scene: &tessera::scene::Scene,
        reversed_z: bool,
        cmd: vk::CommandBuffer,
    ) -> AnyResult<Self> {
        let core = Engine::core_features();
        let v13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true);
        let external = tessera::ExternalContext::new(
            e.entry.clone(),
            e.instance.clone(),
            e.physical_device,
            e.device.clone(),
            0,
            e.queue,
            e.allocator.clone(),
        )
        .with_features(tessera::EnabledFeatures::from_vk(&core, &v13))
        .with_debug_utils()
        .with_message_log(e.tessera_log.clone());
        let ctx = Arc::new(tessera::Context::from_external(external)?);
        // Both record into the engine's first command buffer: Tessera never submits on its own.
        let (renderer, renderer_uploads) = tessera::Renderer::new_async(&ctx, cmd)?;
        let target = tessera::TargetDesc {
            samples: f.samples,
            depth_compare: if reversed_z {
                vk::CompareOp::GREATER
            } else {
                vk::CompareOp::LESS
            },
            ..tessera::TargetDesc::new(f.color_format, f.depth_format)
        };
        let prepare = tessera::PrepareOptions::default(); // 2 frames in flight, as the engine has
        let (gpu_scene, uploads) = tessera::GpuScene::prepare_async(&renderer, scene, &target, &prepare, cmd)?;
        Ok(Tessera {
            gpu_scene,
            uploads,
            renderer,
            renderer_uploads,
            ctx,
            reversed_z,
        })
    }

    /// The projection the engine and Tessera share.
    fn projection(&self, camera: &tessera::scene::Camera, aspect: f32) -> Mat4 {
        match self.reversed_z {
            true => camera.projection_reversed_z(aspect),
            false => camera.projection(aspect),
        }
    }

    /// The frame's parameters for the engine's camera and slot.
    fn params<'a>(
        &self,
        scene: &'a tessera::scene::Scene,
        slot: u32,
        camera: &tessera::scene::Camera,
        (w, h): (u32, u32),
    ) -> tessera::FrameParams<'a> {
        // Camera-relative: Tessera renders `world − origin`, so the view is a rotation only. An
        // engine that keeps a world-space view matrix sets `view` and a zero `origin` instead.
        let mut params = tessera::FrameParams::from_camera(scene, camera, w, h);
        params.slot = slot;
        params.proj = self.projection(camera, w as f32 / h as f32);
        params
    }

    /// Records the compute passes (subdivided objects; nothing otherwise) into `cmd`, before
    /// the engine's pass.
    fn record_compute(&mut self, cmd: vk::CommandBuffer, params: &tessera::FrameParams<'_>) -> AnyResult<()> {
        self.gpu_scene.record_compute(cmd, params)?;
        Ok(())
    }

    /// Records the scene inside the engine's pass, seen through `params`' camera.
    fn record(&mut self, cmd: vk::CommandBuffer, params: &tessera::FrameParams<'_>) -> AnyResult<()> {
        self.gpu_scene.record(cmd, params)?;
        Ok(())
    }
}

/// Records frame `f` into `cmd`: the engine's pass with Tessera's ground and its own box, then
/// the copy into the frame's readback buffer.
fn record_frame(
    e: &Engine,
    frames: &Frames,
    tessera: &mut Tessera,
    (scene, camera): (&tessera::scene::Scene, &tessera::scene::Camera),
    boxed: &BoxDraw,
    (f, cmd): (u32, vk::CommandBuffer),
    o: &EngineOptions,
) -> AnyResult<()> {
    let device = &e.device;
    let slot = (f % 2) as usize;
    let (color, depth, resolve) = &frames.targets[slot];
    let area = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent: vk::Extent2D {
            width: o.width,
            height: o.height,
        },
    };
    let (u, ca_l, ds_l) = (
        vk::ImageLayout::UNDEFINED,
        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    );
    let all = vk::PipelineStageFlags2::ALL_COMMANDS;
    barrier(device, cmd, color.image, COLOR_ASPECT, (u, ca_l), (all, all));
    barrier(device, cmd, depth.image, DEPTH_ASPECT, (u, ds_l), (all, all));
    if let Some(r) = resolve {
        barrier(device, cmd, r.image, COLOR_ASPECT, (u, ca_l), (all, all));
    }
    let params = tessera.params(scene, slot as u32, camera, (o.width, o.height));
    if o.tessera {
        tessera.record_compute(cmd, &params)?;
    }
    begin_pass(
        device,
        cmd,
        (color, depth, resolve.as_ref()),
        scene.background,
        o.reversed_z,
        area,
    );
    if o.tessera {
        tessera.record(cmd, &params)?;
    }
    if o.own_object {
        let mvp = tessera.projection(camera, o.width as f32 / o.height as f32) * camera.view() * box_model();
        boxed.draw(device, cmd, mvp, area);
    }
    // SAFETY: matches cmd_begin_rendering.
    unsafe { device.cmd_end_rendering(cmd) };
    let out = resolve.as_ref().unwrap_or(color).image;
    let src = vk::ImageLayout::TRANSFER_SRC_OPTIMAL;
    barrier(device, cmd, out, COLOR_ASPECT, (ca_l, src), (all, all));
    let region = vk::BufferImageCopy::default()
        .image_subresource(
            vk::ImageSubresourceLayers::default()
                .aspect_mask(COLOR_ASPECT)
                .layer_count(1),
        )
        .image_extent(vk::Extent3D {
            width: o.width,
            height: o.height,
            depth: 1,
        });
    // SAFETY: the buffer holds the whole image; cmd is recording.
    unsafe { device.cmd_copy_image_to_buffer(cmd, out, src, frames.readbacks[f as usize].0, &[region]) };
    Ok(())
}

/// Runs the engine on `scene_path` and returns its frames.
pub fn run(scene_path: &std::path::Path, o: &EngineOptions) -> AnyResult<EngineReport> {
    MESSAGES.lock().unwrap().clear();
    let e = Engine::new()?;
    let frames = Frames::new(&e, o)?;
    let compare = if o.reversed_z {
        vk::CompareOp::GREATER
    } else {
        vk::CompareOp::LESS
    };
    let boxed = BoxDraw::new(&e, &frames, compare)?;
    let scene = tessera::scene::Scene::load(scene_path)?;
    // The uploads go into the first frame's command buffer; they live until it completed.
    // SAFETY: the command buffer is new (its fence starts signalled and nothing was submitted).
    unsafe {
        e.device
            .begin_command_buffer(frames.cmds[0], &vk::CommandBufferBeginInfo::default())
    }?;
    let mut tessera = Tessera::new(&e, &frames, &scene, o.reversed_z, frames.cmds[0])?;
    let mut cameras = Vec::new();
    let mut counters_after_first = (tessera.ctx.counters(), 0);
    for f in 0..o.frames {
        let slot = (f % 2) as usize;
        let cmd = frames.cmds[slot];
        // SAFETY: the fence belongs to this device; waiting makes the slot's targets free.
        unsafe { e.device.wait_for_fences(&[frames.fences[slot]], true, u64::MAX) }?;
        // SAFETY: the fence is signalled and unused.
        unsafe { e.device.reset_fences(&[frames.fences[slot]]) }?;
        let mut camera = scene.camera;
        let moved = camera_for_frame(scene.camera.position.as_vec3(), scene.camera.target.as_vec3(), f);
        camera.position = moved.as_dvec3();
        cameras.push(moved);
        if f > 0 {
            // SAFETY: the command buffer is not pending (its fence was waited for).
            unsafe {
                e.device
                    .begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default())
            }?;
        }
        record_frame(&e, &frames, &mut tessera, (&scene, &camera), &boxed, (f, cmd), o)?;
        // SAFETY: cmd is recording.
        unsafe { e.device.end_command_buffer(cmd) }?;
        let submit = [vk::SubmitInfo::default().command_buffers(std::slice::from_ref(&cmd))];
        // SAFETY: the engine owns the queue; cmd is executable.
        unsafe { e.device.queue_submit(e.queue, &submit, frames.fences[slot]) }?;
        if f == 0 {
            counters_after_first = e.counters(&tessera.ctx);
        }
    }
    // SAFETY: waiting for the engine's own fences.
    unsafe { e.device.wait_for_fences(&frames.fences, true, u64::MAX) }?;
    let counters_after_last = e.counters(&tessera.ctx);
    let images = frames.images(o)?;
    // Teardown: Tessera first (its frames are done: the fences were waited for).
    drop(tessera);
    boxed.destroy(&e.device);
    frames.destroy(&e)?;
    e.destroy()?;
    Ok(EngineReport {
        frames: images,
        cameras,
        messages: MESSAGES.lock().unwrap().clone(),
        counters_after_first,
        counters_after_last,
    })
}

fn main() -> AnyResult<()> {
    let scene = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "assets/scenes/paved_ground.toml".into());
    let report = run(std::path::Path::new(&scene), &EngineOptions::default())?;
    std::fs::create_dir_all("target/embed")?;
    for (i, f) in report.frames.iter().enumerate() {
        let p = format!("target/embed/frame{i}.png");
        f.save(&p)?;
        println!("wrote {p} (camera at {:?})", report.cameras[i]);
    }
    println!("engine messenger: {} message(s)", report.messages.len());
    Ok(())
}
