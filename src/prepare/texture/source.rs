//! Stage 1, sources: where a texture's encoded bytes come from (a file, bytes embedded in a
//! glTF file), or the images a converted texture is made from (a specular-glossiness material's).

use std::path::PathBuf;
use std::sync::Arc;

/// Where a texture's encoded bytes come from.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum TexSrc {
    File(PathBuf),
    Bytes(Arc<Vec<u8>>, String),
    /// A specular-glossiness material's textures converted to metallic-roughness.
    SpecGloss(Arc<SpecGlossSrc>),
}

impl TexSrc {
    /// A name for messages and debug labels.
    pub fn name(&self) -> String {
        match self {
            TexSrc::File(p) => p.display().to_string(),
            TexSrc::Bytes(_, n) => n.clone(),
            TexSrc::SpecGloss(s) => s.name(),
        }
    }
}

/// Which of the two converted images a [`SpecGlossSrc`] stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SpecGlossOut {
    BaseColor,
    MetalRough,
}

/// A converted image's inputs: the two textures (either may be absent) and the factors, kept
/// as bits so that the source can key the decode cache.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct SpecGlossSrc {
    pub out: SpecGlossOut,
    pub diffuse: Option<TexSrc>,
    pub specular_glossiness: Option<TexSrc>,
    pub diffuse_factor: [u32; 4],
    pub specular_factor: [u32; 3],
    pub glossiness_factor: u32,
}

impl SpecGlossSrc {
    pub fn new(
        out: SpecGlossOut,
        g: &tessera_mesh::gltf::SpecGloss,
        diffuse: Option<TexSrc>,
        sg: Option<TexSrc>,
    ) -> Self {
        SpecGlossSrc {
            out,
            diffuse,
            specular_glossiness: sg,
            diffuse_factor: g.diffuse_factor.map(f32::to_bits),
            specular_factor: g.specular_factor.map(f32::to_bits),
            glossiness_factor: g.glossiness_factor.to_bits(),
        }
    }

    pub fn name(&self) -> String {
        let of = self.diffuse.as_ref().or(self.specular_glossiness.as_ref());
        let what = match self.out {
            SpecGlossOut::BaseColor => "base_color",
            SpecGlossOut::MetalRough => "metallic_roughness",
        };
        format!("{}#spec_gloss.{what}", of.map(TexSrc::name).unwrap_or_default())
    }
}

/// The two converted sources of a material with textures.
pub fn spec_gloss_sources(
    g: &tessera_mesh::gltf::SpecGloss,
    diffuse: Option<TexSrc>,
    sg: Option<TexSrc>,
) -> (TexSrc, TexSrc) {
    let s = |out| TexSrc::SpecGloss(Arc::new(SpecGlossSrc::new(out, g, diffuse.clone(), sg.clone())));
    (s(SpecGlossOut::BaseColor), s(SpecGlossOut::MetalRough))
}
