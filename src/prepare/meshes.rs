//! Meshes for scene objects, and the per-object tessellation data the hull stage reads.

use glam::{Mat4, Vec2, Vec3};
use tessera_mesh::{generate, Mesh, Topology};
use tessera_pipelines::draw::PatchDraw;
use tessera_pipelines::gpu::ObjectData;
use tessera_pipelines::{levels, Domain, LevelMode, Tessellation};
use tessera_vk::AddressMode;

use super::materials::MatDesc;
use super::texture::cached_height;
use crate::scene::{MeshSpec, TessellationSpec};
use crate::Result;

pub(crate) fn build_mesh(
    spec: &MeshSpec,
    tess: Option<&TessellationSpec>,
    m: &MatDesc,
    heights: &mut super::texture::HeightCache,
) -> Result<Mesh> {
    let mut mesh = match spec {
        MeshSpec::Grid { size, cells, uv_repeat } => match tess.map(|t| t.domain) {
            Some(Domain::Quads) => generate::grid_quad_patches(*size, *cells, *uv_repeat),
            Some(Domain::Triangles) => generate::grid_triangle_patches(*size, *cells, *uv_repeat),
            None => generate::grid(*size, *cells, *uv_repeat),
        },
        MeshSpec::Heightfield {
            size,
            cells,
            uv_repeat,
            base_normals,
        } => {
            let hm = cached_height(
                heights,
                m.height.as_ref().expect("validated: heightfield needs a height map"),
            )?;
            let wrap = m.address == AddressMode::Repeat;
            let height = |uv: Vec2| hm.sample_bilinear(uv.x, uv.y, wrap);
            if *base_normals {
                // Displaced positions with the flat grid's frames: what the domain stage computes.
                let mut g = generate::grid(*size, *cells, *uv_repeat);
                for (p, uv) in g.positions.iter_mut().zip(&g.uvs) {
                    p.y += m.height_scale * (height(*uv) - m.midlevel);
                }
                g
            } else {
                generate::heightfield(*size, *cells, *uv_repeat, height, m.height_scale, m.midlevel)
            }
        }
        MeshSpec::Gltf { .. } => unreachable!("handled by the caller"),
        solid => solid.generated_solid().expect("every other mesh is a procedural solid"),
    };
    if tess.is_some() && mesh.topology == Topology::Triangles {
        mesh.topology = Topology::TrianglePatches;
    }
    Ok(mesh)
}

/// Levels clamped to what the device can do, each reported once per object and kind.
struct Clamped {
    max_level: u32,
    raised: Vec<String>,
    lowered: Vec<String>,
}

impl Clamped {
    fn level(&mut self, key: String, v: f64) -> Result<f32> {
        let (clamped, w) = levels::sanitize_level(&key, v, self.max_level)?;
        if w.is_some() {
            let field = key.rsplit_once('.').map(|(_, f)| f.to_string()).unwrap_or(key);
            if v < 1.0 {
                self.raised.push(format!("{field} = {v}"));
            } else {
                self.lowered.push(format!("{field} = {v}"));
            }
        }
        Ok(clamped)
    }

    /// One warning for the levels raised to 1, one for those lowered to the device's maximum.
    fn warn(&self, key: &str, warnings: &mut Vec<String>) {
        let list = |v: &[String]| (v.join(", "), if v.len() == 1 { "is" } else { "are" });
        if !self.raised.is_empty() {
            let (l, verb) = list(&self.raised);
            warnings.push(format!(
                "{key}: {l} {verb} below 1 and raised to 1 (a level of 0 would discard every patch)"
            ));
        }
        if !self.lowered.is_empty() {
            let (l, verb) = list(&self.lowered);
            warnings.push(format!(
                "{key}: {l} {verb} above this device's maxTessellationGenerationLevel and lowered to {}",
                self.max_level
            ));
        }
    }
}

