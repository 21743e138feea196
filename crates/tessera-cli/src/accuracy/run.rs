//! Runs the sweeps of `tessera bench accuracy` and writes what they measured.

use std::sync::Arc;

use tessera::accuracy::{self, GeometricError, HeightField, Timing};
use tessera::scene::{MeshSpec, Scene};
use tessera::Renderer;
use tessera::{FrameParams, GpuScene, PrepareOptions};
use tessera::{OffscreenTarget, RenderOptions};

use super::plot::Metric;
use super::sweeps::sweeps;
use super::truth::ReferenceInfo;
use super::{AccuracyArgs, Row, Sweep, SWEEPS};
use crate::{user, Failure};

/// Sweeps whose error includes the geometric error of a displaced grid.
const GEOMETRIC: &[&str] = &["level", "spacing", "adaptive", "terrain", "terrain-4km"];
/// Sweeps whose reference is supersampled in shading, 4×4 shaded samples per pixel (rendered
/// at 4× the size with one sample per pixel and box-filtered down), not only by MSAA, which
/// shades once per pixel and so keeps a shading alias.
const SHADING_SUPERSAMPLED: &[&str] = &["specular-aa"];
/// Sweeps that measure temporal shimmer: each row and the reference again after the camera
/// moves [`SHIMMER_MOVE`], and the mean absolute change of the 8-bit image (0..1).
const SHIMMER: &[&str] = &["specular-aa"];
/// The shimmer's camera move: 1 mm sideways and 2 mm forward, about a third of a pixel's
/// footprint on the floor 2 m from the camera (so near pixels barely change) and many bumps'
/// width far away, where aliasing flickers.
const SHIMMER_MOVE: glam::DVec3 = glam::DVec3::new(0.001, 0.0, -0.002);

/// `s` seen from a camera moved by [`SHIMMER_MOVE`].
fn moved(s: &Scene) -> Scene {
    let mut m = s.clone();
    m.camera.position += SHIMMER_MOVE;
    m.camera.target += SHIMMER_MOVE;
    m
}

/// The mean absolute difference of two 8-bit images, over every colour channel, in 0..1.
fn mean_change(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let sum: u64 = a
        .pixels()
        .zip(b.pixels())
        .map(|(p, q)| {
            (0..3)
                .map(|c| (p.0[c] as i64 - q.0[c] as i64).unsigned_abs())
                .sum::<u64>()
        })
        .sum();
    sum as f64 / (3.0 * 255.0 * a.pixels().len().max(1) as f64)
}

/// The mean absolute change, over every colour channel in 0..1, of `a`'s difference from `r`
/// between two frames: what changes in `a` and not in the reference (aliasing's flicker).
fn excess_change(a0: &image::RgbaImage, a1: &image::RgbaImage, r0: &image::RgbaImage, r1: &image::RgbaImage) -> f64 {
    let mut sum = 0i64;
    for (((p0, p1), q0), q1) in a0.pixels().zip(a1.pixels()).zip(r0.pixels()).zip(r1.pixels()) {
        for c in 0..3 {
            let d = (p1.0[c] as i64 - p0.0[c] as i64) - (q1.0[c] as i64 - q0.0[c] as i64);
            sum += d.abs();
        }
    }
    sum as f64 / (3.0 * 255.0 * a0.pixels().len().max(1) as f64)
}

/// The sweep's reference image at `w × h`: the reference scene at 2× with the most MSAA, or
/// (shading-supersampled sweeps) at 4× with one sample, box-filtered down.
fn reference_image(
    r: &mut Renderer,
    scene: &Scene,
    name: &str,
    w: u32,
    h: u32,
    max_samples: u32,
) -> Result<image::RgbaImage, Failure> {
    let (k, samples) = if SHADING_SUPERSAMPLED.contains(&name) {
        (4, 1)
    } else {
        (2, max_samples)
    };
    let big = r.render(
        scene,
        &RenderOptions {
            width: Some(k * w),
            height: Some(k * h),
            samples: Some(samples),
            ..Default::default()
        },
    )?;
    Ok(accuracy::downsample(big.pixels.as_srgb8().expect("sRGB"), k))
}

