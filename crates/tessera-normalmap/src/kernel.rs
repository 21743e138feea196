//! Height → normal. Rows are processed in parallel chunks; each chunk owns two scratch rows of
//! derivatives, so there is no per-pixel heap work. Interior columns run a branch-free loop over
//! equal-length slices (which the compiler vectorises); only the border columns take the
//! wrap/clamp path.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::height::{HeightMap, HeightSamples};

/// Largest accepted strength. At this strength a full-range cliff still has a finite squared
/// gradient in `f32` (about 1e18, far below `f32::MAX`), so normalisation stays exact.
pub const MAX_STRENGTH: f32 = 1e9;

/// Derivative estimators. Each is scaled so a linear ramp gives its exact slope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// `(h[x+1] − h[x−1]) / 2`: the sharpest, most sensitive to noise.
    Central,
    /// 3×3 Sobel, smoothing weights 1-2-1, divided by 8.
    Sobel,
    /// 3×3 Scharr, smoothing weights 3-10-3, divided by 32: the most rotation-invariant 3×3.
    Scharr,
    /// 3×3 Prewitt, smoothing weights 1-1-1, divided by 6.
    Prewitt,
    /// 5×5 Sobel (derivative −1 −2 0 2 1 ⊗ smoothing 1 4 6 4 1, divided by 128), for
    /// large-scale detail.
    Sobel5,
}

impl Kernel {
    pub const ALL: [Kernel; 5] = [
        Kernel::Central,
        Kernel::Sobel,
        Kernel::Scharr,
        Kernel::Prewitt,
        Kernel::Sobel5,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Kernel::Central => "central",
            Kernel::Sobel => "sobel",
            Kernel::Scharr => "scharr",
            Kernel::Prewitt => "prewitt",
            Kernel::Sobel5 => "sobel5",
        }
    }

    fn radius(self) -> usize {
        if self == Kernel::Sobel5 {
            2
        } else {
            1
        }
    }
}

impl std::str::FromStr for Kernel {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Kernel::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| Error::UnknownKernel(s.into()))
    }
}

/// What happens beyond the image border.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Edge {
    /// The image tiles: the left neighbour of column 0 is the last column.
    Wrap,
    /// Border texels repeat.
    Clamp,
}

/// How to build a normal map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalOptions {
    pub kernel: Kernel,
    /// Strength along x and y. They differ only when a texel is not square on the surface.
    pub strength: [f32; 2],
    pub edge: Edge,
    /// DirectX convention: negate `n_y`.
    pub y_down: bool,
}

impl Default for NormalOptions {
    fn default() -> Self {
        NormalOptions {
            kernel: Kernel::Sobel,
            strength: [1.0, 1.0],
            edge: Edge::Wrap,
            y_down: false,
        }
    }
}

impl NormalOptions {
    /// Checks the options (strength finite and in `0..=MAX_STRENGTH`) without touching a map,
    /// so callers can refuse bad flags before decoding a large input.
    pub fn validate(&self) -> Result<()> {
        for s in self.strength {
            if !s.is_finite() || !(0.0..=MAX_STRENGTH).contains(&s) {
                return Err(Error::InvalidStrength(s));
            }
        }
        Ok(())
    }
}

trait Sample: Copy + Send + Sync {
    const SCALE: f32;
    fn f(self) -> f32;
}
impl Sample for u8 {
    const SCALE: f32 = 1.0 / 255.0;
    #[inline(always)]
    fn f(self) -> f32 {
        self as f32
    }
}
impl Sample for u16 {
    const SCALE: f32 = 1.0 / 65535.0;
    #[inline(always)]
    fn f(self) -> f32 {
        self as f32
    }
}

#[inline(always)]
fn index(i: isize, n: usize, edge: Edge) -> usize {
    match edge {
        Edge::Wrap => i.rem_euclid(n as isize) as usize,
        Edge::Clamp => i.clamp(0, n as isize - 1) as usize,
    }
}

/// Smoothing weights `[a, b, a]` of the 3×3 kernels and their normalisation `1 / (2(2a + b))`.
fn weights3(k: Kernel) -> (f32, f32, f32) {
    let (a, b) = match k {
        Kernel::Central => (0.0, 1.0),
        Kernel::Sobel => (1.0, 2.0),
        Kernel::Scharr => (3.0, 10.0),
        Kernel::Prewitt => (1.0, 1.0),
        Kernel::Sobel5 => unreachable!("5×5 has its own path"),
    };
    (a, b, 1.0 / (2.0 * (2.0 * a + b)))
}

