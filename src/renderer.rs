//! The [`Renderer`]: the long-lived state every prepared scene shares (the pipeline cache,
//! samplers, a dummy texture), on a [`Context`] of Tessera's own or an engine's.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};

use tessera_pipelines::Pipelines;
use tessera_vk::{vk, AddressMode, Context, Image, Sampler, SamplerDesc, TextureFormat};

use crate::Result;

/// State shared by a renderer and every scene prepared with it.
pub(crate) struct Shared {
    // Field order is drop order: pipelines, textures and samplers go before the context Arc.
    pipelines: Mutex<Pipelines>,
    pub dummy: Image,
    /// Keyed by address mode and whether the sampler is anisotropic.
    samplers: HashMap<(AddressMode, bool), Sampler>,
    pub ctx: Arc<Context>,
}

impl Shared {
    pub fn pipelines(&self) -> MutexGuard<'_, Pipelines> {
        self.pipelines.lock().unwrap_or_else(|p| p.into_inner())
    }

    pub fn sampler(&self, mode: AddressMode, anisotropic: bool) -> vk::Sampler {
        self.samplers[&(mode, anisotropic)].raw()
    }
}

/// Long-lived GPU state shared by every scene it prepares: pipelines (each built once per key),
/// the four samplers (including the non-anisotropic one height maps need, see below) and a 1×1
/// dummy texture for unused material slots.
///
/// It is cheap to keep for the whole program. [`GpuScene`](crate::GpuScene)s hold a reference to
/// its shared state, so it may be dropped before them.
pub struct Renderer {
    shared: Arc<Shared>,
}

impl Renderer {
    /// Creates the shared state on `ctx`.
    pub fn new(ctx: &Arc<Context>) -> Result<Self> {
        Self::with_pipelines(ctx, Pipelines::new(ctx, crate::shaders::SHADERS)?)
    }

    /// As [`Renderer::new`], with a `VkPipelineCache` seeded from `cache_data` (see
    /// [`Renderer::pipeline_cache_data`]).
    pub fn with_pipeline_cache(ctx: &Arc<Context>, cache_data: &[u8]) -> Result<Self> {
        Self::with_pipelines(
            ctx,
            Pipelines::with_pipeline_cache(ctx, crate::shaders::SHADERS, cache_data)?,
        )
    }

    fn with_pipelines(ctx: &Arc<Context>, pipelines: Pipelines) -> Result<Self> {
        let white = [255u8; 4];
        let dummy = Image::texture(ctx, "tessera.dummy_texture", TextureFormat::Rgba8Unorm, 1, 1, &[&white])?;
        // Height maps are read by the domain stage, which has no derivatives: an anisotropic
        // sampler there filters with whatever neighbouring invocations share its SIMD group, so
        // the two patches on a shared edge displace it differently and cracks open. Plain
        // bilinear at level 0 is exact and identical for every invocation, so height maps get
        // the non-anisotropic pair.
        let mut samplers = HashMap::new();
        for (mode, anisotropy, name) in [
            (AddressMode::Repeat, true, "tessera.sampler.repeat"),
            (AddressMode::Clamp, true, "tessera.sampler.clamp"),
            (AddressMode::Repeat, false, "tessera.sampler.height.repeat"),
            (AddressMode::Clamp, false, "tessera.sampler.height.clamp"),
        ] {
            let desc = SamplerDesc {
                name,
                address: mode,
                anisotropy,
            };
            samplers.insert((mode, anisotropy), Sampler::new(ctx, &desc)?);
        }
        Ok(Renderer {
            shared: Arc::new(Shared {
                pipelines: Mutex::new(pipelines),
                dummy,
                samplers,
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
