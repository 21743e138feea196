#version 450
// The sum reduction, one dispatch per level: at depth DEPTH - 6 a thread counts one 64-bit
// word's bits; above it, a thread adds its node's two children.
#include "cbt.glsl"

layout(local_size_x = 64) in;
layout(push_constant) uniform Push {
    uint level;
} pc;

void main() {
    uint t = invocation_index(64u);
    uint first = 1u << pc.level;
    if (t >= first) {
        return;
    }
    uint k = first + t;
    if (pc.level + 6u == DEPTH) {
        sums[k] = uint(bitCount(bits[2u * t]) + bitCount(bits[2u * t + 1u]));
    } else {
        sums[k] = sums[2u * k] + sums[2u * k + 1u];
    }
}
