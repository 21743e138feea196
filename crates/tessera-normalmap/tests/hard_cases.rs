//! Degenerate inputs: constant, tiny and odd images, cliffs, extreme strengths, random maps.

use proptest::prelude::*;
use tessera_normalmap::{
    decode_rgb16, decode_rgb8, encode_rgb16, encode_rgb8, normal_map_f32, normal_map_rgb16, normal_map_rgb8,
    normal_map_rgba16, normal_map_rgba16_into, normal_map_rgba8, normal_map_rgba8_into, Edge, Error, HeightMap, Kernel,
    NormalOptions, MAX_STRENGTH,
};

fn opts(kernel: Kernel, s: f32, edge: Edge) -> NormalOptions {
    NormalOptions {
        kernel,
        strength: [s, s],
        edge,
        y_down: false,
    }
}

fn assert_unit(n: &[[f32; 3]], what: &str) {
    for (i, v) in n.iter().enumerate() {
        assert!(v.iter().all(|c| c.is_finite()), "{what}: texel {i} not finite: {v:?}");
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        assert!((l - 1.0).abs() <= 1e-5, "{what}: texel {i} has length {l}");
    }
}

#[test]
fn constant_height_is_exactly_up() {
    for k in Kernel::ALL {
        for edge in [Edge::Wrap, Edge::Clamp] {
            let map = HeightMap::from_u8(9, 7, vec![77; 63]).unwrap();
            let n = normal_map_f32(&map, &opts(k, 5.0, edge)).unwrap();
            assert!(n.iter().all(|v| *v == [0.0, 0.0, 1.0]), "{k:?}");
            let rgb = normal_map_rgb8(&map, &opts(k, 5.0, edge)).unwrap();
            assert!(rgb.chunks(3).all(|c| c == [128, 128, 255]), "{k:?}");
            let rgb16 = normal_map_rgb16(&map.to_bits(16), &opts(k, 5.0, edge)).unwrap();
            assert!(rgb16.chunks(3).all(|c| c == [32768, 32768, 65535]), "{k:?}");
        }
    }
}

#[test]
fn tiny_and_odd_sizes() {
    for (w, h) in [(1, 1), (1, 7), (7, 1), (2, 2), (3, 5), (17, 4), (4, 17), (5, 5)] {
        let data: Vec<u16> = (0..w * h).map(|i| (i * 7919 % 65536) as u16).collect();
        let map = HeightMap::from_u16(w, h, data).unwrap();
        for k in Kernel::ALL {
            for edge in [Edge::Wrap, Edge::Clamp] {
                let n = normal_map_f32(&map, &opts(k, 3.0, edge)).unwrap();
                assert_eq!(n.len(), (w * h) as usize);
                assert_unit(&n, &format!("{w}x{h} {k:?} {edge:?}"));
            }
        }
    }
    // The in-place forms write exactly what the allocating ones return, and refuse a buffer of
    // the wrong size with an error, not a panic.
    for (w, h) in [(1, 1), (3, 5), (17, 4)] {
        let data: Vec<u16> = (0..w * h).map(|i| (i * 7919 % 65536) as u16).collect();
        let map = HeightMap::from_u16(w, h, data).unwrap();
        let o = opts(Kernel::Sobel, 3.0, Edge::Clamp);
        let mut out8 = vec![[0u8; 4]; (w * h) as usize];
        normal_map_rgba8_into(&map, &o, &mut out8).unwrap();
        assert_eq!(out8, normal_map_rgba8(&map, &o).unwrap());
        let mut out16 = vec![[0u16; 4]; (w * h) as usize];
        normal_map_rgba16_into(&map, &o, &mut out16).unwrap();
        assert_eq!(out16, normal_map_rgba16(&map, &o).unwrap());
        let mut short = vec![[0u8; 4]; (w * h) as usize - 1];
        assert!(matches!(
            normal_map_rgba8_into(&map, &o, &mut short),
            Err(Error::OutputSize { .. })
        ));
    }
    // A 1-pixel image has no slope at all.
    let one = HeightMap::from_u8(1, 1, vec![200]).unwrap();
    assert_eq!(
        normal_map_f32(&one, &opts(Kernel::Sobel, 1e6, Edge::Wrap)).unwrap(),
        vec![[0.0, 0.0, 1.0]]
    );
}

#[test]
fn full_range_cliff_at_extreme_strengths() {
    // Columns alternate 0 and 65535: the steepest input a 16-bit map can hold.
    let (w, h) = (8, 6);
    let data: Vec<u16> = (0..w * h).map(|i| if (i % w) < w / 2 { 0 } else { 65535 }).collect();
    let map = HeightMap::from_u16(w, h, data).unwrap();
    for k in Kernel::ALL {
        for s in [0.0, 1.0, 1e6, MAX_STRENGTH] {
            let n = normal_map_f32(&map, &opts(k, s, Edge::Clamp)).unwrap();
            assert_unit(&n, &format!("cliff {k:?} s={s}"));
            if s == 0.0 {
                assert!(n.iter().all(|v| *v == [0.0, 0.0, 1.0]), "strength 0 is flat");
            }
            // At the cliff the normal points away from the high side.
            let at = n[(2 * w + w / 2) as usize];
            if s >= 1e6 {
                assert!(at[0] < -0.999, "{k:?} s={s}: {at:?}");
            }
            let rgb = normal_map_rgb8(&map, &opts(k, s, Edge::Clamp)).unwrap();
            assert_eq!(rgb.len(), (w * h * 3) as usize);
        }
    }
}

