//! motion on synthetic body series written by the test: known harmonics, a decaying transient,
//! uneven time steps like the solver's variable dt, and every kind of bad series.

use flume_schema::body::{self, BodySample, HeavePitch};
use flume_schema::csvio::Quantities;
use motion::analysis::Transient;
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

const F: f64 = 2.234; // case 4's encounter frequency
const Z_REST: f64 = 0.1084;

/// heave = s + A1 cos(w t - p1) + A2 cos(2 w t - p2) + A3 cos(3 w t - p3) + A4 cos(4 w t - p4) plus
/// the transient, pitch alike without the fourth harmonic. The fit has three harmonics: the
/// fourth is orthogonal to them over whole encounter periods only, so any window that is not a
/// whole number of periods leaks it into the fitted ones (and the clean-signal test fails).
fn signal(t: f64, transient: f64) -> (f64, f64) {
    let w = 2.0 * PI * F;
    let decay = transient * (-t / 0.6).exp() * (2.0 * PI * 1.3 * t).cos();
    let heave = -0.004
        + 0.0125 * (w * t - 0.7).cos()
        + 0.002 * (2.0 * w * t - 0.2).cos()
        + 0.0007 * (3.0 * w * t - 1.9).cos()
        + 0.003 * (4.0 * w * t - 0.3).cos()
        + decay;
    let pitch =
        0.035 + 0.06 * (w * t + 0.9).cos() + 0.008 * (2.0 * w * t - 2.5).cos() + 0.5 * decay;
    (heave, pitch)
}

/// Samples with uneven steps (a solver's variable dt between 0.6 and 1.4 of 2 ms).
fn samples(t_end: f64, transient: f64) -> Vec<BodySample> {
    let mut out = Vec::new();
    let (mut t, mut i) = (0.0, 0u64);
    while t <= t_end {
        let (h, p) = signal(t, transient);
        out.push(BodySample {
            time: t,
            position: [1.9, 0.0, Z_REST + h],
            rotation: [0.0, p, 0.0],
            ..Default::default()
        });
        i += 1;
        t += 0.002 * (1.0 + 0.4 * ((i as f64) * 0.731).sin());
    }
    out
}

fn series(s: &[BodySample]) -> HeavePitch {
    HeavePitch {
        path: "synthetic".into(),
        time: s.iter().map(|b| b.time).collect(),
        z: s.iter().map(|b| b.position[2]).collect(),
        pitch: s.iter().map(|b| b.rotation[1]).collect(),
    }
}

#[test]
fn recovers_amplitudes_phases_means_and_harmonics() {
    let s = series(&samples(8.0, 0.0));
    let a = motion::analyse_series(&s, F, Transient::Periods(2.0), Some(Z_REST)).unwrap();
    // Clean signal, integer periods: least squares is exact to rounding, whatever the sampling.
    // Pitch has the fitted harmonics only: 1e-9. Heave also has a fourth harmonic, orthogonal
    // to the fit over whole periods: on these uneven samples it still leaks 2.3e-7 m into the
    // mean (measured), while a window 0.3 period too long leaks 6e-6 m: 1e-6 tells them apart.
    let close = |x: f64, y: f64| (x - y).abs() < 1e-9;
    let near = |x: f64, y: f64| (x - y).abs() < 1e-6;
    assert!(near(a.heave.mean, -0.004), "{}", a.heave.mean);
    assert!(near(a.heave.amplitude[0], 0.0125) && (a.heave.phase[0] - 0.7).abs() < 1e-4);
    assert!(near(a.heave.amplitude[1], 0.002) && near(a.heave.amplitude[2], 0.0007));
    assert!(
        close(a.pitch.mean, 0.035)
            && close(a.pitch.amplitude[0], 0.06)
            && close(a.pitch.phase[0], -0.9)
    );
    assert!(close(a.pitch.amplitude[1], 0.008) && a.pitch.amplitude[2] < 1e-9);
    // Integer number of periods, ending at the last sample.
    let n = a.periods as f64;
    assert!(((a.window.1 - a.window.0) - n / F).abs() < 1e-12);
    assert_eq!(
        a.periods,
        ((s.time.last().unwrap() - 2.0 / F) * F).floor() as usize
    );
    // Half peak-to-trough of a multi-harmonic signal: compare with a dense evaluation of one period.
    let dense = (0..20000).map(|i| signal(i as f64 / 20000.0 / F, 0.0).0);
    let (lo, hi) = dense.fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
    // Samples every ~2 ms miss the extremum by at most (w dt)^2 / 2 of the amplitude.
    assert!((a.heave.half_peak_to_trough - 0.5 * (hi - lo)).abs() < 2e-4 * 0.0125 * 4.0);
    // Every period alone has the window's first harmonic: pitch to rounding; heave's fourth
    // harmonic (a quarter of the first), which the fit lacks, leaks into one period's fit on
    // these uneven samples by 1.0e-4 of the first (measured): 1e-3 against the 5 % of a warning.
    assert!(a.pitch.period_spread < 1e-9, "{}", a.pitch.period_spread);
    assert!(a.heave.period_spread < 1e-3, "{}", a.heave.period_spread);
    assert_eq!(motion::unsettled_warning(&a, 0.05), None);
}

