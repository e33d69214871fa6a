//! What a seakeeping test reports beside the RAO: the vertical accelerations at the CG and at
//! points along the hull (first harmonic, peak and the mean of the highest tenth of the peaks),
//! the phases of heave and pitch against the wave crest at the CG, and the resistance in waves
//! with the added resistance over calm water.
//!
//! Accelerations are kinematic (gravity excluded, up positive): a point `ahead` metres ahead of
//! the CG towards the bow, at the CG's height in the body frame, stands at
//! z_P = z + ahead sin(pitch) (pitch bow up positive, docs/conventions.md) and moves at
//! v_P = vz + ahead cos(pitch) wy. Where the series has the solver's velocities (vz_m_s,
//! wy_rad_s) the acceleration is their derivative; otherwise the second derivative of z_P. Both
//! are central differences on the series' own uneven steps (exact for a parabola), one-sided at
//! the ends.

use std::f64::consts::PI;

/// Standard gravity, for accelerations in g.
pub const G: f64 = 9.80665;

/// A point of the hull whose vertical acceleration motion reports: `ahead` [m] ahead of the CG.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    pub name: String,
    pub ahead: f64,
}

impl std::str::FromStr for Point {
    type Err = String;
    /// `NAME:AHEAD`, e.g. `bow:0.7286`.
    fn from_str(s: &str) -> Result<Point, String> {
        let (name, ahead) = s.split_once(':').ok_or_else(|| {
            format!("{s:?}: give NAME:AHEAD (metres ahead of the CG), e.g. bow:0.73")
        })?;
        let ok_name = !name.is_empty()
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            && name != "cg";
        if !ok_name {
            return Err(format!(
                "{s:?}: the point's name must be letters, digits or _ (and not cg, which is always reported)"
            ));
        }
        match ahead.parse::<f64>() {
            Ok(a) if a.is_finite() => Ok(Point {
                name: name.into(),
                ahead: a,
            }),
            _ => Err(format!("{s:?}: {ahead:?} is not a distance in metres")),
        }
    }
}

/// The derivative of y(t) on uneven steps: the three-point central difference (exact for a
/// parabola), one-sided three-point at the ends.
pub fn derivative(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let d3 = |i0: usize, at: usize| -> f64 {
        // The derivative at t[at] of the parabola through samples i0, i0+1, i0+2.
        let (x0, x1, x2) = (t[i0], t[i0 + 1], t[i0 + 2]);
        let (y0, y1, y2) = (y[i0], y[i0 + 1], y[i0 + 2]);
        let x = t[at];
        y0 * ((x - x1) + (x - x2)) / ((x0 - x1) * (x0 - x2))
            + y1 * ((x - x0) + (x - x2)) / ((x1 - x0) * (x1 - x2))
            + y2 * ((x - x0) + (x - x1)) / ((x2 - x0) * (x2 - x1))
    };
    (0..n)
        .map(|i| match i {
            0 => d3(0, 0),
            _ if i == n - 1 => d3(n - 3, n - 1),
            _ => d3(i - 1, i),
        })
        .collect()
}

/// The second derivative of y(t) on uneven steps: that of the parabola through each sample and
/// its neighbours (the ends take their neighbour's).
pub fn second_derivative(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let inner = |i: usize| -> f64 {
        let (hm, hp) = (t[i] - t[i - 1], t[i + 1] - t[i]);
        2.0 * (hm * y[i + 1] - (hm + hp) * y[i] + hp * y[i - 1]) / (hm * hp * (hm + hp))
    };
    (0..n).map(|i| inner(i.clamp(1, n - 2))).collect()
}

/// The body series' columns the loads need beyond time, z and pitch; each may be absent.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Extra {
    pub x: Option<Vec<f64>>,
    pub vz: Option<Vec<f64>>,
    pub wy: Option<Vec<f64>>,
    pub fx: Option<Vec<f64>>,
}

/// The vertical acceleration [m/s^2] at the point `ahead` of the CG, at every sample.
pub fn acceleration(t: &[f64], z: &[f64], pitch: &[f64], extra: &Extra, ahead: f64) -> Vec<f64> {
    match (&extra.vz, &extra.wy) {
        (Some(vz), Some(wy)) => {
            let v: Vec<f64> = (0..t.len())
                .map(|i| vz[i] + ahead * pitch[i].cos() * wy[i])
                .collect();
            derivative(t, &v)
        }
        _ => {
            let zp: Vec<f64> = (0..t.len())
                .map(|i| z[i] + ahead * pitch[i].sin())
                .collect();
            second_derivative(t, &zp)
        }
    }
}

/// An acceleration's statistics over the analysis window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AccelStats {
    /// First-harmonic amplitude at the encounter frequency [m/s^2].
    pub amplitude: f64,
    /// The highest peak [m/s^2] and the mean of the highest tenth of the peaks (at least one).
    pub peak: f64,
    pub a110: f64,
    /// Peaks counted: one per cycle between up-crossings of the window's mean.
    pub peaks: usize,
}

