//! The concurrent binary tree: leaf bits at the deepest level and their sum-reduction.

use crate::{depth_of, Error, Result, MAX_DEPTH, MIN_DEPTH};

/// A concurrent binary tree of depth `D`: bit `b` of the `2^D` leaf bits is set where a leaf's
/// range starts (a node at depth `d` covers `2^(D−d)` bits). Sums are kept for the nodes down to
/// depth `D − 6`, one per 64-bit word; below that a sum is a masked popcount of the word.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cbt {
    depth: u32,
    bits: Vec<u64>,
    /// Heap-indexed sums of nodes at depth ≤ `depth − 6` (index 0 unused).
    sums: Vec<u32>,
}

impl Cbt {
    /// A tree of `max_depth` whose leaves are nodes 2 and 3 (the square's two triangles).
    pub fn new(max_depth: u32) -> Result<Cbt> {
        if !(MIN_DEPTH..=MAX_DEPTH).contains(&max_depth) {
            return Err(Error::Depth(max_depth));
        }
        let words = 1usize << (max_depth - 6);
        let mut t = Cbt {
            depth: max_depth,
            bits: vec![0; words],
            sums: vec![0; 2 * words],
        };
        t.set(2);
        t.set(3);
        t.reduce();
        Ok(t)
    }

    /// The deepest level a leaf may reach.
    pub fn max_depth(&self) -> u32 {
        self.depth
    }

    /// The leaf bits, one 64-bit word per 64 deepest nodes (little-endian: the GPU reads each
    /// word as two 32-bit halves, low first).
    pub fn bits(&self) -> &[u64] {
        &self.bits
    }

    /// The stored sums, heap-indexed (index 0 unused): nodes at depth ≤ `max_depth − 6`.
    pub fn sums(&self) -> &[u32] {
        &self.sums
    }

    /// A tree from bits read back from a GPU heap; the sums are recomputed from them.
    pub fn from_bits(max_depth: u32, bits: Vec<u64>) -> Result<Cbt> {
        let mut t = Cbt::new(max_depth)?;
        if bits.len() != t.bits.len() {
            return Err(Error::Words {
                depth: max_depth,
                words: bits.len(),
            });
        }
        t.bits = bits;
        t.reduce();
        Ok(t)
    }

    /// Bytes of bits and sums: what a GPU buffer of this tree holds.
    pub fn heap_bytes(&self) -> usize {
        self.bits.len() * 8 + self.sums.len() * 4
    }

    /// The leaf bit where node `k`'s range starts.
    fn bit(&self, k: u64) -> usize {
        let d = depth_of(k);
        debug_assert!(d <= self.depth, "node {k} is deeper than the tree");
        ((k << (self.depth - d)) - (1u64 << self.depth)) as usize
    }

    /// Marks `k` as a leaf's start (the split of its parent sets its right child's).
    pub fn set(&mut self, k: u64) {
        let b = self.bit(k);
        self.bits[b / 64] |= 1 << (b % 64);
    }

    /// Clears `k`'s start bit.
    pub fn clear(&mut self, k: u64) {
        let b = self.bit(k);
        self.bits[b / 64] &= !(1 << (b % 64));
    }

    /// Whether `k`'s start bit is set.
    pub fn is_set(&self, k: u64) -> bool {
        let b = self.bit(k);
        self.bits[b / 64] >> (b % 64) & 1 == 1
    }

    /// Recomputes every stored sum from the bits, words first, then level by level upward.
    pub fn reduce(&mut self) {
        let words = self.bits.len();
        for (w, bits) in self.bits.iter().enumerate() {
            self.sums[words + w] = bits.count_ones();
        }
        for k in (1..words).rev() {
            self.sums[k] = self.sums[2 * k] + self.sums[2 * k + 1];
        }
    }

    /// Leaves in `k`'s subtree (as of the last [`Cbt::reduce`] for nodes at depth ≤ D − 6).
    pub fn sum(&self, k: u64) -> u32 {
        let d = depth_of(k);
        let word_depth = self.depth - 6;
        if d <= word_depth {
            return self.sums[k as usize];
        }
        let b = self.bit(k);
        let span = 1u32 << (self.depth - d);
        let mask = if span == 64 {
            u64::MAX
        } else {
            ((1u64 << span) - 1) << (b % 64)
        };
        (self.bits[b / 64] & mask).count_ones()
    }

    /// How many leaves there are.
    pub fn leaf_count(&self) -> u32 {
        self.sum(1)
    }

    /// The heap index of leaf `i` (in bit order, `i < leaf_count()`): walk down while the
    /// subtree holds more than one leaf. The first node holding exactly one is that leaf, since
    /// leaves partition the bits and its parent held two or more.
    pub fn decode(&self, mut i: u32) -> u64 {
        let mut k = 1u64;
        while self.sum(k) > 1 {
            let left = self.sum(2 * k);
            if i < left {
                k *= 2;
            } else {
                i -= left;
                k = 2 * k + 1;
            }
        }
        k
    }

    /// Whether `k` is a leaf now (sums up to date).
    pub fn is_leaf(&self, k: u64) -> bool {
        k >= 2 && depth_of(k) <= self.depth && self.sum(k) == 1 && self.sum(k ^ 1) >= 1
    }

    /// Every leaf in bit order.
    pub fn leaves(&self) -> Vec<u64> {
        (0..self.leaf_count()).map(|i| self.decode(i)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_tree_has_the_two_base_triangles() {
        let t = Cbt::new(8).unwrap();
        assert_eq!(t.leaves(), vec![2, 3]);
        assert!(t.is_leaf(2) && t.is_leaf(3) && !t.is_leaf(1));
        assert_eq!(Cbt::new(5), Err(Error::Depth(5)));
        assert_eq!(Cbt::new(29), Err(Error::Depth(29)));
    }

    #[test]
    fn splitting_sets_the_right_childs_bit_and_decode_finds_every_leaf() {
        for depth in [6, 7, 12] {
            let mut t = Cbt::new(depth).unwrap();
            // Split node 2 down its left spine to the deepest level, and node 3 once.
            let mut k = 2u64;
            while depth_of(k) < depth {
                t.set(2 * k + 1);
                k *= 2;
            }
            t.set(7);
            t.reduce();
            let leaves = t.leaves();
            assert_eq!(leaves.len() as u32, depth + 2, "depth {depth}: {leaves:?}");
            for &l in &leaves {
                assert!(t.is_leaf(l), "{l}");
            }
            assert_eq!(*leaves.last().unwrap(), 7);
            assert_eq!(leaves[0], 1 << depth);
        }
    }

    #[test]
    fn the_heap_holds_two_bits_per_deepest_node() {
        assert_eq!(Cbt::new(24).unwrap().heap_bytes(), (1 << 21) + (1 << 21));
        assert_eq!(Cbt::new(6).unwrap().heap_bytes(), 8 + 8);
    }
}
