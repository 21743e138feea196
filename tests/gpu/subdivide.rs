//! Compute subdivision (`tessera-subdivide`) against its CPU reference (`tessera-cbt`): the
//! same camera path gives the same leaf bits on the GPU as on the CPU, frame after frame; two
//! GPU runs agree; the leaves stay conforming while the camera moves.

use std::sync::Arc;

use glam::{DVec2, Mat4, Vec3};
use tessera::{Context, Uploads};
use tessera_cbt::terrain::{frustum_planes, Terrain, View};
use tessera_cbt::{check_conforming, Cbt, Subdivision};
use tessera_subdivide::{map_rule, HeightMap, Readback, Subdivider, SubdivisionDesc, TerrainRule};
use tessera_vk::conv::{Filter, TextureFormat};
use tessera_vk::{AddressMode, Image, Sampler, SamplerDesc};

use crate::common::holes::{background, holes};
use crate::common::Gpu;

const SIZE: f32 = 100.0;
const HEIGHT_PX: f32 = 360.0;
const FOV_Y: f32 = 1.0;

/// A flat 1×1 height map and the sampler the rule reads it with.
fn flat_height(ctx: &Arc<Context>, up: &mut Uploads) -> (Image, Sampler) {
    let image = up
        .texture("test.height", TextureFormat::R16Unorm, 1, 1, &[&[0, 0]])
        .expect("height texture");
    let sampler = Sampler::new(
        ctx,
        &SamplerDesc {
            name: "test.height.sampler",
            address: [AddressMode::Clamp; 2],
            filter: Filter::Bilinear,
        },
    )
    .expect("sampler");
    (image, sampler)
}

/// Frame `i` of a walk across the terrain, 3 m up, looking ahead and a little down.
fn camera(i: u32) -> (Vec3, Mat4) {
    let t = i as f32 / 8.0;
    let eye = Vec3::new(-30.0 + 12.0 * t, 3.0, -20.0 + 5.0 * (1.3 * t).sin());
    let ahead = Vec3::new((0.7 * t).cos(), -0.25, (0.7 * t).sin());
    let view = glam::camera::rh::view::look_at_mat4(eye, eye + ahead, Vec3::Y);
    (eye, tessera::projection(FOV_Y, 16.0 / 9.0, 0.1, 500.0) * view)
}

fn rule(i: u32, target_px: f32) -> TerrainRule {
    let (eye, view_proj) = camera(i);
    TerrainRule {
        view_proj,
        eye,
        pixels_per_unit: 0.5 * HEIGHT_PX / (0.5 * FOV_Y).tan(),
        near: 0.1,
        target_px,
        corner: Vec3::new(-0.5 * SIZE, 0.0, -0.5 * SIZE),
        axis_u: Vec3::new(SIZE, 0.0, 0.0),
        axis_v: Vec3::new(0.0, 0.0, SIZE),
        up: Vec3::Y,
        height_scale: 0.0,
        height_offset: 0.0,
        uv_repeat: glam::Vec2::ONE,
    }
}

/// The CPU reference's view of the same rule (in double precision).
fn cpu_view(r: &TerrainRule) -> View {
    View {
        eye: r.eye.as_dvec3(),
        pixels_per_unit: r.pixels_per_unit as f64,
        near: r.near as f64,
        target_px: r.target_px as f64,
        planes: frustum_planes(r.view_proj.as_dmat4()),
    }
}

/// Runs `frames` updates on the GPU, one submission each, and returns the bits after each.
fn gpu_run(ctx: &Arc<Context>, depth: u32, frames: u32, target_px: f32) -> Vec<Readback> {
    let mut up = Uploads::new(ctx);
    let (image, sampler) = flat_height(ctx, &mut up);
    let height = HeightMap {
        view: image.view(),
        sampler: sampler.raw(),
    };
    let desc = SubdivisionDesc {
        max_depth: depth,
        frames_in_flight: 2,
    };
    let mut sub = Subdivider::new(ctx, tessera::shaders::SHADERS, &desc, height, &mut up).expect("subdivider");
    up.submit_and_wait("test.subdivide.uploads").expect("uploads");
    let mut out: Vec<Readback> = Vec::new();
    let mut ms = 0.0;
    for i in 0..frames {
        let block = map_rule(&rule(i, target_px));
        let t = std::time::Instant::now();
        ctx.submit_and_wait("test.subdivide.update", |cmd| {
            sub.record_update(cmd, i % 2, &block).expect("record");
            Ok(())
        })
        .expect("update");
        ms += t.elapsed().as_secs_f64() * 1e3;
        out.push(sub.read_back().expect("read back"));
    }
    eprintln!(
        "depth {depth}: {:.2} ms an update (submitted and waited for), {} leaves at the end, heap {} bytes",
        ms / frames as f64,
        out.last().map_or(0, |r| r.draw_vertices / 3),
        sub.heap_bytes()
    );
    drop(sub);
    drop((image, sampler));
    out
}

