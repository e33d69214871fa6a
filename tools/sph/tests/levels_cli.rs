//! The real sph binary on a case with `[refine]` (two resolutions, model.rs, levels.rs): both
//! levels' particle files in, every output of both out, a stop and a resume giving the same bits.

mod common;

use common::{case, ok, sph, tank_text};
use flume_schema::csvio::Table;
use sph::output::Checkpoint;
use std::path::{Path, PathBuf};

/// The still tank of tests/levels.rs (0.8 x 0.3 m, dp 0.02 m, the fine box x in [0.3, 0.5] at
/// 0.01 m through the whole depth), with gauges on both levels, snapshots, checks and a
/// checkpoint interval inside the run.
fn tank(root: &Path, name: &str) -> (PathBuf, PathBuf) {
    tank_with(root, name, "")
}

/// The same with `more` in its `[refine]`.
fn tank_with(root: &Path, name: &str, more: &str) -> (PathBuf, PathBuf) {
    let text = tank_text(2, 0.8, 0.3, 0.02, 1.2, 25.0, "mdbc")
        + "[refine]\nx = [0.3, 0.5]\n"
        + more
        + "\
           [output]\ngauge_interval = 0.002\nsnapshot_interval = 0.004\ncheckpoint_interval = 0.003\n\
           [checks]\ninterval = 0.002\n\
           [[gauge]]\nname = \"eta_fine\"\nkind = \"elevation\"\nx = 0.4\n\
           [[gauge]]\nname = \"eta_coarse\"\nkind = \"elevation\"\nx = 0.15\n\
           [[gauge]]\nname = \"p_fine\"\nkind = \"pressure\"\nx = 0.4\nz = -0.15\n\
           [[gauge]]\nname = \"p_coarse\"\nkind = \"pressure\"\nx = 0.15\nz = -0.15\n\
           [[gauge]]\nname = \"front\"\nkind = \"front\"\nx = 0.0\n";
    let dir = root.join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let path = root.join(format!("{name}.toml"));
    std::fs::write(&path, &text).unwrap();
    let c = case(&text);
    let (coarse, fine) = gencase::refine::split(&c, &[], Default::default()).unwrap();
    coarse
        .particles
        .write_bin(&dir.join("particles.bin"))
        .unwrap();
    fine.particles
        .write_bin(&dir.join("particles_fine.bin"))
        .unwrap();
    (path, dir)
}

