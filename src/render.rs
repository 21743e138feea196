//! The offscreen renderer: scene → effects → only the resources those effects need → pipelines
//! (built once, shared) → draws → readback.
//!
//! Ownership: a [`Renderer`] owns the long-lived objects (pipelines, samplers, a dummy texture).
//! Each [`Renderer::render`] call builds a `Prepared` scene (meshes, textures, uniforms,
//! descriptor sets, targets), renders its frames synchronously, reads the image back, waits for
//! the device to go idle and frees everything in reverse creation order.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use glam::{Mat4, Vec2, Vec3, Vec4};
use tessera_mesh::{generate, tangents, Mesh, Topology};
use tessera_normalmap::{mips, Edge, HeightMap, HeightSamples, Limits, NormalOptions};
use tessera_pipelines::draw::{self, Draw, PatchDraw};
use tessera_pipelines::gpu::{FrameUniforms, MaterialUniforms, ObjectData};
use tessera_pipelines::levels;
use tessera_pipelines::{Domain, EffectSet, LevelMode, NormalMap, Pass, Pipelines, Tessellation, Wireframe};
use tessera_vk::{
    vk, AddressMode, Buffer, BufferDesc, ColorFormat, Context, DescriptorPool, Image, ImageBarrier, MemoryLocation,
    PipelineStatistics, PipelineStatisticsQuery, Sampler, SamplerDesc, TextureFormat, TimestampQueries,
};

use crate::scene::{MeshSpec, NormalSource, Scene, Strength, TessellationSpec};
use crate::{Error, Result};

/// Per-render options.
#[derive(Debug, Clone, Copy)]
pub struct RenderOptions {
    /// Overrides the scene's size.
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub format: ColorFormat,
    /// Frames to render (GPU time is reported for each; the image is the last one).
    pub frames: u32,
    /// Upper bound on tessellation-evaluation invocations in one draw.
    pub max_evaluations_per_draw: u64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: None,
            height: None,
            format: ColorFormat::Rgba8Srgb,
            frames: 1,
            max_evaluations_per_draw: levels::MAX_EVALUATIONS_PER_DRAW,
        }
    }
}

/// The rendered pixels.
#[derive(Debug, Clone)]
pub enum Pixels {
    /// sRGB-encoded 8-bit RGBA.
    Srgb8(image::RgbaImage),
    /// Linear floats exactly as the shader wrote them.
    Float(image::Rgba32FImage),
}

impl Pixels {
    pub fn as_srgb8(&self) -> Option<&image::RgbaImage> {
        match self {
            Pixels::Srgb8(i) => Some(i),
            Pixels::Float(_) => None,
        }
    }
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

/// What a render did and measured.
#[derive(Debug, Clone, Default)]
pub struct Stats {
    pub width: u32,
    pub height: u32,
    pub device: String,
    pub driver: String,
    pub frames: u32,
    /// GPU time of each frame, from timestamps around the render pass.
    pub gpu_ms: Vec<f64>,
    /// CPU time spent preparing the scene (loading, generating, uploading, building pipelines).
    pub prepare_ms: f64,
    pub pipeline_statistics: Option<PipelineStatistics>,
    pub objects: Vec<ObjectEffects>,
    pub pipelines_built: Vec<String>,
    pub draw_calls: u32,
    pub patches: u64,
    /// Triangles the CPU mirror of the tessellator predicts for fixed-level objects with every
    /// patch visible (`None` if any object is adaptive).
    pub expected_tessellated_triangles: Option<u64>,
    pub static_triangles: u64,
    pub vertex_bytes: u64,
    pub index_bytes: u64,
    pub texture_bytes: u64,
    /// Debug names of the textures this render created (e.g. `materials.paving.normal`).
    pub textures: Vec<String>,
    pub warnings: Vec<String>,
}

impl Stats {
    pub fn median_gpu_ms(&self) -> Option<f64> {
        let mut v = self.gpu_ms.clone();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(if v.len() % 2 == 1 {
            v[v.len() / 2]
        } else {
            0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
        })
    }
}

/// A finished render.
pub struct Frame {
    pub pixels: Pixels,
    pub stats: Stats,
}

/// Long-lived GPU state shared by renders.
pub struct Renderer {
    // Field order is drop order: pipelines and samplers go before the context Arc.
    pipelines: Pipelines,
    dummy: Image,
    /// Keyed by address mode and whether the sampler is anisotropic.
    samplers: HashMap<(AddressMode, bool), Sampler>,
    ctx: Arc<Context>,
}

/// Where a texture's encoded bytes come from.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum TexSrc {
    File(PathBuf),
    Bytes(Arc<Vec<u8>>, String),
}

impl TexSrc {
    fn name(&self) -> String {
        match self {
            TexSrc::File(p) => p.display().to_string(),
            TexSrc::Bytes(_, n) => n.clone(),
        }
    }
}

#[derive(Debug, Clone)]
enum NormalDesc {
    None,
    Derive,
    Map(TexSrc),
}

/// A material after resolving scene or glTF settings.
#[derive(Debug, Clone)]
struct MatDesc {
    key: String,
    albedo: Option<TexSrc>,
    diffuse: Vec3,
    specular: Vec3,
    shininess: f32,
    ambient: Vec3,
    emissive: Vec3,
    height: Option<TexSrc>,
    height_scale: f32,
    midlevel: f32,
    displace: bool,
    normal: NormalDesc,
    normal_space: NormalMap,
    kernel: tessera_normalmap::Kernel,
    strength: Strength,
    normal_scale: f32,
    normal_map_size: Option<u32>,
    normal_bits: u8,
    address: AddressMode,
    double_sided: bool,
    normal_green_up: bool,
}

