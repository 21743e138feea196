//! The scene format (TOML), parsed strictly and validated with errors that name the file, line
//! and key. The reference for every key is the README's "Scene format" section.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::{EulerRot, Mat4, Quat, Vec2, Vec3};
use serde::Deserialize;
use tessera_normalmap::Kernel;
use tessera_pipelines::{Domain, LevelMode, NormalMap, Spacing, Wireframe};

/// A scene-file error: what, where, and how to fix it.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    pub file: PathBuf,
    pub line: Option<usize>,
    pub column: Option<usize>,
    /// Key path, e.g. `materials.paving.shininess`.
    pub key: String,
    pub message: String,
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
            if let Some(c) = self.column {
                write!(f, ":{c}")?;
            }
        }
        if !self.key.is_empty() {
            write!(f, ": {}", self.key)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for SceneError {}

// ---------------------------------------------------------------------------------------------
// The file as written. `deny_unknown_fields` everywhere: a misspelt key is an error, not a no-op.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileScene {
    #[serde(default)]
    render: FileRender,
    camera: FileCamera,
    #[serde(default)]
    lights: Vec<FileLight>,
    #[serde(default)]
    materials: BTreeMap<String, FileMaterial>,
    #[serde(default)]
    objects: Vec<FileObject>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileRender {
    #[serde(default = "default_width")]
    width: u32,
    #[serde(default = "default_height")]
    height: u32,
    #[serde(default = "default_background")]
    background: [f32; 3],
    #[serde(default = "default_ambient")]
    ambient: [f32; 3],
    #[serde(default = "default_wire_color")]
    wire_color: [f32; 3],
}

impl Default for FileRender {
    fn default() -> Self {
        FileRender {
            width: default_width(),
            height: default_height(),
            background: default_background(),
            ambient: default_ambient(),
            wire_color: default_wire_color(),
        }
    }
}

fn default_width() -> u32 {
    960
}
fn default_height() -> u32 {
    540
}
fn default_background() -> [f32; 3] {
    [0.02, 0.022, 0.03]
}
fn default_ambient() -> [f32; 3] {
    [0.12, 0.12, 0.12]
}
fn default_wire_color() -> [f32; 3] {
    [0.95, 0.95, 0.95]
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileCamera {
    position: [f32; 3],
    target: [f32; 3],
    #[serde(default = "default_fov")]
    fov_y_deg: f32,
    #[serde(default = "default_near")]
    near: f32,
    #[serde(default = "default_far")]
    far: f32,
}
fn default_fov() -> f32 {
    45.0
}
fn default_near() -> f32 {
    0.05
}
fn default_far() -> f32 {
    200.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileLight {
    position: [f32; 3],
    #[serde(default = "ones")]
    color: [f32; 3],
    /// Defaults to `color`.
    specular: Option<[f32; 3]>,
}

fn ones() -> [f32; 3] {
    [1.0; 3]
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum FileNormalMap {
    Name(String),
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum FileStrength {
    Number(f32),
    Auto(String),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileMaterial {
    albedo: Option<String>,
    #[serde(default = "ones")]
    diffuse: [f32; 3],
    #[serde(default = "default_specular")]
    specular: [f32; 3],
    #[serde(default = "default_shininess")]
    shininess: f32,
    #[serde(default = "ones")]
    ambient: [f32; 3],
    #[serde(default)]
    emissive: [f32; 3],
    height: Option<String>,
    #[serde(default = "default_height_scale")]
    height_scale: f32,
    #[serde(default)]
    midlevel: f32,
    #[serde(default)]
    displace: bool,
    normal_map: Option<FileNormalMap>,
    normal_space: Option<String>,
    normal_kernel: Option<String>,
    normal_strength: Option<FileStrength>,
    #[serde(default = "default_one")]
    normal_scale: f32,
    normal_map_size: Option<u32>,
    #[serde(default = "default_normal_bits")]
    normal_bits: u8,
    address: Option<String>,
    normal_convention: Option<String>,
    #[serde(default)]
    double_sided: bool,
}

fn default_specular() -> [f32; 3] {
    [0.25; 3]
}
fn default_shininess() -> f32 {
    32.0
}
fn default_height_scale() -> f32 {
    0.1
}
fn default_one() -> f32 {
    1.0
}
fn default_normal_bits() -> u8 {
    8
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileObject {
    mesh: String,
    material: Option<String>,
    path: Option<String>,
    size: Option<[f32; 2]>,
    cells: Option<[u32; 2]>,
    uv_repeat: Option<[f32; 2]>,
    radius: Option<f32>,
    minor_radius: Option<f32>,
    length: Option<f32>,
    segments: Option<u32>,
    rings: Option<u32>,
    #[serde(default)]
    translation: [f32; 3],
    #[serde(default)]
    rotation_deg: [f32; 3],
    scale: Option<FileScale>,
    wireframe: Option<String>,
    tessellation: Option<FileTessellation>,
    tangents: Option<String>,
    /// Overrides the green-channel convention of a glTF file's normal maps.
    normal_convention: Option<String>,
    /// Heightfields: `"geometry"` (default) derives normals from the displaced triangles;
    /// `"base"` keeps the flat grid's, exactly as the domain stage does.
    normals: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum FileScale {
    Uniform(f32),
    Axes([f32; 3]),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileTessellation {
    mode: Option<String>,
    domain: Option<String>,
    spacing: Option<String>,
    level: Option<f64>,
    outer: Option<Vec<f64>>,
    inner: Option<Vec<f64>>,
    target_px: Option<f32>,
    min_level: Option<f64>,
    max_level: Option<f64>,
    #[serde(default)]
    cull_backfaces: bool,
    #[serde(default = "yes")]
    frustum_cull: bool,
}

fn yes() -> bool {
    true
}

// ---------------------------------------------------------------------------------------------
// The validated scene.

/// A validated scene. Paths are resolved against the scene file's folder.
#[derive(Debug, Clone)]
pub struct Scene {
    pub file: PathBuf,
    pub width: u32,
    pub height: u32,
    /// Linear RGB.
    pub background: Vec3,
    /// `s_a`.
    pub ambient: Vec3,
    pub wire_color: Vec3,
    pub camera: Camera,
    pub lights: Vec<tessera_pipelines::gpu::Light>,
    pub materials: BTreeMap<String, Material>,
    pub objects: Vec<Object>,
}

#[derive(Debug, Clone, Copy)]
pub struct Camera {
    pub position: Vec3,
    pub target: Vec3,
    pub fov_y_deg: f32,
    pub near: f32,
    pub far: f32,
}

impl Camera {
    pub fn view(&self) -> Mat4 {
        let up = if (self.target - self.position).normalize().cross(Vec3::Y).length() < 1e-4 {
            Vec3::NEG_Z
        } else {
            Vec3::Y
        };
        glam::camera::rh::view::look_at_mat4(self.position, self.target, up)
    }
    pub fn projection(&self, aspect: f32) -> Mat4 {
        tessera_pipelines::gpu::projection(self.fov_y_deg.to_radians(), aspect, self.near, self.far)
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

#[derive(Debug, Clone)]
pub struct Material {
    pub name: String,
    pub albedo: Option<PathBuf>,
    pub diffuse: Vec3,
    pub specular: Vec3,
    pub shininess: f32,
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
    pub double_sided: bool,
    /// `false` for DirectX-style maps whose green channel points down the image.
    pub normal_green_up: bool,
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

#[derive(Debug, Clone)]
pub struct Object {
    pub index: usize,
    pub mesh: MeshSpec,
    /// `None` only for glTF objects, which bring their own materials.
    pub material: Option<String>,
    pub transform: Mat4,
    pub wireframe: Wireframe,
    pub tessellation: Option<TessellationSpec>,
    pub tangent_method: tessera_mesh::tangents::Method,
    /// For glTF objects: `Some(false)` reads their normal maps as DirectX (green down).
    pub normal_green_up: Option<bool>,
}

// ---------------------------------------------------------------------------------------------
// Locating keys in the source for line numbers.

enum Seg<'a> {
    Key(&'a str),
    Index(usize),
}

fn parse_path(path: &str) -> Vec<Seg<'_>> {
    let mut segs = Vec::new();
    for part in path.split('.') {
        let (name, rest) = part.split_once('[').unwrap_or((part, ""));
        if !name.is_empty() {
            segs.push(Seg::Key(name));
        }
        for idx in rest.split('[') {
            if let Ok(i) = idx.trim_end_matches(']').parse() {
                segs.push(Seg::Index(i));
            }
        }
    }
    segs
}

fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let before = &src[..offset.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map(|l| l.chars().count()).unwrap_or(0) + 1;
    (line, col)
}

/// The span of the deepest existing value along `path` (so a missing key points at its table).
fn locate(src: &str, path: &str) -> Option<std::ops::Range<usize>> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(src).ok()?;
    let mut span = None;
    let mut table: Option<&DeTable<'_>> = Some(root.get_ref());
    let mut array: Option<&[toml::Spanned<DeValue<'_>>]> = None;
    for seg in parse_path(path) {
        let value = match (seg, table, array) {
            (Seg::Key(k), Some(t), _) => t.iter().find(|(key, _)| key.get_ref() == k).map(|(key, v)| {
                span = Some(key.span());
                v
            }),
            (Seg::Index(i), _, Some(a)) => a.get(i),
            _ => None,
        };
        let Some(v) = value else { break };
        if !matches!(v.get_ref(), DeValue::Table(_)) {
            span = Some(v.span());
        }
        table = None;
        array = None;
        match v.get_ref() {
            DeValue::Table(t) => table = Some(t),
            DeValue::Array(a) => array = Some(&a[..]),
            _ => {}
        }
    }
    span
}

struct Ctx<'a> {
    file: &'a Path,
    src: &'a str,
    dir: PathBuf,
}

impl Ctx<'_> {
    fn err(&self, key: impl Into<String>, message: impl Into<String>) -> SceneError {
        let key = key.into();
        let (line, column) = match locate(self.src, &key) {
            Some(r) => {
                let (l, c) = line_col(self.src, r.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        SceneError {
            file: self.file.to_path_buf(),
            line,
            column,
            key,
            message: message.into(),
        }
    }

    fn path(&self, key: &str, rel: &str) -> Result<PathBuf, SceneError> {
        let p = self.dir.join(rel);
        if !p.is_file() {
            return Err(self.err(
                key,
                format!(
                    "file {} does not exist; paths are relative to the scene file",
                    p.display()
                ),
            ));
        }
        Ok(p)
    }

    fn color(&self, key: &str, c: [f32; 3]) -> Result<Vec3, SceneError> {
        if c.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err(self.err(
                key,
                format!("{c:?} is not a colour; use three finite values ≥ 0 (linear RGB)"),
            ));
        }
        Ok(Vec3::from(c))
    }

    fn finite3(&self, key: &str, c: [f32; 3]) -> Result<Vec3, SceneError> {
        if c.iter().any(|v| !v.is_finite()) {
            return Err(self.err(key, format!("{c:?} has a non-finite value")));
        }
        Ok(Vec3::from(c))
    }

    fn choice<T: Copy>(&self, key: &str, value: &str, options: &[(&str, T)]) -> Result<T, SceneError> {
        options
            .iter()
            .find(|(n, _)| *n == value)
            .map(|(_, v)| *v)
            .ok_or_else(|| {
                let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
                self.err(key, format!("{value:?} is not one of {}", names.join(", ")))
            })
    }
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let src = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: path.to_path_buf(),
            line: None,
            column: None,
            key: String::new(),
            message: format!("cannot read the scene file: {e}"),
        })?;
        Self::parse(path, &src)
    }

    /// Parses scene text as if read from `path` (for relative paths and messages).
    pub fn parse(path: &Path, src: &str) -> Result<Scene, SceneError> {
        let syntax = |e: toml::de::Error, key: String| {
            let (line, column) = e
                .span()
                .map(|r| {
                    let (l, c) = line_col(src, r.start);
                    (Some(l), Some(c))
                })
                .unwrap_or((None, None));
            let msg = e.message().trim().replace('\n', " ");
            SceneError {
                file: path.to_path_buf(),
                line,
                column,
                key,
                message: format!("{msg}; see the README's scene format"),
            }
        };
        let de = toml::Deserializer::parse(src).map_err(|e| syntax(e, String::new()))?;
        let file: FileScene = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = e.path().to_string();
            let key = if key == "." { String::new() } else { key };
            syntax(e.into_inner(), key)
        })?;
        let ctx = Ctx {
            file: path,
            src,
            dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        };
        ctx.validate(file)
    }
}

impl Ctx<'_> {
    fn validate(&self, f: FileScene) -> Result<Scene, SceneError> {
        let r = &f.render;
        for (k, v) in [("render.width", r.width), ("render.height", r.height)] {
            if v == 0 || v > 8192 {
                return Err(self.err(k, format!("{v} is outside 1..=8192 pixels")));
            }
        }
        let c = &f.camera;
        let camera = Camera {
            position: self.finite3("camera.position", c.position)?,
            target: self.finite3("camera.target", c.target)?,
            fov_y_deg: c.fov_y_deg,
            near: c.near,
            far: c.far,
        };
        if !(c.fov_y_deg > 0.5 && c.fov_y_deg < 179.0) {
            return Err(self.err(
                "camera.fov_y_deg",
                format!("{} is outside 0.5..179 degrees", c.fov_y_deg),
            ));
        }
        if !(c.near > 0.0 && c.near.is_finite()) {
            return Err(self.err("camera.near", format!("{} must be a positive distance", c.near)));
        }
        if !(c.far > c.near && c.far.is_finite()) {
            return Err(self.err(
                "camera.far",
                format!("{} must be finite and beyond near ({})", c.far, c.near),
            ));
        }
        if (camera.target - camera.position).length() < 1e-6 {
            return Err(self.err(
                "camera.target",
                "equals camera.position; the camera must look somewhere",
            ));
        }
        if f.lights.len() > tessera_pipelines::gpu::MAX_LIGHTS {
            return Err(self.err(
                "lights",
                format!(
                    "{} lights given; at most {} are supported",
                    f.lights.len(),
                    tessera_pipelines::gpu::MAX_LIGHTS
                ),
            ));
        }
        let mut lights = Vec::new();
        for (i, l) in f.lights.iter().enumerate() {
            let color = self.color(&format!("lights[{i}].color"), l.color)?;
            lights.push(tessera_pipelines::gpu::Light {
                position: self.finite3(&format!("lights[{i}].position"), l.position)?,
                diffuse: color,
                specular: match l.specular {
                    Some(s) => self.color(&format!("lights[{i}].specular"), s)?,
                    None => color,
                },
            });
        }
        let mut materials = BTreeMap::new();
        for (name, m) in &f.materials {
            materials.insert(name.clone(), self.material(name, m)?);
        }
        let mut objects = Vec::new();
        for (i, o) in f.objects.iter().enumerate() {
            objects.push(self.object(i, o, &materials)?);
        }
        if objects.is_empty() {
            return Err(self.err("objects", "the scene has no [[objects]]; add at least one"));
        }
        Ok(Scene {
            file: self.file.to_path_buf(),
            width: r.width,
            height: r.height,
            background: self.color("render.background", r.background)?,
            ambient: self.color("render.ambient", r.ambient)?,
            wire_color: self.color("render.wire_color", r.wire_color)?,
            camera,
            lights,
            materials,
            objects,
        })
    }

    fn material(&self, name: &str, m: &FileMaterial) -> Result<Material, SceneError> {
        let k = |field: &str| format!("materials.{name}.{field}");
        if !(m.shininess >= 1.0 && m.shininess <= 10000.0) {
            return Err(self.err(k("shininess"), format!("{} is outside 1..=10000", m.shininess)));
        }
        if !m.height_scale.is_finite() {
            return Err(self.err(k("height_scale"), "must be a finite number of metres"));
        }
        if !m.midlevel.is_finite() {
            return Err(self.err(k("midlevel"), "must be finite"));
        }
        if !(m.normal_scale.is_finite()) {
            return Err(self.err(k("normal_scale"), "must be finite"));
        }
        let albedo = m.albedo.as_deref().map(|p| self.path(&k("albedo"), p)).transpose()?;
        let height = m.height.as_deref().map(|p| self.path(&k("height"), p)).transpose()?;
        let normal = match &m.normal_map {
            None => NormalSource::None,
            Some(FileNormalMap::Name(s)) if s == "none" => NormalSource::None,
            Some(FileNormalMap::Name(s)) if s == "derive" => {
                if height.is_none() {
                    return Err(self.err(
                        k("normal_map"),
                        "\"derive\" needs a height map; add `height = \"…png\"`",
                    ));
                }
                NormalSource::Derive
            }
            Some(FileNormalMap::Name(p)) => NormalSource::File(self.path(&k("normal_map"), p)?),
        };
        if m.displace && height.is_none() {
            return Err(self.err(
                k("displace"),
                "displacement needs a height map; add `height = \"…png\"`",
            ));
        }
        let normal_space = match m.normal_space.as_deref() {
            None => NormalMap::Tangent,
            Some(s) => self.choice(
                &k("normal_space"),
                s,
                &[("tangent", NormalMap::Tangent), ("object", NormalMap::Object)],
            )?,
        };
        let normal_kernel = match m.normal_kernel.as_deref() {
            None => Kernel::Sobel,
            Some(s) => s.parse().map_err(|_| {
                self.err(
                    k("normal_kernel"),
                    format!("{s:?} is not one of central, sobel, scharr, prewitt, sobel5"),
                )
            })?,
        };
        let normal_strength = match &m.normal_strength {
            None => Strength::Auto,
            Some(FileStrength::Auto(s)) if s == "auto" => Strength::Auto,
            Some(FileStrength::Auto(s)) => {
                return Err(self.err(k("normal_strength"), format!("{s:?} is neither \"auto\" nor a number")))
            }
            Some(FileStrength::Number(v)) => {
                if !(v.is_finite() && *v >= 0.0 && *v <= tessera_normalmap::MAX_STRENGTH) {
                    return Err(self.err(k("normal_strength"), format!("{v} must be a finite number in 0..=1e9")));
                }
                Strength::Value(*v)
            }
        };
        if let Some(s) = m.normal_map_size {
            if !(1..=16384).contains(&s) {
                return Err(self.err(k("normal_map_size"), format!("{s} is outside 1..=16384")));
            }
        }
        if m.normal_bits != 8 && m.normal_bits != 16 {
            return Err(self.err(k("normal_bits"), format!("{} must be 8 or 16", m.normal_bits)));
        }
        let address = match m.address.as_deref() {
            None => tessera_vk::AddressMode::Repeat,
            Some(s) => self.choice(
                &k("address"),
                s,
                &[
                    ("repeat", tessera_vk::AddressMode::Repeat),
                    ("clamp", tessera_vk::AddressMode::Clamp),
                ],
            )?,
        };
        let normal_green_up = match m.normal_convention.as_deref() {
            None => true,
            Some(c) => self.choice(&k("normal_convention"), c, &[("opengl", true), ("directx", false)])?,
        };
        Ok(Material {
            normal_green_up,
            name: name.to_string(),
            albedo,
            diffuse: self.color(&k("diffuse"), m.diffuse)?,
            specular: self.color(&k("specular"), m.specular)?,
            shininess: m.shininess,
            ambient: self.color(&k("ambient"), m.ambient)?,
            emissive: self.color(&k("emissive"), m.emissive)?,
            height,
            height_scale: m.height_scale,
            midlevel: m.midlevel,
            displace: m.displace,
            normal,
            normal_space,
            normal_kernel,
            normal_strength,
            normal_scale: m.normal_scale,
            normal_map_size: m.normal_map_size,
            normal_bits: m.normal_bits,
            address,
            double_sided: m.double_sided,
        })
    }

    fn object(&self, i: usize, o: &FileObject, materials: &BTreeMap<String, Material>) -> Result<Object, SceneError> {
        let k = |field: &str| format!("objects[{i}].{field}");
        let size = o.size.unwrap_or([2.0, 2.0]);
        if size.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(self.err(k("size"), format!("{size:?} must be two positive lengths")));
        }
        let cells = o.cells.unwrap_or([1, 1]);
        if cells.iter().any(|c| *c == 0 || *c > 4096) {
            return Err(self.err(k("cells"), format!("{cells:?} must be two counts in 1..=4096")));
        }
        let uv_repeat = o.uv_repeat.unwrap_or([1.0, 1.0]);
        if uv_repeat.iter().any(|s| !(s.is_finite() && *s != 0.0)) {
            return Err(self.err(
                k("uv_repeat"),
                format!("{uv_repeat:?} must be two finite, non-zero repeats"),
            ));
        }
        let positive = |field: &str, v: Option<f32>, default: f32| -> Result<f32, SceneError> {
            let v = v.unwrap_or(default);
            if !(v.is_finite() && v > 0.0) {
                return Err(self.err(k(field), format!("{v} must be a positive length")));
            }
            Ok(v)
        };
        let count = |field: &str, v: Option<u32>, default: u32| -> Result<u32, SceneError> {
            let v = v.unwrap_or(default);
            if !(3..=4096).contains(&v) {
                return Err(self.err(k(field), format!("{v} is outside 3..=4096")));
            }
            Ok(v)
        };
        let (size, uv_repeat) = (Vec2::from(size), Vec2::from(uv_repeat));
        let mesh = match o.mesh.as_str() {
            "grid" => MeshSpec::Grid { size, cells, uv_repeat },
            "quad" => MeshSpec::Grid {
                size,
                cells: [1, 1],
                uv_repeat,
            },
            "heightfield" => MeshSpec::Heightfield {
                size,
                cells,
                uv_repeat,
                base_normals: match o.normals.as_deref() {
                    None => false,
                    Some(n) => self.choice(&k("normals"), n, &[("geometry", false), ("base", true)])?,
                },
            },
            "cube" => MeshSpec::Cube {
                size: positive("size", o.size.map(|s| s[0]), 1.0)?,
            },
            "sphere" => MeshSpec::Sphere {
                radius: positive("radius", o.radius, 1.0)?,
                segments: count("segments", o.segments, 64)?,
                rings: count("rings", o.rings, 32)?,
            },
            "torus" => MeshSpec::Torus {
                radius: positive("radius", o.radius, 1.0)?,
                minor_radius: positive("minor_radius", o.minor_radius, 0.3)?,
                segments: count("segments", o.segments, 64)?,
                rings: count("rings", o.rings, 32)?,
            },
            "cylinder" => MeshSpec::Cylinder {
                radius: positive("radius", o.radius, 0.5)?,
                length: positive("length", o.length, 1.0)?,
                segments: count("segments", o.segments, 64)?,
            },
            "gltf" => {
                let p = o
                    .path
                    .as_deref()
                    .ok_or_else(|| self.err(k("mesh"), "mesh = \"gltf\" needs `path = \"model.gltf\"`"))?;
                MeshSpec::Gltf {
                    path: self.path(&k("path"), p)?,
                }
            }
            other => {
                return Err(self.err(
                    k("mesh"),
                    format!("{other:?} is not one of grid, quad, heightfield, cube, sphere, torus, cylinder, gltf"),
                ))
            }
        };
        if o.normals.is_some() && !matches!(mesh, MeshSpec::Heightfield { .. }) {
            return Err(self.err(k("normals"), "only mesh = \"heightfield\" takes `normals`"));
        }
        if o.path.is_some() && !matches!(mesh, MeshSpec::Gltf { .. }) {
            return Err(self.err(k("path"), "only mesh = \"gltf\" reads a path"));
        }
        let material = match &o.material {
            Some(name) => {
                if !materials.contains_key(name) {
                    let known: Vec<&String> = materials.keys().collect();
                    return Err(self.err(k("material"), format!("no material named {name:?}; defined: {known:?}")));
                }
                Some(name.clone())
            }
            None if matches!(mesh, MeshSpec::Gltf { .. }) => None,
            None => return Err(self.err(k("material"), "every non-glTF object needs `material = \"name\"`")),
        };
        let mat = material.as_ref().and_then(|m| materials.get(m));
        if matches!(mesh, MeshSpec::Heightfield { .. }) && mat.is_none_or(|m| m.height.is_none()) {
            return Err(self.err(
                k("mesh"),
                "a heightfield is displaced by its material's height map; give the material `height = \"…\"`",
            ));
        }
        let scale = match o.scale {
            None => Vec3::ONE,
            Some(FileScale::Uniform(s)) => Vec3::splat(s),
            Some(FileScale::Axes(a)) => Vec3::from(a),
        };
        if scale.to_array().iter().any(|s| !s.is_finite() || *s == 0.0) {
            return Err(self.err(k("scale"), format!("{scale:?} must be finite and non-zero")));
        }
        let rot = self.finite3(&k("rotation_deg"), o.rotation_deg)?;
        let rotation = Quat::from_euler(
            EulerRot::XYZ,
            rot.x.to_radians(),
            rot.y.to_radians(),
            rot.z.to_radians(),
        );
        let transform =
            Mat4::from_scale_rotation_translation(scale, rotation, self.finite3(&k("translation"), o.translation)?);
        let wireframe = match o.wireframe.as_deref() {
            None => Wireframe::Off,
            Some(s) => self.choice(
                &k("wireframe"),
                s,
                &[
                    ("off", Wireframe::Off),
                    ("only", Wireframe::Only),
                    ("overlay", Wireframe::Overlay),
                ],
            )?,
        };
        let tangent_method = match o.tangents.as_deref() {
            None => tessera_mesh::tangents::Method::Mikktspace,
            Some(s) => self.choice(
                &k("tangents"),
                s,
                &[
                    ("lecture", tessera_mesh::tangents::Method::Lecture),
                    ("mikktspace", tessera_mesh::tangents::Method::Mikktspace),
                ],
            )?,
        };
        let quads_ok = matches!(mesh, MeshSpec::Grid { .. });
        let tessellation = match &o.tessellation {
            Some(t) => Some(self.tessellation(&k("tessellation"), t, quads_ok)?),
            // Displacement needs tessellation: default to adaptive levels.
            None if mat.is_some_and(|m| m.displace) && !matches!(mesh, MeshSpec::Heightfield { .. }) => {
                log::info!("objects[{i}]: material displaces, so the object is tessellated adaptively (8 px edges)");
                Some(TessellationSpec {
                    mode: LevelMode::Adaptive,
                    domain: if quads_ok { Domain::Quads } else { Domain::Triangles },
                    spacing: Spacing::FractionalOdd,
                    outer: vec![],
                    inner: vec![],
                    target_px: 8.0,
                    min_level: 1.0,
                    max_level: 64.0,
                    cull_backfaces: false,
                    frustum_cull: true,
                    key: k("tessellation"),
                })
            }
            None => None,
        };
        if tessellation.is_some() && matches!(mesh, MeshSpec::Heightfield { .. }) {
            return Err(self.err(
                k("tessellation"),
                "a heightfield is already displaced on the CPU; use mesh = \"grid\" to tessellate",
            ));
        }
        let normal_green_up = match o.normal_convention.as_deref() {
            None => None,
            Some(c) => Some(self.choice(&k("normal_convention"), c, &[("opengl", true), ("directx", false)])?),
        };
        if normal_green_up.is_some() && !matches!(mesh, MeshSpec::Gltf { .. }) {
            return Err(self.err(
                k("normal_convention"),
                "applies to glTF objects; set it on the material instead",
            ));
        }
        Ok(Object {
            normal_green_up,
            index: i,
            mesh,
            material,
            transform,
            wireframe,
            tessellation,
            tangent_method,
        })
    }

    fn tessellation(&self, key: &str, t: &FileTessellation, quads_ok: bool) -> Result<TessellationSpec, SceneError> {
        let k = |f: &str| format!("{key}.{f}");
        let mode = match t.mode.as_deref() {
            None if t.target_px.is_some() => LevelMode::Adaptive,
            None => LevelMode::Fixed,
            Some(s) => self.choice(
                &k("mode"),
                s,
                &[("fixed", LevelMode::Fixed), ("adaptive", LevelMode::Adaptive)],
            )?,
        };
        let domain = match t.domain.as_deref() {
            None if quads_ok => Domain::Quads,
            None => Domain::Triangles,
            Some(s) => self.choice(
                &k("domain"),
                s,
                &[("quads", Domain::Quads), ("triangles", Domain::Triangles)],
            )?,
        };
        if domain == Domain::Quads && !quads_ok {
            return Err(self.err(
                k("domain"),
                "quad patches come only from grid and quad meshes; use domain = \"triangles\"",
            ));
        }
        let spacing = match t.spacing.as_deref() {
            None => Spacing::Equal,
            Some(s) => self.choice(
                &k("spacing"),
                s,
                &[
                    ("equal", Spacing::Equal),
                    ("fractional_odd", Spacing::FractionalOdd),
                    ("fractional_even", Spacing::FractionalEven),
                ],
            )?,
        };
        let nan_check = |field: &str, v: f64| -> Result<(), SceneError> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(self.err(
                    k(field),
                    format!("{v} is not a number; use a level between 1 and the device's maximum (64 on lavapipe)"),
                ))
            }
        };
        let (no, ni) = match domain {
            Domain::Quads => (4, 2),
            Domain::Triangles => (3, 1),
        };
        let level = t.level.unwrap_or(1.0);
        if let Some(l) = t.level {
            nan_check("level", l)?;
        }
        let outer = t.outer.clone().unwrap_or_else(|| vec![level; no]);
        let inner = t.inner.clone().unwrap_or_else(|| vec![level; ni]);
        if outer.len() != no {
            return Err(self.err(
                k("outer"),
                format!(
                    "{} levels given; {:?} patches have {no} outer levels",
                    outer.len(),
                    domain
                ),
            ));
        }
        if inner.len() != ni {
            return Err(self.err(
                k("inner"),
                format!(
                    "{} levels given; {:?} patches have {ni} inner levels",
                    inner.len(),
                    domain
                ),
            ));
        }
        for (j, v) in outer.iter().enumerate() {
            nan_check(&format!("outer[{j}]"), *v)?;
        }
        for (j, v) in inner.iter().enumerate() {
            nan_check(&format!("inner[{j}]"), *v)?;
        }
        let target_px = t.target_px.unwrap_or(8.0);
        if !(target_px.is_finite() && target_px >= 0.25) {
            return Err(self.err(k("target_px"), format!("{target_px} must be at least 0.25 pixels")));
        }
        let min_level = t.min_level.unwrap_or(1.0);
        let max_level = t.max_level.unwrap_or(64.0);
        nan_check("min_level", min_level)?;
        nan_check("max_level", max_level)?;
        if max_level < min_level {
            return Err(self.err(k("max_level"), format!("{max_level} is below min_level {min_level}")));
        }
        Ok(TessellationSpec {
            mode,
            domain,
            spacing,
            outer,
            inner,
            target_px,
            min_level,
            max_level,
            cull_backfaces: t.cull_backfaces,
            frustum_cull: t.frustum_cull,
            key: key.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(src: &str) -> Result<Scene, SceneError> {
        Scene::parse(Path::new("/nonexistent/scene.toml"), src)
    }

    const MIN: &str = "[camera]\nposition = [0, 1, 3]\ntarget = [0, 0, 0]\n[materials.m]\n[[objects]]\nmesh = \"grid\"\nmaterial = \"m\"\n";

    #[test]
    fn minimal_scene_parses() {
        let s = parse(MIN).unwrap();
        assert_eq!(s.objects.len(), 1);
        assert_eq!((s.width, s.height), (960, 540));
        assert!(s.objects[0].tessellation.is_none());
    }

    #[test]
    fn errors_name_line_and_key() {
        let e = parse(&MIN.replace("[materials.m]", "[materials.m]\nshininess = \"shiny\"")).unwrap_err();
        assert_eq!(e.line, Some(5), "{e}");
        assert!(e.key.contains("materials.m.shininess"), "{e}");
        let e = parse(&MIN.replace("[materials.m]", "[materials.m]\nshinyness = 3")).unwrap_err();
        assert!(e.to_string().contains("shinyness"), "{e}");
        assert_eq!(e.line, Some(5), "{e}");
        let e = parse(&MIN.replace("material = \"m\"", "material = \"nope\"")).unwrap_err();
        assert_eq!(e.key, "objects[0].material");
        assert_eq!(e.line, Some(7), "{e}");
        assert!(e.to_string().contains("no material named \"nope\""));
        let e = parse("[camera\nposition = 1").unwrap_err();
        assert_eq!(e.line, Some(1), "{e}");
        let e = parse(&MIN.replace("[materials.m]", "[materials.m]\nalbedo = \"missing.png\"")).unwrap_err();
        assert!(
            e.to_string().contains("missing.png") && e.to_string().contains("does not exist"),
            "{e}"
        );
        let e = parse(&MIN.replace("position = [0, 1, 3]", "position = [0, 0, 0]")).unwrap_err();
        assert_eq!(e.key, "camera.target");
    }

    #[test]
    fn tessellation_levels_are_checked() {
        let with = |t: &str| parse(&format!("{MIN}tessellation = {t}\n"));
        let s = with("{ level = 19 }").unwrap();
        let t = s.objects[0].tessellation.as_ref().unwrap();
        assert_eq!(
            (t.outer.clone(), t.inner.clone(), t.mode),
            (vec![19.0; 4], vec![19.0; 2], LevelMode::Fixed)
        );
        let e = with("{ outer = [1, nan, 1, 1], inner = [1, 1] }").unwrap_err();
        assert_eq!(e.key, "objects[0].tessellation.outer[1]", "{e}");
        assert!(with("{ outer = [1, 1, 1], inner = [1, 1] }")
            .unwrap_err()
            .to_string()
            .contains("4 outer levels"));
        assert!(with("{ target_px = 0 }").is_err());
        assert_eq!(
            with("{ target_px = 4 }").unwrap().objects[0]
                .tessellation
                .as_ref()
                .unwrap()
                .mode,
            LevelMode::Adaptive
        );
        // Zero and negative levels pass parsing; the renderer raises them to 1 with a warning.
        assert!(with("{ outer = [0, -3, 1, 1], inner = [0.5, 100] }").is_ok());
    }
}
