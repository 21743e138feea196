//! From scene objects to drawable parts: meshes (generated or loaded), tangents where an effect
//! needs them, the effects of each part, its tessellation data and its bounds.

use std::collections::HashMap;
use std::time::Instant;

use glam::{DMat4, DVec3, Mat4, Vec3};
use tessera_mesh::watertight;
use tessera_mesh::watertight_gpu::Compact;
use tessera_mesh::{tangents, Mesh};
use tessera_pipelines::draw::PatchDraw;
use tessera_pipelines::gpu::ObjectData;
use tessera_pipelines::{self as pipelines, EffectSet, Geometry, NormalMap, PbrExtensions, Wireframe};

use super::effects::{displaces, effects};
use super::materials::{MatDesc, NormalDesc};
use super::meshes::{build_mesh, tessellation_data, world_bounds};
use super::texture::TexSrc;
use super::PhaseTimes;
use crate::scene::{MeshSpec, Object, Scene};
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
    /// `pad` per metre of height scale (0 where nothing displaces): a live scale change moves
    /// the padding with it.
    pub pad_per_scale: f32,
    pub world_per_uv: Option<f32>,
    /// Index of the part's mesh's first vertex in [`Parts::watertight`]'s vertex records (0
    /// when it displaces nothing).
    pub patch_base: u32,
    /// Compute subdivision instead of the mesh: the leaves are drawn, the mesh is not.
    pub subdivision: Option<crate::scene::SubdivisionSpec>,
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
    pub heights: super::texture::HeightCache,
    /// Dominant-edge data of every displaced mesh in compact form (`VertexRecordBlock`,
    /// `SeamBlock`), built only for meshes that displace.
    pub watertight: Compact,
}

/// Positions closer than this fraction of a mesh's diagonal are one point for displacement.
const WELD_TOLERANCE: f32 = 1e-6;

/// One part of an object's mesh: its index range and material.
#[derive(Debug, Clone, Copy)]
struct SubPart {
    first: u32,
    count: u32,
    material: usize,
}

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
    let mut b = Builder {
        out: Parts {
            materials: Vec::new(),
            meshes: Vec::new(),
            parts: Vec::new(),
            heights: super::texture::HeightCache::new(scene.limits.images()),
            watertight: Compact::default(),
        },
        material_index: HashMap::new(),
        warnings,
        phases,
        limits: scene.limits,
        debug_view: scene.debug_view,
        environment: scene.environment.is_some(),
        file: scene.file.clone(),
        patches: 0,
    };
    for (name, m) in &scene.materials {
        b.material_index.insert(name.clone(), b.out.materials.len());
        b.out.materials.push(MatDesc::from_scene(m));
    }
    for obj in &scene.objects {
        let load = Instant::now();
        b.precount(obj)?;
        let (mut mesh, subparts, strokes) = b.load(obj)?;
        b.phases.load_ms += crate::ms_since(load);
        b.count_patches(obj, &mesh)?;
        b.add_tangents(obj, &mut mesh, &subparts);
        let shared = b.add_watertight(obj, &mut mesh, &subparts, own_records);
        // Once per mesh, not per part: a glTF file's many instances are many parts of one mesh.
        let facts = MeshFacts {
            shared,
            bounds: mesh.bounds(),
            world_per_uv: mesh.world_per_uv(),
        };
        for (pi, sp) in subparts.iter().enumerate() {
            let part = b.part(obj, &mesh, pi, *sp, &facts, max_level)?;
            b.out.parts.push(part);
        }
        // A glTF file of points and lines alone has no triangle mesh to upload.
        if !mesh.positions.is_empty() {
            b.out.meshes.push(mesh);
        }
        for (si, (stroke, material)) in strokes.into_iter().enumerate() {
            let part = b.stroke_part(obj, &stroke, subparts.len() + si, material);
            b.out.parts.push(part);
            b.out.meshes.push(stroke);
        }
    }
    Ok(b.out)
}

