//! The sweep's own meshes: subdivided cubes, a noisy icosphere split along its UV seam, and a
//! UV sphere with mirrored UVs.

use super::*;

/// A cube of edge 1.4 with `n` × `n` cells per face; every face its own UV island and every
/// edge hard (faces share no vertex).
pub(super) fn subdivided_cube(n: u32) -> Mesh {
    let mut m = Mesh::default();
    let faces = [
        (Vec3::X, -Vec3::Z),
        (-Vec3::X, Vec3::Z),
        (Vec3::Y, Vec3::X),
        (-Vec3::Y, Vec3::X),
        (Vec3::Z, Vec3::X),
        (-Vec3::Z, -Vec3::X),
    ];
    for (f, (nrm, t)) in faces.into_iter().enumerate() {
        let down = -nrm.cross(t);
        let mut g = generate::grid(Vec2::splat(1.4), [n, n], Vec2::ONE);
        let base = m.positions.len() as u32;
        for uv in &g.uvs {
            let q = 0.7 * nrm + (uv.x - 0.5) * 1.4 * t + (uv.y - 0.5) * 1.4 * down;
            m.positions.push(q);
            m.normals.push(nrm);
            // Islands in a 3 × 2 atlas.
            let cell = Vec2::new((f % 3) as f32, (f / 3) as f32);
            m.uvs.push((cell + Vec2::splat(0.05) + *uv * 0.9) / Vec2::new(3.0, 2.0));
        }
        m.indices.extend(g.indices.drain(..).map(|i| i + base));
    }
    m
}

/// An icosphere of `subdivisions`, radius 1, with low-frequency noise on the radius, its
/// triangles and vertices in a shuffled order, spherical UVs (a seam where they wrap).
pub(super) fn noisy_icosphere(subdivisions: u32, seed: u32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut pos: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut mid = std::collections::HashMap::new();
        let mut next = Vec::new();
        for [a, b, c] in tris {
            let mut m = |i: u32, j: u32| {
                *mid.entry((i.min(j), i.max(j))).or_insert_with(|| {
                    pos.push((pos[i as usize] + pos[j as usize]).normalize());
                    pos.len() as u32 - 1
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    let mut state = seed | 1;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        state
    };
    let noise = |p: Vec3| 1.0 + 0.08 * (3.0 * p.x).sin() * (2.0 * p.y + 1.0).cos() + 0.05 * (4.0 * p.z).sin();
    // Spherical UVs; vertices shared between triangles except where a triangle wraps round
    // the seam (those corners get their own vertex, u + 1).
    let uv = |p: Vec3| {
        Vec2::new(
            0.5 + p.z.atan2(p.x) / std::f32::consts::TAU,
            0.5 - p.y.asin() / std::f32::consts::PI,
        )
    };
    let mut m = Mesh::default();
    let mut vertex: std::collections::HashMap<(u32, u32), u32> = std::collections::HashMap::new();
    for tri in &tris {
        let mut uvs = tri.map(|i| uv(pos[i as usize]));
        let max_u = uvs.iter().map(|u| u.x).fold(0.0f32, f32::max);
        for u in &mut uvs {
            if max_u - u.x > 0.5 {
                u.x += 1.0;
            }
        }
        // Outward winding: counter-clockwise seen from outside.
        let [a, b, c] = tri.map(|i| pos[i as usize]);
        let order: [usize; 3] = if (b - a).cross(c - a).dot(a + b + c) > 0.0 {
            [0, 1, 2]
        } else {
            [0, 2, 1]
        };
        for k in order {
            let i = tri[k];
            let key = (i, uvs[k].x.to_bits());
            let v = *vertex.entry(key).or_insert_with(|| {
                let p = pos[i as usize];
                m.positions.push(p * noise(p));
                m.uvs.push(uvs[k]);
                m.normals.push(Vec3::ZERO);
                m.positions.len() as u32 - 1
            });
            m.indices.push(v);
        }
    }
    // Smooth normals (split only along the UV seam), then shuffle everything.
    generate::recompute_normals(&mut m);
    let mut order: Vec<usize> = (0..m.indices.len() / 3).collect();
    for i in (1..order.len()).rev() {
        order.swap(i, rand() as usize % (i + 1));
    }
    let mut perm: Vec<u32> = (0..m.positions.len() as u32).collect();
    for i in (1..perm.len()).rev() {
        perm.swap(i, rand() as usize % (i + 1));
    }
    let mut out = Mesh {
        positions: vec![Vec3::ZERO; m.positions.len()],
        normals: vec![Vec3::ZERO; m.positions.len()],
        uvs: vec![Vec2::ZERO; m.positions.len()],
        ..Default::default()
    };
    for (old, &new) in perm.iter().enumerate() {
        out.positions[new as usize] = m.positions[old];
        out.normals[new as usize] = m.normals[old];
        out.uvs[new as usize] = m.uvs[old];
    }
    for t in order {
        let r = rand() % 3;
        for k in 0..3 {
            out.indices
                .push(perm[m.indices[t * 3 + ((k + r as usize) % 3)] as usize]);
        }
    }
    out
}

/// A UV sphere whose right half mirrors the left's UVs: mirrored seams down two meridians.
pub(super) fn mirrored_sphere(segments: u32, rings: u32) -> Mesh {
    let mut m = generate::uv_sphere(1.0, segments, rings);
    for uv in m.uvs.iter_mut() {
        if uv.x > 0.5 {
            uv.x = 1.0 - uv.x;
        }
    }
    m.tangents.clear();
    m
}
