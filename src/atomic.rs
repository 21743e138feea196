//! Atomic file writes: a temporary file in the same folder, then a rename, so a failure never
//! leaves a half-written file.

use std::io::Write;
use std::path::Path;

use crate::{Error, Result};

/// Writes `bytes` to `path` atomically: a temporary file in the same folder (`tempfile`), synced,
/// then renamed into place, so a failure never leaves a half-written file or clobbers the old
/// one. The folder must exist (the error says so). The file gets the usual 0666 less the umask.
/// The one atomic writer: the library's files, the golden harness, the CLI and the window all
/// write through it.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let err = |source| Error::Write {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(err(std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!("folder {} does not exist; create it first", dir.display()),
        )));
    }
    let mut b = tempfile::Builder::new();
    b.prefix(".tessera-");
    // tempfile's default is 0600; an output file gets the usual 0666 less the umask.
    #[cfg(unix)]
    b.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let mut tmp = b.tempfile_in(dir).map_err(err)?;
    tmp.write_all(bytes)
        .and_then(|_| tmp.as_file().sync_all())
        .map_err(err)?;
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}

/// Writes an image as PNG atomically.
#[cfg(feature = "testing")]
pub(crate) fn write_png(path: &Path, img: &image::DynamicImage) -> Result<()> {
    let mut buf = std::io::Cursor::new(Vec::new());
    img.write_to(&mut buf, image::ImageFormat::Png)
        .map_err(|e| Error::Harness(format!("cannot encode PNG: {e}")))?;
    write_atomic(path, &buf.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_writes_leave_nothing_behind() {
        let d = std::env::temp_dir().join(format!("tessera-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("a.bin");
        std::fs::write(&p, b"old").unwrap();
        assert!(write_atomic(&d.join("missing/dir.bin"), b"x").is_err());
        write_atomic(&p, b"new").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        let names: Vec<_> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "no temp files left: {names:?}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
