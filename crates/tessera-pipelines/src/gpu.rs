//! The Rust side of the GLSL blocks in `shaders/common.glsl`. Every field is a 16-byte multiple
//! so `#[repr(C)]` matches std140 (uniforms) and std430 (the object array) without padding
//! rules; the tests below pin the offsets.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};

/// Lights a frame can hold (`MAX_LIGHTS` in GLSL). The shading loop runs over the lights in
/// use only, so a scene with one light does not pay for eight (docs/measurements.md, "Lights").
pub const MAX_LIGHTS: usize = 8;

/// `FrameBlock`: set 0, binding 0.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct FrameUniforms {
    pub view_proj: [[f32; 4]; 4],
    pub camera_pos: [f32; 4],
    /// Width, height, pixels per unit at distance 1, near plane.
    pub viewport: [f32; 4],
    pub ambient_light: [f32; 4],
    pub frustum: [[f32; 4]; 6],
    /// xyz: position; w: kind (0 point, 1 directional, 2 spot).
    pub light_position: [[f32; 4]; MAX_LIGHTS],
    /// rgb: s_d × intensity; w: range in metres (0: unlimited).
    pub light_diffuse: [[f32; 4]; MAX_LIGHTS],
    /// rgb: s_s × intensity; w: cosine of the spot's outer cone.
    pub light_specular: [[f32; 4]; MAX_LIGHTS],
    /// xyz: the unit direction the light points in; w: cosine of the spot's inner cone.
    pub light_direction: [[f32; 4]; MAX_LIGHTS],
    pub counts: [u32; 4],
    pub wire_color: [f32; 4],
    /// x: [`ToneMap::index`], y: exposure.
    pub tone: [f32; 4],
    /// rgb: the ground's radiance of a sky/ground hemisphere environment (`ambient_light` is
    /// the sky's); w: 1 for the hemisphere, 0 for a uniform environment of `ambient_light`.
    pub ground_light: [f32; 4],
}

/// How shaded colour is mapped to the display range (`[render] tone_map`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ToneMap {
    /// Clamp (the lecture's images, and every scene that does not ask).
    #[default]
    None,
    /// Khronos PBR Neutral: hue-preserving, linear below 0.76 after a 0.04 toe.
    KhronosNeutral,
    /// Narkowicz's fit of the ACES filmic curve.
    Aces,
}

impl ToneMap {
    /// The value `FrameBlock.tone.x` carries.
    pub fn index(self) -> u32 {
        match self {
            ToneMap::None => 0,
            ToneMap::KhronosNeutral => 1,
            ToneMap::Aces => 2,
        }
    }
}

/// What a debug view shows instead of shading (`[render] debug_view`; `debug.frag`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DebugView {
    /// The UV, `fract`ed so repeats show: red u, green v.
    Uv,
    /// The tangent-space normal: the map's texel (strength and green flip applied), or +z.
    TangentNormal,
    /// The world normal: the mapped one, or the vertex normal without a map.
    WorldNormal,
    /// The world tangent.
    Tangent,
    /// The world bitangent, handedness included.
    Bitangent,
    /// The tessellation level as a heat map, blue at 1 to red at 64 (grey: not tessellated).
    TessLevel,
}

impl DebugView {
    /// Every view with its scene-file name.
    pub const ALL: [(&'static str, DebugView); 6] = [
        ("uv", DebugView::Uv),
        ("tangent_normal", DebugView::TangentNormal),
        ("world_normal", DebugView::WorldNormal),
        ("tangent", DebugView::Tangent),
        ("bitangent", DebugView::Bitangent),
        ("tess_level", DebugView::TessLevel),
    ];

    /// The value `FrameBlock.tone.z` carries (0: no debug view).
    pub fn index(self) -> u32 {
        match self {
            DebugView::Uv => 1,
            DebugView::TangentNormal => 2,
            DebugView::WorldNormal => 3,
            DebugView::Tangent => 4,
            DebugView::Bitangent => 5,
            DebugView::TessLevel => 6,
        }
    }

    /// The scene-file name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, v)| *v == self)
            .expect("every view is listed")
            .0
    }
}

