//! Drives the real gencase binary on case files whose hull is missing or misplaced.

use flume_schema::csvio::Quantities;
use flume_schema::particles::{ParticleKind, ParticleSet};
use std::path::Path;
use std::process::Command;

fn gencase(case: &Path) -> (bool, String) {
    // The case's folder is the output's (the default "." is the test's working directory).
    let out = Command::new(env!("CARGO_BIN_EXE_gencase"))
        .arg(case)
        .arg("-o")
        .arg(case.parent().unwrap())
        .output()
        .unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn missing_stl_is_a_one_line_error() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/case2.toml"),
    )
    .unwrap()
    .replace("hull/c2s_parametric.stl", "no_such_hull.stl");
    let p = dir.path().join("case2.toml");
    std::fs::write(&p, text).unwrap();
    let (ok, err) = gencase(&p);
    assert!(!ok);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("body[0].stl") && err.contains("STL file not found"),
        "{err}"
    );
}

#[test]
fn a_hull_in_the_wrong_units_is_named_as_such() {
    // A 0.15 m box read as if its file were in millimetres the other way round (x 1000): 150 m,
    // larger than the tank; the refusal says what to check. Small enough to fit, a warning.
    let dir = tempfile::tempdir().unwrap();
    let stability = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/stability");
    let base = std::fs::read_to_string(stability.join("body_wall.toml"))
        .unwrap()
        .replace(
            "box_150x100.stl",
            &stability.join("box_150x100.stl").display().to_string(),
        );
    let big = base.replace("mass = 7.5 ", "stl_scale = 1000.0\nmass = 7.5 ");
    let p = dir.path().join("big.toml");
    std::fs::write(&p, big).unwrap();
    let (ok, err) = gencase(&p);
    assert!(!ok);
    assert!(
        err.contains("larger than the domain: is the STL in metres? stl_scale = 1000"),
        "{err}"
    );
    // 4 mm at most: warned before anything else (here the box is then too thin for dp).
    let tiny = base.replace("mass = 7.5 ", "stl_scale = 0.02\nmass = 7.5 ");
    let p = dir.path().join("tiny.toml");
    std::fs::write(&p, tiny).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_gencase"))
        .arg(&p)
        .arg("-o")
        .arg(dir.path().join("run"))
        .arg("--dp")
        .arg("0.0025")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("warning: body \"box\" is 0.0040 m across"),
        "{err}"
    );
}

#[test]
fn writes_particles_preview_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/dambreak2d.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_gencase"))
        .arg(&case)
        .arg("-o")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let set = ParticleSet::read(&dir.path().join("particles.bin")).unwrap();
    // The column a x 2a = 0.1 m x 0.2 m at dp = 0.002 m.
    assert_eq!(set.count(ParticleKind::Fluid), 50 * 100);
    let q = Quantities::read(&dir.path().join("summary.csv")).unwrap();
    assert_eq!(q.f64("particles_total").unwrap(), Some(set.len() as f64));
    assert!(q.f64("wall_time_s").unwrap().is_some());
    let vtk = std::fs::read(dir.path().join("particles.vtk")).unwrap();
    assert!(vtk.starts_with(b"# vtk DataFile Version 3.0"));
    let dump = Command::new(env!("CARGO_BIN_EXE_gencase"))
        .arg("--dump")
        .arg(dir.path().join("particles.bin"))
        .output()
        .unwrap();
    assert!(dump.status.success());
    assert_eq!(
        String::from_utf8_lossy(&dump.stdout).lines().count(),
        set.len() + 1
    );
}

