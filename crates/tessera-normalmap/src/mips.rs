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
mod tests {
    use super::*;

    /// The 2×2 box filter as first written, one texel at a time with clamped reads.
    fn reference_halve(w: u32, h: u32, src: &[[u8; 4]]) -> Vec<[u8; 4]> {
        let at = |x: u32, y: u32| src[(y.min(h - 1) * w + x.min(w - 1)) as usize];
        let (dw, dh) = ((w / 2).max(1), (h / 2).max(1));
        (0..dw * dh)
            .map(|i| {
                let (x, y) = (i % dw, i / dw);
                linear_reducer([
                    &at(2 * x, 2 * y),
                    &at(2 * x + 1, 2 * y),
                    &at(2 * x, 2 * y + 1),
                    &at(2 * x + 1, 2 * y + 1),
                ])
            })
            .collect()
    }

    fn texels(w: u32, h: u32) -> Vec<[u8; 4]> {
        (0..w * h)
            .map(|i| std::array::from_fn(|c| ((i * 37 + c as u32 * 91) ^ (i >> 3)) as u8))
            .collect()
    }

    #[test]
    fn chains_filled_in_place_equal_the_allocated_chains_at_every_shape() {
        // Odd and even sides, strips one texel wide or high, a square and a lone texel.
        for (w, h) in [
            (1, 1),
            (1, 9),
            (64, 1),
            (2, 2),
            (13, 7),
            (37, 23),
            (64, 64),
            (100, 3),
            (7, 128),
        ] {
            let t = texels(w, h);
            let sizes = level_texels(w, h);
            assert_eq!(sizes.len() as u32, 32 - w.max(h).leading_zeros(), "{w}x{h}");
            // Level 1 against the texel-at-a-time definition.
            if sizes.len() > 1 {
                assert_eq!(
                    linear_rgba8_chain(w, h, t.clone())[1].texels,
                    reference_halve(w, h, &t),
                    "{w}x{h}"
                );
            }
            let mut flat: Vec<[u8; 4]> = vec![[0; 4]; sizes.iter().sum()];
            for (chain, fill) in [
                (
                    srgb_rgba8_chain(w, h, t.clone()),
                    srgb_rgba8_chain_into as fn(u32, u32, &mut [&mut [[u8; 4]]]),
                ),
                (linear_rgba8_chain(w, h, t.clone()), linear_rgba8_chain_into),
                (normal_chain_rgba8(w, h, t.clone()), normal_chain_rgba8_into),
            ] {
                flat[..t.len()].copy_from_slice(&t);
                let mut rest = &mut flat[..];
                let mut levels = Vec::new();
                for &n in &sizes {
                    let (l, r) = rest.split_at_mut(n);
                    levels.push(l);
                    rest = r;
                }
                fill(w, h, &mut levels);
                assert_eq!(levels.len(), chain.len());
                for (i, (l, c)) in levels.iter().zip(&chain).enumerate() {
                    assert_eq!(&l[..], &c.texels[..], "{w}x{h} level {i}");
                }
            }
        }
    }

    #[test]
    #[should_panic(expected = "chain's levels hold")]
    fn a_level_of_the_wrong_size_is_refused() {
        let mut a = vec![[0u8; 4]; 16];
        let mut b = vec![[0u8; 4]; 3];
        linear_rgba8_chain_into(4, 4, &mut [&mut a, &mut b]);
    }

    #[test]
    fn round_unit_is_round_on_its_range() {
        for i in 0..=2_000_000u32 {
            let x = i as f32 * (65535.0 / 2_000_000.0);
            assert_eq!(round_unit(x), x.round() as u32, "{x}");
        }
        for x in [
            0.0f32,
            0.5,
            1.5,
            2.5,
            0.499_999_97,
            254.5,
            65534.5,
            f32::from_bits(0.5f32.to_bits() - 1),
        ] {
            assert_eq!(round_unit(x), x.round() as u32, "{x}");
        }
    }

    #[test]
    fn the_srgb_table_matches_powf_everywhere() {
        let enc = SrgbEncoder::new();
        // Every code's neighbourhood and a dense sweep: identical to the exact formula.
        for i in 0..=1_000_000u32 {
            let v = i as f32 / 1_000_000.0;
            assert_eq!(enc.encode(v), (linear_to_srgb(v) * 255.0 + 0.5) as u8, "{v}");
        }
        for k in 0..255 {
            let s = enc.steps[k];
            for v in [s, f32::from_bits(s.to_bits() - 1)] {
                assert_eq!(enc.encode(v), (linear_to_srgb(v) * 255.0 + 0.5) as u8, "{v}");
            }
        }
        assert_eq!(enc.encode(-1.0), 0);
        assert_eq!(enc.encode(2.0), 255);
        assert_eq!(enc.encode(f32::NAN), 0);
        assert_eq!(enc.encode(f32::INFINITY), 255);
    }

