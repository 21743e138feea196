//! The bake against its peer, Blender's Cycles bake (Debian's `blender`, headless), on one
//! high/low pair: a 101,250-triangle height field `z = A·sin(6πx)·cos(4πy)` with its exact
//! vertex normals, baked into a two-triangle quad at 2048², both tools with the same ray
//! distances, both scored against the analytic normal at every texel centre.
//!
//! Blender's time is its `bpy.ops.object.bake` call alone (scene sync, BVH build and rays), read
//! from the script's own clock; the process start and the OBJ import are not counted. Tessera's
//! is likewise the BVH build (`HighMesh::new`) and the bake. Without
//! `blender` on the PATH (Debian: `blender`, with `python3-numpy`) the peer rows are skipped.
//!
//! `cargo bench -p tessera-bake --bench peer` writes `target/bench-results/bake-peer.md`.

#[path = "../../../benches/common/mod.rs"]
mod common;

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::process::Command;

use glam::{Vec2, Vec3};
use tessera_bake::{BakeDesc, HighMesh, Rays};
use tessera_mesh::{Mesh, Submesh};

const SIZE: u32 = 2048;
const CELLS: u32 = 225;
const AMP: f32 = 0.02;

fn height(x: f32, y: f32) -> f32 {
    use std::f32::consts::PI;
    AMP * (6.0 * PI * x).sin() * (4.0 * PI * y).cos()
}

/// The exact unit normal of the height field at `(x, y)`.
fn normal(x: f32, y: f32) -> Vec3 {
    use std::f32::consts::PI;
    let hx = AMP * 6.0 * PI * (6.0 * PI * x).cos() * (4.0 * PI * y).cos();
    let hy = -AMP * 4.0 * PI * (6.0 * PI * x).sin() * (4.0 * PI * y).sin();
    Vec3::new(-hx, -hy, 1.0).normalize()
}

/// A grid over the unit square, `z = f(x, y)`, glTF UVs (v down), counter-clockwise from +z.
fn grid(cells: u32, f: impl Fn(f32, f32) -> (f32, Vec3)) -> Mesh {
    let n = cells + 1;
    let mut m = Mesh::default();
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f32 / cells as f32, j as f32 / cells as f32);
            let (z, nrm) = f(x, y);
            m.positions.push(Vec3::new(x, y, z));
            m.normals.push(nrm);
            m.uvs.push(Vec2::new(x, 1.0 - y));
        }
    }
    for j in 0..cells {
        for i in 0..cells {
            let a = j * n + i;
            m.indices.extend([a, a + 1, a + n + 1, a, a + n + 1, a + n]);
        }
    }
    m.submeshes.push(Submesh {
        first_index: 0,
        index_count: m.indices.len() as u32,
        material: None,
    });
    m
}

fn write_obj(path: &Path, m: &Mesh) {
    let mut s = String::with_capacity(m.positions.len() * 80);
    for p in &m.positions {
        writeln!(s, "v {} {} {}", p.x, p.y, p.z).unwrap();
    }
    // OBJ's v points up: the flip back from glTF's.
    for t in &m.uvs {
        writeln!(s, "vt {} {}", t.x, 1.0 - t.y).unwrap();
    }
    for n in &m.normals {
        writeln!(s, "vn {} {} {}", n.x, n.y, n.z).unwrap();
    }
    s.push_str("s 1\n");
    for t in m.indices.chunks_exact(3) {
        let [a, b, c] = [t[0] + 1, t[1] + 1, t[2] + 1];
        writeln!(s, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}").unwrap();
    }
    std::fs::File::create(path).unwrap().write_all(s.as_bytes()).unwrap();
}

/// Mean and max angle (degrees) between a baked map and the analytic normal, over every texel
/// centre at least 4 texels from the border. `at(col, row)` is the map's tangent-space normal
/// of the texel whose centre lies at `x = (col + ½)/S`, `y = 1 − (row + ½)/S`.
fn score(at: impl Fn(u32, u32) -> Vec3) -> (f64, f64) {
    let (mut sum, mut max, mut n) = (0.0f64, 0.0f64, 0u64);
    for row in 4..SIZE - 4 {
        for col in 4..SIZE - 4 {
            let (x, y) = ((col as f32 + 0.5) / SIZE as f32, 1.0 - (row as f32 + 0.5) / SIZE as f32);
            let e = at(col, row)
                .normalize()
                .dot(normal(x, y))
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees() as f64;
            sum += e;
            max = max.max(e);
            n += 1;
        }
    }
    (sum / n as f64, max)
}