/// A case with `[refine]` makes two levels: particles.bin the coarse one (dp), particles_fine.bin
/// the fine one (dp / 2), the fluid of each on its side of the interface and the two filling the
/// tank's water between them to the cell, though neither the box's sides (moved onto the coarse
/// faces, with a note) nor the still water's level (0.31 m over the floor: the coarse top row
/// cells reach 0.01 m above it, a fine lattice of its own would stop at it) fall on the
/// lattices' faces; each level's buffer beyond its side; a bad box is refused by the case check
/// with its field.
#[test]
fn a_refine_box_makes_two_levels_and_a_bad_one_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let tank = "version = 1\nname = \"tank\"\ndimension = 2\n[resolution]\ndp = 0.02\ncoefh = 1.2\n\
                [fluid]\nc0 = 25.0\n[domain]\nx = [0.0, 0.8]\nz = [-0.31, 0.1]\n[time]\nend = 1.0\n\
                [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\n";
    let p = dir.path().join("tank.toml");
    std::fs::write(&p, tank).unwrap();
    let (ok, err) = gencase(&p);
    assert!(ok, "{err}");
    let one = ParticleSet::read(&dir.path().join("particles.bin")).unwrap();
    std::fs::write(
        &p,
        format!("{tank}[refine]\nx = [0.305, 0.5]\nz = [-0.2, 0.1]\n"),
    )
    .unwrap();
    let (ok, err) = gencase(&p);
    assert!(ok, "{err}");
    assert!(
        err.contains("refine.x side 0.305 m moved to 0.300000"),
        "{err}"
    );
    let coarse = ParticleSet::read(&dir.path().join("particles.bin")).unwrap();
    let fine = ParticleSet::read(&dir.path().join("particles_fine.bin")).unwrap();
    assert!(dir.path().join("particles_fine.vtk").exists());
    assert_eq!((coarse.dp, fine.dp), (0.02, 0.01));
    let fluid = |s: &ParticleSet, k: ParticleKind| -> Vec<[f64; 3]> {
        (0..s.len())
            .filter(|&i| s.kind[i] == k)
            .map(|i| s.position[i])
            .collect()
    };
    let area = |s: &ParticleSet| fluid(s, ParticleKind::Fluid).len() as f64 * s.dp * s.dp;
    assert!((area(&coarse) + area(&fine) - area(&one)).abs() < 1e-9);
    assert!(
        fluid(&fine, ParticleKind::Fluid)
            .iter()
            .all(|p| p[0] > 0.3 && p[0] < 0.5 && p[2] > -0.21)
    );
    assert!(
        fluid(&coarse, ParticleKind::Fluid)
            .iter()
            .all(|p| p[0] < 0.3 || p[0] > 0.5 || p[2] < -0.2)
    );
    // Buffers: the coarse one inside the box, the fine one outside, each a few dp deep.
    let cb = fluid(&coarse, ParticleKind::LevelBuffer);
    let fb = fluid(&fine, ParticleKind::LevelBuffer);
    assert!(!cb.is_empty() && cb.iter().all(|p| p[0] > 0.3 && p[0] < 0.5 && p[2] > -0.21));
    assert!(!fb.is_empty() && fb.iter().all(|p| p[0] < 0.3 || p[0] > 0.5 || p[2] < -0.2));
    assert!(err.contains("level buffer"), "{err}");
    let q = Quantities::read(&dir.path().join("summary.csv")).unwrap();
    assert_eq!(q.f64("fine_dp_m").unwrap(), Some(0.01));
    // Without [refine] again, the fine level's file goes.
    std::fs::write(&p, tank).unwrap();
    assert!(gencase(&p).0);
    assert!(!dir.path().join("particles_fine.bin").exists());
    for (refine, wanted) in [
        ("[refine]\nx = [0.3, 0.5]\nratio = 5\n", "refine.ratio"),
        ("[refine]\nx = [-1.0, 2.0]\n", "no interface"),
        ("[refine]\nx = [0.3, 0.5]\ny = [0.0, 0.1]\n", "3D case only"),
        (
            "[refine]\nx = [0.3, 0.5]\ntime_step_ratio = 3\n",
            "refine.time_step_ratio",
        ),
        (
            "[refine]\nx = [0.3, 0.5]\ntime_step_ratio = 0\n",
            "refine.time_step_ratio",
        ),
        (
            "[refine]\nx = [0.3, 0.5]\npressure_difference = 1.0\n",
            "refine.pressure_difference",
        ),
        (
            "[refine]\nx = [0.3, 0.5]\npressure_difference = -0.1\n",
            "refine.pressure_difference",
        ),
    ] {
        let p = dir.path().join("tank.toml");
        std::fs::write(&p, format!("{tank}{refine}")).unwrap();
        let (ok, err) = gencase(&p);
        assert!(!ok, "{refine}");
        assert!(err.contains(wanted), "{refine}: {err}");
    }
}

