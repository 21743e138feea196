//! The rule a terrain's leaves are split and merged by, as the compute passes will apply it:
//! a leaf splits while its hypotenuse spans more than `target_px` pixels on screen (the
//! projected-edge rule of the hull stage's adaptive mode, `edge_level` in `patch.tesc`), merges
//! when its parent's would span no more, and merges whenever it lies wholly outside the view
//! frustum, so off-screen leaves coarsen.

use glam::{DMat4, DVec2, DVec3, DVec4};

use crate::leb::triangle;
use crate::subdivision::Want;

/// A camera as the rule sees it.
#[derive(Debug, Clone, Copy)]
pub struct View {
    pub eye: DVec3,
    /// Pixels per world unit at distance 1 (`FrameBlock.viewport.z`).
    pub pixels_per_unit: f64,
    /// Distances below this count as this (`FrameBlock.viewport.w`; negative: orthographic).
    pub near: f64,
    pub target_px: f64,
    /// World-space planes, inside where `dot(xyz, p) + w ≥ 0`.
    pub planes: [DVec4; 6],
}

impl View {
    /// A perspective camera at `eye` looking at `target`, `fov_y` radians, `height` pixels.
    pub fn look_at(eye: DVec3, target: DVec3, fov_y: f64, width: f64, height: f64, target_px: f64) -> View {
        let (near, far) = (0.05, 1e5);
        let vp = perspective(fov_y, width / height, near, far) * look_at(eye, target);
        View {
            eye,
            pixels_per_unit: 0.5 * height / (0.5 * fov_y).tan(),
            near,
            target_px,
            planes: frustum_planes(vp),
        }
    }

    /// Pixels the segment `a`–`b` spans, from its endpoints only (symmetric, so neighbours agree).
    pub fn pixels(&self, a: DVec3, b: DVec3) -> f64 {
        // A negative near distance is an orthographic camera (as in `FrameBlock.viewport.w`).
        let d = if self.near < 0.0 {
            1.0
        } else {
            self.eye.distance(0.5 * (a + b)).max(self.near)
        };
        a.distance(b) * self.pixels_per_unit / d
    }

    /// Whether the box `lo`–`hi` lies wholly outside one plane.
    pub fn culls(&self, lo: DVec3, hi: DVec3) -> bool {
        self.planes.iter().any(|p| {
            let n = p.truncate();
            // The box corner furthest along the plane's normal.
            let far = DVec3::new(
                if n.x >= 0.0 { hi.x } else { lo.x },
                if n.y >= 0.0 { hi.y } else { lo.y },
                if n.z >= 0.0 { hi.z } else { lo.z },
            );
            n.dot(far) + p.w < 0.0
        })
    }
}

/// A matrix from its rows.
fn rows(r: [DVec4; 4]) -> DMat4 {
    DMat4::from_cols(r[0], r[1], r[2], r[3]).transpose()
}

/// Right-handed view from `eye` toward `target`, +Y up.
fn look_at(eye: DVec3, target: DVec3) -> DMat4 {
    let f = (target - eye).normalize();
    let s = f.cross(DVec3::Y).normalize();
    let u = s.cross(f);
    rows([
        s.extend(-s.dot(eye)),
        u.extend(-u.dot(eye)),
        (-f).extend(f.dot(eye)),
        DVec4::W,
    ])
}

/// Right-handed perspective with Vulkan's 0..1 depth.
fn perspective(fov_y: f64, aspect: f64, near: f64, far: f64) -> DMat4 {
    let f = 1.0 / (0.5 * fov_y).tan();
    rows([
        DVec4::new(f / aspect, 0.0, 0.0, 0.0),
        DVec4::new(0.0, f, 0.0, 0.0),
        DVec4::new(0.0, 0.0, far / (near - far), near * far / (near - far)),
        DVec4::new(0.0, 0.0, -1.0, 0.0),
    ])
}

/// The six planes of a view-projection matrix (Gribb and Hartmann), normalised.
pub fn frustum_planes(vp: DMat4) -> [DVec4; 6] {
    let r = |i: usize| vp.row(i);
    // Vulkan depth runs 0..1: near is row 2 alone.
    [r(3) + r(0), r(3) - r(0), r(3) + r(1), r(3) - r(1), r(2), r(3) - r(2)].map(|p| p / p.truncate().length())
}

/// A square terrain: the unit square scaled to `size` metres around the origin in XZ, raised
/// by `height` (metres) within `height_range`.
pub struct Terrain<'a> {
    pub size: f64,
    pub height: &'a dyn Fn(DVec2) -> f64,
    pub height_range: (f64, f64),
}

