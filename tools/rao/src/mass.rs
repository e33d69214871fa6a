//! `rao mass`: an open flume's water over a run (its mass.csv): the fluid count against its start
//! and the mass balance, with the run's status.

use anyhow::{Context, Result, bail};
use flume_schema::csvio::{Quantities, Table};
use std::path::PathBuf;

/// rao mass: does an open flume keep its water, and does its mass balance close?
///
/// Reads RUN/mass.csv (sph's open boundaries: the fluid count and mass, what came in and went
/// out, every gauge_interval) and RUN/run.csv (the run's status). Reports the fluid count's worst
/// deviation from its start (at any sample, and of its means over --mean-window), the balance's
/// worst imbalance (fluid mass(t) - fluid mass(0) - in + out + lost, which must be exactly 0),
/// and the water that passed; each against the bounds (count within --count-tol of its
/// start, imbalance 0, status completed). Writes quantity,value rows (-o, default
/// RUN/mass_check.csv) and fails if the run did not complete.
///
/// Example:
///   rao mass runs/current60
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct MassArgs {
    /// Run folder with mass.csv and run.csv.
    pub run: PathBuf,
    /// Window of the count's means [s].
    #[arg(long, default_value_t = 1.0)]
    pub mean_window: f64,
    /// Bound on the count's relative deviation from its start.
    #[arg(long, default_value_t = 0.01)]
    pub count_tol: f64,
    /// Output CSV (default RUN/mass_check.csv).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// What `rao mass` finds.
#[derive(Debug, Clone, PartialEq)]
pub struct MassCheck {
    pub duration: f64,
    pub samples: usize,
    pub start: f64,
    pub min: f64,
    pub max: f64,
    /// Worst |n / n0 - 1| over the samples and over the window means.
    pub worst_sample: f64,
    pub worst_mean: f64,
    pub worst_imbalance: f64,
    pub mass_in: f64,
    pub mass_out: f64,
}

pub fn check(t: &Table, window: f64) -> Result<MassCheck> {
    let time = t.f64_column("time_s")?;
    let n = t.f64_column("fluid_particles")?;
    let imb = t.f64_column("imbalance_kg")?;
    if time.len() < 2 {
        bail!("{}: {} rows: nothing to check", t.path, time.len());
    }
    let n0 = n[0];
    let dev = |v: f64| (v / n0 - 1.0).abs();
    let worst_sample = n.iter().map(|&v| dev(v)).fold(0.0, f64::max);
    let mut worst_mean = 0.0f64;
    let mut k = 0;
    while k < time.len() {
        let end = time[k] + window;
        let w: Vec<f64> = (k..time.len())
            .take_while(|&i| time[i] < end)
            .map(|i| n[i])
            .collect();
        worst_mean = worst_mean.max(dev(w.iter().sum::<f64>() / w.len() as f64));
        k += w.len();
    }
    let last = |c: &str| -> Result<f64> { Ok(*t.f64_column(c)?.last().expect("rows")) };
    Ok(MassCheck {
        duration: time[time.len() - 1] - time[0],
        samples: time.len(),
        start: n0,
        min: n.iter().copied().fold(f64::MAX, f64::min),
        max: n.iter().copied().fold(f64::MIN, f64::max),
        worst_sample,
        worst_mean,
        worst_imbalance: imb.iter().map(|v| v.abs()).fold(0.0, f64::max),
        mass_in: last("mass_in_kg")?,
        mass_out: last("mass_out_kg")?,
    })
}

pub fn run(args: &MassArgs) -> Result<()> {
    let path = args.run.join("mass.csv");
    let t = Table::read(&path).with_context(|| {
        format!(
            "{} (a run with an [inlet] or [outlet] writes it)",
            path.display()
        )
    })?;
    let c = check(&t, args.mean_window)?;
    let status = Table::read(&args.run.join("run.csv"))
        .ok()
        .and_then(|r| r.str_column("status").ok())
        .and_then(|s| s.first().cloned())
        .unwrap_or_else(|| "unknown (no run.csv)".into());
    let ok = |b: bool| if b { "yes" } else { "NO" };
    let count_ok = c.worst_sample <= args.count_tol;
    let f = |v: f64| format!("{v}");
    let rows: Vec<(&str, String)> = vec![
        ("status", status.clone()),
        ("duration_s", f(c.duration)),
        ("samples", c.samples.to_string()),
        ("fluid_start", f(c.start)),
        ("fluid_min", f(c.min)),
        ("fluid_max", f(c.max)),
        ("worst_count_deviation_pct", f(100.0 * c.worst_sample)),
        ("worst_mean_count_deviation_pct", f(100.0 * c.worst_mean)),
        ("count_within_tolerance", ok(count_ok).into()),
        ("worst_imbalance_kg", f(c.worst_imbalance)),
        ("balance_exact", ok(c.worst_imbalance == 0.0).into()),
        ("mass_in_kg", f(c.mass_in)),
        ("mass_out_kg", f(c.mass_out)),
    ];
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| args.run.join("mass_check.csv"));
    flume_schema::atomic::write_atomic(&out, |w| Quantities::write(&rows, w))
        .with_context(|| format!("writing {}", out.display()))?;
    eprintln!(
        "rao mass: {} s, {status}: fluid {} at the start, {}..{} (worst {:.3} %, of {:.1} s means {:.3} %; within {} %: {}), imbalance {} kg (exact: {}), {:.1} kg in, {:.1} kg out -> {}",
        c.duration,
        c.start,
        c.min,
        c.max,
        100.0 * c.worst_sample,
        args.mean_window,
        100.0 * c.worst_mean,
        100.0 * args.count_tol,
        ok(count_ok),
        c.worst_imbalance,
        ok(c.worst_imbalance == 0.0),
        c.mass_in,
        c.mass_out,
        out.display()
    );
    if status != "completed" {
        bail!("{}: the run's status is {status}", args.run.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_imbalance_are_checked() {
        let mut text = String::from("time_s,fluid_particles,imbalance_kg,mass_in_kg,mass_out_kg\n");
        for k in 0..40 {
            let n = if k == 17 { 1030 } else { 1000 + k % 3 };
            text += &format!("{},{n},0,{},{}\n", k as f64 * 0.05, k, k);
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("mass.csv");
        std::fs::write(&p, text).unwrap();
        let c = check(&Table::read(&p).unwrap(), 1.0).unwrap();
        assert_eq!((c.start, c.min, c.max), (1000.0, 1000.0, 1030.0));
        assert!((c.worst_sample - 0.03).abs() < 1e-12);
        // The first second's 20 samples hold the spike: mean 1000 + (sum of k % 3) / 20 + 1.5.
        assert!(
            c.worst_mean < 0.003 && c.worst_mean > 0.0015,
            "{}",
            c.worst_mean
        );
        assert_eq!(c.worst_imbalance, 0.0);
        assert_eq!((c.mass_in, c.mass_out), (39.0, 39.0));
    }
}
