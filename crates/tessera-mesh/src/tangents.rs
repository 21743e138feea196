//! Tangent frames, two ways.
//!
//! # The lecture's method
//! Per triangle, with edges `E1 = P1 − P0`, `E2 = P2 − P0` and UV deltas taken with
//! `V = 1 − v` (the lecture's OpenGL convention; glTF's v grows downward):
//!
//! ```text
//! [T; B] = inverse([ΔU1 ΔV1; ΔU2 ΔV2]) · [E1; E2]
//! ```
//!
//! Because V is flipped on the way in, `B` comes out as `−∂P/∂v`, the glTF shading bitangent,
//! and is never negated afterwards.
//!
//! * **Weighting.** Each triangle's `T` and `B` are normalised and added to its three corners,
//!   weighted by the corner's angle, so neither triangle size nor UV scale biases the sum and
//!   a fan of thin triangles does not outvote one wide one (the weighting MikkTSpace uses).
//! * **Degenerate triangles** contribute nothing: those whose UV determinant is below `1e−7` of
//!   the product of their UV edge lengths (the sine of the UV corner angle), and those without
//!   geometric area.
//! * **Mirrored UVs.** Each corner's handedness is `sign(dot(cross(N, T), B))`. Where the
//!   corners sharing a vertex disagree, the vertex is split: the negative corners get a copy.
//! * **Finishing.** `T` is made orthogonal to `N` (Gram–Schmidt); if that vanishes, `T` is
//!   rebuilt from `cross(B, N)`; if that vanishes too, the vertex gets a deterministic fallback
//!   perpendicular to `N` (from the world axis least aligned with it). `w = sign(dot(cross(N,
//!   T), B))`, `+1` when `B` is zero. No frame is ever NaN or zero.
//!
//! # MikkTSpace
//! Through the `mikktspace` crate, fed `(u, 1 − v)` so that it sees the OpenGL convention it
//! was written for; its sign is then used as is (the alternative, used by bevy, is to feed `v` and
//! negate `w`). This is checked against the supplied tangents of Khronos' NormalTangentMirrorTest.
//! Corners of one vertex that receive different tangents are split into separate vertices.

use std::time::{Duration, Instant};

use glam::{Vec3, Vec4};

use crate::{Mesh, Topology};

/// Which generator to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    Lecture,
    Mikktspace,
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "lecture" => Ok(Method::Lecture),
            "mikktspace" | "mikk" => Ok(Method::Mikktspace),
            _ => Err(format!("unknown tangent method {s:?}; use lecture or mikktspace")),
        }
    }
}

/// What a generation pass did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Report {
    pub vertices_in: usize,
    pub vertices_out: usize,
    pub triangles: usize,
    /// Vertices duplicated because their corners disagreed (mirrored UVs, or MikkTSpace splits).
    pub split_vertices: usize,
    /// Triangles that contributed nothing (degenerate UVs or no area).
    pub degenerate_triangles: usize,
    /// Vertices that received the deterministic fallback tangent.
    pub fallback_frames: usize,
    /// Normals that were unusable (zero or not finite) and were rebuilt from the faces.
    pub repaired_normals: usize,
    pub elapsed: Duration,
    /// For each output vertex, the input vertex it came from.
    pub source_vertex: Vec<u32>,
}

/// A unit vector perpendicular to `n`, from the world axis least aligned with it.
pub fn fallback_tangent(n: Vec3) -> Vec3 {
    let a = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    (a - n * n.dot(a)).normalize()
}

/// Replaces zero or non-finite normals by area-weighted face normals (or +Y).
fn repair_normals(m: &mut Mesh) -> usize {
    let bad: Vec<bool> = m
        .normals
        .iter()
        .map(|n| !n.is_finite() || n.length_squared() < 1e-12)
        .collect();
    let count = bad.iter().filter(|b| **b).count();
    if count > 0 {
        let mut acc = vec![Vec3::ZERO; m.positions.len()];
        for t in m.triangles() {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let n = (b - a).cross(c - a);
            if n.is_finite() {
                for i in t {
                    acc[i as usize] += n;
                }
            }
        }
        for (i, n) in m.normals.iter_mut().enumerate() {
            if bad[i] {
                *n = acc[i].try_normalize().unwrap_or(Vec3::Y);
            }
        }
    }
    for n in &mut m.normals {
        *n = n.try_normalize().unwrap_or(Vec3::Y);
    }
    count
}

