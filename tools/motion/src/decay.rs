//! Free-decay analysis: the damping ratio and period of a body released from an offset and left
//! to oscillate (the roll decay test of the paper's Section 5.1; heave or pitch of a hull let go
//! at rest).
//!
//! The response of a linearly damped oscillator, x(t) = A e^(-zeta omega_n t) cos(omega_d t + phi),
//! crosses its rest value every half damped period T_d / 2 and its successive extrema (peaks and
//! troughs alike) shrink by the same factor each half cycle:
//!
//! ```text
//! ln |x_k| = ln |x_0| - k delta / 2,   delta = 2 pi zeta / sqrt(1 - zeta^2),
//! zeta = delta / sqrt(4 pi^2 + delta^2),   T_n = T_d sqrt(1 - zeta^2).
//! ```
//!
//! The release itself is extremum 0 (the body starts at rest, so its velocity is zero there). A
//! series that starts with the body held (the case's `release`: the value repeated exactly) is
//! analysed from its last held sample.
//! Over the first n oscillations (extrema 0..=2n) the logarithmic decrement delta is the
//! least-squares slope of ln |x_k| against k, which uses every extremum and tolerates a small
//! error in the rest value (it raises the peaks and lowers the troughs alike); the same-sign
//! estimate ln(x_0 / x_2n) / n is given beside it. T_d is twice the least-squares slope of the
//! rest crossings' times against their index.
//!
//! SPH series carry high-frequency pressure noise, so a crossing counts only once the signal
//! has gone past the rest value by a band (a fraction of the initial offset), and each extremum
//! is the vertex of a least-squares parabola over +- T_d / 16 around the largest sample of its
//! half cycle: the parabola's error on a cosine over that window is below 1e-3 of the amplitude,
//! the same for every extremum, so the decrement does not see it.

use crate::analysis::{MotionError, check_series};
use std::f64::consts::PI;

/// What the analysis is asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecayOptions {
    /// Oscillations (full cycles) from the release that the decrement and period use.
    pub oscillations: usize,
    /// The rest (equilibrium) value the signal decays to.
    pub rest: f64,
    /// Hysteresis of the crossing detection, as a fraction of the initial offset.
    pub band: f64,
}

/// One extremum of the decay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    pub time: f64,
    /// Value relative to the rest value.
    pub offset: f64,
}

/// The result of a decay analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct Decay {
    pub options: DecayOptions,
    /// Every extremum found, the release first; the first 2n + 1 are the ones used.
    pub extrema: Vec<Extremum>,
    /// Every rest crossing found (interpolated linearly between samples).
    pub crossings: Vec<f64>,
    /// Offset at the release, relative to the rest value.
    pub initial_offset: f64,
    pub period_damped: f64,
    pub period_natural: f64,
    /// Least-squares logarithmic decrement over the extrema used (per full cycle).
    pub log_decrement: f64,
    /// The same fit's ln |x| at the release: |x_k| = exp(ln_offset_fit - k delta / 2).
    pub ln_offset_fit: f64,
    pub damping_ratio: f64,
    /// ln(x_0 / x_2n) / n: the same-sign estimate.
    pub log_decrement_peaks: f64,
    pub damping_ratio_peaks: f64,
}

/// zeta from the logarithmic decrement per cycle.
pub fn damping_ratio(log_decrement: f64) -> f64 {
    log_decrement / (4.0 * PI * PI + log_decrement * log_decrement).sqrt()
}

impl Decay {
    /// The extrema the decrement used: the release and the next 2n.
    pub fn used(&self) -> &[Extremum] {
        &self.extrema[..2 * self.options.oscillations + 1]
    }

    /// The damping ratio of each half cycle, from extremum k - 1 to k (k >= 1): how the damping
    /// changes with the amplitude.
    pub fn half_cycle_ratio(&self, k: usize) -> f64 {
        let (a, b) = (self.extrema[k - 1].offset, self.extrema[k].offset);
        damping_ratio(2.0 * (a / b).abs().ln())
    }
}

/// Least-squares straight line through (x_i, y_i): (intercept, slope).
fn line(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let slope = sxy / sxx;
    (my - slope * mx, slope)
}

