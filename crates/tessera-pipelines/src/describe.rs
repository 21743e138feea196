//! Key → description: everything a graphics pipeline's creation needs, computed from its
//! [`PipelineKey`] alone as a pure function (shader variants, specialization constants, vertex
//! input, fixed-function state), so it is unit-tested without a device. [`crate::Pipelines`]
//! creates and caches pipelines from these descriptions.

use tessera_vk::vk;

use crate::conv::{map_or_equal, map_reversed, map_stencil_format};
use crate::effects::{Alpha, NormalMap, Pass, PipelineKey, Primitive};
use crate::error::{Error, Result};
use crate::shader_names as n;
use crate::vertex::{ATTRIBUTES, COLOR_LOCATION, COLOR_STRIDE, UV1_LOCATION, UV1_STRIDE, VERTEX_STRIDE};

/// The `Location`s of a vertex shader's input variables, read from its SPIR-V, so the vertex
/// input state offers exactly the attributes the stage reads (an unread attribute is a
/// validation warning, a missing one an error).
pub fn spirv_input_locations(words: &[u32]) -> Vec<u32> {
    const OP_DECORATE: u32 = 71;
    const OP_VARIABLE: u32 = 59;
    const DECORATION_LOCATION: u32 = 30;
    const DECORATION_BUILTIN: u32 = 11;
    const STORAGE_INPUT: u32 = 1;
    let mut locations = std::collections::HashMap::new();
    let mut builtins = std::collections::HashSet::new();
    let mut inputs = Vec::new();
    let mut i = 5; // past the header
    while i < words.len() {
        let (count, op) = ((words[i] >> 16) as usize, words[i] & 0xffff);
        if count == 0 || i + count > words.len() {
            break;
        }
        let args = &words[i + 1..i + count];
        match op {
            OP_DECORATE if args.len() >= 3 && args[1] == DECORATION_LOCATION => {
                locations.insert(args[0], args[2]);
            }
            OP_DECORATE if args.len() >= 2 && args[1] == DECORATION_BUILTIN => {
                builtins.insert(args[0]);
            }
            OP_VARIABLE if args.len() >= 3 && args[2] == STORAGE_INPUT => inputs.push(args[1]),
            _ => {}
        }
        i += count;
    }
    let mut locs: Vec<u32> = inputs
        .iter()
        .filter(|id| !builtins.contains(id))
        .filter_map(|id| locations.get(id).copied())
        .collect();
    locs.sort_unstable();
    locs.dedup();
    locs
}

/// Specialization constants shared by all stages (IDs as in the GLSL).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SpecData {
    pub albedo: vk::Bool32,
    pub specular: vk::Bool32,
    pub adaptive: vk::Bool32,
    pub displace: vk::Bool32,
    pub parallax_method: u32,
    pub parallax_shadows: vk::Bool32,
    pub debug_uv: vk::Bool32,
    pub parallax_lod: vk::Bool32,
    pub emissive: vk::Bool32,
    pub double_sided: vk::Bool32,
    pub alpha_mode: u32,
    pub pbr: vk::Bool32,
    pub metal_rough: vk::Bool32,
    pub occlusion: vk::Bool32,
    pub texture_transform: vk::Bool32,
    pub alpha_to_coverage: vk::Bool32,
    /// Debug pipelines: the material's normal map kind ([`NormalMap::index`]).
    pub normal_map_kind: u32,
    /// glTF shading extensions ([`crate::PbrExtensions::bits`]).
    pub pbr_ext: u32,
    /// Specular anti-aliasing ([`crate::SpecularAa::bits`]).
    pub specular_aa: u32,
    /// The leaf draw: the tree's depth (`DEPTH` in `cbt.glsl`, constant 30; 0 elsewhere).
    pub cbt_depth: u32,
}

/// The `constant_id` of each [`SpecData`] field, in field order (3 is unused).
pub const SPEC_IDS: [u32; 20] = [0, 1, 2, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 30];

impl SpecData {
    pub fn values(&self) -> [u32; 20] {
        [
            self.albedo,
            self.specular,
            self.adaptive,
            self.displace,
            self.parallax_method,
            self.parallax_shadows,
            self.debug_uv,
            self.parallax_lod,
            self.emissive,
            self.double_sided,
            self.alpha_mode,
            self.pbr,
            self.metal_rough,
            self.occlusion,
            self.texture_transform,
            self.alpha_to_coverage,
            self.normal_map_kind,
            self.pbr_ext,
            self.specular_aa,
            self.cbt_depth,
        ]
    }
}

