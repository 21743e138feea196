// The terrain's split and merge rule, as crates/tessera-cbt/src/terrain.rs states it: a leaf
// splits while its hypotenuse spans more than target_px pixels, merges when its parent's would
// span no more, and merges whenever its box lies wholly outside the frustum.

layout(set = 0, binding = 4) uniform sampler2D height_map;
// tessera_subdivide::RuleBlock.
layout(set = 0, binding = 5, std140) uniform Rule {
    vec4 planes[6];
    // xyz: the eye; w: pixels per world unit at distance 1.
    vec4 eye;
    // x: near distance; y: target_px; z, w: the lowest and highest height the map gives.
    vec4 limits;
    // xyz: unit-square (0, 0) in the world; w: height scale.
    vec4 corner;
    // xyz: the square's u edge; w: height offset.
    vec4 axis_u;
    // xyz: the square's v edge; w: the map's repeats along u.
    vec4 axis_v;
    // xyz: the displacement direction (unit); w: the map's repeats along v.
    vec4 up;
} rule;

const uint WANT_SPLIT = 0u;
const uint WANT_KEEP = 1u;
const uint WANT_MERGE = 2u;

vec3 square_point(vec2 uv, float h) {
    return rule.corner.xyz + uv.x * rule.axis_u.xyz + uv.y * rule.axis_v.xyz + h * rule.up.xyz;
}

vec3 terrain_point(vec2 uv) {
    // The map repeats uv_repeat times across the square (axis_v.w, up.w), as on the grid.
    float h = rule.axis_u.w + rule.corner.w * textureLod(height_map, uv * vec2(rule.axis_v.w, rule.up.w), 0.0).r;
    return square_point(uv, h);
}

// A negative near distance is an orthographic camera: pixels per unit do not fall with distance.
float pixels(vec3 a, vec3 b) {
    float d = rule.limits.x < 0.0 ? 1.0 : max(distance(rule.eye.xyz, 0.5 * (a + b)), rule.limits.x);
    return distance(a, b) * rule.eye.w / d;
}

// Whether the box around the triangle at both height extremes lies outside one plane.
bool culled(vec2 t0, vec2 t1, vec2 t2) {
    vec3 lo = vec3(1e30), hi = vec3(-1e30);
    for (int e = 0; e < 2; ++e) {
        float h = e == 0 ? rule.limits.z : rule.limits.w;
        vec3 a = square_point(t0, h), b = square_point(t1, h), c = square_point(t2, h);
        lo = min(lo, min(a, min(b, c)));
        hi = max(hi, max(a, max(b, c)));
    }
    for (int i = 0; i < 6; ++i) {
        vec3 n = rule.planes[i].xyz;
        vec3 far_corner = vec3(n.x >= 0.0 ? hi.x : lo.x, n.y >= 0.0 ? hi.y : lo.y, n.z >= 0.0 ? hi.z : lo.z);
        if (dot(n, far_corner) + rule.planes[i].w < 0.0) {
            return true;
        }
    }
    return false;
}

uint want(uint k) {
    vec2 t0, t1, t2;
    leaf_triangle(k, t0, t1, t2);
    if (culled(t0, t1, t2)) {
        return WANT_MERGE;
    }
    if (pixels(terrain_point(t2), terrain_point(t0)) > rule.limits.y) {
        return WANT_SPLIT;
    }
    if (k < 4u) {
        return WANT_KEEP;
    }
    vec2 p0, p1, p2;
    leaf_triangle(k >> 1, p0, p1, p2);
    return pixels(terrain_point(p2), terrain_point(p0)) <= rule.limits.y ? WANT_MERGE : WANT_KEEP;
}
