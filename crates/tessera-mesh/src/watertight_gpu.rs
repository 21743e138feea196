//! The compact form of [`crate::watertight`]'s records, as the domain stage reads them: no
//! per-patch array at all, so nothing depends on `gl_PrimitiveID` (which lavapipe restarts every
//! 1,024 control points within one draw) and the cost scales with vertices and seams, not
//! patches.
//!
//! * One [`VertexRecord`] per vertex: the shared displacement direction and the corner owner's
//!   UV at its position. Both depend on the position only, so they can live on the vertex.
//! * One [`SeamEntry`] per patch edge whose UVs differ from its owner's, in an open-addressing
//!   hash table keyed by the edge's two (global) vertex indices. Every other edge's owner UVs
//!   are the patch's own: patches that share an edge with equal UVs need nothing.
//!
//! [`Compact::record`] rebuilds a patch's [`PatchRecord`] the way the shader does; the tests
//! check it against [`crate::watertight::patch_records`] for every patch.

use std::collections::HashMap;

use glam::{Vec2, Vec4};

use crate::watertight::{displacement_directions, patch_edges, PatchRecord};
use crate::Mesh;

/// Per vertex (`vec2 vertex_records[3 * i ..]` in `patch.tese`, 24 bytes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VertexRecord {
    /// xyz: the shared displacement direction (unit, object space); w: its scale.
    pub direction: Vec4,
    /// The corner owner's UV at this vertex's position.
    pub corner_uv: Vec2,
}

/// Bytes of one [`VertexRecord`] on the GPU.
pub const VERTEX_RECORD_BYTES: usize = 24;
/// Bytes of one [`SeamEntry`] slot on the GPU.
pub const SEAM_SLOT_BYTES: usize = 24;
/// The key of an empty hash slot.
pub const EMPTY_KEY: [u32; 2] = [u32::MAX, u32::MAX];

/// The owner's UVs for one edge of one patch, keyed by the patch's vertex indices there
/// (`key[0] < key[1]`; `uv[k]` is the owner's UV at vertex `key[k]`'s position).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeamEntry {
    pub key: [u32; 2],
    pub uv: [Vec2; 2],
}

/// What the domain stage reads for a whole scene's displaced meshes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Compact {
    pub vertices: Vec<VertexRecord>,
    pub seams: Vec<SeamEntry>,
}

/// The slot a key hashes to in a table of `mask + 1` slots (`patch.tese` computes the same).
pub fn seam_hash(key: [u32; 2], mask: u32) -> u32 {
    let h = key[0].wrapping_mul(0x9E37_79B1) ^ key[1].wrapping_mul(0x85EB_CA77).rotate_left(13);
    (h ^ (h >> 16)) & mask
}

impl Compact {
    /// Appends `mesh`'s records; returns the base its vertex indices are offset by (the draw's
    /// `patch_base`). With `own`, every patch keeps its own UVs and normals (the positive
    /// control of the watertightness tests: no direction is shared and no seam is recorded).
    pub fn push(&mut self, mesh: &Mesh, own: bool) -> u32 {
        let base = self.vertices.len() as u32;
        if own {
            self.vertices
                .extend(mesh.normals.iter().zip(&mesh.uvs).map(|(n, uv)| VertexRecord {
                    direction: n.extend(1.0),
                    corner_uv: *uv,
                }));
            return base;
        }
        let records = crate::watertight::patch_records(mesh);
        let dirs = displacement_directions(mesh);
        let cps = mesh.topology.vertices_per_primitive();
        let mut corner_uv = mesh.uvs.clone();
        for (patch, r) in mesh.indices.chunks_exact(cps).zip(&records) {
            for (c, &v) in patch.iter().enumerate() {
                corner_uv[v as usize] = r.corner_uv[c];
            }
        }
        self.vertices
            .extend(dirs.iter().zip(&corner_uv).map(|(d, uv)| VertexRecord {
                direction: *d,
                corner_uv: *uv,
            }));
        let mut seen: HashMap<[u32; 2], [Vec2; 2]> = HashMap::new();
        for (patch, r) in mesh.indices.chunks_exact(cps).zip(&records) {
            for (e, &(a, b)) in patch_edges(mesh.topology).iter().enumerate() {
                let (va, vb) = (patch[a], patch[b]);
                let (pa, pb) = (mesh.positions[va as usize], mesh.positions[vb as usize]);
                if pa == pb {
                    continue; // degenerate: the shader samples the corner UV along it
                }
                let owner = [
                    Vec2::new(r.edge_uv[e].x, r.edge_uv[e].y),
                    Vec2::new(r.edge_uv[e].z, r.edge_uv[e].w),
                ];
                let own = [mesh.uvs[va as usize], mesh.uvs[vb as usize]];
                if owner == own {
                    continue;
                }
                let (key, uv) = if va < vb {
                    ([va + base, vb + base], owner)
                } else {
                    ([vb + base, va + base], [owner[1], owner[0]])
                };
                seen.entry(key).or_insert(uv);
            }
        }
        let mut entries: Vec<SeamEntry> = seen.into_iter().map(|(key, uv)| SeamEntry { key, uv }).collect();
        entries.sort_by_key(|e| e.key);
        self.seams.extend(entries);
        base
    }

