//! What a [`crate::Renderer`] and every scene prepared with it share: the pipelines, the
//! samplers and the dummy texture. The renderer makes it; prepare and record read it.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};

use tessera_pipelines::Pipelines;
use tessera_vk::conv::Filter;
use tessera_vk::{vk, AddressMode, Context, Image, Sampler, SamplerDesc};

use crate::Result;

/// The filters the renderer keeps a sampler for.
const FILTERS: [Filter; 5] = [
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
    /// The shared state on `ctx`: `pipelines`, the uploaded 1×1 `dummy` texture, and a sampler
    /// for every filter and address mode.
    pub fn new(ctx: &Arc<Context>, pipelines: Pipelines, dummy: Image) -> Result<Self> {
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
        Ok(Shared {
            pipelines: Mutex::new(pipelines),
            dummy,
            samplers,
            gltf_samplers: Mutex::new(HashMap::new()),
            ctx: ctx.clone(),
        })
    }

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
