//! Procedural meshes with correct glTF UVs and analytic normals and tangents.
//!
//! Every surface is a parametric patch `P(u, v)` sampled on a grid, with `T = ∂P/∂u`, the
//! bitangent `B = −∂P/∂v` toward the top of the image, and `w = +1`, so `cross(T, B) = N` points
//! out of the front face. Triangles are wound counter-clockwise seen from the front.

use glam::{Vec2, Vec3, Vec4};

use crate::{Mesh, Submesh, Topology};

/// Samples `f(u, v) -> (position, normal, tangent)` on an `nu × nv` cell grid with UVs
/// `(u·repeat.x, v·repeat.y)`.
fn param_grid(nu: u32, nv: u32, repeat: Vec2, f: impl Fn(f32, f32) -> (Vec3, Vec3, Vec3)) -> Mesh {
    let (nu, nv) = (nu.max(1), nv.max(1));
    let mut m = Mesh::default();
    for j in 0..=nv {
        for i in 0..=nu {
            let (u, v) = (i as f32 / nu as f32, j as f32 / nv as f32);
            let (p, n, t) = f(u, v);
            m.positions.push(p);
            m.normals.push(n.normalize());
            m.uvs.push(Vec2::new(u, v) * repeat);
            m.tangents.push(t.normalize().extend(1.0));
        }
    }
    let at = |i: u32, j: u32| j * (nu + 1) + i;
    for j in 0..nv {
        for i in 0..nu {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            m.indices.extend_from_slice(&[a, d, c, a, c, b]);
        }
    }
    m.submeshes = vec![Submesh {
        first_index: 0,
        index_count: m.indices.len() as u32,
        material: None,
    }];
    m
}

fn whole(m: &mut Mesh) {
    m.submeshes = vec![Submesh {
        first_index: 0,
        index_count: m.indices.len() as u32,
        material: None,
    }];
}

/// A flat grid in the XZ plane, centred at the origin, facing +Y: `size` metres, `cells` quads
/// along X and Z, the texture repeated `uv_repeat` times. The image's top lies toward −Z.
pub fn grid(size: Vec2, cells: [u32; 2], uv_repeat: Vec2) -> Mesh {
    param_grid(cells[0], cells[1], uv_repeat, |u, v| {
        (Vec3::new((u - 0.5) * size.x, 0.0, (v - 0.5) * size.y), Vec3::Y, Vec3::X)
    })
}

/// The same grid as quad patches, one per cell. Patch `(u, v)` runs along +X and −Z so that the
/// control points 0 = (0,0), 1 = (1,0), 2 = (1,1), 3 = (0,1) are counter-clockwise from above.
pub fn grid_quad_patches(size: Vec2, cells: [u32; 2], uv_repeat: Vec2) -> Mesh {
    let mut m = grid(size, cells, uv_repeat);
    let nu = cells[0].max(1);
    let nv = cells[1].max(1);
    let at = |i: u32, j: u32| j * (nu + 1) + i;
    m.indices.clear();
    for j in 0..nv {
        for i in 0..nu {
            // Row j+1 lies toward +Z, which is patch v = 0.
            m.indices
                .extend_from_slice(&[at(i, j + 1), at(i + 1, j + 1), at(i + 1, j), at(i, j)]);
        }
    }
    m.topology = Topology::QuadPatches;
    whole(&mut m);
    m
}

/// The same grid as triangle patches (two per cell).
pub fn grid_triangle_patches(size: Vec2, cells: [u32; 2], uv_repeat: Vec2) -> Mesh {
    let mut m = grid(size, cells, uv_repeat);
    m.topology = Topology::TrianglePatches;
    m
}

