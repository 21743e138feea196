//! `tessera show` driven as a person would, headless: each test starts its own Xvfb, runs the
//! binary with a script (keys, drags, knobs, resizes, screenshots, saves) under the validation
//! layer, and checks what came out: screenshots equal `tessera render` of the TOML written
//! beside them, resizes survive, a level change prepares nothing, a bad save keeps drawing, and
//! the run exits 0 with no validation message or leak.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common;
use crate::xvfb::Xvfb;
use tessera::testing::{compare, GOLDEN};

/// Runs `tessera show ARGS --script SCRIPT` (script text written into `dir`) on `x`.
fn show(x: &Xvfb, dir: &Path, args: &[&str], script: &str) -> Output {
    let path = dir.join("run.script");
    std::fs::write(&path, script).unwrap();
    Command::new(env!("CARGO_BIN_EXE_tessera"))
        .arg("show")
        .args(args)
        .arg("--script")
        .arg(&path)
        .env("DISPLAY", &x.display)
        .env_remove("WAYLAND_DISPLAY")
        .env("TESSERA_VALIDATION", "1")
        .env("XDG_CACHE_HOME", dir.join("cache"))
        .current_dir(common::repo())
        .output()
        .expect("run tessera show")
}

/// Exit 0, no validation message (leaks included: the layer and the allocator report them as
/// messages at teardown), no panic.
fn assert_clean(o: &Output) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "tessera show failed ({:?}): {e}", o.status.code());
    assert!(!e.contains("vulkan:"), "validation messages: {e}");
    assert!(!e.contains("panicked"), "{e}");
}

fn stats(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Renders `toml` with `tessera render` and compares it with `shot` within GOLDEN.
fn assert_reproduced(shot: &Path, toml: &Path) {
    let out = shot.with_file_name(format!("{}-render.png", shot.file_stem().unwrap().to_string_lossy()));
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["render", toml.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .env("TESSERA_VALIDATION", "1")
        .env("TESSERA_PIPELINE_CACHE", "off")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = image::open(shot).unwrap().to_rgba8();
    let b = image::open(&out).unwrap().to_rgba8();
    let r = compare(&a, &b, GOLDEN).unwrap();
    if !r.passed {
        let diff = shot.with_file_name("difference.png");
        tessera::testing::write_difference(&diff, &b, &a).unwrap();
        panic!(
            "{} against tessera render of {}: {r:?}; see {}",
            shot.display(),
            toml.display(),
            diff.display()
        );
    }
}

fn scene(rel: &str) -> String {
    common::repo().join(rel).display().to_string()
}

#[test]
fn screenshots_after_camera_moves_and_knobs_equal_tessera_render_of_their_toml() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    // Odd and even sizes, a displaced scene and a parallax one, fixed and adaptive levels.
    let cases = [
        ("assets/scenes/paved_ground.toml", 333, 211, "set objects.0.tessellation.level 7\nset render.exposure 1.6\n"),
        ("assets/scenes/paved_ground.toml", 640, 360, "set objects.0.tessellation.mode adaptive\nunset objects.0.tessellation.level\nset objects.0.tessellation.target_px 6\n"),
        ("assets/scenes/paved_ground_parallax.toml", 480, 270, "set materials.paving.parallax_layers [4, 12]\nset lights.0.intensity 20.0\n"),
    ];
    for (i, (rel, w, h, knobs)) in cases.iter().enumerate() {
        let shot = dir.path().join(format!("shot{i}.png"));
        let script = format!(
            "wait 2\ndrag left 90 -25\ndrag right 30 10\nscroll 1.5\nkey w 4\n{knobs}wait 2\nscreenshot {}\nquit\n",
            shot.display()
        );
        let o = show(
            &x,
            dir.path(),
            &[&scene(rel), "--width", &w.to_string(), "--height", &h.to_string()],
            &script,
        );
        assert_clean(&o);
        let img = image::open(&shot).unwrap().to_rgba8();
        assert_eq!(img.dimensions(), (*w, *h), "{rel}");
        assert_reproduced(&shot, &shot.with_extension("toml"));
    }
}

#[test]
fn resizes_recreate_the_swapchain_without_validation_messages() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("s.json");
    let shot = dir.path().join("small.png");
    let script = format!(
        "wait 2\nresize 401 299\nwait 2\nresize 1024 640\nwait 1\nset render.samples 4\nwait 2\nresize 160 90\nwait 2\nscreenshot {}\nstats {}\nquit\n",
        shot.display(),
        s.display()
    );
    let o = show(
        &x,
        dir.path(),
        &[
            &scene("assets/scenes/paved_ground.toml"),
            "--width",
            "320",
            "--height",
            "200",
        ],
        &script,
    );
    assert_clean(&o);
    let st = stats(&s);
    assert_eq!(st["extent"], serde_json::json!([160, 90]));
    assert!(st["swapchains"].as_u64().unwrap() >= 4, "{st}");
    assert_eq!(st["validation_messages"], 0);
    assert_eq!(image::open(&shot).unwrap().to_rgba8().dimensions(), (160, 90));
    // MSAA through the window matches MSAA offscreen too.
    assert_reproduced(&shot, &shot.with_extension("toml"));
}

