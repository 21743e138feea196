//! `tessera height-from-normal NORMAL.png -o HEIGHT.png`: a tangent-space normal map read back
//! into the height map whose slopes it holds (`tessera_normalmap::height_from_normals`, a
//! least-squares Poisson solve by FFT). CPU only.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use tessera_normalmap::{decode_normal_texels, Edge, IntegrateOptions, LoadedImage, MAX_STRENGTH};

use crate::output::check_png;
use crate::{ms_since, user, Failure};

#[derive(Args)]
pub struct HeightFromNormalArgs {
    pub normal: PathBuf,
    #[arg(short, long)]
    pub output: PathBuf,
    /// The strength the normal map was made with (`tessera normalmap --strength`); the span
    /// printed is then in the source height map's units.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub strength: f32,
    /// The map tiles (default), and so will its heights.
    #[arg(long, conflicts_with = "clamp")]
    pub wrap: bool,
    /// The map does not tile: solved with no slope across the border (mirrored; four times the
    /// memory and time).
    #[arg(long)]
    pub clamp: bool,
    /// DirectX convention: green points down.
    #[arg(long)]
    pub y_down: bool,
    /// `--bits`, `--max-size`, `--compression`.
    #[command(flatten)]
    pub map: crate::map_args::MapArgs,
}

pub fn height_from_normal(a: HeightFromNormalArgs) -> Result<(), Failure> {
    let compression = a.map.compression()?;
    let bits = a.map.bits(16)?;
    if !(a.strength.is_finite() && a.strength > 0.0 && a.strength <= MAX_STRENGTH) {
        return Err(user(format!(
            "--strength {}: use the positive strength the map was made with (at most {MAX_STRENGTH})",
            a.strength
        )));
    }
    check_png(&a.output)?;
    let start = Instant::now();
    let limits = a.map.limits(8192);
    let img = LoadedImage::open(&a.normal, limits)
        .map_err(tessera::Error::from)?
        .image;
    let (w, h) = (img.width(), img.height());
    let (normals, flat) = decode_normal_texels(img.to_rgb32f().pixels().map(|p| p.0));
    if flat > 0 {
        eprintln!(
            "warning: {}: {flat} of {} texels are not normals (shorter than half a unit once decoded) and were read as flat",
            a.normal.display(),
            normals.len()
        );
    }
    let opts = IntegrateOptions {
        strength: a.strength,
        edge: if a.clamp { Edge::Clamp } else { Edge::Wrap },
        y_down: a.y_down,
    };
    let out = tessera_normalmap::height_from_normals(w, h, &normals, &opts).map_err(tessera::Error::from)?;
    crate::output::write_png_with(&a.output, &out.map.to_bits(bits).to_image(), compression)?;
    println!(
        "wrote {} ({w}x{h}, {}-bit, {}; 0..1 spans {:.4} height units at strength {}, {:.1} ms)",
        a.output.display(),
        bits,
        if a.clamp { "clamped" } else { "tileable" },
        out.span,
        a.strength,
        ms_since(start)
    );
    Ok(())
}