const S5: [f32; 5] = [1.0, 4.0, 6.0, 4.0, 1.0];
const D5: [f32; 5] = [-1.0, -2.0, 0.0, 2.0, 1.0];

/// Derivatives of one row, in sample units per texel (`dy` with y up). `rows[k]` is the row at
/// offset `k − radius` from the current one, so `rows[0]` lies above.
fn derivative_row<T: Sample>(kernel: Kernel, rows: &[&[T]], edge: Edge, dx: &mut [f32], dy: &mut [f32]) {
    let w = dx.len();
    let r = kernel.radius();
    let col = |row: &[T], x: usize, o: isize| row[index(x as isize + o, w, edge)].f();
    // Border (and everything, for images narrower than the kernel): indexed with wrap/clamp.
    let border = |x: usize, dx: &mut [f32], dy: &mut [f32]| {
        if kernel == Kernel::Sobel5 {
            let (mut gx, mut gy) = (0.0, 0.0);
            for (i, row) in rows.iter().enumerate() {
                for j in 0..5 {
                    let v = col(row, x, j as isize - 2);
                    gx += S5[i] * D5[j] * v;
                    // Row 0 is highest in y, so its y-derivative weight is D5[4].
                    gy += S5[j] * D5[4 - i] * v;
                }
            }
            dx[x] = gx / 128.0;
            dy[x] = gy / 128.0;
        } else {
            let (a, b, n) = weights3(kernel);
            let (u, m, d) = (rows[0], rows[1], rows[2]);
            let ddx = |row: &[T]| col(row, x, 1) - col(row, x, -1);
            let ddy = |o: isize| col(u, x, o) - col(d, x, o);
            dx[x] = (a * ddx(u) + b * ddx(m) + a * ddx(d)) * n;
            dy[x] = (a * ddy(-1) + b * ddy(0) + a * ddy(1)) * n;
        }
    };
    if w <= 2 * r {
        for x in 0..w {
            border(x, dx, dy);
        }
        return;
    }
    for x in (0..r).chain(w - r..w) {
        border(x, dx, dy);
    }
    let n = w - 2 * r;
    let (odx, ody) = (&mut dx[r..r + n], &mut dy[r..r + n]);
    match kernel {
        Kernel::Central => {
            let (u, m, d) = (&rows[0][1..1 + n], rows[1], &rows[2][1..1 + n]);
            let (ml, mr) = (&m[..n], &m[2..2 + n]);
            for i in 0..n {
                odx[i] = (mr[i].f() - ml[i].f()) * 0.5;
                ody[i] = (u[i].f() - d[i].f()) * 0.5;
            }
        }
        Kernel::Sobel5 => {
            let s: [[&[T]; 5]; 5] = std::array::from_fn(|i| std::array::from_fn(|j| &rows[i][j..j + n]));
            for i in 0..n {
                let mut gx = 0.0;
                let mut gy = 0.0;
                for (ri, row) in s.iter().enumerate() {
                    let v: [f32; 5] = std::array::from_fn(|j| row[j][i].f());
                    let dxr = -v[0] - 2.0 * v[1] + 2.0 * v[3] + v[4];
                    let smr = v[0] + 4.0 * v[1] + 6.0 * v[2] + 4.0 * v[3] + v[4];
                    gx += S5[ri] * dxr;
                    gy += D5[4 - ri] * smr;
                }
                odx[i] = gx * (1.0 / 128.0);
                ody[i] = gy * (1.0 / 128.0);
            }
        }
        _ => {
            let (a, b, norm) = weights3(kernel);
            let (u, m, d) = (rows[0], rows[1], rows[2]);
            let (ul, uc, ur) = (&u[..n], &u[1..1 + n], &u[2..2 + n]);
            let (ml, mr) = (&m[..n], &m[2..2 + n]);
            let (dl, dc, dr) = (&d[..n], &d[1..1 + n], &d[2..2 + n]);
            for i in 0..n {
                let gx = a * (ur[i].f() - ul[i].f()) + b * (mr[i].f() - ml[i].f()) + a * (dr[i].f() - dl[i].f());
                let gy = a * (ul[i].f() - dl[i].f()) + b * (uc[i].f() - dc[i].f()) + a * (ur[i].f() - dr[i].f());
                odx[i] = gx * norm;
                ody[i] = gy * norm;
            }
        }
    }
}

/// Normal from a scaled gradient: `normalize(-gx, -gy, 1)`. Never NaN: the squared length is
/// at least 1 and finite for every accepted strength.
#[inline(always)]
fn normal(gx: f32, gy: f32) -> [f32; 3] {
    let inv = 1.0 / (gx * gx + gy * gy + 1.0).sqrt();
    [-gx * inv, -gy * inv, inv]
}

