//! What accuracy costs in time, on the device at hand (lavapipe in CI). Every row is measured
//! in this run: GPU time is the median of `TESSERA_BENCH_FRAMES` frames (default 20) from
//! timestamps around the render pass; error is NVIDIA FLIP against the stated reference, and for
//! tessellation levels also the RMS height error of the tessellated surface, computed on the CPU.
//!
//! `cargo bench --bench render` prints markdown tables and writes `target/bench-results/render.md`.

mod common;

use common::*;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

use tessera::scene::Scene;
use tessera::Renderer;
use tessera::{Frame, RenderOptions};
use tessera_normalmap::HeightMap;
use tessera_vk::{Context, ContextDesc};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

struct Bench {
    r: Renderer,
    frames: u32,
}

struct Run {
    ms: f64,
    triangles: u64,
    vertex_bytes: u64,
    image: image::RgbaImage,
}

impl Bench {
    fn run(&mut self, scene_file: &str, text: &str, w: u32, h: u32) -> Run {
        let scene = Scene::parse(&repo().join(scene_file), text).unwrap_or_else(|e| panic!("{e}"));
        let f: Frame = self
            .r
            .render(
                &scene,
                &RenderOptions {
                    width: Some(w),
                    height: Some(h),
                    frames: self.frames,
                    ..Default::default()
                },
            )
            .unwrap_or_else(|e| panic!("{e}"));
        let ps = f.stats.pipeline_statistics.unwrap_or_default();
        Run {
            ms: f.stats.median_gpu_ms().unwrap_or(f64::NAN),
            triangles: ps.clipping_invocations,
            vertex_bytes: f.stats.prepared.vertex_bytes + f.stats.prepared.index_bytes,
            image: f.pixels.as_srgb8().expect("sRGB").clone(),
        }
    }
}

fn flip(a: &image::RgbaImage, b: &image::RgbaImage) -> f32 {
    let conv = |i: &image::RgbaImage| {
        let rgb: Vec<u8> = i.pixels().flat_map(|p| [p.0[0], p.0[1], p.0[2]]).collect();
        nv_flip::FlipImageRgb8::with_data(i.width(), i.height(), &rgb)
    };
    let map = nv_flip::flip(conv(a), conv(b), nv_flip::DEFAULT_PIXELS_PER_DEGREE);
    nv_flip::FlipPool::from_image(&map).mean()
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(repo().join(rel)).unwrap()
}

/// Height error (metres) of what the GPU drew: the paved ground `text` seen from straight above
/// (near-orthographic, 1024²), its depth read back and turned into world positions, each
/// compared with the height field at the same x, z (bilinear in the same texels the domain stage
/// samples, over the whole map). Returns (RMS, p99, max) over every ground pixel.
fn gpu_height_error(r: &Renderer, text: &str, h: &HeightMap) -> (f64, f64, f64) {
    use tessera::OffscreenTarget;
    use tessera::{FrameParams, GpuScene, PrepareOptions};
    let top = text
        .replace("position = [0.0, 6.2, 8.6]", "position = [0.0, 20.0, 0.0001]")
        .replace("target = [0.0, -0.2, 0.6]", "target = [0.0, 0.0, 0.0]")
        .replace("fov_y_deg = 45", "fov_y_deg = 24\nnear = 10.0\nfar = 40.0");
    let scene = Scene::parse(&repo().join("assets/scenes/paved_ground.toml"), &top).unwrap();
    let size = 1024u32;
    let target = OffscreenTarget::new(r.context(), size, size, tessera_vk::ColorFormat::Rgba8Srgb).unwrap();
    let mut g = GpuScene::prepare(r, &scene, &target.desc(), &PrepareOptions::default()).unwrap();
    let params = FrameParams::from_scene(&scene, size, size);
    target.draw(&mut g, &params, scene.background).unwrap();
    let depth = target.read_depth().unwrap();
    let inv = (params.proj * params.view).inverse();
    let mut errors = Vec::new();
    for py in 0..size {
        for px in 0..size {
            let d = depth[(py * size + px) as usize];
            if d >= 1.0 {
                continue;
            }
            let ndc = glam::Vec4::new(
                (px as f32 + 0.5) / size as f32 * 2.0 - 1.0,
                1.0 - (py as f32 + 0.5) / size as f32 * 2.0,
                d,
                1.0,
            );
            let w = inv * ndc;
            let p = w.truncate() / w.w;
            // The ground: 8 m, uv repeated twice, so uv = (p / 8 + 0.5) · 2, wrapping.
            let (u, v) = ((p.x / 8.0 + 0.5) * 2.0, (p.z / 8.0 + 0.5) * 2.0);
            let truth = 0.14 * h.sample_bilinear(u, v, true) as f64;
            errors.push((p.y as f64 - truth).abs());
        }
    }
    drop(g);
    drop(target);
    errors.sort_by(f64::total_cmp);
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    let p99 = errors[(errors.len() as f64 * 0.99) as usize];
    (rms, p99, *errors.last().unwrap())
}

