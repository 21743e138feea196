//! Stage 3, convert: pure functions of decoded images: a specular-glossiness material's
//! textures as metallic-roughness ones (texel by texel, so the one BRDF shades both models), and
//! height maps resampled to the normal map's resolution. (Normal maps derived from heights, and
//! grey-map checks, are `normal_maps.rs`'s, beside their upload.)

use tessera_mesh::gltf::spec_gloss_to_metal_rough;
use tessera_normalmap::{linear_to_srgb, srgb_to_linear, HeightMap};

use super::source::{SpecGlossOut, SpecGlossSrc};

/// The converted image of `src` from its decoded `diffuse` and `sg` (specular-glossiness)
/// images. Where both textures are given, the specular-glossiness one is read at
/// the diffuse's resolution (bilinear); their UVs are taken to be the same (as in every
/// exporter's output).
pub fn spec_gloss(
    src: &SpecGlossSrc,
    diffuse: Option<image::RgbaImage>,
    sg: Option<image::RgbaImage>,
) -> image::DynamicImage {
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
    image::DynamicImage::ImageRgba8(out)
}

/// Box-resamples a height map to `size × size` (for the normal-map resolution knob).
pub fn resample(h: &HeightMap, size: u32) -> HeightMap {
    if h.width() == size && h.height() == size {
        return h.clone();
    }
    let (w, hh) = (h.width() as f32, h.height() as f32);
    HeightMap::from_fn(size, size, |x, y| {
        // Average the source texels this target texel covers (at least one, bilinear when enlarging).
        let x0 = x as f32 * w / size as f32;
        let x1 = (x + 1) as f32 * w / size as f32;
        let y0 = y as f32 * hh / size as f32;
        let y1 = (y + 1) as f32 * hh / size as f32;
        if x1 - x0 <= 1.0 || y1 - y0 <= 1.0 {
            return h.sample_bilinear((x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32, true);
        }
        let mut sum = 0.0;
        let mut n = 0.0;
        for sy in y0.floor() as u32..(y1.ceil() as u32).min(h.height()) {
            for sx in x0.floor() as u32..(x1.ceil() as u32).min(h.width()) {
                sum += h.get(sx, sy);
                n += 1.0;
            }
        }
        sum / n
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prepare::texture::source::{spec_gloss_sources, TexSrc};
    use tessera_normalmap::Limits;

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
        let (bc, mr) = spec_gloss_sources(
            &g,
            Some(TexSrc::File(dir.path().join("d.png"))),
            Some(TexSrc::File(dir.path().join("s.png"))),
        );
        let TexSrc::SpecGloss(bc) = bc else { panic!() };
        let TexSrc::SpecGloss(mr) = mr else { panic!() };
        let bc = super::super::decode_image("m", &TexSrc::SpecGloss(bc), Limits::default())
            .unwrap()
            .into_rgba8();
        let mr = super::super::decode_image("m", &TexSrc::SpecGloss(mr), Limits::default())
            .unwrap()
            .into_rgba8();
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
