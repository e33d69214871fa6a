//! The stability suite's CI subset (issue "Hard cases stay stable"): every scene of
//! cases/stability/ made by gencase (and wavegen) and run by the real sph binary, coarser and
//! shorter than `make stability` runs it, with the scene's own `[checks]` on (count and mass
//! balance, nothing lost, the count band or the energy bound: a failed check exits non-zero,
//! which fails the test), then the scene's physical answer. Tolerances are stated at each
//! assertion against what the coarse run measures and what the full one does
//! (docs/validation.md, "Stability suite").

mod common;

use clap::Parser;
use flume_schema::csvio::Table;
use std::path::{Path, PathBuf};
use std::process::Output;

const G: f64 = 9.81;

fn case_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../cases/stability")
        .join(format!("{name}.toml"))
}

/// Makes the scene's particles (and inlet grid) at `dp` in `dir` and runs sph there to `end`
/// with `extra` arguments; returns the run's output (not yet checked).
fn run(name: &str, dir: &Path, dp: f64, end: f64, extra: &[&str]) -> Output {
    let case = case_path(name);
    let (case_s, dir_s, dp_s) = (
        case.display().to_string(),
        dir.display().to_string(),
        dp.to_string(),
    );
    let base = [case_s.as_str(), "-o", &dir_s, "--dp", &dp_s];
    gencase::run(&gencase::Args::parse_from(
        std::iter::once("gencase").chain(base),
    ))
    .unwrap();
    let text = std::fs::read_to_string(&case).unwrap();
    if text.contains("\n[inlet]") {
        wavegen::run(&wavegen::Args::parse_from(
            std::iter::once("wavegen").chain(base),
        ))
        .unwrap();
    }
    let end_s = end.to_string();
    let mut args = vec!["--dp", &dp_s, "--end", &end_s];
    args.extend_from_slice(extra);
    common::sph(&case, dir, &args)
}

/// Runs the scene and asserts that it completed with every check passed, its checks' rows up to
/// the end; returns checks.csv.
fn passes(name: &str, dir: &Path, dp: f64, end: f64, extra: &[&str]) -> Table {
    let out = run(name, dir, dp, end, extra);
    common::ok(out);
    let checks = Table::read(&dir.join("checks.csv")).unwrap();
    let t = checks.f64_column("time_s").unwrap();
    assert!(
        *t.last().unwrap() > end - 0.02,
        "checked until {}",
        t.last().unwrap()
    );
    let lost = checks.f64_column("lost").unwrap();
    assert_eq!(*lost.last().unwrap(), 0.0, "nothing lost");
    checks
}

/// A column, its empty cells (a gauge in the air) as NaN.
fn column(t: &Table, name: &str) -> Vec<f64> {
    t.f64_column_nan(name)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn a_dam_break_hits_the_wall_on_time_and_the_box_stays_calm_for_2_s_after() {
    dam_break("dambreak_wall");
}

/// The same with no artificial viscosity, only water's laminar one (measured: impact 0.5730 s
/// against Martin and Moyce's 0.5733, a fifth of the energy left at the end (bound: a half),
/// the wall's peak 9.8 times the column's static head rho g 2a (bound: 3)).
#[test]
fn the_dam_break_stays_stable_with_the_laminar_viscosity_alone() {
    dam_break("dambreak_wall_laminar");
}

fn dam_break(name: &str) {
    let dir = tempfile::tempdir().unwrap();
    // dp 6.7 mm: 15 particles across the column (make stability: 25).
    let checks = passes(name, dir.path(), 0.1 / 15.0, 2.6, &[]);
    let e = column(&checks, "energy_j");
    assert!(
        e.last().unwrap() < &(0.5 * e[0]),
        "2 s after the impact most of the energy is gone: {} of {}",
        e.last().unwrap(),
        e[0]
    );
    let g = Table::read(&dir.path().join("gauges.csv")).unwrap();
    let (t, p) = (column(&g, "time_s"), column(&g, "wall_p_pa"));
    let first = t[p
        .iter()
        .position(|&v| v > 0.0)
        .expect("the water reaches the wall")];
    // Martin and Moyce's a = 2.25 in column reaches z* = 12 at t* = 8.03; at 15 particles across
    // the front comes 6 % late (DBC's floor), at 25 1 % early: 10 %.
    let expected = 8.03 / (2.0 * G / 0.1f64).sqrt();
    assert!(
        (first / expected - 1.0).abs() < 0.10,
        "impact at {first:.3} s, Martin and Moyce {expected:.3} s"
    );
    // The impact's pressure peak above the column's static head rho g 2a (measured: 15).
    let peak = p.iter().cloned().fold(0.0, f64::max);
    assert!(peak > 3.0 * 1000.0 * G * 0.2, "peak {peak} Pa on the wall");
}

/// The box's series of a drop run: (time, z of its CG, vertical force of the fluid).
fn drop_series(dir: &Path) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let b = Table::read(&dir.join("body_box.csv")).unwrap();
    (column(&b, "time_s"), column(&b, "z_m"), column(&b, "fz_n"))
}

