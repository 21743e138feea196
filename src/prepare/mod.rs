//! Prepare once: a [`Scene`] becomes a [`GpuScene`] holding only what its effects need (meshes,
//! textures, uniforms, descriptor sets, pipelines from the shared cache), ready to be recorded
//! any number of times into any command buffer (see [`crate::record`]).

mod derived_cache;
mod descriptors;
mod draws;
mod effects;
mod environment;
mod geometry;
mod live;
mod material_textures;
pub(crate) mod materials;
mod meshes;
mod normal_maps;
mod parts;
mod subdivision;
pub(crate) mod texture;

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

use glam::{DMat4, DVec3, Mat4, Vec3};
use tessera_pipelines::draw::Draw;
use tessera_pipelines::gpu::ObjectData;
use tessera_pipelines::{levels, Pass, TargetDesc, Wireframe};
use tessera_vk::{vk, Buffer, Context, DescriptorPool, EnabledFeatures, Image, Uploads};

use crate::scene::Scene;
use crate::shared::Shared;
use crate::Renderer;
use crate::{ms_since, Error, Result};
use descriptors::build_descriptors;
use draws::{build_draws, PartBindings};
pub use environment::EnvironmentStats;
use environment::{prepare_environment, GpuEnvironment};
use geometry::upload_geometry;
use material_textures::{material_needs, upload_textures};
use parts::Part;
pub(crate) use subdivision::map_part_rule;
use subdivision::{build_trees, Trees};

/// How a [`GpuScene`] is prepared.
#[derive(Debug, Clone)]
pub struct PrepareOptions {
    /// Frames that may be in flight at once: each has its own frame-uniform and object buffers
    /// (a "slot"), so recording slot `i` never touches memory a pending frame reads.
    pub frames_in_flight: u32,
    /// Upper bound on tessellation-evaluation invocations in one draw (see
    /// [`tessera_pipelines::levels`]); tessellated draws are split to stay under it.
    pub max_evaluations_per_draw: u64,
    /// A view-projection every frame will use (the offscreen renderer's fixed camera), or
    /// `None` when the camera moves. With it, objects entirely outside that view build no
    /// pipeline and are never drawn.
    pub static_view_proj: Option<Mat4>,
    /// The world point `static_view_proj` is relative to (its [`crate::FrameParams::origin`]).
    pub static_origin: DVec3,
    /// A folder for the on-disk cache of derived normal maps (keyed by the height map's texels
    /// and the derive settings), or `None` to derive every time. A second preparation of the
    /// same material then reads the finished mip chain instead of deriving it.
    pub derived_cache: Option<std::path::PathBuf>,
    /// A folder for precomputed environments (`[render] environment`: the prefiltered cube, SH
    /// and BRDF table, keyed by the source file's bytes and the settings), or `None` to
    /// precompute every time.
    pub environment_cache: Option<std::path::PathBuf>,
    /// Knobs that break things on purpose, for the tests that prove a check sees what it
    /// checks for (the `testing` feature only; never set otherwise).
    #[cfg(feature = "testing")]
    pub testing: TestKnobs,
}

impl PrepareOptions {
    /// The deliberate defects asked for: none without the `testing` feature.
    pub(crate) fn knobs(&self) -> TestKnobs {
        #[cfg(feature = "testing")]
        return self.testing;
        #[cfg(not(feature = "testing"))]
        TestKnobs::default()
    }
}

/// Deliberate defects, for positive-control tests only (`PrepareOptions::testing`, with the
/// `testing` feature).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TestKnobs {
    /// Sample height maps with the anisotropic sampler, which cracks shared patch edges on
    /// lavapipe (see the driver defects in docs/how-it-works.md).
    pub anisotropic_height_sampler: bool,
    /// Displace each patch by its own UVs and normals, ignoring the dominant edges and corners
    /// it shares (`tessera_mesh::watertight::own_records`): hard edges and UV seams crack.
    pub own_patch_records: bool,
    /// Raise every odd leaf of a subdivided grid by `CRACK_STEP_M` (`cbt.vert`): a step along
    /// every edge it shares with an even leaf, on any driver.
    pub crack_subdivided_leaves: bool,
}

/// How far [`TestKnobs::crack_subdivided_leaves`] raises odd leaves, in metres.
#[doc(hidden)]
pub const CRACK_STEP_M: f32 = 0.02;

