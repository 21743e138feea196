//! Tessellation or parallax? The paved ground at 1920×1080 with `midlevel = 1` (so both describe
//! one surface), from the lecture's camera and from a low camera 10° above the ground: normal
//! mapping alone, the four parallax methods (occlusion at 8–64 layers, with shadows, and with
//! the pre-computed LOD instead of mip 0) and tessellated displacement at levels 8, 19, 64 and
//! adaptive 8 px, all with the same derived normal map.
//!
//! Error is FLIP against a reference that is no row: tessellated level 64 rendered at 2× and
//! box-downsampled. "Silhouette FLIP" is the mean over pixels within 4 px of the reference's
//! ground/background edge. GPU time is the median of `TESSERA_BENCH_FRAMES` (default 10) frames.
//! Results go to `target/bench-results/parallax.md`.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

use tessera::scene::Scene;
use tessera::RenderOptions;
use tessera::Renderer;
use tessera_vk::{Context, ContextDesc};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

const BASE: &str = "assets/scenes/paved_ground_parallax.toml";

struct Row {
    label: &'static str,
    /// Replaces `parallax = "occlusion"\nparallax_layers = [8, 32]` in the base scene.
    material: String,
    /// Appended to the ground object.
    object: &'static str,
}

fn rows() -> Vec<Row> {
    let p = |label, material: &str| Row {
        label,
        material: material.to_string(),
        object: "",
    };
    let t = |label, object| Row {
        label,
        material: "displace = true".into(),
        object,
    };
    vec![
        p("normal mapping only", ""),
        p("parallax basic", "parallax = \"basic\""),
        p("parallax steep, 8–32 layers", "parallax = \"steep\""),
        p(
            "parallax occlusion, 8 layers",
            "parallax = \"occlusion\"\nparallax_layers = [8, 8]",
        ),
        p(
            "parallax occlusion, 16 layers",
            "parallax = \"occlusion\"\nparallax_layers = [16, 16]",
        ),
        p(
            "parallax occlusion, 32 layers",
            "parallax = \"occlusion\"\nparallax_layers = [32, 32]",
        ),
        p(
            "parallax occlusion, 64 layers",
            "parallax = \"occlusion\"\nparallax_layers = [64, 64]",
        ),
        p(
            "parallax occlusion, 32 layers, pre-computed LOD",
            "parallax = \"occlusion\"\nparallax_layers = [32, 32]\nparallax_lod = \"precomputed\"",
        ),
        p("parallax relief, 8–32 layers + 5 steps", "parallax = \"relief\""),
        p(
            "parallax occlusion, 32 layers + shadows",
            "parallax = \"occlusion\"\nparallax_layers = [32, 32]\nparallax_shadows = true",
        ),
        t("tessellated, level 8", "tessellation = { mode = \"fixed\", level = 8 }"),
        t(
            "tessellated, level 19",
            "tessellation = { mode = \"fixed\", level = 19 }",
        ),
        t(
            "tessellated, level 64",
            "tessellation = { mode = \"fixed\", level = 64 }",
        ),
        t(
            "tessellated, adaptive 8 px",
            "tessellation = { mode = \"adaptive\", target_px = 8, spacing = \"fractional_odd\" }",
        ),
    ]
}