/// Finishes one vertex frame from accumulated `t` and `b`. Returns the tangent and whether the
/// fallback was needed.
pub fn finish_frame(n: Vec3, t: Vec3, b: Vec3) -> (Vec4, bool) {
    let n = n.try_normalize().unwrap_or(Vec3::Y);
    let mut fallback = false;
    let tt = (t - n * n.dot(t))
        .try_normalize()
        .or_else(|| b.cross(n).try_normalize())
        .unwrap_or_else(|| {
            fallback = true;
            fallback_tangent(n)
        });
    // Re-orthogonalise once more: cross(B, N) is already perpendicular, but rounding is not.
    let tt = (tt - n * n.dot(tt))
        .try_normalize()
        .unwrap_or_else(|| fallback_tangent(n));
    let w = if n.cross(tt).dot(b) < 0.0 { -1.0 } else { 1.0 };
    (tt.extend(w), fallback)
}

struct TriangleFrame {
    t: Vec3,
    b: Vec3,
    weights: [f32; 3],
}

fn triangle_frame(p: [Vec3; 3], uv: [glam::Vec2; 3]) -> Option<TriangleFrame> {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (du1, dv1) = (uv[1].x - uv[0].x, -(uv[1].y - uv[0].y));
    let (du2, dv2) = (uv[2].x - uv[0].x, -(uv[2].y - uv[0].y));
    let det = du1 * dv2 - du2 * dv1;
    let extent = (du1 * du1 + dv1 * dv1).sqrt() * (du2 * du2 + dv2 * dv2).sqrt();
    // Written as "is usable" so that NaN, which compares false, counts as degenerate.
    let uv_ok = det.abs() > 1e-7 * extent && extent > 0.0;
    let area2 = e1.cross(e2).length();
    let area_ok = area2 > 1e-12 * e1.length() * e2.length() && area2.is_finite();
    if !uv_ok || !area_ok {
        return None;
    }
    let r = 1.0 / det;
    let t = ((e1 * dv2 - e2 * dv1) * r).try_normalize()?;
    let b = ((e2 * du1 - e1 * du2) * r).try_normalize()?;
    let angle = |a: Vec3, b: Vec3| a.angle_between(b);
    let weights = [
        angle(p[1] - p[0], p[2] - p[0]),
        angle(p[2] - p[1], p[0] - p[1]),
        angle(p[0] - p[2], p[1] - p[2]),
    ];
    if weights.iter().any(|w| !w.is_finite()) {
        return None;
    }
    Some(TriangleFrame { t, b, weights })
}

/// For each triangle corner, the slot in the index buffer it reads (quad patches share slots).
fn corner_slots(m: &Mesh) -> Vec<[usize; 3]> {
    match m.topology {
        Topology::Triangles | Topology::TrianglePatches => (0..m.indices.len() / 3)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect(),
        Topology::QuadPatches => (0..m.indices.len() / 4)
            .flat_map(|q| [[4 * q, 4 * q + 1, 4 * q + 2], [4 * q, 4 * q + 2, 4 * q + 3]])
            .collect(),
        // No faces, no tangent frames.
        Topology::Lines | Topology::Points => Vec::new(),
    }
}

fn duplicate_vertex(m: &mut Mesh, v: usize) -> u32 {
    let i = m.positions.len() as u32;
    m.positions.push(m.positions[v]);
    m.normals.push(m.normals[v]);
    m.uvs.push(m.uvs[v]);
    if !m.uvs1.is_empty() {
        m.uvs1.push(m.uvs1[v]);
    }
    if !m.colors.is_empty() {
        m.colors.push(m.colors[v]);
    }
    if !m.tangents.is_empty() {
        m.tangents.push(m.tangents[v]);
    }
    i
}

/// Generates tangents for `mesh` in place (splitting vertices where needed) and reports what
/// it did. Works for triangles and for both patch topologies.
pub fn generate(mesh: &mut Mesh, method: Method) -> Report {
    let start = Instant::now();
    let vertices_in = mesh.positions.len();
    let repaired_normals = repair_normals(mesh);
    let mut report = match method {
        Method::Lecture => lecture(mesh),
        Method::Mikktspace => mikktspace(mesh),
    };
    report.vertices_in = vertices_in;
    report.vertices_out = mesh.positions.len();
    report.repaired_normals = repaired_normals;
    report.elapsed = start.elapsed();
    report
}

