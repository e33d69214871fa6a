//! rao on synthetic run folders written by the test: known amplitudes give known RAO errors,
//! cases without results stay missing, and the plot is drawn without system fonts.

use flume_schema::csvio::{Quantities, Table};
use flume_schema::reference;
use std::path::Path;
use std::process::{Command, Output};

/// A run folder for paper case `n` whose motion amplitudes are the experiment's RAO times
/// (1 + err): heave = RAO (H/2) (1 + e_h), pitch = RAO (kappa H / 2) (1 + e_p).
fn run_folder(root: &Path, n: u32, e_h: f64, e_p: f64, cost: bool) {
    let w = &reference::wave_cases().unwrap()[n as usize - 1];
    let r = &reference::rao_table4().unwrap()[n as usize - 1];
    let dir = root.join(format!("case{n}"));
    std::fs::create_dir_all(&dir).unwrap();
    let lambda = 2.0 * std::f64::consts::PI / w.kappa;
    std::fs::write(
        dir.join("wave.csv"),
        format!(
            "case,kappa_1_m,lambda_m,wave_height_m\ncase{n},{},{lambda},{}\n",
            w.kappa, w.height
        ),
    )
    .unwrap();
    let heave = r.exp_heave * w.height / 2.0 * (1.0 + e_h);
    let pitch = r.exp_pitch * w.kappa * w.height / 2.0 * (1.0 + e_p);
    let rows = [
        ("case", format!("case{n}")),
        ("heave_amplitude_m", format!("{heave}")),
        ("pitch_amplitude_rad", format!("{pitch}")),
        ("heave_half_peak_to_trough_m", format!("{}", 1.1 * heave)),
        ("pitch_half_peak_to_trough_rad", format!("{}", 1.1 * pitch)),
        // The loads as motion writes them (motion's loads.rs), made up per case.
        ("heave_phase_to_wave_deg", format!("{}", -20.0 * n as f64)),
        ("pitch_phase_to_wave_deg", format!("{}", 10.0 * n as f64)),
        ("accel_cg_amplitude_g", format!("{}", 0.1 * n as f64)),
        ("accel_cg_a110_g", format!("{}", 0.15 * n as f64)),
        ("accel_bow_amplitude_g", format!("{}", 0.2 * n as f64)),
        ("accel_bow_a110_g", format!("{}", 0.35 * n as f64)),
        ("resistance_n", format!("{}", 30.0 + n as f64)),
        ("added_resistance_n", format!("{}", n as f64)),
        (
            "added_resistance_coefficient",
            format!("{}", 0.5 * n as f64),
        ),
        // The mean trims: 0.01 n rad in the wave, 0.07 rad in calm water.
        ("pitch_mean_rad", format!("{}", 0.01 * n as f64)),
        ("pitch_calm_rad", "0.07".to_string()),
        // How settled motion found the window: 0.1 n % and 0.3 %.
        ("heave_period_spread", format!("{}", 0.001 * n as f64)),
        ("pitch_period_spread", "0.003".to_string()),
    ];
    let mut buf = Vec::new();
    Quantities::write(&rows, &mut buf).unwrap();
    std::fs::write(dir.join("motion.csv"), buf).unwrap();
    if cost {
        std::fs::write(
            dir.join("run.csv"),
            "particles,steps,wall_time_s,particle_steps_per_s\n250000,40000,1800,5.5e6\n",
        )
        .unwrap();
    }
}