impl MatDesc {
    fn from_scene(m: &crate::scene::Material) -> MatDesc {
        MatDesc {
            key: format!("materials.{}", m.name),
            albedo: m.albedo.clone().map(TexSrc::File),
            diffuse: m.diffuse,
            specular: m.specular,
            shininess: m.shininess,
            ambient: m.ambient,
            emissive: m.emissive,
            height: m.height.clone().map(TexSrc::File),
            height_scale: m.height_scale,
            midlevel: m.midlevel,
            displace: m.displace,
            normal: match &m.normal {
                NormalSource::None => NormalDesc::None,
                NormalSource::Derive => NormalDesc::Derive,
                NormalSource::File(p) => NormalDesc::Map(TexSrc::File(p.clone())),
            },
            normal_space: m.normal_space,
            kernel: m.normal_kernel,
            strength: m.normal_strength,
            normal_scale: m.normal_scale,
            normal_map_size: m.normal_map_size,
            normal_bits: m.normal_bits,
            address: m.address,
            double_sided: m.double_sided,
            normal_green_up: m.normal_green_up,
        }
    }

    fn from_gltf(
        file: &Path,
        index: Option<usize>,
        m: Option<&tessera_mesh::gltf::Material>,
        images: &[tessera_mesh::gltf::ImageSource],
    ) -> MatDesc {
        let default = tessera_mesh::gltf::Material::default();
        let m = m.unwrap_or(&default);
        let tex = |t: Option<tessera_mesh::gltf::TextureRef>| {
            t.and_then(|t| images.get(t.image)).map(|s| match s {
                tessera_mesh::gltf::ImageSource::File(p) => TexSrc::File(p.clone()),
                tessera_mesh::gltf::ImageSource::Bytes { data, .. } => {
                    TexSrc::Bytes(Arc::new(data.clone()), format!("{}#image", file.display()))
                }
            })
        };
        let bc = m.base_color_factor;
        let normal = tex(m.normal_texture);
        MatDesc {
            key: format!(
                "{}#material{}",
                file.display(),
                index.map(|i| i.to_string()).unwrap_or_default()
            ),
            albedo: tex(m.base_color_texture),
            diffuse: Vec3::new(bc[0], bc[1], bc[2]),
            specular: Vec3::splat(0.25),
            shininess: 32.0,
            ambient: Vec3::new(bc[0], bc[1], bc[2]),
            emissive: Vec3::from(m.emissive_factor),
            height: None,
            height_scale: 0.0,
            midlevel: 0.0,
            displace: false,
            normal: normal.map(NormalDesc::Map).unwrap_or(NormalDesc::None),
            normal_space: NormalMap::Tangent,
            kernel: tessera_normalmap::Kernel::Sobel,
            strength: Strength::Auto,
            normal_scale: m.normal_scale,
            normal_map_size: None,
            normal_bits: 8,
            address: AddressMode::Repeat,
            double_sided: m.double_sided,
            // glTF normal maps follow the OpenGL convention.
            normal_green_up: true,
        }
    }
}

/// One drawable: an object, or one submesh of a glTF object.
struct Part {
    object: usize,
    part: usize,
    mesh_index: usize,
    first_index: u32,
    index_count: u32,
    material: usize,
    effects: EffectSet,
    object_data: ObjectData,
    patch: Option<PatchDraw>,
    expected_triangles: Option<u64>,
    bounds: Option<(Vec3, Vec3)>,
    world_per_uv: Option<f32>,
}

/// GPU resources of one render; dropped in reverse creation order after the device is idle.
struct Prepared {
    ctx: Arc<Context>,
    buffers: Vec<Buffer>,
    images: Vec<Image>,
    pools: Vec<DescriptorPool>,
    queries: Option<PipelineStatisticsQuery>,
    timestamps: Option<TimestampQueries>,
}

impl Drop for Prepared {
    fn drop(&mut self) {
        if let Err(e) = self.ctx.wait_idle() {
            log::error!("waiting for the device before freeing a scene: {e}");
        }
        self.timestamps.take();
        self.queries.take();
        while self.pools.pop().is_some() {}
        while self.images.pop().is_some() {}
        while self.buffers.pop().is_some() {}
    }
}

fn vertex_bytes(m: &Mesh) -> Vec<u8> {
    let mut out = Vec::with_capacity(m.positions.len() * 48);
    for i in 0..m.positions.len() {
        let t = m.tangents.get(i).copied().unwrap_or(Vec4::new(1.0, 0.0, 0.0, 1.0));
        let v: [f32; 12] = [
            m.positions[i].x,
            m.positions[i].y,
            m.positions[i].z,
            m.normals[i].x,
            m.normals[i].y,
            m.normals[i].z,
            m.uvs[i].x,
            m.uvs[i].y,
            t.x,
            t.y,
            t.z,
            t.w,
        ];
        out.extend_from_slice(bytemuck::cast_slice(&v));
    }
    out
}

fn decode_image(src: &TexSrc) -> Result<image::DynamicImage> {
    match src {
        TexSrc::File(p) => tessera_normalmap::LoadedImage::open(p, Limits::default())
            .map(|l| l.image)
            .map_err(Error::from),
        TexSrc::Bytes(b, name) => {
            image::load_from_memory(b).map_err(|e| Error::Input(format!("{name}: cannot decode embedded image: {e}")))
        }
    }
}

