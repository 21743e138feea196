//! The image commands: `tessera height` (image → height map), `tessera normalmap` (height map →
//! normal map) and `tessera compare` (NVIDIA FLIP between two images). CPU only.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use tessera_normalmap::{Channel, Edge, HeightMap, Kernel, Limits, LoadedImage, NormalOptions};

use crate::output::check_png;
use crate::{ms_since, user, Failure};

// `tessera height IMAGE -o OUT.png`.
#[derive(Args)]
pub struct HeightArgs {
    /// Images, or folders of them (their PNG and JPEG files); several make a batch.
    #[arg(required = true)]
    pub images: Vec<PathBuf>,
    /// The output PNG; for a batch, a folder (each input X becomes X_height.png).
    #[arg(short, long)]
    pub output: PathBuf,
    /// For a batch: only the K-th of N interleaved parts of the sorted inputs, to split one batch
    /// across machines (e.g. 2/4).
    #[arg(long)]
    pub shard: Option<String>,
    #[arg(long, default_value = "luma")]
    pub channel: String,
    #[arg(long)]
    pub invert: bool,
    /// `--bits`, `--max-size`, `--compression`.
    #[command(flatten)]
    pub map: crate::map_args::MapArgs,
}

// `tessera normalmap HEIGHT -o OUT.png`.
#[derive(Args)]
pub struct NormalmapArgs {
    /// Height maps, or folders of them (their PNG and JPEG files); several make a batch.
    #[arg(required = true)]
    pub heights: Vec<PathBuf>,
    /// The output PNG; for a batch, a folder (each input X becomes X_normal.png).
    #[arg(short, long)]
    pub output: PathBuf,
    /// For a batch: only the K-th of N interleaved parts of the sorted inputs, to split one batch
    /// across machines (e.g. 2/4).
    #[arg(long)]
    pub shard: Option<String>,
    #[arg(long, default_value = "sobel")]
    pub kernel: String,
    /// A number (typical: 1 to 30 for 8-bit maps of bricks or paving), or "auto" with
    /// --texel-size: height_scale / texel size, exactly as scenes' normal_strength = "auto".
    #[arg(long, default_value = "1", allow_negative_numbers = true)]
    pub strength: String,
    /// With --strength auto: the surface size of one height texel, in metres (e.g. a 512²
    /// map on 2 m: 0.0039).
    #[arg(long)]
    pub texel_size: Option<f32>,
    /// With --strength auto: the metres that heights 0..1 span (the scenes' height_scale).
    #[arg(long, default_value_t = 1.0)]
    pub height_scale: f32,
    /// Tile across the edges (default).
    #[arg(long, conflicts_with = "clamp")]
    pub wrap: bool,
    /// Repeat the border texels.
    #[arg(long)]
    pub clamp: bool,
    /// DirectX convention: green points down.
    #[arg(long)]
    pub y_down: bool,
    /// `--bits`, `--max-size`, `--compression`.
    #[command(flatten)]
    pub map: crate::map_args::MapArgs,
}

// `tessera compare A B`.
#[derive(Args)]
pub struct CompareArgs {
    pub a: PathBuf,
    pub b: PathBuf,
    /// Largest accepted FLIP mean.
    #[arg(long)]
    pub max_mean: Option<f32>,
    /// Largest accepted FLIP 99th percentile.
    #[arg(long)]
    pub max_p99: Option<f32>,
    /// Write the FLIP error map (magma colours) here.
    #[arg(long)]
    pub diff: Option<PathBuf>,
}

pub fn height(a: HeightArgs) -> Result<(), Failure> {
    let compression = a.map.compression()?;
    let channel: Channel = a.channel.parse().map_err(tessera::Error::from)?;
    let bits = a.map.bits_if_given()?;
    let limits = a.map.limits(16384);
    let one = |input: &Path, output: &Path| -> Result<String, Failure> {
        let img = LoadedImage::open(input, limits).map_err(tessera::Error::from)?.image;
        // The default is the source's depth (luma of an 8-bit colour image is computed in more
        // precision, but stays 8-bit unless --bits 16 asks).
        let source_bits = if img.color().bytes_per_pixel() / img.color().channel_count() >= 2 {
            16
        } else {
            8
        };
        let h = HeightMap::from_loaded(img, channel, a.invert, input).map_err(tessera::Error::from)?;
        let h = h.to_bits(bits.unwrap_or(source_bits));
        crate::output::write_png_with(output, &h.to_image(), compression)?;
        Ok(format!(
            "wrote {} ({}x{}, {}-bit)",
            output.display(),
            h.width(),
            h.height(),
            h.bits()
        ))
    };
    each_input(&a.images, &a.output, "_height", a.shard.as_deref(), one)
}

