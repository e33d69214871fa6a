//! A calm-water start (`sph --start-from`): a case's checkpoint taken before its wave started
//! starts another wave on the same flume, and gives that case's run from scratch bit for bit;
//! a checkpoint after either wave's start, or of another flume, is refused with the reason.

mod common;

use common::{ok, sph};
use sph::output::Checkpoint;
use std::path::{Path, PathBuf};

/// The open flume with a floating box of nothing_lost.rs, with a wave that starts at 0.02 s and
/// ramps in over 0.02 s (`wave`: the [wave] table's other lines).
fn case_text(name: &str, wave: &str, u0: f64) -> String {
    format!(
        "version = 1\nname = \"{name}\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.5\n\
         [fluid]\nc0 = 15.0\n[domain]\nx = [0.0, 0.8]\nz = [-0.15, 0.1]\n[time]\nend = 10.0\n\
         [output]\ngauge_interval = 0.002\ncheckpoint_interval = 0.01\n\
         [walls]\nsides = [\"bottom\"]\nmethod = \"mdbc\"\n\
         [current]\nu0 = {u0}\n[inlet]\nlength = 0.05\ngrid_nt = 32\n[outlet]\nlength = 0.05\n\
         [wave]\n{wave}\nstart = 0.02\nramp = 0.02\n\
         [[gauge]]\nname = \"mid\"\nkind = \"elevation\"\nx = 0.3\n\
         [[body]]\nname = \"box\"\nstl = \"box.stl\"\nmass = 3.6\ncog = [0.0, 0.0, 0.0]\n\
         inertia = [0.1, 0.005, 0.1]\ndof = [\"heave\", \"pitch\"]\nposition = [0.5, 0.0, 0.0]\n"
    )
}

/// The case written in `root`, and a run folder with its particles and inlet grid.
fn folder(root: &Path, name: &str, text: &str) -> (PathBuf, PathBuf) {
    use clap::Parser;
    let case = root.join(format!("{name}.toml"));
    std::fs::write(&case, text).unwrap();
    let dir = root.join(name);
    let s = |p: &Path| p.to_str().unwrap().to_string();
    gencase::run(&gencase::Args::parse_from([
        "gencase",
        &s(&case),
        "-o",
        &s(&dir),
        "--no-vtk",
    ]))
    .unwrap();
    wavegen::run(&wavegen::Args::parse_from([
        "wavegen",
        &s(&case),
        "-o",
        &s(&dir),
    ]))
    .unwrap();
    (case, dir)
}

#[test]
fn a_calm_water_checkpoint_starts_another_wave_as_its_own_run_would() {
    let root = tempfile::tempdir().unwrap();
    common::box_stl(root.path(), [-0.06, -0.1, -0.03], [0.06, 0.1, 0.03]);
    let wave_a = "height = 0.02\nwavelength = 0.5";
    let wave_b = "height = 0.025\nwavelength = 0.4";
    let (case_a, a) = folder(root.path(), "a", &case_text("a", wave_a, 0.6));
    let (case_b, b1) = folder(root.path(), "b1", &case_text("b", wave_b, 0.6));
    let (_, b2) = folder(root.path(), "b2", &case_text("b", wave_b, 0.6));
    // A's calm water to just before its wave's start (a run stops at its first step past
    // --end: a step's margin); B from scratch; B from A's calm water.
    ok(sph(&case_a, &a, &["--end", "0.019"]));
    ok(sph(&case_b, &b1, &["--end", "0.05"]));
    let calm = a.join("checkpoint.bin");
    ok(sph(
        &case_b,
        &b2,
        &["--end", "0.05", "--start-from", calm.to_str().unwrap()],
    ));
    let (c1, c2) = (
        Checkpoint::read(&b1.join("checkpoint.bin")).unwrap(),
        Checkpoint::read(&b2.join("checkpoint.bin")).unwrap(),
    );
    assert!(c1.time > 0.05 - 1e-3, "ran to {}", c1.time);
    assert_eq!((c1.step, c1.time.to_bits()), (c2.step, c2.time.to_bits()));
    assert_eq!(
        c1.levels[0].state, c2.levels[0].state,
        "bitwise the same particles"
    );
    assert_eq!(
        c1.levels[0].effects, c2.levels[0].effects,
        "the same effects' states"
    );
    for file in ["body_box.csv", "mass.csv", "gauges.csv"] {
        assert_eq!(
            std::fs::read(b1.join(file)).unwrap(),
            std::fs::read(b2.join(file)).unwrap(),
            "{file}"
        );
    }
    // The wave does start: A's own run on from its calm water is another run than B's.
    ok(sph(&case_a, &a, &["--end", "0.05", "--resume"]));
    let ca = Checkpoint::read(&a.join("checkpoint.bin")).unwrap();
    assert!(
        ca.levels[0].state != c2.levels[0].state,
        "two waves, one result"
    );

    // Past A's wave start its checkpoint is no calm water.
    let (_, late) = folder(root.path(), "late", &case_text("a", wave_a, 0.6));
    ok(sph(&case_a, &late, &["--end", "0.03"]));
    let (_, b3) = folder(root.path(), "b3", &case_text("b", wave_b, 0.6));
    let run = sph(
        &case_b,
        &b3,
        &[
            "--end",
            "0.05",
            "--start-from",
            late.join("checkpoint.bin").to_str().unwrap(),
        ],
    );
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(err.contains("its own wave had started"), "{err}");
    // Another flume (another current) is refused too.
    let (case_c, c) = folder(root.path(), "c", &case_text("c", wave_b, 0.5));
    let run = sph(
        &case_c,
        &c,
        &["--end", "0.05", "--start-from", calm.to_str().unwrap()],
    );
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(err.contains("the flume differs"), "{err}");
}