fn load_height(src: &TexSrc) -> Result<HeightMap> {
    match src {
        TexSrc::File(p) => {
            HeightMap::load(p, tessera_normalmap::Channel::Luma, false, Limits::default()).map_err(Error::from)
        }
        TexSrc::Bytes(..) => {
            let img = decode_image(src)?;
            HeightMap::from_image(&img, tessera_normalmap::Channel::Luma, false, Path::new(&src.name()))
                .map_err(Error::from)
        }
    }
}

/// Box-resamples a height map to `size × size` (for the normal-map resolution knob).
fn resample(h: &HeightMap, size: u32) -> HeightMap {
    if h.width() == size && h.height() == size {
        return h.clone();
    }
    let (w, hh) = (h.width() as f32, h.height() as f32);
    HeightMap::from_fn(size, size, |x, y| {
        // Average the source texels this target texel covers (at least one, bilinear when enlarging).
        let x0 = x as f32 * w / size as f32;
        let x1 = (x + 1) as f32 * w / size as f32;
        let y0 = y as f32 * hh / size as f32;
        let y1 = (y + 1) as f32 * hh / size as f32;
        if x1 - x0 <= 1.0 || y1 - y0 <= 1.0 {
            return h.sample_bilinear((x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32, true);
        }
        let mut sum = 0.0;
        let mut n = 0.0;
        for sy in y0.floor() as u32..(y1.ceil() as u32).min(h.height()) {
            for sx in x0.floor() as u32..(x1.ceil() as u32).min(h.width()) {
                sum += h.get(sx, sy);
                n += 1.0;
            }
        }
        sum / n
    })
}

fn height_texture_bytes(h: &HeightMap) -> (TextureFormat, Vec<u8>) {
    match h.samples() {
        HeightSamples::U8(v) => (TextureFormat::R8Unorm, v.clone()),
        HeightSamples::U16(v) => (TextureFormat::R16Unorm, bytemuck::cast_slice(v).to_vec()),
    }
}

/// Converts a tangent-space normal map to object space for `mesh` by rasterising its triangles
/// in UV space; texels no triangle covers get the mesh's first normal.
fn bake_object_space(mesh: &Mesh, w: u32, h: u32, tangent: &[[f32; 3]]) -> Vec<[f32; 3]> {
    let uncovered = mesh.normals.first().copied().unwrap_or(Vec3::Y).to_array();
    let mut out = vec![[f32::NAN; 3]; (w * h) as usize];
    let tan4 = |i: u32| {
        mesh.tangents
            .get(i as usize)
            .copied()
            .unwrap_or(Vec4::new(1.0, 0.0, 0.0, 1.0))
    };
    for t in mesh.triangles() {
        let uv = t.map(|i| mesh.uvs[i as usize]);
        let px = uv.map(|u| Vec2::new(u.x * w as f32, u.y * h as f32));
        let area = (px[1] - px[0]).perp_dot(px[2] - px[0]);
        if area.abs() < 1e-12 {
            continue;
        }
        let lo = px[0].min(px[1]).min(px[2]).floor();
        let hi = px[0].max(px[1]).max(px[2]).ceil();
        for y in lo.y as i64..hi.y as i64 {
            for x in lo.x as i64..hi.x as i64 {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let l = [
                    (px[1] - p).perp_dot(px[2] - p) / area,
                    (px[2] - p).perp_dot(px[0] - p) / area,
                    (px[0] - p).perp_dot(px[1] - p) / area,
                ];
                if l.iter().any(|&v| v < -1e-4) {
                    continue;
                }
                let mix = |f: &dyn Fn(u32) -> Vec3| f(t[0]) * l[0] + f(t[1]) * l[1] + f(t[2]) * l[2];
                let n = mix(&|i| mesh.normals[i as usize]).normalize_or(Vec3::Y);
                let tt = mix(&|i| tan4(i).truncate());
                let tt = (tt - n * n.dot(tt)).normalize_or(tangents::fallback_tangent(n));
                let b = n.cross(tt) * tan4(t[0]).w.signum();
                let (tx, ty) = (x.rem_euclid(w as i64) as u32, y.rem_euclid(h as i64) as u32);
                let ts = Vec3::from(tangent[(ty * w + tx) as usize]);
                out[(ty * w + tx) as usize] = (tt * ts.x + b * ts.y + n * ts.z).normalize_or(n).to_array();
            }
        }
    }
    for v in &mut out {
        if v[0].is_nan() {
            *v = uncovered;
        }
    }
    out
}

impl Renderer {
    /// Creates the long-lived state on `ctx`.
    pub fn new(ctx: &Arc<Context>) -> Result<Self> {
        let pipelines = Pipelines::new(ctx, crate::shaders::SHADERS)?;
        let white = [255u8; 4];
        let dummy = Image::texture(ctx, "tessera.dummy_texture", TextureFormat::Rgba8Unorm, 1, 1, &[&white])?;
        let mut samplers = HashMap::new();
        for (mode, name) in [
            (AddressMode::Repeat, "tessera.sampler.repeat"),
            (AddressMode::Clamp, "tessera.sampler.clamp"),
        ] {
            samplers.insert(
                (mode, true),
                Sampler::new(
                    ctx,
                    &SamplerDesc {
                        name,
                        address: mode,
                        anisotropy: true,
                    },
                )?,
            );
        }
        // Height maps are read by the domain stage, which has no derivatives: an anisotropic
        // sampler there filters with whatever neighbouring invocations share its SIMD group, so
        // the two patches on a shared edge displace it differently and cracks open. Plain
        // bilinear at level 0 is exact and identical for every invocation.
        for (mode, name) in [
            (AddressMode::Repeat, "tessera.sampler.height.repeat"),
            (AddressMode::Clamp, "tessera.sampler.height.clamp"),
        ] {
            samplers.insert(
                (mode, false),
                Sampler::new(
                    ctx,
                    &SamplerDesc {
                        name,
                        address: mode,
                        anisotropy: false,
                    },
                )?,
            );
        }
        Ok(Renderer {
            pipelines,
            dummy,
            samplers,
            ctx: ctx.clone(),
        })
    }

    pub fn context(&self) -> &Arc<Context> {
        &self.ctx
    }

    /// Labels of every pipeline this renderer has built so far.
    pub fn pipelines_built(&self) -> &[String] {
        self.pipelines.built()
    }

    /// Renders `scene`.
    pub fn render(&mut self, scene: &Scene, opts: &RenderOptions) -> Result<Frame> {
        let start = Instant::now();
        let ctx = self.ctx.clone();
        let caps = ctx.caps().clone();
        let width = opts.width.unwrap_or(scene.width);
        let height = opts.height.unwrap_or(scene.height);
        if width == 0 || height == 0 || width > caps.max_image_dimension_2d || height > caps.max_image_dimension_2d {
            return Err(Error::Input(format!(
                "--width/--height {width}x{height}: must be 1..={} on this device",
                caps.max_image_dimension_2d
            )));
        }
        let max_level = caps.max_tessellation_generation_level;
        let mut warnings: Vec<String> = Vec::new();
        let built_before = self.pipelines.built().len();

        let aspect = width as f32 / height as f32;
        let view_proj = scene.camera.projection(aspect) * scene.camera.view();
        let planes = tessera_pipelines::gpu::frustum_planes(view_proj);

        // ---- materials and meshes ------------------------------------------------------------
        let mut materials: Vec<MatDesc> = Vec::new();
        let mut material_index: HashMap<String, usize> = HashMap::new();
        for (name, m) in &scene.materials {
            material_index.insert(name.clone(), materials.len());
            materials.push(MatDesc::from_scene(m));
        }
        let mut meshes: Vec<Mesh> = Vec::new();
        let mut parts: Vec<Part> = Vec::new();
        let mut height_cache: HashMap<TexSrc, Arc<HeightMap>> = HashMap::new();
        for obj in &scene.objects {
            let wire_only = obj.wireframe == Wireframe::Only;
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
                    let m = build_mesh(spec, obj.tessellation.as_ref(), &materials[mi], &mut height_cache)?;
                    let n = m.indices.len() as u32;
                    (m, vec![(0, n, mi)])
                }
            };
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
                let r = tangents::generate(&mut mesh, obj.tangent_method);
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
                };
                let mut od = ObjectData::from_model(obj.transform);
                let (patch, expected) = match (&obj.tessellation, tess) {
                    (Some(t), Some(te)) => tessellation_data(t, te, m, max_level, &mut od, count, &mut warnings)?,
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
                    bounds,
                    world_per_uv,
                });
            }
            meshes.push(mesh);
        }

        // ---- what each material must provide, given the effects that use it -------------------
        let mut need_albedo = vec![false; materials.len()];
        let mut need_normal = vec![false; materials.len()];
        let mut need_height = vec![false; materials.len()];
        let mut texel_world: Vec<Option<f32>> = vec![None; materials.len()];
        for p in &parts {
            let e = &p.effects;
            need_albedo[p.material] |= e.albedo_texture;
            need_normal[p.material] |= e.normal_map != NormalMap::None;
            need_height[p.material] |= e.tessellation.is_some_and(|t| t.displace);
            if texel_world[p.material].is_none() {
                texel_world[p.material] = p.world_per_uv;
            }
        }

        let mut prepared = Prepared {
            ctx: ctx.clone(),
            buffers: Vec::new(),
            images: Vec::new(),
            pools: Vec::new(),
            queries: None,
            timestamps: None,
        };
        let mut texture_bytes = 0u64;
        // Views per material slot: albedo, normal, height.
        let mut views: Vec<[(vk::ImageView, vk::Sampler); 3]> = Vec::new();
        let dummy = (self.dummy.view(), self.samplers[&(AddressMode::Repeat, false)].raw());
        let mut albedo_cache: HashMap<TexSrc, usize> = HashMap::new();
        for (mi, m) in materials.iter().enumerate() {
            let sampler = self.samplers[&(m.address, true)].raw();
            let height_sampler = self.samplers[&(m.address, false)].raw();
            let mut slot = [dummy; 3];
            if need_albedo[mi] {
                let src = m.albedo.as_ref().expect("albedo effect implies a texture");
                let idx = match albedo_cache.get(src) {
                    Some(&i) => i,
                    None => {
                        let (img, bytes) = upload_albedo(&ctx, &m.key, src)?;
                        texture_bytes += bytes;
                        prepared.images.push(img);
                        albedo_cache.insert(src.clone(), prepared.images.len() - 1);
                        prepared.images.len() - 1
                    }
                };
                slot[0] = (prepared.images[idx].view(), sampler);
            }
            if need_normal[mi] {
                let (w, h, normals) = normal_vectors(m, texel_world[mi], &mut height_cache, &mut warnings)?;
                let normals = if m.normal_space == NormalMap::Object && matches!(m.normal, NormalDesc::Derive) {
                    // A derived map is tangent-space; bake it onto the first mesh using the material.
                    let part = parts.iter().find(|p| p.material == mi).expect("a part uses it");
                    bake_object_space(&meshes[part.mesh_index], w, h, &normals)
                } else {
                    normals
                };
                let (img, bytes) = upload_normal_map(&ctx, m, w, h, normals)?;
                texture_bytes += bytes;
                prepared.images.push(img);
                slot[1] = (prepared.images.last().expect("pushed").view(), sampler);
            }
            if need_height[mi] {
                let hm = cached_height(
                    &mut height_cache,
                    m.height.as_ref().expect("displacement implies a height map"),
                )?;
                let (fmt, bytes) = height_texture_bytes(&hm);
                texture_bytes += bytes.len() as u64;
                prepared.images.push(Image::texture(
                    &ctx,
                    &format!("{}.height", m.key),
                    fmt,
                    hm.width(),
                    hm.height(),
                    &[&bytes],
                )?);
                slot[2] = (prepared.images.last().expect("pushed").view(), height_sampler);
            }
            views.push(slot);
        }

        // ---- geometry, uniforms, descriptor sets --------------------------------------------
        let mut vertex_total = 0u64;
        let mut index_total = 0u64;
        let mut mesh_buffers = Vec::new();
        for (i, m) in meshes.iter().enumerate() {
            let vb = vertex_bytes(m);
            let ib: &[u8] = bytemuck::cast_slice(&m.indices);
            vertex_total += vb.len() as u64;
            index_total += ib.len() as u64;
            let v = Buffer::with_data(
                &ctx,
                &BufferDesc {
                    name: &format!("mesh{i}.vertices"),
                    size: vb.len() as u64,
                    usage: vk::BufferUsageFlags::VERTEX_BUFFER,
                    location: MemoryLocation::GpuOnly,
                },
                &vb,
            )?;
            let ix = Buffer::with_data(
                &ctx,
                &BufferDesc {
                    name: &format!("mesh{i}.indices"),
                    size: ib.len() as u64,
                    usage: vk::BufferUsageFlags::INDEX_BUFFER,
                    location: MemoryLocation::GpuOnly,
                },
                ib,
            )?;
            mesh_buffers.push((v.raw(), ix.raw()));
            prepared.buffers.push(v);
            prepared.buffers.push(ix);
        }
        let frame = FrameUniforms::new(
            view_proj,
            scene.camera.position,
            width,
            height,
            scene.camera.fov_y_deg.to_radians(),
            scene.camera.near,
            scene.ambient,
            &scene.lights,
            scene.wire_color,
        );
        let frame_buf = Buffer::with_data(
            &ctx,
            &BufferDesc {
                name: "frame.uniforms",
                size: 0,
                usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
                location: MemoryLocation::CpuToGpu,
            },
            bytemuck::bytes_of(&frame),
        )?;
        let objects: Vec<ObjectData> = parts.iter().map(|p| p.object_data).collect();
        let object_buf = Buffer::with_data(
            &ctx,
            &BufferDesc {
                name: "frame.objects",
                size: 0,
                usage: vk::BufferUsageFlags::STORAGE_BUFFER,
                location: MemoryLocation::CpuToGpu,
            },
            bytemuck::cast_slice(&objects),
        )?;
        let pool = DescriptorPool::new(
            &ctx,
            "frame.descriptor_pool",
            1 + materials.len() as u32,
            &[
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::UNIFORM_BUFFER,
                    descriptor_count: 1 + materials.len() as u32,
                },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::STORAGE_BUFFER,
                    descriptor_count: 1,
                },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                    descriptor_count: 3 * materials.len().max(1) as u32,
                },
            ],
        )?;
        let layouts = self.pipelines.layouts();
        let frame_set = pool.allocate("frame.set", layouts.frame)?;
        layouts.write_frame_set(frame_set, frame_buf.raw(), object_buf.raw());
        prepared.buffers.push(frame_buf);
        prepared.buffers.push(object_buf);
        let mut material_sets = Vec::new();
        for (mi, m) in materials.iter().enumerate() {
            let u = MaterialUniforms {
                diffuse: m.diffuse.extend(1.0).to_array(),
                specular: m.specular.extend(m.shininess).to_array(),
                ambient: m.ambient.extend(1.0).to_array(),
                emissive: m.emissive.extend(1.0).to_array(),
                params: [m.normal_scale, if m.normal_green_up { 1.0 } else { -1.0 }, 0.0, 0.0],
            };
            let b = Buffer::with_data(
                &ctx,
                &BufferDesc {
                    name: &format!("{}.uniforms", m.key),
                    size: 0,
                    usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
                    location: MemoryLocation::CpuToGpu,
                },
                bytemuck::bytes_of(&u),
            )?;
            let set = pool.allocate(&format!("{}.set", m.key), layouts.material)?;
            layouts.write_material_set(set, b.raw(), views[mi]);
            prepared.buffers.push(b);
            material_sets.push(set);
        }
        prepared.pools.push(pool);

        // ---- pipelines and draws (CPU culling of whole objects) -----------------------------
        let color_format = tessera_vk::conv::map_color_format(opts.format);
        let depth_format = vk::Format::D32_SFLOAT;
        let mut shaded: Vec<Draw> = Vec::new();
        let mut overlay: Vec<Draw> = Vec::new();
        let mut object_stats = Vec::new();
        let mut static_triangles = 0u64;
        let mut expected_total = Some(0u64);
        for (oi, p) in parts.iter().enumerate() {
            let culled = p
                .bounds
                .is_some_and(|(lo, hi)| tessera_pipelines::gpu::box_outside(&planes, lo, hi));
            let keys = p.effects.pipeline_keys(color_format, depth_format);
            let mut labels = Vec::new();
            if !culled {
                for key in &keys {
                    let pipeline = self.pipelines.get(key)?;
                    labels.push(key.label());
                    let (vb, ib) = mesh_buffers[p.mesh_index];
                    let d = Draw {
                        pipeline,
                        vertex_buffer: vb,
                        index_buffer: ib,
                        first_index: p.first_index,
                        index_count: p.index_count,
                        object_index: oi as u32,
                        material_set: material_sets[p.material],
                        patch: p.patch,
                    };
                    if key.pass == Pass::WireOverlay {
                        overlay.push(d);
                    } else {
                        shaded.push(d);
                    }
                }
                if p.patch.is_none() {
                    static_triangles += (p.index_count / 3) as u64;
                }
            }
            expected_total = match (expected_total, p.patch, p.expected_triangles) {
                (Some(t), None, _) => Some(t),
                (Some(t), Some(_), Some(e)) => Some(t + if culled { 0 } else { e }),
                _ => None,
            };
            object_stats.push(ObjectEffects {
                object: p.object,
                part: p.part,
                effects: p.effects.names(),
                pipelines: labels,
                culled_on_cpu: culled,
            });
        }
        // Draw in pipeline order so each pipeline is bound once.
        shaded.sort_by_key(|d| vk::Handle::as_raw(d.pipeline));
        shaded.extend(overlay);

        let layouts = self.pipelines.layouts();

        // ---- targets and frames --------------------------------------------------------------
        let color = Image::color_target(&ctx, "frame.color", width, height, opts.format)?;
        let depth = Image::depth_target(&ctx, "frame.depth", width, height)?;
        prepared.queries = PipelineStatisticsQuery::new(&ctx, "frame.pipeline_statistics", 1)?;
        prepared.timestamps = TimestampQueries::new(&ctx, "frame.timestamps", 2)?;
        let prepare_ms = start.elapsed().as_secs_f64() * 1e3;
        let frames = opts.frames.max(1);
        let mut gpu_ms = Vec::new();
        let mut stats = None;
        let mut counts = draw::DrawCounts::default();
        for f in 0..frames {
            let target = FrameTarget {
                color: &color,
                depth: &depth,
                width,
                height,
                clear: scene.background,
            };
            counts = ctx.submit_and_wait(&format!("frame{f}"), |cmd| {
                Ok(record_frame(
                    &ctx,
                    cmd,
                    &target,
                    &prepared,
                    layouts,
                    frame_set,
                    &shaded,
                    opts.max_evaluations_per_draw,
                ))
            })?;
            if let Some(t) = &prepared.timestamps {
                let ns = t.read_ns()?;
                gpu_ms.push((ns[1] - ns[0]) / 1e6);
            }
            if let Some(q) = &prepared.queries {
                stats = Some(q.read(0)?);
            }
        }
        let pixels = match opts.format {
            ColorFormat::Rgba8Srgb | ColorFormat::Rgba8Unorm => Pixels::Srgb8(color.read_rgba8(
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            )?),
            ColorFormat::Rgba16Float | ColorFormat::Rgba32Float => Pixels::Float(color.read_rgba32f(
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            )?),
        };
        let prepared_textures: Vec<String> = prepared.images.iter().map(|i| i.name().to_string()).collect();
        prepared.images.push(color);
        prepared.images.push(depth);
        drop(prepared);
        for w in &warnings {
            log::warn!("{w}");
        }
        Ok(Frame {
            pixels,
            stats: Stats {
                width,
                height,
                device: caps.device_name.clone(),
                driver: format!("{} {}", caps.driver_name, caps.driver_info),
                frames,
                gpu_ms,
                prepare_ms,
                pipeline_statistics: stats,
                objects: object_stats,
                pipelines_built: self.pipelines.built()[built_before..].to_vec(),
                draw_calls: counts.draw_calls,
                patches: counts.patches,
                expected_tessellated_triangles: expected_total,
                static_triangles,
                vertex_bytes: vertex_total,
                index_bytes: index_total,
                texture_bytes,
                textures: prepared_textures,
                warnings,
            },
        })
    }
}