fn depth_of(r: &Renderer, scene: &Scene, w: u32, h: u32) -> tessera::Result<(Vec<f32>, glam::Mat4, f32)> {
    let ctx = r.context().clone();
    let t = OffscreenTarget::with_samples(&ctx, w, h, tessera_vk::ColorFormat::Rgba8Srgb, 1)?;
    let params = FrameParams::from_scene(scene, w, h);
    let opts = PrepareOptions {
        frames_in_flight: 1,
        static_view_proj: Some(params.proj * params.view),
        static_origin: params.origin,
        ..Default::default()
    };
    // Depth is unprojected to world positions (the scene sits near the origin, so single
    // precision serves).
    let vp = params.proj * scene.camera.view();
    let mut g = GpuScene::prepare(r, scene, &t.desc(), &opts)?;
    g.settle_subdivision(&params)?;
    t.draw(&mut g, &params, scene.background)?;
    let depth = t.read_depth()?;
    let far = g.target().far_depth();
    drop(g);
    drop(t);
    Ok((depth, vp, far))
}

/// A displaced grid's height map, size, UV repeat, height scale, midlevel and model matrix.
type Grid = (
    tessera_normalmap::HeightMap,
    glam::Vec2,
    glam::Vec2,
    f32,
    f32,
    glam::Mat4,
);

/// The displaced grid of `scene` (the first tessellated, displaced grid object) and its map.
fn displaced_grid(scene: &Scene) -> Option<Grid> {
    scene.objects.iter().find_map(|o| {
        let MeshSpec::Grid { size, uv_repeat, .. } = &o.mesh else {
            return None;
        };
        o.tessellation.as_ref()?;
        let m = scene.materials.get(o.material.as_ref()?)?;
        if !m.displace {
            return None;
        }
        let map = tessera_normalmap::HeightMap::load(
            m.height.as_ref()?,
            tessera_normalmap::Channel::Luma,
            false,
            Default::default(),
        )
        .ok()?;
        Some((
            map,
            *size,
            *uv_repeat,
            m.height_scale,
            m.midlevel,
            o.transform.as_mat4(),
        ))
    })
}

fn size_for(scene: &Scene, quick: bool) -> (u32, u32) {
    let w = if quick { 320 } else { 640 };
    (
        w,
        ((w as f64 * scene.height as f64 / scene.width as f64).round() as u32).max(1),
    )
}

/// Writes `results.csv`, `report.md` and each sweep's plots into `--out`.
fn write_outputs(
    a: &AccuracyArgs,
    rows: &[Row],
    references: &[ReferenceInfo],
    caps: &tessera_vk::DeviceCaps,
) -> Result<(), Failure> {
    let device = caps.device_name.clone();
    let driver = format!("{} {}", caps.driver_name, caps.driver_info);
    let csv = super::out::csv(rows, &device, &driver, a.frames);
    let report = super::out::report(rows, references, &device, &driver, a);
    crate::output::write_atomic(&a.out.join("results.csv"), csv.as_bytes())?;
    crate::output::write_atomic(&a.out.join("report.md"), report.as_bytes())?;
    for name in SWEEPS {
        let sweep_rows: Vec<&Row> = rows.iter().filter(|r| r.sweep == *name).collect();
        if !sweep_rows.is_empty() {
            let png = super::plot::plot(name, &sweep_rows, Metric::Flip)?;
            crate::output::write_atomic(&a.out.join(format!("{name}.png")), &png)?;
        }
        if sweep_rows.iter().any(|r| r.geometric.is_some()) {
            let png = super::plot::plot(name, &sweep_rows, Metric::Geometric)?;
            crate::output::write_atomic(&a.out.join(format!("{name}-geometric.png")), &png)?;
        }
    }
    Ok(())
}

