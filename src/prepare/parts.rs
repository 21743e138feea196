//! From scene objects to drawable parts: meshes (generated or loaded), tangents where an effect
//! needs them, the effects of each part, its tessellation data and its bounds.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

use glam::{DMat4, DVec3, Mat4, Vec3};
use tessera_mesh::watertight;
use tessera_mesh::watertight_gpu::Compact;
use tessera_mesh::{tangents, Mesh};
use tessera_normalmap::HeightMap;
use tessera_pipelines::draw::PatchDraw;
use tessera_pipelines::gpu::ObjectData;
use tessera_pipelines::{EffectSet, NormalMap, Parallax, Tessellation, Wireframe};

use super::materials::{MatDesc, NormalDesc, TexSrc};
use super::meshes::{build_mesh, tessellation_data, world_bounds};
use super::PhaseTimes;
use crate::scene::{MeshSpec, Scene, Shading};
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
    /// Object to world, in double precision; the GPU gets it relative to the frame's origin.
    pub model: DMat4,
    /// Object-space bounds and the displacement padding, for culling.
    pub local_bounds: Option<(Vec3, Vec3)>,
    pub pad: f32,
    pub world_per_uv: Option<f32>,
    /// Index of the part's mesh's first vertex in [`Parts::watertight`]'s vertex records (0
    /// when it displaces nothing).
    pub patch_base: u32,
}

impl Part {
    /// The model matrix of positions relative to `origin` (`world − origin`), computed in double
    /// precision so that a part 10⁵ m from the world origin, seen from nearby, loses nothing.
    pub fn model_relative(&self, origin: DVec3) -> Mat4 {
        (DMat4::from_translation(-origin) * self.model).as_mat4()
    }

    /// Bounds relative to `origin`, padded for displacement.
    pub fn bounds_relative(&self, origin: DVec3) -> Option<(Vec3, Vec3)> {
        let m = self.model_relative(origin);
        self.local_bounds.map(|(lo, hi)| world_bounds(m, lo, hi, self.pad))
    }
}

/// Everything the CPU side of preparation produces.
pub(crate) struct Parts {
    pub materials: Vec<MatDesc>,
    pub meshes: Vec<Mesh>,
    pub parts: Vec<Part>,
    pub heights: HashMap<TexSrc, Arc<HeightMap>>,
    /// Dominant-edge data of every displaced mesh in compact form (`VertexRecordBlock`,
    /// `SeamBlock`), built only for meshes that displace.
    pub watertight: Compact,
}

/// Positions closer than this fraction of a mesh's diagonal are one point for displacement.
const WELD_TOLERANCE: f32 = 1e-6;

