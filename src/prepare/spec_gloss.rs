//! `KHR_materials_pbrSpecularGlossiness` textures as metallic-roughness ones: the file's diffuse
//! and specular-glossiness images, converted texel by texel into a base colour (sRGB) and a
//! metallic-roughness image (G roughness, B metallic), so the one BRDF shades both models.

use std::sync::Arc;

use tessera_mesh::gltf::material_ext::spec_gloss_to_metal_rough;
use tessera_normalmap::{linear_to_srgb, srgb_to_linear, Limits};

use super::materials::TexSrc;
use crate::Result;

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

/// The converted image. Where both textures are given, the specular-glossiness one is read at
/// the diffuse's resolution (bilinear); their UVs are taken to be the same (as in every
/// exporter's output).
pub fn decode(owner: &str, src: &SpecGlossSrc, limits: Limits) -> Result<image::DynamicImage> {
    let load = |s: &Option<TexSrc>| -> Result<Option<image::RgbaImage>> {
        s.as_ref()
            .map(|s| super::textures::decode_image(owner, s, limits).map(|i| i.into_rgba8()))
            .transpose()
    };
    let diffuse = load(&src.diffuse)?;
    let sg = load(&src.specular_glossiness)?;
    let (w, h) = diffuse
        .as_ref()
        .or(sg.as_ref())
        .map(|i| i.dimensions())
        .unwrap_or((1, 1));
    let sg = sg.map(|i| {
        if i.dimensions() == (w, h) {
            i
        } else {
            image::imageops::resize(&i, w, h, image::imageops::FilterType::Triangle)
        }
    });
    let df = src.diffuse_factor.map(f32::from_bits);
    let sf = src.specular_factor.map(f32::from_bits);
    let gf = f32::from_bits(src.glossiness_factor);
    let lut: Vec<f32> = (0..256).map(|i| srgb_to_linear(i as f32 / 255.0)).collect();
    let out = image::RgbaImage::from_fn(w, h, |x, y| {
        let d = diffuse.as_ref().map(|i| i.get_pixel(x, y).0).unwrap_or([255; 4]);
        let s = sg.as_ref().map(|i| i.get_pixel(x, y).0).unwrap_or([255; 4]);
        let dl = [0, 1, 2].map(|c| lut[d[c] as usize] * df[c]);
        let sl = [0, 1, 2].map(|c| lut[s[c] as usize] * sf[c]);
        let gloss = s[3] as f32 / 255.0 * gf;
        let (base, metallic, roughness) = spec_gloss_to_metal_rough(dl, sl, gloss);
        let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        match src.out {
            SpecGlossOut::BaseColor => image::Rgba([
                q(linear_to_srgb(base[0])),
                q(linear_to_srgb(base[1])),
                q(linear_to_srgb(base[2])),
                q(d[3] as f32 / 255.0 * df[3]),
            ]),
            SpecGlossOut::MetalRough => image::Rgba([255, q(roughness), q(metallic), 255]),
        }
    });
    Ok(image::DynamicImage::ImageRgba8(out))
}

/// The two converted sources of a material with textures.
pub fn sources(g: &tessera_mesh::gltf::SpecGloss, diffuse: Option<TexSrc>, sg: Option<TexSrc>) -> (TexSrc, TexSrc) {
    let s = |out| TexSrc::SpecGloss(Arc::new(SpecGlossSrc::new(out, g, diffuse.clone(), sg.clone())));
    (s(SpecGlossOut::BaseColor), s(SpecGlossOut::MetalRough))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converted_texels_follow_the_conversion() {
        let dir = tempfile::tempdir().unwrap();
        // A dielectric texel (diffuse red, specular 0.04 grey, gloss 0.75) and a gold-like metal.
        let d = image::RgbaImage::from_fn(2, 1, |x, _| {
            if x == 0 {
                image::Rgba([200, 40, 20, 255])
            } else {
                image::Rgba([0, 0, 0, 128])
            }
        });
        let s04 = (linear_to_srgb(0.04) * 255.0).round() as u8;
        let s = image::RgbaImage::from_fn(2, 1, |x, _| {
            if x == 0 {
                image::Rgba([s04, s04, s04, 191])
            } else {
                image::Rgba([255, 200, 80, 255])
            }
        });
        d.save(dir.path().join("d.png")).unwrap();
        s.save(dir.path().join("s.png")).unwrap();
        let g = tessera_mesh::gltf::SpecGloss {
            diffuse_factor: [1.0; 4],
            diffuse_texture: None,
            specular_factor: [1.0; 3],
            glossiness_factor: 1.0,
            texture: None,
        };
        let (bc, mr) = sources(
            &g,
            Some(TexSrc::File(dir.path().join("d.png"))),
            Some(TexSrc::File(dir.path().join("s.png"))),
        );
        let TexSrc::SpecGloss(bc) = bc else { panic!() };
        let TexSrc::SpecGloss(mr) = mr else { panic!() };
        let bc = decode("m", &bc, Limits::default()).unwrap().into_rgba8();
        let mr = decode("m", &mr, Limits::default()).unwrap().into_rgba8();
        // Dielectric: metallic 0, roughness 1 − 0.75, the base colour brighter than the diffuse
        // by 1 / (1 − F0) (with specular 0.04, 1 − max(specular) = 0.96 cancels it).
        assert!(mr.get_pixel(0, 0).0[2] <= 1, "{:?}", mr.get_pixel(0, 0));
        assert!(
            (mr.get_pixel(0, 0).0[1] as i32 - 64).abs() <= 1,
            "{:?}",
            mr.get_pixel(0, 0)
        );
        for c in 0..3 {
            assert!(
                (bc.get_pixel(0, 0).0[c] as i32 - d.get_pixel(0, 0).0[c] as i32).abs() <= 1,
                "{:?}",
                bc.get_pixel(0, 0)
            );
        }
        // Black diffuse, bright specular: a metal whose base colour is the specular colour.
        assert!(mr.get_pixel(1, 0).0[2] >= 250, "{:?}", mr.get_pixel(1, 0));
        assert_eq!(mr.get_pixel(1, 0).0[1], 0);
        let b = bc.get_pixel(1, 0).0;
        assert!(
            (b[0] as i32 - 255).abs() <= 2 && (b[1] as i32 - 200).abs() <= 3 && (b[2] as i32 - 80).abs() <= 6,
            "{b:?}"
        );
        assert_eq!(b[3], 128, "alpha is the diffuse's");
    }
}
