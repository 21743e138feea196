//! The geometry phase of preparation: each mesh's vertex and index buffers, the optional colour
//! and second-UV streams only where a part reads them, and the watertight-displacement data.

use tessera_pipelines::Wireframe;
use tessera_vk::{vk, Buffer, BufferDesc, MemoryLocation, Uploads};

use super::parts::Parts;
use crate::Result;

/// Packs one optional vertex stream of a mesh (colours, second UVs).
type PackStream = fn(&tessera_mesh::Mesh) -> Vec<u8>;

/// One mesh's buffers (null where the mesh has no such stream).
#[derive(Debug, Clone, Copy)]
pub(crate) struct MeshBuffers {
    pub vertices: vk::Buffer,
    pub indices: vk::Buffer,
    pub colors: vk::Buffer,
    pub uvs1: vk::Buffer,
}

/// Every geometry buffer of a scene.
pub(crate) struct Geometry {
    /// Owns every buffer below.
    pub buffers: Vec<Buffer>,
    /// Per mesh, in mesh order.
    pub meshes: Vec<MeshBuffers>,
    /// One white colour and one (0, 0) UV, read with stride 0 by tessellated parts that carry
    /// one of COLOR_0 and TEXCOORD_1 but not the other (null where none does).
    pub default_color: vk::Buffer,
    pub default_uv1: vk::Buffer,
    /// `VertexRecordBlock` and `SeamBlock` (set 0, bindings 2 and 3).
    pub vertex_records: vk::Buffer,
    pub seams: vk::Buffer,
    pub vertex_bytes: u64,
    pub index_bytes: u64,
    /// Bytes of watertight data (0 where nothing displaces).
    pub watertight_bytes: u64,
}

/// A device-local buffer filled by an upload.
pub(crate) fn gpu_buffer(name: &str, usage: vk::BufferUsageFlags) -> BufferDesc<'_> {
    BufferDesc {
        name,
        size: 0,
        usage,
        location: MemoryLocation::GpuOnly,
    }
}

/// Uploads every mesh, the default streams where needed and the watertight data.
pub(crate) fn upload_geometry(p: &Parts, up: &mut Uploads) -> Result<Geometry> {
    let mut g = Geometry {
        buffers: Vec::new(),
        meshes: Vec::with_capacity(p.meshes.len()),
        default_color: vk::Buffer::null(),
        default_uv1: vk::Buffer::null(),
        vertex_records: vk::Buffer::null(),
        seams: vk::Buffer::null(),
        vertex_bytes: 0,
        index_bytes: 0,
        watertight_bytes: 0,
    };
    for i in 0..p.meshes.len() {
        let m = upload_mesh(p, i, up, &mut g)?;
        g.meshes.push(m);
    }
    upload_defaults(p, up, &mut g)?;
    upload_watertight(p, up, &mut g)?;
    Ok(g)
}

fn upload_mesh(p: &Parts, i: usize, up: &mut Uploads, g: &mut Geometry) -> Result<MeshBuffers> {
    let m = &p.meshes[i];
    let vb = tessera_pipelines::pack_vertices(m);
    let ib: &[u8] = bytemuck::cast_slice(&m.indices);
    g.vertex_bytes += vb.len() as u64;
    g.index_bytes += ib.len() as u64;
    let name = format!("mesh{i}.vertices");
    let v = up.buffer(&gpu_buffer(&name, vk::BufferUsageFlags::VERTEX_BUFFER), &vb)?;
    let name = format!("mesh{i}.indices");
    let x = up.buffer(&gpu_buffer(&name, vk::BufferUsageFlags::INDEX_BUFFER), ib)?;
    // The colour and second UV streams only where a part of this mesh reads them.
    let streams: [(bool, PackStream, &str); 2] = [
        (
            p.parts
                .iter()
                .any(|q| q.mesh_index == i && q.effects.shading.vertex_color),
            tessera_pipelines::pack_colors,
            "colors",
        ),
        (
            p.parts.iter().any(|q| q.mesh_index == i && q.effects.shading.uv1),
            tessera_pipelines::pack_uvs1,
            "uvs1",
        ),
    ];
    let mut extra = [vk::Buffer::null(); 2];
    for (slot, (wanted, pack, label)) in extra.iter_mut().zip(streams) {
        if wanted {
            let bytes = pack(m);
            g.vertex_bytes += bytes.len() as u64;
            let name = format!("mesh{i}.{label}");
            let b = up.buffer(&gpu_buffer(&name, vk::BufferUsageFlags::VERTEX_BUFFER), &bytes)?;
            *slot = b.raw();
            g.buffers.push(b);
        }
    }
    let [colors, uvs1] = extra;
    let out = MeshBuffers {
        vertices: v.raw(),
        indices: x.raw(),
        colors,
        uvs1,
    };
    g.buffers.push(v);
    g.buffers.push(x);
    Ok(out)
}

/// Tessellated parts that carry one of COLOR_0 and TEXCOORD_1 read the other as one constant
/// element (stride 0): white, and UV (0, 0).
fn upload_defaults(p: &Parts, up: &mut Uploads, g: &mut Geometry) -> Result<()> {
    let needs_defaults = p.parts.iter().any(|q| {
        q.effects.geometry.tessellation.is_some()
            && q.effects.wireframe != Wireframe::Only
            && q.effects.shading.vertex_color != q.effects.shading.uv1
    });
    if !needs_defaults {
        return Ok(());
    }
    let c = up.buffer(
        &gpu_buffer("scene.default_color", vk::BufferUsageFlags::VERTEX_BUFFER),
        bytemuck::cast_slice(&[1.0f32; 4]),
    )?;
    let u = up.buffer(
        &gpu_buffer("scene.default_uv1", vk::BufferUsageFlags::VERTEX_BUFFER),
        bytemuck::cast_slice(&[0.0f32; 2]),
    )?;
    (g.default_color, g.default_uv1) = (c.raw(), u.raw());
    g.buffers.push(c);
    g.buffers.push(u);
    Ok(())
}

/// Watertight-displacement data (one zero element each where nothing displaces, since set 0
/// must bind a buffer; the evaluation stage reads them only when it displaces).
fn upload_watertight(p: &Parts, up: &mut Uploads, g: &mut Geometry) -> Result<()> {
    let records = bytemuck::cast_slice::<f32, u8>(&p.watertight.vertex_floats()).to_vec();
    let seams = bytemuck::cast_slice::<u32, u8>(&p.watertight.seam_words()).to_vec();
    let r = up.buffer(
        &gpu_buffer("scene.vertex_records", vk::BufferUsageFlags::STORAGE_BUFFER),
        &records,
    )?;
    let s = up.buffer(&gpu_buffer("scene.seams", vk::BufferUsageFlags::STORAGE_BUFFER), &seams)?;
    (g.vertex_records, g.seams) = (r.raw(), s.raw());
    if !p.watertight.vertices.is_empty() {
        g.watertight_bytes = (records.len() + seams.len()) as u64;
    }
    g.buffers.push(r);
    g.buffers.push(s);
    Ok(())
}
