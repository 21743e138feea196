//! One plot per sweep (plotters, PNG): FLIP error against GPU time on log axes, the Pareto
//! front drawn through its points, the knee labelled; and for sweeps that measure it, the
//! geometric error against GPU time with its own front. The font is DejaVu Sans, embedded.

use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::Row;
use crate::Failure;

const W: u32 = 800;
const H: u32 = 500;

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The embedded font cannot fail to parse; if it ever did, labels would be missing.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

fn plot_err(e: impl std::fmt::Display) -> Failure {
    Failure {
        user: false,
        err: anyhow::anyhow!("cannot draw the plot: {e}"),
    }
}

/// What a plot puts on its error axis.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// FLIP mean against the reference; the front and knee are the rows' own.
    Flip,
    /// Geometric RMS in metres; rows without it are left out, and the front is this plot's.
    Geometric,
}

/// One plot's points: the rows it shows, their error values, and which are on its front and
/// its knee.
struct Points<'a> {
    rows: Vec<&'a Row>,
    err: Vec<f64>,
    pareto: Vec<bool>,
    knee: Vec<bool>,
}

impl<'a> Points<'a> {
    fn new(rows: &[&'a Row], metric: Metric) -> Self {
        let rows: Vec<&Row> = rows
            .iter()
            .copied()
            .filter(|r| metric == Metric::Flip || r.geometric.is_some())
            .collect();
        let err: Vec<f64> = rows
            .iter()
            .map(|r| match metric {
                Metric::Flip => r.flip,
                Metric::Geometric => r.geometric.map_or(f64::NAN, |g| g.rms),
            })
            .collect();
        let (pareto, knee) = match metric {
            Metric::Flip => rows.iter().map(|r| (r.pareto, r.knee)).unzip(),
            Metric::Geometric => {
                let pts: Vec<(f64, f64)> = rows.iter().zip(&err).map(|(r, &e)| (e, r.timing.median_ms)).collect();
                (tessera::accuracy::pareto(&pts), vec![false; rows.len()])
            }
        };
        Points {
            rows,
            err,
            pareto,
            knee,
        }
    }
}

/// Axis labels: a log10 value written as the value itself.
fn log_label(v: &f64) -> String {
    let x = 10f64.powf(*v);
    if x >= 10.0 {
        format!("{x:.0}")
    } else if x >= 1.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.3}")
    }
}

/// Each point's setting beside it, the knee's larger and named.
fn draw_labels(
    chart: &mut ChartContext<'_, BitMapBackend<'_>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    rows: &[&Row],
    knee: &[bool],
    ms: &[f64],
    err: &[f64],
) -> Result<(), Failure> {
    for ((r, &is_knee), (&x, &y)) in rows.iter().zip(knee).zip(ms.iter().zip(err)) {
        let label = if is_knee {
            format!("knee: {}", r.setting)
        } else {
            r.setting.clone()
        };
        let style = if is_knee {
            ("sans-serif", 15).into_font().color(&BLACK)
        } else {
            ("sans-serif", 11).into_font().color(&BLACK.mix(0.7))
        };
        chart
            .draw_series(std::iter::once(Text::new(label, (x, y), style)))
            .map_err(plot_err)?;
    }
    Ok(())
}

/// The PNG bytes of `name`'s plot of `metric`.
pub fn plot(name: &str, rows: &[&Row], metric: Metric) -> Result<Vec<u8>, Failure> {
    register_font();
    let Points {
        rows,
        err: values,
        pareto,
        knee,
    } = Points::new(rows, metric);
    let mut buf = vec![0u8; (W * H * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        // Log axes drawn as log10 values on linear axes, labelled with the values themselves, so
        // that narrow ranges (less than a decade) still get ticks.
        let ms: Vec<f64> = rows.iter().map(|r| r.timing.median_ms.max(1e-3).log10()).collect();
        let err: Vec<f64> = values.iter().map(|v| v.max(1e-4).log10()).collect();
        let span = |v: &[f64]| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let pad = ((hi - lo) * 0.12).max(0.05);
            (lo - pad)..(hi + pad)
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(
                match metric {
                    Metric::Flip => format!("{name}: error against GPU time"),
                    Metric::Geometric => format!("{name}: geometric error against GPU time"),
                },
                ("sans-serif", 22),
            )
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d(span(&ms), span(&err))
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("GPU ms (median, log scale)")
            .y_desc(match metric {
                Metric::Flip => "FLIP mean vs reference (log scale)",
                Metric::Geometric => "geometric RMS, m (log scale)",
            })
            .x_label_formatter(&log_label)
            .y_label_formatter(&log_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(plot_err)?;
        chart
            .draw_series(
                pareto.iter().zip(ms.iter().zip(&err)).map(|(&on, (&x, &y))| {
                    Circle::new((x, y), 4, if on { RED.filled() } else { BLUE.mix(0.6).filled() })
                }),
            )
            .map_err(plot_err)?;
        let mut front: Vec<(f64, f64)> = pareto
            .iter()
            .zip(ms.iter().zip(&err))
            .filter(|(&on, _)| on)
            .map(|(_, (&x, &y))| (x, y))
            .collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart
            .draw_series(LineSeries::new(front, RED.stroke_width(2)))
            .map_err(plot_err)?;
        draw_labels(&mut chart, &rows, &knee, &ms, &err)?;
        root.present().map_err(plot_err)?;
    }
    let img = image::RgbImage::from_raw(W, H, buf).expect("sized");
    crate::output::encode_png(&image::DynamicImage::ImageRgb8(img)).map_err(Failure::from)
}
