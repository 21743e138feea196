use std::path::Path;

use image::{DynamicImage, ImageReader};

use crate::error::{Error, Result};

/// Which part of a colour image becomes height.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// Relative luminance `Y = 0.2126 R + 0.7152 G + 0.0722 B` (Rec. 709) of the **linearised**
    /// (sRGB-decoded) values. A grey image is taken as a height map already: its value is used as is.
    Luma,
    R,
    G,
    B,
    A,
}

impl std::str::FromStr for Channel {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Ok(match s.to_ascii_lowercase().as_str() {
            "luma" | "luminance" => Channel::Luma,
            "r" | "red" => Channel::R,
            "g" | "green" => Channel::G,
            "b" | "blue" => Channel::B,
            "a" | "alpha" => Channel::A,
            _ => return Err(Error::UnknownChannel(s.into())),
        })
    }
}

/// Input limits, checked from the header before an image is decoded.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Largest accepted width and height.
    pub max_dimension: u32,
    /// Largest accepted width × height: the decoded size a small compressed file can ask for
    /// (a 294 KB PNG decodes to 16384², 1 GiB of RGBA8 before any derived map).
    pub max_texels: u64,
}

impl Default for Limits {
    /// 16384 a side, and 8192² = 67,108,864 texels.
    fn default() -> Self {
        Limits {
            max_dimension: 16384,
            max_texels: 1 << 26,
        }
    }
}

/// Height samples at the precision of their source.
#[derive(Debug, Clone, PartialEq)]
pub enum HeightSamples {
    U8(Vec<u8>),
    U16(Vec<u16>),
}

/// A height map: row 0 is the top of the image, values normalised to `[0, 1]` on read.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightMap {
    width: u32,
    height: u32,
    samples: HeightSamples,
}

/// A decoded image with the path it came from, for error messages.
pub struct LoadedImage {
    pub image: DynamicImage,
}

impl LoadedImage {
    /// Decodes `path`, refusing images over `limits` before decoding them.
    pub fn open(path: &Path, limits: Limits) -> Result<Self> {
        let io = |source| Error::Io {
            path: path.to_path_buf(),
            source,
        };
        let decode = |e: image::ImageError| match e {
            image::ImageError::IoError(source) => Error::Io {
                path: path.to_path_buf(),
                source,
            },
            image::ImageError::Unsupported(u) => Error::UnsupportedFormat {
                path: path.to_path_buf(),
                format: u.to_string(),
            },
            other => Error::Decode {
                path: path.to_path_buf(),
                msg: other.to_string(),
            },
        };
        let bytes = std::fs::read(path).map_err(io)?;
        if tessera_png::is_png(&bytes) {
            let png = |e: tessera_png::Error| match e {
                tessera_png::Error::Io(source) => Error::Io {
                    path: path.to_path_buf(),
                    source,
                },
                other => Error::Decode {
                    path: path.to_path_buf(),
                    msg: other.to_string(),
                },
            };
            let (w, h) = tessera_png::dimensions(&bytes).map_err(png)?;
            check_size(path, w, h, limits)?;
            let image = tessera_png::decode(&bytes).map_err(png)?;
            return Ok(LoadedImage { image });
        }
        let reader = || {
            ImageReader::new(std::io::Cursor::new(&bytes))
                .with_guessed_format()
                .map_err(io)
        };
        if reader()?.format().is_none() {
            return Err(Error::Decode {
                path: path.to_path_buf(),
                msg: "unknown file type".into(),
            });
        }
        let (w, h) = reader()?.into_dimensions().map_err(decode)?;
        check_size(path, w, h, limits)?;
        let mut r = reader()?;
        r.no_limits();
        let image = r.decode().map_err(decode)?;
        Ok(LoadedImage { image })
    }
}

fn check_size(path: &Path, width: u32, height: u32, limits: Limits) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::Empty {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    if width > limits.max_dimension || height > limits.max_dimension {
        return Err(Error::TooLarge {
            path: path.to_path_buf(),
            width,
            height,
            limit: limits.max_dimension,
        });
    }
    let texels = width as u64 * height as u64;
    if texels > limits.max_texels {
        return Err(Error::TooManyTexels {
            path: path.to_path_buf(),
            width,
            height,
            texels,
            limit: limits.max_texels,
        });
    }
    Ok(())
}

/// sRGB transfer function, decode direction.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// sRGB transfer function, encode direction (clamped to 0..=1 first).
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

fn quantize16(v: f32) -> u16 {
    (v.clamp(0.0, 1.0) * 65535.0 + 0.5) as u16
}

