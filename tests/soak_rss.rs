//! Soak, host memory: RSS stays flat over 1,000 frames (the textured quad, the normal-mapped
//! quad and the displaced default scene) and over 100 scenes prepared and dropped. Its own test
//! binary, so no other test shares the process's RSS; the validation layer is off (its own
//! bookkeeping grows).
//!
//! The tangent-space normal-mapping variant used to grow RSS by about 0.26 MiB a frame on
//! lavapipe (Mesa 22.3): its geometry stages selected on a uniform (`to_light`'s light kind and
//! the mask of lights in use), which that driver leaks host memory for on every draw. Both are
//! branch-free now (`shaders/common.glsl`), and the normal-mapped scenes are asserted flat too.

mod common;

use common::load;
use common::soak::{rss_kib, soak_frames};
use tessera::scene::Scene;

/// RSS growth (KiB) over frames 400–700 and 700–1,000, and the GPU memory at frame 100 and at
/// the end.
fn soak(
    renderer: &tessera::Renderer,
    scene: &Scene,
    frames: u32,
    rebuild_every: Option<u32>,
) -> ([i64; 2], tessera_vk::MemoryReport, tessera_vk::MemoryReport) {
    let ctx = renderer.context().clone();
    let (mut warm, mut end) = (ctx.memory_report(), ctx.memory_report());
    let mut rss = [0i64; 3];
    soak_frames(renderer, scene, frames, rebuild_every, |f| {
        if f == 99 {
            warm = ctx.memory_report();
        }
        let done = f + 1;
        let window = [frames * 2 / 5, frames * 7 / 10, frames]
            .iter()
            .position(|&w| w == done);
        if let Some(k) = window {
            rss[k] = rss_kib() as i64;
        }
        if done == frames {
            end = ctx.memory_report();
        }
    });
    ([rss[1] - rss[0], rss[2] - rss[1]], warm, end)
}

#[test]
fn host_memory_stays_flat_over_a_thousand_frames_and_a_hundred_scenes() {
    let ctx = std::sync::Arc::new(
        tessera_vk::Context::new(&tessera_vk::ContextDesc {
            validation: tessera_vk::Validation::Off,
            ..tessera_vk::ContextDesc::from_env()
        })
        .unwrap(),
    );
    let renderer = tessera::Renderer::new(&ctx).unwrap();
    let fixed = load("assets/scenes/quad_bricks_texture.toml");
    let normal_mapped = load("assets/scenes/quad_bricks_normalmap.toml");
    // The displaced, normal-mapped default scene: the soak the issue names.
    let default_scene = load("assets/scenes/paved_ground.toml");
    let runs = [
        (&fixed, None),
        (&fixed, Some(10)),
        (&normal_mapped, None),
        (&default_scene, None),
        (&default_scene, Some(10)),
    ];
    for (scene, rebuild) in runs {
        let (growth, gpu0, gpu1) = soak(&renderer, scene, 1000, rebuild);
        let how = if rebuild.is_some() {
            "a new scene every 10 frames"
        } else {
            "one prepared scene"
        };
        println!(
            "{} ({how}): RSS {:+} KiB over frames 400–700, {:+} KiB over 700–1,000; GPU {gpu0:?} → {gpu1:?}",
            scene.file.file_name().unwrap().to_string_lossy(),
            growth[0],
            growth[1]
        );
        assert_eq!(gpu0.allocations, gpu1.allocations);
        // A leak grows both windows; malloc or the driver growing a pool once (a 32 MiB step was
        // seen in some runs) grows one. 4 MiB over 300 frames is 14 KiB a frame (the leak this
        // test once recorded was 260 KiB a frame).
        assert!(
            growth[0].min(growth[1]) < 4 << 10,
            "RSS grew {} and {} KiB in two 300-frame windows",
            growth[0],
            growth[1]
        );
    }
    drop(renderer);
    assert_eq!(std::sync::Arc::strong_count(&ctx), 1);
}
