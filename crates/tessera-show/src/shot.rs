//! Screenshots: the swapchain image as it was before the overlay, written as PNG, with the
//! scene TOML of that view beside it (explicit camera, the knobs as set, absolute paths), so
//! that `tessera render shot.toml` reproduces it. Both files are written to a temporary name
//! and renamed: never half-written.

use std::path::{Path, PathBuf};

use tessera_vk::vk;

use crate::knobs::SceneDoc;
use crate::{Error, Result};

/// Pixels read from a swapchain image of `format` as RGBA8 (BGRA swizzled).
pub fn map_pixels(format: vk::Format, width: u32, height: u32, bytes: &[u8]) -> Option<image::RgbaImage> {
    let n = (width as usize) * (height as usize) * 4;
    let mut px = bytes.get(..n)?.to_vec();
    match format {
        vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM => px.chunks_exact_mut(4).for_each(|p| p.swap(0, 2)),
        vk::Format::R8G8B8A8_SRGB | vk::Format::R8G8B8A8_UNORM => {}
        _ => return None,
    }
    image::RgbaImage::from_raw(width, height, px)
}

/// The TOML beside a screenshot: `shot.png` → `shot.toml`.
pub fn toml_path(png: &Path) -> PathBuf {
    png.with_extension("toml")
}

/// Writes `img` to `png` and the view's scene (`doc` at `width × height`) beside it.
pub fn write(png: &Path, img: &image::RgbaImage, doc: &SceneDoc, camera: &tessera::scene::Camera) -> Result<()> {
    let mut view = doc.clone();
    view.set_camera(camera);
    let (w, h) = img.dimensions();
    view.set("render.width", &w.to_string())
        .map_err(|m| write_err(png, m))?;
    view.set("render.height", &h.to_string())
        .map_err(|m| write_err(png, m))?;
    let mut encoded = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut encoded), image::ImageFormat::Png)
        .map_err(|e| write_err(png, e.to_string()))?;
    let toml = toml_path(png);
    write_atomic(&toml, view.text_with_absolute_paths().as_bytes())?;
    write_atomic(png, &encoded)
}

fn write_err(path: &Path, message: String) -> Error {
    Error::Write {
        path: path.to_path_buf(),
        message,
    }
}

/// Writes `bytes` to `path` through the library's one atomic writer (a temporary name beside it,
/// then a rename), the failure in the window's words.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    tessera::write_atomic(path, bytes).map_err(|e| match e {
        tessera::Error::Write { source, .. } => write_err(
            path,
            format!("cannot write: {source}; check that the folder exists and is writable"),
        ),
        other => write_err(path, other.to_string()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bgra_is_swizzled_and_short_data_refused() {
        let img = map_pixels(vk::Format::B8G8R8A8_SRGB, 1, 1, &[1, 2, 3, 0]).unwrap();
        assert_eq!(img.get_pixel(0, 0).0, [3, 2, 1, 0]);
        assert!(map_pixels(vk::Format::R8G8B8A8_SRGB, 2, 1, &[0; 4]).is_none());
        assert!(map_pixels(vk::Format::R16G16B16A16_SFLOAT, 1, 1, &[0; 8]).is_none());
        assert_eq!(toml_path(Path::new("a/b.png")), PathBuf::from("a/b.toml"));
    }
}
