//! Prepare once: a [`Scene`] becomes a [`GpuScene`] holding only what its effects need (meshes,
//! textures, uniforms, descriptor sets, pipelines from the shared cache), ready to be recorded
//! any number of times into any command buffer (see [`crate::record`]).

pub mod materials;
mod meshes;
mod parts;
pub mod textures;

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

use glam::{DMat4, DVec3, Mat4, Vec3};
use tessera_pipelines::draw::Draw;
use tessera_pipelines::gpu::ObjectData;
use tessera_pipelines::{levels, NormalMap, Pass, TargetDesc, Wireframe};
use tessera_vk::conv::Filter;
use tessera_vk::{vk, Buffer, BufferDesc, Context, DescriptorPool, EnabledFeatures, Image, MemoryLocation, Uploads};

use crate::renderer::{Renderer, Shared};
use crate::scene::Scene;
use crate::{Error, Result};
use materials::{material_uniforms, NormalDesc};
use parts::Part;
use textures::{
    bake_object_space, cached_height, height_texture_levels, normal_vectors, upload_albedo, upload_color, upload_data,
    upload_normal_map, Decoded,
};

/// Packs one optional vertex stream of a mesh (colours, second UVs).
type PackStream = fn(&tessera_mesh::Mesh) -> Vec<u8>;

/// How a [`GpuScene`] is prepared.
#[derive(Debug, Clone, Copy)]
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
    /// Sample height maps with the anisotropic sampler, which cracks shared patch edges on
    /// lavapipe (see the README's driver defects). Only for tests that prove a crack check
    /// sees cracks; never on otherwise.
    pub anisotropic_height_sampler: bool,
    /// Displace each patch by its own UVs and normals, ignoring the dominant edges and corners
    /// it shares (`tessera_mesh::watertight::own_records`): hard edges and UV seams crack.
    /// Only for tests that prove a crack check sees cracks; never on otherwise.
    pub own_patch_records: bool,
}

