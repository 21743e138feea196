//! The lecture's figures as golden images, rendered on the test device with validation on.

use crate::common;

use common::{golden, Gpu, GOLDEN};

fn check(gpu: &mut Gpu, scene: &str, name: &str) -> tessera::Frame {
    let frame = gpu.render_file(&format!("assets/scenes/{scene}.toml"));
    golden(name, common::srgb(&frame), GOLDEN);
    frame
}

#[test]
fn figure1_quads_lit_by_a_point_light() {
    let mut gpu = Gpu::new();
    for (scene, name) in [
        ("quad_paving_texture", "quad_paving_texture"),
        ("quad_paving_normalmap", "quad_paving_normalmap"),
        ("quad_bricks_texture", "quad_bricks_texture"),
        ("quad_bricks_normalmap", "quad_bricks_normalmap"),
    ] {
        let f = check(&mut gpu, scene, name);
        let nm = scene.ends_with("normalmap");
        let used = common::pipelines_used(&f);
        // Texture-only quads never get normal-map work; normal-mapped ones do.
        assert_eq!(used.iter().any(|p| p.contains("normal_map")), nm, "{scene}: {used:?}");
        assert!(
            used.iter().all(|p| p.contains("static_mesh")),
            "{scene}: a quad needs no tessellation"
        );
    }
    gpu.finish();
}

#[test]
fn figure2_paved_ground_base_tessellated_displaced_shaded() {
    let mut gpu = Gpu::new();
    let a = check(&mut gpu, "paved_ground_a", "paved_ground_a_base");
    assert_eq!(
        a.stats.pipeline_statistics.unwrap().clipping_invocations,
        32,
        "16 quads are 32 triangles"
    );
    for (scene, name) in [
        ("paved_ground_b", "paved_ground_b_tessellated"),
        ("paved_ground_c", "paved_ground_c_displaced"),
        ("paved_ground", "paved_ground_d_shaded"),
    ] {
        let f = check(&mut gpu, scene, name);
        let ps = f.stats.pipeline_statistics.expect("pipeline statistics");
        // The lecture's numbers: 16 patches, 722 triangles each.
        assert_eq!(ps.tessellation_control_shader_patches, 16, "{scene}");
        assert_eq!(ps.clipping_invocations, 16 * 722, "{scene}");
        assert_eq!(f.stats.expected_tessellated_triangles, Some(11_552));
    }
    gpu.finish();
}

#[test]
fn figure3_low_resolution_normal_mapped_and_real_geometry() {
    let mut gpu = Gpu::new();
    let low = check(&mut gpu, "compare_lowres", "compare_lowres");
    let nm = check(&mut gpu, "compare_normalmap", "compare_normalmap");
    let high = check(&mut gpu, "compare_highres", "compare_highres");
    assert_eq!(low.stats.static_triangles, 2);
    assert_eq!(nm.stats.static_triangles, 2);
    assert_eq!(high.stats.static_triangles, 2 * 256 * 256);
    // Seen from above, where parallax (which no normal map can fake) is small, normal mapping
    // brings the 2-triangle quad much closer to the real geometry than texturing alone.
    let mut top = |scene: &str| {
        let text = std::fs::read_to_string(common::repo().join(format!("assets/scenes/{scene}.toml"))).unwrap();
        let text = text
            .replace("position = [0.0, 0.95, 1.55]", "position = [0.0, 2.6, 0.001]")
            .replace("target = [0.0, 0.0, 0.1]", "target = [0.0, 0.0, 0.0]");
        let s =
            tessera::scene::Scene::parse(&common::repo().join(format!("assets/scenes/{scene}.toml")), &text).unwrap();
        let f = gpu.render(&s, &Default::default());
        common::srgb(&f).clone()
    };
    let (t_low, t_nm, t_high) = (top("compare_lowres"), top("compare_normalmap"), top("compare_highres"));
    let (low_err, _) = common::flip_stats(&t_high, &t_low, 0.99);
    let (nm_err, _) = common::flip_stats(&t_high, &t_nm, 0.99);
    println!("top-down FLIP vs real geometry: texture only {low_err:.4}, normal mapped {nm_err:.4}");
    assert!(
        nm_err < 0.6 * low_err,
        "normal mapped {nm_err} vs texture only {low_err}"
    );
    gpu.finish();
}

#[test]
fn object_space_normal_map_matches_tangent_space() {
    let mut gpu = Gpu::new();
    let obj = check(&mut gpu, "quad_paving_objectspace", "quad_paving_objectspace");
    let tan = gpu.render_file("assets/scenes/quad_paving_normalmap.toml");
    assert!(obj
        .stats
        .prepared
        .pipelines_built
        .iter()
        .any(|p| p.contains("normal_map_object")));
    // Baked from the same tangent-space map for this mesh, the two must look the same.
    let (mean, p99) = common::flip_stats(common::srgb(&tan), common::srgb(&obj), 0.99);
    assert!(
        mean < 0.01 && p99 < 0.1,
        "object vs tangent space: mean {mean}, p99 {p99}"
    );
    gpu.finish();
}

