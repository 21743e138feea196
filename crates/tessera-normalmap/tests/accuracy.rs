//! Kernels against analytic height fields with known normals.

use tessera_normalmap::analytic::{angular_error, Field};
use tessera_normalmap::{normal_map_f32, Edge, HeightMap, Kernel, NormalOptions};

fn opts(kernel: Kernel, s: f32, edge: Edge) -> NormalOptions {
    NormalOptions {
        kernel,
        strength: [s, s],
        edge,
        y_down: false,
    }
}

#[test]
fn tilted_plane_is_exact_for_every_kernel() {
    // Integer 16-bit steps, so quantisation adds nothing: the plane is exactly representable.
    let (w, h) = (40u32, 30u32);
    let data: Vec<u16> = (0..h)
        .flat_map(|row| (0..w).map(move |col| (1000 + 37 * col + 23 * (h - 1 - row)) as u16))
        .collect();
    let map = HeightMap::from_u16(w, h, data).unwrap();
    let field = Field::Plane {
        a: 37.0 / 65535.0,
        b: 23.0 / 65535.0,
        c: 0.0,
    };
    for k in Kernel::ALL {
        for s in [1.0, 300.0, 3000.0] {
            let n = normal_map_f32(&map, &opts(k, s, Edge::Clamp)).unwrap();
            let (mean, max) = angular_error(&field, w, h, &n, s as f64, 2);
            assert!(max < 1e-3, "{k:?} s={s}: plane error mean {mean}° max {max}°");
        }
    }
}

/// Stated bounds on the max angular error for λ ≥ 16 texels at strength 8 and amplitude 0.25
/// (slopes up to 38°). Measured maxima at λ = 16: central 0.72°, scharr 1.52°, sobel 1.79°,
/// prewitt 2.15°, sobel5 3.88°; the smoothing kernels lose slope to their low-pass response.
fn bound_deg(k: Kernel) -> f64 {
    match k {
        Kernel::Central => 1.0,
        Kernel::Sobel | Kernel::Prewitt | Kernel::Scharr => 2.5,
        Kernel::Sobel5 => 4.5,
    }
}

#[test]
fn sinusoids_stay_within_bounds_for_long_wavelengths() {
    let size = 256;
    let s = 8.0;
    println!("kernel   λ   mean°   max°");
    for k in Kernel::ALL {
        let mut last_max = f64::INFINITY;
        for lambda in [4.0, 8.0, 16.0, 32.0, 64.0] {
            let field = Field::SinCos {
                amp: 0.25,
                wavelength: lambda,
            };
            let n = normal_map_f32(&field.sample(size, size), &opts(k, s, Edge::Wrap)).unwrap();
            let (mean, max) = angular_error(&field, size, size, &n, s as f64, 0);
            println!("{:<8} {lambda:>3} {mean:>7.3} {max:>7.3}", k.name());
            if lambda >= 16.0 {
                assert!(
                    max <= bound_deg(k),
                    "{k:?} λ={lambda}: max {max}° over {}°",
                    bound_deg(k)
                );
                // Longer wavelengths are resolved better.
                assert!(max <= last_max + 1e-9, "{k:?}: error grew with λ");
            }
            last_max = max;
        }
    }
}

#[test]
fn gaussian_bump_is_accurate() {
    let (w, h) = (128, 128);
    let field = Field::Gaussian {
        cx: 64.0,
        cy: 64.0,
        sigma: 12.0,
        amp: 0.5,
        base: 0.25,
    };
    for k in Kernel::ALL {
        let n = normal_map_f32(&field.sample(w, h), &opts(k, 20.0, Edge::Clamp)).unwrap();
        let (mean, max) = angular_error(&field, w, h, &n, 20.0, 2);
        println!("gaussian {:<8} mean {mean:.3}° max {max:.3}°", k.name());
        // Measured: 0.07° (central) to 0.23° (sobel5).
        assert!(max < 0.5, "{k:?}: {max}°");
    }
}

#[test]
fn y_down_flips_green_only() {
    let field = Field::Plane {
        a: 0.01,
        b: 0.02,
        c: 0.2,
    };
    let map = field.sample(16, 16);
    let up = normal_map_f32(&map, &opts(Kernel::Sobel, 1.0, Edge::Clamp)).unwrap();
    let mut o = opts(Kernel::Sobel, 1.0, Edge::Clamp);
    o.y_down = true;
    let down = normal_map_f32(&map, &o).unwrap();
    let i = 8 * 16 + 8;
    assert!(
        up[i][1] < 0.0,
        "a height rising toward the top tilts the normal down in y"
    );
    assert_eq!(up[i][0], down[i][0]);
    assert_eq!(up[i][1], -down[i][1]);
    assert_eq!(up[i][2], down[i][2]);
}
