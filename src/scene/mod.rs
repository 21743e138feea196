//! The scene format (TOML), parsed strictly and validated with errors that name the file, line
//! and key. The reference for every key is docs/scene-format.md.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3, Mat4, Vec2, Vec3};
use tessera_normalmap::Kernel;
use tessera_pipelines::{Domain, LevelMode, NormalMap, Spacing, Wireframe};

/// A serde message in the scene format's words: no internal type names (`struct FileCamera`,
/// `untagged enum FileStrength`), one line.
pub fn map_serde_message(msg: &str) -> String {
    let mut out = msg.replace('\n', " ");
    for (pattern, words) in [
        (
            "data did not match any variant of untagged enum File",
            "the value has none of the accepted forms",
        ),
        ("untagged enum File", "one of the accepted forms"),
        ("struct File", "a table"),
        ("enum File", "one of the accepted values"),
        ("expected u8", "expected a whole number 0..=255"),
        ("expected u16", "expected a whole number ≥ 0"),
        ("expected u32", "expected a whole number ≥ 0"),
        ("expected u64", "expected a whole number ≥ 0"),
        ("expected i32", "expected a whole number"),
        ("expected i64", "expected a whole number"),
        ("expected f32", "expected a number"),
        ("expected f64", "expected a number"),
    ] {
        while let Some(i) = out.find(pattern) {
            let end = out[i + pattern.len()..]
                .find(|c: char| !c.is_ascii_alphanumeric())
                .map(|e| i + pattern.len() + e)
                .unwrap_or(out.len());
            out.replace_range(i..end, words);
        }
    }
    out
}

/// The largest coordinate a scene or a model may give (metres): beyond it, f32 positions lose
/// all precision and matrices overflow.
pub use tessera_mesh::MAX_COORDINATE;

/// The largest image width or height, in scenes and on the command line.
pub const MAX_IMAGE_SIZE: u32 = 8192;

/// Whether `v` is a valid image width or height (1..=[`MAX_IMAGE_SIZE`]).
pub fn valid_image_size(v: u32) -> bool {
    (1..=MAX_IMAGE_SIZE).contains(&v)
}

mod camera;
mod error;
mod file;
mod lights;
mod limits;
mod material;
mod object;
mod parallax;
mod unused;
mod validate;
pub mod view;

use error::line_col;
pub use error::SceneError;
use file::FileScene;
pub use limits::{Budget, BUDGET_KEYS};

/// Checks a parsed scene file against the format and resolves it into a [`Scene`]; its
/// methods live beside the part of the format they check (`validate.rs`, `material.rs`,
/// `object.rs`, `camera.rs`, `lights.rs`, `parallax.rs`, `unused.rs`), and every error names
/// the file, line, column and key.
pub(crate) struct Validator<'a> {
    pub(crate) file: &'a Path,
    pub(crate) src: &'a str,
    pub(crate) dir: PathBuf,
    /// The work budget every load during validation is held to.
    pub(crate) limits: Budget,
}

/// The scene-file name of a texture filter (`normal_filter`, `texture_filter = "…"`).
pub fn filter_name(f: tessera_vk::conv::Filter) -> &'static str {
    use tessera_vk::conv::Filter;
    match f {
        Filter::Nearest => "nearest",
        Filter::Bilinear => "bilinear",
        Filter::Trilinear => "trilinear",
        Filter::Anisotropic(4) => "anisotropic4",
        Filter::Anisotropic(_) => "anisotropic16",
        Filter::Custom { .. } => "gltf",
    }
}

/// A validated scene. Paths are resolved against the scene file's folder.
#[derive(Debug, Clone)]
pub struct Scene {
    pub file: PathBuf,
    pub width: u32,
    pub height: u32,
    /// MSAA samples per pixel (`[render] samples`): 1, 2, 4 or 8; the device must support it.
    pub samples: u32,
    /// Linear RGB.
    pub background: Vec3,
    /// `s_a`: the uniform environment's radiance, or the sky's when `ambient_ground` is set.
    pub ambient: Vec3,
    /// `[render] ambient_ground`: the radiance below the horizon of a sky/ground hemisphere
    /// environment (`None`: uniform).
    pub ambient_ground: Option<Vec3>,
    pub wire_color: Vec3,
    /// `[render] tone_map`, and `exposure` applied before it.
    pub tone_map: tessera_pipelines::gpu::ToneMap,
    pub exposure: f32,
    /// `[render] debug_view`: shown instead of shading (`None`: shaded).
    pub debug_view: Option<tessera_pipelines::gpu::DebugView>,
    /// `[render] environment`: image-based lighting for PBR materials (`None`: `ambient`).
    pub environment: Option<Environment>,
    pub camera: Camera,
    pub lights: Vec<tessera_pipelines::gpu::Light>,
    pub materials: BTreeMap<String, Material>,
    pub objects: Vec<Object>,
    /// The work budget: defaults, then `[limits]`, then `--limit` overrides.
    pub limits: Budget,
}

