//! `tessera bench accuracy`: a quick run's error falls with the tessellation level and with
//! MSAA, its CSV has the documented columns with finite numbers, and the plots are real images;
//! MSAA itself renders, resolves and is refused where the device lacks the count.

use crate::common;

use std::process::Command;

use common::{parse, srgb, Gpu};
use tessera::RenderOptions;

const COLUMNS: &str = "sweep,scene,setting,flip_mean,geo_rms_m,geo_rms_rel,geo_p99_m,geo_max_m,gpu_ms_median,gpu_ms_min,gpu_ms_max,spread,noisy,triangles,bytes,pareto,knee,gpu_reference,width,height,shimmer,reference_shimmer,excess_shimmer,frames,device,driver";

/// Splits a CSV line (fields may be quoted).
fn fields(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut q) = (Vec::new(), String::new(), false);
    for c in line.chars() {
        match c {
            '"' => q = !q,
            ',' if !q => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// `bench accuracy --quick --sweeps level,aa` into `out`, the traced references cached in
/// `cache`; returns stderr.
fn quick_level_and_aa(out: &std::path::Path, cache: &std::path::Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["bench", "accuracy", "--quick", "--sweeps", "level,aa", "--out"])
        .arg(out)
        .env("TESSERA_VALIDATION", "1")
        .env("TESSERA_PIPELINE_CACHE", "off")
        .env("TESSERA_TRUTH_CACHE", cache)
        .current_dir(common::repo())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("vulkan:"), "validation messages: {err}");
    err
}

#[test]
fn a_quick_run_measures_level_and_msaa_and_writes_csv_report_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("truth");
    quick_level_and_aa(dir.path(), &cache);
    let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(COLUMNS));
    let rows: Vec<Vec<String>> = lines.map(fields).collect();
    let col = |name: &str| COLUMNS.split(',').position(|c| c == name).unwrap();
    for r in &rows {
        assert_eq!(r.len(), COLUMNS.split(',').count(), "{r:?}");
        for c in ["flip_mean", "gpu_ms_median", "gpu_ms_min", "gpu_ms_max"] {
            let v: f64 = r[col(c)].parse().unwrap();
            assert!(v.is_finite() && v >= 0.0, "{c} = {v} in {r:?}");
        }
        assert!(!r[col("device")].is_empty());
    }
    let series = |sweep: &str| -> Vec<(String, f64, f64)> {
        rows.iter()
            .filter(|r| r[col("sweep")] == sweep)
            .map(|r| {
                let geo = r[col("geo_rms_m")].parse().unwrap_or(f64::NAN);
                (r[col("setting")].clone(), r[col("flip_mean")].parse().unwrap(), geo)
            })
            .collect()
    };
    // The level sweep is scored against the traced truth, so its old GPU reference is a row:
    // the most accurate one.
    let mut level = series("level");
    let gpu_best = level.remove(0);
    assert_eq!(gpu_best.0, "level 64, equal at 2× with 4× MSAA", "{level:?}");
    let flags: Vec<&str> = rows
        .iter()
        .filter(|r| r[col("sweep")] == "level")
        .map(|r| r[col("gpu_reference")].as_str())
        .collect();
    assert_eq!(flags, ["true", "false", "false", "false", "false"]);
    assert!(level.iter().all(|r| r.1 > gpu_best.1), "{gpu_best:?} {level:?}");
    // Error never rises with the level (equal spacing): FLIP and the geometric RMS.
    assert_eq!(level.len(), 4, "{level:?}");
    for w in level.windows(2) {
        assert!(
            w[1].1 <= w[0].1 + 1e-4,
            "FLIP rose from {} to {}: {level:?}",
            w[0].0,
            w[1].0
        );
        assert!(
            w[1].2 <= w[0].2 + 1e-4,
            "geometric RMS rose from {} to {}: {level:?}",
            w[0].0,
            w[1].0
        );
    }
    assert!(
        level[3].2 < 0.25 * level[0].2,
        "level 64 is not much closer to the surface: {level:?}"
    );
    // Nor with the MSAA sample count (the device's counts only).
    let aa = series("aa");
    assert!(aa.len() >= 2, "{aa:?}");
    for w in aa.windows(2) {
        assert!(
            w[1].1 <= w[0].1 + 1e-4,
            "FLIP rose from {} to {}: {aa:?}",
            w[0].0,
            w[1].0
        );
    }
    // Plots are real, non-blank images; the report names each sweep.
    for name in ["level", "aa"] {
        let img = image::open(dir.path().join(format!("{name}.png"))).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (800, 500));
        let distinct: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
        assert!(
            distinct.len() > 20,
            "{name}.png looks blank ({} colours)",
            distinct.len()
        );
    }
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(report.contains("## level") && report.contains("## aa") && report.contains("★"));
    // Each sweep says how its reference was made; both are written beside the plots.
    let line = |sweep: &str| {
        let at = report.find(&format!("## {sweep} ")).unwrap();
        report[at..]
            .lines()
            .find(|l| l.starts_with("**Reference:**"))
            .unwrap()
            .to_string()
    };
    assert!(
        line("level").contains("CPU ray tracing") && line("level").contains("18 stratified rays"),
        "{report}"
    );
    assert!(line("aa").contains("GPU: level 64"), "{report}");
    for name in ["level", "aa"] {
        let img = image::open(dir.path().join(format!("{name}-reference.png"))).unwrap();
        assert_eq!((img.width(), img.height()), (320, 180));
    }
    // A second run reads the truth from the cache, and scores every row the same.
    let again = dir.path().join("again");
    std::fs::create_dir(&again).unwrap();
    quick_level_and_aa(&again, &cache);
    let report2 = std::fs::read_to_string(again.join("report.md")).unwrap();
    assert!(report2.contains("(read from the cache)"), "{report2}");
    let flips = |csv: &str| -> Vec<String> {
        csv.lines()
            .skip(1)
            .map(fields)
            .filter(|r| r[col("sweep")] == "level")
            .map(|r| r[col("flip_mean")].clone())
            .collect()
    };
    let csv2 = std::fs::read_to_string(again.join("results.csv")).unwrap();
    // The GPU rows are deterministic on one driver, so only the reference could move them.
    assert_eq!(flips(&csv), flips(&csv2));
}

