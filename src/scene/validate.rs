//! Validation: every value of the file checked and resolved into a [`Scene`](super::Scene), with
//! errors that name the file, line, column and key.

use std::path::{Path, PathBuf};

use glam::{EulerRot, Vec2, Vec3};
use tessera_normalmap::Kernel;
use tessera_pipelines::{Domain, LevelMode, NormalMap, Spacing, Wireframe};

use super::error::{line_col, locate};
use super::file::*;
use super::*;

pub(super) struct Ctx<'a> {
    pub(super) file: &'a Path,
    pub(super) src: &'a str,
    pub(super) dir: PathBuf,
}

impl Ctx<'_> {
    pub(super) fn err(&self, key: impl Into<String>, message: impl Into<String>) -> SceneError {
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
        if p.is_dir() {
            return Err(self.err(key, format!("{} is a folder; name a file in it", p.display())));
        }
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

    pub(super) fn color(&self, key: &str, c: [f32; 3]) -> Result<Vec3, SceneError> {
        if c.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err(self.err(
                key,
                format!("{c:?} is not a colour; use three finite values ≥ 0 (linear RGB)"),
            ));
        }
        Ok(Vec3::from(c))
    }

    /// A position kept in double precision (camera and object placement: large worlds).
    pub(super) fn finite3_f64(&self, key: &str, c: [f64; 3]) -> Result<glam::DVec3, SceneError> {
        if c.iter().any(|v| !v.is_finite()) {
            return Err(self.err(key, format!("{c:?} has a non-finite value")));
        }
        if c.iter().any(|v| v.abs() > super::MAX_COORDINATE as f64) {
            return Err(self.err(
                key,
                format!(
                    "{c:?} lies beyond ±{:e} m, where 32-bit floats cannot place anything; move the scene nearer the origin",
                    super::MAX_COORDINATE
                ),
            ));
        }
        Ok(glam::DVec3::from(c))
    }

    pub(super) fn finite3(&self, key: &str, c: [f32; 3]) -> Result<Vec3, SceneError> {
        if c.iter().any(|v| !v.is_finite()) {
            return Err(self.err(key, format!("{c:?} has a non-finite value")));
        }
        if c.iter().any(|v| v.abs() > super::MAX_COORDINATE) {
            return Err(self.err(
                key,
                format!(
                    "{c:?} lies beyond ±{:e} m, where 32-bit floats cannot place anything; move the scene nearer the origin",
                    super::MAX_COORDINATE
                ),
            ));
        }
        Ok(Vec3::from(c))
    }

    pub(super) fn choice<T: Copy>(&self, key: &str, value: &str, options: &[(&str, T)]) -> Result<T, SceneError> {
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

impl Ctx<'_> {
    pub(super) fn validate(&self, f: FileScene) -> Result<Scene, SceneError> {
        let r = &f.render;
        for (k, v) in [("render.width", r.width), ("render.height", r.height)] {
            if v == 0 || v > super::MAX_IMAGE_SIZE {
                return Err(self.err(k, format!("{v} is outside 1..={} pixels", super::MAX_IMAGE_SIZE)));
            }
        }
        if ![1, 2, 4, 8].contains(&r.samples) {
            return Err(self.err(
                "render.samples",
                format!("{} is not an MSAA sample count; use 1 (off), 2, 4 or 8", r.samples),
            ));
        }
        let mut camera = self.camera(&f.camera)?;
        let lights = self.lights(&f.lights)?;
        let mut materials = BTreeMap::new();
        for (name, m) in &f.materials {
            materials.insert(name.clone(), self.material(name, m)?);
        }
        let mut objects = Vec::new();
        let mut lights = lights;
        for (i, o) in f.objects.iter().enumerate() {
            let object = self.object(i, o, &materials)?;
            lights.extend(self.gltf_lights(i, &object)?);
            objects.push(object);
        }
        if lights.len() > tessera_pipelines::gpu::MAX_LIGHTS {
            return Err(self.err(
                "lights",
                format!(
                    "{} lights with those the glTF files bring; at most {} are supported",
                    lights.len(),
                    tessera_pipelines::gpu::MAX_LIGHTS
                ),
            ));
        }
        if objects.is_empty() {
            return Err(self.err("objects", "the scene has no [[objects]]; add at least one"));
        }
        if f.camera.frame.is_some() {
            self.frame_all(
                &mut camera,
                &objects,
                &materials,
                r.width as f64 / r.height.max(1) as f64,
            )?;
        }
        use tessera_pipelines::gpu::ToneMap;
        let tone_map = match r.tone_map.as_deref() {
            None => ToneMap::None,
            Some(t) => self.choice(
                "render.tone_map",
                t,
                &[
                    ("none", ToneMap::None),
                    ("khronos_neutral", ToneMap::KhronosNeutral),
                    ("aces", ToneMap::Aces),
                ],
            )?,
        };
        let exposure = r.exposure.unwrap_or(1.0);
        if !(exposure.is_finite() && exposure > 0.0) {
            return Err(self.err(
                "render.exposure",
                format!("{exposure} must be a positive, finite scale"),
            ));
        }
        Ok(Scene {
            tone_map,
            exposure,
            file: self.file.to_path_buf(),
            width: r.width,
            height: r.height,
            samples: r.samples,
            background: self.color("render.background", r.background)?,
            ambient: self.color("render.ambient", r.ambient)?,
            ambient_ground: r
                .ambient_ground
                .map(|g| self.color("render.ambient_ground", g))
                .transpose()?,
            wire_color: self.color("render.wire_color", r.wire_color)?,
            camera,
            lights,
            materials,
            objects,
        })
    }

    fn material(&self, name: &str, m: &FileMaterial) -> Result<Material, SceneError> {
        let k = |field: &str| format!("materials.{name}.{field}");
        let unit = |field: &str, v: Option<f32>, default: f32| -> Result<f32, SceneError> {
            match v {
                None => Ok(default),
                Some(x) if (0.0..=1.0).contains(&x) => Ok(x),
                Some(x) => Err(self.err(k(field), format!("{x} is outside 0..=1"))),
            }
        };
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
        let normal_filter = match m.normal_filter.as_deref() {
            None => tessera_vk::conv::Filter::Anisotropic(16),
            Some(f) => {
                use tessera_vk::conv::Filter;
                self.choice(
                    &k("normal_filter"),
                    f,
                    &[
                        ("nearest", Filter::Nearest),
                        ("bilinear", Filter::Bilinear),
                        ("trilinear", Filter::Trilinear),
                        ("anisotropic4", Filter::Anisotropic(4)),
                        ("anisotropic16", Filter::Anisotropic(16)),
                    ],
                )?
            }
        };
        if m.normal_filter.is_some() && matches!(normal, NormalSource::None) {
            return Err(self.err(
                k("normal_filter"),
                "has no effect without a normal map: add normal_map = \"derive\" (or a file), or drop it",
            ));
        }
        let normal_green_up = match m.normal_convention.as_deref() {
            None => true,
            Some(c) => self.choice(&k("normal_convention"), c, &[("opengl", true), ("directx", false)])?,
        };
        self.unused_material_keys(name, m, matches!(normal, NormalSource::File(_)))?;
        let parallax = self.parallax(name, m, height.is_some(), &normal, normal_space)?;
        Ok(Material {
            normal_green_up,
            parallax,
            name: name.to_string(),
            albedo,
            diffuse: self.color(&k("diffuse"), m.diffuse)?,
            specular: self.color(&k("specular"), m.specular)?,
            shininess: m.shininess,
            metallic: unit("metallic", m.metallic, 0.0)?,
            roughness: unit("roughness", m.roughness, 0.5)?,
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
            normal_filter,
            double_sided: m.double_sided || m.back_face_color.is_some(),
            back_face_color: m
                .back_face_color
                .map(|c| self.color(&k("back_face_color"), c))
                .transpose()?,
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
        self.unused_object_keys(i, o)?;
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
                    let known: Vec<&str> = materials.keys().map(String::as_str).collect();
                    let hint = if known.is_empty() {
                        format!("the scene defines no materials; add [materials.{name}]")
                    } else {
                        format!("defined: {}", known.join(", "))
                    };
                    return Err(self.err(k("material"), format!("no material named {name:?}; {hint}")));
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
            return Err(self.err(
                k("scale"),
                format!("{:?} must be finite and non-zero", scale.to_array()),
            ));
        }
        let rot = self.finite3(&k("rotation_deg"), o.rotation_deg)?;
        let rotation = glam::DQuat::from_euler(
            EulerRot::XYZ,
            (rot.x as f64).to_radians(),
            (rot.y as f64).to_radians(),
            (rot.z as f64).to_radians(),
        );
        let transform = glam::DMat4::from_scale_rotation_translation(
            scale.as_dvec3(),
            rotation,
            self.finite3_f64(&k("translation"), o.translation)?,
        );
        let shading = match o.shading.as_deref() {
            None => None,
            Some(s) => Some(self.choice(
                &k("shading"),
                s,
                &[("phong", super::Shading::Phong), ("pbr", super::Shading::Pbr)],
            )?),
        };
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
        let gltf_height = match (&o.height, &mesh) {
            (None, _) => {
                for (key, set) in [
                    ("height_scale", o.height_scale.is_some()),
                    ("midlevel", o.midlevel.is_some()),
                ] {
                    if set {
                        return Err(self.err(
                            k(key),
                            "applies with `height = \"…\"` on a glTF object; add it or remove this",
                        ));
                    }
                }
                None
            }
            (Some(_), MeshSpec::Gltf { .. }) if o.material.is_some() => return Err(self.err(
                k("height"),
                "this object's material replaces the file's; give that material `height` and `displace = true` instead",
            )),
            (Some(h), MeshSpec::Gltf { .. }) => {
                let scale = o.height_scale.unwrap_or(0.1);
                let mid = o.midlevel.unwrap_or(0.0);
                if !scale.is_finite() || !mid.is_finite() {
                    return Err(self.err(k("height_scale"), "height_scale and midlevel must be finite"));
                }
                Some((self.path(&k("height"), h)?, scale, mid))
            }
            (Some(_), _) => {
                return Err(self.err(
                    k("height"),
                    "applies to glTF objects; give a scene material `height` and `displace = true` instead",
                ))
            }
        };
        let quads_ok = matches!(mesh, MeshSpec::Grid { .. });
        let tessellation = match &o.tessellation {
            Some(t) => Some(self.tessellation(&k("tessellation"), t, quads_ok)?),
            // Displacement needs tessellation: default to adaptive levels.
            None if (mat.is_some_and(|m| m.displace) || gltf_height.is_some())
                && !matches!(mesh, MeshSpec::Heightfield { .. }) =>
            {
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
        if tessellation.is_some() && mat.is_some_and(|m| m.parallax.is_some()) {
            return Err(self.err(
                k("tessellation"),
                "the material uses parallax, which is per-pixel on a static mesh; drop the tessellation table (or use displace = true instead of parallax)",
            ));
        }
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
            gltf_height,
            shading,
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
                    format!(
                        "{v} is not a finite level; use a number between 1 and the device's maximum (64 on lavapipe)"
                    ),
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
                    "{} levels given; {} patches have {no} outer levels",
                    outer.len(),
                    domain.name()
                ),
            ));
        }
        if inner.len() != ni {
            return Err(self.err(
                k("inner"),
                format!(
                    "{} levels given; {} patches have {ni} inner levels",
                    inner.len(),
                    domain.name()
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
