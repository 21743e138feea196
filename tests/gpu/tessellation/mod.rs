//! Hardware tessellation against the Vulkan spec's counting rules and the hard cases: culling,
//! extreme and invalid levels, zero displacement, and pixels that stay finite (watertightness:
//! `tests/gpu/watertight.rs`).

use crate::common;

use common::{parse, Gpu};
use glam::Vec3;
use tessera::{all_finite, Pixels, RenderOptions};
use tessera_pipelines::levels::{effective_level, Spacing};
use tessera_vk::ColorFormat;

mod culling;

const SPACINGS: [(&str, Spacing); 3] = [
    ("equal", Spacing::Equal),
    ("fractional_odd", Spacing::FractionalOdd),
    ("fractional_even", Spacing::FractionalEven),
];

/// A flat grid of `cells` patches filling a 256² view from above, with the given tessellation.
fn grid_scene(cells: u32, tess: &str, extra_material: &str) -> String {
    format!(
        r#"
[render]
width = 256
height = 256
[camera]
position = [0.0, 3.0, 0.0001]
target = [0.0, 0.0, 0.0]
fov_y_deg = 60
[[lights]]
position = [0.5, 2.0, 0.5]
[materials.m]
albedo = "../textures/paving_albedo.png"
{extra_material}
[[objects]]
mesh = "grid"
size = [2.0, 2.0]
cells = [{cells}, {cells}]
material = "m"
tessellation = {tess}
"#
    )
}

/// The CTS formula for one quad patch, written out independently of `levels::quad_triangles`:
/// `2(i0−2)(i1−2) + 2(i0−2) + 2(i1−2) + o0+o1+o2+o3` on levels after clamping and rounding,
/// with the spec's rule for inner level 1.
fn cts_quad(outer: [f32; 4], inner: [f32; 2], s: Spacing) -> u64 {
    let o: Vec<u64> = outer
        .iter()
        .map(|&l| effective_level(l, s, 64, true).unwrap() as u64)
        .collect();
    let clamped_one = |l: f32| match s {
        Spacing::FractionalEven => false,
        _ => l <= 1.0,
    };
    if inner.iter().all(|&l| clamped_one(l)) && outer.iter().all(|&l| clamped_one(l)) {
        return 2;
    }
    let i: Vec<u64> = inner
        .iter()
        .map(|&l| {
            if clamped_one(l) {
                if s == Spacing::FractionalOdd {
                    3
                } else {
                    2
                }
            } else {
                effective_level(l, s, 64, false).unwrap() as u64
            }
        })
        .collect();
    2 * (i[0] - 2) * (i[1] - 2) + 2 * (i[0] - 2) + 2 * (i[1] - 2) + o.iter().sum::<u64>()
}

#[test]
fn quad_patches_follow_the_cts_counting_formula() {
    let mut gpu = Gpu::new();
    let cases: [([f32; 4], [f32; 2]); 8] = [
        ([1.0; 4], [1.0; 2]),
        ([19.0; 4], [19.0; 2]),
        ([1.0, 2.0, 3.0, 4.0], [5.0, 6.0]),
        ([7.0, 1.0, 1.0, 1.0], [1.0, 1.0]),
        ([2.5, 3.3, 4.7, 5.1], [6.2, 2.2]),
        ([64.0; 4], [64.0; 2]),
        ([3.0; 4], [1.0, 8.0]),
        ([9.0, 9.0, 2.0, 2.0], [13.0, 4.0]),
    ];
    let patches = 4u64;
    for (name, spacing) in SPACINGS {
        for (outer, inner) in cases {
            let tess = format!("{{ mode = \"fixed\", spacing = \"{name}\", outer = {outer:?}, inner = {inner:?}, frustum_cull = false }}");
            let f = gpu.render(&parse(&grid_scene(2, &tess, "")), &RenderOptions::default());
            let ps = f.stats.pipeline_statistics.expect("pipeline statistics");
            let expected = patches * cts_quad(outer, inner, spacing);
            assert_eq!(
                ps.tessellation_control_shader_patches, patches,
                "{name} {outer:?} {inner:?}"
            );
            assert_eq!(ps.clipping_invocations, expected, "{name} {outer:?} {inner:?}");
            assert_eq!(
                f.stats.expected_tessellated_triangles,
                Some(expected),
                "CPU mirror, {name} {outer:?} {inner:?}"
            );
        }
    }
    gpu.finish();
}

