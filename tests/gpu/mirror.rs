//! Khronos' NormalTangentMirrorTest (CC-BY 4.0, © 2018 Analytical Graphics, Inc., Ed Mackey),
//! read from ../shared. In every row the Normal, V Mirror and U Mirror cells must look like the
//! Geometry cell; FLIP between cells measures it, and reading the normal maps with the wrong
//! (DirectX) green convention is the control that shows the measure can tell.

use crate::common;

use glam::{Vec3, Vec4};
use tessera::RenderOptions;

/// Cell columns (x ranges, metres) of the left and right sets, in the order Geometry, Normal,
/// V Mirror, U Mirror; rows are 0.3 m tall, centred at y = −0.8 … 0.8 (read off the asset).
const COLUMNS: [[(f32, f32); 4]; 2] = [
    [(-1.425, -1.125), (-1.105, -0.805), (-0.779, -0.479), (-0.441, -0.141)],
    [(0.15, 0.45), (0.47, 0.77), (0.791, 1.091), (1.114, 1.414)],
];
/// Each comparison is a ~50-pixel crop; FLIP's default (67 px/degree, a monitor at arm's
/// length) would make every sub-pixel shift of a silhouette dominate. At 12 px/degree a cell
/// spans about four degrees, which is how the eye compares cells across the image.
const PPD: f32 = 12.0;
const ROWS: [f32; 5] = [-0.8, -0.4, 0.0, 0.4, 0.8];

fn crop(img: &image::RgbaImage, vp: glam::Mat4, x: (f32, f32), yc: f32, side: u32) -> image::RgbaImage {
    let c = vp * Vec4::new(0.5 * (x.0 + x.1), yc, 0.0, 1.0);
    let ndc = Vec3::new(c.x / c.w, c.y / c.w, 0.0);
    let (w, h) = img.dimensions();
    let px = ((ndc.x + 1.0) * 0.5 * w as f32) as i64 - side as i64 / 2;
    let py = ((1.0 - ndc.y) * 0.5 * h as f32) as i64 - side as i64 / 2;
    image::imageops::crop_imm(img, px.max(0) as u32, py.max(0) as u32, side, side).to_image()
}

/// Worst FLIP mean of a test cell against its row's Geometry cell, viewed at `ppd` pixels per degree.
fn worst_cell_error(img: &image::RgbaImage, scene: &tessera::scene::Scene, ppd: f32) -> (f32, String) {
    let vp = scene.camera.projection(scene.width as f32 / scene.height as f32) * scene.camera.view();
    // 70% of a cell's projected width: the hemisphere and its surround, not the border.
    let cw = {
        let a = vp * Vec4::new(COLUMNS[0][0].0, 0.0, 0.0, 1.0);
        let b = vp * Vec4::new(COLUMNS[0][0].1, 0.0, 0.0, 1.0);
        ((b.x / b.w - a.x / a.w) * 0.5 * scene.width as f32 * 0.7) as u32
    };
    let mut worst = (0.0f32, String::new());
    for (s, set) in COLUMNS.iter().enumerate() {
        for (r, &y) in ROWS.iter().enumerate() {
            let geometry = crop(img, vp, set[0], y, cw);
            for (c, name) in [(1, "Normal"), (2, "V Mirror"), (3, "U Mirror")] {
                let cell = crop(img, vp, set[c], y, cw);
                let mean = common::flip_mean_at(&geometry, &cell, ppd);
                if mean > worst.0 {
                    worst = (mean, format!("set {s} row {r} {name}"));
                }
            }
        }
    }
    worst
}

#[test]
fn mirrored_normal_maps_look_like_geometry() {
    let Some(_) = common::shared_asset("NormalTangentMirrorTest/glTF/NormalTangentMirrorTest.gltf") else {
        return;
    };
    let mut gpu = common::Gpu::new();
    let scene = common::load("assets/scenes/normal_tangent_mirror.toml");
    let frame = gpu.render(&scene, &RenderOptions::default());
    common::golden("normal_tangent_mirror", common::srgb(&frame), common::GOLDEN);
    assert!(common::pipelines_used(&frame)
        .iter()
        .any(|p| p.contains("normal_map_tangent")));
    let (good, where_good) = worst_cell_error(common::srgb(&frame), &scene, PPD);

    let text = std::fs::read_to_string(&scene.file)
        .unwrap()
        .replace("mesh = \"gltf\"", "mesh = \"gltf\"\nnormal_convention = \"directx\"");
    let wrong = tessera::scene::Scene::parse(&scene.file, &text).unwrap();
    let bad_frame = gpu.render(&wrong, &RenderOptions::default());
    let (bad, where_bad) = worst_cell_error(common::srgb(&bad_frame), &wrong, PPD);
    println!("worst cell vs geometry: correct {good:.4} ({where_good}), green flipped {bad:.4} ({where_bad})");
    // Measured on lavapipe (Mesa 22.3.6): worst correct cell 0.206, worst flipped-green cell
    // 0.491. A real hemisphere and a flat normal-mapped quad never match exactly (the silhouette
    // and the per-point light vector differ), so the bound leaves room for that and no more.
    assert!(
        good < 0.25,
        "a cell does not match its geometry: {good} at {where_good}"
    );
    assert!(bad > 2.0 * good, "the control should be clearly worse: {bad} vs {good}");
    gpu.finish();
}
