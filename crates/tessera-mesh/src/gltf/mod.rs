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
//! * Triangle strips and fans are converted to lists; points and lines are read apart
//!   ([`Model::strokes`]): POSITION and COLOR_0, line strips and loops (closed) as segments.
//! * Images are returned undecoded ([`ImageSource`]) so that only the ones a render needs are
//!   decoded.
//! * Before any accessor is read, its byte range is checked against its buffer view and the view
//!   against its buffer, so a truncated or lying file is an error, never a panic.

mod accessor;
pub mod cameras;
mod deform;
mod document;
mod graph;
pub mod lights;
mod material;
mod material_ext;
mod primitive;
mod texture_ref;
mod walk;

use std::path::{Path, PathBuf};

use base64::Engine as _;
use glam::{Mat4, Vec2, Vec3, Vec4};

use crate::error::{Error, Result};
use crate::tangents::{self, Method};
use crate::{Mesh, Submesh};
use deform::Deform;
use document::{open_document, percent_decode, read_bytes, Source};
use primitive::{read_primitive, Read};
use walk::{walk, Instance, Walk, Warnings};

pub use document::check_glb_header;

/// Size limits and work budgets for imported files: what a file may ask for before any of it
/// is read. A small file can ask for a lot (nodes × instances × triangles), so the counts are
/// taken from the accessors' declared sizes and refused before the data is read.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    pub max_file_bytes: u64,
    pub max_vertices: u64,
    pub max_indices: u64,
    /// Mesh instances after `EXT_mesh_gpu_instancing` (scene key `[limits] max_instances`).
    pub max_instances: u64,
    /// Triangles after instancing (scene key `[limits] max_triangles`).
    pub max_triangles: u64,
}

impl Default for Limits {
    /// The defaults fit every Khronos sample model in `../shared/assets/gltf` with room to
    /// spare (the most triangles: ClearCoatTest, 37,116; the most instances: SimpleInstancing, 125).
    fn default() -> Self {
        Limits {
            max_file_bytes: 512 << 20,
            max_vertices: 16 << 20,
            max_indices: 64 << 20,
            max_instances: 1 << 20,
            max_triangles: 1 << 24,
        }
    }
}

/// Where an image's encoded bytes are.
#[derive(Debug, Clone, PartialEq)]
pub enum ImageSource {
    File(PathBuf),
    Bytes { data: Vec<u8>, mime: Option<String> },
}

pub use material::{AlphaMode, Displacement, Material};
pub use material_ext::{spec_gloss_to_metal_rough, Clearcoat, SpecGloss, Specular};
pub use texture_ref::{TexFilter, TextureRef, UvTransform, Wrap};

/// An imported file: one flattened mesh, its materials and undecoded images.
#[derive(Debug, Clone)]
pub struct Model {
    pub mesh: Mesh,
    pub materials: Vec<Material>,
    pub images: Vec<ImageSource>,
    /// Whether every primitive supplied its own TANGENT (so `mesh.tangents` are the file's).
    pub tangents_supplied: bool,
    /// Tangent generation reports for primitives that needed it.
    pub generated: Vec<tangents::Report>,
    /// What the file asks for that Tessera ignores, one line per feature with its count.
    pub warnings: Vec<String>,
    /// POINTS and LINES primitives (strips and loops expanded), placed in the world like the
    /// mesh, one each with its material: [`crate::Topology::Points`] or [`crate::Topology::Lines`].
    pub strokes: Vec<Mesh>,
}

pub use crate::MAX_COORDINATE;

/// Required extensions Tessera honours.
pub const SUPPORTED_REQUIRED: &[&str] = &[
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "KHR_materials_emissive_strength",
    "EXT_mesh_gpu_instancing",
    "KHR_materials_unlit",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_clearcoat",
    "KHR_materials_pbrSpecularGlossiness",
];

/// Extensions Tessera reads when a file uses them (the required ones, lights, and the draft
/// displacement extension).
pub const UNDERSTOOD: &[&str] = &[
    "KHR_mesh_quantization",
    "KHR_texture_transform",
    "KHR_materials_emissive_strength",
    "EXT_mesh_gpu_instancing",
    "KHR_materials_unlit",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_clearcoat",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_lights_punctual",
    "KHR_materials_displacement",
];

