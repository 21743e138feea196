//! One texel's bake: its ray from the low surface, the high mesh's normal where it lands, that
//! normal in the low mesh's interpolated tangent frame, and occlusion around the hit.

use glam::{Mat3, Vec3, Vec4};
use tessera_mesh::tangents;
use tessera_mesh::Mesh;

use super::{lerp3, HighMesh};
use crate::raster::Texel;
use crate::rays::Hit;

/// Per-vertex orthonormal frames, exactly as the vertex stage builds them (varyings.glsl): T
/// Gram–Schmidt against N, B = sign(w) · N × T.
pub(super) fn shading_frames(low: &Mesh) -> Vec<Mat3> {
    (0..low.positions.len())
        .map(|i| {
            let n = low.normals[i].normalize_or(Vec3::Z);
            let t4 = low.tangents[i];
            let t = (t4.truncate() - n * n.dot(t4.truncate())).normalize_or(tangents::fallback_tangent(n));
            let b = n.cross(t) * if t4.w < 0.0 { -1.0 } else { 1.0 };
            Mat3::from_cols(t, b, n)
        })
        .collect()
}

/// A covered texel's ray and the frame its normal is expressed in.
#[derive(Clone, Copy)]
struct TexelRay {
    frame: Mat3,
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
}

/// What baking one texel reads.
pub(super) struct TexelBaker<'a> {
    pub(super) high: &'a HighMesh,
    pub(super) low: &'a Mesh,
    pub(super) tris: Vec<[u32; 3]>,
    pub(super) frames: Vec<Mat3>,
    pub(super) cage_positions: Option<Vec<Vec3>>,
    pub(super) front: f32,
    pub(super) back: f32,
    pub(super) diagonal: f32,
    pub(super) ao_distance: f32,
    pub(super) ao_rays: u32,
}

