//! Every glTF texture slot reads its own `texCoord` set through its own `KHR_texture_transform`
//! (issue "Real glTF assets"): a file that asks for a set and a transform renders like one whose
//! UVs were transformed beforehand, two slots on different sets render like the same file with
//! the sets swapped, and a normal map read through a rotation is lit like one on rotated UVs.

use crate::common;

use std::path::Path;

use common::gltf_build::{bytes, gltf, F32, U16};
use common::Gpu;
use tessera::RenderOptions;

/// The quad's corners and its two UV sets (not related by any one affine map).
const POS: [f32; 12] = [-1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 0.0, -1.0, -1.0, 0.0, -1.0];
const UV0: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
const UV1: [[f32; 2]; 4] = [[0.2, 0.9], [0.7, 0.8], [0.8, 0.1], [0.1, 0.3]];

/// A KHR_texture_transform and the same map applied on the CPU.
struct Xf {
    offset: [f32; 2],
    rotation: f32,
    scale: [f32; 2],
}

impl Xf {
    fn json(&self) -> String {
        format!(
            r#","extensions":{{"KHR_texture_transform":{{"offset":[{},{}],"rotation":{},"scale":[{},{}]}}}}"#,
            self.offset[0], self.offset[1], self.rotation, self.scale[0], self.scale[1]
        )
    }
    fn apply(&self, uv: [f32; 2]) -> [f32; 2] {
        let (s, c) = self.rotation.sin_cos();
        let (x, y) = (uv[0] * self.scale[0], uv[1] * self.scale[1]);
        [c * x + s * y + self.offset[0], -s * x + c * y + self.offset[1]]
    }
}

