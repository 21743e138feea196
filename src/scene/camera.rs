//! Validation of `[camera]`: perspective or orthographic, an optional `up`, and `frame = "all"`,
//! which aims the camera at every object and backs it off until they all fit.

use std::collections::BTreeMap;

use glam::Vec3;

use super::file::FileCamera;
use super::Validator;
use super::{Camera, Material, MeshSpec, Object, SceneError};

impl Validator<'_> {
    pub(super) fn camera(&self, c: &FileCamera) -> Result<Camera, SceneError> {
        let mut camera = Camera {
            position: self.finite3_f64("camera.position", c.position)?,
            target: self.finite3_f64("camera.target", c.target)?,
            fov_y_deg: c.fov_y_deg,
            near: c.near,
            far: c.far,
            up: None,
            ortho_height: None,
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
        if let Some(u) = c.up {
            let u = self.finite3("camera.up", u)?;
            let view = (camera.target - camera.position).normalize().as_vec3();
            if u.length() < 1e-6 || u.normalize().cross(view).length() < 1e-4 {
                return Err(self.err(
                    "camera.up",
                    "must be a direction that is not along the line of sight; e.g. [0, 1, 0]",
                ));
            }
            camera.up = Some(u.normalize());
        }
        let ortho = match c.projection.as_deref() {
            None => false,
            Some(p) => self.choice(
                "camera.projection",
                p,
                &[("perspective", false), ("orthographic", true)],
            )?,
        };
        match (ortho, c.height) {
            (true, Some(h)) if !(h.is_finite() && h > 0.0) => {
                return Err(self.err("camera.height", format!("{h} must be a positive height in metres")))
            }
            (true, h) => camera.ortho_height = Some(h.unwrap_or(2.0)),
            (false, Some(_)) => {
                return Err(self.err(
                    "camera.height",
                    "has no effect on a perspective camera; set projection = \"orthographic\" or remove it",
                ))
            }
            (false, None) => {}
        }
        if let Some(f) = c.frame.as_deref() {
            self.choice("camera.frame", f, &[("all", ())])?;
        }
        Ok(camera)
    }

    /// Aims at the centre of every object's bounds and moves back along the camera's own
    /// direction until the corners of the bounds fit the view of `aspect` (width / height) with a
    /// margin (an orthographic view grows to the bounding sphere instead); the near and far
    /// planes are set around the bounding sphere.
    pub(super) fn frame_all(
        &self,
        camera: &mut Camera,
        objects: &[Object],
        materials: &BTreeMap<String, Material>,
        aspect: f64,
    ) -> Result<(), SceneError> {
        let (mut lo, mut hi) = (glam::DVec3::splat(f64::MAX), glam::DVec3::splat(f64::MIN));
        for o in objects {
            let (a, b) = self.object_bounds(o, materials)?;
            for i in 0..8 {
                let c = Vec3::new(
                    if i & 1 == 0 { a.x } else { b.x },
                    if i & 2 == 0 { a.y } else { b.y },
                    if i & 4 == 0 { a.z } else { b.z },
                );
                let w = o.transform.transform_point3(c.as_dvec3());
                lo = lo.min(w);
                hi = hi.max(w);
            }
        }
        let centre = 0.5 * (lo + hi);
        let radius = (0.5 * (hi - lo).length()).max(1e-3);
        let near = camera.near as f64;
        let dir = (camera.position - camera.target).normalize();
        camera.target = centre;
        // A little margin, so that the silhouette does not touch the border.
        let margin = 1.1;
        match camera.ortho_height {
            Some(_) => {
                camera.ortho_height = Some((2.0 * radius * margin) as f32);
                camera.position = centre + dir * (radius * 2.0 + near);
            }
            None => {
                // Each corner p fits when its offset across the view is at most tan(half-angle)
                // times its depth, D − (p − c)·dir, for a camera D from the centre.
                let up = camera.up().as_dvec3();
                let right = up.cross(dir).normalize_or(glam::DVec3::X);
                let up = dir.cross(right);
                let ty = (0.5 * (camera.fov_y_deg as f64).to_radians()).tan() / margin;
                let tx = ty * aspect;
                let mut d = 0.0f64;
                for i in 0..8 {
                    let p = glam::DVec3::new(
                        if i & 1 == 0 { lo.x } else { hi.x },
                        if i & 2 == 0 { lo.y } else { hi.y },
                        if i & 4 == 0 { lo.z } else { hi.z },
                    ) - centre;
                    let need = (p.dot(up).abs() / ty).max(p.dot(right).abs() / tx) + p.dot(dir);
                    d = d.max(need);
                }
                camera.position = centre + dir * d.max(radius * 1e-3);
            }
        }
        // Near and far follow the bounds, so a 2 cm model is not clipped by the default 5 cm near
        // plane and a 2 km one not by the 200 m far plane.
        let dist = (camera.position - centre).length();
        camera.near = (dist - 1.5 * radius).max(dist * 1e-3) as f32;
        camera.far = (dist + 2.0 * radius) as f32;
        Ok(())
    }

    /// An object's bounds in its own space, from its mesh description (glTF files are read).
    fn object_bounds(&self, o: &Object, materials: &BTreeMap<String, Material>) -> Result<(Vec3, Vec3), SceneError> {
        let relief = o
            .material
            .as_ref()
            .and_then(|m| materials.get(m))
            .filter(|m| m.displace || m.parallax.is_some() || matches!(o.mesh, MeshSpec::Heightfield { .. }))
            .map(|m| m.height_scale.abs() * m.midlevel.abs().max((1.0 - m.midlevel).abs()))
            .unwrap_or(0.0);
        Ok(match &o.mesh {
            MeshSpec::Grid { size, .. } | MeshSpec::Heightfield { size, .. } => (
                Vec3::new(-0.5 * size.x, -relief, -0.5 * size.y),
                Vec3::new(0.5 * size.x, relief, 0.5 * size.y),
            ),
            MeshSpec::Cube { size } => (Vec3::splat(-0.5 * size - relief), Vec3::splat(0.5 * size + relief)),
            MeshSpec::Sphere { radius, .. } => (Vec3::splat(-radius - relief), Vec3::splat(radius + relief)),
            MeshSpec::Torus {
                radius, minor_radius, ..
            } => {
                let r = radius + minor_radius + relief;
                (
                    Vec3::new(-r, -minor_radius - relief, -r),
                    Vec3::new(r, minor_radius + relief, r),
                )
            }
            MeshSpec::Cylinder { radius, length, .. } => {
                let r = radius.max(0.5 * length) + relief;
                (Vec3::splat(-r), Vec3::splat(r))
            }
            MeshSpec::Gltf { path } => {
                let g = tessera_mesh::gltf::load(path, self.limits.gltf())
                    .map_err(|e| self.err(format!("objects[{}].path", o.index), e.to_string()))?;
                // The import applied the file's node transforms already; points and lines count.
                g.strokes
                    .iter()
                    .filter_map(|s| s.bounds())
                    .chain(g.mesh.bounds())
                    .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
                    .unwrap_or((Vec3::ZERO, Vec3::ZERO))
            }
        })
    }
}
