#version 450
// The lecture's full Phong term, summed over the lights:
//   max(n·l, 0) s_d⊗m_d + max(r·v, 0)^s_h s_s⊗m_s + s_a⊗m_a + m_e
// with n from the vertex normal, a tangent-space normal map, or an object-space normal map.
// Specular is added only where n·l > 0, so a light behind the surface leaves no highlight.
#include "common.glsl"
#include "varyings.glsl"
#include "brdf.glsl"

layout(constant_id = 0) const bool HAS_ALBEDO_TEX = false;
layout(constant_id = 1) const bool SPECULAR = true;
layout(constant_id = 9) const bool HAS_EMISSIVE_TEX = false;
// Double-sided materials: a back face is shaded with the reversed normal (glTF), which for a
// tangent-space map is the whole frame reversed.
layout(constant_id = 10) const bool DOUBLE_SIDED = false;
// glTF alphaMode: 0 opaque, 1 mask (discard below material.params.z), 2 blend.
layout(constant_id = 11) const uint ALPHA_MODE = 0u;
// glTF materials: the metallic-roughness BRDF (brdf.glsl) instead of the Phong term, with the
// scene's ambient light as a uniform environment; metallic-roughness and occlusion maps.
layout(constant_id = 12) const bool PBR = false;
layout(constant_id = 13) const bool HAS_METAL_ROUGH_TEX = false;
layout(constant_id = 14) const bool HAS_OCCLUSION_TEX = false;
// glTF texCoord and KHR_texture_transform: each texture slot reads its own UV set through its
// own matrix (material.uv_xform); off, every slot reads v_uv as it is.
layout(constant_id = 15) const bool TEXTURE_TRANSFORM = false;
// Alpha-to-coverage (MASK on a multisampled target): instead of discarding, the alpha around
// the cutoff is sharpened to about one pixel's width and the hardware turns it into coverage.
layout(constant_id = 16) const bool ALPHA_TO_COVERAGE = false;
// glTF shading extensions (PbrExtensions::bits): unlit, the clearcoat layer and its three
// textures, the specular textures, and a tangent-space variant without a base normal map.
layout(constant_id = 18) const uint PBR_EXT = 0u;
const bool UNLIT = (PBR_EXT & 1u) != 0u;
const bool CLEARCOAT = (PBR_EXT & 2u) != 0u;
const bool HAS_CLEARCOAT_TEX = (PBR_EXT & 4u) != 0u;
const bool HAS_CLEARCOAT_ROUGHNESS_TEX = (PBR_EXT & 8u) != 0u;
const bool HAS_CLEARCOAT_NORMAL_TEX = (PBR_EXT & 16u) != 0u;
const bool HAS_SPECULAR_TEX = (PBR_EXT & 32u) != 0u;
const bool HAS_SPECULAR_COLOR_TEX = (PBR_EXT & 64u) != 0u;
const bool NO_BASE_NORMAL_TEX = (PBR_EXT & 128u) != 0u;
// Specular anti-aliasing (SpecularAa::bits): Toksvig's factor from the normal map's mip lengths
// (alpha), and screen-space geometric widening from the normal's derivatives.
layout(constant_id = 19) const uint SPECULAR_AA = 0u;
const bool AA_TOKSVIG = (SPECULAR_AA & 1u) != 0u;
const bool AA_GEOMETRIC = (SPECULAR_AA & 2u) != 0u;

layout(location = 0) out vec4 out_color;

#if PARALLAX
#include "parallax.glsl"
#endif