/// What kind of light, as glTF's `KHR_lights_punctual` has them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    /// From `position` in every direction.
    Point,
    /// Along `direction` everywhere; no position, no falloff.
    Directional,
    /// From `position` along `direction`, within cones given as half-angles in radians: full
    /// inside `inner`, fading to nothing at `outer`.
    Spot { inner: f32, outer: f32 },
}

/// One light: the lecture's `s_d` and `s_s`, scaled by `intensity`, with glTF's falloff: point
/// and spot lights fall off with the inverse square of the distance (intensity in candela, so
/// intensity 1 at 1 m gives the colours as they are), smoothly cut off at `range` if given;
/// directional lights do not fall off (intensity in lux).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub kind: LightKind,
    pub position: Vec3,
    /// The unit direction the light points in (directional and spot lights).
    pub direction: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub intensity: f32,
    pub range: Option<f32>,
}

impl Light {
    /// A point light of intensity 1 and no range.
    pub fn point(position: Vec3, diffuse: Vec3, specular: Vec3) -> Self {
        Light {
            kind: LightKind::Point,
            position,
            direction: Vec3::NEG_Y,
            diffuse,
            specular,
            intensity: 1.0,
            range: None,
        }
    }
}

/// Tessera's projection: right-handed, y-up, depth 0..1 (the D3D convention). The viewport's
/// negative height turns y-up into Vulkan's y-down (see `pipeline::viewport`).
pub fn projection(fov_y_rad: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
    glam::camera::rh::proj::directx::perspective(fov_y_rad, aspect, near, far)
}

/// Tessera's orthographic projection: a view `height` metres high, right-handed, y-up, depth 0..1.
pub fn projection_orthographic(height: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
    let (hw, hh) = (0.5 * height * aspect, 0.5 * height);
    glam::camera::rh::proj::directx::orthographic(-hw, hw, -hh, hh, near, far)
}

/// Whether `proj` is orthographic (no perspective divide).
pub fn is_orthographic(proj: Mat4) -> bool {
    proj.x_axis.w == 0.0 && proj.y_axis.w == 0.0 && proj.z_axis.w == 0.0 && proj.w_axis.w == 1.0
}

/// Tessera's projection for reversed-Z targets (depth compare `GREATER`, cleared to 0): near
/// maps to depth 1, an infinite far plane to 0.
pub fn projection_reversed_z(fov_y_rad: f32, aspect: f32, near: f32) -> Mat4 {
    glam::camera::rh::proj::directx::perspective_infinite_reverse(fov_y_rad, aspect, near)
}

/// World-space frustum planes `(n, d)` with `n·p + d ≥ 0` inside, from a Vulkan-style
/// (depth 0..1) view-projection matrix (Gribb–Hartmann), normalised.
pub fn frustum_planes(view_proj: Mat4) -> [Vec4; 6] {
    let r = |i: usize| view_proj.row(i);
    let planes = [r(3) + r(0), r(3) - r(0), r(3) + r(1), r(3) - r(1), r(2), r(3) - r(2)];
    planes.map(|p| {
        let l = p.truncate().length();
        if l > 0.0 {
            p / l
        } else {
            p
        }
    })
}

/// Whether the box `lo..hi` lies entirely outside one of `planes` (from [`frustum_planes`]):
/// the test `patch.tesc` runs per patch, used on the CPU for whole objects and by tests that
/// mirror the hull stage.
pub fn box_outside(planes: &[Vec4; 6], lo: Vec3, hi: Vec3) -> bool {
    planes.iter().any(|p| {
        let n = p.truncate();
        // The corner furthest along the plane normal.
        let far = Vec3::new(
            if n.x >= 0.0 { hi.x } else { lo.x },
            if n.y >= 0.0 { hi.y } else { lo.y },
            if n.z >= 0.0 { hi.z } else { lo.z },
        );
        n.dot(far) + p.w < 0.0
    })
}