/// The peaks of `a` over the window's samples: the highest value of each cycle between
/// successive up-crossings of its mean (the impact statistics count one peak a cycle).
pub fn peaks(a: &[f64]) -> Vec<f64> {
    let mean = a.iter().sum::<f64>() / a.len().max(1) as f64;
    let ups: Vec<usize> = (1..a.len())
        .filter(|&i| a[i - 1] < mean && a[i] >= mean)
        .collect();
    ups.windows(2)
        .map(|w| {
            a[w[0]..w[1]]
                .iter()
                .cloned()
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect()
}

/// The mean of the highest tenth of `peaks` (at least one of them).
pub fn highest_tenth(peaks: &[f64]) -> f64 {
    let mut p = peaks.to_vec();
    p.sort_by(|a, b| b.total_cmp(a));
    let n = p.len().div_ceil(10).max(1).min(p.len());
    p[..n].iter().sum::<f64>() / n as f64
}

/// The statistics of the acceleration `a` sampled at `t` (the analysis window's samples).
pub fn accel_stats(t: &[f64], a: &[f64], omega: f64) -> AccelStats {
    let fit = crate::analysis::fit(t, a, omega);
    let mut p = peaks(a);
    if p.is_empty() {
        // Under one cycle: the window's highest value is its only peak.
        p.push(a.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
    }
    AccelStats {
        amplitude: fit.amplitude[0],
        peak: p.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
        a110: highest_tenth(&p),
        peaks: p.len(),
    }
}

/// The time-weighted mean of y over [from, to] (trapezoids on the series' own steps).
pub fn time_mean(t: &[f64], y: &[f64], from: f64, to: f64) -> Option<f64> {
    let (mut area, mut span) = (0.0, 0.0);
    for i in 1..t.len() {
        let (a, b) = (t[i - 1].max(from), t[i].min(to));
        if b <= a {
            continue;
        }
        // The segment's share inside [from, to], linear between the samples.
        let at = |x: f64| y[i - 1] + (y[i] - y[i - 1]) * (x - t[i - 1]) / (t[i] - t[i - 1]);
        area += 0.5 * (at(a) + at(b)) * (b - a);
        span += b - a;
    }
    (span > 0.0).then(|| area / span)
}

/// The phase [deg] by which a response `A cos(omega t - phase)` follows the wave crest at x:
/// the wave there is (H/2) cos(omega t - kappa x) (docs/conventions.md), so the lag is
/// phase - kappa x, wrapped into (-180, 180].
pub fn lag_to_wave_deg(phase: f64, kappa: f64, x: f64) -> f64 {
    let mut d = (phase - kappa * x).rem_euclid(2.0 * PI);
    if d > PI {
        d -= 2.0 * PI;
    }
    d.to_degrees()
}

/// The added resistance's coefficient R_AW / (rho g (H/2)^2 B^2 / L).
pub fn added_resistance_coefficient(
    r_aw: f64,
    rho: f64,
    height: f64,
    beam: f64,
    length: f64,
) -> f64 {
    r_aw / (rho * 9.81 * (0.5 * height).powi(2) * beam * beam / length)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_are_exact_for_parabolas_on_uneven_steps() {
        let t: Vec<f64> = (0..50)
            .map(|i| i as f64 * 0.01 + 0.003 * ((i as f64) * 1.7).sin())
            .collect();
        let y: Vec<f64> = t.iter().map(|t| 2.0 + 3.0 * t - 4.5 * t * t).collect();
        for (i, d) in derivative(&t, &y).iter().enumerate() {
            assert!((d - (3.0 - 9.0 * t[i])).abs() < 1e-9, "{i}: {d}");
        }
        for d in second_derivative(&t, &y) {
            assert!((d + 9.0).abs() < 1e-7, "{d}");
        }
    }

    #[test]
    fn points_phases_and_means() {
        assert_eq!(
            "bow:0.73".parse::<Point>().unwrap(),
            Point {
                name: "bow".into(),
                ahead: 0.73
            }
        );
        for bad in ["bow", "cg:1", "b w:1", "bow:x", "bow:inf"] {
            assert!(bad.parse::<Point>().is_err(), "{bad}");
        }
        // A response peaking a quarter period after the crest at x lags it by 90 deg.
        let (kappa, x) = (1.7, 1.3);
        assert!((lag_to_wave_deg(kappa * x + 0.5 * PI, kappa, x) - 90.0).abs() < 1e-9);
        assert!((lag_to_wave_deg(kappa * x - 0.5 * PI + 4.0 * PI, kappa, x) + 90.0).abs() < 1e-9);
        // The mean of a line over part of its samples is its middle value.
        let t = [0.0, 0.3, 0.5, 1.2, 2.0];
        let y: Vec<f64> = t.iter().map(|t| 1.0 + 2.0 * t).collect();
        assert!((time_mean(&t, &y, 0.4, 1.6).unwrap() - 3.0).abs() < 1e-12);
        assert_eq!(time_mean(&t, &y, 3.0, 4.0), None);
        // The highest tenth of 25 peaks is the mean of the highest 3.
        let p: Vec<f64> = (1..=25).map(f64::from).collect();
        assert_eq!(highest_tenth(&p), 24.0);
    }
}
