//! Height fields with known normals, for measuring kernels. Coordinates follow the crate's
//! definitions: `x = col`, `y` up (`y = height − 1 − row`), derivatives per texel.

use crate::height::HeightMap;

/// An analytic height field `h(x, y)` with its gradient.
#[derive(Debug, Clone, Copy)]
pub enum Field {
    /// `h = c + a·x + b·y`.
    Plane { a: f64, b: f64, c: f64 },
    /// `h = base + amp·exp(−r²/(2σ²))` around `(cx, cy)`.
    Gaussian {
        cx: f64,
        cy: f64,
        sigma: f64,
        amp: f64,
        base: f64,
    },
    /// `h = 0.5 + amp·sin(2πx/λ)·cos(2πy/λ)`.
    SinCos { amp: f64, wavelength: f64 },
}

impl Field {
    pub fn height(&self, x: f64, y: f64) -> f64 {
        match *self {
            Field::Plane { a, b, c } => c + a * x + b * y,
            Field::Gaussian {
                cx,
                cy,
                sigma,
                amp,
                base,
            } => {
                let r2 = (x - cx).powi(2) + (y - cy).powi(2);
                base + amp * (-r2 / (2.0 * sigma * sigma)).exp()
            }
            Field::SinCos { amp, wavelength } => {
                let k = std::f64::consts::TAU / wavelength;
                0.5 + amp * (k * x).sin() * (k * y).cos()
            }
        }
    }

    /// `(∂h/∂x, ∂h/∂y)`.
    pub fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        match *self {
            Field::Plane { a, b, .. } => (a, b),
            Field::Gaussian { cx, cy, sigma, amp, .. } => {
                let r2 = (x - cx).powi(2) + (y - cy).powi(2);
                let g = amp * (-r2 / (2.0 * sigma * sigma)).exp();
                (-g * (x - cx) / (sigma * sigma), -g * (y - cy) / (sigma * sigma))
            }
            Field::SinCos { amp, wavelength } => {
                let k = std::f64::consts::TAU / wavelength;
                (
                    amp * k * (k * x).cos() * (k * y).cos(),
                    -amp * k * (k * x).sin() * (k * y).sin(),
                )
            }
        }
    }

    /// The exact unit normal at strength `s`.
    pub fn normal(&self, x: f64, y: f64, s: f64) -> [f64; 3] {
        let (gx, gy) = self.gradient(x, y);
        let v = [-s * gx, -s * gy, 1.0];
        let l = (v[0] * v[0] + v[1] * v[1] + 1.0).sqrt();
        v.map(|c| c / l)
    }

    /// The field sampled at texel centres into a 16-bit map.
    pub fn sample(&self, width: u32, height: u32) -> HeightMap {
        HeightMap::from_fn(width, height, |col, row| {
            self.height(col as f64, (height - 1 - row) as f64) as f32
        })
    }
}

/// Angle in degrees between a computed normal and the exact one.
pub fn angle_deg(n: [f32; 3], exact: [f64; 3]) -> f64 {
    let l = (n.iter().map(|&c| (c as f64).powi(2)).sum::<f64>()).sqrt();
    let d = n.iter().zip(exact).map(|(&a, b)| a as f64 * b).sum::<f64>() / l;
    d.clamp(-1.0, 1.0).acos().to_degrees()
}

/// Mean and max angular error (degrees) of `normals` against `field` at strength `s`, over
/// texels at least `margin` away from every border.
pub fn angular_error(field: &Field, width: u32, height: u32, normals: &[[f32; 3]], s: f64, margin: u32) -> (f64, f64) {
    let (mut sum, mut max, mut n) = (0.0, 0.0f64, 0usize);
    for row in margin..height.saturating_sub(margin) {
        for col in margin..width.saturating_sub(margin) {
            let e = angle_deg(
                normals[(row * width + col) as usize],
                field.normal(col as f64, (height - 1 - row) as f64, s),
            );
            sum += e;
            max = max.max(e);
            n += 1;
        }
    }
    (sum / n.max(1) as f64, max)
}
