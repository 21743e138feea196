//! The baker: rays from the low mesh's texels to the high mesh, normals into the low frame.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{Mat3, Vec2, Vec3, Vec4};
use rayon::prelude::*;
use tessera_mesh::tangents::{self, Method};
use tessera_mesh::Mesh;

use crate::raster::{rasterize, Texel};
use crate::rays::{Caster, Hit};
use crate::reach::{measure_reach, Reach};
use crate::{dilate, Error, Result};

/// The largest bake, per side.
pub const MAX_SIZE: u32 = 8192;

/// A decoded tangent-space normal map of the high mesh: `(n + 1) / 2`, +Y up (glTF).
#[derive(Debug, Clone)]
pub struct NormalTexture {
    pub width: u32,
    pub height: u32,
    /// Decoded to [-1, 1], row 0 at the top.
    pub texels: Vec<Vec3>,
    /// glTF's `normalTexture.scale`: x and y are multiplied by it.
    pub scale: f32,
}

impl NormalTexture {
    /// Decodes an 8- or 16-bit image file.
    pub fn open(path: &Path, scale: f32) -> Result<NormalTexture> {
        let img = image::ImageReader::open(path)
            .map_err(|source| Error::Io {
                path: path.to_path_buf(),
                source,
            })?
            .with_guessed_format()
            .map_err(|source| Error::Io {
                path: path.to_path_buf(),
                source,
            })?
            .decode()
            .map_err(|e| Error::Image {
                path: path.to_path_buf(),
                msg: e.to_string(),
            })?;
        Ok(Self::from_image(&img, scale))
    }

    pub fn from_image(img: &image::DynamicImage, scale: f32) -> NormalTexture {
        let rgb = img.to_rgb32f();
        NormalTexture {
            width: rgb.width(),
            height: rgb.height(),
            texels: rgb.pixels().map(|p| Vec3::from_array(p.0) * 2.0 - 1.0).collect(),
            scale,
        }
    }

    /// Bilinear, repeating, at a glTF UV.
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let (w, h) = (self.width as i64, self.height as i64);
        let x = uv.x * w as f32 - 0.5;
        let y = uv.y * h as f32 - 0.5;
        let (fx, fy) = (x.floor(), y.floor());
        let (ax, ay) = (x - fx, y - fy);
        let at = |i: i64, j: i64| self.texels[(j.rem_euclid(h) * w + i.rem_euclid(w)) as usize];
        let (i, j) = (fx as i64, fy as i64);
        let top = at(i, j).lerp(at(i + 1, j), ax);
        let bottom = at(i, j + 1).lerp(at(i + 1, j + 1), ax);
        top.lerp(bottom, ay)
    }
}

/// The mesh rays hit, with its BVH and its normal maps (one optional map per submesh).
pub struct HighMesh {
    mesh: Mesh,
    caster: Caster,
    tris: Vec<[u32; 3]>,
    /// Per triangle: index into `maps`.
    tri_map: Vec<Option<u32>>,
    maps: Vec<Arc<NormalTexture>>,
}

