//! glTF 2.0 import: `.gltf` with external or data-URI buffers, and `.glb`.
//!
//! * Every mesh instance in the default scene is flattened into one [`Mesh`] with its node's
//!   world transform applied; each primitive becomes a [`Submesh`] with its material slot.
//! * POSITION, NORMAL, TEXCOORD_0, TANGENT and COLOR_0 are read, and TEXCOORD_1 where a
//!   material's texture reads it. UVs stay as the file gives them: `KHR_texture_transform` is
//!   applied per texture slot on the GPU. A primitive without NORMAL gets flat
//!   normals and its TANGENT is ignored (glTF spec). Missing tangents are generated with
//!   MikkTSpace when the primitive's material has a normal texture (as glTF asks); otherwise
//!   they are only filled with cheap fallback frames, and only if another primitive has real ones.
//! * Triangle strips and fans are converted to lists; points and lines are skipped with a warning.
//! * Images are returned undecoded ([`ImageSource`]) so that only the ones a render needs are
//!   decoded.
//! * Before any accessor is read, its byte range is checked against its buffer view and the view
//!   against its buffer, so a truncated or lying file is an error, never a panic.

use std::path::{Path, PathBuf};

use base64::Engine as _;
use glam::{Mat4, Vec2, Vec3, Vec4};

use crate::error::{Error, Result};
use crate::gltf_accessor;
use crate::gltf_deform::{self, Attrs, Deform};
use crate::gltf_walk::{read_attr, uv_sets, walk, Instance, Walk, Warnings};
use crate::tangents::{self, Method};
use crate::{Mesh, Submesh, Topology};

/// Size limits for imported files.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    pub max_file_bytes: u64,
    pub max_vertices: u64,
    pub max_indices: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_file_bytes: 512 << 20,
            max_vertices: 16 << 20,
            max_indices: 64 << 20,
        }
    }
}

/// Where an image's encoded bytes are.
#[derive(Debug, Clone, PartialEq)]
pub enum ImageSource {
    File(PathBuf),
    Bytes { data: Vec<u8>, mime: Option<String> },
}

pub use crate::gltf_material::{AlphaMode, Displacement, Material, TexFilter, TextureRef, UvTransform, Wrap};

/// An imported file.
#[derive(Debug, Clone)]
pub struct Scene {
    pub mesh: Mesh,
    pub materials: Vec<Material>,
    pub images: Vec<ImageSource>,
    /// Whether every primitive supplied its own TANGENT (so `mesh.tangents` are the file's).
    pub tangents_supplied: bool,
    /// Tangent generation reports for primitives that needed it.
    pub generated: Vec<tangents::Report>,
    /// What the file asks for that Tessera ignores, one line per feature with its count.
    pub warnings: Vec<String>,
}

/// The largest position coordinate accepted (metres); beyond it transforms overflow f32.
pub const MAX_COORDINATE: f32 = 1e12;

/// Required extensions Tessera honours.
pub const SUPPORTED_REQUIRED: &[&str] = &[
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "KHR_materials_emissive_strength",
    "EXT_mesh_gpu_instancing",
];

/// Extensions Tessera reads when a file uses them (the required ones, lights, and the draft
/// displacement extension).
pub const UNDERSTOOD: &[&str] = &[
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "KHR_materials_emissive_strength",
    "EXT_mesh_gpu_instancing",
    "KHR_lights_punctual",
    "KHR_materials_displacement",
];

pub(crate) struct Ctx<'a> {
    path: &'a Path,
    pub(crate) buffers: &'a [gltf::buffer::Data],
}

