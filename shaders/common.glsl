// Shared declarations for every Tessera shader. The Rust mirror of these blocks lives in
// tessera-pipelines/src/gpu.rs; a unit test there checks sizes and offsets (std140 / std430).
#ifndef TESSERA_COMMON_GLSL
#define TESSERA_COMMON_GLSL

#define MAX_LIGHTS 8

// Shading variants (macro NM): vertex normal, tangent-space map, object-space map, or wireframe
// (position only: no shading inputs are computed or passed on).
#define NM_NONE 0
#define NM_TANGENT 1
#define NM_OBJECT 2
#define NM_WIRE 3
// Debug views (`[render] debug_view`): the geometry stages hand on the world frame, UV and
// tessellation level, and debug.frag shows one of them instead of shading.
#define NM_DEBUG 4
#ifndef NM
#define NM NM_NONE
#endif
// Parallax mapping (static meshes with a tangent-space map only): the geometry stage also hands on
// the world position and object index; PARALLAX_DEPTH writes gl_FragDepth.
#ifndef PARALLAX
#define PARALLAX 0
#endif
#ifndef PARALLAX_DEPTH
#define PARALLAX_DEPTH 0
#endif
// Vertex colours (glTF COLOR_0, linear RGBA).
#ifndef VERTEX_COLOR
#define VERTEX_COLOR 0
#endif
// A second UV set (glTF TEXCOORD_1).
#ifndef UV1
#define UV1 0
#endif
// Image-based lighting (`[render] environment`): the fragment stage reads set 3.
#ifndef ENVIRONMENT
#define ENVIRONMENT 0
#endif
// The patch stages carry both COLOR_0 and TEXCOORD_1 (one variant, for either or both).
#ifndef PATCH_EXTRAS
#define PATCH_EXTRAS 0
#endif
// Whether the patch stages carry tangents: only the tangent-space variant reads them.
#ifndef TANGENT
#if NM == NM_TANGENT || NM == NM_DEBUG
#define TANGENT 1
#else
#define TANGENT 0
#endif
#endif

layout(set = 0, binding = 0, std140) uniform FrameBlock {
    mat4 view_proj;
    vec4 camera_pos;       // xyz
    vec4 viewport;         // width px, height px, pixels per unit at distance 1, near plane
    vec4 ambient_light;    // rgb: s_a
    vec4 frustum[6];       // world-space planes; inside where dot(xyz, p) + w >= 0
    vec4 light_position[MAX_LIGHTS];  // xyz: position; w: 0 point, 1 directional, 2 spot
    vec4 light_diffuse[MAX_LIGHTS];   // rgb: s_d × intensity; w: range (0: unlimited)
    vec4 light_specular[MAX_LIGHTS];  // rgb: s_s × intensity; w: cos of the spot's outer cone
    vec4 light_direction[MAX_LIGHTS]; // xyz: unit direction the light points in; w: cos of the inner cone
    uvec4 counts;          // x: lights in use
    vec4 wire_color;       // rgb
    vec4 tone;             // x: tone map (0 none, 1 Khronos PBR Neutral, 2 ACES); y: exposure
    vec4 ground_light;     // rgb: the ground's radiance (ambient_light is the sky's); w: 1 hemisphere, 0 uniform
                           // (tone.z: the debug view debug.frag shows, DebugView::index)
} frame;

// The sky/ground hemisphere around +y seen over a cosine lobe about direction d whose width
// grows with `width` (1: the cosine lobe itself): for the diffuse term (width 1, d = n) this is
// exact, E/π = sky (1 + n_y)/2 + ground (1 − n_y)/2; for the specular lobe (d = r, width =
// roughness) it is an approximation that narrows to the sharp horizon of a mirror (within 0.088
// of sky − ground of the prefiltered GGX lobe; src/brdf.rs tests it).
vec3 hemisphere(float dy, float width) {
    float t = clamp(0.5 + 0.5 * dy / max(width, 1e-3), 0.0, 1.0);
    return mix(frame.ground_light.rgb, frame.ambient_light.rgb, t);
}

