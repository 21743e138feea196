//! Peak host memory of preparing a large derived material: an 8192² 8-bit colour PNG used as
//! both the albedo and the height map, its normal map derived (`normal_map = "derive"`). Its
//! own test binary, so the peak (`VmHWM`) is this preparation's alone.
//!
//! The bound is a multiple of the GPU texture bytes the preparation reports. On lavapipe the
//! device memory is host memory, so the textures themselves (1×) and their staging copies (1×,
//! until the upload's one submit) are in the process; the decoded image, the height map and
//! the mip chains being built are the rest. Measured on lavapipe (Mesa 22.3) with the `tessera`
//! binary: 1.51 GB peak for 716 MB of textures; in this test, 1.54 GB (1.65× over its start).

#[path = "../benches/common/mod.rs"]
mod bench;
mod common;

use std::io::Write as _;

fn peak_rss_bytes() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        .unwrap_or(0)
        * 1024
}

#[test]
fn preparing_an_8192_derived_material_peaks_within_two_and_a_half_times_its_texture_bytes() {
    const SIZE: u32 = 8192;
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("albedo.png");
    let encoded = tessera_png::encode(
        &image::DynamicImage::ImageRgb8(bench::relief_albedo(SIZE)),
        tessera_png::Compression::Fast,
    )
    .unwrap();
    std::fs::write(&png, encoded).unwrap();
    let scene_path = dir.path().join("scene.toml");
    let text = bench::DERIVED_MATERIAL_SCENE;
    std::fs::File::create(&scene_path)
        .unwrap()
        .write_all(text.as_bytes())
        .unwrap();
    let mut gpu = common::Gpu::new();
    let before = peak_rss_bytes();
    let scene = tessera::scene::Scene::parse(&scene_path, text).unwrap();
    let frame = gpu.render(&scene, &tessera::RenderOptions::default());
    let peak = peak_rss_bytes();
    let textures = frame.stats.prepared.texture_bytes;
    // Albedo and normal map, RGBA8 with full chains: 2 × 4 × 8192² × 4/3.
    assert!(textures > 700_000_000, "{textures} texture bytes");
    let ratio = (peak - before) as f64 / textures as f64;
    println!(
        "8192² derived material: {:.0} MB of textures, peak RSS {:.0} MB ({:.0} MB before), {ratio:.2}× over the start",
        textures as f64 / 1e6,
        peak as f64 / 1e6,
        before as f64 / 1e6
    );
    assert!(
        ratio <= 2.5,
        "peak RSS grew by {ratio:.2}× the texture bytes (bound 2.5×)"
    );
    let img = common::srgb(&frame);
    assert!(img.pixels().all(|p| p.0[3] == 255), "a finished image");
    drop(frame);
    gpu.finish();
}
