// The concurrent binary tree on the GPU, as crates/tessera-cbt keeps it on the CPU (same bytes:
// each 64-bit word of leaf bits is two uints, low first). Heap indices are 1-based; node k has
// children 2k and 2k + 1 and depth findMSB(k). Included by the cbt_*.comp passes and cbt.vert.

// The compute passes bind the tree as set 0, writable; the leaf draw (cbt.vert, CBT_VERTEX) as
// set 2, read-only, with `found` bound to the live bits.
#ifdef CBT_VERTEX
#define CBT_SET 2
#define CBT_ACCESS readonly
layout(constant_id = 30) const uint DEPTH = 16;
#else
#define CBT_SET 0
#define CBT_ACCESS
layout(constant_id = 0) const uint DEPTH = 16;
// Invocations per workgroup of the split and merge passes: 64, or 1 on lavapipe (Mesa 22.3),
// which loses atomicOr/atomicAnd updates that lanes of one workgroup make to one word at once.
layout(constant_id = 1) const uint GROUP = 64;
// Dispatches are two-dimensional, at most MAX_GROUPS_X workgroups along x, so that no count
// passes 65,535, the least maxComputeWorkGroupCount a device may have (a depth-28 reduction
// level is 65,536 groups; a million leaves one lane each are a million).
const uint MAX_GROUPS_X = 32768u;
// This invocation's index across all of a two-dimensional dispatch of `group_size` lanes a
// workgroup (given, not read from gl_WorkGroupSize: this file comes before the passes declare
// their sizes, and before that glslang reads gl_WorkGroupSize as 1).
uint invocation_index(uint group_size) {
    return (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * group_size + gl_LocalInvocationID.x;
}
#endif

// The leaf bits, live: split and merge passes set and clear them with atomics.
layout(set = CBT_SET, binding = 0, std430) CBT_ACCESS buffer Bits { uint bits[]; };
// Sums of the nodes at depth <= DEPTH - 6, heap-indexed (index 0 unused).
layout(set = CBT_SET, binding = 1, std430) CBT_ACCESS buffer Sums { uint sums[]; };
// The bits as the pass found them (copied before each pass), so that every thread decodes
// the same tree while others write the live bits.
layout(set = CBT_SET, binding = 2, std430) readonly buffer Found { uint found[]; };

uint depth_of(uint k) {
    return uint(findMSB(k));
}

// The leaf bit where node k's range starts.
uint bit_of(uint k) {
    return (k << (DEPTH - depth_of(k))) - (1u << DEPTH);
}

// Leaves in k's subtree: stored down to depth DEPTH - 6, a masked popcount below (a span of at
// most 32 bits, so within one uint).
uint node_sum(uint k) {
    uint d = depth_of(k);
    if (d + 6u <= DEPTH) {
        return sums[k];
    }
    uint b = bit_of(k);
    uint span = 1u << (DEPTH - d);
    uint mask = span == 32u ? 0xffffffffu : ((1u << span) - 1u) << (b & 31u);
    return uint(bitCount(found[b >> 5] & mask));
}

// The heap index of leaf i (in bit order).
uint decode(uint i) {
    uint k = 1u;
    while (node_sum(k) > 1u) {
        uint left = node_sum(2u * k);
        if (i < left) {
            k = 2u * k;
        } else {
            i -= left;
            k = 2u * k + 1u;
        }
    }
    return k;
}

bool is_leaf(uint k) {
    return k >= 2u && depth_of(k) <= DEPTH && node_sum(k) == 1u && node_sum(k ^ 1u) >= 1u;
}

uint child_of(uint n, uint bit) {
    return n == 0u ? 0u : 2u * n + bit;
}

// Same-depth neighbours of k (k >= 2): (left leg, right leg, hypotenuse), 0 on the border.
uvec3 neighbours(uint k) {
    uint d = depth_of(k);
    uint node = k >> (d - 1u);
    uvec3 n = uvec3(0u, 0u, node ^ 1u);
    for (int level = int(d) - 2; level >= 0; --level) {
        uint bit = (k >> uint(level)) & 1u;
        if (bit == 0u) {
            n = uvec3(2u * node + 1u, child_of(n.z, 1u), child_of(n.x, 1u));
        } else {
            n = uvec3(child_of(n.z, 0u), 2u * node, child_of(n.y, 0u));
        }
        node = 2u * node + bit;
    }
    return n;
}

// Node k's triangle [h0, apex, h1] in the unit square (k >= 2): exact binary fractions.
void leaf_triangle(uint k, out vec2 t0, out vec2 t1, out vec2 t2) {
    uint d = depth_of(k);
    if ((k >> (d - 1u)) == 2u) {
        t0 = vec2(0.0, 0.0);
        t1 = vec2(1.0, 0.0);
        t2 = vec2(1.0, 1.0);
    } else {
        t0 = vec2(1.0, 1.0);
        t1 = vec2(0.0, 1.0);
        t2 = vec2(0.0, 0.0);
    }
    for (int level = int(d) - 2; level >= 0; --level) {
        vec2 m = 0.5 * (t0 + t2);
        vec2 h0 = t0, apex = t1, h1 = t2;
        if (((k >> uint(level)) & 1u) == 0u) {
            t0 = apex;
            t1 = m;
            t2 = h0;
        } else {
            t0 = h1;
            t1 = m;
            t2 = apex;
        }
    }
}
