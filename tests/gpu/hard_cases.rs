//! The hard-case corpus (`tests/hard_cases/`): scenes that push shading, normal maps,
//! displacement, tessellation levels and lights to their edges, each rendered to RGBA32F.
//! Every pixel must be finite, and each case states its own expectation in `cases.toml` (the
//! file's header says how each is checked); the scene's own first lines say it in words.
//!
//! The textures and the glTF file the cases read are written by [`inputs`] below; a test checks
//! that the committed files are exactly that (`TESSERA_BLESS=1` rewrites them). To look at the
//! renders: `TESSERA_HARD_CASES_OUT=dir cargo test --test hard_cases` writes each as a PNG.

use crate::common;

use std::collections::HashMap;
use std::path::PathBuf;

use common::Gpu;
use tessera::{all_finite, Frame, Pixels, RenderOptions};
use tessera_vk::ColorFormat;

#[derive(serde::Deserialize)]
struct Cases {
    case: Vec<Case>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    scene: String,
    covered: Option<[f64; 2]>,
    like: Option<String>,
    flip: Option<f64>,
    unlike: Option<String>,
    flip_min: Option<f64>,
    only: Option<Vec<[f32; 3]>>,
    absent: Option<Vec<[f32; 3]>>,
    uniform: Option<f32>,
    warning: Option<String>,
    no_effect: Option<String>,
}

fn folder() -> PathBuf {
    common::repo().join("tests/hard_cases")
}

enum Input {
    Png(image::DynamicImage),
    Bytes(Vec<u8>),
}

/// Smooth bumps, h = sin(2πx/32)·sin(2πy/32) on 64², as unit normals with slope 6·∂h.
fn bump_normals() -> Vec<[f32; 3]> {
    let k = std::f32::consts::TAU / 32.0;
    (0..64 * 64)
        .map(|i| {
            let (x, y) = ((i % 64) as f32 + 0.5, (i / 64) as f32 + 0.5);
            let (dx, dy) = (k * (k * x).cos() * (k * y).sin(), k * (k * x).sin() * (k * y).cos());
            let n = glam::Vec3::new(-6.0 * dx, -6.0 * dy, 1.0).normalize();
            n.to_array()
        })
        .collect()
}

fn rgb8(w: u32, h: u32, texels: impl Fn(u32, u32) -> [u8; 3]) -> image::DynamicImage {
    image::DynamicImage::ImageRgb8(image::RgbImage::from_fn(w, h, |x, y| image::Rgb(texels(x, y))))
}

/// Every input the cases read, as this file writes it.
fn inputs() -> Vec<(&'static str, Input)> {
    use tessera_normalmap::{encode_rgb16, encode_rgb8};
    let flat = encode_rgb8([0.0, 0.0, 1.0]);
    let bumps = bump_normals();
    let at = |x: u32, y: u32| bumps[(y * 64 + x) as usize];
    let bumps16 =
        image::ImageBuffer::<image::Rgb<u16>, Vec<u16>>::from_fn(64, 64, |x, y| image::Rgb(encode_rgb16(at(x, y))));
    let cliff = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(64, 64, |x, y| {
        let up = (32..48).contains(&x) && (32..48).contains(&y);
        image::Luma([if up { 65535 } else { 0 }])
    });
    // A quad whose corners' normals alternate +Y and −Y: they cancel halfway along every edge.
    let quad = tessera_mesh::Mesh {
        positions: vec![
            glam::Vec3::new(-1.0, 0.0, 1.0),
            glam::Vec3::new(1.0, 0.0, 1.0),
            glam::Vec3::new(1.0, 0.0, -1.0),
            glam::Vec3::new(-1.0, 0.0, -1.0),
        ],
        normals: vec![glam::Vec3::Y, glam::Vec3::NEG_Y, glam::Vec3::Y, glam::Vec3::NEG_Y],
        uvs: vec![
            glam::Vec2::new(0.0, 1.0),
            glam::Vec2::new(1.0, 1.0),
            glam::Vec2::new(1.0, 0.0),
            glam::Vec2::new(0.0, 0.0),
        ],
        indices: vec![0, 1, 2, 0, 2, 3],
        submeshes: vec![tessera_mesh::Submesh {
            first_index: 0,
            index_count: 6,
            material: None,
        }],
        ..Default::default()
    };
    let source = serde_json::json!({ "asset": { "version": "2.0" } });
    let glb = tessera_bake::glb::write_glb(&quad, &source, &[], "tessera hard cases").unwrap();
    vec![
        ("normal_flat.png", Input::Png(rgb8(32, 32, |_, _| flat))),
        (
            "normal_zero_texels.png",
            Input::Png(rgb8(32, 32, |x, y| {
                if (x / 4 + y / 4) % 2 == 0 {
                    flat
                } else {
                    [128, 128, 128]
                }
            })),
        ),
        (
            "normal_bumps.png",
            Input::Png(rgb8(64, 64, |x, y| encode_rgb8(at(x, y)))),
        ),
        (
            "normal_bumps_unnormalised.png",
            Input::Png(rgb8(64, 64, |x, y| {
                let k = 0.55 + 0.45 * ((x * 7 + y * 13) % 10) as f32 / 9.0;
                encode_rgb8(at(x, y).map(|c| c * k))
            })),
        ),
        (
            "normal_bumps16.png",
            Input::Png(image::DynamicImage::ImageRgb16(bumps16)),
        ),
        ("cliff16.png", Input::Png(image::DynamicImage::ImageLuma16(cliff))),
        (
            "black.png",
            Input::Png(image::DynamicImage::ImageLuma8(image::GrayImage::new(16, 16))),
        ),
        ("opposite_normals.glb", Input::Bytes(glb)),
    ]
}

