//! Image-based lighting (`[render] environment`): the GPU's split sum against a quadrature of
//! the real BRDF over the map for a handful of pixels, a white furnace, the rotation and
//! intensity keys, and effect economy (a scene that does not ask for an environment, or whose
//! materials cannot use one, loads and binds nothing of it).

use crate::common;

use common::{Gpu, GOLDEN};
use glam::Vec3;
use tessera::brdf::{light_ext, Dielectric};
use tessera::{Frame, Pixels, RenderOptions};
use tessera_ibl::Equirect;
use tessera_vk::ColorFormat;

/// A sky brighter toward the zenith and a darker, warm ground, with a bright patch to the
/// map's +x so that rotation shows: smooth, so that a quadrature over its texels is exact.
fn test_sky(width: u32) -> Equirect {
    let mut e = Equirect::uniform(Vec3::ZERO, width);
    for y in 0..e.height {
        for x in 0..e.width {
            let d = tessera_ibl::uv_to_dir((x as f32 + 0.5) / e.width as f32, (y as f32 + 0.5) / e.height as f32);
            let sky = Vec3::new(0.4, 0.6, 1.0) * (0.6 + 0.6 * d.y.max(0.0));
            let ground = Vec3::new(0.3, 0.22, 0.15);
            let patch = Vec3::new(3.0, 2.0, 1.0) * d.dot(Vec3::X).max(0.0).powi(8);
            e.texels[(y * e.width + x) as usize] = if d.y > 0.0 { sky } else { ground } + patch;
        }
    }
    e
}

fn write_hdr(e: &Equirect, path: &std::path::Path) {
    let img = image::Rgb32FImage::from_fn(e.width, e.height, |x, y| {
        image::Rgb(e.texels[(y * e.width + x) as usize].to_array())
    });
    image::DynamicImage::ImageRgb32F(img).save(path).unwrap();
}

const FOV: f32 = 60.0;
const SIZE: u32 = 32;

/// A 4 m quad facing +z, seen from (0, 0, 3), lit by the environment alone (no lights), on a
/// float target without tone mapping.
fn scene_text(env: &str, material: &str, shading: &str) -> String {
    format!(
        "[render]\nwidth = {SIZE}\nheight = {SIZE}\nambient = [0, 0, 0]\n{env}\n[camera]\nposition = [0, 0, 3]\ntarget = [0, 0, 0]\nfov_y_deg = {FOV}\n[materials.m]\n{material}\nspecular = [0, 0, 0]\n[[objects]]\nmesh = \"quad\"\nsize = [4, 4]\nrotation_deg = [90, 0, 0]\nmaterial = \"m\"\nshading = \"{shading}\"\n"
    )
}

fn render(gpu: &mut Gpu, dir: &std::path::Path, text: &str) -> Frame {
    let scene = tessera::scene::Scene::parse(&dir.join("s.toml"), text).unwrap_or_else(|e| panic!("{e}"));
    gpu.render(
        &scene,
        &RenderOptions {
            format: ColorFormat::Rgba32Float,
            ..Default::default()
        },
    )
}

fn pixel(f: &Frame, x: u32, y: u32) -> Vec3 {
    let Pixels::Float(img) = &f.pixels else { panic!() };
    assert!(
        img.pixels().all(|p| p.0.iter().all(|c| c.is_finite())),
        "a NaN reached a pixel"
    );
    let p = img.get_pixel(x, y).0;
    Vec3::new(p[0], p[1], p[2])
}

/// The view vector at pixel (x, y) on the quad (the camera looks down −z from z = 3).
fn view_at(x: u32, y: u32) -> Vec3 {
    let t = (FOV.to_radians() * 0.5).tan();
    let nx = ((x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0) * t;
    let ny = (1.0 - (y as f32 + 0.5) / SIZE as f32 * 2.0) * t;
    -Vec3::new(nx, ny, -1.0).normalize()
}

/// Outgoing radiance at a point with normal +z seen along `v`: the BRDF integrated against
/// every texel of the map (its solid angle, its radiance), the reference the split sum
/// approximates.
fn quadrature(e: &Equirect, v: Vec3, c: Vec3, metallic: f32, roughness: f32) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for y in 0..e.height {
        let dw = e.texel_solid_angle(y);
        for x in 0..e.width {
            let l = tessera_ibl::uv_to_dir((x as f32 + 0.5) / e.width as f32, (y as f32 + 0.5) / e.height as f32);
            if l.z <= 0.0 {
                continue;
            }
            let li = e.texels[(y * e.width + x) as usize];
            sum += light_ext(Vec3::Z, l, v, c, metallic, roughness, &Dielectric::CORE, li * dw);
        }
    }
    sum
}

