//! Parallax mapping: a flat map changes nothing, the marched UV agrees with a fine CPU ray march
//! of an analytic height field, hard cases stay finite, the hit's depth lets other geometry meet
//! the bumps, the scene keys say what is wrong, and the lecture's ground renders as its goldens.

use crate::common;

use common::{parse, Gpu};
use glam::{Vec3, Vec4};
use tessera::{all_finite, Pixels, RenderOptions};
use tessera_vk::ColorFormat;

/// A 64² 16-bit height map from `f(x, y) -> 0..=1`, written into `dir`.
fn height_png(dir: &std::path::Path, name: &str, f: impl Fn(u32, u32) -> f32) -> std::path::PathBuf {
    let img: image::ImageBuffer<image::Luma<u16>, Vec<u16>> = image::ImageBuffer::from_fn(64, 64, |x, y| {
        image::Luma([(f(x, y).clamp(0.0, 1.0) * 65535.0).round() as u16])
    });
    let p = dir.join(name);
    img.save(&p).unwrap();
    p
}

/// A 2 m quad in the XZ plane seen from `eye`, with the material lines `material`.
fn quad_scene(dir: &std::path::Path, eye: &str, material: &str) -> tessera::scene::Scene {
    let text = format!(
        r#"
[render]
width = 128
height = 128
background = [1.0, 0.0, 1.0]
[camera]
position = {eye}
target = [0.0, 0.0, 0.0]
fov_y_deg = 50
[[lights]]
position = [-1.0, 2.0, 1.5]
[materials.m]
diffuse = [0.8, 0.8, 0.8]
{material}
[[objects]]
mesh = "grid"
size = [2.0, 2.0]
material = "m"
"#
    );
    tessera::scene::Scene::parse(&dir.join("scene.toml"), &text).unwrap_or_else(|e| panic!("{e}"))
}

fn float_render(gpu: &mut Gpu, scene: &tessera::scene::Scene) -> image::Rgba32FImage {
    let f = gpu.render(
        scene,
        &RenderOptions {
            format: ColorFormat::Rgba32Float,
            ..Default::default()
        },
    );
    match f.pixels {
        Pixels::Float(i) => i,
        Pixels::Srgb8(_) => unreachable!(),
    }
}

#[test]
fn a_flat_height_map_gives_exactly_the_normal_mapping_image() {
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    height_png(dir.path(), "flat.png", |_, _| 1.0);
    let base = "height = \"flat.png\"\nheight_scale = 0.2\nmidlevel = 1.0\nnormal_map = \"derive\"";
    let eye = "[0.3, 1.2, 1.6]";
    let plain = gpu.render(&quad_scene(dir.path(), eye, base), &RenderOptions::default());
    for method in ["basic", "steep", "occlusion", "relief"] {
        let p = gpu.render(
            &quad_scene(dir.path(), eye, &format!("{base}\nparallax = \"{method}\"")),
            &RenderOptions::default(),
        );
        assert!(p.stats.objects[0].effects.contains(&format!("parallax_{method}")));
        assert_eq!(
            common::srgb(&plain).as_raw(),
            common::srgb(&p).as_raw(),
            "{method}: a flat relief at the polygon moves nothing"
        );
    }
    gpu.finish();
}

/// The UV where the ray through each pixel first meets the height field, by a fine CPU march
/// (1/20 mm steps) of the same bilinear field the shader samples.
fn cpu_hit_uv(
    scene: &tessera::scene::Scene,
    h: &tessera_normalmap::HeightMap,
    scale: f32,
    px: u32,
    py: u32,
) -> Option<[f32; 2]> {
    let (w, hh) = (128.0, 128.0);
    let inv = (scene.camera.projection(1.0) * scene.camera.view()).inverse();
    let ndc = |d: f32| {
        let v = inv
            * Vec4::new(
                (px as f32 + 0.5) / w * 2.0 - 1.0,
                1.0 - (py as f32 + 0.5) / hh * 2.0,
                d,
                1.0,
            );
        v.truncate() / v.w
    };
    let (a, b) = (ndc(0.0), ndc(1.0));
    let dir = (b - a).normalize();
    // The polygon (the relief's top with midlevel 1) is y = 0.
    let t0 = -a.y / dir.y;
    let p0 = a + dir * t0;
    if p0.x.abs() > 1.0 || p0.z.abs() > 1.0 {
        return None;
    }
    let uv = |p: Vec3| [p.x / 2.0 + 0.5, p.z / 2.0 + 0.5];
    let mut t = t0;
    for _ in 0..200_000 {
        let p = a + dir * t;
        let [u, v] = uv(p);
        let depth = scale * (1.0 - h.sample_bilinear(u, v, true));
        if -p.y >= depth || -p.y >= scale {
            return Some([u, v]);
        }
        t += 5e-5;
    }
    None
}

