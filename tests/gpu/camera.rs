//! The camera people expect: an `up` direction, an orthographic projection, and
//! `frame = "all"`, which aims at and fits every object.

use crate::common;

use common::{parse, Gpu};
use tessera::RenderOptions;

/// Pixels that are not the magenta background.
fn covered(img: &image::RgbaImage) -> usize {
    img.pixels().filter(|p| p.0 != [255, 0, 255, 255]).count()
}

#[test]
fn orthographic_views_are_as_high_as_they_say() {
    let mut gpu = Gpu::new();
    let scene = |h: f32| {
        parse(&format!(
            "[render]\nwidth = 128\nheight = 128\nbackground = [1, 0, 1]\n[camera]\nposition = [0, 5, 0.0001]\ntarget = [0, 0, 0]\nprojection = \"orthographic\"\nheight = {h}\n[[lights]]\ntype = \"directional\"\ndirection = [0, -1, 0]\n[materials.m]\n[[objects]]\nmesh = \"quad\"\nsize = [2.0, 2.0]\nmaterial = \"m\"\n"
        ))
    };
    // Exactly the quad's size: it fills the image; twice that: the middle quarter.
    let full = covered(common::srgb(&gpu.render(&scene(2.0), &RenderOptions::default())));
    let quarter = covered(common::srgb(&gpu.render(&scene(4.0), &RenderOptions::default())));
    assert_eq!(full, 128 * 128, "the quad fills the view: {full}");
    assert!((quarter as i64 - 64 * 64).abs() <= 2 * 64, "{quarter} ≈ 64²");
    // The distance does not matter to an orthographic camera.
    let far = scene(4.0);
    let mut far_text = far.clone();
    far_text.camera.position = glam::DVec3::new(0.0, 50.0, 0.0001);
    let far_px = covered(common::srgb(&gpu.render(&far_text, &RenderOptions::default())));
    assert_eq!(far_px, quarter);
    gpu.finish();
}

#[test]
fn up_turns_the_view_and_frame_all_fits_the_scene() {
    let mut gpu = Gpu::new();
    let text = |camera: &str| {
        format!(
            "[render]\nwidth = 160\nheight = 120\nbackground = [1, 0, 1]\n[camera]\n{camera}\n[[lights]]\nposition = [3, 4, 5]\nintensity = 50\n[materials.m]\n[[objects]]\nmesh = \"sphere\"\nradius = 0.5\nmaterial = \"m\"\ntranslation = [6, 1, -4]\n[[objects]]\nmesh = \"cube\"\nsize = [0.5, 0.5]\nmaterial = \"m\"\ntranslation = [4, 0, -3]\n"
        )
    };
    // Looking the wrong way, nothing is in view; frame = "all" aims at both objects and fits them.
    let lost = gpu.render(
        &parse(&text("position = [0, 1, 5]\ntarget = [0, 1, 10]")),
        &RenderOptions::default(),
    );
    assert_eq!(covered(common::srgb(&lost)), 0);
    let framed_scene = parse(&text("position = [0, 1, 5]\ntarget = [0, 1, 10]\nframe = \"all\""));
    let framed = gpu.render(&framed_scene, &RenderOptions::default());
    let img = common::srgb(&framed);
    let n = covered(img);
    assert!(n > 160 * 120 / 40, "both objects in view: {n} pixels");
    // Nothing touches the border: the fit leaves a margin.
    let bg = [255, 0, 255, 255];
    for x in 0..160 {
        assert_eq!(img.get_pixel(x, 0).0, bg);
        assert_eq!(img.get_pixel(x, 119).0, bg);
    }
    // `up` rolls the view: with up = +X instead of +Y the image changes; along the view it is refused.
    let rolled = gpu.render(
        &parse(&text(
            "position = [0, 1, 5]\ntarget = [0, 1, 10]\nframe = \"all\"\nup = [1, 0, 0]",
        )),
        &RenderOptions::default(),
    );
    assert_ne!(common::srgb(&rolled).as_raw(), img.as_raw());
    let e = tessera::scene::Scene::parse(
        &common::repo().join("assets/scenes/x.toml"),
        &text("position = [0, 1, 5]\ntarget = [0, 1, 10]\nup = [0, 0, 2]"),
    )
    .unwrap_err();
    assert_eq!(e.key, "camera.up", "{e}");
    let e = tessera::scene::Scene::parse(
        &common::repo().join("assets/scenes/x.toml"),
        &text("position = [0, 1, 5]\ntarget = [0, 1, 10]\nheight = 3"),
    )
    .unwrap_err();
    assert_eq!(e.key, "camera.height", "{e}");
    gpu.finish();
}