/// Each GPU update against one CPU update from the tree the GPU had before it: the same leaf
/// bits, every frame. Depths 6 to 20 (the shallowest tree allowed to a 2.6 MB heap), targets
/// 2 to 16 px, 4 to 264,000 leaves, split and merge in every run.
///
/// The GPU decides in f32 and the reference in f64, so a leaf within rounding of the target
/// could go either way; on this path none is, and the comparison is exact. It is what found
/// lavapipe's lost atomics (see `tessera_subdivide`'s `map_group_size`).
#[test]
fn each_gpu_update_is_the_cpu_references_update() {
    let gpu = Gpu::new();
    let ctx = gpu.renderer.context().clone();
    let terrain = Terrain {
        size: SIZE as f64,
        height: &|_: DVec2| 0.0,
        height_range: (0.0, 0.0),
    };
    for (depth, target_px, frames) in [
        (6u32, 4.0f32, 8u32),
        (10, 6.0, 12),
        (16, 8.0, 24),
        (20, 2.0, 20),
        (13, 16.0, 9),
    ] {
        let runs = gpu_run(&ctx, depth, frames, target_px);
        let mut before = Cbt::new(depth).unwrap();
        let (mut most, mut merges) = (0, 0);
        for (i, r) in runs.into_iter().enumerate() {
            let at = format!("depth {depth}, {target_px} px, frame {i}");
            let view = cpu_view(&rule(i as u32, target_px));
            let mut cpu = Subdivision::from_cbt(before);
            merges += cpu.update(|k, _| terrain.want(&view, k)).merges;
            let after = Cbt::from_bits(depth, r.bits).unwrap();
            assert_eq!(r.sums, after.sums(), "{at}: the GPU's sums are its bits' sums");
            check_conforming(&after).unwrap_or_else(|e| panic!("{at}: {e}"));
            assert_eq!(
                r.draw_vertices,
                3 * after.leaf_count(),
                "{at}: the draw is three vertices a leaf"
            );
            assert!(
                &after == cpu.cbt(),
                "{at}: the GPU's leaves differ from the reference's update"
            );
            most = most.max(after.leaf_count());
            before = after;
        }
        assert!(merges > 0, "depth {depth}: the path merges too");
        eprintln!("depth {depth}, {target_px} px: {frames} updates equal to the reference; up to {most} leaves, {merges} merges");
    }
    drop(ctx);
    gpu.finish();
}

/// The same camera path twice, drawn as a scene: the same leaves and the same image at every
/// frame, the tree mid-adaptation included.
#[test]
fn two_scene_runs_draw_the_same_frames() {
    let gpu = Gpu::new();
    let scene = watertight_ground("{ target_px = 4, max_depth = 16 }");
    let (a, b) = (
        walk(&gpu, &scene, 12, Default::default()),
        walk(&gpu, &scene, 12, Default::default()),
    );
    assert_eq!(a, b, "two runs of one camera path");
    assert!(
        a.windows(2).any(|w| w[0].image != w[1].image),
        "the frames differ along the path"
    );
    eprintln!(
        "two runs of 12 frames: identical leaves and images, {} leaves at the end",
        a.last().unwrap().leaves
    );
    gpu.finish();
}

/// The same camera path twice gives the same bits after every frame: the passes do not
/// depend on the order threads run in.
#[test]
fn two_gpu_runs_give_the_same_leaves() {
    let gpu = Gpu::new();
    let ctx = gpu.renderer.context().clone();
    let (a, b) = (gpu_run(&ctx, 18, 16, 3.0), gpu_run(&ctx, 18, 16, 3.0));
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(x == y, "frame {i}: the runs differ");
    }
    let leaves = a.last().unwrap().draw_vertices / 3;
    assert!(leaves > 5_000, "the path refines the terrain ({leaves} leaves)");
    eprintln!("two runs of 16 frames at depth 18: identical, {leaves} leaves at the end");
    drop(ctx);
    gpu.finish();
}

