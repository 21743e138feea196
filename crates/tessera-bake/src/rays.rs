//! Ray casts against the high mesh: Tessera's own BVH (`src/bvh/`) over its triangles,
//! built once per bake; closest hits, either side, for the normal rays, any hit for occlusion.
//!
//! Two crates were tried first and measured on the bake benchmark's 101,250-triangle pair at
//! 2048² (2 threads): parry3d's `TriMesh` (a best-first traversal with generic ray–box tests:
//! 1.20 s) and obvhs's eight-wide BVH (1.04 s, but its builder makes trees deeper than its fixed
//! traversal stack from some inputs, found by `tests/gpu/fuzz.rs`, so a bake could crash). The
//! BVH here bounds its depth by construction; `docs/measurements.md` has the numbers.

use glam::Vec3;

use crate::bvh::Bvh;
use crate::{Error, Result};

/// The BVH over the high mesh's triangles.
pub struct Caster {
    bvh: Bvh,
}

/// The closest hit along a ray.
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    /// Distance along the (unit) direction.
    pub t: f32,
    /// Index of the triangle hit.
    pub triangle: usize,
    /// The hit point's weights of that triangle's corners, in `mesh.triangles()` order.
    pub bary: Vec3,
    /// The triangle's unit geometric normal, facing the ray's origin.
    pub normal: Vec3,
}

impl Caster {
    /// The BVH of `mesh`, which must validate and have at least one triangle (`what` names it
    /// in the error).
    pub fn new(mesh: &tessera_mesh::Mesh, what: &str) -> Result<Caster> {
        mesh.validate()?;
        let tris: Vec<[Vec3; 3]> = mesh
            .triangles()
            .iter()
            .map(|t| t.map(|i| mesh.positions[i as usize]))
            .collect();
        if tris.is_empty() {
            return Err(Error::Invalid(format!(
                "the {what} mesh has no triangles: export a triangle mesh (points and lines cannot be baked)"
            )));
        }
        Ok(Caster { bvh: Bvh::new(&tris) })
    }

    /// The closest triangle within `t_max` of `origin` along `dir` (unit), either side.
    pub fn cast(&self, origin: Vec3, dir: Vec3, t_max: f32) -> Option<Hit> {
        let hit = self.bvh.closest(origin, dir, t_max)?;
        Some(Hit {
            t: hit.t,
            triangle: hit.triangle as usize,
            bary: hit.bary,
            normal: hit.normal,
        })
    }

    /// [`Caster::cast`] for four rays at once, faster where they are nearly parallel and
    /// close together; a lane with `t_max < 0` is idle and gets `None`.
    pub fn cast4(&self, origins: [Vec3; 4], dirs: [Vec3; 4], t_max: [f32; 4]) -> [Option<Hit>; 4] {
        self.bvh.closest4(origins, dirs, t_max).map(|h| {
            h.map(|hit| Hit {
                t: hit.t,
                triangle: hit.triangle as usize,
                bary: hit.bary,
                normal: hit.normal,
            })
        })
    }

    /// Whether anything lies within `t_max` of `origin` along `dir` (unit).
    pub fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        self.bvh.any(origin, dir, t_max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_hits_either_side_and_limits() {
        // Two parallel squares at z = 0 and z = 1, each two triangles.
        let p = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let mut positions = p.to_vec();
        positions.extend(p.map(|v| v + Vec3::Z));
        let mesh = tessera_mesh::Mesh {
            normals: vec![Vec3::Z; positions.len()],
            uvs: vec![glam::Vec2::ZERO; positions.len()],
            positions,
            indices: vec![0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7],
            ..Default::default()
        };
        let c = Caster::new(&mesh, "test").unwrap();
        let down = c.cast(Vec3::new(0.3, 0.6, 2.0), -Vec3::Z, 10.0).unwrap();
        assert!((down.t - 1.0).abs() < 1e-6 && down.triangle >= 2, "{down:?}");
        assert!(down.normal.abs_diff_eq(Vec3::Z, 1e-6) || down.normal.abs_diff_eq(-Vec3::Z, 1e-6));
        // From below: the back of the lower square is hit too.
        let up = c.cast(Vec3::new(0.7, 0.2, -1.0), Vec3::Z, 10.0).unwrap();
        assert!((up.t - 1.0).abs() < 1e-6 && up.triangle < 2, "{up:?}");
        assert!(
            c.cast(Vec3::new(0.3, 0.6, 2.0), -Vec3::Z, 0.5).is_none(),
            "beyond t_max"
        );
        assert!(c.cast(Vec3::new(3.0, 0.6, 2.0), -Vec3::Z, 10.0).is_none(), "beside");
        assert!(c.occluded(Vec3::new(0.3, 0.6, 0.5), Vec3::Z, 1.0));
        // Axis-aligned rays with negative zeros (what `-Vec3::Z` is) hit too.
        for d in [-Vec3::Z, Vec3::new(-0.0, 0.0, -1.0), Vec3::new(0.0, -0.0, -1.0)] {
            assert!(c.cast(Vec3::new(0.3, 0.6, 2.0), d, 10.0).is_some(), "{d:?}");
        }
        assert!(!c.occluded(Vec3::new(0.3, 0.6, 0.5), Vec3::Z, 0.4));
    }
}