/// Phase 1, on the CPU: the scene's parts, their effects and meshes (subdivided leaves stepped
/// where a test asks), and a warning where nothing lights them.
fn cpu_parts(
    scene: &Scene,
    max_level: u32,
    opts: &PrepareOptions,
    warnings: &mut Vec<String>,
    phases: &mut PhaseTimes,
) -> Result<parts::Parts> {
    let mut p = parts::build(scene, max_level, opts.knobs().own_patch_records, warnings, phases)?;
    step_subdivided_leaves(&mut p, opts.knobs());
    warn_if_unlit(scene, &p, warnings);
    Ok(p)
}

/// [`TestKnobs::crack_subdivided_leaves`]: the leaf step `cbt.vert` reads from `inner.x`.
fn step_subdivided_leaves(p: &mut parts::Parts, knobs: TestKnobs) {
    if knobs.crack_subdivided_leaves {
        for part in p.parts.iter_mut().filter(|part| part.subdivision.is_some()) {
            part.object_data.inner[0] = CRACK_STEP_M;
        }
    }
}

impl Default for PrepareOptions {
    fn default() -> Self {
        PrepareOptions {
            frames_in_flight: 2,
            max_evaluations_per_draw: levels::MAX_EVALUATIONS_PER_DRAW,
            static_view_proj: None,
            static_origin: DVec3::ZERO,
            derived_cache: None,
            environment_cache: None,
            #[cfg(feature = "testing")]
            testing: TestKnobs::default(),
        }
    }
}

/// Where preparation spent its time, in milliseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimes {
    /// Decoding images and height maps, loading glTF files, generating meshes.
    pub load_ms: f64,
    /// Deriving normal maps, mip chains and tangents.
    pub derive_ms: f64,
    /// Creating buffers and images and running the staged copies.
    pub upload_ms: f64,
    /// Building (or finding) pipelines.
    pub pipelines_ms: f64,
    /// All of preparation.
    pub total_ms: f64,
    /// Of `load_ms`: decoding the images the effects need (in parallel).
    pub decode_ms: f64,
    /// Of `load_ms`: building the colour and data textures' mip chains.
    pub mips_ms: f64,
}

/// Effects of one drawn object.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectEffects {
    pub object: usize,
    /// Submesh within a glTF object.
    pub part: usize,
    pub effects: Vec<String>,
    pub pipelines: Vec<String>,
    pub culled_on_cpu: bool,
}

/// What preparation made, for `--stats`.
#[derive(Debug, Clone, Default)]
pub struct PreparedStats {
    pub pipelines_built: Vec<String>,
    pub vertex_bytes: u64,
    pub index_bytes: u64,
    pub texture_bytes: u64,
    /// Bytes of watertight-displacement data (vertex records and seam table; 0 where nothing
    /// displaces).
    pub watertight_bytes: u64,
    /// Debug names of the textures created (e.g. `materials.paving.normal`).
    pub textures: Vec<String>,
    /// Compute pipelines built for subdivided objects (`cbt_split.comp/d24`, …); empty where
    /// nothing subdivides.
    pub compute_pipelines: Vec<String>,
    /// Bytes of the subdivision trees' heaps on the GPU.
    pub subdivision_heap_bytes: u64,
    /// Derived normal maps read from [`PrepareOptions::derived_cache`], and derived and stored.
    pub derived_cache_hits: u32,
    pub derived_cache_misses: u32,
    /// The environment (`[render] environment`), where the scene has one.
    pub environment: Option<EnvironmentStats>,
    pub warnings: Vec<String>,
    pub phases: PhaseTimes,
}

impl PreparedStats {
    /// Counts the environment's two textures and keeps its stats.
    fn add_environment(&mut self, e: &EnvironmentStats) {
        self.texture_bytes += e.texture_bytes;
        self.textures
            .extend(["environment.specular".to_string(), "environment.brdf_table".to_string()]);
        self.environment = Some(e.clone());
    }
}

/// Per-frame-in-flight data: the frame block, the object array and the set 0 that binds them.
pub(crate) struct Slot {
    pub frame: Buffer,
    pub objects: Buffer,
    pub set: vk::DescriptorSet,
}

/// A part's draws, built once: the shaded (or wire-only) draw and an optional overlay.
pub(crate) struct PartDraws {
    pub labels: Vec<String>,
    pub draws: Vec<(Pass, Draw)>,
    /// Outside the static view: nothing was built for it.
    pub never_seen: bool,
}

