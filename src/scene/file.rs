//! The scene file exactly as written: serde structs with `deny_unknown_fields` everywhere.

#![allow(dead_code)]

use std::collections::BTreeMap;

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileScene {
    #[serde(default)]
    pub(crate) render: FileRender,
    pub(crate) camera: FileCamera,
    #[serde(default)]
    pub(crate) lights: Vec<FileLight>,
    #[serde(default)]
    pub(crate) materials: BTreeMap<String, FileMaterial>,
    #[serde(default)]
    pub(crate) objects: Vec<FileObject>,
    #[serde(default)]
    pub(crate) limits: FileLimits,
}

/// `[limits]`: the work budget's overrides (docs/scene-format.md, `Budget`).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileLimits {
    pub(crate) max_objects: Option<u64>,
    pub(crate) max_instances: Option<u64>,
    pub(crate) max_triangles: Option<u64>,
    pub(crate) max_texels: Option<u64>,
    pub(crate) max_patches: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileRender {
    #[serde(default = "default_width")]
    pub(crate) width: u32,
    #[serde(default = "default_height")]
    pub(crate) height: u32,
    #[serde(default = "default_background")]
    pub(crate) background: [f32; 3],
    #[serde(default = "default_ambient")]
    pub(crate) ambient: [f32; 3],
    #[serde(default = "default_wire_color")]
    pub(crate) wire_color: [f32; 3],
    /// MSAA samples per pixel: 1, 2, 4 or 8.
    #[serde(default = "default_samples")]
    pub(crate) samples: u32,
    /// "none" (default), "khronos_neutral" or "aces".
    pub(crate) tone_map: Option<String>,
    /// Linear scale before tone mapping (default 1).
    pub(crate) exposure: Option<f32>,
    /// The ground half of a sky/ground hemisphere environment (`ambient` is then the sky).
    pub(crate) ambient_ground: Option<[f32; 3]>,
    /// "none" (default), or a debug view shown instead of shading.
    pub(crate) debug_view: Option<String>,
    /// Image-based lighting: a Radiance `.hdr` (equirectangular) or "procedural".
    pub(crate) environment: Option<String>,
    pub(crate) environment_intensity: Option<f32>,
    pub(crate) environment_rotation_deg: Option<f32>,
}

impl Default for FileRender {
    fn default() -> Self {
        FileRender {
            width: default_width(),
            height: default_height(),
            background: default_background(),
            ambient: default_ambient(),
            wire_color: default_wire_color(),
            samples: default_samples(),
            tone_map: None,
            exposure: None,
            ambient_ground: None,
            debug_view: None,
            environment: None,
            environment_intensity: None,
            environment_rotation_deg: None,
        }
    }
}

pub(crate) fn default_width() -> u32 {
    960
}
pub(crate) fn default_height() -> u32 {
    540
}
pub(crate) fn default_background() -> [f32; 3] {
    [0.02, 0.022, 0.03]
}
pub(crate) fn default_ambient() -> [f32; 3] {
    [0.12, 0.12, 0.12]
}
pub(crate) fn default_samples() -> u32 {
    1
}

