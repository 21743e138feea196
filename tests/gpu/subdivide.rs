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
