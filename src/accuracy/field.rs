//! The exact displaced surface of a grid (bilinear in the height map's texels, as the GPU samples
//! it) and rays against it: a maximum-mipmap traversal (Tevs et al. 2008) that skips whole
//! blocks of texels the ray passes above, then solves each bilinear patch it enters.

use glam::{DVec3, Mat4, Vec2, Vec3};
use tessera_normalmap::HeightMap;

/// The exact displaced surface of a grid object: heights bilinear in the same texels the GPU
/// samples (texel centres at `(i + 0.5) / size`, repeating), `y = scale · (h − midlevel)` on a
/// `size` grid in the XZ plane centred at the origin (image top toward −Z), moved by `model`.
pub struct HeightField<'a> {
    pub map: &'a HeightMap,
    pub size: Vec2,
    pub uv_repeat: Vec2,
    pub scale: f32,
    pub midlevel: f32,
    pub model: Mat4,
}

impl HeightField<'_> {
    /// The surface's height above the grid's plane at object-space `(x, z)`.
    pub fn height_at(&self, x: f32, z: f32) -> f32 {
        let u = (x / self.size.x + 0.5) * self.uv_repeat.x;
        let v = (z / self.size.y + 0.5) * self.uv_repeat.y;
        self.scale * (self.map.sample_bilinear(u, v, true) - self.midlevel)
    }

    /// The first hit of the world-space ray `origin + t·dir` (dir unit length), as `t`. For many
    /// rays build one [`Tracer`] instead: this builds its pyramid each call.
    pub fn raycast(&self, origin: Vec3, dir: Vec3) -> Option<f32> {
        Tracer::new(self).raycast(origin, dir).map(|h| h.t)
    }
}

/// Where a ray met the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Along the world-space ray (the same in object space: the ray is mapped, not renormalised).
    pub t: f32,
    /// Object space.
    pub position: Vec3,
    /// The exact surface's unit normal in object space: the bilinear patch's own gradient.
    pub normal: Vec3,
    /// The texture coordinates there (before `uv_repeat` wraps them).
    pub uv: Vec2,
}

/// A ray tracer for one [`HeightField`]: its heights in world units and, for power-of-two
/// maps, a maximum pyramid over the bilinear patches (patch `(i, j)` spans samples `i..=i+1`,
/// `j..=j+1`, wrapping). Other sizes are marched patch by patch.
pub struct Tracer<'a> {
    field: &'a HeightField<'a>,
    inverse: Mat4,
    w: usize,
    h: usize,
    /// `scale · (h − midlevel)` per sample, rows from the top.
    ys: Vec<f32>,
    /// `levels[k]`: the highest y over each 2^k × 2^k block of patches.
    levels: Vec<Vec<f32>>,
    lo: f64,
    hi: f64,
}

impl<'a> Tracer<'a> {
    pub fn new(field: &'a HeightField<'a>) -> Self {
        let (w, h) = (field.map.width() as usize, field.map.height() as usize);
        let mut ys = Vec::with_capacity(w * h);
        for row in 0..h as u32 {
            for col in 0..w as u32 {
                ys.push(field.scale * (field.map.get(col, row) - field.midlevel));
            }
        }
        let at = |i: usize, j: usize| ys[(j % h) * w + (i % w)];
        let mut levels = vec![(0..w * h)
            .map(|k| {
                let (i, j) = (k % w, k / w);
                at(i, j).max(at(i + 1, j)).max(at(i, j + 1)).max(at(i + 1, j + 1))
            })
            .collect::<Vec<f32>>()];
        if w.is_power_of_two() && h.is_power_of_two() {
            let (mut lw, mut lh) = (w, h);
            while lw > 1 && lh > 1 {
                let prev = levels.last().expect("level 0");
                let (nw, nh) = (lw / 2, lh / 2);
                let next = (0..nw * nh)
                    .map(|k| {
                        let (i, j) = (2 * (k % nw), 2 * (k / nw));
                        let p = |i: usize, j: usize| prev[j * lw + i];
                        p(i, j).max(p(i + 1, j)).max(p(i, j + 1)).max(p(i + 1, j + 1))
                    })
                    .collect();
                levels.push(next);
                (lw, lh) = (nw, nh);
            }
        }
        let (a, b) = (
            -field.midlevel as f64 * field.scale as f64,
            (1.0 - field.midlevel as f64) * field.scale as f64,
        );
        Tracer {
            field,
            inverse: field.model.inverse(),
            w,
            h,
            ys,
            levels,
            lo: a.min(b),
            hi: a.max(b),
        }
    }

