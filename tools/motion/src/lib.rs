//! motion: heave and pitch of a body from its time series (docs/formats.md, "motion.csv").

pub mod analysis;
pub mod decay;
pub mod loads;
pub mod plot;

use analysis::{Analysis, Stats, Transient};
use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::body::HeavePitch;
use flume_schema::csvio::{Quantities, Table};
use std::path::{Path, PathBuf};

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
/// either from the wave's full height. Each period of the window is also fitted alone: where
/// one departs from the window's first harmonic by more than --settle-tol, a warning says the
/// response had not settled (motion.csv: heave_period_spread, pitch_period_spread).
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
    /// Relative tolerance of the automatic transient detection, and of the check that every
    /// period of the window has the window's first harmonic (a warning above it).
    #[arg(long, default_value_t = 0.05)]
    pub settle_tol: f64,
    /// Height of the CG at rest [m]; default: the first sample of the series.
    #[arg(long)]
    pub z_rest: Option<f64>,
    /// A point whose vertical acceleration is reported beside the CG's, NAME:AHEAD with AHEAD
    /// its distance ahead of the CG towards the bow [m], at the CG's height (repeatable; the
    /// C2s bow at 0.9 L_WL from the transom: bow:0.7286).
    #[arg(long = "point", value_name = "NAME:AHEAD")]
    pub points: Vec<loads::Point>,
    /// The calm-water run for the added resistance: its body series (or its run folder, where
    /// the series of the same file name is read); the mean x force over its last half. Without
    /// it, a case whose wave starts late (--case, [wave] start of 0.2 s or more) takes the calm
    /// water of its own series, over the second half before the start.
    #[arg(long)]
    pub calm: Option<PathBuf>,
    /// Also draw heave and pitch against time as a PNG: the cut transient shaded, the window
    /// marked, the fit over it.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Beam B [m] of the added resistance's coefficient R_AW / (rho g (H/2)^2 B^2 / L);
    /// default Table 1's.
    #[arg(long)]
    pub beam: Option<f64>,
    /// Length L [m] of that coefficient; default Table 1's L_WL.
    #[arg(long)]
    pub length: Option<f64>,
}

/// What motion knows of the wave, from whichever source was given.
struct Encounter {
    f_enc: f64,
    case: String,
    /// When the wave starts and reaches its full height [s] (0 unless --case gives a wave that
    /// starts late: a calm-water start).
    start: f64,
    full: f64,
    kappa: Option<f64>,
    height: Option<f64>,
    rho: f64,
}

fn encounter(args: &Args) -> Result<Encounter> {
    let bare = |f_enc, case| Encounter {
        f_enc,
        case,
        start: 0.0,
        full: 0.0,
        kappa: None,
        height: None,
        rho: 1000.0,
    };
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
        let first = |c: &str| t.f64_column(c).ok().and_then(|v| v.first().copied());
        return Ok(Encounter {
            kappa: first("kappa_1_m"),
            height: first("wave_height_m"),
            ..bare(f, name)
        });
    }
    if let Some(p) = &args.case {
        let case = Case::load(p)?;
        let Some(w) = case.resolved_wave() else {
            bail!(
                "{}: the case has no [wave], so no encounter frequency",
                p.display()
            )
        };
        return Ok(Encounter {
            start: w.start,
            full: w.full_from(),
            kappa: Some(w.kappa),
            height: Some(w.height),
            rho: case.fluid.rho0,
            ..bare(
                w.omega_enc(case.current_u0()) / (2.0 * std::f64::consts::PI),
                case.name.clone(),
            )
        });
    }
    match args.f_enc {
        Some(f) => Ok(bare(f, String::new())),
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

/// Heave: z of the CG less its rest value (`z_rest`, by default the first sample's).
pub fn heave_of(s: &HeavePitch, z_rest: Option<f64>) -> Vec<f64> {
    let rest = z_rest.unwrap_or(s.z[0]);
    s.z.iter().map(|z| z - rest).collect()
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
    let heave = heave_of(s, z_rest);
    Ok(analysis::analyse(
        &s.path, &s.time, &heave, &s.pitch, f_enc, transient,
    )?)
}

fn stats_rows(rows: &mut Vec<(&'static str, String)>, names: [&'static str; 10], s: &Stats) {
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
        s.period_spread,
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
            "heave_period_spread",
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
            "pitch_period_spread",
        ],
        &a.pitch,
    );
    rows
}

