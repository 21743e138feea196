//! A bounding-volume hierarchy over triangles for the bake's rays: binned-SAH build, depth
//! bounded so that traversal's fixed stack always has room, and nearest-child-first traversal
//! with a precomputed inverse direction.
//!
//! Triangles are stored in leaf order as `(v0, e1, e2)` beside their original indices, so a
//! leaf's tests read one contiguous run. The ray–triangle test (Möller–Trumbore, both sides)
//! accepts barycentrics a hair outside the triangle ([`EDGE_SLACK`]), so a ray along a shared
//! edge hits one of the two triangles instead of slipping between them.

use glam::{Vec3, Vec3A};

mod packet;

/// Leaves hold at most this many triangles unless the depth bound forces more.
const MAX_LEAF: usize = 4;
/// SAH bins per axis.
const BINS: usize = 12;
/// The deepest node; traversal's stack holds one entry per level.
const MAX_DEPTH: usize = 56;
/// How far outside [0, 1] a barycentric may be and still hit (dimensionless).
pub const EDGE_SLACK: f32 = 1e-6;

#[derive(Debug, Clone, Copy)]
struct Aabb {
    min: Vec3A,
    max: Vec3A,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        min: Vec3A::splat(f32::INFINITY),
        max: Vec3A::splat(f32::NEG_INFINITY),
    };
    fn grow(&mut self, p: Vec3A) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }
    fn merge(&mut self, o: &Aabb) {
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
    }
    fn half_area(&self) -> f32 {
        let d = (self.max - self.min).max(Vec3A::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    }
}

/// Interior: `count == 0`, children at `first` and `first + 1`. Leaf: `count` triangles from
/// `first` in leaf order.
#[derive(Debug, Clone, Copy)]
struct Node {
    bounds: Aabb,
    first: u32,
    count: u32,
}

/// The hierarchy. Build it with [`Bvh::new`].
pub struct Bvh {
    nodes: Vec<Node>,
    /// Per leaf-order triangle: `v0`, `e1 = v1 − v0`, `e2 = v2 − v0`.
    tris: Vec<[Vec3A; 3]>,
    /// Per leaf-order triangle: its index in the input.
    ids: Vec<u32>,
    /// Per leaf-order triangle: its unit geometric normal (`e1 × e2`; +Z where degenerate).
    normals: Vec<Vec3>,
}

/// The closest hit of a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BvhHit {
    pub t: f32,
    /// Index into the triangles given to [`Bvh::new`].
    pub triangle: u32,
    /// The hit point's weights of the triangle's three corners (they sum to 1).
    pub bary: Vec3,
    /// Unit geometric normal, facing the ray's origin.
    pub normal: Vec3,
}

/// Below this, a direction component counts as zero: the ray runs parallel to that axis's slabs.
const PARALLEL: f32 = 1e-20;
/// A parallel axis's slab test: its distances are the origin's offsets from the faces times
/// this, so an origin inside gives ±huge (no cull) and one outside culls.
const PARALLEL_INV: f32 = 1e30;
/// A parallel axis's origin moves by this fraction of itself (two units in its last place) on
/// top of [`PARALLEL`], so that `origin ± nudge` differs from the origin.
const PARALLEL_ULPS: f32 = 2.4e-7;

/// A ray with what traversal needs precomputed: the slab test reads `(face − origin) · inv`
/// per axis, from `lo` for the lower face and `hi` for the upper. On an axis the ray runs
/// parallel to, `inv` is [`PARALLEL_INV`] and `lo`/`hi` are the origin moved in/out by
/// [`PARALLEL`] plus two units in its last place, so an origin exactly on a face counts as inside and nothing is NaN (there is
/// no 0 · ∞ anywhere: every factor is finite).
struct Ray {
    origin: Vec3A,
    dir: Vec3A,
    inv: Vec3A,
    lo: Vec3A,
    hi: Vec3A,
}

