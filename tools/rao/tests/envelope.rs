//! rao envelope on synthetic snapshots: columns of particles whose surface is a known sum of the
//! two waves a current carries at one encounter frequency; the envelope must find each one.

use flume_schema::Case;
use flume_schema::csvio::{Quantities, Table};
use flume_schema::particles::{ParticleKind, ParticleSet};
use std::path::Path;
use std::process::{Command, Output};

const DP: f64 = 0.01;
const DEPTH: f64 = 0.3;

/// A 2D flume 3 m long and 0.3 m deep: a 0.8 s wave of H 0.04 m on a 1 m/s current, inlet and
/// outlet 0.1 m; `interval` between snapshots.
fn case_text(interval: f64) -> String {
    format!(
        "version = 1\nname = \"env2d\"\ndimension = 2\n[resolution]\ndp = {DP}\ncoefh = 1.0\n\
         [domain]\nx = [0.0, 3.0]\nz = [-{DEPTH}, 0.1]\n[time]\nend = 6.0\n\
         [output]\nsnapshot_interval = {interval}\n\
         [walls]\nsides = [\"bottom\"]\nmethod = \"mdbc\"\nfree_slip = [\"bottom\"]\n\
         [wave]\nperiod = 0.8\nheight = 0.04\ndispersion = \"finite\"\n\
         [current]\nu0 = 1.0\n[inlet]\nlength = 0.1\n[outlet]\nlength = 0.1\n"
    )
}

/// A run folder of snapshots every `interval` over [0, 6] s whose surface is
/// eta = (H/2) [cos(omega_e t - k1 x) + r2 cos(omega_e t - k2 x)]: columns dp apart, each of the
/// still lattice's rows stretched over the water's depth (the inlet's rule), so that the
/// column's surface is eta; each particle's volume dp^2 sigma (density rho0 / sigma), so that
/// the kernel sum inside the water stays 1.
fn folder(dir: &Path, interval: f64, r2: f64) -> f64 {
    std::fs::create_dir_all(dir.join("snapshots")).unwrap();
    let case_path = dir.join("case.toml");
    std::fs::write(&case_path, case_text(interval)).unwrap();
    let case = Case::load(&case_path).unwrap();
    let out = wavegen::generate(&case).unwrap();
    flume_schema::csvio::write_record(&dir.join("wave.csv"), &wavegen::wave_record(&case, &out))
        .unwrap();
    std::fs::write(
        dir.join("summary.csv"),
        format!("quantity,value\ndp_m,{DP}\n"),
    )
    .unwrap();
    let wave = out.wave.unwrap();
    let (k1, w) = (wave.kappa, wave.omega_enc);
    // The second wave the current allows at omega_e: k U0 - sigma(k) = omega_e (finite depth).
    let sigma = |k: f64| (9.81 * k * (k * DEPTH).tanh()).sqrt();
    let (mut lo, mut hi) = (w / 1.0, 100.0);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if m * 1.0 - sigma(m) - w < 0.0 {
            lo = m
        } else {
            hi = m
        }
    }
    let k2 = 0.5 * (lo + hi);
    let a1 = wave.amplitude;
    let rows = (DEPTH / DP).round() as usize;
    let columns = (3.0 / DP).round() as usize;
    let h = std::f64::consts::SQRT_2 * DP;
    let mut times = String::from("index,time_s\n");
    let n = (6.0 / interval).round() as usize;
    for s in 0..=n {
        let t = s as f64 * interval;
        let mut set = ParticleSet {
            dimension: 2,
            dp: DP,
            h,
            position: vec![],
            velocity: vec![],
            density: vec![],
            mass: vec![],
            kind: vec![],
            body: vec![],
            normal: vec![],
            surface: vec![],
        };
        for i in 0..columns {
            let x = (i as f64 + 0.5) * DP;
            let eta = a1 * ((w * t - k1 * x).cos() + r2 * (w * t - k2 * x).cos());
            let sig = 1.0 + eta / DEPTH;
            for k in 0..rows {
                let z = -DEPTH + (k as f64 + 0.5) * sig * DP;
                let p = [x, 0.0, z];
                set.push(
                    p,
                    [0.0; 3],
                    1000.0 / sig,
                    1000.0 * DP * DP,
                    ParticleKind::Fluid,
                    u16::MAX,
                    [0.0; 3],
                    p,
                );
            }
        }
        set.write_bin(&dir.join(format!("snapshots/snap_{s:05}.bin")))
            .unwrap();
        times += &format!("{s},{t}\n");
    }
    std::fs::write(dir.join("snapshots/times.csv"), times).unwrap();
    k2
}

