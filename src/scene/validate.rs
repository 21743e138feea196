//! Validation: every value of the file checked and resolved into a [`Scene`](super::Scene), with
//! errors that name the file, line, column and key.

use std::path::PathBuf;

use glam::Vec3;

use super::error::{line_col, locate};
use super::file::*;
use super::*;

impl Validator<'_> {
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

    pub(super) fn path(&self, key: &str, rel: &str) -> Result<PathBuf, SceneError> {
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

impl Validator<'_> {
    /// The whole file: `[render]`, the camera, lights, materials and objects, in that order.
    pub(super) fn validate(&self, f: FileScene) -> Result<Scene, SceneError> {
        let r = &f.render;
        self.render_size(r)?;
        let mut camera = self.camera(&f.camera)?;
        let mut lights = self.lights(&f.lights)?;
        let mut materials = BTreeMap::new();
        for (name, m) in &f.materials {
            materials.insert(name.clone(), self.material(name, m)?);
        }
        if f.objects.len() as u64 > self.limits.max_objects {
            return Err(self.err(
                "objects",
                Budget::over(
                    "max_objects",
                    "the object count",
                    f.objects.len() as u64,
                    self.limits.max_objects,
                ),
            ));
        }
        let mut objects = Vec::new();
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
            let aspect = r.width as f64 / r.height.max(1) as f64;
            self.frame_all(&mut camera, &objects, &materials, aspect)?;
        }
        let (tone_map, exposure) = self.tone(r)?;
        let debug_view = self.debug_view(r)?;
        let environment = self.environment(r)?;
        Ok(Scene {
            environment,
            debug_view,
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
            limits: self.limits,
        })
    }

    /// The budget: defaults, then the file's `[limits]`, then the command line's overrides.
    pub(super) fn budget(&self, file: &FileLimits, overrides: &[(String, u64)]) -> Result<Budget, SceneError> {
        let mut b = Budget::default();
        let given = [
            ("max_objects", file.max_objects),
            ("max_instances", file.max_instances),
            ("max_triangles", file.max_triangles),
            ("max_texels", file.max_texels),
            ("max_patches", file.max_patches),
        ];
        for (k, v) in given.iter().filter_map(|(k, v)| v.map(|v| (*k, v))) {
            b.set(k, v).map_err(|m| self.err(format!("limits.{k}"), m))?;
        }
        for (k, v) in overrides {
            b.set(k, *v)
                .map_err(|m| self.err("", format!("--limit {k}={v}: {m}")))?;
        }
        Ok(b)
    }

    /// `render.width`, `render.height` and `render.samples`.
    fn render_size(&self, r: &FileRender) -> Result<(), SceneError> {
        for (k, v) in [("render.width", r.width), ("render.height", r.height)] {
            if !super::valid_image_size(v) {
                return Err(self.err(k, format!("{v} is outside 1..={} pixels", super::MAX_IMAGE_SIZE)));
            }
        }
        if ![1, 2, 4, 8].contains(&r.samples) {
            return Err(self.err(
                "render.samples",
                format!("{} is not an MSAA sample count; use 1 (off), 2, 4 or 8", r.samples),
            ));
        }
        Ok(())
    }

    /// `render.debug_view`.
    fn debug_view(&self, r: &FileRender) -> Result<Option<tessera_pipelines::gpu::DebugView>, SceneError> {
        use tessera_pipelines::gpu::DebugView;
        match r.debug_view.as_deref() {
            None | Some("none") => Ok(None),
            Some(v) => {
                let mut choices: Vec<(&str, DebugView)> = DebugView::ALL.to_vec();
                // "none" is accepted above; listed so the message names it.
                choices.insert(0, ("none", DebugView::Uv));
                self.choice("render.debug_view", v, &choices).map(Some)
            }
        }
    }

    /// `render.environment` with its intensity and rotation (which mean nothing without it).
    fn environment(&self, r: &FileRender) -> Result<Option<super::Environment>, SceneError> {
        let Some(e) = r.environment.as_deref() else {
            for (k, v) in [
                ("render.environment_intensity", r.environment_intensity),
                ("render.environment_rotation_deg", r.environment_rotation_deg),
            ] {
                if v.is_some() {
                    return Err(self.err(
                        k,
                        "there is no environment to adjust; set render.environment (a .hdr file or \"procedural\") or remove this key",
                    ));
                }
            }
            return Ok(None);
        };
        let source = match e {
            "none" => return Ok(None),
            "procedural" => super::EnvSource::Procedural,
            file => super::EnvSource::File(self.path("render.environment", file)?),
        };
        let intensity = r.environment_intensity.unwrap_or(1.0);
        if !(intensity.is_finite() && intensity >= 0.0) {
            return Err(self.err(
                "render.environment_intensity",
                format!("{intensity} must be a finite scale ≥ 0"),
            ));
        }
        let rotation_deg = r.environment_rotation_deg.unwrap_or(0.0);
        if !rotation_deg.is_finite() {
            return Err(self.err(
                "render.environment_rotation_deg",
                format!("{rotation_deg} must be a finite angle in degrees"),
            ));
        }
        Ok(Some(super::Environment {
            source,
            intensity,
            rotation_deg,
        }))
    }

    /// A `specular_aa` value.
    pub(super) fn specular_aa(&self, key: &str, v: Option<&str>) -> Result<tessera_pipelines::SpecularAa, SceneError> {
        use tessera_pipelines::SpecularAa;
        match v {
            None => Ok(SpecularAa::None),
            Some(s) => self.choice(
                key,
                s,
                &[
                    ("none", SpecularAa::None),
                    ("toksvig", SpecularAa::Toksvig),
                    ("geometric", SpecularAa::Geometric),
                    ("both", SpecularAa::Both),
                ],
            ),
        }
    }

    /// `render.tone_map` and `render.exposure`.
    fn tone(&self, r: &FileRender) -> Result<(tessera_pipelines::gpu::ToneMap, f32), SceneError> {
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
        Ok((tone_map, exposure))
    }
}
