//! Watertight displacement: an unlit green plane under the displaced ground makes any hole
//! visible, however wide, while the framed ground keeps the background in view; a full-range
//! block's cliffs run along shared patch edges. Positive controls, on every driver: outer levels
//! that disagree across shared edges (T-junctions) must make both checks fail; the anisotropic
//! height sampler must too on Mesa 22's lavapipe, whose defect it is.

use crate::common;

use common::holes::{background, holes, marker_plane};
use common::{parse, Gpu};
use tessera::{all_finite, Pixels, RenderOptions};
use tessera_vk::ColorFormat;

/// The green hole marker just under a ground of `size`, 5 % smaller so that it never peeks out
/// at the ground's own edges.
fn under_plane(size: f32, depth: f32) -> String {
    marker_plane(size * 0.95, -depth)
}

const WATERTIGHT_GROUND: &str = r#"
[render]
width = 400
height = 300
background = [1.0, 0.0, 1.0]
[camera]
position = [3.0, 6.0, 9.5]
target = [0.0, 0.0, 0.0]
fov_y_deg = 45
[[lights]]
position = [-3.0, 3.0, 3.5]
[materials.paving]
albedo = "../textures/paving_albedo.png"
height = "../textures/paving_height.png"
height_scale = 0.14
displace = true
[[objects]]
mesh = "grid"
size = [8.0, 8.0]
cells = [4, 4]
uv_repeat = [2.0, 2.0]
material = "paving"
"#;

#[test]
fn displaced_patch_edges_are_watertight() {
    let mut gpu = Gpu::new();
    let scene = |tess: &str| {
        parse(&format!(
            "{WATERTIGHT_GROUND}tessellation = {tess}\n{}",
            under_plane(8.0, 0.01)
        ))
    };
    let variants = [
        "{ mode = \"fixed\", level = 7, spacing = \"equal\" }",
        "{ mode = \"fixed\", level = 19, spacing = \"equal\" }",
        "{ mode = \"fixed\", level = 6.3, spacing = \"fractional_odd\" }",
        "{ mode = \"fixed\", level = 6.3, spacing = \"fractional_even\" }",
        // Adaptive levels differ from patch to patch (near patches are finer), so neighbours
        // with different inner levels must still agree on every shared edge.
        "{ mode = \"adaptive\", target_px = 6, spacing = \"fractional_odd\" }",
        "{ mode = \"adaptive\", target_px = 3, spacing = \"equal\" }",
        "{ mode = \"adaptive\", target_px = 10, spacing = \"fractional_even\" }",
        "{ mode = \"fixed\", level = 5, domain = \"triangles\" }",
    ];
    for v in variants {
        let f = gpu.render(&scene(v), &RenderOptions::default());
        let img = common::srgb(&f);
        let px = (img.width() * img.height()) as usize;
        assert!(
            background(img) > px / 20,
            "the background shows around the ground ({v})"
        );
        assert!(
            background(img) + holes(img) < px * 3 / 4,
            "the ground fills the middle ({v})"
        );
        assert_eq!(holes(img), 0, "cracks between patches with {v}");
        if v.contains("adaptive") {
            // Mixed levels: the triangle count is not that of any one uniform level.
            let tris = f.stats.pipeline_statistics.unwrap().clipping_invocations;
            let uniform: Vec<u64> = (1..=64u64).map(|l| 16 * 2 * l * l).collect();
            assert!(!uniform.contains(&tris), "{v}: {tris} triangles look uniform");
        }
    }
    // Positive control on every driver: outer levels that disagree across every shared edge
    // (a patch's left edge at 3 against its neighbour's right edge at 11) leave T-junctions,
    // and the displaced vertices on the finer side open thin cracks the check must see.
    let mismatched = "{ mode = \"fixed\", outer = [3, 11, 5, 13], inner = [7, 7] }";
    let f = gpu.render(&scene(mismatched), &RenderOptions::default());
    let cracked = holes(common::srgb(&f));
    println!("mismatched outer levels: {cracked} hole pixels");
    assert!(
        cracked > 0,
        "the hole check must see the cracks of mismatched outer levels"
    );
    assert_anisotropic_control(&mut gpu, &variants.map(scene), "patch edges");
    gpu.finish();
}