/// A warning where one period of the window departs from the window's first harmonic by more
/// than `tol` (relative) in heave or pitch: the transient had not died out, or the response is
/// not periodic, and the amplitudes are a mean over what changed.
pub fn unsettled_warning(a: &Analysis, tol: f64) -> Option<String> {
    let worst = [
        ("heave", a.heave.period_spread),
        ("pitch", a.pitch.period_spread),
    ]
    .into_iter()
    .filter(|&(_, s)| s > tol)
    .map(|(n, s)| format!("{n} {:.1} %", 100.0 * s))
    .collect::<Vec<_>>();
    (!worst.is_empty()).then(|| {
        format!(
            "one encounter period of the window [{:.4}, {:.4}] s departs from the window's first harmonic by up to {} (more than --settle-tol {} %): the response had not settled; cut more periods or run longer",
            a.window.0,
            a.window.1,
            worst.join(", "),
            100.0 * tol
        )
    })
}

/// The body series' optional columns (docs/formats.md), each checked like z and pitch against
/// the series' `time`.
fn extra_columns(t: &Table, time: &[f64]) -> Result<loads::Extra> {
    let col = |c| optional_column(t, time, c);
    Ok(loads::Extra {
        x: col("x_m")?,
        vz: col("vz_m_s")?,
        wy: col("wy_rad_s")?,
        fx: col("fx_n")?,
    })
}

/// Column `c` of a body series where it has one, checked like z and pitch against `time`.
fn optional_column(t: &Table, time: &[f64], c: &'static str) -> Result<Option<Vec<f64>>> {
    if !t.has_column(c) {
        return Ok(None);
    }
    let v = t.f64_column(c)?;
    analysis::check_series(&t.path, time, &[(c, &v)], 2)?;
    Ok(Some(v))
}

/// The calm water's means: x force, CG z and pitch (a mean is None where its column is absent).
struct CalmMeans {
    fx: Option<f64>,
    z: Option<f64>,
    pitch: Option<f64>,
}

/// The means of a calm-water series (`--calm`, a file or a run folder) over its last half.
fn calm_means(calm: &Path, body: &Path) -> Result<CalmMeans> {
    let file = if calm.is_dir() {
        let name = match body.file_name() {
            Some(n) if body.as_os_str() != "-" => n.to_owned(),
            _ => "body_hull.csv".into(),
        };
        calm.join(name)
    } else {
        calm.to_path_buf()
    };
    let t = Table::read(&file)?;
    let time = t.f64_column("time_s")?;
    let fx = t.f64_column("fx_n")?;
    analysis::check_series(&t.path, &time, &[("fx_n", &fx)], 2)?;
    let (t0, t1) = (time[0], time[time.len() - 1]);
    let last_half = |v: &[f64]| loads::time_mean(&time, v, 0.5 * (t0 + t1), t1);
    let mean_of = |c| -> Result<Option<f64>> {
        Ok(optional_column(&t, &time, c)?.and_then(|v| last_half(&v)))
    };
    Ok(CalmMeans {
        fx: Some(last_half(&fx).with_context(|| format!("{}: no time span", t.path))?),
        z: mean_of("z_m")?,
        pitch: mean_of("pitch_rad")?,
    })
}