    /// The open-addressing table the shader probes: a power of two with at least twice the
    /// entries' slots (at least 2, so a probe always meets an empty slot), linear probing.
    pub fn seam_table(&self) -> Vec<Option<SeamEntry>> {
        let slots = (self.seams.len() * 2).next_power_of_two().max(2);
        let mask = slots as u32 - 1;
        let mut table: Vec<Option<SeamEntry>> = vec![None; slots];
        for e in &self.seams {
            let mut i = seam_hash(e.key, mask);
            while table[i as usize].is_some() {
                i = (i + 1) & mask;
            }
            table[i as usize] = Some(*e);
        }
        table
    }

    /// The owner UVs recorded for edge `(va, vb)` (global indices), looked up as the shader does.
    pub fn lookup(table: &[Option<SeamEntry>], va: u32, vb: u32) -> Option<[Vec2; 2]> {
        let mask = table.len() as u32 - 1;
        let key = if va < vb { [va, vb] } else { [vb, va] };
        let mut i = seam_hash(key, mask);
        for _ in 0..table.len() {
            match &table[i as usize] {
                None => return None,
                Some(e) if e.key == key => {
                    return Some(if va < vb { e.uv } else { [e.uv[1], e.uv[0]] });
                }
                Some(_) => i = (i + 1) & mask,
            }
        }
        None
    }

    /// Patch `patch`'s record as the domain stage rebuilds it from the compact form (`base`:
    /// what [`Compact::push`] returned for the mesh).
    pub fn record(&self, table: &[Option<SeamEntry>], mesh: &Mesh, base: u32, patch: usize) -> PatchRecord {
        let cps = mesh.topology.vertices_per_primitive();
        let idx = &mesh.indices[patch * cps..patch * cps + cps];
        let mut r = PatchRecord::default();
        for (c, &v) in idx.iter().enumerate() {
            let vr = self.vertices[(base + v) as usize];
            r.direction[c] = vr.direction;
            r.corner_uv[c] = vr.corner_uv;
        }
        for (e, &(a, b)) in patch_edges(mesh.topology).iter().enumerate() {
            let (va, vb) = (idx[a], idx[b]);
            let [ua, ub] = if mesh.positions[va as usize] == mesh.positions[vb as usize] {
                [r.corner_uv[a], r.corner_uv[a]]
            } else {
                Self::lookup(table, va + base, vb + base).unwrap_or([mesh.uvs[va as usize], mesh.uvs[vb as usize]])
            };
            r.edge_uv[e] = Vec4::new(ua.x, ua.y, ub.x, ub.y);
        }
        r
    }

    /// The vertex records as the shader's std430 `vec2` array (3 per vertex).
    pub fn vertex_floats(&self) -> Vec<f32> {
        let mut out = Vec::with_capacity(self.vertices.len().max(1) * 6);
        for v in &self.vertices {
            out.extend_from_slice(&v.direction.to_array());
            out.extend_from_slice(&v.corner_uv.to_array());
        }
        if out.is_empty() {
            out.resize(6, 0.0);
        }
        out
    }

    /// The seam table as the shader's std430 `uvec2` array (3 per slot: the key, the UV at its
    /// first vertex, the UV at its second; empty slots have key [`EMPTY_KEY`]).
    pub fn seam_words(&self) -> Vec<u32> {
        let table = self.seam_table();
        let mut out = Vec::with_capacity(table.len() * 6);
        for slot in &table {
            match slot {
                None => out.extend_from_slice(&[EMPTY_KEY[0], EMPTY_KEY[1], 0, 0, 0, 0]),
                Some(e) => {
                    out.extend_from_slice(&e.key);
                    for uv in e.uv {
                        out.extend(uv.to_array().map(f32::to_bits));
                    }
                }
            }
        }
        out
    }

