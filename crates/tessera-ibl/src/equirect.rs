//! Equirectangular radiance maps: a Radiance HDR file, a procedural sky, or one colour; read
//! by direction with bilinear filtering. +Y is up; u = 0.5 looks along −Z, u grows toward +X
//! (turning right from −Z), v = 0 is the zenith.

use std::f32::consts::PI;
use std::path::Path;

use glam::Vec3;

use crate::{Error, Result};

/// Linear radiance, row-major, `width × height` texels.
#[derive(Debug, Clone, PartialEq)]
pub struct Equirect {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Vec3>,
}

/// The (u, v) of a unit direction.
pub fn dir_to_uv(d: Vec3) -> (f32, f32) {
    let u = 0.5 + d.x.atan2(-d.z) / (2.0 * PI);
    let v = d.y.clamp(-1.0, 1.0).acos() / PI;
    (u, v)
}

/// The unit direction at (u, v).
pub fn uv_to_dir(u: f32, v: f32) -> Vec3 {
    let phi = (u - 0.5) * 2.0 * PI;
    let theta = v * PI;
    Vec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos())
}

impl Equirect {
    /// Reads a Radiance HDR file (any size; a non-finite or negative texel reads as 0).
    pub fn load(path: &Path) -> Result<Equirect> {
        let err = |msg: String| Error::Load {
            path: path.to_path_buf(),
            msg,
        };
        let reader = image::ImageReader::open(path)
            .map_err(|e| err(e.to_string()))?
            .with_guessed_format()
            .map_err(|e| err(e.to_string()))?;
        if reader.format() != Some(image::ImageFormat::Hdr) {
            return Err(err("not a Radiance HDR file".into()));
        }
        let img = reader.decode().map_err(|e| err(e.to_string()))?.into_rgb32f();
        let (width, height) = img.dimensions();
        if width < 2 || height < 1 {
            return Err(err(format!("{width}x{height} is too small")));
        }
        let clean = |c: f32| if c.is_finite() { c.max(0.0) } else { 0.0 };
        let texels = img
            .pixels()
            .map(|p| Vec3::new(clean(p.0[0]), clean(p.0[1]), clean(p.0[2])))
            .collect();
        Ok(Equirect { width, height, texels })
    }

    /// One colour everywhere (a furnace).
    pub fn uniform(c: Vec3, width: u32) -> Equirect {
        let height = (width / 2).max(1);
        Equirect {
            width,
            height,
            texels: vec![c; (width * height) as usize],
        }
    }

    /// The built-in environment, made at load time: a sky graded from a pale horizon to a blue
    /// zenith, a brown-grey ground, and a sun disk (0.5° radius at 2% of the map, 35° up, to
    /// the front-right) bright enough to give metals a highlight. No file, so no licence.
    pub fn procedural(width: u32) -> Equirect {
        let height = (width / 2).max(1);
        let sun = Vec3::new(0.5, 35f32.to_radians().sin(), -0.7).normalize();
        let (horizon, zenith) = (Vec3::new(0.85, 0.9, 1.0), Vec3::new(0.18, 0.35, 0.8));
        let ground = Vec3::new(0.22, 0.19, 0.16);
        // The disk's angular radius is widened to at least a texel so it survives sampling.
        let radius = (2.0f32.to_radians()).max(2.0 * PI / width as f32);
        let texels = (0..width * height)
            .map(|i| {
                let (x, y) = (i % width, i / width);
                let d = uv_to_dir((x as f32 + 0.5) / width as f32, (y as f32 + 0.5) / height as f32);
                let up = d.y;
                let sky = horizon.lerp(zenith, up.max(0.0).powf(0.6));
                // A soft horizon line (about 3°) into the ground.
                let t = ((up + 0.05) / 0.1).clamp(0.0, 1.0);
                let mut c = ground.lerp(sky, t * t * (3.0 - 2.0 * t));
                if d.dot(sun) > radius.cos() {
                    c += Vec3::new(60.0, 55.0, 45.0);
                }
                c
            })
            .collect();
        Equirect { width, height, texels }
    }

    fn texel(&self, x: i64, y: i64) -> Vec3 {
        let x = x.rem_euclid(self.width as i64) as u32;
        let y = y.clamp(0, self.height as i64 - 1) as u32;
        self.texels[(y * self.width + x) as usize]
    }

    /// Bilinear radiance along `d` (wrapping in u, clamped in v).
    pub fn sample(&self, d: Vec3) -> Vec3 {
        let (u, v) = dir_to_uv(d);
        let fx = u * self.width as f32 - 0.5;
        let fy = v * self.height as f32 - 0.5;
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0, fy - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let a = self.texel(x0, y0).lerp(self.texel(x0 + 1, y0), tx);
        let b = self.texel(x0, y0 + 1).lerp(self.texel(x0 + 1, y0 + 1), tx);
        a.lerp(b, ty)
    }

    /// The solid angle of texel row `y`'s texels.
    pub fn texel_solid_angle(&self, y: u32) -> f32 {
        let t0 = y as f32 / self.height as f32 * PI;
        let t1 = (y + 1) as f32 / self.height as f32 * PI;
        (t0.cos() - t1.cos()) * 2.0 * PI / self.width as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_and_uvs_are_inverse() {
        for d in [
            Vec3::X,
            -Vec3::X,
            Vec3::Z,
            -Vec3::Z,
            Vec3::new(0.3, 0.5, -0.8).normalize(),
        ] {
            let (u, v) = dir_to_uv(d);
            assert!((uv_to_dir(u, v) - d).length() < 1e-5, "{d}");
        }
        assert_eq!(dir_to_uv(-Vec3::Z), (0.5, 0.5));
        assert!(dir_to_uv(Vec3::Y).1.abs() < 1e-6);
    }

    #[test]
    fn a_written_hdr_reads_back_and_a_png_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sky.hdr");
        let img = image::Rgb32FImage::from_fn(8, 4, |x, y| image::Rgb([x as f32, y as f32 * 0.5, 2.0]));
        image::DynamicImage::ImageRgb32F(img).save(&p).unwrap();
        let e = Equirect::load(&p).unwrap();
        assert_eq!((e.width, e.height), (8, 4));
        assert!(
            (e.texels[8 * 2 + 5] - Vec3::new(5.0, 1.0, 2.0)).length() < 0.05,
            "{}",
            e.texels[21]
        );
        let png = dir.path().join("x.png");
        image::RgbImage::new(4, 2).save(&png).unwrap();
        let msg = Equirect::load(&png).unwrap_err().to_string();
        assert!(msg.contains("x.png") && msg.contains("Radiance HDR"), "{msg}");
        let missing = Equirect::load(&dir.path().join("none.hdr")).unwrap_err().to_string();
        assert!(missing.contains("none.hdr"), "{missing}");
    }
}