#[test]
fn triangle_patches_follow_the_cts_counting_formula() {
    let mut gpu = Gpu::new();
    for (name, spacing) in SPACINGS {
        for level in [1.0f32, 2.0, 3.0, 4.0, 5.5, 12.0, 19.0, 33.0, 64.0] {
            let tess = format!("{{ mode = \"fixed\", domain = \"triangles\", spacing = \"{name}\", level = {level}, frustum_cull = false }}");
            let f = gpu.render(&parse(&grid_scene(2, &tess, "")), &RenderOptions::default());
            let ps = f.stats.pipeline_statistics.unwrap();
            // Every level rounds to the same N; with all levels N a patch makes (3N² − (N mod 2)) / 2.
            let n = effective_level(level, spacing, 64, true).unwrap() as u64;
            let per_patch = if n == 1 { 1 } else { (3 * n * n - n % 2) / 2 };
            // 2×2 cells, two triangle patches each.
            assert_eq!(ps.tessellation_control_shader_patches, 8, "{name} {level}");
            assert_eq!(ps.clipping_invocations, 8 * per_patch, "{name} level {level} (N = {n})");
            assert_eq!(f.stats.expected_tessellated_triangles, Some(8 * per_patch));
        }
    }
    gpu.finish();
}

/// The CTS count for one triangle patch with any outer levels, written out independently of
/// `levels::triangle_triangles`: the outer ring has `o_i + N − 2` triangles per edge, each inner
/// ring of `m` segments `6m − 6`, and an innermost single triangle when N is odd.
fn cts_triangle(outer: [f32; 3], inner: f32, s: Spacing) -> u64 {
    let o: Vec<u64> = outer
        .iter()
        .map(|&l| effective_level(l, s, 64, true).unwrap() as u64)
        .collect();
    let mut n = effective_level(inner, s, 64, false).unwrap() as u64;
    if n == 1 && o.iter().all(|&x| x == 1) {
        return 1;
    }
    if n == 1 {
        // The spec treats inner 1 as 1 + ε when an outer level exceeds 1.
        n = effective_level(1.0 + 1e-6, s, 64, false).unwrap() as u64;
    }
    let mut count: u64 = o.iter().map(|&x| x + n - 2).sum();
    let mut m = n as i64 - 2;
    while m >= 2 {
        count += (6 * m - 6) as u64;
        m -= 2;
    }
    if m == 1 {
        count += 1;
    }
    count
}

#[test]
fn non_uniform_triangle_levels_follow_the_cts_formula() {
    let mut gpu = Gpu::new();
    let cases: [([f32; 3], f32); 6] = [
        ([3.0, 5.0, 7.0], 4.0),
        ([1.0, 2.0, 9.0], 6.0),
        ([4.0, 4.0, 4.0], 1.0),
        ([2.5, 7.2, 3.3], 5.5),
        ([1.0, 1.0, 1.0], 7.0),
        ([16.0, 1.0, 33.0], 3.0),
    ];
    for (name, spacing) in SPACINGS {
        for (outer, inner) in cases {
            let tess = format!("{{ mode = \"fixed\", domain = \"triangles\", spacing = \"{name}\", outer = {outer:?}, inner = [{inner}], frustum_cull = false }}");
            let f = gpu.render(&parse(&grid_scene(2, &tess, "")), &RenderOptions::default());
            let ps = f.stats.pipeline_statistics.unwrap();
            let expected = 8 * cts_triangle(outer, inner, spacing);
            assert_eq!(ps.clipping_invocations, expected, "{name} {outer:?} {inner}");
            assert_eq!(f.stats.expected_tessellated_triangles, Some(expected), "CPU mirror");
        }
    }
    gpu.finish();
}