/// The render targets of one frame.
struct FrameTarget<'a> {
    color: &'a Image,
    depth: &'a Image,
    width: u32,
    height: u32,
    clear: Vec3,
}

/// Records one frame: query resets, layout transitions, the timed and counted render pass with
/// every draw, and the closing timestamp.
#[allow(clippy::too_many_arguments)]
fn record_frame(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    t: &FrameTarget<'_>,
    prepared: &Prepared,
    layouts: &tessera_pipelines::Layouts,
    frame_set: vk::DescriptorSet,
    draws: &[Draw],
    max_evaluations_per_draw: u64,
) -> draw::DrawCounts {
    let d = ctx.device();
    if let Some(ts) = &prepared.timestamps {
        ts.reset(cmd);
    }
    if let Some(q) = &prepared.queries {
        q.reset(cmd);
    }
    tessera_vk::image_barrier(
        ctx,
        cmd,
        &[
            ImageBarrier {
                image: t.color.raw(),
                aspect: vk::ImageAspectFlags::COLOR,
                old_layout: vk::ImageLayout::UNDEFINED,
                new_layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                src_access: vk::AccessFlags2::NONE,
                dst_stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                dst_access: vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                mip_levels: 1,
            },
            ImageBarrier {
                image: t.depth.raw(),
                aspect: vk::ImageAspectFlags::DEPTH,
                old_layout: vk::ImageLayout::UNDEFINED,
                new_layout: vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                src_stage: vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                src_access: vk::AccessFlags2::NONE,
                dst_stage: vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                dst_access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE
                    | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ,
                mip_levels: 1,
            },
        ],
    );
    if let Some(ts) = &prepared.timestamps {
        ts.write(cmd, vk::PipelineStageFlags2::TOP_OF_PIPE, 0);
    }
    if let Some(q) = &prepared.queries {
        q.begin(cmd, 0);
    }
    let color_att = [vk::RenderingAttachmentInfo::default()
        .image_view(t.color.view())
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue {
            color: vk::ClearColorValue {
                float32: [t.clear.x, t.clear.y, t.clear.z, 1.0],
            },
        })];
    let depth_att = vk::RenderingAttachmentInfo::default()
        .image_view(t.depth.view())
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::DONT_CARE)
        .clear_value(vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue { depth: 1.0, stencil: 0 },
        });
    let area = vk::Rect2D {
        offset: vk::Offset2D { x: 0, y: 0 },
        extent: vk::Extent2D {
            width: t.width,
            height: t.height,
        },
    };
    let info = vk::RenderingInfo::default()
        .render_area(area)
        .layer_count(1)
        .color_attachments(&color_att)
        .depth_attachment(&depth_att);
    // SAFETY: attachments are in the layouts named above; cmd is recording.
    unsafe { d.cmd_begin_rendering(cmd, &info) };
    // SAFETY: the pipelines declare viewport and scissor as dynamic state.
    unsafe { d.cmd_set_viewport(cmd, 0, &[tessera_pipelines::viewport(t.width, t.height)]) };
    // SAFETY: as above.
    unsafe { d.cmd_set_scissor(cmd, 0, &[area]) };
    // SAFETY: the frame set matches set 0 of the shared layout.
    unsafe {
        d.cmd_bind_descriptor_sets(
            cmd,
            vk::PipelineBindPoint::GRAPHICS,
            layouts.pipeline,
            0,
            &[frame_set],
            &[],
        )
    };
    let counts = draw::record(ctx, cmd, layouts, draws, max_evaluations_per_draw);
    // SAFETY: matches cmd_begin_rendering above.
    unsafe { d.cmd_end_rendering(cmd) };
    if let Some(q) = &prepared.queries {
        q.end(cmd, 0);
    }
    if let Some(ts) = &prepared.timestamps {
        ts.write(cmd, vk::PipelineStageFlags2::BOTTOM_OF_PIPE, 1);
    }
    counts
}

