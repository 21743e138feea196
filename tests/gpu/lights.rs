//! Lights as glTF's KHR_lights_punctual has them: inverse-square falloff of point lights, the
//! range window, directional lights without falloff, spot cones, intensities, the 8-light limit,
//! and the golden of all three kinds on the paving.

use crate::common;

use common::{parse, Gpu};
use tessera::{Pixels, RenderOptions};
use tessera_vk::ColorFormat;

/// A white, unlit-by-ambient, non-specular 4 m quad seen from straight above on a 65² float
/// target, so that the centre pixel looks at the origin.
fn lit_quad(lights: &str) -> tessera::scene::Scene {
    parse(&format!(
        r#"
[render]
width = 65
height = 65
ambient = [0, 0, 0]
[camera]
position = [0.0, 3.0, 0.0001]
target = [0.0, 0.0, 0.0]
fov_y_deg = 40
{lights}
[materials.m]
specular = [0, 0, 0]
[[objects]]
mesh = "quad"
size = [4.0, 4.0]
material = "m"
"#
    ))
}

fn center_and_corner(gpu: &mut Gpu, scene: &tessera::scene::Scene) -> (f32, f32) {
    let f = gpu.render(
        scene,
        &RenderOptions {
            format: ColorFormat::Rgba32Float,
            ..Default::default()
        },
    );
    let Pixels::Float(img) = &f.pixels else { panic!() };
    assert!(tessera::all_finite(img));
    (img.get_pixel(32, 32).0[0], img.get_pixel(2, 2).0[0])
}

#[test]
fn point_lights_fall_off_with_the_inverse_square_and_stop_at_their_range() {
    let mut gpu = Gpu::new();
    let at = |h: f32, extra: &str| {
        lit_quad(&format!(
            "[[lights]]\nposition = [0.0, {h}, 0.0]\nintensity = 2.0\n{extra}"
        ))
    };
    let (c1, _) = center_and_corner(&mut gpu, &at(1.0, ""));
    let (c2, _) = center_and_corner(&mut gpu, &at(2.0, ""));
    println!("centre under the light: {c1} at 1 m, {c2} at 2 m");
    // n·l = 1 straight below; intensity 2 cd at 1 m gives 2, at 2 m a quarter of that.
    assert!((c1 - 2.0).abs() < 0.01, "{c1}");
    assert!((c2 - 0.5).abs() < 0.0025, "{c2}");
    // A range of 1.5 m: the light at 1 m still reaches the centre, windowed by (1 − (d/r)⁴)².
    let (c, corner) = center_and_corner(&mut gpu, &at(1.0, "range = 1.5"));
    let w = (1.0f32 - (1.0f32 / 1.5).powi(4)).powi(2);
    assert!((c - 2.0 * w).abs() < 0.01, "{c} vs {}", 2.0 * w);
    assert_eq!(corner, 0.0, "beyond the range nothing is lit");
    gpu.finish();
}

#[test]
fn directional_lights_do_not_fall_off_and_spots_have_cones() {
    let mut gpu = Gpu::new();
    // Straight down at 0.8 lux: every pixel of the quad gets exactly 0.8.
    let (c, corner) = center_and_corner(
        &mut gpu,
        &lit_quad("[[lights]]\ntype = \"directional\"\ndirection = [0, -1, 0]\nintensity = 0.8"),
    );
    assert!((c - 0.8).abs() < 1e-4 && (corner - 0.8).abs() < 1e-4, "{c} {corner}");
    // A spot 1 m up pointing down, cones 10° and 20°: full at the centre, dark at the corner
    // (about 60° off its axis).
    let (c, corner) = center_and_corner(
        &mut gpu,
        &lit_quad("[[lights]]\ntype = \"spot\"\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\ninner_cone_deg = 10\nouter_cone_deg = 20"),
    );
    assert!((c - 1.0).abs() < 0.01 && corner == 0.0, "{c} {corner}");
    gpu.finish();
}

