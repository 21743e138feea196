//! A bake as image files: the normal map, the miss mask and the occlusion map.

use super::Baked;

/// `(n + 1) / 2` per channel, rounded to nearest, as an 8- or 16-bit RGB image.
pub fn encode_normals(b: &Baked, bits: u8) -> image::DynamicImage {
    let s = b.size;
    let enc = |c: f32, max: f32| (((c.clamp(-1.0, 1.0) + 1.0) * 0.5) * max).round();
    if bits == 16 {
        let data: Vec<u16> = b
            .normals
            .iter()
            .flat_map(|n| n.to_array().map(|c| enc(c, 65535.0) as u16))
            .collect();
        image::DynamicImage::ImageRgb16(image::ImageBuffer::from_raw(s, s, data).expect("sized"))
    } else {
        let data: Vec<u8> = b
            .normals
            .iter()
            .flat_map(|n| n.to_array().map(|c| enc(c, 255.0) as u8))
            .collect();
        image::DynamicImage::ImageRgb8(image::ImageBuffer::from_raw(s, s, data).expect("sized"))
    }
}

/// Where rays missed, as an 8-bit grey image the size of the map: white where a covered texel
/// found no high surface, mid grey where one did, black outside the UV layout.
pub fn encode_missed(b: &Baked) -> image::DynamicImage {
    let data: Vec<u8> = b
        .covered
        .iter()
        .zip(&b.missed)
        .map(|(&c, &m)| match (c, m) {
            (_, true) => 255,
            (true, false) => 96,
            (false, false) => 0,
        })
        .collect();
    image::DynamicImage::ImageLuma8(image::ImageBuffer::from_raw(b.size, b.size, data).expect("sized"))
}

/// Occlusion as an 8-bit grey image (white: open).
pub fn encode_occlusion(b: &Baked) -> Option<image::DynamicImage> {
    let ao = b.occlusion.as_ref()?;
    let data: Vec<u8> = ao.iter().map(|&a| (a.clamp(0.0, 1.0) * 255.0).round() as u8).collect();
    Some(image::DynamicImage::ImageLuma8(
        image::ImageBuffer::from_raw(b.size, b.size, data).expect("sized"),
    ))
}