/// A scene on the GPU: everything needed to record it, and nothing else.
///
/// # Lifetime
/// It holds an `Arc` of the [`Renderer`]'s shared state (pipelines, samplers) and of the
/// [`Context`], so those outlive it. Dropping it frees its buffers, images and descriptor pool
/// at once, without waiting: the caller must make sure no command buffer that recorded it is
/// still pending (wait on the fence of the last frame first). It never waits for the device.
pub struct GpuScene {
    // Field order is drop order.
    /// Compute subdivision's trees (empty where nothing subdivides).
    pub(crate) trees: Trees,
    /// Set 3 and what it binds, where the scene has an environment.
    pub(crate) environment: Option<GpuEnvironment>,
    pub(crate) slots: Vec<Slot>,
    // Held, never read: they own the GPU objects the recorded draws use.
    #[allow(dead_code)]
    pub(crate) pool: DescriptorPool,
    #[allow(dead_code)]
    pub(crate) buffers: Vec<Buffer>,
    #[allow(dead_code)]
    pub(crate) images: Vec<Image>,
    pub(crate) parts: Vec<Part>,
    pub(crate) part_draws: Vec<PartDraws>,
    /// Reused by every `record` (capacity reserved here, so recording does not reallocate).
    pub(crate) scratch: Vec<Draw>,
    pub(crate) scratch_overlay: Vec<Draw>,
    /// Blended draws with their distance from the eye, sorted back to front every frame.
    pub(crate) scratch_blend: Vec<(f32, Draw)>,
    pub(crate) objects: Vec<ObjectData>,
    pub(crate) culled: Vec<bool>,
    /// Each pipeline's place in the draw order: its key's rank, stable from run to run.
    pub(crate) pipeline_rank: HashMap<vk::Pipeline, u32>,
    pub(crate) target: TargetDesc,
    pub(crate) max_evaluations_per_draw: u64,
    pub(crate) wire_color: Vec3,
    pub(crate) tone: [f32; 4],
    pub(crate) stats: PreparedStats,
    /// Keeps the renderer's shared state (pipelines, samplers) alive; recording reads it.
    pub(crate) shared: Arc<Shared>,
    pub(crate) ctx: Arc<Context>,
}

/// `FrameBlock.tone`: the tone map, the exposure and the debug view (0: none).
fn frame_tone(scene: &Scene) -> [f32; 4] {
    let debug = scene.debug_view.map_or(0, |v| v.index());
    [scene.tone_map.index() as f32, scene.exposure, debug as f32, 0.0]
}

/// The device features `scene` needs: tessellation only where something tessellates,
/// `fillModeNonSolid` only for wireframes.
pub fn required_features(scene: &Scene) -> EnabledFeatures {
    let mut f = EnabledFeatures::BASE;
    for o in &scene.objects {
        f.tessellation_shader |= o.tessellation.is_some();
        f.fill_mode_non_solid |= o.wireframe != Wireframe::Off;
    }
    f
}

impl GpuScene {
    /// Prepares `scene` for drawing into targets like `target`, uploading synchronously (one
    /// submission, waited for).
    pub fn prepare(renderer: &Renderer, scene: &Scene, target: &TargetDesc, opts: &PrepareOptions) -> Result<Self> {
        let ctx = renderer.context().clone();
        let mut uploads = Uploads::new(&ctx);
        let mut s = Self::prepare_into(renderer, scene, target, opts, &mut uploads)?;
        let t = Instant::now();
        uploads.submit_and_wait("tessera.prepare.uploads")?;
        let ms = ms_since(t);
        s.stats.phases.upload_ms += ms;
        s.stats.phases.total_ms += ms;
        Ok(s)
    }

    /// Prepares `scene` and records its uploads into `cmd`, which the caller submits (outside a
    /// rendering pass, before any frame that draws the scene). The returned [`Uploads`] holds
    /// the staging memory: drop it only after `cmd` has completed.
    pub fn prepare_async(
        renderer: &Renderer,
        scene: &Scene,
        target: &TargetDesc,
        opts: &PrepareOptions,
        cmd: vk::CommandBuffer,
    ) -> Result<(Self, Uploads)> {
        let mut uploads = Uploads::new(renderer.context());
        let s = Self::prepare_into(renderer, scene, target, opts, &mut uploads)?;
        uploads.record(cmd);
        Ok((s, uploads))
    }

