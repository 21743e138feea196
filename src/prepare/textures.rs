//! Textures: decoding, height maps, colour and data maps built in the staging memory (normal
//! maps are `normal_maps.rs`).

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use tessera_normalmap::{mips, HeightMap, HeightSamples, Limits};
use tessera_vk::{Image, TextureFormat, Uploads};

use super::materials::TexSrc;
use crate::{Error, Result};

/// Decodes a texture's file or embedded bytes (one clear error naming it, and `owner`, the
/// material that uses it, when that fails). Both are refused over `limits` from their header,
/// before any texel is decoded.
pub fn decode_image(owner: &str, src: &TexSrc, limits: Limits) -> Result<image::DynamicImage> {
    match src {
        // Scene paths are checked when the scene is read; a glTF file's image URIs only here.
        TexSrc::File(p) if !p.is_file() => Err(Error::Input(format!(
            "{owner}: image {} does not exist; keep the images beside the file that names them",
            p.display()
        ))),
        TexSrc::File(p) => tessera_normalmap::LoadedImage::open(p, limits)
            .map(|l| l.image)
            .map_err(Error::from),
        TexSrc::Bytes(b, name) => decode_embedded(b, name, limits),
        TexSrc::SpecGloss(s) => super::spec_gloss::decode(owner, s, limits),
    }
}

/// An embedded image, its header checked against `limits` first.
fn decode_embedded(bytes: &[u8], name: &str, limits: Limits) -> Result<image::DynamicImage> {
    let bad = |e: &dyn std::fmt::Display| Error::Input(format!("{name}: cannot decode embedded image: {e}"));
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| bad(&e))?;
    let (w, h) = reader.into_dimensions().map_err(|e| bad(&e))?;
    let texels = w as u64 * h as u64;
    if texels > limits.max_texels || w.max(h) > limits.max_dimension {
        return Err(Error::Input(format!(
            "{name}: {}",
            crate::scene::Budget::over(
                "max_texels",
                &format!("the embedded image ({w}x{h}): its texel count"),
                texels,
                limits.max_texels
            )
        )));
    }
    let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| bad(&e))?;
    reader.no_limits();
    reader.decode().map_err(|e| bad(&e))
}

/// Images decoded ahead of the material loop, in parallel (rayon); a miss decodes on the spot.
#[derive(Default)]
pub struct Decoded {
    images: HashMap<TexSrc, Result<Arc<image::DynamicImage>>>,
    limits: Limits,
    /// Milliseconds spent building mip chains (the rest of "load" is decoding and staging).
    pub mips_ms: f64,
}

impl Decoded {
    /// Decodes `wanted` (owner for messages, source) in parallel; duplicates are decoded once.
    pub fn all(wanted: &[(String, TexSrc)], limits: Limits) -> Decoded {
        use rayon::prelude::*;
        let mut unique: Vec<&(String, TexSrc)> = Vec::new();
        for w in wanted {
            if !unique.iter().any(|u| u.1 == w.1) {
                unique.push(w);
            }
        }
        let images = unique
            .par_iter()
            .map(|(owner, src)| (src.clone(), decode_image(owner, src, limits).map(Arc::new)))
            .collect();
        Decoded {
            images,
            limits,
            mips_ms: 0.0,
        }
    }

    /// The image of `src` if it was decoded already (and decoded well).
    pub fn peek(&self, src: &TexSrc) -> Option<Arc<image::DynamicImage>> {
        self.images.get(src).and_then(|r| r.as_ref().ok().cloned())
    }

    /// The image of `src`: decoded already, or now.
    pub fn get(&mut self, owner: &str, src: &TexSrc) -> Result<Arc<image::DynamicImage>> {
        match self.images.remove(src) {
            Some(Ok(img)) => {
                self.images.insert(src.clone(), Ok(img.clone()));
                Ok(img)
            }
            Some(Err(e)) => Err(e),
            None => decode_image(owner, src, self.limits).map(Arc::new),
        }
    }
}

/// Loads a height map (luma of the linearised image; 16-bit stays 16-bit).
pub fn load_height(src: &TexSrc, limits: Limits) -> Result<HeightMap> {
    match src {
        TexSrc::File(p) => HeightMap::load(p, tessera_normalmap::Channel::Luma, false, limits).map_err(Error::from),
        TexSrc::Bytes(..) | TexSrc::SpecGloss(..) => {
            let img = decode_image(&src.name(), src, limits)?;
            HeightMap::from_image(&img, tessera_normalmap::Channel::Luma, false, Path::new(&src.name()))
                .map_err(Error::from)
        }
    }
}

