//! From scene objects to drawable parts: meshes (generated or loaded), tangents where an effect
//! needs them, the effects of each part, its tessellation data and its bounds.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;
use tessera_mesh::{tangents, Mesh};
use tessera_normalmap::HeightMap;
use tessera_pipelines::draw::PatchDraw;
use tessera_pipelines::gpu::ObjectData;
use tessera_pipelines::{EffectSet, NormalMap, Parallax, Tessellation, Wireframe};

use super::materials::{MatDesc, NormalDesc, TexSrc};
use super::meshes::{build_mesh, tessellation_data, world_bounds};
use super::PhaseTimes;
use crate::scene::{MeshSpec, Scene};
use crate::Result;

/// One drawable: an object, or one submesh of a glTF object.
pub(crate) struct Part {
    pub object: usize,
    pub part: usize,
    pub mesh_index: usize,
    pub first_index: u32,
    pub index_count: u32,
    pub material: usize,
    pub effects: EffectSet,
    pub object_data: ObjectData,
    pub patch: Option<PatchDraw>,
    pub expected_triangles: Option<u64>,
    /// Object-space bounds and the displacement padding, for recomputing world bounds.
    pub local_bounds: Option<(Vec3, Vec3)>,
    pub pad: f32,
    pub bounds: Option<(Vec3, Vec3)>,
    pub world_per_uv: Option<f32>,
}

/// Everything the CPU side of preparation produces.
pub(crate) struct Parts {
    pub materials: Vec<MatDesc>,
    pub meshes: Vec<Mesh>,
    pub parts: Vec<Part>,
    pub heights: HashMap<TexSrc, Arc<HeightMap>>,
}