/// Runs the kernel over all rows. For each row it turns the derivatives into unit normals in
/// three planar scratch rows (a loop the compiler vectorises, sqrt and division included) and
/// hands them to `emit(nx, ny, nz, out_row)`.
#[allow(clippy::too_many_arguments)]
fn run<T: Sample, P: Send>(
    w: usize,
    h: usize,
    data: &[T],
    opts: &NormalOptions,
    k: [f32; 2],
    per_pixel: usize,
    out: &mut [P],
    emit: impl Fn(&[f32], &[f32], &[f32], &mut [P]) + Sync,
) {
    let r = opts.kernel.radius();
    let rows_per_task = (16384 / w).clamp(1, 64);
    out.par_chunks_mut(rows_per_task * w * per_pixel)
        .enumerate()
        .for_each(|(chunk, out_rows)| {
            let mut dx = vec![0.0f32; w];
            let mut dy = vec![0.0f32; w];
            let mut dz = vec![0.0f32; w];
            let first = chunk * rows_per_task;
            for (ri, out_row) in out_rows.chunks_mut(w * per_pixel).enumerate() {
                let y = first + ri;
                let mut rows: [&[T]; 5] = [&[]; 5];
                for (o, slot) in rows.iter_mut().enumerate().take(2 * r + 1) {
                    let ry = index(y as isize + o as isize - r as isize, h, opts.edge);
                    *slot = &data[ry * w..ry * w + w];
                }
                derivative_row(opts.kernel, &rows[..2 * r + 1], opts.edge, &mut dx, &mut dy);
                for ((x, y), z) in dx.iter_mut().zip(dy.iter_mut()).zip(dz.iter_mut()) {
                    [*x, *y, *z] = normal(*x * k[0], *y * k[1]);
                }
                emit(&dx, &dy, &dz, out_row);
            }
        });
}

fn dispatch<P: Send + Copy + Default>(
    h: &HeightMap,
    opts: &NormalOptions,
    per_pixel: usize,
    emit: impl Fn(&[f32], &[f32], &[f32], &mut [P]) + Sync,
) -> Result<Vec<P>> {
    let mut out = vec![P::default(); h.width() as usize * h.height() as usize * per_pixel];
    dispatch_into(h, opts, per_pixel, &mut out, emit)?;
    Ok(out)
}

/// [`dispatch`] into `out`, which must hold the map's texels × `per_pixel` values.
fn dispatch_into<P: Send + Copy>(
    h: &HeightMap,
    opts: &NormalOptions,
    per_pixel: usize,
    out: &mut [P],
    emit: impl Fn(&[f32], &[f32], &[f32], &mut [P]) + Sync,
) -> Result<()> {
    opts.validate()?;
    let (w, hh) = (h.width() as usize, h.height() as usize);
    if out.len() != w * hh * per_pixel {
        return Err(Error::OutputSize {
            given: out.len(),
            needed: w * hh * per_pixel,
            width: w as u32,
            height: hh as u32,
        });
    }
    let ysign = if opts.y_down { -1.0 } else { 1.0 };
    match h.samples() {
        HeightSamples::U8(d) => {
            let k = [opts.strength[0] * u8::SCALE, opts.strength[1] * u8::SCALE * ysign];
            run(w, hh, d, opts, k, per_pixel, out, emit);
        }
        HeightSamples::U16(d) => {
            let k = [opts.strength[0] * u16::SCALE, opts.strength[1] * u16::SCALE * ysign];
            run(w, hh, d, opts, k, per_pixel, out, emit);
        }
    }
    Ok(())
}

/// Unit normals, row-major, before any quantisation.
pub fn normal_map_f32(h: &HeightMap, opts: &NormalOptions) -> Result<Vec<[f32; 3]>> {
    dispatch(h, opts, 1, |nx, ny, nz, out: &mut [[f32; 3]]| {
        for (((o, &x), &y), &z) in out.iter_mut().zip(nx).zip(ny).zip(nz) {
            *o = [x, y, z];
        }
    })
}

/// Rounds `v ∈ [0, 2²²]` to the nearest integer (ties to even) in the low mantissa bits:
/// adding 1.5·2²³ leaves exactly the rounded integer there. Unlike `as` casts, which saturate
/// and test for NaN per lane, this compiles to one vector add, so the encoders vectorise.
#[inline(always)]
fn round_bits(v: f32) -> u32 {
    (v + 12_582_912.0).to_bits() & 0x003f_ffff
}