pub(crate) fn default_wire_color() -> [f32; 3] {
    [0.95, 0.95, 0.95]
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileCamera {
    pub(crate) position: [f64; 3],
    pub(crate) target: [f64; 3],
    #[serde(default = "default_fov")]
    pub(crate) fov_y_deg: f32,
    #[serde(default = "default_near")]
    pub(crate) near: f32,
    #[serde(default = "default_far")]
    pub(crate) far: f32,
    pub(crate) up: Option<[f32; 3]>,
    pub(crate) projection: Option<String>,
    /// Orthographic: the view's height in metres.
    pub(crate) height: Option<f32>,
    /// `"all"`: aim at and fit every object.
    pub(crate) frame: Option<String>,
}
pub(crate) fn default_fov() -> f32 {
    45.0
}
pub(crate) fn default_near() -> f32 {
    0.05
}
pub(crate) fn default_far() -> f32 {
    200.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileLight {
    #[serde(rename = "type")]
    pub(crate) kind: Option<String>,
    pub(crate) position: Option<[f32; 3]>,
    pub(crate) direction: Option<[f32; 3]>,
    #[serde(default = "ones")]
    pub(crate) color: [f32; 3],
    /// Defaults to `color`.
    pub(crate) specular: Option<[f32; 3]>,
    pub(crate) intensity: Option<f32>,
    pub(crate) range: Option<f32>,
    pub(crate) inner_cone_deg: Option<f32>,
    pub(crate) outer_cone_deg: Option<f32>,
}

pub(crate) fn ones() -> [f32; 3] {
    [1.0; 3]
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum FileNormalMap {
    Name(String),
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum FileStrength {
    Number(f32),
    Auto(String),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileMaterial {
    pub(crate) albedo: Option<String>,
    /// "none" (default), "toksvig", "geometric" or "both": specular anti-aliasing.
    pub(crate) specular_aa: Option<String>,
    #[serde(default = "ones")]
    pub(crate) diffuse: [f32; 3],
    #[serde(default = "default_specular")]
    pub(crate) specular: [f32; 3],
    #[serde(default = "default_shininess")]
    pub(crate) shininess: f32,
    /// For objects shaded with `shading = "pbr"`: 0..=1 (default 0).
    pub(crate) metallic: Option<f32>,
    /// For objects shaded with `shading = "pbr"`: 0..=1 (default 0.5).
    pub(crate) roughness: Option<f32>,
    #[serde(default = "ones")]
    pub(crate) ambient: [f32; 3],
    #[serde(default)]
    pub(crate) emissive: [f32; 3],
    pub(crate) height: Option<String>,
    #[serde(default = "default_height_scale")]
    pub(crate) height_scale: f32,
    #[serde(default)]
    pub(crate) midlevel: f32,
    #[serde(default)]
    pub(crate) displace: bool,
    pub(crate) normal_map: Option<FileNormalMap>,
    pub(crate) normal_space: Option<String>,
    pub(crate) normal_kernel: Option<String>,
    pub(crate) normal_strength: Option<FileStrength>,
    #[serde(default = "default_one")]
    pub(crate) normal_scale: f32,
    pub(crate) normal_map_size: Option<u32>,
    #[serde(default = "default_normal_bits")]
    pub(crate) normal_bits: u8,
    pub(crate) address: Option<String>,
    pub(crate) normal_filter: Option<String>,
    pub(crate) texture_filter: Option<String>,
    pub(crate) normal_convention: Option<String>,
    #[serde(default)]
    pub(crate) double_sided: bool,
    pub(crate) back_face_color: Option<[f32; 3]>,
    pub(crate) parallax: Option<String>,
    pub(crate) parallax_layers: Option<[u32; 2]>,
    pub(crate) parallax_relief_steps: Option<u32>,
    pub(crate) parallax_shadows: Option<bool>,
    pub(crate) parallax_depth: Option<bool>,
    pub(crate) parallax_lod: Option<String>,
    pub(crate) debug: Option<String>,
}

pub(crate) fn default_specular() -> [f32; 3] {
    [0.25; 3]
}
pub(crate) fn default_shininess() -> f32 {
    32.0
}
pub(crate) fn default_height_scale() -> f32 {
    0.1
}
pub(crate) fn default_one() -> f32 {
    1.0
}
pub(crate) fn default_normal_bits() -> u8 {
    8
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileObject {
    pub(crate) mesh: String,
    pub(crate) material: Option<String>,
    pub(crate) path: Option<String>,
    /// glTF objects using the file's materials: a height map that displaces all of them.
    pub(crate) height: Option<String>,
    pub(crate) height_scale: Option<f32>,
    pub(crate) midlevel: Option<f32>,
    pub(crate) size: Option<[f32; 2]>,
    pub(crate) cells: Option<[u32; 2]>,
    pub(crate) uv_repeat: Option<[f32; 2]>,
    pub(crate) radius: Option<f32>,
    pub(crate) minor_radius: Option<f32>,
    pub(crate) length: Option<f32>,
    pub(crate) segments: Option<u32>,
    pub(crate) rings: Option<u32>,
    #[serde(default)]
    pub(crate) translation: [f64; 3],
    #[serde(default)]
    pub(crate) rotation_deg: [f32; 3],
    pub(crate) scale: Option<FileScale>,
    pub(crate) wireframe: Option<String>,
    /// "phong" or "pbr" (default: pbr for glTF materials, phong for the scene's).
    pub(crate) shading: Option<String>,
    /// Overrides the materials' `specular_aa` (glTF objects have no scene material).
    pub(crate) specular_aa: Option<String>,
    pub(crate) tessellation: Option<FileTessellation>,
    /// Compute subdivision (`tessera-subdivide`): `{ mode = "cbt", target_px, max_depth }`.
    pub(crate) subdivision: Option<FileSubdivision>,
    pub(crate) tangents: Option<String>,
    /// Overrides the green-channel convention of a glTF file's normal maps.
    pub(crate) normal_convention: Option<String>,
    /// Heightfields: `"geometry"` (default) derives normals from the displaced triangles;
    /// `"base"` keeps the flat grid's, exactly as the domain stage does.
    pub(crate) normals: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub(crate) enum FileScale {
    Uniform(f32),
    Axes([f32; 3]),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileTessellation {
    pub(crate) mode: Option<String>,
    pub(crate) domain: Option<String>,
    pub(crate) spacing: Option<String>,
    pub(crate) level: Option<f64>,
    pub(crate) outer: Option<Vec<f64>>,
    pub(crate) inner: Option<Vec<f64>>,
    pub(crate) target_px: Option<f32>,
    pub(crate) min_level: Option<f64>,
    pub(crate) max_level: Option<f64>,
    #[serde(default)]
    pub(crate) cull_backfaces: bool,
    #[serde(default = "yes")]
    pub(crate) frustum_cull: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct FileSubdivision {
    pub(crate) mode: Option<String>,
    pub(crate) target_px: Option<f32>,
    pub(crate) max_depth: Option<u32>,
}

pub(crate) fn yes() -> bool {
    true
}