struct ObjectData {
    mat4 model;
    mat4 normal_matrix;    // inverse transpose of model's upper 3x3
    vec4 outer;            // fixed outer levels, after the CPU's validation
    vec4 inner;            // xy: fixed inner levels; z: adaptive target edge length (px); w: adaptive max level
    vec4 displacement;     // x: scale, y: midlevel, z: max |displacement| for culling bounds, w: adaptive min level
    vec4 misc;             // x: handedness sign of model (det < 0 mirrors); y: cull back-facing patches; z: frustum-cull patches; w: UV units per metre
};

layout(set = 0, binding = 1, std430) readonly buffer ObjectBlock {
    ObjectData objects[];
};

layout(set = 1, binding = 0, std140) uniform MaterialBlock {
    vec4 diffuse;          // rgb: m_d (times the albedo texture); w: the glTF base colour factor's alpha
    vec4 specular;         // rgb: m_s; w: shininess s_h
    vec4 ambient;          // rgb: m_a (times the albedo texture)
    vec4 emissive;         // rgb: m_e
    vec4 params;           // x: glTF normal scale; y: +1 green up (OpenGL/glTF), -1 green down (DirectX); z: alpha cutoff (MASK)
    vec4 parallax;         // x: height scale (m); y: midlevel; z: min layers; w: max layers
    vec4 parallax_options; // x: relief refinement steps; y: 1 = discard UVs outside [0, 1]
    vec4 pbr;              // x: metallic; y: roughness; z: occlusion strength
    // Per texture slot s (SLOT_*), rows 2s and 2s + 1 of its UV transform: (a, b, tx, set) and
    // (c, d, ty, 0), so uv' = (a u + b v + tx, c u + d v + ty) in UV set `set` (glTF texCoord and
    // KHR_texture_transform). Read only where TEXTURE_TRANSFORM is on.
    vec4 uv_xform[20];
    vec4 normal_uv_frame;  // the normal map's x (xy) and y (zw) axes in the untransformed UVs' tangent frame
    vec4 back_face;        // rgb: the flat colour back faces show (`back_face_color`); w: 1 where set
    // glTF KHR_materials_ior and KHR_materials_specular: rgb: the dielectric's F0 (((ior − 1)/
    // (ior + 1))² times the specular colour factor); w: the specular weight. Core: (0.04, 1).
    vec4 specular_ext;
    vec4 clearcoat;        // KHR_materials_clearcoat: x: strength; y: roughness; z: normal map scale
} material;

#define SLOT_ALBEDO 0u
#define SLOT_NORMAL 1u
#define SLOT_EMISSIVE 2u
#define SLOT_METAL_ROUGH 3u
#define SLOT_OCCLUSION 4u
#define SLOT_CLEARCOAT 5u
#define SLOT_CLEARCOAT_ROUGHNESS 6u
#define SLOT_CLEARCOAT_NORMAL 7u
#define SLOT_SPECULAR 8u
#define SLOT_SPECULAR_COLOR 9u

layout(set = 1, binding = 1) uniform sampler2D albedo_tex;
layout(set = 1, binding = 2) uniform sampler2D normal_tex;
layout(set = 1, binding = 3) uniform sampler2D height_tex;
layout(set = 1, binding = 4) uniform sampler2D emissive_tex;
layout(set = 1, binding = 5) uniform sampler2D metal_rough_tex;  // glTF: B metallic, G roughness (linear)
layout(set = 1, binding = 6) uniform sampler2D occlusion_tex;    // glTF: R occlusion (linear)
layout(set = 1, binding = 7) uniform sampler2D clearcoat_tex;           // R: coat strength (linear)
layout(set = 1, binding = 8) uniform sampler2D clearcoat_roughness_tex; // G: coat roughness (linear)
layout(set = 1, binding = 9) uniform sampler2D clearcoat_normal_tex;    // the coat's tangent-space normals
layout(set = 1, binding = 10) uniform sampler2D specular_tex;           // A: specular weight (linear)
layout(set = 1, binding = 11) uniform sampler2D specular_color_tex;     // RGB: F0 tint (sRGB)