#[test]
fn a_level_change_is_a_uniform_update_and_a_spacing_change_one_prepare() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).display().to_string();
    let script = format!(
        // Queries are read back two frames late (the slot's previous frame): wait 4.
        "wait 4\nstats {}\nset objects.0.tessellation.level 33\nwait 4\nstats {}\n\
         set objects.0.tessellation.spacing fractional_odd\nwait 4\nstats {}\n\
         set objects.0.tessellation.spacing equal\nwait 4\nstats {}\nquit\n",
        p("a.json"),
        p("b.json"),
        p("c.json"),
        p("d.json")
    );
    let o = show(
        &x,
        dir.path(),
        &[
            &scene("assets/scenes/paved_ground.toml"),
            "--width",
            "320",
            "--height",
            "180",
        ],
        &script,
    );
    assert_clean(&o);
    let [a, b, c, d] = ["a", "b", "c", "d"].map(|n| stats(&dir.path().join(format!("{n}.json"))));
    // The level: no prepare, no allocation, no upload, no pipeline; the GPU sees the new level.
    assert_eq!(a["prepares"], 1);
    assert_eq!(b["prepares"], 1, "{b}");
    assert_eq!(b["counters"]["allocations"], a["counters"]["allocations"]);
    assert_eq!(b["counters"]["upload_bytes"], a["counters"]["upload_bytes"]);
    assert_eq!(b["pipelines_built"], a["pipelines_built"]);
    assert_eq!(b["uniform_updates"], 1);
    // paved_ground: 16 patches at level 19 → 20² evaluations each; at 33 → 34².
    assert_eq!(a["evaluations"], 16 * 20 * 20, "{a}");
    assert_eq!(b["evaluations"], 16 * 34 * 34, "{b}");
    // The spacing is a method: one prepare, one new pipeline; going back builds none.
    assert_eq!(c["prepares"], 2, "{c}");
    assert_eq!(
        c["pipelines_built"].as_u64().unwrap(),
        a["pipelines_built"].as_u64().unwrap() + 1
    );
    assert_eq!(d["prepares"], 3);
    assert_eq!(d["pipelines_built"], c["pipelines_built"], "the pipeline cache holds");
}