pub fn bench_accuracy(a: AccuracyArgs, ctx: Arc<tessera_vk::Context>) -> Result<(), Failure> {
    if a.frames < 10 {
        return Err(user(format!("--frames {}: time at least 10 frames", a.frames)));
    }
    let names: Vec<String> = match &a.sweeps {
        Some(v) => v.iter().map(|s| s.trim().to_string()).collect(),
        None => SWEEPS.iter().map(|s| s.to_string()).collect(),
    };
    if let Some(bad) = names.iter().find(|n| !SWEEPS.contains(&n.as_str())) {
        return Err(user(format!(
            "--sweeps {bad}: not a sweep; use some of {}",
            SWEEPS.join(",")
        )));
    }
    let user_scene = match &a.scene {
        Some(p) => Some(Scene::load(p).map_err(|e| Failure::from(tessera::Error::from(e)))?),
        None => None,
    };
    std::fs::create_dir_all(a.out.join("baked"))
        .map_err(|e| user(format!("--out {}: cannot create the folder: {e}", a.out.display())))?;
    let list = sweeps(user_scene.as_ref(), &names, a.quick, &a.out.join("baked"))?;
    if list.is_empty() {
        return Err(user(format!(
            "{}: nothing to sweep (no tessellation, derived normal map or other knob this command varies)",
            a.scene.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
        )));
    }
    let caps = ctx.caps().clone();
    let supported = tessera_vk::conv::map_sample_counts_list(caps.framebuffer_sample_counts);
    let max_samples = supported.iter().copied().filter(|&n| n <= 8).max().unwrap_or(1);
    let mut r = Renderer::new(&ctx)?;
    let total: usize = list.iter().map(|s| s.configs.len() + 1).sum();
    let bars = indicatif::MultiProgress::new();
    let bar = bars.add(indicatif::ProgressBar::new(total as u64));
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix:>22} {bar:30} {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut rows: Vec<Row> = Vec::new();
    let mut references = Vec::new();
    let mut measured = Measured::new();
    for sweep in list {
        bar.set_prefix(sweep.name);
        references.push(run_sweep(
            &mut r,
            &sweep,
            &a,
            max_samples,
            &supported,
            &bars,
            &bar,
            &mut rows,
            &mut measured,
        )?);
    }
    bar.finish_and_clear();
    mark_fronts(&mut rows);
    write_outputs(&a, &rows, &references, &caps)?;
    println!(
        "wrote {} ({} rows), report.md and the plots",
        a.out.join("results.csv").display(),
        rows.len()
    );
    for line in [
        super::out::terrain_headline(&rows),
        super::out::terrain_4km_headline(&rows),
    ]
    .into_iter()
    .flatten()
    {
        println!("{line}");
    }
    Ok(())
}

/// Temporal shimmer of a frame `f` of `scene`: its own mean change when the camera moves, the
/// reference's (`refs`: before and after the move), and the excess of the first over the second.
fn shimmer_of(
    r: &mut Renderer,
    scene: &Scene,
    f: &tessera::Frame,
    refs: (&image::RgbaImage, &image::RgbaImage),
    w: u32,
    h: u32,
) -> Result<(f64, f64, f64), Failure> {
    let size = RenderOptions {
        width: Some(w),
        height: Some(h),
        ..Default::default()
    };
    let m = r.render(&moved(scene), &size)?;
    let (a0, a1) = (f.pixels.as_srgb8().expect("sRGB"), m.pixels.as_srgb8().expect("sRGB"));
    Ok((
        mean_change(a0, a1),
        mean_change(refs.0, refs.1),
        excess_change(a0, a1, refs.0, refs.1),
    ))
}

/// The geometric error of `scene`'s displaced grid: its rendered depth against the height field.
fn geometric_of(r: &Renderer, scene: &Scene, grid: &Grid, w: u32, h: u32) -> Result<GeometricError, Failure> {
    let (depth, vp, far) = depth_of(r, scene, w, h)?;
    Ok(geometric_from(grid, &depth, vp, far, w, h))
}

/// The geometric error of a depth buffer drawn with `vp` against `grid`'s height field.
fn geometric_from(grid: &Grid, depth: &[f32], vp: glam::Mat4, far: f32, w: u32, h: u32) -> GeometricError {
    let (map, size, repeat, scale, mid, model) = grid;
    let field = HeightField {
        map,
        size: *size,
        uv_repeat: *repeat,
        scale: *scale,
        midlevel: *mid,
        model: *model,
    };
    accuracy::geometric_error(depth, w, h, vp, far, &field)
}

/// How one row is drawn: at `scale` times the sweep's size with `samples` (the GPU reference
/// as a row: 2× with the most MSAA), or as the scene asks.
#[derive(Clone, Copy)]
struct Draw {
    scale: u32,
    samples: Option<u32>,
    /// Timed frames, when not `--frames`.
    frames: Option<u32>,
}

const AS_ASKED: Draw = Draw {
    scale: 1,
    samples: None,
    frames: None,
};