impl HighMesh {
    /// `normal_maps[i]` is submesh `i`'s tangent-space map, if any. Tangents are generated with
    /// MikkTSpace where a map needs them and the mesh has none (as glTF asks).
    pub fn new(mut mesh: Mesh, normal_maps: Vec<Option<Arc<NormalTexture>>>) -> Result<HighMesh> {
        mesh.validate()?;
        if normal_maps.iter().any(Option::is_some) && mesh.tangents.len() != mesh.positions.len() {
            tangents::generate(&mut mesh, Method::Mikktspace);
        }
        let caster = Caster::new(&mesh, "high")?;
        let tris = mesh.triangles();
        let mut tri_map = vec![None; tris.len()];
        let mut maps = Vec::new();
        for (s, map) in mesh.submeshes.iter().zip(&normal_maps) {
            if let Some(m) = map {
                maps.push(m.clone());
                let (a, b) = (s.first_index as usize / 3, (s.first_index + s.index_count) as usize / 3);
                for t in tri_map.iter_mut().take(b.min(tris.len())).skip(a) {
                    *t = Some(maps.len() as u32 - 1);
                }
            }
        }
        Ok(HighMesh {
            mesh,
            caster,
            tris,
            tri_map,
            maps,
        })
    }

    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The shading normal at barycentric `b` of triangle `t`, perturbed by its normal map.
    fn normal(&self, t: usize, b: Vec3) -> Vec3 {
        let tri = self.tris[t];
        let lerp3 = |a: &[Vec3]| {
            tri.iter()
                .zip(b.to_array())
                .map(|(&i, w)| a[i as usize] * w)
                .sum::<Vec3>()
        };
        let n = lerp3(&self.mesh.normals).normalize_or(Vec3::Z);
        let Some(mi) = self.tri_map[t] else { return n };
        let map = &self.maps[mi as usize];
        let uv: Vec2 = tri
            .iter()
            .zip(b.to_array())
            .map(|(&i, w)| self.mesh.uvs[i as usize] * w)
            .sum();
        let t4: Vec4 = tri
            .iter()
            .zip(b.to_array())
            .map(|(&i, w)| self.mesh.tangents[i as usize] * w)
            .sum();
        let tt = (t4.truncate() - n * n.dot(t4.truncate())).normalize_or(tangents::fallback_tangent(n));
        let bb = n.cross(tt) * if t4.w < 0.0 { -1.0 } else { 1.0 };
        let m = map.sample(uv);
        (tt * m.x * map.scale + bb * m.y * map.scale + n * m.z).normalize_or(n)
    }
}

/// Where rays start and how far they go.
#[derive(Debug, Clone)]
pub enum Rays {
    /// From `front` above the low surface, along −N, to `back` below it; both in world units.
    Distances { front: f32, back: f32 },
    /// From the matching point of a cage (same vertices and triangles as the low mesh) through
    /// the low surface to `back` below it.
    Cage { cage: Mesh, back: f32 },
}

/// What to bake.
#[derive(Debug, Clone)]
pub struct BakeDesc {
    /// Texels per side, 1..=8192.
    pub size: u32,
    /// `None`: front and back each 2% of the low mesh's bounding-box diagonal.
    pub rays: Option<Rays>,
    /// Edge padding in texels (Blender's default is 16).
    pub padding: u32,
    /// The tangent frame, when the low mesh brings none. Must be the renderer's.
    pub tangents: Method,
    /// Ambient-occlusion rays per texel (0: none).
    pub ao_rays: u32,
    /// Occluders farther than this do not count; `None`: 10% of the diagonal.
    pub ao_distance: Option<f32>,
}

impl Default for BakeDesc {
    fn default() -> Self {
        BakeDesc {
            size: 1024,
            rays: None,
            padding: 16,
            tangents: Method::Mikktspace,
            ao_rays: 0,
            ao_distance: None,
        }
    }
}

/// A typical explicit front and back distance, as a fraction of the low mesh's diagonal
/// (Substance Painter's default). [`BakeDesc::rays`] `None` measures the reach instead
/// ([`crate::measure_reach`]).
pub const DEFAULT_RELATIVE_DISTANCE: f32 = 0.02;

/// What the bake did.
#[derive(Debug, Clone, Default)]
pub struct BakeReport {
    pub size: u32,
    /// Texels inside the low mesh's UV triangles.
    pub covered: usize,
    /// Of those, texels whose rays hit nothing (they keep the low normal, (0, 0, 1)).
    pub missed: usize,
    pub overlapping: usize,
    pub outside_triangles: usize,
    pub degenerate_uv_triangles: usize,
    /// The ray distances used, in world units.
    pub front: f32,
    pub back: f32,
    pub diagonal: f32,
    pub threads: usize,
    pub elapsed: Duration,
    /// Whether the low mesh's tangents came from the caller (file or loader) rather than
    /// [`BakeDesc::tangents`].
    pub tangents_supplied: bool,
    /// The measured reach, where the distances were measured ([`BakeDesc::rays`] `None`).
    pub reach: Option<Reach>,
}

impl BakeReport {
    pub fn miss_ratio(&self) -> f32 {
        self.missed as f32 / self.covered.max(1) as f32
    }
}

