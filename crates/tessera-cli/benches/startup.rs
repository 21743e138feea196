//! The default scene's first image, from process start: `tessera render` run as a user runs it,
//! cold (an empty Mesa shader cache) and warm, with and without Tessera's pipeline cache on disk.
//! Whole-process wall time, plus where the time went (`--stats` `phases_ms`). Median of
//! `STARTUP_RUNS` runs (default 7) per configuration; results in `target/bench-results/startup.md`.

#[path = "../../../benches/common/mod.rs"]
mod common;

use std::path::Path;
use std::process::Command;
use std::time::Instant;

struct Run {
    wall_ms: f64,
    phases: serde_json::Value,
}

fn run(mesa_cache: &Path, pipeline_cache: Option<&Path>, out: &Path) -> Run {
    let stats = out.join("stats.json");
    let mut c = Command::new(env!("CARGO_BIN_EXE_tessera"));
    c.current_dir(common::repo())
        .args(["render", "assets/scenes/paved_ground.toml", "-o"])
        .arg(out.join("out.png"))
        .arg("--stats")
        .arg(&stats)
        .env("MESA_SHADER_CACHE_DIR", mesa_cache)
        .env_remove("TESSERA_VALIDATION");
    match pipeline_cache {
        Some(p) => c.env("TESSERA_PIPELINE_CACHE", p),
        None => c.env("TESSERA_PIPELINE_CACHE", "off"),
    };
    let t = Instant::now();
    let o = c.output().expect("run tessera");
    let wall_ms = t.elapsed().as_secs_f64() * 1e3;
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    Run {
        wall_ms,
        phases: j["phases_ms"].clone(),
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let runs: usize = std::env::var("STARTUP_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(7);
    let scratch = tempfile::tempdir().unwrap();
    let warm_mesa = scratch.path().join("mesa-warm");
    let warm_pipelines = scratch.path().join("pipelines-warm");
    // Fill the warm caches once.
    run(&warm_mesa, Some(&warm_pipelines), scratch.path());
    let configs: [(&str, bool, bool); 4] = [
        ("cold: empty Mesa shader cache, no pipeline cache", false, false),
        ("cold Mesa cache, warm Tessera pipeline cache", false, true),
        ("warm Mesa cache, no pipeline cache", true, false),
        ("warm Mesa cache, warm pipeline cache", true, true),
    ];
    let mut table = String::from(
        "| configuration | wall ms (median) | min | max | pipelines ms | first frame GPU ms | load + derive ms | upload ms |\n|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let mut baseline = None;
    for (ci, (name, mesa_warm, pipelines_warm)) in configs.into_iter().enumerate() {
        let mut walls = Vec::new();
        let (mut pipes, mut gpus, mut loads, mut uploads) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for i in 0..runs {
            // A fresh, empty folder per cold run.
            let cold = scratch.path().join(format!("mesa-cold-{ci}-{i}"));
            let mesa = if mesa_warm { warm_mesa.clone() } else { cold };
            let pc = pipelines_warm.then_some(warm_pipelines.as_path());
            let r = run(&mesa, pc, scratch.path());
            walls.push(r.wall_ms);
            let f = |k: &str| r.phases[k].as_f64().unwrap_or(f64::NAN);
            pipes.push(f("pipelines"));
            gpus.push(f("gpu"));
            loads.push(f("load") + f("derive"));
            uploads.push(f("upload"));
        }
        let (lo, hi) = (
            walls.iter().cloned().fold(f64::MAX, f64::min),
            walls.iter().cloned().fold(0.0, f64::max),
        );
        let m = median(walls);
        let base = *baseline.get_or_insert(m);
        table += &format!(
            "| {name} | {m:.0} ({:.2}× cold) | {lo:.0} | {hi:.0} | {:.1} | {:.1} | {:.1} | {:.1} |\n",
            m / base,
            median(pipes),
            median(gpus),
            median(loads),
            median(uploads)
        );
    }
    let out = common::repo().join("target/bench-results");
    std::fs::create_dir_all(&out).unwrap();
    let text = format!("#### First image of the default scene from process start ({runs} runs each)\n\n{table}");
    std::fs::write(out.join("startup.md"), &text).unwrap();
    println!("{text}");
}
