//! The tree on the GPU and one frame of its update: the heap (bits, sums, the copy each pass
//! reads, the indirect arguments), a rule block and descriptor set per frame slot, and the
//! recording of the passes with their barriers.

use std::sync::Arc;

use tessera_cbt::Cbt;
use tessera_vk::{vk, Buffer, BufferDesc, Context, DescriptorPool, MemoryLocation, Uploads};

use crate::passes::{Passes, BIND_ARGS, BIND_BITS, BIND_FOUND, BIND_HEIGHT, BIND_RULE, BIND_SUMS};
use crate::{Error, Result, RuleBlock};

/// A subdivider to make.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SubdivisionDesc {
    /// The deepest level a leaf may reach ([`tessera_cbt::MIN_DEPTH`]..=[`tessera_cbt::MAX_DEPTH`]).
    pub max_depth: u32,
    /// Frames that may be in flight: each has its own rule block.
    pub frames_in_flight: u32,
}

/// The height map the rule samples (bilinear, level 0), owned by the caller, who keeps it alive
/// and in `SHADER_READ_ONLY_OPTIMAL` while any recorded update is pending.
#[derive(Debug, Clone, Copy)]
pub struct HeightMap {
    pub view: vk::ImageView,
    pub sampler: vk::Sampler,
}

/// Bytes into the arguments buffer: `VkDispatchIndirectCommand`, then `VkDrawIndirectCommand`.
const DRAW_ARGS_OFFSET: u64 = 12;
const ARGS_BYTES: u64 = 28;

/// A tree on the GPU and the passes that update it.
///
/// # Lifetime
/// Dropping it frees its buffers, pipelines and sets at once: no recorded update or draw that
/// reads its buffers may still be pending. Updates must be submitted in the order they were
/// recorded, on one queue (each reads the tree the last one left).
pub struct Subdivider {
    // Field order is drop order.
    slots: Vec<(Buffer, vk::DescriptorSet)>,
    _pool: DescriptorPool,
    bits: Buffer,
    sums: Buffer,
    found: Buffer,
    args: Buffer,
    passes: Passes,
    depth: u32,
    ctx: Arc<Context>,
}

impl Subdivider {
    /// The square's two triangles on the GPU, uploaded through `up` (submit it before the
    /// first update), and the passes for trees of `desc.max_depth`.
    pub fn new(
        ctx: &Arc<Context>,
        shaders: &[(&str, &[u8])],
        desc: &SubdivisionDesc,
        height: HeightMap,
        up: &mut Uploads,
    ) -> Result<Subdivider> {
        let cbt = Cbt::new(desc.max_depth)?;
        let passes = Passes::new(ctx, shaders, desc.max_depth)?;
        let [bits, sums, found, args] = heap(ctx, &cbt, passes.group, up)?;
        let n = desc.frames_in_flight.max(1);
        let sizes = [
            (vk::DescriptorType::STORAGE_BUFFER, 4 * n),
            (vk::DescriptorType::COMBINED_IMAGE_SAMPLER, n),
            (vk::DescriptorType::UNIFORM_BUFFER, n),
        ]
        .map(|(ty, descriptor_count)| vk::DescriptorPoolSize { ty, descriptor_count });
        let pool = DescriptorPool::new(ctx, "tessera.subdivide.pool", n, &sizes)?;
        let mut slots = Vec::with_capacity(n as usize);
        for i in 0..n {
            let rule = Buffer::new(
                ctx,
                &BufferDesc {
                    name: &format!("tessera.subdivide.rule.{i}"),
                    size: std::mem::size_of::<RuleBlock>() as u64,
                    usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
                    location: MemoryLocation::CpuToGpu,
                },
            )?;
            let set = pool.allocate(&format!("tessera.subdivide.set.{i}"), passes.set_layout)?;
            write_set(ctx, set, [&bits, &sums, &found, &args], &rule, height);
            slots.push((rule, set));
        }
        Ok(Subdivider {
            slots,
            _pool: pool,
            bits,
            sums,
            found,
            args,
            passes,
            depth: desc.max_depth,
            ctx: ctx.clone(),
        })
    }

    /// The compute pipelines it built, as `cbt_split.comp/d24`.
    pub fn pipeline_labels(&self) -> Vec<String> {
        crate::SHADER_NAMES
            .iter()
            .map(|n| format!("{n}/d{}", self.depth))
            .collect()
    }

