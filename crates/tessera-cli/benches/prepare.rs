//! Preparing a large derived material as a user's render does, whole process: a colour PNG that
//! is both the albedo and the height map, its normal map derived (`normal_map = "derive"`), at
//! 4096² (and 8192², 16384² with `TESSERA_BENCH_PREPARE_SIZES=4096,8192,16384`). Each size runs
//! `tessera render --stats` several times with the derived-map cache off, then twice with a
//! fresh cache (the second run reads the entry), and reports the run with the median prepare
//! time, its phases and the process's peak RSS.
//!
//! The baseline in the same run is the PNG's decode alone, in this process: one zlib stream
//! inflates on one core, so no preparation of this file can take less. The ratio says how far
//! above that floor the whole preparation is.
//!
//! `cargo bench -p tessera-cli --bench prepare` prints a markdown table and writes it to
//! `target/bench-results/prepare.md`.

#[path = "../../../benches/common/mod.rs"]
mod common;

use common::*;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

const TESSERA: &str = env!("CARGO_BIN_EXE_tessera");

/// The binary's allocator, so the floor's decode faults its memory in as the binary's does.
#[global_allocator]
static ALLOC: tessera_hugepages::HugePages = tessera_hugepages::HugePages;

/// One `tessera render --stats` of the scene in `dir`, with the derived-map cache `cache`.
fn render(dir: &Path, cache: &str) -> serde_json::Value {
    let stats = dir.join("stats.json");
    let o = Command::new(TESSERA)
        .current_dir(dir)
        .args(["render", "scene.toml", "-o", "out.png", "--stats"])
        .arg(&stats)
        .env("TESSERA_DERIVED_CACHE", cache)
        .output()
        .expect("start tessera");
    assert!(
        o.status.success(),
        "tessera render failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(&stats).expect("stats written")).expect("stats JSON")
}

/// A table row from one run's stats.
fn row(what: &str, j: &serde_json::Value, floor_ms: f64) -> String {
    let ph = &j["phases_ms"];
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let prepare = f(&j["prepare_ms"]);
    format!(
        "| {what} | {prepare:.0} ms | {:.1}× | {:.0} ms | {:.0} ms ({:.0}, {:.0}) | {:.0} ms | {:.0} MB | {:.0} MB |\n",
        prepare / floor_ms,
        f(&ph["derive"]),
        f(&ph["load"]),
        f(&j["load_breakdown_ms"]["decode"]),
        f(&j["load_breakdown_ms"]["mips"]),
        f(&ph["upload"]),
        j["peak_rss_bytes"].as_u64().unwrap_or(0) as f64 / 1e6,
        j["texture_bytes"].as_u64().unwrap_or(0) as f64 / 1e6,
    )
}

fn size_rows(size: u32, runs: usize, md: &mut String) {
    let dir = tempfile::tempdir().expect("a scratch folder");
    let png = tessera_png::encode(
        &image::DynamicImage::ImageRgb8(relief_albedo(size)),
        tessera_png::Compression::Fast,
    )
    .expect("encode");
    let png_path = dir.path().join("albedo.png");
    std::fs::write(&png_path, &png).expect("write the PNG");
    std::fs::write(dir.path().join("scene.toml"), DERIVED_MATERIAL_SCENE).expect("write the scene");
    let floor_ms = 1e3
        * median_time(3, || {
            let bytes = std::fs::read(&png_path).expect("read");
            std::hint::black_box(tessera_png::decode(&bytes).expect("decode"));
        });
    let mut cold: Vec<serde_json::Value> = (0..runs).map(|_| render(dir.path(), "off")).collect();
    cold.sort_by(|a, b| {
        a["prepare_ms"]
            .as_f64()
            .partial_cmp(&b["prepare_ms"].as_f64())
            .expect("numbers")
    });
    let cache = dir.path().join("cache");
    let cache = cache.to_str().expect("a UTF-8 path");
    render(dir.path(), cache);
    let hit = render(dir.path(), cache);
    assert_eq!(hit["derived_cache"]["hits"], 1, "the second run reads the entry");
    let _ = writeln!(
        md,
        "| {size}², PNG {:.1} MB, decode alone (the floor) | {floor_ms:.0} ms | 1× | | | | | |",
        png.len() as f64 / 1e6
    );
    md.push_str(&row(&format!("{size}², median of {runs}"), &cold[runs / 2], floor_ms));
    md.push_str(&row(&format!("{size}², fastest of {runs}"), &cold[0], floor_ms));
    md.push_str(&row(&format!("{size}², derived map from the cache"), &hit, floor_ms));
}

fn main() {
    let sizes: Vec<u32> = std::env::var("TESSERA_BENCH_PREPARE_SIZES")
        .unwrap_or_else(|_| "4096".into())
        .split(',')
        .map(|s| {
            s.trim()
                .parse()
                .expect("TESSERA_BENCH_PREPARE_SIZES: sizes such as 4096,8192")
        })
        .collect();
    let mut md = String::from(
        "### Preparing a large derived material: `tessera render --stats`, whole process\n\n\
         | run | prepare | vs decode | derive | load (decode, mips) | upload | peak RSS | textures |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for size in sizes {
        let runs = if size >= 16384 { 3 } else { 5 };
        size_rows(size, runs, &mut md);
    }
    publish("prepare", &md);
}
