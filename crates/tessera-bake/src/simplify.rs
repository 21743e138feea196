//! Mesh simplification with meshoptimizer, weighted by UVs and normals.

use glam::Vec3;
use meshopt::{SimplifyOptions, VertexDataAdapter};
use tessera_mesh::{Mesh, Submesh, Topology};

use crate::{Error, Result};

/// How many triangles to keep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// A fraction of the input's triangles, in (0, 1].
    Ratio(f32),
    /// A triangle count for the whole mesh (shared among submeshes by their sizes).
    Triangles(usize),
}

/// What [`simplify`] aims for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimplifyDesc {
    pub target: Target,
    /// The largest error meshoptimizer may introduce, relative to the mesh's extent (1 = no
    /// limit; the triangle target decides).
    pub target_error: f32,
    /// Keep open borders (and the borders between submeshes) exactly where they are.
    pub lock_border: bool,
    /// Let collapses cross attribute seams (UV islands, hard normals), weighed by the attribute
    /// error. Models cut into many UV islands (scans, game assets) reach low ratios only so.
    pub permissive: bool,
    /// Weight of a UV difference in the error metric; UV seams and islands keep their shape.
    pub uv_weight: f32,
    /// Weight of a (unit) normal difference; creases survive.
    pub normal_weight: f32,
}

impl Default for SimplifyDesc {
    fn default() -> Self {
        SimplifyDesc {
            target: Target::Ratio(0.1),
            target_error: 1.0,
            lock_border: false,
            permissive: false,
            uv_weight: 1.0,
            normal_weight: 0.5,
        }
    }
}

/// The simplified mesh and what it cost.
#[derive(Debug, Clone)]
pub struct Simplified {
    /// Only the vertices still referenced, in first-use order; no tangents (the renderer and the
    /// baker generate them from the same method).
    pub mesh: Mesh,
    pub triangles_before: usize,
    pub triangles_after: usize,
    /// meshoptimizer's own error estimate, relative to the mesh extent, largest over submeshes.
    pub error_relative: f32,
    /// The same in world units.
    pub error_world: f32,
}

/// Simplifies each submesh of a triangle mesh toward the target.
pub fn simplify(mesh: &Mesh, desc: &SimplifyDesc) -> Result<Simplified> {
    let (before, ratio) = check(mesh, desc)?;
    let positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.to_array()).collect();
    let bytes: Vec<u8> = positions.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
    let adapter = VertexDataAdapter::new(&bytes, 12, 0).map_err(|e| Error::Invalid(format!("meshopt: {e}")))?;
    let (attributes, weights) = weighted_attributes(mesh, desc);
    let locks = vec![false; mesh.vertex_count()];
    let options = simplify_options(desc);
    let run = |src: &[u32], target: usize, err: &mut f32| {
        meshopt::simplify_with_attributes_and_locks(
            src,
            &adapter,
            &attributes,
            &weights,
            5 * 4,
            &locks,
            target,
            desc.target_error,
            options,
            Some(err),
        )
    };
    let submeshes = if mesh.submeshes.is_empty() {
        vec![Submesh {
            first_index: 0,
            index_count: mesh.indices.len() as u32,
            material: None,
        }]
    } else {
        mesh.submeshes.clone()
    };
    let mut indices = Vec::new();
    let mut out_sub = Vec::new();
    let mut worst = 0.0f32;
    for s in &submeshes {
        let src = &mesh.indices[s.first_index as usize..(s.first_index + s.index_count) as usize];
        let tris = src.len() / 3;
        let target = ((tris as f64 * ratio).round() as usize).max(1) * 3;
        let mut err = 0.0f32;
        let out = run(src, target, &mut err);
        worst = worst.max(err);
        out_sub.push(Submesh {
            first_index: indices.len() as u32,
            index_count: out.len() as u32,
            material: s.material,
        });
        indices.extend(out);
    }
    let scale = meshopt::simplify_scale(&adapter);
    let low = compact(mesh, indices, out_sub);
    let after = low.primitive_count();
    log::info!("simplified {before} → {after} triangles, error {worst:.5} (relative)");
    Ok(Simplified {
        mesh: low,
        triangles_before: before,
        triangles_after: after,
        error_relative: worst,
        error_world: worst * scale,
    })
}