/// A graphics pipeline, described: every value its creation passes to Vulkan.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineDesc {
    /// Shader variants by stage, vertex first, fragment last.
    pub stages: Vec<(vk::ShaderStageFlags, String)>,
    pub spec: SpecData,
    /// Control points per patch (0 without tessellation).
    pub patch_control_points: u32,
    /// What the indices list without tessellation.
    pub primitive: Primitive,
    pub polygon_mode: vk::PolygonMode,
    pub cull_mode: vk::CullModeFlags,
    /// Constant and slope depth bias (0 for none): overlay lines pulled toward the eye.
    pub depth_bias: f32,
    pub samples: vk::SampleCountFlags,
    pub alpha_to_coverage: bool,
    pub depth_write: bool,
    pub depth_compare: vk::CompareOp,
    pub color_write_mask: vk::ColorComponentFlags,
    /// Source-over blending (glTF BLEND).
    pub blend: bool,
    pub color_format: vk::Format,
    pub depth_format: vk::Format,
    pub stencil_format: vk::Format,
}

impl PipelineDesc {
    /// The vertex stage's shader variant.
    pub fn vertex_shader(&self) -> &str {
        &self.stages[0].1
    }

    pub fn topology(&self) -> vk::PrimitiveTopology {
        if self.patch_control_points > 0 {
            return vk::PrimitiveTopology::PATCH_LIST;
        }
        match self.primitive {
            Primitive::Triangles => vk::PrimitiveTopology::TRIANGLE_LIST,
            Primitive::Lines => vk::PrimitiveTopology::LINE_LIST,
            Primitive::Points => vk::PrimitiveTopology::POINT_LIST,
        }
    }
}

/// The debug view's stages: the world frame, UV and level handed on, shown by `debug.frag`
/// (no vertex colours, second UVs or parallax: the view shows the surface itself).
fn debug_stages(key: &PipelineKey) -> Vec<(vk::ShaderStageFlags, String)> {
    let mut v = Vec::with_capacity(4);
    match key.geometry.tessellation {
        _ if key.geometry.subdivision.is_some() => {
            v.push((vk::ShaderStageFlags::VERTEX, n::CBT_DEBUG_VERT.to_string()))
        }
        Some(t) => {
            v.push((
                vk::ShaderStageFlags::VERTEX,
                n::patch_vert(Some(NormalMap::Tangent), false),
            ));
            v.push((
                vk::ShaderStageFlags::TESSELLATION_CONTROL,
                n::patch_tesc(t.domain, Some(NormalMap::Tangent), false),
            ));
            v.push((
                vk::ShaderStageFlags::TESSELLATION_EVALUATION,
                n::debug_tese(t.domain, t.spacing),
            ));
        }
        None => v.push((vk::ShaderStageFlags::VERTEX, n::DEBUG_VERT.to_string())),
    }
    v.push((vk::ShaderStageFlags::FRAGMENT, n::DEBUG_FRAG.to_string()));
    v
}

