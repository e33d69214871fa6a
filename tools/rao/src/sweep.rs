//! `rao sweep`: runs of one case at several resolutions, their error against what each cost in
//! time: a flume's wave (`make sweep-flume2d`) or a seakeeping case's RAO (`make sweep`).

use crate::plot::{FAMILY, axes, legend, register_font};
use crate::table::{self, Amplitude};
use anyhow::{Context, Result, bail};
use flume_schema::csvio::{Quantities, Table};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// rao sweep: the error against wall time, over runs of one case.
///
/// Reads each RUN's summary.csv (gencase: dp, coefh) and tabulates per run: dp, coefh, particles
/// per wave height, particles, wall time, particle-steps per second and their product (the work,
/// which another job on the cores does not change, where the wall time doubles), and its error:
///   a flume (runs with waves_summary.csv and waves.csv, from `rao waves`): the first harmonic's
///     error at the gauge nearest one wavelength from the inlet and the worst over all gauges,
///     the worst period error and drift;
///   a seakeeping case (runs with motion.csv, wave.csv and run.csv, as `rao` reads them): the
///     heave and pitch RAO and their error against the experiment (Table 4), the encounter
///     periods motion fitted and the simulated time (run.csv). The wall time of a run started
///     from calm water (sph --start-from) counts the calm water's too: the cost of that case
///     alone.
/// With --plot, the two errors against wall time, each point named by its dp and coefh: what
/// accuracy costs.
///
/// Example:
///   rao sweep runs/sweep/*/flume2d_case3 -o runs/sweep/flume2d_case3.csv --plot runs/sweep/flume2d_case3.png
///   rao sweep runs/sweep/case3/*/case3 -o runs/sweep/case3/sweep.csv --plot runs/sweep/case3/sweep.png
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct SweepArgs {
    /// Run folders: all of a flume (analysed by `rao waves`) or all of a seakeeping case
    /// (with motion.csv).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// CSV output.
    #[arg(short, long, default_value = "sweep.csv")]
    pub output: PathBuf,
    /// Also draw the errors against wall time as a PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// What a sweep measures: a flume's wave or a seakeeping case's RAO.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Waves,
    Rao,
}

impl Kind {
    fn of(run: &Path) -> Kind {
        if run.join("motion.csv").exists() {
            Kind::Rao
        } else {
            Kind::Waves
        }
    }
    /// The plot's title and the names of the two errors drawn.
    fn titles(self) -> (&'static str, [&'static str; 2]) {
        match self {
            Kind::Waves => (
                "Flume wave error against wall time (first harmonic vs H/2)",
                ["one wavelength from the inlet", "worst gauge"],
            ),
            Kind::Rao => (
                "RAO error against wall time (against the experiment, Table 4)",
                ["heave RAO", "pitch RAO"],
            ),
        }
    }
    /// The CSV columns after the cost's.
    fn columns(self) -> &'static str {
        match self {
            Kind::Waves => {
                "one_wavelength_error_pct,worst_amplitude_error_pct,worst_period_error_pct,worst_drift_pct_of_h"
            }
            Kind::Rao => {
                "case,heave_rao,heave_err_pct,pitch_rao,pitch_err_pct,periods_fitted,simulated_time_s"
            }
        }
    }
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
    /// The two |errors| [%] drawn: of the first harmonic at the gauge nearest one wavelength and
    /// the worst (a flume), or of the heave and the pitch RAO (a seakeeping case).
    pub errors: [f64; 2],
    /// The CSV cells after the cost's, as `Kind::columns` names them.
    pub cells: Vec<String>,
}

fn num(q: &Quantities, k: &str) -> Result<f64> {
    q.f64(k)?
        .with_context(|| format!("{}: no {k} (run rao waves on it first)", q.path))
}

fn waves_point(run: &Path, s: &Quantities) -> Result<Point> {
    let ws = Quantities::read(&run.join("waves_summary.csv"))?;
    let w = Table::read(&run.join("waves.csv"))?;
    let lam = w.f64_column("from_inlet_lambda")?;
    let err = w.f64_column("amplitude_error_pct")?;
    let k = (0..lam.len())
        .min_by(|&a, &b| (lam[a] - 1.0).abs().total_cmp(&(lam[b] - 1.0).abs()))
        .with_context(|| format!("{}: no gauge", w.path))?;
    let dp = num(s, "dp_m")?;
    let (worst, period, drift) = (
        num(&ws, "worst_amplitude_error_pct")?,
        num(&ws, "worst_period_error_pct")?,
        num(&ws, "worst_drift_pct_of_h")?,
    );
    Ok(Point {
        run: run.display().to_string(),
        dp,
        coefh: num(s, "coefh")?,
        particles_per_height: num(&ws, "wave_height_m")? / dp,
        particles: num(&ws, "particles")?,
        wall_time: num(&ws, "wall_time_s")?,
        rate: num(&ws, "particle_steps_per_s")?,
        errors: [err[k].abs(), worst],
        cells: [err[k].abs(), worst, period, drift]
            .iter()
            .map(|v| v.to_string())
            .collect(),
    })
}

