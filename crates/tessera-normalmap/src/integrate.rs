//! Normal map → height map: the slopes a tangent-space normal map encodes, integrated into the
//! height field whose slopes they are closest to, in the least-squares sense (a Poisson solve
//! in the Fourier domain, Frankot & Chellappa 1988, with the central difference's own transfer
//! function `i·sin ω`). A tileable map is solved as it is, so its heights tile. A clamped map is
//! first mirrored to twice its size each way (slopes negated in the mirrored halves), which makes
//! the periodic solve the one with zero slope across the border (the Neumann problem).
//!
//! Slopes follow the crate's definitions: `n = normalize(-s·∂h/∂x, -s·∂h/∂y, 1)` per texel with
//! `y` up, so `∂h/∂x = -n_x / (s·n_z)`. A texel whose normal lies flat or points down is read
//! with `n_z` raised to [`MIN_NZ`] (a slope of at most 20 per texel at strength 1). What no
//! slope can show is lost: the mean height (the output spans exactly `[0, 1]`, with its span in
//! texel-heights reported) and the checkerboard at the Nyquist frequency, which central
//! differences do not see.

use rayon::prelude::*;
use rustfft::num_complex::Complex;
use rustfft::FftPlanner;

use crate::error::{Error, Result};
use crate::height::HeightMap;
use crate::kernel::{Edge, MAX_STRENGTH};

/// The least `n_z` a slope is computed with.
pub const MIN_NZ: f32 = 0.05;

/// How a normal map is read back into heights.
#[derive(Debug, Clone, Copy)]
pub struct IntegrateOptions {
    /// The strength the map was made with (`tessera normalmap --strength`): slopes are divided
    /// by it, so the reported span is in the source's height units.
    pub strength: f32,
    /// Wrap: the map tiles and so will its heights; Clamp: it does not.
    pub edge: Edge,
    /// The map's green points down (DirectX).
    pub y_down: bool,
}

/// Heights integrated from a normal map.
#[derive(Debug, Clone)]
pub struct Integrated {
    /// The heights, scaled to span exactly `[0, 1]`.
    pub map: HeightMap,
    /// What `[0, 1]` spans, in the source's height units (`h` per texel at `strength`).
    pub span: f32,
}

/// The height field whose slopes best match `normals` (`width × height` unit normals, row 0 the
/// top of the image).
pub fn height_from_normals(
    width: u32,
    height: u32,
    normals: &[[f32; 3]],
    opts: &IntegrateOptions,
) -> Result<Integrated> {
    let (w, h) = (width as usize, height as usize);
    if w == 0 || h == 0 {
        return Err(Error::EmptyMap {
            what: "the normal map",
            width,
            height,
        });
    }
    if normals.len() != w * h {
        return Err(Error::SizeMismatch {
            width,
            height,
            got: normals.len(),
        });
    }
    if !opts.strength.is_finite() || opts.strength <= 0.0 || opts.strength > MAX_STRENGTH {
        return Err(Error::InvalidStrength(opts.strength));
    }
    let mirror = opts.edge == Edge::Clamp;
    let (ew, eh) = if mirror { (2 * w, 2 * h) } else { (w, h) };
    // Slopes along the columns (x) and the rows (down the image, so −∂h/∂y).
    let slope = |c: usize, r: usize| -> (f32, f32) {
        let (sc, c) = if c < w { (1.0, c) } else { (-1.0, 2 * w - 1 - c) };
        let (sr, r) = if r < h { (1.0, r) } else { (-1.0, 2 * h - 1 - r) };
        let n = normals[r * w + c];
        let nz = if n[2].is_finite() { n[2].max(MIN_NZ) } else { 1.0 };
        let finite = |v: f32| if v.is_finite() { v } else { 0.0 };
        let ny = if opts.y_down { -finite(n[1]) } else { finite(n[1]) };
        let k = 1.0 / (opts.strength * nz);
        (sc * -finite(n[0]) * k, sr * ny * k)
    };
    let mut gx: Vec<Complex<f32>> = Vec::with_capacity(ew * eh);
    let mut gy: Vec<Complex<f32>> = Vec::with_capacity(ew * eh);
    for r in 0..eh {
        for c in 0..ew {
            let (x, y) = slope(c, r);
            gx.push(Complex::new(x, 0.0));
            gy.push(Complex::new(y, 0.0));
        }
    }
    let mut planner = FftPlanner::new();
    fft2(&mut planner, &mut gx, ew, eh, false);
    fft2(&mut planner, &mut gy, ew, eh, false);
    solve(&mut gx, &gy, ew, eh);
    fft2(&mut planner, &mut gx, ew, eh, true);
    let field: Vec<f32> = (0..h)
        .flat_map(|r| (0..w).map(move |c| (r, c)))
        .map(|(r, c)| gx[r * ew + c].re / (ew * eh) as f32)
        .collect();
    let (lo, hi) = field
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let span = hi - lo;
    let scale = if span > 0.0 { 1.0 / span } else { 0.0 };
    let map = HeightMap::from_fn(width, height, |c, r| (field[(r * width + c) as usize] - lo) * scale);
    Ok(Integrated { map, span })
}

