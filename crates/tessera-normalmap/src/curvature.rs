//! Curvature from a normal map: the divergence of the normal's tangent-plane part,
//! `κ = ∂n_x/∂x + ∂n_y/∂y` per texel (`y` up, central differences), positive on convex ground
//! (a bump's top, an edge) and negative in concave ground (a groove). For a height map, its
//! normals come first (`normal_map_f32`). Encoded around mid-grey: `0.5 + 0.5·κ / scale`,
//! clamped, with `scale` by default the 99th percentile of `|κ|`, so the map uses its range.

use crate::error::{Error, Result};
use crate::kernel::Edge;

/// Curvature per texel, row-major, of `width × height` unit normals (row 0 the top).
pub fn curvature(width: u32, height: u32, normals: &[[f32; 3]], edge: Edge, y_down: bool) -> Result<Vec<f32>> {
    let (w, h) = (width as i64, height as i64);
    if w == 0 || h == 0 {
        return Err(Error::EmptyMap {
            what: "the normal map",
            width,
            height,
        });
    }
    if normals.len() != (w * h) as usize {
        return Err(Error::SizeMismatch {
            width,
            height,
            got: normals.len(),
        });
    }
    let idx = |i: i64, n: i64| match edge {
        Edge::Wrap => i.rem_euclid(n),
        Edge::Clamp => i.clamp(0, n - 1),
    };
    let n = |x: i64, y: i64| {
        let v = normals[(idx(y, h) * w + idx(x, w)) as usize];
        let f = |c: f32| if c.is_finite() { c } else { 0.0 };
        [f(v[0]), if y_down { -f(v[1]) } else { f(v[1]) }]
    };
    Ok((0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            // y is up: the row above (y − 1 in rows) is +y.
            let dnx = (n(x + 1, y)[0] - n(x - 1, y)[0]) * 0.5;
            let dny = (n(x, y - 1)[1] - n(x, y + 1)[1]) * 0.5;
            dnx + dny
        })
        .collect())
}

/// `0.5 + 0.5·κ / scale`, clamped to `[0, 1]`; `scale` `None` is the 99th percentile of `|κ|`
/// (1 where the map is flat). Returns the encoded values and the scale used.
pub fn encode_curvature(k: &[f32], scale: Option<f32>) -> (Vec<f32>, f32) {
    let scale = scale.unwrap_or_else(|| {
        let mut a: Vec<f32> = k.iter().map(|v| v.abs()).collect();
        a.sort_by(f32::total_cmp);
        let p = a
            .get(((a.len() as f64 * 0.99) as usize).min(a.len().saturating_sub(1)))
            .copied()
            .unwrap_or(0.0);
        if p > 0.0 {
            p
        } else {
            1.0
        }
    });
    (
        k.iter().map(|v| (0.5 + 0.5 * v / scale).clamp(0.0, 1.0)).collect(),
        scale,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::Field;
    use crate::{normal_map_f32, HeightMap, Kernel, NormalOptions};

    /// Normals at strength 12 (heights stay in 0..1; the strength makes them steep).
    fn normals(h: &HeightMap, edge: Edge) -> Vec<[f32; 3]> {
        let o = NormalOptions {
            kernel: Kernel::Central,
            strength: [12.0, 12.0],
            edge,
            y_down: false,
        };
        normal_map_f32(h, &o).unwrap()
    }

    #[test]
    fn a_bump_is_convex_on_top_and_a_plane_is_flat() {
        let bump = Field::Gaussian {
            cx: 32.0,
            cy: 32.0,
            sigma: 6.0,
            amp: 0.8,
            base: 0.1,
        }
        .sample(64, 64);
        let k = curvature(64, 64, &normals(&bump, Edge::Clamp), Edge::Clamp, false).unwrap();
        // Row 31 is y = 32, the bump's centre.
        let (top, flank, far) = (k[31 * 64 + 32], k[31 * 64 + 32 + 14], k[31 * 64 + 2]);
        assert!(top > 0.05, "top {top}");
        assert!(flank < 0.0, "the foot of the bump is concave: {flank}");
        assert!(far.abs() < 1e-3, "far {far}");
        let plane = Field::Plane {
            a: 0.02,
            b: -0.01,
            c: 0.5,
        }
        .sample(16, 16);
        let k = curvature(16, 16, &normals(&plane, Edge::Clamp), Edge::Clamp, false).unwrap();
        // Inside the border (clamping bends the slope at the edges).
        for y in 2..14 {
            for x in 2..14 {
                assert!(k[y * 16 + x].abs() < 1e-3, "({x}, {y}): {}", k[y * 16 + x]);
            }
        }
    }

    #[test]
    fn a_plateau_curves_the_same_on_every_side() {
        // A 64² plateau of 24 × 24 texels with 4-texel ramps, symmetric about the map's centre.
        let h = HeightMap::from_fn(64, 64, |x, y| {
            let d = |c: u32| (c as f32 - 31.5).abs();
            let r = d(x).max(d(y));
            ((16.0 - r) / 4.0).clamp(0.0, 1.0) * 0.5
        });
        let k = curvature(64, 64, &normals(&h, Edge::Wrap), Edge::Wrap, false).unwrap();
        let at = |x: usize, y: usize| k[y * 64 + x];
        for i in 0..64 {
            // Left against right, top against bottom, along the middle row and column.
            assert!(
                (at(i, 32) - at(63 - i, 32)).abs() < 1e-4,
                "x {i}: {} vs {}",
                at(i, 32),
                at(63 - i, 32)
            );
            assert!(
                (at(32, i) - at(32, 63 - i)).abs() < 1e-4,
                "y {i}: {} vs {}",
                at(32, i),
                at(32, 63 - i)
            );
            assert!((at(i, 32) - at(32, i)).abs() < 1e-4, "x against y at {i}");
        }
    }

    #[test]
    fn green_down_maps_read_the_same_and_encoding_centres_on_grey() {
        let f = Field::SinCos {
            amp: 0.4,
            wavelength: 16.0,
        }
        .sample(32, 32);
        let up = normals(&f, Edge::Wrap);
        let down: Vec<[f32; 3]> = up.iter().map(|n| [n[0], -n[1], n[2]]).collect();
        let a = curvature(32, 32, &up, Edge::Wrap, false).unwrap();
        let b = curvature(32, 32, &down, Edge::Wrap, true).unwrap();
        assert_eq!(a, b);
        let (enc, scale) = encode_curvature(&a, None);
        assert!(scale > 0.0);
        assert!(enc.iter().all(|v| (0.0..=1.0).contains(v)));
        let mean = enc.iter().sum::<f32>() / enc.len() as f32;
        assert!(
            (mean - 0.5).abs() < 0.02,
            "a periodic field curves both ways equally: {mean}"
        );
        let (flat, s) = encode_curvature(&[0.0; 4], None);
        assert_eq!((flat, s), (vec![0.5; 4], 1.0));
        assert!(curvature(2, 2, &up[..3], Edge::Wrap, false).is_err());
    }
}