/// Decodes an sRGB albedo, builds its linear-light mip chain and uploads it.
fn upload_albedo(ctx: &Arc<Context>, key: &str, src: &TexSrc) -> Result<(Image, u64)> {
    let img = decode_image(src)?.to_rgba8();
    let (w, h) = img.dimensions();
    let chain = mips::srgb_rgba8_chain(w, h, img.pixels().map(|p| p.0).collect());
    let levels: Vec<&[u8]> = chain.iter().map(|l| bytemuck::cast_slice(&l.texels)).collect();
    let bytes = levels.iter().map(|l| l.len() as u64).sum();
    let image = Image::texture(ctx, &format!("{key}.albedo"), TextureFormat::Rgba8Srgb, w, h, &levels)?;
    Ok((image, bytes))
}

/// A material's tangent-space normals: derived from its height map, or decoded from its file.
fn normal_vectors(
    m: &MatDesc,
    world_per_uv: Option<f32>,
    heights: &mut HashMap<TexSrc, Arc<HeightMap>>,
    warnings: &mut Vec<String>,
) -> Result<(u32, u32, Vec<[f32; 3]>)> {
    match &m.normal {
        NormalDesc::Derive => {
            let hm = cached_height(
                heights,
                m.height.as_ref().expect("validated: derive needs a height map"),
            )?;
            let hm = match m.normal_map_size {
                Some(s) => Arc::new(resample(&hm, s)),
                None => hm,
            };
            let strength = match m.strength {
                Strength::Value(v) => [v, v],
                Strength::Auto => match world_per_uv {
                    // A texel spans world_per_uv / size metres along each axis.
                    Some(wpu) if wpu > 0.0 => [hm.width(), hm.height()].map(|n| m.height_scale * n as f32 / wpu),
                    _ => {
                        warnings.push(format!(
                            "{}: normal_strength \"auto\" needs UV area; using height_scale alone",
                            m.key
                        ));
                        [m.height_scale; 2]
                    }
                },
            };
            let opts = NormalOptions {
                kernel: m.kernel,
                strength: strength.map(f32::abs),
                edge: if m.address == AddressMode::Repeat {
                    Edge::Wrap
                } else {
                    Edge::Clamp
                },
                y_down: false,
            };
            let mut n = tessera_normalmap::normal_map_f32(&hm, &opts)?;
            if strength[0] < 0.0 {
                // A negative relief carves instead of raising.
                n.iter_mut().for_each(|v| {
                    v[0] = -v[0];
                    v[1] = -v[1];
                });
            }
            Ok((hm.width(), hm.height(), n))
        }
        NormalDesc::Map(src) => {
            let img = decode_image(src)?.to_rgb32f();
            let (w, h) = img.dimensions();
            Ok((w, h, img.pixels().map(|p| p.0.map(|c| c * 2.0 - 1.0)).collect()))
        }
        NormalDesc::None => unreachable!("only materials with a normal map get here"),
    }
}

