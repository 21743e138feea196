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

/// Bytes a vertex occupies: position (12), normal (12), uv (8), tangent (16).
pub const VERTEX_STRIDE: u32 = 48;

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
    pub fn patch_vert(nm: Option<NormalMap>) -> String {
        format!("patch.{}.vert", tan(nm))
    }
    pub fn patch_tesc(d: Domain, nm: Option<NormalMap>) -> String {
        format!("patch.{}.{}.tesc", d.name(), tan(nm))
    }
    pub fn patch_tese(d: Domain, s: Spacing, nm: Option<NormalMap>) -> String {
        format!("patch.{}.{}.{}.tese", d.name(), s.name(), variant(nm))
    }
    pub fn shade_frag(nm: NormalMap) -> String {
        format!("shade.nm{}.frag", nm.index())
    }
    pub const WIRE_FRAG: &str = "wire.frag";
}

/// Set and pipeline layouts shared by every pipeline.
///
/// * set 0 (per frame): 0 = `FrameBlock` uniform, 1 = `ObjectBlock` storage array.
/// * set 1 (per material): 0 = `MaterialBlock` uniform, 1 = albedo, 2 = normal map, 3 = height map.
/// * push constant: the object's index into `ObjectBlock` (4 bytes).
pub struct Layouts {
    ctx: Arc<Context>,
    pub frame: vk::DescriptorSetLayout,
    pub material: vk::DescriptorSetLayout,
    pub pipeline: vk::PipelineLayout,
}

impl Layouts {
    pub fn new(ctx: &Arc<Context>) -> Result<Self> {
        let device = ctx.device();
        let geometry = vk::ShaderStageFlags::VERTEX
            | vk::ShaderStageFlags::TESSELLATION_CONTROL
            | vk::ShaderStageFlags::TESSELLATION_EVALUATION;
        let all = geometry | vk::ShaderStageFlags::FRAGMENT;
        let frame_bindings = [
            vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .descriptor_count(1)
                .stage_flags(all),
            vk::DescriptorSetLayoutBinding::default()
                .binding(1)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(all),
        ];
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&frame_bindings);
        // SAFETY: valid create info on a live device.
        let frame =
            unsafe { device.create_descriptor_set_layout(&info, None) }.map_err(|result| tessera_vk::Error::Vk {
                call: "vkCreateDescriptorSetLayout",
                result,
            })?;
        ctx.set_name(frame, "tessera.layout.frame");
        let sampled = |b: u32| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT | vk::ShaderStageFlags::TESSELLATION_EVALUATION)
        };
        let material_bindings = [
            vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT),
            sampled(1),
            sampled(2),
            sampled(3),
        ];
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&material_bindings);
        // SAFETY: valid create info on a live device.
        let material = match unsafe { device.create_descriptor_set_layout(&info, None) } {
            Ok(l) => l,
            Err(result) => {
                // SAFETY: `frame` is unused.
                unsafe { device.destroy_descriptor_set_layout(frame, None) };
                return Err(tessera_vk::Error::Vk {
                    call: "vkCreateDescriptorSetLayout",
                    result,
                }
                .into());
            }
        };
        ctx.set_name(material, "tessera.layout.material");
        let sets = [frame, material];
        let push = [vk::PushConstantRange::default().stage_flags(geometry).offset(0).size(4)];
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&sets)
            .push_constant_ranges(&push);
        // SAFETY: valid create info referencing live set layouts.
        let pipeline = match unsafe { device.create_pipeline_layout(&info, None) } {
            Ok(l) => l,
            Err(result) => {
                // SAFETY: the set layouts are unused.
                unsafe { device.destroy_descriptor_set_layout(material, None) };
                // SAFETY: as above.
                unsafe { device.destroy_descriptor_set_layout(frame, None) };
                return Err(tessera_vk::Error::Vk {
                    call: "vkCreatePipelineLayout",
                    result,
                }
                .into());
            }
        };
        ctx.set_name(pipeline, "tessera.layout.pipeline");
        Ok(Layouts {
            ctx: ctx.clone(),
            frame,
            material,
            pipeline,
        })
    }

    /// Writes set 0: the frame uniforms and the object array.
    pub fn write_frame_set(&self, set: vk::DescriptorSet, frame: vk::Buffer, objects: vk::Buffer) {
        let fb = [vk::DescriptorBufferInfo::default().buffer(frame).range(vk::WHOLE_SIZE)];
        let ob = [vk::DescriptorBufferInfo::default()
            .buffer(objects)
            .range(vk::WHOLE_SIZE)];
        let writes = [
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .buffer_info(&fb),
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(1)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&ob),
        ];
        // SAFETY: the set and buffers are live and not in use by pending work.
        unsafe { self.ctx.device().update_descriptor_sets(&writes, &[]) };
    }

    /// Writes set 1. Every texture slot must be given (unused ones get the caller's 1×1 dummy,
    /// so no set ever holds an unwritten descriptor).
    pub fn write_material_set(
        &self,
        set: vk::DescriptorSet,
        uniforms: vk::Buffer,
        textures: [(vk::ImageView, vk::Sampler); 3],
    ) {
        let ub = [vk::DescriptorBufferInfo::default()
            .buffer(uniforms)
            .range(vk::WHOLE_SIZE)];
        let infos: Vec<[vk::DescriptorImageInfo; 1]> = textures
            .iter()
            .map(|&(view, sampler)| {
                [vk::DescriptorImageInfo::default()
                    .image_view(view)
                    .sampler(sampler)
                    .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)]
            })
            .collect();
        let mut writes = vec![vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(0)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .buffer_info(&ub)];
        for (i, info) in infos.iter().enumerate() {
            writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(1 + i as u32)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(info),
            );
        }
        // SAFETY: the set, buffer, views and samplers are live and not in use by pending work.
        unsafe { self.ctx.device().update_descriptor_sets(&writes, &[]) };
    }
}

