//! Hot reload: the scene file and every file it names, polled for a new modification time or
//! size a few times a second (no watcher thread, and it works on every file system, network
//! and container mounts included).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// How often the files are looked at: a save shows within a second.
pub const POLL: Duration = Duration::from_millis(200);

/// The files a scene depends on and what they looked like when last read.
#[derive(Debug, Default)]
pub struct Watch {
    files: Vec<(PathBuf, Option<(SystemTime, u64)>)>,
    last_poll: Option<Instant>,
}

fn stamp(p: &Path) -> Option<(SystemTime, u64)> {
    let m = std::fs::metadata(p).ok()?;
    Some((m.modified().ok()?, m.len()))
}

impl Watch {
    /// Watches `files` from their current state.
    pub fn new(files: Vec<PathBuf>) -> Self {
        let mut files: Vec<_> = files.into_iter().map(|f| (f.clone(), stamp(&f))).collect();
        files.dedup_by(|a, b| a.0 == b.0);
        Watch { files, last_poll: None }
    }

    /// The files watched.
    pub fn files(&self) -> impl Iterator<Item = &Path> {
        self.files.iter().map(|(p, _)| p.as_path())
    }

    /// At most every [`POLL`] (or at once with `now`): whether any file changed since the last
    /// call that said so.
    pub fn changed(&mut self, force: bool) -> bool {
        if !force && self.last_poll.is_some_and(|t| t.elapsed() < POLL) {
            return false;
        }
        self.last_poll = Some(Instant::now());
        let mut any = false;
        for (p, s) in &mut self.files {
            let now = stamp(p);
            if now != *s {
                *s = now;
                any = true;
            }
        }
        any
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rewrite_is_seen_once() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("scene.toml");
        std::fs::write(&f, "a").unwrap();
        let mut w = Watch::new(vec![f.clone()]);
        assert!(!w.changed(true));
        std::fs::write(&f, "bb").unwrap();
        assert!(w.changed(true));
        assert!(!w.changed(true));
        std::fs::remove_file(&f).unwrap();
        assert!(w.changed(true), "a deleted file is a change");
    }
}
