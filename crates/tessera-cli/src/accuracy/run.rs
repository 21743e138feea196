//! Runs the sweeps of `tessera bench accuracy` and writes what they measured.

use std::sync::Arc;

use tessera::accuracy::{self, GeometricError, HeightField, Timing};
use tessera::scene::{MeshSpec, Scene};
use tessera::Renderer;
use tessera::{FrameParams, GpuScene, PrepareOptions};
use tessera::{OffscreenTarget, RenderOptions};

use super::plot::Metric;
use super::sweeps::sweeps;
use super::{AccuracyArgs, Row, Sweep, SWEEPS};
use crate::{user, Failure};

/// Sweeps whose error includes the geometric error of a displaced grid.
const GEOMETRIC: &[&str] = &["level", "spacing", "adaptive", "terrain", "terrain-4km"];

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

/// The displaced grid of `scene` (the first tessellated, displaced grid object) and its map.
fn displaced_grid(
    scene: &Scene,
) -> Option<(
    tessera_normalmap::HeightMap,
    glam::Vec2,
    glam::Vec2,
    f32,
    f32,
    glam::Mat4,
)> {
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
    let bar = indicatif::ProgressBar::new(total as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix:>22} {bar:30} {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut rows: Vec<Row> = Vec::new();
    for sweep in list {
        bar.set_prefix(sweep.name);
        run_sweep(&mut r, &sweep, &a, max_samples, &supported, &bar, &mut rows)?;
    }
    bar.finish_and_clear();
    mark_fronts(&mut rows);
    let device = caps.device_name.clone();
    let driver = format!("{} {}", caps.driver_name, caps.driver_info);
    let csv = super::out::csv(&rows, &device, &driver, a.frames);
    let report = super::out::report(&rows, &device, &driver, &a, max_samples);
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

fn run_sweep(
    r: &mut Renderer,
    sweep: &Sweep,
    a: &AccuracyArgs,
    max_samples: u32,
    supported: &[u32],
    bar: &indicatif::ProgressBar,
    rows: &mut Vec<Row>,
) -> Result<(), Failure> {
    let (w, h) = size_for(&sweep.reference, a.quick);
    // The reference: the highest setting at 2× the size with the most MSAA, box-filtered down.
    let big = r.render(
        &sweep.reference,
        &RenderOptions {
            width: Some(2 * w),
            height: Some(2 * h),
            samples: Some(max_samples),
            ..Default::default()
        },
    )?;
    let reference = accuracy::downsample(big.pixels.as_srgb8().expect("sRGB"), 2);
    bar.inc(1);
    let grid = GEOMETRIC
        .contains(&sweep.name)
        .then(|| displaced_grid(&sweep.reference))
        .flatten();
    for (setting, scene) in &sweep.configs {
        if !supported.contains(&scene.samples) {
            log::info!(
                "{}: {setting} skipped: the device supports {supported:?} samples",
                sweep.name
            );
            bar.inc(1);
            continue;
        }
        let f = r.render(
            scene,
            &RenderOptions {
                width: Some(w),
                height: Some(h),
                frames: a.frames + 1,
                ..Default::default()
            },
        )?;
        // Frame 1 compiles shaders on drivers that do so at first use; it is not timed.
        let timing = Timing::from_frames(f.stats.gpu_ms.get(1..).unwrap_or(&[]))
            .ok_or_else(|| user("this device's queue has no timestamps: GPU time cannot be measured"))?;
        let flip = accuracy::flip_mean(&reference, f.pixels.as_srgb8().expect("sRGB"));
        let geometric: Option<GeometricError> = match &grid {
            Some((map, size, repeat, scale, mid, model)) => {
                let (depth, vp, far) = depth_of(r, scene, w, h)?;
                let field = HeightField {
                    map,
                    size: *size,
                    uv_repeat: *repeat,
                    scale: *scale,
                    midlevel: *mid,
                    model: *model,
                };
                Some(accuracy::geometric_error(&depth, w, h, vp, far, &field))
            }
            None => None,
        };
        let ps = f.stats.pipeline_statistics.unwrap_or_default();
        rows.push(Row {
            sweep: sweep.name.to_string(),
            scene: sweep.scene_name.clone(),
            setting: setting.clone(),
            flip,
            geometric,
            height_scale: grid.as_ref().map(|g| g.3),
            timing,
            triangles: ps.clipping_invocations,
            bytes: f.stats.prepared.vertex_bytes + f.stats.prepared.index_bytes + f.stats.prepared.texture_bytes,
            pareto: false,
            knee: false,
            width: w,
            height: h,
        });
        bar.inc(1);
    }
    Ok(())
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
