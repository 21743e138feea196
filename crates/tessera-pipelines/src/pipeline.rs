//! Descriptor layouts, shader modules and graphics pipelines, built once per [`PipelineKey`].
//!
//! Rendering is dynamic (no render passes). The viewport has a **negative height**, which is
//! the one place Tessera flips Y: projection matrices stay right-handed and y-up (glam's
//! `perspective_rh`, depth 0..1), and front faces stay counter-clockwise, as in glTF. The
//! tessellation domain origin is lower-left for the same reason, so the domain stage's `ccw`
//! means what it means in OpenGL.

use std::collections::HashMap;
use std::ffi::CStr;
use std::io::Cursor;
use std::sync::Arc;

use tessera_vk::{vk, Context};

use crate::effects::{Pass, PipelineKey};
use crate::error::{Error, Result};
use crate::layouts::Layouts;
use crate::vertex::{ATTRIBUTES, COLOR_LOCATION, COLOR_STRIDE, UV1_LOCATION, UV1_STRIDE, VERTEX_STRIDE};

/// The viewport for a `width × height` target, flipped to y-up (see the module docs).
pub fn viewport(width: u32, height: u32) -> vk::Viewport {
    vk::Viewport {
        x: 0.0,
        y: height as f32,
        width: width as f32,
        height: -(height as f32),
        min_depth: 0.0,
        max_depth: 1.0,
    }
}

/// Shader variant names, following build.rs's permutations. `None` as the normal map means the
/// wireframe variant, whose geometry stages compute and pass on nothing but position.
pub mod shader_names {
    use crate::effects::NormalMap;
    use crate::levels::{Domain, Spacing};

    fn variant(nm: Option<NormalMap>) -> String {
        match nm {
            Some(n) => format!("nm{}", n.index()),
            None => "wire".into(),
        }
    }
    fn tan(nm: Option<NormalMap>) -> &'static str {
        if nm == Some(NormalMap::Tangent) {
            "tan"
        } else {
            "notan"
        }
    }
    pub fn mesh_vert(nm: Option<NormalMap>) -> String {
        format!("mesh.{}.vert", variant(nm))
    }
    fn extras(color: bool, uv1: bool) -> String {
        format!("{}{}", if color { "c" } else { "" }, if uv1 { "u" } else { "" })
    }
    /// The static-mesh vertex stage that also reads and hands on `COLOR_0` (`color`) and
    /// `TEXCOORD_1` (`uv1`); at least one of them.
    pub fn mesh_extra_vert(nm: NormalMap, color: bool, uv1: bool) -> String {
        format!("mesh.nm{}{}.vert", nm.index(), extras(color, uv1))
    }
    /// The fragment stage that multiplies base colour by the vertex colour and/or reads the
    /// second UV set.
    pub fn shade_extra_frag(nm: NormalMap, color: bool, uv1: bool) -> String {
        format!("shade.nm{}{}.frag", nm.index(), extras(color, uv1))
    }
    /// The static-mesh vertex stage that also hands on what parallax needs (the object index;
    /// the world position is there in every tangent-space variant).
    pub const MESH_PARALLAX_VERT: &str = "mesh.nm1p.vert";
    /// The parallax fragment stage, with or without depth writing.
    pub fn shade_parallax_frag(depth: bool) -> String {
        format!("shade.nm1p{}.frag", if depth { "d" } else { "" })
    }
    fn x(extra: bool) -> &'static str {
        if extra {
            "x"
        } else {
            ""
        }
    }
    /// The patch stages; `extra`: they also carry COLOR_0 and TEXCOORD_1 (shaded passes only).
    pub fn patch_vert(nm: Option<NormalMap>, extra: bool) -> String {
        format!("patch.{}{}.vert", tan(nm), x(extra))
    }
    pub fn patch_tesc(d: Domain, nm: Option<NormalMap>, extra: bool) -> String {
        format!("patch.{}.{}{}.tesc", d.name(), tan(nm), x(extra))
    }
    pub fn patch_tese(d: Domain, s: Spacing, nm: Option<NormalMap>, extra: bool) -> String {
        format!("patch.{}.{}.{}{}.tese", d.name(), s.name(), variant(nm), x(extra))
    }
    pub fn shade_frag(nm: NormalMap) -> String {
        format!("shade.nm{}.frag", nm.index())
    }
    pub const WIRE_FRAG: &str = "wire.frag";
}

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
#[derive(Clone, Copy)]
struct SpecData {
    albedo: vk::Bool32,
    specular: vk::Bool32,
    adaptive: vk::Bool32,
    displace: vk::Bool32,
    parallax_method: u32,
    parallax_shadows: vk::Bool32,
    debug_uv: vk::Bool32,
    parallax_lod: vk::Bool32,
    emissive: vk::Bool32,
    double_sided: vk::Bool32,
    alpha_mode: u32,
    pbr: vk::Bool32,
    metal_rough: vk::Bool32,
    occlusion: vk::Bool32,
    texture_transform: vk::Bool32,
    alpha_to_coverage: vk::Bool32,
}

