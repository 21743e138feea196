//! Recording draws into a command buffer someone else owns, so engines can embed Tessera's
//! pipelines in their own frames. The caller begins dynamic rendering, sets the viewport
//! ([`crate::viewport`]) and scissor, and binds set 0; [`record`] does the rest.

use tessera_vk::{vk, Context};

use crate::layouts::Layouts;
use crate::levels::{patches_per_draw, split_draws};

/// Patch information for a tessellated draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PatchDraw {
    pub control_points: u32,
    /// The highest rounded level any patch in the draw can reach (from the scene's fixed
    /// levels or the adaptive cap), for the per-draw invocation bound.
    pub max_rounded_level: u32,
}

/// A subdivided object's leaves: set 2 (the tree) and the `VkDrawIndirectCommand` the
/// subdivision's batch pass wrote (`tessera_subdivide::Subdivider::draw_args`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LeafDraw {
    pub tree_set: vk::DescriptorSet,
    pub args: vk::Buffer,
    pub offset: u64,
}

/// One object's draw.
#[derive(Debug, Clone, Copy)]
pub struct Draw {
    pub pipeline: vk::Pipeline,
    pub vertex_buffer: vk::Buffer,
    /// The colour stream (binding 1), or null for pipelines that read none.
    pub color_buffer: vk::Buffer,
    /// The second UV stream (binding 2), or null for pipelines that read none.
    pub uv1_buffer: vk::Buffer,
    pub index_buffer: vk::Buffer,
    pub first_index: u32,
    pub index_count: u32,
    pub object_index: u32,
    /// Index in `VertexRecordBlock` of the draw's mesh's vertex 0 (0 where the draw reads no
    /// records): the evaluation stage adds each control point's vertex index to it. The same
    /// for every part and split of one mesh.
    pub patch_base: u32,
    pub material_set: vk::DescriptorSet,
    pub patch: Option<PatchDraw>,
    /// Leaves of a tree instead of a mesh (the vertex and index buffers are null).
    pub leaves: Option<LeafDraw>,
}

/// What [`record`] issued.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DrawCounts {
    pub draw_calls: u32,
    pub patches: u64,
}

/// Records `draws`, splitting tessellated ones so that no single draw can exceed
/// `max_evaluations_per_draw` evaluation-shader invocations (see [`crate::levels`]).
pub fn record(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    layouts: &Layouts,
    draws: &[Draw],
    max_evaluations_per_draw: u64,
) -> DrawCounts {
    let d = ctx.device();
    let mut counts = DrawCounts::default();
    let mut bound = Bound::default();
    for draw in draws {
        bound.bind(d, cmd, layouts, draw);
        push_constants(d, cmd, layouts, draw);
        if let Some(l) = draw.leaves {
            record_leaves(d, cmd, layouts, &l);
            counts.draw_calls += 1;
            continue;
        }
        match draw.patch {
            None => {
                // SAFETY: the index range lies inside the bound index buffer.
                unsafe { d.cmd_draw_indexed(cmd, draw.index_count, 1, draw.first_index, 0, 0) };
                counts.draw_calls += 1;
            }
            Some(p) => {
                let patches = draw.index_count / p.control_points;
                let per = patches_per_draw(p.max_rounded_level, max_evaluations_per_draw);
                // Records are found by vertex index, so every split keeps the same push constants.
                for (first, count) in split_draws(patches, per) {
                    // SAFETY: the index range lies inside the bound index buffer.
                    unsafe {
                        d.cmd_draw_indexed(
                            cmd,
                            count * p.control_points,
                            1,
                            draw.first_index + first * p.control_points,
                            0,
                            0,
                        )
                    };
                    counts.draw_calls += 1;
                }
                counts.patches += patches as u64;
            }
        }
    }
    counts
}

