//! `tessera view`: the scene a user's first look at their own model needs, built from a glTF
//! path and a few numbers. The camera frames the model's bounds (node transforms included) from
//! the given azimuth and elevation, with near and far planes around them; a three-light rig of
//! directional lights (key, fill, rim) turns with the camera, so any model size is lit alike.
//! `camera = Some(n)` looks through the n-th camera the file places instead (the lights still
//! turn with the given azimuth and elevation).

use std::path::Path;

use super::{Scene, SceneError};

/// The light a viewed model's PBR materials see besides the three directional lights.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum ViewEnvironment {
    /// The uniform `ambient` (the look before image-based lighting).
    None,
    /// The built-in sky, ground and sun (the default).
    #[default]
    Procedural,
    /// An equirectangular Radiance HDR file (absolute, or relative to the working folder).
    File(std::path::PathBuf),
}

/// What `tessera view` and `[camera] frame = "all"` scenes start from.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewDesc {
    pub width: u32,
    pub height: u32,
    /// Degrees around +Y, 0 looking at the model's front (+Z side), counter-clockwise from above.
    pub azimuth_deg: f64,
    /// Degrees above the horizon.
    pub elevation_deg: f64,
    /// Look through the file's n-th placed camera (default scene, node order) instead of
    /// framing the bounds; its aspect ratio gives way to `width`/`height`.
    pub camera: Option<usize>,
    /// The work budget (`--limit`).
    pub limits: super::Budget,
    /// `--debug-view`: shown instead of shading.
    pub debug_view: Option<tessera_pipelines::gpu::DebugView>,
    /// `--environment`: image-based lighting (default: the procedural sky).
    pub environment: ViewEnvironment,
}

impl Default for ViewDesc {
    fn default() -> Self {
        ViewDesc {
            width: 960,
            height: 720,
            azimuth_deg: 30.0,
            elevation_deg: 20.0,
            camera: None,
            limits: super::Budget::default(),
            debug_view: None,
            environment: ViewEnvironment::default(),
        }
    }
}

/// The unit direction from the target to a camera at `azimuth`, `elevation` (degrees).
fn direction(azimuth: f64, elevation: f64) -> [f64; 3] {
    let (a, e) = (azimuth.to_radians(), elevation.to_radians());
    [e.cos() * a.sin(), e.sin(), e.cos() * a.cos()]
}

/// The scene text for viewing `model` (kept as text so it goes through the scene format's own
/// validation; `Scene::file` names the model).
pub fn view_scene_text(model: &Path, d: &ViewDesc) -> String {
    let eye = direction(d.azimuth_deg, d.elevation_deg);
    // The lights point from their direction towards the model.
    let toward = |az: f64, el: f64| direction(az, el).map(|c| -c);
    let key = toward(d.azimuth_deg + 40.0, d.elevation_deg + 35.0);
    let fill = toward(d.azimuth_deg - 60.0, 10.0);
    let rim = toward(d.azimuth_deg + 180.0, 30.0);
    let v = |a: [f64; 3]| format!("[{}, {}, {}]", a[0], a[1], a[2]);
    let path = serde_json::to_string(&model.display().to_string()).expect("a string serialises");
    format!(
        r#"[render]
width = {w}
height = {h}
background = [0.16, 0.17, 0.19]
ambient = [0.3, 0.3, 0.32]
tone_map = "khronos_neutral"{debug}{environment}

[camera]
position = {eye}
target = [0, 0, 0]
frame = "all"

[[lights]]
type = "directional"
direction = {key}
intensity = 3.0
color = [1.0, 0.97, 0.92]

[[lights]]
type = "directional"
direction = {fill}
intensity = 1.0
color = [0.85, 0.9, 1.0]

[[lights]]
type = "directional"
direction = {rim}
intensity = 1.2

[[objects]]
mesh = "gltf"
path = {path}
"#,
        w = d.width,
        h = d.height,
        debug = d
            .debug_view
            .map(|v| format!("\ndebug_view = \"{}\"", v.name()))
            .unwrap_or_default(),
        environment = match &d.environment {
            ViewEnvironment::None => String::new(),
            ViewEnvironment::Procedural => "\nenvironment = \"procedural\"".to_string(),
            ViewEnvironment::File(p) => {
                let p = std::path::absolute(p).unwrap_or_else(|_| p.clone());
                format!(
                    "\nenvironment = {}",
                    serde_json::to_string(&p.display().to_string()).expect("a string serialises")
                )
            }
        },
        eye = v(eye),
        key = v(key),
        fill = v(fill),
        rim = v(rim),
    )
}

