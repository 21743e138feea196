//! PNG in and out at the machine's speed: decode and encode with the `png` crate directly (its
//! inflate and its fastest deflate are `fdeflate`), into and out of `image` buffers with one copy
//! at most, and a choice of compression (`fast`, the default, or `best`).
//!
//! Why not `image`'s own PNG path: it reads the file twice to learn the size, and its generic
//! conversions expand a grey 16-bit height map to RGBA16 before anything picks a channel. Here
//! the header is read once from bytes already in memory, so a caller can refuse an oversized
//! image before a byte of it is inflated.
#![forbid(unsafe_code)]

use image::DynamicImage;
use rayon::prelude::*;

/// What can go wrong reading or writing a PNG.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The bytes are not a valid PNG; the text is the decoder's.
    #[error("{0}")]
    Decode(String),
    /// The stream ended early or could not be read (a truncated file).
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("PNG with {0} is not supported; use 8- or 16-bit grey, grey+alpha, RGB or RGBA")]
    Unsupported(String),
    #[error("cannot encode PNG: {0}")]
    Encode(String),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// How hard the encoder works. Both are lossless: the pixels read back are the pixels written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// `fdeflate`'s one-pass compressor with the Paeth filter: 0.4–0.6 GB/s of raw pixels on one
    /// core; files about 1.5× those of `Best` for normal maps (docs/measurements.md).
    #[default]
    Fast,
    /// zlib level 9 (`miniz_oxide`) with the Up filter, the smallest of the filters measured on
    /// normal maps; about 60× slower than `Fast`.
    Best,
}

impl std::str::FromStr for Compression {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "fast" => Ok(Compression::Fast),
            "best" => Ok(Compression::Best),
            other => Err(format!("--compression {other:?}: use fast or best")),
        }
    }
}

/// The eight-byte PNG signature.
pub fn is_png(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a])
}

fn dec(e: png::DecodingError) -> Error {
    match e {
        png::DecodingError::IoError(io) => Error::Io(io),
        other => Error::Decode(other.to_string()),
    }
}

/// Width and height from the header alone, before anything is inflated.
pub fn dimensions(bytes: &[u8]) -> Result<(u32, u32)> {
    let reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .map_err(dec)?;
    let info = reader.info();
    Ok((info.width, info.height))
}

/// Decodes a whole PNG into the matching `image` buffer: palettes and sub-byte greys expand to
/// 8 bits, `tRNS` to alpha, 16-bit samples stay 16-bit (in native order).
pub fn decode(bytes: &[u8]) -> Result<DynamicImage> {
    let mut d = png::Decoder::new(std::io::Cursor::new(bytes));
    d.set_transformations(png::Transformations::EXPAND);
    let mut reader = d.read_info().map_err(dec)?;
    let (color, depth) = reader.output_color_type();
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| Error::Decode("image too large for this machine's address space".into()))?;
    let mut buf = vec![0u8; size];
    let info = reader.next_frame(&mut buf).map_err(dec)?;
    buf.truncate(info.buffer_size());
    let (w, h) = (info.width, info.height);
    let bad = || Error::Decode("decoded size does not match the header".into());
    use png::{BitDepth as B, ColorType as C};
    Ok(match (color, depth) {
        (C::Grayscale, B::Eight) => DynamicImage::ImageLuma8(image::ImageBuffer::from_raw(w, h, buf).ok_or_else(bad)?),
        (C::GrayscaleAlpha, B::Eight) => {
            DynamicImage::ImageLumaA8(image::ImageBuffer::from_raw(w, h, buf).ok_or_else(bad)?)
        }
        (C::Rgb, B::Eight) => DynamicImage::ImageRgb8(image::ImageBuffer::from_raw(w, h, buf).ok_or_else(bad)?),
        (C::Rgba, B::Eight) => DynamicImage::ImageRgba8(image::ImageBuffer::from_raw(w, h, buf).ok_or_else(bad)?),
        (C::Grayscale, B::Sixteen) => {
            DynamicImage::ImageLuma16(image::ImageBuffer::from_raw(w, h, be16(&buf)).ok_or_else(bad)?)
        }
        (C::GrayscaleAlpha, B::Sixteen) => {
            DynamicImage::ImageLumaA16(image::ImageBuffer::from_raw(w, h, be16(&buf)).ok_or_else(bad)?)
        }
        (C::Rgb, B::Sixteen) => {
            DynamicImage::ImageRgb16(image::ImageBuffer::from_raw(w, h, be16(&buf)).ok_or_else(bad)?)
        }
        (C::Rgba, B::Sixteen) => {
            DynamicImage::ImageRgba16(image::ImageBuffer::from_raw(w, h, be16(&buf)).ok_or_else(bad)?)
        }
        (c, d) => return Err(Error::Unsupported(format!("{c:?} at {d:?} bits"))),
    })
}

/// Big-endian sample bytes to native `u16`, in parallel.
fn be16(bytes: &[u8]) -> Vec<u16> {
    let mut out = vec![0u16; bytes.len() / 2];
    out.par_chunks_mut(1 << 16)
        .zip(bytes.par_chunks(2 << 16))
        .for_each(|(o, b)| {
            for (o, b) in o.iter_mut().zip(b.chunks_exact(2)) {
                *o = u16::from_be_bytes([b[0], b[1]]);
            }
        });
    out
}

/// Native `u16` samples to big-endian bytes, in parallel.
fn to_be16(samples: &[u16]) -> Vec<u8> {
    let mut out = vec![0u8; samples.len() * 2];
    out.par_chunks_mut(2 << 16)
        .zip(samples.par_chunks(1 << 16))
        .for_each(|(o, s)| {
            for (o, s) in o.chunks_exact_mut(2).zip(s) {
                o.copy_from_slice(&s.to_be_bytes());
            }
        });
    out
}