/// The `constant_id` of each [`SpecData`] field, in field order (3 is unused).
const SPEC_IDS: [u32; 16] = [0, 1, 2, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16];

impl SpecData {
    fn values(&self) -> [u32; 16] {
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
        ]
    }
}

/// Builds and owns pipelines; each key is built once.
pub struct Pipelines {
    ctx: Arc<Context>,
    layouts: Layouts,
    library: &'static [(&'static str, &'static [u8])],
    modules: HashMap<String, vk::ShaderModule>,
    cache: HashMap<PipelineKey, vk::Pipeline>,
    built: Vec<String>,
    /// A `VkPipelineCache` (null when none was asked for).
    pipeline_cache: vk::PipelineCache,
}

impl Pipelines {
    /// `library` is the embedded SPIR-V table (`tessera::shaders::SHADERS`).
    pub fn new(ctx: &Arc<Context>, library: &'static [(&'static str, &'static [u8])]) -> Result<Self> {
        Ok(Pipelines {
            ctx: ctx.clone(),
            layouts: Layouts::new(ctx)?,
            library,
            modules: HashMap::new(),
            cache: HashMap::new(),
            built: Vec::new(),
            pipeline_cache: vk::PipelineCache::null(),
        })
    }

    /// As [`Pipelines::new`], building through a `VkPipelineCache` seeded with `initial` (data
    /// from an earlier [`Pipelines::pipeline_cache_data`]; the driver ignores data that does not
    /// match its device or version).
    pub fn with_pipeline_cache(
        ctx: &Arc<Context>,
        library: &'static [(&'static str, &'static [u8])],
        initial: &[u8],
    ) -> Result<Self> {
        let mut p = Pipelines::new(ctx, library)?;
        let info = vk::PipelineCacheCreateInfo::default().initial_data(initial);
        // SAFETY: valid create info on a live device; the driver validates the header of `initial`.
        p.pipeline_cache =
            unsafe { ctx.device().create_pipeline_cache(&info, None) }.map_err(|result| tessera_vk::Error::Vk {
                call: "vkCreatePipelineCache",
                result,
            })?;
        ctx.set_name(p.pipeline_cache, "tessera.pipeline_cache");
        ctx.note_objects(1);
        Ok(p)
    }

    /// The pipeline cache's contents, to store for the next run (`None` without a cache).
    pub fn pipeline_cache_data(&self) -> Result<Option<Vec<u8>>> {
        if self.pipeline_cache == vk::PipelineCache::null() {
            return Ok(None);
        }
        // SAFETY: the cache belongs to this device.
        let data = unsafe { self.ctx.device().get_pipeline_cache_data(self.pipeline_cache) }.map_err(|result| {
            tessera_vk::Error::Vk {
                call: "vkGetPipelineCacheData",
                result,
            }
        })?;
        Ok(Some(data))
    }

    pub fn layouts(&self) -> &Layouts {
        &self.layouts
    }

    /// Labels of the pipelines built so far, in build order.
    pub fn built(&self) -> &[String] {
        &self.built
    }