    #[test]
    fn encoded_normal_chains_stay_within_a_code_of_the_f32_chain() {
        // A bumpy field of unit normals, 37×23 (odd sizes), at both depths.
        let n: Vec<[f32; 3]> = (0..37 * 23)
            .map(|i| {
                renormalise([
                    ((i * 7) % 13) as f32 / 13.0 - 0.5,
                    ((i * 3) % 11) as f32 / 11.0 - 0.5,
                    1.0,
                ])
            })
            .collect();
        // Alpha: the mean unit-normal length, exact on the f32 side, carried level by level on
        // the encoded side.
        let lengths = mean_lengths(37, 23, &n);
        assert!(lengths[0].iter().all(|&l| (l - 1.0).abs() < 1e-6));
        assert!(
            lengths.last().unwrap()[0] < 0.99,
            "the field's normals spread: {:?}",
            lengths.last()
        );
        let mut f32_chain = encode_chain_rgba8(&normal_chain(37, 23, n.clone()));
        set_alpha_rgba8(&mut f32_chain, &lengths);
        let level0: Vec<[u8; 4]> = f32_chain[0].chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
        let chain = normal_chain_rgba8(37, 23, level0);
        assert_eq!(chain.len(), f32_chain.len());
        for (a, b) in chain.iter().zip(&f32_chain) {
            for (t, u) in a.texels.iter().zip(b.chunks_exact(4)) {
                for c in 0..4 {
                    assert!((t[c] as i32 - u[c] as i32).abs() <= 2, "{t:?} vs {u:?}");
                }
            }
        }
        let mut f16 = encode_chain_rgba16(&normal_chain(37, 23, n));
        set_alpha_rgba16(&mut f16, &lengths);
        let level0: Vec<[u16; 4]> = f16[0].chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
        for (a, b) in normal_chain_rgba16(37, 23, level0).iter().zip(&f16) {
            for (t, u) in a.texels.iter().zip(b.chunks_exact(4)) {
                for c in 0..4 {
                    assert!((t[c] as i32 - u[c] as i32).abs() <= 8, "{t:?} vs {u:?}");
                }
            }
        }
    }

    #[test]
    fn linear_chains_average_as_stored() {
        let c = linear_rgba8_chain(
            2,
            2,
            vec![[0, 10, 255, 255], [0, 20, 255, 255], [0, 30, 0, 255], [0, 40, 0, 255]],
        );
        assert_eq!(c.len(), 2);
        assert_eq!(c[1].texels, vec![[0, 25, 128, 255]]);
    }

    #[test]
    fn chain_sizes_and_unit_length() {
        let n = vec![[0.6, 0.0, 0.8]; 5 * 3];
        let chain = normal_chain(5, 3, n);
        let sizes: Vec<_> = chain.iter().map(|l| (l.width, l.height)).collect();
        assert_eq!(sizes, vec![(5, 3), (2, 1), (1, 1)]);
        for l in &chain {
            assert_eq!(l.texels.len(), (l.width * l.height) as usize);
            for t in &l.texels {
                let len = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
                assert!((len - 1.0).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn opposing_normals_fall_back_to_up() {
        let n = vec![[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]];
        let chain = normal_chain(2, 2, n);
        assert_eq!(chain[1].texels[0], [0.0, 0.0, 1.0]);
    }

    #[test]
    fn srgb_chain_averages_in_linear_light() {
        // Black and white average to linear 0.5, which is sRGB 188, not 128.
        let px = vec![
            [0, 0, 0, 255],
            [255, 255, 255, 255],
            [0, 0, 0, 255],
            [255, 255, 255, 255],
        ];
        let chain = srgb_rgba8_chain(2, 2, px);
        assert_eq!(chain[1].texels[0], [188, 188, 188, 255]);
        let enc = encode_chain_rgba8(&normal_chain(1, 1, vec![[0.0, 0.0, 1.0]]));
        assert_eq!(enc[0], vec![128, 128, 255, 255]);
    }
}
