#version 450
// Debug views (`[render] debug_view`, the window's "Debug view" box), shown instead of shading,
// as the glTF Sample Viewer's debug channels: the UV (fract, so repeats show), the tangent-space
// normal (the map's texel, or +z without a tangent-space map), the world normal (the map's, or
// the vertex normal), the world tangent and bitangent (sign included), and the tessellation level
// as a heat map. Vectors are shown as 0.5 + 0.5 v. No lights and no tone map: the colour is the
// value. Which view: frame.tone.z (DebugView::index), a uniform, so switching views builds
// nothing; the debug pipelines themselves are built only for a scene that asks for a view.
#define NM NM_DEBUG
#include "common.glsl"
#include "varyings.glsl"

// The material's normal map: 0 none, 1 tangent space, 2 object space (NormalMap::index).
layout(constant_id = 17) const uint NORMAL_MAP_KIND = 0u;

layout(location = 0) out vec4 out_color;

// Blue (level 1) through cyan, green and yellow to red (level 64): the heat map of a level.
vec3 heat(float level) {
    float x = clamp((level - 1.0) / 63.0, 0.0, 1.0);
    return clamp(vec3(1.5 - abs(4.0 * x - 3.0), 1.5 - abs(4.0 * x - 2.0), 1.5 - abs(4.0 * x - 1.0)), 0.0, 1.0);
}

void main() {
    // Guard: vertex normals that face opposite ways cancel between them.
    vec3 n = safe_normalize(v_world_normal, vec3(0.0, 1.0, 0.0));
    // Guard: interpolated tangents cancel where corners are mirrored, or none was generated.
    vec3 t = safe_normalize(v_world_tangent.xyz - n * dot(n, v_world_tangent.xyz), any_perpendicular(n));
    vec3 b = (v_world_tangent.w < 0.0 ? -1.0 : 1.0) * cross(n, t);
    vec3 n_ts = vec3(0.0, 0.0, 1.0);
    vec3 n_world = n;
    if (NORMAL_MAP_KIND == 1u) {
        vec3 m = texture(normal_tex, v_uv).xyz * 2.0 - 1.0;
        m.y *= material.params.y;
        // Guard: filtering between opposing texels averages to zero.
        n_ts = safe_normalize(vec3(m.xy * material.params.x, m.z), vec3(0.0, 0.0, 1.0));
        n_world = mat3(t, b, n) * n_ts;
    } else if (NORMAL_MAP_KIND == 2u) {
        vec3 m = texture(normal_tex, v_uv).xyz * 2.0 - 1.0;
        // Guard: filtering between opposing texels averages to zero.
        n_world = safe_normalize(mat3(objects[v_object].normal_matrix) * m, n);
        n_ts = transpose(mat3(t, b, n)) * n_world;
    }
    uint view = uint(frame.tone.z + 0.5);
    vec3 c;
    if (view == 1u) {
        c = vec3(fract(v_uv), 0.0);
    } else if (view == 2u) {
        c = 0.5 + 0.5 * n_ts;
    } else if (view == 3u) {
        c = 0.5 + 0.5 * n_world;
    } else if (view == 4u) {
        c = 0.5 + 0.5 * t;
    } else if (view == 5u) {
        c = 0.5 + 0.5 * b;
    } else {
        c = v_tess_level > 0.0 ? heat(v_tess_level) : vec3(0.25);
    }
    out_color = vec4(c, 1.0);
}
