//! `tessera curvature IN.png -o OUT.png`: curvature from a normal map, or from a height map
//! through its normals (`tessera_normalmap::curvature`), mid-grey where flat. CPU only.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use tessera_normalmap::{decode_normal_texels, Channel, Edge, HeightMap, Kernel, LoadedImage, NormalOptions};

use crate::output::check_png;
use crate::{ms_since, user, Failure};

#[derive(Args)]
pub struct CurvatureArgs {
    pub input: PathBuf,
    #[arg(short, long)]
    pub output: PathBuf,
    /// What the input is: auto (grey images are height maps, colour ones normal maps),
    /// height or normal.
    #[arg(long, default_value = "auto")]
    pub from: String,
    /// For a height map: the strength its normals are made with (as `tessera normalmap`).
    #[arg(long, default_value_t = 8.0, allow_negative_numbers = true)]
    pub strength: f32,
    /// Curvature that maps to white (and its negative to black): a number, or auto (the 99th
    /// percentile of the map's |curvature|).
    #[arg(long, default_value = "auto")]
    pub scale: String,
    /// The map does not tile (default: it tiles, and so does its curvature).
    #[arg(long)]
    pub clamp: bool,
    /// DirectX convention for a normal map: green points down.
    #[arg(long)]
    pub y_down: bool,
    /// `--bits`, `--max-size`, `--compression`.
    #[command(flatten)]
    pub map: crate::map_args::MapArgs,
}

pub fn curvature(a: CurvatureArgs) -> Result<(), Failure> {
    let compression = a.map.compression()?;
    let bits = a.map.bits(8)?;
    let scale = match a.scale.as_str() {
        "auto" => None,
        s => match s.parse::<f32>() {
            Ok(v) if v.is_finite() && v > 0.0 => Some(v),
            _ => return Err(user(format!("--scale {s}: use a positive number or auto"))),
        },
    };
    if !["auto", "height", "normal"].contains(&a.from.as_str()) {
        return Err(user(format!("--from {}: use auto, height or normal", a.from)));
    }
    check_png(&a.output)?;
    let start = Instant::now();
    let limits = a.map.limits(16384);
    let edge = if a.clamp { Edge::Clamp } else { Edge::Wrap };
    let img = LoadedImage::open(&a.input, limits).map_err(tessera::Error::from)?.image;
    let (w, h) = (img.width(), img.height());
    let grey = img.color().channel_count() <= 2;
    let as_height = a.from == "height" || (a.from == "auto" && grey);
    let normals = if as_height {
        let hm = HeightMap::load(&a.input, Channel::Luma, false, limits).map_err(tessera::Error::from)?;
        let opts = NormalOptions {
            kernel: Kernel::Sobel,
            strength: [a.strength, a.strength],
            edge,
            y_down: false,
        };
        tessera_normalmap::normal_map_f32(&hm, &opts).map_err(tessera::Error::from)?
    } else {
        decode_normal_texels(img.to_rgb32f().pixels().map(|p| p.0)).0
    };
    let k = tessera_normalmap::curvature(w, h, &normals, edge, a.y_down && !as_height).map_err(tessera::Error::from)?;
    let (enc, used) = tessera_normalmap::encode_curvature(&k, scale);
    let map = HeightMap::from_fn(w, h, |x, y| enc[(y * w + x) as usize]).to_bits(bits);
    crate::output::write_png_with(&a.output, &map.to_image(), compression)?;
    println!(
        "wrote {} ({w}x{h}, {}-bit, from the {} map, white at curvature {used:.4}, {:.1} ms)",
        a.output.display(),
        bits,
        if as_height { "height" } else { "normal" },
        ms_since(start)
    );
    Ok(())
}
