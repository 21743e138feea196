//! Debug views (`[render] debug_view`): each shows the value it names, read back from a float
//! target, and they agree with each other: the world normal is the tangent frame times the
//! tangent-space normal at every pixel. A scene without a debug view builds no debug pipeline.

use crate::common::{self, Gpu};
use glam::Vec3;
use tessera::{Pixels, RenderOptions};
use tessera_vk::ColorFormat;

/// A 2 m quad facing the camera (+Z), 48×48 pixels; `material` and `object` keys are added.
fn quad(view: &str, material: &str, object: &str) -> tessera::scene::Scene {
    common::parse(&format!(
        r#"[render]
width = 48
height = 48
debug_view = "{view}"
[camera]
position = [0, 0, 2.2]
target = [0, 0, 0]
[materials.m]
{material}
[[objects]]
mesh = "grid"
size = [2, 2]
rotation_deg = [90, 0, 0]
material = "m"
{object}
"#
    ))
}

/// Every pixel the quad covers, decoded from 0.5 + 0.5 v (UV and heat are shown as they are).
fn render(gpu: &mut Gpu, scene: &tessera::scene::Scene) -> (Vec<Option<Vec3>>, Vec<String>) {
    let f = gpu.render(
        scene,
        &RenderOptions {
            format: ColorFormat::Rgba32Float,
            ..Default::default()
        },
    );
    let Pixels::Float(img) = &f.pixels else {
        panic!("a float target")
    };
    let bg = scene.background;
    let px = img
        .pixels()
        .map(|p| {
            let c = Vec3::new(p[0], p[1], p[2]);
            assert!(c.is_finite(), "a NaN reached a pixel");
            ((c - bg).abs().max_element() > 1e-4).then_some(c)
        })
        .collect();
    (px, common::pipelines_used(&f))
}

fn decode(c: Vec3) -> Vec3 {
    c * 2.0 - Vec3::ONE
}

/// A 12 m grid seen at a slant from 1.2 m up, 96×54, in debug view `view`, with `object`'s
/// keys added to it.
fn slanted_grid(view: &str, object: &str) -> tessera::scene::Scene {
    common::parse(&format!(
        r#"[render]
width = 96
height = 54
debug_view = "{view}"
[camera]
position = [0, 1.2, 4]
target = [0, 0, -4]
[materials.m]
[[objects]]
mesh = "grid"
size = [12, 12]
material = "m"
{object}
"#
    ))
}

/// debug.frag's heat map, mirrored.
fn heat(level: f32) -> Vec3 {
    let x = ((level - 1.0) / 63.0).clamp(0.0, 1.0);
    Vec3::new(
        1.5 - (4.0 * x - 3.0).abs(),
        1.5 - (4.0 * x - 2.0).abs(),
        1.5 - (4.0 * x - 1.0).abs(),
    )
    .clamp(Vec3::ZERO, Vec3::ONE)
}

#[test]
fn each_view_shows_its_value_and_the_views_agree() {
    let mut gpu = Gpu::new();
    let mapped = r#"height = "../textures/paving_height.png"
normal_map = "derive"
height_scale = 0.1"#;
    let views = ["uv", "tangent_normal", "world_normal", "tangent", "bitangent"];
    let mut got = Vec::new();
    for v in views {
        let (px, pipelines) = render(&mut gpu, &quad(v, mapped, ""));
        assert!(pipelines.iter().all(|p| p.starts_with("debug/")), "{v}: {pipelines:?}");
        got.push(px);
    }
    let covered: Vec<usize> = (0..got[0].len())
        .filter(|&i| got.iter().all(|g| g[i].is_some()))
        .collect();
    assert!(covered.len() > 1500, "{} pixels covered of 2304", covered.len());
    let mut worst = 0.0f32;
    let mut bumpy = 0;
    for &i in &covered {
        let [uv, nts, nw, t, b] = [0, 1, 2, 3, 4].map(|k| got[k][i].unwrap());
        // UV in [0, 1), blue 0.
        assert!(
            uv.x >= 0.0 && uv.x < 1.0 && uv.y >= 0.0 && uv.y < 1.0 && uv.z == 0.0,
            "uv {uv}"
        );
        let (nts, nw, t, b) = (decode(nts), decode(nw), decode(t), decode(b));
        // The flat quad's frame: tangent +X, normal +Z, bitangent along ±Y.
        assert!((t - Vec3::X).length() < 1e-3, "tangent {t}");
        assert!(
            b.x.abs() < 1e-3 && b.z.abs() < 1e-3 && (b.y.abs() - 1.0).abs() < 1e-3,
            "bitangent {b}"
        );
        // The world normal is the frame times the tangent-space normal.
        let want = t * nts.x + b * nts.y + Vec3::Z * nts.z;
        worst = worst.max((nw - want).length());
        assert!((nts.length() - 1.0).abs() < 1e-3, "tangent-space normal {nts} not unit");
        if nts.z < 0.99 {
            bumpy += 1;
        }
    }
    println!(
        "{} pixels, {bumpy} bumpy, world vs frame × tangent-space: worst {worst:.2e}",
        covered.len()
    );
    assert!(worst < 1e-3, "world normal against TBN × tangent-space normal: {worst}");
    assert!(
        bumpy > covered.len() / 4,
        "the normal map shows: {bumpy} of {} pixels tilted",
        covered.len()
    );
    // Without a map, the tangent-space normal is +z and the world normal the vertex normal.
    for v in ["tangent_normal", "world_normal"] {
        let (px, _) = render(&mut gpu, &quad(v, "", ""));
        for c in px.into_iter().flatten() {
            assert!((decode(c) - Vec3::Z).length() < 1e-3, "{v} without a map: {c}");
        }
    }
    gpu.finish();
}