impl FrameUniforms {
    /// The frame block from a view and a projection matrix (any projection Tessera's conventions
    /// allow: right-handed, y-up, depth 0..1, normal or reversed-Z), a `width × height` viewport,
    /// the ambient term, up to [`MAX_LIGHTS`] lights and the wireframe colour.
    pub fn from_matrices(
        view: Mat4,
        proj: Mat4,
        width: u32,
        height: u32,
        ambient: Vec3,
        lights: &[Light],
        wire_color: Vec3,
    ) -> Self {
        let camera = view.inverse().w_axis.truncate();
        if is_orthographic(proj) {
            // Screen size does not shrink with distance: pixels per metre are fixed, and a
            // negative "near" tells the hull stage not to divide by the distance.
            let mut f = Self::new(
                proj * view,
                camera,
                width,
                height,
                1.0,
                1.0,
                ambient,
                lights,
                wire_color,
            );
            f.viewport[2] = height as f32 * proj.y_axis.y.abs() * 0.5;
            f.viewport[3] = -1.0;
            return f;
        }
        // proj[1][1] = 1 / tan(fov_y / 2).
        let fov_y = 2.0 * (1.0 / proj.y_axis.y).atan();
        Self::new(
            proj * view,
            camera,
            width,
            height,
            fov_y,
            projection_near(proj),
            ambient,
            lights,
            wire_color,
        )
    }

    /// The frame block from camera parameters; prefer [`FrameUniforms::from_matrices`].
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        view_proj: Mat4,
        camera: Vec3,
        width: u32,
        height: u32,
        fov_y_rad: f32,
        near: f32,
        ambient: Vec3,
        lights: &[Light],
        wire_color: Vec3,
    ) -> Self {
        let mut f = FrameUniforms::zeroed();
        f.view_proj = view_proj.to_cols_array_2d();
        f.camera_pos = camera.extend(1.0).to_array();
        let pixels_per_unit = height as f32 / (2.0 * (0.5 * fov_y_rad).tan());
        f.viewport = [width as f32, height as f32, pixels_per_unit, near];
        f.ambient_light = ambient.extend(1.0).to_array();
        f.frustum = frustum_planes(view_proj).map(|p| p.to_array());
        for (i, l) in lights.iter().take(MAX_LIGHTS).enumerate() {
            let (kind, cos_inner, cos_outer) = match l.kind {
                LightKind::Point => (0.0, 1.0, -1.0),
                LightKind::Directional => (1.0, 1.0, -1.0),
                LightKind::Spot { inner, outer } => (2.0, inner.cos(), outer.cos()),
            };
            f.light_position[i] = l.position.extend(kind).to_array();
            f.light_diffuse[i] = (l.diffuse * l.intensity).extend(l.range.unwrap_or(0.0)).to_array();
            f.light_specular[i] = (l.specular * l.intensity).extend(cos_outer).to_array();
            f.light_direction[i] = l.direction.normalize_or(Vec3::NEG_Y).extend(cos_inner).to_array();
        }
        f.counts[0] = lights.len().min(MAX_LIGHTS) as u32;
        f.wire_color = wire_color.extend(1.0).to_array();
        f.tone = [0.0, 1.0, 0.0, 0.0];
        f
    }
}

/// The near-plane distance of a perspective projection (depth 0 or 1 there, whichever is
/// nearer: normal and reversed-Z both work). Small and positive for anything else.
pub fn projection_near(proj: Mat4) -> f32 {
    // View-space z = -d maps to depth (a·(-d) + b) / d, with a = proj[2][2] and b = proj[3][2].
    let (a, b) = (proj.z_axis.z, proj.w_axis.z);
    let at_depth = |depth: f32| {
        let d = b / (depth + a);
        (d.is_finite() && d > 0.0).then_some(d)
    };
    match (at_depth(0.0), at_depth(1.0)) {
        (Some(x), Some(y)) => x.min(y),
        (Some(x), None) | (None, Some(x)) => x,
        (None, None) => 1e-4,
    }
}

/// `ObjectData`: one entry of the set 0, binding 1 storage array.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ObjectData {
    pub model: [[f32; 4]; 4],
    pub normal_matrix: [[f32; 4]; 4],
    pub outer: [f32; 4],
    /// Fixed inner levels (x, y), adaptive target px (z), adaptive max level (w).
    pub inner: [f32; 4],
    /// Scale, midlevel, max |displacement|, adaptive min level.
    pub displacement: [f32; 4],
    /// Handedness sign of `model`, cull back-facing patches (0/1), frustum-cull patches (0/1),
    /// UV units per metre on the surface (parallax converts marched distances with it).
    pub misc: [f32; 4],
}