fn rao<S: AsRef<std::ffi::OsStr>>(args: impl IntoIterator<Item = S>) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rao"))
        .args(args)
        .output()
        .unwrap()
}

/// The envelope of a given wave (H/2) plus a second one of 0.05 H/2: every vertical's first
/// harmonic within 0.01 H/2 of |1 + 0.05 e^{-i (k2 - k1) x}|, the beat's envelope, and the
/// two-wave fit over the free water gives each wave to 0.005 H/2 (measured: 0.9985 and 0.0485
/// H/2, every vertical within 0.003 H/2). What is left is the gauges' own error on such a
/// surface, which the envelope finds as they do: the kernel sum smooths the surface, a low-pass
/// filter that takes a share growing as (k h)^2 off each wave, 0.1 % of the given one here and
/// 3 % of the second (0.32 m long, k h 0.27); at dp 0.02 m (k h 0.55) it took 11 % of the
/// second. In the paper's flumes the second wave is 1 m long and k h under 0.15.
#[test]
fn the_envelope_finds_the_two_waves_of_a_beating_surface() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("run");
    let r2 = 0.05;
    let k2 = folder(&dir, 0.05, r2);
    let out = rao([
        "envelope".as_ref(),
        dir.as_os_str(),
        "--case".as_ref(),
        dir.join("case.toml").as_os_str(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let t = Table::read(&dir.join("envelope.csv")).unwrap();
    let (x, r) = (
        t.f64_column("x_m").unwrap(),
        t.f64_column("ratio_to_h2").unwrap(),
    );
    assert_eq!(x.len(), 150, "verticals every 2 dp over 3 m");
    let s = Quantities::read(&dir.join("envelope_summary.csv")).unwrap();
    let get = |k: &str| s.f64(k).unwrap().unwrap();
    let k1 = get("theory_k1_1_m");
    assert!((get("theory_k2_1_m") / k2 - 1.0).abs() < 1e-3);
    for (xi, ri) in x.iter().zip(&r) {
        // |a1 e^{-i k1 x} + a2 e^{-i k2 x}| / a1
        let want = ((1.0 + r2 * ((k2 - k1) * xi).cos()).powi(2)
            + (r2 * ((k2 - k1) * xi).sin()).powi(2))
        .sqrt();
        assert!((ri - want).abs() < 0.01, "x {xi}: {ri} H/2 against {want}");
    }
    let (w1, w2) = (get("wave1_ratio_to_h2"), get("wave2_ratio_to_h2"));
    assert!((w1 - 1.0).abs() < 0.01, "the given wave {w1} H/2");
    assert!((w2 - r2).abs() < 0.005, "the second wave {w2} H/2");
    assert!(std::fs::metadata(dir.join("envelope.png")).unwrap().len() > 10_000);
}

/// Snapshots too far apart for the second harmonic are refused, naming the setting.
#[test]
fn snapshots_too_sparse_for_the_wave_are_refused() {
    let root = tempfile::tempdir().unwrap();
    let dir = root.path().join("run");
    folder(&dir, 0.2, 0.0);
    let out = rao([
        "envelope".as_ref(),
        dir.as_os_str(),
        "--case".as_ref(),
        dir.join("case.toml").as_os_str(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("snapshot_interval"), "{err}");
}
