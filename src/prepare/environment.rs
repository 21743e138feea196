//! The environment phase of preparation: a scene's `[render] environment` precomputed on the
//! CPU (`tessera-ibl`: the GGX-prefiltered cube, nine SH coefficients, the BRDF table), read
//! from the disk cache instead where the same source was precomputed before, then uploaded
//! with the set 3 that binds it. A scene without an environment makes nothing here.

use std::path::Path;
use std::time::Instant;

use tessera_ibl::{Environment as Ibl, Equirect, Settings};
use tessera_pipelines::gpu::EnvironmentUniforms;
use tessera_pipelines::layouts::{pool_sizes, ENVIRONMENT_SET};
use tessera_vk::conv::{Filter, TextureFormat};
use tessera_vk::{vk, AddressMode, Buffer, BufferDesc, DescriptorPool, Image, MemoryLocation, Uploads};

use crate::scene::{EnvSource, Environment};
use crate::shared::Shared;
use crate::{ms_since, Error, Result};

/// Texels across the procedural sky's equirectangular map.
const PROCEDURAL_WIDTH: u32 = 1024;

/// What the environment cost, for `--stats`.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentStats {
    /// The file, or `procedural`.
    pub source: String,
    /// Read from the cache (`PrepareOptions::derived_cache`) rather than precomputed.
    pub cache_hit: bool,
    /// Decoding and precomputing (0 on a cache hit), and reading the cache entry.
    pub precompute_ms: f64,
    pub texture_bytes: u64,
    pub cube_size: u32,
    pub levels: u32,
}

/// An environment on the GPU: set 3 and what it binds.
pub(crate) struct GpuEnvironment {
    pub set: vk::DescriptorSet,
    // Held, never read: they own what the set binds.
    #[allow(dead_code)]
    pub pool: DescriptorPool,
    #[allow(dead_code)]
    pub images: Vec<Image>,
    #[allow(dead_code)]
    pub buffer: Buffer,
    pub stats: EnvironmentStats,
}

/// The cache key: the source's bytes (or the procedural sky's version) and the settings.
fn key(source: &[u8], s: &Settings) -> u128 {
    let mut x = xxhash_rust::xxh3::Xxh3::new();
    x.update(b"tessera-ibl-1");
    x.update(source);
    x.update(format!("{s:?}").as_bytes());
    x.digest128()
}

/// The precomputed environment of `env`: from the cache where it has the entry, else built
/// (and stored there). Returns it and whether it was a hit.
pub fn precompute(env: &Environment, cache: Option<&Path>) -> Result<(Ibl, bool)> {
    let settings = Settings::default();
    let bytes = match &env.source {
        EnvSource::Procedural => format!("procedural-{PROCEDURAL_WIDTH}").into_bytes(),
        EnvSource::File(p) => std::fs::read(p).map_err(|source| Error::EnvironmentUnreadable {
            path: p.clone(),
            source,
        })?,
    };
    let entry = cache.map(|dir| dir.join(format!("env-{:032x}.bin", key(&bytes, &settings))));
    if let Some(e) = entry.as_ref().and_then(|p| std::fs::read(p).ok()) {
        match Ibl::from_bytes(&e) {
            Ok(ibl) => return Ok((ibl, true)),
            Err(err) => log::warn!("{err}"),
        }
    }
    let src = match &env.source {
        EnvSource::Procedural => Equirect::procedural(PROCEDURAL_WIDTH),
        EnvSource::File(p) => Equirect::load(p)?,
    };
    let ibl = Ibl::build(&src, &settings);
    if let Some(p) = entry {
        store(&p, &ibl.to_bytes());
    }
    Ok((ibl, false))
}

/// Writes a cache entry through a temporary file; a cache that cannot be written only warns.
fn store(path: &Path, bytes: &[u8]) {
    let tmp = path.with_extension("tmp");
    let written = path
        .parent()
        .map_or(Ok(()), std::fs::create_dir_all)
        .and_then(|_| std::fs::write(&tmp, bytes))
        .and_then(|_| std::fs::rename(&tmp, path));
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        log::warn!(
            "environment cache {}: {e}; it will be precomputed again next time",
            path.display()
        );
    }
}

