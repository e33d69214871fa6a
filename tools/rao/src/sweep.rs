//! `rao sweep`: runs of one flume case at several resolutions, the wave's error against what each
//! cost in time (`make sweep-flume2d`).

use crate::plot::{FAMILY, axes, legend, register_font};
use anyhow::{Context, Result, bail};
use flume_schema::csvio::{Quantities, Table};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// rao sweep: the wave's error against wall time, over runs of one flume case.
///
/// Reads each RUN's waves_summary.csv and waves.csv (`rao waves`) and summary.csv (gencase: dp,
/// coefh), and tabulates per run: dp, coefh, particles per wave height, particles, wall time,
/// particle-steps per second and their product (the work, which another job on the cores does not
/// change, where the wall time doubles), the first harmonic's error at the gauge nearest one wavelength from
/// the inlet and the worst over all gauges, the worst period error and drift. With --plot, the
/// two errors against wall time, each point named by its dp and coefh: what accuracy costs.
///
/// Example:
///   rao sweep runs/sweep/*/flume2d_case3 -o runs/sweep/flume2d_case3.csv --plot runs/sweep/flume2d_case3.png
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct SweepArgs {
    /// Run folders (each analysed by `rao waves`).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// CSV output.
    #[arg(short, long, default_value = "sweep.csv")]
    pub output: PathBuf,
    /// Also draw the errors against wall time as a PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// One run of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    pub run: String,
    pub dp: f64,
    pub coefh: f64,
    pub particles_per_height: f64,
    pub particles: f64,
    pub wall_time: f64,
    pub rate: f64,
    /// |error| [%] of the first harmonic at the gauge nearest one wavelength, and the worst.
    pub one_wavelength: f64,
    pub worst: f64,
    pub period: f64,
    pub drift: f64,
}

fn point(run: &Path) -> Result<Point> {
    let q = |f: &str| -> Result<Quantities> { Ok(Quantities::read(&run.join(f))?) };
    let (ws, s) = (q("waves_summary.csv")?, q("summary.csv")?);
    let num = |q: &Quantities, k: &str| -> Result<f64> {
        q.f64(k)?
            .with_context(|| format!("{}: no {k} (run rao waves on it first)", q.path))
    };
    let w = Table::read(&run.join("waves.csv"))?;
    let lam = w.f64_column("from_inlet_lambda")?;
    let err = w.f64_column("amplitude_error_pct")?;
    let k = (0..lam.len())
        .min_by(|&a, &b| (lam[a] - 1.0).abs().total_cmp(&(lam[b] - 1.0).abs()))
        .with_context(|| format!("{}: no gauge", w.path))?;
    let dp = num(&s, "dp_m")?;
    Ok(Point {
        run: run.display().to_string(),
        dp,
        coefh: num(&s, "coefh")?,
        particles_per_height: num(&ws, "wave_height_m")? / dp,
        particles: num(&ws, "particles")?,
        wall_time: num(&ws, "wall_time_s")?,
        rate: num(&ws, "particle_steps_per_s")?,
        one_wavelength: err[k].abs(),
        worst: num(&ws, "worst_amplitude_error_pct")?,
        period: num(&ws, "worst_period_error_pct")?,
        drift: num(&ws, "worst_drift_pct_of_h")?,
    })
}

fn draw(path: &Path, pts: &[Point]) -> Result<(), String> {
    register_font();
    let e = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let minutes = |p: &Point| p.wall_time / 60.0;
    let xmax = pts.iter().map(minutes).fold(0.0, f64::max) * 1.15;
    let ymax = pts
        .iter()
        .map(|p| p.worst.max(p.one_wavelength))
        .fold(0.0, f64::max)
        .max(5.0)
        * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Flume wave error against wall time (first harmonic vs H/2)",
            (FAMILY, 18),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..xmax, 0.0..ymax)
        .map_err(e)?;
    axes(&mut chart, "wall time [min]", "|error| [%]").map_err(e)?;
    let one: Vec<(f64, f64)> = pts.iter().map(|p| (minutes(p), p.one_wavelength)).collect();
    let worst: Vec<(f64, f64)> = pts.iter().map(|p| (minutes(p), p.worst)).collect();
    chart
        .draw_series(one.iter().map(|&c| Circle::new(c, 6, BLUE.filled())))
        .map_err(e)?
        .label("one wavelength from the inlet")
        .legend(|(x, y)| Circle::new((x + 10, y), 6, BLUE.filled()));
    chart
        .draw_series(
            worst
                .iter()
                .map(|&c| TriangleMarker::new(c, 7, RED.filled())),
        )
        .map_err(e)?
        .label("worst gauge")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 7, RED.filled()));
    chart
        .draw_series(pts.iter().map(|p| {
            Text::new(
                format!("dp {} c {}", p.dp, p.coefh),
                (minutes(p), p.one_wavelength),
                (FAMILY, 13).into_font(),
            )
        }))
        .map_err(e)?;
    legend(&mut chart, SeriesLabelPosition::UpperRight, 13).map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

pub fn run(args: &SweepArgs) -> Result<()> {
    let pts: Vec<Point> = args
        .runs
        .iter()
        .map(|r| point(r).with_context(|| format!("run {}", r.display())))
        .collect::<Result<_>>()?;
    if pts.is_empty() {
        bail!("no runs");
    }
    flume_schema::atomic::write_atomic(&args.output, |o| {
        writeln!(
            o,
            "run,dp_m,coefh,particles_per_height,particles,wall_time_s,particle_steps_per_s,particle_steps,one_wavelength_error_pct,worst_amplitude_error_pct,worst_period_error_pct,worst_drift_pct_of_h"
        )?;
        for p in &pts {
            writeln!(
                o,
                "{},{},{},{},{},{},{},{},{},{},{},{}",
                p.run,
                p.dp,
                p.coefh,
                p.particles_per_height,
                p.particles,
                p.wall_time,
                p.rate,
                p.rate * p.wall_time,
                p.one_wavelength,
                p.worst,
                p.period,
                p.drift
            )?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", args.output.display()))?;
    for p in &pts {
        eprintln!(
            "rao sweep: dp {} coefh {} (H/dp {:.1}): {:.1} % at one wavelength, worst {:.1} %, {:.0} s wall ({:.2e} particle-steps/s)",
            p.dp, p.coefh, p.particles_per_height, p.one_wavelength, p.worst, p.wall_time, p.rate
        );
    }
    if let Some(path) = &args.plot {
        draw(path, &pts).map_err(anyhow::Error::msg)?;
    }
    eprintln!("rao sweep: {} runs -> {}", pts.len(), args.output.display());
    Ok(())
}