/// Resolves materials, builds or loads every mesh, and splits objects into parts.
pub(crate) fn build(
    scene: &Scene,
    max_level: u32,
    warnings: &mut Vec<String>,
    phases: &mut PhaseTimes,
) -> Result<Parts> {
    let mut materials: Vec<MatDesc> = Vec::new();
    let mut material_index: HashMap<String, usize> = HashMap::new();
    for (name, m) in &scene.materials {
        material_index.insert(name.clone(), materials.len());
        materials.push(MatDesc::from_scene(m));
    }
    let mut meshes: Vec<Mesh> = Vec::new();
    let mut parts: Vec<Part> = Vec::new();
    let mut heights: HashMap<TexSrc, Arc<HeightMap>> = HashMap::new();
    for obj in &scene.objects {
        let wire_only = obj.wireframe == Wireframe::Only;
        let load = Instant::now();
        // (mesh, per-part (first, count, material index))
        let (mesh, subparts): (Mesh, Vec<(u32, u32, usize)>) = match &obj.mesh {
            MeshSpec::Gltf { path } => {
                let g = tessera_mesh::gltf::load(path, Default::default())?;
                let mut sub = Vec::new();
                for s in &g.mesh.submeshes {
                    let mi = match &obj.material {
                        Some(n) => material_index[n],
                        None => {
                            let key = format!(
                                "{}#material{}",
                                path.display(),
                                s.material.map(|i| i.to_string()).unwrap_or_default()
                            );
                            let key = format!("{key}/{}", obj.normal_green_up.unwrap_or(true));
                            *material_index.entry(key).or_insert_with(|| {
                                let mut d = MatDesc::from_gltf(
                                    path,
                                    s.material,
                                    s.material.and_then(|i| g.materials.get(i)),
                                    &g.images,
                                );
                                if let Some(up) = obj.normal_green_up {
                                    d.normal_green_up = up;
                                    d.key += if up { "/opengl" } else { "/directx" };
                                }
                                materials.push(d);
                                materials.len() - 1
                            })
                        }
                    };
                    sub.push((s.first_index, s.index_count, mi));
                }
                (g.mesh, sub)
            }
            spec => {
                let mi = material_index[obj
                    .material
                    .as_ref()
                    .expect("validated: non-glTF objects name a material")];
                let m = build_mesh(spec, obj.tessellation.as_ref(), &materials[mi], &mut heights)?;
                let n = m.indices.len() as u32;
                (m, vec![(0, n, mi)])
            }
        };
        phases.load_ms += load.elapsed().as_secs_f64() * 1e3;
        let mut mesh = mesh;
        // Tangents only where a tangent-space map or a patch (whose vertex stage reads them) needs them.
        let needs_tangents = obj.tessellation.is_some()
            || subparts.iter().any(|&(_, _, mi)| {
                !wire_only
                    && !matches!(materials[mi].normal, NormalDesc::None)
                    && materials[mi].normal_space == NormalMap::Tangent
            })
            || subparts.iter().any(|&(_, _, mi)| {
                materials[mi].normal_space == NormalMap::Object && !matches!(materials[mi].normal, NormalDesc::None)
            });
        if needs_tangents && mesh.tangents.len() != mesh.positions.len() {
            let derive = Instant::now();
            let r = tangents::generate(&mut mesh, obj.tangent_method);
            phases.derive_ms += derive.elapsed().as_secs_f64() * 1e3;
            log::info!(
                "objects[{}]: generated {:?} tangents in {:?} ({} split, {} fallback)",
                obj.index,
                obj.tangent_method,
                r.elapsed,
                r.split_vertices,
                r.fallback_frames
            );
        }
        let world_per_uv = mesh
            .world_per_uv()
            .map(|w| w * obj.transform.to_scale_rotation_translation().0.max_element());
        let local_bounds = mesh.bounds();
        let mesh_index = meshes.len();
        for (pi, &(first, count, mi)) in subparts.iter().enumerate() {
            let m = &materials[mi];
            let has_normal = !wire_only && !matches!(m.normal, NormalDesc::None);
            let tess = obj.tessellation.as_ref().map(|t| Tessellation {
                domain: t.domain,
                spacing: t.spacing,
                mode: t.mode,
                // A scale of exactly 0 displaces nothing, so it is no displacement work.
                displace: m.displace && m.height.is_some() && m.height_scale != 0.0,
            });
            let effects = EffectSet {
                albedo_texture: !wire_only && m.albedo.is_some(),
                normal_map: if has_normal { m.normal_space } else { NormalMap::None },
                tessellation: tess,
                wireframe: obj.wireframe,
                specular: !wire_only && m.specular.max_element() > 0.0,
                double_sided: m.double_sided,
                parallax: m.parallax.filter(|_| has_normal && tess.is_none()).map(|p| Parallax {
                    method: p.method,
                    shadows: p.shadows,
                    depth: p.depth,
                    debug_uv: p.debug_uv,
                    precomputed_lod: p.precomputed_lod,
                }),
            };
            let mut od = ObjectData::from_model(obj.transform);
            if effects.parallax.is_some() {
                // Parallax converts marched metres to UV with the surface's own scale.
                od.misc[3] = match world_per_uv {
                    Some(w) if w > 0.0 => 1.0 / w,
                    _ => {
                        warnings.push(format!(
                            "objects[{}]: parallax needs UV area to scale its march; using 1 UV unit per metre",
                            obj.index
                        ));
                        1.0
                    }
                };
            }
            let (patch, expected) = match (&obj.tessellation, tess) {
                (Some(t), Some(te)) => tessellation_data(t, te, m, max_level, &mut od, count, warnings)?,
                _ => (None, None),
            };
            od.misc[2] = obj
                .tessellation
                .as_ref()
                .map(|t| t.frustum_cull as u32 as f32)
                .unwrap_or(0.0);
            od.misc[1] = obj
                .tessellation
                .as_ref()
                .map(|t| t.cull_backfaces as u32 as f32)
                .unwrap_or(0.0);
            let pad = if effects.tessellation.is_some_and(|t| t.displace) {
                od.displacement[2]
            } else {
                0.0
            };
            let bounds = local_bounds.map(|(lo, hi)| world_bounds(obj.transform, lo, hi, pad));
            parts.push(Part {
                object: obj.index,
                part: pi,
                mesh_index,
                first_index: first,
                index_count: count,
                material: mi,
                effects,
                object_data: od,
                patch,
                expected_triangles: expected,
                local_bounds,
                pad,
                bounds,
                world_per_uv,
            });
        }
        meshes.push(mesh);
    }
    Ok(Parts {
        materials,
        meshes,
        parts,
        heights,
    })
}
