//! `tessera ao HEIGHT.png -o AO.png`: ambient occlusion from a height map, horizon-based
//! (`tessera_normalmap::ambient_occlusion`). CPU only.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use tessera_normalmap::{Channel, Edge, HeightMap, OcclusionOptions};

use crate::output::check_png;
use crate::{ms_since, Failure};

#[derive(Args)]
pub struct AoArgs {
    pub height: PathBuf,
    #[arg(short, long)]
    pub output: PathBuf,
    /// Rise in texel-lengths per unit of height, as `tessera normalmap --strength` reads it.
    #[arg(long, default_value_t = 8.0, allow_negative_numbers = true)]
    pub strength: f32,
    /// How far the horizon is searched, in texels.
    #[arg(long, default_value_t = 32)]
    pub radius: u32,
    /// Slices around each texel.
    #[arg(long, default_value_t = 16)]
    pub directions: u32,
    /// The map does not tile: nothing beyond the border occludes (default: it tiles, and so
    /// does its occlusion).
    #[arg(long)]
    pub clamp: bool,
    /// `--bits`, `--max-size`, `--compression`.
    #[command(flatten)]
    pub map: crate::map_args::MapArgs,
}

pub fn ao(a: AoArgs) -> Result<(), Failure> {
    let compression = a.map.compression()?;
    let bits = a.map.bits(8)?;
    check_png(&a.output)?;
    let opts = OcclusionOptions {
        strength: a.strength,
        radius: a.radius,
        directions: a.directions,
        edge: if a.clamp { Edge::Clamp } else { Edge::Wrap },
    };
    // Checked before the (possibly large) input is decoded.
    opts.validate().map_err(tessera::Error::from)?;
    let start = Instant::now();
    let limits = a.map.limits(16384);
    let h = HeightMap::load(&a.height, Channel::Luma, false, limits).map_err(tessera::Error::from)?;
    let ao = tessera_normalmap::ambient_occlusion(&h, &opts).map_err(tessera::Error::from)?;
    let mean = ao.iter().map(|&v| v as f64).sum::<f64>() / ao.len() as f64;
    let (w, hh) = (h.width(), h.height());
    let map = HeightMap::from_fn(w, hh, |x, y| ao[(y * w + x) as usize]).to_bits(bits);
    crate::output::write_png_with(&a.output, &map.to_image(), compression)?;
    println!(
        "wrote {} ({w}x{hh}, {}-bit, mean {mean:.3}, {} directions to {} texels, {:.1} ms)",
        a.output.display(),
        bits,
        a.directions,
        a.radius,
        ms_since(start)
    );
    Ok(())
}
