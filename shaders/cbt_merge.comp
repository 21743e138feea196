#version 450
// The merge pass: the even child of a diamond's half clears the split bits of the diamond
// when all four leaves (two at the square's border) ask to merge (tessera_cbt's merge_bits).
#include "cbt.glsl"
#include "cbt_rule.glsl"

layout(local_size_x_id = 1) in;

void clear_bit(uint k) {
    uint b = bit_of(k);
    atomicAnd(bits[b >> 5], ~(1u << (b & 31u)));
}

bool leaf_pair(uint n) {
    return is_leaf(2u * n) && is_leaf(2u * n + 1u);
}

bool merging(uint n) {
    return want(2u * n) == WANT_MERGE && want(2u * n + 1u) == WANT_MERGE;
}

void main() {
    uint i = invocation_index(GROUP);
    if (i >= sums[1]) {
        return;
    }
    uint k = decode(i);
    if ((k & 1u) == 1u || k < 4u) {
        return;
    }
    uint p = k >> 1;
    if (!(leaf_pair(p) && merging(p))) {
        return;
    }
    uint q = neighbours(p).z;
    if (q == 0u) {
        clear_bit(2u * p + 1u);
    } else if (leaf_pair(q) && merging(q)) {
        clear_bit(2u * p + 1u);
        clear_bit(2u * q + 1u);
    }
}
