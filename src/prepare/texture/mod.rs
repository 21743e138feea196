//! Textures, as one-way stages: [`source`] (where the bytes are) → [`decode`] (the one decoder)
//! → [`convert`] (pure functions of decoded images) → [`levels`] (mips, built in staging memory)
//! → [`upload`]. The caches ([`cache`]: decoded images, height maps) sit on the side. A
//! material's textures are driven through them by `material_textures.rs`; normal maps by
//! `normal_maps.rs`, which derives and checks them on the way.

pub(crate) mod cache;
pub(crate) mod convert;
pub(crate) mod decode;
pub(crate) mod levels;
pub(crate) mod source;
pub(crate) mod upload;

use tessera_normalmap::Limits;

pub(crate) use cache::{cached_height, Decoded, HeightCache};
pub(crate) use levels::{height_texture_levels, levels_mut};
pub(crate) use source::{spec_gloss_sources, TexSrc};
pub(crate) use upload::{upload_color, upload_data};

use crate::Result;

/// A texture's image: decoded (stage 2) and, for a converted source, converted (stage 3) from
/// its decoded inputs; `owner` (the material that uses it) names it in errors.
pub(crate) fn decode_image(owner: &str, src: &TexSrc, limits: Limits) -> Result<image::DynamicImage> {
    match src {
        TexSrc::File(p) => decode::decode_file(owner, p, limits),
        TexSrc::Bytes(b, name) => decode::decode_embedded(b, name, limits),
        TexSrc::SpecGloss(s) => {
            let rgba = |s: &Option<TexSrc>| -> Result<Option<image::RgbaImage>> {
                s.as_ref()
                    .map(|s| decode_image(owner, s, limits).map(|i| i.into_rgba8()))
                    .transpose()
            };
            Ok(convert::spec_gloss(s, rgba(&s.diffuse)?, rgba(&s.specular_glossiness)?))
        }
    }
}