    /// The tree's depth.
    pub fn max_depth(&self) -> u32 {
        self.depth
    }

    /// Bytes of the heap on the GPU: bits, sums and the pass copy of the bits.
    pub fn heap_bytes(&self) -> u64 {
        self.bits.size() + self.sums.size() + self.found.size()
    }

    /// The live bits and sums, for a vertex stage that decodes leaves (`shaders/cbt.glsl`).
    pub fn heap_buffers(&self) -> (vk::Buffer, vk::Buffer) {
        (self.bits.raw(), self.sums.raw())
    }

    /// The `VkDrawIndirectCommand` for the leaves (three vertices each): buffer and offset.
    pub fn draw_args(&self) -> (vk::Buffer, u64) {
        (self.args.raw(), DRAW_ARGS_OFFSET)
    }

    /// Records one update (split, then merge) against `rule` into `cmd`, outside any rendering
    /// pass. Afterwards the heap and the draw arguments are ready for a vertex stage and an
    /// indirect draw later in `cmd`. The frame `slot` must not be pending on the GPU.
    pub fn record_update(&mut self, cmd: vk::CommandBuffer, slot: u32, rule: &RuleBlock) -> Result<()> {
        let frames_in_flight = self.slots.len() as u32;
        let (block, set) = self
            .slots
            .get_mut(slot as usize)
            .ok_or(Error::Slot { slot, frames_in_flight })?;
        block.write(0, bytemuck::bytes_of(rule))?;
        let set = *set;
        let d = self.ctx.device();
        // SAFETY: cmd is recording outside a rendering pass; the set matches the layout.
        unsafe { d.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::COMPUTE, self.passes.layout, 0, &[set], &[]) };
        // Whatever read or wrote the heap before (the last frame's draw and passes) is done.
        self.barrier(cmd, ANY_USE, ANY_USE);
        for pass in [self.passes.split, self.passes.merge] {
            self.copy_bits(cmd);
            self.barrier(cmd, TRANSFER, COMPUTE);
            // SAFETY: the pipeline is a compute pipeline of this layout.
            unsafe { d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pass) };
            // SAFETY: the arguments hold a dispatch size written by the last batch pass.
            unsafe { d.cmd_dispatch_indirect(cmd, self.args.raw(), 0) };
            self.barrier(cmd, COMPUTE, COMPUTE);
            self.reduce(cmd);
            // SAFETY: as above; one thread.
            unsafe { d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.passes.args) };
            // SAFETY: as above.
            unsafe { d.cmd_dispatch(cmd, 1, 1, 1) };
            self.barrier(cmd, COMPUTE, ANY_USE);
        }
        Ok(())
    }

    /// The sum reduction: the word level, then each level above it.
    fn reduce(&self, cmd: vk::CommandBuffer) {
        let d = self.ctx.device();
        // SAFETY: a compute pipeline of this layout.
        unsafe { d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.passes.reduce) };
        for level in (0..=self.depth - 6).rev() {
            // SAFETY: four bytes, the layout's push-constant range.
            unsafe {
                d.cmd_push_constants(
                    cmd,
                    self.passes.layout,
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    &level.to_ne_bytes(),
                )
            };
            let (x, y) = map_groups((1u32 << level).div_ceil(64));
            // SAFETY: the set and pipeline are bound.
            unsafe { d.cmd_dispatch(cmd, x, y, 1) };
            self.barrier(cmd, COMPUTE, COMPUTE);
        }
    }

    fn copy_bits(&self, cmd: vk::CommandBuffer) {
        let region = vk::BufferCopy::default().size(self.bits.size());
        // SAFETY: both buffers are live, of equal size, with TRANSFER_SRC and TRANSFER_DST.
        unsafe {
            self.ctx
                .device()
                .cmd_copy_buffer(cmd, self.bits.raw(), self.found.raw(), &[region])
        };
    }

    fn barrier(&self, cmd: vk::CommandBuffer, src: Use, dst: Use) {
        let b = [vk::MemoryBarrier2::default()
            .src_stage_mask(src.0)
            .src_access_mask(src.1)
            .dst_stage_mask(dst.0)
            .dst_access_mask(dst.1)];
        let dep = vk::DependencyInfo::default().memory_barriers(&b);
        // SAFETY: cmd is recording.
        unsafe { self.ctx.device().cmd_pipeline_barrier2(cmd, &dep) };
    }

    /// The heap and the draw's vertex count as the GPU holds them now (waits for the queue:
    /// tests and tools only).
    pub fn read_back(&self) -> Result<Readback> {
        let (nb, ns) = (self.bits.size(), self.sums.size());
        let host = Buffer::new(
            &self.ctx,
            &BufferDesc {
                name: "tessera.subdivide.readback",
                size: nb + ns + ARGS_BYTES,
                usage: vk::BufferUsageFlags::TRANSFER_DST,
                location: MemoryLocation::GpuToCpu,
            },
        )?;
        self.ctx.submit_and_wait("tessera.subdivide.readback", |cmd| {
            self.barrier(cmd, ANY_USE, TRANSFER);
            for (src, offset, size) in [
                (&self.bits, 0, nb),
                (&self.sums, nb, ns),
                (&self.args, nb + ns, ARGS_BYTES),
            ] {
                let region = vk::BufferCopy::default().dst_offset(offset).size(size);
                // SAFETY: both buffers are live; the region fits in each.
                unsafe { self.ctx.device().cmd_copy_buffer(cmd, src.raw(), host.raw(), &[region]) };
            }
            self.barrier(cmd, TRANSFER, HOST);
            Ok(())
        })?;
        let raw = host.read()?;
        let (nb, ns) = (nb as usize, ns as usize);
        let args = bytemuck::pod_collect_to_vec::<u8, u32>(&raw[nb + ns..]);
        Ok(Readback {
            bits: bytemuck::pod_collect_to_vec(&raw[..nb]),
            sums: bytemuck::pod_collect_to_vec(&raw[nb..nb + ns]),
            dispatch_groups: args[0] * args[1],
            draw_vertices: args[3],
        })
    }
}

