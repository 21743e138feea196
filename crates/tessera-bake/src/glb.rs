//! Writes a mesh as a self-contained binary glTF (`.glb`) that keeps the source file's
//! materials, textures and samplers; images are embedded so the file can move.

use std::path::Path;

use serde_json::{json, Value};
use tessera_mesh::gltf::ImageSource;
use tessera_mesh::Mesh;

use crate::{Error, Result};

/// Extensions that describe geometry the writer has re-encoded as plain floats, or nodes it
/// has flattened; they are not carried over.
const DROPPED_EXTENSIONS: &[&str] = &[
    "KHR_mesh_quantization",
    "EXT_mesh_gpu_instancing",
    "KHR_draco_mesh_compression",
    "EXT_meshopt_compression",
    "KHR_lights_punctual",
];

/// The source file's JSON (a `.gltf` or the JSON chunk of a `.glb`).
pub fn source_json(path: &Path) -> Result<Value> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    tessera_mesh::gltf::check_glb_header(&bytes).map_err(|m| Error::Invalid(format!("{}: {m}", path.display())))?;
    let json: &[u8] = if bytes.starts_with(b"glTF") {
        let glb = gltf::Glb::from_slice(&bytes)
            .map_err(|e| Error::Invalid(format!("{}: not a valid GLB: {e}", path.display())))?;
        return serde_json::from_slice(&glb.json)
            .map_err(|e| Error::Invalid(format!("{}: the GLB's JSON chunk: {e}", path.display())));
    } else {
        &bytes
    };
    serde_json::from_slice(json).map_err(|e| Error::Invalid(format!("{}: not valid JSON: {e}", path.display())))
}

fn pad(buf: &mut Vec<u8>, byte: u8) {
    while buf.len() % 4 != 0 {
        buf.push(byte);
    }
}

fn mime_of(path: &Path) -> &'static str {
    match path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .as_deref()
    {
        Some("jpg") | Some("jpeg") => "image/jpeg",
        Some("webp") => "image/webp",
        _ => "image/png",
    }
}

/// Encodes `mesh` (triangles; POSITION, NORMAL, TEXCOORD_0, one primitive per submesh) with the
/// source document's materials. `source` may be `Value::Null` for a file without materials.
pub fn write_glb(mesh: &Mesh, source: &Value, images: &[ImageSource], generator: &str) -> Result<Vec<u8>> {
    mesh.validate()?;
    let mut b = Bin::default();
    b.vertex_attributes(mesh);
    let materials = source
        .get("materials")
        .and_then(Value::as_array)
        .map(Vec::len)
        .unwrap_or(0);
    let primitives = b.primitives(mesh, materials);
    let images_json = b.images(images, source)?;
    pad(&mut b.bin, 0);
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": generator},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": primitives}],
        "buffers": [{"byteLength": b.bin.len()}],
        "bufferViews": b.views,
        "accessors": b.accessors,
    });
    for key in ["materials", "textures", "samplers"] {
        if let Some(v) = source.get(key) {
            doc[key] = v.clone();
        }
    }
    if !images_json.is_empty() {
        doc["images"] = Value::Array(images_json);
    }
    keep_extensions(&mut doc, source);
    let json_bytes = serde_json::to_vec(&doc).map_err(|e| Error::Invalid(format!("cannot encode glTF JSON: {e}")))?;
    Ok(container(json_bytes, &b.bin))
}

