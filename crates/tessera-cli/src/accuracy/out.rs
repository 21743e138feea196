//! What `tessera bench accuracy` writes: the CSV, the markdown report and the terrain headline.

use std::fmt::Write as _;

use super::truth::ReferenceInfo;
use super::{AccuracyArgs, Row, COLUMNS, SWEEPS};

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

pub fn csv(rows: &[Row], device: &str, driver: &str, frames: u32) -> String {
    let mut out = COLUMNS.join(",");
    out.push('\n');
    for r in rows {
        let g = r.geometric;
        let opt = |v: Option<f64>| v.map(|v| format!("{v:.6}")).unwrap_or_default();
        let fields = [
            quote(&r.sweep),
            quote(&r.scene),
            quote(&r.setting),
            format!("{:.6}", r.flip),
            opt(g.map(|g| g.rms)),
            opt(g
                .zip(r.height_scale)
                .map(|(g, s)| g.rms / s.abs().max(f32::MIN_POSITIVE) as f64)),
            opt(g.map(|g| g.p99)),
            opt(g.map(|g| g.max)),
            format!("{:.4}", r.timing.median_ms),
            format!("{:.4}", r.timing.min_ms),
            format!("{:.4}", r.timing.max_ms),
            format!("{:.4}", r.timing.spread()),
            r.timing.noisy().to_string(),
            r.triangles.to_string(),
            r.bytes.to_string(),
            r.pareto.to_string(),
            r.knee.to_string(),
            r.gpu_reference.to_string(),
            r.width.to_string(),
            r.height.to_string(),
            opt(r.shimmer.map(|s| s.0)),
            opt(r.shimmer.map(|s| s.1)),
            opt(r.shimmer.map(|s| s.2)),
            frames.to_string(),
            quote(device),
            quote(driver),
        ];
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}

/// "The cheapest adaptive configuration whose error is at most that of the finest uniform one."
pub fn terrain_headline(rows: &[Row]) -> Option<String> {
    let t: Vec<&Row> = rows
        .iter()
        .filter(|r| r.sweep == "terrain" && !r.gpu_reference)
        .collect();
    let finest = t
        .iter()
        .filter(|r| r.setting.starts_with("uniform"))
        .max_by(|a, b| a.triangles.cmp(&b.triangles))?;
    let best = t
        .iter()
        .filter(|r| r.setting.starts_with("adaptive") && r.flip <= finest.flip)
        .min_by(|a, b| a.timing.median_ms.total_cmp(&b.timing.median_ms));
    Some(match best {
        Some(b) => format!(
            "terrain: {} (FLIP {:.4}, {:.1} ms, {} triangles) matches {} (FLIP {:.4}, {:.1} ms, {} triangles): {:.2}× faster",
            b.setting,
            b.flip,
            b.timing.median_ms,
            b.triangles,
            finest.setting,
            finest.flip,
            finest.timing.median_ms,
            finest.triangles,
            finest.timing.median_ms / b.timing.median_ms
        ),
        None => format!(
            "terrain: no adaptive setting reached the error of {} (FLIP {:.4}) in this run",
            finest.setting, finest.flip
        ),
    })
}

/// The 4 km terrain's line: the finest subdivision row's geometric error, and the fewest
/// tessellation patches (rows `tessellation 1 px, N² patches`) that reach it, if any did.
pub fn terrain_4km_headline(rows: &[Row]) -> Option<String> {
    let t: Vec<&Row> = rows
        .iter()
        .filter(|r| r.sweep == "terrain-4km" && !r.gpu_reference)
        .collect();
    let rms = |r: &Row| r.geometric.map(|g| g.rms);
    let sub = t
        .iter()
        .filter(|r| r.setting.starts_with("subdivision"))
        .filter_map(|r| Some((rms(r)?, *r)))
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let (goal, sub) = sub?;
    let mut tess: Vec<&&Row> = t
        .iter()
        .filter(|r| r.setting.starts_with("tessellation") && rms(r).is_some())
        .collect();
    tess.sort_by_key(|r| r.triangles);
    let describe = |r: &Row| {
        format!(
            "{} ({:.2} m RMS, {:.1} ms, {} triangles)",
            r.setting,
            rms(r).unwrap_or(f64::NAN),
            r.timing.median_ms,
            r.triangles
        )
    };
    let head = format!("terrain-4km: {}", describe(sub));
    Some(match tess.iter().find(|r| rms(r).is_some_and(|e| e <= goal)) {
        Some(r) => format!("{head}; tessellation first reaches that error at {}", describe(r)),
        None => match tess.last() {
            Some(r) => format!(
                "{head}; no tessellation row reaches that error, the finest being {}",
                describe(r)
            ),
            None => head,
        },
    })
}

/// How `info`'s reference was made, in a sentence.
fn reference_line(info: &ReferenceInfo) -> String {
    let cost = if info.cached {
        "read from the cache".to_string()
    } else {
        format!("{:.1} s", info.seconds)
    };
    match info.noise {
        Some(noise) => format!(
            "**Reference:** {} ({cost}). Its two halves differ by FLIP {noise:.4}: each half's own distance from a \
             converged image, and more than the mean of both has.",
            info.how
        ),
        None => format!("**Reference:** {} ({cost}).", info.how),
    }
}

pub fn report(rows: &[Row], references: &[ReferenceInfo], device: &str, driver: &str, a: &AccuracyArgs) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# What accuracy costs\n");
    let _ = writeln!(
        md,
        "Device: {device} ({driver}). Command: `tessera bench accuracy{}{}{}`. GPU time: median of {} frames after one \
         warm-up frame (min–max in brackets; ⚠ marks a spread over 20%). Error: FLIP mean against the sweep's \
         reference. Where the sweep's settings approximate a displaced surface, the reference is that surface's \
         ground truth, ray-traced on the CPU with the shaders' formulas (`tessera::accuracy::truth`), and the GPU's \
         own best (the highest setting at 2× the size with the most MSAA, the reference before there was a truth) \
         is a row; elsewhere it is that GPU image, and no row. Each sweep says which. Geometric error: distance along each pixel's ray from the depth buffer to a CPU ray cast of \
         the exact displaced height field (bilinear in the GPU's texels). ★: on the Pareto front (no row is both \
         cheaper and more accurate); **knee**: the front's point farthest from the line between its ends on the \
         log–log plot.\n",
        a.scene.as_ref().map(|p| format!(" {}", p.display())).unwrap_or_default(),
        if a.quick { " --quick" } else { "" },
        a.sweeps.as_ref().map(|v| format!(" --sweeps {}", v.join(","))).unwrap_or_default(),
        a.frames
    );
    for h in [terrain_headline(rows), terrain_4km_headline(rows)]
        .into_iter()
        .flatten()
    {
        let _ = writeln!(md, "**Headline** — {h}.\n");
    }
    for name in SWEEPS {
        let s: Vec<&Row> = rows.iter().filter(|r| r.sweep == *name).collect();
        if !s.is_empty() {
            sweep_section(&mut md, name, &s, references.iter().find(|i| i.sweep == *name));
        }
    }
    md
}

