//! Heave and pitch statistics of a periodic response: transient cut, an integer number of
//! encounter periods, least-squares harmonics, and the paper's mean half peak-to-trough.

use std::f64::consts::PI;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MotionError {
    #[error("{path}: line {line}: {column} is {value} at time {time} s")]
    NotFinite {
        path: String,
        line: usize,
        column: &'static str,
        value: f64,
        time: f64,
    },
    #[error("{path}: line {line}: time {time} s does not increase (previous sample at {prev} s)")]
    NotMonotonic {
        path: String,
        line: usize,
        time: f64,
        prev: f64,
    },
    #[error(
        "{path}: line {line}: gap in the series, {gap} s between samples at {from} s and {to} s (more than 5 times the median step {median} s)"
    )]
    Gap {
        path: String,
        line: usize,
        gap: f64,
        from: f64,
        to: f64,
        median: f64,
    },
    #[error("{path}: {message}")]
    TooShort { path: String, message: String },
    #[error("{path}: {message}")]
    Sampling { path: String, message: String },
    #[error("encounter frequency {0} Hz is not a positive number")]
    Frequency(f64),
}

/// How the initial transient is cut.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Transient {
    /// Drop everything before this time [s].
    Time(f64),
    /// Drop this many encounter periods from the start of the series.
    Periods(f64),
    /// Drop periods until the period-to-period amplitude settles within the tolerance, the
    /// periods counted from `after` [s] (the wave's full height; before the series: its start).
    Auto { tolerance: f64, after: f64 },
}

impl Transient {
    pub fn describe(&self) -> String {
        match self {
            Transient::Time(t) => format!("time({t} s)"),
            Transient::Periods(n) => format!("periods({n})"),
            Transient::Auto { tolerance, after } => {
                format!(
                    "auto(settled within {} % after {after} s)",
                    100.0 * tolerance
                )
            }
        }
    }
}

/// The statistics of one signal over the analysis window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    pub mean: f64,
    /// Amplitudes of harmonics 1, 2, 3 of the encounter frequency.
    pub amplitude: [f64; 3],
    /// Phases [rad] of harmonics 1, 2, 3: signal = mean + sum A_n cos(n omega t - phase_n).
    pub phase: [f64; 3],
    /// Mean over the window's periods of (max - min) / 2.
    pub half_peak_to_trough: f64,
    /// RMS of the residual of the three-harmonic fit.
    pub fit_rms: f64,
    /// The largest relative departure of one period's first harmonic (fitted over that period
    /// alone) from the window's: how settled the window is (0 for a periodic signal).
    pub period_spread: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    pub f_enc: f64,
    pub transient: Transient,
    /// End of the transient: the first time the window may use.
    pub transient_end: f64,
    pub window: (f64, f64),
    pub periods: usize,
    pub samples: usize,
    pub heave: Stats,
    pub pitch: Stats,
}

/// The median interval between successive times (None under two times).
pub fn median_step(time: &[f64]) -> Option<f64> {
    let mut steps: Vec<f64> = time.windows(2).map(|p| p[1] - p[0]).collect();
    steps.sort_by(f64::total_cmp);
    steps.get(steps.len() / 2).copied()
}

