//! The pipeline phase of preparation: each part's pipelines from the renderer's shared cache
//! (none for a part the static view never sees) and its draws, built once, plus a draw order
//! that is the same from run to run.

use std::collections::{BTreeMap, HashMap};

use glam::{DVec3, Mat4, Vec3};
use tessera_pipelines::draw::{Draw, LeafDraw};
use tessera_pipelines::gpu::{box_outside, frustum_planes};
use tessera_pipelines::{PipelineKey, TargetDesc, Wireframe};
use tessera_vk::vk;

use super::geometry::{Geometry, MeshBuffers};
use super::parts::{Part, Parts};
use super::{PartDraws, PrepareOptions};
use crate::shared::Shared;
use crate::Result;

/// Every part's draws and what building them made.
pub(crate) struct Draws {
    pub part_draws: Vec<PartDraws>,
    /// Each pipeline's place in the draw order: its key's rank, stable from run to run.
    pub pipeline_rank: HashMap<vk::Pipeline, u32>,
    /// Labels of the pipelines this preparation built (not found in the cache).
    pub pipelines_built: Vec<String>,
}

/// What the draws bind besides geometry: each material's set, and per part a subdivided
/// part's leaf draw.
pub(crate) struct PartBindings<'a> {
    pub material_sets: &'a [vk::DescriptorSet],
    pub leaves: &'a [Option<LeafDraw>],
}

/// Gets every part's pipelines and builds its draws.
pub(crate) fn build_draws(
    shared: &Shared,
    target: &TargetDesc,
    opts: &PrepareOptions,
    p: &Parts,
    geometry: &Geometry,
    bind: &PartBindings<'_>,
    warnings: &mut Vec<String>,
) -> Result<Draws> {
    let mut pipelines = shared.pipelines();
    let built_before = pipelines.built().len();
    let static_planes = opts.static_view_proj.map(frustum_planes);
    let mut part_draws = Vec::with_capacity(p.parts.len());
    // Every pipeline by its key's full description, for a draw order that does not depend on
    // where the driver put a pipeline (`VkPipeline` handles are heap addresses).
    let mut by_key: BTreeMap<String, vk::Pipeline> = BTreeMap::new();
    for (oi, part) in p.parts.iter().enumerate() {
        let never_seen = match (&static_planes, part.bounds_relative(opts.static_origin)) {
            (Some(planes), Some((lo, hi))) => box_outside(planes, lo, hi),
            _ => false,
        };
        if let (Some(vp), false) = (opts.static_view_proj, never_seen) {
            if faces_away(&p.meshes[part.mesh_index], part, vp, opts.static_origin) {
                warnings.push(format!(
                    "objects[{}] drew nothing: it faces away from the camera; set double_sided = true on its material, or rotate it",
                    part.object
                ));
            }
        }
        let keys = if never_seen {
            Vec::new()
        } else {
            part.effects.pipeline_keys(target)
        };
        let (mut labels, mut draws) = (Vec::with_capacity(keys.len()), Vec::with_capacity(keys.len()));
        for key in keys {
            let pipeline = pipelines.get(&key)?;
            labels.push(key.label());
            by_key.insert(format!("{key:?}"), pipeline);
            let mut draw = part_draw(
                &key,
                pipeline,
                part,
                oi as u32,
                geometry,
                bind.material_sets[part.material],
            );
            if let Some(l) = bind.leaves[oi] {
                // Leaves of a tree, not the mesh: no vertex or index buffer.
                draw.leaves = Some(l);
                draw.vertex_buffer = vk::Buffer::null();
                draw.index_buffer = vk::Buffer::null();
            }
            draws.push((key.pass, draw));
        }
        part_draws.push(PartDraws {
            labels,
            draws,
            never_seen,
        });
    }
    Ok(Draws {
        part_draws,
        pipeline_rank: by_key.values().enumerate().map(|(i, &p)| (p, i as u32)).collect(),
        pipelines_built: pipelines.built()[built_before..].to_vec(),
    })
}

/// One draw of a part with one pipeline: its buffers (a stride-0 default where a tessellated
/// pipeline reads a stream the mesh lacks) and its place in the object and record arrays.
fn part_draw(
    key: &PipelineKey,
    pipeline: vk::Pipeline,
    part: &Part,
    object_index: u32,
    g: &Geometry,
    material_set: vk::DescriptorSet,
) -> Draw {
    let MeshBuffers {
        vertices,
        indices,
        colors,
        uvs1,
    } = g.meshes[part.mesh_index];
    let tess_extra = key.patch_extras();
    let stream = |wanted: bool, own: vk::Buffer, default: vk::Buffer| match (wanted, tess_extra) {
        (true, _) => own,
        (false, true) => default,
        (false, false) => vk::Buffer::null(),
    };
    Draw {
        pipeline,
        vertex_buffer: vertices,
        color_buffer: stream(key.shading.vertex_color, colors, g.default_color),
        uv1_buffer: stream(key.shading.uv1, uvs1, g.default_uv1),
        index_buffer: indices,
        first_index: part.first_index,
        index_count: part.index_count,
        object_index,
        patch_base: part.patch_base,
        material_set,
        patch: part.patch,
        leaves: None,
    }
}

/// The eye of a perspective view-projection: where clip x, y and w are all 0.
fn eye_of(view_proj: Mat4) -> Option<Vec3> {
    let (r0, r1, r3) = (view_proj.row(0), view_proj.row(1), view_proj.row(3));
    let m = glam::Mat3::from_cols(r0.truncate(), r1.truncate(), r3.truncate()).transpose();
    (m.determinant().abs() > 1e-12).then(|| m.inverse() * -Vec3::new(r0.w, r1.w, r3.w))
}

/// Whether a static, single-sided, shaded part shows the camera only its back faces, so that
/// back-face culling leaves nothing of it.
fn faces_away(mesh: &tessera_mesh::Mesh, q: &Part, view_proj: Mat4, origin: DVec3) -> bool {
    let (e, g) = (&q.effects, &q.effects.geometry);
    let faced = g.primitive == tessera_pipelines::Primitive::Triangles;
    if !faced || g.tessellation.is_some() || g.double_sided || e.wireframe != Wireframe::Off || q.index_count < 3 {
        return false;
    }
    let Some(eye) = eye_of(view_proj) else { return false };
    let model = q.model_relative(origin);
    let first = q.first_index as usize;
    let idx = &mesh.indices[first..first + q.index_count as usize];
    !idx.chunks_exact(3).any(|t| {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| model.transform_point3(mesh.positions[i as usize]));
        let n = (b - a).cross(c - a);
        // A mirroring transform flips the winding, and so the front face.
        n.dot(eye - a) * q.object_data.handedness() > 0.0
    })
}
