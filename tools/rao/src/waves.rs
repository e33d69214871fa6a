//! `rao waves`: the wave a flume made, gauge by gauge (its first harmonic against H/2, its period
//! against the encounter period, its mean level's drift), the height's decay along the flume and
//! the reflection from the outlet by the separation of incident and reflected waves.

use crate::modes::{TwoWaves, fit, fit_free};
use crate::plot::{FAMILY, axes, legend, register_font};
use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::case::GaugeKind;
use flume_schema::csvio::{Quantities, Table};
use motion::analysis::{Transient, analyse};
use nalgebra::{Complex, DMatrix, DVector};
use plotters::prelude::*;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// rao waves: the wave along a flume against the wave it was given.
///
/// Reads RUN/gauges.csv (elevation gauges), RUN/wave.csv (wavegen: f_enc, H, lambda, current)
/// and RUN/summary.csv (gencase: the run's dp, for the inlet's plane), with the case for the
/// gauges' places. The window is common to all gauges: it starts --settle-periods encounter
/// periods after the wave's front has passed the farthest gauge (the front moves at U0 plus the
/// group velocity) and holds the latest whole encounter periods to the end of the series, at
/// least --min-periods. Per gauge: the first-harmonic amplitude (least squares, with the mean and
/// two more harmonics) against H/2, the period between zero up-crossings against the encounter
/// period, the mean level and its drift (the mean of the window's second half minus its first's)
/// against H. Along the flume: the first harmonic's decay per wavelength (a fit of its
/// logarithm against x), and the reflection coefficient |A_r| / |A_i| from a least-squares fit
/// of an incident and a reflected wave to the gauges' complex first harmonics, where a wave at
/// the encounter frequency can travel upstream at all (none can where U0 omega_e > g / 4 in
/// deep water: the paper's flume, whose outlet then cannot send anything back to the gauges).
/// On a current, the gauges in free water (past the inlet and every wave zone, outside every x
/// zone) are also fitted to the two waves the current carries downstream at the encounter
/// frequency, the given one (k_1) and the short one (k U0 - sigma(k) = omega_e) that the flume
/// sheds where its fluid and the analytic wave differ: each one's amplitude, the first's lag,
/// and, over gauges spanning a beat, the wavenumbers the fluid carries.
/// Writes RUN/waves.csv (one row per gauge), RUN/waves_summary.csv (quantity,value, with the
/// run's cost from run.csv) and RUN/waves.png (the first harmonic along the flume against H/2,
/// with the 5 % band, and each gauge's series over the window).
///
/// Example:
///   rao waves runs/flume2d_case3 --case cases/flume2d_case3.toml
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct WavesArgs {
    /// Run folder with gauges.csv, wave.csv and summary.csv.
    pub run: PathBuf,
    /// The case (its gauges and inlet).
    #[arg(long)]
    pub case: PathBuf,
    /// The fewest whole encounter periods the window may hold.
    #[arg(long, default_value_t = 10)]
    pub min_periods: usize,
    #[command(flatten)]
    pub window: WindowArgs,
}

/// The analysis window of rao waves and rao envelope.
#[derive(Debug, Clone, clap::Args)]
pub struct WindowArgs {
    /// Encounter periods to wait after the front has passed the farthest gauge (or vertical).
    #[arg(long, default_value_t = 3.0)]
    pub settle_periods: f64,
    /// The window's start [s] instead of the front's passage plus the settling periods (a tank
    /// whose wave a relaxation zone makes, not an inlet; or two runs over the same window).
    #[arg(long)]
    pub from: Option<f64>,
    /// The window's end [s] instead of the series' end.
    #[arg(long)]
    pub to: Option<f64>,
}

impl WindowArgs {
    /// The window's start: --from, or the front past `far` [m] from the inlet's plane (the
    /// wave at full height from `full` [s]) and the settling periods.
    pub fn start(&self, full: f64, far: f64, wp: &WaveParams) -> f64 {
        self.from
            .unwrap_or(full + far / wp.front_speed() + self.settle_periods / wp.f_enc)
    }

    /// The window's end: --to, or the series' `last` time.
    pub fn end(&self, last: f64) -> f64 {
        self.to.map_or(last, |t| t.min(last))
    }
}

/// The surface's first harmonic at one x (a gauge's, or rao envelope's vertical's).
#[derive(Debug, Clone, PartialEq)]
pub struct Harmonic {
    pub x: f64,
    /// Distance from the inlet's plane [m].
    pub from_inlet: f64,
    pub amplitude: f64,
    /// Phase [rad] of the first harmonic: eta = mean + A cos(omega_e t - phase) + ...
    pub phase: f64,
    /// The same of the given wave's linear theory at x, over the same samples.
    pub theory_phase: f64,
    pub mean: f64,
}

/// One gauge's wave.
#[derive(Debug, Clone, PartialEq)]
pub struct GaugeWave {
    pub name: String,
    pub at: Harmonic,
    /// Mean time between zero up-crossings [s].
    pub period: f64,
    /// The mean of the window's second half less that of its first [m].
    pub drift: f64,
}