/// Runs Blender's bake on the OBJ pair; returns the bake call's seconds and the map as f32 RGBA,
/// rows bottom-up (Blender's image order).
fn blender_bake(dir: &Path, threads: usize, front: f32, back: f32) -> Option<(f64, Vec<f32>)> {
    let script = dir.join("bake.py");
    std::fs::write(&script, include_str!("blender_bake.py")).unwrap();
    let out = dir.join("blender.f32");
    let o = Command::new("blender")
        .args(["-b", "--factory-startup", "-t", &threads.to_string(), "--python"])
        .arg(&script)
        .arg("--")
        .arg(dir.join("high.obj"))
        .arg(dir.join("low.obj"))
        .arg(&out)
        .args([SIZE.to_string(), front.to_string(), (front + back).to_string()])
        .output()
        .ok()?;
    let stdout = String::from_utf8_lossy(&o.stdout);
    let secs = stdout
        .lines()
        .find_map(|l| l.strip_prefix("BAKE_SECONDS "))?
        .trim()
        .parse()
        .ok()?;
    let bytes = std::fs::read(&out).ok()?;
    assert!(
        o.status.success() && bytes.len() == (SIZE * SIZE * 16) as usize,
        "blender failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    Some((
        secs,
        bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect(),
    ))
}

fn main() {
    let threads = rayon::current_num_threads();
    let high = grid(CELLS, |x, y| (height(x, y), normal(x, y)));
    let low = grid(1, |_, _| (0.0, Vec3::Z));
    let tris = high.indices.len() / 3;
    let (front, back) = (AMP * 1.5, AMP * 1.5);
    let dir = tempfile::tempdir().unwrap();
    write_obj(&dir.path().join("high.obj"), &high);
    write_obj(&dir.path().join("low.obj"), &low);

    let desc = BakeDesc {
        size: SIZE,
        rays: Some(Rays::Distances { front, back }),
        ..Default::default()
    };
    // Timed as Blender's call is: the BVH build included.
    let mut baked = None;
    let t_ours = common::median_time(3, || {
        let high = HighMesh::new(high.clone(), Vec::new()).unwrap();
        baked = Some(tessera_bake::bake(&high, &low, &desc, &|_| {}).unwrap());
    });
    let baked = baked.unwrap();
    assert_eq!(baked.report.missed, 0, "every texel hits");
    // Where Tessera's time goes: the BVH build alone, and the same bake from a two-triangle high
    // mesh (every texel's work with a trivial traversal); the rest is the traversal itself.
    let t_build = common::median_time(3, || drop(HighMesh::new(high.clone(), Vec::new()).unwrap()));
    let flat = HighMesh::new(grid(1, |_, _| (0.0, Vec3::Z)), Vec::new()).unwrap();
    let t_flat = common::median_time(3, || drop(tessera_bake::bake(&flat, &low, &desc, &|_| {}).unwrap()));
    let (ours_mean, ours_max) = score(|c, r| baked.normals[(r * SIZE + c) as usize]);
    let (t_rays, t_packets, t_parry) = rays_against_parry(&high, front, back);

    let mut md = String::new();
    writeln!(
        md,
        "### Bake against Blender's Cycles bake: {tris} → 2 triangles, {SIZE}², {threads} threads\n"
    )
    .unwrap();
    writeln!(md, "Height field `z = {AMP}·sin(6πx)·cos(4πy)` on the unit square; rays {front} in front and {back} behind; errors against the analytic normal at every texel centre (4-texel border left out).\n").unwrap();
    writeln!(
        md,
        "| tool | time | speed-up vs Blender | mean error (°) | max error (°) |"
    )
    .unwrap();
    writeln!(md, "|---|---:|---:|---:|---:|").unwrap();
    let peer = blender_bake(dir.path(), threads, front, back);
    if let Some((t_blender, px)) = &peer {
        // Blender's rows run bottom-up: its row k is the texel centre y = (k + ½)/S.
        let (mean, max) = score(|c, r| {
            let i = (((SIZE - 1 - r) * SIZE + c) * 4) as usize;
            Vec3::new(px[i], px[i + 1], px[i + 2]) * 2.0 - 1.0
        });
        writeln!(md, "| Blender 3.4 Cycles, `bpy.ops.object.bake(type='NORMAL')` call | {t_blender:.2} s | 1× | {mean:.3} | {max:.3} |").unwrap();
        writeln!(md, "| `HighMesh::new` + `tessera_bake::bake` (median of 3) | {t_ours:.2} s | {:.1}× | {ours_mean:.3} | {ours_max:.3} |", t_blender / t_ours).unwrap();
    } else {
        writeln!(
            md,
            "| Blender: not installed (Debian: `blender python3-numpy`; `make bench` installs them) | | | | |"
        )
        .unwrap();
        writeln!(md, "| `HighMesh::new` + `tessera_bake::bake` (median of 3) | {t_ours:.2} s | – | {ours_mean:.3} | {ours_max:.3} |").unwrap();
    }
    writeln!(
        md,
        "\nTessera's bake: {:.0} k rays/s ({:.3} s per megatexel).",
        (SIZE * SIZE) as f64 / t_ours / 1e3,
        t_ours / ((SIZE * SIZE) as f64 / 1e6)
    )
    .unwrap();
    writeln!(md, "\n| Tessera's time | s |\n|---|---:|").unwrap();
    writeln!(md, "| BVH build (`HighMesh::new`, {tris} triangles) | {t_build:.3} |").unwrap();
    writeln!(
        md,
        "| the bake from a 2-triangle high mesh (per-texel work, raster, padding) | {t_flat:.3} |"
    )
    .unwrap();
    writeln!(
        md,
        "| the rest: traversing the {tris}-triangle BVH | {:.3} |",
        t_ours - t_build - t_flat
    )
    .unwrap();
    writeln!(md, "\nThe bake's {SIZE}² rays alone (texel centres straight down, closest hits), Tessera's BVH against parry3d's `TriMesh`, the crate it replaced (median of 3, builds not counted):\n\n| caster | s | M rays/s |\n|---|---:|---:|").unwrap();
    let m = (SIZE * SIZE) as f64 / 1e6;
    writeln!(
        md,
        "| `tessera_bake::rays::Caster::cast` (one ray at a time) | {t_rays:.3} | {:.1} |",
        m / t_rays
    )
    .unwrap();
    writeln!(
        md,
        "| `Caster::cast4` (packets of four neighbours, as the bake casts) | {t_packets:.3} | {:.1} |",
        m / t_packets
    )
    .unwrap();
    writeln!(
        md,
        "| parry3d 0.31 `TriMesh::cast_local_ray_and_get_normal` | {t_parry:.3} | {:.1} |",
        m / t_parry
    )
    .unwrap();
    writeln!(
        md,
        "\nTessera's BVH is {:.2}× parry3d's on these rays one at a time, {:.2}× in packets.",
        t_parry / t_rays,
        t_parry / t_packets
    )
    .unwrap();
    common::publish("bake-peer", &md);
}