fn lecture(m: &mut Mesh) -> Report {
    let tris = m.triangles();
    let slots = corner_slots(m);
    let mut source: Vec<u32> = (0..m.positions.len() as u32).collect();
    let frames: Vec<Option<TriangleFrame>> = tris
        .iter()
        .map(|t| triangle_frame(t.map(|i| m.positions[i as usize]), t.map(|i| m.uvs[i as usize])))
        .collect();
    let degenerate = frames.iter().filter(|f| f.is_none()).count();

    // Handedness per corner, and which vertices see both signs.
    let mut seen = vec![0u8; m.positions.len()]; // bit 0: positive, bit 1: negative
    let corner_sign = |f: &TriangleFrame, n: Vec3| n.cross(f.t).dot(f.b) >= 0.0;
    for (t, f) in tris.iter().zip(&frames) {
        if let Some(f) = f {
            for &v in t {
                let pos = corner_sign(f, m.normals[v as usize]);
                seen[v as usize] |= if pos { 1 } else { 2 };
            }
        }
    }
    let mut split = 0;
    let mut twin: Vec<u32> = vec![u32::MAX; m.positions.len()];
    for v in 0..seen.len() {
        if seen[v] == 3 {
            twin[v] = duplicate_vertex(m, v);
            source.push(v as u32);
            split += 1;
        }
    }
    let mut tris = tris;
    if split > 0 {
        for ((t, f), s) in tris.iter_mut().zip(&frames).zip(&slots) {
            let Some(f) = f else { continue };
            for k in 0..3 {
                let v = t[k] as usize;
                if v < twin.len() && twin[v] != u32::MAX && !corner_sign(f, m.normals[v]) {
                    t[k] = twin[v];
                    m.indices[s[k]] = twin[v];
                }
            }
        }
    }

    let mut tacc = vec![Vec3::ZERO; m.positions.len()];
    let mut bacc = vec![Vec3::ZERO; m.positions.len()];
    for (t, f) in tris.iter().zip(&frames) {
        if let Some(f) = f {
            for (&v, &w) in t.iter().zip(&f.weights) {
                tacc[v as usize] += f.t * w;
                bacc[v as usize] += f.b * w;
            }
        }
    }
    let mut fallback = 0;
    m.tangents = (0..m.positions.len())
        .map(|v| {
            let (t, fb) = finish_frame(m.normals[v], tacc[v], bacc[v]);
            fallback += fb as usize;
            t
        })
        .collect();
    Report {
        triangles: tris.len(),
        split_vertices: split,
        degenerate_triangles: degenerate,
        fallback_frames: fallback,
        source_vertex: source,
        ..Report::default()
    }
}

struct MikkGeometry<'a> {
    m: &'a Mesh,
    tris: &'a [[u32; 3]],
    out: Vec<[f32; 4]>,
}

impl mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.tris.len()
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.m.positions[self.tris[face][vert] as usize].to_array()
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.m.normals[self.tris[face][vert] as usize].to_array()
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let uv = self.m.uvs[self.tris[face][vert] as usize];
        [uv.x, 1.0 - uv.y]
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        self.out[face * 3 + vert] = tangent;
    }
}

fn mikktspace(m: &mut Mesh) -> Report {
    let tris = m.triangles();
    let slots = corner_slots(m);
    let corners = mikktspace_corners(m, &tris);
    let degenerate = tris
        .iter()
        .filter(|t| triangle_frame(t.map(|i| m.positions[i as usize]), t.map(|i| m.uvs[i as usize])).is_none())
        .count();
    let welded = weld_corners(m, &tris, &slots, &corners);
    let mut new_tangents = welded.tangents;
    // Vertices no triangle uses still need a frame.
    for (v, a) in welded.assigned.iter().enumerate() {
        if !a {
            new_tangents[v] = finish_frame(m.normals[v], Vec3::ZERO, Vec3::ZERO).0;
        }
    }
    m.tangents = new_tangents;
    Report {
        triangles: tris.len(),
        split_vertices: welded.split,
        degenerate_triangles: degenerate,
        fallback_frames: welded.fallback,
        source_vertex: welded.source,
        ..Report::default()
    }
}

/// MikkTSpace's tangent (xyz, sign) at every triangle corner; NaN where it was not run.
fn mikktspace_corners(m: &Mesh, tris: &[[u32; 3]]) -> Vec<[f32; 4]> {
    // The mikktspace crate (a C translation) underflows an index when every triangle it sees is
    // degenerate, so it only gets triangles with three distinct finite positions and finite UVs;
    // the rest keep NaN corners and receive fallback frames below.
    // It also overflows to NaN and indexes out of bounds when squared coordinates pass f32's
    // range (positions near 1e38 in a fuzzed mesh did): every value must stay below 1e15.
    let small = |v: f32| v.is_finite() && v.abs() <= 1e15;
    let usable: Vec<usize> = (0..tris.len())
        .filter(|&i| {
            let [a, b, c] = tris[i].map(|v| m.positions[v as usize]);
            let uv_ok = tris[i]
                .iter()
                .all(|&v| m.uvs[v as usize].to_array().into_iter().all(small));
            let p_ok = [a, b, c].iter().all(|p| p.to_array().into_iter().all(small));
            a != b && b != c && a != c && uv_ok && p_ok
        })
        .collect();
    let mut corners = vec![[f32::NAN; 4]; tris.len() * 3];
    if !usable.is_empty() {
        let subset: Vec<[u32; 3]> = usable.iter().map(|&i| tris[i]).collect();
        let mut g = MikkGeometry {
            m,
            tris: &subset,
            out: vec![[f32::NAN; 4]; subset.len() * 3],
        };
        if !mikktspace::generate_tangents(&mut g) {
            log::warn!("mikktspace reported failure; its corners get fallback frames");
        }
        for (k, &i) in usable.iter().enumerate() {
            corners[i * 3..i * 3 + 3].copy_from_slice(&g.out[k * 3..k * 3 + 3]);
        }
    }
    corners
}