/// `gx ← (conj(Dx)·Gx + conj(Dy)·Gy) / (|Dx|² + |Dy|²)` with `D = i·sin ω`, 0 where both
/// derivatives are blind (the mean and the Nyquist checkerboard).
fn solve(gx: &mut [Complex<f32>], gy: &[Complex<f32>], w: usize, h: usize) {
    let sin = |k: usize, n: usize| (std::f64::consts::TAU * k as f64 / n as f64).sin() as f32;
    let sx: Vec<f32> = (0..w).map(|k| sin(k, w)).collect();
    let sy: Vec<f32> = (0..h).map(|k| sin(k, h)).collect();
    gx.par_chunks_mut(w)
        .zip(gy.par_chunks(w))
        .enumerate()
        .for_each(|(r, (row_x, row_y))| {
            for c in 0..w {
                let (dx, dy) = (sx[c], sy[r]);
                let den = dx * dx + dy * dy;
                row_x[c] = if den > 1e-8 {
                    // conj(i·d) = −i·d.
                    (row_x[c] * dx + row_y[c] * dy) * Complex::new(0.0, -1.0) / den
                } else {
                    Complex::new(0.0, 0.0)
                };
            }
        });
}

/// The 2D FFT of a row-major `w × h` buffer in place (unnormalised), rows then columns.
fn fft2(planner: &mut FftPlanner<f32>, buf: &mut [Complex<f32>], w: usize, h: usize, inverse: bool) {
    let plan = |p: &mut FftPlanner<f32>, n: usize| {
        if inverse {
            p.plan_fft_inverse(n)
        } else {
            p.plan_fft_forward(n)
        }
    };
    let rows = plan(planner, w);
    buf.par_chunks_mut(w * 16).for_each(|chunk| rows.process(chunk));
    let mut t = transpose(buf, w, h);
    let cols = plan(planner, h);
    t.par_chunks_mut(h * 16).for_each(|chunk| cols.process(chunk));
    buf.copy_from_slice(&transpose(&t, h, w));
}

