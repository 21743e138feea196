//! `--stats` JSON. Keys are snake_case; Vulkan's pipeline-statistics counters keep their
//! Vulkan names under `pipeline_statistics`.

use serde_json::{json, Map, Value};

use tessera::Stats;

/// The process's peak resident set (`VmHWM` in `/proc/self/status`), where the system says.
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kb = status.lines().find_map(|l| l.strip_prefix("VmHWM:"))?;
    kb.trim()
        .trim_end_matches("kB")
        .trim()
        .parse::<u64>()
        .ok()
        .map(|k| k * 1024)
}

/// The `--stats` JSON of a render.
pub fn to_json(s: &Stats) -> Value {
    let mut ps = Map::new();
    if let Some(p) = &s.pipeline_statistics {
        for (k, v) in p.fields() {
            if !k.starts_with("geometry_") {
                ps.insert(k.to_string(), json!(v));
            }
        }
    }
    let mut effects: Vec<String> = s.objects.iter().flat_map(|o| o.effects.clone()).collect();
    effects.sort();
    effects.dedup();
    let mut sorted = s.gpu_ms.clone();
    sorted.sort_by(f64::total_cmp);
    json!({
        "width": s.width,
        "height": s.height,
        "device": s.device,
        "driver": s.driver,
        "frames": s.frames,
        "gpu_ms": {
            "median": s.median_gpu_ms(),
            "min": sorted.first(),
            "max": sorted.last(),
            "frames": s.gpu_ms,
        },
        // Of gpu_ms: the compute passes before the rendering pass (compute subdivision).
        "gpu_compute_ms": {
            "frames": s.gpu_compute_ms,
        },
        "prepare_ms": s.prepare_ms,
        // The process's peak resident memory so far (Linux's VmHWM; null elsewhere).
        "peak_rss_bytes": peak_rss_bytes(),
        "phases_ms": phases_json(s),
        // Parts of phases_ms.load, for the prepare-time table.
        "load_breakdown_ms": {
            "decode": s.prepared.phases.decode_ms,
            "mips": s.prepared.phases.mips_ms,
        },
        "pipeline_statistics": if s.pipeline_statistics.is_some() { Value::Object(ps) } else { Value::Null },
        "effects": effects,
        "objects": s.objects.iter().map(object_json).collect::<Vec<_>>(),
        "pipelines_built": s.prepared.pipelines_built,
        "draw_calls": s.draw_calls,
        "patches": s.patches,
        "expected_tessellated_triangles": s.expected_tessellated_triangles,
        "static_triangles": s.static_triangles,
        // Compute subdivision: what it built and drew (empty where no object subdivides).
        "compute_pipelines": s.prepared.compute_pipelines,
        "subdivision_leaves": s.subdivision_leaves,
        "subdivision_heap_bytes": s.prepared.subdivision_heap_bytes,
        "vertex_bytes": s.prepared.vertex_bytes,
        "index_bytes": s.prepared.index_bytes,
        "texture_bytes": s.prepared.texture_bytes,
        // TESSERA_DERIVED_CACHE: derived normal maps read back, and derived and stored.
        "derived_cache": { "hits": s.prepared.derived_cache_hits, "misses": s.prepared.derived_cache_misses },
        // [render] environment: what image-based lighting cost (null: none, nothing loaded).
        "environment": s.prepared.environment.as_ref().map(environment_json),
        "watertight_bytes": s.prepared.watertight_bytes,
        "textures": s.prepared.textures,
        "warnings": s.prepared.warnings,
    })
}

/// `phases_ms`: the render's phases, preparation's split into its own.
fn phases_json(s: &Stats) -> Value {
    json!({
        "parse": s.phases_ms.parse,
        "load": s.prepared.phases.load_ms,
        "derive": s.prepared.phases.derive_ms,
        "upload": s.prepared.phases.upload_ms,
        "pipelines": s.prepared.phases.pipelines_ms,
        "record": s.phases_ms.record,
        "gpu": s.phases_ms.gpu,
        "readback": s.phases_ms.readback,
        "total": s.phases_ms.total,
    })
}

/// One drawn part: its effects and pipelines, and whether the CPU culled it.
fn object_json(o: &tessera::stats::ObjectEffects) -> Value {
    json!({
        "object": o.object,
        "part": o.part,
        "effects": o.effects,
        "pipelines": o.pipelines,
        "culled_on_cpu": o.culled_on_cpu,
    })
}

/// What image-based lighting cost.
fn environment_json(e: &tessera::stats::EnvironmentStats) -> Value {
    json!({
        "source": e.source,
        "cache_hit": e.cache_hit,
        "precompute_ms": e.precompute_ms,
        "texture_bytes": e.texture_bytes,
        "cube_size": e.cube_size,
        "levels": e.levels,
    })
}
