//! The pinned test driver (`scripts/lavapipe.sh`): a failed fetch says so in one line, exits 0
//! and leaves nothing behind; `--env` selects the driver only where it is whole; the suite's
//! driver is the one `--env` names (under `.ci/run`, which requires the pinned driver).

use std::path::Path;
use std::process::Command;

use crate::common;

/// A copy of the script in `root/scripts`, so that its `target/lavapipe` is `root`'s.
fn script_in(root: &Path) -> std::path::PathBuf {
    let s = root.join("scripts/lavapipe.sh");
    std::fs::create_dir_all(s.parent().unwrap()).unwrap();
    std::fs::copy(common::repo().join("scripts/lavapipe.sh"), &s).unwrap();
    s
}

#[test]
fn a_failed_fetch_says_so_in_one_line_and_leaves_nothing() {
    let root = tempfile::tempdir().unwrap();
    let script = script_in(root.path());
    // Port 9 (discard) on loopback refuses at once: no network is needed to fail.
    let o = Command::new("sh")
        .arg(&script)
        .env("TESSERA_DEBIAN_MIRROR", "http://127.0.0.1:9/debian")
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "a failed fetch still lets the suite run: {o:?}");
    assert_eq!(out.lines().count(), 1, "one line: {out}");
    assert!(
        out.starts_with("lavapipe: cannot fetch the pinned Mesa 25.0.7") && out.contains("system's Vulkan driver"),
        "{out}"
    );
    assert!(o.stderr.is_empty(), "{}", String::from_utf8_lossy(&o.stderr));
    let left: Vec<_> = std::fs::read_dir(root.path().join("target/lavapipe"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "half-installed: {left:?}");
    // And with nothing fetched, `--env` selects nothing.
    let o = Command::new("sh").arg(&script).arg("--env").output().unwrap();
    assert!(o.status.success() && o.stdout.is_empty(), "{o:?}");
}

#[test]
fn env_selects_the_driver_only_where_it_is_whole() {
    let o = Command::new("sh")
        .arg(common::repo().join("scripts/lavapipe.sh"))
        .arg("--env")
        .output()
        .unwrap();
    let env = String::from_utf8_lossy(&o.stdout);
    let pinned = common::repo().join("target/lavapipe/mesa-25.0.7/lvp_icd.x86_64.json");
    if !pinned.exists() {
        assert!(env.is_empty(), "{env}");
        return;
    }
    assert!(
        env.contains(&format!("VK_DRIVER_FILES='{}'", pinned.display())),
        "{env}"
    );
    assert!(env.contains("LD_LIBRARY_PATH="), "{env}");
    let (_, info) = common::driver();
    if std::env::var_os("VK_DRIVER_FILES").is_some_and(|v| Path::new(&v) == pinned) {
        assert!(tessera::testing::is_pinned_driver(info), "the manifest selects {info}");
    }
}
