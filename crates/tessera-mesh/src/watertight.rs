//! Per-patch data for watertight displacement: dominant edges and corners (Castaño, "Watertight
//! Tessellation using Dominant Edges and Corners", NVIDIA 2008).
//!
//! Two patches that share an edge in space may still disagree about it: at a hard edge each has
//! its own normal, at a UV seam its own texture coordinates. Displacing each by its own data
//! opens a crack. So every edge and every corner gets one **owner**, the lowest-numbered patch
//! that uses it, and each patch carries, for its edges and corners, the owner's UVs. The domain
//! stage samples the height map there, so both patches read the same texels. Positions that
//! coincide share one **displacement direction**, the average of their distinct normals, scaled
//! so that a displacement `d` moves the surface `d` along each face's own normal (a cube's edge
//! moves by `(1, 1, 0)·d`, its corner by `(1, 1, 1)·d`); shading keeps the split normals.
//!
//! [`weld_positions`] first snaps positions that are meant to coincide (a UV sphere's seam,
//! computed as `cos 2π`, misses `cos 0` by an ulp) onto one value, so that "the same point"
//! is bitwise the same.

use std::collections::HashMap;

use glam::{Vec2, Vec3, Vec4};

use crate::{Mesh, Topology};

/// The largest stretch a shared direction may get (normals more than about 150° apart). Beyond
/// it the surface folds onto itself whatever the direction.
pub const MAX_DIRECTION_SCALE: f32 = 4.0;

/// What the domain stage reads for one patch (`PatchRecord` in `patch.tese`, std430, 160 bytes).
///
/// Corners are the patch's control points (`0..3` for quads, `0..2` for triangles). Edges are
/// in the order the domain stage walks them: quads (0,1), (3,2), (0,3), (1,2); triangles (1,2),
/// (0,2), (0,1). Unused slots of a triangle patch are zero.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PatchRecord {
    /// Per corner: xyz the shared displacement direction (unit, object space), w its scale.
    pub direction: [Vec4; 4],
    /// Per corner: the corner owner's UV.
    pub corner_uv: [Vec2; 4],
    /// Per edge: the edge owner's UV at the edge's first corner (xy) and second corner (zw), in
    /// this patch's orientation.
    pub edge_uv: [Vec4; 4],
}

impl PatchRecord {
    /// The record as the shader's std430 floats (40 of them).
    pub fn to_floats(&self) -> [f32; 40] {
        let mut f = [0.0f32; 40];
        for i in 0..4 {
            f[i * 4..i * 4 + 4].copy_from_slice(&self.direction[i].to_array());
            f[16 + i * 2..16 + i * 2 + 2].copy_from_slice(&self.corner_uv[i].to_array());
            f[24 + i * 4..24 + i * 4 + 4].copy_from_slice(&self.edge_uv[i].to_array());
        }
        f
    }
}

/// Corner pairs of each edge, in the domain stage's order.
pub fn patch_edges(topology: Topology) -> &'static [(usize, usize)] {
    match topology {
        Topology::QuadPatches => &[(0, 1), (3, 2), (0, 3), (1, 2)],
        Topology::Triangles | Topology::TrianglePatches => &[(1, 2), (0, 2), (0, 1)],
        Topology::Lines | Topology::Points => &[],
    }
}

/// Snaps positions closer than `tolerance` × the bounding-box diagonal onto the first of them;
/// returns how many moved. Chains do not accumulate: each position joins the first earlier
/// representative within reach, or becomes one.
pub fn weld_positions(mesh: &mut Mesh, tolerance: f32) -> usize {
    let Some((lo, hi)) = mesh.bounds() else {
        return 0;
    };
    let eps = ((hi - lo).length() * tolerance).max(f32::MIN_POSITIVE);
    let cell = |p: Vec3| ((p - lo) / eps).floor().as_ivec3();
    let mut grid: HashMap<glam::IVec3, Vec<Vec3>> = HashMap::new();
    let mut moved = 0;
    for p in mesh.positions.iter_mut() {
        let c = cell(*p);
        let mut found = None;
        'search: for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(reps) = grid.get(&(c + glam::IVec3::new(dx, dy, dz))) {
                        if let Some(r) = reps.iter().find(|r| r.distance(*p) <= eps) {
                            found = Some(*r);
                            break 'search;
                        }
                    }
                }
            }
        }
        match found {
            Some(r) => {
                if r != *p {
                    *p = r;
                    moved += 1;
                }
            }
            None => grid.entry(c).or_default().push(*p),
        }
    }
    moved
}