impl Drop for Layouts {
    fn drop(&mut self) {
        let d = self.ctx.device();
        // SAFETY: the owner guarantees no pipeline using these layouts is in flight.
        unsafe { d.destroy_pipeline_layout(self.pipeline, None) };
        // SAFETY: as above.
        unsafe { d.destroy_descriptor_set_layout(self.material, None) };
        // SAFETY: as above.
        unsafe { d.destroy_descriptor_set_layout(self.frame, None) };
    }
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
}

/// Builds and owns pipelines; each key is built once.
pub struct Pipelines {
    ctx: Arc<Context>,
    layouts: Layouts,
    library: &'static [(&'static str, &'static [u8])],
    modules: HashMap<String, vk::ShaderModule>,
    cache: HashMap<PipelineKey, vk::Pipeline>,
    built: Vec<String>,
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
        })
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
        let entry: &CStr = c"main";
        let mut stages: Vec<(vk::ShaderStageFlags, vk::ShaderModule)> = Vec::new();
        if let Some(t) = key.tessellation {
            let cps = t.domain.control_points();
            let max = self.ctx.caps().max_tessellation_patch_size;
            if cps > max {
                return Err(Error::PatchTooLarge { needed: cps, max });
            }
            stages.push((vk::ShaderStageFlags::VERTEX, self.module(&n::patch_vert(nm))?));
            stages.push((
                vk::ShaderStageFlags::TESSELLATION_CONTROL,
                self.module(&n::patch_tesc(t.domain, nm))?,
            ));
            stages.push((
                vk::ShaderStageFlags::TESSELLATION_EVALUATION,
                self.module(&n::patch_tese(t.domain, t.spacing, nm))?,
            ));
        } else {
            stages.push((vk::ShaderStageFlags::VERTEX, self.module(&n::mesh_vert(nm))?));
        }
        let frag = match nm {
            Some(nm) => n::shade_frag(nm),
            None => n::WIRE_FRAG.to_string(),
        };
        stages.push((vk::ShaderStageFlags::FRAGMENT, self.module(&frag)?));

        let spec = SpecData {
            albedo: (key.albedo_texture && !wire) as u32,
            specular: (key.specular && !wire) as u32,
            adaptive: key.tessellation.is_some_and(|t| t.adaptive) as u32,
            displace: key.tessellation.is_some_and(|t| t.displace) as u32,
        };
        let entries = [
            vk::SpecializationMapEntry {
                constant_id: 0,
                offset: 0,
                size: 4,
            },
            vk::SpecializationMapEntry {
                constant_id: 1,
                offset: 4,
                size: 4,
            },
            vk::SpecializationMapEntry {
                constant_id: 2,
                offset: 8,
                size: 4,
            },
            vk::SpecializationMapEntry {
                constant_id: 4,
                offset: 12,
                size: 4,
            },
        ];
        let spec_bytes: [u8; 16] = {
            let mut b = [0u8; 16];
            for (i, v) in [spec.albedo, spec.specular, spec.adaptive, spec.displace]
                .iter()
                .enumerate()
            {
                b[i * 4..i * 4 + 4].copy_from_slice(&v.to_ne_bytes());
            }
            b
        };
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
        let vert_name = match key.tessellation {
            Some(_) => n::patch_vert(nm),
            None => n::mesh_vert(nm),
        };
        let all_attributes = [
            (0, vk::Format::R32G32B32_SFLOAT, 0),
            (1, vk::Format::R32G32B32_SFLOAT, 12),
            (2, vk::Format::R32G32_SFLOAT, 24),
            (3, vk::Format::R32G32B32A32_SFLOAT, 32),
        ];
        let read = spirv_input_locations(&self.words(&vert_name)?);
        let attributes: Vec<vk::VertexInputAttributeDescription> = all_attributes
            .iter()
            .filter(|(loc, _, _)| read.contains(loc))
            .map(|&(location, format, offset)| vk::VertexInputAttributeDescription {
                location,
                binding: 0,
                format,
                offset,
            })
            .collect();
        let bindings = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: VERTEX_STRIDE,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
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
            .depth_bias_constant_factor(if overlay { -1.0 } else { 0.0 })
            .depth_bias_slope_factor(if overlay { -1.0 } else { 0.0 });
        let multisample =
            vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(true)
            .depth_write_enable(!overlay)
            .depth_compare_op(if overlay {
                vk::CompareOp::LESS_OR_EQUAL
            } else {
                vk::CompareOp::LESS
            });
        let blend_attachments =
            [vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let color_formats = [key.color_format];
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&color_formats)
            .depth_attachment_format(key.depth_format);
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
                .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
        }
        .map_err(|(_, result)| tessera_vk::Error::Vk {
            call: "vkCreateGraphicsPipelines",
            result,
        })?;
        let p = pipelines[0];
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
    }
}
