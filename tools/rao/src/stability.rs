//! `rao stability`: the stability suite's runs in one table (`make stability`): how each run
//! ended, what its checks saw (sph's checks.csv) and each scene's loads.

use anyhow::{Context, Result, bail};
use flume_schema::csvio::Table;
use std::path::{Path, PathBuf};

/// rao stability: the stability suite's runs in one table.
///
/// Reads each RUN's run.csv (status, steps, particles, wall time, speed), checks.csv (sph's
/// [checks]: count, mass, particles lost, energy), body_*.csv and gauges.csv, and writes a row
/// per run: the status; the fluid's count against its start (lowest and highest, %); particles
/// lost; the worst relative mass error; the energy's highest rise as a share of the rise its
/// check allows (%, empty without the energy check) and its end as a share of its start; the
/// largest vertical force of the fluid on a body and when; the largest distance of a body's
/// heave from 0 (its rest where the case starts it from its rest) averaged over the last tenth of
/// the run; the largest pressure of a pressure gauge and when its gauge first got wet. A run that
/// did not complete fails the command (after the table is written), so `make stability` stops.
///
/// Example:
///   rao stability runs/stability/* -o runs/stability/stability.csv --md runs/stability/stability.md
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct StabilityArgs {
    /// Run folders.
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// CSV output.
    #[arg(short, long, default_value = "stability.csv")]
    pub output: PathBuf,
    /// Also a Markdown table.
    #[arg(long)]
    pub md: Option<PathBuf>,
}

/// One run's line.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Line {
    pub run: String,
    pub status: String,
    pub simulated: f64,
    pub steps: f64,
    pub particles: f64,
    pub wall: f64,
    pub rate: f64,
    pub fluid_min_pct: f64,
    pub fluid_max_pct: f64,
    pub lost: f64,
    pub mass_error: f64,
    /// Highest (E - E0) / (bound - E0) [%] and E_end / E0 [%]; NaN without the energy check.
    pub energy_rise: f64,
    pub energy_end: f64,
    pub peak_fz: f64,
    pub peak_fz_time: f64,
    pub rest_heave: f64,
    pub peak_pressure: f64,
    pub first_wet: f64,
}

const HEADER: [&str; 18] = [
    "run",
    "status",
    "simulated_s",
    "steps",
    "particles",
    "wall_time_s",
    "particle_steps_per_s",
    "fluid_min_pct",
    "fluid_max_pct",
    "lost",
    "worst_mass_error",
    "energy_rise_of_allowed_pct",
    "energy_end_pct",
    "peak_body_fz_n",
    "peak_body_fz_time_s",
    "rest_heave_m",
    "peak_pressure_pa",
    "first_wet_s",
];

impl Line {
    fn cells(&self) -> Vec<String> {
        let f = |v: f64| {
            if v.is_finite() {
                format!("{v}")
            } else {
                String::new()
            }
        };
        let mut c = vec![self.run.clone(), self.status.clone()];
        c.extend(
            [
                self.simulated,
                self.steps,
                self.particles,
                self.wall,
                self.rate,
                self.fluid_min_pct,
                self.fluid_max_pct,
                self.lost,
                self.mass_error,
                self.energy_rise,
                self.energy_end,
                self.peak_fz,
                self.peak_fz_time,
                self.rest_heave,
                self.peak_pressure,
                self.first_wet,
            ]
            .map(f),
        );
        c
    }
}

/// v above m, or m not yet set (NaN).
fn above(v: f64, m: f64) -> bool {
    m.is_nan() || v > m
}

fn max_at(t: &[f64], v: &[f64]) -> (f64, f64) {
    v.iter().zip(t).filter(|(v, _)| v.is_finite()).fold(
        (f64::NAN, f64::NAN),
        |(m, at), (&v, &ti)| {
            if above(v, m) { (v, ti) } else { (m, at) }
        },
    )
}

