//! The example engine (`examples/embed/main.rs`) embeds Tessera in its own device, allocator,
//! messenger, command buffers and dynamic-rendering pass. These tests run it and check that what
//! it draws is what `tessera render` draws, that its own object is depth-tested against the
//! displaced ground, that its messenger sees nothing, and that frames after the first create nothing.

#[path = "../../examples/embed/main.rs"]
mod example;

use crate::common;

use std::sync::Arc;

use example::{EngineOptions, EngineReport};
use tessera::RenderOptions;
use tessera_vk::{Context, ContextDesc, Validation};

const SCENE: &str = "assets/scenes/paved_ground.toml";

fn run(o: EngineOptions) -> EngineReport {
    run_scene(SCENE, o)
}

fn run_scene(scene: &str, o: EngineOptions) -> EngineReport {
    let _ = env_logger::builder().is_test(true).try_init();
    let r = example::run(&common::repo().join(scene), &o).unwrap_or_else(|e| panic!("engine: {e}"));
    assert!(
        r.messages.is_empty(),
        "the engine's messenger saw {} message(s):\n{}",
        r.messages.len(),
        r.messages.join("\n")
    );
    r
}

/// `tessera render` of the scene from each of the engine's cameras, at the engine's size.
fn offscreen(r: &EngineReport, o: &EngineOptions) -> Vec<image::RgbaImage> {
    offscreen_scene(SCENE, r, o)
}

fn offscreen_scene(scene: &str, r: &EngineReport, o: &EngineOptions) -> Vec<image::RgbaImage> {
    let ctx = Arc::new(
        Context::new(&ContextDesc {
            validation: Validation::On,
            ..ContextDesc::from_env()
        })
        .unwrap(),
    );
    let log = ctx.message_log();
    let mut renderer = tessera::Renderer::new(&ctx).unwrap();
    let base = common::load(scene);
    let frames = r
        .cameras
        .iter()
        .map(|&c| {
            let mut s = base.clone();
            s.camera.position = c.as_dvec3();
            let f = renderer
                .render(
                    &s,
                    &RenderOptions {
                        width: Some(o.width),
                        height: Some(o.height),
                        ..Default::default()
                    },
                )
                .unwrap();
            f.pixels.as_srgb8().unwrap().clone()
        })
        .collect();
    drop(renderer);
    drop(ctx);
    assert!(log.take().is_empty());
    frames
}

fn red(p: &image::Rgba<u8>) -> bool {
    p.0[0] == 255 && p.0[1] == 0 && p.0[2] == 0
}

#[test]
fn engine_frames_equal_tessera_render_and_later_frames_create_nothing() {
    let o = EngineOptions {
        own_object: false,
        ..Default::default()
    };
    let r = run(o);
    assert_eq!(r.frames.len(), 3);
    assert_ne!(r.cameras[0], r.cameras[2], "the camera moves");
    assert_ne!(r.frames[0].as_raw(), r.frames[2].as_raw(), "and the image with it");
    for (i, (engine, reference)) in r.frames.iter().zip(offscreen(&r, &o)).enumerate() {
        assert!(
            engine.as_raw() == reference.as_raw(),
            "frame {i}: the engine's image differs from tessera render's ({:?})",
            tessera::testing::flip_stats(&reference, engine, 0.99)
        );
    }
    // Counted, not assumed: frames 2 and 3 allocate, upload, create and submit nothing.
    let (first, first_allocs) = r.counters_after_first;
    let (last, last_allocs) = r.counters_after_last;
    assert_eq!(first, last, "Tessera's counters moved after frame 1");
    assert_eq!(
        first_allocs, last_allocs,
        "the engine allocator's live allocations changed"
    );
    assert!(
        first.allocations > 0 && first.objects > 0 && first.upload_bytes > 0,
        "{first:?}"
    );
}