#[test]
fn automatic_transient_cut_finds_the_settled_part() {
    let s = series(&samples(10.0, 0.02));
    let a = motion::analyse_series(
        &s,
        F,
        Transient::Auto {
            tolerance: 0.05,
            after: 0.0,
        },
        Some(Z_REST),
    )
    .unwrap();
    // The transient 0.02 e^{-t/0.6} cos(2 pi 1.3 t) starts larger than the response (0.0125) and
    // decays to under 10 % of it after 1.2 s. The detector compares per-period half peak-to-trough
    // heights, which the transient moves by less than its own amplitude, so the cut must come after
    // the first second and leave most of the 10 s series.
    assert!(
        a.transient_end > 1.0 && a.transient_end < 5.0,
        "cut at {}",
        a.transient_end
    );
    assert!(
        (a.heave.amplitude[0] - 0.0125).abs() < 0.01 * 0.0125,
        "{}",
        a.heave.amplitude[0]
    );
    assert!((a.pitch.amplitude[0] - 0.06).abs() < 0.01 * 0.06);
    // Without the cut the transient would bias the mean half peak-to-trough.
    let early = motion::analyse_series(&s, F, Transient::Time(0.0), Some(Z_REST)).unwrap();
    assert!(early.heave.half_peak_to_trough > a.heave.half_peak_to_trough);
    // ... and the per-period fits say so: the first period (0 to 0.45 s) carries a transient of
    // 0.02 e^{-t/0.6}, 0.02 to 0.009 m, beside the 0.0125 m response. From 3 s its remnant is
    // under 0.02 e^{-5} = 1.3e-4 m, 1.1 % of the response, and a period's first harmonic takes
    // part of that.
    assert!(
        early.heave.period_spread > 0.2,
        "{}",
        early.heave.period_spread
    );
    let w = motion::unsettled_warning(&early, 0.05).expect("a warning");
    assert!(w.contains("heave") && w.contains("had not settled"), "{w}");
    let late = motion::analyse_series(&s, F, Transient::Time(3.0), Some(Z_REST)).unwrap();
    assert!(
        late.heave.period_spread < 0.011,
        "{}",
        late.heave.period_spread
    );
    assert_eq!(motion::unsettled_warning(&late, 0.05), None);
}

fn refused(s: &HeavePitch, needle: &str) {
    let e = motion::analyse_series(
        s,
        F,
        Transient::Auto {
            tolerance: 0.05,
            after: 0.0,
        },
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains(needle), "{e:?} should mention {needle:?}");
}

