//! The soak tests' frame loop and host-memory reading (`tests/gpu/soak.rs`, `tests/soak_rss.rs`).

use tessera::scene::Scene;
use tessera::OffscreenTarget;
use tessera::{FrameParams, GpuScene, PrepareOptions};

/// Resident set size in KiB (Linux `/proc/self/statm`, pages of 4 KiB).
pub fn rss_kib() -> u64 {
    let s = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    s.split_whitespace()
        .nth(1)
        .and_then(|v| v.parse::<u64>().ok())
        .unwrap_or(0)
        * 4
}

/// Draws `scene` `frames` times at 192×108 through one prepared scene (a new one every
/// `rebuild_every` frames, the last dropped), calling `after(frame)` after each frame.
pub fn soak_frames(
    renderer: &tessera::Renderer,
    scene: &Scene,
    frames: u32,
    rebuild_every: Option<u32>,
    mut after: impl FnMut(u32),
) {
    let ctx = renderer.context().clone();
    let (w, h) = (192, 108);
    let target = OffscreenTarget::new(&ctx, w, h, tessera_vk::ColorFormat::Rgba8Srgb).unwrap();
    let opts = PrepareOptions {
        frames_in_flight: 2,
        ..Default::default()
    };
    let mut prepared = Some(GpuScene::prepare(renderer, scene, &target.desc(), &opts).unwrap());
    for f in 0..frames {
        if let Some(n) = rebuild_every {
            if f % n == 0 && f > 0 {
                drop(prepared.take());
                prepared = Some(GpuScene::prepare(renderer, scene, &target.desc(), &opts).unwrap());
            }
        }
        let mut p = FrameParams::from_scene(scene, w, h);
        p.slot = f % 2;
        target.draw(prepared.as_mut().unwrap(), &p, scene.background).unwrap();
        after(f);
    }
}
