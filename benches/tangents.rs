//! Tangent generation: the lecture's ΔU/ΔV method against the `mikktspace` crate in the same
//! run, on tori of 10k, 100k and 1M triangles (to show scaling). Writes
//! `target/bench-results/tangents.md`.

use std::fmt::Write as _;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{BatchSize, Criterion, Throughput};
use tessera_mesh::generate;
use tessera_mesh::tangents::{self, Method};

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"))
}

fn criterion_median(group: &str, id: &str) -> Option<f64> {
    let p = target_dir()
        .join("criterion")
        .join(group)
        .join(id)
        .join("new")
        .join("estimates.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok()?;
    Some(v["median"]["point_estimate"].as_f64()? * 1e-9)
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(4))
        .configure_from_args();
    // (label, segments): 2·n² triangles.
    let sizes = [("10k", 71u32), ("100k", 224), ("1M", 707)];
    let mut rows = Vec::new();
    for (label, n) in sizes {
        let mut mesh = generate::torus(1.0, 0.35, n, n);
        mesh.tangents.clear();
        let tris = mesh.primitive_count();
        let mut g = c.benchmark_group(format!("tangents_{label}"));
        g.throughput(Throughput::Elements(tris as u64));
        for (name, m) in [("lecture", Method::Lecture), ("mikktspace", Method::Mikktspace)] {
            g.bench_function(name, |b| {
                b.iter_batched(
                    || mesh.clone(),
                    |mut mm| black_box(tangents::generate(&mut mm, m)),
                    BatchSize::LargeInput,
                )
            });
        }
        g.finish();
        rows.push((label, tris));
    }
    c.final_summary();

    let mut md = String::new();
    writeln!(
        md,
        "### Tangent generation, torus meshes, single thread (criterion medians)\n"
    )
    .unwrap();
    writeln!(
        md,
        "| triangles | lecture (ms) | ns / triangle | mikktspace (ms) | ns / triangle | lecture speed-up |"
    )
    .unwrap();
    writeln!(md, "|---:|---:|---:|---:|---:|---:|").unwrap();
    for (label, tris) in rows {
        let g = format!("tangents_{label}");
        if let (Some(l), Some(m)) = (criterion_median(&g, "lecture"), criterion_median(&g, "mikktspace")) {
            writeln!(
                md,
                "| {tris} | {:.2} | {:.1} | {:.2} | {:.1} | {:.1}× |",
                l * 1e3,
                l * 1e9 / tris as f64,
                m * 1e3,
                m * 1e9 / tris as f64,
                m / l
            )
            .unwrap();
        }
    }
    println!("\n{md}");
    let dir = target_dir().join("bench-results");
    let _ = std::fs::create_dir_all(&dir);
    let _ = std::fs::write(dir.join("tangents.md"), &md);
}
