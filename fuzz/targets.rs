//! The fuzz targets, shared by `cargo fuzz` (`fuzz/fuzz_targets/*.rs`) and the bounded proptests
//! in `tests/gpu/fuzz.rs` that `make test` runs on stable Rust. Each takes arbitrary bytes and
//! checks the contract: no panic, and every rejection is an `Err` with a one-line message.
#![allow(dead_code)]

use std::path::Path;

/// Inputs larger than this are cut (the importers have their own, larger limits).
pub const MAX_INPUT: usize = 1 << 16;

fn one_line(msg: &str) {
    assert!(!msg.trim().is_empty(), "an empty error message");
    assert!(!msg.contains('\n'), "a multi-line error message: {msg:?}");
}

/// Scene TOML: parse and validate (paths resolve against an empty folder).
pub fn scene_toml(data: &[u8], dir: &Path) {
    let Ok(text) = std::str::from_utf8(&data[..data.len().min(MAX_INPUT)]) else {
        return;
    };
    if let Err(e) = tessera::scene::Scene::parse(&dir.join("fuzz.toml"), text) {
        one_line(&e.to_string());
    }
}

/// glTF import of the bytes as a `.gltf` (JSON) and as a `.glb` (binary container).
pub fn gltf_import(data: &[u8], dir: &Path) {
    let data = &data[..data.len().min(MAX_INPUT)];
    let limits = tessera_mesh::gltf::Limits {
        max_file_bytes: MAX_INPUT as u64,
        max_vertices: 1 << 16,
        max_indices: 1 << 18,
        max_instances: 1 << 12,
        max_triangles: 1 << 18,
    };
    for ext in ["gltf", "glb"] {
        let p = dir.join(format!("fuzz.{ext}"));
        std::fs::write(&p, data).expect("scratch file");
        match tessera_mesh::gltf::load(&p, limits) {
            Ok(scene) => {
                scene.mesh.validate().expect("an imported mesh validates");
                assert!(scene.mesh.positions.iter().all(|v| v.is_finite()));
            }
            Err(e) => one_line(&e.to_string()),
        }
    }
}

/// An image (PNG, JPEG; 8 or 16 bits) as a height map, then its normal map: unit, finite normals.
pub fn height_to_normal(data: &[u8]) {
    let data = &data[..data.len().min(MAX_INPUT)];
    let mut reader = match image::ImageReader::new(std::io::Cursor::new(data)).with_guessed_format() {
        Ok(r) => r,
        Err(_) => return,
    };
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(1024);
    limits.max_image_height = Some(1024);
    limits.max_alloc = Some(64 << 20);
    reader.limits(limits);
    let Ok(img) = reader.decode() else { return };
    let h = match tessera_normalmap::HeightMap::from_image(
        &img,
        tessera_normalmap::Channel::Luma,
        false,
        Path::new("fuzz.png"),
    ) {
        Ok(h) => h,
        Err(e) => return one_line(&e.to_string()),
    };
    let opts = tessera_normalmap::NormalOptions {
        strength: [8.0, 8.0],
        ..Default::default()
    };
    let n = tessera_normalmap::normal_map_f32(&h, &opts).expect("valid options");
    for v in n {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        assert!(v.iter().all(|c| c.is_finite()) && (l - 1.0).abs() < 1e-4, "{v:?}");
    }
}

/// Reads `f32`s and `u32`s from bytes (a tiny deterministic decoder for the mesh targets).
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn u8(&mut self) -> u8 {
        let (b, rest) = self.0.split_first().map(|(b, r)| (*b, r)).unwrap_or((0, &[]));
        self.0 = rest;
        b
    }
    fn f32(&mut self) -> f32 {
        let v = f32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()]);
        // Mostly small values, sometimes the raw bits (NaN, infinities, huge).
        if self.u8() % 8 == 0 {
            v
        } else {
            (self.u8() as f32 - 128.0) / 32.0
        }
    }
}

/// A mesh from bytes: up to 64 vertices and 96 triangles, indices possibly out of range,
/// attributes possibly non-finite.
pub fn mesh_from(data: &[u8]) -> tessera_mesh::Mesh {
    let mut b = Bytes(data);
    let n = (b.u8() % 64) as usize + 1;
    let t = (b.u8() % 96) as usize + 1;
    let mut m = tessera_mesh::Mesh::default();
    for _ in 0..n {
        m.positions.push(glam::Vec3::new(b.f32(), b.f32(), b.f32()));
        m.normals.push(glam::Vec3::new(b.f32(), b.f32(), b.f32()));
        m.uvs.push(glam::Vec2::new(b.f32(), b.f32()));
    }
    for _ in 0..t * 3 {
        let i = b.u8() as u32;
        m.indices.push(if i < 250 { i % n as u32 } else { i * 1000 });
    }
    m
}

/// Tangent generation on arbitrary vertex and index buffers: invalid ones are refused by
/// `validate`, valid ones get finite, unit frames.
pub fn tangents(data: &[u8]) {
    let mut m = mesh_from(data);
    if let Err(e) = m.validate() {
        return one_line(&e.to_string());
    }
    let mikk = data.first().is_some_and(|b| b % 2 == 0);
    tessera_mesh::tangents::generate(
        &mut m,
        if mikk {
            tessera_mesh::tangents::Method::Mikktspace
        } else {
            tessera_mesh::tangents::Method::Lecture
        },
    );
    for t in &m.tangents {
        assert!(t.is_finite() && t.w.abs() == 1.0, "{t}");
    }
}

/// Simplification and a small bake of a mesh onto its own simplification.
pub fn simplify_and_bake(data: &[u8]) {
    let m = mesh_from(data);
    let ratio = 0.05 + (data.get(1).copied().unwrap_or(128) as f32 / 255.0) * 0.95;
    let desc = tessera_bake::SimplifyDesc {
        target: tessera_bake::Target::Ratio(ratio),
        ..Default::default()
    };
    let low = match tessera_bake::simplify(&m, &desc) {
        Ok(s) => s.mesh,
        Err(e) => return one_line(&e.to_string()),
    };
    let high = match tessera_bake::HighMesh::new(m, Vec::new()) {
        Ok(h) => h,
        Err(e) => return one_line(&e.to_string()),
    };
    let bake = tessera_bake::BakeDesc {
        size: 16,
        padding: 2,
        ao_rays: 4,
        ..Default::default()
    };
    match tessera_bake::bake(&high, &low, &bake, &|_| {}) {
        Ok(b) => assert!(b
            .normals
            .iter()
            .all(|n| n.is_finite() && (n.length() - 1.0).abs() < 1e-3)),
        Err(e) => one_line(&e.to_string()),
    }
}