impl ObjectData {
    /// `misc[HANDEDNESS]`: the sign of the model matrix's determinant (a mirroring transform
    /// flips the winding, and so the front face).
    pub const HANDEDNESS: usize = 0;
    /// `misc[CULL_BACKFACES]`: 1 where the control stage culls back-facing patches.
    pub const CULL_BACKFACES: usize = 1;
    /// `misc[FRUSTUM_CULL]`: 1 where the control stage culls patches outside the view.
    pub const FRUSTUM_CULL: usize = 2;
    /// `misc[UV_PER_METRE]`: UV units per metre on the surface (parallax's march scale).
    pub const UV_PER_METRE: usize = 3;

    /// The handedness sign of the model matrix (±1).
    pub fn handedness(&self) -> f32 {
        self.misc[Self::HANDEDNESS]
    }

    /// Transform part: the model matrix, its normal matrix and handedness sign.
    pub fn from_model(model: Mat4) -> Self {
        let m3 = glam::Mat3::from_mat4(model);
        let det = m3.determinant();
        let nm = if det.abs() > f32::MIN_POSITIVE {
            m3.inverse().transpose()
        } else {
            m3
        };
        let mut o = ObjectData::zeroed();
        o.model = model.to_cols_array_2d();
        o.normal_matrix = Mat4::from_mat3(nm).to_cols_array_2d();
        o.misc = [if det < 0.0 { -1.0 } else { 1.0 }, 0.0, 1.0, 0.0];
        o.outer = [1.0; 4];
        o.inner = [1.0, 1.0, 8.0, 64.0];
        o.displacement = [0.0, 0.0, 0.0, 1.0];
        o
    }
}

/// `MaterialBlock`: set 1, binding 0.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct MaterialUniforms {
    pub diffuse: [f32; 4],
    /// rgb: m_s, w: shininess.
    pub specular: [f32; 4],
    pub ambient: [f32; 4],
    pub emissive: [f32; 4],
    /// x: glTF normal scale, y: +1 green up (OpenGL/glTF) or -1 (DirectX).
    pub params: [f32; 4],
    /// Parallax: height scale (m), midlevel, min layers, max layers.
    pub parallax: [f32; 4],
    /// Parallax: relief refinement steps, discard UVs outside [0, 1] (1 with `address = "clamp"`).
    pub parallax_options: [f32; 4],
    /// glTF metallic-roughness: metallic, roughness, occlusion strength.
    pub pbr: [f32; 4],
    /// Per texture slot ([`UV_SLOTS`]), two rows of
    /// its UV transform: `(a, b, tx, set)` and `(c, d, ty, 0)`; read only with the
    /// `texture_transform` effect.
    pub uv: [[f32; 4]; 2 * UV_SLOTS],
    /// The normal map's axes in the untransformed UVs' tangent frame (`UvTransform::normal_frame`).
    pub normal_uv_frame: [f32; 4],
    /// rgb: the flat colour of back faces (`back_face_color`); w: 1 where set, else 0.
    pub back_face: [f32; 4],
    /// glTF `KHR_materials_ior` and `KHR_materials_specular`: rgb = the dielectric's F0
    /// (((ior − 1)/(ior + 1))² times the specular colour factor, at most 1); w = the specular
    /// weight. The core model's values: (0.04, 0.04, 0.04, 1).
    pub specular_ext: [f32; 4],
    /// `KHR_materials_clearcoat`: x = strength, y = roughness, z = the coat normal map's scale.
    pub clearcoat: [f32; 4],
}

/// `EnvironmentBlock`: set 3, binding 0 (std140).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct EnvironmentUniforms {
    /// `E(n)/π = Σ sh[i].rgb Y_i(n)` in the environment's own frame (`tessera_ibl::eval_sh9`).
    pub sh: [[f32; 4]; 9],
    /// x: intensity; y, z: cos and sin of the rotation about +y (world → environment);
    /// w: the prefiltered cube's last mip level (roughness 1).
    pub params: [f32; 4],
}

