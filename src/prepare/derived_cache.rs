//! The on-disk cache of derived normal maps: a second preparation of the same material reads the
//! finished mip chain instead of deriving it. Keyed by the height map's decoded samples and every
//! derive setting (xxh3-128), so a changed file, kernel, strength, edge mode, bit depth or size
//! is a different entry, and a renamed or re-encoded file with the same texels is the same one.
//!
//! An entry is the chain's raw texels behind a header (magic, version, size, depth, level
//! count); anything that does not match is a miss. Writes go to a temporary file renamed into
//! place, and a cache that cannot be written only logs a warning: it is an optimisation.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use tessera_normalmap::{HeightMap, HeightSamples, NormalOptions};

// 02: the levels' alpha holds the mean unit-normal length (01 entries had 255).
const MAGIC: &[u8; 8] = b"TSRNRM02";

/// The cache key of a derived map: the height samples and every setting that shapes the result.
pub fn key(h: &HeightMap, opts: &NormalOptions, carve: bool, bits: u8) -> u128 {
    let mut x = xxhash_rust::xxh3::Xxh3::new();
    x.update(MAGIC);
    x.update(&h.width().to_le_bytes());
    x.update(&h.height().to_le_bytes());
    match h.samples() {
        HeightSamples::U8(v) => {
            x.update(&[8]);
            x.update(v);
        }
        HeightSamples::U16(v) => {
            x.update(&[16]);
            x.update(bytemuck::cast_slice(v));
        }
    }
    let settings = format!(
        "{}|{:?}|{:?}|{}|{carve}|{bits}",
        opts.kernel.name(),
        opts.strength.map(f32::to_bits),
        opts.edge,
        opts.y_down
    );
    x.update(settings.as_bytes());
    x.digest128()
}

fn path(dir: &Path, key: u128) -> PathBuf {
    dir.join(format!("{key:032x}.nrm"))
}

/// The cached chain for `key`, if there is a whole, matching entry.
/// Reads the entry of `key` into `levels` (a `width` × `height` chain at `bits`, laid out as the
/// texture's levels); false on a miss or on an entry that does not match, in which case
/// `levels` may hold part of it and must be written anew.
pub fn load_into(dir: &Path, key: u128, width: u32, height: u32, bits: u8, levels: &mut [&mut [u8]]) -> bool {
    let mut read = || -> Option<()> {
        let mut f = std::io::BufReader::new(std::fs::File::open(path(dir, key)).ok()?);
        let mut header = [0u8; 8 + 4 + 4 + 1 + 1];
        f.read_exact(&mut header).ok()?;
        let u32_at = |o: usize| u32::from_le_bytes(header[o..o + 4].try_into().expect("4 bytes"));
        if &header[..8] != MAGIC || u32_at(8) != width || u32_at(12) != height || header[16] != bits {
            return None;
        }
        if header[17] as u32 != mip_count(width, height) || levels.len() != header[17] as usize {
            return None;
        }
        for l in levels.iter_mut() {
            f.read_exact(l).ok()?;
        }
        f.read(&mut [0u8; 1]).ok().filter(|&n| n == 0)?;
        Some(())
    };
    read().is_some()
}

fn mip_count(w: u32, h: u32) -> u32 {
    32 - w.max(h).leading_zeros()
}

/// Writes `levels` (the chain's bytes at `bits`, level 0 first) as the entry of `key`: to a
/// temporary file renamed into place, so a reader never sees half an entry. A failure is
/// logged, not returned: the cache is an optimisation.
pub fn store(dir: &Path, key: u128, width: u32, height: u32, bits: u8, levels: &[&mut [u8]]) {
    let result = (|| -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        let mut tmp = tempfile::Builder::new().prefix(".tessera-").tempfile_in(dir)?;
        {
            let mut w = std::io::BufWriter::new(tmp.as_file_mut());
            w.write_all(MAGIC)?;
            w.write_all(&width.to_le_bytes())?;
            w.write_all(&height.to_le_bytes())?;
            w.write_all(&[bits, levels.len() as u8])?;
            for b in levels {
                w.write_all(b)?;
            }
            w.flush()?;
        }
        tmp.persist(path(dir, key)).map_err(|e| e.error)?;
        Ok(())
    })();
    if let Err(e) = result {
        log::warn!("derived-map cache {}: cannot write an entry: {e}", dir.display());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera_normalmap::{mips, Edge, Kernel};

    fn opts(strength: f32) -> NormalOptions {
        NormalOptions {
            kernel: Kernel::Sobel,
            strength: [strength; 2],
            edge: Edge::Wrap,
            y_down: false,
        }
    }

    fn as_slices(v: &mut [Vec<u8>]) -> Vec<&mut [u8]> {
        v.iter_mut().map(|b| &mut b[..]).collect()
    }

    #[test]
    fn entries_round_trip_and_keys_follow_every_input() {
        let h = HeightMap::from_fn(13, 7, |x, y| ((x * 3 + y * 5) % 11) as f32 / 11.0);
        let n = tessera_normalmap::normal_map_rgba8(&h, &opts(4.0)).unwrap();
        let chain = mips::normal_chain_rgba8(13, 7, n);
        let mut bytes: Vec<Vec<u8>> = chain.iter().map(|l| bytemuck::cast_slice(&l.texels).to_vec()).collect();
        let want = bytes.clone();
        let levels: Vec<&mut [u8]> = bytes.iter_mut().map(|b| &mut b[..]).collect();
        let mut back: Vec<Vec<u8>> = want.iter().map(|b| vec![0; b.len()]).collect();
        let d = tempfile::tempdir().unwrap();
        let k = key(&h, &opts(4.0), false, 8);
        assert!(
            !load_into(d.path(), k, 13, 7, 8, &mut as_slices(&mut back)),
            "empty cache"
        );
        store(d.path(), k, 13, 7, 8, &levels);
        assert!(load_into(d.path(), k, 13, 7, 8, &mut as_slices(&mut back)), "a hit");
        assert_eq!(back, want);
        assert!(
            !load_into(d.path(), k, 13, 7, 16, &mut as_slices(&mut back)),
            "another depth is a miss"
        );
        // Every input changes the key.
        let other = HeightMap::from_fn(13, 7, |x, y| ((x * 3 + y * 5) % 11) as f32 / 11.0 + 0.01);
        for k2 in [
            key(&other, &opts(4.0), false, 8),
            key(&h, &opts(4.5), false, 8),
            key(&h, &opts(4.0), true, 8),
            key(&h, &opts(4.0), false, 16),
            key(
                &h,
                &NormalOptions {
                    edge: Edge::Clamp,
                    ..opts(4.0)
                },
                false,
                8,
            ),
            key(
                &h,
                &NormalOptions {
                    kernel: Kernel::Scharr,
                    ..opts(4.0)
                },
                false,
                8,
            ),
        ] {
            assert_ne!(k2, k);
        }
        // A truncated or padded entry is a miss, not a bad texture.
        let p = path(d.path(), k);
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() - 1]).unwrap();
        assert!(!load_into(d.path(), k, 13, 7, 8, &mut as_slices(&mut back)));
        std::fs::write(&p, [&bytes[..], &[0]].concat()).unwrap();
        assert!(!load_into(d.path(), k, 13, 7, 8, &mut as_slices(&mut back)));
    }
}
