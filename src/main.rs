//! The `tessera` command line. User errors print one line and exit with code 2.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

mod cli_accuracy;
mod cli_accuracy_out;
mod cli_accuracy_run;
mod cli_accuracy_scenes;
mod cli_bake;
mod cli_builtin;
mod cli_plot;

use clap::{Parser, Subcommand, ValueEnum};
use tessera::offscreen::{Pixels, RenderOptions, Renderer};
use tessera::scene::Scene;
use tessera_normalmap::{Channel, Edge, HeightMap, Kernel, Limits, NormalOptions};
use tessera_vk::{conv, Context, ContextDesc};

#[derive(Parser)]
#[command(
    name = "tessera",
    version,
    about = "Normal mapping and hardware tessellation on Vulkan, offscreen and measured"
)]
struct Cli {
    /// More log output (repeat for more).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to a PNG.
    Render {
        scene: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        /// Image width, 1..=8192 (alone, the height follows the scene's aspect ratio).
        #[arg(long)]
        width: Option<u32>,
        /// Image height, 1..=8192 (alone, the width follows the scene's aspect ratio).
        #[arg(long)]
        height: Option<u32>,
        /// Write GPU time, pipeline statistics and effects as JSON.
        #[arg(long)]
        stats: Option<PathBuf>,
        /// Render this many frames (timing); the image is the last.
        #[arg(long, default_value_t = 1)]
        frames: u32,
    },
    /// Render a glTF model framed, with a default light rig: a first look at your own model.
    ///
    /// The camera frames the model's bounds (node transforms included) from --azimuth and
    /// --elevation, with near and far planes around them; three directional lights turn with it.
    View {
        model: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        #[arg(long, default_value_t = 960)]
        width: u32,
        #[arg(long, default_value_t = 720)]
        height: u32,
        /// Degrees around the model's up axis; 0 looks at its front (+Z side).
        #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
        azimuth: f64,
        /// Degrees above the horizon (−89..=89).
        #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
        elevation: f64,
        /// Look through the model's own camera N (0-based, in the default scene's node order)
        /// instead of framing its bounds; the image keeps --width and --height.
        #[arg(long)]
        camera: Option<usize>,
        /// Write GPU time, pipeline statistics and effects as JSON.
        #[arg(long)]
        stats: Option<PathBuf>,
    },
    /// Compare two images with NVIDIA FLIP; exit 1 when over a limit.
    Compare {
        a: PathBuf,
        b: PathBuf,
        /// Largest accepted FLIP mean.
        #[arg(long)]
        max_mean: Option<f32>,
        /// Largest accepted FLIP 99th percentile.
        #[arg(long)]
        max_p99: Option<f32>,
        /// Write the FLIP error map (magma colours) here.
        #[arg(long)]
        diff: Option<PathBuf>,
    },
    /// Print the Vulkan device, driver and tessellation limits.
    Info,
    /// Turn an image into a grey-scale height map (white is up).
    ///
    /// The luma of an albedo photo makes bright things high: mortar, grout and grooves are often
    /// lighter than bricks and stones, so they come out raised and the bricks sunk. Pass --invert
    /// for those.
    Height {
        image: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        #[arg(long, default_value = "luma")]
        channel: String,
        #[arg(long)]
        invert: bool,
        /// Output bit depth: 8 or 16 (default: the source's, so an 8-bit PNG or JPEG gives 8 bits).
        #[arg(long)]
        bits: Option<u8>,
        /// Largest accepted width/height.
        #[arg(long, default_value_t = 16384)]
        max_size: u32,
    },
    /// Turn a height map into a tangent-space normal map, RGB = (n + 1) / 2.
    Normalmap {
        height: PathBuf,
        #[arg(short, long)]
        output: PathBuf,
        #[arg(long, default_value = "sobel")]
        kernel: String,
        /// A number (typical: 1 to 30 for 8-bit maps of bricks or paving), or "auto" with
        /// --texel-size: height_scale / texel size, exactly as scenes' normal_strength = "auto".
        #[arg(long, default_value = "1", allow_negative_numbers = true)]
        strength: String,
        /// With --strength auto: the surface size of one height texel, in metres (e.g. a 512²
        /// map on 2 m: 0.0039).
        #[arg(long)]
        texel_size: Option<f32>,
        /// With --strength auto: the metres that heights 0..1 span (the scenes' height_scale).
        #[arg(long, default_value_t = 1.0)]
        height_scale: f32,
        /// Tile across the edges (default).
        #[arg(long, conflicts_with = "clamp")]
        wrap: bool,
        /// Repeat the border texels.
        #[arg(long)]
        clamp: bool,
        /// DirectX convention: green points down.
        #[arg(long)]
        y_down: bool,
        #[arg(long, default_value_t = 8)]
        bits: u8,
        #[arg(long, default_value_t = 16384)]
        max_size: u32,
    },
    /// Generate tangent frames for a glTF model and report on them.
    Tangents {
        model: PathBuf,
        #[arg(long, value_enum, default_value_t = MethodArg::Mikktspace)]
        method: MethodArg,
        /// Compare with the tangents the file supplies.
        #[arg(long)]
        compare_supplied: bool,
        #[arg(long)]
        json: bool,
    },
    /// Simplify a glTF model with meshoptimizer; prints the error and the Hausdorff distance.
    Simplify(cli_bake::SimplifyArgs),
    /// Bake a high model's normals into a low model's UV layout (tangent-space normal map).
    Bake(cli_bake::BakeArgs),
    /// Benchmarks: `tessera bench accuracy` measures every accuracy knob against GPU time.
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
    /// Write the built-in example scenes with the textures and models they read (scenes/,
    /// textures/, models/ under --out), ready to render or edit.
    Examples {
        #[arg(short, long, default_value = "tessera-examples")]
        out: PathBuf,
    },
    /// Regenerate Tessera's procedural textures (paving, bricks).
    GenerateAssets {
        #[arg(long, default_value = "assets/textures")]
        out: PathBuf,
        /// Where the procedural models go (the bake figure's high mesh).
        #[arg(long, default_value = "assets/models")]
        models: PathBuf,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Every accuracy knob against GPU time: results.csv, report.md and a plot per sweep.
    Accuracy(cli_accuracy::AccuracyArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    Lecture,
    Mikktspace,
}

/// A failure and whether the user caused it.
struct Failure {
    user: bool,
    err: anyhow::Error,
}

impl From<tessera::Error> for Failure {
    fn from(e: tessera::Error) -> Self {
        Failure {
            user: e.is_user_error(),
            err: e.into(),
        }
    }
}

fn user(msg: impl Into<String>) -> Failure {
    Failure {
        user: true,
        err: anyhow::anyhow!(msg.into()),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let level = match cli.verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(level)).init();
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            // Every error's own message already includes its cause; printing anyhow's chain
            // (`{:#}`) would repeat it.
            eprintln!("error: {}", f.err);
            ExitCode::from(if f.user { 2 } else { 1 })
        }
    }
}