#[test]
fn refuses_short_gappy_nan_and_unordered_series() {
    let base = series(&samples(6.0, 0.0));
    let mut s = base.clone();
    s.z[100] = f64::NAN;
    refused(&s, "z_m is NaN");
    let mut s = base.clone();
    s.time.swap(200, 201);
    refused(&s, "does not increase");
    let mut s = base.clone();
    let cut = s.time.len() / 2;
    for t in &mut s.time[cut..] {
        *t += 0.5;
    }
    refused(&s, "gap in the series");
    let short = series(&samples(1.5 / F, 0.0));
    refused(&short, "at least 2 are needed");
    let e = motion::analyse_series(&base, F, Transient::Time(5.5), None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 2 are needed"), "{e}");
}

#[test]
fn a_cut_before_the_first_sample_counts_only_the_periods_there_are() {
    // The series starts at t = 3 s; a cut at -10 s once counted periods before the first
    // sample, whose empty peak-to-trough (-inf) reached motion.csv.
    let late: Vec<BodySample> = samples(8.0, 0.0)
        .into_iter()
        .filter(|b| b.time >= 3.0)
        .collect();
    let s = series(&late);
    let a = motion::analyse_series(&s, F, Transient::Time(-10.0), Some(Z_REST)).unwrap();
    assert_eq!(a.transient_end, s.time[0]);
    assert!(a.window.0 >= s.time[0]);
    assert_eq!(a.periods, ((8.0 - s.time[0]) * F + 1e-9).floor() as usize);
    assert!(a.heave.half_peak_to_trough.is_finite() && a.pitch.half_peak_to_trough.is_finite());
    assert!((a.heave.amplitude[0] - 0.0125).abs() < 1e-6);
}

#[test]
fn cli_reads_stdin_and_writes_motion_csv() {
    let dir = tempfile::tempdir().unwrap();
    let body_csv = dir.path().join("body_hull.csv");
    body::write(&body_csv, &samples(8.0, 0.0)).unwrap();
    let wave = dir.path().join("wave.csv");
    std::fs::write(&wave, format!("case,f_enc_hz\ncase4,{F}\n")).unwrap();
    let out = dir.path().join("motion.csv");
    let run = Command::new(env!("CARGO_BIN_EXE_motion"))
        .args([
            "-".as_ref(),
            "--wave".as_ref(),
            wave.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ])
        .stdin(std::fs::File::open(&body_csv).unwrap())
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let q = Quantities::read(&out).unwrap();
    assert_eq!(q.get("case"), Some("case4"));
    assert!(q.get("transient_method").unwrap().starts_with("auto"));
    let amp = q.f64("heave_amplitude_m").unwrap().unwrap();
    assert!((amp - 0.0125).abs() < 1e-6);
    // Heave is relative to the first sample by default: the mean shifts by -heave(0).
    let mean = q.f64("heave_mean_m").unwrap().unwrap();
    assert!(
        (mean - (-0.004 - signal(0.0, 0.0).0)).abs() < 1e-6,
        "{mean}"
    );
    assert!(q.f64("periods_used").unwrap().unwrap() >= 2.0);

    // A bad series: non-zero exit and a one-line message naming the line.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "time_s,z_m,pitch_rad\n0,0,0\n0.1,0,0\n0.05,0,0\n").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_motion"))
        .args([
            bad.as_os_str(),
            "--f-enc".as_ref(),
            "2".as_ref(),
            "-o".as_ref(),
            out.as_os_str(),
        ])
        .output()
        .unwrap();
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("line 4") && err.contains("does not increase"),
        "{err}"
    );
    assert!(Path::new(&out).exists(), "the earlier output is kept");
}