#if ENVIRONMENT
// Set 3: the environment (tessera-ibl's precomputation). Directions are looked up in the
// environment's frame: world rotated about +y by params.yz (cos, sin).
layout(set = 3, binding = 0, std140) uniform EnvironmentBlock {
    vec4 sh[9];     // rgb: E(n)/π = Σ sh[i] Y_i(n)
    vec4 params;    // x: intensity; y, z: cos, sin of the rotation; w: the cube's last mip
} environment;
layout(set = 3, binding = 1) uniform samplerCube env_specular;  // GGX-prefiltered, roughness i/w at mip i
layout(set = 3, binding = 2) uniform sampler2D env_brdf_table;  // (A, B) at (n·v, roughness)
#endif

// Normalises v, or returns `fallback` where v has (almost) no length. normalize(0) is NaN (v times
// inversesqrt(0) = 0 · ∞), and one NaN vertex drops its triangles while one NaN varying reaches a
// pixel, so every normalize in Tessera's shaders goes through here, each call commented with the
// case it guards. Only an exactly zero (or denormal) vector takes the fallback: normals that cancel
// (tests/hard_cases/opposite_normals.toml fails without the domain stage's guard), a light exactly
// at a fragment, a tangent parallel to its normal. The inversesqrt below is safe: l2 > 1e-24.
vec3 safe_normalize(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > 1e-24 ? v * inversesqrt(l2) : fallback;
}

// A unit vector perpendicular to n, from the world axis least aligned with it.
vec3 any_perpendicular(vec3 n) {
    vec3 a = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    // Guard: never zero for a unit n (a is the axis least aligned with it), but n may be zero.
    return safe_normalize(a - n * dot(n, a), vec3(0.0, 0.0, 1.0));
}

// The vector from a surface point p towards light i (the reverse of a directional light's
// direction). Branch-free on purpose: on lavapipe (Mesa 22.3), a vertex or domain stage that
// selects on a uniform here leaks about 0.26 MiB of host memory per draw (tests/soak_rss.rs).
vec3 to_light(uint i, vec3 p) {
    vec4 lp = frame.light_position[i];
    // 1 for a directional light (w = 1), 0 for point (w = 0) and spot (w = 2) lights; mix with
    // a weight of exactly 0 or 1 returns one operand bit for bit.
    float directional = lp.w * (2.0 - lp.w);
    return mix(lp.xyz - p, -frame.light_direction[i].xyz, directional);
}

// glTF KHR_lights_punctual's falloff for light i, seen from a point `d` away (d = to_light):
// inverse square (bounded at 0.1 mm so that a light on the surface stays finite), the smooth
// range window, and the spot's cone. Directional lights do not fall off.
float light_falloff(uint i, vec3 d) {
    vec4 lp = frame.light_position[i];
    if (lp.w > 0.5 && lp.w < 1.5) {
        return 1.0;
    }
    float d2 = max(dot(d, d), 1e-8);
    float a = 1.0 / d2;
    float range = frame.light_diffuse[i].w;
    if (range > 0.0) {
        float q = d2 / (range * range);
        float w = clamp(1.0 - q * q, 0.0, 1.0);
        a *= w * w;
    }
    if (lp.w > 1.5) {
        float cos_outer = frame.light_specular[i].w;
        float cos_inner = frame.light_direction[i].w;
        float scale = 1.0 / max(0.001, cos_inner - cos_outer);
        // Guard: a spot light exactly at the point (d = 0) is outside its own cone.
        float cd = dot(safe_normalize(-d, vec3(0.0)), frame.light_direction[i].xyz);
        float ang = clamp((cd - cos_outer) * scale, 0.0, 1.0);
        a *= ang * ang;
    }
    return a;
}

#endif