#[test]
fn rao_errors_missing_cases_markdown_and_plot() {
    let root = tempfile::tempdir().unwrap();
    run_folder(root.path(), 1, 0.05, -0.02, true);
    run_folder(root.path(), 4, -0.10, 0.08, false);
    std::fs::create_dir_all(root.path().join("case2")).unwrap(); // a run with no result yet
    let out = root.path().join("rao.csv");
    let md = root.path().join("rao.md");
    let png = root.path().join("rao.png");
    let status = Command::new(env!("CARGO_BIN_EXE_rao"))
        .args([
            "case1",
            "case2",
            "case4",
            "-o",
            "rao.csv",
            "--md",
            "rao.md",
            "--plot",
            "rao.png",
            "--plot-loads",
            "loads.png",
            "--cost",
        ])
        .current_dir(root.path())
        .output()
        .unwrap();
    succeeded(&status);

    let t = Table::read(&out).unwrap();
    let cases = t.str_column("case").unwrap();
    assert_eq!(
        cases,
        ["case1", "case2", "case3", "case4", "case5"],
        "every Table 4 case, in order"
    );
    let he = t.str_column("heave_err_pct").unwrap();
    let pe = t.str_column("pitch_err_pct").unwrap();
    let close = |s: &str, v: f64| (s.parse::<f64>().unwrap() - v).abs() < 1e-9;
    assert!(close(&he[0], 5.0) && close(&pe[0], -2.0), "{he:?} {pe:?}");
    assert!(close(&he[3], -10.0) && close(&pe[3], 8.0));
    for i in [1, 2, 4] {
        assert_eq!(he[i], "", "case {} has no result: missing, not zero", i + 1);
        assert_eq!(t.str_column("heave_rao").unwrap()[i], "");
    }
    // Steepness computed: case 4 is kappa H / 2 = 0.063, not the table's 0.052.
    assert!(close(
        &t.str_column("steepness").unwrap()[3],
        2.575 * 0.0489 / 2.0
    ));
    // The paper's errors side by side, as printed.
    assert_eq!(t.str_column("star_heave_err_pct").unwrap()[0], "<1.0");
    assert_eq!(t.str_column("paper_sph_pitch_err_pct").unwrap()[3], "6.1");
    // Cost from run.csv where there is one.
    assert_eq!(t.str_column("wall_time_s").unwrap()[0], "1800");
    assert_eq!(t.str_column("wall_time_s").unwrap()[3], "");
    // lambda / L_WL from the run's wavelength.
    assert!((t.f64_column("lambda_over_lwl").unwrap()[0] - 3.585).abs() < 2e-3);

    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.contains("| case3 |") && text.contains("—"), "{text}");
    assert!(text.contains("| 5.0 |") || text.contains("| 5.0"), "{text}");

    // The loads: motion's quantities carried over, missing where there is no result.
    let lag = t.str_column("heave_phase_to_wave_deg").unwrap();
    assert_eq!(
        (lag[0].as_str(), lag[1].as_str(), lag[3].as_str()),
        ("-20", "", "-80")
    );
    assert_eq!(t.str_column("accel_bow_a110_g").unwrap()[3], "1.4");
    assert_eq!(
        t.str_column("added_resistance_coefficient").unwrap()[0],
        "0.5"
    );
    assert!(
        text.contains(
            "| case4 | -80.0 | 40.0 | 0.400 | 0.600 | 0.800 | 1.400 | 34.00 | 4.00 | 2.000 | 2.29 | 4.01 | 0.40 | 0.30 |"
        ),
        "{text}"
    );
    assert!(text.contains("not in the paper"), "{text}");

    for p in [png, root.path().join("loads.png")] {
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert!(
            bytes.len() > 20_000,
            "a drawn plot, not an empty canvas ({} bytes)",
            bytes.len()
        );
    }
}

#[test]
fn peak_to_trough_amplitude_option_and_bad_folder() {
    let root = tempfile::tempdir().unwrap();
    run_folder(root.path(), 5, 0.0, 0.0, false);
    let out = root.path().join("rao.csv");
    let run = rao([
        root.path().join("case5").as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--amplitude".as_ref(),
        "half-peak-to-trough".as_ref(),
    ]);
    succeeded(&run);
    let t = Table::read(&out).unwrap();
    let e = t.f64_column_opt("heave_err_pct").unwrap();
    assert!((e[4].unwrap() - 10.0).abs() < 1e-9, "{e:?}");
    let run = rao(["/no/such/run"]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("not a run folder"));
}

