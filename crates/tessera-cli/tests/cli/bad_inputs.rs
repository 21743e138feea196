//! The bad-input corpus (`tests/bad_inputs/`): scenes, glTF files, images and CLI flags, each
//! with its expected message in `cases.toml`. Every case exits with code 2 and one `error:` line
//! containing that message, never panics, leaves an existing output untouched and writes no
//! temporary file.

use crate::common;

use std::process::Command;

#[derive(serde::Deserialize)]
struct Cases {
    case: Vec<Case>,
}

#[derive(serde::Deserialize)]
struct Case {
    args: Vec<String>,
    expect: String,
}

#[test]
fn every_bad_input_is_one_line_exit_2_and_touches_nothing() {
    let folder = common::repo().join("tests/bad_inputs");
    let cases: Cases = toml::from_str(&std::fs::read_to_string(folder.join("cases.toml")).unwrap()).unwrap();
    assert!(cases.case.len() >= 40, "{} cases", cases.case.len());
    let inputs = std::fs::read_dir(&folder)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            !n.starts_with('_') && n != "cases.toml" && n != "flat_grey.png"
        })
        .count();
    assert!(inputs >= 40, "{inputs} bad input files");
    let scratch = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for (i, c) in cases.case.iter().enumerate() {
        let out = scratch.path().join(format!("out{i}"));
        let args: Vec<String> = c
            .args
            .iter()
            .map(|a| a.replace("{out}", out.to_str().unwrap()))
            .collect();
        // Every output path a case names exists beforehand; a failed run must not touch it.
        let outputs: Vec<std::path::PathBuf> = args
            .iter()
            .filter(|a| a.starts_with(out.to_str().unwrap()))
            .map(std::path::PathBuf::from)
            .collect();
        for o in &outputs {
            if o.extension().is_some() {
                std::fs::write(o, b"keep").unwrap();
            }
        }
        let o = Command::new(env!("CARGO_BIN_EXE_tessera"))
            .args(&args)
            .current_dir(&folder)
            .env("TESSERA_VALIDATION", "1")
            .env("TESSERA_PIPELINE_CACHE", "off")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error:")).collect();
        let problem = if o.status.code() != Some(2) {
            Some(format!("exit {:?}", o.status.code()))
        } else if err.contains("panicked") {
            Some("panicked".into())
        } else if lines.len() != 1 {
            Some(format!("{} error lines", lines.len()))
        } else if !lines[0].contains(&c.expect) {
            Some(format!("message lacks {:?}", c.expect))
        } else if outputs
            .iter()
            .filter(|o| o.extension().is_some())
            .any(|o| std::fs::read(o).ok().as_deref() != Some(b"keep"))
        {
            Some("the existing output was touched".into())
        } else {
            None
        };
        if let Some(p) = problem {
            failures.push(format!("tessera {}: {p}\n  stderr: {}", c.args.join(" "), err.trim()));
        }
    }
    let leftovers: Vec<String> = std::fs::read_dir(scratch.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.case.len(),
        failures.join("\n")
    );
}