impl Ctx<'_> {
    pub(crate) fn prim_err(&self, where_: &str, msg: impl Into<String>) -> Error {
        Error::Primitive {
            path: self.path.to_path_buf(),
            where_: where_.into(),
            msg: msg.into(),
        }
    }

    /// Checks that an accessor's bytes lie inside its view and its view inside its buffer.
    pub(crate) fn check_accessor(&self, where_: &str, name: &str, a: &gltf::Accessor<'_>) -> Result<()> {
        let check_view = |view: &gltf::buffer::View<'_>, need: usize| -> Result<()> {
            let buf = view.buffer();
            let data_len = self.buffers.get(buf.index()).map(|d| d.len()).unwrap_or(0);
            let end = view.offset().checked_add(view.length());
            if end.is_none_or(|e| e > data_len.min(buf.length())) {
                return Err(self.prim_err(
                    where_,
                    format!(
                        "{name}: buffer view {} (bytes {}..{}) lies outside buffer {} of {} bytes",
                        view.index(),
                        view.offset(),
                        view.offset() + view.length(),
                        buf.index(),
                        data_len
                    ),
                ));
            }
            if need > view.length() {
                return Err(self.prim_err(
                    where_,
                    format!(
                        "{name}: accessor {} needs {need} bytes but buffer view {} has {}",
                        a.index(),
                        view.index(),
                        view.length()
                    ),
                ));
            }
            Ok(())
        };
        let elem = a.size();
        if a.count() == 0 {
            return Err(self.prim_err(where_, format!("{name}: accessor {} is empty", a.index())));
        }
        if let Some(view) = a.view() {
            let stride = view.stride().unwrap_or(elem);
            let need = a
                .offset()
                .checked_add((a.count() - 1).saturating_mul(stride))
                .and_then(|v| v.checked_add(elem))
                .unwrap_or(usize::MAX);
            check_view(&view, need)?;
        }
        if let Some(sp) = a.sparse() {
            let n = sp.count();
            let iv = sp.indices().view();
            let isz = match sp.indices().index_type() {
                gltf::accessor::sparse::IndexType::U8 => 1,
                gltf::accessor::sparse::IndexType::U16 => 2,
                gltf::accessor::sparse::IndexType::U32 => 4,
            };
            check_view(&iv, sp.indices().offset() + n * isz)?;
            check_view(&sp.values().view(), sp.values().offset() + n * elem)?;
        }
        Ok(())
    }
}

fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let Ok(v) = u8::from_str_radix(&s[i + 1..i + 3], 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// For GLB bytes (`glTF` magic): the header's total length must cover the header itself and
/// fit in the file. Anything else passes (it is JSON, checked by the parser).
pub fn check_glb_header(bytes: &[u8]) -> std::result::Result<(), String> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let declared = bytes
        .get(8..12)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
        .unwrap_or(0);
    if declared < 12 || declared > bytes.len() {
        return Err(format!(
            "the GLB header gives a length of {declared} bytes but the file has {}; the file is truncated or corrupt",
            bytes.len()
        ));
    }
    Ok(())
}

