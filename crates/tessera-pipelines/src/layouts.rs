//! The descriptor-set and pipeline layouts every Tessera pipeline shares, and writing their sets.

use std::sync::Arc;

use tessera_vk::{vk, Context};

use crate::error::Result;

/// Texture slots in set 1: albedo, normal, height, emissive, metallic-roughness, occlusion,
/// then the glTF extensions' clearcoat, clearcoat roughness, clearcoat normal, specular and
/// specular colour (bindings 1..=11; [`TextureSlot`] names them).
pub const MATERIAL_TEXTURES: usize = 11;

/// A texture slot of set 1, in binding order: binding = slot + 1.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TextureSlot {
    Albedo = 0,
    Normal = 1,
    Height = 2,
    Emissive = 3,
    MetallicRoughness = 4,
    Occlusion = 5,
    /// `KHR_materials_clearcoat`: R = strength.
    Clearcoat = 6,
    /// G = the coat's roughness.
    ClearcoatRoughness = 7,
    /// The coat's own tangent-space normal map.
    ClearcoatNormal = 8,
    /// `KHR_materials_specular`: A = specular weight.
    Specular = 9,
    /// RGB (sRGB) = the dielectric F0's tint.
    SpecularColor = 10,
}

/// The push constants every pipeline takes (`PushBlock` in the shaders).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct PushConstants {
    /// The object's index into `ObjectBlock`.
    pub object_index: u32,
    /// The draw's mesh's first vertex record in `VertexRecordBlock`.
    pub patch_base: u32,
}

/// Bytes of [`PushConstants`]: the layout's range and what a draw pushes come from one struct.
pub const PUSH_CONSTANT_BYTES: u32 = std::mem::size_of::<PushConstants>() as u32;

/// One binding of a set layout, as plain data: the layouts and the descriptor pools that hold
/// their sets are both made from these tables, so a pool can never be sized for fewer
/// descriptors than a set needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BindingDesc {
    pub binding: u32,
    pub ty: vk::DescriptorType,
    pub count: u32,
    pub stages: vk::ShaderStageFlags,
}

const GEOMETRY: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw()
        | vk::ShaderStageFlags::TESSELLATION_CONTROL.as_raw()
        | vk::ShaderStageFlags::TESSELLATION_EVALUATION.as_raw(),
);
const ALL: vk::ShaderStageFlags =
    vk::ShaderStageFlags::from_raw(GEOMETRY.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw());
const SAMPLED: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::FRAGMENT.as_raw()
        | vk::ShaderStageFlags::TESSELLATION_EVALUATION.as_raw()
        | vk::ShaderStageFlags::VERTEX.as_raw(),
);

const fn texture(binding: u32) -> BindingDesc {
    BindingDesc {
        binding,
        ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        count: 1,
        stages: SAMPLED,
    }
}

/// Set 0 (per frame): see [`Layouts`].
pub const FRAME_SET: [BindingDesc; 4] = [
    BindingDesc {
        binding: 0,
        ty: vk::DescriptorType::UNIFORM_BUFFER,
        count: 1,
        stages: ALL,
    },
    BindingDesc {
        binding: 1,
        ty: vk::DescriptorType::STORAGE_BUFFER,
        count: 1,
        stages: ALL,
    },
    BindingDesc {
        binding: 2,
        ty: vk::DescriptorType::STORAGE_BUFFER,
        count: 1,
        stages: vk::ShaderStageFlags::TESSELLATION_EVALUATION,
    },
    BindingDesc {
        binding: 3,
        ty: vk::DescriptorType::STORAGE_BUFFER,
        count: 1,
        stages: vk::ShaderStageFlags::TESSELLATION_EVALUATION,
    },
];

/// Set 1 (per material): the uniform block, then [`MATERIAL_TEXTURES`] textures.
pub const MATERIAL_SET: [BindingDesc; 1 + MATERIAL_TEXTURES] = [
    BindingDesc {
        binding: 0,
        ty: vk::DescriptorType::UNIFORM_BUFFER,
        count: 1,
        stages: vk::ShaderStageFlags::FRAGMENT,
    },
    texture(1),
    texture(2),
    texture(3),
    texture(4),
    texture(5),
    texture(6),
    texture(7),
    texture(8),
    texture(9),
    texture(10),
    texture(11),
];

/// Set 3 of a shaded pipeline that reads an environment (`[render] environment`): its
/// uniforms (irradiance as nine SH coefficients, intensity, rotation), the GGX-prefiltered
/// cube and the split-sum table. Scenes without an environment never allocate or bind it.
pub const ENVIRONMENT_SET: [BindingDesc; 3] = [
    BindingDesc {
        binding: 0,
        ty: vk::DescriptorType::UNIFORM_BUFFER,
        count: 1,
        stages: vk::ShaderStageFlags::FRAGMENT,
    },
    BindingDesc {
        binding: 1,
        ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        count: 1,
        stages: vk::ShaderStageFlags::FRAGMENT,
    },
    BindingDesc {
        binding: 2,
        ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        count: 1,
        stages: vk::ShaderStageFlags::FRAGMENT,
    },
];

