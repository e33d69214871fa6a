//! `rao cost`: where a run's time went, from its run.csv (the solver's timers: the neighbour
//! list, the pair loop, mDBC, the integration, each effect, output), as a bar chart.

use crate::plot::{FAMILY, axes, register_font};
use anyhow::{Context, Result, bail};
use flume_schema::csvio::Table;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// rao cost: a run's wall time by part of the step, as a bar chart (cost.png).
///
/// Reads RUN/run.csv and draws each part's seconds (its `time_<part>_s` columns) with its
/// share of the wall time, under the run's particles, steps and particle-steps per second.
/// The sweep's error against wall time is `rao sweep`.
///
/// Example:
///   rao cost runs/preview/dp0.05/case1            # writes runs/preview/dp0.05/case1/cost.png
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct CostArgs {
    /// Run folder (with run.csv).
    pub run: PathBuf,
    /// The PNG; default RUN/cost.png.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// A run's parts and their seconds, in run.csv's order.
pub fn parts(t: &Table) -> Result<Vec<(String, f64)>> {
    let mut out = Vec::new();
    for name in &t.header {
        if let Some(part) = name
            .strip_prefix("time_")
            .and_then(|n| n.strip_suffix("_s"))
        {
            let v = t.f64_column(name)?;
            let s = *v.first().with_context(|| format!("{}: no row", t.path))?;
            // An effect's detail in brackets (its zones, its gauges) is run.csv's, not the bar's.
            let short = part.split('(').next().unwrap_or(part).trim_end();
            out.push((short.replace('_', " "), s));
        }
    }
    Ok(out)
}

fn draw(path: &Path, title: &str, parts: &[(String, f64)], wall: f64) -> Result<(), String> {
    register_font();
    let e = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let height = 140 + 34 * parts.len() as u32;
    let root = BitMapBackend::new(path, (1000, height)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let (left_pad, right) = root.split_horizontally(330);
    let max = parts.iter().map(|p| p.1).fold(0.0, f64::max).max(1e-9) * 1.25;
    let n = parts.len() as f64;
    let mut chart = ChartBuilder::on(&right)
        .caption(title, (FAMILY, 16))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(0)
        .build_cartesian_2d(0.0..max, 0.0..n)
        .map_err(e)?;
    axes(&mut chart, "wall time [s]", "").map_err(e)?;
    let blue = RGBColor(30, 90, 200);
    for (k, (name, secs)) in parts.iter().enumerate() {
        let y = n - k as f64 - 0.5;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, y - 0.35), (*secs, y + 0.35)],
                blue.filled(),
            )))
            .map_err(e)?;
        let share = if wall > 0.0 { 100.0 * secs / wall } else { 0.0 };
        chart
            .draw_series(std::iter::once(Text::new(
                format!(" {secs:.1} s ({share:.1} %)"),
                (*secs, y + 0.15),
                (FAMILY, 13).into_font(),
            )))
            .map_err(e)?;
        // The part's name, right-aligned to the chart on the left pad.
        let (_, mid) = chart.backend_coord(&(0.0, y));
        left_pad
            .draw(&Text::new(
                name.clone(),
                (10, mid - 8),
                (FAMILY, 14).into_font(),
            ))
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

pub fn run(args: &CostArgs) -> Result<()> {
    let t = Table::read(&args.run.join("run.csv"))?;
    let parts = parts(&t)?;
    if parts.is_empty() {
        bail!(
            "{}: no time_<part>_s columns (not a run.csv of sph?)",
            t.path
        );
    }
    let first = |c: &str| -> Result<f64> {
        t.f64_column(c)?
            .first()
            .copied()
            .with_context(|| format!("{}: no row", t.path))
    };
    let case = t
        .str_column("case")
        .ok()
        .and_then(|c| c.first().cloned())
        .unwrap_or_default();
    let wall = first("wall_time_s")?;
    let title = format!(
        "{case}: {:.0} particles, {:.0} steps, {wall:.0} s wall, {:.3e} particle-steps/s",
        first("particles")?,
        first("steps")?,
        first("particle_steps_per_s")?
    );
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| args.run.join("cost.png"));
    flume_schema::atomic::write_path_atomic(&out, |tmp| {
        draw(tmp, &title, &parts, wall).map_err(anyhow::Error::msg)
    })
    .with_context(|| format!("writing {}", out.display()))?;
    for (name, secs) in &parts {
        eprintln!(
            "rao cost: {name:<48} {secs:>10.1} s {:>6.1} %",
            100.0 * secs / wall.max(1e-12)
        );
    }
    eprintln!("rao cost: -> {}", out.display());
    Ok(())
}
