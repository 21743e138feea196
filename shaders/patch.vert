#version 450
// Tessellated objects: the vertex stage only passes control points through, in world space.
// No clip-space transform happens here; the evaluation stage does it after displacement.
#include "common.glsl"

layout(push_constant) uniform PushBlock { uint object_index; } push;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
#if TANGENT
layout(location = 3) in vec4 in_tangent;
#endif

#if PATCH_EXTRAS
// Bindings 1 and 2: COLOR_0 and TEXCOORD_1, each either the mesh's stream or one constant
// element (stride 0) where the mesh has none.
layout(location = 4) in vec4 in_color;
layout(location = 5) in vec2 in_uv1;
layout(location = 4) out vec4 cp_color;
layout(location = 5) out vec2 cp_uv1;
#endif

// The vertex's index in its mesh: the evaluation stage finds the watertightness data by it
// (never by gl_PrimitiveID; see patch.tese).
layout(location = 6) out uint cp_vertex;

layout(location = 0) out vec3 cp_position;
layout(location = 1) out vec3 cp_normal;
layout(location = 2) out vec2 cp_uv;
#if TANGENT
layout(location = 3) out vec4 cp_tangent;
#endif

void main() {
    ObjectData o = objects[push.object_index];
    cp_position = (o.model * vec4(in_position, 1.0)).xyz;
    // Guard: a zero normal in the mesh data (glTF files have them).
    cp_normal = safe_normalize(mat3(o.normal_matrix) * in_normal, vec3(0.0, 1.0, 0.0));
    cp_uv = in_uv;
    cp_vertex = uint(gl_VertexIndex);
#if PATCH_EXTRAS
    cp_color = in_color;
    cp_uv1 = in_uv1;
#endif
#if TANGENT
    // Guard: a zero tangent in the mesh data.
    cp_tangent = vec4(safe_normalize(mat3(o.model) * in_tangent.xyz, any_perpendicular(cp_normal)), in_tangent.w * o.misc.x);
#endif
}
