//! Large worlds: a scene 10⁵ m from the world origin renders like the same scene at the origin
//! (camera-relative rendering: positions stay f64 on the CPU, the GPU sees `world − eye`), for
//! Phong shading, normal mapping and displacement. Positive control: the same far scene drawn
//! with a world-space view (`origin` zero, as before) must miss the bound. Also: a camera inside
//! a displaced patch's bounds, geometry through the near plane, and a far/near ratio of 10⁶.

use crate::common;

use common::Gpu;
use glam::DVec3;
use tessera::scene::Scene;
use tessera::{all_finite, OffscreenTarget, Pixels, RenderOptions};
use tessera::{FrameParams, GpuScene, PrepareOptions};
use tessera_vk::ColorFormat;

/// FLIP mean between the scene at the origin and at 10⁵ m. Set on lavapipe (Mesa 22.3, LLVM 15),
/// where the two agree to 0.0 (bit-identical) in the run that set it; the bound leaves room for
/// drivers whose rasteriser snaps differently.
const FAR_FLIP_BOUND: f64 = 0.01;

/// A Phong sphere, a normal-mapped brick wall and a displaced paving ground, shifted by `o`.
fn scene_at(o: DVec3, extra_camera: &str) -> Scene {
    let p = |x: f64, y: f64, z: f64| format!("[{}, {}, {}]", x + o.x, y + o.y, z + o.z);
    let text = format!(
        r#"
[render]
width = 320
height = 240
background = [0.05, 0.05, 0.08]
[camera]
position = {cam}
target = {target}
{extra_camera}
[[lights]]
position = {light}
intensity = 40
[materials.plastic]
diffuse = [0.8, 0.3, 0.2]
specular = [0.6, 0.6, 0.6]
shininess = 48
[materials.bricks]
albedo = "../textures/bricks_albedo.png"
height = "../textures/bricks_height.png"
normal_map = "derive"
[materials.paving]
albedo = "../textures/paving_albedo.png"
height = "../textures/paving_height.png"
height_scale = 0.12
displace = true
normal_map = "derive"
[[objects]]
mesh = "sphere"
radius = 0.6
segments = 32
rings = 16
material = "plastic"
translation = {sphere}
[[objects]]
mesh = "quad"
size = [2.0, 2.0]
material = "bricks"
rotation_deg = [90, 0, 0]
translation = {wall}
[[objects]]
mesh = "grid"
size = [4.0, 4.0]
cells = [4, 4]
material = "paving"
translation = {ground}
tessellation = {{ mode = "fixed", level = 12 }}
"#,
        cam = p(0.4, 1.6, 4.2),
        target = p(0.0, 0.3, 0.0),
        light = p(2.0, 3.0, 3.0),
        sphere = p(-0.9, 0.7, 0.3),
        wall = p(0.8, 1.0, -0.8),
        ground = p(0.0, 0.0, 0.0),
    );
    Scene::parse(&common::repo().join("assets/scenes/large_world.toml"), &text).unwrap()
}

const FAR: DVec3 = DVec3::new(1.0e5, 0.0, -1.0e5);