/// A paved ground of 8 m × 8 m, displaced up to 0.3 m, subdivided (`{subdivision}`), over an
/// unlit green plane (a hole shows green) and a magenta background (as in
/// `tests/gpu/watertight.rs`). The plane is 0.6 m smaller on each side, so that the cameras of
/// [`walk`] (at least 0.55 m down per metre across) never see it past the ground's raised rim.
fn watertight_ground(subdivision: &str) -> tessera::scene::Scene {
    crate::common::parse(&format!(
        r#"
[render]
width = 320
height = 240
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
height_scale = 0.3
displace = true
[[objects]]
mesh = "grid"
size = [8.0, 8.0]
uv_repeat = [2.0, 2.0]
material = "paving"
subdivision = {subdivision}
{marker}"#,
        marker = crate::common::holes::marker_plane(6.8, -0.01)
    ))
}

/// What one frame of [`walk`] showed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Seen {
    /// Green (hole) pixels.
    holes: usize,
    /// Magenta (background) pixels.
    background: usize,
    leaves: u32,
    /// A hash of the image's bytes.
    image: u64,
}

/// Draws `scene` along a camera path of `frames` frames, one update each (so the tree is
/// mid-adaptation, the case a T-junction would show in), and returns what each frame showed.
fn walk(gpu: &Gpu, scene: &tessera::scene::Scene, frames: u32, knobs: tessera::TestKnobs) -> Vec<Seen> {
    let ctx = gpu.renderer.context();
    let (w, h) = (scene.width, scene.height);
    let t = tessera::OffscreenTarget::new(ctx, w, h, tessera_vk::ColorFormat::Rgba8Srgb).expect("target");
    let opts = tessera::PrepareOptions {
        frames_in_flight: 1,
        testing: knobs,
        ..Default::default()
    };
    let mut prepared = tessera::GpuScene::prepare(&gpu.renderer, scene, &t.desc(), &opts).expect("prepare");
    let mut out = Vec::new();
    for i in 0..frames {
        let mut camera = scene.camera;
        let a = i as f64 * 0.35;
        camera.position = glam::DVec3::new(9.0 * a.sin(), 7.0 + 2.0 * (0.5 * a).cos(), 9.0 * a.cos());
        let params = tessera::FrameParams::from_camera(scene, &camera, w, h);
        t.draw(&mut prepared, &params, scene.background).expect("draw");
        let tessera::Pixels::Srgb8(img) = t.read().expect("read") else {
            panic!("an sRGB target")
        };
        let leaves = prepared.subdivision_leaves().expect("leaves")[0];
        let mut hash = std::collections::hash_map::DefaultHasher::new();
        std::hash::Hash::hash(img.as_raw(), &mut hash);
        out.push(Seen {
            holes: holes(&img),
            background: background(&img),
            leaves,
            image: std::hash::Hasher::finish(&hash),
        });
    }
    out
}

/// Longest-edge bisection keeps the leaves conforming, and the vertex stage displaces a shared
/// corner identically in every leaf: no hole through the ground at any frame of a moving camera,
/// from the first update (4 leaves) to over 10,000, at targets of 2 to 24 px.
#[test]
fn subdivided_ground_is_watertight_while_the_camera_moves() {
    let gpu = Gpu::new();
    for (table, frames) in [
        ("{ target_px = 2, max_depth = 18 }", 20),
        ("{ target_px = 7, max_depth = 13 }", 14),
        ("{ target_px = 24, max_depth = 24 }", 10),
    ] {
        let seen = walk(&gpu, &watertight_ground(table), frames, Default::default());
        let px = 320 * 240;
        for (
            i,
            &Seen {
                holes,
                background,
                leaves,
                ..
            },
        ) in seen.iter().enumerate()
        {
            assert_eq!(holes, 0, "{table} frame {i}: {holes} hole pixels ({leaves} leaves)");
            assert!(
                background > px / 20,
                "{table} frame {i}: the background shows around the ground"
            );
            assert!(
                background < px * 3 / 4,
                "{table} frame {i}: the ground fills the middle"
            );
        }
        let leaves: Vec<u32> = seen.iter().map(|s| s.leaves).collect();
        eprintln!("{table}: leaves per frame {leaves:?}, no hole pixel");
        assert!(leaves.windows(2).any(|w| w[0] != w[1]), "{table}: the tree adapts");
    }
    let most = walk(
        &gpu,
        &watertight_ground("{ target_px = 2, max_depth = 18 }"),
        20,
        Default::default(),
    )
    .iter()
    .map(|s| s.leaves)
    .max()
    .unwrap();
    assert!(most > 10_000, "the finest walk reaches {most} leaves");
    gpu.finish();
}

