//! Drives the real sph binary: restart, blow-up, signals, refusals.

mod common;

use common::{ok, sph, twin_folders};
use flume_schema::Case;
use flume_schema::particles::ParticleSet;
use sph::output::Checkpoint;
use std::path::{Path, PathBuf};
use std::process::Command;

const CASE: &str = "version = 1\nname = \"small_dambreak\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
    [fluid]\nc0 = 35.0\nalpha = 0.02\n[domain]\nx = [0.0, 0.8]\nz = [0.0, 0.4]\nstill_water = false\n\
    [[fluid_block]]\nmin = [0.0, 0.0]\nmax = [0.2, 0.3]\n[time]\nend = 0.3\n\
    [output]\ngauge_interval = 0.005\n[walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\n\
    [[gauge]]\nname = \"front\"\nkind = \"front\"\nx = 0.0\n";

/// A run folder with the case and its particles.
fn folder(root: &Path, name: &str) -> (PathBuf, PathBuf) {
    let dir = root.join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let case_path = root.join("case.toml");
    std::fs::write(&case_path, CASE).unwrap();
    let case = Case::load(&case_path).unwrap();
    gencase::scene::build(&case, &[])
        .unwrap()
        .particles
        .write_bin(&dir.join("particles.bin"))
        .unwrap();
    (case_path, dir)
}

#[test]
fn one_thread_and_two_give_the_same_bits() {
    // Each particle's sums run over its candidates in a fixed order whatever thread computes
    // them, and the reductions are max/min: the thread count changes nothing.
    let root = tempfile::tempdir().unwrap();
    let (case, a) = folder(root.path(), "a");
    let (_, b) = folder(root.path(), "b");
    for (dir, threads) in [(&a, "1"), (&b, "2")] {
        let run = sph(&case, dir, &["--max-steps", "80", "--threads", threads]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
    let ca = Checkpoint::read(&a.join("checkpoint.bin")).unwrap();
    let cb = Checkpoint::read(&b.join("checkpoint.bin")).unwrap();
    assert_eq!(ca.step, 80);
    assert_eq!(ca.time.to_bits(), cb.time.to_bits());
    assert_eq!(
        ca.levels[0].state, cb.levels[0].state,
        "bitwise the same particles"
    );
    assert_eq!(
        std::fs::read(a.join("gauges.csv")).unwrap(),
        std::fs::read(b.join("gauges.csv")).unwrap()
    );
}

#[test]
fn a_run_without_a_terminal_logs_its_progress() {
    // stderr is a pipe here, as in a log file: no bar, a line at every 2 % of the time.
    let root = tempfile::tempdir().unwrap();
    let (case, dir) = folder(root.path(), "a");
    let run = Command::new(env!("CARGO_BIN_EXE_sph"))
        .arg(&case)
        .arg("-o")
        .arg(&dir)
        .args(["--end", "0.01"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    let times: Vec<f64> = err
        .lines()
        .filter_map(|l| l.strip_prefix("sph: t "))
        .map(|l| l.split(' ').next().unwrap().parse().unwrap())
        .collect();
    assert!(times.len() >= 40 && times.len() <= 50, "{err}");
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
    assert!(err.contains("to go"), "{err}");
}

#[test]
fn resume_is_bitwise_identical() {
    let root = tempfile::tempdir().unwrap();
    let (case, a) = folder(root.path(), "a");
    let (_, b) = folder(root.path(), "b");
    let run = sph(&case, &a, &["--max-steps", "120"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let run = sph(&case, &b, &["--max-steps", "55"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let run = sph(&case, &b, &["--max-steps", "120", "--resume"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(String::from_utf8_lossy(&run.stderr).contains("resuming"));
    let ca = Checkpoint::read(&a.join("checkpoint.bin")).unwrap();
    let cb = Checkpoint::read(&b.join("checkpoint.bin")).unwrap();
    assert_eq!(ca.step, 120);
    assert_eq!((ca.step, ca.time.to_bits()), (cb.step, cb.time.to_bits()));
    assert_eq!(
        ca.levels[0].state, cb.levels[0].state,
        "bitwise the same particles"
    );
    assert_eq!(
        ca.levels[0].effects, cb.levels[0].effects,
        "the same gauge rows"
    );
    assert_eq!(
        std::fs::read(a.join("gauges.csv")).unwrap(),
        std::fs::read(b.join("gauges.csv")).unwrap()
    );
    let log = flume_schema::csvio::Table::read(&a.join("run.csv")).unwrap();
    assert_eq!(log.str_column("status").unwrap()[0], "completed");
    assert_eq!(log.f64_column("steps").unwrap()[0], 120.0);
    assert!(log.f64_column("particle_steps_per_s").unwrap()[0] > 0.0);
    assert!(log.f64_column("share_interactions").unwrap()[0] > 0.0);
}

/// Snapshots in their own folder, listed with their times in times.csv and as one ParaView
/// time series in run.pvd; a resumed run lists the same; the gauges' positions in gauges.vtk.
#[test]
fn snapshots_are_one_paraview_series_across_a_resume() {
    let root = tempfile::tempdir().unwrap();
    let (case, a) = folder(root.path(), "a");
    let (_, b) = folder(root.path(), "b");
    let text = CASE.replace(
        "gauge_interval = 0.005",
        "gauge_interval = 0.005\nsnapshot_interval = 0.002",
    );
    std::fs::write(&case, text).unwrap();
    ok(sph(&case, &a, &["--max-steps", "120"]));
    ok(sph(&case, &b, &["--max-steps", "55"]));
    ok(sph(&case, &b, &["--max-steps", "120", "--resume"]));
    let (sa, sb) = (a.join("snapshots"), b.join("snapshots"));
    for f in ["times.csv", "run.pvd"] {
        assert_eq!(
            std::fs::read_to_string(sa.join(f)).unwrap(),
            std::fs::read_to_string(sb.join(f)).unwrap(),
            "{f}"
        );
    }
    let t = flume_schema::csvio::Table::read(&sa.join("times.csv")).unwrap();
    let times = t.f64_column("time_s").unwrap();
    let ca = Checkpoint::read(&a.join("checkpoint.bin")).unwrap();
    assert_eq!(times.len() as u64, ca.snapshots, "one row a snapshot");
    assert!(times.len() >= 4 && times[0] == 0.0, "{times:?}");
    for w in times.windows(2) {
        assert!(w[1] - w[0] > 0.002 - 1e-4, "{times:?}");
    }
    let pvd = std::fs::read_to_string(sa.join("run.pvd")).unwrap();
    for (k, t) in times.iter().enumerate() {
        let file = format!("snap_{k:05}.vtk");
        assert!(
            pvd.contains(&format!(
                "timestep=\"{t}\" group=\"\" part=\"0\" file=\"{file}\""
            )),
            "{pvd}"
        );
        assert!(sa.join(&file).exists() && sa.join(format!("snap_{k:05}.bin")).exists());
    }
    assert!(
        !a.join("snap_00000.bin").exists(),
        "no snapshot beside the run's files"
    );
    let g = std::fs::read_to_string(a.join("gauges.vtk")).unwrap();
    assert!(
        g.contains("gauges front (kind 1 elevation") && g.contains("LINES 1 3"),
        "{g}"
    );
}

#[test]
fn blow_up_stops_with_a_message_a_snapshot_and_exit_code_3() {
    let root = tempfile::tempdir().unwrap();
    let (case, dir) = folder(root.path(), "run");
    let p = dir.join("particles.bin");
    let mut set = ParticleSet::read(&p).unwrap();
    let i = set
        .kind
        .iter()
        .position(|k| *k == flume_schema::particles::ParticleKind::Fluid)
        .unwrap();
    set.velocity[i] = [60.0, 0.0, 0.0]; // three times c0
    set.write_bin(&p).unwrap();
    let run = sph(&case, &dir, &[]);
    assert_eq!(run.status.code(), Some(3));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("blow-up at step")
            && err.contains("speed")
            && err.contains(&format!("particle {i}")),
        "{err}"
    );
    assert!(dir.join("snap_blowup.vtk").exists() && dir.join("snap_blowup.bin").exists());
    let log = flume_schema::csvio::Table::read(&dir.join("run.csv")).unwrap();
    assert_eq!(log.str_column("status").unwrap()[0], "blowup");
}

#[test]
fn sigint_writes_a_checkpoint_that_resumes() {
    let root = tempfile::tempdir().unwrap();
    let (case, dir) = folder(root.path(), "run");
    let child = Command::new(env!("CARGO_BIN_EXE_sph"))
        .arg(&case)
        .arg("-o")
        .arg(&dir)
        .args(["--quiet", "--end", "100"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let c = Checkpoint::read(&dir.join("checkpoint.bin")).unwrap();
    assert!(c.step > 0);
    let run = sph(
        &case,
        &dir,
        &["--resume", "--max-steps", &(c.step + 5).to_string()],
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

#[test]
fn refuses_mismatched_particles() {
    let root = tempfile::tempdir().unwrap();
    let (case, dir) = folder(root.path(), "run");
    let run = sph(&case, &dir, &["--dp", "0.02"]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("run gencase again"));
}

#[test]
fn resume_refuses_a_changed_case_changed_particles_and_another_format() {
    let root = tempfile::tempdir().unwrap();
    let (case, dir) = folder(root.path(), "run");
    let run = sph(&case, &dir, &["--max-steps", "10"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let chk = dir.join("checkpoint.bin");
    let good = std::fs::read(&chk).unwrap();
    let refused = |case: &Path, needle: &str| {
        let run = sph(case, &dir, &["--max-steps", "20", "--resume"]);
        let err = String::from_utf8_lossy(&run.stderr).to_string();
        assert!(!run.status.success(), "resumed: {err}");
        assert!(err.contains(needle), "{err}");
    };
    // Same name, same dp and h, another viscosity: the old check let this through.
    let changed = root.path().join("changed.toml");
    std::fs::write(&changed, CASE.replace("alpha = 0.02", "alpha = 0.05")).unwrap();
    refused(&changed, "the case differs");
    // The same case, but a particle moved in the particle file.
    let p = dir.join("particles.bin");
    let original = std::fs::read(&p).unwrap();
    let mut set = ParticleSet::read(&p).unwrap();
    set.position[5][0] += 1e-4;
    set.write_bin(&p).unwrap();
    refused(&case, "the particle file differs");
    std::fs::write(&p, original).unwrap();
    // A checkpoint of another format version is refused, never decoded.
    let mut other = good.clone();
    other[8..12].copy_from_slice(&1u32.to_le_bytes());
    std::fs::write(&chk, other).unwrap();
    refused(&case, "format version 1");
    // And the untouched checkpoint still resumes.
    std::fs::write(&chk, good).unwrap();
    let run = sph(&case, &dir, &["--max-steps", "20", "--resume"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

#[test]
fn a_stray_particle_is_refused_and_a_missing_run_folder_is_made() {
    let root = tempfile::tempdir().unwrap();
    let (case, dir) = folder(root.path(), "run");
    let p = dir.join("particles.bin");
    let good = ParticleSet::read(&p).unwrap();
    let mut set = good.clone();
    set.position[3][0] = 1e6;
    set.write_bin(&p).unwrap();
    let run = sph(&case, &dir, &["--max-steps", "2"]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{err}");
    assert!(
        err.contains("particle 3") && err.contains("1000000") && err.contains("outside the domain"),
        "{err}"
    );
    good.write_bin(&p).unwrap();
    // -o names a folder that does not exist yet: made before the run, snapshots land in it.
    let fresh = root.path().join("new/deeper");
    let run = sph(
        &case,
        &fresh,
        &["--max-steps", "2", "--particles", p.to_str().unwrap()],
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(fresh.join("run.csv").exists() && fresh.join("checkpoint.bin").exists());
}

#[test]
fn a_gauge_name_with_a_comma_keeps_its_column() {
    let root = tempfile::tempdir().unwrap();
    let (_, dir) = folder(root.path(), "run");
    let case = root.path().join("comma.toml");
    std::fs::write(
        &case,
        CASE.replace("name = \"front\"", "name = \"front, \\\"left\\\"\""),
    )
    .unwrap();
    let run = sph(&case, &dir, &["--max-steps", "5"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let t = flume_schema::csvio::Table::read(&dir.join("gauges.csv")).unwrap();
    assert_eq!(t.header, ["time_s", "front, \"left\"_front_m"]);
    assert_eq!(t.rows[0].len(), 2);
    assert!(t.f64_column("front, \"left\"_front_m").unwrap()[0] > 0.0);
}

#[test]
fn a_floating_body_writes_its_series_and_resumes_bitwise() {
    let root = tempfile::tempdir().unwrap();
    let stl = common::box_stl(root.path(), [-0.1, -0.1, -0.05], [0.1, 0.1, 0.05]);
    let text = "version = 1\nname = \"float\"\ndimension = 2\n[resolution]\ndp = 0.02\ncoefh = 1.0\n\
                [fluid]\nc0 = 20.0\n[domain]\nx = [-0.4, 0.4]\nz = [-0.3, 0.2]\n[time]\nend = 1.0\n\
                [output]\ngauge_interval = 0.0005\nsnapshot_interval = 0.1\n[walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\n\
                [[body]]\nname = \"box\"\nstl = \"box.stl\"\nmass = 10.0\ncog = [0.0, 0.0, 0.0]\n\
                inertia = [1.0, 0.05, 1.0]\ndof = [\"heave\", \"pitch\"]\nposition = [0.0, 0.0, 0.01]\n\
                rotation = [0.0, 0.05, 0.0]\n";
    let (case_path, a, b) = twin_folders(root.path(), "float.toml", text, |case| {
        common::particles_with_body(case, &stl)
    });
    ok(sph(&case_path, &a, &["--max-steps", "60"]));
    ok(sph(&case_path, &b, &["--max-steps", "25"]));
    ok(sph(&case_path, &b, &["--max-steps", "60", "--resume"]));
    let series = flume_schema::body::HeavePitch::read(&a.join("body_box.csv")).unwrap();
    assert!(series.time.len() > 10);
    assert!(
        (series.pitch[0] - 0.05).abs() < 0.01,
        "starts trimmed: {}",
        series.pitch[0]
    );
    assert_eq!(
        std::fs::read(a.join("body_box.csv")).unwrap(),
        std::fs::read(b.join("body_box.csv")).unwrap(),
        "the resumed run's series is the uninterrupted one"
    );
    let (ca, cb) = (
        Checkpoint::read(&a.join("checkpoint.bin")).unwrap(),
        Checkpoint::read(&b.join("checkpoint.bin")).unwrap(),
    );
    assert_eq!(ca.levels[0].state, cb.levels[0].state);
    // The body's axes beside the first snapshot: three segments from its CG, x tilted by the
    // 0.05 rad trim (in 2D the y axis is the plane's normal).
    let axes = std::fs::read_to_string(a.join("snapshots/bodies_00000.vtk")).unwrap();
    assert!(
        axes.contains("bodies box at t = 0 s") && axes.contains("LINES 3 9"),
        "{axes}"
    );
    let pvd = std::fs::read_to_string(a.join("snapshots/bodies.pvd")).unwrap();
    assert!(pvd.contains("file=\"bodies_00000.vtk\""), "{pvd}");
    let log = flume_schema::csvio::Table::read(&a.join("run.csv")).unwrap();
    assert!(
        log.str_column("effects").unwrap()[0].contains("bod"),
        "{:?}",
        log.rows
    );
}

#[test]
fn an_open_flume_resumes_bitwise_with_its_mass_balance() {
    // Particles created, turned fluid and removed between the two halves: the checkpoint holds
    // the id counter, the tally and the mass series.
    let root = tempfile::tempdir().unwrap();
    let text = "version = 1\nname = \"open\"\ndimension = 2\n[resolution]\ndp = 0.02\ncoefh = 1.5\n\
                [fluid]\nc0 = 20.0\n[domain]\nx = [0.0, 0.6]\nz = [-0.2, 0.1]\n[time]\nend = 1.0\n\
                [output]\ngauge_interval = 0.002\n[walls]\nsides = [\"bottom\"]\nmethod = \"mdbc\"\n\
                [current]\nu0 = 2.0\n[inlet]\nlength = 0.1\n[outlet]\nlength = 0.1\n";
    let (case_path, a, b) = twin_folders(root.path(), "open.toml", text, common::particles);
    ok(sph(&case_path, &a, &["--max-steps", "300"]));
    ok(sph(&case_path, &b, &["--max-steps", "130"]));
    ok(sph(&case_path, &b, &["--max-steps", "300", "--resume"]));
    let (ca, cb) = (
        Checkpoint::read(&a.join("checkpoint.bin")).unwrap(),
        Checkpoint::read(&b.join("checkpoint.bin")).unwrap(),
    );
    assert_eq!(
        ca.levels[0].state, cb.levels[0].state,
        "bitwise the same particles"
    );
    assert_eq!(
        std::fs::read(a.join("mass.csv")).unwrap(),
        std::fs::read(b.join("mass.csv")).unwrap()
    );
    let log = flume_schema::csvio::Table::read(&a.join("run.csv")).unwrap();
    let entered = log.f64_column("open_entered").unwrap()[0];
    assert!(entered > 20.0, "{entered} particles entered");
    assert_eq!(log.f64_column("open_imbalance_kg").unwrap()[0], 0.0);
    let mass = flume_schema::csvio::Table::read(&a.join("mass.csv")).unwrap();
    assert!(mass.rows.len() > 10);
}

#[test]
fn a_second_run_into_a_folder_in_use_is_refused_and_a_stale_lock_is_taken() {
    let root = tempfile::tempdir().unwrap();
    let (case, dir) = folder(root.path(), "run");
    let lock = dir.join("sph.lock");
    // A live process holds the folder (this test's own).
    std::fs::write(&lock, format!("{}\n", std::process::id())).unwrap();
    let run = sph(&case, &dir, &["--max-steps", "3"]);
    assert!(!run.status.success());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(err.contains("another sph"), "{err}");
    assert!(
        !dir.join("run.csv").exists(),
        "nothing written beside the first run"
    );
    // A lock whose process is gone (a killed run): taken, and removed when the run ends.
    let gone = Command::new("true").spawn().unwrap();
    let pid = gone.id();
    let _ = { gone }.wait();
    std::fs::write(&lock, format!("{pid}\n")).unwrap();
    ok(sph(&case, &dir, &["--max-steps", "3"]));
    assert!(!lock.exists(), "the run removes its lock");
}
