//! Nothing lost (issue "Hard cases stay stable, nothing is lost"): a run killed with SIGKILL at a
//! random step resumes to the uninterrupted result bit for bit, and a full disk stops a run with
//! the file it could not write while its last checkpoint stays valid and resumable. Both drive the
//! real binary on an open flume (inlet, outlet, mDBC bottom) with a floating box in it, the
//! scene whose state is the largest (particles made and removed, a body, the inlet's rows).

mod common;

use common::{ok, sph, twin_folders};
use sph::output::Checkpoint;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Steps of the uninterrupted run; a checkpoint every 0.004 s is about every 10 steps.
const STEPS: u64 = 240;

/// The open flume with a floating box (heave and pitch) in a 0.6 m/s current.
fn scene(root: &Path) -> (std::path::PathBuf, std::path::PathBuf, std::path::PathBuf) {
    let stl = common::box_stl(root, [-0.06, -0.1, -0.03], [0.06, 0.1, 0.03]);
    let text = "version = 1\nname = \"open_float\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.5\n\
                [fluid]\nc0 = 15.0\n[domain]\nx = [0.0, 0.8]\nz = [-0.15, 0.1]\n[time]\nend = 10.0\n\
                [output]\ngauge_interval = 0.002\ncheckpoint_interval = 0.004\n\
                [walls]\nsides = [\"bottom\"]\nmethod = \"mdbc\"\n\
                [current]\nu0 = 0.6\n[inlet]\nlength = 0.05\n[outlet]\nlength = 0.05\n\
                [[body]]\nname = \"box\"\nstl = \"box.stl\"\nmass = 3.6\ncog = [0.0, 0.0, 0.0]\n\
                inertia = [0.1, 0.005, 0.1]\ndof = [\"heave\", \"pitch\"]\nposition = [0.4, 0.0, 0.0]\n";
    twin_folders(root, "open_float.toml", text, |case| {
        common::particles_with_body(case, &stl)
    })
}

/// The two runs' final checkpoints and series are the same bits.
fn assert_same_run(a: &Path, b: &Path) {
    let (ca, cb) = (
        Checkpoint::read(&a.join("checkpoint.bin")).unwrap(),
        Checkpoint::read(&b.join("checkpoint.bin")).unwrap(),
    );
    assert_eq!((ca.step, ca.time.to_bits()), (cb.step, cb.time.to_bits()));
    assert_eq!(
        ca.levels[0].state, cb.levels[0].state,
        "bitwise the same particles"
    );
    assert_eq!(
        ca.levels[0].effects, cb.levels[0].effects,
        "the same effects' states"
    );
    for file in ["body_box.csv", "mass.csv"] {
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file}"
        );
    }
}