/// Parses and validates a glTF or GLB file's bytes, after the checks that keep the gltf crate
/// from panicking on hostile files (each found by fuzzing) and the required-extension check.
pub(crate) fn open_document(path: &Path, bytes: &[u8]) -> Result<(gltf::Document, Option<Vec<u8>>)> {
    let gltf_err = |e: gltf::Error| Error::Gltf {
        path: path.to_path_buf(),
        // One "not valid glTF:" is enough (the gltf crate says "invalid glTF:" again).
        msg: e.to_string().trim_start_matches("invalid glTF: ").to_string(),
    };
    // The gltf crate subtracts 12 from a GLB header's length unchecked (an overflow panic in
    // debug builds, found by the fuzz target `gltf_import` on a fresh machine).
    if let Err(msg) = check_glb_header(bytes) {
        return Err(Error::Gltf {
            path: path.to_path_buf(),
            msg,
        });
    }
    // Required extensions first, before validation reports them as "invalid glTF".
    if let Ok(raw) = gltf::Gltf::from_slice_without_validation(bytes) {
        // gltf-json's validation indexes the accessor of a primitive's POSITION without a
        // bounds check (a panic, found by the fuzz target `gltf_import`): check them first.
        let root = raw.document.as_json();
        for (mi, mesh) in root.meshes.iter().enumerate() {
            for (pi, prim) in mesh.primitives.iter().enumerate() {
                let refs = prim
                    .attributes
                    .values()
                    .map(|a| a.value())
                    .chain(prim.indices.iter().map(|a| a.value()));
                for a in refs {
                    if a >= root.accessors.len() {
                        return Err(Error::Gltf {
                            path: path.to_path_buf(),
                            msg: format!(
                                "mesh {mi} primitive {pi} refers to accessor {a}, but the file has {}",
                                root.accessors.len()
                            ),
                        });
                    }
                }
            }
        }
        // Likewise `Image::source` unwraps a missing URI, or a missing mimeType beside a bufferView.
        for (ii, img) in root.images.iter().enumerate() {
            let ok = match (&img.uri, &img.buffer_view) {
                (Some(_), None) => true,
                (None, Some(v)) => img.mime_type.is_some() && v.value() < root.buffer_views.len(),
                _ => false,
            };
            if !ok {
                return Err(Error::Gltf {
                    path: path.to_path_buf(),
                    msg: format!("image {ii} needs either a uri or a bufferView (of this file) with a mimeType"),
                });
            }
        }
        for ext in raw.document.extensions_required() {
            if !SUPPORTED_REQUIRED.contains(&ext) {
                return Err(Error::UnsupportedExtension {
                    path: path.to_path_buf(),
                    ext: ext.to_string(),
                });
            }
        }
    }
    // gltf-json's validation refuses required extensions it has no feature for, even those
    // Tessera reads itself (checked above): take them off the list, then validate.
    let gltf::Gltf { document, blob } = gltf::Gltf::from_slice_without_validation(bytes).map_err(gltf_err)?;
    let mut root = document.into_json();
    root.extensions_required.retain(|e| {
        !SUPPORTED_REQUIRED.contains(&e.as_str()) || gltf::json::extensions::ENABLED_EXTENSIONS.contains(&e.as_str())
    });
    let document = gltf::Document::from_json(root).map_err(gltf_err)?;
    Ok((document, blob))
}