/// The vertex of a least-squares parabola through the samples within `half_width` of sample
/// `m`, if it curves the way `sign` says and the vertex lies in the window; else sample m.
fn refine(time: &[f64], x: &[f64], m: usize, half_width: f64, sign: f64) -> Extremum {
    let tm = time[m];
    let sample = Extremum {
        time: tm,
        offset: x[m],
    };
    let idx: Vec<usize> = (0..time.len())
        .filter(|&i| (time[i] - tm).abs() <= half_width)
        .collect();
    if idx.len() < 5 || idx[0] == m || *idx.last().unwrap() == m {
        return sample;
    }
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    let mut r = nalgebra::Vector3::<f64>::zeros();
    for &i in &idx {
        let s = (time[i] - tm) / half_width;
        let b = nalgebra::Vector3::new(1.0, s, s * s);
        a += b * b.transpose();
        r += b * x[i];
    }
    let Some(c) = a.lu().solve(&r) else {
        return sample;
    };
    if c[2] * sign >= 0.0 {
        return sample;
    }
    let s = -c[1] / (2.0 * c[2]);
    if s.abs() > 1.0 {
        return sample;
    }
    Extremum {
        time: tm + s * half_width,
        offset: c[0] + c[1] * s + c[2] * s * s,
    }
}

/// Analyses the free decay of `y` sampled at `time`.
pub fn analyse_decay(
    path: &str,
    time: &[f64],
    y: &[f64],
    column: &'static str,
    o: DecayOptions,
) -> Result<Decay, MotionError> {
    check_series(path, time, &[(column, y)], 2)?;
    let short = |message: String| MotionError::TooShort {
        path: path.into(),
        message,
    };
    let held = y.iter().take_while(|v| **v == y[0]).count();
    if held == y.len() && y[0] != o.rest {
        return Err(short(format!(
            "{column} never leaves its first value {}: the body was never released",
            y[0]
        )));
    }
    let (time, y) = (&time[held - 1..], &y[held - 1..]);
    if o.oscillations == 0 {
        return Err(short("asked for 0 oscillations".into()));
    }
    if !(o.band > 0.0 && o.band < 0.5) {
        return Err(short(format!("band {}: must lie in (0, 0.5)", o.band)));
    }
    let x: Vec<f64> = y.iter().map(|v| v - o.rest).collect();
    let a0 = x[0];
    if a0.abs() == 0.0 {
        return Err(short(format!(
            "{column} starts at the rest value {}: nothing decays",
            o.rest
        )));
    }
    let band = o.band * a0.abs();
    // Rest crossings with hysteresis: in half cycle k the signal has the sign s; the crossing is
    // where it last left the s side before going past -s band.
    let mut crossings = Vec::new();
    let mut ends = Vec::new(); // last sample on the s side of each half cycle
    let mut s = a0.signum();
    let mut last_side = 0;
    for i in 0..x.len() {
        if s * x[i] >= 0.0 {
            last_side = i;
        } else if s * x[i] < -band {
            let j = last_side;
            let f = x[j] / (x[j] - x[j + 1]);
            crossings.push(time[j] + f * (time[j + 1] - time[j]));
            ends.push(j);
            s = -s;
        }
    }
    let half = match crossings.len() {
        0 => {
            return Err(short(format!(
                "{column} never crosses its rest value {} (by more than {:.3e}): no oscillation in {} s",
                o.rest,
                band,
                time[time.len() - 1] - time[0]
            )));
        }
        1 => 2.0 * (crossings[0] - time[0]),
        n => (crossings[n - 1] - crossings[0]) / (n - 1) as f64,
    };
    // Extrema: the release, then the largest |x| of each half cycle between crossings; the half
    // cycle after the last crossing counts if the series goes on a quarter of a half period
    // past its largest sample.
    let mut extrema = vec![Extremum {
        time: time[0],
        offset: a0,
    }];
    let t_end = time[time.len() - 1];
    for k in 0..crossings.len() {
        let from = ends[k] + 1;
        let to = ends.get(k + 1).copied().unwrap_or(x.len() - 1);
        let sign = if k % 2 == 0 {
            -a0.signum()
        } else {
            a0.signum()
        };
        let m = (from..=to)
            .max_by(|&a, &b| (sign * x[a]).total_cmp(&(sign * x[b])))
            .expect("a half cycle holds at least the sample past the crossing");
        if k + 1 == crossings.len() && t_end - time[m] < 0.25 * half {
            break;
        }
        extrema.push(refine(time, &x, m, half / 8.0, sign));
    }
    let n = o.oscillations;
    if extrema.len() < 2 * n + 1 || crossings.len() < 2 * n {
        return Err(short(format!(
            "{} s of {column} hold {} extrema after the release ({} half cycles), {} oscillations need {}: run longer or ask for fewer --oscillations",
            t_end - time[0],
            extrema.len() - 1,
            crossings.len(),
            n,
            2 * n
        )));
    }
    let used = &extrema[..2 * n + 1];
    let k: Vec<f64> = (0..used.len()).map(|k| k as f64).collect();
    let ln: Vec<f64> = used.iter().map(|e| e.offset.abs().ln()).collect();
    let (ln_offset_fit, slope) = line(&k, &ln);
    let log_decrement = -2.0 * slope;
    let log_decrement_peaks = (used[0].offset / used[2 * n].offset).ln() / n as f64;
    let c = &crossings[..2 * n];
    let ci: Vec<f64> = (0..c.len()).map(|k| k as f64).collect();
    let period_damped = 2.0 * line(&ci, c).1;
    let zeta = damping_ratio(log_decrement);
    Ok(Decay {
        options: o,
        extrema,
        crossings,
        initial_offset: a0,
        period_damped,
        period_natural: period_damped * (1.0 - zeta * zeta).sqrt(),
        log_decrement,
        ln_offset_fit,
        damping_ratio: zeta,
        log_decrement_peaks,
        damping_ratio_peaks: damping_ratio(log_decrement_peaks),
    })
}

