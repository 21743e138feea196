//! glTF deformers at rest, applied once on the CPU: morph targets at their default weights (the
//! node's `weights`, else the mesh's) and skins in the pose the file's node hierarchy gives its
//! joints. Animations are not played, so this is the still picture the file describes.

use glam::{Mat3, Mat4, Vec3, Vec4};

use super::accessor::read_attr;
use super::document::Source;
use crate::error::Result;

/// How one mesh instance is deformed: morph weights and, for a skinned node, each joint's
/// `world · inverseBind` matrix.
#[derive(Debug, Clone, Default)]
pub(crate) struct Deform {
    pub(crate) weights: Vec<f32>,
    pub(crate) joints: Option<Vec<Mat4>>,
}

/// The attribute arrays a deformer changes.
pub(crate) struct Attrs<'a> {
    pub(crate) positions: &'a mut [Vec3],
    pub(crate) normals: Option<&'a mut Vec<Vec3>>,
    pub(crate) tangents: Option<&'a mut Vec<Vec4>>,
}

/// The joint matrices of `skin` with the joints at `node_world` (the default scene's world
/// transforms by node index; a joint outside the scene stays at the identity).
pub(crate) fn joint_matrices(
    ctx: &Source<'_>,
    skin: &gltf::Skin<'_>,
    node_world: &[Option<Mat4>],
) -> Result<Vec<Mat4>> {
    let where_ = format!("skin {}", skin.index());
    let ibm: Vec<Mat4> = match skin.inverse_bind_matrices() {
        None => Vec::new(),
        Some(a) => {
            ctx.check_accessor(&where_, "inverseBindMatrices", &a)?;
            read_attr(ctx, &where_, "inverseBindMatrices", &a, &[16])?
                .chunks_exact(16)
                .map(Mat4::from_cols_slice)
                .collect()
        }
    };
    Ok(skin
        .joints()
        .enumerate()
        .map(|(i, j)| {
            let w = node_world.get(j.index()).copied().flatten().unwrap_or(Mat4::IDENTITY);
            w * ibm.get(i).copied().unwrap_or(Mat4::IDENTITY)
        })
        .collect())
}

/// Adds each morph target's deltas times its weight.
pub(crate) fn morph(
    ctx: &Source<'_>,
    where_: &str,
    prim: &gltf::Primitive<'_>,
    weights: &[f32],
    a: &mut Attrs<'_>,
) -> Result<()> {
    let n = a.positions.len();
    for (k, target) in prim.morph_targets().enumerate() {
        let w = weights.get(k).copied().unwrap_or(0.0);
        if w == 0.0 {
            continue;
        }
        let read = |acc: Option<gltf::Accessor<'_>>, name: &str| -> Result<Option<Vec<Vec3>>> {
            let Some(acc) = acc else { return Ok(None) };
            let name = format!("morph target {k} {name}");
            ctx.check_accessor(where_, &name, &acc)?;
            if acc.count() != n {
                return Err(ctx.prim_err(
                    where_,
                    format!("{name} has {} entries but POSITION has {n}", acc.count()),
                ));
            }
            Ok(Some(
                read_attr(ctx, where_, &name, &acc, &[3])?
                    .chunks_exact(3)
                    .map(Vec3::from_slice)
                    .collect(),
            ))
        };
        if let Some(d) = read(target.positions(), "POSITION")? {
            a.positions.iter_mut().zip(d).for_each(|(p, d)| *p += w * d);
        }
        if let (Some(d), Some(nrm)) = (read(target.normals(), "NORMAL")?, a.normals.as_deref_mut()) {
            nrm.iter_mut()
                .zip(d)
                .for_each(|(v, d)| *v = (*v + w * d).normalize_or(*v));
        }
        if let (Some(d), Some(tan)) = (read(target.tangents(), "TANGENT")?, a.tangents.as_deref_mut()) {
            tan.iter_mut().zip(d).for_each(|(t, d)| {
                let xyz = (t.truncate() + w * d).normalize_or(t.truncate());
                *t = xyz.extend(t.w);
            });
        }
    }
    Ok(())
}

/// Moves every vertex by its weighted joint matrices (linear blend skinning); the result is in
/// world space, so the skinned node's own transform no longer applies (glTF).
pub(crate) fn skin(
    ctx: &Source<'_>,
    where_: &str,
    prim: &gltf::Primitive<'_>,
    joints: &[Mat4],
    a: &mut Attrs<'_>,
) -> Result<()> {
    let n = a.positions.len();
    let mut blend = vec![Mat4::ZERO; n];
    let mut total = vec![0.0f32; n];
    for set in 0.. {
        let (Some(ja), Some(wa)) = (
            prim.get(&gltf::Semantic::Joints(set)),
            prim.get(&gltf::Semantic::Weights(set)),
        ) else {
            break;
        };
        let (jn, wn) = (format!("JOINTS_{set}"), format!("WEIGHTS_{set}"));
        for (acc, name) in [(&ja, &jn), (&wa, &wn)] {
            ctx.check_accessor(where_, name, acc)?;
            if acc.count() != n {
                return Err(ctx.prim_err(
                    where_,
                    format!("{name} has {} entries but POSITION has {n}", acc.count()),
                ));
            }
        }
        let js = read_attr(ctx, where_, &jn, &ja, &[4])?;
        let ws = read_attr(ctx, where_, &wn, &wa, &[4])?;
        for v in 0..n {
            for c in 0..4 {
                let w = ws[4 * v + c];
                if w == 0.0 {
                    continue;
                }
                let j = js[4 * v + c] as usize;
                let m = joints.get(j).ok_or_else(|| {
                    ctx.prim_err(
                        where_,
                        format!(
                            "{jn} of vertex {v} names joint {j}, but the skin has {} joints",
                            joints.len()
                        ),
                    )
                })?;
                blend[v] += *m * w;
                total[v] += w;
            }
        }
    }
    for v in 0..n {
        // Weights should sum to 1; a vertex with none stays where the joints' rest puts nothing.
        if total[v] <= 0.0 {
            continue;
        }
        let m = blend[v] * (1.0 / total[v]);
        a.positions[v] = m.transform_point3(a.positions[v]);
        let nm = Mat3::from_mat4(m).inverse().transpose();
        if let Some(nrm) = a.normals.as_deref_mut() {
            nrm[v] = (nm * nrm[v]).normalize_or(nrm[v]);
        }
        if let Some(tan) = a.tangents.as_deref_mut() {
            let t = tan[v];
            tan[v] = m.transform_vector3(t.truncate()).normalize_or(t.truncate()).extend(t.w);
        }
    }
    Ok(())
}
