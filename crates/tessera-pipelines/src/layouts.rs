//! The descriptor-set and pipeline layouts every Tessera pipeline shares, and writing their sets.

use std::sync::Arc;

use tessera_vk::{vk, Context};

use crate::error::Result;

/// Texture slots in set 1: albedo, normal, height, emissive, metallic-roughness, occlusion
/// (bindings 1..=6).
pub const MATERIAL_TEXTURES: usize = 6;

/// Bytes of push constants every pipeline takes: `object_index`, `patch_base` (two `u32`).
pub const PUSH_CONSTANT_BYTES: u32 = 8;

/// Set and pipeline layouts shared by every pipeline.
///
/// * set 0 (per frame): 0 = `FrameBlock` uniform, 1 = `ObjectBlock` storage array, 2 =
///   `PatchBlock` storage array (the dominant-edge records of displaced patches, read by the
///   evaluation stage only; see `tessera_mesh::watertight`).
/// * set 1 (per material): 0 = `MaterialBlock` uniform, 1 = albedo, 2 = normal map, 3 = height
///   map, 4 = emissive map, 5 = metallic-roughness map, 6 = occlusion map.
/// * push constant (8 bytes): the object's index into `ObjectBlock`, and the index in
///   `PatchBlock` of the draw's first patch ([`PUSH_CONSTANT_BYTES`]).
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
            vk::DescriptorSetLayoutBinding::default()
                .binding(2)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::TESSELLATION_EVALUATION),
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
            sampled(4),
            sampled(5),
            sampled(6),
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
        let push = [vk::PushConstantRange::default()
            .stage_flags(geometry)
            .offset(0)
            .size(PUSH_CONSTANT_BYTES)];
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

    /// Writes set 0: the frame uniforms, the object array and the patch records (a buffer of
    /// at least one record, [`crate::gpu::PATCH_RECORD_BYTES`], where nothing displaces).
    pub fn write_frame_set(&self, set: vk::DescriptorSet, frame: vk::Buffer, objects: vk::Buffer, patches: vk::Buffer) {
        let fb = [vk::DescriptorBufferInfo::default().buffer(frame).range(vk::WHOLE_SIZE)];
        let ob = [vk::DescriptorBufferInfo::default()
            .buffer(objects)
            .range(vk::WHOLE_SIZE)];
        let pb = [vk::DescriptorBufferInfo::default()
            .buffer(patches)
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
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(2)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&pb),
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
        textures: [(vk::ImageView, vk::Sampler); MATERIAL_TEXTURES],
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