#[test]
fn invalid_strengths_are_refused() {
    let map = HeightMap::from_u8(2, 2, vec![0; 4]).unwrap();
    for s in [-1.0, f32::NAN, f32::INFINITY, MAX_STRENGTH * 2.0] {
        let e = normal_map_rgb8(&map, &opts(Kernel::Sobel, s, Edge::Wrap)).unwrap_err();
        assert!(matches!(e, Error::InvalidStrength(_)), "{s}: {e}");
        assert!(e.to_string().contains("--strength"));
    }
    assert!(HeightMap::from_u8(0, 3, vec![]).is_err());
    assert!(HeightMap::from_u8(2, 2, vec![0; 3]).is_err());
    assert!("laplace"
        .parse::<Kernel>()
        .unwrap_err()
        .to_string()
        .contains("central, sobel"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn random_maps_give_unit_finite_normals_that_survive_encoding(
        w in 1u32..24,
        h in 1u32..24,
        seed in any::<u64>(),
        s in prop_oneof![Just(0.0f32), 0.0f32..10.0, 10.0f32..1e6, Just(MAX_STRENGTH)],
        k in prop::sample::select(Kernel::ALL.to_vec()),
        wrap in any::<bool>(),
        sixteen in any::<bool>(),
    ) {
        let mut x = seed | 1;
        let mut next = move || { x ^= x << 13; x ^= x >> 7; x ^= x << 17; x };
        let map = if sixteen {
            HeightMap::from_u16(w, h, (0..w * h).map(|_| next() as u16).collect()).unwrap()
        } else {
            HeightMap::from_u8(w, h, (0..w * h).map(|_| next() as u8).collect()).unwrap()
        };
        let o = opts(k, s, if wrap { Edge::Wrap } else { Edge::Clamp });
        let n = normal_map_f32(&map, &o).unwrap();
        for v in &n {
            prop_assert!(v.iter().all(|c| c.is_finite()));
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            prop_assert!((l - 1.0).abs() <= 1e-5, "length {}", l);
            // One 8-bit step is 2/255 in [-1, 1]; rounding to nearest keeps within half of it.
            let d8 = decode_rgb8(encode_rgb8(*v));
            let d16 = decode_rgb16(encode_rgb16(*v));
            for c in 0..3 {
                prop_assert!((d8[c] - v[c]).abs() <= 1.0 / 255.0 + 1e-6);
                prop_assert!((d16[c] - v[c]).abs() <= 1.0 / 65535.0 + 1e-6);
            }
        }
    }

    /// The 8-bit path against an expectation computed here by hand: on a linear ramp
    /// h = (a + bx·x + by·row) / 255, every kernel gives the exact slope, so each interior texel
    /// is round(255 · (n + 1) / 2) of n = normalize(−s·bx/255, +s·by/255, 1) (y up, against rows).
    #[test]
    fn rgb8_ramps_match_a_hand_computed_encoding(
        bx in -6i32..=6,
        by in -6i32..=6,
        s in 0.0f32..40.0,
        k in prop::sample::select(Kernel::ALL.to_vec()),
    ) {
        let (w, h) = (16u32, 12u32);
        let a = 100i32;
        let map = HeightMap::from_u8(
            w,
            h,
            (0..h).flat_map(|r| (0..w).map(move |x| (a + bx * (x as i32 - 8) + by * (r as i32 - 6)) as u8)).collect(),
        )
        .unwrap();
        let rgb = normal_map_rgb8(&map, &opts(k, s, Edge::Clamp)).unwrap();
        let (gx, gy) = (-(s as f64) * bx as f64 / 255.0, (s as f64) * by as f64 / 255.0);
        let len = (gx * gx + gy * gy + 1.0).sqrt();
        let expect = [gx / len, gy / len, 1.0 / len].map(|c| ((c + 1.0) * 0.5 * 255.0).round() as i32);
        // Away from the clamped border (sobel5 reads two texels out).
        for r in 2..h - 2 {
            for x in 2..w - 2 {
                let i = ((r * w + x) * 3) as usize;
                for c in 0..3 {
                    let got = rgb[i + c] as i32;
                    // Exactly representable halves may round either way after f32 arithmetic.
                    prop_assert!((got - expect[c]).abs() <= 1, "texel ({}, {}) channel {}: {} vs {}", x, r, c, got, expect[c]);
                }
            }
        }
    }
}