#[test]
fn a_debug_view_is_one_prepare_and_switching_views_a_uniform_update() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).display().to_string();
    let shot = dir.path().join("normals.png");
    let script = format!(
        "wait 4\nstats {}\nset render.debug_view uv\nwait 4\nstats {}\nset render.debug_view world_normal\nwait 4\n\
         stats {}\nscreenshot {}\nquit\n",
        p("a.json"),
        p("b.json"),
        p("c.json"),
        shot.display()
    );
    let o = show(
        &x,
        dir.path(),
        &[
            &scene("assets/scenes/paved_ground.toml"),
            "--width",
            "320",
            "--height",
            "180",
        ],
        &script,
    );
    assert_clean(&o);
    let [a, b, c] = ["a", "b", "c"].map(|n| stats(&dir.path().join(format!("{n}.json"))));
    // On: one prepare, and the debug pipelines (shaded ones stay cached).
    assert_eq!(b["prepares"], 2, "{b}");
    assert!(
        b["pipelines_built"].as_u64().unwrap() > a["pipelines_built"].as_u64().unwrap(),
        "{b}"
    );
    // Another view: a uniform, nothing built.
    assert_eq!(c["prepares"], 2, "{c}");
    assert_eq!(c["pipelines_built"], b["pipelines_built"], "{c}");
    assert_eq!(c["uniform_updates"], 1, "{c}");
    // The window shows what `tessera render` draws of the same TOML.
    assert_reproduced(&shot, &shot.with_extension("toml"));
}

#[test]
fn a_bad_save_shows_its_error_and_keeps_drawing_and_fixing_it_recovers() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let text = |colour: &str| {
        format!(
            "[render]\nwidth = 200\nheight = 120\n[camera]\nposition = [0, 4, 5]\ntarget = [0, 0, 0]\n\
             [[lights]]\nposition = [1, 3, 2]\nintensity = 12.0\n\
             [materials.m]\ndiffuse = {colour}\n[[objects]]\nmesh = \"sphere\"\nmaterial = \"m\"\n"
        )
    };
    let scene_file = dir.path().join("scene.toml");
    std::fs::write(&scene_file, text("[0.8, 0.3, 0.2]")).unwrap();
    std::fs::write(dir.path().join("bad.toml"), text("[0.8, 0.3]")).unwrap();
    std::fs::write(dir.path().join("good.toml"), text("[0.2, 0.4, 0.9]")).unwrap();
    let p = |n: &str| dir.path().join(n).display().to_string();
    let script = format!(
        "wait 2\nscreenshot {}\ncopy bad.toml scene.toml\nwait_reload\nwait 2\nstats {}\nscreenshot {}\n\
         copy good.toml scene.toml\nwait_reload\nwait 2\nstats {}\nscreenshot {}\nquit\n",
        p("before.png"),
        p("bad.json"),
        p("during.png"),
        p("good.json"),
        p("after.png")
    );
    let o = show(&x, dir.path(), &[scene_file.to_str().unwrap()], &script);
    assert_clean(&o);
    let bad = stats(&dir.path().join("bad.json"));
    let err = bad["error"].as_str().unwrap_or_else(|| panic!("no error shown: {bad}"));
    assert!(err.contains("diffuse") && err.contains("scene.toml"), "{err}");
    let good = stats(&dir.path().join("good.json"));
    assert!(good["error"].is_null(), "{good}");
    assert_eq!(good["reloads"], 2);
    let img = |n: &str| image::open(dir.path().join(n)).unwrap().to_rgba8();
    assert_eq!(
        img("before.png"),
        img("during.png"),
        "the last good scene stays on screen"
    );
    assert_ne!(img("before.png"), img("after.png"), "the fixed file is shown");
    assert_reproduced(&dir.path().join("after.png"), &dir.path().join("after.toml"));
}

