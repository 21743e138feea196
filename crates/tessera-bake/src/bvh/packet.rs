//! Four rays through the BVH at once: each box and triangle test runs on all four lanes in SSE
//! registers (structure of arrays), and a node is visited while any lane still needs it. The
//! bake's rays leave neighbouring texels in nearly the same direction, so the four lanes mostly
//! visit the same nodes and the per-node cost is shared.
//!
//! The arithmetic is the single ray's ([`super::Ray`]) lane by lane, the same slab distances
//! and the same Möller–Trumbore steps, so a packet finds the hits four single rays would.

use glam::{BVec4A, Vec3, Vec3A, Vec4};

use super::{Aabb, Bvh, BvhHit, EDGE_SLACK, MAX_DEPTH, PARALLEL, PARALLEL_INV, PARALLEL_ULPS};

/// Three lanes' worth of a vector quantity: x, y and z of four rays.
#[derive(Clone, Copy)]
struct V3x4 {
    x: Vec4,
    y: Vec4,
    z: Vec4,
}

impl V3x4 {
    fn from_lanes(v: [Vec3A; 4]) -> V3x4 {
        V3x4 {
            x: Vec4::new(v[0].x, v[1].x, v[2].x, v[3].x),
            y: Vec4::new(v[0].y, v[1].y, v[2].y, v[3].y),
            z: Vec4::new(v[0].z, v[1].z, v[2].z, v[3].z),
        }
    }
    fn splat(v: Vec3A) -> V3x4 {
        V3x4 {
            x: Vec4::splat(v.x),
            y: Vec4::splat(v.y),
            z: Vec4::splat(v.z),
        }
    }
    #[inline(always)]
    fn sub(self, o: V3x4) -> V3x4 {
        V3x4 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
    #[inline(always)]
    fn dot(self, o: V3x4) -> Vec4 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    fn cross(self, o: V3x4) -> V3x4 {
        V3x4 {
            x: self.y * o.z - self.z * o.y,
            y: self.z * o.x - self.x * o.z,
            z: self.x * o.y - self.y * o.x,
        }
    }
}

/// Four rays, with the slab terms of each.
struct Ray4 {
    origin: V3x4,
    dir: V3x4,
    inv: V3x4,
    lo: V3x4,
    hi: V3x4,
}

impl Ray4 {
    fn new(origins: [Vec3; 4], dirs: [Vec3; 4]) -> Ray4 {
        let origin = V3x4::from_lanes(origins.map(Vec3A::from));
        let dir = V3x4::from_lanes(dirs.map(Vec3A::from));
        // `slabs` on each component, four lanes at a time.
        let slab = |o: Vec4, d: Vec4| {
            let parallel = d.abs().cmplt(Vec4::splat(PARALLEL));
            let inv = Vec4::select(parallel, Vec4::splat(PARALLEL_INV), d.recip());
            let nudge = Vec4::select(parallel, o.abs() * PARALLEL_ULPS + PARALLEL, Vec4::ZERO);
            (inv, o + nudge, o - nudge)
        };
        let (sx, sy, sz) = (slab(origin.x, dir.x), slab(origin.y, dir.y), slab(origin.z, dir.z));
        Ray4 {
            origin,
            dir,
            inv: V3x4 {
                x: sx.0,
                y: sy.0,
                z: sz.0,
            },
            lo: V3x4 {
                x: sx.1,
                y: sy.1,
                z: sz.1,
            },
            hi: V3x4 {
                x: sx.2,
                y: sy.2,
                z: sz.2,
            },
        }
    }

    /// Per lane: whether the ray meets `b` within `[0, t_max]`, and its entry distance.
    #[inline(always)]
    fn enter(&self, b: &Aabb, t_max: Vec4) -> (BVec4A, Vec4) {
        let (min, max) = (V3x4::splat(b.min), V3x4::splat(b.max));
        let t0 = V3x4 {
            x: (min.x - self.lo.x) * self.inv.x,
            y: (min.y - self.lo.y) * self.inv.y,
            z: (min.z - self.lo.z) * self.inv.z,
        };
        let t1 = V3x4 {
            x: (max.x - self.hi.x) * self.inv.x,
            y: (max.y - self.hi.y) * self.inv.y,
            z: (max.z - self.hi.z) * self.inv.z,
        };
        let near = t0.x.min(t1.x).max(t0.y.min(t1.y)).max(t0.z.min(t1.z).max(Vec4::ZERO));
        let far = t0.x.max(t1.x).min(t0.y.max(t1.y)).min(t0.z.max(t1.z).min(t_max));
        (near.cmple(far), near)
    }