#[test]
fn the_inputs_are_what_this_file_writes() {
    let bless = std::env::var_os("TESSERA_BLESS").is_some();
    let mut written = Vec::new();
    for (name, input) in inputs() {
        let path = folder().join(name);
        let same = match &input {
            Input::Png(img) => image::open(&path).is_ok_and(|have| {
                have.color() == img.color() && have.as_bytes() == img.as_bytes() && have.width() == img.width()
            }),
            Input::Bytes(b) => std::fs::read(&path).is_ok_and(|have| &have == b),
        };
        if same {
            continue;
        }
        assert!(
            bless,
            "{} is not what tests/gpu/hard_cases.rs writes; run with TESSERA_BLESS=1 and look at it",
            path.display()
        );
        match input {
            Input::Png(img) => img.save(&path).unwrap(),
            Input::Bytes(b) => std::fs::write(&path, b).unwrap(),
        }
        written.push(name);
    }
    assert!(
        written.is_empty(),
        "wrote {written:?}; look at them, then re-run without TESSERA_BLESS"
    );
}

fn to_srgb(img: &image::Rgba32FImage) -> image::RgbaImage {
    image::RgbaImage::from_fn(img.width(), img.height(), |x, y| {
        let p = img.get_pixel(x, y).0;
        image::Rgba([
            tessera::accuracy::linear_to_srgb(p[0]),
            tessera::accuracy::linear_to_srgb(p[1]),
            tessera::accuracy::linear_to_srgb(p[2]),
            255,
        ])
    })
}

const BACKGROUND: [f32; 3] = [1.0, 0.0, 1.0];

fn near(p: &[f32], c: [f32; 3], tol: f32) -> bool {
    (0..3).all(|i| (p[i] - c[i]).abs() <= tol)
}

fn render<'a>(gpu: &mut Gpu, cache: &'a mut HashMap<String, Frame>, name: &str) -> &'a Frame {
    if !cache.contains_key(name) {
        let scene = tessera::scene::Scene::load(&folder().join(name)).unwrap_or_else(|e| panic!("{e}"));
        let f = gpu.render(
            &scene,
            &RenderOptions {
                format: ColorFormat::Rgba32Float,
                ..Default::default()
            },
        );
        cache.insert(name.to_string(), f);
    }
    &cache[name]
}

fn float(f: &Frame) -> &image::Rgba32FImage {
    let Pixels::Float(img) = &f.pixels else {
        panic!("a float target")
    };
    img
}