/// Bright (wireframe) pixels in a strip just inside each side of the one-patch view, with the
/// patch at pixels 54..202 on both axes: (u = 0: left, v = 0: bottom, u = 1: right, v = 1: top).
fn edge_strips(img: &image::RgbaImage) -> [usize; 4] {
    let bright = |x: u32, y: u32| img.get_pixel(x, y).0[..3].iter().all(|&c| c > 128);
    let strip = |xs: std::ops::Range<u32>, ys: std::ops::Range<u32>| {
        xs.flat_map(|x| ys.clone().map(move |y| (x, y)))
            .filter(|&(x, y)| bright(x, y))
            .count()
    };
    [
        strip(57..66, 70..186),
        strip(70..186, 190..199),
        strip(190..199, 70..186),
        strip(70..186, 57..66),
    ]
}

#[test]
fn each_outer_level_subdivides_the_edge_the_table_names() {
    // EDGE_TABLE_QUADS in patch.tesc and levels.rs: outer 0 is u = 0, 1 is v = 0, 2 is u = 1,
    // 3 is v = 1. With one outer level at 1 and the rest at 12, the strip of wireframe along
    // that edge looks unlike the other three (no subdivision vertices: long fan lines to the two
    // corners instead of short ones), which look alike; so the odd strip names the edge.
    let mut gpu = Gpu::new();
    let names = ["u = 0 (left)", "v = 0 (bottom)", "u = 1 (right)", "v = 1 (top)"];
    for odd in 0..4 {
        let mut outer = [12.0f32; 4];
        outer[odd] = 1.0;
        let tess = format!("{{ mode = \"fixed\", outer = {outer:?}, inner = [12.0, 12.0] }}\nwireframe = \"only\"");
        let f = gpu.render(&parse(&grid_scene(1, &tess, "")), &RenderOptions::default());
        let strips = edge_strips(common::srgb(&f));
        println!("outer[{odd}] = 1: line pixels along each side {strips:?}");
        let others: Vec<usize> = (0..4).filter(|&i| i != odd).map(|i| strips[i]).collect();
        let (lo, hi) = (*others.iter().min().unwrap(), *others.iter().max().unwrap());
        assert!(hi - lo <= hi / 20, "the three level-12 sides look alike: {strips:?}");
        let odd_one = (0..4).max_by_key(|&i| strips[i].abs_diff(others[0])).unwrap();
        assert_eq!(
            odd_one, odd,
            "outer[{odd}] should change {}, not {}",
            names[odd], names[odd_one]
        );
        assert!(strips[odd].abs_diff(lo) > lo / 5, "{strips:?}");
    }
    gpu.finish();
}

#[test]
fn zero_displacement_matches_the_undisplaced_surface_pixel_for_pixel() {
    let mut gpu = Gpu::new();
    // A black height map with midlevel 0 runs the displacing domain shader with d = scale·(0 − 0).
    let dir = tempfile::tempdir().unwrap();
    let black = dir.path().join("black.png");
    image::GrayImage::new(16, 16).save(&black).unwrap();
    let scene = |material: &str| {
        let text = grid_scene(2, "{ mode = \"fixed\", level = 11 }", material).replace(
            "../textures/paving_albedo.png",
            &common::repo()
                .join("assets/textures/paving_albedo.png")
                .display()
                .to_string(),
        );
        tessera::scene::Scene::parse(&dir.path().join("s.toml"), &text).unwrap()
    };
    let flat = gpu.render(&scene(""), &RenderOptions::default());
    let displaced = gpu.render(
        &scene("height = \"black.png\"\nheight_scale = 0.5\ndisplace = true"),
        &RenderOptions::default(),
    );
    assert!(
        common::pipelines_used(&displaced)
            .iter()
            .any(|p| p.ends_with("_displaced")),
        "the displacing pipeline ran"
    );
    assert_eq!(common::srgb(&flat).as_raw(), common::srgb(&displaced).as_raw());
    // A scale of exactly 0 is recognised on the CPU: no displacement work at all.
    let zero = gpu.render(
        &scene("height = \"black.png\"\nheight_scale = 0.0\ndisplace = true"),
        &RenderOptions::default(),
    );
    assert!(!zero.stats.objects[0].effects.contains(&"displacement".to_string()));
    assert!(
        !zero.stats.prepared.textures.iter().any(|t| t.ends_with(".height")),
        "no height map uploaded: {:?}",
        zero.stats.prepared.textures
    );
    assert_eq!(common::srgb(&flat).as_raw(), common::srgb(&zero).as_raw());
    gpu.finish();
}