/// Builds the renormalised mip chain of `normals` and uploads it as 8- or 16-bit UNORM.
fn upload_normal_map(ctx: &Arc<Context>, m: &MatDesc, w: u32, h: u32, normals: Vec<[f32; 3]>) -> Result<(Image, u64)> {
    let chain = mips::normal_chain(w, h, normals);
    let name = format!("{}.normal", m.key);
    if m.normal_bits == 16 {
        let levels = mips::encode_chain_rgba16(&chain);
        let bytes: Vec<&[u8]> = levels.iter().map(|l| bytemuck::cast_slice::<u16, u8>(l)).collect();
        let total = bytes.iter().map(|b| b.len() as u64).sum();
        Ok((
            Image::texture(ctx, &name, TextureFormat::Rgba16Unorm, w, h, &bytes)?,
            total,
        ))
    } else {
        let levels = mips::encode_chain_rgba8(&chain);
        let bytes: Vec<&[u8]> = levels.iter().map(|l| &l[..]).collect();
        let total = bytes.iter().map(|b| b.len() as u64).sum();
        Ok((
            Image::texture(ctx, &name, TextureFormat::Rgba8Unorm, w, h, &bytes)?,
            total,
        ))
    }
}

fn cached_height(cache: &mut HashMap<TexSrc, Arc<HeightMap>>, src: &TexSrc) -> Result<Arc<HeightMap>> {
    if let Some(h) = cache.get(src) {
        return Ok(h.clone());
    }
    let h = Arc::new(load_height(src)?);
    cache.insert(src.clone(), h.clone());
    Ok(h)
}