/// Texture slots in [`MaterialUniforms::uv`], in order: albedo, normal, emissive,
/// metallic-roughness, occlusion, clearcoat, clearcoat roughness, clearcoat normal, specular,
/// specular colour.
pub const UV_SLOTS: usize = 10;

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    #[test]
    fn layouts_match_the_glsl_blocks() {
        assert_eq!(offset_of!(FrameUniforms, camera_pos), 64);
        assert_eq!(offset_of!(FrameUniforms, viewport), 80);
        assert_eq!(offset_of!(FrameUniforms, ambient_light), 96);
        assert_eq!(offset_of!(FrameUniforms, frustum), 112);
        assert_eq!(offset_of!(FrameUniforms, light_position), 208);
        assert_eq!(offset_of!(FrameUniforms, light_diffuse), 208 + 128);
        assert_eq!(offset_of!(FrameUniforms, light_specular), 208 + 256);
        assert_eq!(offset_of!(FrameUniforms, light_direction), 208 + 384);
        assert_eq!(offset_of!(FrameUniforms, counts), 208 + 512);
        assert_eq!(offset_of!(FrameUniforms, wire_color), 208 + 528);
        assert_eq!(offset_of!(FrameUniforms, tone), 208 + 544);
        assert_eq!(offset_of!(FrameUniforms, ground_light), 208 + 560);
        assert_eq!(size_of::<FrameUniforms>(), 208 + 576);
        assert_eq!(size_of::<ObjectData>(), 192);
        assert_eq!(size_of::<ObjectData>() % 16, 0, "std430 array stride");
        assert_eq!(offset_of!(ObjectData, misc), 176);
        assert_eq!(size_of::<MaterialUniforms>(), 128 + 320 + 64);
        assert_eq!(offset_of!(MaterialUniforms, back_face), 464);
        assert_eq!(offset_of!(MaterialUniforms, uv), 128);
        assert_eq!(offset_of!(MaterialUniforms, normal_uv_frame), 448);
        assert_eq!(offset_of!(MaterialUniforms, specular_ext), 480);
        assert_eq!(offset_of!(MaterialUniforms, clearcoat), 496);
        assert_eq!(offset_of!(EnvironmentUniforms, params), 144);
        assert_eq!(offset_of!(MaterialUniforms, parallax), 80);
    }

    #[test]
    fn frustum_planes_contain_what_the_camera_sees() {
        let proj = projection(1.0, 1.5, 0.1, 100.0);
        let view = glam::camera::rh::view::look_at_mat4(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y);
        let planes = frustum_planes(proj * view);
        let inside = |p: Vec3| planes.iter().all(|pl| pl.truncate().dot(p) + pl.w >= 0.0);
        assert!(inside(Vec3::ZERO));
        assert!(!inside(Vec3::new(0.0, 0.0, 10.0)), "behind the camera");
        assert!(!inside(Vec3::new(100.0, 0.0, 0.0)), "far to the side");
        assert!(!inside(Vec3::new(0.0, 0.0, -200.0)), "beyond the far plane");
    }

    #[test]
    fn frame_from_matrices_matches_camera_parameters() {
        let proj = projection(0.8, 1.5, 0.1, 100.0);
        let eye = Vec3::new(1.0, 2.0, 5.0);
        let view = glam::camera::rh::view::look_at_mat4(eye, Vec3::ZERO, Vec3::Y);
        let a = FrameUniforms::from_matrices(view, proj, 300, 200, Vec3::ONE, &[], Vec3::ONE);
        let b = FrameUniforms::new(proj * view, eye, 300, 200, 0.8, 0.1, Vec3::ONE, &[], Vec3::ONE);
        for i in 0..3 {
            assert!((a.camera_pos[i] - b.camera_pos[i]).abs() < 1e-5);
        }
        assert!((a.viewport[2] - b.viewport[2]).abs() < 1e-3, "pixels per unit");
        assert!((a.viewport[3] - 0.1).abs() < 1e-5, "near");
        // Reversed-Z (near maps to 1) and an infinite far plane.
        let rev = projection_reversed_z(0.8, 1.5, 0.1);
        assert!((projection_near(rev) - 0.1).abs() < 1e-5);
    }

    #[test]
    fn mirrored_models_flip_handedness() {
        let o = ObjectData::from_model(Mat4::from_scale(Vec3::new(-1.0, 2.0, 1.0)));
        assert_eq!(o.misc[0], -1.0);
        let o = ObjectData::from_model(Mat4::from_scale(Vec3::new(3.0, 1.0, 1.0)));
        assert_eq!(o.misc[0], 1.0);
        // Non-uniform scale: the normal matrix divides by the scale.
        assert!((o.normal_matrix[0][0] - 1.0 / 3.0).abs() < 1e-6);
    }
}
