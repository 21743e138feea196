// The interface between the geometry stages (mesh.vert or patch.tese) and the fragment stages.
// Define VARYING_OUT before including to get outputs; otherwise these are inputs.
#ifndef TESSERA_VARYINGS_GLSL
#define TESSERA_VARYINGS_GLSL

#ifdef VARYING_OUT
#define VARY out
#else
#define VARY in
#endif

#if NM != NM_WIRE
layout(location = 0) VARY vec2 v_uv;
#endif
#if NM == NM_TANGENT
// The lecture's choice: light and view vectors rotated into the per-vertex tangent space
// (unnormalised, so they interpolate linearly). The world position only feeds the lights'
// falloff and cones (and parallax's depth).
layout(location = 1) VARY vec3 v_view_ts;
layout(location = 2) VARY vec3 v_light_ts[MAX_LIGHTS];
layout(location = 2 + MAX_LIGHTS) VARY vec3 v_world_pos;
// World up (+y) in tangent space, for a sky/ground hemisphere environment, and world +x and +z,
// for an environment map's lookups; after every other variant's locations.
layout(location = 14) VARY vec3 v_up_ts;
layout(location = 15) VARY vec3 v_x_ts;
layout(location = 16) VARY vec3 v_z_ts;
#elif NM != NM_WIRE && NM != NM_DEBUG
layout(location = 1) VARY vec3 v_world_pos;
#endif
#if NM == NM_NONE || NM == NM_DEBUG
layout(location = 2) VARY vec3 v_world_normal;
#endif
#if NM == NM_DEBUG
layout(location = 3) VARY vec4 v_world_tangent;
// The patch's mean outer level (0 for static meshes), for the heat map.
layout(location = 4) VARY float v_tess_level;
layout(location = 5) flat VARY uint v_object;
#endif
#if PARALLAX
// After the lights and the world position.
layout(location = 3 + MAX_LIGHTS) flat VARY uint v_object;
#endif
#if NM == NM_OBJECT
layout(location = 2) flat VARY uint v_object;
#endif
#if VERTEX_COLOR
// After every other variant's locations.
layout(location = 12) VARY vec4 v_color;
#endif
#if UV1
layout(location = 13) VARY vec2 v_uv1;
#endif

#ifdef VARYING_OUT
// Writes the fragment inputs for a surface point with world position p, unit normal n, unit
// tangent t (w = handedness) and texture coordinate uv.
void write_varyings(vec3 p, vec3 n, vec4 t, vec2 uv, uint object_index) {
#if NM != NM_WIRE
    v_uv = uv;
#endif
#if NM == NM_TANGENT
    // Guard: a tangent parallel to the normal (a degenerate UV frame) has nothing left after
    // Gram–Schmidt; any perpendicular direction serves.
    vec3 tt = safe_normalize(t.xyz - n * dot(n, t.xyz), any_perpendicular(n));
    vec3 b = (t.w < 0.0 ? -1.0 : 1.0) * cross(n, tt);
    mat3 to_tangent = transpose(mat3(tt, b, n));
    v_view_ts = to_tangent * (frame.camera_pos.xyz - p);
    v_up_ts = to_tangent * vec3(0.0, 1.0, 0.0);
    v_x_ts = to_tangent * vec3(1.0, 0.0, 0.0);
    v_z_ts = to_tangent * vec3(0.0, 0.0, 1.0);
    for (uint i = 0u; i < uint(MAX_LIGHTS); ++i) {
        // Every slot is rotated, the unused ones too (they are never read): masking them with a
        // select on frame.counts leaks host memory on lavapipe, as in to_light.
        v_light_ts[i] = to_tangent * to_light(i, p);
    }
    v_world_pos = p;
#elif NM != NM_WIRE && NM != NM_DEBUG
    v_world_pos = p;
#endif
#if NM == NM_NONE || NM == NM_DEBUG
    v_world_normal = n;
#endif
#if NM == NM_DEBUG
    v_world_tangent = t;
    v_tess_level = 0.0;
    v_object = object_index;
#endif
#if NM == NM_OBJECT
    v_object = object_index;
#endif
#if PARALLAX
    v_object = object_index;
#endif
}
#endif

#endif