/// An object's mesh, its parts, and a glTF file's points and lines with their materials.
type Loaded = (Mesh, Vec<SubPart>, Vec<(Mesh, usize)>);

/// Builds [`Parts`] object by object.
struct Builder<'a> {
    out: Parts,
    /// Scene material names, and glTF materials by file, index and per-object overrides.
    material_index: HashMap<String, usize>,
    warnings: &'a mut Vec<String>,
    phases: &'a mut PhaseTimes,
    limits: crate::scene::Budget,
    /// `[render] debug_view`: debug pipelines instead of shaded ones.
    debug_view: Option<tessera_pipelines::gpu::DebugView>,
    /// `[render] environment` is set: lit PBR parts read it.
    environment: bool,
    file: std::path::PathBuf,
    /// Tessellation patches counted so far, against `limits.max_patches`.
    patches: u64,
}

/// What every part of one mesh shares, computed once per mesh.
struct MeshFacts {
    shared: Option<SharedRecords>,
    bounds: Option<(glam::Vec3, glam::Vec3)>,
    world_per_uv: Option<f32>,
}

/// A displaced mesh's place in the watertight data: its first vertex record and the largest
/// stretch of its shared directions.
#[derive(Debug, Clone, Copy)]
struct SharedRecords {
    base: u32,
    max_scale: f32,
}

