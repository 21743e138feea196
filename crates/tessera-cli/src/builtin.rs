//! The example assets compiled into the binary (`build.rs` embeds `assets/scenes`, `textures`
//! and `models`), so that an installed `tessera` runs its built-in scenes with the source tree
//! gone: `tessera bench accuracy` reads them from a private extracted copy, and
//! `tessera examples` writes them out for the user.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::{user, Failure};

include!(concat!(env!("OUT_DIR"), "/builtin_assets.rs"));

/// Where [`Extracted`] put the assets while it lives.
static ROOT: Mutex<Option<PathBuf>> = Mutex::new(None);

/// Writes every built-in asset under `dir` (`dir/scenes/…`, `dir/textures/…`, `dir/models/…`),
/// each file atomically; returns how many it wrote.
pub fn write_all(dir: &Path) -> Result<usize, Failure> {
    for (rel, bytes) in ASSETS {
        let path = dir.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| user(format!("{}: cannot create the folder: {e}", parent.display())))?;
        }
        crate::output::write_atomic(&path, bytes)?;
    }
    Ok(ASSETS.len())
}

/// A private copy of the built-in assets in a temporary folder, removed on drop. While one
/// lives, [`path`] resolves `assets/…` paths into it.
pub struct Extracted {
    _dir: tempfile::TempDir,
}

impl Extracted {
    pub fn new() -> Result<Self, Failure> {
        let dir = tempfile::Builder::new()
            .prefix("tessera-builtin-")
            .tempdir()
            .map_err(|e| {
                user(format!(
                    "cannot create a temporary folder for the built-in scenes: {e}; set TMPDIR to a writable folder"
                ))
            })?;
        write_all(dir.path())?;
        *ROOT.lock().unwrap_or_else(|e| e.into_inner()) = Some(dir.path().to_path_buf());
        Ok(Extracted { _dir: dir })
    }

    #[cfg(test)]
    pub fn root(&self) -> &Path {
        self._dir.path()
    }
}

impl Drop for Extracted {
    fn drop(&mut self) {
        *ROOT.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }
}

/// The built-in asset `rel` (as `assets/scenes/x.toml` or `scenes/x.toml`) inside the live
/// [`Extracted`] copy; without one, `rel` as given (relative to the working directory).
pub fn path(rel: &str) -> PathBuf {
    let inner = rel.strip_prefix("assets/").unwrap_or(rel);
    match ROOT.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
        Some(root) => root.join(inner),
        None => PathBuf::from(rel),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_holds_every_scene_and_what_it_reads() {
        let names: Vec<&str> = ASSETS.iter().map(|(n, _)| *n).collect();
        assert!(names.contains(&"scenes/paved_ground.toml"));
        assert!(names.contains(&"textures/paving_height.png"));
        // Every file a built-in scene names is in the table too.
        for (n, bytes) in ASSETS.iter().filter(|(n, _)| n.ends_with(".toml")) {
            let text = std::str::from_utf8(bytes).unwrap();
            for quoted in text.split('"').skip(1).step_by(2) {
                if let Some(rel) = quoted.strip_prefix("../") {
                    assert!(names.contains(&rel), "{n} reads {quoted}, which is not embedded");
                }
            }
        }
    }

    #[test]
    fn extracted_copies_resolve_and_vanish() {
        let e = Extracted::new().unwrap_or_else(|_| panic!("extract"));
        let p = path("assets/scenes/paved_ground.toml");
        assert!(p.starts_with(e.root()) && p.exists());
        let root = e.root().to_path_buf();
        drop(e);
        assert!(!root.exists());
        assert_eq!(path("assets/x.toml"), PathBuf::from("assets/x.toml"));
    }
}