/// The Vulkan binding for a table row.
/// Set 2 of a subdivided object's draw (`shaders/cbt.vert`): the tree's live bits, its sums,
/// and the bits again where `cbt.glsl` decodes from (the draw reads the tree as it stands).
pub const SUBDIVISION_SET: [BindingDesc; 3] = [
    BindingDesc {
        binding: 0,
        ty: vk::DescriptorType::STORAGE_BUFFER,
        count: 1,
        stages: vk::ShaderStageFlags::VERTEX,
    },
    BindingDesc {
        binding: 1,
        ty: vk::DescriptorType::STORAGE_BUFFER,
        count: 1,
        stages: vk::ShaderStageFlags::VERTEX,
    },
    BindingDesc {
        binding: 2,
        ty: vk::DescriptorType::STORAGE_BUFFER,
        count: 1,
        stages: vk::ShaderStageFlags::VERTEX,
    },
];

pub fn map_binding(b: &BindingDesc) -> vk::DescriptorSetLayoutBinding<'static> {
    vk::DescriptorSetLayoutBinding::default()
        .binding(b.binding)
        .descriptor_type(b.ty)
        .descriptor_count(b.count)
        .stage_flags(b.stages)
}

/// Pool sizes for `sets`: (a set's table, how many of that set the pool must hold). One entry
/// per descriptor type, in first-seen order; types no set uses are left out.
pub fn pool_sizes(sets: &[(&[BindingDesc], u32)]) -> Vec<vk::DescriptorPoolSize> {
    let mut out: Vec<vk::DescriptorPoolSize> = Vec::new();
    for &(table, n) in sets {
        for b in table {
            let need = b.count * n;
            match out.iter_mut().find(|s| s.ty == b.ty) {
                Some(s) => s.descriptor_count += need,
                None => out.push(vk::DescriptorPoolSize {
                    ty: b.ty,
                    descriptor_count: need,
                }),
            }
        }
    }
    out.retain(|s| s.descriptor_count > 0);
    out
}

/// Set and pipeline layouts shared by every pipeline.
///
/// * set 0 (per frame): 0 = `FrameBlock` uniform, 1 = `ObjectBlock` storage array, 2 =
///   `VertexRecordBlock` and 3 = `SeamBlock` storage arrays (the dominant-edge data of
///   displaced meshes in compact form, read by the evaluation stage only; see
///   `tessera_mesh::watertight_gpu`).
/// * set 1 (per material): 0 = `MaterialBlock` uniform, 1 = albedo, 2 = normal map, 3 = height
///   map, 4 = emissive map, 5 = metallic-roughness map, 6 = occlusion map, 7 = clearcoat, 8 =
///   clearcoat roughness, 9 = clearcoat normal, 10 = specular, 11 = specular colour.
/// * set 2: a subdivided object's tree; set 3: the environment ([`ENVIRONMENT_SET`]).
/// * push constant (8 bytes): the object's index into `ObjectBlock`, and the index in
///   `VertexRecordBlock` of the draw's mesh's first vertex ([`PUSH_CONSTANT_BYTES`]).
pub struct Layouts {
    ctx: Arc<Context>,
    pub frame: vk::DescriptorSetLayout,
    pub material: vk::DescriptorSetLayout,
    /// Set 2: a subdivided object's tree, read by `shaders/cbt.vert`.
    pub subdivision: vk::DescriptorSetLayout,
    /// Set 3: the environment ([`ENVIRONMENT_SET`]).
    pub environment: vk::DescriptorSetLayout,
    pub pipeline: vk::PipelineLayout,
}

/// A set layout from `table`; on failure, destroys `made` (the layouts made before it).
fn set_layout(
    ctx: &Context,
    table: &[BindingDesc],
    name: &str,
    made: &[vk::DescriptorSetLayout],
) -> Result<vk::DescriptorSetLayout> {
    let device = ctx.device();
    let bindings: Vec<_> = table.iter().map(map_binding).collect();
    let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
    // SAFETY: valid create info on a live device.
    match unsafe { device.create_descriptor_set_layout(&info, None) } {
        Ok(l) => {
            ctx.set_name(l, name);
            Ok(l)
        }
        Err(result) => {
            for &l in made {
                // SAFETY: the layouts made so far are unused.
                unsafe { device.destroy_descriptor_set_layout(l, None) };
            }
            Err(tessera_vk::Error::Vk {
                call: "vkCreateDescriptorSetLayout",
                result,
            }
            .into())
        }
    }
}