/// Image-based lighting through the embedding API: the engine's frames of a scene with an
/// environment (set 3 bound inside `GpuScene::record`, the engine's own state rebound after)
/// equal `tessera render`'s, with the engine's messenger silent.
#[test]
fn an_environment_lights_the_engines_frames_as_it_lights_tessera_render() {
    let scene = "assets/scenes/metal_bricks_environment.toml";
    let o = EngineOptions {
        own_object: true,
        frames: 2,
        ..Default::default()
    };
    let r = run_scene(scene, o);
    let plain = EngineOptions { own_object: false, ..o };
    let r2 = run_scene(scene, plain);
    for (i, (engine, reference)) in r2.frames.iter().zip(offscreen_scene(scene, &r2, &plain)).enumerate() {
        assert!(
            engine.as_raw() == reference.as_raw(),
            "frame {i}: the engine's image differs from tessera render's ({:?})",
            tessera::testing::flip_stats(&reference, engine, 0.99)
        );
    }
    // With its own box drawn in the same pass, the engine's messenger stays silent too.
    assert_eq!(r.frames.len(), 2);
}

#[test]
fn the_engines_own_object_is_hidden_where_the_ground_is_in_front() {
    let one = EngineOptions {
        frames: 1,
        ..Default::default()
    };
    let both = run(one);
    let alone = run(EngineOptions { tessera: false, ..one });
    let ground = run(EngineOptions {
        own_object: false,
        ..one
    });
    let (both, alone, ground) = (&both.frames[0], &alone.frames[0], &ground.frames[0]);
    let mut silhouette = 0;
    let mut visible = 0;
    let mut hidden = 0;
    for ((b, a), g) in both.pixels().zip(alone.pixels()).zip(ground.pixels()) {
        if red(a) {
            silhouette += 1;
            if red(b) {
                visible += 1;
            } else {
                hidden += 1;
                assert_eq!(b, g, "where the box is hidden, the ground is drawn");
            }
        } else {
            assert_eq!(b, g, "outside the box, the ground alone");
        }
    }
    println!("box silhouette {silhouette} px: {visible} visible, {hidden} behind the displaced ground");
    assert!(visible > 200, "the box shows above the ground ({visible} px)");
    assert!(hidden > 50, "the ground in front hides part of the box ({hidden} px)");
}

#[test]
fn reversed_z_and_4x_msaa_targets_work() {
    let base = run(EngineOptions {
        own_object: false,
        frames: 1,
        ..Default::default()
    });
    let reversed = run(EngineOptions {
        own_object: false,
        frames: 1,
        reversed_z: true,
        ..Default::default()
    });
    let msaa = run(EngineOptions {
        own_object: false,
        frames: 1,
        samples: 4,
        reversed_z: true,
        ..Default::default()
    });
    let (m, _) = tessera::testing::flip_stats(&base.frames[0], &reversed.frames[0], 0.99);
    println!("reversed-Z against LESS depth: FLIP mean {m:.5}");
    assert!(m < 0.01, "reversed-Z draws the same scene (FLIP mean {m})");
    let (m, _) = tessera::testing::flip_stats(&base.frames[0], &msaa.frames[0], 0.99);
    println!("4x MSAA + reversed-Z against 1 sample: FLIP mean {m:.5}");
    assert!(m < 0.05, "4x MSAA draws the same scene (FLIP mean {m})");
    assert_ne!(
        base.frames[0].as_raw(),
        msaa.frames[0].as_raw(),
        "4 samples resolve to different edge pixels than 1"
    );
}

