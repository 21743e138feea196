//! Bakes of surfaces with known normals, decoded and compared in the low mesh's frame.

use std::sync::Arc;

use glam::{Mat3, Vec2, Vec3};
use tessera_bake::{bake, encode_normals, raster, BakeDesc, HighMesh, NormalTexture, Rays};
use tessera_mesh::{generate, tangents, Mesh};

/// The frame the renderer shades with at texel `i` (per-vertex Gram–Schmidt, interpolated).
fn frame_at(low: &Mesh, cov: &raster::Coverage, i: usize) -> Option<(Vec3, Mat3)> {
    let t = cov.texels[i]?;
    let tri = low.triangles()[t.triangle as usize];
    let (mut p, mut m) = (Vec3::ZERO, Mat3::ZERO);
    for (k, &v) in tri.iter().enumerate() {
        let v = v as usize;
        let n = low.normals[v].normalize();
        let t4 = low.tangents[v];
        let tt = (t4.truncate() - n * n.dot(t4.truncate())).normalize();
        let b = n.cross(tt) * t4.w.signum();
        p += low.positions[v] * t.bary[k];
        m += Mat3::from_cols(tt, b, n) * t.bary[k];
    }
    Some((p, m))
}

fn decode(img: &image::DynamicImage) -> Vec<Vec3> {
    img.to_rgb32f()
        .pixels()
        .map(|p| Vec3::from_array(p.0) * 2.0 - 1.0)
        .collect()
}

fn stats(mut deg: Vec<f32>) -> (f32, f32) {
    deg.sort_by(f32::total_cmp);
    let mean = deg.iter().sum::<f32>() / deg.len() as f32;
    (mean, deg[(deg.len() as f32 * 0.99) as usize - 1])
}

#[test]
fn sphere_onto_coarse_sphere_matches_the_analytic_normal() {
    // High: a fine sphere whose normals are its positions. Low: a 16×8 sphere, which sits
    // up to 1 − cos(π/16) ≈ 2% inside it; the rays find the high surface along the low normal.
    let high = HighMesh::new(generate::uv_sphere(1.0, 256, 128), Vec::new()).unwrap();
    let mut low = generate::uv_sphere(1.0, 16, 8);
    low.tangents.clear();
    let desc = BakeDesc {
        size: 256,
        rays: Some(Rays::Distances { front: 0.1, back: 0.1 }),
        padding: 0,
        ..Default::default()
    };
    let baked = bake(&high, &low, &desc, &|_| {}).unwrap();
    assert_eq!(baked.report.missed, 0);
    let texels = decode(&encode_normals(&baked, 8));
    tangents::generate(&mut low, tangents::Method::Mikktspace);
    let cov = raster::rasterize(&low, 256);
    let mut err = Vec::new();
    for (i, texel) in texels.iter().enumerate() {
        let Some((p, frame)) = frame_at(&low, &cov, i) else {
            continue;
        };
        let n = frame.z_axis.normalize();
        // Where the ray along −n from p + 0.1 n meets the unit sphere.
        let o = p + n * 0.1;
        let b = o.dot(-n);
        let c = o.length_squared() - 1.0;
        let s = -b - (b * b - c).sqrt();
        let analytic = (o - n * s).normalize();
        let got = (frame * *texel).normalize();
        err.push(got.dot(analytic).clamp(-1.0, 1.0).acos().to_degrees());
    }
    let (mean, p99) = stats(err);
    println!("sphere onto a 16×8 sphere, 8-bit: mean {mean:.3}°, p99 {p99:.3}°");
    // 8-bit encoding alone is worth ~0.2°; the high mesh's facets add < 0.05°.
    assert!(mean < 0.4 && p99 < 0.5, "mean {mean:.3}°, p99 {p99:.3}°");
}

