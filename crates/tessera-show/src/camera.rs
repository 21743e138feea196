//! The viewer's camera: orbit, pan and zoom about a target, WASD fly, frame a box, reset.
//! Pure maths on [`tessera::scene::Camera`] (double-precision positions, as the scene keeps
//! them); the window turns mouse and keys into these calls, and so does a script.

use glam::{DQuat, DVec3};
use tessera::scene::Camera;

/// Radians per pixel of mouse drag when orbiting.
pub const ORBIT_RAD_PER_PX: f64 = 0.005;
/// Zoom factor per scroll line (or per `zoom 1` in a script).
pub const ZOOM_PER_LINE: f64 = 0.9;

/// Moves a [`Camera`] the way a person looking around a model expects.
#[derive(Debug, Clone, Copy)]
pub struct Controller {
    pub camera: Camera,
    /// What R returns to.
    pub home: Camera,
}

impl Controller {
    pub fn new(camera: Camera) -> Self {
        Controller { camera, home: camera }
    }

    fn up(&self) -> DVec3 {
        self.camera.up.map(|u| u.as_dvec3()).unwrap_or(DVec3::Y)
    }

    /// Turns the eye about the target: `dx` pixels around the up axis, `dy` pixels over it
    /// (stopping short of the poles).
    pub fn orbit(&mut self, dx: f64, dy: f64) {
        let up = self.up();
        let offset = self.camera.position - self.camera.target;
        let dist = offset.length();
        if dist <= 0.0 || !dist.is_finite() {
            return;
        }
        let yawed = DQuat::from_axis_angle(up, -dx * ORBIT_RAD_PER_PX) * offset;
        let right = yawed.cross(up).normalize_or_zero();
        let pitched = if right == DVec3::ZERO {
            yawed
        } else {
            DQuat::from_axis_angle(right, -dy * ORBIT_RAD_PER_PX) * yawed
        };
        // Keep at least ~1° from the up axis, so the view never flips.
        let cos = pitched.normalize().dot(up);
        let next = if cos.abs() < 0.9998 { pitched } else { yawed };
        self.camera.position = self.camera.target + next;
    }

    /// Slides eye and target across the view by `dx`, `dy` pixels of a `height_px`-tall view
    /// (the point under the cursor stays under it at the target's depth).
    pub fn pan(&mut self, dx: f64, dy: f64, height_px: f64) {
        let dist = (self.camera.position - self.camera.target).length();
        let span = match self.camera.ortho_height {
            Some(h) => h as f64,
            None => 2.0 * dist * (0.5 * (self.camera.fov_y_deg as f64).to_radians()).tan(),
        };
        let per_px = span / height_px.max(1.0);
        let forward = (self.camera.target - self.camera.position).normalize_or_zero();
        let right = forward.cross(self.up()).normalize_or_zero();
        let up = right.cross(forward);
        let delta = (-dx * right + dy * up) * per_px;
        self.camera.position += delta;
        self.camera.target += delta;
    }

    /// Moves the eye towards the target by `ZOOM_PER_LINE^lines` (negative lines move away);
    /// an orthographic view narrows instead. Near and far scale along.
    pub fn zoom(&mut self, lines: f64) {
        let f = ZOOM_PER_LINE.powf(lines).clamp(1e-3, 1e3);
        if let Some(h) = self.camera.ortho_height {
            self.camera.ortho_height = Some((h as f64 * f) as f32);
            return;
        }
        let offset = self.camera.position - self.camera.target;
        self.camera.position = self.camera.target + offset * f;
    }

    /// WASD: moves eye and target `forward` and `right` metres (negative: back, left) and `up`.
    pub fn fly(&mut self, forward: f64, right: f64, up: f64) {
        let f = (self.camera.target - self.camera.position).normalize_or_zero();
        let r = f.cross(self.up()).normalize_or_zero();
        let delta = f * forward + r * right + self.up() * up;
        self.camera.position += delta;
        self.camera.target += delta;
    }

    /// The fly speed for one frame: a fifth of the distance to the target per second.
    pub fn fly_step(&self, seconds: f64) -> f64 {
        0.2 * (self.camera.position - self.camera.target).length() * seconds
    }

    /// F: aims at the box's centre and backs off along the current direction until its
    /// bounding sphere fits the view, near and far around it.
    pub fn frame(&mut self, lo: DVec3, hi: DVec3) {
        let centre = 0.5 * (lo + hi);
        let radius = (0.5 * (hi - lo).length()).max(1e-3);
        let dir = (self.camera.position - self.camera.target).normalize_or(DVec3::Z);
        let half = (0.5 * (self.camera.fov_y_deg as f64).to_radians()).clamp(0.01, 1.5);
        let dist = match self.camera.ortho_height {
            Some(_) => {
                self.camera.ortho_height = Some((2.2 * radius) as f32);
                2.0 * radius
            }
            None => 1.1 * radius / half.sin(),
        };
        self.camera.target = centre;
        self.camera.position = centre + dir * dist;
        self.camera.near = ((dist - 1.5 * radius).max(dist * 1e-3)) as f32;
        self.camera.far = (dist + 2.0 * radius) as f32;
    }

    /// R: back to the scene's camera.
    pub fn reset(&mut self) {
        self.camera = self.home;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam() -> Camera {
        Camera {
            position: DVec3::new(0.0, 0.0, 10.0),
            target: DVec3::ZERO,
            fov_y_deg: 45.0,
            near: 0.1,
            far: 100.0,
            up: None,
            ortho_height: None,
        }
    }

    #[test]
    fn orbit_keeps_the_distance_and_stops_short_of_the_pole() {
        let mut c = Controller::new(cam());
        c.orbit(300.0, 0.0);
        assert!(((c.camera.position - c.camera.target).length() - 10.0).abs() < 1e-9);
        assert!(c.camera.position.x.abs() > 1.0, "turned: {:?}", c.camera.position);
        for _ in 0..100 {
            c.orbit(0.0, 500.0);
        }
        let d = (c.camera.position - c.camera.target).normalize();
        assert!(d.dot(DVec3::Y).abs() < 0.9999, "never over the pole: {d:?}");
        assert!(c.camera.position.is_finite());
    }

    #[test]
    fn pan_moves_eye_and_target_together() {
        let mut c = Controller::new(cam());
        c.pan(100.0, 0.0, 500.0);
        assert!(c.camera.position.x < 0.0 && c.camera.target.x < 0.0);
        assert_eq!(c.camera.position - c.camera.target, DVec3::new(0.0, 0.0, 10.0));
    }

    #[test]
    fn zoom_in_and_out_are_inverse_and_reset_returns_home() {
        let mut c = Controller::new(cam());
        c.zoom(3.0);
        assert!(c.camera.position.z < 10.0);
        c.zoom(-3.0);
        assert!((c.camera.position.z - 10.0).abs() < 1e-9);
        c.fly(1.0, 2.0, 0.0);
        c.reset();
        assert_eq!(c.camera.position, DVec3::new(0.0, 0.0, 10.0));
    }

    #[test]
    fn frame_fits_the_box_in_view() {
        let mut c = Controller::new(cam());
        c.frame(DVec3::splat(99.0), DVec3::splat(101.0));
        assert_eq!(c.camera.target, DVec3::splat(100.0));
        let dist = (c.camera.position - c.camera.target).length();
        let radius = 3f64.sqrt();
        assert!(dist * (22.5f64).to_radians().sin() >= radius, "{dist}");
        assert!(c.camera.near > 0.0 && (c.camera.far as f64) > dist + radius);
    }
}
