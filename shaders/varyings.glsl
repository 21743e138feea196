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
// (unnormalised, so they interpolate linearly).
layout(location = 1) VARY vec3 v_view_ts;
layout(location = 2) VARY vec3 v_light_ts[MAX_LIGHTS];
#elif NM != NM_WIRE
layout(location = 1) VARY vec3 v_world_pos;
#endif
#if NM == NM_NONE
layout(location = 2) VARY vec3 v_world_normal;
#endif
#if PARALLAX
// After the lights (locations 2 .. 2 + MAX_LIGHTS - 1). The world position only where the hit's
// depth is written.
layout(location = 6) flat VARY uint v_object;
#if PARALLAX_DEPTH
layout(location = 7) VARY vec3 v_world_pos;
#endif
#endif
#if NM == NM_OBJECT
layout(location = 2) flat VARY uint v_object;
#endif

#ifdef VARYING_OUT
// Writes the fragment inputs for a surface point with world position p, unit normal n, unit
// tangent t (w = handedness) and texture coordinate uv.
void write_varyings(vec3 p, vec3 n, vec4 t, vec2 uv, uint object_index) {
#if NM != NM_WIRE
    v_uv = uv;
#endif
#if NM == NM_TANGENT
    vec3 tt = safe_normalize(t.xyz - n * dot(n, t.xyz), any_perpendicular(n));
    vec3 b = (t.w < 0.0 ? -1.0 : 1.0) * cross(n, tt);
    mat3 to_tangent = transpose(mat3(tt, b, n));
    v_view_ts = to_tangent * (frame.camera_pos.xyz - p);
    for (int i = 0; i < MAX_LIGHTS; ++i) {
        v_light_ts[i] = to_tangent * (frame.light_position[i].xyz - p);
    }
#elif NM != NM_WIRE
    v_world_pos = p;
#endif
#if NM == NM_NONE
    v_world_normal = n;
#endif
#if NM == NM_OBJECT
    v_object = object_index;
#endif
#if PARALLAX
    v_object = object_index;
#if PARALLAX_DEPTH
    v_world_pos = p;
#endif
#endif
}
#endif

#endif
