//! Real glTF files as their authors meant them, through `tessera view`'s scene
//! (`Scene::view`): a golden of each shared Khronos sample model, and what each model is there
//! to test where Tessera already honours it. Tone mapping is checked on its own numbers.

use crate::common;

use common::{golden, parse, shared_asset, Gpu, GOLDEN};
use tessera::scene::view::ViewDesc;
use tessera::{Pixels, RenderOptions};
use tessera_vk::ColorFormat;

/// Red marks (the ✗ that TextureSettingsTest draws where a sampler is wrong).
fn red(img: &image::RgbaImage) -> usize {
    img.pixels()
        .filter(|p| p.0[0] > 180 && p.0[1] < 80 && p.0[2] < 80)
        .count()
}

#[test]
fn shared_models_render_as_their_authors_meant() {
    let models = [
        ("DamagedHelmet/glTF/DamagedHelmet.gltf", "gltf_damaged_helmet", 30.0),
        ("Avocado/glTF-Quantized/Avocado.gltf", "gltf_avocado_quantized", 30.0),
        (
            "TextureSettingsTest/glTF/TextureSettingsTest.gltf",
            "gltf_texture_settings",
            0.0,
        ),
        (
            "TextureTransformTest/glTF/TextureTransformTest.gltf",
            "gltf_texture_transform",
            0.0,
        ),
        (
            "EmissiveStrengthTest/glTF/EmissiveStrengthTest.gltf",
            "gltf_emissive_strength",
            0.0,
        ),
        (
            "SimpleInstancing/glTF/SimpleInstancing.gltf",
            "gltf_simple_instancing",
            30.0,
        ),
        (
            "NormalTangentTest/glTF/NormalTangentTest.gltf",
            "gltf_normal_tangent_back",
            200.0,
        ),
        (
            "BoxVertexColors/glTF/BoxVertexColors.gltf",
            "gltf_box_vertex_colors",
            30.0,
        ),
        (
            "AlphaBlendModeTest/glTF/AlphaBlendModeTest.gltf",
            "gltf_alpha_blend_modes",
            0.0,
        ),
    ];
    let mut gpu = Gpu::new();
    for (rel, name, azimuth) in models {
        let Some(path) = shared_asset(&format!("gltf/{rel}")) else {
            continue;
        };
        let desc = ViewDesc {
            width: 320,
            height: 240,
            azimuth_deg: azimuth,
            elevation_deg: if azimuth == 0.0 { 0.0 } else { 20.0 },
            camera: None,
            limits: Default::default(),
            debug_view: None,
            // These goldens keep the uniform ambient (the look before image-based lighting);
            // tests/gpu/environment.rs has the helmet under `view`'s default sky.
            environment: tessera::scene::view::ViewEnvironment::None,
        };
        let scene = tessera::scene::Scene::view(&path, &desc).unwrap_or_else(|e| panic!("{e}"));
        let f = gpu.render(&scene, &RenderOptions::default());
        let img = common::srgb(&f);
        if name == "gltf_texture_settings" || name == "gltf_alpha_blend_modes" {
            // Every test shows its pass state: no red ✗ is left (AlphaBlendModeTest hides its
            // ✗ marks behind alpha that only blending and the cutoffs remove).
            assert_eq!(red(img), 0, "{name} shows a ✗");
        }
        if name == "gltf_box_vertex_colors" {
            // COLOR_0 is drawn: the white box shows its colour ramps (saturated reds and blues).
            let vivid = img
                .pixels()
                .filter(|p| {
                    let (mx, mn) = (p.0[..3].iter().max().unwrap(), p.0[..3].iter().min().unwrap());
                    mx - mn > 120
                })
                .count();
            assert!(vivid > 2000, "{vivid} vivid pixels");
        }
        if name == "gltf_simple_instancing" {
            // 125 instances drawn, not one: the cubes cover a good part of the view.
            let bg = img.get_pixel(0, 0).0;
            let covered = img
                .pixels()
                .filter(|p| (0..3).any(|c| (p.0[c] as i32 - bg[c] as i32).abs() > 30))
                .count();
            assert!(covered > 320 * 240 / 10, "{covered} pixels of cubes");
        }
        golden(name, img, GOLDEN);
    }
    gpu.finish();
}

