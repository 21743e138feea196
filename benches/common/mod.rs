//! Helpers shared by the benchmarks.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::time::Instant;

/// The repository root (the workspace's, also from `crates/tessera-cli`'s benchmarks).
pub fn repo() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest
        .ancestors()
        .find(|p| p.join("Cargo.lock").is_file())
        .unwrap_or(manifest)
        .to_path_buf()
}

/// Cargo's target folder (where criterion writes its estimates and we write result tables).
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo().join("target"))
}

/// Criterion's median estimate for `group/id` in this run, in seconds.
pub fn criterion_median(group: &str, id: &str) -> Option<f64> {
    let p = target_dir()
        .join("criterion")
        .join(group)
        .join(id)
        .join("new")
        .join("estimates.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok()?;
    Some(v["median"]["point_estimate"].as_f64()? * 1e-9)
}

/// Median wall time of `runs` calls, in seconds.
pub fn median_time(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Prints `md` and writes it to `target/bench-results/<name>.md`.
pub fn publish(name: &str, md: &str) {
    println!("\n{md}");
    let dir = target_dir().join("bench-results");
    let _ = std::fs::create_dir_all(&dir);
    let _ = std::fs::write(dir.join(format!("{name}.md")), md);
}

/// A colour image with relief in every channel, smooth waves and a fine grain, deterministic:
/// the albedo that is also the height map of the large derived material (the prepare benchmark
/// and `tests/prepare_memory.rs`).
pub fn relief_albedo(size: u32) -> image::RgbImage {
    image::RgbImage::from_fn(size, size, |x, y| {
        let (fx, fy) = (x as f32, y as f32);
        let grain = ((x.wrapping_mul(2_654_435_761) ^ y.wrapping_mul(40_503)) >> 27) as f32;
        image::Rgb([
            (128.0 + 60.0 * (fx / 37.0).sin() + 40.0 * (fy / 23.0).cos() + grain) as u8,
            (120.0 + 50.0 * ((fx + fy) / 51.0).sin() + grain) as u8,
            (100.0 + 40.0 * ((fx - fy) / 29.0).cos() + grain) as u8,
        ])
    })
}

/// The scene of the large derived material: `albedo.png` as both albedo and height map, its
/// normal map derived, on a grid rendered at 64×64.
pub const DERIVED_MATERIAL_SCENE: &str = r#"
[render]
width = 64
height = 64

[camera]
position = [0.0, 3.0, 3.0]
target = [0.0, 0.0, 0.0]
fov_y_deg = 45

[[lights]]
position = [-3.0, 3.0, 3.5]
intensity = 30.0

[materials.m]
albedo = "albedo.png"
height = "albedo.png"
height_scale = 0.05
normal_map = "derive"

[limits]
max_texels = 300000000

[[objects]]
mesh = "grid"
size = [4.0, 4.0]
material = "m"
"#;