/// The shader variants of `key`'s stages, vertex first.
fn stages(key: &PipelineKey) -> Result<Vec<(vk::ShaderStageFlags, String)>> {
    if key.pass == Pass::Debug {
        return Ok(debug_stages(key));
    }
    let wire = key.pass.is_wire();
    let nm = if wire { None } else { Some(key.shading.normal_map) };
    // Vertex colours and the second UV set: static, shaded, non-parallax meshes only.
    let plain_static = !wire && key.geometry.tessellation.is_none() && key.shading.parallax.is_none();
    let (color, uv1) = (
        key.shading.vertex_color && plain_static,
        key.shading.uv1 && plain_static,
    );
    let extra = color || uv1;
    // Tessellated: one set of patch stages carries both; the absent one reads a constant.
    let patch_extra = key.patch_extras();
    let parallax = key.shading.parallax.filter(|_| !wire);
    if parallax.is_some() && (key.geometry.tessellation.is_some() || key.shading.normal_map != NormalMap::Tangent) {
        return Err(Error::Unsupported(
            "parallax needs a static mesh with a tangent-space normal map".into(),
        ));
    }
    let mut v = Vec::with_capacity(4);
    if key.geometry.subdivision.is_some() {
        if key.geometry.tessellation.is_some() || parallax.is_some() || extra {
            return Err(Error::Unsupported(
                "compute subdivision draws its leaves without tessellation, parallax, vertex colours or a second UV set".into(),
            ));
        }
        v.push((vk::ShaderStageFlags::VERTEX, n::cbt_vert(nm)));
    } else if let Some(t) = key.geometry.tessellation {
        v.push((vk::ShaderStageFlags::VERTEX, n::patch_vert(nm, patch_extra)));
        v.push((
            vk::ShaderStageFlags::TESSELLATION_CONTROL,
            n::patch_tesc(t.domain, nm, patch_extra),
        ));
        v.push((
            vk::ShaderStageFlags::TESSELLATION_EVALUATION,
            n::patch_tese(t.domain, t.spacing, nm, patch_extra),
        ));
    } else if parallax.is_some() {
        v.push((vk::ShaderStageFlags::VERTEX, n::MESH_PARALLAX_VERT.to_string()));
    } else if let (true, Some(m)) = (extra, nm) {
        v.push((vk::ShaderStageFlags::VERTEX, n::mesh_extra_vert(m, color, uv1)));
    } else {
        v.push((vk::ShaderStageFlags::VERTEX, n::mesh_vert(nm)));
    }
    let frag = match (nm, parallax) {
        (Some(_), Some(p)) => n::shade_parallax_frag(p.depth),
        (Some(nm), None) if key.shading.environment && patch_extra => n::shade_env_frag(nm, true, true),
        (Some(nm), None) if key.shading.environment => n::shade_env_frag(nm, color, uv1),
        (Some(nm), None) if extra => n::shade_extra_frag(nm, color, uv1),
        (Some(nm), None) if patch_extra => n::shade_extra_frag(nm, true, true),
        (Some(nm), None) => n::shade_frag(nm),
        (None, _) => n::WIRE_FRAG.to_string(),
    };
    v.push((vk::ShaderStageFlags::FRAGMENT, frag));
    Ok(v)
}

/// The specialization constants of `key` (wireframes turn every shading constant off).
fn spec(key: &PipelineKey) -> SpecData {
    let wire = key.pass != Pass::Shaded;
    let debug = key.pass == Pass::Debug;
    let on = |b: bool| (b && !wire) as u32;
    let parallax = key.shading.parallax.filter(|_| !wire);
    SpecData {
        albedo: on(key.shading.albedo_texture),
        specular: on(key.shading.specular),
        adaptive: key.geometry.tessellation.is_some_and(|t| t.adaptive()) as u32,
        displace: key.geometry.tessellation.is_some_and(|t| t.displace) as u32,
        parallax_method: parallax.map(|p| p.method.index()).unwrap_or(0),
        parallax_shadows: parallax.is_some_and(|p| p.shadows) as u32,
        debug_uv: parallax.is_some_and(|p| p.debug_uv) as u32,
        parallax_lod: parallax.is_some_and(|p| p.precomputed_lod) as u32,
        emissive: on(key.shading.emissive_texture),
        double_sided: on(key.geometry.double_sided),
        alpha_mode: if wire { 0 } else { key.shading.alpha.index() },
        pbr: on(key.shading.pbr),
        metal_rough: on(key.shading.metal_rough_texture),
        occlusion: on(key.shading.occlusion_texture),
        texture_transform: on(key.shading.uv_transform),
        alpha_to_coverage: key.alpha_to_coverage() as u32,
        normal_map_kind: if debug { key.shading.normal_map.index() } else { 0 },
        pbr_ext: if wire || !key.shading.pbr {
            0
        } else {
            key.shading.pbr_ext.bits()
        },
        specular_aa: if wire { 0 } else { key.shading.specular_aa.bits() },
        cbt_depth: key.geometry.subdivision.map_or(0, u32::from),
    }
}

