#version 450
// Domain stage: evaluates the patch at the tessellator's (u, v), displaces by
// d = scale · (h − midlevel), and writes clip position and shading inputs.
//
// Watertightness, two parts:
// * A point on a patch edge depends only on that edge's two endpoints, and is interpolated from
//   the endpoint that sorts first, so the two patches sharing the edge compute it with the same
//   operands in the same order (the tessellator places edge points at exactly complementary
//   parameters t and 1 − t).
// * Those operands are the same in both patches even where the mesh splits there (hard edges,
//   UV seams): displacement reads the dominant-edge data (tessera_mesh::watertight, compact form
//   in watertight_gpu), which give every edge and corner its owner's UVs and every position one
//   shared direction. The
//   height map is sampled at those UVs and the point moves along that direction; shading keeps
//   the patch's own UVs and normals.
#include "common.glsl"
#define VARYING_OUT
#include "varyings.glsl"

#if defined(DOMAIN_TRIANGLES)
#define NCP 3
#define DOMAIN_LAYOUT triangles
#else
#define NCP 4
#define DOMAIN_LAYOUT quads
#endif
#ifndef SPACING
#define SPACING equal_spacing
#endif
// Counter-clockwise with a lower-left domain origin (set by the pipeline), as in OpenGL.
layout(DOMAIN_LAYOUT, SPACING, ccw) in;

layout(constant_id = 4) const bool DISPLACE = false;

layout(push_constant) uniform PushBlock { uint object_index; uint patch_base; } push;

// Dominant-edge data in compact form (tessera_mesh::watertight_gpu). It is found through the
// control points' vertex indices, never through gl_PrimitiveID: lavapipe restarts
// gl_PrimitiveID every 1,024 control points within a draw, which read other patches' data and
// cracked every mesh of more than 341 triangle (256 quad) patches.
// * Per vertex (index patch_base + vertex): 3 vec2, the shared displacement direction (xyz)
//   and its scale (w), then the corner owner's UV at the vertex's position.
// * Per seam edge (where a patch's UVs differ from the edge owner's): a hash-table slot of 3
//   uvec2, the key (the two global vertex indices, smaller first), then the owner's UV at each.
layout(set = 0, binding = 2, std430) readonly buffer VertexRecordBlock {
    vec2 vertex_records[];
};
layout(set = 0, binding = 3, std430) readonly buffer SeamBlock {
    uvec2 seams[];
};

layout(location = 0) in vec3 tc_position[];
layout(location = 1) in vec3 tc_normal[];
layout(location = 2) in vec2 tc_uv[];
layout(location = 6) in uint tc_vertex[];
#if TANGENT
layout(location = 3) in vec4 tc_tangent[];
#define TC_TANGENT(i) tc_tangent[i]
#else
#define TC_TANGENT(i) vec4(1.0, 0.0, 0.0, 1.0)
#endif
#if PATCH_EXTRAS
// Shading-only attributes (COLOR_0, TEXCOORD_1): interpolated plainly, since nothing that
// places a vertex depends on them.
layout(location = 4) in vec4 tc_color[];
layout(location = 5) in vec2 tc_uv1[];
#endif

struct Surface {
    vec3 p;
    vec3 n;
    vec2 uv;
    vec4 t;
    vec2 huv;  // where the height map is sampled
    vec4 dir;  // displacement direction (object space) and scale
};

Surface at(int i) {
    return Surface(tc_position[i], tc_normal[i], tc_uv[i], TC_TANGENT(i), tc_uv[i], vec4(0.0));
}

uint global_vertex(int i) {
    return push.patch_base + tc_vertex[i];
}

// The shared displacement direction (xyz) and scale (w) at control point i.
vec4 shared_direction(int i) {
    uint b = 3u * global_vertex(i);
    return vec4(vertex_records[b], vertex_records[b + 1u]);
}

// The corner owner's UV at control point i's position.
vec2 corner_owner_uv(int i) {
    return vertex_records[3u * global_vertex(i) + 2u];
}