#[test]
fn a_scene_far_from_the_origin_renders_like_one_at_it() {
    let mut gpu = Gpu::new();
    let near = gpu.render(&scene_at(DVec3::ZERO, ""), &RenderOptions::default());
    let far_scene = scene_at(FAR, "");
    let far = gpu.render(&far_scene, &RenderOptions::default());
    let (a, b) = (common::srgb(&near), common::srgb(&far));
    let flip = tessera::accuracy::flip_mean(a, b);
    println!("FLIP mean, origin against 1e5 m: {flip:.5}");
    assert!(flip <= FAR_FLIP_BOUND, "FLIP {flip} over {FAR_FLIP_BOUND}");
    // Each effect is in the picture (the scene is not empty).
    let lit = a.pixels().filter(|p| p.0[0] > 40 || p.0[1] > 40).count();
    assert!(lit > (a.width() * a.height() / 3) as usize, "{lit} lit pixels");

    // Positive control: the far scene with a world-space view, as Tessera drew before (f32
    // world positions on the GPU, a view matrix whose translation is 10⁵).
    let ctx = gpu.renderer.context().clone();
    let target = OffscreenTarget::new(&ctx, 320, 240, ColorFormat::Rgba8Srgb).unwrap();
    let mut params = FrameParams::from_scene(&far_scene, 320, 240);
    params.view = far_scene.camera.view();
    params.origin = DVec3::ZERO;
    let opts = PrepareOptions {
        frames_in_flight: 1,
        ..Default::default()
    };
    let mut prepared = GpuScene::prepare(&gpu.renderer, &far_scene, &target.desc(), &opts).unwrap();
    target.draw(&mut prepared, &params, far_scene.background).unwrap();
    let world = target.read().unwrap().as_srgb8().unwrap().clone();
    let world_flip = tessera::accuracy::flip_mean(a, &world);
    println!("FLIP mean, origin against 1e5 m with a world-space view: {world_flip:.5}");
    assert!(
        world_flip > 2.0 * FAR_FLIP_BOUND,
        "the world-space view must show what camera-relative rendering fixes ({world_flip})"
    );
    // And the same path with the origin at the eye agrees with the offscreen renderer.
    let params = FrameParams::from_scene(&far_scene, 320, 240);
    target.draw(&mut prepared, &params, far_scene.background).unwrap();
    assert_eq!(target.read().unwrap().as_srgb8().unwrap().as_raw(), b.as_raw());
    drop(prepared);
    drop(target);
    drop(ctx);
    gpu.finish();
}

#[test]
fn hard_camera_placements_stay_finite_and_drawn() {
    let mut gpu = Gpu::new();
    let float = RenderOptions {
        format: ColorFormat::Rgba32Float,
        ..Default::default()
    };
    let drawn = |f: &tessera::Frame, what: &str| {
        let Pixels::Float(img) = &f.pixels else { panic!() };
        assert!(all_finite(img), "{what}: every pixel finite");
        // Not background: something of the scene covers at least a tenth of the view.
        let bg = [0.05f32, 0.05, 0.08];
        let covered = img
            .pixels()
            .filter(|p| (0..3).any(|i| (p.0[i] - bg[i]).abs() > 0.02))
            .count();
        assert!(
            covered * 10 > (img.width() * img.height()) as usize,
            "{what}: {covered} pixels drawn"
        );
        covered
    };
    // The eye inside the displaced ground's patch bounds (0 ≤ y ≤ 0.12 over the patch), far from
    // the origin too: the patch it sits over must not be culled, and nothing may divide by a
    // zero distance.
    for o in [DVec3::ZERO, FAR] {
        let mut s = scene_at(o, "");
        s.camera.position = o + DVec3::new(0.3, 0.07, 0.2);
        s.camera.target = o + DVec3::new(-0.5, 0.05, -1.5);
        let f = gpu.render(&s, &float);
        drawn(&f, &format!("eye inside a patch's bounds at {o}"));
    }
    // The sphere through the near plane: the eye 0.62 m from its centre, 0.02 m outside it, with
    // near = 0.05.
    let mut s = scene_at(DVec3::ZERO, "");
    s.camera.position = DVec3::new(-0.9, 0.7, 0.92);
    s.camera.target = DVec3::new(-0.9, 0.7, 0.3);
    let f = gpu.render(&s, &float);
    drawn(&f, "a sphere cut by the near plane");
    // far / near = 10⁶: the same view with near 0.001 m and far 1000 m looks like the default
    // (near 0.05, far 200) within the far-scene bound.
    let default = gpu.render(&scene_at(FAR, ""), &RenderOptions::default());
    let deep = gpu.render(&scene_at(FAR, "near = 0.001\nfar = 1000.0"), &RenderOptions::default());
    let flip = tessera::accuracy::flip_mean(common::srgb(&default), common::srgb(&deep));
    println!("FLIP mean, far/near 4000 against 10^6: {flip:.5}");
    assert!(flip <= FAR_FLIP_BOUND, "far/near = 1e6: FLIP {flip}");
    let f = gpu.render(&scene_at(FAR, "near = 0.001\nfar = 1000.0"), &float);
    drawn(&f, "far/near = 1e6");
    gpu.finish();
}
