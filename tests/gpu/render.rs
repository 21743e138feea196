//! The renderer as a harness: determinism, "simulate only what the scene calls for", and the
//! golden-image harness itself.

use crate::common;

use common::{parse, Gpu};
use tessera::RenderOptions;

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

/// The derived-map cache: the first render derives and stores, the second reads it back and
/// draws the same pixels; another relief is another entry.
#[test]
fn derived_normal_maps_are_cached_on_disk_and_read_back_identically() {
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    let opts = RenderOptions {
        derived_cache: Some(dir.path().to_path_buf()),
        ..Default::default()
    };
    let scene = common::load("assets/scenes/quad_paving_normalmap.toml");
    let plain = gpu.render(&scene, &RenderOptions::default());
    assert_eq!(
        plain.stats.prepared.derived_cache_hits + plain.stats.prepared.derived_cache_misses,
        0
    );
    let first = gpu.render(&scene, &opts);
    assert_eq!(
        (
            first.stats.prepared.derived_cache_hits,
            first.stats.prepared.derived_cache_misses
        ),
        (0, 1)
    );
    let second = gpu.render(&scene, &opts);
    assert_eq!(
        (
            second.stats.prepared.derived_cache_hits,
            second.stats.prepared.derived_cache_misses
        ),
        (1, 0)
    );
    assert_eq!(common::srgb(&plain).as_raw(), common::srgb(&first).as_raw());
    assert_eq!(common::srgb(&first).as_raw(), common::srgb(&second).as_raw());
    let text = std::fs::read_to_string(common::repo().join("assets/scenes/quad_paving_normalmap.toml")).unwrap();
    let stronger = text.replace("height_scale = 0.04", "height_scale = 0.08");
    assert_ne!(stronger, text, "the scene's relief is what changes");
    let other = tessera::scene::Scene::parse(
        &common::repo().join("assets/scenes/quad_paving_normalmap.toml"),
        &stronger,
    )
    .unwrap();
    let third = gpu.render(&other, &opts);
    assert_eq!(
        third.stats.prepared.derived_cache_misses, 1,
        "another relief is another entry"
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    gpu.finish();
}

#[test]
fn only_the_effects_a_scene_calls_for_are_built() {
    let mut gpu = Gpu::new();
    // No displacement, no tessellation block: no tessellation pipeline, no height texture.
    let plain = gpu.render_file("assets/scenes/quad_paving_texture.toml");
    let used = common::pipelines_used(&plain);
    assert!(used.iter().all(|p| !p.contains("tessellated")), "{used:?}");
    assert!(plain
        .stats
        .prepared
        .pipelines_built
        .iter()
        .all(|p| !p.contains("tessellated")));
    assert_eq!(
        plain.stats.prepared.textures,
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
    assert!(f
        .stats
        .prepared
        .textures
        .contains(&"materials.bumpy.normal".to_string()));
    assert!(
        !f.stats
            .prepared
            .textures
            .iter()
            .any(|t| t.starts_with("materials.flat.") && !t.ends_with(".albedo")),
        "{:?}",
        f.stats.prepared.textures
    );
    // The shared albedo file is decoded and uploaded once.
    assert_eq!(
        f.stats
            .prepared
            .textures
            .iter()
            .filter(|t| t.ends_with(".albedo"))
            .count(),
        1
    );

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
        second.stats.prepared.pipelines_built.is_empty(),
        "the same effects reuse the built pipeline: {:?}",
        second.stats.prepared.pipelines_built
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
    // A crack-sized defect (40 wrong pixels, the size of the cracks anisotropic height sampling
    // opened) fails the default tolerance.
    let mut crack = image::open(dir.path().join("ref.png")).unwrap().to_rgba8();
    for i in 0..40 {
        crack.put_pixel(60 + i, 90 + i / 8, image::Rgba([255, 0, 255, 255]));
    }
    let e = common::compare_in(dir.path(), "ref", &crack, common::DEFAULT).unwrap_err();
    assert!(e.contains("pixels over 0.1 (limit 6)"), "{e}");
    // One LSB everywhere passes GOLDEN; two LSBs in one pixel does not.
    let mut lsb = image::open(dir.path().join("ref.png")).unwrap().to_rgba8();
    lsb.pixels_mut().for_each(|p| p.0[0] = p.0[0].saturating_add(1));
    assert!(common::compare_in(dir.path(), "ref", &lsb, common::GOLDEN).is_ok());
    let p = lsb.get_pixel(10, 10).0;
    lsb.put_pixel(10, 10, image::Rgba([p[0].saturating_add(1), p[1], p[2], 255]));
    assert!(common::compare_in(dir.path(), "ref", &lsb, common::GOLDEN).is_err());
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

const TWO_OBJECTS: &str = r#"
[render]
width = 256
height = 160
[camera]
position = [0.0, 3.0, 5.0]
target = [0.0, 0.0, 0.0]
[[lights]]
position = [2.0, 4.0, 3.0]
[materials.ground]
albedo = "../textures/paving_albedo.png"
height = "../textures/paving_height.png"
height_scale = 0.2
normal_map = "derive"
[materials.box]
diffuse = [0.8, 0.3, 0.2]
[[objects]]
mesh = "grid"
material = "ground"
size = [4.0, 4.0]
cells = [2, 2]
tessellation = { level = 8 }
[[objects]]
mesh = "cube"
material = "box"
size = [0.8, 0.8]
translation = [TX, 0.4, 0.0]
"#;

/// Prepared once, a scene follows `set_transform` and camera moves frame by frame, and each
/// frame equals a fresh render of the scene as moved.
#[test]
fn a_prepared_scene_follows_moved_objects_and_cameras() {
    use tessera::OffscreenTarget;
    use tessera::{FrameParams, GpuScene, PrepareOptions};
    let mut gpu = Gpu::new();
    let at = |x: f32| parse(&TWO_OBJECTS.replace("TX", &x.to_string()));
    let first = at(-1.0);
    let ctx = gpu.renderer.context().clone();
    let target = OffscreenTarget::new(&ctx, 256, 160, tessera_vk::ColorFormat::Rgba8Srgb).unwrap();
    let opts = PrepareOptions {
        frames_in_flight: 2,
        ..Default::default()
    };
    let mut prepared = GpuScene::prepare(&gpu.renderer, &first, &target.desc(), &opts).unwrap();
    let draw = |p: &mut GpuScene, scene: &tessera::scene::Scene, slot: u32| {
        let mut params = FrameParams::from_scene(scene, 256, 160);
        params.slot = slot;
        let before = ctx.counters();
        target.draw(p, &params, scene.background).unwrap();
        let after = ctx.counters();
        assert_eq!(
            (before.allocations, before.objects, before.upload_bytes),
            (after.allocations, after.objects, after.upload_bytes),
            "recording and drawing a prepared scene allocates, creates and uploads nothing"
        );
        target.read().unwrap().as_srgb8().unwrap().clone()
    };
    let a = draw(&mut prepared, &first, 0);
    assert_eq!(
        a.as_raw(),
        common::srgb(&gpu.render(&first, &Default::default())).as_raw()
    );
    // Move the box.
    let moved = at(1.2);
    prepared.set_transform_f64(1, moved.objects[1].transform).unwrap();
    let b = draw(&mut prepared, &moved, 1);
    assert_ne!(a.as_raw(), b.as_raw(), "the box moved");
    assert_eq!(
        b.as_raw(),
        common::srgb(&gpu.render(&moved, &Default::default())).as_raw()
    );
    // Move the camera.
    let mut orbit = moved.clone();
    orbit.camera.position = glam::DVec3::new(3.0, 2.0, 3.5);
    let c = draw(&mut prepared, &orbit, 0);
    assert_eq!(
        c.as_raw(),
        common::srgb(&gpu.render(&orbit, &Default::default())).as_raw()
    );
    // Bad slots and objects are errors, not panics.
    let mut params = FrameParams::from_scene(&first, 256, 160);
    params.slot = 2;
    let e = ctx
        .submit_and_wait("bad", |cmd| Ok(prepared.record(cmd, &params).err()))
        .unwrap();
    assert!(e.unwrap().to_string().contains("2 frames in flight"));
    assert!(prepared.set_transform(7, glam::Mat4::IDENTITY).is_err());
    drop(prepared);
    drop(target);
    drop(ctx);
    gpu.finish();
}

/// A context needs only what its scenes use: tessellation for tessellated scenes,
/// `fillModeNonSolid` for wireframes; preparing a scene the device lacks names the feature.
#[test]
fn required_features_follow_the_scene() {
    use std::sync::Arc;
    use tessera_vk::{Context, ContextDesc, EnabledFeatures, Validation};
    let ctx = Arc::new(
        Context::new(&ContextDesc {
            validation: Validation::On,
            features: Some(EnabledFeatures::BASE),
            ..ContextDesc::from_env()
        })
        .unwrap(),
    );
    let log = ctx.message_log();
    assert!(!ctx.caps().enabled.tessellation_shader && !ctx.caps().enabled.fill_mode_non_solid);
    let mut r = tessera::Renderer::new(&ctx).unwrap();
    let plain = common::load("assets/scenes/quad_paving_normalmap.toml");
    assert_eq!(tessera::required_features(&plain), EnabledFeatures::BASE);
    r.render(&plain, &RenderOptions::default())
        .expect("a static scene needs no tessellation");
    let paved = common::load("assets/scenes/paved_ground.toml");
    let e = r
        .render(&paved, &RenderOptions::default())
        .err()
        .expect("must refuse")
        .to_string();
    assert!(
        e.contains("tessellationShader") && !e.contains("fillModeNonSolid"),
        "{e}"
    );
    let wire = common::load("assets/scenes/paved_ground_b.toml");
    let e = r
        .render(&wire, &RenderOptions::default())
        .err()
        .expect("must refuse")
        .to_string();
    assert!(e.contains("fillModeNonSolid"), "{e}");
    drop(r);
    drop(ctx);
    assert!(log.take().is_empty());
}

/// `texture_filter` picks the albedo's sampler: `nearest` on a grazing view of the paving
/// differs from the anisotropic default, and `anisotropic16` spelled out is the default to the
/// bit. Neither builds another pipeline (a sampler is not an effect).
#[test]
fn texture_filter_chooses_the_albedo_sampler() {
    let mut gpu = Gpu::new();
    let scene = |filter: &str| {
        let text = std::fs::read_to_string(common::repo().join("assets/scenes/quad_paving_texture.toml")).unwrap();
        let text = text.replace("[materials.paving]", &format!("[materials.paving]\n{filter}"));
        tessera::scene::Scene::parse(&common::repo().join("assets/scenes/quad_paving_texture.toml"), &text).unwrap()
    };
    let opts = RenderOptions::default();
    let default = gpu.render(&scene(""), &opts);
    let spelled = gpu.render(&scene("texture_filter = \"anisotropic16\""), &opts);
    let nearest = gpu.render(&scene("texture_filter = \"nearest\""), &opts);
    assert_eq!(common::srgb(&default).as_raw(), common::srgb(&spelled).as_raw());
    let changed = common::srgb(&default)
        .pixels()
        .zip(common::srgb(&nearest).pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(changed > 100, "only {changed} pixels changed with nearest filtering");
    assert_eq!(common::pipelines_used(&default), common::pipelines_used(&nearest));
    gpu.finish();
}
