//! The compute pipelines of the subdivision passes: one descriptor-set layout that every pass
//! shares, and the split, merge, reduce and batch pipelines specialised for one tree depth.

use std::sync::Arc;

use tessera_vk::{vk, Context};

use crate::{Error, Result};

/// The shader variants the passes need, by their names in the root crate's table.
pub const SHADER_NAMES: [&str; 4] = ["cbt_split.comp", "cbt_merge.comp", "cbt_reduce.comp", "cbt_args.comp"];

/// Bindings of set 0 (`shaders/cbt.glsl`, `cbt_rule.glsl`, `cbt_args.comp`).
pub(crate) const BIND_BITS: u32 = 0;
pub(crate) const BIND_SUMS: u32 = 1;
pub(crate) const BIND_FOUND: u32 = 2;
pub(crate) const BIND_ARGS: u32 = 3;
pub(crate) const BIND_HEIGHT: u32 = 4;
pub(crate) const BIND_RULE: u32 = 5;

/// The four pipelines and their layouts. Destroyed on drop.
pub(crate) struct Passes {
    ctx: Arc<Context>,
    pub set_layout: vk::DescriptorSetLayout,
    pub layout: vk::PipelineLayout,
    pub split: vk::Pipeline,
    pub merge: vk::Pipeline,
    pub reduce: vk::Pipeline,
    pub args: vk::Pipeline,
    /// Invocations per workgroup of the split and merge passes (`GROUP` in `shaders/cbt.glsl`).
    pub group: u32,
}

/// The split and merge passes' workgroup size on a device: 1 on a CPU device, whose driver
/// (lavapipe, Mesa 22.3) loses some of the atomic updates that lanes of one workgroup make to
/// one 32-bit word at once (seen as leaves that asked to split and did not; with one lane per
/// workgroup every update holds); 64 elsewhere.
pub fn map_group_size(is_cpu: bool) -> u32 {
    if is_cpu {
        1
    } else {
        64
    }
}

fn set_layout_bindings() -> [vk::DescriptorSetLayoutBinding<'static>; 6] {
    let b = |binding: u32, ty: vk::DescriptorType| {
        vk::DescriptorSetLayoutBinding::default()
            .binding(binding)
            .descriptor_type(ty)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
    };
    [
        b(BIND_BITS, vk::DescriptorType::STORAGE_BUFFER),
        b(BIND_SUMS, vk::DescriptorType::STORAGE_BUFFER),
        b(BIND_FOUND, vk::DescriptorType::STORAGE_BUFFER),
        b(BIND_ARGS, vk::DescriptorType::STORAGE_BUFFER),
        b(BIND_HEIGHT, vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
        b(BIND_RULE, vk::DescriptorType::UNIFORM_BUFFER),
    ]
}

impl Passes {
    /// Builds the layouts and the four pipelines for trees of `depth`.
    pub fn new(ctx: &Arc<Context>, table: &[(&str, &[u8])], depth: u32) -> Result<Passes> {
        let d = ctx.device();
        let bindings = set_layout_bindings();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        // SAFETY: valid create info on a live device.
        let set_layout =
            unsafe { d.create_descriptor_set_layout(&info, None) }.map_err(vk_err("vkCreateDescriptorSetLayout"))?;
        let mut passes = Passes {
            ctx: ctx.clone(),
            set_layout,
            layout: vk::PipelineLayout::null(),
            split: vk::Pipeline::null(),
            merge: vk::Pipeline::null(),
            reduce: vk::Pipeline::null(),
            args: vk::Pipeline::null(),
            group: map_group_size(ctx.caps().is_cpu()),
        };
        let push = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .offset(0)
            .size(4)];
        let sets = [set_layout];
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&sets)
            .push_constant_ranges(&push);
        // SAFETY: the set layout was just created on this device.
        passes.layout = unsafe { d.create_pipeline_layout(&info, None) }.map_err(vk_err("vkCreatePipelineLayout"))?;
        ctx.set_name(passes.layout, "tessera.subdivide.layout");
        let [split, merge, reduce, args] = SHADER_NAMES;
        passes.split = passes.pipeline(table, split, depth)?;
        passes.merge = passes.pipeline(table, merge, depth)?;
        passes.reduce = passes.pipeline(table, reduce, depth)?;
        passes.args = passes.pipeline(table, args, depth)?;
        ctx.note_objects(6);
        Ok(passes)
    }

    /// One compute pipeline, `DEPTH` (constant 0) set to `depth` and `GROUP` (constant 1) to
    /// the split and merge passes' workgroup size.
    fn pipeline(&self, table: &[(&str, &[u8])], name: &str, depth: u32) -> Result<vk::Pipeline> {
        let d = self.ctx.device();
        let words = tessera_vk::spirv_words(table, name)?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: `words` is SPIR-V produced by glslang at build time.
        let module = unsafe { d.create_shader_module(&info, None) }.map_err(vk_err("vkCreateShaderModule"))?;
        let entries = [
            vk::SpecializationMapEntry::default().constant_id(0).offset(0).size(4),
            vk::SpecializationMapEntry::default().constant_id(1).offset(4).size(4),
        ];
        let mut data = [0u8; 8];
        data[..4].copy_from_slice(&depth.to_ne_bytes());
        data[4..].copy_from_slice(&self.group.to_ne_bytes());
        let spec = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main")
            .specialization_info(&spec);
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(self.layout)];
        // SAFETY: the module and layout are live; the cache is null.
        let made = unsafe { d.create_compute_pipelines(vk::PipelineCache::null(), &info, None) };
        // SAFETY: the module is no longer needed once the pipeline is built (or failed).
        unsafe { d.destroy_shader_module(module, None) };
        let pipeline = made.map_err(|(_, r)| vk_err("vkCreateComputePipelines")(r))?[0];
        self.ctx
            .set_name(pipeline, &format!("tessera.subdivide.{name}.d{depth}"));
        Ok(pipeline)
    }
}

fn vk_err(call: &'static str) -> impl Fn(vk::Result) -> Error {
    move |result| Error::Vk(tessera_vk::Error::Vk { call, result })
}

impl Drop for Passes {
    fn drop(&mut self) {
        let d = self.ctx.device();
        for p in [self.split, self.merge, self.reduce, self.args] {
            if p != vk::Pipeline::null() {
                // SAFETY: the owner guarantees no pending work uses the pipelines.
                unsafe { d.destroy_pipeline(p, None) };
            }
        }
        if self.layout != vk::PipelineLayout::null() {
            // SAFETY: as above; nothing built from the layout is still used.
            unsafe { d.destroy_pipeline_layout(self.layout, None) };
        }
        // SAFETY: as above.
        unsafe { d.destroy_descriptor_set_layout(self.set_layout, None) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_devices_run_one_lane_a_workgroup() {
        assert_eq!(map_group_size(true), 1);
        assert_eq!(map_group_size(false), 64);
        // The shaders' table names what the passes look up.
        assert!(SHADER_NAMES
            .iter()
            .all(|n| n.starts_with("cbt_") && n.ends_with(".comp")));
    }
}
