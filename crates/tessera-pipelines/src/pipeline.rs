//! Descriptor layouts, shader modules and graphics pipelines, built once per [`PipelineKey`].
//!
//! Rendering is dynamic (no render passes). The viewport has a **negative height**, which is
//! the one place Tessera flips Y: projection matrices stay right-handed and y-up (glam's
//! `perspective_rh`, depth 0..1), and front faces stay counter-clockwise, as in glTF. The
//! tessellation domain origin is lower-left for the same reason, so the domain stage's `ccw`
//! means what it means in OpenGL.

use std::collections::HashMap;
use std::ffi::CStr;
use std::sync::Arc;

use tessera_vk::{vk, Context};

use crate::describe::{describe, spirv_input_locations, vertex_input, SPEC_IDS};
use crate::effects::PipelineKey;
use crate::error::{Error, Result};
use crate::layouts::Layouts;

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

    fn module(&mut self, name: &str) -> Result<vk::ShaderModule> {
        if let Some(&m) = self.modules.get(name) {
            return Ok(m);
        }
        let words = tessera_vk::spirv_words(self.library, name)?;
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

    /// Creates the pipeline [`describe`] gives for `key`: one `VkGraphicsPipelineCreateInfo`
    /// chain whose builders borrow each other's locals, so the borrowing states share this scope
    /// and the rest are `map_*` functions. It decides nothing: every value comes from the
    /// [`PipelineDesc`](crate::PipelineDesc).
    fn build(&mut self, key: &PipelineKey) -> Result<vk::Pipeline> {
        let d = describe(key)?;
        let max = self.ctx.caps().max_tessellation_patch_size;
        if d.patch_control_points > max {
            return Err(Error::PatchTooLarge {
                needed: d.patch_control_points,
                max,
            });
        }
        let mut modules = Vec::with_capacity(d.stages.len());
        for (stage, name) in &d.stages {
            modules.push((*stage, self.module(name)?));
        }
        let read = spirv_input_locations(&tessera_vk::spirv_words(self.library, d.vertex_shader())?);
        let (bindings, attributes) = vertex_input(key, &read);
        let entries = map_spec_entries();
        let spec_bytes: Vec<u8> = d.spec.values().iter().flat_map(|v| v.to_ne_bytes()).collect();
        let spec_info = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(&spec_bytes);
        let entry: &CStr = c"main";
        let stage_infos: Vec<vk::PipelineShaderStageCreateInfo> = modules
            .iter()
            .map(|&(stage, module)| {
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(stage)
                    .module(module)
                    .name(entry)
                    .specialization_info(&spec_info)
            })
            .collect();
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
        let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(d.topology());
        let mut domain_origin = vk::PipelineTessellationDomainOriginStateCreateInfo::default()
            .domain_origin(vk::TessellationDomainOrigin::LOWER_LEFT);
        let tessellation = vk::PipelineTessellationStateCreateInfo::default()
            .patch_control_points(d.patch_control_points)
            .push_next(&mut domain_origin);
        let viewport_state = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let rasterization = map_rasterization(&d);
        let multisample = vk::PipelineMultisampleStateCreateInfo::default()
            .rasterization_samples(d.samples)
            .alpha_to_coverage_enable(d.alpha_to_coverage);
        let depth = map_depth(&d);
        let blend_attachments = [map_blend_attachment(&d)];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let color_formats = [d.color_format];
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&color_formats)
            .depth_attachment_format(d.depth_format)
            .stencil_attachment_format(d.stencil_format);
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
        if d.patch_control_points > 0 {
            info = info.tessellation_state(&tessellation);
        }
        self.create(&info, key)
    }

    /// `vkCreateGraphicsPipelines` for one pipeline, named after its key.
    fn create(&self, info: &vk::GraphicsPipelineCreateInfo<'_>, key: &PipelineKey) -> Result<vk::Pipeline> {
        // SAFETY: every pointer in `info` refers to the caller's locals, alive for this call;
        // its modules and layout are live.
        let pipelines = unsafe {
            self.ctx
                .device()
                .create_graphics_pipelines(self.pipeline_cache, std::slice::from_ref(info), None)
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

/// One map entry per specialization constant, 4 bytes each, in [`SPEC_IDS`] order.
fn map_spec_entries() -> Vec<vk::SpecializationMapEntry> {
    SPEC_IDS
        .iter()
        .enumerate()
        .map(|(i, &constant_id)| vk::SpecializationMapEntry {
            constant_id,
            offset: 4 * i as u32,
            size: 4,
        })
        .collect()
}

/// The rasterisation state of `d`: its fill, culling and depth bias, counter-clockwise front faces.
fn map_rasterization(d: &crate::PipelineDesc) -> vk::PipelineRasterizationStateCreateInfo<'static> {
    vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(d.polygon_mode)
        .cull_mode(d.cull_mode)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0)
        .depth_bias_enable(d.depth_bias != 0.0)
        .depth_bias_constant_factor(d.depth_bias)
        .depth_bias_slope_factor(d.depth_bias)
}

/// The depth state of `d`: always tested, written and compared as it says.
fn map_depth(d: &crate::PipelineDesc) -> vk::PipelineDepthStencilStateCreateInfo<'static> {
    vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(true)
        .depth_write_enable(d.depth_write)
        .depth_compare_op(d.depth_compare)
}

/// The colour attachment's blend state: "over" (straight alpha) where `d` blends.
fn map_blend_attachment(d: &crate::PipelineDesc) -> vk::PipelineColorBlendAttachmentState {
    vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(d.color_write_mask)
        .blend_enable(d.blend)
        .src_color_blend_factor(vk::BlendFactor::SRC_ALPHA)
        .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
        .color_blend_op(vk::BlendOp::ADD)
        .src_alpha_blend_factor(vk::BlendFactor::ONE)
        .dst_alpha_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
        .alpha_blend_op(vk::BlendOp::ADD)
}
