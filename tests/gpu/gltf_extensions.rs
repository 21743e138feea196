//! The glTF material extensions that change shading (`KHR_materials_unlit`, `_ior`, `_specular`,
//! `_clearcoat`, `_pbrSpecularGlossiness`): the Khronos sample models that use them, each with a
//! golden and a check of what it is there to show, and small quads of our own that hold each
//! extension to its definition.

use crate::common;

use common::gltf_build::{bytes, gltf, F32, U16};
use common::{golden, shared_asset, Gpu, GOLDEN};
use tessera::scene::view::ViewDesc;
use tessera::{Frame, Pixels, RenderOptions};
use tessera_vk::ColorFormat;

fn view(gpu: &mut Gpu, rel: &str) -> Option<Frame> {
    let path = shared_asset(&format!("gltf/{rel}"))?;
    let desc = ViewDesc {
        width: 320,
        height: 240,
        azimuth_deg: 0.0,
        elevation_deg: 0.0,
        environment: tessera::scene::view::ViewEnvironment::None,
        ..Default::default()
    };
    let scene = tessera::scene::Scene::view(&path, &desc).unwrap_or_else(|e| panic!("{rel}: {e}"));
    Some(gpu.render(&scene, &RenderOptions::default()))
}

/// The mean colour of the pixels `keep` selects, and how many there are.
fn mean(img: &image::RgbaImage, keep: impl Fn(u32, u32, [u8; 4]) -> bool) -> ([f32; 3], usize) {
    let (mut s, mut n) = ([0.0f32; 3], 0);
    for (x, y, p) in img.enumerate_pixels() {
        if keep(x, y, p.0) {
            for (acc, v) in s.iter_mut().zip(p.0) {
                *acc += v as f32;
            }
            n += 1;
        }
    }
    (s.map(|v| v / n.max(1) as f32), n)
}

#[test]
fn the_models_once_refused_render_as_their_authors_meant() {
    let mut gpu = Gpu::new();
    // UnlitTest: two flat boxes, orange and blue, without shading: every pixel of each box is
    // one colour (the lights of `view` change nothing).
    if let Some(f) = view(&mut gpu, "UnlitTest/glTF/UnlitTest.gltf") {
        assert!(f.stats.objects.iter().all(|o| o.effects.contains(&"unlit".to_string())));
        let img = common::srgb(&f);
        for (name, pick) in [
            ("orange", (|p: [u8; 4]| p[0] > 200 && p[2] < 80) as fn([u8; 4]) -> bool),
            ("blue", |p: [u8; 4]| p[2] > 200 && p[0] < 80),
        ] {
            let px: Vec<[u8; 4]> = img.pixels().map(|p| p.0).filter(|&p| pick(p)).collect();
            assert!(px.len() > 5000, "{name}: {} pixels", px.len());
            for c in 0..3 {
                let (lo, hi) = (
                    px.iter().map(|p| p[c]).min().unwrap(),
                    px.iter().map(|p| p[c]).max().unwrap(),
                );
                assert!(hi - lo <= 2, "{name} is shaded: channel {c} spans {lo}..{hi}");
            }
        }
        golden("gltf_unlit", img, GOLDEN);
    }
    // SpecGlossVsMetalRough: the same bottle in both models, side by side (metal-rough left,
    // spec-gloss right, converted at load): the two halves look alike.
    if let Some(f) = view(&mut gpu, "SpecGlossVsMetalRough/glTF/SpecGlossVsMetalRough.gltf") {
        let img = common::srgb(&f);
        let bg = img.get_pixel(0, 0).0;
        let bottle = |p: [u8; 4]| (0..3).any(|c| (p[c] as i32 - bg[c] as i32).abs() > 30);
        let (l, nl) = mean(img, |x, y, p| x < 160 && y > 60 && bottle(p));
        let (r, nr) = mean(img, |x, y, p| x >= 160 && y > 60 && bottle(p));
        assert!(
            nl > 3000 && (nl as f32 / nr as f32 - 1.0).abs() < 0.1,
            "{nl} vs {nr} pixels"
        );
        for c in 0..3 {
            assert!(
                (l[c] - r[c]).abs() < 6.0,
                "channel {c}: metal-rough {l:?}, spec-gloss {r:?}"
            );
        }
        golden("gltf_spec_gloss_vs_metal_rough", img, GOLDEN);
    }
    // ClearCoatTest: a grid of base, coated and coat-only spheres-in-boxes; the coat adds
    // sharp highlights (checked on our own quads below), with its own normal map in the last row.
    if let Some(f) = view(&mut gpu, "ClearCoatTest/glTF/ClearCoatTest.gltf") {
        let names: Vec<&String> = f.stats.objects.iter().flat_map(|o| &o.effects).collect();
        for e in [
            "clearcoat",
            "clearcoat_texture",
            "clearcoat_roughness_texture",
            "clearcoat_normal_texture",
        ] {
            assert!(names.iter().any(|n| *n == e), "{e} not run: {names:?}");
        }
        golden("gltf_clearcoat", common::srgb(&f), GOLDEN);
    }
    gpu.finish();
}