impl TexelBaker<'_> {
    /// Bakes one row's covered texels (`cov`) into `out` and `missed`; returns how many
    /// missed. Covered texels go in fours, one ray packet each: neighbours' rays are nearly
    /// parallel.
    /// `y` is the row's index in the map (it seeds the occlusion rays).
    pub(super) fn row(&self, cov: &[Option<Texel>], y: usize, out: &mut [Vec4], missed: &mut [bool]) -> usize {
        let size = cov.len();
        let xs: Vec<usize> = (0..cov.len()).filter(|&x| cov[x].is_some()).collect();
        let mut count = 0;
        for group in xs.chunks(4) {
            // Idle lanes (a row's last few texels) cast nothing.
            let mut rays = [TexelRay {
                frame: Mat3::IDENTITY,
                origin: Vec3::ZERO,
                dir: Vec3::Z,
                t_max: -1.0,
            }; 4];
            for (r, &x) in rays.iter_mut().zip(group) {
                if let Some(t) = cov[x] {
                    *r = self.texel_ray(t);
                }
            }
            let hits = self
                .high
                .caster
                .cast4(rays.map(|r| r.origin), rays.map(|r| r.dir), rays.map(|r| r.t_max));
            for ((r, hit), &x) in rays.iter().zip(hits).zip(group) {
                let (n, ao, miss) = self.shade(r, hit, (y * size + x) as u32);
                (out[x], missed[x]) = (n.extend(ao), miss);
                count += usize::from(miss);
            }
        }
        count
    }

    /// A covered texel's ray, and the interpolated frame its normal is expressed in.
    fn texel_ray(&self, Texel { triangle, bary }: Texel) -> TexelRay {
        let tri = self.tris[triangle as usize];
        let p = lerp3(&self.low.positions, tri, bary);
        let frame = lerp3(&self.frames, tri, bary);
        let n = frame.z_axis.normalize_or(Vec3::Z);
        let (origin, dir, t_max) = self.ray(tri, bary.to_array(), p, n);
        TexelRay {
            frame,
            origin,
            dir,
            t_max,
        }
    }

    /// The tangent-space normal, occlusion and whether the ray missed, given the texel's first
    /// cast (`index` seeds its occlusion rays).
    fn shade(&self, r: &TexelRay, first: Option<Hit>, index: u32) -> (Vec3, f32, bool) {
        let found = match first {
            Some(hit) => Some((r.origin, hit)),
            None => self.retry_nudged(r),
        };
        let Some((origin, hit)) = found else {
            return (Vec3::Z, 1.0, true);
        };
        let h = origin + r.dir * hit.t;
        // Occlusion rays leave along the unit normal; the map only needs its direction.
        let nh = self.high.normal(hit.triangle, hit.bary, self.ao_rays > 0);
        let ts = to_frame(&r.frame, nh);
        let ao = match self.ao_rays {
            0 => 1.0,
            _ => self.occlusion(h, nh, hit.normal, index),
        };
        (ts.normalize_or(Vec3::Z), ao, false)
    }

    /// The ray of a texel at `p` with normal `n`: from `front` above the surface down through
    /// it, or from the cage through it.
    fn ray(&self, tri: [u32; 3], w: [f32; 3], p: Vec3, n: Vec3) -> (Vec3, Vec3, f32) {
        let Some(cp) = &self.cage_positions else {
            return (p + n * self.front, -n, self.front + self.back);
        };
        let c: Vec3 = tri.iter().zip(w).map(|(&i, w)| cp[i as usize] * w).sum();
        let d = p - c;
        let len = d.length();
        if len > 1e-12 {
            (c, d / len, len + self.back)
        } else {
            (p + n * self.back, -n, 2.0 * self.back)
        }
    }

    /// A missed ray once more, nudged by 1e-5 of the diagonal across the surface (along the
    /// frame's tangent, then its bitangent), before it counts as a miss: a guard for a ray
    /// that grazes the high mesh's edges.
    fn retry_nudged(&self, r: &TexelRay) -> Option<(Vec3, Hit)> {
        let nudge = self.diagonal * 1e-5;
        [
            r.frame.x_axis.normalize_or(Vec3::X),
            r.frame.y_axis.normalize_or(Vec3::Y),
        ]
        .into_iter()
        .find_map(|axis| {
            let o = r.origin + axis * nudge;
            self.high.caster.cast(o, r.dir, r.t_max).map(|h| (o, h))
        })
    }

    /// The fraction of `ao_rays` cosine-weighted rays from hit `h` that escape within
    /// `ao_distance`.
    fn occlusion(&self, h: Vec3, nh: Vec3, geo: Vec3, index: u32) -> f32 {
        let geo = if geo.dot(nh) < 0.0 { -geo } else { geo };
        let o = h + geo * (self.diagonal * 1e-4);
        let blocked = ao_dirs(nh, self.ao_rays, index)
            .filter(|d| self.high.caster.occluded(o, *d, self.ao_distance))
            .count();
        1.0 - blocked as f32 / self.ao_rays as f32
    }
}

/// Hemisphere directions around `n`, cosine-weighted, rotated per texel (Cranley–Patterson).
fn ao_dirs(n: Vec3, count: u32, seed: u32) -> impl Iterator<Item = Vec3> {
    let t = tangents::fallback_tangent(n);
    let b = n.cross(t);
    let h = seed.wrapping_mul(0x9E37_79B9) ^ (seed >> 13).wrapping_mul(0x85EB_CA6B);
    let (r1, r2) = ((h & 0xFFFF) as f32 / 65536.0, (h >> 16) as f32 / 65536.0);
    (0..count).map(move |k| {
        let u = ((k as f32 + 0.5) / count as f32 + r1).fract();
        let w = (k as f32 * 0.618_034 + r2).fract();
        let (r, phi) = (u.sqrt(), std::f32::consts::TAU * w);
        (t * r * phi.cos() + b * r * phi.sin() + n * (1.0 - u).max(0.0).sqrt()).normalize_or(n)
    })
}

/// `frame⁻¹ · n`, by Cramer's rule (the transpose where the frame is singular). The renderer
/// rotates L and V by the interpolated frame, so the map must hold this (MikkTSpace's rule: bake
/// with the frame you shade with).
fn to_frame(frame: &Mat3, n: Vec3) -> Vec3 {
    let (t, b, z) = (frame.x_axis, frame.y_axis, frame.z_axis);
    let (bz, zt, tb) = (b.cross(z), z.cross(t), t.cross(b));
    let det = t.dot(bz);
    if det.abs() > 1e-6 {
        Vec3::new(n.dot(bz), n.dot(zt), n.dot(tb)) * (1.0 / det)
    } else {
        frame.transpose() * n
    }
}
