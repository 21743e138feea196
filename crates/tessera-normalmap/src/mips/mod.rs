//! Mip chains for the renderer's minification. Each level halves the previous one (rounding
//! down, never below 1) with a 2×2 box filter; an odd last row or column is dropped, as GPU
//! `vkCmdBlitImage`-style downsampling does.
//!
//! * Normal maps are averaged as vectors and renormalised, so every level holds unit normals.
//!   Where the average vanishes (opposing normals), the level falls back to `(0, 0, 1)`.
//! * Colour (sRGB) images are averaged in linear light and re-encoded.

use rayon::prelude::*;

use crate::height::{linear_to_srgb, srgb_to_linear};
use crate::kernel::{encode_rgb16, encode_rgb8};

/// One level of a chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Level<T> {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<T>,
}

fn halve<T: Send + Sync, U: Send + Sync + Copy + Default>(src: &Level<T>, f: impl Fn([&T; 4]) -> U + Sync) -> Level<U> {
    let (w, h) = (half(src.width), half(src.height));
    let mut texels = vec![U::default(); w as usize * h as usize];
    halve_into(src.width, src.height, &src.texels, &mut texels, &f);
    Level {
        width: w,
        height: h,
        texels,
    }
}

/// One level's side from the level above: halved, rounding down, never below 1.
fn half(n: u32) -> u32 {
    (n / 2).max(1)
}

/// Texels in each level of a `width` × `height` chain, level 0 first, down to 1 × 1: the
/// layout of the slices the `*_into` functions fill.
pub fn level_texels(width: u32, height: u32) -> Vec<usize> {
    let (mut w, mut h) = (width.max(1), height.max(1));
    let mut out = vec![w as usize * h as usize];
    while w > 1 || h > 1 {
        (w, h) = (half(w), half(h));
        out.push(w as usize * h as usize);
    }
    out
}

/// Reduces the `sw` × `sh` level `src` into `dst` (the halved level), each destination row in
/// parallel; an odd last source row or column is dropped, and a source side of 1 repeats.
fn halve_into<T: Sync, U: Send>(sw: u32, sh: u32, src: &[T], dst: &mut [U], f: &(impl Fn([&T; 4]) -> U + Sync)) {
    let (w, sw) = (half(sw) as usize, sw as usize);
    let x1 = |x: usize| (2 * x + 1).min(sw - 1);
    dst.par_chunks_mut(w).enumerate().for_each(|(y, row)| {
        let r0 = &src[(2 * y).min(sh as usize - 1) * sw..][..sw];
        let r1 = &src[(2 * y + 1).min(sh as usize - 1) * sw..][..sw];
        for (x, o) in row.iter_mut().enumerate() {
            *o = f([&r0[2 * x], &r0[x1(x)], &r1[2 * x], &r1[x1(x)]]);
        }
    });
}

/// Fills levels 1.. of a chain from level 0, each level from the one above. `levels` are laid
/// out as [`level_texels`] says (a shorter list stops early).
///
/// # Panics
/// If a level's length differs from [`level_texels`]'s.
pub fn fill_chain<T: Send + Sync>(
    width: u32,
    height: u32,
    levels: &mut [&mut [T]],
    reduce: impl Fn([&T; 4]) -> T + Sync,
) {
    let sizes = level_texels(width, height);
    assert!(
        levels.len() <= sizes.len() && levels.iter().zip(&sizes).all(|(l, &n)| l.len() == n),
        "a {width}x{height} chain's levels hold {sizes:?} texels"
    );
    let (mut w, mut h) = (width, height);
    for i in 1..levels.len() {
        let (above, below) = levels.split_at_mut(i);
        halve_into(w, h, above[i - 1], below[0], &reduce);
        (w, h) = (half(w), half(h));
    }
}

/// `x.round()` for `0 ≤ x < 2²⁴` (ties away from zero), without the libm call `round` is on
/// baseline x86-64: the fraction `x - trunc(x)` is exact in that range.
#[inline]
fn round_unit(x: f32) -> u32 {
    let i = x as u32;
    i + (x - i as f32 >= 0.5) as u32
}

