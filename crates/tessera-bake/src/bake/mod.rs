//! The baker: rays from the low mesh's texels to the high mesh, normals into the low frame.

use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::{Vec2, Vec3, Vec4};
use rayon::prelude::*;
use tessera_mesh::tangents::{self, Method};
use tessera_mesh::Mesh;

use crate::raster::{Rasterizer, BAND};
use crate::rays::Caster;
use crate::reach::{measure_reach, Reach};
use crate::{dilate, Error, Result};

mod encode;
mod texel;

pub use encode::{encode_missed, encode_normals, encode_occlusion};
use texel::{shading_frames, TexelBaker};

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
    /// Only its direction (any length) where `unit` is false and no normal map perturbs it: a
    /// caller that normalises later skips a square root.
    #[inline]
    fn normal(&self, t: usize, b: Vec3, unit: bool) -> Vec3 {
        let tri = self.tris[t];
        let n = lerp3(&self.mesh.normals, tri, b);
        let mi = self.tri_map[t];
        if !unit && mi.is_none() {
            return if n.length_squared() > f32::MIN_POSITIVE {
                n
            } else {
                Vec3::Z
            };
        }
        let n = n.normalize_or(Vec3::Z);
        let Some(mi) = mi else { return n };
        let map = &self.maps[mi as usize];
        let uv = lerp3(&self.mesh.uvs, tri, b);
        let t4 = lerp3(&self.mesh.tangents, tri, b);
        let tt = (t4.truncate() - n * n.dot(t4.truncate())).normalize_or(tangents::fallback_tangent(n));
        let bb = n.cross(tt) * if t4.w < 0.0 { -1.0 } else { 1.0 };
        let m = map.sample(uv);
        (tt * m.x * map.scale + bb * m.y * map.scale + n * m.z).normalize_or(n)
    }
}

/// `v` at weights `w` of triangle `tri`'s corners.
#[inline(always)]
fn lerp3<T>(v: &[T], tri: [u32; 3], w: Vec3) -> T
where
    T: Copy + std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T>,
{
    v[tri[0] as usize] * w.x + v[tri[1] as usize] * w.y + v[tri[2] as usize] * w.z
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
    let raster = Rasterizer::new(&low, desc.size);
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
    // Bands of rows in parallel: each is rasterised, then baked while its coverage is in cache.
    let mut values = vec![Vec4::new(0.0, 0.0, 1.0, 1.0); size * size];
    let mut missed_mask = vec![false; size * size];
    let mut covered = vec![false; size * size];
    let overlapping = AtomicUsize::new(0);
    values
        .par_chunks_mut(BAND * size)
        .zip(missed_mask.par_chunks_mut(BAND * size))
        .zip(covered.par_chunks_mut(BAND * size))
        .enumerate()
        .for_each(|(band, ((out, band_missed), band_covered))| {
            let mut cov = vec![None; out.len()];
            overlapping.fetch_add(raster.band(&mut cov, band * BAND), Ordering::Relaxed);
            for (c, t) in band_covered.iter_mut().zip(&cov) {
                *c = t.is_some();
            }
            for r in 0..out.len() / size {
                let rows = r * size..(r + 1) * size;
                let y = band * BAND + r;
                let m = texel_baker.row(&cov[rows.clone()], y, &mut out[rows.clone()], &mut band_missed[rows]);
                missed.fetch_add(m, Ordering::Relaxed);
                progress(rows_done.fetch_add(1, Ordering::Relaxed) + 1);
            }
        });
    let report = BakeReport {
        size: desc.size,
        covered: covered.iter().filter(|&&c| c).count(),
        missed: missed.into_inner(),
        overlapping: overlapping.into_inner(),
        outside_triangles: raster.outside,
        degenerate_uv_triangles: raster.degenerate,
        front,
        back,
        diagonal,
        threads: rayon::current_num_threads(),
        elapsed: start.elapsed(),
        tangents_supplied,
        reach,
    };
    Ok(finish(values, missed_mask, covered, desc, report))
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

/// Ray limits: front, back, the cage, and the measured reach.
type RayLimits<'a> = (f32, f32, Option<&'a Mesh>, Option<Reach>);

/// The baked maps: padded past the UV islands' edges, with the miss mask and occlusion.
fn finish(
    mut values: Vec<Vec4>,
    missed_mask: Vec<bool>,
    covered: Vec<bool>,
    desc: &BakeDesc,
    report: BakeReport,
) -> Baked {
    let size = desc.size as usize;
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
