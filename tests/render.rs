//! The renderer as a harness: determinism, "simulate only what the scene calls for", and the
//! golden-image harness itself.

mod common;

use common::{parse, Gpu};
use tessera::offscreen::RenderOptions;

#[test]
fn the_same_scene_renders_bit_identically() {
    let mut gpu = Gpu::new();
    for scene in [
        "assets/scenes/quad_paving_normalmap.toml",
        "assets/scenes/paved_ground.toml",
    ] {
        let a = gpu.render_file(scene);
        let b = gpu.render_file(scene);
        assert_eq!(common::srgb(&a).as_raw(), common::srgb(&b).as_raw(), "{scene}");
    }
    gpu.finish();
}

#[test]
fn only_the_effects_a_scene_calls_for_are_built() {
    let mut gpu = Gpu::new();
    // No displacement, no tessellation block: no tessellation pipeline, no height texture.
    let plain = gpu.render_file("assets/scenes/quad_paving_texture.toml");
    let used = common::pipelines_used(&plain);
    assert!(used.iter().all(|p| !p.contains("tessellated")), "{used:?}");
    assert!(plain.stats.pipelines_built.iter().all(|p| !p.contains("tessellated")));
    assert_eq!(
        plain.stats.textures,
        vec!["materials.paving.albedo"],
        "only the albedo is loaded"
    );
    assert_eq!(
        plain
            .stats
            .pipeline_statistics
            .unwrap()
            .tessellation_control_shader_patches,
        0
    );

    // A material without a normal map gets no normal-map variant, even next to one that has it.
    let two = parse(
        r#"
[camera]
position = [0.0, 2.0, 2.0]
target = [0.0, 0.0, 0.0]
[[lights]]
position = [0.0, 1.0, 1.0]
[materials.flat]
albedo = "../textures/bricks_albedo.png"
height = "../textures/bricks_height.png"
[materials.bumpy]
albedo = "../textures/bricks_albedo.png"
height = "../textures/bricks_height.png"
normal_map = "derive"
[[objects]]
mesh = "quad"
material = "flat"
translation = [-1.1, 0.0, 0.0]
[[objects]]
mesh = "quad"
material = "bumpy"
translation = [1.1, 0.0, 0.0]
"#,
    );
    let f = gpu.render(&two, &RenderOptions::default());
    assert_eq!(
        f.stats.objects[0].pipelines,
        vec!["shaded/vertex_normal/albedo_texture/specular/static_mesh"]
    );
    assert_eq!(
        f.stats.objects[1].pipelines,
        vec!["shaded/normal_map_tangent/albedo_texture/specular/static_mesh"]
    );
    assert!(f.stats.textures.contains(&"materials.bumpy.normal".to_string()));
    assert!(
        !f.stats
            .textures
            .iter()
            .any(|t| t.starts_with("materials.flat.") && !t.ends_with(".albedo")),
        "{:?}",
        f.stats.textures
    );
    // The shared albedo file is decoded and uploaded once.
    assert_eq!(f.stats.textures.iter().filter(|t| t.ends_with(".albedo")).count(), 1);

    // Objects outside the view are not drawn at all.
    let away = parse(
        r#"
[camera]
position = [0.0, 2.0, 2.0]
target = [0.0, 0.0, 0.0]
[materials.m]
[[objects]]
mesh = "grid"
material = "m"
[[objects]]
mesh = "grid"
material = "m"
translation = [0.0, 0.0, 50.0]
tessellation = { level = 16 }
"#,
    );
    let f = gpu.render(&away, &RenderOptions::default());
    assert!(!f.stats.objects[0].culled_on_cpu && f.stats.objects[1].culled_on_cpu);
    assert_eq!(f.stats.draw_calls, 1);
    assert_eq!(
        f.stats.pipeline_statistics.unwrap().tessellation_control_shader_patches,
        0
    );
    gpu.finish();
}

#[test]
fn pipelines_are_shared_between_objects_and_renders() {
    let mut gpu = Gpu::new();
    gpu.render_file("assets/scenes/quad_paving_normalmap.toml");
    let second = gpu.render_file("assets/scenes/quad_bricks_normalmap.toml");
    assert!(
        second.stats.pipelines_built.is_empty(),
        "the same effects reuse the built pipeline: {:?}",
        second.stats.pipelines_built
    );
    gpu.finish();
}

#[test]
fn harness_catches_one_pixel_at_zero_tolerance_and_real_differences_by_default() {
    let dir = tempfile::tempdir().unwrap();
    let mut img = image::RgbaImage::from_fn(256, 256, |x, y| {
        image::Rgba([(x % 256) as u8, (y % 256) as u8, 128, 255])
    });
    image::DynamicImage::ImageRgba8(img.clone())
        .to_rgb8()
        .save(dir.path().join("ref.png"))
        .unwrap();
    assert!(common::compare_in(dir.path(), "ref", &img, common::EXACT).is_ok());
    img.put_pixel(100, 37, image::Rgba([0, 255, 0, 255]));
    let e = common::compare_in(dir.path(), "ref", &img, common::EXACT).unwrap_err();
    assert!(e.contains("actual:") && e.contains("difference:"), "{e}");
    // A clearly different image fails at the default tolerance.
    let other = image::RgbaImage::from_fn(256, 256, |x, y| image::Rgba([((x + y) % 256) as u8, 40, 200, 255]));
    assert!(common::compare_in(dir.path(), "ref", &other, common::DEFAULT).is_err());
    // A missing reference fails; it is never written silently.
    let e = common::compare_in(dir.path(), "missing", &other, common::DEFAULT).unwrap_err();
    assert!(e.contains("missing") && !dir.path().join("missing.png").exists(), "{e}");
}

#[test]
fn committed_textures_are_what_the_generator_makes() {
    for (name, g) in tessera::assets::all() {
        let h = image::open(common::repo().join(format!("assets/textures/{name}_height.png")))
            .unwrap()
            .to_luma16();
        let a = image::open(common::repo().join(format!("assets/textures/{name}_albedo.png")))
            .unwrap()
            .to_rgb8();
        assert!(
            h == g.height,
            "assets/textures/{name}_height.png differs from `tessera generate-assets`"
        );
        assert!(
            a == g.albedo,
            "assets/textures/{name}_albedo.png differs from `tessera generate-assets`"
        );
    }
}