    fn y(&self, i: i64, j: i64) -> f64 {
        self.ys[j.rem_euclid(self.h as i64) as usize * self.w + i.rem_euclid(self.w as i64) as usize] as f64
    }

    fn level_max(&self, k: usize, i: i64, j: i64) -> f64 {
        let (lw, lh) = ((self.w >> k) as i64, (self.h >> k) as i64);
        self.levels[k][(j.rem_euclid(lh) * lw + i.rem_euclid(lw)) as usize] as f64
    }

    /// The first hit of the world-space ray `origin + t·dir`.
    pub fn raycast(&self, origin: Vec3, dir: Vec3) -> Option<Hit> {
        let o = self.inverse.transform_point3(origin).as_dvec3();
        let d = self.inverse.transform_vector3(dir).as_dvec3();
        let (t0, t1) = self.clip(o, d)?;
        let f = self.field;
        // Patch coordinates: p(t) = a + b·t, patch (i, j) = floor(p).
        let kx = f.uv_repeat.x as f64 * self.w as f64 / f.size.x as f64;
        let kz = f.uv_repeat.y as f64 * self.h as f64 / f.size.y as f64;
        let a = glam::DVec2::new(
            (o.x / f.size.x as f64 + 0.5) * f.uv_repeat.x as f64 * self.w as f64 - 0.5,
            (o.z / f.size.y as f64 + 0.5) * f.uv_repeat.y as f64 * self.h as f64 - 0.5,
        );
        let b = glam::DVec2::new(d.x * kx, d.z * kz);
        let ray = Ray { o, d, a, b };
        let t = self.traverse(&ray, t0, t1)?;
        let p = ray.o + ray.d * t;
        let (s, r) = (ray.a.x + ray.b.x * t, ray.a.y + ray.b.y * t);
        let (i, j) = (s.floor(), r.floor());
        let (fs, fr) = (s - i, r - j);
        let (i, j) = (i as i64, j as i64);
        let (h00, h10, h01, h11) = (self.y(i, j), self.y(i + 1, j), self.y(i, j + 1), self.y(i + 1, j + 1));
        let ds = (1.0 - fr) * (h10 - h00) + fr * (h11 - h01);
        let dr = (1.0 - fs) * (h01 - h00) + fs * (h11 - h10);
        let normal = DVec3::new(-ds * kx, 1.0, -dr * kz).normalize();
        let uv = Vec2::new(
            ((p.x / f.size.x as f64 + 0.5) * f.uv_repeat.x as f64) as f32,
            ((p.z / f.size.y as f64 + 0.5) * f.uv_repeat.y as f64) as f32,
        );
        Some(Hit {
            t: t as f32,
            position: p.as_vec3(),
            normal: normal.as_vec3(),
            uv,
        })
    }

