// The glTF 2.0 metallic-roughness BRDF (the specification's Appendix B), mirrored on the CPU in
// src/brdf.rs, whose tests hold it to the formulas (white furnace, F(0°) = F0, the GGX lobe's
// normalisation). All vectors unit length, in any one orthonormal frame.
#ifndef TESSERA_BRDF_GLSL
#define TESSERA_BRDF_GLSL

const float PI = 3.14159265358979;

// Schlick's Fresnel.
vec3 fresnel_schlick(vec3 f0, float vdh) {
    return f0 + (1.0 - f0) * pow(1.0 - clamp(vdh, 0.0, 1.0), 5.0);
}

// Trowbridge-Reitz (GGX) distribution, alpha = roughness².
float ggx_d(float ndh, float a) {
    float a2 = a * a;
    float f = ndh * ndh * (a2 - 1.0) + 1.0;
    // Guard: a = 0 and n·h = 1 make f = 0; roughness is clamped to ≥ 0.03 on the way in.
    return a2 / (PI * f * f);
}

// Height-correlated Smith visibility V = G / (4 |n·l| |n·v|).
float smith_v(float ndl, float ndv, float a) {
    float a2 = a * a;
    float gl = ndv * sqrt(ndl * ndl * (1.0 - a2) + a2);
    float gv = ndl * sqrt(ndv * ndv * (1.0 - a2) + a2);
    // Guard: both zero only at grazing light and view together.
    float s = gl + gv;
    return s > 0.0 ? 0.5 / s : 0.0;
}

float max3(vec3 c) {
    return max(c.r, max(c.g, c.b));
}

// The dielectric part's Fresnel at (1 − cos)^5 = x: F0 f0_d and F90 1, times the specular
// weight w (KHR_materials_ior sets f0_d, KHR_materials_specular tints it and sets w; the core
// model is f0_d = 0.04, w = 1).
vec3 dielectric_fresnel(vec3 f0_d, float w, float x) {
    return w * (f0_d + (1.0 - f0_d) * x);
}

// Outgoing radiance from one light of irradiance e (colour × intensity × falloff) arriving
// along l; base colour c, metallic m, roughness r. As the extensions define the layering:
// mix(dielectric, metal, m), where the dielectric's diffuse keeps what its specular lobe
// leaves (1 − max(F_d)) and the metal's Fresnel is tinted by c.
vec3 gltf_brdf_light(vec3 n, vec3 l, vec3 v, vec3 c, float m, float r, vec3 f0_d, float w, vec3 e) {
    float ndl = dot(n, l);
    if (ndl <= 0.0) {
        return vec3(0.0);
    }
    float ndv = max(dot(n, v), 1e-4);
    // Guard: l = −v leaves no half vector; then there is no highlight to speak of.
    vec3 h = safe_normalize(l + v, n);
    float a = r * r;
    float x = pow(1.0 - clamp(dot(v, h), 0.0, 1.0), 5.0);
    vec3 f_d = dielectric_fresnel(f0_d, w, x);
    vec3 f = mix(f_d, c + (1.0 - c) * x, m);
    vec3 diffuse = (1.0 - m) * (1.0 - max3(f_d)) * c / PI;
    vec3 specular = f * ggx_d(max(dot(n, h), 0.0), a) * smith_v(ndl, ndv, a);
    return (diffuse + specular) * e * ndl;
}

// The split-sum scale and bias of the specular reflectance under a uniform environment
// (Karis's analytic fit to the pre-integrated table): E = F0 · x + y.
vec2 env_brdf(float ndv, float r) {
    const vec4 c0 = vec4(-1.0, -0.0275, -0.572, 0.022);
    const vec4 c1 = vec4(1.0, 0.0425, 1.04, -0.04);
    vec4 q = r * c0 + c1;
    float a004 = min(q.x * q.x, exp2(-9.28 * ndv)) * q.x + q.y;
    return vec2(-1.04, 1.04) * a004 + q.zw;
}

// The directional albedos of the dielectric and metal lobes under a uniform environment
// (rgb each), for the environment terms below.
void env_lobes(vec3 n, vec3 v, vec3 c, float r, vec3 f0_d, float w, out vec3 e_d, out vec3 e_m) {
    float ndv = clamp(dot(n, v), 1e-4, 1.0);
    vec2 ab = env_brdf(ndv, r);
    e_d = clamp(w * (f0_d * ab.x + ab.y), 0.0, 1.0);
    e_m = clamp(c * ab.x + ab.y, 0.0, 1.0);
}

// Outgoing radiance under a uniform environment of radiance l_env: what the specular lobes
// reflect, and the diffuse the rest, so that a white dielectric reflects at most l_env.
vec3 gltf_brdf_environment(vec3 n, vec3 v, vec3 c, float m, float r, vec3 f0_d, float w, vec3 l_env) {
    vec3 e_d, e_m;
    env_lobes(n, v, c, r, f0_d, w, e_d, e_m);
    return ((1.0 - m) * c * (1.0 - max3(e_d)) + mix(e_d, e_m, m)) * l_env;
}

// The same under a sky/ground hemisphere: the diffuse part sees the irradiance about n and
// the specular part the radiance about the reflected direction r (common.glsl: hemisphere).
vec3 gltf_brdf_hemisphere(vec3 n, vec3 v, vec3 c, float m, float r, vec3 f0_d, float w, float n_up, float r_up) {
    vec3 e_d, e_m;
    env_lobes(n, v, c, r, f0_d, w, e_d, e_m);
    return (1.0 - m) * c * (1.0 - max3(e_d)) * hemisphere(n_up, 1.0) + mix(e_d, e_m, m) * hemisphere(r_up, r);
}

// The coat's specular lobe for one light (GGX, Fresnel included) about its own normal nc.
vec3 clearcoat_light(vec3 nc, vec3 l, vec3 v, float rc, vec3 e) {
    float ndl = dot(nc, l);
    if (ndl <= 0.0) {
        return vec3(0.0);
    }
    float ndv = max(dot(nc, v), 1e-4);
    // Guard: l = −v leaves no half vector.
    vec3 h = safe_normalize(l + v, nc);
    float a = rc * rc;
    float f = 0.04 + 0.96 * pow(1.0 - clamp(dot(v, h), 0.0, 1.0), 5.0);
    return f * ggx_d(max(dot(nc, h), 0.0), a) * smith_v(ndl, ndv, a) * e * ndl;
}

// KHR_materials_clearcoat: the coat's directional albedo under a uniform environment (times
// the radiance it sees). It is also what the coat takes off everything beneath (base,
// emission): what it reflects along v cannot pass it (src/brdf.rs: coated).
float clearcoat_env(vec3 nc, vec3 v, float rc) {
    vec2 ab = env_brdf(clamp(dot(nc, v), 1e-4, 1.0), rc);
    return clamp(0.04 * ab.x + ab.y, 0.0, 1.0);
}

#endif
