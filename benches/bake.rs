//! Pre-computed normals, measured. The bake figure's torus (6,912 → 690 triangles) and
//! DamagedHelmet (from `../shared`, 15,452 → 3,337): FLIP mean of each cheap version against the
//! high mesh's own render, from the figure's camera at 1280×800, with GPU time (median of
//! `TESSERA_BENCH_FRAMES`, default 10) and the vertex, index and texture bytes the renderer
//! uploaded. Then the bake's own speed on a 10,000 → 1,000 triangle pair, per megatexel, on all
//! threads and on one. Results go to `target/bench-results/bake.md`.

mod common;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use tessera::scene::Scene;
use tessera::RenderOptions;
use tessera::Renderer;
use tessera_bake::{BakeDesc, HighMesh, Rays, SimplifyDesc, Target};
use tessera_vk::{Context, ContextDesc};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

struct Shot {
    img: image::RgbaImage,
    gpu_ms: f64,
    triangles: u64,
    bytes: (u64, u64),
}

fn render(r: &mut Renderer, scene_path: &Path, text: &str, frames: u32) -> Shot {
    let scene = Scene::parse(scene_path, text).unwrap_or_else(|e| panic!("{e}"));
    let opts = |w, h, frames| RenderOptions {
        width: Some(w),
        height: Some(h),
        frames,
        ..Default::default()
    };
    // Warm up: first-use shader compilation is not timed.
    r.render(&scene, &opts(64, 40, 1)).unwrap();
    let f = r
        .render(&scene, &opts(1280, 800, frames))
        .unwrap_or_else(|e| panic!("{e}"));
    Shot {
        img: f.pixels.as_srgb8().unwrap().clone(),
        gpu_ms: f.stats.median_gpu_ms().unwrap_or(f64::NAN),
        triangles: f.stats.static_triangles,
        bytes: (
            f.stats.prepared.vertex_bytes + f.stats.prepared.index_bytes,
            f.stats.prepared.texture_bytes,
        ),
    }
}

fn kib(b: u64) -> String {
    format!("{:.0}", b as f64 / 1024.0)
}

/// Bakes `high` into `low` at `size`, writes the PNG, returns its path and the bake time.
fn bake_png(high: &HighMesh, low: &tessera_mesh::Mesh, size: u32, rays: Option<Rays>, out: &Path) -> (PathBuf, f64) {
    let t = Instant::now();
    let b = tessera_bake::bake(
        high,
        low,
        &BakeDesc {
            size,
            rays,
            ..Default::default()
        },
        &|_| {},
    )
    .unwrap();
    let secs = t.elapsed().as_secs_f64();
    let p = out.join(format!("baked_{size}.png"));
    tessera_bake::encode_normals(&b, 8).save(&p).unwrap();
    (p, secs)
}

