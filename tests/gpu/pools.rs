//! Descriptor pools are sized from the set layouts (`tessera_pipelines::layouts::pool_sizes`):
//! a glTF scene with 64 materials, each using every texture slot (base colour, normal,
//! emissive, metallic-roughness, occlusion, and a height map displacing it), allocates its 64
//! material sets and draws every one of them.

use crate::common;

use common::gltf_build::{bytes, gltf, F32, U16};
use common::Gpu;
use tessera::RenderOptions;

const N: usize = 8; // 8 × 8 quads, one material each

fn write_png(dir: &std::path::Path, name: &str, rgb: [u8; 3]) {
    let img = image::RgbImage::from_fn(8, 8, |x, y| {
        let k = ((x + y) % 2) as u8 * 16;
        image::Rgb([
            rgb[0].saturating_sub(k),
            rgb[1].saturating_sub(k),
            rgb[2].saturating_sub(k),
        ])
    });
    img.save(dir.join(name)).unwrap();
}

fn write_scene(dir: &std::path::Path) -> tessera::scene::Scene {
    write_png(dir, "base.png", [230, 230, 230]);
    write_png(dir, "normal.png", [128, 128, 255]);
    write_png(dir, "emissive.png", [40, 40, 40]);
    write_png(dir, "mr.png", [0, 200, 30]);
    write_png(dir, "ao.png", [255, 255, 255]);
    write_png(dir, "height.png", [128, 128, 128]);
    // One quad per material, in an 8 × 8 grid on the XY plane facing +Z.
    let (mut pos, mut nrm, mut uv, mut idx) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for q in 0..N * N {
        let (x, y) = ((q % N) as f32 * 0.25 - 1.0, (q / N) as f32 * 0.25 - 1.0);
        for (dx, dy) in [(0.0, 0.0), (0.2, 0.0), (0.2, 0.2), (0.0, 0.2)] {
            pos.extend([x + dx, y + dy, 0.0]);
            nrm.extend([0.0, 0.0, 1.0f32]);
            uv.extend([dx * 5.0, 1.0 - dy * 5.0]);
        }
        let b = 0u16; // each primitive indexes its own four vertices
        idx.extend([b, b + 1, b + 2, b, b + 2, b + 3]);
    }
    let views = [
        (bytes(&pos, F32), None),
        (bytes(&nrm, F32), None),
        (bytes(&uv, F32), None),
        (bytes(&idx, U16), None),
    ];
    let mut accessors = Vec::new();
    let mut prims = Vec::new();
    let mut materials = Vec::new();
    for q in 0..N * N {
        let a = accessors.len();
        let (x, y) = ((q % N) as f32 * 0.25 - 1.0, (q / N) as f32 * 0.25 - 1.0);
        accessors.push(format!(
            r#"{{"bufferView":0,"byteOffset":{},"componentType":5126,"count":4,"type":"VEC3","min":[{x},{y},0],"max":[{},{},0]}}"#,
            q * 48,
            x + 0.2,
            y + 0.2
        ));
        accessors.push(format!(
            r#"{{"bufferView":1,"byteOffset":{},"componentType":5126,"count":4,"type":"VEC3"}}"#,
            q * 48
        ));
        accessors.push(format!(
            r#"{{"bufferView":2,"byteOffset":{},"componentType":5126,"count":4,"type":"VEC2"}}"#,
            q * 32
        ));
        accessors.push(format!(
            r#"{{"bufferView":3,"byteOffset":{},"componentType":5123,"count":6,"type":"SCALAR"}}"#,
            q * 12
        ));
        prims.push(format!(
            r#"{{"attributes":{{"POSITION":{a},"NORMAL":{},"TEXCOORD_0":{}}},"indices":{},"material":{q}}}"#,
            a + 1,
            a + 2,
            a + 3
        ));
        // Distinct factors make 64 distinct materials.
        let (r, g) = ((q % N) as f32 / N as f32, (q / N) as f32 / N as f32);
        materials.push(format!(
            r#"{{"pbrMetallicRoughness":{{"baseColorFactor":[{r},{g},0.5,1],"baseColorTexture":{{"index":0}},"metallicRoughnessTexture":{{"index":3}},"roughnessFactor":0.7}},"normalTexture":{{"index":1}},"emissiveTexture":{{"index":2}},"emissiveFactor":[0.1,0.1,0.1],"occlusionTexture":{{"index":4}}}}"#
        ));
    }
    let rest = format!(
        r#""accessors":[{}],"meshes":[{{"primitives":[{}]}}],"materials":[{}],"images":[{{"uri":"base.png"}},{{"uri":"normal.png"}},{{"uri":"emissive.png"}},{{"uri":"mr.png"}},{{"uri":"ao.png"}}],"textures":[{{"source":0}},{{"source":1}},{{"source":2}},{{"source":3}},{{"source":4}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0"#,
        accessors.join(","),
        prims.join(","),
        materials.join(",")
    );
    std::fs::write(dir.join("many.gltf"), gltf(&views, &rest)).unwrap();
    let text = r#"
[render]
width = 256
height = 256
background = [1.0, 0.0, 1.0]
[camera]
position = [0.0, 0.0, 3.0]
target = [0.0, 0.0, 0.0]
[[lights]]
position = [0.0, 0.0, 3.0]
intensity = 9
[[objects]]
mesh = "gltf"
path = "many.gltf"
height = "height.png"
height_scale = 0.01
tessellation = { mode = "fixed", level = 2, domain = "triangles" }
"#;
    tessera::scene::Scene::parse(&dir.join("many.toml"), text).unwrap()
}

#[test]
fn sixty_four_materials_with_every_texture_slot_allocate_and_draw() {
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    let scene = write_scene(dir.path());
    let f = gpu.render(&scene, &RenderOptions::default());
    let img = common::srgb(&f);
    // Every quad is drawn: the pixel at its centre is not the background.
    let mut drawn = 0;
    let mut colours = std::collections::HashSet::new();
    for q in 0..N * N {
        let (x, y) = ((q % N) as f32 * 0.25 - 0.9, (q / N) as f32 * 0.25 - 0.9);
        // The camera looks down −Z from 3 m with a 45° field of view (the default).
        let half = 3.0 * (22.5f32).to_radians().tan();
        let (px, py) = (((x / half) * 0.5 + 0.5) * 256.0, ((-y / half) * 0.5 + 0.5) * 256.0);
        let p = img.get_pixel(px as u32, py as u32).0;
        if p[..3] != [255, 0, 255] {
            drawn += 1;
            colours.insert([p[0], p[1], p[2]]);
        }
    }
    img.save("target/pools-64-materials.png").ok();
    println!("{drawn} of 64 quads drawn, {} distinct centre colours", colours.len());
    assert_eq!(drawn, 64);
    assert!(
        colours.len() >= 48,
        "{} distinct colours: the materials did not all bind",
        colours.len()
    );
    gpu.finish();
}
