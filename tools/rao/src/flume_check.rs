//! `rao flume-check`: the undisturbed near-field flume against the wave and current it was
//! given, at the hull's CG, for each case (make flume-check; docs/near_field.md).

use anyhow::{Context, Result, bail};
use flume_schema::atomic::write_atomic;
use flume_schema::csvio::{Quantities, Table};
use std::path::PathBuf;

/// rao flume-check: does the near field carry the paper's wave to the hull?
///
/// Reads each RUN's waves.csv and waves_summary.csv (rao waves RUN --case CASE, on a near field
/// written by `gencase near-field --no-hull`) and compares, at the elevation gauge --gauge (the
/// CG's x on the centre plane), the first harmonic with H/2 and its phase with the linear
/// theory's there, and at the velocity gauge --current (under the CG at the keel's depth) the
/// mean current with U0, over the window rao waves fitted (at least --min-periods encounter
/// periods). Bounds: amplitude within --amplitude-tol (3 %), phase within --phase-tol (5 deg),
/// current within --current-tol (2 %). Writes the table (-o, CSV, and --md) with the run's cost,
/// and fails if a case is outside a bound.
///
/// Example:
///   rao flume-check runs/flume_check/case1_nohull runs/flume_check/case3_nohull
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct FlumeCheckArgs {
    /// Run folders analysed by rao waves.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// The elevation gauge at the hull's CG.
    #[arg(long, default_value = "cg")]
    pub gauge: String,
    /// The velocity gauge under it.
    #[arg(long, default_value = "cg_current")]
    pub current: String,
    #[arg(long, default_value_t = 3.0)]
    pub amplitude_tol: f64,
    #[arg(long, default_value_t = 5.0)]
    pub phase_tol: f64,
    #[arg(long, default_value_t = 2.0)]
    pub current_tol: f64,
    #[arg(long, default_value_t = 5)]
    pub min_periods: usize,
    /// Output CSV.
    #[arg(short, long, default_value = "flume_check.csv")]
    pub output: PathBuf,
    /// The same table as Markdown.
    #[arg(long)]
    pub md: Option<PathBuf>,
}

/// One case's row.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckRow {
    pub run: String,
    pub periods: usize,
    pub amplitude_error_pct: f64,
    pub phase_error_deg: f64,
    pub current_error_pct: f64,
    pub particles: String,
    pub wall_time_s: String,
    pub pass: bool,
}

pub fn check_run(a: &FlumeCheckArgs, run: &std::path::Path) -> Result<CheckRow> {
    let t = Table::read(&run.join("waves.csv"))?;
    let names = t.str_column("gauge")?;
    let i = names.iter().position(|n| *n == a.gauge).with_context(|| {
        format!(
            "{}: no gauge {:?} (gauges: {})",
            t.path,
            a.gauge,
            names.join(", ")
        )
    })?;
    let amp = t.f64_column("amplitude_error_pct")?[i];
    let phase = t.f64_column("phase_error_deg")?[i];
    let s = Quantities::read(&run.join("waves_summary.csv"))?;
    let key = format!("current_{}_error_pct", a.current);
    let current = s
        .f64(&key)?
        .with_context(|| format!("{}: no {key} (no velocity gauge {:?}?)", s.path, a.current))?;
    let periods = s.f64("periods")?.unwrap_or(0.0) as usize;
    let text = |k: &str| s.get(k).unwrap_or("").to_string();
    let pass = periods >= a.min_periods
        && amp.abs() <= a.amplitude_tol
        && phase.abs() <= a.phase_tol
        && current.abs() <= a.current_tol;
    Ok(CheckRow {
        run: run.display().to_string(),
        periods,
        amplitude_error_pct: amp,
        phase_error_deg: phase,
        current_error_pct: current,
        particles: text("particles"),
        wall_time_s: text("wall_time_s"),
        pass,
    })
}

pub fn run(a: &FlumeCheckArgs) -> Result<()> {
    let rows: Vec<CheckRow> = a
        .runs
        .iter()
        .map(|r| check_run(a, r))
        .collect::<Result<_>>()?;
    write_atomic(&a.output, |o| {
        writeln!(
            o,
            "run,periods,amplitude_error_pct,phase_error_deg,current_error_pct,particles,wall_time_s,pass"
        )?;
        for r in &rows {
            writeln!(
                o,
                "{},{},{:.3},{:.3},{:.3},{},{},{}",
                r.run,
                r.periods,
                r.amplitude_error_pct,
                r.phase_error_deg,
                r.current_error_pct,
                r.particles,
                r.wall_time_s,
                r.pass
            )?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", a.output.display()))?;
    if let Some(md) = &a.md {
        write_atomic(md, |o| {
            writeln!(
                o,
                "| run | periods | amplitude error at the CG | phase error | current error | particles | wall time | within bounds |"
            )?;
            writeln!(o, "| --- | --- | --- | --- | --- | --- | --- | --- |")?;
            for r in &rows {
                writeln!(
                    o,
                    "| {} | {} | {:+.2} % | {:+.2} deg | {:+.2} % | {} | {} s | {} |",
                    r.run,
                    r.periods,
                    r.amplitude_error_pct,
                    r.phase_error_deg,
                    r.current_error_pct,
                    r.particles,
                    r.wall_time_s,
                    if r.pass { "yes" } else { "no" }
                )?;
            }
            Ok(())
        })
        .with_context(|| format!("writing {}", md.display()))?;
    }
    for r in &rows {
        eprintln!(
            "rao flume-check: {}: amplitude {:+.2} % (bound {}), phase {:+.2} deg (bound {}), current {:+.2} % (bound {}), {} periods: {}",
            r.run,
            r.amplitude_error_pct,
            a.amplitude_tol,
            r.phase_error_deg,
            a.phase_tol,
            r.current_error_pct,
            a.current_tol,
            r.periods,
            if r.pass { "ok" } else { "OUTSIDE" }
        );
    }
    let failed: Vec<&str> = rows
        .iter()
        .filter(|r| !r.pass)
        .map(|r| r.run.as_str())
        .collect();
    if !failed.is_empty() {
        bail!(
            "{} of {} runs outside the flume check's bounds: {} (table in {})",
            failed.len(),
            rows.len(),
            failed.join(", "),
            a.output.display()
        );
    }
    Ok(())
}
