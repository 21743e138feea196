//! Mesh checks and the hand-over to parry3d (whose `TriMesh` builds the BVH).

use std::collections::HashMap;

use parry3d::math::Vector;
use parry3d::shape::TriMesh;
use tessera_mesh::Mesh;

use crate::{Error, Result};

/// Edges (by welded position) that more than two triangles share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonManifold {
    pub count: usize,
    /// All distinct edges.
    pub edges: usize,
    /// One of them, `(a, b)`.
    pub example: Option<(glam::Vec3, glam::Vec3)>,
}

/// Counts the non-manifold edges of `mesh`.
pub fn non_manifold_edges(mesh: &Mesh) -> NonManifold {
    // Weld positions within 1e-6 of the extent so that UV seams and poles (split vertices) are
    // not counted; triangles that collapse when welded are skipped.
    let (lo, hi) = mesh.bounds().unwrap_or_default();
    let cell = ((hi - lo).max_element() * 1e-6).max(f32::MIN_POSITIVE);
    let mut id: HashMap<[i64; 3], u32> = HashMap::new();
    let weld: Vec<u32> = mesh
        .positions
        .iter()
        .map(|p| {
            let n = id.len() as u32;
            *id.entry(((*p - lo) / cell).round().as_i64vec3().to_array())
                .or_insert(n)
        })
        .collect();
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in mesh.triangles() {
        let w = t.map(|i| weld[i as usize]);
        if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (w[k], w[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut first = None;
    let mut count = 0;
    for (&(a, b), &n) in &edges {
        if n > 2 {
            count += 1;
            if first.is_none() {
                let pa = mesh.positions[weld.iter().position(|&w| w == a).unwrap_or(0)];
                let pb = mesh.positions[weld.iter().position(|&w| w == b).unwrap_or(0)];
                first = Some((pa, pb));
            }
        }
    }
    NonManifold {
        count,
        edges: edges.len(),
        example: first,
    }
}

/// A parry3d triangle mesh (BVH inside) with the same triangle order as `mesh.triangles()`.
pub fn to_parry(mesh: &Mesh, what: &str) -> Result<TriMesh> {
    mesh.validate()?;
    let tris = mesh.triangles();
    if tris.is_empty() {
        return Err(Error::Invalid(format!(
            "the {what} mesh has no triangles: export a triangle mesh (points and lines cannot be baked)"
        )));
    }
    let verts: Vec<Vector> = mesh.positions.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect();
    TriMesh::new(verts, tris).map_err(|e| Error::Invalid(format!("the {what} mesh: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera_mesh::generate;

    #[test]
    fn closed_meshes_are_manifold_and_a_fin_is_not() {
        assert_eq!(non_manifold_edges(&generate::uv_sphere(1.0, 16, 8)).count, 0);
        assert_eq!(non_manifold_edges(&generate::cube(1.0)).count, 0);
        let mut m = generate::grid(glam::Vec2::ONE, [1, 1], glam::Vec2::ONE);
        // A third triangle on the grid's diagonal.
        let n = m.positions.len() as u32;
        let (a, c) = (m.indices[0], m.indices[2]);
        m.positions.push(glam::Vec3::Y);
        m.normals.push(glam::Vec3::Z);
        m.uvs.push(glam::Vec2::ZERO);
        m.indices.extend([a, c, n]);
        let r = non_manifold_edges(&m);
        assert_eq!((r.count, r.edges), (1, 7));
        assert!(r.example.is_some());
    }
}