// tessera_mesh::watertight_gpu::seam_hash.
uint seam_hash(uvec2 k, uint mask) {
    uint y = k.y * 0x85EBCA77u;
    uint h = (k.x * 0x9E3779B1u) ^ ((y << 13) | (y >> 19));
    return (h ^ (h >> 16)) & mask;
}

// The edge owner's UVs at control points ia and ib, where they differ from this patch's own;
// false where the edge is not a seam (then the patch's own UVs are the owner's).
bool seam_uvs(int ia, int ib, out vec2 ua, out vec2 ub) {
    uint va = global_vertex(ia);
    uint vb = global_vertex(ib);
    uvec2 key = va < vb ? uvec2(va, vb) : uvec2(vb, va);
    uint slots = uint(seams.length()) / 3u;
    uint mask = slots - 1u;
    uint i = seam_hash(key, mask);
    // Linear probing; the table always has an empty slot, and the bound is a guard.
    for (uint n = 0u; n < slots; ++n) {
        uvec2 k = seams[3u * i];
        if (k == uvec2(0xFFFFFFFFu)) {
            return false;
        }
        if (k == key) {
            vec2 u0 = uintBitsToFloat(seams[3u * i + 1u]);
            vec2 u1 = uintBitsToFloat(seams[3u * i + 2u]);
            ua = va < vb ? u0 : u1;
            ub = va < vb ? u1 : u0;
            return true;
        }
        i = (i + 1u) & mask;
    }
    return false;
}

// Corner i exactly: the corner owner's UV and the shared direction.
Surface corner(int i) {
    Surface s = at(i);
    if (DISPLACE) {
        s.huv = corner_owner_uv(i);
        s.dir = shared_direction(i);
    }
    return s;
}

bool before(vec3 a, vec3 b) {
    return a.x < b.x || (a.x == b.x && (a.y < b.y || (a.y == b.y && a.z < b.z)));
}

// Point at parameter t from a to b on the edge from control point ia to ib, computed from whichever endpoint sorts first.
Surface edge(int ia, int ib, float t) {
    if (t == 0.0) return corner(ia);
    if (t == 1.0) return corner(ib);
    Surface a = at(ia);
    Surface b = at(ib);
    if (DISPLACE) {
        if (all(equal(a.p, b.p))) {
            // A degenerate edge (a UV sphere's pole) is one point in space: it samples one UV
            // along its length, or it would open into a loop.
            a.huv = corner_owner_uv(ia);
            b.huv = a.huv;
        } else {
            vec2 ua;
            vec2 ub;
            if (seam_uvs(ia, ib, ua, ub)) {
                a.huv = ua;
                b.huv = ub;
            }
        }
        a.dir = shared_direction(ia);
        b.dir = shared_direction(ib);
    }
    if (before(b.p, a.p)) {
        Surface s = a;
        a = b;
        b = s;
        t = 1.0 - t;
    }
    // Every attribute is `precise`: the normal and UV decide the displaced position too, and
    // without it the two patches' inlined copies may contract these differently (into FMAs).
    precise float s = 1.0 - t;
    precise vec3 p = a.p * s + b.p * t;
    precise vec3 n = a.n * s + b.n * t;
    precise vec2 uv = a.uv * s + b.uv * t;
    precise vec4 tt = a.t * s + b.t * t;
    precise vec2 huv = a.huv * s + b.huv * t;
    precise vec4 dir = a.dir * s + b.dir * t;
    return Surface(p, n, uv, tt, huv, dir);
}