#[test]
fn level_64_with_16_patches_is_split_and_correct() {
    let mut gpu = Gpu::new();
    let f = check(&mut gpu, "level64_split", "level64_split");
    let ps = f.stats.pipeline_statistics.unwrap();
    assert_eq!(f.stats.draw_calls, 2, "15 + 1 patches");
    assert_eq!(ps.tessellation_evaluation_shader_invocations, 16 * 65 * 65);
    assert_eq!(ps.clipping_invocations, 16 * 2 * 64 * 64);
    gpu.finish();
}

#[test]
fn one_unsplit_draw_over_65536_evaluations_is_what_the_split_avoids() {
    let mut gpu = Gpu::new();
    let s = common::load("assets/scenes/level64_split.toml");
    let split = gpu.render(&s, &Default::default());
    let one = gpu.render(
        &s,
        &tessera::RenderOptions {
            max_evaluations_per_draw: u64::MAX,
            ..Default::default()
        },
    );
    assert_eq!((one.stats.draw_calls, split.stats.draw_calls), (1, 2));
    let tes = |f: &tessera::Frame| {
        f.stats
            .pipeline_statistics
            .map(|p| p.tessellation_evaluation_shader_invocations)
    };
    assert_eq!(tes(&one), tes(&split), "splitting changes draws, not work");
    let (mean, p99) = common::flip_stats(common::srgb(&split), common::srgb(&one), 0.99);
    let _ = std::fs::create_dir_all(common::repo().join("target/golden"));
    common::srgb(&one)
        .save(common::repo().join("target/golden/level64_unsplit.png"))
        .unwrap();
    println!("unsplit vs split: FLIP mean {mean:.4}, p99 {p99:.4} (unsplit image: target/golden/level64_unsplit.png)");
    let device = &split.stats.driver;
    if split.stats.device.contains("llvmpipe") {
        // The defect this rule exists for, on Mesa 22.3.6 and 25.0.7 alike (p99 0.26 on both):
        // if this starts passing, the workaround may be retired on that driver.
        assert!(
            p99 > 0.1,
            "lavapipe ({device}) no longer corrupts an unsplit draw (p99 {p99}); revisit the split rule"
        );
    } else {
        assert!(
            mean < 0.01 && p99 < 0.05,
            "{device}: an unsplit draw should render the same (mean {mean}, p99 {p99})"
        );
    }
    gpu.finish();
}

#[test]
fn normal_map_only_look_and_wireframe_overlay() {
    let mut gpu = Gpu::new();
    let only = check(&mut gpu, "quad_paving_normalmap_only", "quad_paving_normalmap_only");
    assert_eq!(
        only.stats.objects[0].effects,
        vec!["phong", "normal_map_tangent", "specular"],
        "no albedo texture"
    );
    let overlay = check(&mut gpu, "paved_ground_overlay", "paved_ground_overlay");
    let used = common::pipelines_used(&overlay);
    assert!(
        used.iter().any(|p| p.starts_with("wire_overlay/")) && used.iter().any(|p| p.starts_with("shaded/")),
        "{used:?}"
    );
    gpu.finish();
}

/// The public harness end to end, as a user's own tests would call it: `render_scene` under
/// validation, then `assert_golden` against the same reference the figure tests use.
#[test]
fn the_public_harness_renders_and_compares_a_scene_file() {
    use tessera::testing::{assert_golden, render_scene, RenderSceneOptions};
    let img = render_scene(
        &common::repo().join("assets/scenes/quad_bricks_normalmap.toml"),
        &RenderSceneOptions::default(),
    )
    .unwrap();
    assert_golden("quad_bricks_normalmap", &img, common::golden_tolerance(GOLDEN));
    let e = render_scene(
        &common::repo().join("assets/scenes/missing.toml"),
        &RenderSceneOptions::default(),
    )
    .expect_err("a missing scene is an error");
    assert!(e.to_string().contains("missing.toml"), "{e}");
}

/// The README's before and after: a normal-mapped metal under the uniform ambient, and under
/// the built-in sky, whose reflections show the bumps where the light does not reach.
#[test]
fn an_environment_shows_a_metals_normal_map() {
    let mut gpu = Gpu::new();
    let flat = check(&mut gpu, "metal_bricks_ambient", "metal_bricks_ambient");
    let lit = check(&mut gpu, "metal_bricks_environment", "metal_bricks_environment");
    assert!(flat.stats.prepared.environment.is_none());
    assert!(common::pipelines_used(&lit).iter().all(|p| p.contains("/environment")));
    // Away from the light, the flat metal is one grey: its reflections carry no relief. The
    // environment's vary with the bumps (the spread of luma over the far-right column).
    let spread = |f: &tessera::Frame| {
        let img = common::srgb(f);
        let l: Vec<f32> = (40..320)
            .map(|y| {
                let p = img.get_pixel(380, y).0;
                0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32
            })
            .collect();
        let m = l.iter().sum::<f32>() / l.len() as f32;
        (l.iter().map(|v| (v - m) * (v - m)).sum::<f32>() / l.len() as f32).sqrt()
    };
    let (a, b) = (spread(&flat), spread(&lit));
    println!("luma spread away from the light: ambient {a:.1}, environment {b:.1}");
    assert!(b > 1.5 * a, "ambient {a}, environment {b}");
    gpu.finish();
}
