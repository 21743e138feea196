//! Morph targets and skins at rest (issue "Real glTF assets"): a file's default morph weights
//! and its skin's joint pose move the vertices as glTF defines, on hand-built files whose
//! expected positions are worked out by hand.

use base64::Engine as _;
use glam::Vec3;
use tessera_mesh::gltf::{load, Limits};

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A file whose one buffer is `data` (views given as `(offset, length)`), plus `rest`.
fn file(dir: &std::path::Path, data: &[u8], views: &[(usize, usize)], rest: &str) -> std::path::PathBuf {
    let b64 = base64::engine::general_purpose::STANDARD.encode(data);
    let views: Vec<String> = views
        .iter()
        .map(|(o, l)| format!(r#"{{"buffer":0,"byteOffset":{o},"byteLength":{l}}}"#))
        .collect();
    let text = format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{b64}"}}],"bufferViews":[{}],{rest}}}"#,
        data.len(),
        views.join(",")
    );
    let p = dir.join("f.gltf");
    std::fs::write(&p, text).unwrap();
    p
}

const TRIANGLE: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];

fn near(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

#[test]
fn morph_targets_take_the_node_weights_else_the_mesh_weights() {
    let dir = tempfile::tempdir().unwrap();
    let delta = [0.0f32, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0];
    let mut data = f32s(&TRIANGLE);
    data.extend(f32s(&delta));
    let rest = |node_weights: &str| {
        format!(
            r#""accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},{{"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"targets":[{{"POSITION":1}}]}}],"weights":[0.5]}}],
            "nodes":[{{"mesh":0{node_weights}}}],"scenes":[{{"nodes":[0]}}],"scene":0"#
        )
    };
    for (node_weights, w) in [("", 0.5f32), (r#","weights":[0.25]"#, 0.25), (r#","weights":[0]"#, 0.0)] {
        let p = file(dir.path(), &data, &[(0, 36), (36, 36)], &rest(node_weights));
        let s = load(&p, Limits::default()).unwrap();
        // Without normals the primitive is flat-shaded: one vertex per corner, in order.
        let top = s.mesh.positions[2];
        assert!(near(top, Vec3::new(0.0, 1.0 + w, 2.0 * w)), "weight {w}: {top}");
        assert!(near(s.mesh.positions[0], Vec3::ZERO) && near(s.mesh.positions[1], Vec3::X));
        assert!(
            s.warnings.iter().all(|l| !l.contains("morph")),
            "morph targets are drawn, not warned about: {:?}",
            s.warnings
        );
    }
}

#[test]
fn skins_put_vertices_where_their_joints_rest_and_ignore_the_skinned_node() {
    let dir = tempfile::tempdir().unwrap();
    // JOINTS_0 as unsigned bytes, WEIGHTS_0 as floats: vertex 0 on joint 0, vertex 1 on joint 1,
    // vertex 2 half on each.
    let joints: [u8; 12] = [0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0];
    let weights = [1.0f32, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.5, 0.5, 0.0, 0.0];
    // Inverse bind matrices: joint 0 identity; joint 1 bound at x = 1, so its rest at
    // (1, 2, 0) moves its vertices by (0, 2, 0).
    let mut ibm = vec![
        1.0f32, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];
    ibm.extend([
        1.0f32, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 1.0,
    ]);
    let mut data = f32s(&TRIANGLE);
    data.extend(joints);
    data.extend(f32s(&weights));
    data.extend(f32s(&ibm));
    let p = file(
        dir.path(),
        &data,
        &[(0, 36), (36, 12), (48, 48), (96, 128)],
        r#""accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
        {"bufferView":1,"componentType":5121,"count":3,"type":"VEC4"},
        {"bufferView":2,"componentType":5126,"count":3,"type":"VEC4"},
        {"bufferView":3,"componentType":5126,"count":2,"type":"MAT4"}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0,"JOINTS_0":1,"WEIGHTS_0":2}}]}],
        "skins":[{"inverseBindMatrices":3,"joints":[1,2]}],
        "nodes":[{"mesh":0,"skin":0,"translation":[5,0,0]},{"children":[2]},{"translation":[1,2,0]}],
        "scenes":[{"nodes":[0,1]}],"scene":0"#,
    );
    let s = load(&p, Limits::default()).unwrap();
    let got = &s.mesh.positions;
    assert!(near(got[0], Vec3::ZERO), "{got:?}");
    assert!(near(got[1], Vec3::new(1.0, 2.0, 0.0)), "{got:?}");
    assert!(near(got[2], Vec3::new(0.0, 2.0, 0.0)), "{got:?}");
    assert!(s.warnings.iter().all(|l| !l.contains("skin")), "{:?}", s.warnings);
}

#[test]
fn a_joint_index_beyond_the_skin_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let joints: [u8; 12] = [0, 0, 0, 0, 7, 0, 0, 0, 0, 0, 0, 0];
    let weights = [1.0f32, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let mut data = f32s(&TRIANGLE);
    data.extend(joints);
    data.extend(f32s(&weights));
    let p = file(
        dir.path(),
        &data,
        &[(0, 36), (36, 12), (48, 48)],
        r#""accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
        {"bufferView":1,"componentType":5121,"count":3,"type":"VEC4"},
        {"bufferView":2,"componentType":5126,"count":3,"type":"VEC4"}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0,"JOINTS_0":1,"WEIGHTS_0":2}}]}],
        "skins":[{"joints":[1]}],
        "nodes":[{"mesh":0,"skin":0},{}],"scenes":[{"nodes":[0,1]}],"scene":0"#,
    );
    let e = load(&p, Limits::default()).unwrap_err().to_string();
    assert!(
        e.contains("JOINTS_0 of vertex 1 names joint 7, but the skin has 1 joints"),
        "{e}"
    );
}