/// Positive controls. On every driver: odd leaves raised 2 cm (`crack_subdivided_leaves`) open
/// steps along shared leaf edges, and the same check finds holes. On Mesa 22's lavapipe, whose
/// defect it is, the anisotropic height sampler samples a shared corner differently in
/// neighbouring leaves and opens cracks too; Mesa 25's (the pinned driver) samples it
/// watertight, which is reported.
#[test]
fn the_hole_check_sees_cracked_leaves() {
    let gpu = Gpu::new();
    let ground = watertight_ground("{ target_px = 6, max_depth = 12 }");
    let stepped = tessera::TestKnobs {
        crack_subdivided_leaves: true,
        ..Default::default()
    };
    let holes: usize = walk(&gpu, &ground, 8, stepped).iter().map(|s| s.holes).sum();
    eprintln!("leaves stepped by 2 cm: {holes} hole pixels over 8 frames");
    assert!(holes > 0, "the check must see the cracks of stepped leaves");
    let anisotropic = tessera::TestKnobs {
        anisotropic_height_sampler: true,
        ..Default::default()
    };
    let holes: usize = walk(&gpu, &ground, 8, anisotropic).iter().map(|s| s.holes).sum();
    let (_, info) = crate::common::driver();
    eprintln!("anisotropic height sampler on {info}: {holes} hole pixels over 8 frames");
    if info.starts_with("Mesa 22.") {
        assert!(holes > 0, "Mesa 22's lavapipe cracks with anisotropic height sampling");
    }
    gpu.finish();
}

/// Effect economy: a scene that subdivides nothing builds no compute pipeline and runs no
/// compute invocation (counted by the GPU); a subdivided one runs the passes, lists their
/// pipelines, draws its leaves with no tessellation (though its material displaces) and
/// settles to a fixed point before the frame.
#[test]
fn only_a_subdivided_scene_runs_compute() {
    let mut gpu = Gpu::new();
    for plain in ["assets/scenes/paved_ground.toml", "assets/scenes/terrain.toml"] {
        let f = gpu.render_file(plain);
        let ps = f.stats.pipeline_statistics.expect("pipeline statistics on lavapipe");
        assert_eq!(ps.compute_shader_invocations, 0, "{plain}");
        assert!(f.stats.prepared.compute_pipelines.is_empty(), "{plain}");
        assert!(f.stats.subdivision_leaves.is_empty(), "{plain}");
        assert_eq!(f.stats.prepared.subdivision_heap_bytes, 0, "{plain}");
    }
    let f = gpu.render(
        &watertight_ground("{ target_px = 6, max_depth = 16 }"),
        &tessera::RenderOptions::default(),
    );
    let ps = f.stats.pipeline_statistics.unwrap();
    assert!(ps.compute_shader_invocations > 0);
    assert_eq!(ps.tessellation_evaluation_shader_invocations, 0, "leaves, not patches");
    assert_eq!(
        f.stats.prepared.compute_pipelines,
        [
            "cbt_split.comp/d16",
            "cbt_merge.comp/d16",
            "cbt_reduce.comp/d16",
            "cbt_args.comp/d16"
        ]
    );
    let leaves = f.stats.subdivision_leaves[0];
    // The frame's GPU time splits into the compute passes and the rendering pass.
    assert_eq!(f.stats.gpu_compute_ms.len(), f.stats.gpu_ms.len());
    assert!(f.stats.gpu_compute_ms[0] > 0.0 && f.stats.gpu_compute_ms[0] < f.stats.gpu_ms[0]);
    // The leaf draw's vertices are three a leaf; the marker plane adds its own 4 to 6 (its
    // indexed draw may reuse shaded vertices).
    let v = ps.vertex_shader_invocations;
    assert!(
        (3 * leaves as u64 + 4..=3 * leaves as u64 + 6).contains(&v),
        "{v} vertices for {leaves} leaves"
    );
    assert!(leaves > 1_000, "{leaves} leaves");
    let img = crate::common::srgb(&f);
    assert_eq!(holes(img), 0, "no hole after settling");
    // A second frame of the same camera changes nothing: the settled tree is a fixed point.
    let twice = gpu.render(
        &watertight_ground("{ target_px = 6, max_depth = 16 }"),
        &tessera::RenderOptions {
            frames: 2,
            ..Default::default()
        },
    );
    assert_eq!(twice.stats.subdivision_leaves, f.stats.subdivision_leaves);
    // No NaN reaches a pixel (a float target keeps what the shader wrote).
    let float = gpu.render(
        &watertight_ground("{ target_px = 6, max_depth = 16 }"),
        &tessera::RenderOptions {
            format: tessera_vk::ColorFormat::Rgba32Float,
            ..Default::default()
        },
    );
    let tessera::Pixels::Float(img) = &float.pixels else {
        panic!("a float target")
    };
    assert!(tessera::all_finite(img), "every pixel finite");
    eprintln!(
        "settled at {leaves} leaves; {} compute invocations in the frame's update",
        ps.compute_shader_invocations
    );
    gpu.finish();
}

