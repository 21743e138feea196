//! Stage 5, upload: colour (sRGB, mips averaged in linear light) and data (linear) RGBA8
//! textures, decoded through the cache and their levels built straight in staging memory.

use tessera_normalmap::mips;
use tessera_vk::{Image, TextureFormat, Uploads};

use super::cache::Decoded;
use super::levels::{levels_mut, rgba8_into};
use super::source::TexSrc;
use crate::Result;

/// Uploads an 8-bit RGBA texture with its full mip chain, built by `chain` straight in the
/// staging memory from the decoded image.
fn upload_rgba8(
    up: &mut Uploads,
    dec: &mut Decoded,
    name: &str,
    src: &TexSrc,
    format: TextureFormat,
    chain: fn(u32, u32, &mut [&mut [[u8; 4]]]),
) -> Result<(Image, u64)> {
    let key = name.rsplit_once('.').map(|(k, _)| k).unwrap_or(name);
    let img = dec.get(key, src)?;
    let (w, h) = (img.width(), img.height());
    let sizes = mips::level_texels(w, h);
    let mut mips_ms = 0.0;
    let image = up.texture_with(name, format, w, h, sizes.len() as u32, |levels| -> Result<()> {
        let mut levels = levels_mut::<[u8; 4]>(name, levels)?;
        rgba8_into(&img, levels[0]);
        let t = std::time::Instant::now();
        chain(w, h, &mut levels);
        mips_ms = crate::ms_since(t);
        Ok(())
    })??;
    dec.mips_ms += mips_ms;
    Ok((image, sizes.iter().sum::<usize>() as u64 * 4))
}

/// Uploads a data texture (linear RGBA8: metallic-roughness, occlusion) with its mip chain.
pub fn upload_data(up: &mut Uploads, dec: &mut Decoded, name: &str, src: &TexSrc) -> Result<(Image, u64)> {
    upload_rgba8(
        up,
        dec,
        name,
        src,
        TextureFormat::Rgba8Unorm,
        mips::linear_rgba8_chain_into,
    )
}

/// Uploads a colour texture (sRGB, with its mip chain averaged in linear light) named `name`.
pub fn upload_color(up: &mut Uploads, dec: &mut Decoded, name: &str, src: &TexSrc) -> Result<(Image, u64)> {
    upload_rgba8(
        up,
        dec,
        name,
        src,
        TextureFormat::Rgba8Srgb,
        mips::srgb_rgba8_chain_into,
    )
}