/// Loads a `.gltf` or `.glb` file.
pub fn load(path: &Path, limits: Limits) -> Result<Scene> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > limits.max_file_bytes {
        return Err(Error::TooLarge {
            path: path.to_path_buf(),
            what: "file size in bytes",
            got: len,
            limit: limits.max_file_bytes,
        });
    }
    let bytes = std::fs::read(path).map_err(io)?;
    let (document, blob) = open_document(path, &bytes)?;
    let gltf_err = |e: gltf::Error| Error::Gltf {
        path: path.to_path_buf(),
        // One "not valid glTF:" is enough (the gltf crate says "invalid glTF:" again).
        msg: e.to_string().trim_start_matches("invalid glTF: ").to_string(),
    };
    let base = path.parent().unwrap_or(Path::new("."));
    // External buffers are named when missing (the importer would say only "No such file").
    for b in document.buffers() {
        if let gltf::buffer::Source::Uri(uri) = b.source() {
            if !uri.starts_with("data:") {
                let file = base.join(percent_decode(uri));
                if !file.is_file() {
                    return Err(Error::MissingFile {
                        path: path.to_path_buf(),
                        what: format!("buffer {}", b.index()),
                        file,
                    });
                }
            }
        }
    }
    let buffers = gltf::import_buffers(&document, Some(base), blob).map_err(gltf_err)?;
    let ctx = Ctx {
        path,
        buffers: &buffers,
    };

    let materials: Vec<Material> = document
        .materials()
        .map(|m| crate::gltf_material::read(m, &document))
        .collect();
    let mut warn = Warnings::default();
    for ext in document.extensions_used() {
        if !UNDERSTOOD.contains(&ext) {
            warn.add(format!("uses extension {ext}, which Tessera ignores"));
        }
    }
    for _ in document.cameras() {
        warn.add("cameras are not used unless asked for (Tessera frames the model itself; tessera view --camera N looks through one)".into());
    }
    for _ in document.animations() {
        warn.add(
            "animations are ignored (the file's rest pose is drawn: node transforms, default morph weights, skins at their joints' rest)"
                .into(),
        );
    }

    let mut images = Vec::new();
    for img in document.images() {
        images.push(match img.source() {
            gltf::image::Source::View { view, mime_type } => {
                let data_len = buffers.get(view.buffer().index()).map(|d| d.len()).unwrap_or(0);
                let (o, l) = (view.offset(), view.length());
                if o.checked_add(l).is_none_or(|e| e > data_len) {
                    return Err(Error::Gltf {
                        path: path.to_path_buf(),
                        msg: format!("image {} lies outside its buffer", img.index()),
                    });
                }
                ImageSource::Bytes {
                    data: buffers[view.buffer().index()][o..o + l].to_vec(),
                    mime: Some(mime_type.to_string()),
                }
            }
            gltf::image::Source::Uri { uri, mime_type } => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (head, payload) = rest.split_once(',').unwrap_or(("", ""));
                    let data = base64::engine::general_purpose::STANDARD
                        .decode(payload)
                        .map_err(|e| Error::Gltf {
                            path: path.to_path_buf(),
                            msg: format!("image {}: bad data URI: {e}", img.index()),
                        })?;
                    ImageSource::Bytes {
                        data,
                        mime: mime_type
                            .map(str::to_string)
                            .or_else(|| head.split(';').next().map(str::to_string)),
                    }
                } else {
                    ImageSource::File(base.join(percent_decode(uri)))
                }
            }
        });
    }
    // World transforms of every mesh instance in the default scene (EXT_mesh_gpu_instancing
    // instances flattened: node world · instance TRS).
    let mut walked = Walk::default();
    match document.default_scene().or_else(|| document.scenes().next()) {
        Some(scene) => {
            for n in scene.nodes() {
                walk(&ctx, &document, n, Mat4::IDENTITY, &mut walked, 0);
            }
        }
        None => walked.instances.extend(document.meshes().map(|m| Instance {
            mesh: m.index(),
            world: Mat4::IDENTITY,
            node: None,
        })),
    }
    if let Some(e) = walked.err.take() {
        return Err(e);
    }

    let mut out = Mesh::default();
    let mut all_supplied = true;
    let mut any_tangents = false;
    let mut parts: Vec<(Mesh, bool)> = Vec::new();
    let mut generated = Vec::new();
    for inst in walked.instances {
        let (mesh_index, world) = (inst.mesh, inst.world);
        let mesh = document.meshes().nth(mesh_index).expect("index from document");
        let node = inst.node.and_then(|i| document.nodes().nth(i));
        // Morph weights: the node's, else the mesh's; a skinned node's joints at rest.
        let deform = Deform {
            weights: node
                .as_ref()
                .and_then(|n| n.weights())
                .or(mesh.weights())
                .map(<[f32]>::to_vec)
                .unwrap_or_default(),
            joints: match node.as_ref().and_then(|n| n.skin()) {
                Some(s) => Some(gltf_deform::joint_matrices(&ctx, &s, &walked.node_world)?),
                None => None,
            },
        };
        for prim in mesh.primitives() {
            let where_ = format!(
                "mesh {} {:?} primitive {}",
                mesh_index,
                mesh.name().unwrap_or(""),
                prim.index()
            );
            let Some((mut part, supplied)) = read_primitive(&ctx, &where_, &prim, &materials, &deform, &mut warn)?
            else {
                continue;
            };
            if part.positions.len() as u64 > limits.max_vertices {
                return Err(Error::TooLarge {
                    path: path.to_path_buf(),
                    what: "vertex count",
                    got: part.positions.len() as u64,
                    limit: limits.max_vertices,
                });
            }
            if !supplied {
                all_supplied = false;
                let normal_tex = prim
                    .material()
                    .index()
                    .and_then(|i| materials.get(i))
                    .and_then(|m| m.normal_texture);
                if let Some(t) = normal_tex {
                    // The frame follows the normal texture's own UV set (glTF); the UV
                    // transform's rotation is compensated per pixel (shade.frag).
                    let swap = t.texcoord == 1;
                    if swap {
                        std::mem::swap(&mut part.uvs, &mut part.uvs1);
                    }
                    generated.push(tangents::generate(&mut part, Method::Mikktspace));
                    if swap {
                        std::mem::swap(&mut part.uvs, &mut part.uvs1);
                    }
                }
            }
            // A skinned mesh is in world space already (its node's transform does not apply).
            if deform.joints.is_none() {
                part.transform(world);
            }
            any_tangents |= !part.tangents.is_empty();
            parts.push((part, supplied));
        }
    }
    let total_indices: u64 = parts.iter().map(|(p, _)| p.indices.len() as u64).sum();
    if total_indices > limits.max_indices {
        return Err(Error::TooLarge {
            path: path.to_path_buf(),
            what: "index count",
            got: total_indices,
            limit: limits.max_indices,
        });
    }
    let any_colors = parts.iter().any(|(p, _)| !p.colors.is_empty());
    let any_uv1 = parts.iter().any(|(p, _)| !p.uvs1.is_empty());
    for (mut part, _) in parts {
        if any_tangents && part.tangents.is_empty() {
            part.tangents = part
                .normals
                .iter()
                .map(|&n| tangents::finish_frame(n, Vec3::ZERO, Vec3::ZERO).0)
                .collect();
        }
        let base = out.positions.len() as u32;
        let first = out.indices.len() as u32;
        out.positions.extend(&part.positions);
        out.normals.extend(&part.normals);
        out.uvs.extend(&part.uvs);
        if any_uv1 {
            if part.uvs1.is_empty() {
                out.uvs1.extend(std::iter::repeat_n(Vec2::ZERO, part.positions.len()));
            } else {
                out.uvs1.extend(&part.uvs1);
            }
        }
        out.tangents.extend(&part.tangents);
        if any_colors {
            if part.colors.is_empty() {
                out.colors.extend(std::iter::repeat_n(Vec4::ONE, part.positions.len()));
            } else {
                out.colors.extend(&part.colors);
            }
        }
        out.indices.extend(part.indices.iter().map(|i| i + base));
        out.submeshes.push(Submesh {
            first_index: first,
            index_count: part.indices.len() as u32,
            material: part.submeshes.first().and_then(|s| s.material),
        });
    }
    if out.positions.is_empty() {
        return Err(Error::Gltf {
            path: path.to_path_buf(),
            msg: "no triangle primitives in the default scene".into(),
        });
    }
    Ok(Scene {
        mesh: out,
        materials,
        images,
        tangents_supplied: all_supplied && any_tangents,
        generated,
        warnings: warn.lines(),
    })
}