Surface evaluate() {
    float u = gl_TessCoord.x;
    float v = gl_TessCoord.y;
#if NCP == 4
    // Edges first (u or v exactly 0 or 1), then the bilinear interior.
    if (v == 0.0) return edge(0, 1, u);
    if (v == 1.0) return edge(3, 2, u);
    if (u == 0.0) return edge(0, 3, v);
    if (u == 1.0) return edge(1, 2, v);
    Surface s;
    precise vec3 p = mix(mix(tc_position[0], tc_position[1], u), mix(tc_position[3], tc_position[2], u), v);
    s.p = p;
    s.n = mix(mix(tc_normal[0], tc_normal[1], u), mix(tc_normal[3], tc_normal[2], u), v);
    s.uv = mix(mix(tc_uv[0], tc_uv[1], u), mix(tc_uv[3], tc_uv[2], u), v);
    s.t = mix(mix(TC_TANGENT(0), TC_TANGENT(1), u), mix(TC_TANGENT(3), TC_TANGENT(2), u), v);
    s.huv = s.uv;
    s.dir = DISPLACE ? mix(mix(shared_direction(0), shared_direction(1), u), mix(shared_direction(3), shared_direction(2), u), v) : vec4(0.0);
    return s;
#else
    float w = gl_TessCoord.z;
    if (u == 0.0) return edge(1, 2, w);
    if (v == 0.0) return edge(0, 2, w);
    if (w == 0.0) return edge(0, 1, v);
    Surface s;
    precise vec3 p = u * tc_position[0] + v * tc_position[1] + w * tc_position[2];
    s.p = p;
    s.n = u * tc_normal[0] + v * tc_normal[1] + w * tc_normal[2];
    s.uv = u * tc_uv[0] + v * tc_uv[1] + w * tc_uv[2];
    s.t = u * TC_TANGENT(0) + v * TC_TANGENT(1) + w * TC_TANGENT(2);
    s.huv = s.uv;
    s.dir = DISPLACE ? u * shared_direction(0) + v * shared_direction(1) + w * shared_direction(2) : vec4(0.0);
    return s;
#endif
}

void main() {
    ObjectData o = objects[push.object_index];
    Surface s = evaluate();
    // Guard: interpolated normals cancel where a patch's corners face opposite ways; without it
    // tests/hard_cases/opposite_normals.toml opens notches (NaN vertices drop their triangles).
    precise vec3 n = safe_normalize(s.n, vec3(0.0, 1.0, 0.0));
    precise vec3 p = s.p;
    if (DISPLACE) {
        precise float h = textureLod(height_tex, s.huv, 0.0).r;
        precise float d = o.displacement.x * (h - o.displacement.y);
        // Guard: the shared directions cancel across a two-sided sheet; fall back to the normal.
        precise vec3 dir = safe_normalize(mat3(o.normal_matrix) * s.dir.xyz, n);
        p += dir * (s.dir.w * d);
    }
    // Guard: interpolated tangents cancel where a patch's corners are mirrored.
    vec4 t = vec4(safe_normalize(s.t.xyz, any_perpendicular(n)), s.t.w < 0.0 ? -1.0 : 1.0);
    write_varyings(p, n, t, s.uv, push.object_index);
#if NM == NM_DEBUG
#if NCP == 4
    v_tess_level = 0.25 * (gl_TessLevelOuter[0] + gl_TessLevelOuter[1] + gl_TessLevelOuter[2] + gl_TessLevelOuter[3]);
#else
    v_tess_level = (gl_TessLevelOuter[0] + gl_TessLevelOuter[1] + gl_TessLevelOuter[2]) / 3.0;
#endif
#endif
#if PATCH_EXTRAS
#if NCP == 4
    vec2 q = gl_TessCoord.xy;
    v_color = mix(mix(tc_color[0], tc_color[1], q.x), mix(tc_color[3], tc_color[2], q.x), q.y);
    v_uv1 = mix(mix(tc_uv1[0], tc_uv1[1], q.x), mix(tc_uv1[3], tc_uv1[2], q.x), q.y);
#else
    vec3 q = gl_TessCoord;
    v_color = q.x * tc_color[0] + q.y * tc_color[1] + q.z * tc_color[2];
    v_uv1 = q.x * tc_uv1[0] + q.y * tc_uv1[1] + q.z * tc_uv1[2];
#endif
#endif
    // `precise`: see mesh.vert.
    precise vec4 clip = frame.view_proj * vec4(p, 1.0);
    gl_Position = clip;
}