/// Workgroups along x of a two-dimensional dispatch (`MAX_GROUPS_X` in `shaders/cbt.glsl`).
pub const MAX_GROUPS_X: u32 = 32768;

/// `groups` workgroups as a two-dimensional dispatch `(x, y)` with x at most [`MAX_GROUPS_X`],
/// so that neither passes 65,535, the least `maxComputeWorkGroupCount` a device may have
/// (shaders find their index with `invocation_index()` and skip what lies past the end).
pub fn map_groups(groups: u32) -> (u32, u32) {
    (groups.clamp(1, MAX_GROUPS_X), groups.div_ceil(MAX_GROUPS_X).max(1))
}

/// What [`Subdivider::read_back`] found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Readback {
    /// The leaf bits, as [`tessera_cbt::Cbt::bits`] keeps them.
    pub bits: Vec<u64>,
    /// The stored sums, as [`tessera_cbt::Cbt::sums`] keeps them.
    pub sums: Vec<u32>,
    /// The next pass's workgroup count (x × y).
    pub dispatch_groups: u32,
    /// The leaf draw's vertex count.
    pub draw_vertices: u32,
}

/// The heap's buffers: the bits and sums of `cbt` and the first arguments (two leaves, their
/// workgroups of `group`, six vertices), uploaded through `up`, and the pass copy of the bits.
fn heap(ctx: &Arc<Context>, cbt: &Cbt, group: u32, up: &mut Uploads) -> Result<[Buffer; 4]> {
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC;
    let gpu = |name, usage| BufferDesc {
        name,
        size: 0,
        usage,
        location: MemoryLocation::GpuOnly,
    };
    let bits = up.buffer(
        &gpu("tessera.subdivide.bits", storage | vk::BufferUsageFlags::TRANSFER_DST),
        bytemuck::cast_slice(cbt.bits()),
    )?;
    let sums = up.buffer(
        &gpu("tessera.subdivide.sums", storage),
        bytemuck::cast_slice(cbt.sums()),
    )?;
    let copy_usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST;
    let found = Buffer::new(
        ctx,
        &BufferDesc {
            size: bits.size(),
            ..gpu("tessera.subdivide.found", copy_usage)
        },
    )?;
    let initial: [u32; 7] = [2u32.div_ceil(group), 1, 1, 6, 1, 0, 0];
    let args = up.buffer(
        &gpu(
            "tessera.subdivide.args",
            storage | vk::BufferUsageFlags::INDIRECT_BUFFER,
        ),
        bytemuck::cast_slice(&initial),
    )?;
    Ok([bits, sums, found, args])
}