impl HeightMap {
    pub fn from_u8(width: u32, height: u32, data: Vec<u8>) -> Result<Self> {
        Self::check(width, height, data.len())?;
        Ok(HeightMap {
            width,
            height,
            samples: HeightSamples::U8(data),
        })
    }

    pub fn from_u16(width: u32, height: u32, data: Vec<u16>) -> Result<Self> {
        Self::check(width, height, data.len())?;
        Ok(HeightMap {
            width,
            height,
            samples: HeightSamples::U16(data),
        })
    }

    /// A 16-bit map from a function of `(col, row)` returning heights in `[0, 1]` (clamped).
    pub fn from_fn(width: u32, height: u32, f: impl Fn(u32, u32) -> f32) -> Self {
        let mut data = Vec::with_capacity(width as usize * height as usize);
        for row in 0..height {
            for col in 0..width {
                data.push(quantize16(f(col, row)));
            }
        }
        HeightMap {
            width,
            height,
            samples: HeightSamples::U16(data),
        }
    }

    fn check(width: u32, height: u32, len: usize) -> Result<()> {
        if width == 0 || height == 0 {
            return Err(Error::EmptyMap {
                what: "height map",
                width,
                height,
            });
        }
        if len != width as usize * height as usize {
            return Err(Error::SizeMismatch {
                width,
                height,
                got: len,
            });
        }
        Ok(())
    }

    pub fn width(&self) -> u32 {
        self.width
    }
    pub fn height(&self) -> u32 {
        self.height
    }
    pub fn samples(&self) -> &HeightSamples {
        &self.samples
    }
    /// 8 or 16.
    pub fn bits(&self) -> u8 {
        match self.samples {
            HeightSamples::U8(_) => 8,
            HeightSamples::U16(_) => 16,
        }
    }

    /// Height at `(col, row)` in `[0, 1]`.
    pub fn get(&self, col: u32, row: u32) -> f32 {
        let i = row as usize * self.width as usize + col as usize;
        match &self.samples {
            HeightSamples::U8(v) => v[i] as f32 / 255.0,
            HeightSamples::U16(v) => v[i] as f32 / 65535.0,
        }
    }