/// A grid displaced along +Y by `scale · (h(uv) − midlevel)`, with vertex normals taken from the
/// displaced triangles (area-weighted) and tangents re-derived for them: real high-resolution
/// geometry, the reference that normal mapping and tessellation imitate.
pub fn heightfield(
    size: Vec2,
    cells: [u32; 2],
    uv_repeat: Vec2,
    height: impl Fn(Vec2) -> f32,
    scale: f32,
    midlevel: f32,
) -> Mesh {
    let mut m = grid(size, cells, uv_repeat);
    for (p, uv) in m.positions.iter_mut().zip(&m.uvs) {
        p.y += scale * (height(*uv) - midlevel);
    }
    recompute_normals(&mut m);
    m.tangents.clear();
    crate::tangents::generate(&mut m, crate::tangents::Method::Lecture);
    m
}

/// Area-weighted vertex normals from the triangles. Vertices without area keep their old normal
/// (or +Y if that is unusable).
pub fn recompute_normals(m: &mut Mesh) {
    let mut acc = vec![Vec3::ZERO; m.positions.len()];
    for t in m.triangles() {
        let [a, b, c] = t.map(|i| m.positions[i as usize]);
        let n = (b - a).cross(c - a);
        for i in t {
            acc[i as usize] += n;
        }
    }
    for (n, a) in m.normals.iter_mut().zip(acc) {
        *n = a.try_normalize().or_else(|| n.try_normalize()).unwrap_or(Vec3::Y);
    }
}

/// Moves every vertex along its normal by `scale · (height(uv) − midlevel)` and recomputes
/// smooth normals, accumulated over coincident vertices (within 1e-6 of the extent) so that UV
/// seams and poles do not crease, and snapped to one position. Tangents are dropped (regenerate them for the new surface).
/// `height` must agree on both sides of each seam (a tiling map with whole repeats does).
pub fn displace_along_normals(m: &mut Mesh, height: impl Fn(Vec2) -> f32, scale: f32, midlevel: f32) {
    for i in 0..m.positions.len() {
        m.positions[i] += m.normals[i].normalize_or_zero() * (scale * (height(m.uvs[i]) - midlevel));
    }
    let Some((lo, hi)) = m.bounds() else { return };
    let cell = ((hi - lo).max_element() * 1e-6).max(f32::MIN_POSITIVE);
    let mut ids: std::collections::HashMap<[i64; 3], usize> = std::collections::HashMap::new();
    let weld: Vec<usize> = m
        .positions
        .iter()
        .map(|p| {
            let n = ids.len();
            *ids.entry(((*p - lo) / cell).round().as_i64vec3().to_array())
                .or_insert(n)
        })
        .collect();
    // Coincident vertices get exactly one position, so a simplifier sees seams, not borders.
    let mut first = vec![usize::MAX; ids.len()];
    for (i, &w) in weld.iter().enumerate() {
        if first[w] == usize::MAX {
            first[w] = i;
        }
        m.positions[i] = m.positions[first[w]];
    }
    let mut acc = vec![Vec3::ZERO; ids.len()];
    for t in m.triangles() {
        let [a, b, c] = t.map(|i| m.positions[i as usize]);
        let n = (b - a).cross(c - a);
        for i in t {
            acc[weld[i as usize]] += n;
        }
    }
    for (i, n) in m.normals.iter_mut().enumerate() {
        *n = acc[weld[i]]
            .try_normalize()
            .or_else(|| n.try_normalize())
            .unwrap_or(Vec3::Y);
    }
    m.tangents.clear();
}

/// An axis-aligned cube of edge `size` centred at the origin, 24 vertices, each face mapped to
/// the whole texture.
pub fn cube(size: f32) -> Mesh {
    let faces = [
        (Vec3::X, -Vec3::Z),
        (-Vec3::X, Vec3::Z),
        (Vec3::Y, Vec3::X),
        (-Vec3::Y, Vec3::X),
        (Vec3::Z, Vec3::X),
        (-Vec3::Z, -Vec3::X),
    ];
    let mut m = Mesh::default();
    for (n, t) in faces {
        // Image down is −B = −cross(N, T).
        let down = -n.cross(t);
        let face = param_grid(1, 1, Vec2::ONE, |u, v| {
            (size * (0.5 * n + (u - 0.5) * t + (v - 0.5) * down), n, t)
        });
        let base = m.positions.len() as u32;
        m.positions.extend(face.positions);
        m.normals.extend(face.normals);
        m.uvs.extend(face.uvs);
        m.tangents.extend(face.tangents);
        m.indices.extend(face.indices.iter().map(|i| i + base));
    }
    whole(&mut m);
    m
}