/// One sweep's part of the report: its plots, how its reference was made, and its table.
fn sweep_section(md: &mut String, name: &str, s: &[&Row], reference: Option<&ReferenceInfo>) {
    let first = s[0];
    let geo = s.iter().any(|r| r.geometric.is_some());
    let _ = writeln!(
        md,
        "## {name} ({}, {}×{})\n\n![]({name}.png)\n",
        first.scene, first.width, first.height
    );
    if geo {
        let _ = writeln!(md, "![]({name}-geometric.png)\n");
    }
    if let Some(info) = reference {
        let _ = writeln!(md, "{}\n", reference_line(info));
    }
    let _ = write!(md, "| setting | FLIP mean |");
    if geo {
        let _ = write!(md, " geometric RMS (m) | RMS / height_scale | p99 (m) |");
    }
    let shimmer = s.iter().any(|r| r.shimmer.is_some());
    if shimmer {
        let _ = write!(md, " shimmer (reference) | excess shimmer |");
    }
    let _ = writeln!(md, " GPU ms | triangles | MiB | |");
    let _ = write!(md, "|---|---:|");
    if geo {
        let _ = write!(md, "---:|---:|---:|");
    }
    if shimmer {
        let _ = write!(md, "---:|---:|");
    }
    let _ = writeln!(md, "---:|---:|---:|---|");
    for r in s {
        let _ = write!(md, "| {} | {:.4} |", r.setting, r.flip);
        if geo {
            match (r.geometric, r.height_scale) {
                (Some(g), Some(hs)) => {
                    let _ = write!(md, " {:.4} | {:.1}% | {:.4} |", g.rms, 100.0 * g.rms / hs as f64, g.p99);
                }
                _ => {
                    let _ = write!(md, " – | – | – |");
                }
            }
        }
        if let Some((own, reference, excess)) = r.shimmer {
            let _ = write!(md, " {own:.4} ({reference:.4}) | {excess:.4} |");
        }
        let mark = match (r.pareto, r.knee) {
            (_, true) => "★ **knee**",
            (true, false) => "★",
            _ => "",
        };
        let _ = writeln!(
            md,
            " {:.2} ({:.2}–{:.2}){} | {} | {:.1} | {mark} |",
            r.timing.median_ms,
            r.timing.min_ms,
            r.timing.max_ms,
            if r.timing.noisy() { " ⚠" } else { "" },
            r.triangles,
            r.bytes as f64 / (1 << 20) as f64
        );
    }
    let _ = writeln!(md);
}
