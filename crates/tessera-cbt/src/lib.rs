//! Concurrent binary trees (Dupuy, HPG 2020) and longest-edge bisection of a square, on the CPU:
//! the reference that the compute subdivision (issue 24) mirrors pass for pass, and the place
//! where its invariants are proven without a GPU.
//!
//! * [`Cbt`] is the tree: one bit per node at the deepest level marks where a leaf starts, and
//!   a sum-reduction over the bits counts leaves per subtree, so the i-th leaf is found by one
//!   walk down ([`Cbt::decode`]). A split sets one bit, a merge clears one; both commute, which is
//!   what lets a GPU run them from many threads with atomic OR and AND.
//! * [`leb`] is longest-edge bisection over heap indices: a node's triangle and its same-depth
//!   neighbours come from its index bits alone; [`Subdivision`] splits and merges leaves against
//!   a caller's rule while keeping the mesh conforming (no T-junctions, so no cracks).
//!
//! Heap indices are 1-based: node `k` has children `2k` and `2k + 1` and depth `⌊log₂ k⌋`. The
//! square is node 1 and never a leaf; its two triangles are nodes 2 and 3.

#![forbid(unsafe_code)]

mod cbt;
pub mod leb;
mod subdivision;
pub mod terrain;

pub use cbt::Cbt;
pub use subdivision::{Subdivision, UpdateStats, Want};

/// Everything that can go wrong building a tree.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    #[error("max_depth = {0}: use {min}..={max}", min = MIN_DEPTH, max = MAX_DEPTH)]
    Depth(u32),
    #[error("a tree of depth {depth} has {} words of bits, not {words}", 1usize << (depth - 6))]
    Words { depth: u32, words: usize },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// The shallowest tree: one 64-bit word of leaf bits.
pub const MIN_DEPTH: u32 = 6;
/// The deepest tree: 2²⁸ leaf bits (32 MiB of bits, 32 MiB of sums).
pub const MAX_DEPTH: u32 = 28;

/// The depth of heap node `k` (`k ≥ 1`).
pub fn depth_of(k: u64) -> u32 {
    63 - k.leading_zeros()
}

/// Whether `cbt`'s leaves tile the square with no T-junction: every leaf edge is on the
/// square's border or has its reverse twin, and the leaves' areas sum to 1. `Err` names the
/// first edge without a twin. What a crack-free mesh of the leaves needs; for tests and tools
/// (it hashes every edge).
pub fn check_conforming(cbt: &Cbt) -> std::result::Result<(), String> {
    use glam::DVec2;
    use leb::triangle;
    use std::collections::HashSet;
    let key = |p: DVec2| (p.x.to_bits(), p.y.to_bits());
    let leaves = cbt.leaves();
    let mut edges = HashSet::with_capacity(3 * leaves.len());
    for &k in &leaves {
        let t = triangle(k);
        for i in 0..3 {
            if !edges.insert((key(t[i]), key(t[(i + 1) % 3]))) {
                return Err(format!("leaf {k}: edge {}–{} twice", t[i], t[(i + 1) % 3]));
            }
        }
    }
    for &k in &leaves {
        let t = triangle(k);
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            let on_border = (a.x == b.x && (a.x == 0.0 || a.x == 1.0)) || (a.y == b.y && (a.y == 0.0 || a.y == 1.0));
            if !on_border && !edges.contains(&(key(b), key(a))) {
                return Err(format!(
                    "leaf {k}: edge {a}–{b} has no twin: a T-junction ({} leaves)",
                    leaves.len()
                ));
            }
        }
    }
    let area: f64 = leaves
        .iter()
        .map(|&k| {
            let [a, b, c] = triangle(k);
            0.5 * (b - a).perp_dot(c - a)
        })
        .sum();
    if area != 1.0 {
        return Err(format!("the leaves cover {area} of the square"));
    }
    Ok(())
}

/// Test helper: [`check_conforming`] as an assertion.
#[cfg(test)]
pub(crate) fn assert_conforming(s: &Subdivision) {
    if let Err(e) = check_conforming(s.cbt()) {
        panic!("{e}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_split_without_its_neighbour_is_a_t_junction() {
        let mut t = Cbt::new(8).unwrap();
        assert_eq!(check_conforming(&t), Ok(()));
        // Node 2 bisected alone: its hypotenuse, the diagonal, gains a midpoint node 3 lacks.
        t.set(5);
        t.reduce();
        let e = check_conforming(&t).unwrap_err();
        assert!(e.contains("T-junction"), "{e}");
        // Splitting node 3 too mends it.
        t.set(7);
        t.reduce();
        assert_eq!(check_conforming(&t), Ok(()));
    }
}