/// Image-based lighting (`[render] environment`).
#[derive(Debug, Clone, PartialEq)]
pub struct Environment {
    pub source: EnvSource,
    /// Times the map's radiance (`environment_intensity`, default 1).
    pub intensity: f32,
    /// Turns the map about +y, counter-clockwise seen from above (`environment_rotation_deg`).
    pub rotation_deg: f32,
}

/// Where an environment's radiance comes from.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum EnvSource {
    /// The built-in sky, ground and sun (`tessera_ibl::Equirect::procedural`).
    Procedural,
    /// An equirectangular Radiance HDR file.
    File(PathBuf),
}

/// The scene's camera (`[camera]`). Positions are kept in double precision: a scene far from
/// the world origin is rendered relative to the eye ([`Camera::view_relative`]).
#[derive(Debug, Clone, Copy)]
pub struct Camera {
    pub position: DVec3,
    pub target: DVec3,
    pub fov_y_deg: f32,
    pub near: f32,
    pub far: f32,
    /// The world direction that is up on screen (`None`: +Y, or −Z looking straight down).
    pub up: Option<Vec3>,
    /// `Some(h)`: an orthographic camera whose view is `h` metres high.
    pub ortho_height: Option<f32>,
}

impl Camera {
    /// The world up direction of the view.
    fn up(&self) -> Vec3 {
        match self.up {
            Some(u) => u,
            None if self.forward().cross(Vec3::Y).length() < 1e-4 => Vec3::NEG_Z,
            None => Vec3::Y,
        }
    }
    /// The unit direction the camera looks in.
    pub fn forward(&self) -> Vec3 {
        (self.target - self.position).normalize().as_vec3()
    }
    /// The view matrix in world space (right-handed, looking at `target`), in single precision:
    /// far from the origin it loses what [`Camera::view_relative`] keeps.
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.position.as_vec3(), self.target.as_vec3(), self.up())
    }
    /// The view matrix of positions relative to the eye (`world − position`): rotation only,
    /// so that nothing large reaches the GPU however far the scene is from the world origin.
    pub fn view_relative(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(Vec3::ZERO, self.forward(), self.up())
    }
    /// Tessera's projection for a target of `aspect` = width / height.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        match self.ortho_height {
            Some(h) => tessera_pipelines::gpu::projection_orthographic(h, aspect, self.near, self.far),
            None => tessera_pipelines::gpu::projection(self.fov_y_deg.to_radians(), aspect, self.near, self.far),
        }
    }
    /// The projection for a reversed-Z target (depth compare `GREATER`, cleared to 0): near maps
    /// to depth 1; a perspective camera's far plane is at infinity, an orthographic one's at
    /// depth 0.
    pub fn projection_reversed_z(&self, aspect: f32) -> Mat4 {
        match self.ortho_height {
            // Swapping the planes maps near to 1 and far to 0.
            Some(h) => tessera_pipelines::gpu::projection_orthographic(h, aspect, self.far, self.near),
            None => tessera_pipelines::gpu::projection_reversed_z(self.fov_y_deg.to_radians(), aspect, self.near),
        }
    }
}

/// Where a material's normal map comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum NormalSource {
    None,
    /// Derived from the material's height map with `tessera-normalmap`.
    Derive,
    File(PathBuf),
}

/// Strength of a derived normal map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Strength {
    /// `height_scale` over the world size of one height texel, so shading matches the
    /// displaced geometry.
    Auto,
    Value(f32),
}

