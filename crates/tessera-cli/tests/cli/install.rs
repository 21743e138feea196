//! The installed binary needs no source tree: the binary these tests were built with is copied
//! into a temporary root, as `cargo install` would place it, and every subcommand's typical
//! invocation runs from an empty folder with the checkout hidden, `bench accuracy --quick`
//! included. Built-in scenes come from the binary (`tessera examples` writes them out;
//! `bench accuracy` reads its own copy).
//!
//! Hiding: each command runs in a mount namespace of its own (`unshare --mount`, or `unshare
//! --user --map-root-user --mount` when not root) in which an empty read-only tmpfs covers the
//! repository root, so the source tree, `target/`, the assets and the build's paths are all gone
//! for it while the tests' own files stay. It runs on the driver the suite runs on: the system's,
//! or the pinned lavapipe copied out of `target/` first (the copy inside is hidden). This reuses CI's one
//! build instead of a second `cargo install` (11 minutes cold on 2 cores); a test below proves
//! the namespace hides what it should.

use std::path::Path;
use std::process::{Command, Output};

use crate::common::repo;

/// How to hide the checkout, or `None` where this machine allows no mount namespace.
fn hider() -> Option<Vec<&'static str>> {
    for prefix in [
        &["--mount", "--propagation", "private"][..],
        &["--user", "--map-root-user", "--mount", "--propagation", "private"][..],
    ] {
        let probe = Command::new("unshare")
            .args(prefix)
            .args(["sh", "-c", "mount -t tmpfs -o ro,size=4k tessera-hidden \"$0\""])
            .arg(repo())
            .output();
        if probe.is_ok_and(|o| o.status.success()) {
            return Some(prefix.to_vec());
        }
    }
    None
}

/// Where the suite runs on the pinned lavapipe (`target/lavapipe`, inside the checkout), a copy
/// of it in `to` and the variables that select it there; else none, and the system's driver.
fn pinned_driver_outside(to: &Path) -> Vec<(&'static str, std::ffi::OsString)> {
    let pinned = repo().join("target/lavapipe/mesa-25.0.7");
    let selected = std::env::var_os("VK_DRIVER_FILES").is_some_and(|v| Path::new(&v).starts_with(&pinned));
    if !selected {
        return Vec::new();
    }
    let lib = to.join("usr/lib/x86_64-linux-gnu");
    std::fs::create_dir_all(&lib).unwrap();
    for e in std::fs::read_dir(pinned.join("usr/lib/x86_64-linux-gnu")).unwrap() {
        let e = e.unwrap();
        // Symbolic links (libdrm.so.2 → libdrm.so.2.123.0) are copied as the files they name.
        std::fs::copy(e.path(), lib.join(e.file_name())).unwrap();
    }
    let icd = to.join("lvp_icd.x86_64.json");
    std::fs::write(
        &icd,
        format!(
            r#"{{ "ICD": {{ "api_version": "1.4.305", "library_path": "{}" }}, "file_format_version": "1.0.0" }}"#,
            lib.join("libvulkan_lvp.so").display()
        ),
    )
    .unwrap();
    vec![
        ("VK_DRIVER_FILES", icd.clone().into()),
        ("VK_ICD_FILENAMES", icd.into()),
        ("LD_LIBRARY_PATH", lib.into()),
    ]
}

/// `bin args...` with the repository root covered by an empty read-only tmpfs.
fn hidden_command(hider: &[&str], bin: &Path, args: &[&str]) -> Command {
    let mut c = Command::new("unshare");
    c.args(hider)
        .args([
            "sh",
            "-c",
            "mount -t tmpfs -o ro,size=4k tessera-hidden \"$0\" && exec \"$@\"",
        ])
        .arg(repo())
        .arg(bin)
        .args(args);
    for v in ["VK_DRIVER_FILES", "VK_ICD_FILENAMES", "LD_LIBRARY_PATH"] {
        c.env_remove(v);
    }
    c
}

fn run(
    hider: &[&str],
    driver: &[(&str, std::ffi::OsString)],
    bin: &Path,
    cwd: &Path,
    tmp: &Path,
    args: &[&str],
) -> Output {
    let o = hidden_command(hider, bin, args)
        .envs(driver.iter().cloned())
        .current_dir(cwd)
        .env("TMPDIR", tmp)
        // Its caches (the accuracy truth, environments) go to the test's folder, not the home
        // (nor TMPDIR, which must be left empty).
        .env("XDG_CACHE_HOME", cwd.join(".cache"))
        .env("TESSERA_VALIDATION", "1")
        .output()
        .expect("run the installed tessera");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success(),
        "tessera {}: exit {:?}\n{}{err}",
        args.join(" "),
        o.status.code(),
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(
        !err.contains("vulkan:"),
        "tessera {}: validation messages: {err}",
        args.join(" ")
    );
    o
}

/// The namespace, or a skip notice (a failure under `TESSERA_REQUIRE_SHARED=1`, as in `.ci/run`).
fn hider_or_skip() -> Option<Vec<&'static str>> {
    let h = hider();
    if h.is_none() {
        if std::env::var("TESSERA_REQUIRE_SHARED").is_ok_and(|v| v == "1") {
            panic!("no mount namespace (unshare --mount) to hide the checkout in");
        }
        eprintln!("skipping: no mount namespace (unshare --mount) to hide the checkout in");
    }
    h
}

