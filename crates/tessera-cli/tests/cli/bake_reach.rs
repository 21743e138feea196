//! The bake's default ray reach is measured from the meshes: bump fields of several heights
//! (the tallest 12% of the diagonal) bake with no flags, miss no texel and match their analytic
//! normals; the old fixed default (2% of the diagonal) misses the taller ones, which is why it
//! went; and a bake that misses more than 0.1% says so with a mask of where.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::{Vec2, Vec3};
use tessera_bake::{bake, BakeDesc, HighMesh, Rays};
use tessera_mesh::{generate, Mesh};

/// Bump frequency: 3 periods across the unit square (sin 6πu · sin 6πv).
const K: f32 = 6.0 * std::f32::consts::PI;

fn height(a: f32, uv: Vec2) -> f32 {
    a * (K * uv.x).sin() * (K * uv.y).sin()
}

/// The analytic normal in the flat low grid's tangent frame (T = +X along u, B = −∂P/∂v = −Z,
/// N = +Y), at `uv`.
fn analytic(a: f32, uv: Vec2) -> Vec3 {
    let hu = a * K * (K * uv.x).cos() * (K * uv.y).sin();
    let hv = a * K * (K * uv.x).sin() * (K * uv.y).cos();
    // World normal of y = h(x, z) with x = u − ½, z = v − ½: (−h_u, 1, −h_v).
    let n = Vec3::new(-hu, 1.0, -hv).normalize();
    Vec3::new(n.x, -n.z, n.y)
}

/// The high mesh: a `cells` × `cells` grid over the unit square, displaced by the bumps, with
/// analytic normals.
fn high(a: f32, cells: u32) -> Mesh {
    let mut m = generate::grid(Vec2::ONE, [cells, cells], Vec2::ONE);
    for ((p, n), uv) in m.positions.iter_mut().zip(m.normals.iter_mut()).zip(&m.uvs) {
        p.y = height(a, *uv);
        let t = analytic(a, *uv);
        *n = Vec3::new(t.x, t.z, -t.y);
    }
    m.tangents.clear();
    m
}

fn low() -> Mesh {
    generate::grid(Vec2::ONE, [8, 8], Vec2::ONE)
}

/// (missed texels, max and p99 angle in degrees away from the 4-texel border).
fn errors(a: f32, baked: &tessera_bake::Baked) -> (usize, f32, f32) {
    let size = baked.size as usize;
    let mut angles = Vec::new();
    for y in 4..size - 4 {
        for x in 4..size - 4 {
            let uv = Vec2::new((x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32);
            let got = baked.normals[y * size + x].normalize();
            angles.push(got.dot(analytic(a, uv)).clamp(-1.0, 1.0).acos().to_degrees());
        }
    }
    angles.sort_by(f32::total_cmp);
    let p99 = angles[angles.len() * 99 / 100];
    (baked.report.missed, *angles.last().unwrap(), p99)
}

#[test]
fn default_bakes_of_bumps_of_every_height_miss_nothing() {
    let diag = 2f32.sqrt();
    for a in [0.005f32, 0.03, 0.06, 0.17] {
        let h = HighMesh::new(high(a, 256), Vec::new()).unwrap();
        let desc = BakeDesc {
            size: 256,
            padding: 2,
            ..Default::default()
        };
        let baked = bake(&h, &low(), &desc, &|_| {}).unwrap();
        let (missed, max, p99) = errors(a, &baked);
        let r = baked.report.reach.expect("the default measures its reach");
        println!(
            "bumps {a} high ({:.1}% of the diagonal): reach front {:.4} (measured {:.4}), back {:.4}; {missed} missed; error max {max:.2}°, p99 {p99:.2}°",
            100.0 * a / diag,
            r.front,
            r.measured_front,
            r.back
        );
        assert_eq!(missed, 0, "bumps {a}: the default bake must reach every peak");
        assert!((r.measured_front - a).abs() < a * 0.02, "{r:?}");
        assert!(max <= 1.5, "bumps {a}: max error {max}°");
        // The old fixed default, 2% of the diagonal, misses every peak taller than that.
        let fixed = BakeDesc {
            rays: Some(Rays::Distances {
                front: 0.02 * diag,
                back: 0.02 * diag,
            }),
            ..desc.clone()
        };
        let old = bake(&h, &low(), &fixed, &|_| {}).unwrap();
        println!("  with the old 2% default: {} missed", old.report.missed);
        if a > 0.02 * diag {
            assert!(old.report.missed > 0, "bumps {a}");
        } else {
            assert_eq!(old.report.missed, 0);
        }
    }
}

fn tessera(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tessera"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run tessera")
}

