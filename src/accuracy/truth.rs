//! The ground truth of `tessera bench accuracy`: a CPU ray tracer of the surfaces a scene
//! describes (grids, displaced exactly by their height maps), shaded by the same formulas as
//! `shade.frag` with every texture read at full resolution, supersampled by stratified rays.
//!
//! What it computes is the lecture's "real geometry" image: each pixel the mean of `n × n`
//! jittered rays, each hitting the exact bilinear height field, shaded with that surface's own
//! normal (its gradient), its UVs' albedo (bilinear, mip 0) and the scene's lights, ambient,
//! exposure and tone map, then averaged in linear light as an MSAA resolve averages. It shares
//! the shading model with the GPU (local lighting, no cast shadows), so what separates the two
//! is geometry, normals and filtering: what the accuracy knobs trade.

use std::path::Path;

use glam::{Mat3, Mat4, Vec2, Vec3};
use rayon::prelude::*;
use tessera_normalmap::HeightMap;
use tessera_pipelines::gpu::{Light, LightKind, ToneMap};

use super::field::{HeightField, Tracer};
use super::mesh::MeshTracer;
use crate::scene::{MeshSpec, Scene, Shading};

/// The reference's size and rays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TruthDesc {
    pub width: u32,
    pub height: u32,
    /// Rays per pixel side: `n × n` strata, one jittered ray in each.
    pub rays_per_side: u32,
    /// Picks the jitter: two seeds give two independent images of the same scene.
    pub seed: u32,
}

