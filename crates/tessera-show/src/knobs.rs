//! Knobs as scene keys. The viewer keeps the scene's TOML document ([`SceneDoc`]); every knob,
//! from the overlay or a script, sets one key in it, and the document is validated again by the
//! scene format itself, so a knob can never do what a scene file could not. [`classify`] then
//! says whether the edit is only uniforms (levels, targets, displacement scale, lights, tone,
//! camera) or needs a new prepare (a method: mode, spacing, a map, an effect, MSAA).

use std::path::{Path, PathBuf};

use tessera::scene::{NormalSource, Scene, SceneError};
use toml_edit::{DocumentMut, Item, TableLike, Value};

/// The scene's TOML, edited in place (comments and order kept).
#[derive(Debug, Clone)]
pub struct SceneDoc {
    /// The file it was read from: relative paths and messages refer to it.
    pub path: PathBuf,
    doc: DocumentMut,
}

/// What a knob change costs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Change {
    /// Nothing the GPU scene depends on.
    None,
    /// Uniform updates only: no prepare, no pipeline.
    Uniform,
    /// A new prepare (pipelines already built are reused from the renderer's cache).
    Prepare,
}

impl SceneDoc {
    /// Parses `text` as read from `path`; the error names the line.
    pub fn parse(path: &Path, text: &str) -> Result<Self, String> {
        let doc = text
            .parse::<DocumentMut>()
            .map_err(|e| format!("{}: {}", path.display(), e.to_string().replace('\n', " ")))?;
        Ok(SceneDoc {
            path: path.to_path_buf(),
            doc,
        })
    }

    /// Validates the document as a scene (the scene format's own checks and messages).
    pub fn scene(&self) -> Result<Scene, SceneError> {
        Scene::parse(&self.path, &self.doc.to_string())
    }

    /// The value at `key` (`objects.0.tessellation.level`), as TOML text.
    pub fn get(&self, key: &str) -> Option<String> {
        let segs: Vec<&str> = key.split('.').collect();
        let (last, path) = segs.split_last()?;
        let mut t: &dyn TableLike = self.doc.as_table();
        let mut i = 0;
        while i < path.len() {
            let item = t.get(path[i])?;
            match (path.get(i + 1).and_then(|s| s.parse::<usize>().ok()), item) {
                (Some(n), Item::ArrayOfTables(a)) => {
                    t = a.get(n)?;
                    i += 2;
                }
                _ => {
                    t = item.as_table_like()?;
                    i += 1;
                }
            }
        }
        let mut v = t.get(last)?.as_value()?.clone();
        // Without the comment after it or the spaces around it.
        v.decor_mut().clear();
        Some(v.to_string())
    }

    /// The table `path` leads to; missing tables are created (inline) where `create` is set.
    fn table_mut(&mut self, path: &[&str], create: bool) -> Result<Option<&mut dyn TableLike>, String> {
        let mut t: &mut dyn TableLike = self.doc.as_table_mut();
        let mut i = 0;
        while i < path.len() {
            let here = path[..=i].join(".");
            if t.get(path[i]).is_none() {
                if !create {
                    return Ok(None);
                }
                t.insert(path[i], Item::Value(Value::InlineTable(Default::default())));
            }
            let index = path.get(i + 1).and_then(|s| s.parse::<usize>().ok());
            let item = t.get_mut(path[i]).expect("present or inserted above");
            t = match (index, item) {
                (Some(n), Item::ArrayOfTables(a)) => {
                    let len = a.len();
                    i += 2;
                    match a.get_mut(n) {
                        Some(table) => table,
                        None => return Err(format!("{here}.{n}: the scene has {len} of them (0..{len})")),
                    }
                }
                (Some(_), _) => return Err(format!("{here}: not a list of tables")),
                (None, item) => {
                    i += 1;
                    item.as_table_like_mut().ok_or_else(|| format!("{here}: not a table"))?
                }
            };
        }
        Ok(Some(t))
    }