/// The PNG colour type, bit depth and big-endian sample bytes of an image.
fn layout(img: &DynamicImage) -> Result<(png::ColorType, png::BitDepth, std::borrow::Cow<'_, [u8]>)> {
    use png::{BitDepth as B, ColorType as C};
    use std::borrow::Cow::{Borrowed, Owned};
    Ok(match img {
        DynamicImage::ImageLuma8(b) => (C::Grayscale, B::Eight, Borrowed(b.as_raw().as_slice())),
        DynamicImage::ImageLumaA8(b) => (C::GrayscaleAlpha, B::Eight, Borrowed(b.as_raw().as_slice())),
        DynamicImage::ImageRgb8(b) => (C::Rgb, B::Eight, Borrowed(b.as_raw().as_slice())),
        DynamicImage::ImageRgba8(b) => (C::Rgba, B::Eight, Borrowed(b.as_raw().as_slice())),
        DynamicImage::ImageLuma16(b) => (C::Grayscale, B::Sixteen, Owned(to_be16(b.as_raw()))),
        DynamicImage::ImageLumaA16(b) => (C::GrayscaleAlpha, B::Sixteen, Owned(to_be16(b.as_raw()))),
        DynamicImage::ImageRgb16(b) => (C::Rgb, B::Sixteen, Owned(to_be16(b.as_raw()))),
        DynamicImage::ImageRgba16(b) => (C::Rgba, B::Sixteen, Owned(to_be16(b.as_raw()))),
        other => return Err(Error::Unsupported(format!("{:?}", other.color()))),
    })
}

/// Encodes an 8- or 16-bit grey, grey+alpha, RGB or RGBA image as PNG in memory.
pub fn encode(img: &DynamicImage, compression: Compression) -> Result<Vec<u8>> {
    let (color, depth, data) = layout(img)?;
    let enc = |e: png::EncodingError| Error::Encode(e.to_string());
    let mut out = Vec::with_capacity(data.len() / 4);
    let mut e = png::Encoder::new(&mut out, img.width(), img.height());
    e.set_color(color);
    e.set_depth(depth);
    match compression {
        Compression::Fast => {
            e.set_compression(png::Compression::Fast);
            e.set_filter(png::Filter::Paeth);
        }
        Compression::Best => {
            e.set_compression(png::Compression::High);
            e.set_filter(png::Filter::Up);
        }
    }
    let mut w = e.write_header().map_err(enc)?;
    w.write_image_data(&data).map_err(enc)?;
    w.finish().map_err(enc)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn images(w: u32, h: u32, seed: u32) -> Vec<DynamicImage> {
        let v8 = |n: u32| -> Vec<u8> { (0..n).map(|i| (i.wrapping_mul(2_654_435_761) ^ seed) as u8).collect() };
        let v16 = |n: u32| -> Vec<u16> { (0..n).map(|i| (i.wrapping_mul(2_654_435_761) ^ seed) as u16).collect() };
        let n = w * h;
        vec![
            DynamicImage::ImageLuma8(image::ImageBuffer::from_raw(w, h, v8(n)).unwrap()),
            DynamicImage::ImageLumaA8(image::ImageBuffer::from_raw(w, h, v8(2 * n)).unwrap()),
            DynamicImage::ImageRgb8(image::ImageBuffer::from_raw(w, h, v8(3 * n)).unwrap()),
            DynamicImage::ImageRgba8(image::ImageBuffer::from_raw(w, h, v8(4 * n)).unwrap()),
            DynamicImage::ImageLuma16(image::ImageBuffer::from_raw(w, h, v16(n)).unwrap()),
            DynamicImage::ImageLumaA16(image::ImageBuffer::from_raw(w, h, v16(2 * n)).unwrap()),
            DynamicImage::ImageRgb16(image::ImageBuffer::from_raw(w, h, v16(3 * n)).unwrap()),
            DynamicImage::ImageRgba16(image::ImageBuffer::from_raw(w, h, v16(4 * n)).unwrap()),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Lossless both ways, at odd and even sizes, for every supported layout.
        #[test]
        fn round_trips_bit_for_bit(w in 1u32..70, h in 1u32..40, seed in any::<u32>()) {
            for img in images(w, h, seed) {
                for c in [Compression::Fast, Compression::Best] {
                    let bytes = encode(&img, c).unwrap();
                    prop_assert!(is_png(&bytes));
                    prop_assert_eq!(dimensions(&bytes).unwrap(), (w, h));
                    prop_assert_eq!(&decode(&bytes).unwrap(), &img);
                }
            }
        }
    }

    #[test]
    fn reads_what_the_image_crate_writes() {
        for img in images(33, 17, 7) {
            let mut buf = std::io::Cursor::new(Vec::new());
            img.write_to(&mut buf, image::ImageFormat::Png).unwrap();
            assert_eq!(decode(buf.get_ref()).unwrap(), img);
            let ours = encode(&img, Compression::Fast).unwrap();
            assert_eq!(image::load_from_memory(&ours).unwrap(), img);
        }
    }

    #[test]
    fn refuses_garbage_and_truncation() {
        assert!(matches!(decode(b"not a png"), Err(Error::Decode(_))));
        let img = &images(64, 64, 1)[2];
        let bytes = encode(img, Compression::Fast).unwrap();
        assert!(decode(&bytes[..bytes.len() / 2]).is_err());
        assert!(!is_png(b"\x89PNX"));
        assert!(matches!(
            encode(
                &DynamicImage::ImageRgb32F(image::Rgb32FImage::new(1, 1)),
                Compression::Fast
            ),
            Err(Error::Unsupported(_))
        ));
    }
}