    fn words(&self, name: &str) -> Result<Vec<u32>> {
        let bytes = self
            .library
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, b)| *b)
            .ok_or_else(|| Error::MissingShader(name.into()))?;
        tessera_vk::ash::util::read_spv(&mut Cursor::new(bytes)).map_err(|e| Error::BadSpirv {
            name: name.into(),
            why: e.to_string(),
        })
    }

    fn module(&mut self, name: &str) -> Result<vk::ShaderModule> {
        if let Some(&m) = self.modules.get(name) {
            return Ok(m);
        }
        let words = self.words(name)?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: `words` is SPIR-V produced by glslang at build time.
        let m =
            unsafe { self.ctx.device().create_shader_module(&info, None) }.map_err(|result| tessera_vk::Error::Vk {
                call: "vkCreateShaderModule",
                result,
            })?;
        self.ctx.set_name(m, &format!("tessera.shader.{name}"));
        self.ctx.note_objects(1);
        self.modules.insert(name.into(), m);
        Ok(m)
    }

    /// The pipeline for `key`, building it on first use.
    pub fn get(&mut self, key: &PipelineKey) -> Result<vk::Pipeline> {
        if let Some(&p) = self.cache.get(key) {
            return Ok(p);
        }
        let p = self.build(key)?;
        self.cache.insert(*key, p);
        let label = key.label();
        log::info!("built pipeline {label}");
        self.built.push(label);
        Ok(p)
    }

    fn build(&mut self, key: &PipelineKey) -> Result<vk::Pipeline> {
        use shader_names as n;
        let wire = key.pass != Pass::Shaded;
        let nm = if wire { None } else { Some(key.normal_map) };
        // Vertex colours and the second UV set: static, shaded, non-parallax meshes only.
        let plain_static = !wire && key.tessellation.is_none() && key.parallax.is_none();
        let color = key.vertex_color && plain_static;
        let uv1 = key.uv1 && plain_static;
        let extra = color || uv1;
        // Tessellated: one set of patch stages carries both; the absent one reads a constant.
        let patch_extra = key.patch_extras();
        // Alpha-to-coverage where there are samples to cover (glTF MASK).
        let a2c = key.alpha_to_coverage();
        let entry: &CStr = c"main";
        let mut stages: Vec<(vk::ShaderStageFlags, vk::ShaderModule)> = Vec::new();
        if let Some(t) = key.tessellation {
            let cps = t.domain.control_points();
            let max = self.ctx.caps().max_tessellation_patch_size;
            if cps > max {
                return Err(Error::PatchTooLarge { needed: cps, max });
            }
            stages.push((
                vk::ShaderStageFlags::VERTEX,
                self.module(&n::patch_vert(nm, patch_extra))?,
            ));
            stages.push((
                vk::ShaderStageFlags::TESSELLATION_CONTROL,
                self.module(&n::patch_tesc(t.domain, nm, patch_extra))?,
            ));
            stages.push((
                vk::ShaderStageFlags::TESSELLATION_EVALUATION,
                self.module(&n::patch_tese(t.domain, t.spacing, nm, patch_extra))?,
            ));
        } else if key.parallax.is_some() && !wire {
            stages.push((vk::ShaderStageFlags::VERTEX, self.module(n::MESH_PARALLAX_VERT)?));
        } else if let (true, Some(m)) = (extra, nm) {
            stages.push((
                vk::ShaderStageFlags::VERTEX,
                self.module(&n::mesh_extra_vert(m, color, uv1))?,
            ));
        } else {
            stages.push((vk::ShaderStageFlags::VERTEX, self.module(&n::mesh_vert(nm))?));
        }
        let parallax = key.parallax.filter(|_| !wire);
        if parallax.is_some() && (key.tessellation.is_some() || key.normal_map != crate::NormalMap::Tangent) {
            return Err(Error::Unsupported(
                "parallax needs a static mesh with a tangent-space normal map".into(),
            ));
        }
        let frag = match (nm, parallax) {
            (Some(_), Some(p)) => n::shade_parallax_frag(p.depth),
            (Some(nm), None) if extra => n::shade_extra_frag(nm, color, uv1),
            (Some(nm), None) if patch_extra => n::shade_extra_frag(nm, true, true),
            (Some(nm), None) => n::shade_frag(nm),
            (None, _) => n::WIRE_FRAG.to_string(),
        };
        stages.push((vk::ShaderStageFlags::FRAGMENT, self.module(&frag)?));

        let spec = SpecData {
            albedo: (key.albedo_texture && !wire) as u32,
            specular: (key.specular && !wire) as u32,
            adaptive: key.tessellation.is_some_and(|t| t.adaptive) as u32,
            displace: key.tessellation.is_some_and(|t| t.displace) as u32,
            parallax_method: parallax.map(|p| p.method.index()).unwrap_or(0),
            parallax_shadows: parallax.is_some_and(|p| p.shadows) as u32,
            debug_uv: parallax.is_some_and(|p| p.debug_uv) as u32,
            parallax_lod: parallax.is_some_and(|p| p.precomputed_lod) as u32,
            emissive: (key.emissive_texture && !wire) as u32,
            double_sided: (key.double_sided && !wire) as u32,
            alpha_mode: if wire { 0 } else { key.alpha.index() },
            pbr: (key.pbr && !wire) as u32,
            metal_rough: (key.metal_rough_texture && !wire) as u32,
            occlusion: (key.occlusion_texture && !wire) as u32,
            texture_transform: (key.uv_transform && !wire) as u32,
            alpha_to_coverage: a2c as u32,
        };
        let values = spec.values();
        let entries: Vec<vk::SpecializationMapEntry> = SPEC_IDS
            .iter()
            .enumerate()
            .map(|(i, &constant_id)| vk::SpecializationMapEntry {
                constant_id,
                offset: 4 * i as u32,
                size: 4,
            })
            .collect();
        let spec_bytes: Vec<u8> = values.iter().flat_map(|v| v.to_ne_bytes()).collect();
        let spec_info = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(&spec_bytes);
        let stage_infos: Vec<vk::PipelineShaderStageCreateInfo> = stages
            .iter()
            .map(|&(stage, module)| {
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(stage)
                    .module(module)
                    .name(entry)
                    .specialization_info(&spec_info)
            })
            .collect();

        // Exactly the attributes the vertex stage reads.
        let vert_name = match (key.tessellation, nm) {
            (Some(_), _) => n::patch_vert(nm, patch_extra),
            (None, _) if parallax.is_some() => n::MESH_PARALLAX_VERT.to_string(),
            (None, Some(m)) if extra => n::mesh_extra_vert(m, color, uv1),
            (None, _) => n::mesh_vert(nm),
        };
        let read = spirv_input_locations(&self.words(&vert_name)?);
        let attributes: Vec<vk::VertexInputAttributeDescription> = ATTRIBUTES
            .iter()
            .filter(|(loc, _, _)| read.contains(loc))
            .map(|&(location, format, offset)| vk::VertexInputAttributeDescription {
                location,
                binding: 0,
                format,
                offset,
            })
            .chain(
                read.contains(&COLOR_LOCATION)
                    .then_some(vk::VertexInputAttributeDescription {
                        location: COLOR_LOCATION,
                        binding: 1,
                        format: vk::Format::R32G32B32A32_SFLOAT,
                        offset: 0,
                    }),
            )
            .chain(
                read.contains(&UV1_LOCATION)
                    .then_some(vk::VertexInputAttributeDescription {
                        location: UV1_LOCATION,
                        binding: 2,
                        format: vk::Format::R32G32_SFLOAT,
                        offset: 0,
                    }),
            )
            .collect();
        let mut bindings = vec![vk::VertexInputBindingDescription {
            binding: 0,
            stride: VERTEX_STRIDE,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        // Stride 0 repeats one element for every vertex: the constant colour or UV a
        // tessellated mesh without that stream reads.
        if read.contains(&COLOR_LOCATION) {
            bindings.push(vk::VertexInputBindingDescription {
                binding: 1,
                stride: if key.vertex_color { COLOR_STRIDE } else { 0 },
                input_rate: vk::VertexInputRate::VERTEX,
            });
        }
        if read.contains(&UV1_LOCATION) {
            bindings.push(vk::VertexInputBindingDescription {
                binding: 2,
                stride: if key.uv1 { UV1_STRIDE } else { 0 },
                input_rate: vk::VertexInputRate::VERTEX,
            });
        }
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let topology = if key.tessellation.is_some() {
            vk::PrimitiveTopology::PATCH_LIST
        } else {
            vk::PrimitiveTopology::TRIANGLE_LIST
        };
        let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(topology);
        let mut domain_origin = vk::PipelineTessellationDomainOriginStateCreateInfo::default()
            .domain_origin(vk::TessellationDomainOrigin::LOWER_LEFT);
        let tessellation = vk::PipelineTessellationStateCreateInfo::default()
            .patch_control_points(key.tessellation.map(|t| t.domain.control_points()).unwrap_or(0))
            .push_next(&mut domain_origin);
        let viewport_state = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let overlay = key.pass == Pass::WireOverlay;
        let blending = key.alpha == crate::Alpha::Blend && !wire;
        // Depth bias that moves a fragment toward the eye: down for LESS, up for reversed-Z.
        let toward_eye = if map_reversed(key.target.depth_compare) {
            1.0
        } else {
            -1.0
        };
        let rasterization = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(if wire {
                vk::PolygonMode::LINE
            } else {
                vk::PolygonMode::FILL
            })
            .cull_mode(if key.double_sided {
                vk::CullModeFlags::NONE
            } else {
                vk::CullModeFlags::BACK
            })
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0)
            // Pull overlay lines toward the eye so they win the depth test against their own surface.
            .depth_bias_enable(overlay)
            .depth_bias_constant_factor(if overlay { toward_eye } else { 0.0 })
            .depth_bias_slope_factor(if overlay { toward_eye } else { 0.0 });
        let t = &key.target;
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(t.samples)
            .alpha_to_coverage_enable(a2c);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(true)
            // Blended surfaces test depth against the opaque ones but write none (glTF BLEND).
            .depth_write_enable(!overlay && !blending)
            .depth_compare_op(if overlay {
                map_or_equal(t.depth_compare)
            } else {
                t.depth_compare
            });
        // Alpha-to-coverage's alpha only chooses samples: the covered ones keep the target's
        // alpha (opaque), as a discard would.
        let write_mask = if a2c {
            vk::ColorComponentFlags::R | vk::ColorComponentFlags::G | vk::ColorComponentFlags::B
        } else {
            vk::ColorComponentFlags::RGBA
        };
        let blend_attachments = [vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(write_mask)
            .blend_enable(blending)
            .src_color_blend_factor(vk::BlendFactor::SRC_ALPHA)
            .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
            .color_blend_op(vk::BlendOp::ADD)
            .src_alpha_blend_factor(vk::BlendFactor::ONE)
            .dst_alpha_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
            .alpha_blend_op(vk::BlendOp::ADD)];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let color_formats = [t.color_format];
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&color_formats)
            .depth_attachment_format(t.depth_format)
            .stencil_attachment_format(map_stencil_format(t.depth_format));
        let mut info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stage_infos)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&input_assembly)
            .viewport_state(&viewport_state)
            .rasterization_state(&rasterization)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(self.layouts.pipeline)
            .push_next(&mut rendering);
        if key.tessellation.is_some() {
            info = info.tessellation_state(&tessellation);
        }
        // SAFETY: every pointer in `info` refers to locals alive for this call; modules and layout are live.
        let pipelines = unsafe {
            self.ctx
                .device()
                .create_graphics_pipelines(self.pipeline_cache, &[info], None)
        }
        .map_err(|(_, result)| tessera_vk::Error::Vk {
            call: "vkCreateGraphicsPipelines",
            result,
        })?;
        let p = pipelines[0];
        self.ctx.note_objects(1);
        self.ctx.set_name(p, &format!("tessera.pipeline.{}", key.label()));
        Ok(p)
    }
}