    /// Möller–Trumbore on four lanes: which lanes hit `tri` within `(0, t_max]`, and their
    /// `(t, u, v)`.
    #[inline(always)]
    fn hit(&self, tri: &[Vec3A; 3], t_max: Vec4) -> (BVec4A, Vec4, Vec4, Vec4) {
        let (v0, e1, e2) = (V3x4::splat(tri[0]), V3x4::splat(tri[1]), V3x4::splat(tri[2]));
        let p = self.dir.cross(e2);
        let det = e1.dot(p);
        let ok = det.cmpne(Vec4::ZERO) & det.abs().cmplt(Vec4::INFINITY);
        let inv = Vec4::ONE / det;
        let s = self.origin.sub(v0);
        let u = s.dot(p) * inv;
        let q = s.cross(e1);
        let v = self.dir.dot(q) * inv;
        let t = e2.dot(q) * inv;
        let (lo, hi) = (Vec4::splat(-EDGE_SLACK), Vec4::splat(1.0 + EDGE_SLACK));
        let inside = u.cmpge(lo) & u.cmple(hi) & v.cmpge(lo) & (u + v).cmple(hi);
        (ok & inside & t.cmpgt(Vec4::ZERO) & t.cmple(t_max), t, u, v)
    }
}

impl Bvh {
    /// [`Bvh::closest`] for four rays at once; a lane with `t_max < 0` is idle and gets `None`.
    pub fn closest4(&self, origins: [Vec3; 4], dirs: [Vec3; 4], t_max: [f32; 4]) -> [Option<BvhHit>; 4] {
        let ray = Ray4::new(origins, dirs);
        let mut t_best = Vec4::from_array(t_max);
        let (mut bu, mut bv) = (Vec4::ZERO, Vec4::ZERO);
        let mut best = [u32::MAX; 4];
        let mut stack = [(0u32, Vec4::ZERO); MAX_DEPTH + 1];
        let mut top = 0;
        let (root, _) = ray.enter(&self.nodes[0].bounds, t_best);
        let mut node = root.any().then_some(0usize);
        while let Some(n) = node {
            let nd = self.nodes[n];
            if nd.count > 0 {
                for i in nd.first as usize..(nd.first + nd.count) as usize {
                    let (hit, t, u, v) = ray.hit(&self.tris[i], t_best);
                    if hit.any() {
                        t_best = Vec4::select(hit, t, t_best);
                        bu = Vec4::select(hit, u, bu);
                        bv = Vec4::select(hit, v, bv);
                        let m = hit.bitmask();
                        for (k, b) in best.iter_mut().enumerate() {
                            if m & (1 << k) != 0 {
                                *b = i as u32;
                            }
                        }
                    }
                }
                node = None;
            } else {
                let (a, b) = (nd.first as usize, nd.first as usize + 1);
                let (ha, ta) = ray.enter(&self.nodes[a].bounds, t_best);
                let (hb, tb) = ray.enter(&self.nodes[b].bounds, t_best);
                node = match (ha.any(), hb.any()) {
                    (true, true) => {
                        // Nearer first, by the least entry among the lanes that enter.
                        let inf = Vec4::INFINITY;
                        let na = Vec4::select(ha, ta, inf).min_element();
                        let nb = Vec4::select(hb, tb, inf).min_element();
                        let (near, far, tf) = if na <= nb { (a, b, tb) } else { (b, a, ta) };
                        let hf = if na <= nb { hb } else { ha };
                        stack[top] = (far as u32, Vec4::select(hf, tf, inf));
                        top += 1;
                        Some(near)
                    }
                    (true, false) => Some(a),
                    (false, true) => Some(b),
                    (false, false) => None,
                };
            }
            // Pop the next subtree some lane may still find a nearer hit in.
            while node.is_none() && top > 0 {
                top -= 1;
                let (n, enter) = stack[top];
                if enter.cmple(t_best).any() {
                    node = Some(n as usize);
                }
            }
        }
        let (t, u, v) = (t_best.to_array(), bu.to_array(), bv.to_array());
        std::array::from_fn(|k| {
            let i = *best.get(k).filter(|&&i| i != u32::MAX)? as usize;
            Some(self.hit_at(i, t[k], u[k], v[k], dirs[k]))
        })
    }
}