/// The uniforms: SH, intensity, the world → environment rotation and the last mip.
pub fn map_uniforms(ibl: &Ibl, env: &Environment) -> EnvironmentUniforms {
    let t = (-env.rotation_deg).to_radians();
    EnvironmentUniforms {
        sh: ibl.sh.map(|c| [c[0], c[1], c[2], 0.0]),
        params: [env.intensity, t.cos(), t.sin(), (ibl.cube.levels.len() - 1) as f32],
    }
}

/// Precomputes (or reads) and uploads `env`, and writes its set.
/// Stages the prefiltered cube (RGBA16F, six faces a level) and the split-sum table (RGBA32F),
/// and says how many bytes they hold.
fn upload_ibl(up: &mut Uploads, ibl: &Ibl) -> Result<(Image, Image, u64)> {
    let halves: Vec<Vec<u8>> = ibl
        .cube
        .levels
        .iter()
        .map(|l| {
            l.iter()
                .flatten()
                .flat_map(|&f| half::f16::from_f32(f).to_le_bytes())
                .collect()
        })
        .collect();
    let levels: Vec<&[u8]> = halves.iter().map(Vec::as_slice).collect();
    let cube = up.cube_texture(
        "environment.specular",
        TextureFormat::Rgba16Float,
        ibl.cube.size,
        &levels,
    )?;
    let table: Vec<u8> = ibl
        .lut
        .iter()
        .flat_map(|&[a, b]| [a, b, 0.0, 1.0])
        .flat_map(f32::to_le_bytes)
        .collect();
    let lut = up.texture(
        "environment.brdf_table",
        TextureFormat::Rgba32Float,
        ibl.lut_size,
        ibl.lut_size,
        &[&table],
    )?;
    let bytes = halves.iter().map(|h| h.len() as u64).sum::<u64>() + table.len() as u64;
    Ok((cube, lut, bytes))
}

pub(crate) fn prepare_environment(
    shared: &Shared,
    env: &Environment,
    cache: Option<&Path>,
    up: &mut Uploads,
) -> Result<GpuEnvironment> {
    let t = Instant::now();
    let (ibl, cache_hit) = precompute(env, cache)?;
    let precompute_ms = ms_since(t);
    let (cube, lut, texture_bytes) = upload_ibl(up, &ibl)?;
    let u = map_uniforms(&ibl, env);
    let buffer = up.buffer(
        &BufferDesc {
            name: "environment.uniforms",
            size: 0,
            usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
            location: MemoryLocation::CpuToGpu,
        },
        bytemuck::bytes_of(&u),
    )?;
    let ctx = &shared.ctx;
    let pool = DescriptorPool::new(
        ctx,
        "environment.descriptor_pool",
        1,
        &pool_sizes(&[(&ENVIRONMENT_SET, 1)]),
    )?;
    let pipelines = shared.pipelines();
    let layouts = pipelines.layouts();
    let set = pool.allocate("environment.set", layouts.environment)?;
    layouts.write_environment_set(
        set,
        buffer.raw(),
        (cube.view(), shared.sampler(AddressMode::Clamp, Filter::Trilinear)),
        (lut.view(), shared.sampler(AddressMode::Clamp, Filter::Bilinear)),
    );
    let stats = EnvironmentStats {
        source: match &env.source {
            EnvSource::Procedural => "procedural".into(),
            EnvSource::File(p) => p.display().to_string(),
        },
        cache_hit,
        precompute_ms,
        texture_bytes,
        cube_size: ibl.cube.size,
        levels: ibl.cube.levels.len() as u32,
    };
    let how = if cache_hit {
        "read from the cache"
    } else {
        "precomputed"
    };
    log::info!("environment {}: {how} in {precompute_ms:.0} ms", stats.source);
    Ok(GpuEnvironment {
        set,
        pool,
        images: vec![cube, lut],
        buffer,
        stats,
    })
}