/// The specular anti-aliasing sweep: one row per setting against a reference shaded 16 times
/// per pixel, each with its temporal shimmer and the reference's; Toksvig's filtering (alone
/// and with the geometric term) flickers less than no filtering under the same camera move.
#[test]
fn the_specular_aa_sweep_measures_error_time_and_shimmer() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["bench", "accuracy", "--quick", "--sweeps", "specular-aa", "--out"])
        .arg(dir.path())
        .env("TESSERA_VALIDATION", "1")
        .env("TESSERA_PIPELINE_CACHE", "off")
        .env("TESSERA_ENV_CACHE", dir.path().join("env"))
        .current_dir(common::repo())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains("vulkan:"), "validation messages: {err}");
    let csv = std::fs::read_to_string(dir.path().join("results.csv")).unwrap();
    let col = |name: &str| COLUMNS.split(',').position(|c| c == name).unwrap();
    let rows: Vec<Vec<String>> = csv.lines().skip(1).map(fields).collect();
    let settings: Vec<&str> = rows.iter().map(|r| r[col("setting")].as_str()).collect();
    assert_eq!(settings, ["none", "toksvig", "geometric", "both"]);
    let num = |r: &Vec<String>, c: &str| -> f64 { r[col(c)].parse().unwrap_or_else(|_| panic!("{c} in {r:?}")) };
    for r in &rows {
        for c in [
            "flip_mean",
            "shimmer",
            "reference_shimmer",
            "excess_shimmer",
            "gpu_ms_median",
        ] {
            assert!(num(r, c).is_finite() && num(r, c) >= 0.0, "{c} in {r:?}");
        }
        assert_eq!(num(r, "reference_shimmer"), num(&rows[0], "reference_shimmer"));
    }
    assert!(rows.iter().any(|r| r[col("pareto")] == "true"));
    let shimmer = |i: usize| num(&rows[i], "shimmer");
    assert!(shimmer(1) < shimmer(0) && shimmer(3) < shimmer(0), "{rows:?}");
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(report.contains("## specular-aa") && report.contains("shimmer (reference)"));
}