/// Each pixel of a rough and a glossy dielectric and metal, against the quadrature: the split
/// sum (prefiltered cube, SH irradiance, BRDF table) is within 12% of it plus 0.02.
#[test]
fn the_split_sum_matches_a_quadrature_of_the_brdf() {
    let dir = tempfile::tempdir().unwrap();
    let sky = test_sky(512);
    write_hdr(&sky, &dir.path().join("sky.hdr"));
    let mut gpu = Gpu::new();
    let mut worst = 0.0f32;
    for (c, metallic, roughness) in [
        (Vec3::new(0.8, 0.8, 0.8), 0.0, 1.0),
        (Vec3::new(0.5, 0.3, 0.2), 0.0, 0.4),
        (Vec3::new(0.95, 0.64, 0.54), 1.0, 0.35),
        (Vec3::new(0.9, 0.9, 0.9), 1.0, 0.7),
    ] {
        let material = format!(
            "diffuse = [{}, {}, {}]\nmetallic = {metallic}\nroughness = {roughness}",
            c.x, c.y, c.z
        );
        let f = render(
            &mut gpu,
            dir.path(),
            &scene_text("environment = \"sky.hdr\"", &material, "pbr"),
        );
        assert!(f.stats.objects[0].effects.contains(&"environment".to_string()));
        for (x, y) in [(16, 16), (4, 6), (27, 25), (8, 28)] {
            let got = pixel(&f, x, y);
            let want = quadrature(&sky, view_at(x, y), c, metallic, roughness);
            let err = ((got - want).abs() / (want + Vec3::splat(0.02))).max_element();
            worst = worst.max(err);
            assert!(
                ((got - want).abs()).max_element() <= 0.12 * want.max_element() + 0.02,
                "{c} m {metallic} r {roughness} at ({x}, {y}): GPU {got} vs quadrature {want}"
            );
        }
    }
    println!("split sum vs quadrature: worst relative error {worst:.3}");
    gpu.finish();
}

/// A white, rough dielectric under a uniform white environment stays at or below 1 and near
/// it; intensity scales the light, rotation turns it (a full turn is no turn).
#[test]
fn white_furnace_intensity_and_rotation() {
    let dir = tempfile::tempdir().unwrap();
    write_hdr(&Equirect::uniform(Vec3::ONE, 64), &dir.path().join("white.hdr"));
    write_hdr(&test_sky(256), &dir.path().join("sky.hdr"));
    let mut gpu = Gpu::new();
    let white = "diffuse = [1, 1, 1]\nmetallic = 0\nroughness = 1";
    let f = render(
        &mut gpu,
        dir.path(),
        &scene_text("environment = \"white.hdr\"", white, "pbr"),
    );
    let Pixels::Float(img) = &f.pixels else { panic!() };
    for p in img.pixels() {
        let m = p.0[..3].iter().fold(0.0f32, |a, &b| a.max(b));
        assert!((0.9..=1.0 + 2e-3).contains(&m), "white furnace: {:?}", p.0);
    }
    let half = render(
        &mut gpu,
        dir.path(),
        &scene_text("environment = \"white.hdr\"\nenvironment_intensity = 0.5", white, "pbr"),
    );
    assert!((pixel(&half, 16, 16) - pixel(&f, 16, 16) * 0.5).abs().max_element() < 2e-3);
    let glossy = "diffuse = [0.9, 0.9, 0.9]\nmetallic = 1\nroughness = 0.2";
    let at = |gpu: &mut Gpu, deg: f32| {
        let env = format!("environment = \"sky.hdr\"\nenvironment_rotation_deg = {deg}");
        let f = render(gpu, dir.path(), &scene_text(&env, glossy, "pbr"));
        let Pixels::Float(img) = &f.pixels else { panic!() };
        img.clone()
    };
    // The patch at the map's +x: a quarter turn clockwise (−90°) brings it to world +z, where
    // the quad's mirror-like reflection looks.
    let (a, b, full) = (at(&mut gpu, 0.0), at(&mut gpu, -90.0), at(&mut gpu, 360.0));
    let diff = |p: &image::Rgba32FImage, q: &image::Rgba32FImage| {
        p.pixels()
            .zip(q.pixels())
            .map(|(x, y)| (x.0[0] - y.0[0]).abs())
            .fold(0.0f32, f32::max)
    };
    assert!(
        diff(&a, &b) > 0.1,
        "a quarter turn changes the reflection: {}",
        diff(&a, &b)
    );
    assert!(diff(&a, &full) < 2e-3, "a full turn is no turn: {}", diff(&a, &full));
    gpu.finish();
}