    /// Sets `key` to `value`, a TOML value (`32`, `"adaptive"`, `[1, 2]`, `true`); a bare word
    /// is taken as a string. Missing tables on the way are created.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), String> {
        let v = value
            .parse::<Value>()
            .unwrap_or_else(|_| Value::from(value.trim().trim_matches('"')));
        let segs: Vec<&str> = key.split('.').filter(|s| !s.is_empty()).collect();
        let Some((last, path)) = segs.split_last() else {
            return Err("give a scene key, e.g. objects.0.tessellation.level".into());
        };
        let t = self.table_mut(path, true)?.expect("created");
        t.insert(last, Item::Value(v));
        Ok(())
    }

    /// Removes `key` if present.
    pub fn remove(&mut self, key: &str) {
        let segs: Vec<&str> = key.split('.').filter(|s| !s.is_empty()).collect();
        let Some((last, path)) = segs.split_last() else { return };
        if let Ok(Some(t)) = self.table_mut(path, false) {
            t.remove(last);
        }
    }

    /// The camera as explicit keys (no `frame = "all"`): what a view's TOML needs so that
    /// `tessera render` sees what the window saw.
    pub fn set_camera(&mut self, c: &tessera::scene::Camera) {
        self.remove("camera.frame");
        let v3 = |v: [f64; 3]| format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2]);
        let sets = [
            ("camera.position", v3(c.position.to_array())),
            ("camera.target", v3(c.target.to_array())),
            ("camera.fov_y_deg", format!("{:?}", c.fov_y_deg as f64)),
            ("camera.near", format!("{:?}", c.near as f64)),
            ("camera.far", format!("{:?}", c.far as f64)),
        ];
        for (k, v) in sets {
            self.set(k, &v).expect("the camera table is a table");
        }
        if let Some(u) = c.up {
            self.set("camera.up", &v3(u.as_dvec3().to_array())).expect("a table");
        }
        if let Some(h) = c.ortho_height {
            self.set("camera.height", &format!("{:?}", h as f64)).expect("a table");
        }
    }

    /// The text with every string that names an existing file relative to the scene made
    /// absolute, so that the text can be saved anywhere.
    pub fn text_with_absolute_paths(&self) -> String {
        let dir = self.path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let mut doc = self.doc.clone();
        absolutize(doc.as_item_mut(), &dir, &mut Vec::new());
        doc.to_string()
    }

    /// Every file the scene names (textures, height maps, models), absolute.
    pub fn referenced_files(&self) -> Vec<PathBuf> {
        let dir = self.path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let mut out = Vec::new();
        absolutize(self.doc.clone().as_item_mut(), &dir, &mut out);
        out
    }
}

impl std::fmt::Display for SceneDoc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.doc)
    }
}

/// Makes every string under `item` that names an existing file relative to `dir` absolute,
/// and lists those files in `out`.
fn absolutize(item: &mut Item, dir: &Path, out: &mut Vec<PathBuf>) {
    match item {
        Item::Value(v) => absolutize_value(v, dir, out),
        Item::Table(t) => t.iter_mut().for_each(|(_, i)| absolutize(i, dir, out)),
        Item::ArrayOfTables(a) => a
            .iter_mut()
            .for_each(|t| t.iter_mut().for_each(|(_, i)| absolutize(i, dir, out))),
        Item::None => {}
    }
}

fn absolutize_value(v: &mut Value, dir: &Path, out: &mut Vec<PathBuf>) {
    match v {
        Value::String(s) => {
            let rel = Path::new(s.value());
            if !rel.as_os_str().is_empty() && dir.join(rel).is_file() {
                let abs = std::fs::canonicalize(dir.join(rel)).unwrap_or_else(|_| dir.join(rel));
                out.push(abs.clone());
                *v = Value::from(abs.display().to_string());
            }
        }
        Value::InlineTable(t) => t.iter_mut().for_each(|(_, v)| absolutize_value(v, dir, out)),
        Value::Array(a) => a.iter_mut().for_each(|v| absolutize_value(v, dir, out)),
        _ => {}
    }
}

/// What going from `old` to `new` costs (see [`Change`]).
pub fn classify(old: &Scene, new: &Scene) -> Change {
    if format!("{old:?}") == format!("{new:?}") {
        Change::None
    } else if method_view(old) == method_view(new) {
        Change::Uniform
    } else {
        Change::Prepare
    }
}

/// The scene with every uniform-only value blanked: two scenes that differ only there have the
/// same pipelines, meshes and textures.
fn method_view(s: &Scene) -> String {
    let mut s = s.clone();
    s.width = 0;
    s.height = 0;
    s.camera.position = glam::DVec3::ZERO;
    s.camera.target = glam::DVec3::ZERO;
    s.camera.fov_y_deg = 0.0;
    s.camera.near = 0.0;
    s.camera.far = 0.0;
    s.camera.up = None;
    s.camera.ortho_height = None;
    s.lights.clear();
    s.background = glam::Vec3::ZERO;
    s.ambient = glam::Vec3::ZERO;
    s.ambient_ground = None;
    s.tone_map = Default::default();
    s.exposure = 0.0;
    // Which debug view is a uniform; whether there is one decides the pipelines.
    s.debug_view = s.debug_view.map(|_| tessera_pipelines::gpu::DebugView::Uv);
    for o in &mut s.objects {
        if let Some(t) = &mut o.tessellation {
            t.outer.clear();
            t.inner.clear();
            t.target_px = 0.0;
            t.min_level = 0.0;
            t.max_level = 0.0;
        }
    }
    for m in s.materials.values_mut() {
        // The scale is a uniform only where it does nothing but displace: parallax marches and
        // derived normal maps are built from it.
        if m.displace && m.parallax.is_none() && !matches!(m.normal, NormalSource::Derive) {
            m.height_scale = 0.0;
        }
    }
    format!("{s:?}")
}