/// The binary chunk and the views and accessors into it, as they are built.
#[derive(Default)]
struct Bin {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    /// Appends `data` (4-byte aligned) as a buffer view; returns its index.
    fn view(&mut self, data: &[u8], target: Option<u32>) -> usize {
        pad(&mut self.bin, 0);
        let offset = self.bin.len();
        self.bin.extend_from_slice(data);
        let mut v = json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len()});
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.views.push(v);
        self.views.len() - 1
    }

    /// POSITION, NORMAL and TEXCOORD_0: accessors 0, 1 and 2.
    fn vertex_attributes(&mut self, mesh: &Mesh) {
        let floats = |v: &mut dyn Iterator<Item = f32>| -> Vec<u8> { v.flat_map(f32::to_le_bytes).collect() };
        let n = mesh.vertex_count();
        let (lo, hi) = mesh.bounds().unwrap_or_default();
        let pos = self.view(
            &floats(&mut mesh.positions.iter().flat_map(|p| p.to_array())),
            Some(34962),
        );
        self.accessors.push(
            json!({"bufferView": pos, "componentType": 5126, "count": n, "type": "VEC3",
            "min": lo.to_array(), "max": hi.to_array()}),
        );
        let nrm = self.view(
            &floats(&mut mesh.normals.iter().flat_map(|p| p.to_array())),
            Some(34962),
        );
        self.accessors
            .push(json!({"bufferView": nrm, "componentType": 5126, "count": n, "type": "VEC3"}));
        let uv = self.view(&floats(&mut mesh.uvs.iter().flat_map(|p| p.to_array())), Some(34962));
        self.accessors
            .push(json!({"bufferView": uv, "componentType": 5126, "count": n, "type": "VEC2"}));
    }

    /// One primitive per non-empty submesh (the whole mesh without submeshes), with its
    /// material where the source has it.
    fn primitives(&mut self, mesh: &Mesh, materials: usize) -> Vec<Value> {
        let whole = [tessera_mesh::Submesh {
            first_index: 0,
            index_count: mesh.indices.len() as u32,
            material: None,
        }];
        let subs = if mesh.submeshes.is_empty() {
            &whole[..]
        } else {
            &mesh.submeshes[..]
        };
        let mut primitives = Vec::new();
        for s in subs {
            let idx = &mesh.indices[s.first_index as usize..(s.first_index + s.index_count) as usize];
            if idx.is_empty() {
                continue;
            }
            let data: Vec<u8> = idx.iter().flat_map(|i| i.to_le_bytes()).collect();
            let iv = self.view(&data, Some(34963));
            self.accessors
                .push(json!({"bufferView": iv, "componentType": 5125, "count": idx.len(), "type": "SCALAR"}));
            let mut p = json!({"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": self.accessors.len() - 1});
            if let Some(m) = s.material.filter(|&m| m < materials) {
                p["material"] = json!(m);
            }
            primitives.push(p);
        }
        primitives
    }

    /// Every image embedded as a buffer view, keeping the source's names.
    fn images(&mut self, images: &[ImageSource], source: &Value) -> Result<Vec<Value>> {
        let mut out = Vec::new();
        for (i, img) in images.iter().enumerate() {
            let (data, mime) = match img {
                ImageSource::File(p) => (
                    std::fs::read(p).map_err(|source| Error::Io {
                        path: p.clone(),
                        source,
                    })?,
                    mime_of(p).to_string(),
                ),
                ImageSource::Bytes { data, mime } => (data.clone(), mime.clone().unwrap_or_else(|| "image/png".into())),
            };
            let iv = self.view(&data, None);
            let mut j = json!({"bufferView": iv, "mimeType": mime});
            if let Some(name) = source.pointer(&format!("/images/{i}/name")) {
                j["name"] = name.clone();
            }
            out.push(j);
        }
        Ok(out)
    }
}

/// Carries over the extensions the kept materials, textures and samplers still use.
fn keep_extensions(doc: &mut Value, source: &Value) {
    let kept = serde_json::to_string(&[&doc["materials"], &doc["textures"], &doc["samplers"]]).unwrap_or_default();
    for key in ["extensionsUsed", "extensionsRequired"] {
        if let Some(list) = source.get(key).and_then(Value::as_array) {
            let l: Vec<Value> = list
                .iter()
                .filter(|e| {
                    e.as_str()
                        .is_some_and(|e| !DROPPED_EXTENSIONS.contains(&e) && kept.contains(&format!("\"{e}\"")))
                })
                .cloned()
                .collect();
            if !l.is_empty() {
                doc[key] = Value::Array(l);
            }
        }
    }
}

/// The GLB container: header, the JSON chunk (space-padded) and the binary chunk.
fn container(mut json_bytes: Vec<u8>, bin: &[u8]) -> Vec<u8> {
    pad(&mut json_bytes, b' ');
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera_mesh::generate;

    #[test]
    fn round_trips_through_the_importer() {
        let mut m = generate::torus(1.0, 0.3, 24, 12);
        m.tangents.clear();
        m.submeshes = vec![tessera_mesh::Submesh {
            first_index: 0,
            index_count: m.indices.len() as u32,
            material: Some(0),
        }];
        let src = json!({"materials": [{"name": "kept", "doubleSided": true}]});
        let bytes = write_glb(&m, &src, &[], "test").unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.glb");
        std::fs::write(&p, bytes).unwrap();
        let back = tessera_mesh::gltf::load(&p, Default::default()).unwrap();
        assert_eq!(back.mesh.positions, m.positions);
        assert_eq!(back.mesh.uvs, m.uvs);
        assert_eq!(back.mesh.indices, m.indices);
        assert_eq!(back.materials[0].name.as_deref(), Some("kept"));
        assert!(back.materials[0].double_sided);
    }
}
