//! The one vertex layout every Tessera pipeline reads, and packing a [`Mesh`] into it.

use glam::Vec4;
use tessera_mesh::Mesh;
use tessera_vk::vk;

/// Bytes a vertex occupies: position (12), normal (12), uv (8), tangent (16).
pub const VERTEX_STRIDE: u32 = 48;

/// `(location, format, offset)` of each attribute in binding 0. A pipeline enables only those
/// its vertex stage reads.
pub const ATTRIBUTES: [(u32, vk::Format, u32); 4] = [
    (0, vk::Format::R32G32B32_SFLOAT, 0),
    (1, vk::Format::R32G32B32_SFLOAT, 12),
    (2, vk::Format::R32G32_SFLOAT, 24),
    (3, vk::Format::R32G32B32A32_SFLOAT, 32),
];

/// Vertex colours (glTF `COLOR_0`) live in a stream of their own, binding 1, so that meshes
/// without them carry nothing: linear RGBA as four floats at this location.
pub const COLOR_LOCATION: u32 = 4;
/// Bytes per vertex of the colour stream.
pub const COLOR_STRIDE: u32 = 16;

/// The second UV set (glTF `TEXCOORD_1`) lives in a stream of its own too, binding 2: two
/// floats at this location, only for meshes whose materials read it.
pub const UV1_LOCATION: u32 = 5;
/// Bytes per vertex of the second UV stream.
pub const UV1_STRIDE: u32 = 8;

/// The second UV stream of `mesh` (empty when it has none).
pub fn pack_uvs1(mesh: &Mesh) -> Vec<u8> {
    bytemuck::cast_slice(&mesh.uvs1.iter().map(|c| c.to_array()).collect::<Vec<_>>()).to_vec()
}

/// The colour stream of `mesh` (empty when it has no colours).
pub fn pack_colors(mesh: &Mesh) -> Vec<u8> {
    bytemuck::cast_slice(&mesh.colors.iter().map(|c| c.to_array()).collect::<Vec<_>>()).to_vec()
}

/// Interleaves `mesh` into [`VERTEX_STRIDE`]-byte vertices. A mesh without tangents gets
/// `(1, 0, 0, 1)`, which only pipelines that never read tangents are given.
pub fn pack_vertices(mesh: &Mesh) -> Vec<u8> {
    let mut out = Vec::with_capacity(mesh.positions.len() * VERTEX_STRIDE as usize);
    for i in 0..mesh.positions.len() {
        let p = mesh.positions[i];
        let n = mesh.normals[i];
        let uv = mesh.uvs[i];
        let t = mesh.tangents.get(i).copied().unwrap_or(Vec4::new(1.0, 0.0, 0.0, 1.0));
        let v: [f32; 12] = [p.x, p.y, p.z, n.x, n.y, n.z, uv.x, uv.y, t.x, t.y, t.z, t.w];
        out.extend_from_slice(bytemuck::cast_slice(&v));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertices_are_interleaved_in_attribute_order() {
        let mut m = tessera_mesh::generate::grid(glam::Vec2::new(2.0, 2.0), [1, 1], glam::Vec2::ONE);
        m.tangents.clear();
        let bytes = pack_vertices(&m);
        assert_eq!(bytes.len(), m.positions.len() * VERTEX_STRIDE as usize);
        let f: &[f32] = bytemuck::cast_slice(&bytes[..VERTEX_STRIDE as usize]);
        assert_eq!(&f[0..3], &m.positions[0].to_array());
        assert_eq!(&f[3..6], &m.normals[0].to_array());
        assert_eq!(&f[6..8], &m.uvs[0].to_array());
        assert_eq!(&f[8..12], &[1.0, 0.0, 0.0, 1.0]);
        let last = ATTRIBUTES[3];
        assert_eq!(last.2 + 16, VERTEX_STRIDE);
    }
}