/// A quad with `uv0` and `uv1` as TEXCOORD_0 and TEXCOORD_1, images `a.png` (0) and `b.png` (1),
/// and `material` (the inside of its JSON object).
fn quad(uv0: [[f32; 2]; 4], uv1: [[f32; 2]; 4], material: &str) -> String {
    let nrm = [0.0f32, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let idx = [0u16, 1, 2, 0, 2, 3];
    let flat = |uv: [[f32; 2]; 4]| uv.iter().flatten().copied().collect::<Vec<f32>>();
    gltf(
        &[
            (bytes(&POS, F32), None),
            (bytes(&nrm, F32), None),
            (bytes(&idx, U16), None),
            (bytes(&flat(uv0), F32), None),
            (bytes(&flat(uv1), F32), None),
        ],
        &format!(
            r#""extensionsUsed":["KHR_texture_transform"],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,0,-1],"max":[1,0,1]}},
            {{"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"}},
            {{"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}},
            {{"bufferView":3,"componentType":5126,"count":4,"type":"VEC2"}},
            {{"bufferView":4,"componentType":5126,"count":4,"type":"VEC2"}}],
            "images":[{{"uri":"a.png"}},{{"uri":"b.png"}}],
            "textures":[{{"source":0}},{{"source":1}}],
            "materials":[{{{material}}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":3,"TEXCOORD_1":4}},"indices":2,"material":0}}]}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0"#
        ),
    )
}

fn render(gpu: &mut Gpu, dir: &Path, file: &str) -> (image::RgbaImage, Vec<String>) {
    render_with(gpu, dir, file, "")
}

/// Renders `file` with `extra` added to its object.
fn render_with(gpu: &mut Gpu, dir: &Path, file: &str, extra: &str) -> (image::RgbaImage, Vec<String>) {
    let text = format!(
        "[render]\nwidth = 160\nheight = 120\nambient = [0.3, 0.3, 0.3]\n[camera]\nposition = [0.0, 2.6, 1.6]\ntarget = [0, 0, 0]\n[[lights]]\ntype = \"directional\"\ndirection = [-0.8, -0.5, 0.3]\nintensity = 3\n[[objects]]\nmesh = \"gltf\"\npath = \"{file}\"\n{extra}\n"
    );
    let s = tessera::scene::Scene::parse(&dir.join("s.toml"), &text).unwrap();
    let frame = gpu.render(&s, &RenderOptions::default());
    (common::srgb(&frame).clone(), common::pipelines_used(&frame))
}

fn flip(gpu: &mut Gpu, dir: &Path, a: &str, b: &str) -> f64 {
    let (ia, _) = render(gpu, dir, a);
    let (ib, _) = render(gpu, dir, b);
    tessera::accuracy::flip_mean(&ia, &ib)
}

/// Two asymmetric images: colour ramps with a checker, and a normal map of tilted stripes.
fn write_images(dir: &Path) {
    image::RgbaImage::from_fn(64, 64, |x, y| {
        let check = ((x / 8 + y / 8) % 2) as u8;
        image::Rgba([(x * 4) as u8, (y * 4) as u8, 60 + 150 * check, 255])
    })
    .save(dir.join("a.png"))
    .unwrap();
    image::RgbaImage::from_fn(64, 64, |x, y| {
        // Stripes across u tilt the normal along x; the lower half tilts along y instead.
        let s = ((x as f32) * 0.5).sin() * 0.6;
        let (nx, ny) = if y < 32 { (s, 0.0) } else { (0.0, s) };
        let nz = (1.0 - nx * nx - ny * ny).sqrt();
        let e = |v: f32| ((v * 0.5 + 0.5) * 255.0).round() as u8;
        image::Rgba([e(nx), e(ny), e(nz), 255])
    })
    .save(dir.join("b.png"))
    .unwrap();
}

#[test]
fn each_texture_slot_reads_its_own_set_and_transform() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_images(d);
    let xf = Xf {
        offset: [0.1, -0.2],
        rotation: 0.6,
        scale: [1.5, 0.8],
    };
    let baked = UV1.map(|uv| xf.apply(uv));
    let pbr = r#""pbrMetallicRoughness":{"metallicFactor":0,"roughnessFactor":0.7,"#;
    let write = |name: &str, text: String| std::fs::write(d.join(name), text).unwrap();

    // 1. Base colour on TEXCOORD_1 through a transform, against set 0 holding the result.
    write(
        "set1_transform.gltf",
        quad(
            UV0,
            UV1,
            &format!(r#"{pbr}"baseColorTexture":{{"index":0,"texCoord":1{}}}}}"#, xf.json()),
        ),
    );
    write(
        "baked.gltf",
        quad(baked, UV1, &format!(r#"{pbr}"baseColorTexture":{{"index":0}}}}"#)),
    );
    // 2. Two slots on different sets, against the same with the sets swapped.
    let two = |base: u32, emissive: u32| {
        format!(
            r#"{pbr}"baseColorTexture":{{"index":0,"texCoord":{base}}}}},"emissiveTexture":{{"index":0,"texCoord":{emissive}}},"emissiveFactor":[0.3,0.3,0.3]"#
        )
    };
    write("base1_emissive0.gltf", quad(UV0, UV1, &two(1, 0)));
    write("base0_emissive1.gltf", quad(UV1, UV0, &two(0, 1)));
    write("both0.gltf", quad(UV0, UV1, &two(0, 0)));
    // 3. A normal map read through a rotation (tangents generated from the untransformed UVs),
    // against one on UVs rotated beforehand (tangents generated from those).
    let turn = |r: f32| Xf {
        offset: [0.3, 0.1],
        rotation: r,
        scale: [1.0, 1.0],
    };
    let nm = |extra: &str| format!(r#"{pbr}"baseColorFactor":[0.8,0.8,0.8,1]}},"normalTexture":{{"index":1{extra}}}"#);
    write("normal_rotated.gltf", quad(UV0, UV1, &nm(&turn(0.9).json())));
    write(
        "normal_baked.gltf",
        quad(UV0.map(|uv| turn(0.9).apply(uv)), UV1, &nm("")),
    );
    write(
        "normal_baked_other.gltf",
        quad(
            UV0.map(|uv| turn(0.9 + std::f32::consts::FRAC_PI_2).apply(uv)),
            UV1,
            &nm(""),
        ),
    );

    let mut gpu = Gpu::new();
    // The transformed files take the per-slot path; the baked one does not.
    let (_, used) = render(&mut gpu, d, "set1_transform.gltf");
    assert!(
        used.iter().any(|l| l.contains("/texture_transform/texcoord_1")),
        "{used:?}"
    );
    let (_, used) = render(&mut gpu, d, "baked.gltf");
    assert!(
        used.iter()
            .all(|l| !l.contains("texture_transform") && !l.contains("texcoord_1")),
        "{used:?}"
    );

    // lavapipe (Mesa 22.3): the transform on the GPU and on the CPU differ by float rounding in
    // the UVs only; 0.002 leaves room for a texel's filtering weight to move.
    for (a, b) in [
        ("baked.gltf", "set1_transform.gltf"),
        ("base0_emissive1.gltf", "base1_emissive0.gltf"),
        ("normal_baked.gltf", "normal_rotated.gltf"),
    ] {
        let f = flip(&mut gpu, d, a, b);
        println!("{b} against {a}: FLIP mean {f:.5}");
        assert!(f <= 0.002, "{b} against {a}: FLIP {f}");
    }
    // Tessellated: TEXCOORD_1 rides through the patch stages (with a constant COLOR_0).
    let tess = "tessellation = { mode = \"fixed\", level = 8 }";
    let (ia, _) = render_with(&mut gpu, d, "baked.gltf", tess);
    let (ib, used) = render_with(&mut gpu, d, "set1_transform.gltf", tess);
    assert!(
        used.iter()
            .any(|l| l.contains("/texcoord_1") && l.contains("/tessellated_")),
        "{used:?}"
    );
    let f = tessera::accuracy::flip_mean(&ia, &ib);
    println!("set1_transform.gltf against baked.gltf, tessellated: FLIP mean {f:.5}");
    assert!(f <= 0.002, "tessellated: FLIP {f}");
    // Negative controls: the set, the transform and the normal map's rotation each show.
    for (a, b) in [
        ("baked.gltf", "both0.gltf"),
        ("base1_emissive0.gltf", "both0.gltf"),
        ("normal_baked.gltf", "normal_baked_other.gltf"),
    ] {
        let f = flip(&mut gpu, d, a, b);
        println!("{b} against {a} (must differ): FLIP mean {f:.5}");
        assert!(f > 0.02, "{b} looks like {a}: FLIP {f}");
    }
    gpu.finish();
}
