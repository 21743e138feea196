//! The window against the offscreen target, same scene, camera and size: `tessera show` (under
//! Xvfb, FIFO present, 2 frames in flight) with the overlay hidden and shown, and `tessera render
//! --frames N` (OffscreenTarget). Ratios in one run, as the machine is noisy: the scene pass's
//! GPU time in the window over the offscreen pass's (goal ≤ 1.1×), the window's whole frame
//! over the offscreen frame, and the overlay's own GPU time. Results in
//! `target/bench-results/show.md`.

#[path = "../../../benches/common/mod.rs"]
mod common;
#[path = "../tests/cli/xvfb.rs"]
mod xvfb;

use std::path::Path;
use std::process::Command;

const FRAMES: u32 = 60;
const SCENES: [(&str, u32, u32); 2] = [
    ("assets/scenes/paved_ground.toml", 640, 360),
    ("assets/scenes/paved_ground_parallax.toml", 960, 540),
];

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("stats written")).expect("JSON")
}

/// The window's medians over the last frames, overlay off then on.
fn window(x: &xvfb::Xvfb, dir: &Path, scene: &str, w: u32, h: u32) -> (serde_json::Value, serde_json::Value) {
    let (off, on) = (dir.join("off.json"), dir.join("on.json"));
    let script = dir.join("bench.script");
    std::fs::write(
        &script,
        format!(
            "overlay off\nwait {FRAMES}\nstats {}\noverlay on\nwait {FRAMES}\nstats {}\nquit\n",
            off.display(),
            on.display()
        ),
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .current_dir(common::repo())
        .args([
            "show",
            scene,
            "--width",
            &w.to_string(),
            "--height",
            &h.to_string(),
            "--script",
        ])
        .arg(&script)
        .env("DISPLAY", &x.display)
        .env_remove("TESSERA_VALIDATION")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (json(&off), json(&on))
}

/// `tessera render --frames`: GPU median and wall time per frame of the offscreen target.
fn offscreen(dir: &Path, scene: &str, w: u32, h: u32) -> (f64, f64) {
    let stats = dir.join("render.json");
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .current_dir(common::repo())
        .args(["render", scene, "--width", &w.to_string(), "--height", &h.to_string()])
        .args(["--frames", &FRAMES.to_string(), "-o"])
        .arg(dir.join("render.png"))
        .arg("--stats")
        .arg(&stats)
        .env_remove("TESSERA_VALIDATION")
        .env("TESSERA_PIPELINE_CACHE", "off")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = json(&stats);
    let gpu = s["gpu_ms"]["median"].as_f64().unwrap();
    let wall = s["phases_ms"]["gpu"].as_f64().unwrap() / FRAMES as f64;
    (gpu, wall)
}

fn main() {
    let Some(x) = xvfb::Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut md = String::from(
        "| scene | size | offscreen GPU ms | window GPU ms | ratio (goal ≤ 1.1) | offscreen frame ms | window frame ms, overlay off | ratio | overlay GPU ms | window frame ms, overlay on |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (scene, w, h) in SCENES {
        let (gpu_off, wall_off) = offscreen(dir.path(), scene, w, h);
        let (off, on) = window(&x, dir.path(), scene, w, h);
        let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or(f64::NAN);
        let gpu_win = f(&off, "gpu_ms_median");
        let frame_win = f(&off, "frame_ms_median");
        let row = format!(
            "| {scene} | {w}×{h} | {gpu_off:.2} | {gpu_win:.2} | {:.2}× | {wall_off:.2} | {frame_win:.2} | {:.2}× | {:.2} | {:.2} |\n",
            gpu_win / gpu_off,
            frame_win / wall_off,
            f(&on, "overlay_gpu_ms_median"),
            f(&on, "frame_ms_median"),
        );
        md.push_str(&row);
    }
    common::publish("show", &md);
}
