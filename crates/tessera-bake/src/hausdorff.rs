//! Two-sided Hausdorff distance between meshes, sampled as Metro/MeshLab do: every vertex plus
//! area-uniform points on the faces of one mesh, each projected onto the other.

use glam::Vec3;
use parry3d::math::Vector;
use parry3d::query::PointQuery;
use rayon::prelude::*;
use tessera_mesh::Mesh;

use crate::topology::to_parry;
use crate::Result;

/// Distances from the samples of one mesh to the surface of the other.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Directed {
    pub samples: usize,
    pub mean: f32,
    pub rms: f32,
    pub max: f32,
}

/// Both directions and their combination.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hausdorff {
    pub a_to_b: Directed,
    pub b_to_a: Directed,
}

impl Hausdorff {
    /// The Hausdorff distance: the larger of the two directed maxima.
    pub fn max(&self) -> f32 {
        self.a_to_b.max.max(self.b_to_a.max)
    }

    /// The mean over all samples of both directions.
    pub fn mean(&self) -> f32 {
        let (na, nb) = (self.a_to_b.samples as f32, self.b_to_a.samples as f32);
        (self.a_to_b.mean * na + self.b_to_a.mean * nb) / (na + nb).max(1.0)
    }
}

/// Vertices plus `face_samples` area-uniform points (a fixed low-discrepancy sequence, so runs
/// repeat exactly).
pub fn samples(mesh: &Mesh, face_samples: usize) -> Vec<Vec3> {
    let tris = mesh.triangles();
    let mut out: Vec<Vec3> = mesh.positions.clone();
    let areas: Vec<f64> = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            (b - a).cross(c - a).length() as f64 * 0.5
        })
        .collect();
    let total: f64 = areas.iter().sum();
    if total <= 0.0 || face_samples == 0 {
        return out;
    }
    // Walk the cumulative area with a stratified sequence; in-triangle points from R2.
    let mut acc = 0.0;
    let mut k = 0usize;
    for (t, a) in tris.iter().zip(&areas) {
        acc += a;
        let end = ((acc / total) * face_samples as f64).round() as usize;
        let [p0, p1, p2] = t.map(|i| mesh.positions[i as usize]);
        while k < end.min(face_samples) {
            let (g1, g2) = (0.754_877_7_f64, 0.569_840_3_f64);
            let (mut r1, mut r2) = (
                (0.5 + g1 * k as f64).fract() as f32,
                (0.5 + g2 * k as f64).fract() as f32,
            );
            if r1 + r2 > 1.0 {
                (r1, r2) = (1.0 - r1, 1.0 - r2);
            }
            out.push(p0 + (p1 - p0) * r1 + (p2 - p0) * r2);
            k += 1;
        }
    }
    out
}

fn directed(from: &Mesh, to: &parry3d::shape::TriMesh, face_samples: usize) -> Directed {
    let pts = samples(from, face_samples);
    let d: Vec<f32> = pts
        .par_iter()
        .map(|p| {
            let q = Vector::new(p.x, p.y, p.z);
            let proj = to.project_local_point(q, false);
            (proj.point - q).length()
        })
        .collect();
    let n = d.len().max(1) as f64;
    Directed {
        samples: d.len(),
        mean: (d.iter().map(|&v| v as f64).sum::<f64>() / n) as f32,
        rms: (d.iter().map(|&v| (v as f64).powi(2)).sum::<f64>() / n).sqrt() as f32,
        max: d.iter().copied().fold(0.0, f32::max),
    }
}

/// The two-sided Hausdorff distance, with `face_samples` surface points per direction on top of
/// each mesh's vertices.
pub fn hausdorff(a: &Mesh, b: &Mesh, face_samples: usize) -> Result<Hausdorff> {
    let (ta, tb) = (to_parry(a, "first")?, to_parry(b, "second")?);
    Ok(Hausdorff {
        a_to_b: directed(a, &tb, face_samples),
        b_to_a: directed(b, &ta, face_samples),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera_mesh::generate;

    #[test]
    fn identical_meshes_are_zero_apart() {
        let m = generate::uv_sphere(1.0, 16, 8);
        let h = hausdorff(&m, &m, 2000).unwrap();
        assert!(h.max() < 1e-5, "{h:?}");
    }

    #[test]
    fn concentric_spheres_are_their_radius_difference_apart() {
        let mut a = generate::uv_sphere(1.0, 64, 32);
        let b = a.clone();
        a.transform(glam::Mat4::from_scale(Vec3::splat(1.1)));
        let h = hausdorff(&a, &b, 20_000).unwrap();
        // The faceted spheres are within their chord error (1 − cos(π/64) ≈ 0.0012) of 0.1.
        assert!((h.max() - 0.1).abs() < 0.01, "{h:?}");
        assert!((h.mean() - 0.1).abs() < 0.005, "{h:?}");
    }

    #[test]
    fn samples_are_area_uniform() {
        // A 1×1 and a 3×1 quad side by side: three times the samples on the larger.
        let mut m = generate::grid(glam::Vec2::new(4.0, 1.0), [4, 1], glam::Vec2::ONE);
        m.positions.iter_mut().for_each(|p| p.x += 2.0); // x in 0..4
        let s = samples(&m, 4000);
        let right = s[m.positions.len()..].iter().filter(|p| p.x > 1.0).count();
        assert!((right as f32 / 4000.0 - 0.75).abs() < 0.01, "{right}");
    }
}