/// Median wall time (ms) of preparing `text` 5 times: loading, deriving, uploading, pipelines.
fn prepare_ms(r: &Renderer, file: &str, text: &str) -> f64 {
    use tessera::{GpuScene, PrepareOptions, TargetDesc};
    let scene = Scene::parse(&repo().join(file), text).unwrap();
    let t = TargetDesc::new(
        tessera_vk::vk::Format::R8G8B8A8_SRGB,
        tessera_vk::vk::Format::D32_SFLOAT,
    );
    let mut v: Vec<f64> = (0..5)
        .map(|_| {
            let g = GpuScene::prepare(r, &scene, &t, &PrepareOptions::default()).unwrap();
            g.stats().phases.total_ms
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[2]
}

fn main() {
    // cargo bench passes --bench; nothing else is read from the command line.
    let frames = std::env::var("TESSERA_BENCH_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    let ctx = Arc::new(Context::new(&ContextDesc::from_env()).expect("Vulkan device"));
    let device = format!(
        "{} ({} {})",
        ctx.caps().device_name,
        ctx.caps().driver_name,
        ctx.caps().driver_info
    );
    let mut b = Bench {
        r: Renderer::new(&ctx).expect("renderer"),
        frames,
    };
    let mut md = String::new();
    writeln!(md, "Device: {device}. GPU time: median of {frames} frames.\n").unwrap();

    // ---- 1. Hardware tessellation against the same triangles pre-tessellated on the CPU ------------
    let paved = read("assets/scenes/paved_ground.toml");
    let static_mesh = paved
        .replace("mesh = \"grid\"", "mesh = \"heightfield\"")
        .replace("cells = [4, 4]", "cells = [76, 76]\nnormals = \"base\"")
        .replace(
            "tessellation = { mode = \"fixed\", level = 19, spacing = \"equal\" }",
            "",
        );
    // Warm up pipelines so JIT compilation is not timed.
    b.run("assets/scenes/paved_ground.toml", &paved, 64, 64);
    b.run("assets/scenes/paved_ground.toml", &static_mesh, 64, 64);
    let tess = b.run("assets/scenes/paved_ground.toml", &paved, 1920, 1080);
    let stat = b.run("assets/scenes/paved_ground.toml", &static_mesh, 1920, 1080);
    let height_bytes = 512u64 * 512 * 2;
    writeln!(
        md,
        "### Paved ground at 1920×1080: hardware tessellation vs the same triangles pre-tessellated on the CPU\n"
    )
    .unwrap();
    writeln!(
        md,
        "| path | GPU ms | × static | triangles | vertex + index bytes | FLIP vs other |"
    )
    .unwrap();
    writeln!(md, "|---|---:|---:|---:|---:|---:|").unwrap();
    let f = flip(&stat.image, &tess.image);
    writeln!(md, "| tessellated: 16 patches at level 19, displaced in the domain stage | {:.2} | {:.2}× | {} | {} (+ {height_bytes} height map) | {f:.4} |", tess.ms, tess.ms / stat.ms, tess.triangles, tess.vertex_bytes).unwrap();
    writeln!(md, "| static: 76×76-cell grid displaced on the CPU, base normals (what the domain stage computes) | {:.2} | 1.00× | {} | {} | |", stat.ms, stat.triangles, stat.vertex_bytes).unwrap();
    writeln!(md, "\nVertex memory: static / tessellated = {:.0}× (the tessellated path also reads a {height_bytes}-byte height map, which the normal map derivation needs anyway).\n", stat.vertex_bytes as f64 / tess.vertex_bytes as f64).unwrap();

    // ---- 2. Tessellation level -------------------------------------------------------------------
    let hm = HeightMap::load(
        &repo().join("assets/textures/paving_height.png"),
        tessera_normalmap::Channel::Luma,
        false,
        Default::default(),
    )
    .unwrap();
    let with_level = |l: &str, spacing: &str| {
        paved.replace(
            "level = 19, spacing = \"equal\"",
            &format!("level = {l}, spacing = \"{spacing}\""),
        )
    };
    let (w, h) = (1280, 720);
    let reference = b.run("assets/scenes/paved_ground.toml", &with_level("64", "equal"), w, h);
    writeln!(md, "### Tessellation level (equal spacing), paved ground at {w}×{h}\n").unwrap();
    writeln!(
        md,
        "Reference: level 64. Height error: what the GPU drew (depth read back from straight above, 1024², every ground pixel) against the height field at the same x, z, over the whole map.\n"
    )
    .unwrap();
    writeln!(
        md,
        "| level | triangles | GPU ms | height error RMS / p99 / max (mm) | FLIP vs level 64 |"
    )
    .unwrap();
    writeln!(md, "|---:|---:|---:|---:|---:|").unwrap();
    for l in [1u32, 2, 4, 8, 12, 19, 32, 48, 64] {
        let run = b.run(
            "assets/scenes/paved_ground.toml",
            &with_level(&l.to_string(), "equal"),
            w,
            h,
        );
        let (rms, p99, max) = gpu_height_error(&b.r, &with_level(&l.to_string(), "equal"), &hm);
        writeln!(
            md,
            "| {l} | {} | {:.2} | {:.2} / {:.2} / {:.2} | {:.4} |",
            run.triangles,
            run.ms,
            rms * 1e3,
            p99 * 1e3,
            max * 1e3,
            flip(&reference.image, &run.image)
        )
        .unwrap();
    }

    // ---- 3. Spacing ------------------------------------------------------------------------------
    writeln!(
        md,
        "\n### Tessellation spacing at fractional levels, {w}×{h} (reference: level 64)\n"
    )
    .unwrap();
    writeln!(md, "| level | spacing | triangles | GPU ms | FLIP vs level 64 |").unwrap();
    writeln!(md, "|---:|---|---:|---:|---:|").unwrap();
    for l in ["5.5", "12.5", "24.5"] {
        for s in ["equal", "fractional_odd", "fractional_even"] {
            let run = b.run("assets/scenes/paved_ground.toml", &with_level(l, s), w, h);
            writeln!(
                md,
                "| {l} | {s} | {} | {:.2} | {:.4} |",
                run.triangles,
                run.ms,
                flip(&reference.image, &run.image)
            )
            .unwrap();
        }
    }

    // ---- 4. Adaptive targets ---------------------------------------------------------------------
    writeln!(
        md,
        "\n### Adaptive levels (target edge length on screen, fractional odd), {w}×{h} (reference: level 64)\n"
    )
    .unwrap();
    writeln!(md, "| target px | triangles | GPU ms | FLIP vs level 64 |").unwrap();
    writeln!(md, "|---:|---:|---:|---:|").unwrap();
    for t in [64.0, 32.0, 16.0, 8.0, 4.0, 2.0] {
        let text = paved.replace(
            "tessellation = { mode = \"fixed\", level = 19, spacing = \"equal\" }",
            &format!("tessellation = {{ mode = \"adaptive\", target_px = {t}, spacing = \"fractional_odd\" }}"),
        );
        let run = b.run("assets/scenes/paved_ground.toml", &text, w, h);
        writeln!(
            md,
            "| {t} | {} | {:.2} | {:.4} |",
            run.triangles,
            run.ms,
            flip(&reference.image, &run.image)
        )
        .unwrap();
    }

    // ---- 5. Normal-map kernel and resolution -----------------------------------------------------
    // Seen from above, where parallax is small, against real geometry (512×512-cell heightfield).
    let top = |t: String| {
        t.replace("position = [0.0, 0.95, 1.55]", "position = [0.0, 2.6, 0.001]")
            .replace("target = [0.0, 0.0, 0.1]", "target = [0.0, 0.0, 0.0]")
    };
    let nm = top(read("assets/scenes/compare_normalmap.toml"));
    let geom_text = |cells: u32| {
        read("assets/scenes/compare_highres.toml").replace("cells = [256, 256]", &format!("cells = [{cells}, {cells}]"))
    };
    let truth = b.run("assets/scenes/compare_highres.toml", &top(geom_text(512)), 512, 384);
    writeln!(md, "\n### Normal-map kernel × resolution, 2-triangle quad seen from above, 512×384 (reference: 512×512-cell real geometry)\n").unwrap();
    writeln!(
        md,
        "CPU ms: preparing the scene (median of 5), dominated by deriving the normal map and its mip chain.\n"
    )
    .unwrap();
    writeln!(md, "| kernel | map size | CPU ms | GPU ms | FLIP vs geometry |").unwrap();
    writeln!(md, "|---|---:|---:|---:|---:|").unwrap();
    for k in ["central", "sobel", "scharr", "prewitt", "sobel5"] {
        for size in [64, 128, 256, 512] {
            let text = nm.replace(
                "normal_map = \"derive\"",
                &format!("normal_map = \"derive\"\nnormal_kernel = \"{k}\"\nnormal_map_size = {size}"),
            );
            let run = b.run("assets/scenes/compare_normalmap.toml", &text, 512, 384);
            let cpu = prepare_ms(&b.r, "assets/scenes/compare_normalmap.toml", &text);
            writeln!(
                md,
                "| {k} | {size}² | {cpu:.1} | {:.2} | {:.4} |",
                run.ms,
                flip(&truth.image, &run.image)
            )
            .unwrap();
        }
    }

    // ---- 6. Normal mapping against real geometry -------------------------------------------------
    writeln!(
        md,
        "\n### Normal mapping against real geometry, 512×384 (reference: 512×512-cell geometry from the same view)\n"
    )
    .unwrap();
    writeln!(
        md,
        "| surface | triangles | vertex + index bytes | GPU ms oblique | FLIP oblique | GPU ms from above | FLIP from above |"
    )
    .unwrap();
    writeln!(md, "|---|---:|---:|---:|---:|---:|---:|").unwrap();
    let oblique_truth = b.run("assets/scenes/compare_highres.toml", &geom_text(512), 512, 384);
    let mut rows: Vec<(String, String, String)> = vec![
        (
            "2 triangles, texture only".into(),
            "assets/scenes/compare_lowres.toml".into(),
            read("assets/scenes/compare_lowres.toml"),
        ),
        (
            "2 triangles + normal map (512²)".into(),
            "assets/scenes/compare_normalmap.toml".into(),
            read("assets/scenes/compare_normalmap.toml"),
        ),
    ];
    for cells in [32u32, 64, 128, 256] {
        rows.push((
            format!("{cells}×{cells}-cell geometry"),
            "assets/scenes/compare_highres.toml".into(),
            geom_text(cells),
        ));
    }
    for (label, file, text) in rows {
        let ob = b.run(&file, &text, 512, 384);
        let tp = b.run(&file, &top(text.clone()), 512, 384);
        writeln!(
            md,
            "| {label} | {} | {} | {:.2} | {:.4} | {:.2} | {:.4} |",
            ob.triangles,
            ob.vertex_bytes,
            ob.ms,
            flip(&oblique_truth.image, &ob.image),
            tp.ms,
            flip(&truth.image, &tp.image)
        )
        .unwrap();
    }

    publish("render", &md);
}