/// Resolves materials, builds or loads every mesh, and splits objects into parts. With
/// `own_records`, displaced patches ignore what they share (the watertightness tests' positive
/// control).
pub(crate) fn build(
    scene: &Scene,
    max_level: u32,
    own_records: bool,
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
    let mut compact = Compact::default();
    for obj in &scene.objects {
        let wire_only = obj.wireframe == Wireframe::Only;
        let load = Instant::now();
        // (mesh, per-part (first, count, material index))
        let (mesh, subparts): (Mesh, Vec<(u32, u32, usize)>) = match &obj.mesh {
            MeshSpec::Gltf { path } => {
                let g = tessera_mesh::gltf::load(path, Default::default())?;
                for w in &g.warnings {
                    warnings.push(format!("objects[{}]: {}: {w}", obj.index, path.display()));
                }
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
                            let key = format!("{key}/{}/{:?}", obj.normal_green_up.unwrap_or(true), obj.gltf_height);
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
                                if let Some((h, scale, mid)) = &obj.gltf_height {
                                    d.height = Some(TexSrc::File(h.clone()));
                                    d.height_scale = *scale;
                                    d.midlevel = *mid;
                                    d.displace = true;
                                    d.key += &format!("/height:{}", h.display());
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
        // Displaced patches get dominant edges and corners (see tessera_mesh::watertight).
        let displaces = obj.tessellation.is_some()
            && subparts.iter().any(|&(_, _, mi)| {
                let m = &materials[mi];
                m.displace && m.height.is_some() && m.height_scale != 0.0
            });
        let (records_base, max_scale) = if displaces {
            let derive = Instant::now();
            let welded = watertight::weld_positions(&mut mesh, WELD_TOLERANCE);
            let seams_before = compact.seams.len();
            let base = compact.push(&mesh, own_records);
            let max_scale = compact.vertices[base as usize..]
                .iter()
                .map(|r| r.direction.w)
                .fold(1.0f32, f32::max);
            log::info!(
                "objects[{}]: watertight displacement data for {} vertices and {} seam edges ({welded} positions welded)",
                obj.index,
                mesh.positions.len(),
                compact.seams.len() - seams_before
            );
            phases.derive_ms += derive.elapsed().as_secs_f64() * 1e3;
            (base, max_scale)
        } else {
            (0, 1.0)
        };
        let world_per_uv = mesh
            .world_per_uv()
            .map(|w| w * obj.transform.to_scale_rotation_translation().0.max_element() as f32);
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
                emissive_texture: !wire_only && m.emissive_map.is_some(),
                pbr: !wire_only
                    && obj
                        .shading
                        .unwrap_or(if m.gltf { Shading::Pbr } else { Shading::Phong })
                        == Shading::Pbr,
                metal_rough_texture: false,
                occlusion_texture: false,
                uv_transform: false,
                uv1: false,
                alpha: match m.alpha_mode {
                    _ if wire_only => tessera_pipelines::Alpha::Opaque,
                    tessera_mesh::gltf::AlphaMode::Opaque => tessera_pipelines::Alpha::Opaque,
                    tessera_mesh::gltf::AlphaMode::Mask(_) => tessera_pipelines::Alpha::Mask,
                    tessera_mesh::gltf::AlphaMode::Blend => tessera_pipelines::Alpha::Blend,
                },
                // Not with parallax (parallax needs a normal map and no tessellation).
                vertex_color: !(wire_only
                    || mesh.colors.is_empty()
                    || has_normal && m.parallax.is_some() && tess.is_none()),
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
            if m.displace && !m.height_uv.is_plain() && pi == 0 {
                warnings.push(format!(
                    "objects[{}]: the displacement texture's texCoord and KHR_texture_transform are not applied (height maps read TEXCOORD_0 as it is)",
                    obj.index
                ));
            }
            if m.gltf && m.displace && obj.tessellation.is_none() && pi == 0 {
                warnings.push(format!(
                    "objects[{}]: the glTF material asks for displacement (KHR_materials_displacement); give the object a tessellation table to displace it",
                    obj.index
                ));
            }
            let mut effects = effects;
            // Maps only where the BRDF that reads them runs.
            effects.metal_rough_texture = effects.pbr && m.metal_rough_map.is_some();
            effects.occlusion_texture = effects.pbr && m.occlusion_map.is_some();
            // Per-slot UV sets and transforms, only where a slot that is read needs them.
            let read = [
                effects.albedo_texture,
                effects.normal_map != NormalMap::None,
                effects.emissive_texture,
                effects.metal_rough_texture,
                effects.occlusion_texture,
            ];
            let slots = || m.uv.iter().zip(read).filter(|(_, r)| *r).map(|(s, _)| s);
            effects.uv_transform = slots().any(|s| !s.is_plain());
            effects.uv1 = slots().any(|s| s.set == 1) && !mesh.uvs1.is_empty() && effects.parallax.is_none();
            let mut od = ObjectData::from_model(obj.transform.as_mat4());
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
                // Shared directions at hard edges stretch displacement (a cube's corner by √3).
                od.displacement[2] *= max_scale;
                od.displacement[2]
            } else {
                0.0
            };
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
                model: obj.transform,
                local_bounds,
                pad,
                world_per_uv,
                patch_base: if displaces { records_base } else { 0 },
            });
        }
        meshes.push(mesh);
    }
    Ok(Parts {
        materials,
        meshes,
        parts,
        heights,
        watertight: compact,
    })
}
