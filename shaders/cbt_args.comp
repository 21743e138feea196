#version 450
// The batch pass: the next pass's dispatch size and the leaf draw's arguments, from the root's
// sum (one thread).
#include "cbt.glsl"

layout(local_size_x = 1) in;
// VkDispatchIndirectCommand, then VkDrawIndirectCommand.
layout(set = 0, binding = 3, std430) buffer Args {
    uint dispatch_args[3];
    uint draw_args[4];
} args;

void main() {
    uint n = sums[1];
    uint groups = max((n + GROUP - 1u) / GROUP, 1u);
    args.dispatch_args[0] = min(groups, MAX_GROUPS_X);
    args.dispatch_args[1] = (groups + MAX_GROUPS_X - 1u) / MAX_GROUPS_X;
    args.dispatch_args[2] = 1u;
    args.draw_args[0] = 3u * n;
    args.draw_args[1] = 1u;
    args.draw_args[2] = 0u;
    args.draw_args[3] = 0u;
}