/// Describes the pipeline for `key`. Pure: no device, no shader bytes.
pub fn describe(key: &PipelineKey) -> Result<PipelineDesc> {
    let wire = key.pass.is_wire();
    let overlay = key.pass == Pass::WireOverlay;
    let blend = key.shading.alpha == Alpha::Blend && key.pass == Pass::Shaded;
    // Alpha-to-coverage where there are samples to cover (glTF MASK).
    let a2c = key.alpha_to_coverage();
    let t = &key.target;
    // Depth bias that moves a fragment toward the eye: down for LESS, up for reversed-Z.
    let toward_eye = if map_reversed(t.depth_compare) { 1.0 } else { -1.0 };
    Ok(PipelineDesc {
        stages: stages(key)?,
        spec: spec(key),
        patch_control_points: key
            .geometry
            .tessellation
            .map(|t| t.domain.control_points())
            .unwrap_or(0),
        primitive: key.geometry.primitive,
        polygon_mode: if wire {
            vk::PolygonMode::LINE
        } else {
            vk::PolygonMode::FILL
        },
        cull_mode: if key.geometry.double_sided {
            vk::CullModeFlags::NONE
        } else {
            vk::CullModeFlags::BACK
        },
        // Pull overlay lines toward the eye so they win the depth test against their own surface.
        depth_bias: if overlay { toward_eye } else { 0.0 },
        samples: t.samples,
        alpha_to_coverage: a2c,
        // Blended surfaces test depth against the opaque ones but write none (glTF BLEND).
        depth_write: !overlay && !blend,
        depth_compare: if overlay {
            map_or_equal(t.depth_compare)
        } else {
            t.depth_compare
        },
        // Alpha-to-coverage's alpha only chooses samples: the covered ones keep the target's
        // alpha (opaque), as a discard would.
        color_write_mask: if a2c {
            vk::ColorComponentFlags::R | vk::ColorComponentFlags::G | vk::ColorComponentFlags::B
        } else {
            vk::ColorComponentFlags::RGBA
        },
        blend,
        color_format: t.color_format,
        depth_format: t.depth_format,
        stencil_format: map_stencil_format(t.depth_format),
    })
}

