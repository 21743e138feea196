//! Procedural textures Tessera generates for itself, deterministically, so the repository's
//! assets carry no licence questions: paving stones (the lecture's paved ground) and a brick
//! wall (the lecture's second example), and mountains for the 4 km terrain. Each is a tiling
//! 16-bit height map plus an sRGB albedo.
//! `tessera generate-assets` writes them to `assets/textures/`; a test regenerates them and
//! checks that the committed files match pixel for pixel.

use image::{ImageBuffer, Luma, Rgb, RgbImage};

/// A 32-bit integer hash (from the "lowbias32" family): deterministic on every platform.
fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

fn hash2(x: i32, y: i32, seed: u32) -> u32 {
    hash((x as u32).wrapping_mul(0x9e37_79b9) ^ hash((y as u32) ^ seed.wrapping_mul(0x85eb_ca6b)))
}

fn unit(h: u32) -> f32 {
    (h >> 8) as f32 / (1u32 << 24) as f32
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Tiling value noise with period `period` lattice cells, in [0, 1].
fn value_noise(x: f32, y: f32, period: i32, seed: u32) -> f32 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
    let at = |i: i32, j: i32| {
        unit(hash2(
            (x0 as i32 + i).rem_euclid(period),
            (y0 as i32 + j).rem_euclid(period),
            seed,
        ))
    };
    let top = at(0, 0) * (1.0 - sx) + at(1, 0) * sx;
    let bottom = at(0, 1) * (1.0 - sx) + at(1, 1) * sx;
    top * (1.0 - sy) + bottom * sy
}

/// Three octaves of tiling noise over a texture of `size` texels, base period `cells`.
fn fbm(px: f32, py: f32, size: f32, cells: i32, seed: u32) -> f32 {
    let mut sum = 0.0;
    let mut amp = 0.5;
    let mut norm = 0.0;
    for o in 0..3 {
        let p = cells << o;
        sum += amp * value_noise(px / size * p as f32, py / size * p as f32, p, seed + o as u32);
        norm += amp;
        amp *= 0.5;
    }
    sum / norm
}

/// A generated material: 16-bit height and sRGB albedo of the same size.
pub struct Generated {
    pub height: ImageBuffer<Luma<u16>, Vec<u16>>,
    pub albedo: RgbImage,
}

fn srgb8(linear: [f32; 3]) -> Rgb<u8> {
    Rgb(linear.map(|c| {
        let c = c.clamp(0.0, 1.0);
        let s = if c <= 0.003_130_8 {
            c * 12.92
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0 + 0.5) as u8
    }))
}