/// A bake: tangent-space normals in [-1, 1] (row 0 at the top), and occlusion if asked for.
#[derive(Debug, Clone)]
pub struct Baked {
    pub size: u32,
    pub normals: Vec<Vec3>,
    /// Texels inside the UV layout (before padding).
    pub covered: Vec<bool>,
    /// Covered texels whose rays hit nothing.
    pub missed: Vec<bool>,
    pub occlusion: Option<Vec<f32>>,
    pub report: BakeReport,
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

/// Bakes `high` into `low`'s UV layout. `progress` is called with the number of rows done.
pub fn bake(high: &HighMesh, low: &Mesh, desc: &BakeDesc, progress: &(dyn Fn(usize) + Sync)) -> Result<Baked> {
    let start = Instant::now();
    check_low(low, desc)?;
    let mut low = low.clone();
    let tangents_supplied = low.tangents.len() == low.positions.len();
    if !tangents_supplied {
        tangents::generate(&mut low, desc.tangents);
    }
    let (lo, hi) = low.bounds().expect("validated non-empty");
    let diagonal = (hi - lo).length();
    let (front, back, cage, reach) = ray_limits(high, &low, desc)?;
    let cov = rasterize(&low, desc.size);
    let cage_positions = match cage {
        None => None,
        Some(c) => Some(cage_positions_for(&low, c)?),
    };
    let texel_baker = TexelBaker {
        high,
        low: &low,
        tris: low.triangles(),
        frames: shading_frames(&low),
        cage_positions,
        front,
        back,
        diagonal,
        ao_distance: desc.ao_distance.unwrap_or(diagonal * 0.1),
        ao_rays: desc.ao_rays,
    };
    let size = desc.size as usize;
    let rows_done = AtomicUsize::new(0);
    let missed = AtomicUsize::new(0);
    // Rows in parallel, each written in place: rays along a row are coherent in the BVH.
    let mut texels = vec![(Vec3::Z, 1.0f32, false); size * size];
    texels.par_chunks_mut(size).enumerate().for_each(|(y, row)| {
        let mut row_missed = 0;
        for (x, out) in row.iter_mut().enumerate() {
            if let Some(t) = cov.texels[y * size + x] {
                *out = texel_baker.texel(t, (y * size + x) as u32);
                row_missed += usize::from(out.2);
            }
        }
        missed.fetch_add(row_missed, Ordering::Relaxed);
        progress(rows_done.fetch_add(1, Ordering::Relaxed) + 1);
    });
    let report = BakeReport {
        size: desc.size,
        covered: cov.covered(),
        missed: missed.into_inner(),
        overlapping: cov.overlapping,
        outside_triangles: cov.outside,
        degenerate_uv_triangles: cov.degenerate,
        front,
        back,
        diagonal,
        threads: rayon::current_num_threads(),
        elapsed: start.elapsed(),
        tangents_supplied,
        reach,
    };
    let covered: Vec<bool> = cov.texels.par_iter().map(Option::is_some).collect();
    Ok(finish(texels, covered, desc, report))
}

/// Refuses a size out of range and a low mesh with no triangles or no UV layout.
fn check_low(low: &Mesh, desc: &BakeDesc) -> Result<()> {
    if desc.size == 0 || desc.size > MAX_SIZE {
        return Err(Error::Invalid(format!(
            "--size {}: use 1..={MAX_SIZE} texels per side (e.g. 1024)",
            desc.size
        )));
    }
    low.validate()?;
    if low.triangles().is_empty() {
        return Err(Error::Invalid(
            "the low mesh has no triangles: export a triangle mesh to bake into".into(),
        ));
    }
    if low.uvs.iter().all(|&uv| uv == low.uvs[0]) {
        return Err(Error::Invalid(
            "the low mesh has no UV layout (TEXCOORD_0 is missing or constant): unwrap it first (Blender: UV ▸ Smart UV Project) and export with UVs".into(),
        ));
    }
    Ok(())
}

/// How far rays reach in front of and behind the low surface (measured where `desc.rays` is
/// `None`), and the cage they start from instead, if any.
fn ray_limits<'a>(high: &HighMesh, low: &Mesh, desc: &'a BakeDesc) -> Result<RayLimits<'a>> {
    let (front, back, cage, reach) = match &desc.rays {
        None => {
            let r = measure_reach(&high.mesh, low)?;
            (r.front, r.back, None, Some(r))
        }
        Some(Rays::Distances { front, back }) => (*front, *back, None, None),
        Some(Rays::Cage { cage, back }) => (0.0, *back, Some(cage), None),
    };
    for (name, d) in [("front", front), ("back", back)] {
        if !(d.is_finite() && d >= 0.0) {
            return Err(Error::Invalid(format!(
                "--max-{name} {d}: use a distance ≥ 0 (a fraction of the bounding-box diagonal)"
            )));
        }
    }
    Ok((front, back, cage, reach))
}