/// The flume's wave.
#[derive(Debug, Clone, PartialEq)]
pub struct FlumeWaves {
    /// Each gauge's series over the window (time, eta), for the plot.
    pub series: Vec<Vec<(f64, f64)>>,
    /// The given wave's linear theory at each gauge over the same samples.
    pub theory: Vec<Vec<(f64, f64)>>,
    pub f_enc: f64,
    pub height: f64,
    pub lambda: f64,
    pub window: (f64, f64),
    pub periods: usize,
    pub gauges: Vec<GaugeWave>,
    /// Relative loss of the first harmonic per wavelength (None with under two gauges).
    pub decay_per_wavelength: Option<f64>,
    pub reflection: Reflection,
    /// The velocity gauges' mean (u, w) over the window [m/s].
    pub currents: Vec<(String, f64, f64)>,
    /// The current the flume was given [m/s].
    pub u0: f64,
    /// The two waves the current allows, separated over the free-water gauges (modes.rs).
    pub modes: Option<Modes>,
}

/// The gauges' first harmonics as the two waves of modes.rs.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    /// The free-water gauges used and the x they span [m].
    pub gauges: usize,
    pub x: (f64, f64),
    /// The theory's wavenumbers k_1, k_2 [1/m].
    pub theory_k: [f64; 2],
    /// The fit at the theory's wavenumbers.
    pub at_theory: TwoWaves,
    /// The first wave's phase against the given wave's [rad], positive late.
    pub lag: f64,
    /// The fit with free wavenumbers (None: the gauges span less than a beat).
    pub free: Option<TwoWaves>,
}

/// `a - b` wrapped into (-pi, pi].
pub fn phase_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    if d > PI { d - 2.0 * PI } else { d }
}

#[derive(Debug, Clone, PartialEq)]
pub enum Reflection {
    /// |A_r| / |A_i| and the reflected wave's wavenumber.
    Coefficient { value: f64, k_reflected: f64 },
    /// No wave at the encounter frequency travels upstream.
    Impossible,
    /// Under two gauges.
    TooFewGauges,
}

/// The wave's parameters from wave.csv.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveParams {
    pub f_enc: f64,
    pub kappa: f64,
    pub height: f64,
    pub u0: f64,
    /// Depth of the dispersion relation (None: deep water).
    pub depth: Option<f64>,
    pub gravity: f64,
}

impl WaveParams {
    pub fn read(path: &Path, gravity: f64) -> Result<WaveParams> {
        let t = Table::read(path)?;
        let one = |c: &str| -> Result<f64> {
            t.f64_column(c)?
                .first()
                .copied()
                .with_context(|| format!("{}: no data row", path.display()))
        };
        let deep = t.str_column("dispersion")?.first().map(String::as_str) == Some("deep");
        Ok(WaveParams {
            f_enc: one("f_enc_hz")?,
            kappa: one("kappa_1_m")?,
            height: one("wave_height_m")?,
            u0: one("current_m_s")?,
            depth: if deep { None } else { Some(one("depth_m")?) },
            gravity,
        })
    }

    /// Intrinsic frequency sigma(k) and group velocity relative to the water, k > 0.
    fn sigma(&self, k: f64) -> (f64, f64) {
        let g = self.gravity;
        match self.depth {
            None => ((g * k).sqrt(), 0.5 * (g / k).sqrt()),
            Some(d) => {
                let s = (g * k * (k * d).tanh()).sqrt();
                let n = 0.5 * (1.0 + 2.0 * k * d / (2.0 * k * d).sinh());
                (s, n * s / k)
            }
        }
    }

    /// The incident wave's group velocity in the flume's frame (U0 plus the water's).
    pub fn front_speed(&self) -> f64 {
        self.u0 + self.sigma(self.kappa).1
    }