#[test]
fn a_run_killed_at_a_random_step_resumes_bitwise() {
    let root = tempfile::tempdir().unwrap();
    let (case, a, b) = scene(root.path());
    ok(sph(&case, &a, &["--max-steps", &STEPS.to_string()]));
    // The step to kill at: from the clock, so each run of the test tries another one; printed
    // so that a failure can be told apart.
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as u64;
    let target = 40 + nanos % (STEPS - 80);
    eprintln!("killing at step {target} or just after");
    let mut child = Command::new(env!("CARGO_BIN_EXE_sph"))
        .arg(&case)
        .arg("-o")
        .arg(&b)
        .args(["--quiet", "--max-steps", &STEPS.to_string()])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Polls the checkpoint (renamed into place whole, so always readable) until the run is past
    // the target step, then kills it without warning.
    let begun = Instant::now();
    loop {
        let step = Checkpoint::read(&b.join("checkpoint.bin")).map_or(0, |c| c.step);
        if step >= target {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before step {target}"
        );
        assert!(begun.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(!status.success(), "killed, not finished: {status:?}");
    let at = Checkpoint::read(&b.join("checkpoint.bin")).unwrap().step;
    assert!(
        at < STEPS,
        "killed before the end (checkpoint at step {at})"
    );
    assert!(b.join("sph.lock").exists(), "a killed run leaves its lock");
    // The dead run's lock is stale: the resumed run takes it.
    let run = sph(&case, &b, &["--max-steps", &STEPS.to_string(), "--resume"]);
    ok(run);
    assert_same_run(&a, &b);
}

/// Runs `script` in its own mount namespace (unshare: as root, or as a user mapped to root),
/// where it may mount a small tmpfs that vanishes with it. None when this machine allows no such
/// namespace or no tmpfs in it (the script exits 90 when its mount fails).
fn in_mount_namespace(script: &str) -> Option<std::process::Output> {
    let run = Command::new("unshare")
        .args(["-rm", "sh", "-c", script])
        .output()
        .ok()?;
    let refused = run.status.code() == Some(90)
        || (run.status.code() == Some(1)
            && run.stdout.is_empty()
            && String::from_utf8_lossy(&run.stderr).contains("unshare"));
    (!refused).then_some(run)
}

#[test]
fn a_full_disk_stops_the_run_naming_the_file_and_the_last_checkpoint_resumes() {
    let root = tempfile::tempdir().unwrap();
    let (case, a, b) = scene(root.path());
    ok(sph(&case, &a, &["--max-steps", &STEPS.to_string()]));
    // The disk: a tmpfs that holds the particles, the series and one checkpoint with room to
    // spare, but not a second one beside it (the atomic write makes the new one next to the old).
    let chk = std::fs::metadata(a.join("checkpoint.bin")).unwrap().len();
    let parts = std::fs::metadata(b.join("particles.bin")).unwrap().len();
    let size_kib = (parts + chk + chk / 2) / 1024 + 1;
    let disk = root.path().join("disk");
    let saved = root.path().join("saved");
    std::fs::create_dir_all(&disk).unwrap();
    let script = format!(
        "set -u; mount -t tmpfs -o size={size_kib}k tmpfs '{disk}' || exit 90; \
         mkdir '{disk}/run' && cp '{b}/particles.bin' '{disk}/run/' || exit 91; \
         '{sph}' '{case}' -o '{disk}/run' --quiet --max-steps {STEPS} 2> '{saved}.err'; rc=$?; \
         mkdir '{saved}' && cp -a '{disk}/run/.' '{saved}/'; exit $rc",
        disk = disk.display(),
        b = b.display(),
        sph = env!("CARGO_BIN_EXE_sph"),
        case = case.display(),
        saved = saved.display(),
    );
    let Some(run) = in_mount_namespace(&script) else {
        eprintln!(
            "SKIPPED: this machine allows no mount namespace (unshare -rm) for a small tmpfs"
        );
        return;
    };
    let err = std::fs::read_to_string(saved.with_extension("err")).unwrap_or_default();
    assert!(
        run.status.code() != Some(91),
        "the disk was not set up: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(
        !run.status.success(),
        "a full disk must stop the run: {err}"
    );
    assert!(err.contains("No space left on device"), "{err}");
    assert!(err.contains("checkpoint.bin"), "names the file: {err}");
    assert!(err.contains("--resume"), "says how to go on: {err}");
    // Nothing half-written is left: no temporary file, the checkpoint whole and resumable.
    let names: Vec<String> = std::fs::read_dir(&saved)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.ends_with(".tmp")), "{names:?}");
    assert!(!names.iter().any(|n| n == "sph.lock"), "{names:?}");
    let c = Checkpoint::read(&saved.join("checkpoint.bin")).unwrap();
    assert!(c.step < STEPS, "stopped early, at step {}", c.step);
    // Moved to a disk with room, it goes on to the uninterrupted result.
    ok(sph(
        &case,
        &saved,
        &["--max-steps", &STEPS.to_string(), "--resume"],
    ));
    assert_same_run(&a, &saved);
}