/// A stage and access mask pair for [`Subdivider::barrier`].
type Use = (vk::PipelineStageFlags2, vk::AccessFlags2);
const COMPUTE: Use = (
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::SHADER_STORAGE_READ.as_raw() | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw(),
    ),
);
const TRANSFER: Use = (
    vk::PipelineStageFlags2::COPY,
    vk::AccessFlags2::from_raw(vk::AccessFlags2::TRANSFER_READ.as_raw() | vk::AccessFlags2::TRANSFER_WRITE.as_raw()),
);
const HOST: Use = (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ);
/// Every way the heap is used: copies, passes, indirect arguments and the leaf draw's vertex stage.
const ANY_USE: Use = (
    vk::PipelineStageFlags2::from_raw(
        vk::PipelineStageFlags2::COPY.as_raw()
            | vk::PipelineStageFlags2::COMPUTE_SHADER.as_raw()
            | vk::PipelineStageFlags2::DRAW_INDIRECT.as_raw()
            | vk::PipelineStageFlags2::VERTEX_SHADER.as_raw(),
    ),
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::TRANSFER_READ.as_raw()
            | vk::AccessFlags2::TRANSFER_WRITE.as_raw()
            | vk::AccessFlags2::SHADER_STORAGE_READ.as_raw()
            | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw()
            | vk::AccessFlags2::INDIRECT_COMMAND_READ.as_raw(),
    ),
);

/// Points set 0's bindings at the heap, the rule block and the height map.
fn write_set(ctx: &Context, set: vk::DescriptorSet, storage: [&Buffer; 4], rule: &Buffer, height: HeightMap) {
    let infos: Vec<[vk::DescriptorBufferInfo; 1]> = storage
        .iter()
        .chain(std::iter::once(&rule))
        .map(|b| {
            [vk::DescriptorBufferInfo::default()
                .buffer(b.raw())
                .range(vk::WHOLE_SIZE)]
        })
        .collect();
    let image = [vk::DescriptorImageInfo::default()
        .image_view(height.view)
        .sampler(height.sampler)
        .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)];
    fn buffer_write<'a>(
        set: vk::DescriptorSet,
        binding: u32,
        ty: vk::DescriptorType,
        info: &'a [vk::DescriptorBufferInfo; 1],
    ) -> vk::WriteDescriptorSet<'a> {
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(binding)
            .descriptor_type(ty)
            .buffer_info(&info[..])
    }
    let storage_ty = vk::DescriptorType::STORAGE_BUFFER;
    let writes = [
        buffer_write(set, BIND_BITS, storage_ty, &infos[0]),
        buffer_write(set, BIND_SUMS, storage_ty, &infos[1]),
        buffer_write(set, BIND_FOUND, storage_ty, &infos[2]),
        buffer_write(set, BIND_ARGS, storage_ty, &infos[3]),
        buffer_write(set, BIND_RULE, vk::DescriptorType::UNIFORM_BUFFER, &infos[4]),
        vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(BIND_HEIGHT)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&image),
    ];
    // SAFETY: the set, buffers, view and sampler are live; the types match the layout.
    unsafe { ctx.device().update_descriptor_sets(&writes, &[]) };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dispatches_stay_within_the_least_device_limit() {
        assert_eq!(map_groups(0), (1, 1));
        assert_eq!(map_groups(1), (1, 1));
        assert_eq!(map_groups(32768), (32768, 1));
        // A depth-28 reduction level: 2²² words at 64 a group.
        assert_eq!(map_groups(65536), (32768, 2));
        // 1.5 million leaves at one lane a workgroup (lavapipe).
        let (x, y) = map_groups(1_493_153);
        assert!(x <= 65535 && y <= 65535 && x * y >= 1_493_153 && x * (y - 1) < 1_493_153);
        // The most leaves a tree holds (depth 28), one lane a workgroup.
        let (x, y) = map_groups(1 << 28);
        assert!(x <= 65535 && y <= 65535 && x * y == 1 << 28);
    }
}
