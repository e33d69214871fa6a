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
fn a_valid_case_is_checked_then_refused_as_not_implemented() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/dambreak2d.toml");
    let (ok, err) = gencase(&p);
    assert!(!ok, "gencase must not pretend to work");
    assert!(err.contains("not implemented yet"), "{err}");
}