fn write(dir: &Path, name: &str, m: &Mesh) -> PathBuf {
    let source = serde_json::json!({ "asset": { "version": "2.0" } });
    let glb = tessera_bake::glb::write_glb(m, &source, &[], "tessera tests").unwrap();
    let p = dir.join(name);
    std::fs::write(&p, glb).unwrap();
    p
}

#[test]
fn the_cli_defaults_to_auto_and_a_short_reach_warns_with_a_mask() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (hp, lp) = (write(d, "high.glb", &high(0.03, 256)), write(d, "low.glb", &low()));
    let (hs, ls) = (hp.to_str().unwrap(), lp.to_str().unwrap());
    // The bake: no flags.
    let o = tessera(d, &["bake", hs, ls, "-o", "n.png", "--size", "256"]);
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{text}");
    assert!(text.contains(" 0 missed"), "{text}");
    assert!(text.contains("auto: the high surface rises"), "{text}");
    assert!(!text.contains("warning"), "{text}");
    assert!(!d.join("n.missed.png").exists());
    // The map as written (8 bits, (n + 1) / 2) against the analytic normals, away from the border.
    let map = image::open(d.join("n.png")).unwrap().to_rgb8();
    let size = map.width() as usize;
    let mut worst = 0.0f32;
    for y in 4..size - 4 {
        for x in 4..size - 4 {
            let p = map
                .get_pixel(x as u32, y as u32)
                .0
                .map(|c| c as f32 / 255.0 * 2.0 - 1.0);
            let got = Vec3::from_array(p).normalize();
            let uv = Vec2::new((x as f32 + 0.5) / size as f32, (y as f32 + 0.5) / size as f32);
            worst = worst.max(got.dot(analytic(0.03, uv)).clamp(-1.0, 1.0).acos().to_degrees());
        }
    }
    println!("the issue's bake, as written: max error {worst:.2}° away from the border");
    assert!(worst <= 1.5, "{worst}°");
    // `auto` by name is the same bake.
    let o = tessera(
        d,
        &["bake", hs, ls, "-o", "auto.png", "--size", "256", "--max-front", "auto"],
    );
    assert!(o.status.success());
    assert_eq!(
        std::fs::read(d.join("n.png")).unwrap(),
        std::fs::read(d.join("auto.png")).unwrap()
    );
    // Too short a reach: a warning naming the flag and a mask of the missed texels.
    let o = tessera(
        d,
        &[
            "bake",
            hs,
            ls,
            "-o",
            "short.png",
            "--size",
            "256",
            "--max-front",
            "0.01",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    let warning = err
        .lines()
        .find(|l| l.starts_with("warning:"))
        .unwrap_or_else(|| panic!("{err}"));
    assert!(
        warning.contains("--max-front") && warning.contains("short.missed.png"),
        "{warning}"
    );
    let mask = image::open(d.join("short.missed.png")).unwrap().to_luma8();
    mask.save("target/bake-missed-example.png").ok();
    let white = mask.pixels().filter(|p| p.0[0] == 255).count();
    assert!(white > 0 && white < mask.len() / 2, "{white}");
    // A later clean bake to the same output removes the stale mask.
    let o = tessera(d, &["bake", hs, ls, "-o", "short.png", "--size", "256"]);
    assert!(o.status.success());
    assert!(!d.join("short.missed.png").exists());
    // A bad value is one line.
    let o = tessera(d, &["bake", hs, ls, "-o", "x.png", "--max-back", "far"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("--max-back far") && err.contains("auto"), "{err}");
}