fn build_mesh(
    spec: &MeshSpec,
    tess: Option<&TessellationSpec>,
    m: &MatDesc,
    heights: &mut HashMap<TexSrc, Arc<HeightMap>>,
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
        MeshSpec::Cube { size } => generate::cube(*size),
        MeshSpec::Sphere {
            radius,
            segments,
            rings,
        } => generate::uv_sphere(*radius, *segments, *rings),
        MeshSpec::Torus {
            radius,
            minor_radius,
            segments,
            rings,
        } => generate::torus(*radius, *minor_radius, *segments, *rings),
        MeshSpec::Cylinder {
            radius,
            length,
            segments,
        } => generate::cylinder(*radius, *length, *segments),
        MeshSpec::Gltf { .. } => unreachable!("handled by the caller"),
    };
    if tess.is_some() && mesh.topology == Topology::Triangles {
        mesh.topology = Topology::TrianglePatches;
    }
    Ok(mesh)
}

/// Fills the tessellation fields of `od`; returns the draw's patch info and, for fixed levels,
/// the triangles the CPU mirror predicts.
fn tessellation_data(
    t: &TessellationSpec,
    te: Tessellation,
    m: &MatDesc,
    max_level: u32,
    od: &mut ObjectData,
    index_count: u32,
    warnings: &mut Vec<String>,
) -> Result<(Option<PatchDraw>, Option<u64>)> {
    let mut check = |key: String, v: f64| -> Result<f32> {
        let (v, w) = levels::sanitize_level(&key, v, max_level)?;
        if let Some(w) = w {
            warnings.push(w);
        }
        Ok(v)
    };
    let cps = te.domain.control_points();
    let patches = (index_count / cps) as u64;
    let (max_rounded, expected) = match te.mode {
        LevelMode::Fixed => {
            let outer: Vec<f32> = t
                .outer
                .iter()
                .enumerate()
                .map(|(i, &v)| check(format!("{}.outer[{i}]", t.key), v))
                .collect::<Result<_>>()?;
            let inner: Vec<f32> = t
                .inner
                .iter()
                .enumerate()
                .map(|(i, &v)| check(format!("{}.inner[{i}]", t.key), v))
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
            (
                levels::max_rounded_level(all, te.spacing, max_level),
                Some(per_patch * patches),
            )
        }
        LevelMode::Adaptive => {
            let lo = check(format!("{}.min_level", t.key), t.min_level)?;
            let hi = check(format!("{}.max_level", t.key), t.max_level)?;
            od.inner[2] = t.target_px;
            od.inner[3] = hi;
            od.displacement[3] = lo;
            (levels::max_rounded_level(hi, te.spacing, max_level), None)
        }
    };
    if te.displace {
        let s = m.height_scale;
        od.displacement[0] = s;
        od.displacement[1] = m.midlevel;
        od.displacement[2] = s.abs() * m.midlevel.abs().max((1.0 - m.midlevel).abs());
    }
    Ok((
        Some(PatchDraw {
            control_points: cps,
            max_rounded_level: max_rounded,
        }),
        expected,
    ))
}

fn world_bounds(m: Mat4, lo: Vec3, hi: Vec3, pad: f32) -> (Vec3, Vec3) {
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

/// Every pixel of a float render is finite.
pub fn all_finite(img: &image::Rgba32FImage) -> bool {
    img.pixels().all(|p| p.0.iter().all(|c| c.is_finite()))
}
