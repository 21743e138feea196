//! The [`Renderer`]: the long-lived state every prepared scene shares (the pipeline cache,
//! samplers, a dummy texture), on a [`Context`] of Tessera's own or an engine's.

use std::sync::Arc;

use tessera_pipelines::Pipelines;
use tessera_vk::{vk, Context, TextureFormat, Uploads};

use crate::shared::Shared;
use crate::Result;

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
        Ok(Renderer {
            shared: Arc::new(Shared::new(ctx, pipelines, dummy)?),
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
