//! The reporting commands: `tessera info` (the device and its limits) and `tessera tangents`
//! (tangent frames of a glTF model, optionally against the ones it supplies).

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use tessera_mesh::tangents::{self, Method};
use tessera_vk::conv;

use crate::{context, user, Failure};

#[derive(Clone, Copy, ValueEnum)]
pub enum MethodArg {
    Lecture,
    Mikktspace,
}

// `tessera tangents MODEL`.
#[derive(Args)]
pub struct TangentsArgs {
    pub model: PathBuf,
    #[arg(long, value_enum, default_value_t = MethodArg::Mikktspace)]
    pub method: MethodArg,
    /// Compare with the tangents the file supplies.
    #[arg(long)]
    pub compare_supplied: bool,
    #[arg(long)]
    pub json: bool,
}

pub fn info() -> Result<(), Failure> {
    let ctx = context()?;
    let c = ctx.caps();
    let e = &c.enabled;
    println!(
        "device:   {} ({})",
        c.device_name,
        conv::map_device_type_name(c.device_type)
    );
    println!("driver:   {} {}", c.driver_name, c.driver_info);
    println!("api:      Vulkan {}", conv::map_api_version(c.api_version));
    println!("tessellationShader:               {}", e.tessellation_shader);
    println!("fillModeNonSolid:                 {}", e.fill_mode_non_solid);
    println!("dynamicRendering:                 {}", e.dynamic_rendering);
    println!("pipelineStatisticsQuery:          {}", e.pipeline_statistics_query);
    println!(
        "samplerAnisotropy:                {} (max {})",
        e.sampler_anisotropy, c.max_sampler_anisotropy
    );
    println!(
        "maxTessellationGenerationLevel:   {}",
        c.max_tessellation_generation_level
    );
    println!("maxTessellationPatchSize:         {}", c.max_tessellation_patch_size);
    println!(
        "timestampPeriod:                  {} ns ({} valid bits)",
        c.timestamp_period_ns, c.timestamp_valid_bits
    );
    println!("validation:                       {}", ctx.validation_enabled());
    Ok(())
}

pub fn tangents(a: TangentsArgs) -> Result<(), Failure> {
    let scene = tessera_mesh::gltf::load(&a.model, Default::default()).map_err(tessera::Error::from)?;
    let supplied = scene.tangents_supplied.then(|| scene.mesh.tangents.clone());
    if a.compare_supplied && supplied.is_none() {
        return Err(user(format!(
            "{}: --compare-supplied needs a file whose primitives all supply TANGENT",
            a.model.display()
        )));
    }
    let mut mesh = scene.mesh.clone();
    mesh.tangents.clear();
    let (method, name) = match a.method {
        MethodArg::Lecture => (Method::Lecture, "lecture"),
        MethodArg::Mikktspace => (Method::Mikktspace, "mikktspace"),
    };
    let r = tangents::generate(&mut mesh, method);
    let cmp = supplied
        .as_ref()
        .filter(|_| a.compare_supplied)
        .map(|s| tangents::compare(&mesh.tangents, s, &r.source_vertex));
    if a.json {
        print_json(&a.model, name, &r, cmp.as_ref())
    } else {
        print_text(&a.model, name, &r, cmp.as_ref());
        Ok(())
    }
}

fn print_json(
    model: &Path,
    name: &str,
    r: &tangents::Report,
    cmp: Option<&tangents::Comparison>,
) -> Result<(), Failure> {
    let mut v = serde_json::json!({
        "model": model.display().to_string(),
        "method": name,
        "vertices_in": r.vertices_in,
        "vertices": r.vertices_out,
        "triangles": r.triangles,
        "split_vertices": r.split_vertices,
        "degenerate_triangles": r.degenerate_triangles,
        "fallback_frames": r.fallback_frames,
        "repaired_normals": r.repaired_normals,
        "elapsed_ms": r.elapsed.as_secs_f64() * 1e3,
    });
    if let Some(c) = cmp {
        v["compare_supplied"] = serde_json::json!({
            "mean_deg": c.mean_deg,
            "p99_deg": c.p99_deg,
            "max_deg": c.max_deg,
            "w_agreement": c.w_agreement,
        });
    }
    let text = serde_json::to_string_pretty(&v).map_err(|e| Failure {
        user: false,
        err: anyhow::anyhow!("cannot write the tangent report as JSON: {e}"),
    })?;
    println!("{text}");
    Ok(())
}

fn print_text(model: &Path, name: &str, r: &tangents::Report, cmp: Option<&tangents::Comparison>) {
    println!("model:                {}", model.display());
    println!("method:               {name}");
    println!("vertices:             {} (from {})", r.vertices_out, r.vertices_in);
    println!("triangles:            {}", r.triangles);
    println!("split vertices:       {}", r.split_vertices);
    println!("degenerate triangles: {}", r.degenerate_triangles);
    println!("fallback frames:      {}", r.fallback_frames);
    println!("elapsed:              {:.3} ms", r.elapsed.as_secs_f64() * 1e3);
    if let Some(c) = cmp {
        println!(
            "vs supplied: mean {:.3}°, p99 {:.3}°, max {:.3}°, w agrees {:.2}%",
            c.mean_deg,
            c.p99_deg,
            c.max_deg,
            c.w_agreement * 100.0
        );
    }
}