/// Loads a `.gltf` or `.glb` file.
pub fn load(path: &Path, limits: Limits) -> Result<Model> {
    let bytes = read_bytes(path, limits.max_file_bytes)?;
    let (document, blob) = open_document(path, &bytes)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let buffers = import_buffers(path, base, &document, blob)?;
    let ctx = Source {
        path,
        buffers: &buffers,
    };
    let materials: Vec<Material> = document.materials().map(|m| material::read(m, &document)).collect();
    let mut warn = ignored_features(&document);
    let images = document
        .images()
        .map(|img| image_source(path, base, &buffers, &img))
        .collect::<Result<Vec<_>>>()?;
    let walked = instances(&ctx, &document, limits)?;
    check_triangles(&ctx, &document, &walked, limits)?;
    let mut read = Primitives::default();
    for inst in &walked.instances {
        read_instance(&ctx, &document, inst, &walked, &materials, limits, &mut read, &mut warn)?;
    }
    let total_indices: u64 = read.parts.iter().map(|(p, _)| p.indices.len() as u64).sum();
    if total_indices > limits.max_indices {
        return Err(Error::TooLarge {
            path: path.to_path_buf(),
            what: "index count",
            got: total_indices,
            limit: limits.max_indices,
        });
    }
    let any_tangents = read.parts.iter().any(|(p, _)| !p.tangents.is_empty());
    let all_supplied = read.parts.iter().all(|(_, supplied)| *supplied);
    let mesh = merge(read.parts, any_tangents);
    if mesh.positions.is_empty() && read.strokes.is_empty() {
        return Err(Error::Gltf {
            path: path.to_path_buf(),
            msg: "no triangle primitives (nor points or lines) in the default scene".into(),
        });
    }
    Ok(Model {
        mesh,
        materials,
        images,
        tangents_supplied: all_supplied && any_tangents,
        generated: read.generated,
        warnings: warn.lines(),
        strokes: read.strokes,
    })
}

/// The file's buffers; a missing external one is named (the importer would say only "No
/// such file").
fn import_buffers(
    path: &Path,
    base: &Path,
    document: &gltf::Document,
    blob: Option<Vec<u8>>,
) -> Result<Vec<gltf::buffer::Data>> {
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
    gltf::import_buffers(document, Some(base), blob).map_err(|e| Error::Gltf {
        path: path.to_path_buf(),
        // One "not valid glTF:" is enough (the gltf crate says "invalid glTF:" again).
        msg: e.to_string().trim_start_matches("invalid glTF: ").to_string(),
    })
}

/// What the file uses that Tessera ignores: unknown extensions, cameras, animations.
fn ignored_features(document: &gltf::Document) -> Warnings {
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
    warn
}

/// Where an image's bytes are: a buffer view (checked against its buffer), a data URI
/// (decoded) or a file beside the model.
fn image_source(
    path: &Path,
    base: &Path,
    buffers: &[gltf::buffer::Data],
    img: &gltf::Image<'_>,
) -> Result<ImageSource> {
    Ok(match img.source() {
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
        gltf::image::Source::Uri { uri, mime_type } => match uri.strip_prefix("data:") {
            Some(rest) => {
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
            }
            None => ImageSource::File(base.join(percent_decode(uri))),
        },
    })
}

/// World transforms of every mesh instance in the default scene (`EXT_mesh_gpu_instancing`
/// instances flattened: node world · instance TRS); without scenes, every mesh once.
fn instances(ctx: &Source<'_>, document: &gltf::Document, limits: Limits) -> Result<Walk> {
    if document.scenes().len() > 0 {
        return walk(ctx, document, limits.max_instances);
    }
    Ok(Walk {
        instances: document
            .meshes()
            .map(|m| Instance {
                mesh: m.index(),
                world: Mat4::IDENTITY,
                node: None,
            })
            .collect(),
        node_world: Vec::new(),
    })
}

/// Refuses more than `max_triangles` triangles after instancing, counted from the accessors'
/// declared sizes before any primitive is read.
fn check_triangles(ctx: &Source<'_>, document: &gltf::Document, walked: &Walk, limits: Limits) -> Result<()> {
    let per_mesh: Vec<u64> = document
        .meshes()
        .map(|m| m.primitives().map(|p| primitive::declared_triangles(&p)).sum())
        .collect();
    let total: u64 = walked
        .instances
        .iter()
        .map(|i| per_mesh[i.mesh])
        .fold(0u64, u64::saturating_add);
    if total > limits.max_triangles {
        return Err(Error::OverBudget {
            path: ctx.path.to_path_buf(),
            what: "the triangle count after instancing",
            got: total,
            limit: limits.max_triangles,
            key: "max_triangles",
        });
    }
    Ok(())
}

