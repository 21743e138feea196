//! The `tessera` command line. User errors print one line and exit with code 2.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

mod accuracy;
mod assets;
mod bake;
mod batch;
mod builtin;
mod curvature;
mod images;
mod info;
mod integrate;
mod map_args;
mod occlusion;
mod output;
mod render;
mod show;
mod stats_json;

use clap::{Parser, Subcommand};
use tessera_vk::{Context, ContextDesc};

/// Large blocks (decoded images, mip chains, meshes) get transparent huge pages: their first
/// touch is a fault per 2 MiB instead of per 4 KiB (docs/measurements.md, "Preparing a large
/// derived material").
#[global_allocator]
static ALLOC: tessera_hugepages::HugePages = tessera_hugepages::HugePages;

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
    Render(render::RenderArgs),
    /// Render a glTF model framed, with a default light rig: a first look at your own model.
    ///
    /// The camera frames the model's bounds (node transforms included) from --azimuth and
    /// --elevation, with near and far planes around them; three directional lights turn with it.
    View(render::ViewArgs),
    /// Open a window onto a scene or a glTF model: orbit, fly, turn every knob live, watch GPU
    /// time, triangles and patches, compare two settings side by side; saving the file reloads it.
    ///
    /// Needs a display (X11; under Wayland, XWayland). Without one, use `tessera render`.
    Show(show::ShowArgs),
    /// Compare two images with NVIDIA FLIP; exit 1 when over a limit.
    Compare(images::CompareArgs),
    /// Print the Vulkan device, driver and tessellation limits.
    Info,
    /// Turn an image into a grey-scale height map (white is up).
    ///
    /// The luma of an albedo photo makes bright things high: mortar, grout and grooves are often
    /// lighter than bricks and stones, so they come out raised and the bricks sunk. Pass --invert
    /// for those.
    Height(images::HeightArgs),
    /// Turn a height map into a tangent-space normal map, RGB = (n + 1) / 2.
    Normalmap(images::NormalmapArgs),
    /// Turn a tangent-space normal map back into a height map: the heights whose slopes it
    /// holds (a least-squares Poisson solve by FFT), spanning 0..1.
    HeightFromNormal(integrate::HeightFromNormalArgs),
    /// Ambient occlusion from a height map (horizon-based): 1 open sky, 0 fully occluded.
    Ao(occlusion::AoArgs),
    /// Curvature from a normal map or a height map: mid-grey flat, white convex, black concave.
    Curvature(curvature::CurvatureArgs),
    /// Generate tangent frames for a glTF model and report on them.
    Tangents(info::TangentsArgs),
    /// Simplify a glTF model with meshoptimizer; prints the error and the Hausdorff distance.
    Simplify(bake::SimplifyArgs),
    /// Bake a high model's normals into a low model's UV layout (tangent-space normal map).
    Bake(bake::BakeArgs),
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
    Accuracy(accuracy::AccuracyArgs),
}

/// A failure and whether the user caused it.
#[derive(Debug)]
struct Failure {
    user: bool,
    err: anyhow::Error,
}

impl From<tessera::Error> for Failure {
    fn from(e: tessera::Error) -> Self {
        let user = is_user_error(&e);
        let err = match e {
            // The library says "render size"; here it is the flags' (or the scene's) size.
            tessera::Error::ImageSize { width, height, max } => {
                anyhow::anyhow!("--width/--height {width}x{height}: must be 1..={max} on this device")
            }
            e => e.into(),
        };
        Failure { user, err }
    }
}

/// Whether the user can fix this (bad input, missing packages, an unsuitable device): exit code 2
/// for these and 1 for internal failures.
fn is_user_error(e: &tessera::Error) -> bool {
    use tessera::Error as E;
    use tessera_vk::Error as V;
    match e {
        E::Scene(_) | E::Mesh(_) | E::NormalMap(_) | E::Input(_) | E::Write { .. } => true,
        // Images, environments and meshes the scene names, and budgets it sets.
        E::ImageMissing { .. }
        | E::ImageUndecodable { .. }
        | E::ImageOverLimits { .. }
        | E::GreyNormalMap { .. }
        | E::EnvironmentUnreadable { .. }
        | E::Environment(_)
        | E::OverLimits { .. } => true,
        // Live edits and readback the CLI makes as the scene allows.
        E::NotTessellated { .. }
        | E::LevelModeChange { .. }
        | E::HeightScale { .. }
        | E::NotDisplaced { .. }
        | E::DepthNeedsSingleSample => true,
        E::Harness(_) => false,
        // A scene asking for more than the device offers.
        E::MissingFeatures { .. } | E::UnsupportedSamples { .. } | E::ImageSize { .. } => true,
        // Engine API misuse, which the CLI never does.
        E::SlotOutOfRange { .. } | E::UnknownObject { .. } => false,
        E::Vk(v) | E::Pipelines(tessera_pipelines::Error::Vk(v)) | E::Subdivide(tessera_subdivide::Error::Vk(v)) => {
            matches!(
                v,
                V::Loader(_)
                    | V::ValidationLayerMissing
                    | V::DeviceNotFound { .. }
                    | V::NoSuitableDevice { .. }
                    | V::MissingFeatures { .. }
                    | V::Invalid { .. }
            )
        }
        // The scene validates the depth; the rest is a missing shader or a bad frame slot.
        E::Subdivide(_) => false,
        E::Pipelines(p) => matches!(
            p,
            tessera_pipelines::Error::InvalidLevel { .. } | tessera_pipelines::Error::PatchTooLarge { .. }
        ),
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

fn context() -> Result<Arc<Context>, Failure> {
    Ok(Arc::new(
        Context::new(&ContextDesc::from_env()).map_err(tessera::Error::from)?,
    ))
}

fn run(cmd: Command) -> Result<(), Failure> {
    match cmd {
        Command::Render(a) => render::render(a),
        Command::View(a) => render::view(a),
        Command::Show(a) => show::show(a),
        Command::Compare(a) => images::compare(a),
        Command::Info => info::info(),
        Command::Height(a) => images::height(a),
        Command::Normalmap(a) => images::normalmap(a),
        Command::HeightFromNormal(a) => integrate::height_from_normal(a),
        Command::Ao(a) => occlusion::ao(a),
        Command::Curvature(a) => curvature::curvature(a),
        Command::Tangents(a) => info::tangents(a),
        Command::Simplify(a) => bake::simplify(a),
        Command::Bake(a) => bake::bake(a),
        Command::Bench {
            what: BenchCommand::Accuracy(a),
        } => {
            // The built-in scenes come from the binary, never from a source tree.
            let _assets = builtin::Extracted::new()?;
            accuracy::bench_accuracy(a, context()?)
        }
        Command::Examples { out } => assets::examples(&out),
        Command::GenerateAssets { out, models } => assets::generate_assets(&out, &models),
    }
}

/// Milliseconds since `t`.
fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}