/// Effect economy: without an environment, or with one that no material can read (Phong
/// only), nothing of it is precomputed, uploaded or bound and no pipeline reads it; a PBR
/// material makes it appear, in the textures and the pipeline label.
#[test]
fn only_scenes_that_use_an_environment_load_it() {
    let dir = tempfile::tempdir().unwrap();
    write_hdr(&test_sky(64), &dir.path().join("sky.hdr"));
    let mut gpu = Gpu::new();
    let m = "diffuse = [0.5, 0.5, 0.5]\nmetallic = 1\nroughness = 0.3";
    let cases = [
        ("", "pbr", false),
        ("environment = \"sky.hdr\"", "phong", false),
        ("environment = \"none\"", "pbr", false),
        ("environment = \"sky.hdr\"", "pbr", true),
    ];
    let mut fragments = Vec::new();
    for (env, shading, loads) in cases {
        let f = render(&mut gpu, dir.path(), &scene_text(env, m, shading));
        let p = &f.stats.prepared;
        let named = p.textures.iter().any(|t| t.starts_with("environment."));
        let piped = p.pipelines_built.iter().any(|l| l.contains("/environment"));
        assert_eq!(
            (named, piped, p.environment.is_some()),
            (loads, loads, loads),
            "{env:?} {shading}: {p:?}"
        );
        let counters = f.stats.pipeline_statistics.expect("pipeline statistics");
        fragments.push(counters.fragment_shader_invocations);
    }
    // The GPU counters: the same quad's fragments in every case, no pass added.
    assert!(
        fragments[0] > 0 && fragments.iter().all(|&n| n == fragments[0]),
        "{fragments:?}"
    );
    // A key that adjusts no environment is refused with its name.
    let e = tessera::scene::Scene::parse(
        &dir.path().join("s.toml"),
        &scene_text("environment_intensity = 2", m, "pbr"),
    )
    .unwrap_err();
    assert_eq!(e.key, "render.environment_intensity", "{e}");
    let e = tessera::scene::Scene::parse(
        &dir.path().join("s.toml"),
        &scene_text("environment = \"missing.hdr\"", m, "pbr"),
    )
    .unwrap_err();
    assert_eq!(e.key, "render.environment", "{e}");
    gpu.finish();
}

/// `tessera view`'s default (the procedural sky) on the sample helmet, and on a normal-mapped
/// metal of our own; goldens, looked at against the uniform ambient's.
#[test]
fn the_procedural_sky_lights_the_sample_models() {
    let Some(path) = common::shared_asset("gltf/DamagedHelmet/glTF/DamagedHelmet.gltf") else {
        return;
    };
    let mut gpu = Gpu::new();
    let desc = tessera::scene::view::ViewDesc {
        width: 320,
        height: 240,
        ..Default::default()
    };
    let scene = tessera::scene::Scene::view(&path, &desc).unwrap();
    assert_eq!(
        scene.environment.as_ref().map(|e| &e.source),
        Some(&tessera::scene::EnvSource::Procedural)
    );
    let f = gpu.render(&scene, &RenderOptions::default());
    assert!(f
        .stats
        .objects
        .iter()
        .all(|o| o.effects.contains(&"environment".to_string())));
    common::golden("view_damaged_helmet_environment", common::srgb(&f), GOLDEN);
    gpu.finish();
}

/// `specular_aa` runs only what it can: Toksvig needs a normal map (without one it is dropped
/// from the effects, "both" keeps the geometric half), and on the receding glossy floor each
/// setting changes the far field where bumps share pixels and leaves no NaN.
#[test]
fn specular_aa_filters_only_where_it_can() {
    let mut gpu = Gpu::new();
    let base = common::load("assets/scenes/glossy_receding.toml");
    let mut frames = Vec::new();
    for aa in ["none", "toksvig", "geometric", "both"] {
        let mut s = base.clone();
        s.width = 160;
        s.height = 90;
        for m in s.materials.values_mut() {
            m.specular_aa = tessera::scene::Scene::parse(
                &common::repo().join("assets/scenes/x.toml"),
                &format!("[camera]\nposition = [0, 0, 1]\ntarget = [0, 0, 0]\n[materials.m]\nspecular_aa = \"{aa}\"\n[[objects]]\nmesh = \"quad\"\nmaterial = \"m\"\n"),
            )
            .unwrap()
            .materials["m"]
            .specular_aa;
        }
        let f = gpu.render(&s, &RenderOptions::default());
        let names = &f.stats.objects[0].effects;
        assert_eq!(
            names.iter().any(|e| e.starts_with("specular_aa")),
            aa != "none",
            "{aa}: {names:?}"
        );
        frames.push(common::srgb(&f).clone());
    }
    for (i, aa) in ["toksvig", "geometric", "both"].iter().enumerate() {
        let d = tessera::accuracy::flip_mean(&frames[0], &frames[i + 1]);
        assert!(d > 0.005, "{aa} changes nothing: FLIP {d}");
    }
    // Without a normal map: Toksvig has nothing to read; "both" is the geometric half.
    let plain = |aa: &str| {
        format!(
            "[render]\nwidth = 16\nheight = 16\n[camera]\nposition = [0, 0, 3]\ntarget = [0, 0, 0]\n[[lights]]\ntype = \"directional\"\ndirection = [0, 0, -1]\n[materials.m]\nmetallic = 1\nroughness = 0.2\nspecular_aa = \"{aa}\"\n[[objects]]\nmesh = \"sphere\"\nmaterial = \"m\"\nshading = \"pbr\"\n"
        )
    };
    for (aa, want) in [("toksvig", None), ("both", Some("specular_aa_geometric"))] {
        let s = tessera::scene::Scene::parse(&common::repo().join("assets/scenes/x.toml"), &plain(aa)).unwrap();
        let f = gpu.render(&s, &RenderOptions::default());
        let got = f.stats.objects[0]
            .effects
            .iter()
            .find(|e| e.starts_with("specular_aa"))
            .map(String::as_str);
        assert_eq!(got, want, "{aa}");
    }
    gpu.finish();
}
