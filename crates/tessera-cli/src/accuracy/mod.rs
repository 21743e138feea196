//! `tessera bench accuracy`: every accuracy knob against GPU time, on the built-in scenes or on
//! the user's, with references that are not rows. Writes `results.csv`, `report.md` and one plot
//! per sweep (`plot.rs`).

use std::path::PathBuf;

use clap::Args;
use tessera::accuracy::{GeometricError, Timing};
use tessera::scene::Scene;

mod out;
mod plot;
mod run;
mod scenes;
mod sweeps;
mod truth;

pub use run::bench_accuracy;

/// The sweeps, in report order.
pub const SWEEPS: &[&str] = &[
    "level",
    "spacing",
    "adaptive",
    "aa",
    "kernel",
    "resolution",
    "filter",
    "normalmap-vs-geometry",
    "parallax",
    "specular-aa",
    "bake",
    "terrain",
    "terrain-4km",
];

#[derive(Args)]
pub struct AccuracyArgs {
    /// Sweep the knobs this scene uses (default: the built-in scenes).
    pub scene: Option<PathBuf>,
    /// Fewer settings, smaller images (about a minute on 2 CPU cores with lavapipe).
    #[arg(long)]
    pub quick: bool,
    /// Folder for results.csv, report.md and the plots (created if missing).
    #[arg(long, default_value = "accuracy")]
    pub out: PathBuf,
    /// Comma-separated subset of: level, spacing, adaptive, aa, kernel, resolution, filter,
    /// normalmap-vs-geometry, parallax, specular-aa, bake, terrain, terrain-4km ("kernel" and "resolution"
    /// are one sweep, kernel × map size).
    #[arg(long, value_delimiter = ',')]
    pub sweeps: Option<Vec<String>>,
    /// Timed frames per configuration (after one warm-up frame), at least 10.
    #[arg(long, default_value_t = 10)]
    pub frames: u32,
}

/// One measured configuration.
#[derive(Clone)]
pub struct Row {
    pub sweep: String,
    pub scene: String,
    pub setting: String,
    pub flip: f64,
    pub geometric: Option<GeometricError>,
    /// `height_scale` of the displaced surface, for the relative geometric error.
    pub height_scale: Option<f32>,
    pub timing: Timing,
    pub triangles: u64,
    pub bytes: u64,
    pub pareto: bool,
    pub knee: bool,
    /// The sweep's GPU reference measured as a row (where the truth is traced): on the plot
    /// and the front, not in the headlines, which compare the methods' own settings.
    pub gpu_reference: bool,
    pub width: u32,
    pub height: u32,
    /// Temporal shimmer (sweeps in `run::SHIMMER`): the mean absolute change of the image over
    /// a small camera move, this setting's and the reference's, and the change the reference
    /// does not have (the mean absolute change of the difference from it: aliasing's share).
    pub shimmer: Option<(f64, f64, f64)>,
}

/// A sweep: its settings, the surface they approximate, and the GPU reference used before
/// there was a truth (now a row).
pub struct Sweep {
    pub name: &'static str,
    pub scene_name: String,
    /// The highest setting, rendered at 2× with MSAA and box-filtered down (or shaded 4×4 per
    /// pixel, `run::SHADING_SUPERSAMPLED`): the reference where there is no `truth`, else a row.
    pub reference: Scene,
    /// What `reference` is, as a row's setting ("level 64, equal").
    pub reference_label: String,
    /// The scene whose exact surface the CPU reference traces (`tessera::accuracy::truth`):
    /// the displaced surface every row approximates. `None`: the GPU reference is the reference.
    pub truth: Option<Scene>,
    pub configs: Vec<(String, Scene)>,
}

/// The CSV's columns, in order (documented in docs/measurements.md).
pub const COLUMNS: &[&str] = &[
    "sweep",
    "scene",
    "setting",
    "flip_mean",
    "geo_rms_m",
    "geo_rms_rel",
    "geo_p99_m",
    "geo_max_m",
    "gpu_ms_median",
    "gpu_ms_min",
    "gpu_ms_max",
    "spread",
    "noisy",
    "triangles",
    "bytes",
    "pareto",
    "knee",
    "gpu_reference",
    "width",
    "height",
    "shimmer",
    "reference_shimmer",
    "excess_shimmer",
    "frames",
    "device",
    "driver",
];