/// A subdivided scene in the engine: `record_compute` goes into the engine's command buffer
/// before its pass, the tree refines over the frames (one update each), and the engine's
/// messenger sees nothing.
#[test]
fn the_engine_runs_compute_subdivision_before_its_pass() {
    let _ = env_logger::builder().is_test(true).try_init();
    let o = EngineOptions {
        own_object: false,
        frames: 12,
        ..Default::default()
    };
    let scene = common::repo().join("assets/scenes/ground_subdivided.toml");
    let r = example::run(&scene, &o).unwrap_or_else(|e| panic!("engine: {e}"));
    assert!(r.messages.is_empty(), "messages: {:?}", r.messages);
    assert_eq!(r.frames.len(), 12);
    // Every frame draws the ground: neither all background nor no background.
    for (i, img) in r.frames.iter().enumerate() {
        let bg = img.get_pixel(0, 0).0;
        let near = |p: &image::Rgba<u8>| (0..3).all(|c| p.0[c].abs_diff(bg[c]) <= 2);
        let share = img.pixels().filter(|p| near(p)).count() as f32 / (img.width() * img.height()) as f32;
        assert!(
            (0.05..0.9).contains(&share),
            "frame {i}: {share} of the image is background"
        );
    }
}

/// The subdivided ground in the engine over the green hole marker, the tree refining over 12
/// frames of a moving camera (one update each, recorded by the engine's glue): no hole in any
/// frame. The marker is 1.5 m inside the ground's edges: the engine's camera sinks to 2.7 m by
/// frame 11, where a ray passing under the ground's raised rim (0.3 m) falls only 0.2 m a metre,
/// and a 0.6 m inset showed 40 green pixels there, along the near edge with the background just
/// below them: the marker seen under the rim, not a crack.
#[test]
fn subdivided_ground_in_the_engine_has_no_hole() {
    let r = over_the_marker("ground_subdivided.toml", &[], 5.0, 12);
    assert_eq!(r.frames.len(), 12);
}

/// The terrain (`terrain_subdivided.toml`, 200 m, 4 px) in the engine, the tree refining
/// over 8 frames of the engine's moving camera, over the green marker: no hole in any frame. The
/// eye starts 8 m up (the scene's 2 m would sink into the 1.2 m relief along the engine's path,
/// which drops 0.3 m a frame), and the marker is 25 m inside the edges, past where a ray under
/// the far rim reaches.
#[test]
fn subdivided_terrain_in_the_engine_has_no_hole() {
    let r = over_the_marker(
        "terrain_subdivided.toml",
        &[("position = [0.0, 2.0, 96.0]", "position = [0.0, 8.0, 96.0]")],
        150.0,
        8,
    );
    assert_eq!(r.frames.len(), 8);
}

/// Runs the engine on built-in scene `name` with `edits` made to its text, a magenta background
/// and the green hole marker (`marker` m across) under it, for `frames` frames; fails on any
/// hole pixel (saving the frame) or engine message.
fn over_the_marker(name: &str, edits: &[(&str, &str)], marker: f32, frames: u32) -> EngineReport {
    let dir = tempfile::tempdir().unwrap();
    let textures = common::repo().join("assets/textures");
    let mut text = std::fs::read_to_string(common::repo().join("assets/scenes").join(name))
        .unwrap()
        .replace("\"../textures/", &format!("\"{}/", textures.display()))
        .replace("background = [0.55, 0.62, 0.72]", "background = [1.0, 0.0, 1.0]");
    for (from, to) in edits {
        assert!(text.contains(from), "{name} has no {from:?}");
        text = text.replace(from, to);
    }
    let path = dir.path().join(name);
    std::fs::write(&path, format!("{text}{}", common::holes::marker_plane(marker, -0.01))).unwrap();
    let o = EngineOptions {
        own_object: false,
        frames,
        ..Default::default()
    };
    let r = example::run(&path, &o).unwrap_or_else(|e| panic!("engine: {e}"));
    assert!(r.messages.is_empty(), "messages: {:?}", r.messages);
    for (i, img) in r.frames.iter().enumerate() {
        let background = common::holes::background(img);
        let holes = common::holes::holes(img);
        if holes > 0 {
            let p = common::repo().join(format!("target/embed-holes-{name}-frame{i}.png"));
            let _ = img.save(&p);
            panic!("{name} frame {i}: {holes} hole pixels; the frame is {}", p.display());
        }
        assert!(
            background > 0 && background < img.pixels().len() * 9 / 10,
            "{name} frame {i}: {background} background pixels"
        );
    }
    r
}
