//! The default ray reach of a bake, measured from the meshes themselves: how far the high
//! surface lies above and below the low one, along the low mesh's interpolated normal (the
//! direction the bake's rays travel), plus a margin. A fixed fraction of the diagonal misses
//! detail taller than it (a bump field 3% of the diagonal high against a 2% default misses
//! every peak); a measured reach reaches every part of the high surface that lies over the low.

use glam::Vec3;
use parry3d::math::Vector;
use parry3d::query::PointQueryWithLocation;
use rayon::prelude::*;
use tessera_mesh::Mesh;

use crate::hausdorff::samples;
use crate::topology::to_parry;
use crate::Result;

/// Relative margin on top of the measured distances.
pub const REACH_MARGIN: f32 = 0.1;
/// The least reach, as a fraction of the low mesh's diagonal: coincident meshes still start
/// their rays clear of the surface.
pub const MIN_RELATIVE_REACH: f32 = 0.002;
/// The most reach, as a fraction of the diagonal: a high part far from the low mesh (nothing
/// over it to bake into) must not make every ray long enough to hit the far side of the model.
pub const MAX_RELATIVE_REACH: f32 = 0.25;
/// At most this many high-surface samples are measured (vertices first, then surface points).
const MAX_SAMPLES: usize = 400_000;

/// A measured reach, in world units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// Ray start above the low surface: the largest height of the high surface over it, plus
    /// the margin.
    pub front: f32,
    /// How far below the low surface rays go: the largest depth, plus the margin.
    pub back: f32,
    /// The largest measured height and depth themselves (before margin and limits).
    pub measured_front: f32,
    pub measured_back: f32,
    /// Whether [`MAX_RELATIVE_REACH`] cut a measurement short.
    pub capped: bool,
    pub samples: usize,
}

/// Measures [`Reach`] from the high mesh's vertices and area-uniform surface points projected
/// onto the low mesh.
pub fn measure_reach(high: &Mesh, low: &Mesh) -> Result<Reach> {
    let low_bvh = to_parry(low, "low")?;
    let tris = low.triangles();
    let (lo, hi) = low.bounds().unwrap_or_default();
    let diagonal = (hi - lo).length();
    let face = high
        .positions
        .len()
        .min(MAX_SAMPLES.saturating_sub(high.positions.len()));
    let mut pts = samples(high, face);
    pts.truncate(MAX_SAMPLES);
    let signed: Vec<f32> = pts
        .par_iter()
        .map(|&q| {
            let (proj, (t, loc)) = low_bvh.project_local_point_and_get_location(Vector::new(q.x, q.y, q.z), false);
            let p = Vec3::new(proj.point.x, proj.point.y, proj.point.z);
            let d = q - p;
            let len = d.length();
            if !len.is_finite() || len == 0.0 {
                return 0.0;
            }
            let tri = tris[t as usize];
            let w = loc.barycentric_coordinates().unwrap_or([1.0 / 3.0; 3]);
            let n: Vec3 = tri.iter().zip(w).map(|(&i, w)| low.normals[i as usize] * w).sum();
            let n = n.normalize_or(Vec3::Z);
            // Distance along the ray direction n to reach q from the surface (the ray meets
            // q's height at len / cos θ; a near-tangent offset counts as at most twice len).
            let cos = d.dot(n) / len;
            let along = len / cos.abs().max(0.5);
            if cos >= 0.0 {
                along
            } else {
                -along
            }
        })
        .collect();
    let measured_front = signed.iter().copied().fold(0.0f32, f32::max);
    let measured_back = signed.iter().copied().fold(0.0f32, |a, s| a.max(-s));
    let limit = |m: f32| {
        let r = (m * (1.0 + REACH_MARGIN) + diagonal * MIN_RELATIVE_REACH).max(diagonal * MIN_RELATIVE_REACH);
        (r.min(diagonal * MAX_RELATIVE_REACH), r > diagonal * MAX_RELATIVE_REACH)
    };
    let (front, cf) = limit(measured_front);
    let (back, cb) = limit(measured_back);
    Ok(Reach {
        front,
        back,
        measured_front,
        measured_back,
        capped: cf || cb,
        samples: pts.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera_mesh::generate;

    #[test]
    fn a_bump_field_is_measured_above_and_a_dent_below() {
        let low = generate::grid(glam::Vec2::ONE, [4, 4], glam::Vec2::ONE);
        let up = low.normals[0];
        for (amp, sign) in [(0.03f32, 1.0f32), (0.01, -1.0), (0.1, 1.0)] {
            let mut high = generate::grid(glam::Vec2::ONE, [64, 64], glam::Vec2::ONE);
            for p in high.positions.iter_mut() {
                let (x, y) = (p.x + 0.5, p.z + 0.5);
                let bump = (3.0 * std::f32::consts::TAU * x).sin() * (3.0 * std::f32::consts::TAU * y).sin();
                *p += up * sign * amp * bump.max(0.0);
            }
            let r = measure_reach(&high, &low).unwrap();
            let (m, other) = if sign > 0.0 {
                (r.measured_front, r.measured_back)
            } else {
                (r.measured_back, r.measured_front)
            };
            // The sampled peak is within a grid step of the true one.
            assert!((m - amp).abs() < amp * 0.05, "{amp} {sign}: {r:?}");
            assert!(other < 1e-5, "{r:?}");
            assert!(r.front > r.measured_front && r.back > r.measured_back);
            assert!(!r.capped);
        }
    }

    #[test]
    fn far_parts_are_capped() {
        let low = generate::grid(glam::Vec2::ONE, [2, 2], glam::Vec2::ONE);
        let mut high = low.clone();
        let up = low.normals[0];
        high.positions.iter_mut().for_each(|p| *p += up * 5.0);
        let r = measure_reach(&high, &low).unwrap();
        assert!(r.capped);
        let diag = 2f32.sqrt();
        assert!((r.front - diag * MAX_RELATIVE_REACH).abs() < 1e-5, "{r:?}");
    }
}
