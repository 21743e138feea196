//! Rasterises a mesh's UV layout: which triangle, at which barycentric point, covers each texel.

use glam::{Vec2, Vec3};
use tessera_mesh::Mesh;

/// One covered texel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Texel {
    pub triangle: u32,
    /// Weights of the triangle's corners at the texel centre.
    pub bary: Vec3,
}

/// The UV layout at `size × size`, row 0 at the top (v = 0), as glTF samples it.
#[derive(Debug, Clone)]
pub struct Coverage {
    pub size: u32,
    pub texels: Vec<Option<Texel>>,
    /// Texels that more than one triangle covers (mirrored or overlapping UVs).
    pub overlapping: usize,
    /// Triangles that straddle a UV tile edge (the part outside their tile is not baked).
    pub outside: usize,
    /// Triangles with no UV area.
    pub degenerate: usize,
}

impl Coverage {
    pub fn covered(&self) -> usize {
        self.texels.iter().filter(|t| t.is_some()).count()
    }
}

/// The edge function, computed from a canonical endpoint order so that the two triangles
/// sharing an edge get exactly opposite values (no texel on it is lost to rounding).
fn edge(a: Vec2, b: Vec2, p: Vec2) -> f32 {
    if (a.x, a.y) <= (b.x, b.y) {
        (b - a).perp_dot(p - a)
    } else {
        -(a - b).perp_dot(p - b)
    }
}

/// Whether an edge a→b of a counter-clockwise (in this orientation) triangle owns the pixels
/// exactly on it: the top-left rule, so texels on a shared edge belong to one triangle only.
fn top_left(a: Vec2, b: Vec2) -> bool {
    let d = b - a;
    (d.y == 0.0 && d.x < 0.0) || d.y > 0.0
}

/// The texels of `mesh.triangles()` in UV space, each triangle taken into the 0..1 tile its
/// centroid lies in (textures repeat). The first triangle (in index order) to cover a
/// texel keeps it; later ones are counted as overlapping.
pub fn rasterize(mesh: &Mesh, size: u32) -> Coverage {
    use rayon::prelude::*;
    let n = size as usize;
    let r = Rasterizer::new(mesh, size);
    let mut texels = vec![None; n * n];
    // Bands of rows in parallel, each exactly as a serial walk would fill it.
    let overlapping: usize = texels
        .par_chunks_mut(BAND * n)
        .enumerate()
        .map(|(band, rows)| r.band(rows, band * BAND))
        .sum();
    Coverage {
        size,
        texels,
        overlapping,
        outside: r.outside,
        degenerate: r.degenerate,
    }
}

/// Rows per band in [`rasterize`] (a band's coverage of a 2048² map fits in the L2 cache).
pub const BAND: usize = 16;

/// A mesh's UV layout ready to rasterise a band of rows at a time, so that a caller can use
/// each band's coverage while it is in cache instead of holding the whole map's.
pub struct Rasterizer {
    size: usize,
    setups: Vec<TriSetup>,
    /// Triangles that straddle a UV tile edge (see [`Coverage::outside`]).
    pub outside: usize,
    /// Triangles with no UV area.
    pub degenerate: usize,
}

impl Rasterizer {
    pub fn new(mesh: &Mesh, size: u32) -> Rasterizer {
        let (setups, outside, degenerate) = setup_triangles(mesh, size as f32);
        Rasterizer {
            size: size as usize,
            setups,
            outside,
            degenerate,
        }
    }

    /// Fills `rows` (whole rows from row `y_lo`, all `None`) with the texels triangles cover,
    /// walking the triangles in index order; returns how many texels a later triangle also
    /// covered.
    pub fn band(&self, rows: &mut [Option<Texel>], y_lo: usize) -> usize {
        let n = self.size;
        let y_hi = y_lo + rows.len() / n;
        self.setups.iter().map(|t| t.fill(rows, n, y_lo, y_hi)).sum()
    }
}

/// A triangle ready to rasterise: its texel-space corners (counter-clockwise), the corner
/// order they came from, its area, its texel bounds and which edges own their texels.
struct TriSetup {
    index: u32,
    uv: [Vec2; 3],
    order: [usize; 3],
    area: f32,
    x: (usize, usize),
    y: (usize, usize),
    owns: [bool; 3],
}