/// Refuses what cannot be simplified; returns the triangle count and the target ratio.
fn check(mesh: &Mesh, desc: &SimplifyDesc) -> Result<(usize, f64)> {
    if mesh.topology != Topology::Triangles {
        return Err(Error::Invalid(format!(
            "the mesh is {:?}; simplify reads triangle meshes (glTF triangles)",
            mesh.topology
        )));
    }
    mesh.validate()?;
    let before = mesh.primitive_count();
    if before == 0 {
        return Err(Error::Invalid(
            "the mesh has no triangles: nothing to simplify (check that the file has a triangle mesh in its default scene)".into(),
        ));
    }
    let ratio = match desc.target {
        Target::Ratio(r) if r.is_finite() && r > 0.0 && r <= 1.0 => r as f64,
        Target::Ratio(r) => {
            return Err(Error::Invalid(format!(
                "--ratio {r}: use a fraction in (0, 1], e.g. 0.1"
            )));
        }
        Target::Triangles(0) => return Err(Error::Invalid("--triangles 0: keep at least one triangle".into())),
        Target::Triangles(n) => (n as f64 / before as f64).min(1.0),
    };
    if !(desc.target_error.is_finite() && desc.target_error >= 0.0) {
        return Err(Error::Invalid(format!(
            "--target-error {}: use a relative error ≥ 0 (0.01 = 1% of the mesh's extent)",
            desc.target_error
        )));
    }
    Ok((before, ratio))
}

/// UV (2) and normal (3) per vertex, and their weights.
fn weighted_attributes(mesh: &Mesh, desc: &SimplifyDesc) -> (Vec<f32>, [f32; 5]) {
    // UV (2) and normal (3) per vertex, weighted.
    let attributes: Vec<f32> = (0..mesh.vertex_count())
        .flat_map(|i| {
            let uv = mesh.uvs[i];
            let n = mesh.normals[i].normalize_or(Vec3::Z);
            [uv.x, uv.y, n.x, n.y, n.z]
        })
        .collect();
    let weights = [
        desc.uv_weight,
        desc.uv_weight,
        desc.normal_weight,
        desc.normal_weight,
        desc.normal_weight,
    ];
    (attributes, weights)
}

fn simplify_options(desc: &SimplifyDesc) -> SimplifyOptions {
    let mut options = SimplifyOptions::None;
    if desc.lock_border {
        options |= SimplifyOptions::LockBorder;
    }
    if desc.permissive {
        options |= SimplifyOptions::Permissive;
    }
    options
}

/// The simplified mesh with only the vertices its indices use, in first-use order.
fn compact(mesh: &Mesh, mut indices: Vec<u32>, submeshes: Vec<Submesh>) -> Mesh {
    // Keep only referenced vertices, in first-use order.
    let mut remap = vec![u32::MAX; mesh.vertex_count()];
    let mut low = Mesh {
        topology: Topology::Triangles,
        submeshes,
        ..Mesh::default()
    };
    for i in &mut indices {
        let v = *i as usize;
        if remap[v] == u32::MAX {
            remap[v] = low.positions.len() as u32;
            low.positions.push(mesh.positions[v]);
            low.normals.push(mesh.normals[v]);
            low.uvs.push(mesh.uvs[v]);
        }
        *i = remap[v];
    }
    low.indices = indices;
    low
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera_mesh::generate;

    #[test]
    fn reaches_the_ratio_and_keeps_attributes() {
        let m = generate::uv_sphere(1.0, 64, 32);
        let s = simplify(&m, &SimplifyDesc::default()).unwrap();
        assert_eq!(s.triangles_before, m.primitive_count());
        let want = m.primitive_count() / 10;
        assert!(
            s.triangles_after as f64 <= want as f64 * 1.1 && s.triangles_after as f64 >= want as f64 * 0.5,
            "{} triangles for a target of {want}",
            s.triangles_after
        );
        s.mesh.validate().unwrap();
        // Every kept vertex is one of the originals, attributes untouched.
        for (p, uv) in s.mesh.positions.iter().zip(&s.mesh.uvs) {
            assert!(m.positions.iter().zip(&m.uvs).any(|(q, w)| q == p && w == uv));
        }
        assert!(s.error_world > 0.0 && s.error_world < 0.2, "{}", s.error_world);
    }

    #[test]
    fn rejects_empty_and_bad_targets() {
        let empty = Mesh::default();
        assert!(simplify(&empty, &SimplifyDesc::default())
            .unwrap_err()
            .to_string()
            .contains("no triangles"));
        let m = generate::cube(1.0);
        for t in [
            Target::Ratio(0.0),
            Target::Ratio(f32::NAN),
            Target::Ratio(2.0),
            Target::Triangles(0),
        ] {
            let d = SimplifyDesc {
                target: t,
                ..Default::default()
            };
            assert!(simplify(&m, &d).is_err(), "{t:?}");
        }
    }
}
