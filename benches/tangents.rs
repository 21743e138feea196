//! Tangent generation: the lecture's ΔU/ΔV method against the `mikktspace` crate in the same
//! run, on tori of 10k, 100k and 1M triangles (to show scaling). Writes
//! `target/bench-results/tangents.md`.

mod common;

use common::*;
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Duration;

use criterion::{BatchSize, Criterion, Throughput};
use tessera_mesh::generate;
use tessera_mesh::tangents::{self, Method};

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
    publish("tangents", &md);
}