    /// The ray's part inside the box the surface lies in (the grid's rectangle times the
    /// heights' slab), or `None`.
    fn clip(&self, o: DVec3, d: DVec3) -> Option<(f64, f64)> {
        let half = self.field.size.as_dvec2() * 0.5;
        // The slab a little thicker than the heights, so that a ray enters it above the surface
        // and leaves below even where the field is flat (a slab of no thickness).
        let pad = 1e-6 * half.max_element() + 1e-9;
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for (oc, dc, l, h) in [
            (o.x, d.x, -half.x, half.x),
            (o.y, d.y, self.lo - pad, self.hi + pad),
            (o.z, d.z, -half.y, half.y),
        ] {
            if dc.abs() < 1e-15 {
                if oc < l || oc > h {
                    return None;
                }
            } else {
                let (a, b) = ((l - oc) / dc, (h - oc) / dc);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        (t0 <= t1).then_some((t0, t1))
    }

    /// Walks the pyramid from its top: a block the ray stays above is skipped whole, the others
    /// are entered a level down, and each patch at level 0 is solved.
    fn traverse(&self, ray: &Ray, t0: f64, t1: f64) -> Option<f64> {
        let top = self.levels.len() - 1;
        let (mut t, mut k) = (t0, top);
        let mut guard = 0u64;
        while t <= t1 {
            guard += 1;
            if guard > 50_000_000 {
                return None;
            }
            let cell = (1u64 << k) as f64;
            let p = ray.a + ray.b * t;
            let (ci, cj) = ((p.x / cell).floor(), (p.y / cell).floor());
            let exit = |c: f64, a: f64, b: f64| {
                if b > 0.0 {
                    ((c + 1.0) * cell - a) / b
                } else if b < 0.0 {
                    (c * cell - a) / b
                } else {
                    f64::INFINITY
                }
            };
            let te = exit(ci, ray.a.x, ray.b.x)
                .min(exit(cj, ray.a.y, ray.b.y))
                .min(t1)
                .max(t);
            let y_low = (ray.o.y + ray.d.y * t).min(ray.o.y + ray.d.y * te);
            let next = te + 1e-9 * (1.0 + te.abs());
            if y_low > self.level_max(k, ci as i64, cj as i64) {
                t = next;
                k = (k + 1).min(top);
                continue;
            }
            if k > 0 {
                k -= 1;
                continue;
            }
            if let Some(hit) = self.solve_patch(ray, t, te, ci as i64, cj as i64) {
                return Some(hit);
            }
            t = next;
        }
        None
    }

    /// The first crossing of the ray through patch `(i, j)` between `ta` and `tb`: eight steps
    /// for the change of sign of (ray y − surface y), a cubic in t, from + to −, then bisection.
    fn solve_patch(&self, ray: &Ray, ta: f64, tb: f64, i: i64, j: i64) -> Option<f64> {
        let (h00, h10, h01, h11) = (self.y(i, j), self.y(i + 1, j), self.y(i, j + 1), self.y(i + 1, j + 1));
        let f = |t: f64| {
            let p = ray.a + ray.b * t;
            let (fs, fr) = ((p.x - i as f64).clamp(0.0, 1.0), (p.y - j as f64).clamp(0.0, 1.0));
            let top = h00 + (h10 - h00) * fs;
            let bottom = h01 + (h11 - h01) * fs;
            ray.o.y + ray.d.y * t - (top + (bottom - top) * fr)
        };
        // A sheet: a hit is a crossing from above, so a ray that enters the grid under its edge
        // is not stopped there.
        const STEPS: usize = 8;
        let mut prev = ta;
        let mut above = f(ta) > 0.0;
        for n in 1..=STEPS {
            let tn = ta + (tb - ta) * n as f64 / STEPS as f64;
            let now = f(tn) > 0.0;
            if above && !now {
                let (mut lo, mut hi) = (prev, tn);
                for _ in 0..48 {
                    let m = 0.5 * (lo + hi);
                    if f(m) > 0.0 {
                        lo = m;
                    } else {
                        hi = m;
                    }
                }
                return Some(0.5 * (lo + hi));
            }
            above = now;
            prev = tn;
        }
        None
    }
}

/// A ray in object space, and in patch coordinates `a + b·t`.
struct Ray {
    o: DVec3,
    d: DVec3,
    a: glam::DVec2,
    b: glam::DVec2,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bumps() -> HeightMap {
        HeightMap::from_fn(64, 64, |x, y| {
            let (fx, fy) = (x as f32 / 64.0, y as f32 / 64.0);
            0.5 + 0.25 * (fx * std::f32::consts::TAU * 3.0).sin() * (fy * std::f32::consts::TAU * 2.0).cos()
                + 0.2 * ((x * 7 + y * 13) % 5) as f32 / 5.0
        })
    }

    /// A plain march at a fiftieth of a texel, then bisection: slow and obviously right.
    fn march(f: &HeightField, o: Vec3, d: Vec3) -> Option<f32> {
        let inv = f.model.inverse();
        let (o, d) = (inv.transform_point3(o), inv.transform_vector3(d));
        let g = |t: f32| {
            let p = o + d * t;
            p.y - f.height_at(p.x, p.z)
        };
        let step = f.size.x / (f.map.width() as f32 * f.uv_repeat.x) / 50.0;
        // The surface is a sheet: a hit is a crossing from above it, not entering under its edge.
        let inside = |t: f32| {
            let p = o + d * t;
            p.x.abs() <= f.size.x / 2.0 && p.z.abs() <= f.size.y / 2.0
        };
        let mut t = 0.0;
        while t < 20.0 {
            if inside(t) && inside(t + step) && g(t) > 0.0 && g(t + step) <= 0.0 {
                let (mut a, mut b) = (t, t + step);
                for _ in 0..30 {
                    let m = 0.5 * (a + b);
                    if g(m) > 0.0 {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                return Some(0.5 * (a + b));
            }
            t += step;
        }
        None
    }

    #[test]
    fn the_pyramid_finds_what_a_fine_march_finds() {
        let map = bumps();
        for (repeat, model) in [
            (Vec2::ONE, Mat4::IDENTITY),
            (Vec2::new(3.0, 2.0), Mat4::from_translation(Vec3::new(0.2, -0.1, 0.0))),
        ] {
            let f = HeightField {
                map: &map,
                size: Vec2::new(4.0, 3.0),
                uv_repeat: repeat,
                scale: 0.3,
                midlevel: 0.5,
                model,
            };
            let tracer = Tracer::new(&f);
            let mut hits = 0;
            for k in 0..400 {
                let a = k as f32 * 0.61;
                let o = Vec3::new(2.5 * a.cos(), 0.8 + 0.5 * (a * 0.3).sin(), 2.0 * (a * 1.3).sin());
                // From steep to grazing (down 3° to 70°).
                let down = 0.05 + 1.2 * ((k * 37) % 100) as f32 / 100.0;
                let d = Vec3::new(-o.x + 0.3 * a.sin(), -down * 3.0, -o.z).normalize();
                let want = march(&f, o, d);
                let got = tracer.raycast(o, d).map(|h| h.t);
                match (want, got) {
                    (Some(w), Some(g)) => {
                        hits += 1;
                        assert!((w - g).abs() < 2e-3, "ray {k}: march {w}, pyramid {g}");
                    }
                    (None, None) => {}
                    (w, g) => panic!("ray {k}: march {w:?}, pyramid {g:?}"),
                }
            }
            assert!(hits > 300, "{hits} hits");
        }
    }

    #[test]
    fn a_flat_field_is_a_plane() {
        let flat = HeightMap::from_fn(1, 1, |_, _| 0.0);
        let f = HeightField {
            map: &flat,
            size: Vec2::splat(2.0),
            uv_repeat: Vec2::ONE,
            scale: 0.0,
            midlevel: 0.0,
            model: Mat4::IDENTITY,
        };
        let d = Vec3::new(0.3, -1.0, 0.2).normalize();
        let h = Tracer::new(&f).raycast(Vec3::new(0.0, 2.0, 0.0), d).unwrap();
        assert!((h.t - 2.0 / -d.y).abs() < 1e-4 && h.normal == Vec3::Y, "{h:?}");
        // From below, the sheet is not hit.
        assert!(Tracer::new(&f).raycast(Vec3::new(0.0, -2.0, 0.0), -d).is_none());
    }

    #[test]
    fn the_normal_is_the_patch_gradient() {
        // A ramp rising 0.5 per unit of x: the normal is (−0.5, 1, 0) normalised.
        let map = HeightMap::from_fn(16, 16, |x, _| x as f32 / 15.0);
        let f = HeightField {
            map: &map,
            size: Vec2::splat(16.0),
            uv_repeat: Vec2::ONE,
            scale: 7.5,
            midlevel: 0.0,
            model: Mat4::IDENTITY,
        };
        let h = Tracer::new(&f).raycast(Vec3::new(0.2, 20.0, 0.3), -Vec3::Y).unwrap();
        let want = Vec3::new(-0.5, 1.0, 0.0).normalize();
        assert!(h.normal.distance(want) < 1e-5, "{:?}", h.normal);
        assert!((h.position.y - f.height_at(0.2, 0.3)).abs() < 1e-4);
        assert!((h.uv - Vec2::new(0.2 / 16.0 + 0.5, 0.3 / 16.0 + 0.5)).length() < 1e-6);
    }
}