#[test]
fn every_shared_model_and_the_default_scene_open_and_draw() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut models: Vec<PathBuf> = Vec::new();
    if let Some(root) = common::shared_asset("gltf") {
        for entry in walk(&root) {
            let ext = entry.extension().and_then(|e| e.to_str()).unwrap_or("");
            if matches!(ext, "gltf" | "glb") {
                models.push(entry);
            }
        }
        assert!(models.len() >= 13, "shared models: {models:?}");
    }
    let mut inputs: Vec<Option<PathBuf>> = models.into_iter().map(Some).collect();
    inputs.push(None); // the default scene, from the binary
    for (i, input) in inputs.iter().enumerate() {
        if let Some(model) = input {
            // A model `tessera view` refuses (an extension Tessera lacks, marked required) gets
            // the same one-line error and exit 2 from the window.
            if let Some(refusal) = view_refuses(model, dir.path()) {
                let o = show(&x, dir.path(), &[model.to_str().unwrap()], "quit\n");
                let e = String::from_utf8_lossy(&o.stderr);
                assert_eq!(o.status.code(), Some(2), "{e}");
                assert!(e.contains(&refusal), "{e} lacks {refusal}");
                continue;
            }
        }
        let shot = dir.path().join(format!("m{i}.png"));
        let script = format!(
            "wait 2\nkey f\ndrag left 40 0\nwait 1\nscreenshot {}\nquit\n",
            shot.display()
        );
        let mut args: Vec<&str> = input.iter().map(|p| p.to_str().unwrap()).collect();
        args.extend(["--width", "256", "--height", "192"]);
        let o = show(&x, dir.path(), &args, &script);
        assert_clean(&o);
        let img = image::open(&shot).unwrap().to_rgba8();
        let first = img.get_pixel(0, 0);
        assert!(img.pixels().any(|p| p != first), "{input:?} drew nothing");
    }
}

/// The error line `tessera view` gives for `model`, if it refuses it.
fn view_refuses(model: &Path, dir: &Path) -> Option<String> {
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["view", model.to_str().unwrap(), "-o"])
        .arg(dir.join("view.png"))
        .args(["--width", "64", "--height", "48"])
        .output()
        .unwrap();
    if o.status.success() {
        return None;
    }
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    let e = String::from_utf8_lossy(&o.stderr).into_owned();
    Some(
        e.lines()
            .find(|l| l.starts_with("error:"))
            .unwrap_or_default()
            .to_string(),
    )
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out.sort();
    out
}

