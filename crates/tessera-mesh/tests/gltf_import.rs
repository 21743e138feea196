//! glTF import: buffers in every form, topology conversion, the spec's normal/tangent rules, and
//! bad files that must give clear errors instead of panics.

use std::path::{Path, PathBuf};

use base64::Engine as _;
use serde_json::json;
use tessera_mesh::gltf::{load, Limits};
use tessera_mesh::Error;

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}
fn u16s(v: &[u16]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A unit quad in XY facing +Z as a glTF: positions, normals, uvs (and optionally tangents) plus
/// u16 indices in one buffer.
struct Quad {
    positions: Vec<f32>,
    normals: Option<Vec<f32>>,
    tangents: Option<Vec<f32>>,
    indices: Vec<u16>,
    mode: u32,
    extra: serde_json::Value,
}

impl Default for Quad {
    fn default() -> Self {
        Quad {
            positions: vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0],
            normals: Some([0.0, 0.0, 1.0].repeat(4)),
            tangents: None,
            indices: vec![0, 1, 2, 0, 2, 3],
            mode: 4,
            extra: json!({}),
        }
    }
}

impl Quad {
    /// Returns the document and the binary buffer.
    fn build(&self) -> (serde_json::Value, Vec<u8>) {
        let uvs: Vec<f32> = vec![0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
        let mut bin = Vec::new();
        let mut views = vec![];
        let mut accessors = vec![];
        let mut attributes = serde_json::Map::new();
        let mut push = |bin: &mut Vec<u8>, data: Vec<u8>, count: usize, ty: &str, comp: u32, name: Option<&str>| {
            while bin.len() % 4 != 0 {
                bin.push(0);
            }
            views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": data.len()}));
            let mut acc = json!({"bufferView": views.len() - 1, "count": count, "type": ty, "componentType": comp});
            if ty == "VEC3" && name == Some("POSITION") {
                acc["min"] = json!([0.0, 0.0, 0.0]);
                acc["max"] = json!([1.0, 1.0, 0.0]);
            }
            accessors.push(acc);
            bin.extend(data);
            if let Some(n) = name {
                attributes.insert(n.to_string(), json!(accessors.len() - 1));
            }
            accessors.len() - 1
        };
        let n = self.positions.len() / 3;
        push(&mut bin, f32s(&self.positions), n, "VEC3", 5126, Some("POSITION"));
        if let Some(nr) = &self.normals {
            push(&mut bin, f32s(nr), n, "VEC3", 5126, Some("NORMAL"));
        }
        push(&mut bin, f32s(&uvs[..n * 2]), n, "VEC2", 5126, Some("TEXCOORD_0"));
        if let Some(t) = &self.tangents {
            push(&mut bin, f32s(t), n, "VEC4", 5126, Some("TANGENT"));
        }
        let idx = push(&mut bin, u16s(&self.indices), self.indices.len(), "SCALAR", 5123, None);
        let mut doc = json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0, "translation": [0.0, 0.0, -2.0]}],
            "meshes": [{"name": "quad", "primitives": [{"attributes": attributes, "indices": idx, "mode": self.mode, "material": 0}]}],
            "materials": [{"normalTexture": {"index": 0, "scale": 0.5}}],
            "textures": [{"source": 0}],
            "images": [{"uri": "normal%20map.png"}],
            "accessors": accessors,
            "bufferViews": views,
            "buffers": [{"byteLength": bin.len()}],
        });
        if let serde_json::Value::Object(extra) = &self.extra {
            for (k, v) in extra {
                doc[k] = v.clone();
            }
        }
        (doc, bin)
    }

    /// Writes a .gltf with a data-URI buffer.
    fn write_data_uri(&self, dir: &Path) -> PathBuf {
        let (mut doc, bin) = self.build();
        doc["buffers"][0]["uri"] = json!(format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bin)
        ));
        let p = dir.join("quad.gltf");
        std::fs::write(&p, serde_json::to_vec(&doc).unwrap()).unwrap();
        p
    }
}

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn data_uri_external_and_glb_buffers_load_the_same_mesh() {
    let d = tmp();
    let q = Quad {
        tangents: Some([1.0, 0.0, 0.0, 1.0].repeat(4)),
        ..Quad::default()
    };
    let a = load(&q.write_data_uri(d.path()), Limits::default()).unwrap();

    let (mut doc, bin) = q.build();
    std::fs::write(d.path().join("quad.bin"), &bin).unwrap();
    doc["buffers"][0]["uri"] = json!("quad.bin");
    let ext = d.path().join("ext.gltf");
    std::fs::write(&ext, serde_json::to_vec(&doc).unwrap()).unwrap();
    let b = load(&ext, Limits::default()).unwrap();

    let (doc, mut bin) = q.build();
    let mut js = serde_json::to_vec(&doc).unwrap();
    while js.len() % 4 != 0 {
        js.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + js.len() + 8 + bin.len();
    let mut glb = Vec::new();
    glb.extend(b"glTF");
    glb.extend(2u32.to_le_bytes());
    glb.extend((total as u32).to_le_bytes());
    glb.extend((js.len() as u32).to_le_bytes());
    glb.extend(b"JSON");
    glb.extend(&js);
    glb.extend((bin.len() as u32).to_le_bytes());
    glb.extend(b"BIN\0");
    glb.extend(&bin);
    let glb_path = d.path().join("quad.glb");
    std::fs::write(&glb_path, glb).unwrap();
    let c = load(&glb_path, Limits::default()).unwrap();

    for s in [&a, &b, &c] {
        assert_eq!(s.mesh.vertex_count(), 4);
        assert_eq!(s.mesh.primitive_count(), 2);
        assert!(s.tangents_supplied);
        // The node translation is applied.
        assert_eq!(s.mesh.positions[0].z, -2.0);
        assert_eq!(s.materials[0].normal_scale, 0.5);
        assert_eq!(s.mesh.submeshes[0].material, Some(0));
    }
    assert_eq!(a.mesh, b.mesh);
    assert_eq!(a.mesh, c.mesh);
    // URIs are percent-decoded relative to the file.
    assert_eq!(
        a.images[0],
        tessera_mesh::gltf::ImageSource::File(d.path().join("normal map.png"))
    );
}

#[test]
fn strips_and_fans_become_lists() {
    let d = tmp();
    for (mode, indices) in [(5u32, vec![0u16, 1, 3, 2]), (6, vec![0, 1, 2, 3])] {
        let q = Quad {
            mode,
            indices,
            ..Quad::default()
        };
        let s = load(&q.write_data_uri(d.path()), Limits::default()).unwrap();
        assert_eq!(s.mesh.primitive_count(), 2, "mode {mode}");
        // Both triangles face +Z (counter-clockwise).
        for t in s.mesh.triangles() {
            let [a, b, c] = t.map(|i| s.mesh.positions[i as usize]);
            assert!((b - a).cross(c - a).z > 0.0, "mode {mode}: {t:?}");
        }
    }
    let lines = Quad {
        mode: 1,
        ..Quad::default()
    };
    // Lines alone load: no triangles, the segments apart.
    let m = load(&lines.write_data_uri(d.path()), Limits::default()).unwrap();
    assert!(m.mesh.positions.is_empty());
    assert_eq!(m.strokes.len(), 1);
    assert_eq!(m.strokes[0].topology, tessera_mesh::Topology::Lines);
    assert_eq!(m.strokes[0].indices.len() % 2, 0);
}

#[test]
fn missing_normals_give_flat_shading_and_drop_tangents() {
    let d = tmp();
    let q = Quad {
        normals: None,
        tangents: Some([0.0, 1.0, 0.0, -1.0].repeat(4)),
        ..Quad::default()
    };
    let s = load(&q.write_data_uri(d.path()), Limits::default()).unwrap();
    assert_eq!(s.mesh.vertex_count(), 6, "flat shading unwelds the triangles");
    assert!(s.mesh.normals.iter().all(|n| (*n - glam::Vec3::Z).length() < 1e-6));
    assert!(!s.tangents_supplied);
    // The material has a normal texture, so tangents are generated (MikkTSpace): T = +X here.
    assert!(s
        .mesh
        .tangents
        .iter()
        .all(|t| (t.truncate() - glam::Vec3::X).length() < 1e-5 && t.w == 1.0));
    assert_eq!(s.generated.len(), 1);
}

fn expect_err(q: Quad, needle: &str) {
    let d = tmp();
    let p = q.write_data_uri(d.path());
    match load(&p, Limits::default()) {
        Ok(_) => panic!("expected an error containing {needle:?}"),
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.contains(needle), "{msg:?} lacks {needle:?}");
            assert!(msg.contains("quad.gltf"), "{msg:?} does not name the file");
        }
    }
}