#[derive(Debug, thiserror::Error)]
pub enum TruthError {
    /// What the tracer does not model, named.
    #[error("{0}")]
    Unsupported(String),
    #[error(transparent)]
    NormalMap(#[from] tessera_normalmap::Error),
    #[error(transparent)]
    Mesh(#[from] tessera_mesh::Error),
    #[error("{path}: {why}")]
    Texture { path: String, why: String },
}

/// An object as the tracer sees it: its surface and how it is shaded.
struct Surface {
    shape: Shape,
    model: Mat4,
    /// `model⁻¹`, for rays into a mesh's own space.
    to_object: Mat4,
    normal_matrix: Mat3,
    look: Look,
}

/// A grid displaced by its height map (flat: a 1 × 1 map at scale 0), or a triangle mesh.
enum Shape {
    Field {
        map: HeightMap,
        size: Vec2,
        uv_repeat: Vec2,
        scale: f32,
        midlevel: f32,
    },
    Mesh(MeshTracer),
}

/// A shape ready for rays.
enum Hitter<'a> {
    Field(Tracer<'a>),
    Mesh(&'a MeshTracer),
}

/// A material's shading inputs, as `MaterialBlock` carries them.
struct Look {
    albedo: Option<Texture>,
    diffuse: Vec3,
    ambient: Vec3,
    specular: Vec3,
    shininess: f32,
    emissive: Vec3,
    pbr: Option<(f32, f32)>,
}

/// An sRGB texture decoded to linear light, sampled bilinearly at full resolution.
struct Texture {
    w: usize,
    h: usize,
    texels: Vec<Vec3>,
    wrap: bool,
}

impl Texture {
    fn load(path: &Path, wrap: bool) -> Result<Texture, TruthError> {
        let img = image::open(path)
            .map_err(|e| TruthError::Texture {
                path: path.display().to_string(),
                why: e.to_string(),
            })?
            .to_rgb8();
        let lut: Vec<f32> = (0..=255u8).map(super::srgb_to_linear).collect();
        Ok(Texture {
            w: img.width() as usize,
            h: img.height() as usize,
            texels: img
                .pixels()
                .map(|p| Vec3::new(lut[p.0[0] as usize], lut[p.0[1] as usize], lut[p.0[2] as usize]))
                .collect(),
            wrap,
        })
    }

    fn sample(&self, uv: Vec2) -> Vec3 {
        let x = uv.x * self.w as f32 - 0.5;
        let y = uv.y * self.h as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let idx = |i: i64, n: usize| -> usize {
            if self.wrap {
                i.rem_euclid(n as i64) as usize
            } else {
                i.clamp(0, n as i64 - 1) as usize
            }
        };
        let t = |dx: i64, dy: i64| self.texels[idx(y0 as i64 + dy, self.h) * self.w + idx(x0 as i64 + dx, self.w)];
        let top = t(0, 0).lerp(t(1, 0), fx);
        top.lerp(t(0, 1).lerp(t(1, 1), fx), fy)
    }
}

/// The surfaces of `scene`, or what stops it being traced.
fn surfaces(scene: &Scene) -> Result<Vec<Surface>, TruthError> {
    if scene.environment.is_some() {
        return Err(TruthError::Unsupported(
            "the scene has an environment map, which the reference does not trace".into(),
        ));
    }
    let mut out = Vec::new();
    for (i, o) in scene.objects.iter().enumerate() {
        let m = o.material.as_ref().and_then(|n| scene.materials.get(n));
        let shape = shape(i, &o.mesh, m)?;
        let displaced = matches!(&shape, Shape::Field { scale, .. } if *scale != 0.0);
        if let Some(m) = m.filter(|_| !displaced) {
            if m.normal != crate::scene::NormalSource::None {
                return Err(TruthError::Unsupported(format!(
                    "object {}: material {:?} is normal-mapped but not displaced, so it describes no surface to trace",
                    i + 1,
                    m.name
                )));
            }
        }
        let model = o.transform.as_mat4();
        let look = match m {
            Some(m) => Look {
                albedo: match &m.albedo {
                    Some(p) => Some(Texture::load(p, m.address == tessera_vk::AddressMode::Repeat)?),
                    None => None,
                },
                diffuse: m.diffuse,
                ambient: m.ambient,
                specular: m.specular,
                shininess: m.shininess,
                emissive: m.emissive,
                pbr: (o.shading == Some(Shading::Pbr)).then_some((m.metallic, m.roughness)),
            },
            None => Look {
                albedo: None,
                diffuse: Vec3::splat(0.8),
                ambient: Vec3::splat(0.8),
                specular: Vec3::ZERO,
                shininess: 1.0,
                emissive: Vec3::ZERO,
                pbr: None,
            },
        };
        out.push(Surface {
            shape,
            model,
            to_object: model.inverse(),
            normal_matrix: Mat3::from_mat4(model).inverse().transpose(),
            look,
        });
    }
    Ok(out)
}

/// Object `i`'s shape: a grid (displaced where its material displaces, parallax-maps or the
/// mesh is a heightfield), a generated or glTF mesh (undisplaced), or what stops it.
fn shape(i: usize, mesh: &MeshSpec, m: Option<&crate::scene::Material>) -> Result<Shape, TruthError> {
    let height = m.and_then(|m| m.height.as_ref());
    let displaces = m.is_some_and(|m| m.displace || m.parallax.is_some());
    let generated = match mesh {
        MeshSpec::Grid { size, uv_repeat, .. } | MeshSpec::Heightfield { size, uv_repeat, .. } => {
            let heightfield = matches!(mesh, MeshSpec::Heightfield { .. });
            return Ok(match (height, m) {
                (Some(path), Some(m)) if displaces || heightfield => Shape::Field {
                    map: HeightMap::load(path, tessera_normalmap::Channel::Luma, false, Default::default())?,
                    size: *size,
                    uv_repeat: *uv_repeat,
                    scale: m.height_scale,
                    midlevel: m.midlevel,
                },
                _ => Shape::Field {
                    map: HeightMap::from_fn(1, 1, |_, _| 0.0),
                    size: *size,
                    uv_repeat: *uv_repeat,
                    scale: 0.0,
                    midlevel: 0.0,
                },
            });
        }
        _ if displaces => {
            return Err(TruthError::Unsupported(format!(
                "object {}: a displaced {} mesh; the reference displaces grids only",
                i + 1,
                mesh_kind(mesh)
            )))
        }
        MeshSpec::Gltf { path } => {
            if m.is_none() {
                return Err(TruthError::Unsupported(format!(
                    "object {}: a glTF model with its own materials; the reference shades scene materials",
                    i + 1
                )));
            }
            tessera_mesh::gltf::load(path, Default::default())?.mesh
        }
        solid => solid.generated_solid().expect("every other mesh is a procedural solid"),
    };
    Ok(Shape::Mesh(MeshTracer::new(&generated)))
}

fn mesh_kind(m: &MeshSpec) -> &'static str {
    match m {
        MeshSpec::Grid { .. } => "grid",
        MeshSpec::Heightfield { .. } => "heightfield",
        MeshSpec::Cube { .. } => "cube",
        MeshSpec::Sphere { .. } => "sphere",
        MeshSpec::Torus { .. } => "torus",
        MeshSpec::Cylinder { .. } => "cylinder",
        MeshSpec::Gltf { .. } => "glTF",
    }
}

/// What the tracer sees in `scene`, in a few words ("the height field", "the mesh").
pub fn describe(scene: &Scene) -> &'static str {
    let mesh = scene
        .objects
        .iter()
        .any(|o| !matches!(o.mesh, MeshSpec::Grid { .. } | MeshSpec::Heightfield { .. }));
    if mesh {
        "the mesh itself, its vertex normals interpolated"
    } else {
        "the displaced height field, bilinear in its texels, its own normals"
    }
}

/// Whether the tracer can render `scene`, and if not, why.
pub fn supported(scene: &Scene) -> Result<(), TruthError> {
    surfaces(scene).map(|_| ())
}

/// Renders the reference image of `scene`, calling `row_done` once per finished row (from
/// any thread).
pub fn render(scene: &Scene, desc: &TruthDesc, row_done: &(dyn Fn() + Sync)) -> Result<image::RgbaImage, TruthError> {
    let surfaces = surfaces(scene)?;
    let fields: Vec<Option<HeightField>> = surfaces
        .iter()
        .map(|s| match &s.shape {
            Shape::Field {
                map,
                size,
                uv_repeat,
                scale,
                midlevel,
            } => Some(HeightField {
                map,
                size: *size,
                uv_repeat: *uv_repeat,
                scale: *scale,
                midlevel: *midlevel,
                model: s.model,
            }),
            Shape::Mesh(_) => None,
        })
        .collect();
    let tracers: Vec<Hitter> = fields
        .iter()
        .zip(&surfaces)
        .map(|(f, s)| match (f, &s.shape) {
            (Some(f), _) => Hitter::Field(Tracer::new(f)),
            (None, Shape::Mesh(m)) => Hitter::Mesh(m),
            (None, Shape::Field { .. }) => unreachable!("every field has its HeightField"),
        })
        .collect();
    let (w, h) = (desc.width.max(1), desc.height.max(1));
    let params = crate::FrameParams::from_scene(scene, w, h);
    let inv = (params.proj * scene.camera.view()).inverse();
    let eye = scene.camera.position.as_vec3();
    let n = desc.rays_per_side.max(1);
    let rows: Vec<Vec<[u8; 4]>> = (0..h)
        .into_par_iter()
        .map(|py| {
            let row = (0..w)
                .map(|px| {
                    let mut sum = Vec3::ZERO;
                    for s in 0..n * n {
                        let (jx, jy) = jitter(px, py, s, desc.seed);
                        let x = (px as f32 + ((s % n) as f32 + jx) / n as f32) / w as f32 * 2.0 - 1.0;
                        let y = 1.0 - (py as f32 + ((s / n) as f32 + jy) / n as f32) / h as f32 * 2.0;
                        let near = inv.project_point3(Vec3::new(x, y, 0.0));
                        let dir = (inv.project_point3(Vec3::new(x, y, 1.0)) - near).normalize();
                        sum += radiance(scene, &surfaces, &tracers, eye, near, dir);
                    }
                    let c = sum / (n * n) as f32;
                    [
                        super::linear_to_srgb(c.x),
                        super::linear_to_srgb(c.y),
                        super::linear_to_srgb(c.z),
                        255,
                    ]
                })
                .collect();
            row_done();
            row
        })
        .collect();
    let mut img = image::RgbaImage::new(w, h);
    for (y, row) in rows.iter().enumerate() {
        for (x, p) in row.iter().enumerate() {
            img.put_pixel(x as u32, y as u32, image::Rgba(*p));
        }
    }
    Ok(img)
}

/// A stratum's jitter in [0, 1)², the same for every run (a hash of pixel and sample).
fn jitter(px: u32, py: u32, s: u32, seed: u32) -> (f32, f32) {
    let k = ((px as u64) << 40) ^ ((py as u64) << 16) ^ s as u64;
    let a = xxhash_rust::xxh3::xxh3_64_with_seed(&k.to_le_bytes(), seed as u64);
    (
        (a >> 40) as f32 / (1u64 << 24) as f32,
        ((a >> 8) & 0xff_ffff) as f32 / (1u64 << 24) as f32,
    )
}

/// What one ray sees: the nearest surface, shaded and tone-mapped, or the background.
fn radiance(scene: &Scene, surfaces: &[Surface], tracers: &[Hitter], eye: Vec3, o: Vec3, d: Vec3) -> Vec3 {
    let nearest = tracers
        .iter()
        .enumerate()
        .filter_map(|(i, t)| {
            let h = match t {
                Hitter::Field(f) => f.raycast(o, d),
                Hitter::Mesh(m) => {
                    // Object space, with t kept: the direction is mapped, not renormalised.
                    let inv = &surfaces[i].to_object;
                    m.raycast(inv.transform_point3(o), inv.transform_vector3(d))
                }
            };
            h.map(|h| (i, h))
        })
        .min_by(|a, b| a.1.t.total_cmp(&b.1.t));
    let Some((i, hit)) = nearest else {
        return scene.background;
    };
    let s = &surfaces[i];
    let p = s.model.transform_point3(hit.position);
    let n = (s.normal_matrix * hit.normal).normalize_or(Vec3::Y);
    let v = (eye - p).normalize_or(n);
    let albedo = s.look.albedo.as_ref().map_or(Vec3::ONE, |t| t.sample(hit.uv));
    let c = shade(scene, &s.look, albedo, p, n, v);
    tone(scene.tone_map, c * scene.exposure)
}

/// `shade.frag`'s sum for a material without maps beyond its albedo: ambient and emission, then
/// each light's Phong term (or the glTF BRDF for `shading = "pbr"`) times its falloff.
fn shade(scene: &Scene, look: &Look, albedo: Vec3, p: Vec3, n: Vec3, v: Vec3) -> Vec3 {
    let md = look.diffuse * albedo;
    let ambient = match scene.ambient_ground {
        Some(ground) => crate::brdf::hemisphere(n.y, 1.0, scene.ambient, ground),
        None => scene.ambient,
    };
    let mut color = match look.pbr {
        Some((m, r)) => crate::brdf::environment(n, v, md, m.clamp(0.0, 1.0), r.clamp(0.03, 1.0), ambient),
        None => ambient * look.ambient * albedo,
    } + look.emissive;
    for light in scene.lights.iter().take(tessera_pipelines::gpu::MAX_LIGHTS) {
        let to = to_light(light, p);
        let falloff = falloff(light, to);
        let l = to.normalize_or_zero();
        let sd = light.diffuse * light.intensity;
        color += match look.pbr {
            Some((m, r)) => crate::brdf::light(n, l, v, md, m.clamp(0.0, 1.0), r.clamp(0.03, 1.0), falloff * sd),
            None => {
                falloff
                    * phong(
                        n,
                        l,
                        v,
                        md,
                        look.specular,
                        look.shininess,
                        sd,
                        light.specular * light.intensity,
                    )
            }
        };
    }
    color
}

/// `phong` in `shade.frag`.
#[allow(clippy::too_many_arguments)]
pub fn phong(n: Vec3, l: Vec3, v: Vec3, md: Vec3, ms: Vec3, sh: f32, sd: Vec3, ss: Vec3) -> Vec3 {
    let ndl = n.dot(l);
    let mut c = ndl.max(0.0) * sd * md;
    if ndl > 0.0 {
        let r = 2.0 * ndl * n - l;
        c += r.dot(v).max(0.0).powf(sh) * ss * ms;
    }
    c
}

/// `to_light` in `common.glsl`.
fn to_light(l: &Light, p: Vec3) -> Vec3 {
    match l.kind {
        LightKind::Directional => -l.direction.normalize_or(Vec3::NEG_Y),
        _ => l.position - p,
    }
}

/// `light_falloff` in `common.glsl`: inverse square, the range window, the spot's cone.
fn falloff(l: &Light, d: Vec3) -> f32 {
    if l.kind == LightKind::Directional {
        return 1.0;
    }
    let d2 = d.length_squared().max(1e-8);
    let mut a = 1.0 / d2;
    if let Some(range) = l.range.filter(|&r| r > 0.0) {
        let q = d2 / (range * range);
        let w = (1.0 - q * q).clamp(0.0, 1.0);
        a *= w * w;
    }
    if let LightKind::Spot { inner, outer } = l.kind {
        let (ci, co) = (inner.cos(), outer.cos());
        let scale = 1.0 / (ci - co).max(0.001);
        let cd = (-d).normalize_or_zero().dot(l.direction.normalize_or(Vec3::NEG_Y));
        let ang = ((cd - co) * scale).clamp(0.0, 1.0);
        a *= ang * ang;
    }
    a
}

/// `tone_map` in `shade.frag` (after the exposure), then the attachment's clamp to [0, 1].
pub fn tone(map: ToneMap, c: Vec3) -> Vec3 {
    let c = match map {
        ToneMap::None => c,
        ToneMap::Aces => {
            let c = c.max(Vec3::ZERO);
            (c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14)
        }
        ToneMap::KhronosNeutral => khronos_neutral(c.max(Vec3::ZERO)),
    };
    c.clamp(Vec3::ZERO, Vec3::ONE)
}

fn khronos_neutral(mut c: Vec3) -> Vec3 {
    const START: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    let x = c.min_element();
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    c -= Vec3::splat(offset);
    let peak = c.max_element();
    if peak < START {
        return c;
    }
    let d = 1.0 - START;
    let new_peak = 1.0 - d * d / (peak + d - START);
    c *= new_peak / peak;
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c.lerp(Vec3::splat(new_peak), g)
}

/// A key for the reference of `scene` at `desc`: every input the image depends on, with the
/// bytes of its height maps and textures rather than their paths.
pub fn content_key(scene: &Scene, desc: &TruthDesc) -> std::io::Result<u64> {
    use std::fmt::Write;
    let mut text = format!(
        "truth v1 {desc:?} {:?} {:?} {:?} {:?} {:?} {} {:?}",
        scene.background,
        scene.ambient,
        scene.ambient_ground,
        scene.tone_map,
        scene.lights,
        scene.exposure,
        scene.camera,
    );
    let mut files = Vec::new();
    for o in &scene.objects {
        let _ = write!(text, " | {:?} {:?} {:?}", o.mesh, o.transform, o.shading);
        if let Some(m) = o.material.as_ref().and_then(|n| scene.materials.get(n)) {
            let _ = write!(
                text,
                " {:?} {:?} {:?} {} {:?} {} {} {} {} {:?} {} {} {:?}",
                m.diffuse,
                m.ambient,
                m.specular,
                m.shininess,
                m.emissive,
                m.height_scale,
                m.midlevel,
                m.displace,
                m.parallax.is_some(),
                m.normal,
                m.metallic,
                m.roughness,
                m.address,
            );
            files.extend(m.albedo.iter().chain(m.height.iter()).cloned());
        }
    }
    let mut h = xxhash_rust::xxh3::Xxh3::new();
    h.update(text.as_bytes());
    for f in files {
        h.update(&std::fs::read(&f)?);
    }
    Ok(h.digest())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_maps_match_their_curves() {
        assert_eq!(tone(ToneMap::None, Vec3::new(2.0, -1.0, 0.5)), Vec3::new(1.0, 0.0, 0.5));
        // ACES (Narkowicz) at 1: 2.54 / 3.16.
        let a = tone(ToneMap::Aces, Vec3::ONE).x;
        assert!((a - 2.54 / 3.16).abs() < 1e-6, "{a}");
        // Neutral is linear (less the toe's 0.04) below 0.76.
        let n = tone(ToneMap::KhronosNeutral, Vec3::new(0.5, 0.3, 0.2)).x;
        assert!((n - 0.46).abs() < 1e-6, "{n}");
    }

    #[test]
    fn phong_has_no_highlight_from_behind() {
        let n = Vec3::Y;
        let v = Vec3::new(0.0, 1.0, 1.0).normalize();
        let c = phong(n, -Vec3::Y, v, Vec3::ONE, Vec3::ONE, 20.0, Vec3::ONE, Vec3::ONE);
        assert_eq!(c, Vec3::ZERO);
        // Light along the mirror direction of v: diffuse n·l plus a full highlight.
        let l = Vec3::new(0.0, 1.0, -1.0).normalize();
        let c = phong(n, l, v, Vec3::ONE, Vec3::ONE, 20.0, Vec3::ONE, Vec3::ONE);
        assert!((c.x - (l.y + 1.0)).abs() < 1e-5, "{c}");
    }

    fn builtin(name: &str) -> Scene {
        Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes").join(name)).unwrap()
    }

    fn at(scene: &Scene, w: u32, h: u32, n: u32, seed: u32) -> image::RgbaImage {
        let d = TruthDesc {
            width: w,
            height: h,
            rays_per_side: n,
            seed,
        };
        render(scene, &d, &|| {}).unwrap()
    }

    #[test]
    fn the_reference_converges_as_rays_are_added() {
        // The terrain toward its horizon, the noisiest of the sweeps' surfaces (grazing rays
        // over walls of stone), at 4, 16 and 64 rays a pixel against 256 (which has its own
        // noise, about half of 64's). Measured here: 0.0184, 0.0096 and 0.0060; each 4× the
        // rays takes at least a third off (1/√4 would halve it, less the 256-ray image's own).
        let s = builtin("terrain.toml");
        let (w, h) = (160, 90);
        let truth = at(&s, w, h, 16, 9);
        let e: Vec<f64> = [2, 4, 8]
            .iter()
            .map(|&n| super::super::flip_mean(&truth, &at(&s, w, h, n, n)))
            .collect();
        eprintln!(
            "FLIP against 256 rays: 4 rays {:.4}, 16 rays {:.4}, 64 rays {:.4}",
            e[0], e[1], e[2]
        );
        assert!(e[1] < 0.67 * e[0] && e[2] < 0.67 * e[1], "{e:?}");
        assert!(e[2] <= 0.007, "{e:?}");
    }
}