fn scene_text(row: &Row, camera: &str) -> String {
    let base = std::fs::read_to_string(repo().join(BASE)).unwrap();
    let text = base
        .replace("parallax = \"occlusion\"\nparallax_layers = [8, 32]", &row.material)
        .replace(
            "material = \"paving\"",
            &format!("material = \"paving\"\n{}", row.object),
        );
    text.replace("position = [0.0, 6.2, 8.6]\ntarget = [0.0, -0.2, 0.6]", camera)
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let frames: u32 = std::env::var("TESSERA_BENCH_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10);
    let ctx = Arc::new(Context::new(&ContextDesc::from_env()).expect("Vulkan device"));
    let device = format!(
        "{} ({} {})",
        ctx.caps().device_name,
        ctx.caps().driver_name,
        ctx.caps().driver_info
    );
    let mut r = Renderer::new(&ctx).expect("renderer");
    let (w, h) = (1920u32, 1080u32);
    let mut md = format!("Device: {device}. GPU time: median of {frames} frames, {w}×{h}.\n");
    let cameras = [
        (
            "the lecture's camera",
            "position = [0.0, 6.2, 8.6]\ntarget = [0.0, -0.2, 0.6]",
        ),
        (
            "a low camera, 10° above the ground",
            "position = [0.0, 1.25, 7.0]\ntarget = [0.0, 0.0, 0.0]",
        ),
    ];
    let bg = {
        let s = Scene::parse(&repo().join(BASE), &std::fs::read_to_string(repo().join(BASE)).unwrap()).unwrap();
        [
            tessera::accuracy::linear_to_srgb(s.background.x),
            tessera::accuracy::linear_to_srgb(s.background.y),
            tessera::accuracy::linear_to_srgb(s.background.z),
        ]
    };
    for (view, camera) in cameras {
        let render = |r: &mut Renderer, text: &str, w: u32, h: u32, frames: u32| {
            let scene = Scene::parse(&repo().join(BASE), text).unwrap_or_else(|e| panic!("{e}"));
            r.render(
                &scene,
                &RenderOptions {
                    width: Some(w),
                    height: Some(h),
                    frames,
                    ..Default::default()
                },
            )
            .unwrap_or_else(|e| panic!("{e}"))
        };
        let all = rows();
        let reference_row = &all[12];
        let big = render(&mut r, &scene_text(reference_row, camera), 2 * w, 2 * h, 1);
        let reference = tessera::accuracy::downsample(big.pixels.as_srgb8().unwrap(), 2);
        // The silhouette band: within 4 px of a ground/background edge of the reference.
        let ground = |x: i64, y: i64| {
            let p = reference.get_pixel(x.clamp(0, w as i64 - 1) as u32, y.clamp(0, h as i64 - 1) as u32);
            p.0[..3] != bg
        };
        let mut band = vec![false; (w * h) as usize];
        for y in 0..h as i64 {
            for x in 0..w as i64 {
                let g = ground(x, y);
                let edge = (-4..=4).any(|dy| (-4..=4).any(|dx| ground(x + dx, y + dy) != g));
                band[(y as u32 * w + x as u32) as usize] = edge;
            }
        }
        let band_px = band.iter().filter(|&&b| b).count();
        writeln!(md, "\n#### Paved ground from {view}\n").unwrap();
        writeln!(
            md,
            "Reference: tessellated level 64 at {}×{}, downsampled. Silhouette band: {band_px} pixels.\n",
            2 * w,
            2 * h
        )
        .unwrap();
        writeln!(
            md,
            "| method | GPU ms | FLIP | silhouette FLIP | fragment invocations | triangles |"
        )
        .unwrap();
        writeln!(md, "|---|---:|---:|---:|---:|---:|").unwrap();
        for row in &all {
            let text = scene_text(row, camera);
            // Warm up (first-use shader compilation is not timed), then time.
            render(&mut r, &text, 64, 36, 1);
            let f = render(&mut r, &text, w, h, frames);
            let img = f.pixels.as_srgb8().unwrap();
            let map = tessera::testing::flip_map(&reference, img).to_vec();
            let mean = map.iter().sum::<f32>() / map.len() as f32;
            let sil = map.iter().zip(&band).filter(|(_, &b)| b).map(|(e, _)| *e).sum::<f32>() / band_px.max(1) as f32;
            let ps = f.stats.pipeline_statistics.unwrap_or_default();
            writeln!(
                md,
                "| {} | {:.2} | {mean:.4} | {sil:.4} | {} | {} |",
                row.label,
                f.stats.median_gpu_ms().unwrap_or(f64::NAN),
                ps.fragment_shader_invocations,
                ps.clipping_invocations
            )
            .unwrap();
        }
    }
    let out = repo().join("target/bench-results");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("parallax.md"), &md).unwrap();
    println!("{md}");
}
