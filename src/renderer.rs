//! The [`Renderer`]: the long-lived state every prepared scene shares (the pipeline cache,
//! samplers, a dummy texture), on a [`Context`] of Tessera's own or an engine's.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};

use tessera_pipelines::Pipelines;
use tessera_vk::conv::Filter;
use tessera_vk::{vk, AddressMode, Context, Image, Sampler, SamplerDesc, TextureFormat, Uploads};

use std::time::Instant;

use tessera_pipelines::draw::DrawCounts;

use crate::offscreen::{Frame, OffscreenTarget, Phases, RenderOptions, Stats};
use crate::prepare::{GpuScene, PrepareOptions};
use crate::record::FrameParams;
use crate::scene::Scene;
use crate::{Error, Result};

/// The filters the renderer keeps a sampler for.
pub(crate) const FILTERS: [Filter; 5] = [
    Filter::Nearest,
    Filter::Bilinear,
    Filter::Trilinear,
    Filter::Anisotropic(4),
    Filter::Anisotropic(16),
];

/// State shared by a renderer and every scene prepared with it.
pub(crate) struct Shared {
    // Field order is drop order: pipelines, textures and samplers go before the context Arc.
    pipelines: Mutex<Pipelines>,
    pub dummy: Image,
    /// Keyed by address mode and filter.
    samplers: HashMap<(AddressMode, Filter), Sampler>,
    /// glTF samplers (per-axis wrap, their own filters), made on first use and kept.
    gltf_samplers: Mutex<HashMap<([AddressMode; 2], Filter), Sampler>>,
    pub ctx: Arc<Context>,
}

impl Shared {
    pub fn pipelines(&self) -> MutexGuard<'_, Pipelines> {
        self.pipelines.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub fn sampler(&self, mode: AddressMode, filter: Filter) -> vk::Sampler {
        self.samplers[&(mode, filter)].raw()
    }

    /// The sampler for a glTF texture's wrap modes and filter, made on first use.
    pub fn sampler_for(&self, address: [AddressMode; 2], filter: Filter) -> Result<vk::Sampler> {
        if address[0] == address[1] {
            if let Some(s) = self.samplers.get(&(address[0], filter)) {
                return Ok(s.raw());
            }
        }
        let mut cache = self.gltf_samplers.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(s) = cache.get(&(address, filter)) {
            return Ok(s.raw());
        }
        let name = format!("tessera.sampler.gltf.{address:?}.{filter:?}");
        let s = Sampler::new(
            &self.ctx,
            &SamplerDesc {
                name: &name,
                address,
                filter,
            },
        )?;
        let raw = s.raw();
        cache.insert((address, filter), s);
        Ok(raw)
    }
}

/// Long-lived GPU state shared by every scene it prepares: pipelines (each built once per key),
/// a sampler per filter and address mode (height maps get the non-anisotropic one they need, see below) and a 1×1
/// dummy texture for unused material slots.
///
/// It is cheap to keep for the whole program. [`GpuScene`](crate::GpuScene)s hold a reference to
/// its shared state, so it may be dropped before them.
pub struct Renderer {
    shared: Arc<Shared>,
}

impl Renderer {
    /// Creates the shared state on `ctx`. Its 1×1 dummy texture is uploaded with one
    /// submission, waited for; [`Renderer::new_async`] records it into the caller's command
    /// buffer instead.
    pub fn new(ctx: &Arc<Context>) -> Result<Self> {
        let mut up = Uploads::new(ctx);
        let r = Self::with_pipelines(ctx, Pipelines::new(ctx, crate::shaders::SHADERS)?, &mut up)?;
        up.submit_and_wait("tessera.dummy_texture.upload")?;
        Ok(r)
    }

    /// As [`Renderer::new`], recording the dummy texture's upload into `cmd` (recording,
    /// outside a rendering pass) instead of submitting: nothing touches the engine's queue. The
    /// returned [`Uploads`] holds the staging memory: drop it after `cmd` has completed, and
    /// submit `cmd` before any frame that draws with this renderer.
    pub fn new_async(ctx: &Arc<Context>, cmd: vk::CommandBuffer) -> Result<(Self, Uploads)> {
        let mut up = Uploads::new(ctx);
        let r = Self::with_pipelines(ctx, Pipelines::new(ctx, crate::shaders::SHADERS)?, &mut up)?;
        up.record(cmd);
        Ok((r, up))
    }

    /// As [`Renderer::new`], with a `VkPipelineCache` seeded from `cache_data` (see
    /// [`Renderer::pipeline_cache_data`]).
    pub fn with_pipeline_cache(ctx: &Arc<Context>, cache_data: &[u8]) -> Result<Self> {
        let mut up = Uploads::new(ctx);
        let pipelines = Pipelines::with_pipeline_cache(ctx, crate::shaders::SHADERS, cache_data)?;
        let r = Self::with_pipelines(ctx, pipelines, &mut up)?;
        up.submit_and_wait("tessera.dummy_texture.upload")?;
        Ok(r)
    }