    /// The phases of preparation, in order: CPU parts, textures, geometry, descriptor sets,
    /// pipelines and draws.
    fn prepare_into(
        renderer: &Renderer,
        scene: &Scene,
        target: &TargetDesc,
        opts: &PrepareOptions,
        up: &mut Uploads,
    ) -> Result<Self> {
        let start = Instant::now();
        let shared = renderer.shared().clone();
        let ctx = shared.ctx.clone();
        check_features(scene, &ctx)?;
        let mut warnings = Vec::new();
        let mut phases = PhaseTimes::default();
        let max_level = ctx.caps().max_tessellation_generation_level;
        let mut p = cpu_parts(scene, max_level, opts, &mut warnings, &mut phases)?;
        let needs = material_needs(&p);
        let tex = upload_textures(&shared, opts, &mut p, &needs, up, &mut warnings, &mut phases)?;
        let environment = scene_environment(&shared, scene, &p, opts, up, &mut phases)?;
        let t = Instant::now();
        let trees = build_trees(&shared, opts.frames_in_flight, &p, &tex.views, up)?;
        let geometry = upload_geometry(&p, up)?;
        let objects: Vec<ObjectData> = p.parts.iter().map(|q| q.object_data).collect();
        let sets = build_descriptors(
            &shared,
            opts.frames_in_flight,
            &objects,
            &p.materials,
            &tex.views,
            &geometry,
            up,
        )?;
        phases.upload_ms += ms_since(t);
        let t = Instant::now();
        let leaves = trees.leaf_draws(p.parts.len());
        let bind = PartBindings {
            material_sets: &sets.material_sets,
            leaves: &leaves,
        };
        let draws = build_draws(&shared, target, opts, &p, &geometry, &bind, &mut warnings)?;
        phases.pipelines_ms += ms_since(t);
        phases.total_ms = ms_since(start);
        let mut stats = prepared_stats(draws.pipelines_built, &geometry, &tex, &trees, warnings, phases);
        if let Some(e) = &environment {
            stats.add_environment(&e.stats);
        }
        let draw_count: usize = draws.part_draws.iter().map(|d| d.draws.len()).sum();
        let mut buffers = geometry.buffers;
        buffers.extend(sets.buffers);
        Ok(GpuScene {
            trees,
            environment,
            slots: sets.slots,
            pool: sets.pool,
            buffers,
            images: tex.images,
            culled: vec![false; p.parts.len()],
            parts: p.parts,
            part_draws: draws.part_draws,
            scratch: Vec::with_capacity(draw_count),
            scratch_overlay: Vec::with_capacity(draw_count),
            scratch_blend: Vec::with_capacity(draw_count),
            objects,
            pipeline_rank: draws.pipeline_rank,
            target: *target,
            max_evaluations_per_draw: opts.max_evaluations_per_draw,
            wire_color: scene.wire_color,
            tone: frame_tone(scene),
            stats,
            shared,
            ctx,
        })
    }

    /// The context the scene lives on.
    pub fn context(&self) -> &Arc<Context> {
        &self.ctx
    }

    /// What preparation made and measured.
    pub fn stats(&self) -> &PreparedStats {
        &self.stats
    }

    /// The target description the pipelines were built for.
    pub fn target(&self) -> &TargetDesc {
        &self.target
    }

    /// Frame slots (frames in flight) this scene was prepared with.
    pub fn frames_in_flight(&self) -> u32 {
        self.slots.len() as u32
    }

    /// Sets the model matrix of scene object `object` (its index in `[[objects]]`), for every
    /// frame recorded from now on. Its world bounds (for CPU culling) follow.
    pub fn set_transform(&mut self, object: usize, model: Mat4) -> Result<()> {
        self.set_transform_f64(object, model.as_dmat4())
    }

    /// [`GpuScene::set_transform`] in double precision, for objects far from the world origin.
    pub fn set_transform_f64(&mut self, object: usize, model: DMat4) -> Result<()> {
        let mut found = false;
        for (i, part) in self.parts.iter_mut().enumerate() {
            if part.object != object {
                continue;
            }
            found = true;
            let t = ObjectData::from_model(model.as_mat4());
            let od = &mut self.objects[i];
            od.model = t.model;
            od.normal_matrix = t.normal_matrix;
            od.misc[ObjectData::HANDEDNESS] = t.handedness();
            part.model = model;
        }
        if !found {
            return Err(Error::UnknownObject {
                object,
                parts: self.parts.len(),
            });
        }
        Ok(())
    }

    /// Per drawn part, the object it belongs to, its effects and pipelines, and whether the
    /// last [`GpuScene::record`] culled it on the CPU.
    pub fn object_effects(&self) -> Vec<ObjectEffects> {
        self.parts
            .iter()
            .zip(&self.part_draws)
            .zip(&self.culled)
            .map(|((p, d), &culled)| ObjectEffects {
                object: p.object,
                part: p.part,
                effects: p.effects.names(),
                pipelines: if culled { Vec::new() } else { d.labels.clone() },
                culled_on_cpu: culled,
            })
            .collect()
    }