// Khronos PBR Neutral (the glTF sample viewer's neutral tone mapper): linear below 0.76 after a
// toe that takes 0.04 off (less near black), brighter colours compress toward white, hue kept.
vec3 khronos_neutral(vec3 c) {
    const float start = 0.8 - 0.04;
    const float desaturation = 0.15;
    float x = min(c.r, min(c.g, c.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    c -= offset;
    float peak = max(c.r, max(c.g, c.b));
    if (peak < start) {
        return c;
    }
    const float d = 1.0 - start;
    float new_peak = 1.0 - d * d / (peak + d - start);
    c *= new_peak / peak;
    float g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return mix(c, vec3(new_peak), g);
}

// Narkowicz's fit of the ACES filmic curve.
vec3 aces(vec3 c) {
    return clamp((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), 0.0, 1.0);
}

vec3 tone_map(vec3 c) {
    c *= frame.tone.y;
    if (frame.tone.x > 1.5) {
        return aces(max(c, vec3(0.0)));
    }
    if (frame.tone.x > 0.5) {
        return khronos_neutral(max(c, vec3(0.0)));
    }
    return c;
}

vec3 phong(vec3 n, vec3 l, vec3 v, vec3 md, vec3 ms, float sh, vec3 sd, vec3 ss) {
    float ndl = dot(n, l);
    vec3 c = max(ndl, 0.0) * sd * md;
    if (SPECULAR && ndl > 0.0) {
        vec3 r = reflect(-l, n);
        // Guard: max(..., 0) keeps pow's base non-negative (pow(x < 0, y) is NaN: without it 27 of
        // the 32 tests/hard_cases scenes have NaN pixels); s_h >= 1 is enforced on the CPU.
        c += pow(max(dot(r, v), 0.0), sh) * ss * ms;
    }
    return c;
}

// Texture slot s's UV at the fragment, from the (possibly marched) first-set UV `uv0`.
vec2 slot_uv(uint s, vec2 uv0) {
    if (!TEXTURE_TRANSFORM) {
        return uv0;
    }
    vec4 r0 = material.uv_xform[2u * s];
    vec4 r1 = material.uv_xform[2u * s + 1u];
#if UV1
    vec2 uv = r0.w > 0.5 ? v_uv1 : uv0;
#else
    vec2 uv = uv0;
#endif
    return vec2(dot(r0.xy, uv) + r0.z, dot(r1.xy, uv) + r1.z);
}

// A UV gradient through slot s's matrix (its linear part only).
vec2 slot_grad(uint s, vec2 g) {
    if (!TEXTURE_TRANSFORM) {
        return g;
    }
    return vec2(dot(material.uv_xform[2u * s].xy, g), dot(material.uv_xform[2u * s + 1u].xy, g));
}

// Toksvig (2005, "Mipmapping Normal Maps"): an averaged normal of length |n̄| < 1 stands for a
// spread of normals; a Blinn-Phong lobe of exponent s then widens to s·ft with ft = |n̄| / (|n̄| +
// s(1 − |n̄|)). GGX's α² maps to s = 2/α² − 2 (Walter et al. 2007) and back.
float toksvig_alpha2(float a2, float len) {
    float s = 2.0 / max(a2, 1e-6) - 2.0;
    // Guard: a length of 0 (opposing normals averaged away) is the widest lobe.
    float ft = len / max(len + s * (1.0 - len), 1e-6);
    return 2.0 / (ft * s + 2.0);
}

// Tokuyoshi and Kaplanyan (2019, "Improved Geometric Specular Antialiasing"): the normal's
// screen-space variance, σ² (|∂n/∂x|² + |∂n/∂y|²) with σ² = 0.15, widens α² by up to κ = 0.2
// (the defaults Filament ships).
float geometric_alpha2(float a2, vec3 dx, vec3 dy) {
    float variance = 0.15 * (dot(dx, dx) + dot(dy, dy));
    return clamp(a2 + min(2.0 * variance, 0.2), 0.0, 1.0);
}

// α² after the material's specular anti-aliasing (`specular_aa`).
float filtered_alpha2(float a2, float len, vec3 dx, vec3 dy) {
    if (AA_TOKSVIG) {
        a2 = toksvig_alpha2(a2, clamp(len, 0.0, 1.0));
    }
    if (AA_GEOMETRIC) {
        a2 = geometric_alpha2(a2, dx, dy);
    }
    return a2;
}

// A direction from the shading frame (tangent space for a tangent map) to world space, unit
// length. Guard: the interpolated frame cannot lose all length for a unit d, but d may be 0.
vec3 to_world(vec3 d) {
#if NM == NM_TANGENT
    return safe_normalize(vec3(dot(v_x_ts, d), dot(v_up_ts, d), dot(v_z_ts, d)), vec3(0.0, 1.0, 0.0));
#else
    return d;
#endif
}

#if ENVIRONMENT
// A world direction in the environment's frame (turned about +y by its rotation).
vec3 env_dir(vec3 d) {
    float c = environment.params.y;
    float s = environment.params.z;
    return vec3(c * d.x + s * d.z, d.y, -s * d.x + c * d.z);
}

// The prefiltered radiance along world direction d for roughness r, times the intensity.
vec3 env_radiance(vec3 d, float r) {
    return textureLod(env_specular, env_dir(d), r * environment.params.w).rgb * environment.params.x;
}

// E(n)/π from the nine SH coefficients (Ramamoorthi & Hanrahan), times the intensity.
vec3 env_irradiance(vec3 d) {
    vec3 e = env_dir(d);
    vec3 c = environment.sh[0].rgb * 0.282095
        + environment.sh[1].rgb * (0.488603 * e.y) + environment.sh[2].rgb * (0.488603 * e.z)
        + environment.sh[3].rgb * (0.488603 * e.x) + environment.sh[4].rgb * (1.092548 * e.x * e.y)
        + environment.sh[5].rgb * (1.092548 * e.y * e.z) + environment.sh[6].rgb * (0.315392 * (3.0 * e.z * e.z - 1.0))
        + environment.sh[7].rgb * (1.092548 * e.x * e.z) + environment.sh[8].rgb * (0.546274 * (e.x * e.x - e.y * e.y));
    // Guard: nine coefficients ring below zero opposite a bright sun; radiance cannot.
    return max(c, vec3(0.0)) * environment.params.x;
}

// The direction a GGX lobe's reflected radiance mostly comes from: toward n from the mirror
// direction as roughness grows (Lagarde and de Rousiers 2014, "Moving Frostbite to PBR",
// getSpecularDominantDir), since the split sum's prefiltered lobe assumes n = v = r.
vec3 dominant_dir(vec3 n, vec3 v, float r) {
    float a = r * r;
    vec3 mirror = reflect(-v, n);
    // Guard: n and the mirror direction are unit and never opposite, but keep the lerp safe.
    return safe_normalize(mix(n, mirror, (1.0 - a) * (sqrt(1.0 - a) + a)), mirror);
}

// The split sum under the environment: the diffuse sees the irradiance about n, the specular
// lobes the prefiltered radiance about r at the material's roughness, scaled by the BRDF
// table's (A, B) (src/brdf.rs: environment_ibl mirrors it).
vec3 gltf_brdf_ibl(vec3 n, vec3 v, vec3 n_world, vec3 c, float m, float r, vec3 f0_d, float w) {
    vec2 ab = texture(env_brdf_table, vec2(clamp(dot(n, v), 1e-4, 1.0), r)).rg;
    vec3 e_d = clamp(w * (f0_d * ab.x + ab.y), 0.0, 1.0);
    vec3 e_m = clamp(c * ab.x + ab.y, 0.0, 1.0);
    vec3 diffuse = (1.0 - m) * c * (1.0 - max3(e_d)) * env_irradiance(n_world);
    return diffuse + mix(e_d, e_m, m) * env_radiance(to_world(dominant_dir(n, v, r)), r);
}
#endif

void main() {
    // `back_face_color`: back faces flat and unlit (a crack probe: inside a closed surface that
    // only moves outward, a visible back face is a hole). gl_FrontFacing is uniform per primitive,
    // hence per 2×2 quad, so the early return leaves no quad half-shaded.
    if (DOUBLE_SIDED && !gl_FrontFacing && material.back_face.w > 0.5) {
        out_color = vec4(material.back_face.rgb, 1.0);
        return;
    }
#if PARALLAX
    ParallaxHit hit = parallax_march();
#if PARALLAX_DEPTH
    parallax_write_depth(hit);
#endif
    if (DEBUG_UV) {
        out_color = vec4(hit.uv, 0.0, 1.0);
        return;
    }
    vec2 uv = hit.uv;
    // The march moves the UV non-uniformly: sample with the surface's own UV gradients so that
    // mip selection does not jump at layer boundaries.
    vec2 gx = dFdx(v_uv);
    vec2 gy = dFdy(v_uv);
#define SAMPLE(tex, slot) textureGrad(tex, slot_uv(slot, uv), slot_grad(slot, gx), slot_grad(slot, gy))
#else
    vec2 uv = v_uv;
#define SAMPLE(tex, slot) texture(tex, slot_uv(slot, uv))
#endif
    vec4 base = HAS_ALBEDO_TEX ? SAMPLE(albedo_tex, SLOT_ALBEDO) : vec4(1.0);
#if VERTEX_COLOR
    // glTF: base colour times COLOR_0.
    base *= v_color;
#endif
    vec3 albedo = base.rgb;
    // The base colour factor's alpha rides in material.diffuse.w.
    float alpha = base.a * material.diffuse.w;
    if (ALPHA_MODE == 1u && ALPHA_TO_COVERAGE) {
        // Guard: fwidth is 0 on flat alpha; the bound keeps the division finite (a hard edge).
        alpha = clamp((alpha - material.params.z) / max(fwidth(alpha), 1e-4) + 0.5, 0.0, 1.0);
    } else if (ALPHA_MODE == 1u && alpha < material.params.z) {
        discard;
    }
    if (UNLIT) {
        // KHR_materials_unlit: base colour (times COLOR_0 and the texture) as it is.
        out_color = vec4(tone_map(material.diffuse.rgb * albedo), ALPHA_MODE == 2u || ALPHA_TO_COVERAGE ? alpha : 1.0);
        return;
    }
    vec3 md = material.diffuse.rgb * albedo;
    vec3 ma = material.ambient.rgb * albedo;
    vec3 ms = material.specular.rgb;
    float sh = material.specular.w;
    // The length of the averaged normal under this pixel: each mip's alpha is its texels' mean
    // unit-normal length (tessera_normalmap::mips), filtered like the mips. The decoded RGB's own
    // length is not used: 8-bit rounding alone shortens it by up to 0.4%, which Toksvig reads as
    // a spread wide enough to blur a roughness-0.12 mirror to 0.35.
    float normal_len = 1.0;

#if NM == NM_TANGENT
    // (n + 1) / 2 decoded; params.y flips green for DirectX-style maps; the glTF normal scale
    // tilts x and y only.
    vec3 n = vec3(0.0, 0.0, 1.0);
    if (!NO_BASE_NORMAL_TEX) {
        vec4 nt = SAMPLE(normal_tex, SLOT_NORMAL);
        n = nt.xyz * 2.0 - 1.0;
        normal_len = nt.a;
        n.y *= material.params.y;
        if (TEXTURE_TRANSFORM) {
            // The map's axes follow the transformed UVs; the frame follows the untransformed ones.
            vec4 f = material.normal_uv_frame;
            n.xy = n.x * f.xy + n.y * f.zw;
        }
        // Guard: filtering between opposing texels averages to zero (texels with no length are
        // read as flat on the CPU: tessera_normalmap::decode_normal_texels).
        n = safe_normalize(vec3(n.xy * material.params.x, n.z), vec3(0.0, 0.0, 1.0));
    }
    // The coat's normal: its own map, else the surface's (the frame's +z), not the base's map.
    vec3 n_coat = vec3(0.0, 0.0, 1.0);
    if (CLEARCOAT && HAS_CLEARCOAT_NORMAL_TEX) {
        vec3 c = SAMPLE(clearcoat_normal_tex, SLOT_CLEARCOAT_NORMAL).xyz * 2.0 - 1.0;
        // Guard: filtering between opposing texels averages to zero.
        n_coat = safe_normalize(vec3(c.xy * material.clearcoat.z, c.z), vec3(0.0, 0.0, 1.0));
    }
    // Guard: the eye on the surface (tests/hard_cases/eye_grazing.toml).
    vec3 v = safe_normalize(v_view_ts, vec3(0.0, 0.0, 1.0));
#elif NM == NM_OBJECT
    vec4 nt = SAMPLE(normal_tex, SLOT_NORMAL);
    vec3 n_obj = nt.xyz * 2.0 - 1.0;
    normal_len = nt.a;
    // Guard: filtering between opposing texels averages to zero.
    vec3 n = safe_normalize(mat3(objects[v_object].normal_matrix) * n_obj, vec3(0.0, 1.0, 0.0));
    // Guard: the eye on the surface.
    vec3 v = safe_normalize(frame.camera_pos.xyz - v_world_pos, n);
    // This variant carries no surface normal: the coat follows the map.
    vec3 n_coat = n;
#else
    // Guard: vertex normals that face opposite ways cancel between them.
    vec3 n = safe_normalize(v_world_normal, vec3(0.0, 1.0, 0.0));
    // Guard: the eye on the surface.
    vec3 v = safe_normalize(frame.camera_pos.xyz - v_world_pos, n);
    vec3 n_coat = n;
#endif

    if (DOUBLE_SIDED && !gl_FrontFacing) {
        n = -n;
        n_coat = -n_coat;
    }
    vec3 emissive = material.emissive.rgb * (HAS_EMISSIVE_TEX ? SAMPLE(emissive_tex, SLOT_EMISSIVE).rgb : vec3(1.0));
    // A sky/ground hemisphere and an environment map look up world directions (n lives in
    // tangent space for a tangent map).
    bool hemi = frame.ground_light.w > 0.5;
    vec3 n_world = to_world(n);
    float n_up = n_world.y;
    // Derivatives in uniform control flow, before any branch on the material.
    vec3 n_dx = dFdx(n_world);
    vec3 n_dy = dFdy(n_world);
    if (!PBR && SPECULAR_AA != 0u) {
        // Phong's exponent as a GGX width and back: α² = 2 / (s_h + 2).
        sh = max(2.0 / filtered_alpha2(2.0 / (sh + 2.0), normal_len, n_dx, n_dy) - 2.0, 1.0);
    }
    vec3 color = (hemi ? hemisphere(n_up, 1.0) : frame.ambient_light.rgb) * ma + emissive;
    // glTF metallic-roughness: base colour, metallic (B) and roughness (G) times their factors,
    // occlusion (R) on the environment term only, as glTF defines it.
    vec3 pbr_base = md;
    float metallic = material.pbr.x;
    float roughness = material.pbr.y;
    // KHR_materials_ior / _specular: the dielectric's F0 and weight (core: 0.04 and 1).
    vec3 f0_d = material.specular_ext.rgb;
    float spec_w = material.specular_ext.w;
    // KHR_materials_clearcoat: strength and roughness (0 strength: no coat).
    float coat = 0.0;
    float coat_rough = 0.03;
    vec3 coat_color = vec3(0.0);
    // What the coat reflects of light from everywhere (and so takes off what lies beneath).
    float coat_albedo = 0.0;
    if (PBR) {
        if (HAS_METAL_ROUGH_TEX) {
            vec4 mr = SAMPLE(metal_rough_tex, SLOT_METAL_ROUGH);
            metallic *= mr.b;
            roughness *= mr.g;
        }
        if (HAS_SPECULAR_TEX) {
            spec_w *= SAMPLE(specular_tex, SLOT_SPECULAR).a;
        }
        if (HAS_SPECULAR_COLOR_TEX) {
            f0_d *= SAMPLE(specular_color_tex, SLOT_SPECULAR_COLOR).rgb;
        }
        f0_d = min(f0_d, vec3(1.0));
        // Guard: GGX is undefined at roughness 0 (a mirror's delta lobe).
        roughness = clamp(roughness, 0.03, 1.0);
        if (SPECULAR_AA != 0u) {
            // α = roughness², filtered as α², back to roughness.
            float a2 = filtered_alpha2(roughness * roughness * roughness * roughness, normal_len, n_dx, n_dy);
            roughness = clamp(sqrt(sqrt(a2)), 0.03, 1.0);
        }
        metallic = clamp(metallic, 0.0, 1.0);
        if (CLEARCOAT) {
            coat = material.clearcoat.x * (HAS_CLEARCOAT_TEX ? SAMPLE(clearcoat_tex, SLOT_CLEARCOAT).r : 1.0);
            float cr = material.clearcoat.y * (HAS_CLEARCOAT_ROUGHNESS_TEX ? SAMPLE(clearcoat_roughness_tex, SLOT_CLEARCOAT_ROUGHNESS).g : 1.0);
            // Guard: as the base's, the coat's GGX needs roughness > 0.
            coat_rough = clamp(cr, 0.03, 1.0);
            coat_albedo = clearcoat_env(n_coat, v, coat_rough);
        }
        float ao = HAS_OCCLUSION_TEX ? 1.0 + material.pbr.z * (SAMPLE(occlusion_tex, SLOT_OCCLUSION).r - 1.0) : 1.0;
#if ENVIRONMENT
        if (true) {
            color = ao * gltf_brdf_ibl(n, v, n_world, pbr_base, metallic, roughness, f0_d, spec_w) + emissive;
            if (CLEARCOAT) {
                vec2 ab = texture(env_brdf_table, vec2(clamp(dot(n_coat, v), 1e-4, 1.0), coat_rough)).rg;
                coat_albedo = clamp(0.04 * ab.x + ab.y, 0.0, 1.0);
                coat_color = ao * coat_albedo * env_radiance(to_world(dominant_dir(n_coat, v, coat_rough)), coat_rough);
            }
        } else
#endif
        if (hemi) {
            float r_up = to_world(reflect(-v, n)).y;
            color = ao * gltf_brdf_hemisphere(n, v, pbr_base, metallic, roughness, f0_d, spec_w, n_up, r_up) + emissive;
            if (CLEARCOAT) {
                coat_color = ao * clearcoat_env(n_coat, v, coat_rough) * hemisphere(to_world(reflect(-v, n_coat)).y, coat_rough);
            }
        } else {
            color = ao * gltf_brdf_environment(n, v, pbr_base, metallic, roughness, f0_d, spec_w, frame.ambient_light.rgb) + emissive;
            if (CLEARCOAT) {
                coat_color = ao * clearcoat_env(n_coat, v, coat_rough) * frame.ambient_light.rgb;
            }
        }
    }
    uint count = min(frame.counts.x, uint(MAX_LIGHTS));
    for (uint i = 0u; i < count; ++i) {
        float falloff = light_falloff(i, to_light(i, v_world_pos));
#if NM == NM_TANGENT
        // Guard: a light exactly at the fragment lights nothing (tests/hard_cases/light_on_surface.toml).
        vec3 l = safe_normalize(v_light_ts[i], vec3(0.0));
#else
        // Guard: a light exactly at the fragment lights nothing.
        vec3 l = safe_normalize(to_light(i, v_world_pos), vec3(0.0));
#endif
        float lit = 1.0;
#if PARALLAX
        if (PARALLAX_SHADOWS) {
            lit = parallax_light(hit, l);
        }
#endif
        if (PBR) {
            vec3 e = falloff * lit * frame.light_diffuse[i].rgb;
            color += gltf_brdf_light(n, l, v, pbr_base, metallic, roughness, f0_d, spec_w, e);
            if (CLEARCOAT) {
                coat_color += clearcoat_light(n_coat, l, v, coat_rough, e);
            }
        } else {
            color += falloff * lit * phong(n, l, v, md, ms, sh, frame.light_diffuse[i].rgb, frame.light_specular[i].rgb);
        }
    }
    if (CLEARCOAT) {
        // The coat over everything beneath: what it reflects is taken off the rest.
        color = color * (1.0 - coat * coat_albedo) + coat * coat_color;
    }
    out_color = vec4(tone_map(color), ALPHA_MODE == 2u || ALPHA_TO_COVERAGE ? alpha : 1.0);
}
