//! Validation of a material's parallax keys: `parallax`, `parallax_layers`,
//! `parallax_relief_steps`, `parallax_shadows`, `parallax_depth` and `debug = "parallax_uv"`.

use tessera_pipelines::{NormalMap, ParallaxMethod};

use super::file::FileMaterial;
use super::Validator;
use super::{NormalSource, ParallaxSpec, SceneError};

/// The most ray-march layers a material may ask for (the shader's loop bound).
pub const MAX_PARALLAX_LAYERS: u32 = 256;
/// The most relief refinement steps (the shader's loop bound).
pub const MAX_RELIEF_STEPS: u32 = 16;

impl Validator<'_> {
    /// A material's parallax: the method and its march, or `None` (then no parallax key may
    /// be set).
    pub(super) fn parallax(
        &self,
        name: &str,
        m: &FileMaterial,
        has_height: bool,
        normal: &NormalSource,
        normal_space: NormalMap,
    ) -> Result<Option<ParallaxSpec>, SceneError> {
        let k = |field: &str| format!("materials.{name}.{field}");
        let method = match m.parallax.as_deref() {
            None | Some("none") => None,
            Some(s) => Some(self.choice(
                &k("parallax"),
                s,
                &[
                    ("basic", ParallaxMethod::Basic),
                    ("steep", ParallaxMethod::Steep),
                    ("occlusion", ParallaxMethod::Occlusion),
                    ("relief", ParallaxMethod::Relief),
                ],
            )?),
        };
        let Some(method) = method else {
            self.no_parallax_keys(name, m)?;
            return Ok(None);
        };
        self.parallax_needs(name, m, has_height, normal, normal_space)?;
        let [min_layers, max_layers] = m.parallax_layers.unwrap_or([8, 32]);
        if !(1..=MAX_PARALLAX_LAYERS).contains(&min_layers) || !(min_layers..=MAX_PARALLAX_LAYERS).contains(&max_layers)
        {
            return Err(self.err(
                k("parallax_layers"),
                format!(
                    "[{min_layers}, {max_layers}] must be [min, max] with 1 <= min <= max <= {MAX_PARALLAX_LAYERS}"
                ),
            ));
        }
        let relief_steps = match m.parallax_relief_steps {
            Some(_) if method != ParallaxMethod::Relief => {
                return Err(self.err(
                    k("parallax_relief_steps"),
                    "only relief refines; set parallax = \"relief\" or drop the key",
                ))
            }
            Some(s) if s > MAX_RELIEF_STEPS => {
                return Err(self.err(
                    k("parallax_relief_steps"),
                    format!("{s} is outside 0..={MAX_RELIEF_STEPS}"),
                ))
            }
            Some(s) => s,
            None => 5,
        };
        let debug_uv = match m.debug.as_deref() {
            None => false,
            Some(s) => self.choice(&k("debug"), s, &[("parallax_uv", true)])?,
        };
        let precomputed_lod = match m.parallax_lod.as_deref() {
            // mip 0 by default: measured on lavapipe (docs/measurements.md, "Tessellation or parallax?"), the
            // pre-computed LOD costs 32–47% more GPU time for a FLIP difference under 0.0006.
            None => false,
            Some(s) => self.choice(&k("parallax_lod"), s, &[("precomputed", true), ("mip0", false)])?,
        };
        Ok(Some(ParallaxSpec {
            precomputed_lod,
            method,
            min_layers,
            max_layers,
            relief_steps,
            shadows: m.parallax_shadows.unwrap_or(false),
            depth: m.parallax_depth.unwrap_or(false),
            debug_uv,
        }))
    }

    /// Without parallax, none of its keys.
    fn no_parallax_keys(&self, name: &str, m: &FileMaterial) -> Result<(), SceneError> {
        let k = |field: &str| format!("materials.{name}.{field}");
        for (key, set) in [
            ("parallax_layers", m.parallax_layers.is_some()),
            ("parallax_relief_steps", m.parallax_relief_steps.is_some()),
            ("parallax_shadows", m.parallax_shadows.is_some()),
            ("parallax_depth", m.parallax_depth.is_some()),
            ("parallax_lod", m.parallax_lod.is_some()),
            ("debug", m.debug.is_some()),
        ] {
            if set {
                return Err(self.err(
                    k(key),
                    "has no effect without parallax; add parallax = \"occlusion\" (or basic, steep, relief)",
                ));
            }
        }
        Ok(())
    }

    /// What parallax marches in: a height map, no displacement, a tangent-space normal map and
    /// a depth of 0 or more.
    fn parallax_needs(
        &self,
        name: &str,
        m: &FileMaterial,
        has_height: bool,
        normal: &NormalSource,
        normal_space: NormalMap,
    ) -> Result<(), SceneError> {
        let k = |field: &str| format!("materials.{name}.{field}");
        if !has_height {
            return Err(self.err(
                k("parallax"),
                "parallax marches in the height map; add `height = \"…png\"`",
            ));
        }
        if m.displace {
            return Err(self.err(
                k("parallax"),
                format!(
                    "parallax and {} = true both build the relief from the height map; use one of them",
                    k("displace")
                ),
            ));
        }
        if matches!(normal, NormalSource::None) || normal_space != NormalMap::Tangent {
            return Err(self.err(
                k("parallax"),
                "parallax marches in tangent space and shades with a tangent-space normal map; set normal_map = \"derive\" (or a PNG) and normal_space = \"tangent\"",
            ));
        }
        if m.height_scale < 0.0 {
            return Err(self.err(
                k("height_scale"),
                format!(
                    "{} is negative; parallax needs a depth of 0 or more metres",
                    m.height_scale
                ),
            ));
        }
        Ok(())
    }
}
