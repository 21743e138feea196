//! Longest-edge bisection of the unit square over heap indices: a node's triangle and its
//! neighbours at the same depth follow from its index bits alone (no pointers, so a GPU thread
//! computes them from a leaf's index).
//!
//! A triangle is `[h0, apex, h1]`, counter-clockwise, with its longest edge (the hypotenuse)
//! from `h1` to `h0` and the right angle at the apex. Bisecting at `m`, the hypotenuse's
//! midpoint, gives child `2k = [apex, m, h0]` and child `2k + 1 = [h1, m, apex]`: each is
//! counter-clockwise with its hypotenuse on a leg of the parent. The square `(0,0)–(1,1)` is
//! node 1; node 2 is `[(0,0), (1,0), (1,1)]` and node 3 is `[(1,1), (0,1), (0,0)]`, which share
//! the diagonal.

use glam::DVec2;

use crate::depth_of;

/// A node's neighbours at its own depth, across its left leg `[h0, apex]`, its right leg
/// `[apex, h1]` and its hypotenuse `[h1, h0]`; 0 where that edge is on the square's boundary.
/// A neighbour index names a node of the uniform subdivision: in an adaptive mesh the leaf
/// there may be that node's parent (a conforming mesh differs by at most one level across an
/// edge).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Neighbours {
    pub left: u64,
    pub right: u64,
    pub edge: u64,
}

/// Doubles a neighbour index, plus `bit`, keeping the boundary (0) as it is.
fn child(n: u64, bit: u64) -> u64 {
    if n == 0 {
        0
    } else {
        2 * n + bit
    }
}

/// The same-depth neighbours of node `k` (`k ≥ 2`). Walking down from the base triangle, the
/// children of a node with neighbours `(L, R, E)` have
/// `2k: (2k + 1, 2E + 1, 2L + 1)` and `2k + 1: (2E, 2k, 2R)`: a shared leg is always one
/// triangle's left leg and the other's right leg, and a hypotenuse's halves go to `E`'s
/// children nearest each end (checked against the geometry in the tests).
pub fn neighbours(k: u64) -> Neighbours {
    let d = depth_of(k);
    let base = k >> (d - 1);
    let mut n = Neighbours {
        left: 0,
        right: 0,
        edge: base ^ 1,
    };
    let mut node = base;
    for level in (0..d - 1).rev() {
        let bit = (k >> level) & 1;
        n = if bit == 0 {
            Neighbours {
                left: 2 * node + 1,
                right: child(n.edge, 1),
                edge: child(n.left, 1),
            }
        } else {
            Neighbours {
                left: child(n.edge, 0),
                right: 2 * node,
                edge: child(n.right, 0),
            }
        };
        node = 2 * node + bit;
    }
    n
}

/// Node `k`'s triangle `[h0, apex, h1]` in the unit square (`k ≥ 2`), exact in binary
/// fractions down to depth 50.
pub fn triangle(k: u64) -> [DVec2; 3] {
    let d = depth_of(k);
    let mut t = if k >> (d - 1) == 2 {
        [DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(1.0, 1.0)]
    } else {
        [DVec2::new(1.0, 1.0), DVec2::new(0.0, 1.0), DVec2::new(0.0, 0.0)]
    };
    for level in (0..d - 1).rev() {
        let [h0, apex, h1] = t;
        let m = 0.5 * (h0 + h1);
        t = if (k >> level) & 1 == 0 {
            [apex, m, h0]
        } else {
            [h1, m, apex]
        };
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The edge `[a, b]` of `t` in its order: left leg, right leg, hypotenuse.
    fn edges(t: [DVec2; 3]) -> [[DVec2; 2]; 3] {
        [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]]
    }

    #[test]
    fn same_depth_neighbours_share_the_edge_they_are_named_for() {
        // Every node of the uniform subdivision at depths 1..=12: 2 to 8,190 triangles.
        for d in 1..=12u32 {
            let mut boundary = 0;
            for k in (1u64 << d)..(2u64 << d) {
                let t = triangle(k);
                let n = neighbours(k);
                for (which, (e, nb)) in edges(t).into_iter().zip([n.left, n.right, n.edge]).enumerate() {
                    if nb == 0 {
                        boundary += 1;
                        let on_border = |p: DVec2| p.x == 0.0 || p.x == 1.0 || p.y == 0.0 || p.y == 1.0;
                        let mid = 0.5 * (e[0] + e[1]);
                        assert!(
                            on_border(e[0]) && on_border(e[1]) && on_border(mid),
                            "node {k} edge {which} is inside"
                        );
                        continue;
                    }
                    assert_eq!(depth_of(nb), d, "node {k} neighbour {nb}");
                    let other = edges(triangle(nb));
                    // Counter-clockwise neighbours run a shared edge the other way.
                    assert!(
                        other.iter().any(|o| o[0] == e[1] && o[1] == e[0]),
                        "node {k} edge {which} {e:?} is not an edge of {nb}: {other:?}"
                    );
                }
            }
            // The square's perimeter, 4, in edges of this depth's length.
            assert!(boundary > 0, "depth {d}");
        }
    }

    #[test]
    fn children_halve_the_area_and_stay_counter_clockwise() {
        for k in 2u64..4096 {
            let [a, b, c] = triangle(k);
            let area = 0.5 * (b - a).perp_dot(c - a);
            assert!(area > 0.0, "node {k} is clockwise");
            assert_eq!(area, 0.5f64.powi(depth_of(k) as i32), "node {k}");
            // The hypotenuse is the longest edge.
            assert!((c - a).length() > (b - a).length() && (c - a).length() > (c - b).length());
        }
    }
}