/// A 2 m quad in the XY plane facing +Z, its material's JSON given.
fn quad(material: &str) -> String {
    let pos: [f32; 12] = [-1.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0, 0.0];
    let nrm: [f32; 12] = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
    let uv: [f32; 8] = [0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
    let idx: [u16; 6] = [0, 1, 2, 0, 2, 3];
    gltf(
        &[
            (bytes(&pos, F32), None),
            (bytes(&nrm, F32), None),
            (bytes(&uv, F32), None),
            (bytes(&idx, U16), None),
        ],
        &format!(
            r#""accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,-1,0],"max":[1,1,0]}},
            {{"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"}},
            {{"bufferView":2,"componentType":5126,"count":4,"type":"VEC2"}},
            {{"bufferView":3,"componentType":5123,"count":6,"type":"SCALAR"}}],
            "materials":[{material}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3,"material":0}}]}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0"#
        ),
    )
}

/// The quad seen head-on under a light from the eye (the mirror direction at the centre), on a
/// float target without tone mapping: the centre pixel's linear radiance, and the frame.
fn centre(gpu: &mut Gpu, material: &str) -> ([f32; 3], Frame) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("q.gltf"), quad(material)).unwrap();
    let text = "[render]\nwidth = 32\nheight = 32\nambient = [0, 0, 0]\n[camera]\nposition = [0, 0, 3]\ntarget = [0, 0, 0]\n[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\nintensity = 2\n[[objects]]\nmesh = \"gltf\"\npath = \"q.gltf\"\n";
    let scene = tessera::scene::Scene::parse(&dir.path().join("s.toml"), text).unwrap();
    let f = gpu.render(
        &scene,
        &RenderOptions {
            format: ColorFormat::Rgba32Float,
            ..Default::default()
        },
    );
    let Pixels::Float(img) = &f.pixels else { panic!() };
    assert!(
        img.pixels().all(|p| p.0.iter().all(|c| c.is_finite())),
        "{material}: a NaN reached a pixel"
    );
    let p = img.get_pixel(16, 16).0;
    ([p[0], p[1], p[2]], f)
}

const BLACK_GLOSSY: &str =
    r#""pbrMetallicRoughness":{"baseColorFactor":[0,0,0,1],"metallicFactor":0,"roughnessFactor":0.3}"#;