    /// The shared state, its dummy texture's upload batched into `up`.
    fn with_pipelines(ctx: &Arc<Context>, pipelines: Pipelines, up: &mut Uploads) -> Result<Self> {
        let white = [255u8; 4];
        let dummy = up.texture("tessera.dummy_texture", TextureFormat::Rgba8Unorm, 1, 1, &[&white])?;
        // Height maps are read by the domain stage, which has no derivatives: an anisotropic
        // sampler there filters with whatever neighbouring invocations share its SIMD group, so
        // the two patches on a shared edge displace it differently and cracks open. Plain
        // bilinear at level 0 is exact and identical for every invocation, so height maps get
        // the non-anisotropic pair.
        // Every filter of the normal-map knob exists for both address modes (10 samplers); the
        // default for colour and normal maps is anisotropic ×16, for height maps trilinear.
        let mut samplers = HashMap::new();
        for mode in [AddressMode::Repeat, AddressMode::Clamp] {
            for filter in FILTERS {
                let name = format!(
                    "tessera.sampler.{}.{}",
                    crate::scene::filter_name(filter),
                    match mode {
                        AddressMode::Repeat => "repeat",
                        AddressMode::Clamp => "clamp",
                        AddressMode::MirroredRepeat => "mirrored",
                    }
                );
                let desc = SamplerDesc {
                    name: &name,
                    address: [mode; 2],
                    filter,
                };
                samplers.insert((mode, filter), Sampler::new(ctx, &desc)?);
            }
        }
        Ok(Renderer {
            shared: Arc::new(Shared {
                pipelines: Mutex::new(pipelines),
                dummy,
                samplers,
                gltf_samplers: Mutex::new(HashMap::new()),
                ctx: ctx.clone(),
            }),
        })
    }

    /// The context everything is created on.
    pub fn context(&self) -> &Arc<Context> {
        &self.shared.ctx
    }

    pub(crate) fn shared(&self) -> &Arc<Shared> {
        &self.shared
    }

    /// Labels of every pipeline this renderer has built so far.
    pub fn pipelines_built(&self) -> Vec<String> {
        self.shared.pipelines().built().to_vec()
    }

    /// The pipeline cache's contents, to store for the next run (`None` without a cache).
    pub fn pipeline_cache_data(&self) -> Result<Option<Vec<u8>>> {
        Ok(self.shared.pipelines().pipeline_cache_data()?)
    }
}

impl Renderer {
    /// Renders `scene` offscreen: [`GpuScene::prepare`], then `opts.frames` times record, submit
    /// and wait, then read the last image back.
    pub fn render(&mut self, scene: &Scene, opts: &RenderOptions) -> Result<Frame> {
        let start = Instant::now();
        let ctx = self.context().clone();
        let caps = ctx.caps().clone();
        let width = opts.width.unwrap_or(scene.width);
        let height = opts.height.unwrap_or(scene.height);
        if width == 0 || height == 0 || width > caps.max_image_dimension_2d || height > caps.max_image_dimension_2d {
            return Err(Error::ImageSize {
                width,
                height,
                max: caps.max_image_dimension_2d,
            });
        }
        let params = FrameParams::from_scene(scene, width, height);
        let prepare = PrepareOptions {
            frames_in_flight: 1,
            max_evaluations_per_draw: opts.max_evaluations_per_draw,
            static_view_proj: Some(params.proj * params.view),
            static_origin: params.origin,
            derived_cache: opts.derived_cache.clone(),
            environment_cache: opts.environment_cache.clone(),
            testing: opts.testing,
        };
        let t = OffscreenTarget::with_samples(&ctx, width, height, opts.format, opts.samples.unwrap_or(scene.samples))?;
        let mut gpu_scene = GpuScene::prepare(self, scene, &t.desc(), &prepare)?;
        let prepare_ms = crate::ms_since(start);
        gpu_scene.settle_subdivision(&params)?;
        let frames = opts.frames.max(1);
        let mut gpu_ms = Vec::new();
        let mut gpu_compute_ms = Vec::new();
        let mut stats = None;
        let mut counts = DrawCounts::default();
        let mut record_ms = 0.0;
        for _ in 0..frames {
            let f = t.draw(&mut gpu_scene, &params, scene.background)?;
            counts = f.counts;
            record_ms += f.record_ms;
            gpu_ms.extend(f.gpu_ms);
            gpu_compute_ms.extend(f.compute_ms);
            stats = f.pipeline_statistics;
        }
        let readback = Instant::now();
        let pixels = t.read()?;
        let depth = opts.read_depth.then(|| depth_of(&t, &gpu_scene)).transpose()?;
        let readback_ms = crate::ms_since(readback);
        let prepared = gpu_scene.stats().clone();
        let (static_triangles, expected) = gpu_scene.triangle_counts();
        let subdivision_leaves = gpu_scene.subdivision_leaves()?;
        let objects = gpu_scene.object_effects();
        // Every submit above waited for its fence, so nothing is pending: drop in reverse order.
        drop(t);
        drop(gpu_scene);
        Ok(Frame {
            depth,
            pixels,
            stats: Stats {
                width,
                height,
                device: caps.device_name.clone(),
                driver: format!("{} {}", caps.driver_name, caps.driver_info),
                frames,
                phases_ms: Phases {
                    parse: 0.0,
                    record: record_ms,
                    gpu: gpu_ms.iter().sum(),
                    readback: readback_ms,
                    total: crate::ms_since(start),
                },
                gpu_ms,
                gpu_compute_ms,
                prepare_ms,
                pipeline_statistics: stats,
                objects,
                prepared,
                draw_calls: counts.draw_calls,
                patches: counts.patches,
                expected_tessellated_triangles: expected,
                static_triangles,
                subdivision_leaves,
            },
        })
    }
}

/// The depth `t` last drew `scene` with (`RenderOptions::read_depth`).
fn depth_of(t: &OffscreenTarget, scene: &GpuScene) -> Result<crate::offscreen::Depth> {
    Ok(crate::offscreen::Depth {
        values: t.read_depth()?,
        far: scene.target().far_depth(),
    })
}