/// Timed frames of the GPU reference's row in `--quick`: it costs up to 1.3 s a frame here (the
/// terrain at 2× with MSAA), so it is timed over 3, not `--frames`.
const QUICK_REFERENCE_FRAMES: u32 = 3;

/// What every row of a sweep is measured against.
struct Against<'a> {
    image: &'a image::RgbaImage,
    /// The reference before and after the shimmer's camera move (`SHIMMER` sweeps).
    moved: Option<&'a image::RgbaImage>,
    grid: Option<&'a Grid>,
    w: u32,
    h: u32,
}

/// Renders and times one setting, and measures it against `against`.
fn measure(
    r: &mut Renderer,
    sweep: &Sweep,
    a: &AccuracyArgs,
    (setting, scene): (&str, &Scene),
    draw: Draw,
    against: &Against,
) -> Result<Row, Failure> {
    let (w, h) = (against.w, against.h);
    let started = std::time::Instant::now();
    // The depth for the geometric error comes with the image where the row is single-sampled
    // at the sweep's size (a second prepare would settle a subdivided scene again).
    let depth_here = against.grid.is_some() && draw.scale == 1 && draw.samples.unwrap_or(scene.samples) == 1;
    let f = r.render(
        scene,
        &RenderOptions {
            width: Some(draw.scale * w),
            height: Some(draw.scale * h),
            samples: draw.samples,
            frames: draw.frames.unwrap_or(a.frames) + 1,
            read_depth: depth_here,
            ..Default::default()
        },
    )?;
    // Frame 1 compiles shaders on drivers that do so at first use; it is not timed.
    let timing = Timing::from_frames(f.stats.gpu_ms.get(1..).unwrap_or(&[]))
        .ok_or_else(|| user("this device's queue has no timestamps: GPU time cannot be measured"))?;
    let pixels = f.pixels.as_srgb8().expect("sRGB");
    let flip = if draw.scale > 1 {
        accuracy::flip_mean(against.image, &accuracy::downsample(pixels, draw.scale))
    } else {
        accuracy::flip_mean(against.image, pixels)
    };
    let shimmer = match against.moved {
        Some(r1) => Some(shimmer_of(r, scene, &f, (against.image, r1), w, h)?),
        None => None,
    };
    let geometric = match (against.grid, &f.depth) {
        (Some(g), Some(d)) => {
            let vp = FrameParams::from_scene(scene, w, h).proj * scene.camera.view();
            Some(geometric_from(g, &d.values, vp, d.far, w, h))
        }
        (Some(g), None) => Some(geometric_of(r, scene, g, w, h)?),
        (None, _) => None,
    };
    let ps = f.stats.pipeline_statistics.unwrap_or_default();
    log::info!(
        "{}: {setting}: {:.1} s wall (GPU {:.1} ms a frame)",
        sweep.name,
        started.elapsed().as_secs_f64(),
        timing.median_ms
    );
    Ok(Row {
        sweep: sweep.name.to_string(),
        scene: sweep.scene_name.clone(),
        setting: setting.to_string(),
        flip,
        geometric,
        height_scale: against.grid.map(|g| g.3),
        timing,
        triangles: ps.clipping_invocations,
        bytes: f.stats.prepared.vertex_bytes + f.stats.prepared.index_bytes + f.stats.prepared.texture_bytes,
        pareto: false,
        knee: false,
        gpu_reference: false,
        width: w,
        height: h,
        shimmer,
    })
}

/// Rows already measured in this run, by what they drew.
type Measured = std::collections::HashMap<String, Row>;