/// Non-background pixels of a float render over the magenta background.
fn surface_pixels(img: &image::Rgba32FImage) -> usize {
    img.pixels().filter(|p| p.0 != [1.0, 0.0, 1.0, 1.0]).count()
}

#[test]
fn light_on_the_surface_and_grazing_views_stay_finite() {
    let mut gpu = Gpu::new();
    // The displaced surface at the grid's centre, a patch corner and so a vertex of every
    // tessellation: uv (0.5, 0.5), sampled bilinearly as the domain stage samples it.
    let h = tessera_normalmap::HeightMap::load(
        &common::repo().join("assets/textures/paving_height.png"),
        tessera_normalmap::Channel::Luma,
        false,
        Default::default(),
    )
    .unwrap();
    let y0 = 0.1 * h.sample_bilinear(0.5, 0.5, true);
    assert!(y0 > 0.0, "the centre is raised ({y0})");
    let on_surface = format!("[0.0, {y0}, 0.0]");
    // (what, light, eye, target, tessellated, at least this many surface pixels of 128²)
    let cases = [
        (
            "light exactly on the displaced surface, at a vertex",
            on_surface.clone(),
            "[0.0, 2.0, 0.0001]".to_string(),
            "[0.0, 0.0, 0.0]",
            true,
            16_000,
        ),
        (
            "grazing camera, 0.1 mm above the base plane",
            "[0.3, 1.0, 0.2]".into(),
            "[0.0, 0.0001, 3.0]".into(),
            "[0.0, 0.0, 0.0]",
            true,
            300,
        ),
        (
            "grazing light and the eye in the base plane, below the displaced bumps",
            "[5.0, 0.00001, 0.0]".into(),
            "[0.0, 0.0, 1.5]".into(),
            "[0.0, 0.0, 0.0]",
            true,
            1_000,
        ),
        (
            "the eye exactly on the displaced surface, looking along it",
            "[0.5, 1.0, 0.5]".into(),
            on_surface.clone(),
            "[-1.0, 0.0, -1.0]",
            true,
            2_000,
        ),
        (
            "static mesh lit from exactly its own plane, seen from above",
            "[0.25, 0.0, 0.25]".into(),
            "[0.0, 2.0, 0.0001]".into(),
            "[0.0, 0.0, 0.0]",
            false,
            16_000,
        ),
    ];
    for (what, light, eye, target, tess, min_pixels) in cases {
        let t = if tess {
            "tessellation = { mode = \"fixed\", level = 8 }"
        } else {
            ""
        };
        let text = format!(
            r#"
[render]
width = 128
height = 128
background = [1.0, 0.0, 1.0]
[camera]
position = {eye}
target = {target}
near = 0.001
[[lights]]
position = {light}
[materials.m]
albedo = "../textures/paving_albedo.png"
height = "../textures/paving_height.png"
height_scale = 0.1
displace = {tess}
normal_map = "derive"
shininess = 200
[[objects]]
mesh = "grid"
size = [2.0, 2.0]
cells = [2, 2]
material = "m"
{t}
"#
        );
        let f = gpu.render(
            &parse(&text),
            &RenderOptions {
                format: ColorFormat::Rgba32Float,
                ..Default::default()
            },
        );
        let Pixels::Float(img) = &f.pixels else { panic!() };
        assert!(all_finite(img), "NaN or infinity: {what}");
        let n = surface_pixels(img);
        println!("{what}: {n} surface pixels");
        assert!(n >= min_pixels, "{what}: only {n} surface pixels (want {min_pixels})");
    }
    gpu.finish();
}

