//! Patches the hull stage culls (outside the frustum, facing away) and levels it clamps.

use super::*;

#[test]
fn invisible_patches_are_not_tessellated() {
    // An 8×8 grid with the camera on one corner: the hull stage culls the patches outside the
    // frustum (outer level 0), so they reach neither the tessellator nor the domain stage.
    let mut gpu = Gpu::new();
    let scene = |cull: bool| {
        parse(&format!(
            r#"
[render]
width = 320
height = 240
[camera]
position = [-3.2, 0.8, -3.2]
target = [-4.0, 0.0, -4.0]
fov_y_deg = 50
[materials.m]
[[objects]]
mesh = "grid"
size = [8.0, 8.0]
cells = [8, 8]
material = "m"
tessellation = {{ mode = "fixed", level = 9, frustum_cull = {cull} }}
"#
        ))
    };
    let all = gpu
        .render(&scene(false), &RenderOptions::default())
        .stats
        .pipeline_statistics
        .unwrap();
    let culled_scene = scene(true);
    let culled = gpu
        .render(&culled_scene, &RenderOptions::default())
        .stats
        .pipeline_statistics
        .unwrap();
    assert_eq!(all.tessellation_control_shader_patches, 64);
    assert_eq!(
        culled.tessellation_control_shader_patches, 64,
        "the hull stage runs for every patch"
    );
    assert_eq!(all.tessellation_evaluation_shader_invocations, 64 * 100);
    // An oracle that shares no code with the renderer: glam's own look-at and perspective
    // matrices (not Tessera's camera or `frustum_planes`), each patch's 8 box corners taken to
    // clip space, and the clip-space inequalities -w <= x, y <= w, 0 <= z <= w. A box is outside
    // when all its corners break the same inequality.
    let cam = &culled_scene.camera;
    let clip = |p: Vec3| -> glam::Vec4 {
        // View space by hand: right s, up u, forward f (looking down -z).
        let f = (cam.target - cam.position).normalize().as_vec3();
        let s = f.cross(Vec3::Y).normalize();
        let u = s.cross(f);
        let d = p - cam.position.as_vec3();
        let (x, y, z) = (s.dot(d), u.dot(d), -f.dot(d));
        // Right-handed perspective, depth 0..1.
        let ys = 1.0 / (0.5 * cam.fov_y_deg.to_radians()).tan();
        let xs = ys / (320.0 / 240.0);
        let (n, fa) = (cam.near, cam.far);
        glam::Vec4::new(xs * x, ys * y, fa / (n - fa) * z + n * fa / (n - fa), -z)
    };
    let mut visible = 0;
    for j in 0..8 {
        for i in 0..8 {
            let lo = Vec3::new(-4.0 + i as f32, 0.0, -4.0 + j as f32);
            let corners: Vec<glam::Vec4> = (0..8)
                .map(|c| {
                    let p = lo + Vec3::new((c & 1) as f32, 0.0, ((c >> 2) & 1) as f32);
                    clip(p)
                })
                .collect();
            let tests: [fn(glam::Vec4) -> bool; 6] = [
                |c| c.x < -c.w,
                |c| c.x > c.w,
                |c| c.y < -c.w,
                |c| c.y > c.w,
                |c| c.z < 0.0,
                |c| c.z > c.w,
            ];
            let outside = tests.iter().any(|t| corners.iter().all(|&c| t(c)));
            visible += (!outside) as u64;
        }
    }
    assert!(
        visible > 0 && visible < 20,
        "the camera sees a corner: {visible} patches"
    );
    assert_eq!(
        culled.tessellation_evaluation_shader_invocations,
        visible * 100,
        "only visible patches are evaluated"
    );
    assert_eq!(culled.clipping_invocations, visible * 2 * 81);
    // And culling changes no pixel: the culled patches were really out of view.
    let a = gpu.render(&scene(false), &RenderOptions::default());
    let b = gpu.render(&culled_scene, &RenderOptions::default());
    assert_eq!(
        common::srgb(&a).as_raw(),
        common::srgb(&b).as_raw(),
        "culling is invisible"
    );
    gpu.finish();
}

#[test]
fn back_facing_patches_can_be_culled_too() {
    let mut gpu = Gpu::new();
    let scene = |cull: bool| {
        parse(&format!(
            r#"
[render]
width = 256
height = 256
[camera]
position = [0.0, 0.0, 4.0]
target = [0.0, 0.0, 0.0]
[[lights]]
position = [2.0, 2.0, 4.0]
[materials.m]
diffuse = [0.8, 0.7, 0.6]
[[objects]]
mesh = "sphere"
segments = 24
rings = 12
material = "m"
tessellation = {{ mode = "fixed", level = 6, cull_backfaces = {cull} }}
"#
        ))
    };
    let a = gpu.render(&scene(false), &RenderOptions::default());
    let b = gpu.render(&scene(true), &RenderOptions::default());
    let (ea, eb) = (
        a.stats
            .pipeline_statistics
            .unwrap()
            .tessellation_evaluation_shader_invocations,
        b.stats
            .pipeline_statistics
            .unwrap()
            .tessellation_evaluation_shader_invocations,
    );
    assert!(
        eb * 10 < ea * 7,
        "back-face culling should drop about half the sphere: {eb} vs {ea}"
    );
    // Back faces were invisible anyway, so the image must not change.
    let (mean, _) = common::flip_stats(common::srgb(&a), common::srgb(&b), 0.99);
    assert!(mean < 1e-4, "culling changed the image: FLIP mean {mean}");
    gpu.finish();
}

#[test]
fn extreme_and_invalid_levels_are_clamped_with_warnings() {
    let mut gpu = Gpu::new();
    let tess = "{ mode = \"fixed\", spacing = \"fractional_odd\", outer = [0, -7, 1000, 2.5], inner = [0.25, 65], frustum_cull = false }";
    let f = gpu.render(
        &parse(&grid_scene(1, tess, "")),
        &RenderOptions {
            format: ColorFormat::Rgba32Float,
            ..Default::default()
        },
    );
    let w = f.stats.prepared.warnings.join("\n");
    // One line per object and kind, naming every clamped level.
    assert_eq!(f.stats.prepared.warnings.len(), 2, "{w}");
    assert!(
        w.contains("outer[0] = 0, outer[1] = -7, inner[0] = 0.25 are below 1 and raised to 1"),
        "{w}"
    );
    assert!(w.contains("outer[2] = 1000, inner[1] = 65 are above"), "{w}");
    assert!(w.starts_with("objects[0].tessellation: "), "{w}");
    // After the CPU's clamping: outer (1, 1, 64, 2.5) and inner (1, 64), fractional odd.
    let expected =
        tessera_pipelines::levels::quad_triangles([1.0, 1.0, 64.0, 2.5], [1.0, 64.0], Spacing::FractionalOdd, 64);
    assert_eq!(f.stats.pipeline_statistics.unwrap().clipping_invocations, expected);
    let Pixels::Float(img) = &f.pixels else { panic!() };
    assert!(all_finite(img));
    // NaN cannot be clamped: it is a scene error naming the key.
    let bad = grid_scene(1, "{ outer = [1, 1, nan, 1], inner = [1, 1] }", "");
    let e = tessera::scene::Scene::parse(&common::repo().join("assets/scenes/x.toml"), &bad).unwrap_err();
    assert_eq!(e.key, "objects[0].tessellation.outer[2]");
    gpu.finish();
}