/// The sweep's reference: the traced truth where the tracer models the sweep's surface (and
/// then the GPU reference is measured as a row), else the GPU reference.
#[allow(clippy::too_many_arguments)]
fn reference_of(
    r: &mut Renderer,
    sweep: &Sweep,
    a: &AccuracyArgs,
    max_samples: u32,
    bars: &indicatif::MultiProgress,
    grid: Option<&Grid>,
    rows: &mut Vec<Row>,
    measured: &mut Measured,
) -> Result<(image::RgbaImage, ReferenceInfo), Failure> {
    let (w, h) = size_for(&sweep.reference, a.quick);
    let traced = match &sweep.truth {
        Some(t) => super::truth::reference(sweep.name, t, w, h, a.quick, bars)?,
        None => None,
    };
    if let Some((image, info)) = traced {
        let label = format!("{} at 2× with {max_samples}× MSAA", sweep.reference_label);
        let draw = Draw {
            scale: 2,
            samples: Some(max_samples),
            frames: a.quick.then_some(QUICK_REFERENCE_FRAMES),
        };
        let against = Against {
            image: &image,
            moved: None,
            grid,
            w,
            h,
        };
        // Sweeps that share a reference and a truth (level, spacing and adaptive) share its row.
        let key = format!("{:?} {:?} {w}×{h}", sweep.reference, sweep.truth);
        let row = match measured.get(&key) {
            Some(row) => Row {
                sweep: sweep.name.to_string(),
                scene: sweep.scene_name.clone(),
                ..row.clone()
            },
            None => Row {
                gpu_reference: true,
                ..measure(r, sweep, a, (&label, &sweep.reference), draw, &against)?
            },
        };
        measured.insert(key, row.clone());
        rows.push(row);
        return Ok((image, info));
    }
    let started = std::time::Instant::now();
    let image = reference_image(r, &sweep.reference, sweep.name, w, h, max_samples)?;
    let how = if SHADING_SUPERSAMPLED.contains(&sweep.name) {
        format!(
            "GPU: {}, at 4× the size with 1 sample, box-filtered down",
            sweep.reference_label
        )
    } else {
        format!(
            "GPU: {}, at 2× the size with {max_samples}× MSAA, box-filtered down",
            sweep.reference_label
        )
    };
    let info = ReferenceInfo {
        sweep: sweep.name.to_string(),
        how,
        seconds: started.elapsed().as_secs_f64(),
        cached: false,
        noise: None,
    };
    Ok((image, info))
}

#[allow(clippy::too_many_arguments)]
fn run_sweep(
    r: &mut Renderer,
    sweep: &Sweep,
    a: &AccuracyArgs,
    max_samples: u32,
    supported: &[u32],
    bars: &indicatif::MultiProgress,
    bar: &indicatif::ProgressBar,
    rows: &mut Vec<Row>,
    measured: &mut Measured,
) -> Result<ReferenceInfo, Failure> {
    let (w, h) = size_for(&sweep.reference, a.quick);
    let grid = GEOMETRIC
        .contains(&sweep.name)
        .then(|| displaced_grid(&sweep.reference))
        .flatten();
    let (reference, info) = reference_of(r, sweep, a, max_samples, bars, grid.as_ref(), rows, measured)?;
    // The image every row is scored against, to look at beside them.
    crate::output::write_png(
        &a.out.join(format!("{}-reference.png", sweep.name)),
        &image::DynamicImage::ImageRgba8(reference.clone()),
    )?;
    let reference_moved = if SHIMMER.contains(&sweep.name) {
        Some(reference_image(
            r,
            &moved(&sweep.reference),
            sweep.name,
            w,
            h,
            max_samples,
        )?)
    } else {
        None
    };
    bar.inc(1);
    let against = Against {
        image: &reference,
        moved: reference_moved.as_ref(),
        grid: grid.as_ref(),
        w,
        h,
    };
    for (setting, scene) in &sweep.configs {
        if !supported.contains(&scene.samples) {
            log::info!(
                "{}: {setting} skipped: the device supports {supported:?} samples",
                sweep.name
            );
        } else {
            rows.push(measure(r, sweep, a, (setting, scene), AS_ASKED, &against)?);
        }
        bar.inc(1);
    }
    Ok(info)
}

/// Marks each sweep's Pareto front (FLIP against median GPU ms) and its knee.
fn mark_fronts(rows: &mut [Row]) {
    let mut names: Vec<String> = rows.iter().map(|r| r.sweep.clone()).collect();
    names.dedup();
    for name in names {
        let idx: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].sweep == name).collect();
        let pts: Vec<(f64, f64)> = idx.iter().map(|&i| (rows[i].flip, rows[i].timing.median_ms)).collect();
        let front = accuracy::pareto(&pts);
        let knee = accuracy::knee(&pts, &front);
        for (k, &i) in idx.iter().enumerate() {
            rows[i].pareto = front[k];
            rows[i].knee = knee == Some(k);
        }
    }
}