/// The rows of motion.csv on the loads (loads.rs): phases against the wave at the CG,
/// accelerations, resistance and added resistance; a quantity that cannot be had is empty.
fn loads_rows(
    args: &Args,
    enc: &Encounter,
    series: &HeavePitch,
    extra: &loads::Extra,
    a: &Analysis,
) -> Result<Vec<(String, String)>> {
    let num = |v: Option<f64>| v.map(|v| format!("{v}")).unwrap_or_default();
    let t = &series.time;
    let sel = analysis::window_samples(t, a.window.0, 1.0 / a.f_enc);
    let pick = |v: &[f64]| -> Vec<f64> { sel.iter().map(|&i| v[i]).collect() };
    let ts = pick(t);
    let x_cg = extra.x.as_ref().map(|x| {
        let xs = pick(x);
        xs.iter().sum::<f64>() / xs.len() as f64
    });
    let lag = |s: &Stats| Some(loads::lag_to_wave_deg(s.phase[0], enc.kappa?, x_cg?));
    let mut rows: Vec<(String, String)> = vec![
        ("x_cg_m".into(), num(x_cg)),
        ("heave_phase_to_wave_deg".into(), num(lag(&a.heave))),
        ("pitch_phase_to_wave_deg".into(), num(lag(&a.pitch))),
    ];
    let omega = 2.0 * std::f64::consts::PI * a.f_enc;
    let cg = loads::Point {
        name: "cg".into(),
        ahead: 0.0,
    };
    for p in std::iter::once(&cg).chain(&args.points) {
        let acc = loads::acceleration(t, &series.z, &series.pitch, extra, p.ahead);
        let s = loads::accel_stats(&ts, &pick(&acc), omega);
        let n = &p.name;
        for (what, v) in [
            ("amplitude", s.amplitude),
            ("peak", s.peak),
            ("a110", s.a110),
        ] {
            rows.push((format!("accel_{n}_{what}_m_s2"), format!("{v}")));
            rows.push((format!("accel_{n}_{what}_g"), format!("{}", v / loads::G)));
        }
        rows.push((format!("accel_{n}_peaks"), s.peaks.to_string()));
    }
    let resistance = extra
        .fx
        .as_ref()
        .and_then(|fx| loads::time_mean(t, fx, a.window.0, a.window.1));
    // The calm water: --calm's series, else the series' own second half before a late wave.
    let calm = match (&args.calm, &extra.fx) {
        (Some(c), _) => Some(calm_means(c, &args.body)?),
        (None, Some(fx)) if enc.start >= 0.2 && t[0] <= 0.5 * enc.start => {
            let mean = |v: &[f64]| loads::time_mean(t, v, 0.5 * enc.start, enc.start);
            Some(CalmMeans {
                fx: mean(fx),
                z: mean(&series.z),
                pitch: mean(&series.pitch),
            })
        }
        _ => None,
    };
    let calm_fx = calm.as_ref().and_then(|c| c.fx);
    // The calm attitude beside the wave's means (heave_mean_m, pitch_mean_rad): the added
    // resistance of a planing hull goes with its mean trim (R ~ W tan(trim) + friction).
    let rest = args.z_rest.unwrap_or(series.z[0]);
    let heave_calm = calm.as_ref().and_then(|c| c.z).map(|z| z - rest);
    let pitch_calm = calm.as_ref().and_then(|c| c.pitch);
    let added = resistance.zip(calm_fx).map(|(r, c)| r - c);
    let table1 = |q: &str| flume_schema::reference::hull(q).expect("Table 1 is built in");
    let beam = args.beam.unwrap_or_else(|| table1("beam"));
    let length = args.length.unwrap_or_else(|| table1("length_waterline"));
    let coefficient = added
        .zip(enc.height)
        .map(|(r, h)| loads::added_resistance_coefficient(r, enc.rho, h, beam, length));
    rows.extend([
        ("resistance_n".into(), num(resistance)),
        ("resistance_calm_n".into(), num(calm_fx)),
        ("heave_calm_m".into(), num(heave_calm)),
        ("pitch_calm_rad".into(), num(pitch_calm)),
        ("added_resistance_n".into(), num(added)),
        ("added_resistance_coefficient".into(), num(coefficient)),
    ]);
    Ok(rows)
}

pub fn run(args: &Args) -> Result<()> {
    let enc = encounter(args)?;
    let (f_enc, case) = (enc.f_enc, enc.case.clone());
    let tr = transient(args, enc.full, f_enc)?;
    let table = Table::read(&args.body)?;
    let series = HeavePitch::from_table(&table)?;
    let extra = extra_columns(&table, &series.time)?;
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
    if let Some(w) = unsettled_warning(&a, args.settle_tol) {
        eprintln!("motion: warning: {}: {w}", series.path);
    }
    let mut rows: Vec<(String, String)> = motion_rows(&case, &a)
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
    rows.extend(loads_rows(args, &enc, &series, &extra, &a)?);
    if let Some(p) = &args.plot {
        let heave = heave_of(&series, args.z_rest);
        flume_schema::atomic::write_path_atomic(p, |tmp| {
            plot::draw(tmp, &series.time, &heave, &series.pitch, &a).map_err(anyhow::Error::msg)
        })
        .with_context(|| format!("writing {}", p.display()))?;
    }
    if args.output.as_os_str() == "-" {
        let mut out = std::io::stdout().lock();
        Quantities::write(&rows, &mut out).context("writing to standard output")?;
    } else {
        flume_schema::atomic::write_atomic(&args.output, |w| Quantities::write(&rows, w))
            .with_context(|| format!("writing {}", args.output.display()))?;
    }
    Ok(())
}
