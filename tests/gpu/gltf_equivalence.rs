//! Quantized, instanced and vertex-coloured glTF meshes give the same image as their plain
//! float equivalents (issue "Real glTF assets"): each pair of files is written here, rendered
//! through the same scene, and compared with FLIP.

use crate::common;

use common::gltf_build::{bytes, gltf, F32, U16};
use common::Gpu;
use tessera::RenderOptions;

/// A 2 m quad in the XZ plane as floats, facing +Y.
fn float_quad(extra_material: &str, extra_attribute: &str, views: Vec<(Vec<u8>, Option<usize>)>) -> String {
    let pos = [-1.0f32, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 0.0, -1.0, -1.0, 0.0, -1.0];
    let nrm = [0.0f32, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let idx = [0u16, 1, 2, 0, 2, 3];
    let mut all = vec![
        (bytes(&pos, F32), None),
        (bytes(&nrm, F32), None),
        (bytes(&idx, U16), None),
    ];
    all.extend(views);
    gltf(
        &all,
        &format!(
            r#""accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,0,-1],"max":[1,0,1]}},
            {{"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"}},
            {{"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}}{extra_accessors}],
            "materials":[{{"pbrMetallicRoughness":{{"metallicFactor":0,"roughnessFactor":0.6{extra_material}}}}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1{extra_attribute}}},"indices":2,"material":0}}]}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0"#,
            extra_accessors = if extra_attribute.is_empty() {
                ""
            } else {
                r#",{"bufferView":3,"componentType":5126,"count":4,"type":"VEC4"}"#
            }
        ),
    )
}

fn render(gpu: &mut Gpu, dir: &std::path::Path, file: &str) -> image::RgbaImage {
    render_with(gpu, dir, file, "").0
}

/// Renders `file` with `extra` added to its object, and the pipelines used.
fn render_with(gpu: &mut Gpu, dir: &std::path::Path, file: &str, extra: &str) -> (image::RgbaImage, Vec<String>) {
    let text = format!(
        "[render]\nwidth = 160\nheight = 120\nambient = [0.2, 0.2, 0.2]\n[camera]\nposition = [1.5, 2.0, 2.5]\ntarget = [0, 0, 0]\n[[lights]]\ntype = \"directional\"\ndirection = [-0.3, -1, -0.4]\nintensity = 3\n[[objects]]\nmesh = \"gltf\"\npath = \"{file}\"\n{extra}\n"
    );
    let s = tessera::scene::Scene::parse(&dir.join("s.toml"), &text).unwrap();
    let f = gpu.render(&s, &RenderOptions::default());
    (common::srgb(&f).clone(), common::pipelines_used(&f))
}