/// A calm-water start: the hull settles in calm water (its own decaying bob, larger than the
/// wave's response), then the wave starts at 3 s and ramps in over 1 s. With --case, the
/// automatic cut and --cut-periods count from the wave's full height, never from the calm part.
#[test]
fn a_wave_that_starts_late_is_measured_from_its_full_height() {
    let (start, ramp) = (3.0, 1.0);
    let mut s = samples(12.0, 0.0);
    for b in &mut s {
        let t = b.time;
        let share = if t < start {
            0.0
        } else if t < start + ramp {
            0.5 * (1.0 - (PI * (t - start) / ramp).cos())
        } else {
            1.0
        };
        let (h, p) = signal(t, 0.0);
        let bob = 0.03 * (-t / 0.8).exp() * (2.0 * PI * 1.3 * t).cos();
        b.position[2] = Z_REST + share * h + bob;
        b.rotation[1] = share * p + 0.5 * bob;
    }
    let dir = tempfile::tempdir().unwrap();
    let body_csv = dir.path().join("body_hull.csv");
    body::write(&body_csv, &s).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("cases/case4.toml")).unwrap();
    let text = text.replacen(
        "[wave]\n",
        &format!("[wave]\nstart = {start}\nramp = {ramp}\n"),
        1,
    );
    let case = dir.path().join("case4.toml");
    std::fs::write(&case, text).unwrap();
    std::fs::create_dir(dir.path().join("hull")).unwrap();
    std::fs::copy(
        root.join("cases/hull/c2s_parametric.stl"),
        dir.path().join("hull/c2s_parametric.stl"),
    )
    .unwrap();
    for cut in [None, Some("1")] {
        let out = dir.path().join("motion.csv");
        let png = dir.path().join("motion.png");
        let mut args = vec![
            body_csv.as_os_str(),
            "--plot".as_ref(),
            png.as_os_str(),
            "--case".as_ref(),
            case.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ];
        if let Some(n) = cut {
            args.push(std::ffi::OsStr::new("--cut-periods"));
            args.push(std::ffi::OsStr::new(n));
        }
        let run = Command::new(env!("CARGO_BIN_EXE_motion"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(run.status.success(), "{err}");
        let q = Quantities::read(&out).unwrap();
        let end = q.f64("transient_end_s").unwrap().unwrap();
        assert!(end >= start + ramp - 1e-9, "{cut:?}: cut at {end}");
        // The picture of the cut and the fit, drawn with the bundled font.
        let bytes = std::fs::read(&png).unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG") && bytes.len() > 20_000,
            "{}",
            bytes.len()
        );
        // The case's own encounter frequency (Table 2's case 4: 2.234 Hz to 3 digits).
        let f = q.f64("f_enc_hz").unwrap().unwrap();
        assert!((f - F).abs() < 1e-3, "{f}");
        if cut.is_some() {
            assert!((end - (start + ramp + 1.0 / f)).abs() < 1e-9, "{end}");
        }
        let amp = q.f64("heave_amplitude_m").unwrap().unwrap();
        // The bob is under 0.03 e^-5 = 2e-4 m at full height and decays on: within 1 %.
        assert!((amp - 0.0125).abs() < 0.01 * 0.0125, "{cut:?}: {amp}");
        // The calm attitude from the series' own calm water, [start / 2, start]: the
        // trapezoidal means of the samples inside (the window's ends within a sample, 2.8 ms,
        // of the bob's 5 mm at most: 1e-5), the heave from the first sample's z.
        let inside: Vec<&BodySample> = s
            .iter()
            .filter(|b| b.time >= 0.5 * start && b.time <= start)
            .collect();
        let mean = |f: &dyn Fn(&BodySample) -> f64| {
            let area: f64 = inside
                .windows(2)
                .map(|w| 0.5 * (f(w[0]) + f(w[1])) * (w[1].time - w[0].time))
                .sum();
            area / (inside[inside.len() - 1].time - inside[0].time)
        };
        let heave = mean(&|b| b.position[2] - s[0].position[2]);
        let got = q.f64("heave_calm_m").unwrap().unwrap();
        assert!((got - heave).abs() < 3e-5, "{got} against {heave}");
        let pitch = mean(&|b| b.rotation[1]);
        let got = q.f64("pitch_calm_rad").unwrap().unwrap();
        assert!((got - pitch).abs() < 3e-5, "{got} against {pitch}");
    }
}

/// A hull in a regular wave, by hand: heave A cos(w t - kappa x - eps_h), pitch P cos(w t -
/// kappa x - eps_p) about a CG at x, velocities their derivatives (as the solver writes them),
/// the x force R_w plus harmonics; a calm series at R_c. Uneven steps throughout.
fn loaded(t_end: f64, noise: f64) -> Vec<BodySample> {
    let w = 2.0 * PI * F;
    let (kx, a, p) = (1.7 * 2.1, 0.0125, 0.05);
    let mut out = samples(t_end, 0.0);
    for (i, b) in out.iter_mut().enumerate() {
        let t = b.time;
        let (th, tp) = (w * t - kx - 0.6, w * t - kx + 1.1);
        // A deterministic, zero-mean jitter standing for the solver's noise in vz.
        let jitter = noise * ((i as f64) * 2.9).sin();
        b.position = [2.1, 0.0, Z_REST + a * th.cos()];
        b.rotation = [0.0, p * tp.cos(), 0.0];
        b.velocity = [0.0, 0.0, -a * w * th.sin() + jitter];
        b.angular_velocity = [0.0, -p * w * tp.sin(), 0.0];
        b.force = [31.0 + 6.0 * th.cos() + 2.0 * (2.0 * th).sin(), 0.0, 205.0];
    }
    out
}