/// Renders `s` and writes the PNG (and `--stats` JSON) atomically, printing what was written.
fn render_to_files(
    s: &Scene,
    output: &Path,
    width: Option<u32>,
    height: Option<u32>,
    stats: Option<&Path>,
    frames: u32,
    parse_ms: f64,
) -> Result<(), Failure> {
    // Flags obey the scene format's limit; one of them alone keeps the scene's aspect.
    for (flag, v) in [("--width", width), ("--height", height)] {
        if let Some(v) = v {
            if v == 0 || v > tessera::scene::MAX_IMAGE_SIZE {
                return Err(user(format!(
                    "{flag} {v}: must be 1..={} pixels, as in the scene format",
                    tessera::scene::MAX_IMAGE_SIZE
                )));
            }
        }
    }
    let aspect = |a: u32, from: u32, to: u32| {
        ((a as f64 * to as f64 / from as f64).round() as u32).clamp(1, tessera::scene::MAX_IMAGE_SIZE)
    };
    let (width, height) = match (width, height) {
        (Some(w), None) => (Some(w), Some(aspect(w, s.width, s.height))),
        (None, Some(h)) => (Some(aspect(h, s.height, s.width)), Some(h)),
        wh => wh,
    };
    let ctx = context()?;
    let cache = tessera::pipeline_cache::PipelineCacheFile::for_context(&ctx);
    let mut r = match cache.as_ref().and_then(|c| c.load()) {
        Some(data) => Renderer::with_pipeline_cache(&ctx, &data)?,
        None if cache.is_some() => Renderer::with_pipeline_cache(&ctx, &[])?,
        None => Renderer::new(&ctx)?,
    };
    let mut frame = r.render(
        s,
        &RenderOptions {
            width,
            height,
            frames,
            ..RenderOptions::default()
        },
    )?;
    frame.stats.phases_ms.parse = parse_ms;
    frame.stats.phases_ms.total += parse_ms;
    if let Some(c) = &cache {
        if let Ok(Some(data)) = r.pipeline_cache_data() {
            c.save(&data);
        }
    }
    let Pixels::Srgb8(img) = frame.pixels else {
        unreachable!("the CLI renders to sRGB")
    };
    let rgb = image::DynamicImage::ImageRgba8(img).to_rgb8();
    tessera::output::write_png(output, &image::DynamicImage::ImageRgb8(rgb))?;
    if let Some(p) = stats {
        let json = serde_json::to_vec_pretty(&tessera::stats::to_json(&frame.stats)).map_err(|e| Failure {
            user: false,
            err: e.into(),
        })?;
        tessera::output::write_atomic(p, &json)?;
    }
    drop(r);
    drop(ctx);
    let gpu = frame
        .stats
        .median_gpu_ms()
        .map(|m| match frames {
            // Drivers that compile shaders at first use (lavapipe) spend that in frame 1.
            1 => format!(", GPU {m:.2} ms for 1 frame, first-use shader compilation included; use --frames 10 to time"),
            _ => format!(", GPU {m:.2} ms median of {frames}"),
        })
        .unwrap_or_default();
    println!(
        "wrote {} ({}x{}{gpu})",
        output.display(),
        frame.stats.width,
        frame.stats.height
    );
    Ok(())
}