    /// The wavenumber of a wave at the encounter frequency that carries energy upstream against
    /// the current: k > 0 with sigma(k) = omega_e + k U0 and a group velocity over U0 (the
    /// longest such wave where there are two); None if there is none.
    pub fn reflected_wavenumber(&self) -> Option<f64> {
        let w = 2.0 * PI * self.f_enc;
        let f = |k: f64| self.sigma(k).0 - (w + k * self.u0);
        // Scan k geometrically over wavelengths from 1e4 m to 1 mm for sign changes.
        let (mut k0, mut f0) = (2.0 * PI * 1e-4, f(2.0 * PI * 1e-4));
        let mut roots = Vec::new();
        while k0 < 2.0 * PI * 1e3 {
            let k1 = k0 * 1.01;
            let f1 = f(k1);
            if f0.signum() != f1.signum() {
                let (mut a, mut b) = (k0, k1);
                for _ in 0..100 {
                    let m = 0.5 * (a + b);
                    if f(m).signum() == f(a).signum() {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                roots.push(0.5 * (a + b));
            }
            (k0, f0) = (k1, f1);
        }
        roots.into_iter().find(|&k| self.sigma(k).1 > self.u0)
    }

    /// The second wave the current sweeps downstream at the encounter frequency:
    /// k U0 - sigma(k) = omega_e (modes.rs); None without a current.
    pub fn second_wavenumber(&self) -> Option<f64> {
        let w = 2.0 * PI * self.f_enc;
        if !(self.u0 > 0.0 && w > 0.0) {
            return None;
        }
        // f rises past k = omega_e / U0, where it is -sigma < 0, as k U0 outgrows sigma(k).
        let f = |k: f64| k * self.u0 - self.sigma(k).0 - w;
        let mut a = w / self.u0;
        let mut b = 2.0 * a;
        while f(b) < 0.0 {
            (a, b) = (b, 2.0 * b);
            if b > 1e9 {
                return None;
            }
        }
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if f(m) < 0.0 { a = m } else { b = m }
        }
        Some(0.5 * (a + b))
    }
}

/// Mean time between the zero up-crossings of y (with its mean removed) in the window. An
/// up-crossing counts once y has been below the mean by a tenth of its half range since the
/// last one: a ripple of a few particles' noise at the mean would otherwise cross it two or three
/// times a wave (a 2D twin's gauge read a period 38 % short so, its first harmonic right).
fn upcrossing_period(t: &[f64], y: &[f64], mean: f64) -> Option<f64> {
    let (lo, hi) = y
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let band = 0.1 * 0.5 * (hi - lo);
    let mut cross = Vec::new();
    let mut armed = false;
    for i in 1..t.len() {
        let (a, b) = (y[i - 1] - mean, y[i] - mean);
        if a < -band {
            armed = true;
        }
        if armed && a < 0.0 && b >= 0.0 {
            cross.push(t[i - 1] + (t[i] - t[i - 1]) * a / (a - b));
            armed = false;
        }
    }
    (cross.len() >= 2).then(|| (cross[cross.len() - 1] - cross[0]) / (cross.len() - 1) as f64)
}

/// |A_r| / |A_i| from the gauges' complex first harmonics c = A e^{i phase}: the least-squares
/// solution of c_g = A_i e^{i k_i x_g} + A_r e^{-i k_r x_g} (incident cos(omega t - k_i x),
/// reflected cos(omega t + k_r x)).
pub fn separate(x: &[f64], c: &[Complex<f64>], k_i: f64, k_r: f64) -> Option<f64> {
    let n = x.len();
    let m = DMatrix::from_fn(n, 2, |g, j| {
        let phase = if j == 0 { k_i * x[g] } else { -k_r * x[g] };
        Complex::from_polar(1.0, phase)
    });
    let b = DVector::from_column_slice(c);
    let s = m.svd(true, true).solve(&b, 1e-12).ok()?;
    Some(s[1].norm() / s[0].norm())
}

/// A flume run's case, its wave (wave.csv, refused without one) and its dp (summary.csv).
pub fn flume_run(case: &Path, run: &Path) -> Result<(Case, WaveParams, f64)> {
    let case = Case::load(case)?;
    let wp = WaveParams::read(&run.join("wave.csv"), case.fluid.gravity)?;
    if !(wp.f_enc > 0.0 && wp.height > 0.0) {
        bail!(
            "{}: no wave (f_enc {} Hz, H {} m)",
            run.join("wave.csv").display(),
            wp.f_enc,
            wp.height
        );
    }
    let summary = Quantities::read(&run.join("summary.csv"))?;
    let dp = summary
        .f64("dp_m")?
        .with_context(|| format!("{}: no dp_m", summary.path))?;
    Ok((case, wp, dp))
}

/// The summary's rows of the two waves: each one's amplitude against H/2, the first's lag, and
/// the free fit's wavenumbers and amplitudes where there is one.
pub fn modes_rows(m: &Modes, h2: f64) -> Vec<(&'static str, String)> {
    let f = |v: f64| format!("{v}");
    let a = |t: &TwoWaves, j: usize| f(t.amplitude[j].norm() / h2);
    let mut rows = vec![
        ("modes_gauges", m.gauges.to_string()),
        ("modes_x_from_m", f(m.x.0)),
        ("modes_x_to_m", f(m.x.1)),
        ("theory_k1_1_m", f(m.theory_k[0])),
        ("theory_k2_1_m", f(m.theory_k[1])),
        ("beat_length_m", f(crate::modes::beat_length(m.theory_k))),
        ("wave1_ratio_to_h2", a(&m.at_theory, 0)),
        ("wave2_ratio_to_h2", a(&m.at_theory, 1)),
        ("wave1_lag_deg", f(m.lag.to_degrees())),
        ("modes_residual_ratio_to_h2", f(m.at_theory.residual / h2)),
    ];
    if let Some(fr) = &m.free {
        rows.extend([
            ("fitted_k1_ratio", f(fr.k[0] / m.theory_k[0])),
            ("fitted_k2_ratio", f(fr.k[1] / m.theory_k[1])),
            ("fitted_wave1_ratio_to_h2", a(fr, 0)),
            ("fitted_wave2_ratio_to_h2", a(fr, 1)),
            ("fitted_residual_ratio_to_h2", f(fr.residual / h2)),
        ]);
    }
    rows
}

pub fn analyse_run(args: &WavesArgs) -> Result<FlumeWaves> {
    let (case, wp, dp) = flume_run(&args.case, &args.run)?;
    // From the inlet's plane as sph places it, or the domain's start without an inlet.
    let x_in = case.inlet_plane(dp).unwrap_or(case.domain.x[0]);
    let gauges: Vec<_> = case
        .gauge
        .iter()
        .filter(|g| g.kind == GaugeKind::Elevation)
        .collect();
    if gauges.is_empty() {
        bail!("{}: no elevation gauge", args.case.display());
    }
    let path = args.run.join("gauges.csv");
    let t = Table::read(&path)?;
    let time = t.f64_column("time_s")?;
    let period = 1.0 / wp.f_enc;
    let far = gauges.iter().map(|g| g.x - x_in).fold(0.0, f64::max);
    // The wave enters at full height from its start and ramp on ([wave] start, ramp).
    let full = case.resolved_wave().map_or(0.0, |w| w.full_from());
    let from = args.window.start(full, far, &wp);
    let last = *time
        .last()
        .with_context(|| format!("{}: no rows", path.display()))?;
    let end = args.window.end(last);
    if end <= from {
        bail!(
            "{}: the window would end at {end:.3} s, before its start at {from:.3} s (--from, --to)",
            path.display()
        );
    }
    // Counted from the first sample in the window, as the fit counts them (a window that starts
    // between two samples holds a whole period less than (end - from) / T says when that is an
    // integer).
    let first = time.iter().copied().find(|&t| t >= from).unwrap_or(end);
    let available = ((end - first) / period + 1e-9).floor();
    if available < args.min_periods as f64 {
        // Say where the window's start came from: the user's --from, or the front.
        let start = match args.window.from {
            Some(_) => "--from".to_string(),
            None => format!(
                "the front past the farthest gauge, {far:.3} m from the inlet, at U0 + c_g = {:.3} m/s, and {} periods to settle",
                wp.front_speed(),
                args.window.settle_periods
            ),
        };
        bail!(
            "{}: the series ends at {end:.3} s, which leaves {available} whole encounter periods ({period:.4} s) after {from:.3} s ({start}): at least {} are needed (--min-periods); run longer, or set the window (--from, --to)",
            path.display(),
            args.min_periods
        );
    }
    let mut out = Vec::new();
    let mut series = Vec::new();
    let mut theory_series = Vec::new();
    let mut window = (0.0, 0.0);
    let mut periods = 0;
    // The samples from the window's earliest start, the same for every gauge.
    let sel: Vec<usize> = (0..time.len())
        .filter(|&i| time[i] >= from && time[i] <= end + 1e-9)
        .collect();
    let ts: Vec<f64> = sel.iter().map(|&i| time[i]).collect();
    let zeros = vec![0.0; ts.len()];
    let theory = wavegen::theory::LinearWave::new(
        &case
            .resolved_wave()
            .with_context(|| format!("{}: the case has no [wave]", args.case.display()))?,
        case.current_u0(),
    );
    for g in &gauges {
        let column = format!("{}_eta_m", g.name);
        let eta = t
            .f64_column_opt(&column)
            .with_context(|| format!("gauge {:?}", g.name))?;
        if let Some(&i) = sel.iter().find(|&&i| eta[i].is_none()) {
            bail!(
                "{}: gauge {:?} is dry at {} s (line {}), inside the window",
                path.display(),
                g.name,
                time[i],
                i + 2
            );
        }
        let ys: Vec<f64> = sel.iter().map(|&i| eta[i].unwrap()).collect();
        let a = analyse(
            &path.display().to_string(),
            &ts,
            &ys,
            &zeros,
            wp.f_enc,
            Transient::Time(from),
        )?;
        (window, periods) = (a.window, a.periods);
        let ys_theory: Vec<f64> = ts.iter().map(|&t| theory.eta(g.x, t)).collect();
        let th = analyse(
            "the linear theory",
            &ts,
            &ys_theory,
            &zeros,
            wp.f_enc,
            Transient::Time(from),
        )?;
        let half = a.window.0 + (a.periods / 2) as f64 * period;
        let mean_of = |lo: f64, hi: f64| {
            let v: Vec<f64> = ts
                .iter()
                .zip(&ys)
                .filter(|(t, _)| **t >= lo && **t < hi)
                .map(|(_, y)| *y)
                .collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        let (w0, w1) = a.window;
        let second = mean_of(w1 - (a.periods / 2) as f64 * period, w1 + 1e-9);
        let drift = second - mean_of(w0, half);
        let inside: Vec<usize> = (0..ts.len()).filter(|&i| ts[i] >= w0 - 1e-9).collect();
        let (tw, yw): (Vec<f64>, Vec<f64>) = inside.iter().map(|&i| (ts[i], ys[i])).unzip();
        series.push(tw.iter().copied().zip(yw.iter().copied()).collect());
        theory_series.push(inside.iter().map(|&i| (ts[i], ys_theory[i])).collect());
        out.push(GaugeWave {
            name: g.name.clone(),
            at: Harmonic {
                x: g.x,
                from_inlet: g.x - x_in,
                amplitude: a.heave.amplitude[0],
                phase: a.heave.phase[0],
                theory_phase: th.heave.phase[0],
                mean: a.heave.mean,
            },
            period: upcrossing_period(&tw, &yw, a.heave.mean).unwrap_or(f64::NAN),
            drift,
        });
    }
    let lambda = 2.0 * PI / wp.kappa;
    let decay_per_wavelength = (out.len() >= 2).then(|| {
        // Least squares of ln A = a + b x.
        let n = out.len() as f64;
        let mx = out.iter().map(|g| g.at.from_inlet).sum::<f64>() / n;
        let my = out.iter().map(|g| g.at.amplitude.ln()).sum::<f64>() / n;
        let sxy: f64 = out
            .iter()
            .map(|g| (g.at.from_inlet - mx) * (g.at.amplitude.ln() - my))
            .sum();
        let sxx: f64 = out.iter().map(|g| (g.at.from_inlet - mx).powi(2)).sum();
        1.0 - (sxy / sxx * lambda).exp()
    });
    let reflection = if out.len() < 2 {
        Reflection::TooFewGauges
    } else {
        match wp.reflected_wavenumber() {
            None => Reflection::Impossible,
            Some(k_r) => {
                let x: Vec<f64> = out.iter().map(|g| g.at.x).collect();
                let c: Vec<Complex<f64>> = out
                    .iter()
                    .map(|g| Complex::from_polar(g.at.amplitude, g.at.phase))
                    .collect();
                match separate(&x, &c, wp.kappa, k_r) {
                    Some(value) => Reflection::Coefficient {
                        value,
                        k_reflected: k_r,
                    },
                    None => Reflection::TooFewGauges,
                }
            }
        }
    };
    let at: Vec<&Harmonic> = out.iter().map(|g| &g.at).collect();
    let modes = two_waves(&case, x_in, &at, &wp);
    // The velocity gauges' means over the window.
    let mut currents = Vec::new();
    for g in case.gauge.iter().filter(|g| g.kind == GaugeKind::Velocity) {
        let mean = |suffix: &str| -> Result<f64> {
            let column = format!("{}_{suffix}", g.name);
            let v = t.f64_column_nan(&column)?;
            let inside: Vec<f64> = (0..time.len())
                .filter(|&i| time[i] >= window.0 - 1e-9 && time[i] <= window.1 + 1e-9)
                .map(|i| v[i])
                .collect();
            if let Some(k) = inside.iter().position(|u| !u.is_finite()) {
                bail!(
                    "{}: velocity gauge {:?} has no fluid at sample {k} of the window",
                    path.display(),
                    g.name
                );
            }
            Ok(inside.iter().sum::<f64>() / inside.len().max(1) as f64)
        };
        currents.push((g.name.clone(), mean("u_m_s")?, mean("w_m_s")?));
    }
    Ok(FlumeWaves {
        currents,
        modes,
        u0: case.current_u0(),
        series,
        theory: theory_series,
        f_enc: wp.f_enc,
        height: wp.height,
        lambda,
        window,
        periods,
        gauges: out,
        decay_per_wavelength,
        reflection,
    })
}

/// The two waves over the gauges in free water: past the inlet's plane and every wave zone
/// along x, inside no x zone, before the outlet's plane. None without a second wave (no
/// current) or with under three such gauges.
pub fn two_waves(case: &Case, x_in: f64, at: &[&Harmonic], wp: &WaveParams) -> Option<Modes> {
    use flume_schema::case::{Axis, RelaxTarget};
    let k2 = wp.second_wavenumber()?;
    let x_zones: Vec<_> = case
        .relaxation
        .iter()
        .filter(|z| z.axis == Axis::X)
        .collect();
    let released = x_zones
        .iter()
        .filter(|z| z.target == RelaxTarget::Wave)
        .map(|z| z.to)
        .fold(x_in, f64::max);
    let x_out = case.open_water()[1];
    let free: Vec<&Harmonic> = at
        .iter()
        .copied()
        .filter(|g| {
            g.x >= released && g.x <= x_out && !x_zones.iter().any(|z| g.x >= z.from && g.x <= z.to)
        })
        .collect();
    if free.len() < 3 {
        return None;
    }
    let x: Vec<f64> = free.iter().map(|g| g.x).collect();
    let c: Vec<Complex<f64>> = free
        .iter()
        .map(|g| Complex::from_polar(g.amplitude, g.phase))
        .collect();
    let theory_k = [wp.kappa, k2];
    let at_theory = fit(&x, &c, theory_k)?;
    // The given wave is (H/2) e^{i (k_1 x - theta_0)}: theta_0 from any gauge's theory phase.
    let theta0 = wp.kappa * free[0].x - free[0].theory_phase;
    let lag = phase_difference(at_theory.amplitude[0].arg(), -theta0);
    Some(Modes {
        gauges: free.len(),
        x: (x[0], *x.last().unwrap()),
        theory_k,
        at_theory,
        lag,
        free: fit_free(&x, &c, theory_k, 0.25),
    })
}

/// The first harmonic along the flume (left) and the gauges' series over the window (right).
/// The gauges whose elevation series the plot's right panel draws (the case's first).
const SERIES_DRAWN: usize = 6;

fn draw(path: &Path, w: &FlumeWaves) -> Result<(), String> {
    register_font();
    let e = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (1300, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(e)?;
    let (left, right) = root.split_horizontally(560);
    let h2 = 0.5 * w.height;
    let xmax = w
        .gauges
        .iter()
        .map(|g| g.at.from_inlet / w.lambda)
        .fold(0.0, f64::max)
        * 1.1
        + 0.05;
    let ratios = w.gauges.iter().map(|g| g.at.amplitude / h2);
    let (lo, hi) = ratios.fold((0.7f64, 1.2f64), |(lo, hi), r| {
        (lo.min(r - 0.05), hi.max(r + 0.05))
    });
    let mut c = ChartBuilder::on(&left)
        .caption("First harmonic along the flume", (FAMILY, 17))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..xmax, lo..hi)
        .map_err(e)?;
    axes(&mut c, "distance from the inlet / lambda", "A1 / (H/2)").map_err(e)?;
    for b in [0.95, 1.05] {
        c.draw_series(LineSeries::new([(0.0, b), (xmax, b)], BLACK.mix(0.4)))
            .map_err(e)?;
    }
    c.draw_series(LineSeries::new([(0.0, 1.0), (xmax, 1.0)], BLACK))
        .map_err(e)?
        .label("given wave (band: 5 %)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
    // Along the flume in order of distance, whatever the case's order of its gauges.
    let mut pts: Vec<(f64, f64)> = w
        .gauges
        .iter()
        .map(|g| (g.at.from_inlet / w.lambda, g.at.amplitude / h2))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    c.draw_series(LineSeries::new(pts.clone(), BLUE))
        .map_err(e)?;
    c.draw_series(pts.iter().map(|&p| Circle::new(p, 5, BLUE.filled())))
        .map_err(e)?
        .label("this run")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, BLUE.filled()));
    legend(&mut c, SeriesLabelPosition::LowerLeft, 13).map_err(e)?;
    let ymax = w
        .series
        .iter()
        .flatten()
        .map(|p| p.1.abs())
        .fold(h2, f64::max)
        * 1.2;
    let mut c = ChartBuilder::on(&right)
        .caption(
            "Elevation at the gauges over the window, beside the theory",
            (FAMILY, 17),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(w.window.0..w.window.1, -ymax..ymax)
        .map_err(e)?;
    axes(&mut c, "time [s]", "eta [m]").map_err(e)?;
    // The case's first gauges only: past six the series hide each other (a 2D twin has two
    // dozen, all of them in the left panel).
    for (k, (g, s)) in w
        .gauges
        .iter()
        .zip(&w.series)
        .enumerate()
        .take(SERIES_DRAWN)
    {
        let color = Palette99::pick(k).to_rgba();
        c.draw_series(LineSeries::new(s.iter().copied(), color))
            .map_err(e)?
            .label(format!(
                "{} ({:.2} lambda)",
                g.name,
                g.at.from_inlet / w.lambda
            ))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color));
        // The linear theory at the gauge, thin and dotted in the gauge's colour.
        c.draw_series(
            w.theory[k]
                .iter()
                .step_by(3)
                .map(|&p| Circle::new(p, 1, color.filled())),
        )
        .map_err(e)?;
    }
    c.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
        .map_err(e)?
        .label(if w.gauges.len() > SERIES_DRAWN {
            format!(
                "dotted: the linear theory at each gauge (the first {SERIES_DRAWN} of {})",
                w.gauges.len()
            )
        } else {
            "dotted: the linear theory at each gauge".to_string()
        })
        .legend(|(x, y)| Circle::new((x + 10, y), 2, BLACK.filled()));
    legend(&mut c, SeriesLabelPosition::UpperRight, 12).map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

pub fn run(args: &WavesArgs) -> Result<()> {
    let w = analyse_run(args)?;
    let png = args.run.join("waves.png");
    flume_schema::atomic::write_path_atomic(&png, |p| draw(p, &w).map_err(anyhow::Error::msg))?;
    let h2 = 0.5 * w.height;
    let t_enc = 1.0 / w.f_enc;
    let f = |v: f64| {
        if v.is_finite() {
            format!("{v}")
        } else {
            String::new()
        }
    };
    let table = args.run.join("waves.csv");
    flume_schema::atomic::write_atomic(&table, |o| {
        writeln!(
            o,
            "gauge,x_m,from_inlet_m,from_inlet_lambda,first_harmonic_m,ratio_to_h2,amplitude_error_pct,phase_rad,theory_phase_rad,phase_error_deg,period_s,period_error_pct,mean_m,drift_m,drift_pct_of_h"
        )?;
        for g in &w.gauges {
            writeln!(
                o,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                g.name,
                f(g.at.x),
                f(g.at.from_inlet),
                f(g.at.from_inlet / w.lambda),
                f(g.at.amplitude),
                f(g.at.amplitude / h2),
                f(100.0 * (g.at.amplitude / h2 - 1.0)),
                f(g.at.phase),
                f(g.at.theory_phase),
                f(phase_difference(g.at.phase, g.at.theory_phase).to_degrees()),
                f(g.period),
                f(100.0 * (g.period / t_enc - 1.0)),
                f(g.at.mean),
                f(g.drift),
                f(100.0 * g.drift / w.height)
            )?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", table.display()))?;
    let worst = |v: &dyn Fn(&GaugeWave) -> f64| {
        w.gauges.iter().map(v).fold(0.0, |a: f64, b| a.max(b.abs()))
    };
    let (refl, note) = match &w.reflection {
        Reflection::Coefficient { value, k_reflected } => (
            f(*value),
            format!("reflected wavenumber {k_reflected:.4} 1/m"),
        ),
        Reflection::Impossible => (
            String::new(),
            "no wave at the encounter frequency travels upstream against the current: the outlet cannot send one back".into(),
        ),
        Reflection::TooFewGauges => (String::new(), "fewer than two gauges".into()),
    };
    let mut rows: Vec<(&str, String)> = vec![
        ("f_enc_hz", f(w.f_enc)),
        ("t_enc_s", f(t_enc)),
        ("wave_height_m", f(w.height)),
        ("lambda_m", f(w.lambda)),
        ("window_from_s", f(w.window.0)),
        ("window_to_s", f(w.window.1)),
        ("periods", w.periods.to_string()),
        (
            "worst_amplitude_error_pct",
            f(100.0 * worst(&|g| g.at.amplitude / h2 - 1.0)),
        ),
        (
            "worst_phase_error_deg",
            f(worst(&|g| {
                phase_difference(g.at.phase, g.at.theory_phase).to_degrees()
            })),
        ),
        (
            "worst_period_error_pct",
            f(100.0 * worst(&|g| g.period / t_enc - 1.0)),
        ),
        (
            "worst_drift_pct_of_h",
            f(100.0 * worst(&|g| g.drift / w.height)),
        ),
        (
            "decay_per_wavelength_pct",
            w.decay_per_wavelength
                .map(|d| f(100.0 * d))
                .unwrap_or_default(),
        ),
        ("reflection_coefficient", refl),
        ("reflection_note", note.clone()),
    ];
    if let Some(m) = &w.modes {
        rows.extend(modes_rows(m, h2));
    }
    let keys: Vec<(String, String)> = w
        .currents
        .iter()
        .flat_map(|(name, u, wz)| {
            [
                (format!("current_{name}_u_m_s"), f(*u)),
                (format!("current_{name}_w_m_s"), f(*wz)),
                (
                    format!("current_{name}_error_pct"),
                    f(100.0 * (u / w.u0 - 1.0)),
                ),
            ]
        })
        .collect();
    rows.extend(keys.iter().map(|(k, v)| (k.as_str(), v.clone())));
    // The run's cost, so a table of runs shows what accuracy costs.
    if let Ok(r) = Table::read(&args.run.join("run.csv")) {
        for c in ["particles", "steps", "wall_time_s", "particle_steps_per_s"] {
            let v = r.str_column(c).ok().and_then(|v| v.first().cloned());
            rows.push((c, v.unwrap_or_default()));
        }
    }
    let summary = args.run.join("waves_summary.csv");
    flume_schema::atomic::write_atomic(&summary, |o| Quantities::write(&rows, o))
        .with_context(|| format!("writing {}", summary.display()))?;
    for g in &w.gauges {
        eprintln!(
            "rao waves: {:>10} {:.3} lambda from the inlet: first harmonic {:.3} H/2, period {:+.2} %, mean {:+.1} mm, drift {:+.2} % of H",
            g.name,
            g.at.from_inlet / w.lambda,
            g.at.amplitude / h2,
            100.0 * (g.period / t_enc - 1.0),
            1000.0 * g.at.mean,
            100.0 * g.drift / w.height
        );
    }
    if let Some(m) = &w.modes {
        let t = &m.at_theory;
        eprintln!(
            "rao waves: the two waves over {} free-water gauges (x {:.3} to {:.3} m; k {:.3} and {:.3} 1/m, beat {:.3} m): first {:.3} H/2, {:+.2} deg late; second {:.3} H/2; residual {:.3} H/2",
            m.gauges,
            m.x.0,
            m.x.1,
            m.theory_k[0],
            m.theory_k[1],
            crate::modes::beat_length(m.theory_k),
            t.amplitude[0].norm() / h2,
            m.lag.to_degrees(),
            t.amplitude[1].norm() / h2,
            t.residual / h2
        );
        match &m.free {
            Some(fr) => eprintln!(
                "rao waves: with free wavenumbers: k1 {:.4} ({:+.2} % of the theory's), k2 {:.4} ({:+.2} %): first {:.3} H/2, second {:.3} H/2; residual {:.3} H/2",
                fr.k[0],
                100.0 * (fr.k[0] / m.theory_k[0] - 1.0),
                fr.k[1],
                100.0 * (fr.k[1] / m.theory_k[1] - 1.0),
                fr.amplitude[0].norm() / h2,
                fr.amplitude[1].norm() / h2,
                fr.residual / h2
            ),
            None => eprintln!(
                "rao waves: the free-water gauges span less than a beat (or are under four): no fit with free wavenumbers"
            ),
        }
    }
    eprintln!(
        "rao waves: {} periods over [{:.3}, {:.3}] s; decay {} per wavelength; reflection {} -> {}, {}",
        w.periods,
        w.window.0,
        w.window.1,
        w.decay_per_wavelength
            .map(|d| format!("{:.2} %", 100.0 * d))
            .unwrap_or_else(|| "n/a".into()),
        match &w.reflection {
            Reflection::Coefficient { value, .. } => format!("{:.2} % ({note})", 100.0 * value),
            _ => note,
        },
        table.display(),
        summary.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deep(u0: f64, f_enc: f64) -> WaveParams {
        WaveParams {
            f_enc,
            kappa: 1.0,
            height: 0.1,
            u0,
            depth: None,
            gravity: 9.81,
        }
    }

    #[test]
    fn an_upstream_wave_exists_only_where_u0_omega_is_under_g_over_4() {
        // Deep water: sqrt(g k) = omega + k U0 has roots only if omega U0 < g / 4.
        let g = 9.81;
        for (u0, w) in [
            (0.0, 3.0),
            (0.5, 4.0),
            (1.0, 2.3),
            (3.5, 10.034),
            (1.0, 2.6),
        ] {
            let p = deep(u0, w / (2.0 * PI));
            let k = p.reflected_wavenumber();
            assert_eq!(k.is_some(), u0 * w < g / 4.0, "U0 {u0}, omega {w}: {k:?}");
            if let Some(k) = k {
                assert!(((g * k).sqrt() - (w + k * u0)).abs() < 1e-9);
                // Still water: the incident wave's own wavenumber.
                if u0 == 0.0 {
                    assert!((k - w * w / g).abs() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn two_waves_are_separated() {
        let (k_i, k_r) = (1.7, 2.3);
        let x = [0.5, 0.9, 1.4, 2.2];
        for r in [0.0, 0.05, 0.3] {
            let (ai, ar) = (
                Complex::from_polar(0.04, 0.3),
                Complex::from_polar(0.04 * r, -1.2),
            );
            let c: Vec<Complex<f64>> = x
                .iter()
                .map(|&x| {
                    ai * Complex::from_polar(1.0, k_i * x) + ar * Complex::from_polar(1.0, -k_r * x)
                })
                .collect();
            let got = separate(&x, &c, k_i, k_r).unwrap();
            assert!((got - r).abs() < 1e-9, "{got} against {r}");
        }
    }

    #[test]
    fn upcrossings_give_the_period() {
        let t: Vec<f64> = (0..5000).map(|i| i as f64 * 0.002).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| 0.3 + 0.02 * (2.0 * PI * t / 0.6262 + 0.4).sin())
            .collect();
        let p = upcrossing_period(&t, &y, 0.3).unwrap();
        assert!((p - 0.6262).abs() < 1e-5, "{p}");
        // A ripple of 5 % of the amplitude at 40 times the frequency crosses the mean several
        // times a wave; the period stays the wave's.
        let rippled: Vec<f64> = t
            .iter()
            .zip(&y)
            .map(|(&t, &y)| y + 0.001 * (2.0 * PI * 40.0 * t / 0.6262).sin())
            .collect();
        let naive = rippled
            .windows(2)
            .filter(|w| w[0] < 0.3 && w[1] >= 0.3)
            .count();
        assert!(
            naive > 20,
            "the ripple must cross the mean more than once a wave: {naive}"
        );
        let p = upcrossing_period(&t, &rippled, 0.3).unwrap();
        assert!((p - 0.6262).abs() < 1e-3, "{p}");
    }
}
