//! Real glTF files as their authors meant them, through `tessera view`'s scene
//! (`Scene::view`): a golden of each shared Khronos sample model, and what each model is there
//! to test where Tessera already honours it. Tone mapping is checked on its own numbers.

mod common;

use common::{golden, parse, shared_asset, Gpu, GOLDEN};
use tessera::offscreen::{Pixels, RenderOptions};
use tessera::scene::view::ViewDesc;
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
        };
        let scene = tessera::Scene::view(&path, &desc).unwrap_or_else(|e| panic!("{e}"));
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