/// The primitives read so far: each with whether it supplied tangents, and the tangent
/// generation reports.
#[derive(Default)]
struct Primitives {
    parts: Vec<(Mesh, bool)>,
    strokes: Vec<Mesh>,
    generated: Vec<tangents::Report>,
}

/// Reads every triangle primitive of one mesh instance, deformed at rest and placed in the
/// world.
#[allow(clippy::too_many_arguments)] // the import's shared state, passed down as it is
fn read_instance(
    ctx: &Source<'_>,
    document: &gltf::Document,
    inst: &Instance,
    walked: &Walk,
    materials: &[Material],
    limits: Limits,
    out: &mut Primitives,
    warn: &mut Warnings,
) -> Result<()> {
    let mesh = document.meshes().nth(inst.mesh).expect("index from document");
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
            Some(s) => Some(deform::joint_matrices(ctx, &s, &walked.node_world)?),
            None => None,
        },
    };
    for prim in mesh.primitives() {
        let where_ = format!(
            "mesh {} {:?} primitive {}",
            inst.mesh,
            mesh.name().unwrap_or(""),
            prim.index()
        );
        let (mut part, supplied) = match read_primitive(ctx, &where_, &prim, materials, &deform, warn)? {
            Read::Triangles(m, supplied) => (m, supplied),
            Read::Strokes(mut m) => {
                m.transform(inst.world);
                out.strokes.push(m);
                continue;
            }
        };
        if part.positions.len() as u64 > limits.max_vertices {
            return Err(Error::TooLarge {
                path: ctx.path.to_path_buf(),
                what: "vertex count",
                got: part.positions.len() as u64,
                limit: limits.max_vertices,
            });
        }
        if !supplied {
            let material = prim.material().index().and_then(|i| materials.get(i));
            if let Some(r) = generate_tangents(&mut part, material) {
                out.generated.push(r);
            }
        }
        // A skinned mesh is in world space already (its node's transform does not apply).
        if deform.joints.is_none() {
            part.transform(inst.world);
        }
        out.parts.push((part, supplied));
    }
    Ok(())
}

/// MikkTSpace tangents for a primitive whose material has a normal texture (its own, else its
/// clearcoat's), in that texture's own UV set (glTF); the UV transform's rotation is
/// compensated per pixel (shade.frag).
fn generate_tangents(part: &mut Mesh, material: Option<&Material>) -> Option<tangents::Report> {
    let t = material.and_then(|m| m.normal_texture.or(m.clearcoat.and_then(|c| c.normal_texture)))?;
    let swap = t.texcoord == 1;
    if swap {
        std::mem::swap(&mut part.uvs, &mut part.uvs1);
    }
    let r = tangents::generate(part, Method::Mikktspace);
    if swap {
        std::mem::swap(&mut part.uvs, &mut part.uvs1);
    }
    Some(r)
}

/// Every primitive in one mesh, a submesh each. Streams only some primitives have are filled
/// for the others: fallback tangent frames, white colours, (0, 0) second UVs.
fn merge(parts: Vec<(Mesh, bool)>, any_tangents: bool) -> Mesh {
    let any_colors = parts.iter().any(|(p, _)| !p.colors.is_empty());
    let any_uv1 = parts.iter().any(|(p, _)| !p.uvs1.is_empty());
    let mut out = Mesh::default();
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
        let n = part.positions.len();
        out.positions.extend(&part.positions);
        out.normals.extend(&part.normals);
        out.uvs.extend(&part.uvs);
        if any_uv1 {
            match part.uvs1.is_empty() {
                true => out.uvs1.extend(std::iter::repeat_n(Vec2::ZERO, n)),
                false => out.uvs1.extend(&part.uvs1),
            }
        }
        out.tangents.extend(&part.tangents);
        if any_colors {
            match part.colors.is_empty() {
                true => out.colors.extend(std::iter::repeat_n(Vec4::ONE, n)),
                false => out.colors.extend(&part.colors),
            }
        }
        out.indices.extend(part.indices.iter().map(|i| i + base));
        out.submeshes.push(Submesh {
            first_index: first,
            index_count: part.indices.len() as u32,
            material: part.submeshes.first().and_then(|s| s.material),
        });
    }
    out
}