fn context() -> Result<Arc<Context>, Failure> {
    Ok(Arc::new(
        Context::new(&ContextDesc::from_env()).map_err(tessera::Error::from)?,
    ))
}

fn run(cmd: Command) -> Result<(), Failure> {
    match cmd {
        Command::Render {
            scene,
            output,
            width,
            height,
            stats,
            frames,
        } => {
            if frames == 0 {
                return Err(user("--frames 0: render at least one frame"));
            }
            let parse = Instant::now();
            let s = Scene::load(&scene).map_err(tessera::Error::from)?;
            let parse_ms = parse.elapsed().as_secs_f64() * 1e3;
            render_to_files(&s, &output, width, height, stats.as_deref(), frames, parse_ms)
        }
        Command::View {
            model,
            output,
            width,
            height,
            azimuth,
            elevation,
            camera,
            stats,
        } => {
            for (flag, v) in [("--width", width), ("--height", height)] {
                if v == 0 || v > tessera::scene::MAX_IMAGE_SIZE {
                    return Err(user(format!(
                        "{flag} {v}: must be 1..={} pixels",
                        tessera::scene::MAX_IMAGE_SIZE
                    )));
                }
            }
            if !azimuth.is_finite() {
                return Err(user(format!("--azimuth {azimuth}: give degrees, e.g. 30")));
            }
            if !(elevation.is_finite() && elevation.abs() <= 89.0) {
                return Err(user(format!("--elevation {elevation}: must be -89..=89 degrees")));
            }
            let ext = model.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
            if !matches!(ext.as_deref(), Some("gltf" | "glb")) {
                return Err(user(format!(
                    "{}: tessera view reads .gltf or .glb files; for a scene use tessera render",
                    model.display()
                )));
            }
            let parse = Instant::now();
            let desc = tessera::scene::view::ViewDesc {
                width,
                height,
                azimuth_deg: azimuth,
                elevation_deg: elevation,
                camera,
            };
            let s = Scene::view(&model, &desc).map_err(tessera::Error::from)?;
            let parse_ms = parse.elapsed().as_secs_f64() * 1e3;
            render_to_files(&s, &output, None, None, stats.as_deref(), 1, parse_ms)
        }
        Command::Compare {
            a,
            b,
            max_mean,
            max_p99,
            diff,
        } => {
            let open = |p: &Path| -> Result<image::RgbaImage, Failure> {
                tessera_normalmap::LoadedImage::open(p, Limits::default())
                    .map(|l| l.image.to_rgba8())
                    .map_err(|e| Failure::from(tessera::Error::from(e)))
            };
            let (ia, ib) = (open(&a)?, open(&b)?);
            if ia.dimensions() != ib.dimensions() {
                return Err(user(format!(
                    "{} is {}×{} but {} is {}×{}: compare images of the same size",
                    a.display(),
                    ia.width(),
                    ia.height(),
                    b.display(),
                    ib.width(),
                    ib.height()
                )));
            }
            let tol = tessera::testing::Tolerance {
                mean: max_mean.unwrap_or(f32::INFINITY),
                percentile: 0.99,
                percentile_max: max_p99.unwrap_or(f32::INFINITY),
                max_bad_fraction: 1.0,
                max_channel_delta: None,
            };
            for (flag, v) in [("--max-mean", max_mean), ("--max-p99", max_p99)] {
                if v.is_some_and(|v| v.is_nan() || v < 0.0) {
                    return Err(user(format!("{flag}: use a FLIP value ≥ 0")));
                }
            }
            let r = tessera::testing::compare(&ib, &ia, tol)?;
            if let Some(d) = diff {
                tessera::testing::write_difference(&d, &ia, &ib)?;
            }
            println!("FLIP mean {:.5}  p99 {:.5}  max {:.5}", r.mean, r.p99, r.max);
            if !r.passed {
                return Err(Failure {
                    user: false,
                    err: anyhow::anyhow!(
                        "over the limit (--max-mean {}, --max-p99 {})",
                        max_mean.map(|v| v.to_string()).unwrap_or("-".into()),
                        max_p99.map(|v| v.to_string()).unwrap_or("-".into())
                    ),
                });
            }
            Ok(())
        }
        Command::Info => {
            let ctx = context()?;
            let c = ctx.caps();
            println!(
                "device:   {} ({})",
                c.device_name,
                conv::map_device_type_name(c.device_type)
            );
            println!("driver:   {} {}", c.driver_name, c.driver_info);
            println!("api:      Vulkan {}", conv::map_api_version(c.api_version));
            println!("tessellationShader:               {}", c.enabled.tessellation_shader);
            println!("fillModeNonSolid:                 {}", c.enabled.fill_mode_non_solid);
            println!("dynamicRendering:                 {}", c.enabled.dynamic_rendering);
            println!(
                "pipelineStatisticsQuery:          {}",
                c.enabled.pipeline_statistics_query
            );
            println!(
                "samplerAnisotropy:                {} (max {})",
                c.enabled.sampler_anisotropy, c.max_sampler_anisotropy
            );
            println!(
                "maxTessellationGenerationLevel:   {}",
                c.max_tessellation_generation_level
            );
            println!("maxTessellationPatchSize:         {}", c.max_tessellation_patch_size);
            println!(
                "timestampPeriod:                  {} ns ({} valid bits)",
                c.timestamp_period_ns, c.timestamp_valid_bits
            );
            println!("validation:                       {}", ctx.validation_enabled());
            Ok(())
        }
        Command::Height {
            image,
            output,
            channel,
            invert,
            bits,
            max_size,
        } => {
            let channel: Channel = channel.parse().map_err(tessera::Error::from)?;
            if let Some(b) = bits {
                if b != 8 && b != 16 {
                    return Err(user(format!("--bits {b}: use 8 or 16")));
                }
            }
            check_png(&output)?;
            let h = HeightMap::load(
                &image,
                channel,
                invert,
                Limits {
                    max_dimension: max_size,
                },
            )
            .map_err(tessera::Error::from)?;
            // The default is the source's depth (luma of an 8-bit colour image is computed in
            // more precision, but stays 8-bit unless --bits 16 asks).
            let source_bits = tessera_normalmap::LoadedImage::open(
                &image,
                Limits {
                    max_dimension: max_size,
                },
            )
            .map(|l| {
                if l.image.color().bytes_per_pixel() / l.image.color().channel_count() >= 2 {
                    16
                } else {
                    8
                }
            })
            .unwrap_or(h.bits());
            let h = h.to_bits(bits.unwrap_or(source_bits));
            tessera::output::write_png(&output, &h.to_image())?;
            println!(
                "wrote {} ({}x{}, {}-bit)",
                output.display(),
                h.width(),
                h.height(),
                h.bits()
            );
            Ok(())
        }
        Command::Normalmap {
            height,
            output,
            kernel,
            strength,
            texel_size,
            height_scale,
            wrap: _,
            clamp,
            y_down,
            bits,
            max_size,
        } => {
            let kernel: Kernel = kernel.parse().map_err(tessera::Error::from)?;
            let strength = match (strength.as_str(), texel_size) {
                ("auto", Some(t)) if t.is_finite() && t > 0.0 && height_scale.is_finite() => height_scale / t,
                ("auto", Some(t)) => {
                    return Err(user(format!("--texel-size {t}: use a positive size in metres")));
                }
                ("auto", None) => {
                    return Err(user(
                        "--strength auto needs --texel-size METRES (the surface size of one height texel)",
                    ))
                }
                (s, t) => {
                    if t.is_some() {
                        return Err(user("--texel-size has no effect without --strength auto; drop it"));
                    }
                    s.parse::<f32>().map_err(|_| {
                        user(format!(
                            "--strength {s:?}: use a number (e.g. 4) or \"auto\" with --texel-size"
                        ))
                    })?
                }
            };
            if bits != 8 && bits != 16 {
                return Err(user(format!("--bits {bits}: use 8 or 16")));
            }
            check_png(&output)?;
            let opts = NormalOptions {
                kernel,
                strength: [strength, strength],
                edge: if clamp { Edge::Clamp } else { Edge::Wrap },
                y_down,
            };
            // Strength is checked before the (possibly large) input is decoded.
            opts.validate().map_err(tessera::Error::from)?;
            let start = Instant::now();
            let h = HeightMap::load(
                &height,
                Channel::Luma,
                false,
                Limits {
                    max_dimension: max_size,
                },
            )
            .map_err(tessera::Error::from)?;
            let rgb = tessera_normalmap::normal_map_rgb(&h, &opts, bits).map_err(tessera::Error::from)?;
            let img = rgb.into_image(h.width(), h.height()).expect("sized by the kernel");
            tessera::output::write_png(&output, &img)?;
            println!(
                "wrote {} ({}x{}, {}, strength {strength}, {:.1} ms)",
                output.display(),
                h.width(),
                h.height(),
                kernel.name(),
                start.elapsed().as_secs_f64() * 1e3
            );
            Ok(())
        }
        Command::Tangents {
            model,
            method,
            compare_supplied,
            json,
        } => tangents(&model, method, compare_supplied, json),
        Command::Simplify(a) => cli_bake::simplify(a),
        Command::Bench {
            what: BenchCommand::Accuracy(a),
        } => {
            // The built-in scenes come from the binary, never from a source tree.
            let _assets = cli_builtin::Extracted::new()?;
            cli_accuracy_run::bench_accuracy(a, context()?)
        }
        Command::Examples { out } => {
            let n = cli_builtin::write_all(&out)?;
            println!(
                "wrote {n} files under {}: render one with `tessera render {} -o out.png`",
                out.display(),
                out.join("scenes/paved_ground.toml").display()
            );
            Ok(())
        }
        Command::Bake(a) => cli_bake::bake(a),
        Command::GenerateAssets { out, models } => {
            for (flag, dir) in [("--out", &out), ("--models", &models)] {
                if !dir.is_dir() {
                    return Err(user(format!("{flag} {}: folder does not exist", dir.display())));
                }
            }
            let torus = models.join("bumpy_torus.glb");
            tessera::output::write_atomic(&torus, &cli_bake::bumpy_torus_glb()?)?;
            println!("wrote {}", torus.display());
            for (name, g) in tessera::assets::all() {
                let hp = out.join(format!("{name}_height.png"));
                let ap = out.join(format!("{name}_albedo.png"));
                tessera::output::write_png(&hp, &image::DynamicImage::ImageLuma16(g.height))?;
                tessera::output::write_png(&ap, &image::DynamicImage::ImageRgb8(g.albedo))?;
                println!("wrote {} and {}", hp.display(), ap.display());
            }
            Ok(())
        }
    }
}

