//! `motion --plot`: heave and pitch against time, the cut transient shaded, the analysis window
//! marked and the fit (mean and three harmonics) drawn over it, its amplitude in the legend, so
//! a user sees at a glance whether the cut and the fit are right.

use crate::analysis::{Analysis, Stats};
use flume_plot::plotters::prelude::*;
use flume_plot::{FAMILY, axes, legend, register_font};
use std::path::Path;

/// The fit's value at t: mean + sum A_n cos(n omega t - phase_n).
fn model(s: &Stats, omega: f64, t: f64) -> f64 {
    s.mean
        + (0..3)
            .map(|n| s.amplitude[n] * ((n + 1) as f64 * omega * t - s.phase[n]).cos())
            .sum::<f64>()
}

struct Panel<'a> {
    title: &'a str,
    unit: &'a str,
    /// Shown value per series value (m -> mm, rad -> deg).
    scale: f64,
    y: &'a [f64],
    stats: &'a Stats,
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, flume_plot::plotters::coord::Shift>,
    t: &[f64],
    a: &Analysis,
    p: &Panel,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let (t0, t1) = (t[0], t[t.len() - 1]);
    let ys = || p.y.iter().map(|v| v * p.scale);
    let (lo, hi) = (
        ys().fold(f64::INFINITY, f64::min),
        ys().fold(f64::NEG_INFINITY, f64::max),
    );
    let pad = 0.1 * (hi - lo).max(1e-9);
    let (lo, hi) = (lo - pad, hi + pad);
    let mut chart = ChartBuilder::on(area)
        .caption(p.title, (FAMILY, 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, lo..hi)
        .map_err(e)?;
    axes(&mut chart, "time [s]", p.unit).map_err(e)?;
    let grey = RGBColor(220, 220, 220);
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(t0, lo), (a.transient_end.max(t0), hi)],
            grey.filled(),
        )))
        .map_err(e)?
        .label(format!("transient, cut at {:.3} s", a.transient_end))
        .legend(move |(x, y)| Rectangle::new([(x - 5, y - 5), (x + 5, y + 5)], grey.filled()));
    chart
        .draw_series(LineSeries::new(
            t.iter().zip(ys()).map(|(&t, y)| (t, y)),
            BLACK.stroke_width(1),
        ))
        .map_err(e)?
        .label("series")
        .legend(|(x, y)| PathElement::new([(x - 8, y), (x + 8, y)], BLACK));
    let omega = 2.0 * std::f64::consts::PI * a.f_enc;
    let red = RGBColor(210, 30, 30);
    let n = 400;
    let (w0, w1) = a.window;
    chart
        .draw_series(LineSeries::new(
            (0..=n).map(|i| {
                let t = w0 + (w1 - w0) * i as f64 / n as f64;
                (t, p.scale * model(p.stats, omega, t))
            }),
            red.stroke_width(2),
        ))
        .map_err(e)?
        .label(format!(
            "fit over {} periods: first harmonic {:.4} {}",
            a.periods,
            p.scale * p.stats.amplitude[0],
            p.unit
        ))
        .legend(move |(x, y)| PathElement::new([(x - 8, y), (x + 8, y)], red.stroke_width(2)));
    let blue = RGBColor(30, 90, 200);
    for w in [w0, w1] {
        chart
            .draw_series(LineSeries::new([(w, lo), (w, hi)], blue.stroke_width(2)))
            .map_err(e)?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft, 12).map_err(e)?;
    Ok(())
}

/// Draws heave (mm) over pitch (deg) into a PNG; the window's ends are the blue lines.
pub fn draw(
    path: &Path,
    t: &[f64],
    heave: &[f64],
    pitch: &[f64],
    a: &Analysis,
) -> Result<(), String> {
    register_font();
    let root = BitMapBackend::new(path, (1100, 760)).into_drawing_area();
    let e = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    root.fill(&WHITE).map_err(e)?;
    let (top, bottom) = root.split_vertically(380);
    panel(
        &top,
        t,
        a,
        &Panel {
            title: "Heave (CG, up positive)",
            unit: "mm",
            scale: 1e3,
            y: heave,
            stats: &a.heave,
        },
    )?;
    panel(
        &bottom,
        t,
        a,
        &Panel {
            title: "Pitch (bow up positive)",
            unit: "deg",
            scale: 180.0 / std::f64::consts::PI,
            y: pitch,
            stats: &a.pitch,
        },
    )?;
    root.present().map_err(e)?;
    Ok(())
}
