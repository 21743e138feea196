//! Height maps and tangent-space normal maps, the first half of the lecture: an image becomes a
//! grey-scale height map, and the height map becomes a normal map stored as `(n + 1) / 2`.
//!
//! Definitions, shared with every other Tessera crate (see `CONVENTIONS.md`):
//! * Height `h` is normalised to `[0, 1]`: 8-bit / 255, 16-bit / 65535.
//! * Pixel `(col, row)` has `x = col` to the right and `y` **up**, against the row index.
//! * `n = normalize(-s·∂h/∂x, -s·∂h/∂y, 1)`, derivatives per texel, `s` the strength. Every
//!   kernel is scaled so that a linear ramp gives its exact slope.
//! * Encoding: `R = (n_x+1)/2`, `G = (n_y+1)/2`, `B = (n_z+1)/2`, rounded to nearest.
//!   `y_down` negates `n_y` (the DirectX convention).
//!
//! ```no_run
//! use tessera_normalmap::{HeightMap, Kernel, NormalOptions, Edge};
//!
//! let h = HeightMap::from_fn(256, 256, |x, y| ((x as f32 * 0.1).sin() * (y as f32 * 0.1).cos() + 1.0) / 2.0);
//! let opts = NormalOptions { kernel: Kernel::Sobel, strength: [4.0, 4.0], edge: Edge::Wrap, y_down: false };
//! let rgb8: Vec<u8> = tessera_normalmap::normal_map_rgb8(&h, &opts).unwrap();
//! assert_eq!(rgb8.len(), 256 * 256 * 3);
//! # Ok::<(), tessera_normalmap::Error>(())
//! ```
#![forbid(unsafe_code)]

pub mod analytic;
mod curvature;
mod error;
mod height;
mod integrate;
mod kernel;
pub mod mips;
mod occlusion;

pub use curvature::{curvature, encode_curvature};
pub use error::{Error, Result};
pub use height::{linear_to_srgb, srgb_to_linear, Channel, HeightMap, HeightSamples, Limits, LoadedImage};
pub use integrate::{height_from_normals, IntegrateOptions, Integrated, MIN_NZ};
pub use kernel::{
    decode_normal_texel, decode_normal_texels, decode_rgb16, decode_rgb8, encode_rgb16, encode_rgb8, normal_map_f32,
    normal_map_rgb, normal_map_rgb16, normal_map_rgb8, normal_map_rgba16, normal_map_rgba16_into, normal_map_rgba8,
    normal_map_rgba8_into, roofline, Edge, Kernel, NormalOptions, RgbBuffer, MAX_STRENGTH, MIN_TEXEL_LENGTH,
};
pub use occlusion::{ambient_occlusion, OcclusionOptions};