/// Applies the uniform part of `s` to a scene prepared from a scene of the same methods:
/// levels, displacement scales and the tone map. Returns the level warnings.
pub fn apply_uniforms(gpu: &mut tessera::GpuScene, s: &Scene) -> tessera::Result<Vec<String>> {
    let mut warnings = Vec::new();
    for o in &s.objects {
        if let Some(t) = &o.tessellation {
            if gpu.tessellates(o.index) {
                warnings.extend(gpu.set_tessellation_levels(o.index, t)?);
            }
        }
        let m = o.material.as_ref().and_then(|m| s.materials.get(m));
        if let Some(m) = m.filter(|m| m.displace) {
            gpu.set_height_scale(o.index, m.height_scale)?;
        }
    }
    gpu.set_tone(s.tone_map, s.exposure);
    if let Some(v) = s.debug_view {
        gpu.set_debug_view(v);
    }
    Ok(warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = r#"
[render]
width = 64
height = 48

[camera]
position = [0, 3, 4] # a comment
target = [0, 0, 0]

[materials.m]
diffuse = [1, 1, 1]

[[objects]]
mesh = "grid"
material = "m"
tessellation = { mode = "fixed", level = 4 }
"#;

    fn doc() -> SceneDoc {
        SceneDoc::parse(Path::new("/nowhere/scene.toml"), SCENE).unwrap()
    }

    #[test]
    fn keys_are_read_and_set_in_inline_and_array_tables() {
        let mut d = doc();
        assert_eq!(d.get("objects.0.tessellation.level").as_deref(), Some("4"));
        assert_eq!(d.get("camera.position").as_deref(), Some("[0, 3, 4]"));
        d.set("objects.0.tessellation.level", "32").unwrap();
        assert_eq!(d.get("objects.0.tessellation.level").as_deref(), Some("32"));
        d.set("objects.0.tessellation.mode", "adaptive").unwrap();
        assert_eq!(d.get("objects.0.tessellation.mode").as_deref(), Some("\"adaptive\""));
        d.set("render.exposure", "2.0").unwrap();
        assert_eq!(d.get("render.exposure").as_deref(), Some("2.0"));
        d.remove("objects.0.tessellation.mode");
        assert_eq!(d.get("objects.0.tessellation.mode"), None);
        d.remove("objects.0.tessellation");
        assert_eq!(d.get("objects.0.tessellation.level"), None);
        d.remove("no.such.key");
        let e = d.set("objects.3.wireframe", "\"overlay\"").unwrap_err();
        assert!(e.contains("has 1 of them"), "{e}");
    }

    #[test]
    fn levels_and_exposure_are_uniforms_and_a_mode_is_a_prepare() {
        let d = doc();
        let base = d.scene().unwrap();
        let with = |k: &str, v: &str| {
            let mut e = d.clone();
            e.set(k, v).unwrap();
            classify(&base, &e.scene().unwrap())
        };
        assert_eq!(classify(&base, &base), Change::None);
        assert_eq!(with("objects.0.tessellation.level", "17"), Change::Uniform);
        assert_eq!(with("render.exposure", "2.0"), Change::Uniform);
        assert_eq!(with("camera.position", "[1, 2, 3]"), Change::Uniform);
        assert_eq!(
            with("objects.0.tessellation.spacing", "fractional_odd"),
            Change::Prepare
        );
        assert_eq!(with("objects.0.wireframe", "overlay"), Change::Prepare);
        assert_eq!(with("render.samples", "4"), Change::Prepare);
    }

    #[test]
    fn a_debug_view_is_a_prepare_and_another_view_a_uniform() {
        let d = doc();
        let base = d.scene().unwrap();
        let mut uv = d.clone();
        uv.set("render.debug_view", "\"uv\"").unwrap();
        let uv_scene = uv.scene().unwrap();
        assert_eq!(classify(&base, &uv_scene), Change::Prepare);
        let mut normal = uv.clone();
        normal.set("render.debug_view", "\"world_normal\"").unwrap();
        assert_eq!(classify(&uv_scene, &normal.scene().unwrap()), Change::Uniform);
        let mut off = uv.clone();
        off.set("render.debug_view", "\"none\"").unwrap();
        assert_eq!(classify(&uv_scene, &off.scene().unwrap()), Change::Prepare);
        let mut bad = uv.clone();
        bad.set("render.debug_view", "\"normals\"").unwrap();
        let e = bad.scene().unwrap_err().to_string();
        assert!(
            e.contains("render.debug_view: \"normals\" is not one of none, uv, tangent_normal"),
            "{e}"
        );
    }

    #[test]
    fn the_camera_is_written_explicitly() {
        let mut d = doc();
        d.set("camera.frame", "all").unwrap();
        let mut c = d.scene().unwrap().camera;
        c.position = glam::DVec3::new(1.5, 2.0, 3.0);
        d.set_camera(&c);
        let text = d.to_string();
        assert!(!text.contains("frame"), "{text}");
        let back = SceneDoc::parse(Path::new("/nowhere/scene.toml"), &text)
            .unwrap()
            .scene()
            .unwrap();
        assert_eq!(back.camera.position, c.position);
    }
}