/// Every rasterisable triangle, and the counts of those outside their tile and degenerate.
fn setup_triangles(mesh: &Mesh, s: f32) -> (Vec<TriSetup>, usize, usize) {
    let (mut setups, mut outside, mut degenerate) = (Vec::new(), 0, 0);
    for (ti, t) in mesh.triangles().iter().enumerate() {
        // With repeating textures a triangle in another whole tile (DamagedHelmet's v is
        // 1..2) samples the same texels: move it into 0..1 by its centroid's tile.
        let tile = (t.iter().map(|&i| mesh.uvs[i as usize]).sum::<Vec2>() / 3.0).floor();
        let tile = if tile.is_finite() { tile } else { Vec2::ZERO };
        let mut uv = t.map(|i| (mesh.uvs[i as usize] - tile) * s);
        let mut order = [0usize, 1, 2];
        let area = edge(uv[0], uv[1], uv[2]);
        if !area.is_finite() || area.abs() < 1e-12 {
            degenerate += 1;
            continue;
        }
        if area < 0.0 {
            uv.swap(1, 2);
            order.swap(1, 2);
        }
        let lo = uv[0].min(uv[1]).min(uv[2]);
        let hi = uv[0].max(uv[1]).max(uv[2]);
        if lo.x < 0.0 || lo.y < 0.0 || hi.x > s || hi.y > s {
            outside += 1;
        }
        let x1 = ((hi.x - 0.5).floor().min(s - 1.0)).max(-1.0);
        let y1 = ((hi.y - 0.5).floor().min(s - 1.0)).max(-1.0);
        if x1 < 0.0 || y1 < 0.0 {
            continue;
        }
        setups.push(TriSetup {
            index: ti as u32,
            uv,
            order,
            area: area.abs(),
            x: ((lo.x - 0.5).ceil().max(0.0) as usize, x1 as usize),
            y: ((lo.y - 0.5).ceil().max(0.0) as usize, y1 as usize),
            owns: [top_left(uv[1], uv[2]), top_left(uv[2], uv[0]), top_left(uv[0], uv[1])],
        });
    }
    (setups, outside, degenerate)
}

impl TriSetup {
    /// The texel columns of row centre `py` worth testing: where the row's line crosses each
    /// edge, widened against rounding by a texel plus the crossing's own error bound (large for
    /// a nearly horizontal edge, where the span falls back to the triangle's bounds), within
    /// those bounds. The edge test decides each texel; `None` where the row misses the triangle.
    fn span(&self, py: f32) -> Option<(usize, usize)> {
        let (mut lo, mut hi) = (self.x.0 as f32, self.x.1 as f32);
        for k in 0..3 {
            let (a, b) = (self.uv[(k + 1) % 3], self.uv[(k + 2) % 3]);
            // Inside edge a→b (counter-clockwise): (b − a) ⊥· (p − a) ≥ 0, linear in p.x.
            let d = b - a;
            if d.y == 0.0 {
                if d.x * (py - a.y) < 0.0 {
                    return None;
                }
                continue;
            }
            let x = a.x + d.x * (py - a.y) / d.y - 0.5;
            // f32 rounding of both this crossing and the edge test, in texels: about
            // 2⁻²³ · magnitude · (1 + |dx / dy|), taken with a factor of 8 to spare.
            let magnitude = a.abs().max(b.abs()).max_element() + py.abs() + 1.0;
            let margin = 1.0 + (1.0 + d.x.abs() / d.y.abs()) * magnitude * 1e-6;
            if d.y > 0.0 {
                hi = hi.min(x + margin);
            } else {
                lo = lo.max(x - margin);
            }
        }
        if lo > hi || lo.is_nan() || hi.is_nan() {
            return None;
        }
        Some((
            lo.ceil().max(self.x.0 as f32) as usize,
            hi.floor().min(self.x.1 as f32) as usize,
        ))
    }

