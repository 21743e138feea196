//! Adaptive longest-edge bisection kept in a [`Cbt`]: each update splits the leaves a rule asks
//! to split, with their neighbours as conformity needs, then merges the diamonds whose four
//! leaves all ask to merge. Every decision reads the tree as the pass found it and every write
//! is a bit set or cleared, so the result does not depend on the order leaves are visited: the
//! property a GPU pass with one thread per leaf relies on.

use glam::DVec2;

use crate::leb::{neighbours, triangle};
use crate::{depth_of, Cbt, Result};

/// What a leaf asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Want {
    Split,
    Keep,
    Merge,
}

/// What one update did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct UpdateStats {
    /// Leaves after the update.
    pub leaves: u32,
    /// Leaves that asked to split and could (not at the deepest level).
    pub splits: u32,
    /// Diamonds (or boundary pairs) merged.
    pub merges: u32,
}

/// A conforming longest-edge bisection of the unit square.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Subdivision {
    cbt: Cbt,
}

impl Subdivision {
    /// The square's two triangles, refinable to `max_depth`.
    pub fn new(max_depth: u32) -> Result<Self> {
        Ok(Subdivision {
            cbt: Cbt::new(max_depth)?,
        })
    }

    /// A subdivision from a tree read back from a GPU heap. The tree must be conforming (see
    /// [`crate::check_conforming`]) for updates to keep it so.
    pub fn from_cbt(cbt: Cbt) -> Self {
        Subdivision { cbt }
    }

    pub fn cbt(&self) -> &Cbt {
        &self.cbt
    }

    /// Every leaf in bit order.
    pub fn leaves(&self) -> Vec<u64> {
        self.cbt.leaves()
    }

    /// The bits that splitting leaf `k` sets: its own split, its hypotenuse neighbour's, and up
    /// the chain of coarser neighbours that must split first so that `k`'s neighbour exists.
    /// Reads nothing but `k`'s index.
    pub fn split_bits(&self, k: u64) -> Vec<u64> {
        let mut out = vec![2 * k + 1];
        let mut n = neighbours(k).edge;
        while n > 1 {
            out.push(2 * n + 1);
            let p = n >> 1;
            if p <= 1 {
                break;
            }
            out.push(2 * p + 1);
            n = neighbours(p).edge;
        }
        out
    }

    /// The diamond `p` (with its hypotenuse neighbour) merges when both of `p`'s children and
    /// both of its neighbour's are leaves and all four ask to merge; the bits it clears.
    fn merge_bits(&self, p: u64, wants: &dyn Fn(u64) -> Want) -> Option<Vec<u64>> {
        let leaf_pair = |n: u64| self.cbt.is_leaf(2 * n) && self.cbt.is_leaf(2 * n + 1);
        let merging = |n: u64| wants(2 * n) == Want::Merge && wants(2 * n + 1) == Want::Merge;
        if !(leaf_pair(p) && merging(p)) {
            return None;
        }
        let q = neighbours(p).edge;
        if q == 0 {
            return Some(vec![2 * p + 1]);
        }
        (leaf_pair(q) && merging(q)).then(|| vec![2 * p + 1, 2 * q + 1])
    }

    /// One update: the split pass, a reduction, the merge pass, a reduction. `want` gets a leaf
    /// and its triangle in the unit square.
    pub fn update(&mut self, want: impl Fn(u64, [DVec2; 3]) -> Want) -> UpdateStats {
        let max = self.cbt.max_depth();
        let leaves = self.cbt.leaves();
        let splitting: Vec<u64> = leaves
            .iter()
            .copied()
            .filter(|&k| depth_of(k) < max && want(k, triangle(k)) == Want::Split)
            .collect();
        for &k in &splitting {
            for b in self.split_bits(k) {
                self.cbt.set(b);
            }
        }
        self.cbt.reduce();
        let merges = self.merge_pass(&|k| want(k, triangle(k)));
        UpdateStats {
            leaves: self.cbt.leaf_count(),
            splits: splitting.len() as u32,
            merges,
        }
    }

    /// Merges every diamond that asks to, as found at the start of the pass; reduces.
    fn merge_pass(&mut self, wants: &dyn Fn(u64) -> Want) -> u32 {
        let leaves = self.cbt.leaves();
        // Each diamond is seen from both of its halves; the clears are the same, so it counts once.
        let mut cleared: Vec<u64> = Vec::new();
        let mut merges = 0;
        for &k in &leaves {
            if k & 1 == 1 || k < 4 {
                continue;
            }
            if let Some(bits) = self.merge_bits(k / 2, wants) {
                if !cleared.contains(&bits[0]) {
                    merges += 1;
                }
                cleared.extend(bits);
            }
        }
        for b in cleared {
            self.cbt.clear(b);
        }
        self.cbt.reduce();
        merges
    }