#[test]
fn a_flat_drop_slams_on_time_and_its_peak_force_holds_under_half_the_time_step() {
    let root = tempfile::tempdir().unwrap();
    let (a, b) = (root.path().join("cfl"), root.path().join("half"));
    passes("drop", &a, 0.01, 0.3, &[]);
    passes("drop", &b, 0.01, 0.3, &["--cfl", "0.1"]);
    let peak = |dir: &Path| {
        let (t, z, fz) = drop_series(dir);
        let k = (0..fz.len())
            .max_by(|&i, &j| fz[i].total_cmp(&fz[j]))
            .unwrap();
        (t[k], z[k], fz[k])
    };
    let ((ta, za, fa), (_, _, fb)) = (peak(&a), peak(&b));
    let weight = 15.0 * G;
    // Slamming: the fluid's peak at 17 times the box's weight (dp 0.01 m).
    assert!(fa > 8.0 * weight, "peak {fa} N/m, weight {weight} N/m");
    // Free fall reaches the water (bottom at z = 0, CG at 0.05 m) at sqrt(2 0.1 / g) = 0.143 s;
    // the kernel feels the surface 2h early (peak measured at 0.138 s, 8 mm up).
    assert!((ta - 0.143).abs() < 0.015, "peak at {ta} s");
    assert!((za - 0.05).abs() < 0.02, "peak with the CG at {za} m");
    // Halving dt moves the peak by 0.7 %: 3 %.
    assert!(
        (fb / fa - 1.0).abs() < 0.03,
        "peak {fa} N/m at cfl 0.2, {fb} at 0.1"
    );
}

/// Mean heave of a body over the last `span` s of its series [m].
fn settled_heave(dir: &Path, body: &str, span: f64) -> f64 {
    let b = Table::read(&dir.join(format!("body_{body}.csv"))).unwrap();
    let (t, z) = (column(&b, "time_s"), column(&b, "z_m"));
    let end = *t.last().unwrap();
    let late: Vec<f64> = (0..t.len())
        .filter(|&i| t[i] > end - span)
        .map(|i| z[i])
        .collect();
    late.iter().sum::<f64>() / late.len() as f64
}

#[test]
fn bodies_near_a_wall_and_touching_each_other_settle_at_their_draft() {
    // At rest each box floats with its CG at z = 0 (Archimedes). After 1.5 s the heave's mean
    // over the last 0.3 s is within dp / 2 of it (measured 3.1 mm beside the wall, 0.3 and 1.1
    // mm for the pair, at dp 0.01 m, where no fluid fits the gap). At dp 5 mm (make stability)
    // the boxes rest 4 to 6 mm high: a gap of under two dp squeezes its water
    // (docs/validation.md, "Stability suite"); this bound holds the CI resolution to its value.
    let dp = 0.01;
    let root = tempfile::tempdir().unwrap();
    let (wall, pair) = (root.path().join("wall"), root.path().join("pair"));
    passes("body_wall", &wall, dp, 1.5, &[]);
    passes("two_bodies", &pair, dp, 1.5, &[]);
    for (dir, body) in [(&wall, "box"), (&pair, "left"), (&pair, "right")] {
        let z = settled_heave(dir, body, 0.3);
        assert!(z.abs() < dp / 2.0, "{body}: heave {z} m at rest");
    }
}