/// Cobbled paving: stones on a jittered, tiling Voronoi lattice, bevelled toward their exact
/// cell borders (distance to the nearest bisector), gently tilted, with mortar between.
pub fn paving(size: u32) -> Generated {
    let cells = 6i32;
    let cell = size as f32 / cells as f32;
    let seed = 0x5eed_0001;
    // Feature point of lattice cell (i, j), tiling with period `cells`.
    let point = |i: i32, j: i32| -> (f32, f32) {
        let h = hash2(i.rem_euclid(cells), j.rem_euclid(cells), seed);
        let jx = 0.15 + 0.7 * unit(h);
        let jy = 0.15 + 0.7 * unit(hash(h));
        ((i as f32 + jx) * cell, (j as f32 + jy) * cell)
    };
    let mut height = ImageBuffer::new(size, size);
    let mut albedo = RgbImage::new(size, size);
    let mut near: Vec<(f32, f32, (i32, i32))> = Vec::with_capacity(25);
    for y in 0..size {
        for x in 0..size {
            let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
            let (ci, cj) = ((px / cell).floor() as i32, (py / cell).floor() as i32);
            near.clear();
            for j in cj - 2..=cj + 2 {
                for i in ci - 2..=ci + 2 {
                    let (fx, fy) = point(i, j);
                    near.push((fx, fy, (i.rem_euclid(cells), j.rem_euclid(cells))));
                }
            }
            let d2 = |f: &(f32, f32, (i32, i32))| (f.0 - px).powi(2) + (f.1 - py).powi(2);
            let own = *near
                .iter()
                .min_by(|a, b| d2(a).total_cmp(&d2(b)))
                .expect("25 candidates");
            // Exact distance to the cell's border: the nearest perpendicular bisector.
            let mut edge = f32::MAX;
            for f in &near {
                let (dx, dy) = (f.0 - own.0, f.1 - own.1);
                let len = (dx * dx + dy * dy).sqrt();
                if len < 1e-3 {
                    continue;
                }
                let (mx, my) = ((f.0 + own.0) * 0.5, (f.1 + own.1) * 0.5);
                edge = edge.min(((mx - px) * dx + (my - py) * dy) / len);
            }
            let id = own.2;
            let stone = hash2(id.0, id.1, seed ^ 0xabcd);
            let top = 0.74 + 0.2 * unit(stone);
            let (tx, ty) = (unit(hash(stone ^ 1)) - 0.5, unit(hash(stone ^ 2)) - 0.5);
            let tilt = 0.12 * (tx * (px - own.0) + ty * (py - own.1)) / cell;
            let gap = 0.04 * cell;
            let bevel = 0.16 * cell;
            let profile = smoothstep(gap, gap + bevel, edge);
            let round = (edge - gap).clamp(0.0, bevel) / bevel;
            let shoulder = 1.0 - (1.0 - round).powi(2);
            let grain = fbm(px, py, size as f32, 24, seed + 7) - 0.5;
            let mortar = 0.08 + 0.06 * fbm(px, py, size as f32, 48, seed + 11);
            let stone_h = top * (0.85 + 0.15 * shoulder) + tilt + 0.05 * grain;
            let h = mortar + (stone_h - mortar) * profile;
            height.put_pixel(x, y, Luma([(h.clamp(0.0, 1.0) * 65535.0 + 0.5) as u16]));

            let tint = unit(hash(stone));
            let base = [0.36 + 0.16 * tint, 0.32 + 0.12 * tint, 0.27 + 0.08 * tint];
            let speck = 0.75 + 0.5 * fbm(px, py, size as f32, 64, seed + 13);
            let mortar_c = [0.12, 0.115, 0.11];
            let edge_dark = 0.8 + 0.2 * smoothstep(gap, gap + 2.0 * bevel, edge);
            let c: [f32; 3] = std::array::from_fn(|k| {
                let s = base[k] * speck * edge_dark;
                mortar_c[k] + (s - mortar_c[k]) * profile
            });
            albedo.put_pixel(x, y, srgb8(c));
        }
    }
    Generated { height, albedo }
}

/// A brick wall in running bond: 4 courses of 2 bricks per tile, bevelled, with recessed mortar.
pub fn bricks(size: u32) -> Generated {
    let seed = 0x5eed_0002;
    let courses = 4u32;
    let per_row = 2u32;
    let bh = size as f32 / courses as f32;
    let bw = size as f32 / per_row as f32;
    let mortar = 0.06 * bh;
    let bevel = 0.12 * bh;
    let mut height = ImageBuffer::new(size, size);
    let mut albedo = RgbImage::new(size, size);
    for y in 0..size {
        for x in 0..size {
            let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
            let row = (py / bh).floor() as u32;
            let shift = if row % 2 == 1 { bw * 0.5 } else { 0.0 };
            let sx = (px + shift).rem_euclid(size as f32);
            let col = (sx / bw).floor() as u32;
            let (lx, ly) = (sx - col as f32 * bw, py - row as f32 * bh);
            let edge = lx.min(bw - lx).min(ly).min(bh - ly);
            let id = hash2(col as i32, row as i32, seed);
            let profile = smoothstep(mortar * 0.5, mortar * 0.5 + bevel, edge);
            let grain = fbm(px, py, size as f32, 32, seed + 3) - 0.5;
            let top = 0.82 + 0.1 * unit(id);
            let h = 0.15
                + (top - 0.15) * profile
                + 0.04 * grain * profile
                + 0.02 * (fbm(px, py, size as f32, 64, seed + 5) - 0.5);
            height.put_pixel(x, y, Luma([(h.clamp(0.0, 1.0) * 65535.0 + 0.5) as u16]));
            let tint = unit(hash(id));
            let brick = [0.38 + 0.12 * tint, 0.12 + 0.05 * tint, 0.07 + 0.03 * tint];
            let speck = 0.8 + 0.4 * fbm(px, py, size as f32, 48, seed + 9);
            let mortar_c = [0.42, 0.40, 0.37];
            let c: [f32; 3] = std::array::from_fn(|k| mortar_c[k] + (brick[k] * speck - mortar_c[k]) * profile);
            albedo.put_pixel(x, y, srgb8(c));
        }
    }
    Generated { height, albedo }
}

