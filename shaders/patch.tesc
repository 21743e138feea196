#version 450
// Hull stage: chooses tessellation levels per patch and culls invisible patches.
//
// Edge table. Control points are at patch (u, v) = 0:(0,0) 1:(1,0) 2:(1,1) 3:(0,1) for quads,
// barycentric weights (u, v, w) of points 0, 1, 2 for triangles. The Vulkan spec ties each
// outer level to the edge where one domain coordinate is constant:
//
//   quads      outer[0]: u = 0, points 0–3     triangles  outer[0]: u = 0, points 1–2
//              outer[1]: v = 0, points 0–1                outer[1]: v = 0, points 0–2
//              outer[2]: u = 1, points 1–2                outer[2]: w = 0, points 0–1
//              outer[3]: v = 1, points 3–2
//              inner[0]: along u (the v = 0 and v = 1 edges), inner[1]: along v
//
// tessera-pipelines/src/levels.rs holds the same table (EDGE_TABLE_*) and tests check it.
#include "common.glsl"

#if defined(DOMAIN_TRIANGLES)
#define NCP 3
#else
#define NCP 4
#endif
layout(vertices = NCP) out;

layout(constant_id = 2) const bool ADAPTIVE = false;
layout(constant_id = 4) const bool DISPLACE = false;

layout(push_constant) uniform PushBlock { uint object_index; } push;

layout(location = 0) in vec3 cp_position[];
layout(location = 1) in vec3 cp_normal[];
layout(location = 2) in vec2 cp_uv[];
#if TANGENT
layout(location = 3) in vec4 cp_tangent[];
#endif

#if PATCH_EXTRAS
layout(location = 4) in vec4 cp_color[];
layout(location = 5) in vec2 cp_uv1[];
layout(location = 4) out vec4 tc_color[];
layout(location = 5) out vec2 tc_uv1[];
#endif

layout(location = 6) in uint cp_vertex[];
layout(location = 6) out uint tc_vertex[];

layout(location = 0) out vec3 tc_position[];
layout(location = 1) out vec3 tc_normal[];
layout(location = 2) out vec2 tc_uv[];
#if TANGENT
layout(location = 3) out vec4 tc_tangent[];
#endif

// Screen-space length of an edge, from its endpoints only (and symmetric in them), so the two
// patches sharing an edge always agree on its level and no crack opens between them.
float edge_level(vec3 a, vec3 b, ObjectData o) {
    vec3 mid = 0.5 * (a + b);
    // An orthographic camera (viewport.w < 0) keeps screen size independent of distance.
    float d = frame.viewport.w < 0.0 ? 1.0 : max(distance(frame.camera_pos.xyz, mid), frame.viewport.w);
    float pixels = distance(a, b) * frame.viewport.z / d;
    float level = pixels / o.inner.z;
    return clamp(level, o.displacement.w, o.inner.w);
}

bool outside_frustum(ObjectData o) {
    vec3 lo = cp_position[0];
    vec3 hi = cp_position[0];
    for (int i = 1; i < NCP; ++i) {
        lo = min(lo, cp_position[i]);
        hi = max(hi, cp_position[i]);
    }
    // Displacement moves points along their normals by at most this much.
    vec3 pad = vec3(DISPLACE ? o.displacement.z : 0.0);
    lo -= pad;
    hi += pad;
    for (int p = 0; p < 6; ++p) {
        vec4 pl = frame.frustum[p];
        // The box corner furthest along the plane normal.
        vec3 far_corner = mix(lo, hi, step(vec3(0.0), pl.xyz));
        if (dot(pl.xyz, far_corner) + pl.w < 0.0) {
            return true;
        }
    }
    return false;
}

bool back_facing(ObjectData o) {
    // Conservative: every control point must face clearly away, since displacement can tilt
    // the surface toward the eye.
    for (int i = 0; i < NCP; ++i) {
        // Guard: the eye exactly at a control point (tests/hard_cases/eye_grazing.toml comes near).
        vec3 to_eye = safe_normalize(frame.camera_pos.xyz - cp_position[i], cp_normal[i]);
        if (dot(to_eye, cp_normal[i]) > -0.25) {
            return false;
        }
    }
    return true;
}

void main() {
    tc_position[gl_InvocationID] = cp_position[gl_InvocationID];
    tc_normal[gl_InvocationID] = cp_normal[gl_InvocationID];
    tc_uv[gl_InvocationID] = cp_uv[gl_InvocationID];
    tc_vertex[gl_InvocationID] = cp_vertex[gl_InvocationID];
#if PATCH_EXTRAS
    tc_color[gl_InvocationID] = cp_color[gl_InvocationID];
    tc_uv1[gl_InvocationID] = cp_uv1[gl_InvocationID];
#endif
#if TANGENT
    tc_tangent[gl_InvocationID] = cp_tangent[gl_InvocationID];
#endif
    if (gl_InvocationID != 0) {
        return;
    }
    ObjectData o = objects[push.object_index];
    bool culled = (o.misc.z > 0.5 && outside_frustum(o)) || (o.misc.y > 0.5 && back_facing(o));
    if (culled) {
        // An outer level of 0 discards the patch: nothing is tessellated or evaluated.
        gl_TessLevelOuter[0] = 0.0;
        gl_TessLevelOuter[1] = 0.0;
        gl_TessLevelOuter[2] = 0.0;
        gl_TessLevelOuter[3] = 0.0;
        gl_TessLevelInner[0] = 0.0;
        gl_TessLevelInner[1] = 0.0;
        return;
    }
    if (ADAPTIVE) {
#if NCP == 4
        float e0 = edge_level(cp_position[0], cp_position[3], o);
        float e1 = edge_level(cp_position[0], cp_position[1], o);
        float e2 = edge_level(cp_position[1], cp_position[2], o);
        float e3 = edge_level(cp_position[3], cp_position[2], o);
        gl_TessLevelOuter[0] = e0;
        gl_TessLevelOuter[1] = e1;
        gl_TessLevelOuter[2] = e2;
        gl_TessLevelOuter[3] = e3;
        gl_TessLevelInner[0] = max(e1, e3);
        gl_TessLevelInner[1] = max(e0, e2);
#else
        float e0 = edge_level(cp_position[1], cp_position[2], o);
        float e1 = edge_level(cp_position[0], cp_position[2], o);
        float e2 = edge_level(cp_position[0], cp_position[1], o);
        gl_TessLevelOuter[0] = e0;
        gl_TessLevelOuter[1] = e1;
        gl_TessLevelOuter[2] = e2;
        gl_TessLevelInner[0] = max(e0, max(e1, e2));
#endif
    } else {
        gl_TessLevelOuter[0] = o.outer.x;
        gl_TessLevelOuter[1] = o.outer.y;
        gl_TessLevelOuter[2] = o.outer.z;
        gl_TessLevelOuter[3] = o.outer.w;
        gl_TessLevelInner[0] = o.inner.x;
        gl_TessLevelInner[1] = o.inner.y;
    }
}