#[test]
fn the_steepest_wave_at_the_highest_encounter_frequency_goes_through_the_open_flume() {
    let dir = tempfile::tempdir().unwrap();
    // dp 0.03 m: H/dp 5.2 (make stability: 0.015 m); the count band of the case (3 %) holds.
    passes("steep_wave", dir.path(), 0.03, 2.5, &[]);
    let g = Table::read(&dir.path().join("gauges.csv")).unwrap();
    let (t, eta) = (column(&g, "time_s"), column(&g, "g100_eta_m"));
    // One wavelength from the inlet, once the front has passed (1.56 m at U0 + c_g = 4.28 m/s)
    // and three periods have settled: 0.963 H/2 at dp 0.03 m over 8 periods to 4 s; 10 %.
    let zeros = vec![0.0; t.len()];
    let transient = motion::analysis::Transient::Time(1.29);
    let fit = motion::analysis::analyse("g100", &t, &eta, &zeros, 3.2415, transient).unwrap();
    let a = fit.heave.amplitude[0];
    let half = 0.1561 / 2.0;
    assert!(
        (a / half - 1.0).abs() < 0.10,
        "first harmonic {a} m against H/2 = {half} m"
    );
}

#[test]
fn a_fast_current_runs_through_the_open_3d_flume_with_its_count() {
    let dir = tempfile::tempdir().unwrap();
    // The case's checks hold the count within 5 % (a column and a half of particles; make
    // stability: 60 s, and rao mass's 1 s means within 1 %; here 0.3 s, 2 500 particles through).
    let checks = passes("current3d", dir.path(), 0.05, 0.3, &[]);
    let created = column(&checks, "created");
    assert!(*created.last().unwrap() > 500.0, "{created:?}");
}

#[test]
fn the_hull_at_5_m_s_in_calm_water_runs_in_its_near_field_with_its_checks() {
    // The 3D near field at dp 0.055 m (its buffers take dp up to 0.057 m at coefh 1.0; make
    // stability: 0.04 m, 2 s): 0.3 s from the impulsive start with the case's checks (count,
    // mass, nothing lost, count band 5 %). The hull, held at its rest attitude by nothing, is
    // lifted by the flow: within 0.3 s it may not leave a band of 0.1 m in heave and 10 deg in
    // pitch (a blow-up or a lost hull would), and the fluid's vertical force stays finite.
    let dir = tempfile::tempdir().unwrap();
    passes("hull5", dir.path(), 0.055, 0.3, &[]);
    let b = Table::read(&dir.path().join("body_hull.csv")).unwrap();
    let (z, pitch, fz) = (
        column(&b, "z_m"),
        column(&b, "pitch_rad"),
        column(&b, "fz_n"),
    );
    let (z0, p0) = (z[0], pitch[0]);
    for i in 0..z.len() {
        assert!(
            (z[i] - z0).abs() < 0.1,
            "heave {} m at sample {i}",
            z[i] - z0
        );
        assert!(
            (pitch[i] - p0).abs() < 10f64.to_radians(),
            "pitch {} rad",
            pitch[i]
        );
        assert!(fz[i].is_finite());
    }
}

#[test]
fn a_leaking_tank_fails_its_check_with_the_particle_a_snapshot_and_exit_code_3() {
    // The dam break's box without its far wall: the water runs out at x = 1.2 m.
    let root = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(case_path("dambreak_wall"))
        .unwrap()
        .replace(
            "sides = [\"bottom\", \"top\", \"x_min\", \"x_max\"]",
            "sides = [\"bottom\", \"top\", \"x_min\"]",
        )
        .replace("energy = true", "energy = false");
    let case = root.path().join("leak.toml");
    std::fs::write(&case, text).unwrap();
    let dir = root.path().join("run");
    let parsed = flume_schema::Case::load(&case)
        .unwrap()
        .with_resolution(Some(0.02), None)
        .unwrap();
    std::fs::create_dir_all(&dir).unwrap();
    common::particles(&parsed)
        .write_bin(&dir.join("particles.bin"))
        .unwrap();
    let out = common::sph(&case, &dir, &["--dp", "0.02", "--end", "2.0"]);
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("failed stability check at step"), "{err}");
    assert!(err.contains("check lost"), "{err}");
    assert!(err.contains("fluid particles left the domain"), "{err}");
    assert!(dir.join("snap_blowup.vtk").exists());
    let log = Table::read(&dir.join("run.csv")).unwrap();
    assert_eq!(log.str_column("status").unwrap()[0], "blowup");
}