/// A validated `[materials.<name>]` table.
#[derive(Debug, Clone)]
pub struct Material {
    pub name: String,
    pub albedo: Option<PathBuf>,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub shininess: f32,
    /// glTF-style metallic and roughness, for objects shaded with `shading = "pbr"`.
    pub metallic: f32,
    pub roughness: f32,
    pub ambient: Vec3,
    pub emissive: Vec3,
    pub height: Option<PathBuf>,
    pub height_scale: f32,
    pub midlevel: f32,
    pub displace: bool,
    pub normal: NormalSource,
    pub normal_space: NormalMap,
    pub normal_kernel: Kernel,
    pub normal_strength: Strength,
    pub normal_scale: f32,
    pub normal_map_size: Option<u32>,
    pub normal_bits: u8,
    pub address: tessera_vk::AddressMode,
    /// `normal_filter`: how the normal map is sampled (default anisotropic ×16).
    pub normal_filter: tessera_vk::conv::Filter,
    /// `texture_filter`: how the albedo texture is sampled (default anisotropic ×16).
    pub texture_filter: tessera_vk::conv::Filter,
    pub double_sided: bool,
    /// `back_face_color`: back faces drawn flat in this colour (implies `double_sided`).
    pub back_face_color: Option<Vec3>,
    /// `false` for DirectX-style maps whose green channel points down the image.
    pub normal_green_up: bool,
    /// Per-pixel ray marching in the height map instead of (never with) displacement.
    pub parallax: Option<ParallaxSpec>,
    /// `specular_aa`: the normal map's detail filtered into the specular lobe (docs/scene-format.md).
    pub specular_aa: tessera_pipelines::SpecularAa,
}

/// A material's parallax mapping (`parallax = …` and the `parallax_*` keys).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParallaxSpec {
    pub method: tessera_pipelines::ParallaxMethod,
    /// Ray-march layers: `min` looking straight on, up to `max` at grazing angles.
    pub min_layers: u32,
    pub max_layers: u32,
    /// Binary-search steps after the march (relief only).
    pub relief_steps: u32,
    pub shadows: bool,
    pub depth: bool,
    /// `debug = "parallax_uv"`: write the marched UV as the colour.
    pub debug_uv: bool,
    /// `parallax_lod = "precomputed"`: height samples at the pixel's LOD, from a mip chain;
    /// `"mip0"` (the default): always the full-resolution map.
    pub precomputed_lod: bool,
}

/// Procedural and imported meshes.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshSpec {
    Grid {
        size: Vec2,
        cells: [u32; 2],
        uv_repeat: Vec2,
    },
    /// A grid displaced on the CPU by the material's height map: real geometry, or (with
    /// `base_normals`) the domain stage's output computed ahead of time.
    Heightfield {
        size: Vec2,
        cells: [u32; 2],
        uv_repeat: Vec2,
        base_normals: bool,
    },
    Cube {
        size: f32,
    },
    Sphere {
        radius: f32,
        segments: u32,
        rings: u32,
    },
    Torus {
        radius: f32,
        minor_radius: f32,
        segments: u32,
        rings: u32,
    },
    Cylinder {
        radius: f32,
        length: f32,
        segments: u32,
    },
    Gltf {
        path: PathBuf,
    },
}

impl MeshSpec {
    /// The procedural solids' meshes (cube, sphere, torus, cylinder); `None` for grids, height
    /// fields and glTF files, which need more than the description.
    pub fn generated_solid(&self) -> Option<tessera_mesh::Mesh> {
        use tessera_mesh::generate as g;
        Some(match self {
            MeshSpec::Cube { size } => g::cube(*size),
            MeshSpec::Sphere {
                radius,
                segments,
                rings,
            } => g::uv_sphere(*radius, *segments, *rings),
            MeshSpec::Torus {
                radius,
                minor_radius,
                segments,
                rings,
            } => g::torus(*radius, *minor_radius, *segments, *rings),
            MeshSpec::Cylinder {
                radius,
                length,
                segments,
            } => g::cylinder(*radius, *length, *segments),
            MeshSpec::Grid { .. } | MeshSpec::Heightfield { .. } | MeshSpec::Gltf { .. } => return None,
        })
    }
}

/// `subdivision = { mode = "cbt", target_px, max_depth }`: the grid becomes the leaves of a
/// longest-edge bisection kept in a concurrent binary tree, split and merged every frame in
/// compute passes until each leaf's longest edge spans at most `target_px` pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubdivisionSpec {
    pub target_px: f32,
    /// The deepest level a leaf may reach (`tessera_cbt::MIN_DEPTH..=MAX_DEPTH`).
    pub max_depth: u32,
}