/// The anisotropic height sampler that cracked shared edges on Debian 12's lavapipe (Mesa
/// 22.3.6): there it must make the hole check fail at the given scenes; Mesa 25's lavapipe (the
/// pinned driver) and other drivers sample it watertight, which is reported, not asserted.
fn assert_anisotropic_control(gpu: &mut Gpu, scenes: &[tessera::scene::Scene], what: &str) {
    let mut cracked = 0;
    let mut driver = String::new();
    for s in scenes {
        let f = gpu.render(
            s,
            &RenderOptions {
                testing: tessera::TestKnobs {
                    anisotropic_height_sampler: true,
                    ..Default::default()
                },
                ..Default::default()
            },
        );
        cracked += holes(common::srgb(&f));
        driver = format!("{} {}", f.stats.device, f.stats.driver);
    }
    println!("{what} with anisotropic height sampling on {driver}: {cracked} hole pixels");
    if driver.contains("llvmpipe") && driver.contains("Mesa 22.") {
        assert!(
            cracked > 0,
            "{what}: Mesa 22's lavapipe cracks with anisotropic height sampling"
        );
    }
}

#[test]
fn a_full_range_cliff_stays_finite_and_closed() {
    // A block at 65535 on a ground at 0: the steepest displacement a map can ask for, with the
    // derived normal map at its steepest too. Its four cliffs run along u, v = 0.5 and 0.75,
    // shared edges of the 4×4 patches, so the walls of neighbouring patches meet on them.
    let mut gpu = Gpu::new();
    let dir = tempfile::tempdir().unwrap();
    let cliff: image::ImageBuffer<image::Luma<u16>, Vec<u16>> = image::ImageBuffer::from_fn(64, 64, |x, y| {
        let up = (32..48).contains(&x) && (32..48).contains(&y);
        image::Luma([if up { 65535 } else { 0 }])
    });
    cliff.save(dir.path().join("cliff.png")).unwrap();
    let text = r#"
[render]
width = 256
height = 192
background = [1.0, 0.0, 1.0]
[camera]
position = [1.9, 2.2, 2.6]
target = [0.0, 0.1, 0.0]
[[lights]]
position = [-1.0, 2.0, 1.0]
[materials.m]
diffuse = [0.6, 0.6, 0.6]
height = "cliff.png"
height_scale = 0.5
displace = true
normal_map = "derive"
normal_kernel = "central"
address = "clamp"
[[objects]]
mesh = "grid"
size = [2.0, 2.0]
cells = [4, 4]
material = "m"
tessellation = { mode = "fixed", level = 13 }
"#;
    let text = format!("{text}{}", under_plane(2.0, 0.01));
    let scene = tessera::scene::Scene::parse(&dir.path().join("cliff.toml"), &text).unwrap();
    let f = gpu.render(
        &scene,
        &RenderOptions {
            format: ColorFormat::Rgba32Float,
            ..Default::default()
        },
    );
    let Pixels::Float(img) = &f.pixels else { panic!() };
    assert!(all_finite(img));
    let srgb = gpu.render(&scene, &RenderOptions::default());
    // Background shows around the ground, never through it: the green plane under the ground
    // shows through any gap, however wide.
    let img = common::srgb(&srgb);
    let px = (img.width() * img.height()) as usize;
    assert!(
        background(img) > px / 20 && background(img) < px * 9 / 10,
        "the ground is in view, framed"
    );
    assert_eq!(holes(img), 0, "the cliff's walls must close the surface");
    // Positive control on every driver: outer levels that disagree across shared edges open
    // the cliff's walls.
    let mismatched = text.replace(
        "tessellation = { mode = \"fixed\", level = 13 }",
        "tessellation = { mode = \"fixed\", outer = [3, 11, 5, 13], inner = [13, 13] }",
    );
    assert_ne!(mismatched, text);
    let mismatched = tessera::scene::Scene::parse(&dir.path().join("cliff.toml"), &mismatched).unwrap();
    let n = holes(common::srgb(&gpu.render(&mismatched, &RenderOptions::default())));
    println!("cliff with mismatched outer levels: {n} hole pixels");
    assert!(n > 0, "the hole check must see cracks along the cliff");
    assert_anisotropic_control(&mut gpu, &[scene], "the cliff");
    gpu.finish();
}