#[test]
fn tone_mapping_follows_its_curves() {
    // A flat, unlit quad of emissive colour e, seen head-on, on a float target.
    let at = |e: f32, tone: &str| -> f32 {
        let mut gpu = Gpu::new();
        let s = parse(&format!(
            "[render]\nwidth = 8\nheight = 8\n{tone}\n[camera]\nposition = [0, 0, 1]\ntarget = [0, 0, 0]\n[materials.m]\ndiffuse = [0, 0, 0]\nspecular = [0, 0, 0]\nambient = [0, 0, 0]\nemissive = [{e}, {e}, {e}]\n[[objects]]\nmesh = \"quad\"\nsize = [4, 4]\nrotation_deg = [90, 0, 0]\nmaterial = \"m\"\n"
        ));
        let f = gpu.render(
            &s,
            &RenderOptions {
                format: ColorFormat::Rgba32Float,
                ..Default::default()
            },
        );
        let Pixels::Float(img) = &f.pixels else { panic!() };
        let v = img.get_pixel(4, 4).0[0];
        drop(f);
        gpu.finish();
        v
    };
    // None: exactly the shaded value, unclamped on a float target; exposure scales it.
    assert_eq!(at(4.0, ""), 4.0);
    assert_eq!(at(0.5, "exposure = 2.0"), 1.0);
    // Khronos PBR Neutral: a 0.04 toe below 0.76, then compression below 1.
    assert!((at(0.5, "tone_map = \"khronos_neutral\"") - 0.46).abs() < 1e-6);
    let high = at(4.0, "tone_map = \"khronos_neutral\"");
    assert!(high > 0.9 && high < 1.0, "{high}");
    // ACES (Narkowicz): 0.5 → 0.5·(1.285)/(0.5·1.805 + 0.14) = 0.6163…
    let a = at(0.5, "tone_map = \"aces\"");
    assert!((a - 0.5 * 1.285 / (0.5 * 1.805 + 0.14)).abs() < 1e-5, "{a}");
    let e = tessera::scene::Scene::parse(
        &common::repo().join("assets/scenes/x.toml"),
        "[render]\ntone_map = \"filmic\"\n[camera]\nposition = [0, 0, 1]\ntarget = [0, 0, 0]\n[materials.m]\n[[objects]]\nmesh = \"quad\"\nmaterial = \"m\"\n",
    )
    .unwrap_err();
    assert_eq!(e.key, "render.tone_map", "{e}");
}

/// A flat glTF quad (two triangles) whose material carries `texture`'s extension JSON.
fn quad_gltf(material_extensions: &str) -> String {
    use base64::Engine as _;
    let pos: [f32; 12] = [-1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 0.0, -1.0, -1.0, 0.0, -1.0];
    let nrm: [f32; 12] = [0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    let uv: [f32; 8] = [0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
    let idx: [u16; 6] = [0, 1, 2, 0, 2, 3];
    let mut buf: Vec<u8> = Vec::new();
    for f in pos.iter().chain(&nrm).chain(&uv) {
        buf.extend_from_slice(&f.to_le_bytes());
    }
    for i in idx {
        buf.extend_from_slice(&i.to_le_bytes());
    }
    let b64 = base64::engine::general_purpose::STANDARD.encode(&buf);
    format!(
        r#"{{"asset":{{"version":"2.0"}},"extensionsUsed":["KHR_materials_displacement"],
        "buffers":[{{"byteLength":{len},"uri":"data:application/octet-stream;base64,{b64}"}}],
        "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":48}},
                       {{"buffer":0,"byteOffset":96,"byteLength":32}},{{"buffer":0,"byteOffset":128,"byteLength":12}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,0,-1],"max":[1,0,1]}},
                     {{"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"}},
                     {{"bufferView":2,"componentType":5126,"count":4,"type":"VEC2"}},
                     {{"bufferView":3,"componentType":5123,"count":6,"type":"SCALAR"}}],
        "images":[{{"uri":"cliff16.png"}}],"textures":[{{"source":0}}],
        "materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.7,0.7,0.7,1],"metallicFactor":0,"roughnessFactor":0.6}}{material_extensions}}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3,"material":0}}]}}],
        "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        len = buf.len()
    )
}