/// Checks one case; returns what was measured, or what failed.
fn check(gpu: &mut Gpu, cache: &mut HashMap<String, Frame>, c: &Case) -> Result<String, String> {
    let mut said = Vec::new();
    let f = render(gpu, cache, &c.scene);
    let img = float(f);
    if !all_finite(img) {
        return Err("a pixel is NaN or infinite".into());
    }
    said.push("finite".to_string());
    let px = (img.width() * img.height()) as f64;
    let surface: Vec<&[f32]> = img
        .pixels()
        .map(|p| &p.0[..3])
        .filter(|p| !near(p, BACKGROUND, 1e-3))
        .collect();
    if let Some([lo, hi]) = c.covered {
        let share = surface.len() as f64 / px;
        if !(lo..=hi).contains(&share) {
            return Err(format!("covers {share:.3} of the view, not {lo}..={hi}"));
        }
        said.push(format!("covers {share:.3}"));
    }
    if let Some(colors) = &c.only {
        let odd = img
            .pixels()
            .filter(|p| !colors.iter().any(|&k| near(&p.0, k, 1e-3)))
            .count();
        if odd > 0 {
            return Err(format!("{odd} pixels are none of {colors:?}"));
        }
        said.push("only the listed colours".into());
    }
    if let Some(colors) = &c.absent {
        let found = img
            .pixels()
            .filter(|p| colors.iter().any(|&k| near(&p.0, k, 1e-3)))
            .count();
        if found > 0 {
            return Err(format!("{found} pixels are one of {colors:?}"));
        }
        said.push("none of the absent colours".into());
    }
    if let Some(tol) = c.uniform {
        let n = surface.len().max(1) as f32;
        let mean: [f32; 3] = std::array::from_fn(|i| surface.iter().map(|p| p[i]).sum::<f32>() / n);
        let worst = surface
            .iter()
            .map(|p| (0..3).map(|i| (p[i] - mean[i]).abs()).fold(0.0f32, f32::max))
            .fold(0.0f32, f32::max);
        if worst > tol {
            return Err(format!("surface pixels differ from their mean by {worst} (> {tol})"));
        }
        said.push(format!("uniform within {worst:.2e}"));
    }
    if let Some(w) = &c.warning {
        if !f.stats.prepared.warnings.iter().any(|x| x.contains(w.as_str())) {
            return Err(format!("no warning containing {w:?}: {:?}", f.stats.prepared.warnings));
        }
        said.push("warned".into());
    }
    if let Some(e) = &c.no_effect {
        if f.stats.objects.iter().any(|o| o.effects.contains(e)) {
            return Err(format!("an object runs {e}"));
        }
        said.push(format!("no {e}"));
    }
    let srgb = to_srgb(img);
    if let Some(dir) = std::env::var_os("TESSERA_HARD_CASES_OUT") {
        // To look at: every case's render as an sRGB PNG.
        let name = c.scene.trim_end_matches(".toml");
        srgb.save(PathBuf::from(dir).join(format!("{name}.png")))
            .map_err(|e| e.to_string())?;
    }
    for (other, bound, like) in [(&c.like, c.flip, true), (&c.unlike, c.flip_min, false)] {
        let Some(other) = other else { continue };
        let bound = bound.ok_or("like/unlike needs flip/flip_min")?;
        let theirs = to_srgb(float(render(gpu, cache, other)));
        let flip = tessera::accuracy::flip_mean(&theirs, &srgb);
        let same = theirs.as_raw() == srgb.as_raw();
        if like && bound == 0.0 && !same {
            return Err(format!("not the same pixels as {other} (FLIP {flip:.5})"));
        }
        if like && flip > bound {
            return Err(format!("FLIP {flip:.5} against {other}, over {bound}"));
        }
        if !like && flip < bound {
            return Err(format!("FLIP {flip:.5} against {other}, under {bound}: too alike"));
        }
        said.push(if same {
            format!("same pixels as {other}")
        } else {
            format!("FLIP {flip:.5} against {other}")
        });
    }
    Ok(said.join(", "))
}

#[test]
fn every_hard_case_is_finite_and_meets_its_expectation() {
    let cases: Cases = toml::from_str(&std::fs::read_to_string(folder().join("cases.toml")).unwrap()).unwrap();
    // Every scene in the folder is a case.
    let listed: Vec<&str> = cases.case.iter().map(|c| c.scene.as_str()).collect();
    for e in std::fs::read_dir(folder()).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().to_string();
        if n.ends_with(".toml") && n != "cases.toml" {
            assert!(listed.contains(&n.as_str()), "{n} is not in cases.toml");
        }
    }
    let mut gpu = Gpu::new();
    let mut cache = HashMap::new();
    let mut failed = Vec::new();
    for c in &cases.case {
        match check(&mut gpu, &mut cache, c) {
            Ok(said) => println!("{}: {said}", c.scene),
            Err(e) => {
                println!("{}: FAILED: {e}", c.scene);
                failed.push(format!("{}: {e}", c.scene));
            }
        }
    }
    println!("{} hard cases", cases.case.len());
    assert!(
        failed.is_empty(),
        "{} hard cases failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
    drop(cache);
    gpu.finish();
}
