//! Soak: the displaced default scene drawn 1,000 times through one prepared scene, and scenes
//! prepared and dropped every 10 frames. gpu-allocator's live memory and Tessera's object and
//! allocation counters stay flat after warm-up, and the validation layer
//! reports nothing, leaks included. Requests beyond the device's limits are clear errors, not
//! device loss.
//!
//! Host memory is measured in `tests/soak_rss.rs`, a process of its own (RSS is per process, and
//! the tests here run beside each other).

use crate::common;

use common::soak::{rss_kib, soak_frames};
use common::{load, Gpu};
use tessera::scene::Scene;
use tessera::RenderOptions;

struct Soak {
    rss_growth_kib: i64,
    gpu: (tessera_vk::MemoryReport, tessera_vk::MemoryReport),
    counters: (tessera_vk::Counters, tessera_vk::Counters),
}

/// [`soak_frames`], measured from frame 100 on.
fn soak(renderer: &tessera::Renderer, scene: &Scene, frames: u32, rebuild_every: Option<u32>) -> Soak {
    let ctx = renderer.context().clone();
    let (mut warm, mut end) = (None, None);
    soak_frames(renderer, scene, frames, rebuild_every, |f| {
        if f == 99 {
            warm = Some((rss_kib(), ctx.memory_report(), ctx.counters()));
        }
        if f + 1 == frames {
            end = Some((ctx.memory_report(), ctx.counters()));
        }
    });
    let ((rss0, gpu0, c0), (gpu1, c1)) = (warm.expect("at least 100 frames"), end.expect("frames > 0"));
    Soak {
        rss_growth_kib: rss_kib() as i64 - rss0 as i64,
        gpu: (gpu0, gpu1),
        counters: (c0, c1),
    }
}

#[test]
fn a_thousand_displaced_frames_under_validation_allocate_nothing() {
    let gpu = Gpu::new();
    let displaced = load("assets/scenes/paved_ground.toml");
    let s = soak(&gpu.renderer, &displaced, 1000, None);
    println!(
        "displaced default scene, 1,000 frames: GPU {:?} → {:?}; RSS +{} KiB (layer and driver included)",
        s.gpu.0, s.gpu.1, s.rss_growth_kib
    );
    assert_eq!(s.gpu.0, s.gpu.1, "gpu-allocator's live memory changed over 900 frames");
    let (a, b) = s.counters;
    assert_eq!(
        (a.allocations, a.objects, a.upload_bytes),
        (b.allocations, b.objects, b.upload_bytes),
        "drawing a prepared scene allocated, created or uploaded something"
    );
    // Scenes prepared and dropped every 10 frames leave no GPU memory behind.
    let s = soak(&gpu.renderer, &displaced, 300, Some(10));
    assert_eq!(
        s.gpu.0.allocations, s.gpu.1.allocations,
        "prepared scenes leak GPU allocations"
    );
    assert_eq!(
        s.gpu.0.allocated_bytes, s.gpu.1.allocated_bytes,
        "prepared scenes leak GPU memory"
    );
    // finish(): no validation message, and the leak report at device destruction is empty.
    gpu.finish();
}

#[test]
fn requests_beyond_the_device_are_clear_errors() {
    let mut gpu = Gpu::new();
    let scene = load("assets/scenes/quad_bricks_texture.toml");
    let max = gpu.renderer.context().caps().max_image_dimension_2d;
    // An output larger than the device's images (16384² is lavapipe's limit itself).
    let e = gpu
        .renderer
        .render(
            &scene,
            &RenderOptions {
                width: Some(max * 2),
                height: Some(16),
                ..Default::default()
            },
        )
        .err()
        .expect("refused");
    assert!(
        matches!(e, tessera::Error::ImageSize { .. })
            && e.to_string().contains(&format!("must be 1..={max} on this device")),
        "{e}"
    );
    // A texture wider than the device's images (32768 wide on lavapipe).
    let img = tessera_vk::Image::texture(
        gpu.renderer.context(),
        "test.too_large",
        tessera_vk::TextureFormat::Rgba8Unorm,
        max * 2,
        1,
        &[&vec![0u8; (max * 2 * 4) as usize]],
    );
    let e = img.err().expect("refused").to_string();
    assert!(e.contains("maxImageDimension2D"), "{e}");
    // Still healthy afterwards: no device loss.
    gpu.render(&scene, &RenderOptions::default());
    gpu.finish();
}
