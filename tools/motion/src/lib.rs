//! motion: heave and pitch of a body from its time series (docs/formats.md, "motion.csv").

pub mod analysis;
pub mod decay;

use analysis::{Analysis, Stats, Transient};
use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::body::HeavePitch;
use flume_schema::csvio::{Quantities, Table};
use std::path::PathBuf;

/// motion: heave and pitch amplitudes, phases and means from a body time series.
///
/// Reads BODY.csv (the body contract: time_s, z_m, pitch_rad at least; `-` reads standard input),
/// cuts the initial transient, and over an integer number of encounter periods computes for heave
/// (z of the CG minus its rest value, up positive) and pitch (bow up positive, rad): the mean
/// (sinkage, trim), the first-harmonic amplitude and phase at the encounter frequency by least
/// squares, the second and third harmonics, and the mean half peak-to-trough height (the paper's
/// averaging). Writes motion.csv, one `quantity,value` row per quantity.
///
/// The encounter frequency comes from --wave (wavegen's wave.csv), --case, or --f-enc.
/// The transient: --cut-time, --cut-periods, or by default detected as the first period from
/// which every period's half peak-to-trough lies within --settle-tol of their mean. A case
/// whose wave starts late (a calm-water start: [wave] start and ramp) counts the periods of
/// either from the wave's full height.
///
/// Example:
///   motion runs/case4/body_hull.csv --wave runs/case4/wave.csv -o runs/case4/motion.csv
#[derive(Debug, clap::Parser)]
#[command(version, about, long_about, verbatim_doc_comment)]
pub struct Args {
    /// Body time series CSV, or - for standard input.
    pub body: PathBuf,
    /// wave.csv from wavegen (gives f_enc_hz and the case name).
    #[arg(long, conflicts_with_all = ["case", "f_enc"])]
    pub wave: Option<PathBuf>,
    /// Case file: the encounter frequency is computed from its wave and current.
    #[arg(long, conflicts_with = "f_enc")]
    pub case: Option<PathBuf>,
    /// Encounter frequency [Hz].
    #[arg(long)]
    pub f_enc: Option<f64>,
    /// Output file, or - for standard output.
    #[arg(short, long, default_value = "motion.csv")]
    pub output: PathBuf,
    /// Cut the transient at this time [s].
    #[arg(long, conflicts_with = "cut_periods")]
    pub cut_time: Option<f64>,
    /// Cut this many encounter periods from the start (from the wave's full height when --case
    /// gives a wave that starts late).
    #[arg(long)]
    pub cut_periods: Option<f64>,
    /// Relative tolerance of the automatic transient detection.
    #[arg(long, default_value_t = 0.05)]
    pub settle_tol: f64,
    /// Height of the CG at rest [m]; default: the first sample of the series.
    #[arg(long)]
    pub z_rest: Option<f64>,
}

/// The encounter frequency, the case name and when the wave reaches its full height (0 unless
/// --case gives a wave that starts late: a calm-water start), from whichever source was given.
fn encounter(args: &Args) -> Result<(f64, String, f64)> {
    if let Some(p) = &args.wave {
        let t = Table::read(p)?;
        let f = *t
            .f64_column("f_enc_hz")?
            .first()
            .with_context(|| format!("{}: no data row", p.display()))?;
        let name = t
            .str_column("case")
            .ok()
            .and_then(|c| c.first().cloned())
            .unwrap_or_default();
        return Ok((f, name, 0.0));
    }
    if let Some(p) = &args.case {
        let case = Case::load(p)?;
        let Some(w) = case.resolved_wave() else {
            bail!(
                "{}: the case has no [wave], so no encounter frequency",
                p.display()
            )
        };
        return Ok((
            w.omega_enc(case.current_u0()) / (2.0 * std::f64::consts::PI),
            case.name,
            w.full_from(),
        ));
    }
    match args.f_enc {
        Some(f) => Ok((f, String::new(), 0.0)),
        None => {
            bail!("give the encounter frequency: --wave wave.csv, --case CASE.toml or --f-enc HZ")
        }
    }
}