#[test]
fn the_marched_uv_matches_a_cpu_ray_march_of_an_analytic_field() {
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    // A raised square (the top plane) in a field carved 20 cm deep.
    let p = height_png(dir.path(), "square.png", |x, y| {
        if (16..48).contains(&x) && (16..48).contains(&y) {
            1.0
        } else {
            0.0
        }
    });
    let h =
        tessera_normalmap::HeightMap::load(&p, tessera_normalmap::Channel::Luma, false, Default::default()).unwrap();
    // Measured on lavapipe: occlusion max 0.02 texels, relief 0.01, steep 0.10 (its error is
    // the layer step: 3.1 mm / cos 37° at 0.5 UV/m = 0.17 texels at most).
    for (method, layers, max_texels) in [("occlusion", 64, 0.05f32), ("relief", 16, 0.05), ("steep", 64, 0.2)] {
        let material = format!(
            "height = \"square.png\"\nheight_scale = 0.2\nmidlevel = 1.0\nnormal_map = \"derive\"\nparallax = \"{method}\"\nparallax_layers = [{layers}, {layers}]\ndebug = \"parallax_uv\""
        );
        let scene = quad_scene(dir.path(), "[0.0, 1.2, 1.6]", &material);
        let img = float_render(&mut gpu, &scene);
        let mut errors = Vec::new();
        for (x, y, px) in img.enumerate_pixels() {
            if px.0 == [1.0, 0.0, 1.0, 1.0] {
                continue;
            }
            let Some(cpu) = cpu_hit_uv(&scene, &h, 0.2, x, y) else {
                continue;
            };
            let d = ((px.0[0] - cpu[0]).powi(2) + (px.0[1] - cpu[1]).powi(2)).sqrt() * 64.0;
            errors.push(d);
        }
        errors.sort_by(f32::total_cmp);
        let n = errors.len();
        let (median, p95) = (errors[n / 2], errors[n * 95 / 100]);
        println!(
            "{method} ({layers} layers): {n} pixels, UV error median {median:.3}, p95 {p95:.3}, max {:.2} texels",
            errors[n - 1]
        );
        assert!(n > 5000, "the quad fills the view ({n} pixels)");
        assert!(
            errors[n - 1] <= max_texels,
            "{method}: max {} texels (p95 {p95})",
            errors[n - 1]
        );
        assert!(median <= max_texels / 4.0, "{method}: median {median} texels");
    }
    gpu.finish();
}

#[test]
fn grazing_views_flat_scales_and_full_maps_stay_finite() {
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    height_png(dir.path(), "ones.png", |_, _| 1.0);
    height_png(dir.path(), "noise.png", |x, y| {
        ((x * 7919 + y * 104729) % 97) as f32 / 96.0
    });
    for (what, eye, map, scale, midlevel) in [
        ("a 0.5° grazing view", "[0.0, 0.02, 2.3]", "noise.png", 0.2, 1.0),
        ("height_scale 0", "[0.3, 1.2, 1.6]", "noise.png", 0.0, 1.0),
        ("a map that is all ones", "[0.3, 1.2, 1.6]", "ones.png", 0.2, 1.0),
        (
            "a relief rising above the polygon, grazing",
            "[0.0, 0.02, 2.3]",
            "noise.png",
            0.2,
            0.0,
        ),
    ] {
        for method in ["basic", "steep", "occlusion", "relief"] {
            let material = format!(
                "height = \"{map}\"\nheight_scale = {scale}\nmidlevel = {midlevel}\nnormal_map = \"derive\"\nparallax = \"{method}\"\nparallax_shadows = true\nparallax_layers = [8, 256]"
            );
            let img = float_render(&mut gpu, &quad_scene(dir.path(), eye, &material));
            assert!(all_finite(&img), "{what}, {method}: NaN or infinity");
            let surface = img.pixels().filter(|p| p.0 != [1.0, 0.0, 1.0, 1.0]).count();
            assert!(surface > 100, "{what}, {method}: only {surface} surface pixels");
        }
    }
    gpu.finish();
}

