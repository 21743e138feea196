//! Batches for the per-image commands (`tessera normalmap`, `tessera height`): many inputs (files
//! or folders) into one output folder, in parallel across files, with one progress bar.
//!
//! A batch is planned in full before anything runs: inputs are expanded (a folder gives its PNG
//! and JPEG files, not recursively), sorted, given derived output names (`<stem><suffix>.png`),
//! and refused on a collision. The plan depends only on the arguments and the file names, so
//! `--shard K/N` picks the same files on every machine: that is how a build system or a farm
//! splits one batch across machines.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::{user, Failure};

/// One input and the file it becomes.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    pub input: PathBuf,
    pub output: PathBuf,
}

/// `--shard K/N`: the K-th of N interleaved parts of the sorted batch (1-based).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard {s:?}: use K/N with 1 ≤ K ≤ N, e.g. 2/4");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (k.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// Whether the arguments ask for a batch rather than one file: several inputs, a folder among
/// them, or an output that is a folder (exists as one, or ends with `/`).
pub fn is_batch(inputs: &[PathBuf], output: &Path) -> bool {
    inputs.len() != 1 || inputs[0].is_dir() || output.is_dir() || output.as_os_str().to_string_lossy().ends_with('/')
}

fn is_image(p: &Path) -> bool {
    let ext = p.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    matches!(ext.as_deref(), Some("png" | "jpg" | "jpeg"))
        && !p.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.'))
}

/// The input files: each file as given, each folder's images sorted by name.
fn expand(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, Failure> {
    let mut files = Vec::new();
    for i in inputs {
        if i.is_dir() {
            let entries =
                std::fs::read_dir(i).map_err(|e| user(format!("{}: cannot read the folder: {e}", i.display())))?;
            let mut found: Vec<PathBuf> = entries
                .filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.is_file() && is_image(p))
                .collect();
            if found.is_empty() {
                return Err(user(format!("{}: the folder has no PNG or JPEG files", i.display())));
            }
            found.sort();
            files.extend(found);
        } else if i.is_file() {
            files.push(i.clone());
        } else {
            return Err(user(format!("{}: no such file or folder", i.display())));
        }
    }
    Ok(files)
}

/// Expands, names and shards a batch; refuses two inputs that would write one output.
pub fn plan(inputs: &[PathBuf], out_dir: &Path, suffix: &str, shard: Option<Shard>) -> Result<Vec<Job>, Failure> {
    let named_like_a_file = !out_dir.is_dir() && is_image(out_dir);
    if (out_dir.exists() && !out_dir.is_dir()) || named_like_a_file {
        return Err(user(format!(
            "-o {}: several inputs or a folder make a batch, and -o names its output folder (e.g. -o normals/)",
            out_dir.display()
        )));
    }
    let files = expand(inputs)?;
    let mut by_output: BTreeMap<PathBuf, PathBuf> = BTreeMap::new();
    for f in &files {
        let stem = f
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let output = out_dir.join(format!("{stem}{suffix}.png"));
        if let Some(first) = by_output.insert(output.clone(), f.clone()) {
            return Err(user(format!(
                "{} and {} would both write {}; rename one or run them as two batches",
                first.display(),
                f.display(),
                output.display()
            )));
        }
    }
    if let Some(f) = files.iter().find(|f| by_output.contains_key(*f)) {
        return Err(user(format!(
            "{}: the batch would overwrite this input; choose another -o folder",
            f.display()
        )));
    }
    let mut jobs: Vec<Job> = by_output
        .into_iter()
        .map(|(output, input)| Job { input, output })
        .collect();
    jobs.sort_by(|a, b| a.input.cmp(&b.input));
    if let Some(s) = shard {
        jobs = jobs
            .into_iter()
            .enumerate()
            .filter(|(i, _)| i % s.count == s.index - 1)
            .map(|(_, j)| j)
            .collect();
    }
    Ok(jobs)
}

/// Runs `one` on every job, in parallel across files, with a progress bar on a terminal. Every
/// job runs even when some fail; the failures are logged and the first is returned.
pub fn run(jobs: &[Job], one: impl Fn(&Job) -> Result<String, Failure> + Sync) -> Result<(), Failure> {
    if let Some(dir) = jobs.first().and_then(|j| j.output.parent()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| user(format!("-o {}: cannot create the folder: {e}", dir.display())))?;
    }
    let bar = indicatif::ProgressBar::new(jobs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} files {elapsed} (eta {eta})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let results: Vec<Result<String, Failure>> = jobs
        .par_iter()
        .map(|j| {
            let r = one(j);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let mut failed = Vec::new();
    for (j, r) in jobs.iter().zip(results) {
        match r {
            Ok(line) => println!("{line}"),
            Err(f) => {
                log::warn!("{}: {}", j.input.display(), f.err);
                failed.push(f);
            }
        }
    }
    let n = failed.len();
    match failed.into_iter().next() {
        None => Ok(()),
        Some(first) => Err(Failure {
            user: first.user,
            err: anyhow::anyhow!(
                "{n} of {} inputs failed and wrote nothing; the first: {}",
                jobs.len(),
                first.err
            ),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_refuse() {
        assert_eq!("2/4".parse::<Shard>(), Ok(Shard { index: 2, count: 4 }));
        for bad in ["0/4", "5/4", "2", "a/b", "1/0"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn plans_are_sorted_named_sharded_and_refuse_collisions() {
        let d = tempfile::tempdir().unwrap();
        let src = d.path().join("in");
        std::fs::create_dir(&src).unwrap();
        for n in ["b.png", "a.png", "c.jpg", "notes.txt", ".hidden.png"] {
            std::fs::write(src.join(n), b"x").unwrap();
        }
        let out = d.path().join("out");
        let jobs = plan(std::slice::from_ref(&src), &out, "_normal", None).unwrap();
        let names: Vec<_> = jobs
            .iter()
            .map(|j| j.output.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["a_normal.png", "b_normal.png", "c_normal.png"]);
        // Every shard is disjoint, and together they are the batch.
        let mut all: Vec<Job> = (1..=2)
            .flat_map(|k| {
                plan(
                    std::slice::from_ref(&src),
                    &out,
                    "_normal",
                    Some(Shard { index: k, count: 2 }),
                )
                .unwrap()
            })
            .collect();
        all.sort_by(|a, b| a.input.cmp(&b.input));
        assert_eq!(all, jobs);
        // b.png and b.jpg both want b_normal.png.
        std::fs::write(src.join("b.jpg"), b"x").unwrap();
        assert!(plan(std::slice::from_ref(&src), &out, "_normal", None)
            .unwrap_err()
            .err
            .to_string()
            .contains("would both write"));
        // Writing into the input folder with no suffix would overwrite the inputs.
        std::fs::remove_file(src.join("b.jpg")).unwrap();
        assert!(plan(&[src.join("a.png")], &src, "", None)
            .unwrap_err()
            .err
            .to_string()
            .contains("overwrite"));
        assert!(plan(&[d.path().join("missing.png")], &out, "", None).is_err());
        // An -o that looks like one image is refused, not made a folder.
        let e = plan(std::slice::from_ref(&src), &d.path().join("out.png"), "_normal", None).unwrap_err();
        assert!(e.err.to_string().contains("names its output folder"), "{}", e.err);
        assert!(!d.path().join("out.png").exists());
    }
}
