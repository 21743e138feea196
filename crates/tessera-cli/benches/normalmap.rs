//! Height → normal map: speed of every kernel on 4096² 8- and 16-bit inputs against a
//! memory-bandwidth roofline measured in the same run, the accuracy each kernel buys, and
//! NVIDIA Texture Tools (`nvcompress -tonormal`) on the same input when it is installed.
//!
//! `cargo bench --bench normalmap` prints markdown tables and writes them to
//! `target/bench-results/normalmap.md`.

#[path = "../../../benches/common/mod.rs"]
mod common;

use common::*;
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

use criterion::{Criterion, Throughput};
use tessera_normalmap::analytic::{angular_error, Field};
use tessera_normalmap::{
    normal_map_f32, normal_map_rgb16, normal_map_rgb8, roofline, Edge, HeightMap, Kernel, NormalOptions,
};

const SIZE: u32 = 4096;

fn opts(kernel: Kernel, s: f32) -> NormalOptions {
    NormalOptions {
        kernel,
        strength: [s, s],
        edge: Edge::Wrap,
        y_down: false,
    }
}

/// Reads an uncompressed 32-bit DDS as written by `nvcompress -rgb` into unit-less `[-1, 1]³`
/// normals, using the pixel format's channel masks.
fn read_dds_normals(path: &Path) -> Option<(u32, u32, Vec<[f32; 3]>)> {
    let d = std::fs::read(path).ok()?;
    if d.len() < 128 || &d[..4] != b"DDS " {
        return None;
    }
    let u = |o: usize| u32::from_le_bytes([d[o], d[o + 1], d[o + 2], d[o + 3]]);
    let (h, w) = (u(12), u(16));
    let (bits, masks) = (u(88), [u(92), u(96), u(100)]);
    if bits != 32 {
        return None;
    }
    let shift = masks.map(|m| m.trailing_zeros());
    let px = &d[128..];
    let n = (0..(w * h) as usize)
        .map(|i| {
            let v = u32::from_le_bytes([px[4 * i], px[4 * i + 1], px[4 * i + 2], px[4 * i + 3]]);
            std::array::from_fn(|c| ((v >> shift[c]) & 0xff) as f32 / 255.0 * 2.0 - 1.0)
        })
        .collect();
    Some((w, h, n))
}

/// Mean and max angular error of `n` against `field` at strength `s`, after flipping x/y as
/// given, over every 8th texel in each direction (260k samples of a 4096² map).
fn error_with(field: &Field, w: u32, h: u32, n: &[[f32; 3]], s: f64, flip: [f32; 2]) -> (f64, f64) {
    let (mut sum, mut max, mut count) = (0.0, 0.0f64, 0usize);
    for row in (2..h - 2).step_by(8) {
        for col in (2..w - 2).step_by(8) {
            let v = n[(row * w + col) as usize];
            let e = tessera_normalmap::analytic::angle_deg(
                [v[0] * flip[0], v[1] * flip[1], v[2]],
                field.normal(col as f64, (h - 1 - row) as f64, s),
            );
            sum += e;
            max = max.max(e);
            count += 1;
        }
    }
    (sum / count as f64, max)
}