#[test]
fn accelerations_phases_and_added_resistance_of_a_hull_in_a_regular_wave() {
    let dir = tempfile::tempdir().unwrap();
    let w = 2.0 * PI * F;
    let (a, p, ahead) = (0.0125, 0.05, 0.7286);
    let wave = dir.path().join("wave.csv");
    std::fs::write(
        &wave,
        format!("case,f_enc_hz,kappa_1_m,wave_height_m\ncase4,{F},1.7,0.0489\n"),
    )
    .unwrap();
    let calm: Vec<BodySample> = samples(3.0, 0.0)
        .into_iter()
        .map(|mut b| {
            b.force = [27.5 + 0.3 * (17.0 * b.time).sin(), 0.0, 205.0];
            // The calm attitude: 4 mm above rest at 0.07 rad, with a jitter that averages out.
            b.position[2] = Z_REST + 0.004 + 1e-4 * (13.0 * b.time).sin();
            b.rotation[1] = 0.07 + 1e-4 * (11.0 * b.time).sin();
            b
        })
        .collect();
    let calm_csv = dir.path().join("calm.csv");
    body::write(&calm_csv, &calm).unwrap();
    // The bow's vertical acceleration by hand: the second derivative of z + ahead sin(pitch),
    // whose first harmonic is -w^2 (A e^{-i eps_h} + ahead P e^{-i eps_p}) e^{i(w t - kappa x)}
    // to O(P^3) (sin P = P (1 - P^2 / 6 ...): 0.04 % at P = 0.05 rad).
    let bow = w * w * num_complex_abs(a, -0.6, ahead * p, 1.1);
    for (label, series, tol) in [
        ("with velocities", loaded(10.0, 0.0), 1e-3),
        ("with velocities and noise", loaded(10.0, 1e-4), 1e-2),
        ("positions only", loaded(10.0, 0.0), 2e-3),
    ] {
        let body_csv = dir.path().join("body_hull.csv");
        if label == "positions only" {
            write_positions_only(&body_csv, &series);
        } else {
            body::write(&body_csv, &series).unwrap();
        }
        let out = dir.path().join("motion.csv");
        let run = Command::new(env!("CARGO_BIN_EXE_motion"))
            .args([body_csv.as_os_str(), "--wave".as_ref(), wave.as_os_str()])
            .args(["--cut-time", "1.0", "--point", &format!("bow:{ahead}")])
            .args([
                "--calm".as_ref(),
                calm_csv.as_os_str(),
                "-o".as_ref(),
                out.as_os_str(),
            ])
            .output()
            .unwrap();
        assert!(
            run.status.success(),
            "{label}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        let q = Quantities::read(&out).unwrap();
        let v = |k: &str| {
            q.f64(k)
                .unwrap()
                .unwrap_or_else(|| panic!("{label}: no {k}"))
        };
        let rel = |got: f64, want: f64| ((got - want) / want).abs();
        let cg = v("accel_cg_amplitude_m_s2");
        assert!(
            rel(cg, w * w * a) < tol,
            "{label}: CG {cg} against {}",
            w * w * a
        );
        assert!((v("accel_cg_amplitude_g") - cg / 9.80665).abs() < 1e-12);
        let b = v("accel_bow_amplitude_m_s2");
        assert!(rel(b, bow) < tol + 1e-3, "{label}: bow {b} against {bow}");
        // A sinusoid's peaks are its amplitude (about the mean), one a period.
        assert!(
            rel(v("accel_cg_a110_m_s2"), w * w * a) < 5.0 * tol,
            "{label}"
        );
        let periods = v("periods_used");
        assert!((v("accel_cg_peaks") - periods).abs() <= 1.0, "{label}");
        // The lags behind the wave's crest at the CG: 0.6 rad and -1.1 rad.
        if label != "positions only" {
            assert!((v("x_cg_m") - 2.1).abs() < 1e-12);
            assert!(
                (v("heave_phase_to_wave_deg") - 0.6f64.to_degrees()).abs() < 0.05,
                "{label}"
            );
            assert!(
                (v("pitch_phase_to_wave_deg") + 1.1f64.to_degrees()).abs() < 0.05,
                "{label}"
            );
            // Resistance: the mean over whole periods, 31 N; calm 27.5 N (its jitter averages
            // out over the last half to 1e-3 N): R_AW 3.5 N, and its coefficient by hand.
            assert!((v("resistance_n") - 31.0).abs() < 1e-3, "{label}");
            assert!((v("resistance_calm_n") - 27.5).abs() < 2e-2, "{label}");
            // The calm attitude over the same half, its heave from the wave series' own rest
            // (its first sample, a cos(-kappa x - 0.6) above Z_REST): the jitter's mean over
            // 1.5 s is under 1e-5.
            let rest = a * (-1.7f64 * 2.1 - 0.6).cos();
            let heave = v("heave_calm_m");
            assert!((heave - (0.004 - rest)).abs() < 1e-5, "{label}: {heave}");
            assert!((v("pitch_calm_rad") - 0.07).abs() < 1e-5, "{label}");
            let raw = v("added_resistance_n");
            assert!((raw - 3.5).abs() < 2e-2, "{label}: {raw}");
            let want = raw / (1000.0 * 9.81 * (0.5f64 * 0.0489).powi(2) * 0.435 * 0.435 / 1.44);
            assert!((v("added_resistance_coefficient") - want).abs() < 1e-9 * want.abs());
        }
    }
}

/// |A e^{-i a} + B e^{-i b}|.
fn num_complex_abs(a: f64, pa: f64, b: f64, pb: f64) -> f64 {
    let (re, im) = (a * pa.cos() + b * pb.cos(), a * pa.sin() + b * pb.sin());
    re.hypot(im)
}

/// A series from another program: time, z, pitch only.
fn write_positions_only(path: &Path, s: &[BodySample]) {
    let mut text = String::from("time_s,z_m,pitch_rad\n");
    for b in s {
        text.push_str(&format!("{},{},{}\n", b.time, b.position[2], b.rotation[1]));
    }
    std::fs::write(path, text).unwrap();
}

/// Impacts on a sinusoid: the highest tenth of the peaks and the highest, as constructed.
#[test]
fn the_highest_tenth_of_impact_peaks_is_their_mean() {
    let w = 2.0 * PI * F;
    let period = 1.0 / F;
    let n_periods = 20;
    let t: Vec<f64> = (0..(n_periods as f64 * period / 0.001) as usize)
        .map(|i| i as f64 * 0.001)
        .collect();
    // A slam of height 0.5 k m/s^2 in period k, a 2 ms spike at the sinusoid's crest.
    let a: Vec<f64> = t
        .iter()
        .map(|&t| {
            let k = (t / period).floor();
            let phase = t - k * period;
            let slam = if (phase - 0.5 * period).abs() < 0.001 {
                0.5 * k
            } else {
                0.0
            };
            -3.0 * (w * t).cos() + slam
        })
        .collect();
    let s = motion::loads::accel_stats(&t, &a, w);
    // Cycles between up-crossings (at a quarter period): 19 whole ones, the crests of periods
    // 0 .. 18; period 19's is cut by the end.
    assert_eq!(s.peaks, n_periods - 1);
    let top = 0.5 * (n_periods - 2) as f64;
    assert!((s.peak - (3.0 + top)).abs() < 1e-3, "{}", s.peak);
    // The highest tenth of 19 peaks: the 2 highest, slams 9.0 and 8.5.
    let want = 3.0 + 0.5 * (top + top - 0.5);
    assert!((s.a110 - want).abs() < 1e-3, "{} against {want}", s.a110);
}