/// Vertex bindings and attributes for a vertex stage that reads the input locations `read`:
/// exactly those attributes. Binding 0 is the interleaved vertex, 1 the colours, 2 the second
/// UVs; stride 0 repeats one element for every vertex (the constant colour or UV a tessellated
/// mesh without that stream reads).
pub fn vertex_input(
    key: &PipelineKey,
    read: &[u32],
) -> (
    Vec<vk::VertexInputBindingDescription>,
    Vec<vk::VertexInputAttributeDescription>,
) {
    let mut attributes: Vec<vk::VertexInputAttributeDescription> = ATTRIBUTES
        .iter()
        .filter(|(loc, _, _)| read.contains(loc))
        .map(|&(location, format, offset)| vk::VertexInputAttributeDescription {
            location,
            binding: 0,
            format,
            offset,
        })
        .collect();
    let mut bindings = vec![vk::VertexInputBindingDescription {
        binding: 0,
        stride: VERTEX_STRIDE,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let streams = [
        (
            COLOR_LOCATION,
            1,
            vk::Format::R32G32B32A32_SFLOAT,
            key.shading.vertex_color,
            COLOR_STRIDE,
        ),
        (UV1_LOCATION, 2, vk::Format::R32G32_SFLOAT, key.shading.uv1, UV1_STRIDE),
    ];
    for (location, binding, format, own, stride) in streams {
        if read.contains(&location) {
            attributes.push(vk::VertexInputAttributeDescription {
                location,
                binding,
                format,
                offset: 0,
            });
            bindings.push(vk::VertexInputBindingDescription {
                binding,
                stride: if own { stride } else { 0 },
                input_rate: vk::VertexInputRate::VERTEX,
            });
        }
    }
    if attributes.is_empty() {
        // A stage that reads no vertex (the leaf draw) binds no buffer.
        bindings.clear();
    }
    (bindings, attributes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::effects::LevelMode;
    use crate::effects::{EffectSet, Geometry, Shading, Tessellation};
    use crate::levels::{Domain, Spacing};
    use crate::TargetDesc;

    fn target() -> TargetDesc {
        TargetDesc::new(vk::Format::R8G8B8A8_SRGB, vk::Format::D32_SFLOAT)
    }

    fn keys(e: &EffectSet) -> Vec<PipelineKey> {
        e.pipeline_keys(&target())
    }

    #[test]
    fn a_static_mesh_has_two_stages_and_no_patches() {
        let d = describe(&keys(&EffectSet::default())[0]).unwrap();
        assert_eq!(d.stages.len(), 2);
        assert_eq!(d.vertex_shader(), "mesh.nm0.vert");
        assert_eq!(d.topology(), vk::PrimitiveTopology::TRIANGLE_LIST);
        assert_eq!(d.patch_control_points, 0);
        assert_eq!(d.depth_bias, 0.0);
        assert!(d.depth_write);
    }

    #[test]
    fn a_tessellated_mesh_has_patch_stages_and_a_patch_list() {
        let e = EffectSet {
            geometry: Geometry {
                tessellation: Some(Tessellation {
                    domain: Domain::Quads,
                    spacing: Spacing::FractionalOdd,
                    mode: LevelMode::Fixed,
                    displace: true,
                }),
                ..Default::default()
            },
            ..EffectSet::default()
        };
        let d = describe(&keys(&e)[0]).unwrap();
        let names: Vec<&str> = d.stages.iter().map(|(_, n)| n.as_str()).collect();
        assert_eq!(names.len(), 4, "{names:?}");
        assert!(names[1].ends_with(".tesc") && names[2].ends_with(".tese"), "{names:?}");
        assert_eq!(d.patch_control_points, 4);
        assert_eq!(d.topology(), vk::PrimitiveTopology::PATCH_LIST);
        assert_eq!(d.spec.displace, 1);
    }

    #[test]
    fn an_overlay_is_biased_toward_the_eye_and_writes_no_depth() {
        let e = EffectSet {
            wireframe: crate::Wireframe::Overlay,
            ..EffectSet::default()
        };
        let overlay = keys(&e).into_iter().find(|k| k.pass == Pass::WireOverlay).unwrap();
        let d = describe(&overlay).unwrap();
        assert_eq!(d.polygon_mode, vk::PolygonMode::LINE);
        assert_eq!(d.depth_bias, -1.0, "LESS: toward the eye is down");
        assert!(!d.depth_write);
        assert_eq!(d.depth_compare, vk::CompareOp::LESS_OR_EQUAL);
        assert_eq!(d.spec.albedo, 0, "wireframes shade nothing");
    }

    #[test]
    fn a_debug_view_replaces_the_shading_stages_and_fills() {
        let e = EffectSet {
            shading: Shading {
                normal_map: NormalMap::Tangent,
                alpha: Alpha::Blend,
                ..Default::default()
            },
            geometry: Geometry {
                tessellation: Some(Tessellation {
                    domain: Domain::Triangles,
                    spacing: Spacing::FractionalEven,
                    mode: LevelMode::Adaptive,
                    displace: true,
                }),
                ..Default::default()
            },
            wireframe: crate::Wireframe::Overlay,
            debug_view: true,
        };
        let k = keys(&e);
        assert_eq!(
            k.iter().map(|k| k.pass).collect::<Vec<_>>(),
            [Pass::Debug, Pass::WireOverlay]
        );
        let d = describe(&k[0]).unwrap();
        let names: Vec<&str> = d.stages.iter().map(|(_, n)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "patch.tan.vert",
                "patch.triangles.tan.tesc",
                "patch.triangles.fractional_even.dbg.tese",
                "debug.frag"
            ]
        );
        assert_eq!(d.polygon_mode, vk::PolygonMode::FILL);
        assert!(!d.blend && d.depth_write, "a debug view is opaque");
        assert_eq!(d.spec.normal_map_kind, NormalMap::Tangent.index());
        assert_eq!(d.spec.adaptive, 1);
        assert!(k[0].label().starts_with("debug/normal_map_tangent"), "{}", k[0].label());
        let plain = describe(&keys(&EffectSet::default())[0]).unwrap();
        assert_eq!(plain.spec.normal_map_kind, 0, "shaded pipelines leave it unset");
        let static_debug = EffectSet {
            debug_view: true,
            ..EffectSet::default()
        };
        let d = describe(&keys(&static_debug)[0]).unwrap();
        assert_eq!(d.vertex_shader(), "mesh.dbg.vert");
    }

    #[test]
    fn vertex_input_offers_exactly_what_the_stage_reads() {
        let k = &keys(&EffectSet::default())[0];
        let (b, a) = vertex_input(k, &[0]);
        assert_eq!((b.len(), a.len()), (1, 1));
        // A stream the mesh lacks is read with stride 0.
        let (b, a) = vertex_input(k, &[0, COLOR_LOCATION]);
        assert_eq!(a.len(), 2);
        assert_eq!(b[1].stride, 0);
    }
}