/// The hiding itself: inside, the checkout's files are gone and a file outside it is there.
#[test]
fn the_namespace_hides_the_checkout_and_nothing_else() {
    let Some(h) = hider_or_skip() else { return };
    let outside = tempfile::tempdir().unwrap();
    std::fs::write(outside.path().join("kept"), "x").unwrap();
    let script = format!(
        "test ! -e '{}' && test ! -e '{}' && test -z \"$(ls -A '{}')\" && test -e '{}'",
        repo().join("Cargo.toml").display(),
        Path::new(env!("CARGO_BIN_EXE_tessera")).display(),
        repo().display(),
        outside.path().join("kept").display()
    );
    let o = hidden_command(&h, Path::new("sh"), &["-c", &script]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Positive control: outside the namespace the same check fails.
    let o = Command::new("sh").args(["-c", &script]).output().unwrap();
    assert!(!o.status.success(), "the checkout is visible without the namespace");
}

#[test]
fn the_installed_binary_runs_every_command_with_the_source_tree_gone() {
    let Some(h) = hider_or_skip() else { return };
    let work = tempfile::tempdir().unwrap();
    let (root, empty) = (work.path().join("root"), work.path().join("empty"));
    let tmp = work.path().join("tmp");
    for d in [&empty, &tmp, &root.join("bin")] {
        std::fs::create_dir_all(d).unwrap();
    }
    let bin = root.join("bin/tessera");
    std::fs::copy(env!("CARGO_BIN_EXE_tessera"), &bin).unwrap();
    let driver = pinned_driver_outside(&work.path().join("lavapipe"));
    let e = |a: &[&str]| run(&h, &driver, &bin, &empty, &tmp, a);
    // It runs on the driver the suite runs on, from outside the hidden tree.
    let info = String::from_utf8_lossy(&e(&["info"]).stdout).into_owned();
    let (_, suite_driver) = crate::common::driver();
    assert!(
        info.contains(suite_driver.as_str()),
        "the installed binary's driver:\n{info}"
    );

    let o = e(&["examples", "-o", "ex"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("ex/scenes/paved_ground.toml"));
    e(&[
        "render",
        "ex/scenes/paved_ground.toml",
        "-o",
        "paved.png",
        "--stats",
        "paved.json",
    ]);
    e(&[
        "render",
        "ex/scenes/quad_bricks_parallax_clamp.toml",
        "-o",
        "bricks.png",
        "--width",
        "128",
    ]);
    e(&[
        "view",
        "ex/models/bumpy_torus_low.glb",
        "-o",
        "view.png",
        "--width",
        "160",
        "--height",
        "120",
    ]);
    e(&["height", "ex/textures/bricks_albedo.png", "-o", "h.png", "--invert"]);
    e(&["normalmap", "h.png", "-o", "n.png", "--strength", "4"]);
    e(&["height-from-normal", "n.png", "-o", "h2.png", "--strength", "4"]);
    e(&["ao", "h.png", "-o", "ao.png"]);
    e(&["compare", "n.png", "n.png", "--max-mean", "0"]);
    e(&["tangents", "ex/models/bumpy_torus_low.glb"]);
    e(&[
        "simplify",
        "ex/models/bumpy_torus.glb",
        "-o",
        "low.glb",
        "--ratio",
        "0.2",
    ]);
    e(&[
        "bake",
        "ex/models/bumpy_torus.glb",
        "low.glb",
        "-o",
        "baked.png",
        "--size",
        "64",
    ]);
    std::fs::create_dir_all(empty.join("gen/t")).unwrap();
    std::fs::create_dir_all(empty.join("gen/m")).unwrap();
    e(&["generate-assets", "--out", "gen/t", "--models", "gen/m"]);
    // The command that used to read its scenes from the source tree.
    e(&["bench", "accuracy", "--quick", "--frames", "10", "--out", "acc"]);
    let csv = std::fs::read_to_string(empty.join("acc/results.csv")).unwrap();
    for sweep in ["parallax", "bake", "level"] {
        assert!(
            csv.lines().any(|l| l.starts_with(sweep)),
            "{sweep} missing from:\n{csv}"
        );
    }
    for f in [
        "paved.png",
        "bricks.png",
        "view.png",
        "n.png",
        "baked.png",
        "low.glb",
        "gen/t/bricks_height.png",
    ] {
        assert!(empty.join(f).exists(), "{f}");
    }
    // The private copy of the built-in scenes is gone once the command ends.
    assert_eq!(std::fs::read_dir(&tmp).unwrap().count(), 0, "left in TMPDIR");
}

/// The installed binary carries no more debug info than a backtrace needs: at most 40 MB (it
/// was 139 MB, 110 MB of it debug sections), with its line table kept (compressed), the rest
/// split into `tessera.dwp` beside it (Cargo.toml's `[profile.release]`, `.cargo/config.toml`).
/// Checked on the build in the `release` or `ci` profile (`ci` inherits release); a dev build
/// is not what is installed.
#[test]
fn the_installed_binary_is_at_most_40_mb_and_keeps_its_line_table() {
    let bin = Path::new(env!("CARGO_BIN_EXE_tessera"));
    let profile = bin
        .parent()
        .and_then(|p| p.file_name())
        .and_then(|n| n.to_str())
        .unwrap_or("");
    if !matches!(profile, "release" | "ci") {
        eprintln!("note: a {profile} build; the installed binary's size is checked on release and ci builds");
        return;
    }
    let bytes = std::fs::read(bin).unwrap();
    let mb = bytes.len() as f64 / 1e6;
    assert!(mb <= 40.0, "{}: {mb:.1} MB", bin.display());
    // Section names live in the binary's section-name table.
    let has = |name: &[u8]| bytes.windows(name.len()).any(|w| w == name);
    assert!(
        has(b".debug_line\0"),
        "the line table is gone: backtraces would have no line numbers"
    );
    assert!(
        bin.with_extension("dwp").is_file(),
        "the split debug info beside the build's binary"
    );
    eprintln!("{}: {mb:.1} MB", bin.display());
}