/// Per-vertex orthonormal frames, exactly as the vertex stage builds them (varyings.glsl): T
/// Gram–Schmidt against N, B = sign(w) · N × T.
fn shading_frames(low: &Mesh) -> Vec<Mat3> {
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

/// Ray limits: front, back, the cage, and the measured reach.
type RayLimits<'a> = (f32, f32, Option<&'a Mesh>, Option<Reach>);

/// What baking one texel reads.
struct TexelBaker<'a> {
    high: &'a HighMesh,
    low: &'a Mesh,
    tris: Vec<[u32; 3]>,
    frames: Vec<Mat3>,
    cage_positions: Option<Vec<Vec3>>,
    front: f32,
    back: f32,
    diagonal: f32,
    ao_distance: f32,
    ao_rays: u32,
}

impl TexelBaker<'_> {
    /// The tangent-space normal, occlusion and whether the ray missed, for a covered texel
    /// (`index` seeds its occlusion rays).
    fn texel(&self, Texel { triangle, bary }: Texel, index: u32) -> (Vec3, f32, bool) {
        let tri = self.tris[triangle as usize];
        let w = bary.to_array();
        let p: Vec3 = tri
            .iter()
            .zip(w)
            .map(|(&i, w)| self.low.positions[i as usize] * w)
            .sum();
        let frame = tri
            .iter()
            .zip(w)
            .fold(Mat3::ZERO, |m, (&i, w)| m + self.frames[i as usize] * w);
        let n = frame.z_axis.normalize_or(Vec3::Z);
        let (origin, dir, t_max) = self.ray(tri, w, p, n);
        let Some((origin, hit)) = self.cast_nudged(origin, dir, t_max, &frame) else {
            return (Vec3::Z, 1.0, true);
        };
        let t = hit.triangle;
        let h = origin + dir * hit.t;
        let nh = self.high.normal(t, barycentric(self.high, t, h));
        // The renderer rotates L and V by the interpolated frame, so the map must hold
        // `frame⁻¹ · n` (MikkTSpace's rule: bake with the frame you shade with).
        let ts = if frame.determinant().abs() > 1e-6 {
            frame.inverse() * nh
        } else {
            frame.transpose() * nh
        };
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

    /// The first high-surface hit along the ray. A ray exactly along a shared edge of the high
    /// mesh can slip between its two triangles (the test is not watertight): retry nudged by
    /// 1e-5 of the diagonal across the surface before calling it a miss.
    fn cast_nudged(&self, origin: Vec3, dir: Vec3, t_max: f32, frame: &Mat3) -> Option<(Vec3, Hit)> {
        let nudge = self.diagonal * 1e-5;
        let cast = |o: Vec3| self.high.caster.cast(o, dir, t_max);
        cast(origin)
            .map(|h| (origin, h))
            .or_else(|| {
                let o = origin + frame.x_axis.normalize_or(Vec3::X) * nudge;
                cast(o).map(|h| (o, h))
            })
            .or_else(|| {
                let o = origin + frame.y_axis.normalize_or(Vec3::Y) * nudge;
                cast(o).map(|h| (o, h))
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

/// The baked maps: padded past the UV islands' edges, with the miss mask and occlusion.
fn finish(texels: Vec<(Vec3, f32, bool)>, covered: Vec<bool>, desc: &BakeDesc, report: BakeReport) -> Baked {
    let size = desc.size as usize;
    let missed_mask: Vec<bool> = texels.par_iter().map(|t| t.2).collect();
    let mut values: Vec<Vec4> = texels.par_iter().map(|(n, ao, _)| n.extend(*ao)).collect();
    drop(texels);
    let mut filled = covered.clone();
    dilate::dilate(&mut values, &mut filled, size, size, desc.padding);
    Baked {
        size: desc.size,
        normals: values.par_iter().map(|v| v.truncate()).collect(),
        covered,
        missed: missed_mask,
        occlusion: (desc.ao_rays > 0).then(|| values.iter().map(|v| v.w).collect()),
        report,
    }
}

/// Barycentric coordinates of `p` in high triangle `t`.
fn barycentric(high: &HighMesh, t: usize, p: Vec3) -> Vec3 {
    let [a, b, c] = high.tris[t].map(|i| high.mesh.positions[i as usize]);
    let (v0, v1, v2) = (b - a, c - a, p - a);
    let (d00, d01, d11) = (v0.dot(v0), v0.dot(v1), v1.dot(v1));
    let (d20, d21) = (v2.dot(v0), v2.dot(v1));
    let den = d00 * d11 - d01 * d01;
    if den.abs() < f32::MIN_POSITIVE {
        return Vec3::splat(1.0 / 3.0);
    }
    let y = (d11 * d20 - d01 * d21) / den;
    let z = (d00 * d21 - d01 * d20) / den;
    Vec3::new(1.0 - y - z, y, z)
}

/// The cage's positions per low vertex. Tangent generation may split low vertices, so cage
/// vertices are matched through the low mesh's own positions (same index = same corner).
fn cage_positions_for(low: &Mesh, cage: &Mesh) -> Result<Vec<Vec3>> {
    let lt = low.triangles();
    let ct = cage.triangles();
    if lt.len() != ct.len() {
        return Err(Error::Invalid(format!(
            "--cage has {} triangles but the low mesh has {}: export the cage from the low mesh (same topology, pushed outward)",
            ct.len(),
            lt.len()
        )));
    }
    let mut out = low.positions.clone();
    for (l, c) in lt.iter().zip(&ct) {
        for k in 0..3 {
            out[l[k] as usize] = cage.positions[c[k] as usize];
        }
    }
    Ok(out)
}

/// `(n + 1) / 2` per channel, rounded to nearest, as an 8- or 16-bit RGB image.
pub fn encode_normals(b: &Baked, bits: u8) -> image::DynamicImage {
    let s = b.size;
    let enc = |c: f32, max: f32| (((c.clamp(-1.0, 1.0) + 1.0) * 0.5) * max).round();
    if bits == 16 {
        let data: Vec<u16> = b
            .normals
            .iter()
            .flat_map(|n| n.to_array().map(|c| enc(c, 65535.0) as u16))
            .collect();
        image::DynamicImage::ImageRgb16(image::ImageBuffer::from_raw(s, s, data).expect("sized"))
    } else {
        let data: Vec<u8> = b
            .normals
            .iter()
            .flat_map(|n| n.to_array().map(|c| enc(c, 255.0) as u8))
            .collect();
        image::DynamicImage::ImageRgb8(image::ImageBuffer::from_raw(s, s, data).expect("sized"))
    }
}

/// Where rays missed, as an 8-bit grey image the size of the map: white where a covered texel
/// found no high surface, mid grey where one did, black outside the UV layout.
pub fn encode_missed(b: &Baked) -> image::DynamicImage {
    let data: Vec<u8> = b
        .covered
        .iter()
        .zip(&b.missed)
        .map(|(&c, &m)| match (c, m) {
            (_, true) => 255,
            (true, false) => 96,
            (false, false) => 0,
        })
        .collect();
    image::DynamicImage::ImageLuma8(image::ImageBuffer::from_raw(b.size, b.size, data).expect("sized"))
}

/// Occlusion as an 8-bit grey image (white: open).
pub fn encode_occlusion(b: &Baked) -> Option<image::DynamicImage> {
    let ao = b.occlusion.as_ref()?;
    let data: Vec<u8> = ao.iter().map(|&a| (a.clamp(0.0, 1.0) * 255.0).round() as u8).collect();
    Some(image::DynamicImage::ImageLuma8(
        image::ImageBuffer::from_raw(b.size, b.size, data).expect("sized"),
    ))
}
