//! The installed binary needs no source tree: `cargo install --path` a copy of this checkout
//! into a temporary root, delete the copy, and run every subcommand's typical invocation from an
//! empty folder, `bench accuracy --quick` included. Built-in scenes come from the binary
//! (`tessera examples` writes them out; `bench accuracy` reads its own copy).
//!
//! The install builds offline from the lock file, in the debug profile, into a target folder of
//! its own (`target/install-test`). Not the tests' own: cargo names a workspace crate's
//! artifacts by its path relative to the workspace, so the copy's build would overwrite the
//! tests' `libtessera_*.rlib` with crates of another source and break every later build that
//! links them (the doc tests did, with E0463).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common::repo;

/// The checkout as a user would clone it: tracked files and untracked ones git does not ignore
/// (without git, or outside a repository, every file but `target/` and `.git/`).
fn copy_checkout(to: &Path) {
    let listed = Command::new("git")
        .args(["ls-files", "-z", "--cached", "--others", "--exclude-standard"])
        .current_dir(repo())
        .output()
        .ok()
        .filter(|o| o.status.success());
    let files: Vec<PathBuf> = match listed {
        Some(o) => o
            .stdout
            .split(|&b| b == 0)
            .filter(|r| !r.is_empty())
            .map(|r| PathBuf::from(std::str::from_utf8(r).unwrap()))
            .collect(),
        None => walk(&repo(), Path::new("")),
    };
    for rel in files {
        let (from, dest) = (repo().join(&rel), to.join(&rel));
        if !from.is_file() {
            continue; // deleted in the work tree, or a submodule
        }
        std::fs::create_dir_all(dest.parent().unwrap()).unwrap();
        std::fs::copy(&from, &dest).unwrap();
    }
}

/// The target folder the tests were built in (`target/debug/tessera` → `target`).
fn target_dir() -> PathBuf {
    let bin = Path::new(env!("CARGO_BIN_EXE_tessera"));
    bin.parent()
        .and_then(Path::parent)
        .expect("target/<profile>/tessera")
        .to_path_buf()
}

fn walk(root: &Path, rel: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(root.join(rel)).unwrap() {
        let e = e.unwrap();
        let r = rel.join(e.file_name());
        if r == Path::new("target") || r == Path::new(".git") {
            continue;
        }
        if e.file_type().unwrap().is_dir() {
            out.extend(walk(root, &r));
        } else {
            out.push(r);
        }
    }
    out
}

fn run(bin: &Path, cwd: &Path, tmp: &Path, args: &[&str]) -> Output {
    let o = Command::new(bin)
        .args(args)
        .current_dir(cwd)
        .env("TMPDIR", tmp)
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

#[test]
fn the_installed_binary_runs_every_command_with_the_source_tree_gone() {
    let work = tempfile::tempdir().unwrap();
    let (clone, root, empty) = (
        work.path().join("clone"),
        work.path().join("root"),
        work.path().join("empty"),
    );
    let tmp = work.path().join("tmp");
    std::fs::create_dir_all(&empty).unwrap();
    std::fs::create_dir_all(&tmp).unwrap();
    copy_checkout(&clone);
    let o = Command::new(env!("CARGO"))
        .args(["install", "--debug", "--locked", "--offline", "--quiet", "--path"])
        .arg(clone.join("crates/tessera-cli"))
        .arg("--root")
        .arg(&root)
        .env("CARGO_TARGET_DIR", target_dir().join("install-test"))
        .output()
        .expect("cargo install");
    assert!(
        o.status.success(),
        "cargo install: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::remove_dir_all(&clone).unwrap();
    let bin = root.join("bin/tessera");
    assert!(bin.exists());
    let e = |a: &[&str]| run(&bin, &empty, &tmp, a);

    e(&["info"]);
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