/// Seconds to cast the bake's rays (one per texel centre, from `front` above, `front + back`
/// long, in parallel rows) with Tessera's caster (single rays, then packets of four along a row)
/// and with parry3d's; each checks every ray hits.
fn rays_against_parry(high: &Mesh, front: f32, back: f32) -> (f64, f64, f64) {
    use parry3d::math::Vector;
    use parry3d::query::{Ray, RayCast};
    use rayon::prelude::*;
    let origin = |i: u32| {
        let (c, r) = (i % SIZE, i / SIZE);
        Vec3::new(
            (c as f32 + 0.5) / SIZE as f32,
            1.0 - (r as f32 + 0.5) / SIZE as f32,
            front,
        )
    };
    let ours = tessera_bake::rays::Caster::new(high, "high").unwrap();
    let parry = tessera_bake::to_parry(high, "high").unwrap();
    let t_ours = common::median_time(3, || {
        let hits = (0..SIZE * SIZE)
            .into_par_iter()
            .filter(|&i| ours.cast(origin(i), -Vec3::Z, front + back).is_some())
            .count();
        assert_eq!(hits, (SIZE * SIZE) as usize);
    });
    let t_packets = common::median_time(3, || {
        let hits: usize = (0..SIZE * SIZE / 4)
            .into_par_iter()
            .map(|g| {
                let o = std::array::from_fn(|k| origin(4 * g + k as u32));
                let hits = ours.cast4(o, [-Vec3::Z; 4], [front + back; 4]);
                hits.iter().filter(|h| h.is_some()).count()
            })
            .sum();
        assert_eq!(hits, (SIZE * SIZE) as usize);
    });
    let t_parry = common::median_time(3, || {
        let hits = (0..SIZE * SIZE)
            .into_par_iter()
            .filter(|&i| {
                let o = origin(i);
                let ray = Ray::new(Vector::new(o.x, o.y, o.z), Vector::new(0.0, 0.0, -1.0));
                parry.cast_local_ray_and_get_normal(&ray, front + back, false).is_some()
            })
            .count();
        assert_eq!(hits, (SIZE * SIZE) as usize);
    });
    (t_ours, t_packets, t_parry)
}