/// Mountains for the 4 km terrain (`terrain_4km.toml`): a tiling ridged multifractal (nine
/// octaves of value noise folded into ridges, each octave weighted by the one above it, as in
/// Musgrave's ridged multifractal) over broad fBm valleys, normalised to the whole 16-bit
/// range. Albedo follows height and slope: grass in the valleys, rock on steep faces, snow on
/// the peaks.
pub fn mountains(size: u32) -> Generated {
    let seed = 0x5eed_0003;
    let s = size as f32;
    let field: Vec<f32> = (0..size * size)
        .map(|i| {
            let (px, py) = ((i % size) as f32 + 0.5, (i / size) as f32 + 0.5);
            let (mut sum, mut amp, mut weight) = (0.0f32, 0.5f32, 1.0f32);
            for o in 0..8 {
                let p = 4i32 << o;
                let n = value_noise(px / s * p as f32, py / s * p as f32, p, seed + o as u32);
                let ridge = 1.0 - (2.0 * n - 1.0).abs();
                let r = ridge * ridge * weight;
                sum += amp * r;
                weight = (2.0 * r).clamp(0.0, 1.0);
                amp *= 0.5;
            }
            0.35 * fbm(px, py, s, 2, seed + 11) + sum
        })
        .collect();
    let (lo, hi) = field
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    let h01 = |x: u32, y: u32| (field[(y % size * size + x % size) as usize] - lo) / (hi - lo);
    let mut height = ImageBuffer::new(size, size);
    let mut albedo = RgbImage::new(size, size);
    for y in 0..size {
        for x in 0..size {
            let h = h01(x, y);
            height.put_pixel(x, y, Luma([(h * 65535.0 + 0.5) as u16]));
            // Slope (rise over run) were the map 4,096 m across with 600 m of relief, as in
            // terrain_4km.toml: central differences across the wrap, like the map itself.
            let dx = h01(x + 1, y) - h01(x + size - 1, y);
            let dy = h01(x, y + 1) - h01(x, y + size - 1);
            let slope = (dx * dx + dy * dy).sqrt() * (600.0 / 4096.0) * s / 2.0;
            let speck = 0.85 + 0.3 * fbm(x as f32, y as f32, s, 64, seed + 13);
            let grass = [0.09, 0.16, 0.05];
            let scree = [0.30, 0.27, 0.22];
            let rock = [0.20, 0.18, 0.16];
            let snow = [0.80, 0.82, 0.86];
            let rocky = smoothstep(0.45, 0.8, slope + 0.5 * smoothstep(0.45, 0.75, h));
            let snowy = smoothstep(0.78, 0.86, h) * (1.0 - smoothstep(0.9, 1.3, slope));
            let c: [f32; 3] = std::array::from_fn(|k| {
                let bare = scree[k] + (rock[k] - scree[k]) * smoothstep(0.8, 1.2, slope);
                let ground = grass[k] + (bare - grass[k]) * rocky;
                (ground + (snow[k] - ground) * snowy) * speck
            });
            albedo.put_pixel(x, y, srgb8(c));
        }
    }
    Generated { height, albedo }
}

/// Triangles of [`bumpy_torus`], as close as a torus grid gets to the lecture's 6,895.
pub const BUMPY_TORUS_TRIANGLES: usize = 2 * 64 * 54;

/// The lecture's high-resolution mesh for the bake figure: a torus (major radius 1 m, tube
/// 0.42 m, 64 × 54 cells, 6,912 triangles) displaced 6 cm outward by the paving height map
/// (repeated 4 × 2 times), with smooth normals across the seams. UVs cover 0..1 once, so the
/// simplified mesh can be baked into them.
pub fn bumpy_torus() -> tessera_mesh::Mesh {
    bumpy_torus_cells(64, 54)
}