/// Checks the time series: finite values, strictly increasing time, no gaps (a step over 5 times
/// the median step). `first_line` is the file line of sample 0 (2 for a CSV with a header).
pub fn check_series(
    path: &str,
    time: &[f64],
    cols: &[(&'static str, &[f64])],
    first_line: usize,
) -> Result<(), MotionError> {
    for (i, &t) in time.iter().enumerate() {
        for &(column, v) in std::iter::once(&("time_s", time)).chain(cols) {
            if !v[i].is_finite() {
                return Err(MotionError::NotFinite {
                    path: path.into(),
                    line: first_line + i,
                    column,
                    value: v[i],
                    time: t,
                });
            }
        }
        if i > 0 && t <= time[i - 1] {
            return Err(MotionError::NotMonotonic {
                path: path.into(),
                line: first_line + i,
                time: t,
                prev: time[i - 1],
            });
        }
    }
    if time.len() < 3 {
        return Err(MotionError::TooShort {
            path: path.into(),
            message: format!(
                "{} samples: a series needs many samples per period",
                time.len()
            ),
        });
    }
    let median = median_step(time).expect("three samples or more");
    for (i, p) in time.windows(2).enumerate() {
        if p[1] - p[0] > 5.0 * median {
            return Err(MotionError::Gap {
                path: path.into(),
                line: first_line + i + 1,
                gap: p[1] - p[0],
                from: p[0],
                to: p[1],
                median,
            });
        }
    }
    Ok(())
}

/// Least-squares fit of mean + three harmonics of omega to (t, y); returns the statistics
/// without the peak-to-trough (filled by the caller).
pub(crate) fn fit(t: &[f64], y: &[f64], omega: f64) -> Stats {
    let h = harmonics(t, y, omega, 3)
        .expect("the sampling checks (8 samples a period, 2 periods) keep the equations regular");
    let mut s = Stats {
        mean: h.mean,
        fit_rms: h.rms,
        ..Default::default()
    };
    for n in 0..3 {
        s.amplitude[n] = h.amplitude[n];
        s.phase[n] = h.phase[n];
    }
    s
}

/// A least-squares fit of y = mean + sum_n A_n cos(n omega t - phase_n), n = 1..=harmonics.
#[derive(Debug, Clone, PartialEq)]
pub struct Harmonics {
    pub mean: f64,
    pub amplitude: Vec<f64>,
    pub phase: Vec<f64>,
    /// RMS of the residual.
    pub rms: f64,
}

/// The fit of `harmonics` harmonics of omega to (t, y); None where the equations are singular
/// (too few samples, or a sampling that aliases one harmonic onto another). It needs more than
/// 2 `harmonics` samples a period: `rao envelope` fits two to snapshots 4.5 a period, motion
/// three to series 8 or more.
pub fn harmonics(t: &[f64], y: &[f64], omega: f64, harmonics: usize) -> Option<Harmonics> {
    let n = 2 * harmonics + 1;
    let basis = |t: f64| -> nalgebra::DVector<f64> {
        let mut b = nalgebra::DVector::from_element(n, 1.0);
        for k in 1..=harmonics {
            let (s, c) = (k as f64 * omega * t).sin_cos();
            b[2 * k - 1] = c;
            b[2 * k] = s;
        }
        b
    };
    // Normal equations solved by LU with partial pivoting (nalgebra): the basis is
    // near-orthogonal over an integer number of periods (condition number ~ 2), so they are as
    // exact as a QR of the samples would be.
    let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
    let mut rhs = nalgebra::DVector::<f64>::zeros(n);
    for (&ti, &yi) in t.iter().zip(y) {
        let b = basis(ti);
        a += &b * b.transpose();
        rhs += &b * yi;
    }
    let coef = a.lu().solve(&rhs)?;
    let ss: f64 = t
        .iter()
        .zip(y)
        .map(|(&ti, &yi)| (yi - basis(ti).dot(&coef)).powi(2))
        .sum();
    Some(Harmonics {
        mean: coef[0],
        amplitude: (1..=harmonics)
            .map(|k| coef[2 * k - 1].hypot(coef[2 * k]))
            .collect(),
        phase: (1..=harmonics)
            .map(|k| coef[2 * k].atan2(coef[2 * k - 1]))
            .collect(),
        rms: (ss / t.len() as f64).sqrt(),
    })
}

/// Which of the `n` periods [start + k T, start + (k+1) T) holds time t (None: none of them).
fn period_index(t: f64, start: f64, period: f64, n: usize) -> Option<usize> {
    let k = ((t - start) / period).floor();
    (k >= 0.0 && (k as usize) < n).then_some(k as usize)
}

/// Half peak-to-trough of each complete period [start + k T, start + (k+1) T), k < n.
fn half_ptt_per_period(t: &[f64], y: &[f64], start: f64, period: f64, n: usize) -> Vec<f64> {
    let mut lo = vec![f64::INFINITY; n];
    let mut hi = vec![f64::NEG_INFINITY; n];
    for (&ti, &yi) in t.iter().zip(y) {
        if let Some(k) = period_index(ti, start, period, n) {
            lo[k] = lo[k].min(yi);
            hi[k] = hi[k].max(yi);
        }
    }
    lo.iter().zip(&hi).map(|(l, h)| 0.5 * (h - l)).collect()
}

/// The largest |A_k - A| / A over the `n` whole periods [start + k T, start + (k+1) T), A_k the
/// first harmonic of the window's three-harmonic fit over period k alone and `a` the window's
/// (0 where `a` is 0): the sampling check gives a period 8 samples or more for its 7 unknowns,
/// and fitting the higher harmonics too keeps them out of A_k on uneven samples (a first
/// harmonic alone took 5e-4 of it from a second harmonic of an eighth of its size).
fn period_spread(t: &[f64], y: &[f64], start: f64, period: f64, n: usize, a: f64) -> f64 {
    if a <= 0.0 {
        return 0.0;
    }
    // The periods binned as the half peak-to-trough bins them, in one pass over the samples.
    let mut bins: Vec<(Vec<f64>, Vec<f64>)> = vec![(Vec::new(), Vec::new()); n];
    for (&ti, &yi) in t.iter().zip(y) {
        if let Some(k) = period_index(ti, start, period, n) {
            bins[k].0.push(ti);
            bins[k].1.push(yi);
        }
    }
    let omega = 2.0 * PI / period;
    bins.iter()
        .filter_map(|(ts, ys)| harmonics(ts, ys, omega, 3))
        .map(|h| (h.amplitude[0] - a).abs() / a)
        .fold(0.0, f64::max)
}

/// First period index from which every later per-period amplitude lies within `tol` of the
/// mean of those periods (relative, with a floor so a motionless signal counts as settled).
fn settled_from(h: &[f64], tol: f64) -> usize {
    let hmax = h.iter().cloned().fold(0.0, f64::max);
    (0..h.len())
        .find(|&k| {
            let tail = &h[k..];
            let m = tail.iter().sum::<f64>() / tail.len() as f64;
            let scale = m.max(1e-3 * hmax).max(1e-300);
            tail.iter().all(|v| (v - m).abs() <= tol * scale)
        })
        .unwrap_or(h.len())
}

/// The samples of the analysis window starting at `from` (to the series' end), with a rounding
/// allowance of 1e-12 period: what the fit uses, and what the loads (loads.rs) use.
pub fn window_samples(time: &[f64], from: f64, period: f64) -> Vec<usize> {
    (0..time.len())
        .filter(|&i| time[i] >= from - 1e-12 * period)
        .collect()
}

/// Analyses heave (already relative to rest) and pitch sampled at `time`.
pub fn analyse(
    path: &str,
    time: &[f64],
    heave: &[f64],
    pitch: &[f64],
    f_enc: f64,
    transient: Transient,
) -> Result<Analysis, MotionError> {
    if !(f_enc.is_finite() && f_enc > 0.0) {
        return Err(MotionError::Frequency(f_enc));
    }
    let period = 1.0 / f_enc;
    let omega = 2.0 * PI * f_enc;
    let (t0, t_last) = (time[0], time[time.len() - 1]);
    let per_period = period / ((t_last - t0) / (time.len() - 1) as f64);
    if per_period < 8.0 {
        return Err(MotionError::Sampling {
            path: path.into(),
            message: format!(
                "only {per_period:.1} samples per encounter period ({period:.4} s); the third harmonic needs at least 8"
            ),
        });
    }
    let transient_end = match transient {
        // A cut before the first sample cuts nothing: the series starts at t0.
        Transient::Time(t) => t.max(t0),
        Transient::Periods(n) => t0 + n * period,
        Transient::Auto { tolerance, after } => {
            let from = t0.max(after);
            let n = ((t_last - from) / period + 1e-9).floor().max(0.0) as usize;
            let kh = settled_from(
                &half_ptt_per_period(time, heave, from, period, n),
                tolerance,
            );
            let kp = settled_from(
                &half_ptt_per_period(time, pitch, from, period, n),
                tolerance,
            );
            from + kh.max(kp) as f64 * period
        }
    };
    let available = (t_last - transient_end) / period;
    let periods = (available + 1e-9).floor().max(0.0) as usize;
    if periods < 2 {
        let why = match transient {
            Transient::Auto { .. } => "the amplitude has not settled early enough".to_string(),
            _ => format!("the transient cut at {transient_end:.4} s"),
        };
        return Err(MotionError::TooShort {
            path: path.into(),
            message: format!(
                "series [{t0}, {t_last}] s leaves {available:.2} encounter periods ({period:.4} s) after the transient ({why}); at least 2 are needed"
            ),
        });
    }
    // The latest whole periods: the most settled part of the series.
    let window = (t_last - periods as f64 * period, t_last);
    let sel = window_samples(time, window.0, period);
    let ts: Vec<f64> = sel.iter().map(|&i| time[i]).collect();
    let stats = |y: &[f64]| -> Result<Stats, MotionError> {
        let ys: Vec<f64> = sel.iter().map(|&i| y[i]).collect();
        let mut s = fit(&ts, &ys, omega);
        let h = half_ptt_per_period(&ts, &ys, window.0, period, periods);
        // A period without a sample has no peak or trough (its half height would be -inf).
        if let Some(k) = h.iter().position(|v| !v.is_finite()) {
            return Err(MotionError::TooShort {
                path: path.into(),
                message: format!(
                    "encounter period {k} of the window [{:.4}, {:.4}] s holds no sample",
                    window.0 + k as f64 * period,
                    window.0 + (k + 1) as f64 * period
                ),
            });
        }
        s.half_peak_to_trough = h.iter().sum::<f64>() / h.len() as f64;
        s.period_spread = period_spread(&ts, &ys, window.0, period, periods, s.amplitude[0]);
        Ok(s)
    };
    Ok(Analysis {
        f_enc,
        transient,
        transient_end,
        window,
        periods,
        samples: ts.len(),
        heave: stats(heave)?,
        pitch: stats(pitch)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_recovers_harmonics_exactly_on_clean_signals() {
        let w = 2.0 * PI * 1.6;
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * 0.0031).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                0.2 + 0.03 * (w * t - 0.4).cos()
                    + 0.004 * (2.0 * w * t - 1.1).cos()
                    + 0.001 * (3.0 * w * t + 2.0).cos()
            })
            .collect();
        let s = fit(&t, &y, w);
        assert!((s.mean - 0.2).abs() < 1e-12);
        assert!((s.amplitude[0] - 0.03).abs() < 1e-12 && (s.phase[0] - 0.4).abs() < 1e-9);
        assert!((s.amplitude[1] - 0.004).abs() < 1e-12 && (s.phase[1] - 1.1).abs() < 1e-9);
        assert!((s.amplitude[2] - 0.001).abs() < 1e-12 && (s.phase[2] + 2.0).abs() < 1e-9);
        assert!(s.fit_rms < 1e-12);
    }
}