    /// Bilinear sample at texture coordinates `(u, v)` (glTF: v down), texel centres at
    /// `(i + 0.5) / size`, matching a GPU's linear filter with the given wrapping.
    pub fn sample_bilinear(&self, u: f32, v: f32, wrap: bool) -> f32 {
        let (w, h) = (self.width as i64, self.height as i64);
        let x = u * w as f32 - 0.5;
        let y = v * h as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let idx = |i: i64, n: i64| -> u32 {
            if wrap {
                i.rem_euclid(n) as u32
            } else {
                i.clamp(0, n - 1) as u32
            }
        };
        let (x0, y0) = (x0 as i64, y0 as i64);
        let s = |dx: i64, dy: i64| self.get(idx(x0 + dx, w), idx(y0 + dy, h));
        let top = s(0, 0) * (1.0 - fx) + s(1, 0) * fx;
        let bottom = s(0, 1) * (1.0 - fx) + s(1, 1) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    /// The same heights at another bit depth (8 → 16 multiplies by 257, so 255 ↦ 65535).
    pub fn to_bits(&self, bits: u8) -> HeightMap {
        let samples = match (&self.samples, bits) {
            (HeightSamples::U8(v), 16) => HeightSamples::U16(v.iter().map(|&x| x as u16 * 257).collect()),
            (HeightSamples::U16(v), 8) => {
                HeightSamples::U8(v.iter().map(|&x| ((x as u32 * 255 + 32767) / 65535) as u8).collect())
            }
            (s, _) => s.clone(),
        };
        HeightMap {
            width: self.width,
            height: self.height,
            samples,
        }
    }

    /// As a grey image, for writing.
    pub fn to_image(&self) -> DynamicImage {
        match &self.samples {
            HeightSamples::U8(v) => {
                DynamicImage::ImageLuma8(image::GrayImage::from_raw(self.width, self.height, v.clone()).expect("sized"))
            }
            HeightSamples::U16(v) => DynamicImage::ImageLuma16(
                image::ImageBuffer::from_raw(self.width, self.height, v.clone()).expect("sized"),
            ),
        }
    }

    /// Heights from an image. 16-bit sources stay 16-bit; luma of a colour image is computed in
    /// floating point and kept at 16 bits.
    pub fn from_image(img: &DynamicImage, channel: Channel, invert: bool, path: &Path) -> Result<Self> {
        use DynamicImage as D;
        let (w, h) = (img.width(), img.height());
        check_size(
            path,
            w,
            h,
            Limits {
                max_dimension: u32::MAX,
                max_texels: u64::MAX,
            },
        )?;
        let sixteen = matches!(
            img,
            D::ImageLuma16(_) | D::ImageLumaA16(_) | D::ImageRgb16(_) | D::ImageRgba16(_)
        );
        let grey = matches!(
            img,
            D::ImageLuma8(_) | D::ImageLumaA8(_) | D::ImageLuma16(_) | D::ImageLumaA16(_)
        );
        check_channels(img, channel, path)?;
        let pick = |c: usize| pick_channel(img, c, sixteen, invert);
        match channel {
            Channel::R => pick(0),
            Channel::G => pick(1),
            Channel::B => pick(2),
            Channel::A => pick(3),
            Channel::Luma if grey => pick(0),
            Channel::Luma => HeightMap::from_u16(w, h, luma(img, sixteen, invert)),
        }
    }

    /// Loads an image file and converts it to heights.
    pub fn load(path: &Path, channel: Channel, invert: bool, limits: Limits) -> Result<Self> {
        Self::from_loaded(LoadedImage::open(path, limits)?.image, channel, invert, path)
    }

    /// Heights from a decoded image, taking it: a grey image's buffer becomes the map.
    pub fn from_loaded(img: DynamicImage, channel: Channel, invert: bool, path: &Path) -> Result<Self> {
        // A grey image is a height map already: its buffer is taken as is, not copied.
        let (w, h) = (img.width(), img.height());
        let grey_pick = channel != Channel::A;
        match img {
            DynamicImage::ImageLuma8(b) if grey_pick => {
                let mut v = b.into_raw();
                if invert {
                    v.iter_mut().for_each(|x| *x = u8::MAX - *x);
                }
                HeightMap::from_u8(w, h, v)
            }
            DynamicImage::ImageLuma16(b) if grey_pick => {
                let mut v = b.into_raw();
                if invert {
                    v.iter_mut().for_each(|x| *x = u16::MAX - *x);
                }
                HeightMap::from_u16(w, h, v)
            }
            img => Self::from_image(&img, channel, invert, path),
        }
    }
}

/// Refuses pixel formats heights are not read from, and `--channel a` without alpha.
fn check_channels(img: &DynamicImage, channel: Channel, path: &Path) -> Result<()> {
    use DynamicImage as D;
    let has_alpha = img.color().has_alpha();
    if !matches!(
        img,
        D::ImageLuma8(_)
            | D::ImageLumaA8(_)
            | D::ImageRgb8(_)
            | D::ImageRgba8(_)
            | D::ImageLuma16(_)
            | D::ImageLumaA16(_)
            | D::ImageRgb16(_)
            | D::ImageRgba16(_)
    ) {
        return Err(Error::UnsupportedFormat {
            path: path.to_path_buf(),
            format: format!("{:?}", img.color()),
        });
    }
    if channel == Channel::A && !has_alpha {
        return Err(Error::UnsupportedFormat {
            path: path.to_path_buf(),
            format: format!("{:?} has no alpha channel for --channel a", img.color()),
        });
    }
    Ok(())
}

/// One channel as heights, keeping the source's exact integer values. A grey image's R, G and
/// B are its grey; nothing is expanded to RGBA first.
fn pick_channel(img: &DynamicImage, c: usize, sixteen: bool, invert: bool) -> Result<HeightMap> {
    let (w, h) = (img.width(), img.height());
    let channels = img.color().channel_count() as usize;
    // Grey(+alpha): R, G, B read the grey; A the alpha.
    let c = if channels <= 2 { usize::from(c == 3) } else { c };
    fn every<T: Copy>(v: &[T], first: usize, step: usize) -> Vec<T> {
        v.iter().skip(first).step_by(step).copied().collect()
    }
    if sixteen {
        let raw: &[u16] = match img {
            DynamicImage::ImageLuma16(b) => b.as_raw(),
            DynamicImage::ImageLumaA16(b) => b.as_raw(),
            DynamicImage::ImageRgb16(b) => b.as_raw(),
            DynamicImage::ImageRgba16(b) => b.as_raw(),
            _ => unreachable!("sixteen is set for 16-bit images only"),
        };
        let mut v = every(raw, c, channels);
        if invert {
            v.iter_mut().for_each(|x| *x = u16::MAX - *x);
        }
        HeightMap::from_u16(w, h, v)
    } else {
        // 8-bit grey, grey+alpha, RGB or RGBA (check_channels refused the rest).
        let raw = img.as_bytes();
        let mut v = every(raw, c, channels);
        if invert {
            v.iter_mut().for_each(|x| *x = u8::MAX - *x);
        }
        HeightMap::from_u8(w, h, v)
    }
}

/// Rec. 709 luma of the linearised colour, quantised to 16 bits: a table per sample value
/// (256 or 65,536 entries) instead of a `powf` per channel, rows in parallel, read straight from
/// the image's own buffer.
fn luma(img: &DynamicImage, sixteen: bool, invert: bool) -> Vec<u16> {
    use rayon::prelude::*;
    fn go<T: Copy + Into<usize> + Sync>(raw: &[T], channels: usize, lut: &[f32], invert: bool) -> Vec<u16> {
        let mut out = vec![0u16; raw.len() / channels];
        out.par_chunks_mut(1 << 14)
            .zip(raw.par_chunks(channels << 14))
            .for_each(|(o, px)| {
                for (o, p) in o.iter_mut().zip(px.chunks_exact(channels)) {
                    let [r, g, b] = [p[0], p[1], p[2]].map(|c| lut[c.into()]);
                    let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
                    *o = quantize16(if invert { 1.0 - y } else { y });
                }
            });
        out
    }
    let channels = img.color().channel_count() as usize;
    if sixteen {
        let lut: Vec<f32> = (0..=u16::MAX).map(|i| srgb_to_linear(i as f32 / 65535.0)).collect();
        let raw: &[u16] = match img {
            DynamicImage::ImageRgb16(b) => b.as_raw(),
            DynamicImage::ImageRgba16(b) => b.as_raw(),
            _ => unreachable!("luma of grey takes the grey"),
        };
        go(raw, channels, &lut, invert)
    } else {
        let lut: Vec<f32> = (0..256).map(|i| srgb_to_linear(i as f32 / 255.0)).collect();
        go(img.as_bytes(), channels, &lut, invert)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trip() {
        for i in 0..=255 {
            let c = i as f32 / 255.0;
            assert!((linear_to_srgb(srgb_to_linear(c)) - c).abs() < 1e-5);
        }
    }

    #[test]
    fn luma_uses_linearised_rec709() {
        let img = DynamicImage::ImageRgb8(
            image::RgbImage::from_raw(3, 1, vec![255, 0, 0, 0, 255, 0, 128, 128, 128]).unwrap(),
        );
        let h = HeightMap::from_image(&img, Channel::Luma, false, Path::new("x.png")).unwrap();
        assert!((h.get(0, 0) - 0.2126).abs() < 1e-4);
        assert!((h.get(1, 0) - 0.7152).abs() < 1e-4);
        assert!((h.get(2, 0) - srgb_to_linear(128.0 / 255.0)).abs() < 1e-4);
        let inv = HeightMap::from_image(&img, Channel::Luma, true, Path::new("x.png")).unwrap();
        assert!((inv.get(0, 0) - (1.0 - 0.2126)).abs() < 1e-4);
    }

    #[test]
    fn sixteen_bit_sources_keep_precision() {
        let img = DynamicImage::ImageLuma16(image::ImageBuffer::from_raw(2, 1, vec![1u16, 65534]).unwrap());
        let h = HeightMap::from_image(&img, Channel::Luma, false, Path::new("x.png")).unwrap();
        assert_eq!(h.samples(), &HeightSamples::U16(vec![1, 65534]));
        let r = HeightMap::from_image(&img, Channel::R, true, Path::new("x.png")).unwrap();
        assert_eq!(r.samples(), &HeightSamples::U16(vec![65534, 1]));
    }

    #[test]
    fn alpha_pick_needs_alpha() {
        let img = DynamicImage::ImageRgb8(image::RgbImage::new(1, 1));
        assert!(matches!(
            HeightMap::from_image(&img, Channel::A, false, Path::new("x.png")),
            Err(Error::UnsupportedFormat { .. })
        ));
    }

    #[test]
    fn bit_depth_conversion_is_exact_at_ends() {
        let h = HeightMap::from_u8(3, 1, vec![0, 128, 255]).unwrap();
        let h16 = h.to_bits(16);
        assert_eq!(h16.samples(), &HeightSamples::U16(vec![0, 128 * 257, 65535]));
        assert_eq!(h16.to_bits(8), h);
    }

    #[test]
    fn bilinear_matches_texel_centres() {
        let h = HeightMap::from_u8(2, 1, vec![0, 255]).unwrap();
        assert!((h.sample_bilinear(0.25, 0.5, false) - 0.0).abs() < 1e-6);
        assert!((h.sample_bilinear(0.5, 0.5, false) - 0.5).abs() < 1e-6);
        assert!((h.sample_bilinear(0.0, 0.5, true) - 0.5).abs() < 1e-6);
        assert!((h.sample_bilinear(0.0, 0.5, false) - 0.0).abs() < 1e-6);
    }
}