/// The leaves draw as lines too: `wireframe = "only"` shows their edges (more of them at a
/// finer target, over the same tree the shaded draw uses), and `"overlay"` draws them over the
/// shaded leaves with both pipelines.
#[test]
fn subdivided_leaves_draw_as_wireframes() {
    let mut gpu = Gpu::new();
    // Pixels of the wire colour (0.95 linear; only the lines are that bright here).
    let lines = |img: &image::RgbaImage| img.pixels().filter(|p| p.0[..3].iter().all(|&c| c > 240)).count();
    let mut seen = Vec::new();
    for px in [12, 4] {
        let table = format!("{{ target_px = {px}, max_depth = 16 }}");
        let shaded = gpu.render(&watertight_ground(&table), &tessera::RenderOptions::default());
        let wire = gpu.render(
            &watertight_ground(&format!("{table}\nwireframe = \"only\"")),
            &tessera::RenderOptions::default(),
        );
        let used = crate::common::pipelines_used(&wire);
        assert!(
            used.iter()
                .any(|p| p.starts_with("wire") && p.contains("subdivided_cbt_d16")),
            "{used:?}"
        );
        assert_eq!(
            wire.stats.subdivision_leaves, shaded.stats.subdivision_leaves,
            "{px} px: the same tree"
        );
        let n = lines(crate::common::srgb(&wire));
        assert_eq!(
            lines(crate::common::srgb(&shaded)),
            0,
            "{px} px: the shaded ground has no line colour"
        );
        seen.push((px, n, wire.stats.subdivision_leaves[0]));
    }
    eprintln!("(target px, line pixels, leaves): {seen:?}");
    assert!(seen[0].1 > 500, "{seen:?}");
    // Measured on lavapipe at 320×240: 13,357 line pixels for 1,855 leaves at 12 px, 24,631 for
    // 28,405 at 4 px (lines cover a third of the image by then, so they add less than leaves do).
    assert!(seen[1].2 > seen[0].2 * 4, "finer target, more leaves: {seen:?}");
    assert!(seen[1].1 > seen[0].1 * 3 / 2, "finer leaves, more lines: {seen:?}");
    let overlay = gpu.render(
        &watertight_ground("{ target_px = 8, max_depth = 16 }\nwireframe = \"overlay\""),
        &tessera::RenderOptions::default(),
    );
    let used = crate::common::pipelines_used(&overlay);
    assert!(
        used.iter().any(|p| p.starts_with("shaded") && p.contains("subdivided")),
        "{used:?}"
    );
    assert!(
        used.iter()
            .any(|p| p.starts_with("wire_overlay") && p.contains("subdivided")),
        "{used:?}"
    );
    assert!(lines(crate::common::srgb(&overlay)) > 500);
    gpu.finish();
}

/// The terrain of `terrain_subdivided.toml` (200 m, 4 px, depth 24) as `tessera render` draws it,
/// settled, over the green hole marker at 320×180: no hole, with the sky (magenta) above.
#[test]
fn the_subdivided_terrain_is_watertight() {
    let mut gpu = Gpu::new();
    let path = crate::common::repo().join("assets/scenes/terrain_subdivided.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("width = 960\nheight = 540", "width = 320\nheight = 180")
        .replace("background = [0.55, 0.62, 0.72]", "background = [1.0, 0.0, 1.0]");
    let marker = crate::common::holes::marker_plane(190.0, -0.01);
    let scene = tessera::scene::Scene::parse(&path, &format!("{text}{marker}")).unwrap();
    assert_eq!((scene.width, scene.height), (320, 180));
    let f = gpu.render(&scene, &tessera::RenderOptions::default());
    let img = crate::common::srgb(&f);
    let leaves = f.stats.subdivision_leaves[0];
    eprintln!("terrain at 320×180: {leaves} leaves, {} sky pixels", background(img));
    assert_eq!(holes(img), 0, "{leaves} leaves");
    assert!(background(img) > 320 * 180 / 10, "the sky shows");
    assert!(leaves > 50_000, "{leaves} leaves");
    gpu.finish();
}
