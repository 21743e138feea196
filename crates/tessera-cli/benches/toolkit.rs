//! The toolkit commands as a user runs them, whole process against whole process: `tessera
//! normalmap` on a 4096² 16-bit height map against `nvcompress -tonormal` (when installed), where
//! its time goes (decode, kernel, encode, in process), what `--compression best` costs in time
//! and saves in bytes, and a batch of 64 maps of 1024² against 64 runs one at a time.
//!
//! `cargo bench --bench toolkit` prints markdown tables and writes them to
//! `target/bench-results/toolkit.md`.

#[path = "../../../benches/common/mod.rs"]
mod common;

use common::*;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;
use std::time::Instant;

use tessera_normalmap::{normal_map_rgb8, Channel, Edge, HeightMap, Kernel, Limits, NormalOptions};
use tessera_png::Compression;

const TESSERA: &str = env!("CARGO_BIN_EXE_tessera");

/// A 16-bit height map with the content real ones have: broad relief, finer detail and noise in
/// the low bits (a pure sinusoid compresses and decodes unrealistically fast). Deterministic.
fn height16(size: u32, seed: u32) -> HeightMap {
    let hash = |x: u32, y: u32| {
        let mut h = x.wrapping_mul(0x27d4_eb2d) ^ y.wrapping_mul(0x1656_67b1) ^ seed.wrapping_mul(0x9e37_79b9);
        h ^= h >> 15;
        h = h.wrapping_mul(0x85eb_ca6b);
        h ^= h >> 13;
        (h & 0xffff) as f32 / 65535.0
    };
    let tau = std::f32::consts::TAU;
    let phase = seed as f32 * 0.7;
    HeightMap::from_fn(size, size, |c, r| {
        let (x, y) = (c as f32 / size as f32, r as f32 / size as f32);
        0.5 + 0.2 * (tau * 3.0 * x + phase).sin() * (tau * 5.0 * y).cos()
            + 0.08 * (tau * 37.0 * x + 2.0 * tau * y).sin()
            + 0.0005 * (hash(c, r) - 0.5)
    })
}