/// The strength and axis convention that best explain a foreign tool's normals (lowest mean
/// error), so its accuracy is judged in its own best light.
fn fit_convention(field: &Field, w: u32, h: u32, n: &[[f32; 3]]) -> (f64, [f32; 2], f64, f64) {
    let mut best = (1.0, [1.0, 1.0], f64::INFINITY, f64::INFINITY);
    for flip in [[1.0, 1.0], [-1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]] {
        let (mut lo, mut hi) = (0.01f64.ln(), 1000.0f64.ln());
        for _ in 0..40 {
            let m1 = lo + (hi - lo) / 3.0;
            let m2 = hi - (hi - lo) / 3.0;
            if error_with(field, w, h, n, m1.exp(), flip).0 < error_with(field, w, h, n, m2.exp(), flip).0 {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        let s = ((lo + hi) / 2.0).exp();
        let (mean, max) = error_with(field, w, h, n, s, flip);
        if mean < best.2 {
            best = (s, flip, mean, max);
        }
    }
    best
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3))
        .configure_from_args();
    // Content does not change the speed; a sinusoid keeps every kernel busy with real slopes.
    let field = Field::SinCos {
        amp: 0.25,
        wavelength: 64.0,
    };
    let h16 = field.sample(SIZE, SIZE);
    let h8 = h16.to_bits(8);
    let px = (SIZE as u64) * (SIZE as u64);

    for (label, map) in [("8bit", &h8), ("16bit", &h16)] {
        let mut g = c.benchmark_group(format!("normalmap_{label}"));
        g.throughput(Throughput::Elements(px));
        g.bench_function("roofline", |b| b.iter(|| black_box(roofline(black_box(map)))));
        for k in Kernel::ALL {
            g.bench_function(k.name(), |b| {
                b.iter(|| {
                    if map.bits() == 8 {
                        black_box(normal_map_rgb8(black_box(map), &opts(k, 8.0)).unwrap());
                    } else {
                        black_box(normal_map_rgb16(black_box(map), &opts(k, 8.0)).unwrap());
                    }
                })
            });
        }
        g.finish();
    }
    c.final_summary();

    let mut md = String::new();
    let mps = |t: f64| px as f64 / t / 1e6;
    let threads = rayon::current_num_threads();
    writeln!(
        md,
        "### Height → normal speed, {SIZE}² input, {threads} threads (criterion medians)\n"
    )
    .unwrap();
    writeln!(
        md,
        "| kernel | 8-bit MP/s | of roofline | 16-bit MP/s | of roofline | ms / MP (8-bit) |"
    )
    .unwrap();
    writeln!(md, "|---|---:|---:|---:|---:|---:|").unwrap();
    let roof8 = criterion_median("normalmap_8bit", "roofline");
    let roof16 = criterion_median("normalmap_16bit", "roofline");
    if let (Some(r8), Some(r16)) = (roof8, roof16) {
        writeln!(
            md,
            "| roofline (copy, no arithmetic) | {:.0} | 100% | {:.0} | 100% | {:.2} |",
            mps(r8),
            mps(r16),
            r8 * 1e3 / (px as f64 / 1e6)
        )
        .unwrap();
        for k in Kernel::ALL {
            if let (Some(t8), Some(t16)) = (
                criterion_median("normalmap_8bit", k.name()),
                criterion_median("normalmap_16bit", k.name()),
            ) {
                writeln!(
                    md,
                    "| {} | {:.0} | {:.0}% | {:.0} | {:.0}% | {:.2} |",
                    k.name(),
                    mps(t8),
                    100.0 * r8 / t8,
                    mps(t16),
                    100.0 * r16 / t16,
                    t8 * 1e3 / (px as f64 / 1e6)
                )
                .unwrap();
            }
        }
    }

    // Accuracy against the analytic field: kernel × wavelength, with the kernel's cost beside it.
    writeln!(
        md,
        "\n### Accuracy: `0.5 + 0.25·sin(2πx/λ)·cos(2πy/λ)`, strength 8, 256², angular error mean / max (°)\n"
    )
    .unwrap();
    let lambdas = [4.0, 8.0, 16.0, 32.0, 64.0];
    write!(md, "| kernel |").unwrap();
    for l in lambdas {
        write!(md, " λ = {l} |").unwrap();
    }
    writeln!(md, " ms / MP (8-bit) |").unwrap();
    writeln!(md, "|---|{}---:|", "---:|".repeat(lambdas.len())).unwrap();
    for k in Kernel::ALL {
        write!(md, "| {} |", k.name()).unwrap();
        for l in lambdas {
            let f = Field::SinCos {
                amp: 0.25,
                wavelength: l,
            };
            let n = normal_map_f32(&f.sample(256, 256), &opts(k, 8.0)).unwrap();
            let (mean, max) = angular_error(&f, 256, 256, &n, 8.0, 0);
            write!(md, " {mean:.2} / {max:.2} |").unwrap();
        }
        let t = criterion_median("normalmap_8bit", k.name()).map(|t| format!("{:.2}", t * 1e3 / (px as f64 / 1e6)));
        writeln!(md, " {} |", t.unwrap_or_else(|| "–".into())).unwrap();
    }

    nvcompress_comparison(&mut md, &field, &h8);

    publish("normalmap", &md);
}