/// Box-resamples a height map to `size × size` (for the normal-map resolution knob).
pub fn resample(h: &HeightMap, size: u32) -> HeightMap {
    if h.width() == size && h.height() == size {
        return h.clone();
    }
    let (w, hh) = (h.width() as f32, h.height() as f32);
    HeightMap::from_fn(size, size, |x, y| {
        // Average the source texels this target texel covers (at least one, bilinear when enlarging).
        let x0 = x as f32 * w / size as f32;
        let x1 = (x + 1) as f32 * w / size as f32;
        let y0 = y as f32 * hh / size as f32;
        let y1 = (y + 1) as f32 * hh / size as f32;
        if x1 - x0 <= 1.0 || y1 - y0 <= 1.0 {
            return h.sample_bilinear((x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32, true);
        }
        let mut sum = 0.0;
        let mut n = 0.0;
        for sy in y0.floor() as u32..(y1.ceil() as u32).min(h.height()) {
            for sx in x0.floor() as u32..(x1.ceil() as u32).min(h.width()) {
                sum += h.get(sx, sy);
                n += 1.0;
            }
        }
        sum / n
    })
}

/// The height texture's levels: level 0 as stored (borrowed, not copied) and, with `mips`, a
/// 2×2 box-filtered chain down to 1×1 (odd sizes take the last row or column once more), each
/// level's rows in parallel.
pub fn height_texture_levels(h: &HeightMap, mips: bool) -> (TextureFormat, Vec<Cow<'_, [u8]>>) {
    fn halve<T: Copy + Into<u32> + Send + Sync>(
        prev: &[T],
        lw: u32,
        lh: u32,
        from: impl Fn(u32) -> T + Sync,
    ) -> Vec<T> {
        use rayon::prelude::*;
        let (nw, nh) = ((lw / 2).max(1), (lh / 2).max(1));
        let at = |x: u32, y: u32| prev[(y.min(lh - 1) * lw + x.min(lw - 1)) as usize].into();
        (0..nw as usize * nh as usize)
            .into_par_iter()
            .map(|i| {
                let (x, y) = ((i % nw as usize) as u32, (i / nw as usize) as u32);
                let s = at(2 * x, 2 * y) + at(2 * x + 1, 2 * y) + at(2 * x, 2 * y + 1) + at(2 * x + 1, 2 * y + 1);
                from((s + 2) / 4)
            })
            .collect()
    }
    fn chain<T: Copy + Into<u32> + Send + Sync + bytemuck::Pod>(
        w: u32,
        hh: u32,
        base: &[T],
        mips: bool,
        from: impl Fn(u32) -> T + Sync,
    ) -> Vec<Cow<'_, [u8]>> {
        let mut levels = vec![Cow::Borrowed(bytemuck::cast_slice(base))];
        let (mut lw, mut lh, mut prev) = (w, hh, Cow::Borrowed(base));
        while mips && (lw > 1 || lh > 1) {
            let next = halve(&prev, lw, lh, &from);
            levels.push(Cow::Owned(bytemuck::cast_slice(&next).to_vec()));
            (lw, lh, prev) = ((lw / 2).max(1), (lh / 2).max(1), Cow::Owned(next));
        }
        levels
    }
    let (w, hh) = (h.width(), h.height());
    match h.samples() {
        HeightSamples::U8(v) => (TextureFormat::R8Unorm, chain(w, hh, v, mips, |s| s as u8)),
        HeightSamples::U16(v) => (TextureFormat::R16Unorm, chain(w, hh, v, mips, |s| s as u16)),
    }
}