/// The `h × w` transpose of a row-major `w × h` buffer.
fn transpose(buf: &[Complex<f32>], w: usize, h: usize) -> Vec<Complex<f32>> {
    let mut out = vec![Complex::new(0.0, 0.0); w * h];
    out.par_chunks_mut(h).enumerate().for_each(|(c, col)| {
        for (r, v) in col.iter_mut().enumerate() {
            *v = buf[r * w + c];
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analytic::Field;
    use crate::{normal_map_f32, Kernel, NormalOptions};

    /// Height → normal map (`kernel`, `edge`, strength 4) → height, both spans set to `[0, 1]`:
    /// the RMS difference, as a share of the range.
    fn round_trip(field: Field, size: u32, kernel: Kernel, edge: Edge) -> f64 {
        let src = field.sample(size, size);
        let opts = NormalOptions {
            kernel,
            strength: [4.0, 4.0],
            edge,
            y_down: false,
        };
        let normals = normal_map_f32(&src, &opts).unwrap();
        let back = height_from_normals(
            size,
            size,
            &normals,
            &IntegrateOptions {
                strength: 4.0,
                edge,
                y_down: false,
            },
        )
        .unwrap();
        let norm = |m: &HeightMap| {
            let v: Vec<f64> = (0..size * size).map(|i| m.get(i % size, i / size) as f64).collect();
            let (lo, hi) = v
                .iter()
                .fold((f64::MAX, f64::MIN), |(lo, hi), &x| (lo.min(x), hi.max(x)));
            v.into_iter().map(move |x| (x - lo) / (hi - lo)).collect::<Vec<f64>>()
        };
        let (a, b) = (norm(&src), norm(&back.map));
        (a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
    }

    #[test]
    fn a_tileable_field_comes_back_within_a_hundredth_of_a_percent() {
        // Four periods across 256 texels: the field tiles.
        let f = Field::SinCos {
            amp: 0.4,
            wavelength: 64.0,
        };
        for kernel in [Kernel::Central, Kernel::Sobel] {
            let e = round_trip(f, 256, kernel, Edge::Wrap);
            eprintln!("sin·cos, {kernel:?}, wrap: RMS {:.4}% of the range", 100.0 * e);
            // Measured: 0.0005% (central), 0.0008% (Sobel).
            assert!(e < 1e-4, "{kernel:?}: {e}");
        }
    }

    #[test]
    fn a_clamped_bump_comes_back_by_the_mirrored_solve() {
        // Off-centre, so the mirror images do not coincide with the bump itself.
        let f = Field::Gaussian {
            cx: 90.0,
            cy: 150.0,
            sigma: 24.0,
            amp: 0.5,
            base: 0.2,
        };
        let clamped = round_trip(f, 256, Kernel::Sobel, Edge::Clamp);
        let wrapped = round_trip(f, 256, Kernel::Sobel, Edge::Wrap);
        eprintln!(
            "gaussian, clamp: RMS {:.4}%, wrap {:.4}%",
            100.0 * clamped,
            100.0 * wrapped
        );
        // Measured: 0.0044% clamped (0.0039% wrapped, where the bump is far from the edges).
        assert!(clamped < 2e-4, "{clamped}");
    }

    #[test]
    fn a_plane_comes_back_when_clamped() {
        // A tileable map cannot hold a ramp; clamped, its slopes integrate to the tilted plane.
        let f = Field::Plane {
            a: 0.002,
            b: -0.001,
            c: 0.5,
        };
        assert!(round_trip(f, 64, Kernel::Central, Edge::Clamp) < 0.005);
    }

    /// `normals` of a tileable 64² sin·cos field at strength 2, integrated with `edge`.
    fn integrate_64(edit: impl Fn(&mut Vec<[f32; 3]>), edge: Edge) -> Integrated {
        let size = 64u32;
        let src = Field::SinCos {
            amp: 0.4,
            wavelength: 32.0,
        }
        .sample(size, size);
        let opts = NormalOptions {
            kernel: Kernel::Sobel,
            strength: [2.0, 2.0],
            edge: Edge::Wrap,
            y_down: false,
        };
        let mut normals = normal_map_f32(&src, &opts).unwrap();
        edit(&mut normals);
        let o = IntegrateOptions {
            strength: 2.0,
            edge,
            y_down: false,
        };
        height_from_normals(size, size, &normals, &o).unwrap()
    }

    #[test]
    fn wrapped_heights_tile() {
        let size = 64;
        let back = integrate_64(|_| {}, Edge::Wrap);
        let v = |c: u32, r: u32| back.map.get(c % size, r % size);
        // Across the wrap the heights step as they do one period inside (the field repeats
        // every 32 texels, so columns 63 → 0 and 31 → 32 have the same slope).
        for r in 0..size {
            let (seam, inside) = ((v(size - 1, r) - v(0, r)).abs(), (v(31, r) - v(32, r)).abs());
            assert!((seam - inside).abs() < 2e-3, "row {r}: seam {seam} vs inside {inside}");
        }
        // The positive control: a ramp's slopes, integrated without wrapping, do not tile.
        let ramp = integrate_64(|n| n.iter_mut().for_each(|t| *t = [-0.1, 0.0, 0.995]), Edge::Clamp);
        let seam = (ramp.map.get(size - 1, 10) - ramp.map.get(0, 10)).abs();
        assert!(seam > 0.9, "a clamped ramp spans the map: {seam}");
    }

    #[test]
    fn bad_texels_stay_finite() {
        for edge in [Edge::Wrap, Edge::Clamp] {
            let back = integrate_64(
                |n| {
                    // A normal lying flat, one pointing down, one not finite.
                    n[5] = [1.0, 0.0, 0.0];
                    n[6] = [0.0, 0.0, -1.0];
                    n[7] = [f32::NAN, 0.0, 1.0];
                    n[8] = [0.0, f32::INFINITY, f32::NEG_INFINITY];
                },
                edge,
            );
            assert!(
                (0..64 * 64).all(|i| back.map.get(i % 64, i / 64).is_finite()),
                "{edge:?}"
            );
            assert!(back.span.is_finite() && back.span > 0.0, "{edge:?}: {}", back.span);
        }
    }

    #[test]
    fn bad_arguments_are_errors() {
        let n = vec![[0.0, 0.0, 1.0]; 4];
        let o = IntegrateOptions {
            strength: 1.0,
            edge: Edge::Wrap,
            y_down: false,
        };
        assert!(height_from_normals(2, 2, &n[..3], &o).is_err());
        assert!(height_from_normals(0, 2, &n, &o).is_err());
        for s in [0.0, -1.0, f32::NAN] {
            assert!(height_from_normals(2, 2, &n, &IntegrateOptions { strength: s, ..o }).is_err());
        }
        // Flat normals: a flat map, span 0, all heights 0.
        let flat = height_from_normals(2, 2, &n, &o).unwrap();
        assert_eq!(flat.span, 0.0);
    }
}
