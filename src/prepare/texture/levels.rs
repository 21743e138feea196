//! Stage 4, levels: a texture's mip levels, built in the staging memory it is uploaded from
//! (height maps' box chains, RGBA8 texels from any decoded image, staging bytes as texels).

use std::borrow::Cow;

use tessera_normalmap::{HeightMap, HeightSamples};
use tessera_vk::TextureFormat;

use crate::{Error, Result};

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
pub(super) fn rgba8_into(img: &image::DynamicImage, out: &mut [[u8; 4]]) {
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
pub(crate) fn levels_mut<'a, T: bytemuck::Pod>(name: &str, levels: &'a mut [&mut [u8]]) -> Result<Vec<&'a mut [T]>> {
    levels.iter_mut().map(|l| texels_mut(name, l)).collect()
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