/// Runs the rao binary with these arguments.
fn rao<S: AsRef<std::ffi::OsStr>>(args: impl IntoIterator<Item = S>) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rao"))
        .args(args)
        .output()
        .unwrap()
}

/// Asserts that a run succeeded, showing its stderr if not.
fn succeeded(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// x(t) of x'' + 2 zeta wn x' + wn^2 x = 0 released from rest at x0 (wn = 2 pi / tn).
fn oscillator(zeta: f64, tn: f64, x0: f64, t: f64) -> f64 {
    let wn = 2.0 * std::f64::consts::PI / tn;
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    x0 * (-zeta * wn * t).exp() * ((wd * t).cos() + zeta * wn / wd * (wd * t).sin())
}

/// A heave decay about an equilibrium the tool must find (z 0.1 m, released 0.02 m below it) and
/// a roll decay about zero, both the exact response of a damped oscillator: rao decay gives
/// their damping ratios and periods, and for roll the experiment beside them.
#[test]
fn decay_of_damped_oscillators_and_a_missing_series() {
    let dir = tempfile::tempdir().unwrap();
    let (zeta_roll, tn_roll, zeta_heave, tn_heave) = (0.064, 0.93, 0.12, 0.55);
    let x = oscillator;
    let mut csv = String::from("time_s,z_m,roll_rad,pitch_rad\n");
    for i in 0..=800 {
        let t = i as f64 * 0.005;
        let z = 0.1 + x(zeta_heave, tn_heave, -0.02, t);
        let roll = x(zeta_roll, tn_roll, 0.2379, t);
        csv += &format!("{t},{z},{roll},0.0056\n");
    }
    std::fs::write(dir.path().join("body_hull.csv"), csv).unwrap();
    for (dof, zeta, tn) in [
        ("roll", zeta_roll, tn_roll),
        ("heave", zeta_heave, tn_heave),
    ] {
        let out = rao(["decay", dir.path().to_str().unwrap(), "--dof", dof]);
        succeeded(&out);
        let q = Quantities::read(&dir.path().join(format!("decay_{dof}.csv"))).unwrap();
        let get = |k: &str| q.f64(k).unwrap().unwrap_or_else(|| panic!("{k} missing"));
        // The exact series: the vertex fits are within 1e-3 of the ratio (motion::decay's tests).
        assert!((get("damping_ratio") - zeta).abs() < 1e-3 * zeta, "{dof}");
        assert!((get("period_natural_s") - tn).abs() < 1e-3 * tn, "{dof}");
        assert!(dir.path().join(format!("decay_{dof}.png")).is_file());
        let ext = Table::read(&dir.path().join(format!("decay_{dof}_extrema.csv"))).unwrap();
        assert_eq!(
            ext.f64_column("used").unwrap()[..8],
            [1., 1., 1., 1., 1., 1., 1., 0.]
        );
        if dof == "roll" {
            assert_eq!(get("experiment_damping_ratio"), 0.064);
            assert!(get("difference_from_experiment_points").abs() < 0.01);
        } else {
            // The rest value found from the series: the midpoint of its last extrema.
            assert!((get("rest") - 0.1).abs() < 1e-4, "{}", get("rest"));
            assert!(q.get("experiment_damping_ratio").is_none());
        }
    }
    // -o elsewhere: the plot goes beside the CSV, not into the run folder.
    let other = tempfile::tempdir().unwrap();
    let csv = other.path().join("roll.csv");
    let out = rao([
        "decay".as_ref(),
        dir.path().as_os_str(),
        "-o".as_ref(),
        csv.as_os_str(),
    ]);
    succeeded(&out);
    assert!(csv.is_file() && other.path().join("roll.png").is_file());
    assert!(other.path().join("roll_extrema.csv").is_file());
    let out = rao(["decay", dir.path().to_str().unwrap(), "--body", "keel"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("body_keel.csv"));
}

/// The default hull's heave and pitch decaying, as damped oscillators, to the balance that
/// `gencase hull` reports (CG 0.12301 m above the water, trim 0.005628 rad, draft 0.0786 m,
/// docs/default_hull.md): rao rest finds that rest state, recomputes the balance from the mesh,
/// and gives the two natural periods. Held for its first 0.3 s, as the case's `release` holds it.
#[test]
fn rest_of_a_hull_settling_at_its_hydrostatic_balance() {
    let dir = tempfile::tempdir().unwrap();
    let x = oscillator;
    let mut csv = String::from("time_s,z_m,roll_rad,pitch_rad\n");
    for i in 0..=1075 {
        let t = (i as f64 * 0.004 - 0.3).max(0.0);
        let z = 0.12301 + x(0.15, 0.6, 0.01, t);
        let pitch = 0.005628 + x(0.12, 0.5, 0.017453, t);
        csv += &format!("{},{z},0,{pitch}\n", i as f64 * 0.004);
    }
    std::fs::write(dir.path().join("body_hull.csv"), csv).unwrap();
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/hull_rest.toml");
    let out = rao([
        "rest".as_ref(),
        dir.path().as_os_str(),
        "--case".as_ref(),
        case.as_os_str(),
    ]);
    succeeded(&out);
    let q = Quantities::read(&dir.path().join("rest.csv")).unwrap();
    let get = |k: &str| q.f64(k).unwrap().unwrap_or_else(|| panic!("{k} missing"));
    // The balance is printed to 5 digits: 1e-5 m of CG height is 0.013 % of the draft.
    assert!((get("hydrostatic_draft_m") - 0.0786).abs() < 1e-4);
    assert!((get("cg_z_m") - 0.12301).abs() < 1e-6, "{}", get("cg_z_m"));
    assert!(
        get("draft_error_pct").abs() < 0.05,
        "{}",
        get("draft_error_pct")
    );
    assert!(get("trim_difference_deg").abs() < 0.001);
    assert!((get("heave_period_natural_s") - 0.6).abs() < 1e-3 * 0.6);
    assert!((get("pitch_period_natural_s") - 0.5).abs() < 1e-3 * 0.5);
    // The first half cycle: T_d = T_n / sqrt(1 - zeta^2), 0.6069 s and 0.5036 s.
    for (k, td) in [
        (
            "heave_period_first_half_s",
            0.6 / (1.0f64 - 0.15 * 0.15).sqrt(),
        ),
        (
            "pitch_period_first_half_s",
            0.5 / (1.0f64 - 0.12 * 0.12).sqrt(),
        ),
    ] {
        assert!(
            (get(k) - td).abs() < 2e-3 * td,
            "{k} {} against {td}",
            get(k)
        );
    }
}

/// A flume run folder for cases/flume2d_case3.toml: its wave (wave.csv as wavegen writes the
/// columns rao reads), dp 0.02 m, and gauges recording eta = mean + drift + A cos(omega t - k x)
/// with A shrinking by `decay` per wavelength from H/2 at the inlet's plane, for `end` s.
fn flume_folder(dir: &Path, decay: f64, drift: f64, end: f64, wall: f64) {
    let (f_enc, kappa, h, u0) = (1.5969606989840777, 1.7, 0.0741, 3.5);
    std::fs::write(
        dir.join("wave.csv"),
        format!(
            "case,f_enc_hz,kappa_1_m,wave_height_m,current_m_s,depth_m,dispersion\nflume2d_case3,{f_enc},{kappa},{h},{u0},4.25,deep\n"
        ),
    )
    .unwrap();
    std::fs::write(
        dir.join("summary.csv"),
        "quantity,value\ndp_m,0.02\ncoefh,1.5\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("run.csv"),
        format!("status,particles,steps,wall_time_s,particle_steps_per_s\ncompleted,40000,42000,{wall},1.0e6\n"),
    )
    .unwrap();
    // The inlet's plane at dp 0.02 m: 7 columns of the 0.15 m buffer, x = 0.14 m.
    let x_in = 0.14;
    let gauges = [1.074, 1.998, 2.922, 3.846, 4.77];
    let lambda = 2.0 * std::f64::consts::PI / kappa;
    let w = 2.0 * std::f64::consts::PI * f_enc;
    let mut text = String::from("time_s");
    for n in ["g025", "g050", "g075", "g100", "g125"] {
        text += &format!(",{n}_eta_m");
    }
    text.push('\n');
    for i in 0..=(end / 0.005).round() as usize {
        let t = i as f64 * 0.005;
        text += &format!("{t}");
        for &x in &gauges {
            let a = 0.5 * h * (1.0 - decay).powf((x - x_in) / lambda);
            let eta = -0.001 + drift * t / end + a * (w * t - kappa * x).cos();
            text += &format!(",{eta}");
        }
        text.push('\n');
    }
    std::fs::write(dir.join("gauges.csv"), text).unwrap();
}

#[test]
fn waves_of_a_flume_against_the_given_wave_and_a_sweep() {
    let root = tempfile::tempdir().unwrap();
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/flume2d_case3.toml");
    let (a, b) = (root.path().join("a"), root.path().join("b"));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    // 3 % lost per wavelength, a level that rises 2 mm over the run.
    flume_folder(&a, 0.03, 0.002, 10.0, 600.0);
    flume_folder(&b, 0.01, 0.0, 10.0, 2400.0);
    for d in [&a, &b] {
        succeeded(&rao([
            "waves".as_ref(),
            d.as_os_str(),
            "--case".as_ref(),
            case.as_os_str(),
        ]));
    }
    // b: the first harmonic at each gauge, its period (a's drifting mean leaks into the first
    // harmonic a little: its ramp's Fourier coefficient).
    let t = flume_schema::csvio::Table::read(&b.join("waves.csv")).unwrap();
    let ratio = t.f64_column("ratio_to_h2").unwrap();
    let lam = t.f64_column("from_inlet_lambda").unwrap();
    let period = t.f64_column("period_error_pct").unwrap();
    for k in 0..ratio.len() {
        assert!(
            (ratio[k] - 0.99f64.powf(lam[k])).abs() < 1e-6,
            "gauge {k}: {}",
            ratio[k]
        );
        assert!(period[k].abs() < 0.01, "gauge {k}: period {} %", period[k]);
    }
    let t = flume_schema::csvio::Table::read(&a.join("waves.csv")).unwrap();
    let drift = t.f64_column("drift_m").unwrap();
    for k in 0..drift.len() {
        // The mean of the window's last N/2 whole periods minus that of its first N/2: the 0.2
        // mm/s rise over the distance between their middles, to the sampling's rounding of a
        // period (0.005 s against 0.626 s: the wave's A / 125 over 5 periods, 6e-5 m).
        let s = flume_schema::csvio::Quantities::read(&a.join("waves_summary.csv")).unwrap();
        let (w0, w1) = (
            s.f64("window_from_s").unwrap().unwrap(),
            s.f64("window_to_s").unwrap().unwrap(),
        );
        let n = s.f64("periods").unwrap().unwrap();
        let t_enc = s.f64("t_enc_s").unwrap().unwrap();
        let want = 0.0002 * (w1 - w0 - (n / 2.0).floor() * t_enc);
        assert!(
            (drift[k] - want).abs() < 6e-5,
            "gauge {k}: drift {} against {want}",
            drift[k]
        );
    }
    let s = flume_schema::csvio::Quantities::read(&a.join("waves_summary.csv")).unwrap();
    let sb = flume_schema::csvio::Quantities::read(&b.join("waves_summary.csv")).unwrap();
    assert!((sb.f64("decay_per_wavelength_pct").unwrap().unwrap() - 1.0).abs() < 1e-6);
    assert!(s.f64("periods").unwrap().unwrap() >= 10.0);
    assert!(std::fs::metadata(a.join("waves.png")).unwrap().len() > 10_000);
    assert!(s.get("reflection_coefficient") == Some(""));
    assert!(s.get("reflection_note").unwrap().contains("upstream"));
    // Too short a run for ten periods after the front: refused, saying why.
    let c = root.path().join("c");
    std::fs::create_dir_all(&c).unwrap();
    flume_folder(&c, 0.0, 0.0, 6.0, 1.0);
    let out = rao([
        "waves".as_ref(),
        c.as_os_str(),
        "--case".as_ref(),
        case.as_os_str(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("run longer") && err.contains("the front past"),
        "{err}"
    );
    // With --from, the refusal names it, not the front.
    let out = rao([
        "waves".as_ref(),
        c.as_os_str(),
        "--case".as_ref(),
        case.as_os_str(),
        "--from".as_ref(),
        "5.0".as_ref(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("(--from)") && !err.contains("the front"),
        "{err}"
    );
    // The sweep: each run's error at one wavelength against its wall time.
    let csv = root.path().join("sweep.csv");
    let png = root.path().join("sweep.png");
    succeeded(&rao([
        "sweep".as_ref(),
        a.as_os_str(),
        b.as_os_str(),
        "-o".as_ref(),
        csv.as_os_str(),
        "--plot".as_ref(),
        png.as_os_str(),
    ]));
    let t = flume_schema::csvio::Table::read(&csv).unwrap();
    let one = t.f64_column("one_wavelength_error_pct").unwrap();
    // g100 lies (3.846 - 0.14) / lambda = 1.003 wavelengths from the plane.
    let at = (3.846 - 0.14) * 1.7 / (2.0 * std::f64::consts::PI);
    // (a's drift leaks 0.04 % into its first harmonic, above.)
    assert!(
        (one[0] - 100.0 * (1.0 - 0.97f64.powf(at))).abs() < 0.1,
        "{}",
        one[0]
    );
    assert!(
        (one[1] - 100.0 * (1.0 - 0.99f64.powf(at))).abs() < 1e-4,
        "{}",
        one[1]
    );
    assert_eq!(t.f64_column("wall_time_s").unwrap(), vec![600.0, 2400.0]);
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
}

/// A seakeeping case at three resolutions (run_folder's case 3 with known errors): rao sweep
/// tabulates each one's heave and pitch RAO error against its wall time; a flume run among them
/// is refused.
#[test]
fn a_sweep_of_a_seakeeping_case_gives_its_rao_errors_against_wall_time() {
    let root = tempfile::tempdir().unwrap();
    let mut dirs = Vec::new();
    for (k, (dp, coefh, e_h, e_p, wall)) in [
        (0.037, 1.0, -0.30, 0.25, 900.0),
        (0.0295, 1.0, -0.18, 0.12, 2400.0),
        (0.0295, 1.5, -0.09, -0.05, 6000.0),
    ]
    .into_iter()
    .enumerate()
    {
        let point = root.path().join(format!("p{k}"));
        run_folder(&point, 3, e_h, e_p, true);
        let dir = point.join("case3");
        // gencase's summary (dp, coefh) and the run's cost.
        std::fs::write(
            dir.join("summary.csv"),
            format!("quantity,value\ndp_m,{dp}\ncoefh,{coefh}\n"),
        )
        .unwrap();
        // The run's simulated time, and the periods motion fitted (but for the last point, as
        // a motion.csv from before it wrote them).
        let simulated = 4.0 + k as f64;
        std::fs::write(
            dir.join("run.csv"),
            format!("particles,steps,wall_time_s,particle_steps_per_s,simulated_time_s\n80000,30000,{wall},3e5,{simulated}\n"),
        )
        .unwrap();
        if k < 2 {
            let mut m = std::fs::read_to_string(dir.join("motion.csv")).unwrap();
            m.push_str(&format!("periods_used,{}\n", 3 + 2 * k));
            std::fs::write(dir.join("motion.csv"), m).unwrap();
        }
        dirs.push((dir, dp, coefh, e_h, e_p, wall));
    }
    let csv = root.path().join("sweep.csv");
    let png = root.path().join("sweep.png");
    let mut args: Vec<std::ffi::OsString> = vec!["sweep".into()];
    args.extend(dirs.iter().map(|d| d.0.clone().into_os_string()));
    args.extend([
        "-o".into(),
        csv.clone().into(),
        "--plot".into(),
        png.clone().into(),
    ]);
    succeeded(&rao(&args));
    let t = Table::read(&csv).unwrap();
    let (he, pe) = (
        t.f64_column("heave_err_pct").unwrap(),
        t.f64_column("pitch_err_pct").unwrap(),
    );
    let w = &reference::wave_cases().unwrap()[2];
    for (k, (_, dp, coefh, e_h, e_p, wall)) in dirs.iter().enumerate() {
        assert!((he[k] - 100.0 * e_h).abs() < 1e-9, "{k}: {}", he[k]);
        assert!((pe[k] - 100.0 * e_p).abs() < 1e-9, "{k}: {}", pe[k]);
        assert_eq!(t.f64_column("wall_time_s").unwrap()[k], *wall);
        assert_eq!(t.f64_column("dp_m").unwrap()[k], *dp);
        assert_eq!(t.f64_column("coefh").unwrap()[k], *coefh);
        let hdp = t.f64_column("particles_per_height").unwrap()[k];
        assert!((hdp - w.height / dp).abs() < 1e-9);
        assert_eq!(t.f64_column("particle_steps").unwrap()[k], 3e5 * wall);
    }
    assert_eq!(t.str_column("case").unwrap(), ["case3"; 3]);
    assert_eq!(t.str_column("periods_fitted").unwrap(), ["3", "5", ""]);
    assert_eq!(t.f64_column("simulated_time_s").unwrap(), [4.0, 5.0, 6.0]);
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    // A flume run (no motion.csv) in a seakeeping sweep: refused, saying why.
    let flume = root.path().join("flume");
    std::fs::create_dir_all(&flume).unwrap();
    let out = rao([
        "sweep".as_ref(),
        dirs[0].0.as_os_str(),
        flume.as_os_str(),
        "-o".as_ref(),
        csv.as_os_str(),
    ]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("one sweep is of one kind"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// rao cost: run.csv's parts of the step as bars, each named and with its share.
#[test]
fn a_runs_cost_is_drawn_by_part_of_the_step() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("run");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("run.csv"),
        "case,particles,steps,wall_time_s,particle_steps_per_s,time_neighbour_list_s,share_neighbour_list,time_interactions_s,share_interactions,time_effect_gauges(4)_s,share_effect_gauges(4)\n\
         case1,40000,10000,100,4e6,10,0.1,80,0.8,2.5,0.025\n",
    )
    .unwrap();
    let out = rao(["cost".as_ref(), dir.as_os_str()]);
    succeeded(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("interactions") && err.contains("80.0 %"),
        "{err}"
    );
    assert!(
        err.contains("effect gauges") && err.contains("2.5 %"),
        "{err}"
    );
    let bytes = std::fs::read(dir.join("cost.png")).unwrap();
    assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000);
    // Not a run log: refused, saying why.
    std::fs::write(dir.join("run.csv"), "case,steps\ncase1,3\n").unwrap();
    let out = rao(["cost".as_ref(), dir.as_os_str()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no time_<part>_s columns"));
}
