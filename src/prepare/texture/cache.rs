//! The caches beside the path: images decoded ahead of the material loop (in parallel), and
//! height maps loaded once per source for the whole preparation.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use tessera_normalmap::{HeightMap, Limits};

use super::decode_image;
use super::source::TexSrc;
use crate::{Error, Result};

/// Images decoded ahead of the material loop, in parallel (rayon); a miss decodes on the spot.
#[derive(Default)]
pub struct Decoded {
    images: HashMap<TexSrc, Result<Arc<image::DynamicImage>>>,
    limits: Limits,
    /// Milliseconds spent building mip chains (the rest of "load" is decoding and staging).
    pub mips_ms: f64,
}

impl Decoded {
    /// Decodes `wanted` (owner for messages, source) in parallel; duplicates are decoded once.
    pub fn all(wanted: &[(String, TexSrc)], limits: Limits) -> Decoded {
        use rayon::prelude::*;
        let mut unique: Vec<&(String, TexSrc)> = Vec::new();
        for w in wanted {
            if !unique.iter().any(|u| u.1 == w.1) {
                unique.push(w);
            }
        }
        let images = unique
            .par_iter()
            .map(|(owner, src)| (src.clone(), decode_image(owner, src, limits).map(Arc::new)))
            .collect();
        Decoded {
            images,
            limits,
            mips_ms: 0.0,
        }
    }

    /// The image of `src` if it was decoded already (and decoded well).
    pub fn peek(&self, src: &TexSrc) -> Option<Arc<image::DynamicImage>> {
        self.images.get(src).and_then(|r| r.as_ref().ok().cloned())
    }

    /// The image of `src`: decoded already, or now.
    pub fn get(&mut self, owner: &str, src: &TexSrc) -> Result<Arc<image::DynamicImage>> {
        match self.images.remove(src) {
            Some(Ok(img)) => {
                self.images.insert(src.clone(), Ok(img.clone()));
                Ok(img)
            }
            Some(Err(e)) => Err(e),
            None => decode_image(owner, src, self.limits).map(Arc::new),
        }
    }
}

/// Loads a height map (luma of the linearised image; 16-bit stays 16-bit).
pub fn load_height(src: &TexSrc, limits: Limits) -> Result<HeightMap> {
    match src {
        TexSrc::File(p) => HeightMap::load(p, tessera_normalmap::Channel::Luma, false, limits).map_err(Error::from),
        TexSrc::Bytes(..) | TexSrc::SpecGloss(..) => {
            let img = decode_image(&src.name(), src, limits)?;
            HeightMap::from_image(&img, tessera_normalmap::Channel::Luma, false, Path::new(&src.name()))
                .map_err(Error::from)
        }
    }
}

/// Height maps loaded once per source for the whole preparation, each within the budget's
/// image limits.
pub struct HeightCache {
    maps: HashMap<TexSrc, Arc<HeightMap>>,
    limits: Limits,
}

impl HeightCache {
    pub fn new(limits: Limits) -> Self {
        HeightCache {
            maps: HashMap::new(),
            limits,
        }
    }

    /// Makes the height map of `src` from an image decoded already (an albedo that is also the
    /// height map), so the file is not decoded twice.
    pub fn prime(&mut self, src: &TexSrc, img: &image::DynamicImage) -> Result<()> {
        if !self.maps.contains_key(src) {
            let h = HeightMap::from_image(img, tessera_normalmap::Channel::Luma, false, Path::new(&src.name()))?;
            self.maps.insert(src.clone(), Arc::new(h));
        }
        Ok(())
    }

    /// The image limits every texture of this preparation is held to.
    pub fn limits(&self) -> Limits {
        self.limits
    }
}

/// The height map of `src`, loaded on first use.
pub fn cached_height(cache: &mut HeightCache, src: &TexSrc) -> Result<Arc<HeightMap>> {
    if let Some(h) = cache.maps.get(src) {
        return Ok(h.clone());
    }
    let h = Arc::new(load_height(src, cache.limits)?);
    cache.maps.insert(src.clone(), h.clone());
    Ok(h)
}