/// A position's bits: the identity of a point once positions are welded.
type Key = [u32; 3];

fn key(p: Vec3) -> Key {
    // +0.0 and −0.0 are the same point.
    (p + Vec3::ZERO).to_array().map(f32::to_bits)
}

/// The shared displacement direction of each vertex: the average of the distinct normals of all
/// vertices at its (bitwise) position, with the scale that keeps each face's own displacement
/// (see the module docs). A position with one normal keeps it (the first, where seam vertices
/// differ by rounding), with scale 1; opposite
/// normals (a two-sided sheet) keep the vertex's own.
pub fn displacement_directions(mesh: &Mesh) -> Vec<Vec4> {
    let mut groups: HashMap<[u32; 3], Vec<Vec3>> = HashMap::new();
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        let g = groups.entry(key(*p)).or_default();
        if !g.iter().any(|m| m.dot(*n) > 0.9999) {
            g.push(*n);
        }
    }
    mesh.positions
        .iter()
        .zip(&mesh.normals)
        .map(|(p, n)| {
            let normals = &groups[&key(*p)];
            if normals.len() <= 1 {
                // One normal (up to rounding, as along a sphere's seam): the first vertex's,
                // for every vertex there.
                return normals[0].extend(1.0);
            }
            let sum: Vec3 = normals.iter().copied().sum();
            let Some(d) = sum.try_normalize() else {
                return n.extend(1.0);
            };
            let min_cos = normals.iter().map(|m| d.dot(*m)).fold(1.0f32, f32::min);
            if min_cos <= 1.0 / MAX_DIRECTION_SCALE {
                // Normals too far apart for one direction to serve them all.
                return d.extend(MAX_DIRECTION_SCALE);
            }
            d.extend(1.0 / min_cos)
        })
        .collect()
}

/// Dominant UVs and shared directions for every patch of `mesh` (quad or triangle patches).
/// Positions must already coincide bitwise where they are meant to ([`weld_positions`]).
pub fn patch_records(mesh: &Mesh) -> Vec<PatchRecord> {
    let cps = mesh.topology.vertices_per_primitive();
    let edges = patch_edges(mesh.topology);
    let dirs = displacement_directions(mesh);
    // Owners: the first patch to use a corner (by position) or an edge (by its two positions).
    let mut corner_owner: HashMap<Key, Vec2> = HashMap::new();
    // Per edge (its two keys, sorted): the owner's UV at each end.
    let mut edge_owner: HashMap<(Key, Key), [(Key, Vec2); 2]> = HashMap::new();
    for patch in mesh.indices.chunks_exact(cps) {
        for &v in patch {
            corner_owner
                .entry(key(mesh.positions[v as usize]))
                .or_insert(mesh.uvs[v as usize]);
        }
        for &(a, b) in edges {
            let (va, vb) = (patch[a] as usize, patch[b] as usize);
            let (ka, kb) = (key(mesh.positions[va]), key(mesh.positions[vb]));
            if ka == kb {
                continue; // a degenerate edge: nothing to share
            }
            let k = if ka < kb { (ka, kb) } else { (kb, ka) };
            edge_owner.entry(k).or_insert([(ka, mesh.uvs[va]), (kb, mesh.uvs[vb])]);
        }
    }
    mesh.indices
        .chunks_exact(cps)
        .map(|patch| {
            let mut r = PatchRecord::default();
            for (c, &v) in patch.iter().enumerate() {
                let k = key(mesh.positions[v as usize]);
                r.direction[c] = dirs[v as usize];
                r.corner_uv[c] = corner_owner[&k];
            }
            for (e, &(a, b)) in edges.iter().enumerate() {
                let (va, vb) = (patch[a] as usize, patch[b] as usize);
                let (ka, kb) = (key(mesh.positions[va]), key(mesh.positions[vb]));
                let (ua, ub) = if ka == kb {
                    // A degenerate edge (a UV sphere's pole) is one point in space: it samples
                    // one UV along its length, or it would open into a loop.
                    (corner_owner[&ka], corner_owner[&ka])
                } else {
                    let owner = &edge_owner[&if ka < kb { (ka, kb) } else { (kb, ka) }];
                    let at = |k: Key| if owner[0].0 == k { owner[0].1 } else { owner[1].1 };
                    (at(ka), at(kb))
                };
                r.edge_uv[e] = Vec4::new(ua.x, ua.y, ub.x, ub.y);
            }
            r
        })
        .collect()
}