#[test]
fn bad_accuracy_flags_are_one_line() {
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_tessera"))
            .args(args)
            .current_dir(common::repo())
            .output()
            .unwrap()
    };
    let o = run(&["bench", "accuracy", "--sweeps", "levels"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("--sweeps levels: not a sweep; use some of level,spacing"),
        "{e}"
    );
    let o = run(&["bench", "accuracy", "--frames", "3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("at least 10 frames"));
}

fn scene(samples: u32) -> tessera::scene::Scene {
    parse(&format!(
        r#"
[render]
width = 64
height = 64
samples = {samples}
background = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
[camera]
position = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]
[[lights]]
position = [0.0, 0.0, 3.0]
[materials.m]
diffuse = [0.0, 0.0, 0.0]
specular = [0.0, 0.0, 0.0]
emissive = [1.0, 1.0, 1.0]
[[objects]]
mesh = "quad"
size = [1.5, 1.5]
rotation_deg = [90.0, 0.0, 37.0]
material = "m"
"#
    ))
}

#[test]
fn msaa_resolves_edges_and_unsupported_counts_are_refused() {
    let mut gpu = Gpu::new();
    let supported = tessera_vk::conv::map_sample_counts_list(gpu.renderer.context().caps().framebuffer_sample_counts);
    let one = gpu.render(&scene(1), &RenderOptions::default());
    let grey = |img: &image::RgbaImage| img.pixels().filter(|p| p.0[0] > 10 && p.0[0] < 245).count();
    let hard = grey(srgb(&one));
    let best = supported.iter().copied().filter(|&n| n > 1 && n <= 8).max();
    if let Some(n) = best {
        let aa = gpu.render(&scene(n), &RenderOptions::default());
        // The rotated square's edges get intermediate coverage values; without MSAA they are
        // (almost) all black or white.
        let soft = grey(srgb(&aa));
        println!("{n}× MSAA: {soft} edge pixels between black and white, against {hard} without");
        assert!(soft > 4 * hard.max(1) && soft > 50, "{soft} vs {hard}");
        // The interior is unchanged.
        assert_eq!(srgb(&aa).get_pixel(32, 32), srgb(&one).get_pixel(32, 32));
    }
    if let Some(&missing) = [2u32, 8].iter().find(|n| !supported.contains(n)) {
        let e = gpu
            .renderer
            .render(&scene(missing), &RenderOptions::default())
            .err()
            .expect("refused");
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("render.samples = {missing}")) && msg.contains("use one of those"),
            "{msg}"
        );
        assert!(matches!(e, tessera::Error::UnsupportedSamples { .. }), "{e:?}");
    }
    gpu.finish();
}

#[test]
fn samples_and_normal_filter_are_checked_keys() {
    let base = |render: &str, material: &str| {
        format!(
            "[render]\n{render}\n[camera]\nposition = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, 0.0]\n[[lights]]\nposition = [0.0, 2.0, 0.0]\n\
             [materials.m]\nheight = \"../textures/paving_height.png\"\n{material}\n[[objects]]\nmesh = \"quad\"\nmaterial = \"m\"\n"
        )
    };
    let p = common::repo().join("assets/scenes/inline.toml");
    let err = |t: String| {
        tessera::scene::Scene::parse(&p, &t)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default()
    };
    assert!(
        err(base("samples = 3", "normal_map = \"derive\"")).contains("render.samples: 3 is not an MSAA sample count")
    );
    assert!(err(base("", "normal_map = \"derive\"\nnormal_filter = \"cubic\"")).contains("materials.m.normal_filter"));
    assert!(err(base("", "normal_filter = \"nearest\"")).contains("has no effect without a normal map"));
    let ok = tessera::scene::Scene::parse(
        &p,
        &base("samples = 4", "normal_map = \"derive\"\nnormal_filter = \"nearest\""),
    )
    .unwrap();
    assert_eq!(ok.samples, 4);
    assert_eq!(ok.materials["m"].normal_filter, tessera_vk::conv::Filter::Nearest);
}