impl Builder<'_> {
    /// A generated mesh's triangles and a tessellated grid's patches, known from its `cells`,
    /// `segments` and `rings` before the mesh is built (a 4096² grid or sphere would take a
    /// gigabyte to build only to be refused).
    fn precount(&self, obj: &Object) -> Result<()> {
        let triangles = match &obj.mesh {
            MeshSpec::Grid { cells, .. } | MeshSpec::Heightfield { cells, .. } => 2 * cells[0] as u64 * cells[1] as u64,
            MeshSpec::Sphere { segments, rings, .. } | MeshSpec::Torus { segments, rings, .. } => {
                2 * *segments as u64 * *rings as u64
            }
            // The side and two caps.
            MeshSpec::Cylinder { segments, .. } => 4 * *segments as u64,
            MeshSpec::Cube { .. } | MeshSpec::Gltf { .. } => 0,
        };
        if obj.tessellation.is_some() {
            // A tessellated mesh's triangles are patches (grids: quads, one per cell).
            return self.precount_patches(obj, triangles);
        }
        let limit = (self.limits.max_triangles, "max_triangles");
        self.within(obj, "mesh", limit, "the generated mesh's triangle count", triangles)
    }

    /// `got` against `limit` (its value and key); over it, the budget's error at
    /// `objects[i].field`.
    fn within(&self, obj: &Object, field: &str, (limit, key): (u64, &str), what: &str, got: u64) -> Result<()> {
        if got <= limit {
            return Ok(());
        }
        Err(crate::Error::OverLimits {
            file: self.file.clone(),
            object: obj.index,
            field: field.to_string(),
            over: crate::scene::Budget::over(key, what, got, limit),
        })
    }

    /// A tessellated mesh's patches before it is built: its `triangles`, or a grid's cells for
    /// quad patches.
    fn precount_patches(&self, obj: &Object, triangles: u64) -> Result<()> {
        let quads = obj
            .tessellation
            .as_ref()
            .is_some_and(|t| t.domain == tessera_pipelines::Domain::Quads);
        let patches = match (&obj.mesh, quads) {
            (MeshSpec::Grid { cells, .. } | MeshSpec::Heightfield { cells, .. }, true) => {
                cells[0] as u64 * cells[1] as u64
            }
            _ => triangles,
        };
        self.check_patches(obj, self.patches + patches)
    }

    /// Adds a tessellated object's patches to the scene's count; over `max_patches` is refused
    /// before anything is uploaded or a pipeline built.
    fn count_patches(&mut self, obj: &Object, mesh: &Mesh) -> Result<()> {
        let Some(te) = obj.tessellation.as_ref() else {
            return Ok(());
        };
        self.patches += mesh.indices.len() as u64 / te.domain.control_points() as u64;
        self.check_patches(obj, self.patches)
    }

    /// The patch budget against `patches`, the scene's count up to `obj`.
    fn check_patches(&self, obj: &Object, patches: u64) -> Result<()> {
        let what = "the scene's tessellation patch count, up to this object,";
        self.within(
            obj,
            "tessellation",
            (self.limits.max_patches, "max_patches"),
            what,
            patches,
        )
    }

    /// The object's mesh, loaded or generated, and its parts; a glTF file's points and lines
    /// apart, each with its material.
    fn load(&mut self, obj: &Object) -> Result<Loaded> {
        let MeshSpec::Gltf { path } = &obj.mesh else {
            let mi = self.material_index[obj
                .material
                .as_ref()
                .expect("validated: non-glTF objects name a material")];
            let m = build_mesh(
                &obj.mesh,
                obj.tessellation.as_ref(),
                &self.out.materials[mi],
                &mut self.out.heights,
            )?;
            let count = m.indices.len() as u32;
            return Ok((
                m,
                vec![SubPart {
                    first: 0,
                    count,
                    material: mi,
                }],
                Vec::new(),
            ));
        };
        let g = tessera_mesh::gltf::load(path, self.limits.gltf())?;
        for w in &g.warnings {
            self.warnings
                .push(format!("objects[{}]: {}: {w}", obj.index, path.display()));
        }
        let mut sub = Vec::with_capacity(g.mesh.submeshes.len());
        for s in &g.mesh.submeshes {
            let material = match &obj.material {
                Some(n) => self.material_index[n],
                None => self.gltf_material(obj, path, s.material, &g),
            };
            sub.push(SubPart {
                first: s.first_index,
                count: s.index_count,
                material,
            });
        }
        let mut strokes = Vec::with_capacity(g.strokes.len());
        for m in &g.strokes {
            let index = m.submeshes.first().and_then(|s| s.material);
            let material = match &obj.material {
                Some(n) => self.material_index[n],
                None => self.gltf_material(obj, path, index, &g),
            };
            strokes.push((m.clone(), material));
        }
        Ok((g.mesh, sub, strokes))
    }

    /// A glTF file's points or lines: drawn as the glTF sample viewer draws them, unlit, base
    /// colour times COLOR_0, one pixel wide, never tessellated or normal-mapped.
    fn stroke_part(&mut self, obj: &Object, mesh: &Mesh, pi: usize, material: usize) -> Part {
        let effects = EffectSet {
            shading: pipelines::Shading {
                pbr: true,
                pbr_ext: PbrExtensions {
                    unlit: true,
                    ..Default::default()
                },
                vertex_color: !mesh.colors.is_empty(),
                ..Default::default()
            },
            geometry: Geometry {
                primitive: match mesh.topology {
                    tessera_mesh::Topology::Points => pipelines::Primitive::Points,
                    _ => pipelines::Primitive::Lines,
                },
                ..Default::default()
            },
            ..Default::default()
        };
        Part {
            object: obj.index,
            part: pi,
            mesh_index: self.out.meshes.len(),
            first_index: 0,
            index_count: mesh.indices.len() as u32,
            material,
            effects,
            object_data: ObjectData::from_model(obj.transform.as_mat4()),
            patch: None,
            expected_triangles: None,
            model: obj.transform,
            local_bounds: mesh.bounds(),
            pad: 0.0,
            pad_per_scale: 0.0,
            world_per_uv: None,
            patch_base: 0,
            subdivision: None,
        }
    }

    /// The index of a glTF file's material `index` as this object sees it (its normal
    /// convention and height overrides make it a material of its own).
    fn gltf_material(
        &mut self,
        obj: &Object,
        path: &std::path::Path,
        index: Option<usize>,
        g: &tessera_mesh::gltf::Model,
    ) -> usize {
        let key = format!(
            "{}#material{}",
            path.display(),
            index.map(|i| i.to_string()).unwrap_or_default()
        );
        let key = format!("{key}/{}/{:?}", obj.normal_green_up.unwrap_or(true), obj.gltf_height);
        if let Some(&i) = self.material_index.get(&key) {
            return i;
        }
        let mut d = MatDesc::from_gltf(path, index, index.and_then(|i| g.materials.get(i)), &g.images);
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
        self.out.materials.push(d);
        let i = self.out.materials.len() - 1;
        self.material_index.insert(key, i);
        i
    }

    /// Tangents, only where a tangent-space map or a patch (whose vertex stage reads them)
    /// needs them and the mesh has none.
    fn add_tangents(&mut self, obj: &Object, mesh: &mut Mesh, subparts: &[SubPart]) {
        let wire_only = obj.wireframe == Wireframe::Only;
        let mats = &self.out.materials;
        let needs_tangents = obj.tessellation.is_some()
            // Any debug view: switching to the frame views is then a uniform, not a prepare.
            || (!wire_only && self.debug_view.is_some())
            || subparts.iter().any(|sp| {
                let m = &mats[sp.material];
                let mapped = !matches!(m.normal, NormalDesc::None);
                (!wire_only && mapped && m.normal_space == NormalMap::Tangent)
                    || (mapped && m.normal_space == NormalMap::Object)
            });
        if !needs_tangents || mesh.tangents.len() == mesh.positions.len() {
            return;
        }
        let derive = Instant::now();
        let r = tangents::generate(mesh, obj.tangent_method);
        self.phases.derive_ms += crate::ms_since(derive);
        log::info!(
            "objects[{}]: generated {:?} tangents in {:?} ({} split, {} fallback)",
            obj.index,
            obj.tangent_method,
            r.elapsed,
            r.split_vertices,
            r.fallback_frames
        );
    }

    /// Displaced patches get dominant edges and corners (see `tessera_mesh::watertight`).
    fn add_watertight(
        &mut self,
        obj: &Object,
        mesh: &mut Mesh,
        subparts: &[SubPart],
        own_records: bool,
    ) -> Option<SharedRecords> {
        let displaces =
            obj.tessellation.is_some() && subparts.iter().any(|sp| displaces(&self.out.materials[sp.material]));
        if !displaces {
            return None;
        }
        let derive = Instant::now();
        let compact = &mut self.out.watertight;
        let welded = watertight::weld_positions(mesh, WELD_TOLERANCE);
        let seams_before = compact.seams.len();
        let base = compact.push(mesh, own_records);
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
        self.phases.derive_ms += crate::ms_since(derive);
        Some(SharedRecords { base, max_scale })
    }

    /// One drawable part of `obj`: its effects, object data and patch draw.
    fn part(
        &mut self,
        obj: &Object,
        mesh: &Mesh,
        pi: usize,
        sp: SubPart,
        facts: &MeshFacts,
        max_level: u32,
    ) -> Result<Part> {
        let shared = facts.shared;
        let m = &self.out.materials[sp.material];
        let mut effects = effects(obj, m, mesh);
        effects.debug_view = self.debug_view.is_some() && obj.wireframe != Wireframe::Only;
        // Image-based lighting for lit PBR parts; parallax keeps the uniform ambient.
        let sh = &mut effects.shading;
        sh.environment = self.environment && sh.pbr && !sh.pbr_ext.unlit && sh.parallax.is_none();
        if pi == 0 {
            warn_unsupported(self.warnings, obj, m);
        }
        let world_per_uv = facts
            .world_per_uv
            .map(|w| w * obj.transform.to_scale_rotation_translation().0.max_element() as f32);
        let mut od = ObjectData::from_model(obj.transform.as_mat4());
        if effects.shading.parallax.is_some() {
            // Parallax converts marched metres to UV with the surface's own scale.
            od.misc[ObjectData::UV_PER_METRE] = match world_per_uv {
                Some(w) if w > 0.0 => 1.0 / w,
                _ => {
                    self.warnings.push(format!(
                        "objects[{}]: parallax needs UV area to scale its march; using 1 UV unit per metre",
                        obj.index
                    ));
                    1.0
                }
            };
        }
        let (patch, expected) = match (&obj.tessellation, effects.geometry.tessellation) {
            (Some(t), Some(te)) => tessellation_data(t, te, m, max_level, &mut od, sp.count, self.warnings)?,
            _ => (None, None),
        };
        let t = obj.tessellation.as_ref();
        od.misc[ObjectData::FRUSTUM_CULL] = t.map(|t| t.frustum_cull as u32 as f32).unwrap_or(0.0);
        od.misc[ObjectData::CULL_BACKFACES] = t.map(|t| t.cull_backfaces as u32 as f32).unwrap_or(0.0);
        let subdivided_pad = subdivision_data(obj, m, &mut od);
        let stretch = shared.map_or(1.0, |s| s.max_scale);
        let (pad, pad_per_scale) = displacement_pad(&effects, m, subdivided_pad, stretch, &mut od);
        Ok(Part {
            object: obj.index,
            part: pi,
            mesh_index: self.out.meshes.len(),
            first_index: sp.first,
            index_count: sp.count,
            material: sp.material,
            effects,
            object_data: od,
            patch,
            expected_triangles: expected,
            model: obj.transform,
            local_bounds: facts.bounds,
            pad,
            pad_per_scale,
            world_per_uv,
            patch_base: shared.map_or(0, |s| s.base),
            subdivision: obj.subdivision,
        })
    }
}

