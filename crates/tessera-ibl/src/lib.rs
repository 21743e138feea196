//! Image-based lighting's precomputation, on the CPU in parallel (rayon): an equirectangular
//! radiance map (a Radiance `.hdr` file or a procedural sky) becomes a GGX-prefiltered cube
//! map with one roughness per mip level, nine spherical-harmonic coefficients of its
//! irradiance, and the split-sum BRDF table (Karis 2013, "Real Shading in Unreal Engine 4").
//! [`Environment::to_bytes`] and [`Environment::from_bytes`] are the disk cache's format.
#![forbid(unsafe_code)]

mod cube;
mod equirect;
mod lut;
mod sampling;
mod sh;

pub use cube::{dir_to_face, face_dir, Cube, FACES};
pub use equirect::{dir_to_uv, uv_to_dir, Equirect};
pub use lut::brdf_lut;
pub use sampling::{ggx_d, hammersley, importance_sample_ggx, smith_v};
pub use sh::{eval_sh9, irradiance_sh9};

use std::path::PathBuf;

/// What went wrong.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(
        "{path}: cannot read the environment map: {msg}; give a Radiance HDR (.hdr) in equirectangular (2:1) layout"
    )]
    Load { path: PathBuf, msg: String },
    #[error("the environment cache entry is damaged ({0}); it will be rebuilt")]
    Cache(&'static str),
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// How finely the environment is precomputed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Settings {
    /// Edge of the prefiltered cube's level 0 (roughness 0), in texels.
    pub cube_size: u32,
    /// Mip levels, roughness `i / (levels − 1)` at level `i`.
    pub levels: u32,
    /// GGX samples per prefiltered texel.
    pub samples: u32,
    /// Edge of the BRDF table (n·v along x, roughness along y).
    pub lut_size: u32,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            cube_size: 128,
            levels: 6,
            samples: 256,
            lut_size: 32,
        }
    }
}

/// An environment ready to upload.
#[derive(Debug, Clone, PartialEq)]
pub struct Environment {
    pub cube: Cube,
    /// `E(n)/π = Σ sh[i] Y_i(n)`: irradiance over π (what a white Lambertian surface returns).
    pub sh: [[f32; 3]; 9],
    /// `(A, B)` per texel, row-major with n·v along x and roughness along y, both sampled at
    /// texel centres: specular reflectance `F0 · A + F90 · B`.
    pub lut: Vec<[f32; 2]>,
    pub lut_size: u32,
}

impl Environment {
    /// Prefilters `src`.
    pub fn build(src: &Equirect, s: &Settings) -> Environment {
        let t = std::time::Instant::now();
        let cube = Cube::prefiltered(src, s.cube_size, s.levels, s.samples);
        let t_cube = t.elapsed();
        let sh = irradiance_sh9(src).map(|c| c.to_array());
        let lut = brdf_lut(s.lut_size, 512);
        log::debug!(
            "environment {}x{}: cube {} levels in {:.0} ms, SH and table in {:.0} ms",
            src.width,
            src.height,
            s.levels,
            t_cube.as_secs_f64() * 1e3,
            (t.elapsed() - t_cube).as_secs_f64() * 1e3
        );
        Environment {
            cube,
            sh,
            lut,
            lut_size: s.lut_size,
        }
    }

    const MAGIC: &'static [u8; 8] = b"TSIBL01\0";

    /// The cache's format: a magic, the sizes, then every float little-endian.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        out.extend_from_slice(Self::MAGIC);
        for v in [self.cube.size, self.cube.levels.len() as u32, self.lut_size] {
            out.extend_from_slice(&v.to_le_bytes());
        }
        let floats = self
            .sh
            .iter()
            .flatten()
            .copied()
            .chain(self.lut.iter().flatten().copied())
            .chain(self.cube.levels.iter().flatten().flatten().copied());
        for f in floats {
            out.extend_from_slice(&f.to_le_bytes());
        }
        out
    }

    pub fn from_bytes(b: &[u8]) -> Result<Environment> {
        if b.len() < 20 || &b[..8] != Self::MAGIC {
            return Err(Error::Cache("no header"));
        }
        let u = |i: usize| u32::from_le_bytes([b[8 + 4 * i], b[9 + 4 * i], b[10 + 4 * i], b[11 + 4 * i]]);
        let (size, levels, lut_size) = (u(0), u(1), u(2));
        if size == 0 || size > 4096 || levels == 0 || levels > 13 || lut_size == 0 || lut_size > 1024 {
            return Err(Error::Cache("sizes out of range"));
        }
        let texels: usize = (0..levels).map(|i| 6 * ((size >> i).max(1) as usize).pow(2)).sum();
        let want = 27 + 2 * (lut_size * lut_size) as usize + 4 * texels;
        let body = &b[20..];
        if body.len() != 4 * want {
            return Err(Error::Cache("length"));
        }
        let mut f = body
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]));
        let mut sh = [[0.0; 3]; 9];
        for c in sh.iter_mut().flatten() {
            *c = f.next().expect("length checked");
        }
        let lut = (0..lut_size * lut_size)
            .map(|_| [f.next().unwrap_or(0.0), f.next().unwrap_or(0.0)])
            .collect();
        let levels = (0..levels)
            .map(|i| {
                let n = 6 * ((size >> i).max(1) as usize).pow(2);
                (0..n)
                    .map(|_| std::array::from_fn(|_| f.next().unwrap_or(0.0)))
                    .collect()
            })
            .collect();
        Ok(Environment {
            cube: Cube { size, levels },
            sh,
            lut,
            lut_size,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cache_format_round_trips_and_refuses_damage() {
        let e = Environment::build(
            &Equirect::procedural(64),
            &Settings {
                cube_size: 8,
                levels: 3,
                samples: 16,
                lut_size: 4,
            },
        );
        let b = e.to_bytes();
        assert_eq!(Environment::from_bytes(&b).unwrap(), e);
        assert!(Environment::from_bytes(&b[..b.len() - 4]).is_err());
        assert!(Environment::from_bytes(b"nonsense").is_err());
    }
}
