//! [`Renderer::render`]: prepare a scene for Tessera's own target, draw it the asked number of
//! frames, read the last one back, and say what each phase cost.

use std::time::Instant;

use tessera_pipelines::draw::DrawCounts;
use tessera_vk::PipelineStatistics;

use super::{Depth, Frame, OffscreenTarget, Phases, RenderOptions, Stats};
use crate::prepare::{GpuScene, PrepareOptions};
use crate::record::FrameParams;
use crate::scene::Scene;
use crate::{Error, Renderer, Result};

/// What the frames of one render cost, summed or kept per frame.
#[derive(Default)]
struct Frames {
    gpu_ms: Vec<f64>,
    gpu_compute_ms: Vec<f64>,
    statistics: Option<PipelineStatistics>,
    counts: DrawCounts,
    record_ms: f64,
}

impl Renderer {
    /// Renders `scene` offscreen: [`GpuScene::prepare`], then `opts.frames` times record, submit
    /// and wait, then read the last image back.
    pub fn render(&mut self, scene: &Scene, opts: &RenderOptions) -> Result<Frame> {
        let start = Instant::now();
        let ctx = self.context().clone();
        let (width, height) = render_size(self, scene, opts)?;
        let params = FrameParams::from_scene(scene, width, height);
        let prepare = PrepareOptions {
            frames_in_flight: 1,
            max_evaluations_per_draw: opts.max_evaluations_per_draw,
            static_view_proj: Some(params.proj * params.view),
            static_origin: params.origin,
            derived_cache: opts.derived_cache.clone(),
            environment_cache: opts.environment_cache.clone(),
            #[cfg(feature = "testing")]
            testing: opts.testing,
        };
        let t = OffscreenTarget::with_samples(&ctx, width, height, opts.format, opts.samples.unwrap_or(scene.samples))?;
        let mut gpu_scene = GpuScene::prepare(self, scene, &t.desc(), &prepare)?;
        let prepare_ms = crate::ms_since(start);
        gpu_scene.settle_subdivision(&params)?;
        let frames = draw_frames(&t, &mut gpu_scene, &params, scene, opts.frames.max(1))?;
        let readback = Instant::now();
        let pixels = t.read()?;
        let depth = opts.read_depth.then(|| depth_of(&t, &gpu_scene)).transpose()?;
        let readback_ms = crate::ms_since(readback);
        let (static_triangles, expected) = gpu_scene.triangle_counts();
        let caps = ctx.caps();
        let stats = Stats {
            width,
            height,
            device: caps.device_name.clone(),
            driver: format!("{} {}", caps.driver_name, caps.driver_info),
            frames: opts.frames.max(1),
            phases_ms: Phases {
                parse: 0.0,
                record: frames.record_ms,
                gpu: frames.gpu_ms.iter().sum(),
                readback: readback_ms,
                total: crate::ms_since(start),
            },
            gpu_ms: frames.gpu_ms,
            gpu_compute_ms: frames.gpu_compute_ms,
            prepare_ms,
            pipeline_statistics: frames.statistics,
            objects: gpu_scene.object_effects(),
            prepared: gpu_scene.stats().clone(),
            draw_calls: frames.counts.draw_calls,
            patches: frames.counts.patches,
            expected_tessellated_triangles: expected,
            static_triangles,
            subdivision_leaves: gpu_scene.subdivision_leaves()?,
        };
        // Every submit above waited for its fence, so nothing is pending: drop in reverse order.
        drop(t);
        drop(gpu_scene);
        Ok(Frame { depth, pixels, stats })
    }
}

/// The size `opts` asks for (else the scene's), checked against the device's largest image.
fn render_size(renderer: &Renderer, scene: &Scene, opts: &RenderOptions) -> Result<(u32, u32)> {
    let max = renderer.context().caps().max_image_dimension_2d;
    let width = opts.width.unwrap_or(scene.width);
    let height = opts.height.unwrap_or(scene.height);
    if width == 0 || height == 0 || width > max || height > max {
        return Err(Error::ImageSize { width, height, max });
    }
    Ok((width, height))
}

/// Draws `count` frames of `scene` into `t`, each submitted and waited for.
fn draw_frames(
    t: &OffscreenTarget,
    gpu_scene: &mut GpuScene,
    params: &FrameParams<'_>,
    scene: &Scene,
    count: u32,
) -> Result<Frames> {
    let mut frames = Frames::default();
    for _ in 0..count {
        let f = t.draw(gpu_scene, params, scene.background)?;
        frames.counts = f.counts;
        frames.record_ms += f.record_ms;
        frames.gpu_ms.extend(f.gpu_ms);
        frames.gpu_compute_ms.extend(f.compute_ms);
        frames.statistics = f.pipeline_statistics;
    }
    Ok(frames)
}

/// The depth `t` last drew `scene` with (`RenderOptions::read_depth`).
fn depth_of(t: &OffscreenTarget, scene: &GpuScene) -> Result<Depth> {
    Ok(Depth {
        values: t.read_depth()?,
        far: scene.target().far_depth(),
    })
}