/// A body in the fine level is a shell of particles a support deep; its hollow holds no water.
/// The fine level's water is made of the coarse level's cells (refine::refill), and until
/// 2026-12-18 it filled the hollow wherever no body particle stood: the floating box of
/// cases/waves2d_box_refine.toml (0.4 x 0.16 m, 5 layers of 0.01 m) got a row of 30 fluid
/// particles inside it at z = -0.005 m, which pushed on its inner faces and took 10 % of its
/// buoyancy at the first step. Bound: no fluid particle of either level inside the body, and the
/// fine level's water around it the same particles as a one-level scene at the fine dp.
#[test]
fn a_refine_box_leaves_a_hollow_body_dry_inside() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root.join("cases/waves2d_box_refine.toml"))
        .unwrap()
        .replace(
            "stl = \"bodies/",
            &format!("stl = \"{}/cases/bodies/", root.display()),
        );
    let p = dir.path().join("box.toml");
    std::fs::write(&p, &text).unwrap();
    let (ok, err) = gencase(&p);
    assert!(ok, "{err}");
    let fine = ParticleSet::read(&dir.path().join("particles_fine.bin")).unwrap();
    // The same tank without the fine box, at the fine dp.
    let one_dir = dir.path().join("one");
    std::fs::create_dir_all(&one_dir).unwrap();
    let one_case = one_dir.join("box.toml");
    let start = text.find("[refine]").unwrap();
    let end = start + text[start..].find("[[body]]").unwrap();
    std::fs::write(
        &one_case,
        format!("{}{}", &text[..start], &text[end..]).replace("dp = 0.02", "dp = 0.01"),
    )
    .unwrap();
    let (ok, err) = gencase(&one_case);
    assert!(ok, "{err}");
    let one = ParticleSet::read(&one_dir.join("particles.bin")).unwrap();
    // The body: x in [3.1, 3.5], z in [-0.06, 0.10].
    let fluid_near = |s: &ParticleSet| -> Vec<[i64; 2]> {
        let mut v: Vec<[i64; 2]> = (0..s.len())
            .filter(|&i| s.kind[i] == ParticleKind::Fluid)
            .map(|i| s.position[i])
            .filter(|p| p[0] > 2.9 && p[0] < 3.7 && p[2] > -0.3)
            .map(|p| [(p[0] * 1e4).round() as i64, (p[2] * 1e4).round() as i64])
            .collect();
        v.sort();
        v
    };
    let inside = |p: &[i64; 2]| p[0] > 31000 && p[0] < 35000 && p[1] > -600 && p[1] < 1000;
    let (f, o) = (fluid_near(&fine), fluid_near(&one));
    assert!(!f.iter().any(inside), "fine water inside the body");
    assert!(!o.iter().any(inside));
    assert_eq!(
        f, o,
        "the fine level's water around the body against one level at its dp"
    );
}

/// Still water fills the lattice rows whose centres lie at or under z = 0, so its top stands on
/// the still level only where the depth is a whole number of dp: case 3's 1.98 m flume at dp
/// 0.025 m (79.2 dp) holds 79 rows, up to -0.005 m, and gencase says so with the bottom that
/// would put it at 0; at 0.033 m (60 dp) the rows end at 0 and nothing is said.
#[test]
fn the_still_waters_top_row_is_reported_where_it_misses_the_still_level() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/flume2d_case3.toml");
    for (dp, top) in [(0.025, 79.0 * 0.025 - 1.98), (0.033, 0.0)] {
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_gencase"))
            .arg(&case)
            .arg("-o")
            .arg(dir.path())
            .args(["--dp", &dp.to_string(), "--no-vtk"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{err}");
        let q = Quantities::read(&dir.path().join("summary.csv")).unwrap();
        let got = q.f64("still_water_top_m").unwrap().unwrap();
        assert!(
            (got - top).abs() < 1e-9,
            "dp {dp}: top {got}, expected {top}"
        );
        let set = ParticleSet::read(&dir.path().join("particles.bin")).unwrap();
        let highest = (0..set.len())
            .filter(|&i| set.kind[i] == ParticleKind::Fluid)
            .map(|i| set.position[i][2])
            .fold(f64::MIN, f64::max);
        assert!(
            (highest + 0.5 * dp - top).abs() < 1e-6,
            "dp {dp}: top row at {highest}"
        );
        let noted = err.contains("not at the still level");
        assert_eq!(noted, top != 0.0, "dp {dp}: {err}");
        if noted {
            assert!(err.contains("domain.z[0] of -1.975000 m"), "{err}");
        }
    }
}