impl Ray {
    fn new(origin: Vec3, dir: Vec3) -> Ray {
        let (origin, dir) = (Vec3A::from(origin), Vec3A::from(dir));
        let (inv, lo, hi) = slabs(origin, dir);
        Ray {
            origin,
            dir,
            inv,
            lo,
            hi,
        }
    }
    /// Entry distance into `b` if the ray meets it within `[0, t_max]` (faces included).
    #[inline(always)]
    fn enter(&self, b: &Aabb, t_max: f32) -> Option<f32> {
        let t0 = (b.min - self.lo) * self.inv;
        let t1 = (b.max - self.hi) * self.inv;
        let enter = t0.min(t1).max(Vec3A::ZERO).max_element();
        let exit = t0.max(t1).min(Vec3A::splat(t_max)).min_element();
        (enter <= exit).then_some(enter)
    }
    /// Möller–Trumbore, either side: the distance to `tri` if within `(0, t_max]`, with the
    /// weights of its second and third corners.
    #[inline(always)]
    fn hit(&self, [v0, e1, e2]: &[Vec3A; 3], t_max: f32) -> Option<(f32, f32, f32)> {
        let p = self.dir.cross(*e2);
        let det = e1.dot(p);
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv = 1.0 / det;
        let s = self.origin - *v0;
        let u = s.dot(p) * inv;
        if !(-EDGE_SLACK..=1.0 + EDGE_SLACK).contains(&u) {
            return None;
        }
        let q = s.cross(*e1);
        let v = self.dir.dot(q) * inv;
        if v < -EDGE_SLACK || u + v > 1.0 + EDGE_SLACK {
            return None;
        }
        let t = e2.dot(q) * inv;
        (t > 0.0 && t <= t_max).then_some((t, u, v))
    }
}

impl Bvh {
    /// The hierarchy over `triangles` (corner positions, all finite; degenerate ones are kept
    /// and never hit).
    pub fn new(triangles: &[[Vec3; 3]]) -> Bvh {
        let n = triangles.len();
        let bounds: Vec<Aabb> = triangles
            .iter()
            .map(|t| {
                let mut b = Aabb::EMPTY;
                t.iter().for_each(|&p| b.grow(p.into()));
                b
            })
            .collect();
        let centroids: Vec<Vec3A> = bounds.iter().map(|b| (b.min + b.max) * 0.5).collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut nodes = Vec::with_capacity((2 * n / MAX_LEAF).max(1) + 1);
        nodes.push(Node {
            bounds: Aabb::EMPTY,
            first: 0,
            count: 0,
        });
        let builder = Builder {
            bounds: &bounds,
            centroids: &centroids,
        };
        builder.build(&mut nodes, 0, &mut order, 0, 0);
        let tris: Vec<[Vec3A; 3]> = order
            .iter()
            .map(|&i| {
                let [a, b, c] = triangles[i as usize].map(Vec3A::from);
                [a, b - a, c - a]
            })
            .collect();
        let normals = tris
            .iter()
            .map(|[_, e1, e2]: &[Vec3A; 3]| Vec3::from(e1.cross(*e2)).normalize_or(Vec3::Z))
            .collect();
        Bvh {
            nodes,
            tris,
            ids: order,
            normals,
        }
    }

    /// The closest triangle within `t_max` of `origin` along `dir`, either side.
    pub fn closest(&self, origin: Vec3, dir: Vec3, t_max: f32) -> Option<BvhHit> {
        let ray = Ray::new(origin, dir);
        let mut best: Option<((f32, f32, f32), usize)> = None;
        let mut t_best = t_max;
        self.traverse(&ray, &mut t_best, |i, hit| {
            best = Some((hit, i));
            false
        });
        let ((t, u, v), i) = best?;
        Some(self.hit_at(i, t, u, v, dir))
    }

    /// The hit on leaf-order triangle `i` at `t` with corner weights `u`, `v`.
    fn hit_at(&self, i: usize, t: f32, u: f32, v: f32, dir: Vec3) -> BvhHit {
        let n = self.normals[i];
        BvhHit {
            t,
            triangle: self.ids[i],
            bary: Vec3::new(1.0 - u - v, u, v),
            normal: if n.dot(dir) > 0.0 { -n } else { n },
        }
    }

    /// Whether any triangle lies within `t_max` of `origin` along `dir`.
    pub fn any(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        let mut found = false;
        let mut t = t_max;
        self.traverse(&Ray::new(origin, dir), &mut t, |_, _| {
            found = true;
            true
        });
        found
    }