#[test]
fn gltf_materials_can_call_for_displacement() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        common::repo().join("tests/hard_cases/cliff16.png"),
        dir.path().join("cliff16.png"),
    )
    .unwrap();
    let ext = r#","extensions":{"KHR_materials_displacement":{"displacementGeometryTexture":{"index":0},"displacementGeometryFactor":0.4,"displacementGeometryOffset":-0.1}}"#;
    std::fs::write(dir.path().join("displaced.gltf"), quad_gltf(ext)).unwrap();
    std::fs::write(dir.path().join("plain.gltf"), quad_gltf("")).unwrap();
    let scene = |object: &str| {
        let text = format!(
            "[render]\nwidth = 160\nheight = 120\n[camera]\nposition = [1.6, 1.8, 2.2]\ntarget = [0, 0.1, 0]\n[[lights]]\ntype = \"directional\"\ndirection = [-0.3, -1, -0.5]\nintensity = 3\n[[objects]]\nmesh = \"gltf\"\n{object}\n"
        );
        tessera::scene::Scene::parse(&dir.path().join("s.toml"), &text).unwrap()
    };
    let tess = "tessellation = { mode = \"fixed\", level = 16 }";
    let mut gpu = Gpu::new();
    // The draft extension: d = 0.4 · h − 0.1, on a tessellated object.
    let by_ext = gpu.render(
        &scene(&format!("path = \"displaced.gltf\"\n{tess}")),
        &RenderOptions::default(),
    );
    assert!(by_ext.stats.objects[0].effects.contains(&"displacement".to_string()));
    // The same from the scene: height on the object, scale 0.4 and midlevel 0.25 (= 0.1 / 0.4).
    let by_scene = gpu.render(
        &scene(&format!(
            "path = \"plain.gltf\"\nheight = \"cliff16.png\"\nheight_scale = 0.4\nmidlevel = 0.25\n{tess}"
        )),
        &RenderOptions::default(),
    );
    assert_eq!(
        common::srgb(&by_ext).as_raw(),
        common::srgb(&by_scene).as_raw(),
        "the extension and the scene keys displace alike"
    );
    // Undisplaced, the block is gone; untessellated, the extension only warns.
    let flat = gpu.render(&scene("path = \"plain.gltf\""), &RenderOptions::default());
    let flip = tessera::accuracy::flip_mean(common::srgb(&flat), common::srgb(&by_ext));
    assert!(flip > 0.02, "displacement changes the picture: FLIP {flip}");
    let untessellated = gpu.render(&scene("path = \"displaced.gltf\""), &RenderOptions::default());
    assert!(
        untessellated
            .stats
            .prepared
            .warnings
            .iter()
            .any(|w| w.contains("give the object a tessellation table")),
        "{:?}",
        untessellated.stats.prepared.warnings
    );
    gpu.finish();
}

/// `tessera view --camera N` looks through the file's own camera: the image equals a scene
/// whose camera is written out by hand at the same place, and the framed view differs.
#[test]
fn view_looks_through_the_files_own_camera() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("cam.gltf");
    // quad_gltf's 2 m quad lies in the XZ plane facing +Y; a camera 3 m in front of it and 1 m
    // up, tilted down 18°.
    let text = quad_gltf("").replacen(
        r#""nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]"#,
        r#""cameras":[{"type":"perspective","perspective":{"yfov":0.6,"znear":0.05,"zfar":40}}],
        "nodes":[{"mesh":0},{"translation":[0,1,3],"rotation":[-0.156434,0,0,0.987688],"camera":0}],
        "scenes":[{"nodes":[0,1]}]"#,
        1,
    );
    assert!(
        text.contains("cameras"),
        "the quad's node list changed; update this test"
    );
    std::fs::write(&model, text).unwrap();
    let desc = ViewDesc {
        width: 160,
        height: 120,
        camera: Some(0),
        ..Default::default()
    };
    let through = tessera::scene::Scene::view(&model, &desc).unwrap();
    let c = &through.camera;
    assert!(
        (c.position - glam::DVec3::new(0.0, 1.0, 3.0)).length() < 1e-6,
        "{:?}",
        c.position
    );
    assert!((c.fov_y_deg - 0.6f32.to_degrees()).abs() < 1e-4 && c.near == 0.05 && c.far == 40.0);
    // −18° about X: forward (0, −sin 18°, −cos 18°), up (0, cos 18°, −sin 18°).
    let (s, co) = (18f64.to_radians().sin(), 18f64.to_radians().cos());
    assert!(((c.target - c.position) - glam::DVec3::new(0.0, -s, -co)).length() < 1e-5);
    assert!((c.up.unwrap().as_dvec3() - glam::DVec3::new(0.0, co, -s)).length() < 1e-5);
    let mut by_hand = tessera::scene::Scene::view(&model, &ViewDesc { camera: None, ..desc }).unwrap();
    let framed = by_hand.camera;
    by_hand.camera = *c;
    let mut gpu = Gpu::new();
    let a = common::srgb(&gpu.render(&through, &RenderOptions::default())).clone();
    let b = common::srgb(&gpu.render(&by_hand, &RenderOptions::default())).clone();
    assert_eq!(tessera::accuracy::flip_mean(&a, &b), 0.0);
    by_hand.camera = framed;
    let f = common::srgb(&gpu.render(&by_hand, &RenderOptions::default())).clone();
    let d = tessera::accuracy::flip_mean(&a, &f);
    assert!(d > 0.02, "the file's camera and the framed one see alike: FLIP {d}");
    gpu.finish();
}
