//! The descriptor phase of preparation: one pool sized from the layouts' own tables, a set 0
//! per frame slot (frame uniforms, objects, watertight data) and a set 1 per material (its
//! uniforms and texture slots).

use tessera_pipelines::gpu::{FrameUniforms, ObjectData};
use tessera_pipelines::layouts::{pool_sizes, FRAME_SET, MATERIAL_SET};
use tessera_pipelines::Layouts;
use tessera_vk::{vk, Buffer, BufferDesc, Context, DescriptorPool, MemoryLocation, Uploads};

use super::geometry::Geometry;
use super::material_textures::SlotViews;
use super::materials::{material_uniforms, MatDesc};
use super::Slot;
use crate::shared::Shared;
use crate::Result;

/// The descriptor sets of a scene.
pub(crate) struct Descriptors {
    pub pool: DescriptorPool,
    pub slots: Vec<Slot>,
    /// Per material, in material order.
    pub material_sets: Vec<vk::DescriptorSet>,
    /// The materials' uniform buffers.
    pub buffers: Vec<Buffer>,
}

fn host_buffer(name: &str, size: u64, usage: vk::BufferUsageFlags) -> BufferDesc<'_> {
    BufferDesc {
        name,
        size,
        usage,
        location: MemoryLocation::CpuToGpu,
    }
}

/// Allocates and writes every set: `frames_in_flight` frame slots, one set per material.
pub(crate) fn build_descriptors(
    shared: &Shared,
    frames_in_flight: u32,
    objects: &[ObjectData],
    materials: &[MatDesc],
    views: &[SlotViews],
    geometry: &Geometry,
    up: &mut Uploads,
) -> Result<Descriptors> {
    let ctx = &shared.ctx;
    let pipelines = shared.pipelines();
    let layouts = pipelines.layouts();
    let slots_n = frames_in_flight.max(1);
    let mats = materials.len() as u32;
    let pool = DescriptorPool::new(
        ctx,
        "scene.descriptor_pool",
        slots_n + mats,
        &pool_sizes(&[(&FRAME_SET, slots_n), (&MATERIAL_SET, mats)]),
    )?;
    let mut slots = Vec::with_capacity(slots_n as usize);
    for i in 0..slots_n {
        slots.push(frame_slot(ctx, layouts, &pool, i, objects, geometry)?);
    }
    let mut d = Descriptors {
        pool,
        slots,
        material_sets: Vec::with_capacity(materials.len()),
        buffers: Vec::with_capacity(materials.len()),
    };
    for (m, v) in materials.iter().zip(views) {
        let u = material_uniforms(m);
        let b = up.buffer(
            &host_buffer(&format!("{}.uniforms", m.key), 0, vk::BufferUsageFlags::UNIFORM_BUFFER),
            bytemuck::bytes_of(&u),
        )?;
        let set = d.pool.allocate(&format!("{}.set", m.key), layouts.material)?;
        layouts.write_material_set(set, b.raw(), *v);
        d.buffers.push(b);
        d.material_sets.push(set);
    }
    Ok(d)
}

/// Frame slot `i`: its uniform and object buffers and the set 0 that binds them.
fn frame_slot(
    ctx: &std::sync::Arc<Context>,
    layouts: &Layouts,
    pool: &DescriptorPool,
    i: u32,
    objects: &[ObjectData],
    geometry: &Geometry,
) -> Result<Slot> {
    let frame = Buffer::new(
        ctx,
        &host_buffer(
            &format!("frame{i}.uniforms"),
            std::mem::size_of::<FrameUniforms>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
        ),
    )?;
    let size = (std::mem::size_of::<ObjectData>() * objects.len().max(1)) as u64;
    let mut obj_buf = Buffer::new(
        ctx,
        &host_buffer(&format!("frame{i}.objects"), size, vk::BufferUsageFlags::STORAGE_BUFFER),
    )?;
    if !objects.is_empty() {
        obj_buf.write(0, bytemuck::cast_slice(objects))?;
    }
    let set = pool.allocate(&format!("frame{i}.set"), layouts.frame)?;
    layouts.write_frame_set(set, frame.raw(), obj_buf.raw(), geometry.vertex_records, geometry.seams);
    Ok(Slot {
        frame,
        objects: obj_buf,
        set,
    })
}