    /// Visits leaves nearest first; `on_hit(leaf-order index, (t, u, v))` is called for each hit closer
    /// than `t_best` (which shrinks to it) and returns whether to stop.
    fn traverse(&self, ray: &Ray, t_best: &mut f32, mut on_hit: impl FnMut(usize, (f32, f32, f32)) -> bool) {
        // Far children not yet visited, with their entry distances.
        let mut stack = [(0u32, 0.0f32); MAX_DEPTH + 1];
        let mut top = 0;
        let mut node = 0usize;
        if ray.enter(&self.nodes[0].bounds, *t_best).is_none() {
            return;
        }
        loop {
            let nd = self.nodes[node];
            if nd.count > 0 {
                for i in nd.first as usize..(nd.first + nd.count) as usize {
                    if let Some(hit) = ray.hit(&self.tris[i], *t_best) {
                        *t_best = hit.0;
                        if on_hit(i, hit) {
                            return;
                        }
                    }
                }
            } else {
                let (a, b) = (nd.first as usize, nd.first as usize + 1);
                let ta = ray.enter(&self.nodes[a].bounds, *t_best);
                let tb = ray.enter(&self.nodes[b].bounds, *t_best);
                match (ta, tb) {
                    (Some(x), Some(y)) => {
                        let (near, far) = if x <= y { (a, b) } else { (b, a) };
                        stack[top] = (far as u32, x.max(y));
                        top += 1;
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next subtree still nearer than the best hit.
            loop {
                if top == 0 {
                    return;
                }
                top -= 1;
                let (n, enter) = stack[top];
                if enter <= *t_best {
                    node = n as usize;
                    break;
                }
            }
        }
    }
}

/// `(inv, lo, hi)` of a ray (see [`Ray`]).
fn slabs(origin: Vec3A, dir: Vec3A) -> (Vec3A, Vec3A, Vec3A) {
    let parallel = dir.abs().cmplt(Vec3A::splat(PARALLEL));
    let inv = Vec3A::select(parallel, Vec3A::splat(PARALLEL_INV), dir.recip());
    let nudge = Vec3A::select(parallel, origin.abs() * PARALLEL_ULPS + PARALLEL, Vec3A::ZERO);
    (inv, origin + nudge, origin - nudge)
}

/// Per-triangle bounds and centroids the build reads.
struct Builder<'a> {
    bounds: &'a [Aabb],
    centroids: &'a [Vec3A],
}

impl Builder<'_> {
    /// Fills node `at` from the triangles in `order` (which start at `first` in leaf order),
    /// appending its children.
    fn build(&self, nodes: &mut Vec<Node>, at: usize, order: &mut [u32], first: u32, depth: usize) {
        let mut b = Aabb::EMPTY;
        order.iter().for_each(|&i| b.merge(&self.bounds[i as usize]));
        nodes[at].bounds = b;
        let len = order.len() as u32;
        let leaf = |nodes: &mut Vec<Node>| {
            nodes[at].first = first;
            nodes[at].count = len;
        };
        if order.len() <= MAX_LEAF || depth >= MAX_DEPTH {
            return leaf(nodes);
        }
        let mid = match self.sah_split(order, &b) {
            Some(mid) => mid,
            // No split beats a leaf, or the centroids coincide: halve the run so the depth
            // stays logarithmic.
            None if order.len() > 4 * MAX_LEAF => order.len() / 2,
            None => return leaf(nodes),
        };
        let child = nodes.len();
        nodes[at].first = child as u32;
        nodes[at].count = 0;
        for _ in 0..2 {
            nodes.push(Node {
                bounds: Aabb::EMPTY,
                first: 0,
                count: 0,
            });
        }
        let (l, r) = order.split_at_mut(mid);
        self.build(nodes, child, l, first, depth + 1);
        self.build(nodes, child + 1, r, first + mid as u32, depth + 1);
    }

    /// The best binned-SAH split of `order` (reordered so that the left part comes first), as
    /// the left part's length; `None` where a leaf is cheaper or the centroids coincide.
    fn sah_split(&self, order: &mut [u32], bounds: &Aabb) -> Option<usize> {
        let mut cb = Aabb::EMPTY;
        order.iter().for_each(|&i| cb.grow(self.centroids[i as usize]));
        let extent = cb.max - cb.min;
        let mut best: Option<(f32, usize, f32)> = None; // (cost, axis, split position)
        for axis in 0..3 {
            if extent[axis] <= 0.0 || !extent[axis].is_finite() {
                continue;
            }
            let scale = BINS as f32 / extent[axis];
            let bin_of = |i: u32| (((self.centroids[i as usize][axis] - cb.min[axis]) * scale) as usize).min(BINS - 1);
            let mut bins = [(Aabb::EMPTY, 0usize); BINS];
            for &i in order.iter() {
                let k = bin_of(i);
                bins[k].0.merge(&self.bounds[i as usize]);
                bins[k].1 += 1;
            }
            // Sweep from the right, then from the left, costing each of the BINS − 1 planes.
            let mut right = [(0.0f32, 0usize); BINS];
            let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
            for k in (1..BINS).rev() {
                acc.merge(&bins[k].0);
                cnt += bins[k].1;
                right[k] = (acc.half_area(), cnt);
            }
            let (mut acc, mut cnt) = (Aabb::EMPTY, 0);
            for k in 0..BINS - 1 {
                acc.merge(&bins[k].0);
                cnt += bins[k].1;
                let (ra, rc) = right[k + 1];
                if cnt == 0 || rc == 0 {
                    continue;
                }
                let cost = acc.half_area() * cnt as f32 + ra * rc as f32;
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, cb.min[axis] + (k + 1) as f32 / scale));
                }
            }
        }
        let (cost, axis, plane) = best?;
        // A leaf costs one test per triangle; an interior node about one more box test.
        if cost / bounds.half_area().max(f32::MIN_POSITIVE) + 1.0 >= order.len() as f32 && order.len() <= 2 * MAX_LEAF {
            return None;
        }
        let mid = partition(order, |i| self.centroids[i as usize][axis] < plane);
        (mid > 0 && mid < order.len()).then_some(mid)
    }
}