fn read_primitive(
    ctx: &Ctx<'_>,
    where_: &str,
    prim: &gltf::Primitive<'_>,
    materials: &[Material],
    deform: &Deform,
    warn: &mut Warnings,
) -> Result<Option<(Mesh, bool)>> {
    use gltf::mesh::Mode;
    let mode = prim.mode();
    if matches!(mode, Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
        log::warn!("{}: {where_}: {mode:?} primitives are skipped", ctx.path.display());
        warn.add(format!("{mode:?} primitives are skipped (Tessera draws triangles)"));
        return Ok(None);
    }
    let material = prim.material().index();
    let sets = uv_sets(ctx, where_, material.and_then(|i| materials.get(i)))?;
    let pos_acc = prim
        .get(&gltf::Semantic::Positions)
        .ok_or_else(|| ctx.prim_err(where_, "has no POSITION attribute; every primitive needs one"))?;
    ctx.check_accessor(where_, "POSITION", &pos_acc)?;
    let attrs = [
        (gltf::Semantic::Normals, "NORMAL"),
        (gltf::Semantic::Tangents, "TANGENT"),
        (gltf::Semantic::TexCoords(0), "TEXCOORD_0"),
        (gltf::Semantic::TexCoords(1), "TEXCOORD_1"),
        (gltf::Semantic::Colors(0), "COLOR_0"),
    ];
    for (sem, name) in &attrs {
        if let Some(a) = prim.get(sem) {
            ctx.check_accessor(where_, name, &a)?;
            if a.count() != pos_acc.count() {
                return Err(ctx.prim_err(
                    where_,
                    format!("{name} has {} entries but POSITION has {}", a.count(), pos_acc.count()),
                ));
            }
        }
    }
    if sets[1] && prim.get(&gltf::Semantic::TexCoords(1)).is_none() {
        return Err(ctx.prim_err(
            where_,
            "its material's textures read TEXCOORD_1, which the primitive does not have; give it the attribute or set texCoord to 0",
        ));
    }
    if let Some(a) = prim.indices() {
        ctx.check_accessor(where_, "indices", &a)?;
    }
    let vec3s = |v: Vec<f32>| -> Vec<Vec3> { v.chunks_exact(3).map(Vec3::from_slice).collect() };
    let mut positions = vec3s(read_attr(ctx, where_, "POSITION", &pos_acc, &[3])?);
    if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
        return Err(ctx.prim_err(
            where_,
            format!("POSITION {i} is {:?}, not finite", positions[i].to_array()),
        ));
    }
    if let Some(i) = positions.iter().position(|p| p.abs().max_element() > MAX_COORDINATE) {
        return Err(ctx.prim_err(
            where_,
            format!(
                "POSITION {i} is {:?}, beyond ±{MAX_COORDINATE:e} m: not a model in metres; rescale it",
                positions[i].to_array()
            ),
        ));
    }
    let n = positions.len();
    let get = |sem: gltf::Semantic, name: &str, comps: &[usize]| -> Result<Option<Vec<f32>>> {
        prim.get(&sem)
            .map(|a| read_attr(ctx, where_, name, &a, comps))
            .transpose()
    };
    // Quantized normals need renormalising (KHR_mesh_quantization); float ones stay as given.
    let quantized_normals = prim
        .get(&gltf::Semantic::Normals)
        .is_some_and(|a| a.data_type() != gltf::accessor::DataType::F32);
    let mut normals: Option<Vec<Vec3>> = get(gltf::Semantic::Normals, "NORMAL", &[3])?.map(|v| {
        let n = vec3s(v);
        if quantized_normals {
            n.into_iter().map(|n| n.normalize_or(n)).collect()
        } else {
            n
        }
    });
    let uvs: Vec<Vec2> = get(gltf::Semantic::TexCoords(0), "TEXCOORD_0", &[2])?
        .map(|v| v.chunks_exact(2).map(Vec2::from_slice).collect())
        .unwrap_or_else(|| vec![Vec2::ZERO; n]);
    // TEXCOORD_1 only where a texture reads it (its presence was checked above).
    let uvs1: Vec<Vec2> = match sets[1] {
        true => get(gltf::Semantic::TexCoords(1), "TEXCOORD_1", &[2])?
            .map(|v| v.chunks_exact(2).map(Vec2::from_slice).collect())
            .unwrap_or_default(),
        false => Vec::new(),
    };
    let mut tangents: Option<Vec<Vec4>> =
        get(gltf::Semantic::Tangents, "TANGENT", &[4])?.map(|v| v.chunks_exact(4).map(Vec4::from_slice).collect());
    // Morph targets at their default weights, then the skin at rest (gltf_deform).
    let mut attrs = Attrs {
        positions: &mut positions,
        normals: normals.as_mut(),
        tangents: tangents.as_mut(),
    };
    gltf_deform::morph(ctx, where_, prim, &deform.weights, &mut attrs)?;
    if let Some(j) = &deform.joints {
        gltf_deform::skin(ctx, where_, prim, j, &mut attrs)?;
    }
    if let Some(i) = positions
        .iter()
        .position(|p| !p.is_finite() || p.abs().max_element() > MAX_COORDINATE)
    {
        return Err(ctx.prim_err(
            where_,
            format!(
                "POSITION {i} is {:?} after its morph targets and skin: not finite or beyond ±{MAX_COORDINATE:e} m",
                positions[i].to_array()
            ),
        ));
    }
    let colors: Vec<Vec4> = match prim.get(&gltf::Semantic::Colors(0)) {
        None => Vec::new(),
        Some(a) => {
            let c = gltf_accessor::components(a.dimensions());
            read_attr(ctx, where_, "COLOR_0", &a, &[3, 4])?
                .chunks_exact(c)
                .map(|v| {
                    if c == 3 {
                        Vec3::from_slice(v).extend(1.0)
                    } else {
                        Vec4::from_slice(v)
                    }
                })
                .collect()
        }
    };
    // The gltf crate reaches `unreachable!()` for indices of another component type.
    if let Some(a) = prim.indices() {
        use gltf::accessor::{DataType, Dimensions};
        if !matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
            || a.dimensions() != Dimensions::Scalar
        {
            return Err(ctx.prim_err(
                where_,
                format!(
                    "indices accessor {} is {:?} {:?}; glTF indices are scalar unsigned bytes, shorts or ints",
                    a.index(),
                    a.dimensions(),
                    a.data_type()
                ),
            ));
        }
    }
    let reader = prim.reader(|b| ctx.buffers.get(b.index()).map(|d| &d[..]));
    let raw: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..n as u32).collect(),
    };
    if let Some((k, &v)) = raw.iter().enumerate().find(|(_, &v)| v as usize >= n) {
        return Err(ctx.prim_err(where_, format!("index {k} is {v}, out of range for {n} vertices")));
    }
    let indices: Vec<u32> = match mode {
        Mode::Triangles => raw.chunks_exact(3).flatten().copied().collect(),
        Mode::TriangleStrip => (2..raw.len())
            .flat_map(|i| {
                if i % 2 == 0 {
                    [raw[i - 2], raw[i - 1], raw[i]]
                } else {
                    [raw[i - 1], raw[i - 2], raw[i]]
                }
            })
            .collect(),
        Mode::TriangleFan => (2..raw.len()).flat_map(|i| [raw[0], raw[i - 1], raw[i]]).collect(),
        _ => unreachable!("filtered above"),
    };
    let mut mesh = Mesh {
        positions,
        normals: vec![],
        uvs,
        uvs1,
        tangents: vec![],
        colors,
        indices,
        topology: Topology::Triangles,
        submeshes: vec![],
    };
    let supplied = match normals {
        Some(nrm) => {
            mesh.normals = nrm;
            match tangents {
                Some(t) => {
                    mesh.tangents = t
                        .into_iter()
                        .map(|t| Vec4::new(t.x, t.y, t.z, if t.w < 0.0 { -1.0 } else { 1.0 }))
                        .collect();
                    true
                }
                None => false,
            }
        }
        None => {
            // glTF: without normals, render flat and ignore any supplied tangents.
            flat_shade(&mut mesh);
            false
        }
    };
    mesh.submeshes = vec![Submesh {
        first_index: 0,
        index_count: mesh.indices.len() as u32,
        material,
    }];
    Ok(Some((mesh, supplied)))
}

/// Gives every triangle its own three vertices carrying the face normal.
fn flat_shade(m: &mut Mesh) {
    let (mut p, mut n, mut uv, mut uv1, mut col) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for t in m.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.positions[i as usize]);
        let f = (b - a).cross(c - a).try_normalize().unwrap_or(Vec3::Y);
        for &i in t {
            p.push(m.positions[i as usize]);
            n.push(f);
            uv.push(m.uvs[i as usize]);
            if !m.uvs1.is_empty() {
                uv1.push(m.uvs1[i as usize]);
            }
            if !m.colors.is_empty() {
                col.push(m.colors[i as usize]);
            }
        }
    }
    m.indices = (0..p.len() as u32).collect();
    m.positions = p;
    m.normals = n;
    m.uvs = uv;
    m.uvs1 = uv1;
    m.colors = col;
}