/// Encodes one unit normal as 8-bit `(n + 1) / 2`, rounded to nearest.
#[inline(always)]
pub fn encode_rgb8(n: [f32; 3]) -> [u8; 3] {
    n.map(|c| round_bits(c * 127.5 + 127.5) as u8)
}

/// Encodes one unit normal as 16-bit `(n + 1) / 2`, rounded to nearest.
#[inline(always)]
pub fn encode_rgb16(n: [f32; 3]) -> [u16; 3] {
    n.map(|c| round_bits(c * 32767.5 + 32767.5) as u16)
}

/// Decodes an 8-bit texel back to `[-1, 1]³` (not renormalised).
pub fn decode_rgb8(c: [u8; 3]) -> [f32; 3] {
    c.map(|v| v as f32 / 255.0 * 2.0 - 1.0)
}

/// Decodes a 16-bit texel back to `[-1, 1]³` (not renormalised).
pub fn decode_rgb16(c: [u16; 3]) -> [f32; 3] {
    c.map(|v| v as f32 / 65535.0 * 2.0 - 1.0)
}

/// Below this length a decoded texel is no normal: an encoded unit normal decodes to length
/// 1 ± 0.01 at 8 bits, while RGB (128, 128, 128), the "zero" texel of a map painted grey or
/// padded with mid-grey, decodes to (0.004, 0.004, 0.004), which renormalising would turn into
/// (0.58, 0.58, 0.58), a normal tilted 55° off the surface.
pub const MIN_TEXEL_LENGTH: f32 = 0.5;

/// Decodes `(n + 1) / 2` texels given in `[0, 1]` to unit normals: texels shorter than
/// [`MIN_TEXEL_LENGTH`] (or not finite) read as flat `(0, 0, 1)`, the rest are renormalised
/// (a map whose texels are not unit length shades like its normalised version). Returns the
/// normals and how many texels were read as flat.
pub fn decode_normal_texels(texels: impl IntoIterator<Item = [f32; 3]>) -> (Vec<[f32; 3]>, usize) {
    let mut flat = 0;
    let normals = texels
        .into_iter()
        .map(|t| {
            decode_normal_texel(t).unwrap_or_else(|| {
                flat += 1;
                [0.0, 0.0, 1.0]
            })
        })
        .collect();
    (normals, flat)
}

/// One texel of [`decode_normal_texels`]: its unit normal, or `None` where it is read as flat.
#[inline]
pub fn decode_normal_texel(t: [f32; 3]) -> Option<[f32; 3]> {
    let v = t.map(|c| c * 2.0 - 1.0);
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (l >= MIN_TEXEL_LENGTH && l.is_finite()).then(|| v.map(|c| c / l))
}

/// The normal map as interleaved 8-bit RGB.
pub fn normal_map_rgb8(h: &HeightMap, opts: &NormalOptions) -> Result<Vec<u8>> {
    dispatch(h, opts, 3, |nx, ny, nz, out: &mut [u8]| {
        for (((o, &x), &y), &z) in out.chunks_exact_mut(3).zip(nx).zip(ny).zip(nz) {
            o.copy_from_slice(&encode_rgb8([x, y, z]));
        }
    })
}

/// The normal map as interleaved 16-bit RGB.
pub fn normal_map_rgb16(h: &HeightMap, opts: &NormalOptions) -> Result<Vec<u16>> {
    dispatch(h, opts, 3, |nx, ny, nz, out: &mut [u16]| {
        for (((o, &x), &y), &z) in out.chunks_exact_mut(3).zip(nx).zip(ny).zip(nz) {
            o.copy_from_slice(&encode_rgb16([x, y, z]));
        }
    })
}

/// The normal map as RGBA8 texels (alpha 255), ready for an `R8G8B8A8_UNORM` texture.
pub fn normal_map_rgba8(h: &HeightMap, opts: &NormalOptions) -> Result<Vec<[u8; 4]>> {
    dispatch(h, opts, 1, emit_rgba8)
}

/// [`normal_map_rgba8`] into `out` (one texel per height sample), such as a mapped staging
/// buffer: no allocation of the map's size.
pub fn normal_map_rgba8_into(h: &HeightMap, opts: &NormalOptions, out: &mut [[u8; 4]]) -> Result<()> {
    dispatch_into(h, opts, 1, out, emit_rgba8)
}