#[test]
fn adaptive_levels_follow_screen_size() {
    // One 2 m patch seen from straight above at 3 m, 60° over 256 px: each edge projects to
    // 2 · (256 / (2 tan 30°)) / 3 = 147.8 px. The hull stage's rule is level = on-screen length
    // / target, with the length estimated from the edge's midpoint distance (3.16 m, so up to
    // 5.1% short of the projection here). Equal spacing rounds up, so the GPU's count must be
    // that of a uniform level in ceil(0.94 L)..=ceil(L), for L = 147.8 / target.
    let mut gpu = Gpu::new();
    let projected = 2.0 * (256.0 / (2.0 * 30f32.to_radians().tan())) / 3.0;
    for target in [4.0f32, 10.0, 25.0] {
        let scene = parse(&grid_scene(
            1,
            &format!(
                "{{ mode = \"adaptive\", target_px = {target}, spacing = \"equal\", min_level = 1, max_level = 64 }}"
            ),
            "",
        ));
        let tris = gpu
            .render(&scene, &RenderOptions::default())
            .stats
            .pipeline_statistics
            .unwrap()
            .clipping_invocations;
        let l = projected / target;
        let (lo, hi) = ((0.94 * l).ceil() as u32, l.ceil() as u32);
        let allowed: Vec<(u32, u64)> = (lo..=hi)
            .map(|n| (n, cts_quad([n as f32; 4], [n as f32; 2], Spacing::Equal)))
            .collect();
        println!("target {target} px: L = {l:.2}, GPU {tris} triangles, allowed {allowed:?}");
        assert!(
            allowed.iter().any(|&(_, c)| c == tris),
            "target {target}: {tris} triangles is no level in {lo}..={hi}"
        );
    }
    gpu.finish();
}

#[test]
fn the_domain_stage_computes_what_the_cpu_computes() {
    // The paved ground tessellated on the GPU, and the same surface displaced on the CPU at the
    // same density (4 × 19 = 76 cells a side) with the same frames: two renders of one surface.
    let mut gpu = Gpu::new();
    let text = std::fs::read_to_string(common::repo().join("assets/scenes/paved_ground.toml")).unwrap();
    let cpu = text
        .replace("mesh = \"grid\"", "mesh = \"heightfield\"\nnormals = \"base\"")
        .replace("cells = [4, 4]", "cells = [76, 76]")
        .replace(
            "tessellation = { mode = \"fixed\", level = 19, spacing = \"equal\" }",
            "",
        );
    let file = common::repo().join("assets/scenes/paved_ground.toml");
    let gpu_frame = gpu.render(
        &tessera::scene::Scene::parse(&file, &text).unwrap(),
        &RenderOptions::default(),
    );
    let cpu_frame = gpu.render(
        &tessera::scene::Scene::parse(&file, &cpu).unwrap(),
        &RenderOptions::default(),
    );
    assert_eq!(cpu_frame.stats.static_triangles, 11_552);
    assert_eq!(
        gpu_frame.stats.pipeline_statistics.unwrap().clipping_invocations,
        11_552
    );
    let (mean, p99) = common::flip_stats(common::srgb(&cpu_frame), common::srgb(&gpu_frame), 0.99);
    println!("GPU-tessellated vs CPU-displaced: FLIP mean {mean:.4}, p99 {p99:.4}");
    // Measured on lavapipe: mean 0.0148, p99 0.1725 (with light falloff) (the tessellator and the grid split
    // quads along different diagonals, so silhouettes and mortar edges move by a pixel here and
    // there).
    assert!(mean < 0.02, "mean {mean}");
    assert!(p99 < 0.2, "p99 {p99}");
    gpu.finish();
}

#[test]
fn mirrored_and_seamed_uvs_of_a_real_asset_stay_finite() {
    let Some(_) = common::shared_asset("NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf") else {
        return;
    };
    let mut gpu = Gpu::new();
    let scene = common::load("assets/scenes/normal_tangent_mirror.toml");
    for tangents in ["", "tangents = \"lecture\"\n"] {
        let text = std::fs::read_to_string(&scene.file)
            .unwrap()
            .replace("mesh = \"gltf\"", &format!("mesh = \"gltf\"\n{tangents}"));
        let s = tessera::scene::Scene::parse(&scene.file, &text).unwrap();
        let f = gpu.render(
            &s,
            &RenderOptions {
                format: ColorFormat::Rgba32Float,
                ..Default::default()
            },
        );
        let Pixels::Float(img) = &f.pixels else { panic!() };
        assert!(all_finite(img), "non-finite pixels ({tangents})");
    }
    gpu.finish();
}