fn length(v: [f32; 3]) -> f32 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `v` at unit length, `(0, 0, 1)` where it vanishes or is not finite: what every level of a
/// normal chain holds.
pub fn renormalise(v: [f32; 3]) -> [f32; 3] {
    let l2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if l2 > 1e-12 && l2.is_finite() {
        let inv = 1.0 / l2.sqrt();
        v.map(|c| c * inv)
    } else {
        [0.0, 0.0, 1.0]
    }
}

/// The full chain of unit normals, level 0 first (level 0 is renormalised too).
pub fn normal_chain(width: u32, height: u32, normals: Vec<[f32; 3]>) -> Vec<Level<[f32; 3]>> {
    let mut levels = vec![Level {
        width,
        height,
        texels: normals.into_iter().map(renormalise).collect(),
    }];
    while levels.last().is_some_and(|l| l.width > 1 || l.height > 1) {
        let next = halve(levels.last().expect("non-empty"), |t| {
            renormalise(std::array::from_fn(|c| t[0][c] + t[1][c] + t[2][c] + t[3][c]))
        });
        levels.push(next);
    }
    levels
}

/// Each level's mean unit-normal length (Toksvig's |n̄|, what the normal maps' alpha holds): 1
/// at level 0, then the length of the average of the level-0 unit normals a texel covers. The
/// directions are renormalised level by level ([`normal_chain`]); this keeps what they lose.
pub fn mean_lengths(width: u32, height: u32, level0: &[[f32; 3]]) -> Vec<Vec<f32>> {
    let mut means = vec![Level {
        width,
        height,
        texels: level0.iter().map(|&v| renormalise(v)).collect::<Vec<[f32; 3]>>(),
    }];
    while means.last().is_some_and(|l| l.width > 1 || l.height > 1) {
        let next = halve(means.last().expect("non-empty"), |t| {
            std::array::from_fn(|c| 0.25 * (t[0][c] + t[1][c] + t[2][c] + t[3][c]))
        });
        means.push(next);
    }
    means
        .iter()
        .map(|l| {
            l.texels
                .iter()
                .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().min(1.0))
                .collect()
        })
        .collect()
}

/// Writes `lengths` ([`mean_lengths`]) into the alpha of an encoded RGBA8 chain.
pub fn set_alpha_rgba8(levels: &mut [Vec<u8>], lengths: &[Vec<f32>]) {
    for (l, len) in levels.iter_mut().zip(lengths) {
        for (t, &a) in l.chunks_exact_mut(4).zip(len) {
            t[3] = (a * 255.0).round() as u8;
        }
    }
}

/// [`set_alpha_rgba8`] at 16 bits.
pub fn set_alpha_rgba16(levels: &mut [Vec<u16>], lengths: &[Vec<f32>]) {
    for (l, len) in levels.iter_mut().zip(lengths) {
        for (t, &a) in l.chunks_exact_mut(4).zip(len) {
            t[3] = (a * 65535.0).round() as u16;
        }
    }
}

/// The chain of an encoded RGBA8 normal map (level 0 as given, alpha 255): each level decodes
/// the 2×2 block above it, averages, renormalises and re-encodes. Alpha carries the mean
/// unit-normal length, from the children's directions weighted by their own lengths (the
/// mean vector, up to the rounding of each level's direction). Four bytes a texel are all it
/// holds, where [`normal_chain`] holds twelve; the levels differ from an f32 chain's by at most
/// the rounding of each parent level.
pub fn normal_chain_rgba8(width: u32, height: u32, level0: Vec<[u8; 4]>) -> Vec<Level<[u8; 4]>> {
    encoded_normal_chain(width, height, level0, normal_reducer_rgba8())
}

/// [`normal_chain_rgba8`] into `levels` (laid out as [`level_texels`] says, level 0 filled).
pub fn normal_chain_rgba8_into(width: u32, height: u32, levels: &mut [&mut [[u8; 4]]]) {
    fill_chain(width, height, levels, normal_reducer_rgba8());
}

