//! Edge padding: grows each UV island outward by N texels so that mip levels and bilinear
//! filtering near seams read baked values, never the background.

use glam::Vec4;

/// Grows the `filled` texels of a `width × height` image by `passes` texels. Each pass gives every
/// empty texel with a filled 8-neighbour the mean of those neighbours; `xyz` is renormalised
/// (a normal) and `w` is kept as the mean (occlusion).
pub fn dilate(values: &mut [Vec4], filled: &mut [bool], width: usize, height: usize, passes: u32) {
    assert_eq!(values.len(), width * height);
    assert_eq!(filled.len(), width * height);
    let mut next: Vec<(usize, Vec4)> = Vec::new();
    for _ in 0..passes {
        next.clear();
        for y in 0..height {
            for x in 0..width {
                let i = y * width + x;
                if filled[i] {
                    continue;
                }
                let (mut sum, mut n) = (Vec4::ZERO, 0u32);
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                        if (dx, dy) == (0, 0) || nx < 0 || ny < 0 || nx >= width as i64 || ny >= height as i64 {
                            continue;
                        }
                        let j = ny as usize * width + nx as usize;
                        if filled[j] {
                            sum += values[j];
                            n += 1;
                        }
                    }
                }
                if n > 0 {
                    let mean = sum / n as f32;
                    let xyz = mean.truncate().normalize_or(glam::Vec3::Z);
                    next.push((i, xyz.extend(mean.w)));
                }
            }
        }
        if next.is_empty() {
            break;
        }
        for &(i, v) in &next {
            values[i] = v;
            filled[i] = true;
        }
    }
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