impl Terrain<'_> {
    /// The world point of unit-square point `uv` (u along +X, v along +Z).
    pub fn world(&self, uv: DVec2) -> DVec3 {
        DVec3::new((uv.x - 0.5) * self.size, (self.height)(uv), (uv.y - 0.5) * self.size)
    }

    /// What leaf `k` asks for under `view` (`max_depth` leaves never ask to split).
    pub fn want(&self, view: &View, k: u64) -> Want {
        let t = triangle(k).map(|p| self.world(p));
        let lo = t[0].min(t[1]).min(t[2]);
        let hi = t[0].max(t[1]).max(t[2]);
        let (lo, hi) = (
            DVec3::new(lo.x, self.height_range.0, lo.z),
            DVec3::new(hi.x, self.height_range.1, hi.z),
        );
        if view.culls(lo, hi) {
            return Want::Merge;
        }
        if view.pixels(t[2], t[0]) > view.target_px {
            return Want::Split;
        }
        let parent = triangle(k >> 1).map(|p| self.world(p));
        if k >= 4 && view.pixels(parent[2], parent[0]) <= view.target_px {
            Want::Merge
        } else {
            Want::Keep
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{depth_of, Subdivision};

    fn hills(uv: DVec2) -> f64 {
        3.0 * (uv.x * 9.0).sin() * (uv.y * 7.0).cos()
    }

    fn terrain(size: f64) -> Terrain<'static> {
        Terrain {
            size,
            height: &hills,
            height_range: (-3.0, 3.0),
        }
    }

    #[test]
    fn the_target_is_met_where_the_camera_looks_and_culled_leaves_stay_coarse() {
        // A 4 km terrain, the eye 20 m up looking along it: 1 px near, a few leaves far off.
        let t = terrain(4000.0);
        let view = View::look_at(
            DVec3::new(0.0, 20.0, 0.0),
            DVec3::new(0.0, 0.0, -500.0),
            0.8,
            640.0,
            360.0,
            8.0,
        );
        let mut s = Subdivision::new(24).unwrap();
        let mut counts = Vec::new();
        for _ in 0..40 {
            counts.push(s.update(|k, _| t.want(&view, k)).leaves);
        }
        assert_eq!(counts[38], counts[39], "settled: {counts:?}");
        let mut culled_deep = 0;
        for &k in &s.leaves() {
            let tri = triangle(k).map(|p| t.world(p));
            let lo = tri[0].min(tri[1]).min(tri[2]);
            let hi = tri[0].max(tri[1]).max(tri[2]);
            if view.culls(DVec3::new(lo.x, -3.0, lo.z), DVec3::new(hi.x, 3.0, hi.z)) {
                culled_deep += (depth_of(k) > 12) as u32;
            } else if depth_of(k) < 24 {
                assert!(
                    view.pixels(tri[2], tri[0]) <= 8.0,
                    "visible leaf {k} spans more than the target"
                );
            }
        }
        let deepest = s.leaves().iter().map(|&k| depth_of(k)).max().unwrap();
        println!(
            "{} leaves, deepest {deepest}, {culled_deep} culled leaves deeper than 12",
            counts[39]
        );
        // Only conformity keeps culled leaves fine: far fewer than the visible ones.
        assert!((culled_deep as usize) * 10 < s.leaves().len(), "{culled_deep}");
        assert!(deepest >= 16, "near the eye the leaves get small: depth {deepest}");
    }

    #[test]
    fn the_frustum_keeps_what_is_in_front_and_culls_the_rest() {
        let v = View::look_at(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, 0.8, 100.0, 100.0, 1.0);
        let b = |c: DVec3| v.culls(c - DVec3::splat(0.1), c + DVec3::splat(0.1));
        assert!(!b(DVec3::ZERO));
        assert!(b(DVec3::new(0.0, 0.0, 10.0)), "behind the eye");
        assert!(b(DVec3::new(50.0, 0.0, 0.0)), "far to the right");
        assert!(b(DVec3::new(0.0, -50.0, 0.0)), "far below");
        // A box that straddles a plane is kept.
        assert!(!v.culls(DVec3::new(-100.0, -0.1, -0.1), DVec3::new(0.0, 0.1, 0.1)));
        // Pixels fall off with distance.
        let near = v.pixels(DVec3::new(0.0, 0.0, 4.0), DVec3::new(0.1, 0.0, 4.0));
        let far = v.pixels(DVec3::new(0.0, 0.0, -5.0), DVec3::new(0.1, 0.0, -5.0));
        let (dn, df) = (
            DVec3::new(0.05, 0.0, 4.0).distance(v.eye),
            DVec3::new(0.05, 0.0, -5.0).distance(v.eye),
        );
        assert!((near / far - df / dn).abs() < 1e-9, "{near} {far}");
        assert!((near - 0.1 * v.pixels_per_unit / dn).abs() < 1e-9);
    }

    #[test]
    fn a_camera_path_gives_the_same_leaves_every_run() {
        let t = terrain(500.0);
        let run = || {
            let mut s = Subdivision::new(20).unwrap();
            let mut counts = Vec::new();
            for f in 0..24 {
                let a = f as f64 * 0.15;
                let eye = DVec3::new(120.0 * a.cos(), 15.0, 120.0 * a.sin());
                let view = View::look_at(eye, DVec3::ZERO, 0.9, 320.0, 180.0, 4.0);
                counts.push(s.update(|k, _| t.want(&view, k)).leaves);
                crate::assert_conforming(&s);
            }
            (s, counts)
        };
        let (a, ca) = run();
        let (b, cb) = run();
        assert_eq!(ca, cb);
        assert_eq!(a, b);
        println!("leaf counts along the path: {ca:?}");
        assert!(ca.iter().max() > ca.iter().min(), "the leaves follow the camera");
    }
}
