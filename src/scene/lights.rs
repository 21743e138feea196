//! Validation of `[[lights]]`: point, directional and spot lights with glTF's intensity, range
//! and cones (`KHR_lights_punctual`).

use glam::Vec3;
use tessera_mesh::gltf::lights::PunctualKind;
use tessera_pipelines::gpu::{Light, LightKind, MAX_LIGHTS};

use super::file::FileLight;
use super::SceneError;
use super::Validator;

impl Validator<'_> {
    /// The `KHR_lights_punctual` lights of a glTF object, moved by the object's transform.
    pub(super) fn gltf_lights(&self, i: usize, o: &super::Object) -> Result<Vec<Light>, SceneError> {
        let super::MeshSpec::Gltf { path } = &o.mesh else {
            return Ok(Vec::new());
        };
        let found = tessera_mesh::gltf::lights::lights(path, tessera_mesh::gltf::Limits::default().max_file_bytes)
            .map_err(|e| self.err(format!("objects[{i}].path"), e.to_string()))?;
        let m = o.transform.as_mat4();
        Ok(found
            .into_iter()
            .map(|l| Light {
                kind: match l.kind {
                    PunctualKind::Point => LightKind::Point,
                    PunctualKind::Directional => LightKind::Directional,
                    PunctualKind::Spot { inner, outer } => LightKind::Spot { inner, outer },
                },
                position: m.transform_point3(l.position),
                direction: m.transform_vector3(l.direction).normalize_or(Vec3::NEG_Y),
                diffuse: Vec3::from(l.color),
                specular: Vec3::from(l.color),
                intensity: l.intensity,
                range: l.range,
            })
            .collect())
    }

    pub(super) fn lights(&self, given: &[FileLight]) -> Result<Vec<Light>, SceneError> {
        if given.len() > MAX_LIGHTS {
            return Err(self.err(
                "lights",
                format!("{} lights given; at most {MAX_LIGHTS} are supported", given.len()),
            ));
        }
        given.iter().enumerate().map(|(i, l)| self.light(i, l)).collect()
    }

    fn light(&self, i: usize, l: &FileLight) -> Result<Light, SceneError> {
        let k = |f: &str| format!("lights[{i}].{f}");
        let kind = l.kind.as_deref().unwrap_or("point");
        let kind = self.choice(&k("type"), kind, &[("point", 0u8), ("directional", 1), ("spot", 2)])?;
        let color = self.color(&k("color"), l.color)?;
        let intensity = l.intensity.unwrap_or(1.0);
        if !(intensity.is_finite() && intensity >= 0.0) {
            return Err(self.err(k("intensity"), format!("{intensity} must be a finite intensity ≥ 0")));
        }
        let range = match l.range {
            Some(r) if !(r.is_finite() && r > 0.0) => {
                return Err(self.err(k("range"), format!("{r} must be a positive distance in metres")))
            }
            r => r,
        };
        let mut light = Light {
            kind: LightKind::Point,
            position: Vec3::ZERO,
            direction: Vec3::NEG_Y,
            diffuse: color,
            specular: match l.specular {
                Some(s) => self.color(&k("specular"), s)?,
                None => color,
            },
            intensity,
            range,
        };
        self.place_light(i, l, kind, &mut light)?;
        Ok(light)
    }

    /// Where light `i` of `kind` (0 point, 1 directional, 2 spot) is and points, and its cones;
    /// the keys its kind does not read are refused.
    fn place_light(&self, i: usize, l: &FileLight, kind: u8, light: &mut Light) -> Result<(), SceneError> {
        let k = |f: &str| format!("lights[{i}].{f}");
        let needs = |key: &str, v: Option<[f32; 3]>| -> Result<Vec3, SceneError> {
            let v = v.ok_or_else(|| self.err(k(key), format!("this light needs `{key} = [x, y, z]`")))?;
            self.finite3(&k(key), v)
        };
        let unused = |key: &str, set: bool, what: &str| -> Result<(), SceneError> {
            if set {
                return Err(self.err(k(key), format!("has no effect on a {what} light; remove it")));
            }
            Ok(())
        };
        let direction = |v: Option<[f32; 3]>| -> Result<Vec3, SceneError> {
            let d = needs("direction", v)?;
            if d.length_squared() < 1e-12 {
                return Err(self.err(
                    k("direction"),
                    "must not be zero; give the direction the light points in",
                ));
            }
            Ok(d.normalize())
        };
        match kind {
            0 => {
                light.position = needs("position", l.position)?;
                unused("direction", l.direction.is_some(), "point")?;
                unused("inner_cone_deg", l.inner_cone_deg.is_some(), "point")?;
                unused("outer_cone_deg", l.outer_cone_deg.is_some(), "point")?;
            }
            1 => {
                light.kind = LightKind::Directional;
                light.direction = direction(l.direction)?;
                unused("position", l.position.is_some(), "directional")?;
                unused("range", l.range.is_some(), "directional")?;
                unused("inner_cone_deg", l.inner_cone_deg.is_some(), "directional")?;
                unused("outer_cone_deg", l.outer_cone_deg.is_some(), "directional")?;
            }
            _ => {
                light.position = needs("position", l.position)?;
                light.direction = direction(l.direction)?;
                // glTF's defaults: inner 0, outer π/4.
                let inner = l.inner_cone_deg.unwrap_or(0.0);
                let outer = l.outer_cone_deg.unwrap_or(45.0);
                if !(inner.is_finite() && outer.is_finite() && inner >= 0.0 && inner < outer && outer <= 90.0) {
                    return Err(self.err(
                        k(if l.outer_cone_deg.is_some() {
                            "outer_cone_deg"
                        } else {
                            "inner_cone_deg"
                        }),
                        format!("cones {inner}° and {outer}° must satisfy 0 <= inner < outer <= 90"),
                    ));
                }
                light.kind = LightKind::Spot {
                    inner: inner.to_radians(),
                    outer: outer.to_radians(),
                };
            }
        }
        Ok(())
    }
}