/// Fills the tessellation fields of `od`; returns the draw's patch info and, for fixed levels,
/// the triangles the CPU mirror predicts.
pub(crate) fn tessellation_data(
    t: &TessellationSpec,
    te: Tessellation,
    m: &MatDesc,
    max_level: u32,
    od: &mut ObjectData,
    index_count: u32,
    warnings: &mut Vec<String>,
) -> Result<(Option<PatchDraw>, Option<u64>)> {
    let (patch, expected) = level_data(t, te, max_level, od, index_count, warnings)?;
    if te.displace {
        let s = m.height_scale;
        od.displacement[0] = s;
        od.displacement[1] = m.midlevel;
        od.displacement[2] = s.abs() * m.midlevel.abs().max((1.0 - m.midlevel).abs());
    }
    Ok((Some(patch), expected))
}

/// The level fields of `od` (fixed levels, or the adaptive target and bounds), levels clamped
/// to the device with warnings; returns the draw's patch info and, for fixed levels, the
/// triangles the CPU mirror predicts. Also what a live level change runs.
pub(crate) fn level_data(
    t: &TessellationSpec,
    te: Tessellation,
    max_level: u32,
    od: &mut ObjectData,
    index_count: u32,
    warnings: &mut Vec<String>,
) -> Result<(PatchDraw, Option<u64>)> {
    let mut c = Clamped {
        max_level,
        raised: Vec::new(),
        lowered: Vec::new(),
    };
    let cps = te.domain.control_points();
    let patches = (index_count / cps) as u64;
    let (max_rounded, expected) = match te.mode {
        LevelMode::Fixed => {
            let (max_rounded, per_patch) = fixed_levels(t, te, &mut c, od)?;
            (max_rounded, Some(per_patch * patches))
        }
        LevelMode::Adaptive => {
            let lo = c.level(format!("{}.min_level", t.key), t.min_level)?;
            let hi = c.level(format!("{}.max_level", t.key), t.max_level)?;
            od.inner[2] = t.target_px;
            od.inner[3] = hi;
            od.displacement[3] = lo;
            (levels::max_rounded_level(hi, te.spacing, max_level), None)
        }
    };
    c.warn(&t.key, warnings);
    Ok((
        PatchDraw {
            control_points: cps,
            max_rounded_level: max_rounded,
        },
        expected,
    ))
}

/// Fixed outer and inner levels into `od`; returns the largest rounded level and the
/// triangles one patch makes.
fn fixed_levels(t: &TessellationSpec, te: Tessellation, c: &mut Clamped, od: &mut ObjectData) -> Result<(u32, u64)> {
    let max_level = c.max_level;
    let outer: Vec<f32> = t
        .outer
        .iter()
        .enumerate()
        .map(|(i, &v)| c.level(format!("{}.outer[{i}]", t.key), v))
        .collect::<Result<_>>()?;
    let inner: Vec<f32> = t
        .inner
        .iter()
        .enumerate()
        .map(|(i, &v)| c.level(format!("{}.inner[{i}]", t.key), v))
        .collect::<Result<_>>()?;
    for (i, v) in outer.iter().enumerate() {
        od.outer[i] = *v;
    }
    od.inner[0] = inner[0];
    od.inner[1] = *inner.get(1).unwrap_or(&inner[0]);
    let all = outer.iter().chain(&inner).cloned().fold(1.0f32, f32::max);
    let per_patch = match te.domain {
        Domain::Quads => levels::quad_triangles(
            [outer[0], outer[1], outer[2], outer[3]],
            [inner[0], inner[1]],
            te.spacing,
            max_level,
        ),
        Domain::Triangles => {
            levels::triangle_triangles([outer[0], outer[1], outer[2]], inner[0], te.spacing, max_level)
        }
    };
    Ok((levels::max_rounded_level(all, te.spacing, max_level), per_patch))
}

pub(crate) fn world_bounds(m: Mat4, lo: Vec3, hi: Vec3, pad: f32) -> (Vec3, Vec3) {
    let mut a = Vec3::splat(f32::MAX);
    let mut b = Vec3::splat(f32::MIN);
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        let w = m.transform_point3(c);
        a = a.min(w);
        b = b.max(w);
    }
    (a - Vec3::splat(pad), b + Vec3::splat(pad))
}
