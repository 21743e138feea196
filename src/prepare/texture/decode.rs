//! Stage 2, decode: the one decoder of encoded images, a file's or embedded bytes', each refused
//! over the limits from its header before any texel is decoded.

use std::path::Path;

use tessera_normalmap::Limits;

use crate::{Error, Result};

/// Decodes the image file `p` (one clear error naming it, and `owner`, the material that uses
/// it, when that fails).
pub fn decode_file(owner: &str, p: &Path, limits: Limits) -> Result<image::DynamicImage> {
    // Scene paths are checked when the scene is read; a glTF file's image URIs only here.
    if !p.is_file() {
        return Err(Error::ImageMissing {
            owner: owner.to_string(),
            path: p.to_path_buf(),
        });
    }
    tessera_normalmap::LoadedImage::open(p, limits)
        .map(|l| l.image)
        .map_err(Error::from)
}

/// An embedded image, its header checked against `limits` first.
pub fn decode_embedded(bytes: &[u8], name: &str, limits: Limits) -> Result<image::DynamicImage> {
    let bad = |e: &dyn std::fmt::Display| Error::ImageUndecodable {
        name: name.to_string(),
        reason: e.to_string(),
    };
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| bad(&e))?;
    let (w, h) = reader.into_dimensions().map_err(|e| bad(&e))?;
    let texels = w as u64 * h as u64;
    if texels > limits.max_texels || w.max(h) > limits.max_dimension {
        return Err(Error::ImageOverLimits {
            name: name.to_string(),
            over: crate::scene::Budget::over(
                "max_texels",
                &format!("the embedded image ({w}x{h}): its texel count"),
                texels,
                limits.max_texels,
            ),
        });
    }
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| bad(&e))?;
    reader.no_limits();
    reader.decode().map_err(|e| bad(&e))
}