/// [`bumpy_torus`] with `segments × sides` cells (2 triangles each).
pub fn bumpy_torus_cells(segments: u32, sides: u32) -> tessera_mesh::Mesh {
    let g = paving(512);
    let (w, h) = g.height.dimensions();
    let at = |x: i64, y: i64| {
        g.height
            .get_pixel(x.rem_euclid(w as i64) as u32, y.rem_euclid(h as i64) as u32)
            .0[0] as f32
            / 65535.0
    };
    let sample = |uv: glam::Vec2| {
        // Bilinear with wrap, in the map's texel centres.
        let p = uv * glam::Vec2::new(4.0, 2.0) * glam::Vec2::new(w as f32, h as f32) - 0.5;
        let (i, j) = (p.x.floor() as i64, p.y.floor() as i64);
        let (fx, fy) = (p.x - p.x.floor(), p.y - p.y.floor());
        let top = at(i, j) * (1.0 - fx) + at(i + 1, j) * fx;
        let bottom = at(i, j + 1) * (1.0 - fx) + at(i + 1, j + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    };
    let mut m = tessera_mesh::generate::torus(1.0, 0.42, segments, sides);
    tessera_mesh::generate::displace_along_normals(&mut m, sample, 0.06, 0.0);
    m
}

/// Every generated asset: `(file stem, generator)` at the committed size.
pub fn all() -> Vec<(&'static str, Generated)> {
    vec![
        ("paving", paving(512)),
        ("bricks", bricks(512)),
        ("mountains", mountains(1024)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generation_is_deterministic_and_tiles() {
        let a = paving(64);
        let b = paving(64);
        assert_eq!(a.height, b.height);
        assert_eq!(a.albedo, b.albedo);
        // Heights use most of the range: stones high, mortar low.
        let (lo, hi) = a
            .height
            .pixels()
            .fold((u16::MAX, 0), |(lo, hi), p| (lo.min(p.0[0]), hi.max(p.0[0])));
        assert!(lo < 12000 && hi > 40000, "{lo}..{hi}");
        let br = bricks(64);
        assert_ne!(br.height, a.height);
        // Both tile: across the wrap (last column to first, last row to first) the heights step
        // no more than twice as much as between neighbours inside the image.
        for (name, g) in [
            ("paving", paving(128)),
            ("bricks", bricks(128)),
            ("mountains", mountains(128)),
        ] {
            let [(inside_x, wrap_x), (inside_y, wrap_y)] = seams(&g.height);
            assert!(
                wrap_x <= 2.0 * inside_x,
                "{name}: seam across x {wrap_x:.0} vs {inside_x:.0}"
            );
            assert!(
                wrap_y <= 2.0 * inside_y,
                "{name}: seam across y {wrap_y:.0} vs {inside_y:.0}"
            );
        }
        // The check's positive control: a ramp does not tile, and the check sees it.
        let ramp = image::ImageBuffer::from_fn(128, 128, |x, _| image::Luma([(x * 500) as u16]));
        let [(inside, wrap), _] = seams(&ramp);
        assert!(wrap > 2.0 * inside, "a ramp's seam: {wrap} vs {inside}");
    }

    /// Mean absolute height step `[(inside, across the wrap)]` along x and along y.
    fn seams(h: &image::ImageBuffer<image::Luma<u16>, Vec<u16>>) -> [(f64, f64); 2] {
        let (w, hh) = h.dimensions();
        let v = |x: u32, y: u32| h.get_pixel(x % w, y % hh).0[0] as f64;
        let mean = |f: &dyn Fn(u32) -> f64, n: u32| (0..n).map(f).sum::<f64>() / n as f64;
        [
            (
                mean(&|y| mean(&|x| (v(x, y) - v(x + 1, y)).abs(), w - 1), hh),
                mean(&|y| (v(w - 1, y) - v(0, y)).abs(), hh),
            ),
            (
                mean(&|x| mean(&|y| (v(x, y) - v(x, y + 1)).abs(), hh - 1), w),
                mean(&|x| (v(x, hh - 1) - v(x, 0)).abs(), w),
            ),
        ]
    }
}