impl SubdivisionSpec {
    /// The target when none is given (the example).
    pub const DEFAULT_TARGET_PX: f32 = 4.0;
    /// The depth when none is given: a 6 MiB heap, 1 px leaves on a 4 km terrain near the eye.
    pub const DEFAULT_MAX_DEPTH: u32 = 24;
}

/// Tessellation settings as given (levels are checked against the device when rendering).
#[derive(Debug, Clone, PartialEq)]
pub struct TessellationSpec {
    pub mode: LevelMode,
    pub domain: Domain,
    pub spacing: Spacing,
    /// Raw outer levels (4 for quads, 3 for triangles) and inner (2 or 1), fixed mode.
    pub outer: Vec<f64>,
    pub inner: Vec<f64>,
    pub target_px: f32,
    pub min_level: f64,
    pub max_level: f64,
    pub cull_backfaces: bool,
    pub frustum_cull: bool,
    /// `objects[i].tessellation`, for messages.
    pub key: String,
}

/// A validated `[[objects]]` entry.
#[derive(Debug, Clone)]
pub struct Object {
    pub index: usize,
    pub mesh: MeshSpec,
    /// `None` only for glTF objects, which bring their own materials.
    pub material: Option<String>,
    /// Object to world, in double precision (see [`Camera`]).
    pub transform: DMat4,
    pub wireframe: Wireframe,
    pub tessellation: Option<TessellationSpec>,
    /// Compute subdivision of a grid instead of a mesh (never with `tessellation`).
    pub subdivision: Option<SubdivisionSpec>,
    pub tangent_method: tessera_mesh::tangents::Method,
    /// For glTF objects: `Some(false)` reads their normal maps as DirectX (green down).
    pub normal_green_up: Option<bool>,
    /// `shading = "phong" | "pbr"`; `None`: pbr for glTF materials, phong for the scene's.
    pub shading: Option<Shading>,
    /// `specular_aa` on the object: overrides its materials' (glTF objects' only way to set it).
    pub specular_aa: Option<tessera_pipelines::SpecularAa>,
    /// `height = "…"` on a glTF object that uses the file's materials: displacement for all of
    /// them (height map, scale in metres, midlevel).
    pub gltf_height: Option<(PathBuf, f32, f32)>,
}

/// Which lighting model an object is shaded with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shading {
    /// The lecture's full Phong term.
    Phong,
    /// glTF 2.0's metallic-roughness BRDF with a uniform environment (the ambient light).
    Pbr,
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        Self::load_with_limits(path, &[])
    }

    /// Reads and validates a scene file, with `--limit KEY=N` overrides of its `[limits]`.
    pub fn load_with_limits(path: &Path, overrides: &[(String, u64)]) -> Result<Scene, SceneError> {
        let src = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: path.to_path_buf(),
            line: None,
            column: None,
            key: String::new(),
            message: format!("cannot read the scene file: {e}"),
        })?;
        Self::parse_with_limits(path, &src, overrides)
    }

    /// Parses scene text as if read from `path` (for relative paths and messages).
    pub fn parse(path: &Path, src: &str) -> Result<Scene, SceneError> {
        Self::parse_with_limits(path, src, &[])
    }

    /// [`Scene::parse`], with `--limit KEY=N` overrides applied over the file's `[limits]`.
    pub fn parse_with_limits(path: &Path, src: &str, overrides: &[(String, u64)]) -> Result<Scene, SceneError> {
        let syntax = |e: toml::de::Error, key: String| {
            let (line, column) = e
                .span()
                .map(|r| {
                    let (l, c) = line_col(src, r.start);
                    (Some(l), Some(c))
                })
                .unwrap_or((None, None));
            let msg = map_serde_message(e.message().trim());
            SceneError {
                file: path.to_path_buf(),
                line,
                column,
                key,
                message: format!("{msg}; see docs/scene-format.md"),
            }
        };
        let de = toml::Deserializer::parse(src).map_err(|e| syntax(e, String::new()))?;
        let file: FileScene = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = e.path().to_string();
            let key = if key == "." { String::new() } else { key };
            syntax(e.into_inner(), key)
        })?;
        let mut ctx = Validator {
            file: path,
            src,
            dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
            limits: Budget::default(),
        };
        ctx.limits = ctx.budget(&file.limits, overrides)?;
        ctx.validate(file)
    }
}

#[cfg(test)]
mod tests;