/// The bounds' padding for displacement, and its growth per unit of displacement scale: a
/// subdivided grid's (`subdivided_pad`), or a displacing tessellation's, stretched by `stretch`
/// (shared directions at hard edges stretch displacement: a cube's corner by √3).
fn displacement_pad(
    e: &EffectSet,
    m: &MatDesc,
    subdivided_pad: Option<f32>,
    stretch: f32,
    od: &mut ObjectData,
) -> (f32, f32) {
    let swing = m.midlevel.abs().max((1.0 - m.midlevel).abs());
    if let Some(pad) = subdivided_pad {
        (pad, if pad > 0.0 { swing } else { 0.0 })
    } else if e.geometry.tessellation.is_some_and(|t| t.displace) {
        od.displacement[2] *= stretch;
        (od.displacement[2], swing * stretch)
    } else {
        (0.0, 0.0)
    }
}

/// A subdivided grid's object data: its size and UV repeat in `outer` (what `cbt.vert` lays the
/// leaves out by), no leaf step in `inner.x` and, where the material displaces, its scale and midlevel. The bounds'
/// padding for displacement; `None` for an object that is not subdivided.
fn subdivision_data(obj: &Object, m: &MatDesc, od: &mut ObjectData) -> Option<f32> {
    let (Some(_), crate::scene::MeshSpec::Grid { size, uv_repeat, .. }) = (&obj.subdivision, &obj.mesh) else {
        return None;
    };
    od.outer = [size.x, size.y, uv_repeat.x, uv_repeat.y];
    // No levels: `inner.x` is the test-only leaf step of `cbt.vert`, 0 but in crack tests.
    od.inner[0] = 0.0;
    if !displaces(m) {
        return Some(0.0);
    }
    let s = m.height_scale;
    od.displacement[0] = s;
    od.displacement[1] = m.midlevel;
    od.displacement[2] = s.abs() * m.midlevel.abs().max((1.0 - m.midlevel).abs());
    Some(od.displacement[2])
}

/// What a glTF material asks for that Tessera does not do, said once per object.
fn warn_unsupported(warnings: &mut Vec<String>, obj: &Object, m: &MatDesc) {
    if m.displace && !m.height_uv.is_plain() {
        warnings.push(format!(
            "objects[{}]: the displacement texture's texCoord and KHR_texture_transform are not applied (height maps read TEXCOORD_0 as it is)",
            obj.index
        ));
    }
    if m.gltf && m.displace && obj.tessellation.is_none() {
        warnings.push(format!(
            "objects[{}]: the glTF material asks for displacement (KHR_materials_displacement); give the object a tessellation table to displace it",
            obj.index
        ));
    }
}