#[test]
fn bad_files_are_clear_errors() {
    expect_err(
        Quad {
            indices: vec![0, 1, 9, 0, 2, 3],
            ..Quad::default()
        },
        "index 2 is 9, out of range for 4 vertices",
    );
    let mut p = Quad::default().positions;
    p[4] = f32::NAN;
    // JSON cannot hold NaN, but the binary buffer can.
    expect_err(
        Quad {
            positions: p,
            ..Quad::default()
        },
        "POSITION 1",
    );
    expect_err(
        Quad {
            extra: json!({"extensionsRequired": ["KHR_draco_mesh_compression"], "extensionsUsed": ["KHR_draco_mesh_compression"]}),
            ..Quad::default()
        },
        "KHR_draco_mesh_compression",
    );

    // An accessor claiming more elements than its view holds.
    let d = tmp();
    let (mut doc, bin) = Quad::default().build();
    doc["accessors"][0]["count"] = json!(400);
    doc["accessors"][1]["count"] = json!(400);
    doc["accessors"][2]["count"] = json!(400);
    doc["buffers"][0]["uri"] = json!(format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bin)
    ));
    let path = d.path().join("quad.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let e = load(&path, Limits::default()).unwrap_err().to_string();
    assert!(
        e.contains("mesh 0") && e.contains("primitive 0") && e.contains("bytes"),
        "{e}"
    );

    // A view reaching past the end of its buffer.
    doc["accessors"][0]["count"] = json!(4);
    doc["accessors"][1]["count"] = json!(4);
    doc["accessors"][2]["count"] = json!(4);
    doc["bufferViews"][0]["byteOffset"] = json!(10_000);
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let e = load(&path, Limits::default()).unwrap_err().to_string();
    assert!(e.contains("outside") || e.contains("buffer"), "{e}");

    // No POSITION at all.
    let (mut doc, _) = Quad::default().build();
    doc["meshes"][0]["primitives"][0]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("POSITION");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let e = load(&path, Limits::default()).unwrap_err().to_string();
    assert!(e.contains("POSITION"), "{e}");

    // Not JSON, missing file, over the size limit.
    std::fs::write(&path, b"{ not json").unwrap();
    assert!(matches!(load(&path, Limits::default()), Err(Error::Gltf { .. })));
    assert!(matches!(
        load(&d.path().join("nope.gltf"), Limits::default()),
        Err(Error::Io { .. })
    ));
    let small = Limits {
        max_file_bytes: 4,
        ..Limits::default()
    };
    assert!(matches!(load(&path, small), Err(Error::TooLarge { .. })));
    let q = Quad::default().write_data_uri(d.path());
    let few = Limits {
        max_vertices: 3,
        ..Limits::default()
    };
    assert!(load(&q, few).unwrap_err().to_string().contains("vertex count"));
}