/// Bounds: the stop and resume change no bit of either level, of the coupling or of the
/// tables; the gauges read the still water on the level that holds each (surface within dp/4
/// of z = 0, the level a still tank of this lattice settles to within 2 mm; pressure at 0.15 m
/// depth within 3 % of rho g 0.15, the kernel sum's start-up at t < 0.01 s included); the run
/// log counts both levels; each level writes its snapshot and checks.
#[test]
fn a_two_level_run_writes_both_levels_and_resumes_to_the_same_bits() {
    let root = tempfile::tempdir().unwrap();
    let (case_a, a) = tank(root.path(), "a");
    let (case_b, b) = tank(root.path(), "b");
    let run = sph(&case_a, &a, &["--max-steps", "60"]);
    let err = String::from_utf8_lossy(&run.stderr).to_string();
    ok(run);
    assert!(err.contains("two levels"), "{err}");
    ok(sph(&case_b, &b, &["--max-steps", "25"]));
    let run = sph(&case_b, &b, &["--max-steps", "60", "--resume"]);
    assert!(String::from_utf8_lossy(&run.stderr).contains("resuming"));
    ok(run);
    let ca = Checkpoint::read(&a.join("checkpoint.bin")).unwrap();
    let cb = Checkpoint::read(&b.join("checkpoint.bin")).unwrap();
    assert_eq!(ca.step, 60);
    assert_eq!(ca.levels.len(), 2);
    assert_eq!((ca.step, ca.time.to_bits()), (cb.step, cb.time.to_bits()));
    assert_eq!(ca.levels, cb.levels, "bitwise the same levels");
    assert_eq!(ca.coupling, cb.coupling, "the same coupling and gauges");
    for f in ["gauges.csv", "checks.csv", "checks_fine.csv", "levels.csv"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    let g = Table::read(&a.join("gauges.csv")).unwrap();
    let col = |n: &str| g.f64_column(n).unwrap();
    assert_eq!(
        g.header,
        [
            "time_s",
            "eta_fine_eta_m",
            "eta_coarse_eta_m",
            "p_fine_p_pa",
            "p_coarse_p_pa",
            "front_front_m"
        ]
    );
    let last = col("time_s").len() - 1;
    for (name, dp) in [("eta_fine_eta_m", 0.01), ("eta_coarse_eta_m", 0.02)] {
        let eta = col(name)[last];
        assert!(eta.abs() < dp / 4.0 + 0.002, "{name}: {eta}");
    }
    for name in ["p_fine_p_pa", "p_coarse_p_pa"] {
        let p = col(name)[last];
        let hydro = 1000.0 * 9.81 * 0.15;
        assert!(
            (p / hydro - 1.0).abs() < 0.03,
            "{name}: {p} against {hydro}"
        );
    }
    // The front: the coarse water reaches the far wall, less half its dp.
    let front = col("front_front_m")[last];
    assert!((front - 0.8).abs() < 0.02, "front {front}");
    let log = Table::read(&a.join("run.csv")).unwrap();
    let get = |k: &str| log.f64_column(k).unwrap()[0];
    assert_eq!(get("steps"), 60.0);
    assert_eq!(
        get("particles"),
        get("coarse_particles") + get("fine_particles")
    );
    assert!(get("time_effect_level_coupling_s") > 0.0);
    // levels.csv: both levels' water every gauge interval, their sum the run log's.
    let lv = Table::read(&a.join("levels.csv")).unwrap();
    let (c, f) = (
        lv.f64_column("coarse_fluid_mass").unwrap(),
        lv.f64_column("fine_fluid_mass").unwrap(),
    );
    let n = c.len() - 1;
    assert!(n >= 1, "{} rows", n + 1);
    assert!((c[n] + f[n] - get("fluid_mass")).abs() < 1e-6 * get("fluid_mass"));
    let snaps = a.join("snapshots");
    for f in ["snap_00000.bin", "snap_fine_00000.bin", "snap_00000.vtk"] {
        assert!(snaps.join(f).exists(), "{f}");
    }
    let vtk = std::fs::read(snaps.join("snap_00000.vtk")).unwrap();
    let text = String::from_utf8_lossy(&vtk);
    assert!(
        text.contains("level"),
        "the VTK names each particle's level"
    );
    let checks = Table::read(&a.join("checks_fine.csv")).unwrap();
    let (m, expected) = (
        checks.f64_column("mass_kg").unwrap(),
        checks.f64_column("mass_expected_kg").unwrap(),
    );
    let k = m.len() - 1;
    assert!((m[k] - expected[k]).abs() < 1e-9 * m[k]);
}

/// Multiple time stepping (`[refine] time_step_ratio = 2`): the coarse level steps once while
/// the fine one steps twice, and a stop and a resume still change no bit (the coarse level's
/// own step count, which its reorders follow, is in the checkpoint). The run log counts each
/// level's steps.
#[test]
fn a_two_level_run_with_two_time_steps_resumes_to_the_same_bits() {
    let root = tempfile::tempdir().unwrap();
    let more = "time_step_ratio = 2\n";
    let (case_a, a) = tank_with(root.path(), "a", more);
    let (case_b, b) = tank_with(root.path(), "b", more);
    ok(sph(&case_a, &a, &["--max-steps", "60"]));
    ok(sph(&case_b, &b, &["--max-steps", "25"]));
    ok(sph(&case_b, &b, &["--max-steps", "60", "--resume"]));
    let ca = Checkpoint::read(&a.join("checkpoint.bin")).unwrap();
    let cb = Checkpoint::read(&b.join("checkpoint.bin")).unwrap();
    assert_eq!((ca.step, ca.time.to_bits()), (cb.step, cb.time.to_bits()));
    assert_eq!(ca.levels, cb.levels, "bitwise the same levels");
    assert_eq!(ca.coupling, cb.coupling, "the same coupling and gauges");
    for f in ["gauges.csv", "levels.csv"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    let log = Table::read(&a.join("run.csv")).unwrap();
    let get = |k: &str| log.f64_column(k).unwrap()[0];
    assert_eq!(get("steps"), 60.0);
    assert_eq!(get("fine_steps"), 60.0);
    assert_eq!(get("coarse_steps"), 30.0);
    // The same command line override: --time-step-ratio on a one-level case is refused.
    let one = root.path().join("one.toml");
    std::fs::write(&one, tank_text(2, 0.8, 0.3, 0.02, 1.2, 25.0, "mdbc")).unwrap();
    let run = sph(&one, &a, &["--max-steps", "2", "--time-step-ratio", "2"]);
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("no [refine]"), "{err}");
}

/// A resume with another level's file, or without the fine level's, is refused with the reason.
#[test]
fn a_two_level_run_needs_both_files_and_refuses_a_changed_fine_level() {
    let root = tempfile::tempdir().unwrap();
    let (case_a, a) = tank(root.path(), "a");
    std::fs::remove_file(a.join("particles_fine.bin")).unwrap();
    let run = sph(&case_a, &a, &["--max-steps", "2"]);
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("particles_fine.bin"), "{err}");
    let (case_b, b) = tank(root.path(), "b");
    ok(sph(&case_b, &b, &["--max-steps", "3"]));
    // The fine level of another box: same dp, other particles.
    let text = std::fs::read_to_string(&case_b)
        .unwrap()
        .replace("x = [0.3, 0.5]", "x = [0.3, 0.52]");
    let other = case(&text);
    let (_, fine) = gencase::refine::split(&other, &[], Default::default()).unwrap();
    fine.particles
        .write_bin(&b.join("particles_fine.bin"))
        .unwrap();
    let run = sph(&case_b, &b, &["--max-steps", "6", "--resume"]);
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("particle file differs"), "{err}");
}