/// The rest value of a series that decays to an unknown equilibrium. Three successive extrema
/// e1, e2, e3 of a linear decay about r shrink geometrically, e - r = A (-q)^k, so r = (e1 e3 -
/// e2^2) / (e1 + e3 - 2 e2) exactly; over every triple, r is the least-squares solution of
/// r D = N (the large early swings weigh most, where the noise matters least). The extrema are
/// found again about each estimate, three passes from the mean of the series' second half.
pub fn estimate_rest(path: &str, time: &[f64], y: &[f64], column: &'static str, band: f64) -> f64 {
    let half = &y[y.len() / 2..];
    let mut rest = half.iter().sum::<f64>() / half.len() as f64;
    for _ in 0..3 {
        let o = DecayOptions {
            oscillations: 1,
            rest,
            band,
        };
        let Ok(d) = analyse_decay(path, time, y, column, o) else {
            break;
        };
        let (mut nd, mut dd) = (0.0, 0.0);
        for w in d.extrema.windows(3) {
            // Offsets from the current estimate: the same formula, without cancellation.
            let [e1, e2, e3] = [w[0], w[1], w[2]].map(|e| e.offset);
            let (n, den) = (e1 * e3 - e2 * e2, e1 + e3 - 2.0 * e2);
            nd += n * den;
            dd += den * den;
        }
        if dd > 0.0 {
            rest += nd / dd;
        }
    }
    rest
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(n: usize, rest: f64) -> DecayOptions {
        DecayOptions {
            oscillations: n,
            rest,
            band: 0.02,
        }
    }

    /// x(t) released from rest at x0: the exact solution of x'' + 2 zeta wn x' + wn^2 x = 0.
    fn oscillator(zeta: f64, tn: f64, x0: f64, t: f64) -> f64 {
        let wn = 2.0 * PI / tn;
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        x0 * (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin())
    }

    fn series(zeta: f64, tn: f64, x0: f64, rest: f64, dt: f64, end: f64) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..=(end / dt).round() as usize)
            .map(|i| i as f64 * dt)
            .collect();
        let y = t
            .iter()
            .map(|&t| rest + oscillator(zeta, tn, x0, t))
            .collect();
        (t, y)
    }

    #[test]
    fn exact_oscillator_gives_its_damping_and_periods() {
        for &zeta in &[0.02, 0.064, 0.15] {
            let (t, y) = series(zeta, 0.93, 0.2379, 0.0, 0.005, 4.0);
            let d = analyse_decay("exact", &t, &y, "roll_rad", opts(3, 0.0)).unwrap();
            // The parabola vertex is within 1e-4 of each extremum; the decrement over six half
            // cycles is within 1e-3 relative.
            assert!(
                (d.damping_ratio - zeta).abs() < 1e-3 * zeta + 2e-5,
                "{zeta}: {d:?}"
            );
            assert!(
                (d.damping_ratio_peaks - zeta).abs() < 1e-3 * zeta + 2e-5,
                "{d:?}"
            );
            let td = 0.93 / (1.0 - zeta * zeta).sqrt();
            assert!(
                (d.period_damped - td).abs() < 1e-4 * td,
                "{} {td}",
                d.period_damped
            );
            assert!(
                (d.period_natural - 0.93).abs() < 2e-4,
                "{}",
                d.period_natural
            );
            for k in 1..=6 {
                assert!((d.half_cycle_ratio(k) - zeta).abs() < 2e-3 * zeta + 1e-4);
            }
        }
    }

    #[test]
    fn a_held_start_is_skipped_to_the_release() {
        // Held at x0 for 0.4 s, then released: the same decay as released at t = 0, shifted.
        let (t, y) = series(0.064, 0.93, 0.2379, 0.0, 0.005, 4.0);
        let free = analyse_decay("free", &t, &y, "roll_rad", opts(3, 0.0)).unwrap();
        let hold = 80;
        let th: Vec<f64> = (0..hold)
            .map(|i| i as f64 * 0.005)
            .chain(t.iter().map(|v| v + 0.4))
            .collect();
        let yh: Vec<f64> = std::iter::repeat_n(y[0], hold)
            .chain(y.iter().copied())
            .collect();
        let d = analyse_decay("held", &th, &yh, "roll_rad", opts(3, 0.0)).unwrap();
        assert!(
            (d.damping_ratio - free.damping_ratio).abs() < 1e-12,
            "{d:?}"
        );
        assert!((d.period_damped - free.period_damped).abs() < 1e-12);
        assert!(
            (d.extrema[0].time - 0.4).abs() < 1e-12
                && (d.extrema[1].time - free.extrema[1].time - 0.4).abs() < 1e-9
        );
        let flat = vec![0.1; 50];
        let e = analyse_decay("flat", &th[..50], &flat, "roll_rad", opts(1, 0.0)).unwrap_err();
        assert!(e.to_string().contains("never released"), "{e}");
    }

    #[test]
    fn noise_and_an_offset_rest_value() {
        // A heave decay about z = 0.123 m with uniform pseudo-random noise of +-0.5 % of the
        // initial offset on every sample: the band keeps the crossings those of the clean
        // series, and the parabolas keep the ratio within 3 % of itself.
        let (t, clean) = series(0.07, 0.6, -0.02, 0.123, 0.002, 3.0);
        let exact = analyse_decay("clean", &t, &clean, "z_m", opts(3, 0.123)).unwrap();
        let mut y = clean.clone();
        let mut r = 12345u64;
        for v in &mut y {
            r = r
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            *v += 1e-4 * (((r >> 33) as f64 / (1u64 << 31) as f64) - 1.0);
        }
        let d = analyse_decay("noisy", &t, &y, "z_m", opts(3, 0.123)).unwrap();
        assert_eq!(
            d.crossings.len(),
            exact.crossings.len(),
            "{:?}",
            d.crossings
        );
        assert!((d.damping_ratio - 0.07).abs() < 0.03 * 0.07, "{d:?}");
        assert!((d.period_natural - 0.6).abs() < 3e-3, "{d:?}");
    }

    #[test]
    fn too_short_or_no_oscillation_is_refused() {
        let (t, y) = series(0.064, 0.93, 0.2, 0.0, 0.005, 2.0);
        let e = analyse_decay("short", &t, &y, "roll_rad", opts(3, 0.0)).unwrap_err();
        assert!(e.to_string().contains("run longer"), "{e}");
        let y: Vec<f64> = t.iter().map(|t| 0.2 * (-t).exp()).collect(); // overdamped
        let e = analyse_decay("over", &t, &y, "roll_rad", opts(3, 0.0)).unwrap_err();
        assert!(e.to_string().contains("never crosses"), "{e}");
        let e = analyse_decay("rest", &t, &vec![0.0; t.len()], "roll_rad", opts(3, 0.0));
        assert!(e.unwrap_err().to_string().contains("nothing decays"));
    }
}