impl Default for PrepareOptions {
    fn default() -> Self {
        PrepareOptions {
            frames_in_flight: 2,
            max_evaluations_per_draw: levels::MAX_EVALUATIONS_PER_DRAW,
            static_view_proj: None,
            static_origin: DVec3::ZERO,
            anisotropic_height_sampler: false,
            own_patch_records: false,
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
    pub warnings: Vec<String>,
    pub phases: PhaseTimes,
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
    pub(crate) _shared: Arc<Shared>,
    pub(crate) ctx: Arc<Context>,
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
        let ms = t.elapsed().as_secs_f64() * 1e3;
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
        let missing = required_features(scene).missing_from(&ctx.caps().enabled);
        if !missing.is_empty() {
            return Err(Error::Input(format!(
                "{}: this scene needs the device feature(s) {}, which the device was not created with; \
                 enable them (an engine declares them in ExternalContext::enabled) or pick another device",
                scene.file.display(),
                missing.join(", ")
            )));
        }
        let mut warnings = Vec::new();
        let mut phases = PhaseTimes::default();
        let max_level = ctx.caps().max_tessellation_generation_level;
        let mut p = parts::build(scene, max_level, opts.own_patch_records, &mut warnings, &mut phases)?;
        if scene.lights.is_empty() && p.parts.iter().any(|q| q.effects.wireframe != Wireframe::Only) {
            warnings.push(format!(
                "{}: the scene has no [[lights]], so it is lit by the ambient term alone; add a [[lights]] table",
                scene.file.display()
            ));
        }

        // ---- what each material must provide, given the effects that use it -------------------
        let n = p.materials.len();
        let (mut need_albedo, mut need_normal, mut need_height) = (vec![false; n], vec![false; n], vec![false; n]);
        let mut need_emissive = vec![false; n];
        let (mut need_mr, mut need_occlusion) = (vec![false; n], vec![false; n]);
        // Height mips only where a parallax march samples at the pixel's LOD.
        let mut need_height_mips = vec![false; n];
        let mut texel_world: Vec<Option<f32>> = vec![None; n];
        for part in &p.parts {
            let e = &part.effects;
            need_albedo[part.material] |= e.albedo_texture;
            need_emissive[part.material] |= e.emissive_texture;
            need_mr[part.material] |= e.metal_rough_texture;
            need_occlusion[part.material] |= e.occlusion_texture;
            need_normal[part.material] |= e.normal_map != NormalMap::None;
            need_height[part.material] |= e.tessellation.is_some_and(|t| t.displace) || e.parallax.is_some();
            need_height_mips[part.material] |= e.parallax.is_some_and(|p| p.precomputed_lod);
            if texel_world[part.material].is_none() {
                texel_world[part.material] = part.world_per_uv;
            }
        }

        let mut images: Vec<Image> = Vec::new();
        let mut buffers: Vec<Buffer> = Vec::new();
        let mut texture_bytes = 0u64;
        // Views per material slot: albedo, normal, height, emissive.
        let mut views: Vec<[(vk::ImageView, vk::Sampler); tessera_pipelines::MATERIAL_TEXTURES]> = Vec::new();
        let dummy = (
            shared.dummy.view(),
            shared.sampler(tessera_vk::AddressMode::Repeat, Filter::Trilinear),
        );
        let mut albedo_cache = std::collections::HashMap::new();
        // Every image the effects need, decoded at once in parallel; the loop below builds mip
        // chains and records uploads from them in material order (so errors keep that order).
        let decode_start = Instant::now();
        let mut wanted: Vec<(String, materials::TexSrc)> = Vec::new();
        for (mi, m) in p.materials.iter().enumerate() {
            let mut want = |need: bool, src: &Option<materials::TexSrc>| {
                if let (true, Some(s)) = (need, src) {
                    wanted.push((m.key.clone(), s.clone()));
                }
            };
            want(need_albedo[mi], &m.albedo);
            want(need_emissive[mi], &m.emissive_map);
            want(need_mr[mi], &m.metal_rough_map);
            want(need_occlusion[mi], &m.occlusion_map);
            if let (true, NormalDesc::Map(s)) = (need_normal[mi], &m.normal) {
                wanted.push((m.key.clone(), s.clone()));
            }
        }
        let mut decoded = Decoded::all(&wanted);
        let decode_ms = decode_start.elapsed().as_secs_f64() * 1e3;
        phases.load_ms += decode_ms;
        phases.decode_ms = decode_ms;
        for (mi, m) in p.materials.iter().enumerate() {
            let own = |i: usize, default: vk::Sampler| -> Result<vk::Sampler> {
                match m.samplers[i] {
                    Some((address, filter)) => shared.sampler_for(address, filter),
                    None => Ok(default),
                }
            };
            let sampler = own(0, shared.sampler(m.address, Filter::Anisotropic(16)))?;
            let normal_sampler = own(1, shared.sampler(m.address, m.normal_filter))?;
            let emissive_sampler = own(2, shared.sampler(m.address, Filter::Anisotropic(16)))?;
            let mr_sampler = own(3, shared.sampler(m.address, Filter::Anisotropic(16)))?;
            let occlusion_sampler = own(4, shared.sampler(m.address, Filter::Anisotropic(16)))?;
            let height_sampler = shared.sampler(
                m.address,
                if opts.anisotropic_height_sampler {
                    Filter::Anisotropic(16)
                } else {
                    Filter::Trilinear
                },
            );
            let mut slot = [dummy; tessera_pipelines::MATERIAL_TEXTURES];
            if need_emissive[mi] {
                let src = m.emissive_map.as_ref().expect("emissive effect implies a texture");
                let t = Instant::now();
                let (img, bytes) = upload_color(up, &mut decoded, &format!("{}.emissive", m.key), src)?;
                phases.load_ms += t.elapsed().as_secs_f64() * 1e3;
                texture_bytes += bytes;
                images.push(img);
                slot[3] = (images.last().expect("pushed").view(), emissive_sampler);
            }
            for (need, src, what, index, samp) in [
                (need_mr[mi], &m.metal_rough_map, "metallic_roughness", 4, mr_sampler),
                (need_occlusion[mi], &m.occlusion_map, "occlusion", 5, occlusion_sampler),
            ] {
                if need {
                    let src = src.as_ref().expect("the effect implies a texture");
                    let t = Instant::now();
                    let (img, bytes) = upload_data(up, &mut decoded, &format!("{}.{what}", m.key), src)?;
                    phases.load_ms += t.elapsed().as_secs_f64() * 1e3;
                    texture_bytes += bytes;
                    images.push(img);
                    slot[index] = (images.last().expect("pushed").view(), samp);
                }
            }
            if need_albedo[mi] {
                let src = m.albedo.as_ref().expect("albedo effect implies a texture");
                let idx = match albedo_cache.get(src) {
                    Some(&i) => i,
                    None => {
                        let t = Instant::now();
                        let (img, bytes) = upload_albedo(up, &mut decoded, &m.key, src)?;
                        phases.load_ms += t.elapsed().as_secs_f64() * 1e3;
                        texture_bytes += bytes;
                        images.push(img);
                        albedo_cache.insert(src.clone(), images.len() - 1);
                        images.len() - 1
                    }
                };
                slot[0] = (images[idx].view(), sampler);
            }
            if need_normal[mi] {
                let t = Instant::now();
                let (w, h, normals) = normal_vectors(m, texel_world[mi], &mut p.heights, &mut decoded, &mut warnings)?;
                let normals = if m.normal_space == NormalMap::Object && matches!(m.normal, NormalDesc::Derive) {
                    // A derived map is tangent-space; bake it onto the first mesh using the material.
                    let part = p.parts.iter().find(|q| q.material == mi).expect("a part uses it");
                    bake_object_space(&p.meshes[part.mesh_index], w, h, &normals)
                } else {
                    normals
                };
                let (img, bytes) = upload_normal_map(up, m, w, h, normals)?;
                phases.derive_ms += t.elapsed().as_secs_f64() * 1e3;
                texture_bytes += bytes;
                images.push(img);
                slot[1] = (images.last().expect("pushed").view(), normal_sampler);
            }
            if need_height[mi] {
                let t = Instant::now();
                let hm = cached_height(
                    &mut p.heights,
                    m.height.as_ref().expect("displacement implies a height map"),
                )?;
                let (fmt, levels) = height_texture_levels(&hm, need_height_mips[mi]);
                texture_bytes += levels.iter().map(|l| l.len() as u64).sum::<u64>();
                let level_refs: Vec<&[u8]> = levels.iter().map(|l| &l[..]).collect();
                images.push(up.texture(&format!("{}.height", m.key), fmt, hm.width(), hm.height(), &level_refs)?);
                phases.load_ms += t.elapsed().as_secs_f64() * 1e3;
                slot[2] = (images.last().expect("pushed").view(), height_sampler);
            }
            views.push(slot);
        }
        let textures: Vec<String> = images.iter().map(|i| i.name().to_string()).collect();
        phases.mips_ms = decoded.mips_ms;

        // ---- geometry, per-slot frame data, materials, descriptor sets -----------------------
        let upload_start = Instant::now();
        let (mut vertex_bytes, mut index_bytes) = (0u64, 0u64);
        let mut mesh_buffers = Vec::new();
        for (i, m) in p.meshes.iter().enumerate() {
            let vb = tessera_pipelines::pack_vertices(m);
            let ib: &[u8] = bytemuck::cast_slice(&m.indices);
            vertex_bytes += vb.len() as u64;
            index_bytes += ib.len() as u64;
            let name = format!("mesh{i}.vertices");
            let v = up.buffer(&gpu_buffer(&name, vk::BufferUsageFlags::VERTEX_BUFFER), &vb)?;
            let name = format!("mesh{i}.indices");
            let x = up.buffer(&gpu_buffer(&name, vk::BufferUsageFlags::INDEX_BUFFER), ib)?;
            // The colour and second UV streams only where a part of this mesh reads them.
            let streams: [(bool, PackStream, &str); 2] = [
                (
                    p.parts.iter().any(|q| q.mesh_index == i && q.effects.vertex_color),
                    tessera_pipelines::pack_colors,
                    "colors",
                ),
                (
                    p.parts.iter().any(|q| q.mesh_index == i && q.effects.uv1),
                    tessera_pipelines::pack_uvs1,
                    "uvs1",
                ),
            ];
            let mut extra = [vk::Buffer::null(); 2];
            for (slot, (wanted, pack, label)) in extra.iter_mut().zip(streams) {
                if wanted {
                    let bytes = pack(m);
                    vertex_bytes += bytes.len() as u64;
                    let name = format!("mesh{i}.{label}");
                    let b = up.buffer(&gpu_buffer(&name, vk::BufferUsageFlags::VERTEX_BUFFER), &bytes)?;
                    *slot = b.raw();
                    buffers.push(b);
                }
            }
            let [c, u] = extra;
            mesh_buffers.push((v.raw(), x.raw(), c, u));
            buffers.push(v);
            buffers.push(x);
        }
        // Tessellated parts that carry one of COLOR_0 and TEXCOORD_1 read the other as one
        // constant element (stride 0): white, and UV (0, 0).
        let needs_defaults = p.parts.iter().any(|q| {
            q.effects.tessellation.is_some()
                && q.effects.wireframe != tessera_pipelines::Wireframe::Only
                && q.effects.vertex_color != q.effects.uv1
        });
        let (default_color, default_uv1) = if needs_defaults {
            let c = up.buffer(
                &gpu_buffer("scene.default_color", vk::BufferUsageFlags::VERTEX_BUFFER),
                bytemuck::cast_slice(&[1.0f32; 4]),
            )?;
            let u = up.buffer(
                &gpu_buffer("scene.default_uv1", vk::BufferUsageFlags::VERTEX_BUFFER),
                bytemuck::cast_slice(&[0.0f32; 2]),
            )?;
            let raw = (c.raw(), u.raw());
            buffers.push(c);
            buffers.push(u);
            raw
        } else {
            (vk::Buffer::null(), vk::Buffer::null())
        };
        // Watertight-displacement data (one zero element each where nothing displaces, since
        // set 0 must bind a buffer; the evaluation stage reads them only when it displaces).
        let vertex_bytes_wt = bytemuck::cast_slice::<f32, u8>(&p.watertight.vertex_floats()).to_vec();
        let seam_bytes = bytemuck::cast_slice::<u32, u8>(&p.watertight.seam_words()).to_vec();
        let vertex_record_buf = up.buffer(
            &gpu_buffer("scene.vertex_records", vk::BufferUsageFlags::STORAGE_BUFFER),
            &vertex_bytes_wt,
        )?;
        let seam_buf = up.buffer(
            &gpu_buffer("scene.seams", vk::BufferUsageFlags::STORAGE_BUFFER),
            &seam_bytes,
        )?;
        let (vertex_record_raw, seam_raw) = (vertex_record_buf.raw(), seam_buf.raw());
        let watertight_bytes = if p.watertight.vertices.is_empty() {
            0
        } else {
            (vertex_bytes_wt.len() + seam_bytes.len()) as u64
        };
        buffers.push(vertex_record_buf);
        buffers.push(seam_buf);
        let slots_n = opts.frames_in_flight.max(1);
        let mats = p.materials.len() as u32;
        // Sized from the layouts' own tables (one definition of what each set holds).
        let pool = DescriptorPool::new(
            &ctx,
            "scene.descriptor_pool",
            slots_n + mats,
            &tessera_pipelines::layouts::pool_sizes(&[
                (&tessera_pipelines::layouts::FRAME_SET, slots_n),
                (&tessera_pipelines::layouts::MATERIAL_SET, mats),
            ]),
        )?;
        let objects: Vec<ObjectData> = p.parts.iter().map(|q| q.object_data).collect();
        let pipelines = shared.pipelines();
        let layouts = pipelines.layouts();
        let mut slots = Vec::new();
        for i in 0..slots_n {
            let frame = Buffer::new(
                &ctx,
                &host_buffer(
                    &format!("frame{i}.uniforms"),
                    std::mem::size_of::<tessera_pipelines::gpu::FrameUniforms>() as u64,
                    vk::BufferUsageFlags::UNIFORM_BUFFER,
                ),
            )?;
            let size = (std::mem::size_of::<ObjectData>() * objects.len().max(1)) as u64;
            let mut obj_buf = Buffer::new(
                &ctx,
                &host_buffer(&format!("frame{i}.objects"), size, vk::BufferUsageFlags::STORAGE_BUFFER),
            )?;
            if !objects.is_empty() {
                obj_buf.write(0, bytemuck::cast_slice(&objects))?;
            }
            let set = pool.allocate(&format!("frame{i}.set"), layouts.frame)?;
            layouts.write_frame_set(set, frame.raw(), obj_buf.raw(), vertex_record_raw, seam_raw);
            slots.push(Slot {
                frame,
                objects: obj_buf,
                set,
            });
        }
        let mut material_sets = Vec::new();
        for (mi, m) in p.materials.iter().enumerate() {
            let u = material_uniforms(m);
            let b = up.buffer(
                &host_buffer(&format!("{}.uniforms", m.key), 0, vk::BufferUsageFlags::UNIFORM_BUFFER),
                bytemuck::bytes_of(&u),
            )?;
            let set = pool.allocate(&format!("{}.set", m.key), layouts.material)?;
            layouts.write_material_set(set, b.raw(), views[mi]);
            buffers.push(b);
            material_sets.push(set);
        }
        drop(pipelines);
        phases.upload_ms += upload_start.elapsed().as_secs_f64() * 1e3;

        // ---- pipelines and draws ---------------------------------------------------------------
        let pipelines_start = Instant::now();
        let mut pipelines = shared.pipelines();
        let built_before = pipelines.built().len();
        let static_planes = opts.static_view_proj.map(tessera_pipelines::gpu::frustum_planes);
        let mut part_draws = Vec::new();
        // Every pipeline by its key's full description, for a draw order that does not depend
        // on where the driver put a pipeline (`VkPipeline` handles are heap addresses).
        let mut by_key: std::collections::BTreeMap<String, vk::Pipeline> = Default::default();
        for (oi, q) in p.parts.iter().enumerate() {
            let mut labels = Vec::new();
            let mut draws = Vec::new();
            let never_seen = match (&static_planes, q.bounds_relative(opts.static_origin)) {
                (Some(planes), Some((lo, hi))) => tessera_pipelines::gpu::box_outside(planes, lo, hi),
                _ => false,
            };
            let keys = if never_seen {
                Vec::new()
            } else {
                q.effects.pipeline_keys(target)
            };
            if let (Some(vp), false) = (opts.static_view_proj, never_seen) {
                if faces_away(&p.meshes[q.mesh_index], q, vp, opts.static_origin) {
                    warnings.push(format!(
                        "objects[{}] drew nothing: it faces away from the camera; set double_sided = true on its material, or rotate it",
                        q.object
                    ));
                }
            }
            for key in keys {
                let pipeline = pipelines.get(&key)?;
                labels.push(key.label());
                by_key.insert(format!("{key:?}"), pipeline);
                let (vb, ib, cb, ub) = mesh_buffers[q.mesh_index];
                let tess_extra = key.patch_extras();
                draws.push((
                    key.pass,
                    Draw {
                        pipeline,
                        vertex_buffer: vb,
                        color_buffer: match (key.vertex_color, tess_extra) {
                            (true, _) => cb,
                            (false, true) => default_color,
                            (false, false) => vk::Buffer::null(),
                        },
                        uv1_buffer: match (key.uv1, tess_extra) {
                            (true, _) => ub,
                            (false, true) => default_uv1,
                            (false, false) => vk::Buffer::null(),
                        },
                        index_buffer: ib,
                        first_index: q.first_index,
                        index_count: q.index_count,
                        object_index: oi as u32,
                        patch_base: q.patch_base,
                        material_set: material_sets[q.material],
                        patch: q.patch,
                    },
                ));
            }
            part_draws.push(PartDraws {
                labels,
                draws,
                never_seen,
            });
        }
        let pipeline_rank: HashMap<vk::Pipeline, u32> =
            by_key.values().enumerate().map(|(i, &p)| (p, i as u32)).collect();
        let pipelines_built = pipelines.built()[built_before..].to_vec();
        drop(pipelines);
        phases.pipelines_ms += pipelines_start.elapsed().as_secs_f64() * 1e3;
        phases.total_ms = start.elapsed().as_secs_f64() * 1e3;
        for w in &warnings {
            log::warn!("{w}");
        }
        let draw_count: usize = part_draws.iter().map(|d| d.draws.len()).sum();
        let n_parts = p.parts.len();
        Ok(GpuScene {
            slots,
            pool,
            buffers,
            images,
            parts: p.parts,
            part_draws,
            scratch: Vec::with_capacity(draw_count),
            scratch_overlay: Vec::with_capacity(draw_count),
            scratch_blend: Vec::with_capacity(draw_count),
            objects,
            culled: vec![false; n_parts],
            pipeline_rank,
            target: *target,
            max_evaluations_per_draw: opts.max_evaluations_per_draw,
            wire_color: scene.wire_color,
            tone: [scene.tone_map.index() as f32, scene.exposure, 0.0, 0.0],
            stats: PreparedStats {
                pipelines_built,
                vertex_bytes,
                index_bytes,
                texture_bytes,
                watertight_bytes,
                textures,
                warnings,
                phases,
            },
            _shared: shared,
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
            od.misc[0] = t.misc[0];
            part.model = model;
        }
        if !found {
            return Err(Error::Input(format!(
                "set_transform: the scene has no drawn object {object} (it has {} parts)",
                self.parts.len()
            )));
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
            if p.patch.is_none() && !culled {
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

/// The eye of a perspective view-projection: where clip x, y and w are all 0.
fn eye_of(view_proj: Mat4) -> Option<Vec3> {
    let (r0, r1, r3) = (view_proj.row(0), view_proj.row(1), view_proj.row(3));
    let m = glam::Mat3::from_cols(r0.truncate(), r1.truncate(), r3.truncate()).transpose();
    (m.determinant().abs() > 1e-12).then(|| m.inverse() * -Vec3::new(r0.w, r1.w, r3.w))
}

/// Whether a static, single-sided, shaded part shows the camera only its back faces, so that
/// back-face culling leaves nothing of it.
fn faces_away(mesh: &tessera_mesh::Mesh, q: &Part, view_proj: Mat4, origin: DVec3) -> bool {
    let e = &q.effects;
    if e.tessellation.is_some() || e.double_sided || e.wireframe != Wireframe::Off || q.index_count < 3 {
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
        n.dot(eye - a) * q.object_data.misc[0] > 0.0
    })
}

fn gpu_buffer(name: &str, usage: vk::BufferUsageFlags) -> BufferDesc<'_> {
    BufferDesc {
        name,
        size: 0,
        usage,
        location: MemoryLocation::GpuOnly,
    }
}

fn host_buffer(name: &str, size: u64, usage: vk::BufferUsageFlags) -> BufferDesc<'_> {
    BufferDesc {
        name,
        size,
        usage,
        location: MemoryLocation::CpuToGpu,
    }
}
