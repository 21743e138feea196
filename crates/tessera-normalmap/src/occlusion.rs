//! Ambient occlusion from a height map, horizon-based: from each texel, `directions` slices
//! around it are marched out to `radius` texels, the highest horizon elevation `θ` in each is
//! kept, and the occlusion of a cosine-weighted hemisphere is the slices' mean of `sin θ` (a
//! slice open to the sky down to elevation `θ` lets `1 − sin θ` of its cosine-weighted light
//! through). 1 is open sky, 0 fully occluded. Heights are in the crate's units: `strength`
//! texel-lengths of rise per unit of height, as `tessera normalmap --strength` reads slopes.
//! With `Edge::Wrap` the marches wrap, so a tileable map's occlusion tiles.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::height::HeightMap;
use crate::kernel::{Edge, MAX_STRENGTH};

/// How occlusion is gathered.
#[derive(Debug, Clone, Copy)]
pub struct OcclusionOptions {
    pub strength: f32,
    /// Horizon search radius, in texels.
    pub radius: u32,
    /// Slices around each texel.
    pub directions: u32,
    pub edge: Edge,
}

impl OcclusionOptions {
    /// Checks the options before a map is read.
    pub fn validate(&self) -> Result<()> {
        if !self.strength.is_finite() || self.strength <= 0.0 || self.strength > MAX_STRENGTH {
            return Err(Error::InvalidStrength(self.strength));
        }
        if !(1..=1024).contains(&self.radius) || !(1..=256).contains(&self.directions) {
            return Err(Error::InvalidOcclusion {
                radius: self.radius,
                directions: self.directions,
            });
        }
        Ok(())
    }
}

/// Per texel, row-major, the unoccluded share of the cosine-weighted sky in `[0, 1]`.
pub fn ambient_occlusion(h: &HeightMap, opts: &OcclusionOptions) -> Result<Vec<f32>> {
    opts.validate()?;
    let (w, hh) = (h.width() as i64, h.height() as i64);
    let height: Vec<f32> = (0..w * hh)
        .map(|i| h.get((i % w) as u32, (i / w) as u32) * opts.strength)
        .collect();
    let at = |x: i64, y: i64| -> Option<f32> {
        match opts.edge {
            Edge::Wrap => Some(height[(y.rem_euclid(hh) * w + x.rem_euclid(w)) as usize]),
            // Past a clamped border nothing occludes: the march stops.
            Edge::Clamp => ((0..w).contains(&x) && (0..hh).contains(&y)).then(|| height[(y * w + x) as usize]),
        }
    };
    let dirs: Vec<(f32, f32)> = (0..opts.directions)
        .map(|k| {
            let a = std::f32::consts::TAU * (k as f32 + 0.5) / opts.directions as f32;
            (a.cos(), a.sin())
        })
        .collect();
    let mut out = vec![0.0f32; (w * hh) as usize];
    out.par_chunks_mut(w as usize).enumerate().for_each(|(y, row)| {
        for (x, o) in row.iter_mut().enumerate() {
            let h0 = height[y * w as usize + x];
            let mut occluded = 0.0;
            for &(dx, dy) in &dirs {
                // The steepest rise over the slice's samples, one texel apart.
                let mut best = 0.0f32;
                for step in 1..=opts.radius {
                    let d = step as f32;
                    let (sx, sy) = ((x as f32 + dx * d).round() as i64, (y as f32 + dy * d).round() as i64);
                    let Some(hs) = at(sx, sy) else { break };
                    best = best.max((hs - h0) / d);
                }
                // sin(atan(t)) = t / sqrt(1 + t²).
                occluded += best / (1.0 + best * best).sqrt();
            }
            *o = 1.0 - occluded / dirs.len() as f32;
        }
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(edge: Edge) -> OcclusionOptions {
        OcclusionOptions {
            strength: 1.0,
            radius: 16,
            directions: 32,
            edge,
        }
    }

    #[test]
    fn flat_ground_sees_the_whole_sky() {
        let h = HeightMap::from_fn(32, 32, |_, _| 0.5);
        let ao = ambient_occlusion(&h, &opts(Edge::Wrap)).unwrap();
        assert!(ao.iter().all(|&a| (a - 1.0).abs() < 1e-6));
    }

    #[test]
    fn the_foot_of_a_tall_wall_sees_half_the_sky_and_its_top_all() {
        // A wall 1,000 texels high along x = 32..: strength 1000 on a step of 0 → 1.
        let h = HeightMap::from_fn(64, 64, |x, _| if x >= 32 { 1.0 } else { 0.0 });
        let o = OcclusionOptions {
            strength: 1000.0,
            ..opts(Edge::Clamp)
        };
        let ao = ambient_occlusion(&h, &o).unwrap();
        let foot = ao[32 * 64 + 31];
        let top = ao[32 * 64 + 40];
        let far = ao[32 * 64];
        // Facing the wall, half the slices see it nearly at the zenith.
        assert!((0.45..0.55).contains(&foot), "foot {foot}");
        assert!((top - 1.0).abs() < 1e-6, "top {top}");
        // Past the radius, the wall is out of reach.
        assert!((far - 1.0).abs() < 1e-6, "far {far}");
    }

    #[test]
    fn a_pit_is_darker_than_its_rim_and_wrapped_occlusion_tiles() {
        let n = 64u32;
        let bowl = |x: u32, y: u32| {
            let (dx, dy) = (x as f32 - 31.5, y as f32 - 31.5);
            ((dx * dx + dy * dy).sqrt() / 32.0).min(1.0)
        };
        let h = HeightMap::from_fn(n, n, bowl);
        let o = OcclusionOptions {
            strength: 16.0,
            ..opts(Edge::Wrap)
        };
        let ao = ambient_occlusion(&h, &o).unwrap();
        let (centre, rim) = (ao[32 * 64 + 32], ao[32 * 64 + 2]);
        assert!(centre < rim - 0.2, "centre {centre} rim {rim}");
        assert!(ao.iter().all(|a| a.is_finite() && (0.0..=1.0).contains(a)));
        // A tiling field: shifting the map by half a tile shifts its occlusion the same way.
        let shifted = HeightMap::from_fn(n, n, |x, y| bowl((x + n / 2) % n, (y + n / 2) % n));
        let ao2 = ambient_occlusion(&shifted, &o).unwrap();
        for y in 0..n {
            for x in 0..n {
                let a = ao[(((y + n / 2) % n) * n + (x + n / 2) % n) as usize];
                assert!((a - ao2[(y * n + x) as usize]).abs() < 1e-5, "({x}, {y})");
            }
        }
    }

    #[test]
    fn bad_options_are_errors() {
        let h = HeightMap::from_fn(4, 4, |_, _| 0.0);
        for o in [
            OcclusionOptions {
                strength: 0.0,
                ..opts(Edge::Wrap)
            },
            OcclusionOptions {
                strength: f32::NAN,
                ..opts(Edge::Wrap)
            },
            OcclusionOptions {
                radius: 0,
                ..opts(Edge::Wrap)
            },
            OcclusionOptions {
                directions: 0,
                ..opts(Edge::Wrap)
            },
            OcclusionOptions {
                directions: 1000,
                ..opts(Edge::Wrap)
            },
        ] {
            assert!(ambient_occlusion(&h, &o).is_err());
        }
    }
}
