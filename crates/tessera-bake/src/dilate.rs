//! Edge padding: grows each UV island outward by N texels so that mip levels and bilinear
//! filtering near seams read baked values, never the background.

use glam::Vec4;

/// Grows the `filled` texels of a `width × height` image by `passes` texels. Each pass gives every
/// empty texel with a filled 8-neighbour the mean of those neighbours; `xyz` is renormalised
/// (a normal) and `w` is kept as the mean (occlusion). Rows are worked in parallel; each pass
/// reads only the previous pass's texels, so the result does not depend on the thread count.
pub fn dilate(values: &mut [Vec4], filled: &mut [bool], width: usize, height: usize, passes: u32) {
    use rayon::prelude::*;
    assert_eq!(values.len(), width * height);
    assert_eq!(filled.len(), width * height);
    for _ in 0..passes {
        let (v, f) = (&*values, &*filled);
        let next: Vec<(usize, Vec4)> = (0..height)
            .into_par_iter()
            .flat_map_iter(|y| (0..width).filter_map(move |x| grown(v, f, width, height, x, y)))
            .collect();
        if next.is_empty() {
            break;
        }
        for &(i, v) in &next {
            values[i] = v;
            filled[i] = true;
        }
    }
}

/// The value an empty texel `(x, y)` takes from its filled 8-neighbours, if it has any.
fn grown(values: &[Vec4], filled: &[bool], width: usize, height: usize, x: usize, y: usize) -> Option<(usize, Vec4)> {
    let i = y * width + x;
    if filled[i] {
        return None;
    }
    let (mut sum, mut n) = (Vec4::ZERO, 0u32);
    for ny in y.saturating_sub(1)..(y + 2).min(height) {
        for nx in x.saturating_sub(1)..(x + 2).min(width) {
            let j = ny * width + nx;
            if j != i && filled[j] {
                sum += values[j];
                n += 1;
            }
        }
    }
    (n > 0).then(|| {
        let mean = sum / n as f32;
        (i, mean.truncate().normalize_or(glam::Vec3::Z).extend(mean.w))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grows_by_exactly_the_passes() {
        let (w, h) = (9, 9);
        let mut v = vec![Vec4::ZERO; w * h];
        let mut f = vec![false; w * h];
        v[4 * w + 4] = Vec4::new(1.0, 0.0, 0.0, 0.5);
        f[4 * w + 4] = true;
        dilate(&mut v, &mut f, w, h, 2);
        assert_eq!(f.iter().filter(|&&b| b).count(), 25);
        assert!(!f[4 * w + 7]);
        assert_eq!(v[2 * w + 2], Vec4::new(1.0, 0.0, 0.0, 0.5));
    }
}
