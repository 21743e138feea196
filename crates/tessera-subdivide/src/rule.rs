//! The split and merge rule's uniform block (`Rule` in `shaders/cbt_rule.glsl`) and its pure
//! construction from a camera and a terrain's placement.

use glam::{Mat4, Vec2, Vec3};

/// `Rule` in `shaders/cbt_rule.glsl` (std140: twelve `vec4`s).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct RuleBlock {
    pub planes: [[f32; 4]; 6],
    pub eye: [f32; 4],
    pub limits: [f32; 4],
    pub corner: [f32; 4],
    pub axis_u: [f32; 4],
    pub axis_v: [f32; 4],
    pub up: [f32; 4],
}

/// A camera and a terrain as the rule sees them, in one space (camera-relative world space
/// where the renderer draws that way).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TerrainRule {
    /// The frustum's view-projection (Vulkan depth 0..1).
    pub view_proj: Mat4,
    pub eye: Vec3,
    /// Pixels per world unit at distance 1: `0.5 · height_px / tan(fov_y / 2)`
    /// (`FrameUniforms::viewport[2]`).
    pub pixels_per_unit: f32,
    /// Distances below this count as this; negative: an orthographic camera, whose pixels per
    /// unit do not fall with distance (`FrameUniforms::viewport[3]`).
    pub near: f32,
    /// A leaf splits while its longest edge spans more than this many pixels.
    pub target_px: f32,
    /// Where unit-square point (0, 0) lies, and the square's u and v edges.
    pub corner: Vec3,
    pub axis_u: Vec3,
    pub axis_v: Vec3,
    /// The displacement direction (unit).
    pub up: Vec3,
    /// Height `offset + scale · map(uv · uv_repeat)` along `up`.
    pub height_scale: f32,
    pub height_offset: f32,
    /// How often the map repeats across the square along u and v.
    pub uv_repeat: Vec2,
}

/// The uniform block for `r`. The height range used for culling spans the map's whole
/// `0..=1`, so a leaf is culled only when no height could bring it into view.
pub fn map_rule(r: &TerrainRule) -> RuleBlock {
    let planes = tessera_cbt::terrain::frustum_planes(r.view_proj.as_dmat4());
    let ends = [r.height_offset, r.height_offset + r.height_scale];
    let v4 = |v: Vec3, w: f32| [v.x, v.y, v.z, w];
    RuleBlock {
        planes: planes.map(|p| p.as_vec4().to_array()),
        eye: v4(r.eye, r.pixels_per_unit),
        limits: [r.near, r.target_px, ends[0].min(ends[1]), ends[0].max(ends[1])],
        corner: v4(r.corner, r.height_scale),
        axis_u: v4(r.axis_u, r.height_offset),
        axis_v: v4(r.axis_v, r.uv_repeat.x),
        up: v4(r.up.normalize_or_zero(), r.uv_repeat.y),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule() -> TerrainRule {
        TerrainRule {
            view_proj: glam::camera::rh::proj::directx::perspective(1.0, 1.5, 0.1, 100.0)
                * glam::camera::rh::view::look_at_mat4(Vec3::new(0.0, 5.0, 5.0), Vec3::ZERO, Vec3::Y),
            eye: Vec3::new(0.0, 5.0, 5.0),
            pixels_per_unit: 300.0,
            near: 0.1,
            target_px: 8.0,
            corner: Vec3::new(-50.0, 0.0, -50.0),
            axis_u: Vec3::new(100.0, 0.0, 0.0),
            axis_v: Vec3::new(0.0, 0.0, 100.0),
            up: Vec3::new(0.0, 2.0, 0.0),
            height_scale: -3.0,
            height_offset: 1.0,
            uv_repeat: Vec2::new(4.0, 2.0),
        }
    }

    #[test]
    fn the_block_is_twelve_vec4s_as_std140_lays_them_out() {
        assert_eq!(std::mem::size_of::<RuleBlock>(), 12 * 16);
    }

    #[test]
    fn heights_up_and_planes_are_mapped_as_the_shader_reads_them() {
        let b = map_rule(&rule());
        // A negative scale still gives low ≤ high.
        assert_eq!(&b.limits, &[0.1, 8.0, -2.0, 1.0]);
        assert_eq!(b.up, [0.0, 1.0, 0.0, 2.0]);
        assert_eq!(b.axis_v[3], 4.0);
        assert_eq!((b.corner[3], b.axis_u[3]), (-3.0, 1.0));
        // Every plane is normalised and has the point looked at inside it.
        for p in b.planes {
            let n = Vec3::new(p[0], p[1], p[2]);
            assert!((n.length() - 1.0).abs() < 1e-5, "{p:?}");
            assert!(n.dot(Vec3::ZERO) + p[3] >= 0.0, "{p:?}");
        }
    }
}