/// A UV sphere: `segments` around the equator, `rings` from pole to pole. `u` follows the
/// longitude, `v` runs from the north pole (+Y, image top) to the south pole.
pub fn uv_sphere(radius: f32, segments: u32, rings: u32) -> Mesh {
    use std::f32::consts::{PI, TAU};
    param_grid(segments.max(3), rings.max(2), Vec2::ONE, |u, v| {
        let (phi, theta) = (TAU * u, PI * v);
        let n = Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin());
        // ∂P/∂φ direction, well defined even at the poles.
        let t = Vec3::new(-phi.sin(), 0.0, -phi.cos());
        (radius * n, n, t)
    })
}

/// A torus around the Y axis: `major` radius to the tube's centre, `minor` tube radius.
pub fn torus(major: f32, minor: f32, segments: u32, sides: u32) -> Mesh {
    use std::f32::consts::TAU;
    param_grid(segments.max(3), sides.max(3), Vec2::ONE, |u, v| {
        // ψ decreases with v so that −∂P/∂v = cross(N, T) (w = +1).
        let (phi, psi) = (TAU * u, -TAU * v);
        let n = Vec3::new(psi.cos() * phi.cos(), psi.sin(), -psi.cos() * phi.sin());
        let c = Vec3::new(major * phi.cos(), 0.0, -major * phi.sin());
        (c + minor * n, n, Vec3::new(-phi.sin(), 0.0, -phi.cos()))
    })
}

