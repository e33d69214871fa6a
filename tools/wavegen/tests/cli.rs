//! Drives the real wavegen binary.

use flume_schema::csvio::Table;
use flume_schema::inlet::InletGrid;
use std::path::{Path, PathBuf};
use std::process::Command;

fn cases() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases")
}

fn wavegen(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_wavegen"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn writes_wave_csv_inlet_bin_and_its_csv_twin() {
    let dir = tempfile::tempdir().unwrap();
    let case = cases().join("case4.toml");
    let out = wavegen(&[
        case.as_os_str(),
        "-o".as_ref(),
        dir.path().as_os_str(),
        "--csv".as_ref(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let t = Table::read(&dir.path().join("wave.csv")).unwrap();
    for col in [
        "f_gen_hz",
        "f_enc_hz",
        "t_enc_s",
        "omega_enc_rad_s",
        "kappa_1_m",
        "lambda_m",
        "wave_height_m",
        "steepness",
        "current_m_s",
        "depth_m",
    ] {
        assert!(t.has_column(col), "wave.csv lacks {col}");
    }
    let f = t.f64_column("f_enc_hz").unwrap()[0];
    assert!((f - 2.234).abs() < 6e-4);
    // Case 4: steepness from kappa H / 2 = 0.063, not the table's 0.052.
    let s = t.f64_column("steepness").unwrap()[0];
    assert!((s - 2.575 * 0.0489 / 2.0).abs() < 1e-12);
    let bin = InletGrid::read(&dir.path().join("inlet.bin")).unwrap();
    let csv = InletGrid::read(&dir.path().join("inlet.csv")).unwrap();
    assert_eq!(bin.nt, csv.nt);
    assert!((bin.period - csv.period).abs() < 1e-9 * bin.period);
    assert_eq!(bin.u, csv.u, "CSV twin round-trips f64 exactly");
    // --dump gives the same CSV.
    let dump = wavegen(&["--dump".as_ref(), dir.path().join("inlet.bin").as_os_str()]);
    assert!(dump.status.success());
    assert_eq!(
        dump.stdout,
        std::fs::read(dir.path().join("inlet.csv")).unwrap()
    );
}

fn refused(text: &str, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, text).unwrap();
    let out = wavegen(&[p.as_os_str(), "-o".as_ref(), dir.path().as_os_str()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "one-line error: {err}");
    assert!(err.contains(needle) && err.contains("bad.toml:"), "{err}");
    assert!(
        !dir.path().join("wave.csv").exists(),
        "nothing written on error"
    );
}

#[test]
fn bad_case_files_exit_non_zero_with_one_line() {
    let base = std::fs::read_to_string(cases().join("flume2d_case3.toml")).unwrap();
    refused(
        &base.replace("[inlet]", "[inlet]\nlenght = 0.1"),
        "unknown field `lenght`",
    );
    refused(
        &base.replace("\ndp = 0.01", "\ndp = [0.01]"),
        "invalid type",
    );
    refused(&base.replace("\ndp = 0.01", "\ndp = -1"), "resolution.dp");
    refused(
        &base.replace("height = 0.0741", "height = 0.8"),
        "breaking wave",
    );
    let out = wavegen(&["no/such/case.toml".as_ref()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read case file"));
}
