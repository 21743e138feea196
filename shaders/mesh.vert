#version 450
// Static meshes: transforms to world and clip space, then hands the shading inputs on.
#include "common.glsl"
#define VARYING_OUT
#include "varyings.glsl"

layout(push_constant) uniform PushBlock { uint object_index; } push;

layout(location = 0) in vec3 in_position;
#if NM == NM_NONE || NM == NM_TANGENT || NM == NM_DEBUG
// An object-space map replaces the vertex normal outright, and wireframes need none.
layout(location = 1) in vec3 in_normal;
#endif
#if NM != NM_WIRE
layout(location = 2) in vec2 in_uv;
#endif
#if NM == NM_TANGENT || NM == NM_DEBUG
layout(location = 3) in vec4 in_tangent;
#endif
#if VERTEX_COLOR
// Binding 1: a mesh's own colour stream.
layout(location = 4) in vec4 in_color;
#endif
#if UV1
// Binding 2: a mesh's second UV set.
layout(location = 5) in vec2 in_uv1;
#endif

void main() {
    ObjectData o = objects[push.object_index];
    vec4 p = o.model * vec4(in_position, 1.0);
#if NM == NM_NONE || NM == NM_TANGENT || NM == NM_DEBUG
    // Guard: a zero normal in the mesh data (glTF files have them).
    vec3 n = safe_normalize(mat3(o.normal_matrix) * in_normal, vec3(0.0, 1.0, 0.0));
#else
    vec3 n = vec3(0.0, 1.0, 0.0);
#endif
#if NM != NM_WIRE
    vec2 uv = in_uv;
#else
    vec2 uv = vec2(0.0);
#endif
#if NM == NM_TANGENT || NM == NM_DEBUG
    // Guard: a zero tangent in the mesh data.
    vec4 t = vec4(safe_normalize(mat3(o.model) * in_tangent.xyz, any_perpendicular(n)), in_tangent.w * o.misc.x);
#else
    vec4 t = vec4(1.0, 0.0, 0.0, 1.0);
#endif
    write_varyings(p.xyz, n, t, uv, push.object_index);
#if VERTEX_COLOR
    v_color = in_color;
#endif
#if UV1
    v_uv1 = in_uv1;
#endif
    // `precise`: the same position gives the same clip coordinates in every variant (displaced
    // or not, any shading), so two pipelines that place a vertex alike rasterise it alike.
    precise vec4 clip = frame.view_proj * p;
    gl_Position = clip;
    // A glTF file's POINTS are one pixel across (Vulkan needs the size written for point lists;
    // other topologies ignore it).
    gl_PointSize = 1.0;
}