fn nvcompress_comparison(md: &mut String, field: &Field, h8: &HeightMap) {
    let have = Command::new("nvcompress").output().is_ok();
    writeln!(md, "\n### Against NVIDIA Texture Tools, {SIZE}² 8-bit input\n").unwrap();
    if !have {
        writeln!(
            md,
            "`nvcompress` is not installed (Debian: `libnvtt-bin`); comparison skipped."
        )
        .unwrap();
        return;
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let input = dir.path().join("height.png");
    h8.to_image().save(&input).expect("write input");
    let dds = dir.path().join("nv.dds");
    let t_nv = median_time(3, || {
        let out = Command::new("nvcompress")
            .args(["-tonormal", "-rgb", "-nomips", "-repeat"])
            .arg(&input)
            .arg(&dds)
            .output()
            .expect("run nvcompress");
        assert!(
            out.status.success(),
            "nvcompress failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    });
    let Some((w, h, nv)) = read_dds_normals(&dds) else {
        writeln!(md, "could not read nvcompress's DDS output").unwrap();
        return;
    };
    let (s, flip, nv_mean, nv_max) = fit_convention(field, w, h, &nv);
    // Tessera at the strength that best explains nvcompress, so both are judged on one scale,
    // and judged as the peer is: from the 8-bit file its command wrote, not its f32 normals.
    let single = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("1-thread pool");
    let kernel = |pool: Option<&rayon::ThreadPool>| {
        let run = || {
            black_box(normal_map_rgb8(h8, &opts(Kernel::Sobel, s as f32)).unwrap());
        };
        median_time(5, || match pool {
            Some(p) => p.install(run),
            None => run(),
        })
    };
    let (t_kernel, t_kernel1) = (kernel(None), kernel(Some(&single)));
    let out = dir.path().join("ours.png");
    let cli = option_env!("CARGO_BIN_EXE_tessera").map(|exe| {
        let run = |threads: Option<&str>| {
            median_time(3, || {
                let mut c = Command::new(exe);
                c.args([
                    "normalmap",
                    "--kernel",
                    "sobel",
                    "--strength",
                    &format!("{s}"),
                    "--wrap",
                    "-o",
                ])
                .arg(&out)
                .arg(&input);
                if let Some(t) = threads {
                    c.env("RAYON_NUM_THREADS", t);
                }
                let o = c.output().expect("run tessera");
                assert!(
                    o.status.success(),
                    "tessera normalmap failed: {}",
                    String::from_utf8_lossy(&o.stderr)
                );
            })
        };
        (run(None), run(Some("1")))
    });
    // Both tools' errors from their 8-bit outputs.
    let (t_mean, t_max) = match image::open(&out) {
        Ok(img) => {
            let rgb = img.to_rgb8();
            let decoded: Vec<[f32; 3]> = rgb
                .pixels()
                .map(|p| {
                    let v = p.0.map(|c| c as f32 / 255.0 * 2.0 - 1.0);
                    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-12);
                    v.map(|c| c / l)
                })
                .collect();
            error_with(field, w, h, &decoded, s, [1.0, 1.0])
        }
        Err(_) => (f64::NAN, f64::NAN),
    };
    let threads = rayon::current_num_threads();
    writeln!(md, "nvcompress's normals are best explained by strength {s:.3} with axes flipped {flip:?}; Tessera is measured at that strength. Both errors are measured from the tools' 8-bit outputs (nvcompress's DDS, Tessera's PNG), decoded and renormalised. nvcompress (NVIDIA Texture Tools 2.0, no CUDA) runs single-threaded.\n").unwrap();
    writeln!(
        md,
        "| tool | threads | time | speed-up vs nvcompress | mean error (°) | max error (°) |"
    )
    .unwrap();
    writeln!(md, "|---|---:|---:|---:|---:|---:|").unwrap();
    writeln!(
        md,
        "| `nvcompress -tonormal -rgb -nomips -repeat` (whole process) | 1 | {:.0} ms | 1× | {nv_mean:.3} | {nv_max:.3} |",
        t_nv * 1e3
    )
    .unwrap();
    if let Some((t_cli, t_cli1)) = cli {
        writeln!(md, "| `tessera normalmap --kernel sobel --wrap` (whole process: PNG in, PNG out) | 1 | {:.0} ms | {:.1}× | {t_mean:.3} | {t_max:.3} |", t_cli1 * 1e3, t_nv / t_cli1).unwrap();
        writeln!(md, "| `tessera normalmap --kernel sobel --wrap` (whole process: PNG in, PNG out) | {threads} | {:.0} ms | {:.1}× | {t_mean:.3} | {t_max:.3} |", t_cli * 1e3, t_nv / t_cli).unwrap();
    }
    writeln!(md, "\nIn-process kernel only (no decode, no encode, no process start), for scale; not comparable with the whole-process rows above:\n").unwrap();
    writeln!(md, "| `tessera_normalmap::normal_map_rgb8` (sobel) | threads | time |").unwrap();
    writeln!(md, "|---|---:|---:|").unwrap();
    writeln!(md, "| kernel only | 1 | {:.1} ms |", t_kernel1 * 1e3).unwrap();
    writeln!(md, "| kernel only | {threads} | {:.1} ms |", t_kernel * 1e3).unwrap();
}