#[test]
fn parallax_depth_lets_other_geometry_meet_the_bumps() {
    // A box pushed 6 cm into ground carved 14 cm deep (midlevel 1): where a groove lies in front
    // of the box's buried part, the box shows below the polygon only if the ground writes the
    // depth of its hit points.
    let mut gpu = Gpu::new();
    let text = |depth: bool| {
        std::fs::read_to_string(common::repo().join("assets/scenes/paved_ground_parallax.toml"))
            .unwrap()
            .replace(
                "parallax_layers = [8, 32]",
                &format!("parallax_layers = [16, 64]\nparallax_depth = {depth}"),
            )
            + r#"
[materials.box]
diffuse = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
specular = [0.0, 0.0, 0.0]
emissive = [0.0, 1.0, 0.0]
[[objects]]
mesh = "cube"
material = "box"
size = [1.2, 1.2]
translation = [0.4, -0.54, 1.2]
"#
    };
    let scene = |depth: bool| {
        tessera::scene::Scene::parse(
            &common::repo().join("assets/scenes/paved_ground_parallax.toml"),
            &text(depth),
        )
        .unwrap()
    };
    let green = |f: &tessera::Frame| common::srgb(f).pixels().filter(|p| p.0[..3] == [0, 255, 0]).count();
    let flat = gpu.render(&scene(false), &RenderOptions::default());
    let deep = gpu.render(&scene(true), &RenderOptions::default());
    assert!(deep.stats.objects[0].effects.contains(&"parallax_depth".to_string()));
    // The same box in the same ground, displaced by tessellation (midlevel 1): the reference.
    let tess_text = text(false)
        .replace("parallax = \"occlusion\"", "displace = true")
        .replace("parallax_layers = [16, 64]\nparallax_depth = false", "")
        + "";
    let tess_text = tess_text.replacen(
        "material = \"paving\"",
        "material = \"paving\"\ntessellation = { mode = \"fixed\", level = 64 }",
        1,
    );
    let tess = gpu.render(
        &tessera::scene::Scene::parse(
            &common::repo().join("assets/scenes/paved_ground_parallax.toml"),
            &tess_text,
        )
        .unwrap(),
        &RenderOptions::default(),
    );
    let (f, d, t) = (green(&flat), green(&deep), green(&tess));
    println!("box pixels: polygon depth {f}, parallax depth {d}, tessellated level 64 {t}");
    assert!(f > 0, "the box's top shows above the ground");
    assert!(
        d > f + 50,
        "with the hit's depth, the box shows in the grooves in front of it ({d} vs {f})"
    );
    assert!(
        (d as f64 - t as f64).abs() < (f as f64 - t as f64).abs(),
        "and is closer to the tessellated surface"
    );
    gpu.finish();
}

