#version 450
// The leaf draw of a subdivided grid (tessera-subdivide): vertex i is corner i % 3 of leaf
// i / 3, decoded from the tree; the grid point there is displaced along the grid's normal by
// d = scale · (h − midlevel), the height map sampled bilinearly at level 0 as the domain stage
// and the split rule sample it. No vertex buffers: an indirect draw of three vertices a leaf.
#include "common.glsl"
#define VARYING_OUT
#include "varyings.glsl"
#define CBT_VERTEX
#include "cbt.glsl"

layout(push_constant) uniform PushBlock { uint object_index; } push;

void main() {
    ObjectData o = objects[push.object_index];
    uint k = decode(uint(gl_VertexIndex) / 3u);
    vec2 t[3];
    leaf_triangle(k, t[0], t[1], t[2]);
    // The leaves are counter-clockwise in (u, v); u runs along +X and v along +Z, which is
    // clockwise seen from +Y, so the corners go in reverse.
    vec2 q = t[2u - uint(gl_VertexIndex) % 3u];
    // outer: the grid's size (xy) and uv_repeat (zw); tessera_mesh::generate::grid's layout.
    vec2 uv = q * o.outer.zw;
    vec3 local = vec3((q.x - 0.5) * o.outer.x, 0.0, (q.y - 0.5) * o.outer.y);
    vec3 n = safe_normalize(mat3(o.normal_matrix) * vec3(0.0, 1.0, 0.0), vec3(0.0, 1.0, 0.0));
    precise vec3 p = (o.model * vec4(local, 1.0)).xyz;
    if (o.displacement.x != 0.0) {
        precise float h = textureLod(height_tex, uv, 0.0).r;
        p += n * (o.displacement.x * (h - o.displacement.y));
    }
    // Tests only (TestKnobs::crack_subdivided_leaves): odd leaves raised by inner.x, opening a
    // step along every edge they share with even ones. A subdivided grid has no levels, so inner
    // is 0 otherwise and this adds nothing.
    p += n * (o.inner.x * float((uint(gl_VertexIndex) / 3u) & 1u));
    vec4 tangent = vec4(safe_normalize(mat3(o.model) * vec3(1.0, 0.0, 0.0), any_perpendicular(n)), o.misc.x);
    write_varyings(p, n, tangent, uv, push.object_index);
#if NM == NM_DEBUG
    // The heat map shows the leaf's depth: the root's two halves (depth 1) blue, DEPTH red.
    v_tess_level = 1.0 + 63.0 * float(depth_of(k) - 1u) / float(max(DEPTH - 1u, 1u));
#endif
    precise vec4 clip = frame.view_proj * vec4(p, 1.0);
    gl_Position = clip;
}