    /// Fills this triangle's texels in rows `y_lo..y_hi` (`rows` holds exactly those rows);
    /// returns how many were taken already.
    fn fill(&self, rows: &mut [Option<Texel>], n: usize, y_lo: usize, y_hi: usize) -> usize {
        let uv = self.uv;
        let mut overlapping = 0;
        for y in self.y.0.max(y_lo)..=self.y.1.min(y_hi.saturating_sub(1)) {
            if y < y_lo || y >= y_hi {
                continue;
            }
            let py = y as f32 + 0.5;
            let Some((x0, x1)) = self.span(py) else { continue };
            for x in x0..=x1 {
                let p = Vec2::new(x as f32 + 0.5, py);
                let w = [edge(uv[1], uv[2], p), edge(uv[2], uv[0], p), edge(uv[0], uv[1], p)];
                if !(0..3).all(|k| w[k] > 0.0 || (w[k] == 0.0 && self.owns[k])) {
                    continue;
                }
                let mut b = [0.0f32; 3];
                for k in 0..3 {
                    b[self.order[k]] = w[k] / self.area;
                }
                let slot = &mut rows[(y - y_lo) * n + x];
                if slot.is_some() {
                    overlapping += 1;
                } else {
                    *slot = Some(Texel {
                        triangle: self.index,
                        bary: Vec3::from_array(b),
                    });
                }
            }
        }
        overlapping
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tessera_mesh::generate;

    #[test]
    fn a_unit_quad_covers_every_texel_once() {
        let m = generate::grid(Vec2::ONE, [3, 5], Vec2::ONE);
        let c = rasterize(&m, 64);
        assert_eq!(c.covered(), 64 * 64);
        assert_eq!(c.overlapping, 0, "shared edges belong to one triangle");
        assert_eq!(c.outside, 0);
        // Barycentrics reproduce the texel's UV.
        let tris = m.triangles();
        for (i, t) in c.texels.iter().enumerate() {
            let t = t.unwrap();
            let uv: Vec2 = (0..3)
                .map(|k| m.uvs[tris[t.triangle as usize][k] as usize] * t.bary[k])
                .sum();
            let want = Vec2::new((i % 64) as f32 + 0.5, (i / 64) as f32 + 0.5) / 64.0;
            assert!((uv - want).length() < 1e-5, "{uv} vs {want}");
        }
    }

    /// Slivers, nearly horizontal edges and fans sharing a vertex: each row's span finds every
    /// texel the bounds-wide scan found (the span only skips texels the edge test refuses).
    #[test]
    fn spans_lose_no_texel_of_thin_or_flat_triangles() {
        let s = 97.0;
        let cases = [
            [
                Vec2::new(0.5, 10.0),
                Vec2::new(96.0, 10.0 + 1e-6),
                Vec2::new(40.0, 10.00001),
            ],
            [Vec2::new(0.0, 0.0), Vec2::new(97.0, 0.3), Vec2::new(0.0, 0.31)],
            [Vec2::new(3.3, 1.0), Vec2::new(3.31, 96.0), Vec2::new(3.35, 50.0)],
            [Vec2::new(10.5, 10.5), Vec2::new(80.5, 11.5), Vec2::new(45.5, 90.5)],
            [Vec2::new(48.5, 48.5), Vec2::new(96.9, 48.49), Vec2::new(48.5, 96.9)],
        ];
        for uv in cases {
            check_spans(uv, s);
        }
    }

    proptest::proptest! {
        #[test]
        fn spans_lose_no_texel_of_random_triangles(c in proptest::array::uniform6(-5.0f32..70.0)) {
            check_spans([Vec2::new(c[0], c[1]), Vec2::new(c[2], c[3]), Vec2::new(c[4], c[5])], 64.0);
        }
    }

    fn check_spans(uv: [Vec2; 3], s: f32) {
        let mut m = Mesh::default();
        for p in uv {
            m.positions.push(Vec3::new(p.x, p.y, 0.0));
            m.normals.push(Vec3::Z);
            m.uvs.push(p / s);
        }
        m.indices = vec![0, 1, 2];
        let (setups, _, _) = setup_triangles(&m, s);
        for t in &setups {
            for y in t.y.0..=t.y.1 {
                let py = y as f32 + 0.5;
                let span = t.span(py);
                for x in t.x.0..=t.x.1 {
                    let p = Vec2::new(x as f32 + 0.5, py);
                    let w = [
                        edge(t.uv[1], t.uv[2], p),
                        edge(t.uv[2], t.uv[0], p),
                        edge(t.uv[0], t.uv[1], p),
                    ];
                    if (0..3).all(|k| w[k] > 0.0 || (w[k] == 0.0 && t.owns[k])) {
                        assert!(
                            span.is_some_and(|(a, b)| (a..=b).contains(&x)),
                            "{uv:?}: texel {x},{y} outside {span:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn triangles_in_another_tile_wrap_into_the_square() {
        let mut m = generate::grid(Vec2::ONE, [2, 2], Vec2::ONE);
        m.uvs.iter_mut().for_each(|uv| uv.y += 1.0);
        let c = rasterize(&m, 32);
        assert_eq!((c.covered(), c.outside), (32 * 32, 0));
    }

    #[test]
    fn mirrored_halves_overlap_and_degenerate_triangles_are_counted() {
        let mut m = generate::grid(Vec2::new(2.0, 1.0), [2, 1], Vec2::ONE);
        for (p, uv) in m.positions.iter().zip(&mut m.uvs) {
            uv.x = p.x.abs(); // mirrored about x = 0
        }
        let c = rasterize(&m, 16);
        assert_eq!(c.covered(), 16 * 16);
        assert_eq!(c.overlapping, 16 * 16);
        let mut d = m.clone();
        d.uvs.iter_mut().for_each(|u| *u = Vec2::splat(0.5));
        assert_eq!(rasterize(&d, 16).degenerate, d.triangles().len());
    }
}
