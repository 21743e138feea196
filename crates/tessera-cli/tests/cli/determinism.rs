//! The same scene gives the same bytes every run: every shipped scene, and scenes whose objects
//! intersect and overlap, rendered by `tessera render` in separate processes (each with its own
//! heap, so nothing may depend on where the driver put a pipeline), and in one process by two
//! renderers whose pipeline caches were warmed in opposite orders.
//!
//! Why the order ever mattered: the draw order came from sorting by the raw `VkPipeline` handle
//! (a heap address), and on lavapipe the order of two overlapping objects changes a few pixels
//! when one of them is parallax-mapped. Measured on the issue's scene (helmet before a
//! parallax wall over the paving, 480 × 320), drawing the two in the other order: 49 pixels
//! differ by up to 58 levels with occlusion parallax, 49 with steep, 36 with basic (no march
//! loop at all), 45 with an untextured wall, 51 with a trilinear normal sampler, 31 with a
//! sphere in place of the helmet, and 0 with `parallax = "none"`. So it is neither the march
//! loop, nor the albedo, nor anisotropic filtering; which part of llvmpipe's parallax path
//! depends on what was drawn before is not pinned down. A stable order makes it moot: the same
//! scene always draws the same way.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::Gpu;
use tessera::RenderOptions;

fn render_in_a_new_process(scene: &Path, out: &Path) -> Vec<u8> {
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .env("TESSERA_VALIDATION", "1")
        .output()
        .expect("run tessera");
    assert!(
        o.status.success(),
        "{}: {}",
        scene.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::read(out).unwrap()
}

/// Renders `scene` `runs` times, each in its own process; returns how many distinct images.
fn distinct(scene: &Path, runs: usize, dir: &Path) -> usize {
    let mut seen: Vec<Vec<u8>> = Vec::new();
    for i in 0..runs {
        let bytes = render_in_a_new_process(scene, &dir.join(format!("run{i}.png")));
        if !seen.contains(&bytes) {
            seen.push(bytes);
        }
    }
    seen.len()
}

#[test]
fn every_shipped_scene_renders_the_same_bytes_in_separate_processes() {
    let dir = tempfile::tempdir().unwrap();
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(common::repo().join("assets/scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    let mut checked = 0;
    for scene in &scenes {
        let text = std::fs::read_to_string(scene).unwrap();
        if text.contains("shared/assets/") && common::shared_asset("NormalTangentMirrorTest").is_none() {
            continue;
        }
        let n = distinct(scene, 2, dir.path());
        assert_eq!(n, 1, "{}: {n} different images over 2 runs", scene.display());
        checked += 1;
    }
    println!("{checked} shipped scenes, 2 processes each: byte-identical");
    assert!(checked >= 25, "{checked}");
}

/// The issue's scene: the displaced paving grid, a parallax-occlusion brick wall, and the
/// DamagedHelmet in front of the wall, 480 × 320.
fn helmet_scene(dir: &Path, helmet: &Path) -> PathBuf {
    let tex = common::repo().join("assets/textures");
    let t = |n: &str| tex.join(n).display().to_string();
    let text = format!(
        r#"
[render]
width = 480
height = 320
background = [0.05, 0.05, 0.06]
[camera]
position = [0.0, 1.6, 4.2]
target = [0.0, 0.6, 0.0]
[[lights]]
position = [-2.0, 3.0, 3.0]
intensity = 25
[materials.paving]
albedo = "{}"
height = "{}"
height_scale = 0.14
displace = true
normal_map = "derive"
[materials.bricks]
albedo = "{}"
height = "{}"
height_scale = 0.08
midlevel = 1.0
normal_map = "derive"
parallax = "occlusion"
[[objects]]
mesh = "grid"
size = [6.0, 6.0]
cells = [6, 6]
material = "paving"
tessellation = {{ mode = "adaptive", target_px = 8 }}
[[objects]]
mesh = "quad"
size = [3.0, 2.0]
material = "bricks"
translation = [0.0, 1.0, -0.6]
[[objects]]
mesh = "gltf"
path = "{}"
translation = [0.0, 0.9, 0.2]
scale = 0.8
"#,
        t("paving_albedo.png"),
        t("paving_height.png"),
        t("bricks_albedo.png"),
        t("bricks_height.png"),
        helmet.display()
    );
    let p = dir.join("helmet_wall.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Objects that intersect and overlap without shared assets: a parallax wall through a displaced
/// sphere, a normal-mapped torus crossing both, a wireframe overlay.
fn crossing_scene(dir: &Path) -> PathBuf {
    let tex = common::repo().join("assets/textures");
    let t = |n: &str| tex.join(n).display().to_string();
    let text = format!(
        r#"
[render]
width = 320
height = 240
[camera]
position = [1.2, 1.0, 3.4]
target = [0.0, 0.0, 0.0]
[[lights]]
position = [-2.0, 3.0, 3.0]
intensity = 25
[materials.bricks]
albedo = "{bricks}"
height = "{bricks_h}"
height_scale = 0.08
midlevel = 1.0
normal_map = "derive"
parallax = "relief"
[materials.paving]
albedo = "{paving}"
height = "{paving_h}"
height_scale = 0.1
displace = true
normal_map = "derive"
[[objects]]
mesh = "quad"
size = [2.4, 1.6]
material = "bricks"
[[objects]]
mesh = "sphere"
radius = 0.6
segments = 40
rings = 20
material = "paving"
tessellation = {{ mode = "adaptive", target_px = 6 }}
[[objects]]
mesh = "torus"
radius = 0.8
minor_radius = 0.15
material = "paving"
rotation_deg = [70.0, 0.0, 20.0]
wireframe = "overlay"
"#,
        bricks = t("bricks_albedo.png"),
        bricks_h = t("bricks_height.png"),
        paving = t("paving_albedo.png"),
        paving_h = t("paving_height.png"),
    );
    let p = dir.join("crossing.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn overlapping_objects_render_the_same_bytes_in_separate_processes() {
    let dir = tempfile::tempdir().unwrap();
    let crossing = crossing_scene(dir.path());
    let n = distinct(&crossing, 6, dir.path());
    assert_eq!(n, 1, "crossing objects: {n} different images over 6 runs");
    if let Some(helmet) = common::shared_asset("gltf/DamagedHelmet/glTF/DamagedHelmet.gltf") {
        let scene = helmet_scene(dir.path(), &helmet);
        let n = distinct(&scene, 8, dir.path());
        assert_eq!(n, 1, "the issue's helmet and wall: {n} different images over 8 runs");
        println!("the helmet before the parallax wall: 8 of 8 runs byte-identical");
    }
    println!("crossing objects: 6 of 6 runs byte-identical");
}

/// Prepares and renders `first` (so its pipelines are built first), then `scene`.
fn warmed(first: &tessera::scene::Scene, scene: &tessera::scene::Scene) -> Vec<u8> {
    let mut gpu = Gpu::new();
    gpu.render(first, &RenderOptions::default());
    let f = gpu.render(scene, &RenderOptions::default());
    let bytes = common::srgb(&f).as_raw().clone();
    gpu.finish();
    bytes
}

#[test]
fn the_draw_order_does_not_depend_on_which_pipeline_was_built_first() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(crossing_scene(dir.path())).unwrap();
    let full = tessera::scene::Scene::parse(&dir.path().join("full.toml"), &text).unwrap();
    // The same file with only the wall, and with only the sphere and torus: each warms the
    // pipeline cache with its own pipelines first.
    let objects: Vec<&str> = text.split("[[objects]]").collect();
    let only = |keep: &[usize]| {
        let mut t = objects[0].to_string();
        for &k in keep {
            t += "[[objects]]";
            t += objects[k];
        }
        tessera::scene::Scene::parse(&dir.path().join("part.toml"), &t).unwrap()
    };
    let a = warmed(&only(&[1]), &full);
    let b = warmed(&only(&[3, 2]), &full);
    assert!(
        a == b,
        "the crossing scene differs with the pipeline cache warmed in another order"
    );
}
