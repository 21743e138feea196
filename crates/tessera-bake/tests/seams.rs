//! UV seams and mirrored UVs bake without a seam: across the seam, the decoded world normals
//! are as close as neighbours anywhere else.

use glam::{Mat3, Vec2};
use tessera_bake::{bake, raster, BakeDesc, HighMesh, Rays};
use tessera_mesh::{generate, tangents, Mesh};

/// The renderer's frame at texel `i` (per-vertex Gram–Schmidt frames, interpolated).
fn frame_at(low: &Mesh, cov: &raster::Coverage, i: usize) -> Option<Mat3> {
    let t = cov.texels[i]?;
    let tri = low.triangles()[t.triangle as usize];
    let mut m = Mat3::ZERO;
    for (k, &v) in tri.iter().enumerate() {
        let v = v as usize;
        let n = low.normals[v].normalize();
        let t4 = low.tangents[v];
        let tt = (t4.truncate() - n * n.dot(t4.truncate())).normalize();
        m += Mat3::from_cols(tt, n.cross(tt) * t4.w.signum(), n) * t.bary[k];
    }
    Some(m)
}

fn bumpy_sphere() -> HighMesh {
    let mut m = generate::uv_sphere(1.0, 192, 96);
    let tau = std::f32::consts::TAU;
    let h = |uv: Vec2| 0.5 + 0.5 * (6.0 * tau * uv.x).sin() * (3.0 * std::f32::consts::PI * uv.y).sin();
    generate::displace_along_normals(&mut m, h, 0.05, 0.5);
    HighMesh::new(m, Vec::new()).unwrap()
}

#[test]
fn the_u_seam_of_a_sphere_does_not_show() {
    let high = bumpy_sphere();
    let mut low = generate::uv_sphere(1.0, 24, 12);
    low.tangents.clear();
    let size = 256usize;
    let desc = BakeDesc {
        size: size as u32,
        rays: Some(Rays::Distances {
            front: 0.15,
            back: 0.15,
        }),
        ..Default::default()
    };
    let baked = bake(&high, &low, &desc, &|_| {}).unwrap();
    assert_eq!(baked.report.missed, 0);
    tangents::generate(&mut low, tangents::Method::Mikktspace);
    let cov = raster::rasterize(&low, size as u32);
    let world = |x: usize, y: usize| {
        let i = y * size + x;
        (frame_at(&low, &cov, i).unwrap() * baked.normals[i]).normalize()
    };
    let (mut across, mut inside) = (0.0f32, 0.0f32);
    // Rows away from the poles; column 0 (u = 0.5/256) and column 255 are neighbours across u = 0 ≡ 1.
    let rows = size / 8..size * 7 / 8;
    for y in rows.clone() {
        across += world(0, y).angle_between(world(size - 1, y)).to_degrees();
        inside += world(size / 2, y).angle_between(world(size / 2 + 1, y)).to_degrees();
    }
    let n = rows.len() as f32;
    let (across, inside) = (across / n, inside / n);
    println!("sphere seam: across {across:.3}°, between inner neighbours {inside:.3}°");
    assert!(
        across < 1.5 * inside + 0.2,
        "across the seam {across:.3}° vs inside {inside:.3}°"
    );
}

#[test]
fn mirrored_halves_bake_the_same_texels_for_a_symmetric_surface() {
    // High: bumps symmetric about x = 0. Low: a 2 m × 1 m strip whose two halves share one UV
    // island, mirrored (u = 0.1 + 0.8·|x|), so MikkTSpace flips w on the left.
    let mut high = generate::grid(Vec2::new(2.0, 1.0), [128, 64], Vec2::ONE);
    for p in &mut high.positions {
        p.y = 0.04 * (p.x * 7.0).cos() * (p.z * 9.0).sin();
    }
    generate::recompute_normals(&mut high);
    high.tangents.clear();
    let high = HighMesh::new(high, Vec::new()).unwrap();
    let strip = |xs: [f32; 2]| {
        let mut m = generate::grid(Vec2::new(1.0, 1.0), [8, 8], Vec2::ONE);
        for (p, uv) in m.positions.iter_mut().zip(&mut m.uvs) {
            p.x = xs[0] + (p.x + 0.5) * (xs[1] - xs[0]);
            uv.x = 0.1 + 0.8 * p.x.abs();
        }
        m.tangents.clear();
        m
    };
    let desc = BakeDesc {
        size: 128,
        rays: Some(Rays::Distances { front: 0.1, back: 0.1 }),
        padding: 4,
        ..Default::default()
    };
    let right = bake(&high, &strip([0.0, 1.0]), &desc, &|_| {}).unwrap();
    let left = bake(&high, &strip([-1.0, 0.0]), &desc, &|_| {}).unwrap();
    assert_eq!(right.report.missed + left.report.missed, 0);
    let mut worst = 0.0f32;
    for i in 0..right.normals.len() {
        if right.covered[i] && left.covered[i] {
            worst = worst.max(right.normals[i].angle_between(left.normals[i]).to_degrees());
        }
    }
    println!("mirrored halves: largest texel difference {worst:.3}°");
    // Measured 0.50°: the high grid's diagonals all lean one way, so its mirror image is
    // triangulated differently and its interpolated normals differ by that much.
    assert!(worst < 1.0, "{worst:.3}°");
    // Padding filled the gaps beside the island (u < 0.1 and u > 0.9) from its edge.
    let row = 64 * 128;
    assert!(!right.covered[row + 2] && right.normals[row + 9].angle_between(right.normals[row + 12]) < 0.2);
}