/// Binds the tree as set 2 and draws its leaves, three vertices each, as many as the batch
/// pass counted.
fn record_leaves(d: &tessera_vk::ash::Device, cmd: vk::CommandBuffer, layouts: &Layouts, l: &LeafDraw) {
    // SAFETY: the set matches set 2 of the shared pipeline layout.
    unsafe {
        d.cmd_bind_descriptor_sets(
            cmd,
            vk::PipelineBindPoint::GRAPHICS,
            layouts.pipeline,
            2,
            &[l.tree_set],
            &[],
        )
    };
    // SAFETY: the buffer holds a VkDrawIndirectCommand at `offset` and has INDIRECT_BUFFER usage.
    unsafe { d.cmd_draw_indirect(cmd, l.args, l.offset, 1, 16) };
}

/// What is bound, so that consecutive draws sharing state bind it once.
#[derive(Default)]
struct Bound {
    pipeline: vk::Pipeline,
    material: vk::DescriptorSet,
    vertices: vk::Buffer,
    colors: vk::Buffer,
    uvs1: vk::Buffer,
    indices: vk::Buffer,
}

impl Bound {
    /// Binds what `draw` uses and is not bound yet.
    fn bind(&mut self, d: &tessera_vk::ash::Device, cmd: vk::CommandBuffer, layouts: &Layouts, draw: &Draw) {
        if draw.pipeline != self.pipeline {
            // SAFETY: cmd is recording inside dynamic rendering; the pipeline is live.
            unsafe { d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, draw.pipeline) };
            self.pipeline = draw.pipeline;
        }
        if draw.material_set != self.material {
            // SAFETY: the set matches set 1 of the shared pipeline layout.
            unsafe {
                d.cmd_bind_descriptor_sets(
                    cmd,
                    vk::PipelineBindPoint::GRAPHICS,
                    layouts.pipeline,
                    1,
                    &[draw.material_set],
                    &[],
                )
            };
            self.material = draw.material_set;
        }
        if draw.vertex_buffer != vk::Buffer::null() && draw.vertex_buffer != self.vertices {
            // SAFETY: the buffer is live and has VERTEX_BUFFER usage.
            unsafe { d.cmd_bind_vertex_buffers(cmd, 0, &[draw.vertex_buffer], &[0]) };
            self.vertices = draw.vertex_buffer;
        }
        if draw.color_buffer != vk::Buffer::null() && draw.color_buffer != self.colors {
            // SAFETY: the buffer is live and has VERTEX_BUFFER usage; binding 1 is the colour stream.
            unsafe { d.cmd_bind_vertex_buffers(cmd, 1, &[draw.color_buffer], &[0]) };
            self.colors = draw.color_buffer;
        }
        if draw.uv1_buffer != vk::Buffer::null() && draw.uv1_buffer != self.uvs1 {
            // SAFETY: the buffer is live and has VERTEX_BUFFER usage; binding 2 is the second UV stream.
            unsafe { d.cmd_bind_vertex_buffers(cmd, 2, &[draw.uv1_buffer], &[0]) };
            self.uvs1 = draw.uv1_buffer;
        }
        if draw.index_buffer != vk::Buffer::null() && draw.index_buffer != self.indices {
            // SAFETY: the buffer is live and has INDEX_BUFFER usage.
            unsafe { d.cmd_bind_index_buffer(cmd, draw.index_buffer, 0, vk::IndexType::UINT32) };
            self.indices = draw.index_buffer;
        }
    }
}

/// The draw's object index and first vertex record (`PushBlock`).
fn push_constants(d: &tessera_vk::ash::Device, cmd: vk::CommandBuffer, layouts: &Layouts, draw: &Draw) {
    let words = crate::layouts::PushConstants {
        object_index: draw.object_index,
        patch_base: draw.patch_base,
    };
    // SAFETY: 8 bytes at offset 0, the layout's push range for these stages.
    unsafe {
        d.cmd_push_constants(
            cmd,
            layouts.pipeline,
            vk::ShaderStageFlags::VERTEX
                | vk::ShaderStageFlags::TESSELLATION_CONTROL
                | vk::ShaderStageFlags::TESSELLATION_EVALUATION,
            0,
            bytemuck::bytes_of(&words),
        )
    };
}