fn normal_reducer_rgba8() -> impl Fn([&[u8; 4]; 4]) -> [u8; 4] + Sync {
    let lut: [f32; 256] = std::array::from_fn(|i| i as f32 / 127.5 - 1.0);
    // Alpha as a weight, `a / 255` (a table: a division per child texel costs more than the
    // rest of the reduction).
    let weight: [f32; 256] = std::array::from_fn(|a| a as f32 / 255.0);
    move |t| {
        let v = renormalise(std::array::from_fn(|c| t.iter().map(|p| lut[p[c] as usize]).sum()));
        let [r, g, b] = encode_rgb8(v);
        let mean: [f32; 3] = std::array::from_fn(|c| {
            t.iter()
                .map(|p| lut[p[c] as usize] * weight[p[3] as usize])
                .sum::<f32>()
                * 0.25
        });
        [r, g, b, round_unit(length(mean).min(1.0) * 255.0) as u8]
    }
}

/// [`normal_chain_rgba8`] at 16 bits (level 0's alpha 65535).
pub fn normal_chain_rgba16(width: u32, height: u32, level0: Vec<[u16; 4]>) -> Vec<Level<[u16; 4]>> {
    encoded_normal_chain(width, height, level0, normal_reducer_rgba16())
}

/// [`normal_chain_rgba16`] into `levels` (laid out as [`level_texels`] says, level 0 filled).
pub fn normal_chain_rgba16_into(width: u32, height: u32, levels: &mut [&mut [[u16; 4]]]) {
    fill_chain(width, height, levels, normal_reducer_rgba16());
}

fn normal_reducer_rgba16() -> impl Fn([&[u16; 4]; 4]) -> [u16; 4] + Sync {
    |t| {
        let v = renormalise(std::array::from_fn(|c| {
            t.iter().map(|p| p[c] as f32 / 32767.5 - 1.0).sum()
        }));
        let [r, g, b] = encode_rgb16(v);
        let mean: [f32; 3] = std::array::from_fn(|c| {
            t.iter()
                .map(|p| (p[c] as f32 / 32767.5 - 1.0) * (p[3] as f32 / 65535.0))
                .sum::<f32>()
                * 0.25
        });
        [r, g, b, round_unit(length(mean).min(1.0) * 65535.0) as u16]
    }
}

fn encoded_normal_chain<T: Copy + Default + Send + Sync>(
    width: u32,
    height: u32,
    level0: Vec<T>,
    reduce: impl Fn([&T; 4]) -> T + Sync,
) -> Vec<Level<T>> {
    let mut levels = vec![Level {
        width,
        height,
        texels: level0,
    }];
    while levels.last().is_some_and(|l| l.width > 1 || l.height > 1) {
        let next = halve(levels.last().expect("non-empty"), &reduce);
        levels.push(next);
    }
    levels
}

/// Encodes a normal chain as RGBA8 (alpha 255) for upload as `R8G8B8A8_UNORM`.
pub fn encode_chain_rgba8(chain: &[Level<[f32; 3]>]) -> Vec<Vec<u8>> {
    chain
        .iter()
        .map(|l| {
            l.texels
                .iter()
                .flat_map(|&n| {
                    let [r, g, b] = encode_rgb8(n);
                    [r, g, b, 255]
                })
                .collect()
        })
        .collect()
}

/// Encodes a normal chain as RGBA16 (alpha 65535) for upload as `R16G16B16A16_UNORM`.
pub fn encode_chain_rgba16(chain: &[Level<[f32; 3]>]) -> Vec<Vec<u16>> {
    chain
        .iter()
        .map(|l| {
            l.texels
                .iter()
                .flat_map(|&n| {
                    let [r, g, b] = encode_rgb16(n);
                    [r, g, b, 65535]
                })
                .collect()
        })
        .collect()
}

/// The chain of an RGBA8 image, each 2×2 block reduced by `reduce`, level 0 first.
fn rgba8_chain(
    width: u32,
    height: u32,
    rgba: Vec<[u8; 4]>,
    reduce: impl Fn([&[u8; 4]; 4]) -> [u8; 4] + Sync,
) -> Vec<Level<[u8; 4]>> {
    let mut levels = vec![Level {
        width,
        height,
        texels: rgba,
    }];
    while levels.last().is_some_and(|l| l.width > 1 || l.height > 1) {
        let next = halve(levels.last().expect("non-empty"), &reduce);
        levels.push(next);
    }
    levels
}