fn rao_point(run: &Path, s: &Quantities) -> Result<Point> {
    let row = table::assemble(vec![table::read_run(run, Amplitude::FirstHarmonic, true)?])?
        .into_iter()
        .find(|r| r.cost.is_some())
        .with_context(|| format!("{}: no run.csv", run.display()))?;
    let missing = |what: &str| format!("{}: no {what}", run.display());
    let cost = row.cost.expect("found by its cost");
    let (he, pe) = (
        row.heave_err_pct().with_context(|| {
            missing("heave RAO against the experiment (a case of Table 4 with motion.csv)")
        })?,
        row.pitch_err_pct().with_context(|| missing("pitch RAO"))?,
    );
    let dp = num(s, "dp_m")?;
    let get = |v: Option<f64>, what: &str| v.with_context(|| missing(what));
    // How long each run ran and how many periods its RAO is over (wall times of runs of
    // another length are not on one footing): empty where an older file has none.
    let cell = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    Ok(Point {
        run: run.display().to_string(),
        dp,
        coefh: num(s, "coefh")?,
        particles_per_height: get(row.wave_height, "wave height")? / dp,
        particles: get(cost.particles, "particles in run.csv")?,
        wall_time: get(cost.wall_time_s, "wall_time_s in run.csv")?,
        rate: get(cost.particle_steps_per_s, "particle_steps_per_s in run.csv")?,
        errors: [he.abs(), pe.abs()],
        cells: vec![
            row.case.clone(),
            cell(row.heave_rao()),
            he.to_string(),
            cell(row.pitch_rao()),
            pe.to_string(),
            cell(row.periods),
            cell(cost.simulated_time_s),
        ],
    })
}

fn point(run: &Path, kind: Kind) -> Result<Point> {
    let s = Quantities::read(&run.join("summary.csv"))?;
    match kind {
        Kind::Waves => waves_point(run, &s),
        Kind::Rao => rao_point(run, &s),
    }
}

fn draw(path: &Path, pts: &[Point], kind: Kind) -> Result<(), String> {
    let (title, names) = kind.titles();
    register_font();
    let e = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let minutes = |p: &Point| p.wall_time / 60.0;
    let xmax = pts.iter().map(minutes).fold(0.0, f64::max) * 1.15;
    let ymax = pts
        .iter()
        .map(|p| p.errors[0].max(p.errors[1]))
        .fold(0.0, f64::max)
        .max(5.0)
        * 1.15;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FAMILY, 18))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..xmax, 0.0..ymax)
        .map_err(e)?;
    axes(&mut chart, "wall time [min]", "|error| [%]").map_err(e)?;
    let one: Vec<(f64, f64)> = pts.iter().map(|p| (minutes(p), p.errors[0])).collect();
    let worst: Vec<(f64, f64)> = pts.iter().map(|p| (minutes(p), p.errors[1])).collect();
    chart
        .draw_series(one.iter().map(|&c| Circle::new(c, 6, BLUE.filled())))
        .map_err(e)?
        .label(names[0])
        .legend(|(x, y)| Circle::new((x + 10, y), 6, BLUE.filled()));
    chart
        .draw_series(
            worst
                .iter()
                .map(|&c| TriangleMarker::new(c, 7, RED.filled())),
        )
        .map_err(e)?
        .label(names[1])
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 7, RED.filled()));
    chart
        .draw_series(pts.iter().map(|p| {
            // Beside the point, clear of its marker.
            EmptyElement::at((minutes(p), p.errors[0]))
                + Text::new(
                    format!("dp {} c {}", p.dp, p.coefh),
                    (9, -6),
                    (FAMILY, 13).into_font(),
                )
        }))
        .map_err(e)?;
    legend(&mut chart, SeriesLabelPosition::UpperRight, 13).map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

pub fn run(args: &SweepArgs) -> Result<()> {
    let kind = Kind::of(&args.runs[0]);
    if let Some(other) = args.runs.iter().find(|r| Kind::of(r) != kind) {
        bail!(
            "{} and {}: one sweep is of one kind, all seakeeping runs (with motion.csv) or all flume runs (without)",
            args.runs[0].display(),
            other.display()
        );
    }
    let pts: Vec<Point> = args
        .runs
        .iter()
        .map(|r| point(r, kind).with_context(|| format!("run {}", r.display())))
        .collect::<Result<_>>()?;
    flume_schema::atomic::write_atomic(&args.output, |o| {
        writeln!(
            o,
            "run,dp_m,coefh,particles_per_height,particles,wall_time_s,particle_steps_per_s,particle_steps,{}",
            kind.columns()
        )?;
        for p in &pts {
            writeln!(
                o,
                "{},{},{},{},{},{},{},{},{}",
                p.run,
                p.dp,
                p.coefh,
                p.particles_per_height,
                p.particles,
                p.wall_time,
                p.rate,
                p.rate * p.wall_time,
                p.cells.join(",")
            )?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", args.output.display()))?;
    let names = kind.titles().1;
    for p in &pts {
        eprintln!(
            "rao sweep: dp {} coefh {} (H/dp {:.1}): {} {:.1} %, {} {:.1} %, {:.0} s wall ({:.2e} particle-steps/s)",
            p.dp,
            p.coefh,
            p.particles_per_height,
            names[0],
            p.errors[0],
            names[1],
            p.errors[1],
            p.wall_time,
            p.rate
        );
    }
    if let Some(path) = &args.plot {
        draw(path, &pts, kind).map_err(anyhow::Error::msg)?;
    }
    eprintln!("rao sweep: {} runs -> {}", pts.len(), args.output.display());
    Ok(())
}