/// One input to one `-o` file, or a batch (see [`crate::batch`]).
fn each_input(
    inputs: &[PathBuf],
    output: &Path,
    suffix: &str,
    shard: Option<&str>,
    one: impl Fn(&Path, &Path) -> Result<String, Failure> + Sync,
) -> Result<(), Failure> {
    let shard = shard
        .map(|s| s.parse::<crate::batch::Shard>().map_err(user))
        .transpose()?;
    if !crate::batch::is_batch(inputs, output) {
        if shard.is_some() {
            return Err(user(
                "--shard splits a batch; give several inputs or a folder, and -o a folder",
            ));
        }
        check_png(output)?;
        println!("{}", one(&inputs[0], output)?);
        return Ok(());
    }
    let jobs = crate::batch::plan(inputs, output, suffix, shard)?;
    crate::batch::run(&jobs, |j| one(&j.input, &j.output))
}

/// `--strength`: a number, or `auto` with `--texel-size` (height_scale / texel size).
fn strength(a: &NormalmapArgs) -> Result<f32, Failure> {
    match (a.strength.as_str(), a.texel_size) {
        ("auto", Some(t)) if t.is_finite() && t > 0.0 && a.height_scale.is_finite() => Ok(a.height_scale / t),
        ("auto", Some(t)) => Err(user(format!("--texel-size {t}: use a positive size in metres"))),
        ("auto", None) => Err(user(
            "--strength auto needs --texel-size METRES (the surface size of one height texel)",
        )),
        (_, Some(_)) => Err(user("--texel-size has no effect without --strength auto; drop it")),
        (s, None) => s.parse::<f32>().map_err(|_| {
            user(format!(
                "--strength {s:?}: use a number (e.g. 4) or \"auto\" with --texel-size"
            ))
        }),
    }
}

pub fn normalmap(a: NormalmapArgs) -> Result<(), Failure> {
    let compression = a.map.compression()?;
    let kernel: Kernel = a.kernel.parse().map_err(tessera::Error::from)?;
    let strength = strength(&a)?;
    let bits = a.map.bits(8)?;
    let opts = NormalOptions {
        kernel,
        strength: [strength, strength],
        edge: if a.clamp { Edge::Clamp } else { Edge::Wrap },
        y_down: a.y_down,
    };
    // Strength is checked before the (possibly large) input is decoded.
    opts.validate().map_err(tessera::Error::from)?;
    let limits = a.map.limits(16384);
    let one = |input: &Path, output: &Path| -> Result<String, Failure> {
        let start = Instant::now();
        let h = HeightMap::load(input, Channel::Luma, false, limits).map_err(tessera::Error::from)?;
        let rgb = tessera_normalmap::normal_map_rgb(&h, &opts, bits).map_err(tessera::Error::from)?;
        let img = rgb.into_image(h.width(), h.height()).expect("sized by the kernel");
        crate::output::write_png_with(output, &img, compression)?;
        Ok(format!(
            "wrote {} ({}x{}, {}, strength {strength}, {:.1} ms)",
            output.display(),
            h.width(),
            h.height(),
            kernel.name(),
            ms_since(start)
        ))
    };
    each_input(&a.heights, &a.output, "_normal", a.shard.as_deref(), one)
}

pub fn compare(a: CompareArgs) -> Result<(), Failure> {
    let open = |p: &Path| -> Result<image::RgbaImage, Failure> {
        LoadedImage::open(p, Limits::default())
            .map(|l| l.image.to_rgba8())
            .map_err(|e| Failure::from(tessera::Error::from(e)))
    };
    let (ia, ib) = (open(&a.a)?, open(&a.b)?);
    if ia.dimensions() != ib.dimensions() {
        return Err(user(format!(
            "{} is {}×{} but {} is {}×{}: compare images of the same size",
            a.a.display(),
            ia.width(),
            ia.height(),
            a.b.display(),
            ib.width(),
            ib.height()
        )));
    }
    for (flag, v) in [("--max-mean", a.max_mean), ("--max-p99", a.max_p99)] {
        if v.is_some_and(|v| v.is_nan() || v < 0.0) {
            return Err(user(format!("{flag}: use a FLIP value ≥ 0")));
        }
    }
    let tol = tessera::testing::Tolerance {
        mean: a.max_mean.unwrap_or(f32::INFINITY),
        percentile: 0.99,
        percentile_max: a.max_p99.unwrap_or(f32::INFINITY),
        max_bad_fraction: 1.0,
        max_channel_delta: None,
    };
    let r = tessera::testing::compare(&ib, &ia, tol)?;
    if let Some(d) = &a.diff {
        tessera::testing::write_difference(d, &ia, &ib)?;
    }
    println!("FLIP mean {:.5}  p99 {:.5}  max {:.5}", r.mean, r.p99, r.max);
    if !r.passed {
        let limit = |v: Option<f32>| v.map(|v| v.to_string()).unwrap_or("-".into());
        return Err(Failure {
            user: false,
            err: anyhow::anyhow!(
                "over the limit (--max-mean {}, --max-p99 {})",
                limit(a.max_mean),
                limit(a.max_p99)
            ),
        });
    }
    Ok(())
}