/// The chain of an sRGB RGBA8 image (alpha averaged linearly), level 0 first.
pub fn srgb_rgba8_chain(width: u32, height: u32, rgba: Vec<[u8; 4]>) -> Vec<Level<[u8; 4]>> {
    rgba8_chain(width, height, rgba, srgb_reducer())
}

/// [`srgb_rgba8_chain`] into `levels` (laid out as [`level_texels`] says, level 0 filled).
pub fn srgb_rgba8_chain_into(width: u32, height: u32, levels: &mut [&mut [[u8; 4]]]) {
    fill_chain(width, height, levels, srgb_reducer());
}

fn srgb_reducer() -> impl Fn([&[u8; 4]; 4]) -> [u8; 4] + Sync {
    let lut: [f32; 256] = std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0));
    let enc = SrgbEncoder::new();
    move |t| {
        let mut out = [0u8; 4];
        for c in 0..3 {
            let lin = t.iter().map(|p| lut[p[c] as usize]).sum::<f32>() / 4.0;
            out[c] = enc.encode(lin);
        }
        out[3] = ((t.iter().map(|p| p[3] as u32).sum::<u32>() + 2) / 4) as u8;
        out
    }
}

/// Linear light to 8-bit sRGB, `round(linear_to_srgb(v) · 255)`, without a `powf` per channel:
/// a 65,536-bin table gives the code at the start of `v`'s bin, and one comparison with the
/// exact step above it corrects it (bins are narrower than the closest two steps, so a bin holds
/// at most one step).
const BINS: u32 = 65535;

struct SrgbEncoder {
    /// `steps[k]`: the smallest linear value that encodes to `k + 1` or more (`steps[255]` is
    /// infinite: nothing encodes above 255).
    steps: [f32; 256],
    /// The code of each bin's lowest value, `i / 65535`.
    bins: Box<[u8; BINS as usize + 1]>,
}

impl SrgbEncoder {
    fn new() -> Self {
        let exact = |v: f32| (linear_to_srgb(v) * 255.0 + 0.5) as u8;
        let steps: [f32; 256] = std::array::from_fn(|k| {
            if k == 255 {
                return f32::INFINITY;
            }
            // Bisect for the first linear value whose code exceeds k (monotone in v).
            let (mut lo, mut hi) = (0.0f32, 1.0f32);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if exact(mid) > k as u8 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        });
        let mut bins = Box::new([0u8; BINS as usize + 1]);
        for (i, b) in bins.iter_mut().enumerate() {
            *b = steps.partition_point(|&s| s <= i as f32 / BINS as f32) as u8;
        }
        SrgbEncoder { steps, bins }
    }

    /// Branch-free: NaN clamps to NaN, which casts to bin 0 and fails the step test, as 0 does.
    #[inline]
    fn encode(&self, v: f32) -> u8 {
        let v = v.clamp(0.0, 1.0);
        let c = self.bins[(v * BINS as f32) as usize & BINS as usize];
        c + (self.steps[c as usize] <= v) as u8
    }
}

/// The chain of a linear RGBA8 data image (metallic-roughness, occlusion): every channel
/// averaged as stored, level 0 first.
pub fn linear_rgba8_chain(width: u32, height: u32, rgba: Vec<[u8; 4]>) -> Vec<Level<[u8; 4]>> {
    rgba8_chain(width, height, rgba, linear_reducer)
}

/// [`linear_rgba8_chain`] into `levels` (laid out as [`level_texels`] says, level 0 filled).
pub fn linear_rgba8_chain_into(width: u32, height: u32, levels: &mut [&mut [[u8; 4]]]) {
    fill_chain(width, height, levels, linear_reducer);
}

fn linear_reducer(t: [&[u8; 4]; 4]) -> [u8; 4] {
    std::array::from_fn(|c| ((t.iter().map(|p| p[c] as u32).sum::<u32>() + 2) / 4) as u8)
}

#[cfg(test)]
mod tests;
