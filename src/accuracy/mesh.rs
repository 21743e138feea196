//! Rays against a triangle mesh, for the reference of scenes whose truth is a mesh (the bake's
//! high-resolution original): a bounding-volume hierarchy split at the median of the longest
//! axis, Möller–Trumbore intersection, and the vertex normals and UVs interpolated as the
//! rasteriser interpolates them.

use glam::{Vec2, Vec3};
use tessera_mesh::Mesh;

use super::field::Hit;

/// Triangles per leaf, at most.
const LEAF: usize = 4;

struct Node {
    lo: Vec3,
    hi: Vec3,
    /// Leaves: the first triangle and the count; inner nodes: the second child and 0 (the
    /// first child follows the node).
    start: u32,
    count: u32,
}

/// A mesh ready for rays.
pub struct MeshTracer {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    triangles: Vec<[u32; 3]>,
    nodes: Vec<Node>,
}

impl MeshTracer {
    pub fn new(mesh: &Mesh) -> Self {
        let mut t = MeshTracer {
            positions: mesh.positions.clone(),
            normals: mesh.normals.clone(),
            uvs: mesh.uvs.clone(),
            triangles: mesh.triangles(),
            nodes: Vec::new(),
        };
        let n = t.triangles.len();
        if n > 0 {
            t.build(0, n);
        }
        t
    }

    fn bounds(&self, range: std::ops::Range<usize>, f: impl Fn([Vec3; 3]) -> [Vec3; 2]) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for tri in &self.triangles[range] {
            for p in f(tri.map(|i| self.positions[i as usize])) {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        (lo, hi)
    }

    /// Builds the node for triangles `start..start + count`, returning its index.
    fn build(&mut self, start: usize, count: usize) -> usize {
        let (lo, hi) = self.bounds(start..start + count, |[a, b, c]| [a.min(b).min(c), a.max(b).max(c)]);
        let me = self.nodes.len();
        self.nodes.push(Node {
            lo,
            hi,
            start: start as u32,
            count: count as u32,
        });
        if count <= LEAF {
            return me;
        }
        let centroid = |t: &[u32; 3], p: &[Vec3]| (p[t[0] as usize] + p[t[1] as usize] + p[t[2] as usize]) / 3.0;
        let (clo, chi) = self.bounds(start..start + count, |[a, b, c]| {
            let m = (a + b + c) / 3.0;
            [m, m]
        });
        let ext = chi - clo;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let positions = &self.positions;
        self.triangles[start..start + count]
            .sort_by(|a, b| centroid(a, positions)[axis].total_cmp(&centroid(b, positions)[axis]));
        let half = count / 2;
        self.build(start, half);
        let second = self.build(start + half, count - half);
        self.nodes[me].start = second as u32;
        self.nodes[me].count = 0;
        me
    }

    /// The nearest hit of the object-space ray `o + t·d`.
    pub fn raycast(&self, o: Vec3, d: Vec3) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = d.recip();
        let mut best: Option<(f32, usize, f32, f32)> = None;
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let n = &self.nodes[i];
            let far = best.map_or(f32::INFINITY, |b| b.0);
            if !slab(n.lo, n.hi, o, inv, far) {
                continue;
            }
            if n.count == 0 {
                stack.push(n.start as usize);
                stack.push(i + 1);
                continue;
            }
            for k in n.start as usize..(n.start + n.count) as usize {
                let [a, b, c] = self.triangles[k].map(|v| self.positions[v as usize]);
                if let Some((t, u, v)) = intersect(o, d, a, b, c) {
                    if t < best.map_or(f32::INFINITY, |b| b.0) {
                        best = Some((t, k, u, v));
                    }
                }
            }
        }
        let (t, k, u, v) = best?;
        let [i0, i1, i2] = self.triangles[k].map(|v| v as usize);
        let w = 1.0 - u - v;
        let lerp3 = |x: &[Vec3]| x[i0] * w + x[i1] * u + x[i2] * v;
        let normal = if self.normals.len() == self.positions.len() {
            lerp3(&self.normals)
        } else {
            let [a, b, c] = [i0, i1, i2].map(|i| self.positions[i]);
            (b - a).cross(c - a)
        };
        let uv = if self.uvs.len() == self.positions.len() {
            self.uvs[i0] * w + self.uvs[i1] * u + self.uvs[i2] * v
        } else {
            Vec2::ZERO
        };
        Some(Hit {
            t,
            position: o + d * t,
            normal: normal.normalize_or(Vec3::Y),
            uv,
        })
    }
}

/// Whether the ray meets the box before `far`.
fn slab(lo: Vec3, hi: Vec3, o: Vec3, inv: Vec3, far: f32) -> bool {
    let a = (lo - o) * inv;
    let b = (hi - o) * inv;
    let t0 = a.min(b).max_element().max(0.0);
    let t1 = a.max(b).min_element().min(far);
    // NaN (a ray in a box face's plane) keeps the box: the triangle test decides.
    t0.partial_cmp(&t1) != Some(std::cmp::Ordering::Greater)
}

/// Möller–Trumbore: `(t, u, v)` with the hit at `a + u(b − a) + v(c − a)`, front or back.
fn intersect(o: Vec3, d: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Option<(f32, f32, f32)> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 1e-6).then_some((t, u, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hierarchy_finds_what_every_triangle_finds() {
        let m = tessera_mesh::generate::uv_sphere(1.0, 24, 12);
        let tracer = MeshTracer::new(&m);
        let tris = m.triangles();
        for k in 0..300 {
            let a = k as f32 * 0.37;
            let o = Vec3::new(3.0 * a.cos(), 0.7 * (a * 1.7).sin(), 3.0 * a.sin());
            let d = (Vec3::new(0.3 * (a * 2.3).sin(), 0.2 * a.cos(), 0.0) - o).normalize();
            let brute = tris
                .iter()
                .filter_map(|t| {
                    let [a, b, c] = t.map(|i| m.positions[i as usize]);
                    intersect(o, d, a, b, c).map(|h| h.0)
                })
                .min_by(f32::total_cmp);
            let got = tracer.raycast(o, d).map(|h| h.t);
            assert_eq!(brute, got, "ray {k}");
        }
        // From the centre outwards, every ray hits the unit sphere's polygon near 1, and its
        // interpolated normal points along the ray.
        let h = tracer
            .raycast(Vec3::ZERO, Vec3::new(0.3, 0.4, 0.5).normalize())
            .unwrap();
        assert!((h.t - 1.0).abs() < 0.02, "{}", h.t);
        assert!(h.normal.dot(Vec3::new(0.3, 0.4, 0.5).normalize()) > 0.99);
    }
}
