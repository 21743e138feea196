//! The accuracy sweeps' ground truth (`tessera::accuracy::truth`, a CPU ray tracer) against the
//! GPU where the two must agree: flat ground (the same shading, no geometry to approximate),
//! a smooth height field that tessellation converges on, and a mesh the rasteriser draws as
//! it is.

use tessera::accuracy::{self, truth};
use tessera::scene::Scene;
use tessera::RenderOptions;

use crate::common;

const W: u32 = 320;
const H: u32 = 180;

fn traced(scene: &Scene, n: u32) -> image::RgbaImage {
    let d = truth::TruthDesc {
        width: W,
        height: H,
        rays_per_side: n,
        seed: 0,
    };
    truth::render(scene, &d, &|| {}).expect("traced")
}

/// The GPU's best image of `scene`: at 2× with 4× MSAA (lavapipe's most), box-filtered down.
fn best(gpu: &mut common::Gpu, scene: &Scene) -> image::RgbaImage {
    let f = gpu.render(
        scene,
        &RenderOptions {
            width: Some(2 * W),
            height: Some(2 * H),
            samples: Some(4),
            ..Default::default()
        },
    );
    accuracy::downsample(common::srgb(&f), 2)
}

fn paved(edit: impl Fn(String) -> String) -> Scene {
    let path = common::repo().join("assets/scenes/paved_ground.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    Scene::parse(&path, &edit(text)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn flat_ground_traced_and_rasterised_agree() {
    // The paved ground undisplaced and without its normal map: albedo texture, Phong term and a
    // point light, which both sides compute with the same formulas. Measured on lavapipe
    // (Mesa 25.0.7): FLIP mean 0.0065 (the GPU's texture filtered by mips, the truth's by rays).
    let flat = paved(|t| {
        t.replace("displace = true\n", "")
            .replace("normal_map = \"derive\"\n", "")
            .replace(
                "tessellation = { mode = \"fixed\", level = 19, spacing = \"equal\" }\n",
                "",
            )
    });
    assert!(flat.objects[0].tessellation.is_none());
    let mut gpu = common::Gpu::new();
    let cpu = traced(&flat, 4);
    let e = accuracy::flip_mean(&cpu, &best(&mut gpu, &flat));
    eprintln!("flat ground: FLIP {e:.4}");
    assert!(e <= 0.01, "FLIP {e}");
    gpu.finish();
}

#[test]
fn tessellation_converges_on_the_traced_smooth_field() {
    // A smooth field (two sines, 512², 16-bit): finer levels come closer to the truth, and
    // level 64 at 2× with 4× MSAA is within FLIP 0.02 of it. Measured on lavapipe (Mesa 25.0.7):
    // levels 2, 8, 64: 0.0741, 0.0169, 0.0047 (the last at the 16-ray truth's own noise).
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("smooth.png");
    image::ImageBuffer::from_fn(512, 512, |x, y| {
        let (u, v) = (x as f32 / 512.0, y as f32 / 512.0);
        let h = 0.5 + 0.3 * (std::f32::consts::TAU * 2.0 * u).sin() * (std::f32::consts::TAU * 3.0 * v).cos();
        image::Luma([(h * 65535.0) as u16])
    })
    .save(&map)
    .unwrap();
    let scene = |level: u32| {
        paved(|t| {
            t.replace(
                "albedo = \"../textures/paving_albedo.png\"\n",
                "diffuse = [0.7, 0.62, 0.5]\n",
            )
            .replace(
                "\"../textures/paving_height.png\"",
                &format!("{:?}", map.display().to_string()),
            )
            .replace("height_scale = 0.14", "height_scale = 0.5")
            .replace("level = 19", &format!("level = {level}"))
        })
    };
    let mut gpu = common::Gpu::new();
    let cpu = traced(&scene(64), 4);
    let e: Vec<f64> = [2, 8, 64]
        .iter()
        .map(|&l| accuracy::flip_mean(&cpu, &best(&mut gpu, &scene(l))))
        .collect();
    eprintln!("smooth field: FLIP at levels 2, 8, 64: {e:.4?}");
    assert!(e[0] > e[1] && e[1] > e[2], "{e:?}");
    assert!(e[2] <= 0.02, "{e:?}");
    gpu.finish();
}

#[test]
fn the_traced_mesh_is_the_rasterised_mesh() {
    // The bake's 6,912-triangle torus, whose truth is the mesh itself: vertex normals
    // interpolated across each triangle on both sides. Measured on lavapipe (Mesa 25.0.7):
    // FLIP mean 0.0048.
    let scene = common::load("assets/scenes/bake_high.toml");
    let mut gpu = common::Gpu::new();
    let e = accuracy::flip_mean(&traced(&scene, 4), &best(&mut gpu, &scene));
    eprintln!("torus: FLIP {e:.4}");
    assert!(e <= 0.01, "FLIP {e}");
    gpu.finish();
}
