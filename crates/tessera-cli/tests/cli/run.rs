//! How the binary's tests run `tessera`: with validation on and the pipeline cache off, from the
//! repository root, and what a user error must look like.

use crate::common;

use std::path::Path;
use std::process::{Command, Output};

pub(crate) fn tessera(args: &[&str]) -> Output {
    tessera_with(args, &[("TESSERA_PIPELINE_CACHE", "off")])
}

/// [`tessera`], asserting that it succeeded (its stderr in the failure message).
pub(crate) fn tessera_ok(args: &[&str]) -> Output {
    let o = tessera(args);
    assert!(o.status.success(), "tessera {args:?}: {}", stderr(&o));
    o
}

pub(crate) fn tessera_with(args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(args)
        .envs(env.iter().copied())
        .env("TESSERA_VALIDATION", "1")
        .current_dir(common::repo())
        .output()
        .expect("run tessera")
}

pub(crate) fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit 2, a single `error:` line naming `needles`, no panic.
pub(crate) fn assert_user_error(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {e}");
    assert!(!e.contains("panicked"), "{e}");
    // Error paths that got as far as creating a Vulkan context leave no validation messages.
    assert!(!e.contains("vulkan:"), "validation messages on an error path: {e}");
    let lines: Vec<&str> = e.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(lines.len(), 1, "one error line expected: {e}");
    for n in needles {
        assert!(lines[0].contains(n), "{:?} lacks {n:?}", lines[0]);
    }
    assert_clean_message(lines[0]);
}

/// A user-facing message has no Rust type names, no `Debug` renderings of vectors and no
/// clause said twice.
pub(crate) fn assert_clean_message(line: &str) {
    for bad in [
        "struct ",
        "enum ",
        "Vec2(",
        "Vec3(",
        "Vec4(",
        "Some(",
        "None",
        "Error {",
        "os error 2): No such",
    ] {
        assert!(!line.contains(bad), "internal wording {bad:?} in {line:?}");
    }
    assert!(
        !line
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .any(|w| w.len() > 4 && w.starts_with("File") && w[4..].starts_with(|c: char| c.is_ascii_uppercase())),
        "an internal type name in {line:?}"
    );
    let clauses: Vec<&str> = line
        .split([':', ';'])
        .map(str::trim)
        .filter(|c| c.len() >= 12)
        .collect();
    for (i, c) in clauses.iter().enumerate() {
        assert!(!clauses[i + 1..].contains(c), "{c:?} is said twice in {line:?}");
    }
}

pub(crate) fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}