#[test]
fn scene_keys_say_what_is_wrong() {
    let bad = |extra: &str, needle: &str, key: &str| {
        let text = format!(
            "[camera]\nposition = [0, 1, 1]\ntarget = [0, 0, 0]\n[materials.m]\nheight = \"../textures/paving_height.png\"\nnormal_map = \"derive\"\n{extra}\n[[objects]]\nmesh = \"grid\"\nmaterial = \"m\"\n"
        );
        let e = tessera::scene::Scene::parse(&common::repo().join("assets/scenes/x.toml"), &text).unwrap_err();
        assert!(e.to_string().contains(needle) && e.key == key, "{extra}: {e}");
    };
    bad(
        "parallax = \"occlusion\"\ndisplace = true",
        "materials.m.displace",
        "materials.m.parallax",
    );
    bad(
        "parallax = \"pom\"",
        "basic, steep, occlusion, relief",
        "materials.m.parallax",
    );
    bad(
        "parallax_layers = [8, 32]",
        "without parallax",
        "materials.m.parallax_layers",
    );
    bad(
        "parallax = \"occlusion\"\nparallax_layers = [40, 8]",
        "min <= max",
        "materials.m.parallax_layers",
    );
    bad(
        "parallax = \"occlusion\"\nparallax_layers = [8, 1000]",
        "256",
        "materials.m.parallax_layers",
    );
    bad(
        "parallax = \"steep\"\nparallax_relief_steps = 4",
        "only relief",
        "materials.m.parallax_relief_steps",
    );
    bad(
        "parallax = \"occlusion\"\nnormal_space = \"object\"",
        "tangent",
        "materials.m.parallax",
    );
    bad(
        "parallax = \"occlusion\"\nheight_scale = -0.1",
        "negative",
        "materials.m.height_scale",
    );
    bad(
        "parallax = \"occlusion\"\ndebug = \"uv\"",
        "parallax_uv",
        "materials.m.debug",
    );
    let tess = "[camera]\nposition = [0, 1, 1]\ntarget = [0, 0, 0]\n[materials.m]\nheight = \"../textures/paving_height.png\"\nnormal_map = \"derive\"\nparallax = \"relief\"\n[[objects]]\nmesh = \"grid\"\nmaterial = \"m\"\ntessellation = { level = 4 }\n";
    let e = tessera::scene::Scene::parse(&common::repo().join("assets/scenes/x.toml"), tess).unwrap_err();
    assert_eq!(e.key, "objects[0].tessellation", "{e}");
    // Without parallax, nothing parallax is built: no height texture for a normal-mapped quad.
    let mut gpu = Gpu::new();
    let plain = gpu.render_file("assets/scenes/quad_paving_normalmap.toml");
    assert!(
        !plain.stats.prepared.textures.iter().any(|t| t.ends_with(".height")),
        "{:?}",
        plain.stats.prepared.textures
    );
    assert!(common::pipelines_used(&plain).iter().all(|p| !p.contains("parallax")));
    gpu.finish();
}

#[test]
fn parallax_goldens() {
    let mut gpu = Gpu::new();
    for (scene, effects) in [
        ("paved_ground_parallax", vec!["parallax_occlusion"]),
        (
            "paved_ground_relief_shadows",
            vec!["parallax_relief", "parallax_shadows"],
        ),
        ("quad_bricks_parallax_clamp", vec!["parallax_occlusion"]),
    ] {
        let f = gpu.render_file(&format!("assets/scenes/{scene}.toml"));
        for e in effects {
            assert!(f.stats.objects[0].effects.contains(&e.to_string()), "{scene}: {e}");
        }
        assert!(
            common::pipelines_used(&f).iter().all(|p| p.contains("static_mesh")),
            "{scene}: parallax needs no tessellation"
        );
        common::golden(scene, common::srgb(&f), common::GOLDEN);
    }
    let _ = parse;
    gpu.finish();
}

#[test]
fn clamped_rays_that_leave_the_surface_are_discarded() {
    let mut gpu = Gpu::new();
    let text = std::fs::read_to_string(common::repo().join("assets/scenes/quad_bricks_parallax_clamp.toml")).unwrap();
    let file = common::repo().join("assets/scenes/quad_bricks_parallax_clamp.toml");
    let mut background = |t: &str| {
        let f = gpu.render(
            &tessera::scene::Scene::parse(&file, t).unwrap(),
            &RenderOptions::default(),
        );
        let bg = common::srgb(&f).get_pixel(0, 0).0;
        common::srgb(&f).pixels().filter(|p| p.0 == bg).count()
    };
    let clamp = background(&text);
    let repeat = background(&text.replace("address = \"clamp\"", "address = \"repeat\""));
    println!("background pixels: clamp {clamp}, repeat {repeat}");
    assert!(
        clamp > repeat + 100,
        "the border's carved steps are cut out of the silhouette"
    );
    gpu.finish();
}
