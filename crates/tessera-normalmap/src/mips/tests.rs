//! Mip chains: box and Kaiser filtering, renormalisation and the lengths Toksvig reads.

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