    /// Triangles drawn from vertex buffers and, for fixed-level tessellation with every patch
    /// visible, triangles the CPU mirror of the tessellator predicts (`None` if any drawn
    /// object is adaptive), in the last recorded frame.
    pub fn triangle_counts(&self) -> (u64, Option<u64>) {
        let mut static_triangles = 0u64;
        let mut expected = Some(0u64);
        for (p, &culled) in self.parts.iter().zip(&self.culled) {
            if p.subdivision.is_some() {
                // Leaves are counted on the GPU; the CPU cannot predict them.
                expected = None;
                continue;
            }
            if p.patch.is_none() && !culled && p.effects.geometry.primitive == tessera_pipelines::Primitive::Triangles {
                static_triangles += (p.index_count / 3) as u64;
            }
            expected = match (expected, p.patch, p.expected_triangles) {
                (Some(t), None, _) => Some(t),
                (Some(t), Some(_), Some(e)) => Some(t + if culled { 0 } else { e }),
                _ => None,
            };
        }
        (static_triangles, expected)
    }
}

/// What preparation made, for `--stats`; logs the warnings.
fn prepared_stats(
    pipelines_built: Vec<String>,
    geometry: &geometry::Geometry,
    tex: &material_textures::Textures,
    trees: &Trees,
    warnings: Vec<String>,
    phases: PhaseTimes,
) -> PreparedStats {
    for w in &warnings {
        log::warn!("{w}");
    }
    PreparedStats {
        pipelines_built,
        vertex_bytes: geometry.vertex_bytes,
        index_bytes: geometry.index_bytes,
        texture_bytes: tex.bytes,
        watertight_bytes: geometry.watertight_bytes,
        textures: tex.images.iter().map(|i| i.name().to_string()).collect(),
        compute_pipelines: trees
            .trees
            .iter()
            .flat_map(|t| t.subdivider.pipeline_labels())
            .collect(),
        subdivision_heap_bytes: trees.heap_bytes(),
        derived_cache_hits: tex.cache_hits,
        derived_cache_misses: tex.cache_misses,
        environment: None,
        warnings,
        phases,
    }
}

/// Refuses a scene whose effects need device features the context was not created with.
fn check_features(scene: &Scene, ctx: &Context) -> Result<()> {
    let missing = required_features(scene).missing_from(&ctx.caps().enabled);
    if missing.is_empty() {
        return Ok(());
    }
    Err(Error::MissingFeatures {
        scene: scene.file.clone(),
        missing,
    })
}

/// A scene with shaded objects and no lights is lit by the ambient term alone: say so, unless
/// every shaded part reads the environment (image-based lighting lights it).
fn warn_if_unlit(scene: &Scene, p: &parts::Parts, warnings: &mut Vec<String>) {
    if !scene.lights.is_empty() {
        return;
    }
    let ambient_only = p
        .parts
        .iter()
        .find(|q| q.effects.wireframe != Wireframe::Only && !q.effects.shading.environment);
    match ambient_only {
        None => {}
        Some(_) if scene.environment.is_none() => warnings.push(format!(
            "{}: the scene has no [[lights]], so it is lit by the ambient term alone; add a [[lights]] table",
            scene.file.display()
        )),
        Some(q) => warnings.push(format!(
            "{}: the scene has no [[lights]], and objects[{}] does not read the environment (only lit PBR \
             materials without parallax do), so it is lit by the ambient term alone; add a [[lights]] table \
             or give it shading = \"pbr\"",
            scene.file.display(),
            q.object
        )),
    }
}

/// The scene's environment, prepared only where a part reads it: a scene of Phong materials
/// loads none. Its precomputation counts as load.
fn scene_environment(
    shared: &Shared,
    scene: &Scene,
    p: &parts::Parts,
    opts: &PrepareOptions,
    up: &mut Uploads,
    phases: &mut PhaseTimes,
) -> Result<Option<GpuEnvironment>> {
    match &scene.environment {
        Some(e) if p.parts.iter().any(|q| q.effects.shading.environment) => {
            let env = prepare_environment(shared, e, opts.environment_cache.as_deref(), up)?;
            phases.load_ms += env.stats.precompute_ms;
            Ok(Some(env))
        }
        _ => Ok(None),
    }
}
