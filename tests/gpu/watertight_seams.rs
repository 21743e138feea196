//! Watertight displacement across hard edges and UV seams (dominant edges and corners,
//! `tessera_mesh::watertight`): each displaced object hides a smaller, unlit, pure-green copy
//! of itself, displacement only moves outward, so any green pixel is a crack. Cube, UV sphere,
//! a glTF box whose faces are rotated UV islands, and a torus, each under four tessellation
//! settings and four views. Positive control: the same scenes with each patch displaced by its
//! own UVs and normals (what Tessera did before) must show green for every object.

use crate::common;

use std::path::Path;

use common::holes::count;
use common::Gpu;
use tessera::{all_finite, Pixels, RenderOptions};
use tessera_vk::ColorFormat;

/// A non-tileable 16-bit height map of random 8×8-texel cells, so that the two sides of any UV
/// seam read different heights (with `address = "clamp"`, nothing wraps either).
fn write_height(dir: &Path) {
    let mut state = 0x2545_f491_u32;
    let mut cells = [0u16; 64];
    for c in &mut cells {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        *c = (state >> 16) as u16;
    }
    let img: image::ImageBuffer<image::Luma<u16>, Vec<u16>> =
        image::ImageBuffer::from_fn(64, 64, |x, y| image::Luma([cells[(y / 8 * 8 + x / 8) as usize]]));
    img.save(dir.join("cells.png")).unwrap();
}

/// A unit box whose six faces are UV islands in a 3 × 2 atlas, face k turned by k · 90°: no
/// edge of it has the same UVs on both sides, and every edge is hard.
fn write_box(dir: &Path) {
    let mut m = tessera_mesh::generate::cube(1.0);
    for (i, uv) in m.uvs.iter_mut().enumerate() {
        let face = i / 4;
        let c = *uv - glam::Vec2::splat(0.5);
        let turned = glam::Vec2::from_angle(face as f32 * std::f32::consts::FRAC_PI_2).rotate(c);
        let cell = glam::Vec2::new((face % 3) as f32, (face / 3) as f32);
        *uv = (cell + glam::Vec2::splat(0.5) + turned * 0.9) / glam::Vec2::new(3.0, 2.0);
    }
    // Tangents follow the turned UVs (MikkTSpace at load).
    m.tangents.clear();
    let source = serde_json::json!({ "asset": { "version": "2.0" } });
    let glb = tessera_bake::glb::write_glb(&m, &source, &[], "tessera tests").unwrap();
    std::fs::write(dir.join("islands.glb"), glb).unwrap();
}

/// The displaced object and its green core: (displaced object keys, core object keys).
const OBJECTS: [(&str, &str, &str); 4] = [
    (
        "cube",
        "mesh = \"cube\"\nsize = [1.5, 1.5]",
        "mesh = \"cube\"\nsize = [1.4, 1.4]",
    ),
    (
        "sphere",
        "mesh = \"sphere\"\nradius = 0.9\nsegments = 16\nrings = 8",
        "mesh = \"sphere\"\nradius = 0.84\nsegments = 16\nrings = 8",
    ),
    (
        "gltf box",
        "mesh = \"gltf\"\npath = \"islands.glb\"\nscale = 1.5",
        "mesh = \"gltf\"\npath = \"islands.glb\"\nscale = 1.4",
    ),
    (
        "torus",
        "mesh = \"torus\"\nradius = 0.9\nminor_radius = 0.35\nsegments = 16\nrings = 8",
        "mesh = \"torus\"\nradius = 0.9\nminor_radius = 0.31\nsegments = 16\nrings = 8",
    ),
];

const TESSELLATION: [&str; 4] = [
    "{ mode = \"fixed\", level = 16, spacing = \"equal\" }",
    "{ mode = \"fixed\", level = 7.4, spacing = \"fractional_odd\" }",
    "{ mode = \"fixed\", level = 11.6, spacing = \"fractional_even\" }",
    "{ mode = \"adaptive\", target_px = 5, spacing = \"fractional_odd\" }",
];

/// Camera (azimuth, elevation) in degrees, 3.4 m from the origin: around the equator both ways
/// and over each pole, so every seam, pole and corner is in some view.
const VIEWS: [(f32, f32); 4] = [(30.0, 35.0), (150.0, -30.0), (270.0, 70.0), (90.0, -70.0)];

fn scene(dir: &Path, object: &str, core: &str, tess: &str, (az, el): (f32, f32)) -> tessera::scene::Scene {
    let (az, el) = (az.to_radians(), el.to_radians());
    let eye = glam::Vec3::new(el.cos() * az.cos(), el.sin(), el.cos() * az.sin()) * 3.4;
    let text = format!(
        r#"
[render]
width = 160
height = 120
background = [1.0, 0.0, 1.0]
[camera]
position = [{}, {}, {}]
target = [0.0, 0.0, 0.0]
[[lights]]
position = [2.0, 3.0, 2.5]
intensity = 20
[materials.cells]
diffuse = [0.7, 0.7, 0.7]
height = "cells.png"
height_scale = 0.12
displace = true
address = "clamp"
[materials.core]
diffuse = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
specular = [0.0, 0.0, 0.0]
emissive = [0.0, 1.0, 0.0]
[[objects]]
{object}
material = "cells"
tessellation = {tess}
[[objects]]
{core}
material = "core"
"#,
        eye.x, eye.y, eye.z
    );
    tessera::scene::Scene::parse(&dir.join("seams.toml"), &text).unwrap()
}

#[test]
fn displacement_is_watertight_across_hard_edges_and_uv_seams() {
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    write_height(dir.path());
    write_box(dir.path());
    let mut renders = 0;
    for (name, object, core) in OBJECTS {
        let mut cracked_before = 0;
        for tess in TESSELLATION {
            for view in VIEWS {
                let s = scene(dir.path(), object, core, tess, view);
                let f = gpu.render(&s, &RenderOptions::default());
                let img = common::srgb(&f);
                let px = (img.width() * img.height()) as usize;
                let bg = count(img, [255, 0, 255]);
                assert!(
                    bg > px / 10 && bg < px * 9 / 10,
                    "{name} {tess} {view:?}: framed ({bg} of {px})"
                );
                assert_eq!(count(img, [0, 255, 0]), 0, "{name} {tess} {view:?}: cracks");
                let before = gpu.render(
                    &s,
                    &RenderOptions {
                        testing: tessera::TestKnobs {
                            own_patch_records: true,
                            ..Default::default()
                        },
                        ..Default::default()
                    },
                );
                cracked_before += count(common::srgb(&before), [0, 255, 0]);
                renders += 2;
            }
        }
        println!("{name}: {cracked_before} green pixels over 16 renders with each patch's own UVs and normals; 0 with dominant edges and corners");
        assert!(
            cracked_before > 0,
            "{name}: the check must see the cracks that per-patch UVs and normals open"
        );
    }
    println!("{renders} renders");
    gpu.finish();
}

#[test]
fn displaced_hard_edges_stay_finite_on_a_float_target() {
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    write_height(dir.path());
    write_box(dir.path());
    for (name, object, core) in OBJECTS {
        let s = scene(dir.path(), object, core, TESSELLATION[3], VIEWS[0]);
        let f = gpu.render(
            &s,
            &RenderOptions {
                format: ColorFormat::Rgba32Float,
                ..Default::default()
            },
        );
        let Pixels::Float(img) = &f.pixels else { panic!() };
        assert!(all_finite(img), "{name}");
    }
    gpu.finish();
}