/// Records that ignore sharing: each patch's own UVs and normals, as displacement behaved
/// before this module. The positive control of the watertightness tests.
pub fn own_records(mesh: &Mesh) -> Vec<PatchRecord> {
    let cps = mesh.topology.vertices_per_primitive();
    let edges = patch_edges(mesh.topology);
    mesh.indices
        .chunks_exact(cps)
        .map(|patch| {
            let mut r = PatchRecord::default();
            for (c, &v) in patch.iter().enumerate() {
                r.direction[c] = mesh.normals[v as usize].extend(1.0);
                r.corner_uv[c] = mesh.uvs[v as usize];
            }
            for (e, &(a, b)) in edges.iter().enumerate() {
                let (ua, ub) = (mesh.uvs[patch[a] as usize], mesh.uvs[patch[b] as usize]);
                r.edge_uv[e] = Vec4::new(ua.x, ua.y, ub.x, ub.y);
            }
            r
        })
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::generate;

    /// A mesh as the tessellated path prepares it: triangles as patches, positions welded.
    pub(crate) fn as_patches(mut m: Mesh) -> Mesh {
        if m.topology == Topology::Triangles {
            m.topology = Topology::TrianglePatches;
        }
        weld_positions(&mut m, 1e-6);
        m
    }

    /// For every pair of patches that share a point, the data they use there agrees.
    fn assert_shared_data_agrees(m: &Mesh, records: &[PatchRecord]) {
        let cps = m.topology.vertices_per_primitive();
        let edges = patch_edges(m.topology);
        let mut corners: HashMap<[u32; 3], (Vec2, Vec4)> = HashMap::new();
        let mut edge_uvs: HashMap<([u32; 3], [u32; 3]), (Vec2, Vec2)> = HashMap::new();
        for (patch, r) in m.indices.chunks_exact(cps).zip(records) {
            for (c, &v) in patch.iter().enumerate() {
                let k = key(m.positions[v as usize]);
                let seen = *corners.entry(k).or_insert((r.corner_uv[c], r.direction[c]));
                assert_eq!(seen, (r.corner_uv[c], r.direction[c]), "corner at {k:?}");
            }
            for (e, &(a, b)) in edges.iter().enumerate() {
                let (ka, kb) = (key(m.positions[patch[a] as usize]), key(m.positions[patch[b] as usize]));
                let uv = r.edge_uv[e];
                let (ua, ub) = (Vec2::new(uv.x, uv.y), Vec2::new(uv.z, uv.w));
                if ka == kb {
                    assert_eq!(ua, ub, "a degenerate edge samples one UV");
                    continue;
                }
                let (k, pair) = if ka < kb {
                    ((ka, kb), (ua, ub))
                } else {
                    ((kb, ka), (ub, ua))
                };
                let seen = *edge_uvs.entry(k).or_insert(pair);
                assert_eq!(seen, pair, "edge {k:?}");
            }
        }
    }

    #[test]
    fn cube_edges_and_corners_have_one_owner_and_mitred_directions() {
        let m = as_patches(generate::cube(2.0));
        let r = patch_records(&m);
        assert_eq!(r.len(), 12);
        assert_shared_data_agrees(&m, &r);
        // Every cube vertex is a corner of three faces: direction (±1, ±1, ±1)/√3, scale √3.
        for (p, d) in m.positions.iter().zip(displacement_directions(&m)) {
            let want = p.signum() / 3f32.sqrt();
            assert!(d.truncate().distance(want) < 1e-6, "{p} → {d}");
            assert!((d.w - 3f32.sqrt()).abs() < 1e-5);
            // d·scale projects to exactly 1 on each face normal.
            for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                let n = axis * p.dot(axis).signum();
                assert!((d.truncate().dot(n) * d.w - 1.0).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn the_owner_is_the_first_patch_and_the_others_take_its_uvs() {
        // Two triangles sharing edge (1,0,0)–(0,1,0), each with its own UVs there.
        let mut m = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)],
            normals: vec![Vec3::Z; 6],
            uvs: vec![
                Vec2::ZERO,
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 1.0),
                Vec2::new(5.0, 5.0),
                Vec2::new(6.0, 6.0),
                Vec2::new(7.0, 7.0),
            ],
            indices: vec![0, 1, 2, 3, 5, 4],
            topology: Topology::TrianglePatches,
            ..Default::default()
        };
        weld_positions(&mut m, 1e-6);
        let r = patch_records(&m);
        assert_shared_data_agrees(&m, &r);
        // Patch 1's edge (0,1) runs from vertex 3 (at X) to vertex 5; its edge (0,2) from 3 to 4
        // (at Y) is the shared one, and carries patch 0's UVs (1,0) → (0,1).
        assert_eq!(r[1].edge_uv[1], Vec4::new(1.0, 0.0, 0.0, 1.0));
        // Its unshared edge keeps its own UVs.
        assert_eq!(r[1].edge_uv[0], Vec4::new(7.0, 7.0, 6.0, 6.0));
        assert_eq!(r[1].corner_uv[0], Vec2::new(1.0, 0.0));
        assert_eq!(r[1].corner_uv[1], Vec2::new(7.0, 7.0));
        // Flat: every direction is the normal itself.
        assert!(r
            .iter()
            .all(|p| p.direction[..3].iter().all(|d| *d == Vec4::new(0.0, 0.0, 1.0, 1.0))));
    }

    #[test]
    fn smooth_meshes_keep_their_normals_and_seams_agree() {
        for m in [
            generate::uv_sphere(1.0, 24, 12),
            generate::torus(1.0, 0.3, 24, 12),
            generate::cylinder(0.5, 1.0, 16),
        ] {
            let m = as_patches(m);
            let r = patch_records(&m);
            assert_shared_data_agrees(&m, &r);
            for (n, d) in m.normals.iter().zip(displacement_directions(&m)) {
                assert!(d.w >= 1.0 && d.w <= MAX_DIRECTION_SCALE);
                assert!(d.truncate().is_finite());
                if d.w == 1.0 {
                    assert!(d.truncate().dot(*n) > 0.9999);
                }
            }
        }
        let m = as_patches(generate::grid_quad_patches(Vec2::new(2.0, 2.0), [3, 3], Vec2::ONE));
        let r = patch_records(&m);
        assert_shared_data_agrees(&m, &r);
        assert_eq!(r[0].edge_uv.len(), 4);
    }

    #[test]
    fn welding_snaps_near_points_and_leaves_distinct_ones() {
        let mut m = Mesh {
            positions: vec![
                Vec3::ZERO,
                Vec3::new(1e-8, 0.0, 0.0),
                Vec3::X,
                Vec3::new(1.0, 1e-3, 0.0),
            ],
            normals: vec![Vec3::Z; 4],
            uvs: vec![Vec2::ZERO; 4],
            ..Default::default()
        };
        assert_eq!(weld_positions(&mut m, 1e-6), 1);
        assert_eq!(m.positions[1], Vec3::ZERO);
        assert_eq!(m.positions[3], Vec3::new(1.0, 1e-3, 0.0));
        // The sphere's seam (cos 2π ≠ cos 0) is welded.
        let mut s = generate::uv_sphere(1.0, 24, 12);
        let before = s.positions.clone();
        weld_positions(&mut s, 1e-6);
        assert!(s.positions.iter().zip(&before).all(|(a, b)| a.distance(*b) < 1e-5));
    }

    #[test]
    fn opposite_normals_keep_their_own_and_sharp_folds_are_bounded() {
        let m = Mesh {
            positions: vec![Vec3::ZERO, Vec3::ZERO, Vec3::X, Vec3::X],
            normals: vec![Vec3::Z, -Vec3::Z, Vec3::Z, Vec3::new(0.0, 0.1, -1.0).normalize()],
            uvs: vec![Vec2::ZERO; 4],
            ..Default::default()
        };
        let d = displacement_directions(&m);
        assert_eq!(d[0], Vec4::new(0.0, 0.0, 1.0, 1.0));
        assert_eq!(d[1], Vec4::new(0.0, 0.0, -1.0, 1.0));
        assert_eq!(d[2].w, MAX_DIRECTION_SCALE);
        assert!(d[2].truncate().is_normalized());
    }

    #[test]
    fn own_records_ignore_sharing() {
        let m = as_patches(generate::cube(1.0));
        let r = own_records(&m);
        assert_eq!(r[0].direction[0].truncate(), m.normals[m.indices[0] as usize]);
        assert_ne!(r, patch_records(&m));
        let f = r[0].to_floats();
        assert_eq!(f[3], 1.0);
        assert_eq!(&f[16..18], &r[0].corner_uv[0].to_array());
    }
}