/// Corners welded into vertices: the tangents, which vertices got one, and what was split.
struct Welded {
    tangents: Vec<Vec4>,
    assigned: Vec<bool>,
    /// The original vertex of every vertex, split ones included.
    source: Vec<u32>,
    split: usize,
    fallback: usize,
}

/// Finishes each corner's frame, then welds the corners of one vertex that agree bit for bit;
/// a vertex whose corners disagree is split, its triangles' indices moved to the copies.
fn weld_corners(m: &mut Mesh, tris: &[[u32; 3]], slots: &[[usize; 3]], corners: &[[f32; 4]]) -> Welded {
    let mut source: Vec<u32> = (0..m.positions.len() as u32).collect();
    let mut fallback = 0;
    let mut assigned: Vec<Option<Vec4>> = vec![None; m.positions.len()];
    let mut variants: std::collections::HashMap<(u32, [u32; 4]), u32> = std::collections::HashMap::new();
    let mut split = std::collections::HashSet::new();
    let mut new_tangents: Vec<Vec4> = vec![Vec4::ZERO; m.positions.len()];
    for (ti, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let v = t[k] as usize;
            let raw = corners[ti * 3 + k];
            let n = m.normals[v];
            let tan = Vec3::new(raw[0], raw[1], raw[2]);
            let usable = tan.is_finite() && raw[3].is_finite() && tan.length_squared() > 1e-12;
            let (tv, fb) = if usable {
                // Build B from the sign so finish_frame keeps MikkTSpace's handedness.
                let b = n.cross(tan) * raw[3].signum();
                finish_frame(n, tan, b)
            } else {
                finish_frame(n, Vec3::ZERO, Vec3::ZERO)
            };
            let key = (v as u32, tv.to_array().map(f32::to_bits));
            let target = match assigned[v] {
                None => {
                    assigned[v] = Some(tv);
                    new_tangents[v] = tv;
                    variants.insert(key, v as u32);
                    fallback += fb as usize;
                    v as u32
                }
                Some(_) => *variants.entry(key).or_insert_with(|| {
                    split.insert(v);
                    let i = duplicate_vertex(m, v);
                    source.push(v as u32);
                    new_tangents.push(tv);
                    fallback += fb as usize;
                    i
                }),
            };
            m.indices[slots[ti][k]] = target;
        }
    }
    Welded {
        tangents: new_tangents,
        assigned: assigned.iter().map(Option::is_some).collect(),
        source,
        split: split.len(),
        fallback,
    }
}

/// How closely generated tangents match supplied ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    pub mean_deg: f64,
    pub p99_deg: f64,
    pub max_deg: f64,
    /// Fraction of vertices whose handedness `w` agrees.
    pub w_agreement: f64,
    pub vertices: usize,
}

/// Compares each output vertex's tangent with the supplied tangent of its source vertex.
pub fn compare(generated: &[Vec4], supplied: &[Vec4], source_vertex: &[u32]) -> Comparison {
    let mut angles = Vec::with_capacity(generated.len());
    let mut agree = 0usize;
    for (g, &s) in generated.iter().zip(source_vertex) {
        let s = supplied[s as usize];
        let (a, b) = (g.truncate().normalize_or_zero(), s.truncate().normalize_or_zero());
        angles.push((a.dot(b).clamp(-1.0, 1.0) as f64).acos().to_degrees());
        agree += (g.w.signum() == s.w.signum()) as usize;
    }
    angles.sort_by(f64::total_cmp);
    let n = angles.len().max(1);
    Comparison {
        mean_deg: angles.iter().sum::<f64>() / n as f64,
        p99_deg: angles
            .get(((n as f64 * 0.99).ceil() as usize).saturating_sub(1))
            .copied()
            .unwrap_or(0.0),
        max_deg: angles.last().copied().unwrap_or(0.0),
        w_agreement: agree as f64 / n as f64,
        vertices: angles.len(),
    }
}