fn emit_rgba8(nx: &[f32], ny: &[f32], nz: &[f32], out: &mut [[u8; 4]]) {
    for (((o, &x), &y), &z) in out.iter_mut().zip(nx).zip(ny).zip(nz) {
        let [r, g, b] = encode_rgb8([x, y, z]);
        *o = [r, g, b, 255];
    }
}

/// The normal map as RGBA16 texels (alpha 65535), ready for an `R16G16B16A16_UNORM` texture.
pub fn normal_map_rgba16(h: &HeightMap, opts: &NormalOptions) -> Result<Vec<[u16; 4]>> {
    dispatch(h, opts, 1, emit_rgba16)
}

/// [`normal_map_rgba16`] into `out` (one texel per height sample).
pub fn normal_map_rgba16_into(h: &HeightMap, opts: &NormalOptions, out: &mut [[u16; 4]]) -> Result<()> {
    dispatch_into(h, opts, 1, out, emit_rgba16)
}

fn emit_rgba16(nx: &[f32], ny: &[f32], nz: &[f32], out: &mut [[u16; 4]]) {
    for (((o, &x), &y), &z) in out.iter_mut().zip(nx).zip(ny).zip(nz) {
        let [r, g, b] = encode_rgb16([x, y, z]);
        *o = [r, g, b, 65535];
    }
}

/// An interleaved RGB image at 8 or 16 bits per channel.
#[derive(Debug, Clone, PartialEq)]
pub enum RgbBuffer {
    U8(Vec<u8>),
    U16(Vec<u16>),
}

impl RgbBuffer {
    /// As an image for writing; `None` if the size does not match.
    pub fn into_image(self, width: u32, height: u32) -> Option<image::DynamicImage> {
        Some(match self {
            RgbBuffer::U8(v) => image::DynamicImage::ImageRgb8(image::RgbImage::from_raw(width, height, v)?),
            RgbBuffer::U16(v) => image::DynamicImage::ImageRgb16(image::ImageBuffer::from_raw(width, height, v)?),
        })
    }
}

/// The normal map at `bits` (8 or 16; anything else means 16).
pub fn normal_map_rgb(h: &HeightMap, opts: &NormalOptions, bits: u8) -> Result<RgbBuffer> {
    if bits == 8 {
        normal_map_rgb8(h, opts).map(RgbBuffer::U8)
    } else {
        normal_map_rgb16(h, opts).map(RgbBuffer::U16)
    }
}

/// The memory-bandwidth roofline for [`normal_map_rgb8`]/[`normal_map_rgb16`]: the same
/// parallel row traversal reads every input sample and writes an output of the same size as the
/// normal map (each sample copied to three channels), with no arithmetic. 8-bit input gives
/// 8-bit output and 16-bit input gives 16-bit output.
pub fn roofline(h: &HeightMap) -> RgbBuffer {
    let w = h.width() as usize;
    let rows_per_task = (16384 / w).clamp(1, 64);
    fn go<T: Copy + Default + Send + Sync>(d: &[T], w: usize, rows: usize) -> Vec<T> {
        let mut out = vec![T::default(); d.len() * 3];
        out.par_chunks_mut(rows * w * 3)
            .zip(d.par_chunks(rows * w))
            .for_each(|(o, i)| {
                for (o, &v) in o.chunks_exact_mut(3).zip(i) {
                    o[0] = v;
                    o[1] = v;
                    o[2] = v;
                }
            });
        out
    }
    match h.samples() {
        HeightSamples::U8(d) => RgbBuffer::U8(go(d, w, rows_per_task)),
        HeightSamples::U16(d) => RgbBuffer::U16(go(d, w, rows_per_task)),
    }
}

#[cfg(test)]
mod decode_tests {
    use super::*;

    #[test]
    fn zero_length_texels_read_as_flat_and_the_rest_renormalise() {
        let grey = 128.0 / 255.0;
        let (n, flat) = decode_normal_texels([
            [grey, grey, grey],
            [0.5, 0.5, 0.5],
            [f32::NAN, 0.5, 1.0],
            [0.5, 0.5, 0.8],
            [1.0, 0.5, 0.5],
        ]);
        assert_eq!(flat, 3);
        assert_eq!(&n[..3], &[[0.0, 0.0, 1.0]; 3]);
        // (0, 0, 0.6) is short but a normal: it renormalises to (0, 0, 1).
        assert!((n[3][2] - 1.0).abs() < 1e-6 && n[3][0].abs() < 1e-6);
        assert!((n[4][0] - 1.0).abs() < 1e-6);
        for v in &n {
            assert!(((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() - 1.0).abs() < 1e-5);
        }
    }
}
