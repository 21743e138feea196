#version 450
// The split pass: one thread per leaf; a leaf that asks to split sets its right child's bit,
// and its hypotenuse neighbours' up the chain that conformity needs (tessera_cbt's split_bits).
#include "cbt.glsl"
#include "cbt_rule.glsl"

layout(local_size_x_id = 1) in;

void set_bit(uint k) {
    uint b = bit_of(k);
    atomicOr(bits[b >> 5], 1u << (b & 31u));
}

void split(uint k) {
    set_bit(2u * k + 1u);
    uint n = neighbours(k).z;
    while (n > 1u) {
        set_bit(2u * n + 1u);
        uint p = n >> 1;
        if (p <= 1u) {
            break;
        }
        set_bit(2u * p + 1u);
        n = neighbours(p).z;
    }
}

void main() {
    uint i = invocation_index(GROUP);
    if (i >= sums[1]) {
        return;
    }
    uint k = decode(i);
    if (depth_of(k) < DEPTH && want(k) == WANT_SPLIT) {
        split(k);
    }
}