#[test]
fn without_a_display_it_says_so_in_one_line_and_exits_2() {
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(["show", "assets/scenes/paved_ground.toml"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .current_dir(common::repo())
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    let lines: Vec<&str> = e.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(lines.len(), 1, "{e}");
    assert!(
        lines[0].contains("tessera render") && lines[0].contains("DISPLAY"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn a_bad_script_names_its_line_and_exits_2() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    let o = show(
        &x,
        dir.path(),
        &[&scene("assets/scenes/paved_ground.toml")],
        "wait 1\njump 3\n",
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("run.script:2") && e.contains("unknown command"), "{e}");
    for bad in ["notascene.txt", "missing.toml"] {
        let o = show(&x, dir.path(), &[bad], "quit\n");
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {e}");
        assert!(!e.contains("panicked"), "{e}");
    }
}

/// `xdotool` with `DISPLAY` set to `x`; its stdout.
fn xdotool(x: &Xvfb, args: &[&str]) -> String {
    let o = Command::new("timeout")
        .arg("30")
        .arg("xdotool")
        .args(args)
        .env("DISPLAY", &x.display)
        .output()
        .expect("xdotool (sh scripts/setup.sh installs it)");
    assert!(
        o.status.success(),
        "xdotool {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Presses `key` (through the X server, as a keyboard does) until `done` holds, as a person
/// presses again when nothing happened; fails after 40 tries.
fn press_until(x: &Xvfb, key: &str, mut done: impl FnMut() -> bool) {
    for i in 0..40 {
        // Now and then focus the window again first, as a person clicks into it.
        if i % 4 == 3 {
            if let Some(w) = xdotool(x, &["search", "--name", "tessera show"]).lines().next() {
                xdotool(x, &["windowfocus", "--sync", w]);
            }
        }
        xdotool(x, &["key", key]);
        for _ in 0..5 {
            std::thread::sleep(std::time::Duration::from_millis(100));
            if done() {
                return;
            }
        }
    }
    panic!("pressing {key} 40 times did nothing");
}

// Not in the default run: under Xvfb without a window manager, the X server loses XTEST key
// events now and then (measured: 1 run in 4 lost every Q of 40, with the focus on the window),
// and the scripted tests above are the deterministic ones. `cargo test -- --ignored` runs it.
#[test]
#[ignore = "XTEST keys are lost now and then under Xvfb; run with --ignored"]
fn real_keys_and_a_real_drag_through_the_x_server_move_the_camera_and_quit() {
    let Some(x) = Xvfb::start() else { return };
    let dir = tempfile::tempdir().unwrap();
    // The script only bounds the run (a lost key must not hang the suite): the keys end it.
    std::fs::write(dir.path().join("bound.script"), "wait 3000\nquit\n").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args([
            "show",
            &scene("assets/scenes/paved_ground.toml"),
            "--width",
            "640",
            "--height",
            "360",
        ])
        .args(["--script", "bound.script"])
        .env("DISPLAY", &x.display)
        .env("TESSERA_VALIDATION", "1")
        .current_dir(dir.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let window = xdotool(&x, &["search", "--sync", "--name", "tessera show"]);
    let window = window.lines().next().unwrap().to_string();
    std::thread::sleep(std::time::Duration::from_secs(2));
    xdotool(&x, &["windowfocus", "--sync", &window]);
    // A drag right of the overlay orbits; Tab hides the overlay and shows it again (the keys
    // work whatever egui has focused); F12 writes tessera-shot-N.png and its TOML.
    xdotool(&x, &["mousemove", "--window", &window, "480", "180", "mousedown", "1"]);
    for step in 1..=6 {
        let px = (480 + step * 15).to_string();
        xdotool(&x, &["mousemove", "--window", &window, &px, "160"]);
    }
    xdotool(&x, &["mouseup", "1"]);
    xdotool(&x, &["key", "Tab"]);
    xdotool(&x, &["key", "Tab"]);
    let shot = dir.path().join("tessera-shot-1.toml");
    press_until(&x, "F12", || shot.is_file());
    let started = std::time::Instant::now();
    press_until(&x, "q", || child.try_wait().unwrap().is_some());
    let quit_s = started.elapsed().as_secs_f64();
    let out = child.wait_with_output().unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{e}");
    assert!(!e.contains("vulkan:"), "{e}");
    assert!(
        quit_s < 30.0,
        "Q quit the window ({quit_s:.1} s), not the script's bound"
    );
    let text = std::fs::read_to_string(&shot).unwrap();
    let doc: toml::Value = toml::from_str(&text).unwrap();
    let pos = &doc["camera"]["position"];
    assert_ne!(
        pos.as_array().unwrap()[0].as_float(),
        Some(0.0),
        "the drag orbited the camera: {pos}"
    );
    assert!(dir.path().join("tessera-shot-1.png").is_file());
}

#[test]
fn a_model_opens_framed_as_tessera_view_frames_it() {
    let Some(x) = Xvfb::start() else { return };
    let Some(model) = common::shared_asset("gltf/DamagedHelmet/glTF/DamagedHelmet.gltf") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let shot = dir.path().join("first.png");
    let script = format!("wait 2\nscreenshot {}\nquit\n", shot.display());
    let o = show(
        &x,
        dir.path(),
        &[model.to_str().unwrap(), "--width", "320", "--height", "240"],
        &script,
    );
    assert_clean(&o);
    let view = dir.path().join("view.png");
    let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args([
            "view",
            model.to_str().unwrap(),
            "--width",
            "320",
            "--height",
            "240",
            "-o",
        ])
        .arg(&view)
        .env("TESSERA_PIPELINE_CACHE", "off")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (a, b) = (
        image::open(&shot).unwrap().to_rgba8(),
        image::open(&view).unwrap().to_rgba8(),
    );
    let r = compare(&a, &b, GOLDEN).unwrap();
    assert!(r.passed, "the window's first frame against tessera view: {r:?}");
}
