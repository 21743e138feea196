//! The flags every toolkit command that writes a map shares (`--bits`, `--max-size`,
//! `--compression`): one definition, flattened into each command, and one check each, which
//! the commands call where they always did, so their messages and their order stay.

use crate::output::Compression;
use crate::{user, Failure};

/// How a toolkit command reads its input and writes its map.
#[derive(clap::Args, Debug, Clone)]
pub struct MapArgs {
    /// Bits per channel of the written map: 8 or 16 (default: 8; 16 for height-from-normal;
    /// the source's for height).
    #[arg(long)]
    pub bits: Option<u8>,
    /// Largest accepted input width/height (default: 16384; 8192 for height-from-normal, whose
    /// solve holds about 60 bytes a texel, 150 with --clamp).
    #[arg(long)]
    pub max_size: Option<u32>,
    /// PNG compression: fast (default) or best (files about two thirds the size, ~60× slower to write).
    #[arg(long, default_value = "fast")]
    pub compression: String,
}

/// `--bits b`: 8 or 16, else the message every command gives.
pub fn check_bits(b: u8) -> Result<u8, Failure> {
    if b != 8 && b != 16 {
        return Err(user(format!("--bits {b}: use 8 or 16")));
    }
    Ok(b)
}

impl MapArgs {
    /// `--compression fast|best`.
    pub fn compression(&self) -> Result<Compression, Failure> {
        self.compression.parse().map_err(user)
    }

    /// `--bits`, checked, or the command's `default`.
    pub fn bits(&self, default: u8) -> Result<u8, Failure> {
        check_bits(self.bits.unwrap_or(default))
    }

    /// `--bits` where given, checked (`None`: the command decides, from its source).
    pub fn bits_if_given(&self) -> Result<Option<u8>, Failure> {
        self.bits.map(check_bits).transpose()
    }

    /// The input bound: `--max-size` (else `default`) a side, so at most its square in texels.
    pub fn limits(&self, default: u32) -> tessera_normalmap::Limits {
        let max_size = self.max_size.unwrap_or(default);
        tessera_normalmap::Limits {
            max_dimension: max_size,
            max_texels: max_size as u64 * max_size as u64,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_flag_is_checked_once_here() {
        let a = MapArgs {
            bits: Some(12),
            max_size: None,
            compression: "smallest".into(),
        };
        assert_eq!(a.bits(8).unwrap_err().err.to_string(), "--bits 12: use 8 or 16");
        assert!(a.bits_if_given().is_err());
        assert!(a.compression().is_err());
        assert_eq!(a.limits(8192).max_texels, 8192 * 8192);
        let ok = MapArgs {
            bits: None,
            max_size: Some(100),
            compression: "best".into(),
        };
        assert_eq!((ok.bits(16).unwrap(), ok.bits_if_given().unwrap()), (16, None));
        assert_eq!(ok.compression().unwrap(), Compression::Best);
        assert_eq!(ok.limits(8192).max_dimension, 100);
    }
}