impl Scene {
    /// The scene `tessera view MODEL` renders (see the module docs).
    pub fn view(model: &Path, d: &ViewDesc) -> Result<Scene, SceneError> {
        let model = std::path::absolute(model).unwrap_or_else(|_| model.to_path_buf());
        let plain = |message: String| SceneError {
            file: model.clone(),
            line: None,
            column: None,
            key: String::new(),
            message,
        };
        if !model.is_file() {
            return Err(plain("no such file; give the path of a .gltf or .glb model".into()));
        }
        let text = view_scene_text(&model, d);
        // Errors are about the model, not about the scene text built here: no line or key.
        let mut scene = Scene::parse_with_limits(&model, &text, &d.limits.overrides()).map_err(|e| {
            let own = format!("{}: ", model.display());
            plain(e.message.strip_prefix(&own).unwrap_or(&e.message).to_string())
        })?;
        if let Some(n) = d.camera {
            let placed =
                tessera_mesh::gltf::cameras::cameras(&model, tessera_mesh::gltf::Limits::default().max_file_bytes)
                    .map_err(|e| plain(e.to_string()))?;
            let c = placed.get(n).ok_or_else(|| {
                plain(match placed.len() {
                    0 => format!("--camera {n}: the model places no cameras; leave --camera out to frame it"),
                    k => format!("--camera {n}: the model places {k} camera(s), 0..={}", k - 1),
                })
            })?;
            scene.camera = through(c, &scene.camera);
        }
        Ok(scene)
    }
}

/// The scene camera that looks through `c`; `framed` (the bounds-fitted camera) bounds an
/// infinite far plane.
fn through(c: &tessera_mesh::gltf::cameras::PlacedCamera, framed: &super::Camera) -> super::Camera {
    use tessera_mesh::gltf::cameras::Projection;
    let position = c.position.as_dvec3();
    // Beyond the far side of the bounds as seen from the framed camera, from wherever c is.
    let reach = (position - framed.target).length() + (framed.position - framed.target).length();
    let mut cam = super::Camera {
        position,
        target: position + c.forward.as_dvec3(),
        up: Some(c.up),
        ..*framed
    };
    match c.projection {
        Projection::Perspective { yfov, znear, zfar } => {
            cam.fov_y_deg = yfov.to_degrees();
            cam.near = znear;
            cam.far = zfar.unwrap_or((2.0 * reach) as f32).max(znear * 2.0);
            cam.ortho_height = None;
        }
        Projection::Orthographic { ymag, znear, zfar } => {
            cam.near = znear;
            cam.far = zfar.max(znear * 2.0);
            cam.ortho_height = Some(2.0 * ymag);
        }
    }
    cam
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_follow_azimuth_and_elevation() {
        let f = direction(0.0, 0.0);
        assert!((f[2] - 1.0).abs() < 1e-12 && f[0].abs() < 1e-12);
        let up = direction(123.0, 90.0);
        assert!((up[1] - 1.0).abs() < 1e-12);
        let side = direction(90.0, 0.0);
        assert!((side[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn odd_paths_survive_the_scene_text() {
        let t = view_scene_text(Path::new("C:\\models\\a \"b\".glb"), &ViewDesc::default());
        let v: toml::Value = toml::from_str(&t).unwrap();
        assert_eq!(v["objects"][0]["path"].as_str(), Some("C:\\models\\a \"b\".glb"));
    }
}
