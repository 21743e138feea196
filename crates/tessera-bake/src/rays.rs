//! Ray casts against the high mesh: parry3d's BVH over its triangles (`TriMesh`), built once
//! per bake; closest hits, either side, for the normal rays, any hit for occlusion.
//!
//! obvhs's eight-wide BVH was faster here (a 2048² bake of 101,250 triangles in 1.04 s against
//! 1.20 s), but its builder makes trees deeper than its fixed traversal stack from some inputs
//! (found by `tests/gpu/fuzz.rs`: its debug build asserts, and the traversal has no room), so it
//! is not used: no input may crash a bake.

use glam::Vec3;
use parry3d::math::Vector;
use parry3d::query::{Ray, RayCast};
use parry3d::shape::TriMesh;

use crate::Result;

/// The BVH over the high mesh's triangles.
pub struct Caster {
    mesh: TriMesh,
}

/// The closest hit along a ray.
#[derive(Debug, Clone, Copy)]
pub struct Hit {
    /// Distance along the (unit) direction.
    pub t: f32,
    /// Index of the triangle hit.
    pub triangle: usize,
    /// The triangle's unit geometric normal, facing the ray's origin.
    pub normal: Vec3,
}

fn v(p: Vec3) -> Vector {
    Vector::new(p.x, p.y, p.z)
}

impl Caster {
    /// The BVH of `mesh` (validated, with at least one triangle: see [`crate::to_parry`]).
    pub fn new(mesh: &tessera_mesh::Mesh, what: &str) -> Result<Caster> {
        Ok(Caster {
            mesh: crate::to_parry(mesh, what)?,
        })
    }

    /// The closest triangle within `t_max` of `origin` along `dir` (unit), either side.
    pub fn cast(&self, origin: Vec3, dir: Vec3, t_max: f32) -> Option<Hit> {
        let hit = self
            .mesh
            .cast_local_ray_and_get_normal(&Ray::new(v(origin), v(dir)), t_max, false)?;
        Some(Hit {
            t: hit.time_of_impact,
            triangle: hit.subshape as usize,
            normal: Vec3::new(hit.normal.x, hit.normal.y, hit.normal.z),
        })
    }

    /// Whether anything lies within `t_max` of `origin` along `dir` (unit).
    pub fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        self.mesh
            .cast_local_ray(&Ray::new(v(origin), v(dir)), t_max, false)
            .is_some()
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