#[allow(clippy::too_many_arguments)]
fn table(
    md: &mut String,
    r: &mut Renderer,
    frames: u32,
    title: &str,
    scene_path: &Path,
    high_text: &str,
    low_text: &str,
    baked_text: &dyn Fn(&Path) -> String,
    maps: &[(u32, PathBuf, f64)],
) {
    let reference = render(r, scene_path, high_text, frames);
    let low = render(r, scene_path, low_text, frames);
    writeln!(md, "\n#### {title}\n").unwrap();
    writeln!(
        md,
        "| version | triangles | GPU ms | FLIP mean vs high | vertex + index KiB | texture KiB | bake s |"
    )
    .unwrap();
    writeln!(md, "|---|---:|---:|---:|---:|---:|---:|").unwrap();
    let row = |md: &mut String, name: &str, s: &Shot, flip: f64, bake: Option<f64>| {
        writeln!(
            md,
            "| {name} | {} | {:.2} | {flip:.4} | {} | {} | {} |",
            s.triangles,
            s.gpu_ms,
            kib(s.bytes.0),
            kib(s.bytes.1),
            bake.map(|b| format!("{b:.2}")).unwrap_or_else(|| "–".into())
        )
        .unwrap();
    };
    row(md, "high mesh (the reference)", &reference, 0.0, None);
    row(
        md,
        "low mesh, no map",
        &low,
        tessera::accuracy::flip_mean(&reference.img, &low.img),
        None,
    );
    for (size, path, secs) in maps {
        let s = render(r, scene_path, &baked_text(path), frames);
        row(
            md,
            &format!("low mesh + baked {size}²"),
            &s,
            tessera::accuracy::flip_mean(&reference.img, &s.img),
            Some(*secs),
        );
    }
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
    let tmp = tempfile::tempdir().unwrap();
    let threads = rayon::current_num_threads();
    let mut md =
        format!("Device: {device}. 1280×800, GPU time: median of {frames} frames. Bakes on {threads} threads.\n");

    // The figure's torus.
    let scenes = repo().join("assets/scenes");
    let read = |n: &str| std::fs::read_to_string(scenes.join(n)).unwrap();
    let high_scene =
        tessera_mesh::gltf::load(&repo().join("assets/models/bumpy_torus.glb"), Default::default()).unwrap();
    let high = HighMesh::new(high_scene.mesh, Vec::new()).unwrap();
    let low = tessera_mesh::gltf::load(&repo().join("assets/models/bumpy_torus_low.glb"), Default::default())
        .unwrap()
        .mesh;
    let maps: Vec<(u32, PathBuf, f64)> = [256, 512, 1024, 2048]
        .iter()
        .map(|&size| {
            let (p, secs) = bake_png(&high, &low, size, None, tmp.path());
            (size, p, secs)
        })
        .collect();
    let baked_text = read("bake_low_baked.toml");
    table(
        &mut md,
        &mut r,
        frames,
        "Paved torus, 6,912 → 690 triangles (the figure)",
        &scenes.join("bake_low.toml"),
        &read("bake_high.toml"),
        &read("bake_low.toml"),
        &|p: &Path| baked_text.replace("../textures/bumpy_torus_normal.png", p.to_str().unwrap()),
        &maps,
    );

    // DamagedHelmet, when ../shared is there.
    let helmet = repo().join("../shared/assets/gltf/DamagedHelmet/glTF/DamagedHelmet.gltf");
    if helmet.exists() {
        let folder = helmet.parent().unwrap().canonicalize().unwrap();
        let g = tessera_mesh::gltf::load(&helmet, Default::default()).unwrap();
        let s = tessera_bake::simplify(
            &g.mesh,
            &SimplifyDesc {
                target: Target::Ratio(0.1),
                ..Default::default()
            },
        )
        .unwrap();
        let json = tessera_bake::glb::source_json(&helmet).unwrap();
        let low_path = tmp.path().join("helmet_low.glb");
        std::fs::write(
            &low_path,
            tessera_bake::glb::write_glb(&s.mesh, &json, &g.images, "bench").unwrap(),
        )
        .unwrap();
        let low = tessera_mesh::gltf::load(&low_path, Default::default()).unwrap();
        let map = Arc::new(tessera_bake::NormalTexture::open(&folder.join("Default_normal.jpg"), 1.0).unwrap());
        let high = HighMesh::new(g.mesh.clone(), vec![Some(map)]).unwrap();
        let (lo, hi) = low.mesh.bounds().unwrap();
        let d = (hi - lo).length() * 0.1;
        let hdir = tmp.path().join("helmet");
        std::fs::create_dir_all(&hdir).unwrap();
        let maps: Vec<(u32, PathBuf, f64)> = [256, 512, 1024, 2048]
            .iter()
            .map(|&size| {
                let (p, secs) = bake_png(
                    &high,
                    &low.mesh,
                    size,
                    Some(Rays::Distances { front: d, back: d }),
                    &hdir,
                );
                (size, p, secs)
            })
            .collect();
        let text = |model: &Path, normal: Option<&Path>| {
            let nm = normal
                .map(|p| format!("normal_map = {:?}", p.to_str().unwrap()))
                .unwrap_or_default();
            format!(
                "[camera]\nposition = [2.2, 0.4, 2.2]\ntarget = [0.0, 0.0, 0.0]\nfov_y_deg = 40\n\
                 [[lights]]\nposition = [-2.0, 2.0, 3.0]\nintensity = 17.0\n[materials.helmet]\nalbedo = {:?}\n\
                 specular = [0.3, 0.3, 0.3]\nshininess = 32\n{nm}\n[[objects]]\nmesh = \"gltf\"\npath = {:?}\nmaterial = \"helmet\"\n",
                folder.join("Default_albedo.jpg").to_str().unwrap(),
                model.to_str().unwrap()
            )
        };
        let sp = tmp.path().join("helmet.toml");
        table(
            &mut md,
            &mut r,
            frames,
            &format!(
                "DamagedHelmet, {} → {} triangles, rebaked into its own UV layout (rays 10% of the diagonal)",
                s.triangles_before, s.triangles_after
            ),
            &sp,
            &text(&helmet, Some(&folder.join("Default_normal.jpg"))),
            &text(&low_path, None),
            &|p: &Path| text(&low_path, Some(p)),
            &maps,
        );
    } else {
        writeln!(md, "\n(DamagedHelmet skipped: ../shared/assets is absent.)").unwrap();
    }
    drop(r);
    drop(ctx);

    // Bake speed: a 10,000-triangle torus and its 1,000-triangle simplification.
    let high10k = tessera::assets::bumpy_torus_cells(100, 50);
    let s = tessera_bake::simplify(
        &high10k,
        &SimplifyDesc {
            target: Target::Triangles(1000),
            ..Default::default()
        },
    )
    .unwrap();
    let high = HighMesh::new(high10k, Vec::new()).unwrap();
    writeln!(
        md,
        "\n#### Bake speed, {} → {} triangles\n\n| size | threads | occlusion rays | median s | s per megatexel |\n|---|---:|---:|---:|---:|",
        high.mesh().primitive_count(),
        s.triangles_after
    )
    .unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    for (size, ao, pool) in [
        (1024u32, 0u32, false),
        (2048, 0, false),
        (1024, 0, true),
        (512, 64, false),
    ] {
        let run = || {
            common::median_time(3, || {
                tessera_bake::bake(
                    &high,
                    &s.mesh,
                    &BakeDesc {
                        size,
                        ao_rays: ao,
                        ..Default::default()
                    },
                    &|_| {},
                )
                .unwrap();
            })
        };
        let (secs, t) = if pool { (one.install(run), 1) } else { (run(), threads) };
        let mtex = (size as f64).powi(2) / 1e6;
        writeln!(md, "| {size}² | {t} | {ao} | {secs:.3} | {:.3} |", secs / mtex).unwrap();
    }
    common::publish("bake", &md);
}