    /// Bytes on the GPU: vertex records plus seam slots.
    pub fn gpu_bytes(&self) -> usize {
        self.vertices.len() * VERTEX_RECORD_BYTES + self.seam_table().len() * SEAM_SLOT_BYTES
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate;
    use crate::watertight::patch_records;
    use crate::watertight::tests::as_patches;

    /// A UV sphere whose right half mirrors the left's UVs (u → 1 − u past the middle), so a
    /// mirrored seam runs down both meridians.
    fn mirrored_sphere(segments: u32, rings: u32) -> Mesh {
        let mut m = generate::uv_sphere(1.0, segments, rings);
        for uv in m.uvs.iter_mut() {
            if uv.x > 0.5 {
                uv.x = 1.0 - uv.x;
            }
        }
        m
    }

    #[test]
    fn the_compact_form_rebuilds_every_patch_record_across_sizes_and_shapes() {
        let mut meshes: Vec<(String, Mesh)> = Vec::new();
        for (s, r) in [(3, 2), (7, 3), (16, 8), (18, 9), (24, 12), (33, 17), (64, 32)] {
            meshes.push((format!("sphere {s}x{r}"), generate::uv_sphere(1.0, s, r)));
            meshes.push((format!("torus {s}x{r}"), generate::torus(1.0, 0.3, s, r.max(3))));
            meshes.push((format!("mirrored sphere {s}x{r}"), mirrored_sphere(s, r)));
        }
        for s in [3, 5, 16, 64] {
            meshes.push((format!("cylinder {s}"), generate::cylinder(0.5, 1.0, s)));
        }
        meshes.push(("cube".into(), generate::cube(1.0)));
        meshes.push((
            "quad grid 7x5".into(),
            generate::grid_quad_patches(Vec2::new(2.0, 1.0), [7, 5], Vec2::ONE),
        ));
        // Several meshes in one table, as a scene has them.
        let mut compact = Compact::default();
        let mut bases = Vec::new();
        let meshes: Vec<(String, Mesh)> = meshes.into_iter().map(|(n, m)| (n, as_patches(m))).collect();
        for (_, m) in &meshes {
            bases.push(compact.push(m, false));
        }
        let table = compact.seam_table();
        assert!(table.len().is_power_of_two() && table.len() >= 2 * compact.seams.len());
        let mut patches = 0;
        for ((name, m), base) in meshes.iter().zip(bases) {
            let want = patch_records(m);
            for (i, w) in want.iter().enumerate() {
                assert_eq!(compact.record(&table, m, base, i), *w, "{name}: patch {i}");
            }
            patches += want.len();
        }
        assert!(patches > 10_000, "{patches}");
    }

    #[test]
    fn only_edges_whose_uvs_differ_are_recorded() {
        // A UV sphere records its seam meridian (one edge per ring) and, at each pole, the
        // edges that leave it (every pole triangle has its own UV at the pole): nothing else.
        let m = as_patches(generate::uv_sphere(1.0, 32, 16));
        let mut c = Compact::default();
        c.push(&m, false);
        assert_eq!(c.seams.len(), 16 + 2 * 32, "{}", c.seams.len());
        // A flat grid has no seam at all.
        let g = as_patches(generate::grid_quad_patches(Vec2::ONE, [9, 9], Vec2::ONE));
        let mut c = Compact::default();
        c.push(&g, false);
        assert!(c.seams.is_empty());
        assert_eq!(
            c.seam_table().len(),
            2,
            "an empty table still has an empty slot to stop a probe"
        );
        // Own records share nothing.
        let mut c = Compact::default();
        c.push(&m, true);
        assert!(c.seams.is_empty());
        assert_eq!(c.vertices[0].direction, m.normals[0].extend(1.0));
    }

    #[test]
    fn lookups_find_both_orientations_and_miss_cleanly() {
        let mut c = Compact::default();
        for k in 0..100u32 {
            c.seams.push(SeamEntry {
                key: [k * 7, k * 7 + 3],
                uv: [Vec2::splat(k as f32), Vec2::splat(k as f32 + 0.5)],
            });
        }
        let t = c.seam_table();
        for k in 0..100u32 {
            let f = Compact::lookup(&t, k * 7, k * 7 + 3).unwrap();
            assert_eq!(f, [Vec2::splat(k as f32), Vec2::splat(k as f32 + 0.5)]);
            let r = Compact::lookup(&t, k * 7 + 3, k * 7).unwrap();
            assert_eq!(r, [f[1], f[0]]);
            assert_eq!(Compact::lookup(&t, k * 7, k * 7 + 1), None);
        }
        let words = c.seam_words();
        assert_eq!(words.len(), t.len() * 6);
        assert_eq!(c.vertex_floats().len(), 6, "an empty mesh still binds one record");
    }

    #[test]
    fn at_a_million_patches_the_records_cost_less_than_the_mesh() {
        // 1,000 × 500 cells, two triangles each: 1,000,000 patches.
        let m = as_patches(generate::uv_sphere(1.0, 1000, 500));
        let patches = m.primitive_count();
        assert_eq!(patches, 1_000_000);
        let mut c = Compact::default();
        c.push(&m, false);
        // The mesh as uploaded: position, normal, UV, tangent per vertex; 32-bit indices.
        let mesh_bytes = m.positions.len() * (12 + 12 + 8 + 16) + m.indices.len() * 4;
        let per_patch = patches * 160;
        let compact = c.gpu_bytes();
        println!(
            "10^6 patches: per-patch records {:.1} MB; compact {:.1} MB ({} vertices, {} seam entries); mesh {:.1} MB",
            per_patch as f64 / 1e6,
            compact as f64 / 1e6,
            c.vertices.len(),
            c.seams.len(),
            mesh_bytes as f64 / 1e6
        );
        assert!(compact < mesh_bytes, "{compact} ≥ {mesh_bytes}");
    }
}