/// An image's texels written into `out` as RGBA8 (alpha 255 where it has none), rows in
/// parallel; formats other than 8-bit grey, RGB and RGBA go through `image`'s conversion.
fn rgba8_into(img: &image::DynamicImage, out: &mut [[u8; 4]]) {
    use image::DynamicImage as D;
    use rayon::prelude::*;
    let w = img.width() as usize;
    fn rows<const N: usize>(src: &[u8], w: usize, out: &mut [[u8; 4]], f: impl Fn(&[u8]) -> [u8; 4] + Sync) {
        out.par_chunks_mut(w)
            .zip(src.par_chunks(w * N))
            .for_each(|(o, i)| o.iter_mut().zip(i.chunks_exact(N)).for_each(|(o, p)| *o = f(p)));
    }
    match img {
        D::ImageRgba8(b) => rows::<4>(b.as_raw(), w, out, |p| [p[0], p[1], p[2], p[3]]),
        D::ImageRgb8(b) => rows::<3>(b.as_raw(), w, out, |p| [p[0], p[1], p[2], 255]),
        D::ImageLuma8(b) => rows::<1>(b.as_raw(), w, out, |p| [p[0], p[0], p[0], 255]),
        D::ImageLumaA8(b) => rows::<2>(b.as_raw(), w, out, |p| [p[0], p[0], p[0], p[1]]),
        other => out.copy_from_slice(bytemuck::cast_slice(other.to_rgba8().as_raw())),
    }
}

/// A staging level's bytes as texels of `T` (the staging memory is aligned for every format).
fn texels_mut<'a, T: bytemuck::Pod>(name: &str, level: &'a mut [u8]) -> Result<&'a mut [T]> {
    bytemuck::try_cast_slice_mut(level).map_err(|e| {
        Error::Vk(tessera_vk::Error::Invalid {
            what: format!("texture {name:?}'s staging memory"),
            why: format!("{e:?}"),
        })
    })
}

/// Every level of a staged texture as texels of `T`.
pub(super) fn levels_mut<'a, T: bytemuck::Pod>(name: &str, levels: &'a mut [&mut [u8]]) -> Result<Vec<&'a mut [T]>> {
    levels.iter_mut().map(|l| texels_mut(name, l)).collect()
}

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

/// Height maps loaded once per source for the whole preparation, each within the budget's
/// image limits.
pub struct HeightCache {
    maps: HashMap<TexSrc, Arc<HeightMap>>,
    limits: Limits,
}

impl HeightCache {
    pub fn new(limits: Limits) -> Self {
        HeightCache {
            maps: HashMap::new(),
            limits,
        }
    }

    /// Makes the height map of `src` from an image decoded already (an albedo that is also the
    /// height map), so the file is not decoded twice.
    pub fn prime(&mut self, src: &TexSrc, img: &image::DynamicImage) -> Result<()> {
        if !self.maps.contains_key(src) {
            let h = HeightMap::from_image(img, tessera_normalmap::Channel::Luma, false, Path::new(&src.name()))?;
            self.maps.insert(src.clone(), Arc::new(h));
        }
        Ok(())
    }

    /// The image limits every texture of this preparation is held to.
    pub fn limits(&self) -> Limits {
        self.limits
    }
}

/// The height map of `src`, loaded on first use.
pub fn cached_height(cache: &mut HeightCache, src: &TexSrc) -> Result<Arc<HeightMap>> {
    if let Some(h) = cache.maps.get(src) {
        return Ok(h.clone());
    }
    let h = Arc::new(load_height(src, cache.limits)?);
    cache.maps.insert(src.clone(), h.clone());
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn height_mips_box_filter_down_to_one_texel() {
        let h = HeightMap::from_u8(4, 2, vec![0, 4, 8, 12, 4, 8, 12, 16]).unwrap();
        let (fmt, levels) = height_texture_levels(&h, true);
        assert_eq!(fmt, TextureFormat::R8Unorm);
        assert_eq!(levels.len(), 3, "4×2, 2×1, 1×1");
        assert_eq!(&levels[1][..], &[4, 12]);
        assert_eq!(&levels[2][..], &[8]);
        let (_, one) = height_texture_levels(&h, false);
        assert_eq!(one.len(), 1);
        // 16-bit stays 16-bit, two bytes a texel at every level.
        let h16 = HeightMap::from_u16(3, 3, vec![0, 100, 200, 300, 400, 500, 600, 700, 65535]).unwrap();
        let (fmt, levels) = height_texture_levels(&h16, true);
        assert_eq!(fmt, TextureFormat::R16Unorm);
        assert_eq!(levels.iter().map(|l| l.len()).collect::<Vec<_>>(), vec![18, 2]);
    }
}