#[test]
fn light_keys_say_what_is_wrong() {
    let bad = |light: &str, key: &str, needle: &str| {
        let text = format!("[camera]\nposition = [0, 1, 1]\ntarget = [0, 0, 0]\n[[lights]]\n{light}\n");
        let e = tessera::scene::Scene::parse(&common::repo().join("assets/scenes/x.toml"), &text).unwrap_err();
        assert!(e.key == key && e.to_string().contains(needle), "{light}: {e}");
    };
    bad(
        "type = \"area\"\nposition = [0, 1, 0]",
        "lights[0].type",
        "point, directional, spot",
    );
    bad("intensity = 1", "lights[0].position", "needs `position");
    bad(
        "type = \"directional\"\ndirection = [0, -1, 0]\nposition = [0, 1, 0]",
        "lights[0].position",
        "no effect on a directional",
    );
    bad(
        "type = \"directional\"\ndirection = [0, 0, 0]",
        "lights[0].direction",
        "must not be zero",
    );
    bad("position = [0, 1, 0]\nintensity = -1", "lights[0].intensity", "≥ 0");
    bad("position = [0, 1, 0]\nrange = 0", "lights[0].range", "positive");
    bad(
        "type = \"spot\"\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\ninner_cone_deg = 30\nouter_cone_deg = 20",
        "lights[0].outer_cone_deg",
        "inner < outer",
    );
    bad(
        "position = [0, 1, 0]\ninner_cone_deg = 5",
        "lights[0].inner_cone_deg",
        "no effect on a point",
    );
    let many = "[[lights]]\nposition = [0, 1, 0]\n".repeat(9);
    let e = tessera::scene::Scene::parse(
        &common::repo().join("assets/scenes/x.toml"),
        &format!("[camera]\nposition = [0, 1, 1]\ntarget = [0, 0, 0]\n{many}"),
    )
    .unwrap_err();
    assert!(e.to_string().contains("at most 8"), "{e}");
}

#[test]
fn eight_lights_each_add_their_share() {
    // Eight identical point lights give eight times one light's light: every slot is used.
    let mut gpu = Gpu::new();
    let one = "[[lights]]\nposition = [0.0, 2.0, 0.0]\nintensity = 0.5\n";
    let (c1, _) = center_and_corner(&mut gpu, &lit_quad(one));
    let (c8, _) = center_and_corner(&mut gpu, &lit_quad(&one.repeat(8)));
    assert!((c8 - 8.0 * c1).abs() < 1e-4, "{c8} vs 8 × {c1}");
    gpu.finish();
}

#[test]
fn lights_golden() {
    let mut gpu = Gpu::new();
    let f = gpu.render_file("assets/scenes/lights_spot_directional.toml");
    common::golden("lights_spot_directional", common::srgb(&f), common::GOLDEN);
    gpu.finish();
}

#[test]
fn gltf_files_bring_their_punctual_lights() {
    use base64::Engine as _;
    let dir = tempfile::tempdir().unwrap();
    // One triangle and a point light 2 m above it, on a node at x = 1.
    let verts: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let b64 = base64::engine::general_purpose::STANDARD.encode(bytemuck::cast_slice(&verts));
    let gltf = format!(
        r#"{{"asset":{{"version":"2.0"}},"extensionsUsed":["KHR_lights_punctual"],
        "extensions":{{"KHR_lights_punctual":{{"lights":[{{"type":"point","color":[1,0.5,0.5],"intensity":4}}]}}}},
        "buffers":[{{"byteLength":36,"uri":"data:application/octet-stream;base64,{b64}"}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,0,1]}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
        "nodes":[{{"mesh":0}},{{"translation":[1,2,0],"extensions":{{"KHR_lights_punctual":{{"light":0}}}}}}],
        "scenes":[{{"nodes":[0,1]}}],"scene":0}}"#
    );
    std::fs::write(dir.path().join("lit.gltf"), gltf).unwrap();
    let text = "[camera]\nposition = [0, 3, 3]\ntarget = [0, 0, 0]\n[[objects]]\nmesh = \"gltf\"\npath = \"lit.gltf\"\ntranslation = [0, 0, -1]\n";
    let scene = tessera::scene::Scene::parse(&dir.path().join("s.toml"), text).unwrap();
    assert_eq!(scene.lights.len(), 1, "the file's light joins the scene's");
    let l = scene.lights[0];
    assert_eq!(
        l.position,
        glam::Vec3::new(1.0, 2.0, -1.0),
        "moved by the object's transform"
    );
    assert_eq!((l.intensity, l.diffuse), (4.0, glam::Vec3::new(1.0, 0.5, 0.5)));
}
