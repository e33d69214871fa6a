//! Drives the real gencase binary on case files whose hull is missing or misplaced.

use std::path::Path;
use std::process::Command;

fn gencase(case: &Path) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gencase"))
        .arg(case)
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
    let set =
        flume_schema::particles::ParticleSet::read(&dir.path().join("particles.bin")).unwrap();
    // The column a x 2a = 0.1 m x 0.2 m at dp = 0.002 m.
    assert_eq!(
        set.count(flume_schema::particles::ParticleKind::Fluid),
        50 * 100
    );
    let q = flume_schema::csvio::Quantities::read(&dir.path().join("summary.csv")).unwrap();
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