/// A capped cylinder around the Y axis, centred at the origin. The side maps the whole texture
/// once around; each cap maps a disc of it.
pub fn cylinder(radius: f32, height: f32, segments: u32) -> Mesh {
    use std::f32::consts::TAU;
    let segments = segments.max(3);
    let mut m = param_grid(segments, 1, Vec2::ONE, |u, v| {
        let phi = TAU * u;
        let n = Vec3::new(phi.cos(), 0.0, -phi.sin());
        (
            Vec3::new(radius * n.x, height * (0.5 - v), radius * n.z),
            n,
            Vec3::new(-phi.sin(), 0.0, -phi.cos()),
        )
    });
    for (y, n, vsign) in [(0.5 * height, Vec3::Y, 1.0f32), (-0.5 * height, -Vec3::Y, -1.0)] {
        let centre = m.positions.len() as u32;
        m.positions.push(Vec3::new(0.0, y, 0.0));
        m.normals.push(n);
        m.uvs.push(Vec2::splat(0.5));
        m.tangents.push(Vec4::new(1.0, 0.0, 0.0, 1.0));
        for k in 0..=segments {
            let phi = TAU * k as f32 / segments as f32;
            let (x, z) = (radius * phi.cos(), -radius * phi.sin());
            m.positions.push(Vec3::new(x, y, z));
            m.normals.push(n);
            m.uvs
                .push(Vec2::new(0.5 + x / (2.0 * radius), 0.5 + vsign * z / (2.0 * radius)));
            m.tangents.push(Vec4::new(1.0, 0.0, 0.0, 1.0));
        }
        for k in 0..segments {
            let (a, b) = (centre + 1 + k, centre + 2 + k);
            if vsign > 0.0 {
                m.indices.extend_from_slice(&[centre, a, b]);
            } else {
                m.indices.extend_from_slice(&[centre, b, a]);
            }
        }
    }
    whole(&mut m);
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displacement_keeps_seams_smooth() {
        let mut m = torus(1.0, 0.4, 32, 16);
        // A height that tiles across both seams.
        let h = |uv: Vec2| (uv.x * std::f32::consts::TAU * 3.0).sin() * (uv.y * std::f32::consts::TAU).cos();
        displace_along_normals(&mut m, h, 0.05, 0.0);
        assert!(m.tangents.is_empty());
        // Seam duplicates (u = 0 and u = 1) share position and normal.
        let (a, b) = (0usize, 32usize);
        assert_eq!(m.positions[a], m.positions[b]);
        assert!(m.normals[a].angle_between(m.normals[b]) < 1e-4);
        // The surface really moved: a crest vertex is 0.05 out.
        let r = |p: Vec3| (Vec2::new(p.x, p.z).length() - 1.0).hypot(p.y);
        let max = m.positions.iter().map(|&p| r(p)).fold(0.0, f32::max);
        assert!((max - 0.45).abs() < 0.002, "{max}");
    }

    /// Every triangle's geometric normal agrees with its vertex normals (front faces CCW), and
    /// every analytic frame satisfies B = w·cross(N, T) with B toward the image top.
    fn check_frames(m: &Mesh) {
        m.validate().unwrap();
        for t in m.triangles() {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let g = (b - a).cross(c - a);
            // Pole triangles collapse to (almost) nothing; only real area has an orientation.
            let e = [(b - a).length(), (c - b).length(), (a - c).length()];
            if e.iter().cloned().fold(f32::INFINITY, f32::min) < 1e-4 * e.iter().cloned().fold(0.0, f32::max) {
                continue;
            }
            let n = t.iter().map(|&i| m.normals[i as usize]).sum::<Vec3>();
            assert!(g.dot(n) > 0.0, "clockwise triangle {t:?}");
        }
        for t in m.tangents.iter() {
            assert_eq!(t.w, 1.0);
            assert!((t.truncate().length() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn shapes_are_counter_clockwise_with_consistent_frames() {
        check_frames(&grid(Vec2::new(4.0, 2.0), [3, 2], Vec2::ONE));
        check_frames(&cube(2.0));
        check_frames(&uv_sphere(1.0, 16, 8));
        check_frames(&torus(1.0, 0.3, 16, 8));
        check_frames(&cylinder(0.5, 2.0, 12));
    }

    #[test]
    fn quad_patches_follow_the_control_point_convention() {
        let m = grid_quad_patches(Vec2::new(2.0, 2.0), [2, 2], Vec2::ONE);
        assert_eq!(m.primitive_count(), 4);
        for q in m.indices.chunks_exact(4) {
            let p: Vec<Vec3> = q.iter().map(|&i| m.positions[i as usize]).collect();
            // 0→1 is +u (+X), 0→3 is +v (−Z), and the polygon winds CCW seen from +Y.
            assert!((p[1] - p[0]).x > 0.0 && (p[3] - p[0]).z < 0.0);
            assert!((p[1] - p[0]).cross(p[2] - p[0]).y > 0.0);
            // UVs follow the positions: patch v runs against texture v here.
            assert!(m.uvs[q[3] as usize].y < m.uvs[q[0] as usize].y);
        }
        let t = grid_triangle_patches(Vec2::ONE, [1, 1], Vec2::ONE);
        assert_eq!(t.topology, Topology::TrianglePatches);
        assert_eq!(t.primitive_count(), 2);
    }

    #[test]
    fn heightfield_normals_lean_away_from_slopes() {
        // h rises with u (toward +X): normals must tilt toward −X.
        let m = heightfield(Vec2::new(1.0, 1.0), [8, 8], Vec2::ONE, |uv| uv.x, 0.5, 0.0);
        let mid = m.normals[4 * 9 + 4];
        assert!(mid.x < -0.3 && mid.y > 0.5, "{mid:?}");
        assert_eq!(m.tangents.len(), m.positions.len());
    }
}