impl Drop for Pipelines {
    fn drop(&mut self) {
        let d = self.ctx.device();
        for (_, p) in self.cache.drain() {
            // SAFETY: the owner waits for the device to go idle before dropping pipelines.
            unsafe { d.destroy_pipeline(p, None) };
        }
        for (_, m) in self.modules.drain() {
            // SAFETY: modules are only referenced during pipeline creation.
            unsafe { d.destroy_shader_module(m, None) };
        }
        if self.pipeline_cache != vk::PipelineCache::null() {
            // SAFETY: no pipeline creation is in progress (we hold `&mut self`).
            unsafe { d.destroy_pipeline_cache(self.pipeline_cache, None) };
        }
    }
}

/// The compare op that also passes equal depths (for overlays drawn over their own surface).
pub fn map_or_equal(op: vk::CompareOp) -> vk::CompareOp {
    match op {
        vk::CompareOp::LESS => vk::CompareOp::LESS_OR_EQUAL,
        vk::CompareOp::GREATER => vk::CompareOp::GREATER_OR_EQUAL,
        other => other,
    }
}

/// Whether nearer fragments have greater depth (reversed-Z).
pub fn map_reversed(op: vk::CompareOp) -> bool {
    matches!(op, vk::CompareOp::GREATER | vk::CompareOp::GREATER_OR_EQUAL)
}

/// The stencil attachment format that goes with a depth format (`UNDEFINED` if it has no stencil).
pub fn map_stencil_format(depth: vk::Format) -> vk::Format {
    match depth {
        vk::Format::D32_SFLOAT_S8_UINT
        | vk::Format::D24_UNORM_S8_UINT
        | vk::Format::D16_UNORM_S8_UINT
        | vk::Format::S8_UINT => depth,
        _ => vk::Format::UNDEFINED,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_conversions() {
        assert_eq!(map_or_equal(vk::CompareOp::LESS), vk::CompareOp::LESS_OR_EQUAL);
        assert_eq!(map_or_equal(vk::CompareOp::GREATER), vk::CompareOp::GREATER_OR_EQUAL);
        assert!(map_reversed(vk::CompareOp::GREATER));
        assert!(!map_reversed(vk::CompareOp::LESS));
        assert_eq!(
            map_stencil_format(vk::Format::D32_SFLOAT_S8_UINT),
            vk::Format::D32_SFLOAT_S8_UINT
        );
        assert_eq!(map_stencil_format(vk::Format::D32_SFLOAT), vk::Format::UNDEFINED);
    }
}