#[test]
fn the_heat_map_shows_the_tessellation_level() {
    let mut gpu = Gpu::new();
    for level in [2u32, 8, 19, 64] {
        let obj = format!(
            r#"cells = [2, 2]
tessellation = {{ mode = "fixed", level = {level} }}"#
        );
        let (px, pipelines) = render(&mut gpu, &quad("tess_level", "", &obj));
        assert!(pipelines.iter().all(|p| p.starts_with("debug/")), "{pipelines:?}");
        let px: Vec<Vec3> = px.into_iter().flatten().collect();
        assert!(px.len() > 1500, "{} pixels", px.len());
        let want = heat(level as f32);
        for c in &px {
            assert!((*c - want).length() < 1e-4, "level {level}: {c}, want {want}");
        }
    }
    // Not tessellated: grey.
    let (px, _) = render(&mut gpu, &quad("tess_level", "", ""));
    for c in px.into_iter().flatten() {
        assert!((c - Vec3::splat(0.25)).length() < 1e-4, "static mesh: {c}");
    }
    // Adaptive levels vary across a grid seen at a slant: more than one colour, all on the ramp.
    let slanted = slanted_grid(
        "tess_level",
        "cells = [8, 8]\ntessellation = { mode = \"adaptive\", target_px = 2, max_level = 64 }",
    );
    let (px, _) = render(&mut gpu, &slanted);
    let mut levels: Vec<i32> = px
        .into_iter()
        .flatten()
        .map(|c| {
            let l = (1..=64).min_by(|&a, &b| {
                let d = |l: i32| (heat(l as f32) - c).length();
                d(a).total_cmp(&d(b))
            });
            l.unwrap()
        })
        .collect();
    levels.sort();
    levels.dedup();
    println!("adaptive levels seen (nearest on the ramp): {levels:?}");
    assert!(levels.len() >= 3, "adaptive levels: {levels:?}");
    gpu.finish();
}

/// A subdivided grid in the debug views: its leaves show the flat grid's world normal, +Y, at
/// every pixel, and the heat map gives each leaf's depth, deeper (redder) near the camera than
/// toward the horizon.
#[test]
fn subdivided_leaves_show_their_normal_and_depth() {
    let mut gpu = Gpu::new();
    let scene = |view: &str| slanted_grid(view, "subdivision = { mode = \"cbt\", target_px = 3, max_depth = 18 }");
    let (px, used) = render(&mut gpu, &scene("world_normal"));
    assert!(
        used.iter()
            .any(|p| p.starts_with("debug") && p.contains("subdivided_cbt_d18")),
        "{used:?}"
    );
    let covered: Vec<Vec3> = px.iter().flatten().copied().collect();
    assert!(covered.len() > 96 * 54 / 3, "{} pixels", covered.len());
    for c in &covered {
        assert!((decode(*c) - Vec3::Y).length() < 1e-3, "world normal {c}");
    }
    let (px, _) = render(&mut gpu, &scene("tess_level"));
    let level = |c: Vec3| {
        (1..=64)
            .min_by(|&a, &b| (heat(a as f32) - c).length().total_cmp(&(heat(b as f32) - c).length()))
            .unwrap()
    };
    // Mean level of the covered pixels of a band of rows.
    let band = |rows: std::ops::Range<usize>| {
        let v: Vec<i32> = rows
            .flat_map(|y| (0..96).map(move |x| y * 96 + x))
            .filter_map(|i| px[i])
            .map(level)
            .collect();
        v.iter().sum::<i32>() as f64 / v.len().max(1) as f64
    };
    let (far, near) = (band(26..32), band(46..54));
    println!("leaf depth as heat level: near {near:.1}, far {far:.1}");
    assert!(near > far + 4.0, "near {near:.1} vs far {far:.1}");
    gpu.finish();
}

#[test]
fn a_scene_without_a_debug_view_builds_no_debug_pipeline() {
    let mut gpu = Gpu::new();
    let plain = common::load("assets/scenes/paved_ground.toml");
    assert!(plain.debug_view.is_none());
    let f = gpu.render(&plain, &RenderOptions::default());
    let used = common::pipelines_used(&f);
    assert!(!used.iter().any(|p| p.starts_with("debug")), "{used:?}");
    assert!(!f.stats.objects[0].effects.contains(&"debug_view".to_string()));
    let mut with = plain.clone();
    with.debug_view = Some(tessera_pipelines::gpu::DebugView::WorldNormal);
    let f = gpu.render(&with, &RenderOptions::default());
    let used = common::pipelines_used(&f);
    assert!(used.iter().all(|p| p.starts_with("debug")), "{used:?}");
    assert!(f.stats.objects[0].effects.contains(&"debug_view".to_string()));
    gpu.finish();
}
