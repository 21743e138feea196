//! Irradiance as nine spherical-harmonic coefficients (Ramamoorthi and Hanrahan 2001, "An
//! Efficient Representation for Irradiance Environment Maps"): the radiance projected onto
//! bands 0–2, each band scaled by the clamped cosine's coefficient, and over π.

use glam::Vec3;

use crate::equirect::{uv_to_dir, Equirect};

/// The nine real SH basis functions at unit direction `n`.
fn basis(n: Vec3) -> [f32; 9] {
    let (x, y, z) = (n.x, n.y, n.z);
    [
        0.282_095,
        0.488_603 * y,
        0.488_603 * z,
        0.488_603 * x,
        1.092_548 * x * y,
        1.092_548 * y * z,
        0.315_392 * (3.0 * z * z - 1.0),
        1.092_548 * x * z,
        0.546_274 * (x * x - y * y),
    ]
}

/// `c` with `E(n)/π = Σ c_i Y_i(n)`.
pub fn irradiance_sh9(src: &Equirect) -> [Vec3; 9] {
    let mut l = [Vec3::ZERO; 9];
    for y in 0..src.height {
        let dw = src.texel_solid_angle(y);
        for x in 0..src.width {
            let d = uv_to_dir(
                (x as f32 + 0.5) / src.width as f32,
                (y as f32 + 0.5) / src.height as f32,
            );
            let c = src.texels[(y * src.width + x) as usize] * dw;
            for (li, b) in l.iter_mut().zip(basis(d)) {
                *li += c * b;
            }
        }
    }
    // Â_l / π for bands 0, 1, 2: 1, 2/3, 1/4.
    let band = [1.0, 2.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, 0.25, 0.25, 0.25, 0.25, 0.25];
    std::array::from_fn(|i| l[i] * band[i])
}

/// `E(n)/π` from the coefficients.
pub fn eval_sh9(c: &[Vec3; 9], n: Vec3) -> Vec3 {
    c.iter().zip(basis(n)).map(|(c, b)| *c * b).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A uniform environment's irradiance over π is its radiance, from every side; a bright
    /// upper hemisphere's, (1 + n_y)/2, is linear in n and so exact in nine coefficients; the
    /// procedural sky with its sun (radiance 60 in a 2° disk) against a quadrature of the
    /// cosine over every texel: within 2.5% of the result plus 0.01 (the sun rings).
    #[test]
    fn irradiance_matches_the_cosine_integral() {
        let u = irradiance_sh9(&Equirect::uniform(Vec3::splat(0.7), 64));
        for n in [Vec3::X, Vec3::Y, -Vec3::Y, Vec3::new(0.3, -0.4, 0.87).normalize()] {
            assert!((eval_sh9(&u, n) - Vec3::splat(0.7)).abs().max_element() < 2e-3, "{n}");
        }
        let mut split = Equirect::uniform(Vec3::ZERO, 256);
        for y in 0..split.height {
            for x in 0..split.width {
                let up = y < split.height / 2;
                split.texels[(y * split.width + x) as usize] = if up { Vec3::ONE } else { Vec3::ZERO };
            }
        }
        let c = irradiance_sh9(&split);
        let mut worst = 0.0f32;
        for deg in [0.0f32, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0] {
            let n = Vec3::new(deg.to_radians().sin(), deg.to_radians().cos(), 0.0);
            let exact = 0.5 + 0.5 * n.y; // E/π of a bright upper hemisphere
            worst = worst.max((eval_sh9(&c, n).x - exact).abs());
        }
        assert!(worst < 1e-3, "{worst}");
        let sky = Equirect::procedural(256);
        let c = irradiance_sh9(&sky);
        let mut worst = 0.0f32;
        for n in [
            Vec3::Y,
            -Vec3::Y,
            Vec3::X,
            Vec3::new(0.5, 0.35, -0.7).normalize(),
            Vec3::new(-0.3, 0.2, 0.9).normalize(),
        ] {
            let mut e = Vec3::ZERO;
            for y in 0..sky.height {
                let dw = sky.texel_solid_angle(y);
                for x in 0..sky.width {
                    let d = uv_to_dir(
                        (x as f32 + 0.5) / sky.width as f32,
                        (y as f32 + 0.5) / sky.height as f32,
                    );
                    e += sky.texels[(y * sky.width + x) as usize] * n.dot(d).max(0.0) * dw;
                }
            }
            let exact = e / std::f32::consts::PI;
            let got = eval_sh9(&c, n);
            let err = (got - exact).abs().max_element() / (exact.max_element() + 0.4);
            worst = worst.max(err);
            assert!(
                (got - exact).abs().max_element() <= 0.025 * exact.max_element() + 0.01,
                "{n}: {got} vs {exact}"
            );
        }
        println!("SH9 vs quadrature, procedural sky: worst {worst:.4}");
    }
}
