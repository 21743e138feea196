//! Low-discrepancy GGX importance sampling, and the GGX terms as Tessera's BRDF has them
//! (`shaders/brdf.glsl`: Trowbridge-Reitz D, height-correlated Smith V).

use glam::Vec3;
use std::f32::consts::PI;

/// The `i`-th of `n` Hammersley points in [0, 1)².
pub fn hammersley(i: u32, n: u32) -> (f32, f32) {
    (i as f32 / n as f32, i.reverse_bits() as f32 * 2.328_306_4e-10)
}

/// A half vector drawn with density `D(h) (n·h)` about `n` (`a` = roughness²).
pub fn importance_sample_ggx(xi: (f32, f32), a: f32, n: Vec3) -> Vec3 {
    let phi = 2.0 * PI * xi.0;
    let cos_t = ((1.0 - xi.1) / (1.0 + (a * a - 1.0) * xi.1)).max(0.0).sqrt();
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let h = Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t);
    let up = if n.z.abs() < 0.999 { Vec3::Z } else { Vec3::X };
    let tx = up.cross(n).normalize();
    let ty = n.cross(tx);
    (tx * h.x + ty * h.y + n * h.z).normalize()
}

/// GGX distribution, `a = roughness²`.
pub fn ggx_d(ndh: f32, a: f32) -> f32 {
    let a2 = a * a;
    let f = ndh * ndh * (a2 - 1.0) + 1.0;
    a2 / (PI * f * f)
}

/// Height-correlated Smith visibility `G / (4 n·l n·v)`.
pub fn smith_v(ndl: f32, ndv: f32, a: f32) -> f32 {
    let a2 = a * a;
    let gl = ndv * (ndl * ndl * (1.0 - a2) + a2).sqrt();
    let gv = ndl * (ndv * ndv * (1.0 - a2) + a2).sqrt();
    let s = gl + gv;
    if s > 0.0 {
        0.5 / s
    } else {
        0.0
    }
}
