//! Atomic output: every file goes through [`tessera::write_atomic`] (a temporary file in the same
//! folder, renamed into place), so a failed run never leaves a half-written file or clobbers an
//! existing one. PNG is the only image format.

use std::path::Path;

use tessera::{Error, Result};
pub use tessera_png::Compression;

/// The library's one atomic writer (a temporary file beside `path`, then a rename).
pub use tessera::write_atomic;

/// Encodes an image as PNG (format from the buffer) in memory, with the fast compression.
pub fn encode_png(img: &image::DynamicImage) -> Result<Vec<u8>> {
    encode_png_with(img, Compression::Fast)
}

/// Encodes an image as PNG in memory.
pub fn encode_png_with(img: &image::DynamicImage, c: Compression) -> Result<Vec<u8>> {
    tessera_png::encode(img, c).map_err(|e| Error::Input(e.to_string()))
}

/// Writes an image as PNG atomically with the fast compression; other extensions are refused.
pub fn write_png(path: &Path, img: &image::DynamicImage) -> Result<()> {
    write_png_with(path, img, Compression::Fast)
}

/// Writes an image as PNG atomically; other extensions are refused.
pub fn write_png_with(path: &Path, img: &image::DynamicImage, c: Compression) -> Result<()> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    if ext.as_deref() != Some("png") {
        return Err(Error::Input(format!("{}: output must be a .png file", path.display())));
    }
    write_atomic(path, &encode_png_with(img, c)?)
}

/// Refuses an output path that is not a `.png`.
pub fn check_png(p: &Path) -> std::result::Result<(), crate::Failure> {
    if p.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .as_deref()
        != Some("png")
    {
        return Err(crate::user(format!("-o {}: output must be a .png file", p.display())));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_writes_leave_nothing_behind() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.png");
        std::fs::write(&p, b"old").unwrap();
        assert!(write_atomic(&d.path().join("missing/dir.png"), b"x").is_err());
        write_atomic(&p, b"new").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        let names: Vec<_> = std::fs::read_dir(d.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "no temp files left: {names:?}");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&p).unwrap().permissions().mode();
            assert_eq!(mode & 0o044, 0o044, "readable by others as umask allows: {mode:o}");
        }
        assert!(write_png(&d.path().join("a.jpg"), &image::DynamicImage::new_rgb8(1, 1)).is_err());
    }
}