/// Moves the elements for which `left` holds to the front; returns their count.
fn partition(v: &mut [u32], left: impl Fn(u32) -> bool) -> usize {
    let mut k = 0;
    for j in 0..v.len() {
        if left(v[j]) {
            v.swap(k, j);
            k += 1;
        }
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The closest hit by testing every triangle.
    fn brute(tris: &[[Vec3; 3]], o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, u32)> {
        let ray = Ray::new(o, d);
        let mut best: Option<(f32, u32)> = None;
        for (i, &[a, b, c]) in tris.iter().enumerate() {
            let lim = best.map_or(t_max, |b| b.0);
            if let Some((t, _, _)) = ray.hit(&[a, b - a, c - a].map(Vec3A::from), lim) {
                best = Some((t, i as u32));
            }
        }
        best
    }

    fn depth(bvh: &Bvh, n: usize) -> usize {
        let nd = bvh.nodes[n];
        match nd.count {
            0 => 1 + depth(bvh, nd.first as usize).max(depth(bvh, nd.first as usize + 1)),
            _ => 0,
        }
    }

    fn v3() -> impl Strategy<Value = Vec3> {
        (-4.0f32..4.0, -4.0f32..4.0, -4.0f32..4.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Random soups (1 to 300 triangles, some degenerate): the BVH's closest hit is the
        /// brute-force one, and any-hit agrees with it.
        #[test]
        fn matches_brute_force(
            tris in prop::collection::vec((v3(), v3(), v3(), any::<bool>()), 1..300),
            rays in prop::collection::vec((v3(), v3(), 0.1f32..20.0), 32),
        ) {
            let tris: Vec<[Vec3; 3]> = tris
                .into_iter()
                .map(|(a, b, c, flat)| if flat { [a, b, a.lerp(b, 0.5)] } else { [a, b, c] })
                .collect();
            let bvh = Bvh::new(&tris);
            prop_assert_eq!(bvh.ids.len(), tris.len());
            // Packets of four, one lane idle: as the single rays.
            for c in rays.chunks_exact(4) {
                let o = std::array::from_fn(|k| c[k].0);
                let d: [Vec3; 4] = std::array::from_fn(|k| c[k].1.normalize_or(Vec3::Z));
                let t = [c[0].2, c[1].2, -1.0, c[3].2];
                let got = bvh.closest4(o, d, t);
                for k in 0..4 {
                    let one = (k != 2).then(|| bvh.closest(o[k], d[k], t[k])).flatten();
                    prop_assert_eq!(got[k].map(|h| h.t), one.map(|h| h.t), "lane {}", k);
                }
            }
            for (o, d, t_max) in rays {
                let d = d.normalize_or(Vec3::Z);
                let got = bvh.closest(o, d, t_max);
                let want = brute(&tris, o, d, t_max);
                prop_assert_eq!(got.map(|h| h.t), want.map(|w| w.0), "ray {} {}", o, d);
                prop_assert_eq!(bvh.any(o, d, t_max), want.is_some());
                if let Some(h) = got {
                    prop_assert!(h.normal.dot(d) <= 0.0 && (h.normal.length() - 1.0).abs() < 1e-4);
                    // The weights rebuild the hit point.
                    let [a, b, c] = tris[h.triangle as usize];
                    let p = a * h.bary.x + b * h.bary.y + c * h.bary.z;
                    let scale = 1.0 + o.abs().max_element() + a.abs().max(b.abs()).max(c.abs()).max_element();
                    prop_assert!((p - (o + d * h.t)).length() <= 1e-3 * scale, "{} vs {}", p, o + d * h.t);
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Axis-aligned rays from points on the triangles' own corner coordinates (origins on
        /// box faces, zero direction components of either sign): as brute force finds.
        #[test]
        fn axis_rays_on_faces_match_brute_force(
            grid in prop::collection::vec((0i8..5, 0i8..5, 0i8..5), 3..120),
            picks in prop::collection::vec((any::<prop::sample::Index>(), 0usize..6, -2i8..3), 24),
        ) {
            let p: Vec<Vec3> = grid.iter().map(|&(x, y, z)| Vec3::new(x as f32, y as f32, z as f32) * 0.5).collect();
            let tris: Vec<[Vec3; 3]> = p.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            prop_assume!(!tris.is_empty());
            let bvh = Bvh::new(&tris);
            let axes = [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
            for (i, a, off) in picks {
                let d = axes[a];
                // Start on a corner, backed off along the ray so that it runs through it.
                let o = p[i.index(p.len())] - d * off as f32;
                let got = bvh.closest(o, d, 10.0).map(|h| h.t);
                prop_assert_eq!(got, brute(&tris, o, d, 10.0).map(|w| w.0), "ray {} {}", o, d);
                let four = bvh.closest4([o; 4], [d; 4], [10.0; 4]);
                prop_assert_eq!(four[3].map(|h| h.t), got, "packet");
            }
        }
    }

    #[test]
    fn coincident_triangles_stay_within_the_stack() {
        // 100,000 copies of one triangle: no SAH split exists, so runs are halved.
        let t = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let bvh = Bvh::new(&vec![t; 100_000]);
        assert!(depth(&bvh, 0) <= MAX_DEPTH);
        let hit = bvh.closest(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z, 2.0).unwrap();
        assert_eq!((hit.t, hit.normal, hit.bary), (1.0, Vec3::Z, Vec3::new(0.6, 0.2, 0.2)));
        // A geometric progression of sizes (the shape that defeats median-free builders).
        let nested: Vec<[Vec3; 3]> = (0..2000).map(|k| t.map(|p| p * 0.99f32.powi(k))).collect();
        let bvh = Bvh::new(&nested);
        assert!(depth(&bvh, 0) <= MAX_DEPTH);
        assert!(bvh.any(Vec3::new(1e-9, 1e-9, 1.0), -Vec3::Z, 2.0));
    }

    #[test]
    fn rays_along_a_shared_edge_hit() {
        // A unit square as two triangles; rays straight down its diagonal and its mid lines,
        // with negative zeros in the direction.
        let (a, b, c, d) = (Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y);
        let bvh = Bvh::new(&[[a, b, c], [a, c, d]]);
        for k in 0..=64 {
            let s = k as f32 / 64.0;
            for dir in [-Vec3::Z, Vec3::new(-0.0, -0.0, -1.0)] {
                assert!(bvh.closest(Vec3::new(s, s, 1.0), dir, 2.0).is_some(), "diagonal at {s}");
            }
        }
        // Parallel to the plane: no hit, and no NaN trouble.
        assert!(bvh.closest(Vec3::new(0.5, -1.0, 0.0), Vec3::Y, 5.0).is_none());
    }
}
