// Parallax mapping: ray marching in the height map, in the tangent space of the lecture's TBN,
// so that a polygon shows the same relief tessellated displacement builds from the same map:
// d = height_scale · (h − midlevel) along the normal, white up. Included by shade.frag when
// PARALLAX is set; needs the tangent-space varyings plus v_world_pos and v_object.
//
// The relief's top plane sits height_scale · (1 − midlevel) above the polygon (0 with
// midlevel = 1, where everything is carved inwards). The march starts on that top plane: the
// entry point is offset along the view ray, so reliefs that rise above the polygon show too.
// Depth below the top plane at uv is height_scale · (1 − h(uv)).
#ifndef TESSERA_PARALLAX_GLSL
#define TESSERA_PARALLAX_GLSL

layout(constant_id = 5) const int PARALLAX_METHOD = 3;  // 1 basic, 2 steep, 3 occlusion, 4 relief
layout(constant_id = 6) const bool PARALLAX_SHADOWS = false;
layout(constant_id = 7) const bool DEBUG_UV = false;
// true: sample the height map at the LOD of the pixel's footprint, computed once before the march
// (PlayCanvas's fix for parallax aliasing); false: always mip 0 (bevy's choice).
layout(constant_id = 8) const bool PARALLAX_LOD = true;

// The LOD every height sample of this pixel's march uses.
float parallax_lod = 0.0;

// The loops are bounded by this, whatever the uniforms say (the CPU allows at most 256).
const int MAX_LAYERS = 256;
const int MAX_REFINE = 16;
// The view's z in tangent space is clamped here: at grazing angles the UV step per layer would
// grow without bound (1/z); the layer count bounds the loop, this bounds the step.
const float MIN_VIEW_Z = 0.02;

struct ParallaxHit {
    vec2 uv;
    float depth;   // below the top plane, metres
    float along;   // from the polygon to the hit along the view ray, metres (negative: in front)
};

float parallax_depth_at(vec2 uv) {
    return material.parallax.x * (1.0 - textureLod(height_tex, uv, parallax_lod).r);
}

// Tangent space has B = -dP/dv (towards the top of the image), so a tangent-space step (x, y)
// moves the UV by (x, -y), scaled by the surface's UV units per metre.
vec2 ts_to_uv(vec2 d) {
    return vec2(d.x, -d.y) * objects[v_object].misc.w;
}

ParallaxHit parallax_march() {
    float scale = material.parallax.x;
    // Guard: the eye on the surface (no direction to march along: straight down).
    vec3 V = safe_normalize(v_view_ts, vec3(0.0, 0.0, 1.0));
    parallax_lod = PARALLAX_LOD ? textureQueryLod(height_tex, v_uv).x : 0.0;
    ParallaxHit hit;
    hit.uv = v_uv;
    hit.depth = scale * (1.0 - material.parallax.y);
    hit.along = 0.0;
    if (V.z <= 0.0 || scale <= 0.0) {
        // Seen from behind, or nothing to march: the polygon itself.
        return hit;
    }
    float top = scale * (1.0 - material.parallax.y);
    float vz = max(V.z, MIN_VIEW_Z);
    // UV change per metre of depth, going down along the ray (away from the eye).
    vec2 down = ts_to_uv(-V.xy / vz);
    vec2 entry = v_uv - down * top;
    if (PARALLAX_METHOD == 1) {
        // Offset limiting: no division by z, so it stays bounded at grazing angles; biased so the
        // polygon is at the relief's top.
        float d = parallax_depth_at(v_uv);
        hit.uv = v_uv + ts_to_uv(-V.xy) * (d - top);
        hit.depth = d;
    } else {
        // More layers at grazing angles.
        float layers = clamp(mix(material.parallax.w, material.parallax.z, V.z), 1.0, float(MAX_LAYERS));
        int n = int(ceil(layers));
        float step_d = scale / float(n);
        vec2 prev_uv = entry;
        float prev_d = 0.0;
        vec2 cur_uv = entry;
        float cur_d = 0.0;
        float cur_h = parallax_depth_at(entry);
        float prev_h = cur_h;
        for (int i = 0; i < MAX_LAYERS; ++i) {
            if (i >= n || cur_d >= cur_h) {
                break;
            }
            prev_uv = cur_uv;
            prev_d = cur_d;
            prev_h = cur_h;
            cur_d = min(cur_d + step_d, scale);
            cur_uv = entry + down * cur_d;
            cur_h = parallax_depth_at(cur_uv);
        }
        hit.uv = cur_uv;
        hit.depth = cur_d;
        if (PARALLAX_METHOD == 3 && cur_d > 0.0) {
            // Where the ray crosses the line between the last two samples of the height field.
            float after = cur_h - cur_d;     // <= 0: the ray is below the surface
            float before = prev_h - prev_d;  // > 0: it was above
            float denom = after - before;
            float w = abs(denom) > 1e-12 ? clamp(after / denom, 0.0, 1.0) : 0.0;
            hit.uv = mix(cur_uv, prev_uv, w);
            hit.depth = mix(cur_d, prev_d, w);
        } else if (PARALLAX_METHOD == 4 && cur_d > 0.0) {
            float lo = prev_d;
            float hi = cur_d;
            int steps = int(clamp(material.parallax_options.x, 0.0, float(MAX_REFINE)));
            for (int i = 0; i < MAX_REFINE; ++i) {
                if (i >= steps) {
                    break;
                }
                float mid = 0.5 * (lo + hi);
                if (mid >= parallax_depth_at(entry + down * mid)) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hit.depth = hi;
            hit.uv = entry + down * hi;
        }
    }
    if (material.parallax_options.y > 0.5 && (any(lessThan(hit.uv, vec2(0.0))) || any(greaterThan(hit.uv, vec2(1.0))))) {
        // address = "clamp": the ray left the surface, so the silhouette shows its steps.
        discard;
    }
    // The hit lies (depth − top) below the polygon: (depth − top) / V.z along the view ray.
    hit.along = (hit.depth - top) / vz;
    return hit;
}

#if PARALLAX_DEPTH
// Writes the depth of the hit point, so other geometry meets the relief where it really is.
void parallax_write_depth(ParallaxHit hit) {
    // Guard: the eye exactly at the fragment.
    vec3 ray = safe_normalize(v_world_pos - frame.camera_pos.xyz, vec3(0.0, -1.0, 0.0));
    vec4 clip = frame.view_proj * vec4(v_world_pos + ray * hit.along, 1.0);
    gl_FragDepth = clamp(clip.z / clip.w, 0.0, 1.0);
}
#endif

// Soft self-shadowing: march from the hit towards the light (tangent-space direction l); the
// more the height field rises above that ray, and the closer to the hit, the darker.
float parallax_light(ParallaxHit hit, vec3 l) {
    if (l.z <= 0.0 || hit.depth <= 0.0) {
        return 1.0;
    }
    float lz = max(l.z, MIN_VIEW_Z);
    vec2 up = ts_to_uv(l.xy / lz);
    int n = int(clamp(material.parallax.z, 1.0, float(MAX_LAYERS)));
    float shadow = 0.0;
    for (int i = 1; i <= MAX_LAYERS; ++i) {
        if (i > n) {
            break;
        }
        float t = hit.depth * float(i) / float(n);
        float ray_d = hit.depth - t;
        float above = ray_d - parallax_depth_at(hit.uv + up * t);
        shadow = max(shadow, above / max(material.parallax.x, 1e-6) * (1.0 - float(i) / float(n)) * 8.0);
    }
    return 1.0 - clamp(shadow, 0.0, 1.0);
}

#endif