#[test]
fn a_normal_mapped_high_mesh_gives_its_perturbed_normal() {
    // A flat high quad whose normal map tilts every normal the same way.
    let tilt = Vec3::new(0.3, -0.2, 1.0).normalize();
    let enc = ((tilt + 1.0) * 0.5 * 255.0).round();
    let img = image::RgbImage::from_pixel(8, 8, image::Rgb(enc.to_array().map(|c| c as u8)));
    let map = NormalTexture::from_image(&image::DynamicImage::ImageRgb8(img), 1.0);
    let mut high_mesh = generate::grid(Vec2::ONE, [8, 8], Vec2::ONE);
    high_mesh.tangents.clear();
    high_mesh.positions.iter_mut().for_each(|p| p.y += 0.01);
    let high = HighMesh::new(high_mesh, vec![Some(Arc::new(map))]).unwrap();
    let mut low = generate::grid(Vec2::ONE, [1, 1], Vec2::ONE);
    low.tangents.clear();
    let baked = bake(
        &high,
        &low,
        &BakeDesc {
            size: 32,
            ..Default::default()
        },
        &|_| {},
    )
    .unwrap();
    let want = (((tilt + 1.0) * 0.5 * 255.0).round() / 255.0 * 2.0 - 1.0).normalize();
    for n in &baked.normals {
        assert!(n.angle_between(want).to_degrees() < 0.5, "{n} vs {want}");
    }
}

#[test]
fn misses_keep_the_low_normal_and_are_counted() {
    let high = HighMesh::new(generate::uv_sphere(1.0, 32, 16), Vec::new()).unwrap();
    let mut low = generate::grid(Vec2::ONE, [1, 1], Vec2::ONE);
    low.positions.iter_mut().for_each(|p| p.y += 10.0);
    let baked = bake(
        &high,
        &low,
        &BakeDesc {
            size: 16,
            ..Default::default()
        },
        &|_| {},
    )
    .unwrap();
    assert_eq!(baked.report.missed, baked.report.covered);
    assert!(baked.normals.iter().all(|&n| n == Vec3::Z));
    assert!((baked.report.miss_ratio() - 1.0).abs() < 1e-6);
}

#[test]
fn occlusion_darkens_a_corner_and_not_an_open_plane() {
    // A floor with a wall along one edge: texels next to the wall are occluded.
    let mut high = generate::grid(Vec2::splat(2.0), [16, 16], Vec2::ONE);
    let mut wall = generate::grid(Vec2::splat(2.0), [4, 4], Vec2::ONE);
    wall.transform(
        glam::Mat4::from_translation(Vec3::new(0.0, 1.0, -1.0))
            * glam::Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2),
    );
    let base = high.positions.len() as u32;
    high.positions.extend(wall.positions);
    high.normals.extend(wall.normals);
    high.uvs.extend(wall.uvs);
    high.indices.extend(wall.indices.iter().map(|i| i + base));
    high.tangents.clear();
    high.submeshes.clear();
    let high = HighMesh::new(high, Vec::new()).unwrap();
    let low = generate::grid(Vec2::splat(2.0), [1, 1], Vec2::ONE);
    let desc = BakeDesc {
        size: 32,
        ao_rays: 64,
        ao_distance: Some(1.0),
        ..Default::default()
    };
    let b = bake(&high, &low, &desc, &|_| {}).unwrap();
    let ao = b.occlusion.unwrap();
    // Row 0 is v = 0, the −Z edge, where the wall stands.
    let near: f32 = ao[..32].iter().sum::<f32>() / 32.0;
    let far: f32 = ao[31 * 32..].iter().sum::<f32>() / 32.0;
    assert!(near < 0.8 && far > near + 0.1, "near wall {near}, open {far}");
}

#[test]
fn a_cage_gives_the_bake_that_matching_distances_give() {
    // The cage: the low sphere pushed out 0.1 along its normals, rays from it through the
    // surface; the same as front = 0.1 up to where the cage's interpolated point differs.
    let high = HighMesh::new(generate::uv_sphere(1.0, 128, 64), Vec::new()).unwrap();
    let mut low = generate::uv_sphere(1.0, 16, 8);
    low.tangents.clear();
    let mut cage = low.clone();
    for (p, n) in cage.positions.iter_mut().zip(&cage.normals) {
        *p += *n * 0.1;
    }
    let with = |rays| {
        let d = BakeDesc {
            size: 64,
            rays: Some(rays),
            padding: 0,
            ..Default::default()
        };
        bake(&high, &low, &d, &|_| {}).unwrap()
    };
    let a = with(Rays::Cage { cage, back: 0.1 });
    let b = with(Rays::Distances { front: 0.1, back: 0.1 });
    assert_eq!(a.report.missed, 0);
    let worst = a
        .normals
        .iter()
        .zip(&b.normals)
        .map(|(x, y)| x.angle_between(*y).to_degrees())
        .fold(0.0, f32::max);
    assert!(worst < 2.0, "cage and distances differ by {worst:.2}°");
}