fn check_png(p: &Path) -> Result<(), Failure> {
    if p.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .as_deref()
        != Some("png")
    {
        return Err(user(format!("-o {}: output must be a .png file", p.display())));
    }
    Ok(())
}

fn tangents(model: &Path, method: MethodArg, compare: bool, json: bool) -> Result<(), Failure> {
    use tessera_mesh::tangents::{self, Method};
    let scene = tessera_mesh::gltf::load(model, Default::default()).map_err(tessera::Error::from)?;
    let supplied = scene.tangents_supplied.then(|| scene.mesh.tangents.clone());
    if compare && supplied.is_none() {
        return Err(user(format!(
            "{}: --compare-supplied needs a file whose primitives all supply TANGENT",
            model.display()
        )));
    }
    let mut mesh = scene.mesh.clone();
    mesh.tangents.clear();
    let m = match method {
        MethodArg::Lecture => Method::Lecture,
        MethodArg::Mikktspace => Method::Mikktspace,
    };
    let r = tangents::generate(&mut mesh, m);
    let cmp = supplied
        .as_ref()
        .filter(|_| compare)
        .map(|s| tangents::compare(&mesh.tangents, s, &r.source_vertex));
    let name = match m {
        Method::Lecture => "lecture",
        Method::Mikktspace => "mikktspace",
    };
    if json {
        let mut v = serde_json::json!({
            "model": model.display().to_string(),
            "method": name,
            "vertices_in": r.vertices_in,
            "vertices": r.vertices_out,
            "triangles": r.triangles,
            "split_vertices": r.split_vertices,
            "degenerate_triangles": r.degenerate_triangles,
            "fallback_frames": r.fallback_frames,
            "repaired_normals": r.repaired_normals,
            "elapsed_ms": r.elapsed.as_secs_f64() * 1e3,
        });
        if let Some(c) = cmp {
            v["compare_supplied"] = serde_json::json!({
                "mean_deg": c.mean_deg,
                "p99_deg": c.p99_deg,
                "max_deg": c.max_deg,
                "w_agreement": c.w_agreement,
            });
        }
        println!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| Failure {
                user: false,
                err: anyhow::anyhow!("cannot write the tangent report as JSON: {e}"),
            })?
        );
    } else {
        println!("model:                {}", model.display());
        println!("method:               {name}");
        println!("vertices:             {} (from {})", r.vertices_out, r.vertices_in);
        println!("triangles:            {}", r.triangles);
        println!("split vertices:       {}", r.split_vertices);
        println!("degenerate triangles: {}", r.degenerate_triangles);
        println!("fallback frames:      {}", r.fallback_frames);
        println!("elapsed:              {:.3} ms", r.elapsed.as_secs_f64() * 1e3);
        if let Some(c) = cmp {
            println!(
                "vs supplied: mean {:.3}°, p99 {:.3}°, max {:.3}°, w agrees {:.2}%",
                c.mean_deg,
                c.p99_deg,
                c.max_deg,
                c.w_agreement * 100.0
            );
        }
    }
    Ok(())
}