#[test]
fn ior_and_specular_set_the_dielectric_reflection() {
    let mut gpu = Gpu::new();
    // A black dielectric reflects only its specular lobe: head-on, F0 = ((n − 1)/(n + 1))².
    let at = |gpu: &mut Gpu, ext: &str| centre(gpu, &format!("{{{BLACK_GLOSSY}{ext}}}")).0;
    let core = at(&mut gpu, "");
    let ior = |gpu: &mut Gpu, n: f32| at(gpu, &format!(r#","extensions":{{"KHR_materials_ior":{{"ior":{n}}}}}"#));
    let (i1, i15, i24) = (ior(&mut gpu, 1.0), ior(&mut gpu, 1.5), ior(&mut gpu, 2.4));
    assert_eq!(i15, core, "IOR 1.5 is the core model");
    assert!(
        i1[0] < 1e-3 * core[0] + 1e-6,
        "IOR 1 reflects nothing head-on: {i1:?} vs {core:?}"
    );
    // F0 at 2.4 is 0.1696, 4.24× that at 1.5 (the lobe is the same, Fresnel at v·h = 1 is F0).
    let ratio = i24[0] / core[0];
    assert!((ratio - 0.1696 / 0.04).abs() < 0.05, "IOR 2.4 / 1.5: {ratio}");
    // KHR_materials_specular: weight 0 removes the lobe; a red colour factor tints it.
    let none = at(
        &mut gpu,
        r#","extensions":{"KHR_materials_specular":{"specularFactor":0}}"#,
    );
    assert_eq!(none, [0.0; 3], "specular weight 0");
    let red = at(
        &mut gpu,
        r#","extensions":{"KHR_materials_specular":{"specularColorFactor":[1,0.25,0.25]}}"#,
    );
    assert!(
        (red[0] - core[0]).abs() < 1e-4 * core[0].max(1.0) && (red[1] / core[1] - 0.25).abs() < 1e-3,
        "{red:?} vs {core:?}"
    );
    gpu.finish();
}

#[test]
fn clearcoat_adds_its_own_lobe_and_unlit_ignores_the_light() {
    let mut gpu = Gpu::new();
    // A rough black base has almost no highlight; a smooth coat (F0 0.04) adds a sharp one.
    let rough =
        r#""pbrMetallicRoughness":{"baseColorFactor":[0.2,0.05,0.02,1],"metallicFactor":0,"roughnessFactor":1}"#;
    let (base, f_base) = centre(&mut gpu, &format!("{{{rough}}}"));
    let (off, f_off) = centre(
        &mut gpu,
        &format!(r#"{{{rough},"extensions":{{"KHR_materials_clearcoat":{{"clearcoatFactor":0}}}}}}"#),
    );
    assert_eq!(base, off, "strength 0 is no coat");
    assert!(
        !f_off.stats.objects[0].effects.contains(&"clearcoat".to_string()),
        "strength 0 runs nothing"
    );
    assert!(!f_base.stats.objects[0]
        .effects
        .iter()
        .any(|e| e.starts_with("clearcoat")));
    let (coated, f) = centre(
        &mut gpu,
        &format!(
            r#"{{{rough},"extensions":{{"KHR_materials_clearcoat":{{"clearcoatFactor":1,"clearcoatRoughnessFactor":0.05}}}}}}"#
        ),
    );
    assert!(f.stats.objects[0].effects.contains(&"clearcoat".to_string()));
    // The coat's lobe at its peak: D(1) V F0 · E · n·l with α = 0.0025, far above the base's.
    assert!(
        coated[2] > 20.0 * base[2].max(1e-3),
        "coated {coated:?} vs base {base:?}"
    );
    // The coat is colourless: it adds (almost) the same to each channel.
    let add = [0, 1, 2].map(|c| coated[c] - base[c] * (1.0 - 0.04));
    assert!((add[0] - add[2]).abs() < 0.02 * add[2], "{add:?}");
    // KHR_materials_unlit: the base colour exactly, whatever the light.
    let (unlit, f) = centre(
        &mut gpu,
        r#"{"pbrMetallicRoughness":{"baseColorFactor":[0.5,0.25,0.125,1]},"extensions":{"KHR_materials_unlit":{}}}"#,
    );
    assert_eq!(unlit, [0.5, 0.25, 0.125]);
    assert_eq!(f.stats.objects[0].effects.iter().filter(|e| *e == "unlit").count(), 1);
    gpu.finish();
}

/// Specular-glossiness factors, converted at load, shade as the metallic-roughness material
/// they describe: a dielectric and a metal, each written both ways.
#[test]
fn spec_gloss_factors_shade_as_their_metal_rough_equivalent() {
    let mut gpu = Gpu::new();
    for (mr, sg) in [
        (
            r#"{"pbrMetallicRoughness":{"baseColorFactor":[0.6,0.3,0.1,1],"metallicFactor":0,"roughnessFactor":0.4}}"#,
            // Dielectric: specular 0.04, diffuse = base (1 − 0.04) / (1 − 0.04), glossiness 0.6.
            r#"{"extensions":{"KHR_materials_pbrSpecularGlossiness":{"diffuseFactor":[0.6,0.3,0.1,1],"specularFactor":[0.04,0.04,0.04],"glossinessFactor":0.6}}}"#,
        ),
        (
            r#"{"pbrMetallicRoughness":{"baseColorFactor":[0.95,0.64,0.54,1],"metallicFactor":1,"roughnessFactor":0.25}}"#,
            r#"{"extensions":{"KHR_materials_pbrSpecularGlossiness":{"diffuseFactor":[0,0,0,1],"specularFactor":[0.95,0.64,0.54],"glossinessFactor":0.75}}}"#,
        ),
    ] {
        let (a, _) = centre(&mut gpu, mr);
        let (b, _) = centre(&mut gpu, sg);
        for c in 0..3 {
            assert!((a[c] - b[c]).abs() <= 1e-3 * a[c].max(1.0), "{sg}: {b:?} vs {a:?}");
        }
    }
    gpu.finish();
}

/// A unit square's corners as one primitive of `mode` (glTF: 0 points, 1 lines, 2 line loop,
/// 3 line strip), coloured by COLOR_0 and a red base colour factor.
fn square_strokes(mode: u32) -> String {
    let pos: [f32; 12] = [-1.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0, 0.0];
    let col: [f32; 16] = [1.0; 16];
    gltf(
        &[(bytes(&pos, F32), None), (bytes(&col, F32), None)],
        &format!(
            r#""accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,-1,0],"max":[1,1,0]}},
            {{"bufferView":1,"componentType":5126,"count":4,"type":"VEC4"}}],
            "materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[1,0,0,1]}}}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"COLOR_0":1}},"mode":{mode},"material":0}}]}}],
            "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0"#
        ),
    )
}

/// Points and lines as the specification defines them: one pixel each, unlit base colour ×
/// COLOR_0; a line loop closes, a strip does not, LINES pairs its indices; and
/// MeshPrimitiveModes draws all seven of its primitives.
#[test]
fn points_and_lines_draw_as_the_spec_defines_them() {
    let dir = tempfile::tempdir().unwrap();
    let mut gpu = Gpu::new();
    let render = |gpu: &mut Gpu, mode: u32| {
        std::fs::write(dir.path().join("s.gltf"), square_strokes(mode)).unwrap();
        let text = "[render]\nwidth = 64\nheight = 64\nbackground = [0, 0, 0]\n[camera]\nposition = [0, 0, 4]\ntarget = [0, 0, 0]\nfov_y_deg = 40\n[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n[[objects]]\nmesh = \"gltf\"\npath = \"s.gltf\"\n";
        let scene = tessera::scene::Scene::parse(&dir.path().join("s.toml"), text).unwrap();
        let f = gpu.render(&scene, &RenderOptions::default());
        (common::srgb(&f).clone(), f.stats.objects.clone())
    };
    let red = |img: &image::RgbaImage| {
        img.pixels()
            .filter(|p| p.0[0] > 200 && p.0[1] < 30 && p.0[2] < 30)
            .count()
    };
    // The left edge (x = −1) is the loop's closing segment: column 32·(1 − 1/(4·tan 20°)) ≈ 10.
    let left_edge = |img: &image::RgbaImage| {
        (20..44)
            .filter(|&y| (6..15).any(|x| img.get_pixel(x, y).0[0] > 200))
            .count()
    };
    let (points, e) = render(&mut gpu, 0);
    assert!(
        e[0].effects.contains(&"points".to_string()) && e[0].effects.contains(&"unlit".to_string()),
        "{e:?}"
    );
    assert!(
        (4..=16).contains(&red(&points)),
        "four one-pixel points: {}",
        red(&points)
    );
    let (lines, _) = render(&mut gpu, 1);
    let (strip, _) = render(&mut gpu, 3);
    let (looped, e) = render(&mut gpu, 2);
    assert!(e[0].effects.contains(&"lines".to_string()));
    assert!(left_edge(&looped) > 15, "the loop closes: {}", left_edge(&looped));
    assert_eq!(left_edge(&strip), 0, "a strip does not close");
    // LINES pairs (0, 1) and (2, 3): the bottom and top edges only.
    assert_eq!(left_edge(&lines), 0);
    assert!(
        red(&lines) < red(&strip) && red(&strip) < red(&looped),
        "{} {} {}",
        red(&lines),
        red(&strip),
        red(&looped)
    );
    if let Some(f) = view(&mut gpu, "MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf") {
        let prims: Vec<&str> = f
            .stats
            .objects
            .iter()
            .map(|o| {
                ["points", "lines"]
                    .into_iter()
                    .find(|k| o.effects.iter().any(|e| e == k))
                    .unwrap_or("triangles")
            })
            .collect();
        assert_eq!(prims.iter().filter(|p| **p == "points").count(), 1, "{prims:?}");
        assert_eq!(prims.iter().filter(|p| **p == "lines").count(), 3, "{prims:?}");
        assert_eq!(prims.len(), 7, "{prims:?}");
        golden("gltf_mesh_primitive_modes", common::srgb(&f), GOLDEN);
    }
    gpu.finish();
}