#[test]
fn quantized_instanced_and_coloured_meshes_match_their_float_equivalents() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Quantized: u16 positions 0..2000 with a node scale of 0.001 and an offset, i8 normals.
    let qpos: [u16; 12] = [0, 0, 2000, 2000, 0, 2000, 2000, 0, 0, 0, 0, 0];
    let qnrm: [i8; 16] = [0, 127, 0, 0, 0, 127, 0, 0, 0, 127, 0, 0, 0, 127, 0, 0];
    let idx = [0u16, 1, 2, 0, 2, 3];
    let quantized = gltf(
        &[
            (bytes(&qpos, U16), None),
            (bytes(&qnrm, |x, o| o.push(x as u8)), Some(4)),
            (bytes(&idx, U16), None),
        ],
        r#""extensionsUsed":["KHR_mesh_quantization"],"extensionsRequired":["KHR_mesh_quantization"],
        "accessors":[{"bufferView":0,"componentType":5123,"count":4,"type":"VEC3","min":[0,0,0],"max":[2000,0,2000]},
        {"bufferView":1,"componentType":5120,"normalized":true,"count":4,"type":"VEC3"},
        {"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}],
        "materials":[{"pbrMetallicRoughness":{"metallicFactor":0,"roughnessFactor":0.6}}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1},"indices":2,"material":0}]}],
        "nodes":[{"mesh":0,"translation":[-1,0,-1],"scale":[0.001,0.001,0.001]}],"scenes":[{"nodes":[0]}],"scene":0"#,
    );
    std::fs::write(d.join("float.gltf"), float_quad("", "", vec![])).unwrap();
    std::fs::write(d.join("quantized.gltf"), quantized).unwrap();
    // Instanced: the quad three times by EXT_mesh_gpu_instancing, against three plain nodes.
    let base = float_quad("", "", vec![]);
    let t: [f32; 9] = [-2.2, 0.0, 0.0, 0.0, 0.3, 0.0, 2.2, 0.6, 0.0];
    let plain_nodes = r#""nodes":[{"mesh":0,"translation":[-2.2,0,0]},{"mesh":0,"translation":[0,0.3,0]},{"mesh":0,"translation":[2.2,0.6,0]}],"scenes":[{"nodes":[0,1,2]}]"#;
    std::fs::write(
        d.join("nodes.gltf"),
        base.replace(r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]"#, plain_nodes),
    )
    .unwrap();
    let instanced = float_quad("", "", vec![(bytes(&t, F32), None)])
        .replace(
            r#"{"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}],"#,
            r#"{"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"},{"bufferView":3,"componentType":5126,"count":3,"type":"VEC3"}],"#,
        )
        .replace(
            r#""nodes":[{"mesh":0}]"#,
            r#""extensionsUsed":["EXT_mesh_gpu_instancing"],"nodes":[{"mesh":0,"extensions":{"EXT_mesh_gpu_instancing":{"attributes":{"TRANSLATION":3}}}}]"#,
        );
    std::fs::write(d.join("instanced.gltf"), instanced).unwrap();
    // Vertex-coloured: a constant COLOR_0 against the same base colour factor.
    let c = [0.8f32, 0.3, 0.2, 1.0];
    let colors: Vec<f32> = (0..4).flat_map(|_| c).collect();
    std::fs::write(
        d.join("coloured.gltf"),
        float_quad("", r#","COLOR_0":3"#, vec![(bytes(&colors, F32), None)]),
    )
    .unwrap();
    std::fs::write(
        d.join("factor.gltf"),
        float_quad(r#","baseColorFactor":[0.8,0.3,0.2,1]"#, "", vec![]),
    )
    .unwrap();

    let mut gpu = Gpu::new();
    for (a, b, bound) in [
        ("float.gltf", "quantized.gltf", 0.002),
        ("nodes.gltf", "instanced.gltf", 0.0),
        ("factor.gltf", "coloured.gltf", 0.002),
    ] {
        let (ia, ib) = (render(&mut gpu, d, a), render(&mut gpu, d, b));
        let flip = tessera::accuracy::flip_mean(&ia, &ib);
        let covered = ia.pixels().filter(|p| p.0 != ia.get_pixel(0, 0).0).count();
        println!("{b} against {a}: FLIP mean {flip:.5} ({covered} pixels drawn)");
        assert!(covered > 160 * 120 / 10, "{a} is in view");
        assert!(flip <= bound, "{b} against {a}: FLIP {flip} over {bound}");
    }
    // Tessellated too: COLOR_0 rides through the patch stages (with a constant TEXCOORD_1).
    let tess = "tessellation = { mode = \"fixed\", level = 8 }";
    let (ia, _) = render_with(&mut gpu, d, "factor.gltf", tess);
    let (ib, used) = render_with(&mut gpu, d, "coloured.gltf", tess);
    assert!(
        used.iter()
            .any(|l| l.contains("/vertex_color/") && l.contains("/tessellated_")),
        "{used:?}"
    );
    let flip = tessera::accuracy::flip_mean(&ia, &ib);
    println!("coloured.gltf against factor.gltf, tessellated: FLIP mean {flip:.5}");
    assert!(
        flip <= 0.002,
        "tessellated coloured.gltf against factor.gltf: FLIP {flip}"
    );
    let (plain, _) = render_with(&mut gpu, d, "float.gltf", tess);
    let flip = tessera::accuracy::flip_mean(&plain, &ib);
    assert!(flip > 0.05, "tessellated: the colour must show (FLIP {flip})");
    // The comparisons can fail: a single plain quad is far from three, and white from red.
    for (a, b) in [("float.gltf", "instanced.gltf"), ("float.gltf", "coloured.gltf")] {
        let flip = tessera::accuracy::flip_mean(&render(&mut gpu, d, a), &render(&mut gpu, d, b));
        println!("{b} against {a} (must differ): FLIP mean {flip:.5}");
        assert!(flip > 0.05, "{b} looks like {a}: FLIP {flip}");
    }
    gpu.finish();
}