fn run_ok(c: &mut Command) {
    let o = c.output().expect("start the command");
    assert!(
        o.status.success(),
        "{c:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn tessera_normalmap(input: &Path, output: &Path, extra: &[&str]) -> Command {
    let mut c = Command::new(TESSERA);
    c.args(["normalmap", "--strength", "8", "-o"])
        .arg(output)
        .arg(input)
        .args(extra);
    c
}

/// nvcompress against tessera on one 4096² 16-bit map, and the in-process phases.
fn whole_process(md: &mut String, dir: &Path) {
    let input = dir.join("h16.png");
    let h = height16(4096, 1);
    std::fs::write(&input, tessera_png::encode(&h.to_image(), Compression::Fast).unwrap()).unwrap();
    let out = dir.join("n.png");
    let t_ours = median_time(5, || run_ok(&mut tessera_normalmap(&input, &out, &[])));
    let t_ours1 = median_time(5, || {
        run_ok(tessera_normalmap(&input, &out, &[]).env("RAYON_NUM_THREADS", "1"))
    });
    let threads = rayon::current_num_threads();
    writeln!(
        md,
        "### `normalmap`, whole process: 4096² 16-bit PNG in, 8-bit PNG out\n"
    )
    .unwrap();
    writeln!(md, "| tool | threads | time (median) | speed-up vs nvcompress |").unwrap();
    writeln!(md, "|---|---:|---:|---:|").unwrap();
    let have_nv = Command::new("nvcompress").output().is_ok();
    let t_nv = have_nv.then(|| {
        let dds = dir.join("nv.dds");
        median_time(3, || {
            run_ok(
                Command::new("nvcompress")
                    .args(["-tonormal", "-rgb", "-nomips", "-repeat"])
                    .arg(&input)
                    .arg(&dds),
            )
        })
    });
    match t_nv {
        Some(t) => writeln!(
            md,
            "| `nvcompress -tonormal -rgb -nomips -repeat` | 1 | {:.0} ms | 1× |",
            t * 1e3
        )
        .unwrap(),
        None => writeln!(md, "| `nvcompress` not installed (Debian: `libnvtt-bin`) | | | |").unwrap(),
    }
    for (n, t) in [(1, t_ours1), (threads, t_ours)] {
        let ratio = t_nv.map(|nv| format!("{:.0}×", nv / t)).unwrap_or_else(|| "–".into());
        writeln!(md, "| `tessera normalmap` | {n} | {:.0} ms | {ratio} |", t * 1e3).unwrap();
    }
    phases(md, &input);
}

/// Where the process's time goes, each phase timed alone in this process.
fn phases(md: &mut String, input: &Path) {
    let bytes = std::fs::read(input).unwrap();
    let limits = Limits::default();
    let t_read = median_time(5, || drop(std::fs::read(input).unwrap()));
    let t_decode = median_time(5, || drop(tessera_png::decode(&bytes).unwrap()));
    let h = HeightMap::load(input, Channel::Luma, false, limits).unwrap();
    let opts = NormalOptions {
        kernel: Kernel::Sobel,
        strength: [8.0, 8.0],
        edge: Edge::Wrap,
        y_down: false,
    };
    let t_kernel = median_time(5, || drop(normal_map_rgb8(&h, &opts).unwrap()));
    let img = image::DynamicImage::ImageRgb8(
        image::RgbImage::from_raw(4096, 4096, normal_map_rgb8(&h, &opts).unwrap()).unwrap(),
    );
    let t_fast = median_time(3, || drop(tessera_png::encode(&img, Compression::Fast).unwrap()));
    let start = Instant::now();
    let best = tessera_png::encode(&img, Compression::Best).unwrap();
    let t_best = start.elapsed().as_secs_f64();
    let fast = tessera_png::encode(&img, Compression::Fast).unwrap();
    assert_eq!(tessera_png::decode(&best).unwrap(), img, "best is lossless");
    assert_eq!(tessera_png::decode(&fast).unwrap(), img, "fast is lossless");
    writeln!(
        md,
        "\nIn process, each phase alone (medians; decode and encode are one zlib stream each, so one core):\n"
    )
    .unwrap();
    writeln!(md, "| phase | time |").unwrap();
    writeln!(md, "|---|---:|").unwrap();
    writeln!(
        md,
        "| read the file ({:.1} MB) | {:.1} ms |",
        bytes.len() as f64 / 1e6,
        t_read * 1e3
    )
    .unwrap();
    writeln!(md, "| PNG decode (16-bit grey) | {:.1} ms |", t_decode * 1e3).unwrap();
    writeln!(md, "| Sobel kernel → RGB8 | {:.1} ms |", t_kernel * 1e3).unwrap();
    writeln!(md, "| PNG encode, `--compression fast` | {:.1} ms |", t_fast * 1e3).unwrap();
    writeln!(md, "\n| `--compression` | encode time | file size | size vs best |").unwrap();
    writeln!(md, "|---|---:|---:|---:|").unwrap();
    writeln!(
        md,
        "| fast (fdeflate, Paeth) | {:.0} ms | {:.2} MB | {:.2}× |",
        t_fast * 1e3,
        fast.len() as f64 / 1e6,
        fast.len() as f64 / best.len() as f64
    )
    .unwrap();
    writeln!(
        md,
        "| best (zlib 9, Up) | {:.0} ms | {:.2} MB | 1× |",
        t_best * 1e3,
        best.len() as f64 / 1e6
    )
    .unwrap();
}

/// 64 maps of 1024²: one process each, one after another, against one batch.
fn batches(md: &mut String, dir: &Path) {
    let src = dir.join("batch-in");
    std::fs::create_dir_all(&src).unwrap();
    for i in 0..64 {
        let h = height16(1024, 100 + i);
        std::fs::write(
            src.join(format!("m{i:02}.png")),
            tessera_png::encode(&h.to_image(), Compression::Fast).unwrap(),
        )
        .unwrap();
    }
    let (one_dir, batch_dir) = (dir.join("one"), dir.join("batch"));
    std::fs::create_dir_all(&one_dir).unwrap();
    let mut inputs: Vec<_> = std::fs::read_dir(&src).unwrap().map(|e| e.unwrap().path()).collect();
    inputs.sort();
    let t_one = median_time(3, || {
        for p in &inputs {
            let stem = p.file_stem().unwrap().to_string_lossy();
            run_ok(&mut tessera_normalmap(
                p,
                &one_dir.join(format!("{stem}_normal.png")),
                &[],
            ));
        }
    });
    let t_batch = median_time(3, || {
        let mut c = Command::new(TESSERA);
        c.args(["normalmap", "--strength", "8", "-o"]).arg(&batch_dir).arg(&src);
        run_ok(&mut c)
    });
    for p in &inputs {
        let name = format!("{}_normal.png", p.file_stem().unwrap().to_string_lossy());
        assert_eq!(
            std::fs::read(one_dir.join(&name)).unwrap(),
            std::fs::read(batch_dir.join(&name)).unwrap(),
            "{name}: batch and single runs agree"
        );
    }
    writeln!(
        md,
        "\n### Batches: 64 maps of 1024², 16-bit in, 8-bit out ({} threads)\n",
        rayon::current_num_threads()
    )
    .unwrap();
    writeln!(md, "| run | time (median of 3) | speed-up |").unwrap();
    writeln!(md, "|---|---:|---:|").unwrap();
    writeln!(
        md,
        "| 64 × `tessera normalmap IN -o OUT.png`, one after another | {:.2} s | 1× |",
        t_one
    )
    .unwrap();
    writeln!(
        md,
        "| `tessera normalmap DIR -o OUTDIR/` | {:.2} s | {:.2}× |",
        t_batch,
        t_one / t_batch
    )
    .unwrap();
}

fn main() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut md = String::new();
    whole_process(&mut md, dir.path());
    batches(&mut md, dir.path());
    publish("toolkit", &md);
}