    /// Splits leaf `k` alone (with what conformity needs), for tests and tools; reduces.
    pub fn split(&mut self, k: u64) {
        if depth_of(k) < self.cbt.max_depth() && self.cbt.is_leaf(k) {
            for b in self.split_bits(k) {
                self.cbt.set(b);
            }
            self.cbt.reduce();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::assert_conforming;
    use std::collections::HashSet;

    /// A deterministic stream of numbers in 0..n.
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self, n: u64) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 33) % n
        }
    }

    #[test]
    fn random_splits_and_merges_stay_conforming_at_every_depth() {
        for (depth, seed) in [(6u32, 1u64), (7, 2), (10, 3), (13, 4), (16, 5)] {
            let mut s = Subdivision::new(depth).unwrap();
            let mut rng = Lcg(seed);
            for round in 0..60 {
                let leaves = s.leaves();
                // Split one leaf in four, then merge around a random point.
                let pick: HashSet<u64> = (0..leaves.len() / 4 + 1)
                    .map(|_| leaves[rng.next(leaves.len() as u64) as usize])
                    .collect();
                let centre = DVec2::new(rng.next(1000) as f64 / 1000.0, rng.next(1000) as f64 / 1000.0);
                let st = s.update(|k, t| {
                    let c = (t[0] + t[1] + t[2]) / 3.0;
                    if pick.contains(&k) {
                        Want::Split
                    } else if round % 3 == 2 && (c - centre).length() < 0.4 {
                        Want::Merge
                    } else {
                        Want::Keep
                    }
                });
                assert_conforming(&s);
                assert_eq!(st.leaves as usize, s.leaves().len());
            }
            assert!(s.leaves().len() > 50, "depth {depth}: {} leaves", s.leaves().len());
        }
    }

    #[test]
    fn a_split_deep_in_a_corner_pulls_its_neighbours_along() {
        let mut s = Subdivision::new(12).unwrap();
        // Split the leaf at the origin corner repeatedly: the chain reaches across the diagonal.
        for _ in 0..20 {
            let corner = *s
                .leaves()
                .iter()
                .find(|&&k| triangle(k).contains(&DVec2::ZERO))
                .unwrap();
            s.split(corner);
            assert_conforming(&s);
        }
        let deepest = s.leaves().iter().map(|&k| depth_of(k)).max().unwrap();
        assert_eq!(deepest, 12);
        println!("{} leaves after 20 corner splits", s.leaves().len());
    }

    #[test]
    fn the_split_pass_does_not_depend_on_the_order_leaves_are_visited() {
        let mut s = Subdivision::new(14).unwrap();
        let target = |t: [DVec2; 3]| {
            let c = (t[0] + t[1] + t[2]) / 3.0;
            // Finer toward (0.3, 0.7), as a camera there would ask.
            let wanted = 0.02 + 0.5 * (c - DVec2::new(0.3, 0.7)).length();
            if (t[2] - t[0]).length() > wanted {
                Want::Split
            } else {
                Want::Keep
            }
        };
        for _ in 0..10 {
            s.update(|_, t| target(t));
        }
        let leaves = s.leaves();
        let splitting: Vec<u64> = leaves
            .iter()
            .copied()
            .filter(|&k| target(triangle(k)) == Want::Split)
            .collect();
        let mut forward = s.clone();
        let mut backward = s.clone();
        for &k in &splitting {
            forward.split_bits(k).into_iter().for_each(|b| forward.cbt.set(b));
        }
        for &k in splitting.iter().rev() {
            backward.split_bits(k).into_iter().for_each(|b| backward.cbt.set(b));
        }
        forward.cbt.reduce();
        backward.cbt.reduce();
        assert_eq!(forward, backward);
        assert_conforming(&forward);
        assert!(forward.leaves().len() > leaves.len());
    }

    #[test]
    fn a_target_is_met_and_moving_away_merges_back() {
        let mut s = Subdivision::new(16).unwrap();
        let rule = |eye: DVec2| {
            move |_: u64, t: [DVec2; 3]| {
                let c = (t[0] + t[1] + t[2]) / 3.0;
                // Edge length over distance: a screen-space size, as projected edges give.
                let size = (t[2] - t[0]).length() / ((c - eye).length() + 0.01);
                if size > 0.2 {
                    Want::Split
                } else if size < 0.08 {
                    Want::Merge
                } else {
                    Want::Keep
                }
            }
        };
        let near = DVec2::new(0.1, 0.1);
        let mut counts = Vec::new();
        for _ in 0..30 {
            counts.push(s.update(rule(near)).leaves);
        }
        assert_eq!(counts[28], counts[29], "settled: {counts:?}");
        let settled = counts[29];
        for &k in &s.leaves() {
            if depth_of(k) < 16 {
                assert_ne!(rule(near)(k, triangle(k)), Want::Split, "leaf {k} still wants to split");
            }
        }
        assert_conforming(&s);
        // The same path from scratch gives the same leaves.
        let mut again = Subdivision::new(16).unwrap();
        for _ in 0..30 {
            again.update(rule(near));
        }
        assert_eq!(again, s);
        let far = DVec2::new(8.0, 8.0);
        for _ in 0..30 {
            s.update(rule(far));
        }
        assert_conforming(&s);
        println!("near: {settled} leaves; far: {}", s.leaves().len());
        assert!(s.leaves().len() * 4 < settled as usize, "moving away merges");
    }
}