pub fn line(run: &Path) -> Result<Line> {
    let log = Table::read(&run.join("run.csv"))?;
    let first = |c: &str| -> Result<f64> { Ok(log.f64_column(c)?[0]) };
    let mut l = Line {
        run: run.display().to_string(),
        status: log.str_column("status")?[0].clone(),
        simulated: first("simulated_time_s")?,
        steps: first("steps")?,
        particles: first("particles")?,
        wall: first("wall_time_s")?,
        rate: first("particle_steps_per_s")?,
        energy_rise: f64::NAN,
        energy_end: f64::NAN,
        peak_fz: f64::NAN,
        peak_fz_time: f64::NAN,
        rest_heave: f64::NAN,
        peak_pressure: f64::NAN,
        first_wet: f64::NAN,
        ..Line::default()
    };
    let path = run.join("checks.csv");
    let c = Table::read(&path).with_context(|| "the case has no [checks]".to_string())?;
    let fluid = c.f64_column("fluid_phase")?;
    let pct = |v: f64| 100.0 * (v / fluid[0] - 1.0);
    l.fluid_min_pct = pct(fluid.iter().cloned().fold(f64::MAX, f64::min));
    l.fluid_max_pct = pct(fluid.iter().cloned().fold(f64::MIN, f64::max));
    l.lost = *c.f64_column("lost")?.last().unwrap_or(&0.0);
    let (m, me) = (c.f64_column("mass_kg")?, c.f64_column("mass_expected_kg")?);
    l.mass_error = m
        .iter()
        .zip(&me)
        .map(|(a, b)| (a - b).abs() / b.abs().max(f64::MIN_POSITIVE))
        .fold(0.0, f64::max);
    if c.has_column("energy_j") {
        let (e, b) = (c.f64_column("energy_j")?, c.f64_column("energy_bound_j")?);
        let allowed = b[0] - e[0];
        l.energy_rise = 100.0 * e.iter().map(|v| v - e[0]).fold(0.0, f64::max) / allowed;
        l.energy_end = 100.0 * e[e.len() - 1] / e[0];
    }
    let mut bodies: Vec<PathBuf> = std::fs::read_dir(run)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("body_") && n.ends_with(".csv"))
        })
        .collect();
    bodies.sort();
    for b in &bodies {
        let t = Table::read(b)?;
        let (time, fz, z) = (
            t.f64_column_nan("time_s")?,
            t.f64_column_nan("fz_n")?,
            t.f64_column_nan("z_m")?,
        );
        let (peak, at) = max_at(&time, &fz);
        if above(peak, l.peak_fz) {
            (l.peak_fz, l.peak_fz_time) = (peak, at);
        }
        let end = time.last().copied().unwrap_or(0.0);
        let late: Vec<f64> = (0..time.len())
            .filter(|&i| time[i] >= 0.9 * end)
            .map(|i| z[i])
            .collect();
        if !late.is_empty() {
            let mean = late.iter().sum::<f64>() / late.len() as f64;
            if above(mean.abs(), l.rest_heave.abs()) {
                l.rest_heave = mean;
            }
        }
    }
    let gauges = run.join("gauges.csv");
    if gauges.exists() {
        let g = Table::read(&gauges)?;
        let time = g.f64_column_nan("time_s")?;
        for name in g.header.iter().filter(|h| h.ends_with("_p_pa")) {
            let p = g.f64_column_nan(name)?;
            let (peak, _) = max_at(&time, &p);
            if above(peak, l.peak_pressure) {
                l.peak_pressure = peak;
                l.first_wet = p
                    .iter()
                    .position(|v| v.is_finite() && *v > 0.0)
                    .map_or(f64::NAN, |i| time[i]);
            }
        }
    }
    Ok(l)
}

pub fn run(args: &StabilityArgs) -> Result<()> {
    let lines: Vec<Line> = args
        .runs
        .iter()
        .map(|r| line(r).with_context(|| format!("run {}", r.display())))
        .collect::<Result<_>>()?;
    flume_schema::atomic::write_atomic(&args.output, |o| {
        writeln!(o, "{}", HEADER.join(","))?;
        for l in &lines {
            writeln!(o, "{}", l.cells().join(","))?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", args.output.display()))?;
    if let Some(md) = &args.md {
        flume_schema::atomic::write_atomic(md, |o| {
            writeln!(o, "| {} |", HEADER.join(" | "))?;
            writeln!(o, "|{}", " --- |".repeat(HEADER.len()))?;
            for l in &lines {
                let cells: Vec<String> = l
                    .cells()
                    .into_iter()
                    .map(|c| match c.parse::<f64>() {
                        Ok(v) if c.contains('.') || c.contains('e') => format!("{v:.4}"),
                        _ => c,
                    })
                    .collect();
                writeln!(o, "| {} |", cells.join(" | "))?;
            }
            Ok(())
        })
        .with_context(|| format!("writing {}", md.display()))?;
    }
    for l in &lines {
        eprintln!(
            "rao stability: {}: {} after {:.3} s ({:.0} steps, {:.0} s wall); fluid {:+.2}..{:+.2} %, lost {}, mass error {:.1e}, energy rise {:.2} % of allowed",
            l.run,
            l.status,
            l.simulated,
            l.steps,
            l.wall,
            l.fluid_min_pct,
            l.fluid_max_pct,
            l.lost,
            l.mass_error,
            l.energy_rise
        );
    }
    let bad: Vec<&str> = lines
        .iter()
        .filter(|l| l.status != "completed")
        .map(|l| l.run.as_str())
        .collect();
    if !bad.is_empty() {
        bail!("did not complete: {}", bad.join(", "));
    }
    Ok(())
}