/// The transient's cut; periods (given or detected) count from the wave's full height `full`.
fn transient(args: &Args, full: f64, f_enc: f64) -> Result<Transient> {
    Ok(match (args.cut_time, args.cut_periods) {
        (Some(t), _) => Transient::Time(t),
        (None, Some(n)) if n >= 0.0 && full > 0.0 => Transient::Time(full + n / f_enc),
        (None, Some(n)) if n >= 0.0 => Transient::Periods(n),
        (None, Some(n)) => bail!("--cut-periods {n}: must be >= 0"),
        (None, None) if args.settle_tol > 0.0 && args.settle_tol < 1.0 => Transient::Auto {
            tolerance: args.settle_tol,
            after: full,
        },
        (None, None) => bail!("--settle-tol {}: must lie in (0, 1)", args.settle_tol),
    })
}

/// Runs the analysis on a series.
pub fn analyse_series(
    s: &HeavePitch,
    f_enc: f64,
    transient: Transient,
    z_rest: Option<f64>,
) -> Result<Analysis> {
    analysis::check_series(
        &s.path,
        &s.time,
        &[("z_m", &s.z), ("pitch_rad", &s.pitch)],
        2,
    )?;
    let rest = z_rest.unwrap_or(s.z[0]);
    let heave: Vec<f64> = s.z.iter().map(|z| z - rest).collect();
    Ok(analysis::analyse(
        &s.path, &s.time, &heave, &s.pitch, f_enc, transient,
    )?)
}

fn stats_rows(rows: &mut Vec<(&'static str, String)>, names: [&'static str; 9], s: &Stats) {
    let v = [
        s.mean,
        s.amplitude[0],
        s.phase[0],
        s.amplitude[1],
        s.phase[1],
        s.amplitude[2],
        s.phase[2],
        s.half_peak_to_trough,
        s.fit_rms,
    ];
    rows.extend(names.iter().zip(v).map(|(n, v)| (*n, format!("{v}"))));
}

/// The rows of motion.csv.
pub fn motion_rows(case: &str, a: &Analysis) -> Vec<(&'static str, String)> {
    let mut rows = vec![
        ("case", case.to_string()),
        ("f_enc_hz", format!("{}", a.f_enc)),
        ("t_enc_s", format!("{}", 1.0 / a.f_enc)),
        ("transient_method", a.transient.describe()),
        ("transient_end_s", format!("{}", a.transient_end)),
        ("window_start_s", format!("{}", a.window.0)),
        ("window_end_s", format!("{}", a.window.1)),
        ("periods_used", a.periods.to_string()),
        ("samples_used", a.samples.to_string()),
    ];
    stats_rows(
        &mut rows,
        [
            "heave_mean_m",
            "heave_amplitude_m",
            "heave_phase_rad",
            "heave_amplitude_2_m",
            "heave_phase_2_rad",
            "heave_amplitude_3_m",
            "heave_phase_3_rad",
            "heave_half_peak_to_trough_m",
            "heave_fit_rms_m",
        ],
        &a.heave,
    );
    stats_rows(
        &mut rows,
        [
            "pitch_mean_rad",
            "pitch_amplitude_rad",
            "pitch_phase_rad",
            "pitch_amplitude_2_rad",
            "pitch_phase_2_rad",
            "pitch_amplitude_3_rad",
            "pitch_phase_3_rad",
            "pitch_half_peak_to_trough_rad",
            "pitch_fit_rms_rad",
        ],
        &a.pitch,
    );
    rows
}

pub fn run(args: &Args) -> Result<()> {
    let (f_enc, case, full) = encounter(args)?;
    let tr = transient(args, full, f_enc)?;
    let series = HeavePitch::read(&args.body)?;
    let a = analyse_series(&series, f_enc, tr, args.z_rest)?;
    eprintln!(
        "motion: {}: transient {} ends at {:.4} s; {} encounter periods of {:.4} s in [{:.4}, {:.4}] s, {} samples",
        series.path,
        a.transient.describe(),
        a.transient_end,
        a.periods,
        1.0 / f_enc,
        a.window.0,
        a.window.1,
        a.samples
    );
    eprintln!(
        "motion: heave amplitude {:.5} m (mean {:.5} m), pitch amplitude {:.5} rad ({:.3} deg, mean {:.5} rad)",
        a.heave.amplitude[0],
        a.heave.mean,
        a.pitch.amplitude[0],
        a.pitch.amplitude[0].to_degrees(),
        a.pitch.mean
    );
    let rows = motion_rows(&case, &a);
    if args.output.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        Quantities::write(&rows, &mut out).context("writing to standard output")?;
    } else {
        flume_schema::atomic::write_atomic(&args.output, |w| Quantities::write(&rows, w))
            .with_context(|| format!("writing {}", args.output.display()))?;
    }
    Ok(())
}