impl Layouts {
    pub fn new(ctx: &Arc<Context>) -> Result<Self> {
        let device = ctx.device();
        let frame = set_layout(ctx, &FRAME_SET, "tessera.layout.frame", &[])?;
        let material = set_layout(ctx, &MATERIAL_SET, "tessera.layout.material", &[frame])?;
        let subdivision = set_layout(ctx, &SUBDIVISION_SET, "tessera.layout.subdivision", &[frame, material])?;
        let environment = set_layout(
            ctx,
            &ENVIRONMENT_SET,
            "tessera.layout.environment",
            &[frame, material, subdivision],
        )?;
        let sets = [frame, material, subdivision, environment];
        let push = [vk::PushConstantRange::default()
            .stage_flags(GEOMETRY)
            .offset(0)
            .size(PUSH_CONSTANT_BYTES)];
        let info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&sets)
            .push_constant_ranges(&push);
        // SAFETY: valid create info referencing live set layouts.
        let pipeline = match unsafe { device.create_pipeline_layout(&info, None) } {
            Ok(l) => l,
            Err(result) => {
                for l in sets {
                    // SAFETY: the set layouts are unused.
                    unsafe { device.destroy_descriptor_set_layout(l, None) };
                }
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
            subdivision,
            environment,
            pipeline,
        })
    }

    /// Writes set 3: the environment's uniforms, its prefiltered cube and its BRDF table.
    pub fn write_environment_set(
        &self,
        set: vk::DescriptorSet,
        uniforms: vk::Buffer,
        cube: (vk::ImageView, vk::Sampler),
        table: (vk::ImageView, vk::Sampler),
    ) {
        let ub = [vk::DescriptorBufferInfo::default()
            .buffer(uniforms)
            .range(vk::WHOLE_SIZE)];
        let image = |(view, sampler): (vk::ImageView, vk::Sampler)| {
            [vk::DescriptorImageInfo::default()
                .image_view(view)
                .sampler(sampler)
                .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)]
        };
        let (ci, ti) = (image(cube), image(table));
        let writes = [
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .buffer_info(&ub),
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(1)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&ci),
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(2)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&ti),
        ];
        // SAFETY: the set and resources are live; the types match ENVIRONMENT_SET.
        unsafe { self.ctx.device().update_descriptor_sets(&writes, &[]) };
    }

    /// Writes set 0: the frame uniforms, the object array, the vertex records and the seam
    /// table (each at least one element where nothing displaces:
    /// `tessera_mesh::watertight_gpu::Compact::vertex_floats` and `seam_words` give that).
    pub fn write_frame_set(
        &self,
        set: vk::DescriptorSet,
        frame: vk::Buffer,
        objects: vk::Buffer,
        vertex_records: vk::Buffer,
        seams: vk::Buffer,
    ) {
        let fb = [vk::DescriptorBufferInfo::default().buffer(frame).range(vk::WHOLE_SIZE)];
        let ob = [vk::DescriptorBufferInfo::default()
            .buffer(objects)
            .range(vk::WHOLE_SIZE)];
        let pb = [vk::DescriptorBufferInfo::default()
            .buffer(vertex_records)
            .range(vk::WHOLE_SIZE)];
        let sb = [vk::DescriptorBufferInfo::default().buffer(seams).range(vk::WHOLE_SIZE)];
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
            vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(3)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&sb),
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
        unsafe { d.destroy_descriptor_set_layout(self.environment, None) };
        // SAFETY: as above.
        unsafe { d.destroy_descriptor_set_layout(self.subdivision, None) };
        // SAFETY: as above.
        unsafe { d.destroy_descriptor_set_layout(self.material, None) };
        // SAFETY: as above.
        unsafe { d.destroy_descriptor_set_layout(self.frame, None) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(sizes: &[vk::DescriptorPoolSize], ty: vk::DescriptorType) -> u32 {
        sizes.iter().filter(|s| s.ty == ty).map(|s| s.descriptor_count).sum()
    }

    #[test]
    fn pool_sizes_are_what_the_sets_need() {
        // Two frame slots and 64 materials: set 0 has a uniform and three storage buffers, set 1
        // a uniform and one combined image sampler per texture slot.
        let sizes = pool_sizes(&[(&FRAME_SET, 2), (&MATERIAL_SET, 64)]);
        assert_eq!(count(&sizes, vk::DescriptorType::UNIFORM_BUFFER), 2 + 64);
        assert_eq!(count(&sizes, vk::DescriptorType::STORAGE_BUFFER), 2 * 3);
        assert_eq!(
            count(&sizes, vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
            64 * MATERIAL_TEXTURES as u32
        );
        assert_eq!(sizes.len(), 3, "one entry per type");
        // No materials: no sampler entry (a zero-count pool size is invalid Vulkan).
        let sizes = pool_sizes(&[(&FRAME_SET, 1), (&MATERIAL_SET, 0)]);
        assert_eq!(count(&sizes, vk::DescriptorType::COMBINED_IMAGE_SAMPLER), 0);
        assert!(sizes.iter().all(|s| s.descriptor_count > 0));
    }

    #[test]
    fn tables_number_their_bindings_in_order_and_map_one_to_one() {
        for table in [&FRAME_SET[..], &MATERIAL_SET[..], &SUBDIVISION_SET[..]] {
            for (i, b) in table.iter().enumerate() {
                assert_eq!(b.binding, i as u32);
                let v = map_binding(b);
                assert_eq!(
                    (v.binding, v.descriptor_type, v.descriptor_count, v.stage_flags),
                    (b.binding, b.ty, b.count, b.stages)
                );
            }
        }
        let textures = MATERIAL_SET
            .iter()
            .filter(|b| b.ty == vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .count();
        assert_eq!(textures, MATERIAL_TEXTURES);
    }
}
