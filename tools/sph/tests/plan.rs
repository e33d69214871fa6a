//! `sph plan` on a near-field hull case: the particles gencase makes, the steps of the case's
//! time step, the wall time at a given machine speed, and the rules of thumb it warns about.

use flume_schema::Case;
use flume_schema::case::Integrator;
use flume_schema::csvio::Quantities;
use std::collections::HashMap;
use std::path::Path;
use std::process::Command;

fn plan(case: &Path, speed: &Path) -> (bool, HashMap<String, String>, Vec<String>) {
    plan_with(case, speed, &[])
}

fn plan_with(
    case: &Path,
    speed: &Path,
    more: &[&str],
) -> (bool, HashMap<String, String>, Vec<String>) {
    let out = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args([
            "plan",
            case.to_str().unwrap(),
            "--speed",
            speed.to_str().unwrap(),
        ])
        .args(more)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let mut rows = HashMap::new();
    let mut warnings = Vec::new();
    for l in text.lines() {
        if let Some(w) = l.strip_prefix("warning: ") {
            warnings.push(w.to_string());
        } else if let Some((k, v)) = l.split_once(char::is_whitespace) {
            rows.insert(k.to_string(), v.trim().to_string());
        }
    }
    (out.status.success(), rows, warnings)
}

#[test]
fn the_plan_of_a_hull_case_counts_its_particles_and_steps_and_warns_of_a_thin_draft() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = tempfile::tempdir().unwrap();
    let near = dir.path().join("near");
    // gencase as its command line runs it (the library behind the binary).
    let gencase = |args: &[&str]| {
        use clap::Parser;
        let mut all = vec!["gencase"];
        all.extend_from_slice(args);
        gencase::run(&gencase::Args::parse_from(all)).unwrap();
    };
    let s = |p: &Path| p.to_str().unwrap().to_string();
    gencase(&[
        "near-field",
        &s(&root.join("cases/case3.toml")),
        "-o",
        &s(&near),
        "--dp",
        "0.03",
        "--coefh",
        "1.0",
    ]);
    let case_path = near.join("case3.toml");
    let speed = dir.path().join("machine.csv");
    std::fs::write(
        &speed,
        "walls,coefh,particles,particle_steps_per_s,bytes_per_particle,date\n\
         mdbc,1,100000,500000,400,2026-12-17\nmdbc,1.5,100000,200000,500,2026-12-17\n",
    )
    .unwrap();
    let (ok, rows, warnings) = plan(&case_path, &speed);
    assert!(ok, "{rows:?}");
    // The particles gencase itself makes.
    let run = dir.path().join("run");
    gencase(&[&s(&case_path), "-o", &s(&run), "--no-vtk"]);
    let summary = Quantities::read(&run.join("summary.csv")).unwrap();
    let n = summary.f64("particles_total").unwrap().unwrap();
    let planned: f64 = rows["particles"].parse().unwrap();
    assert_eq!(planned, n);
    // Steps of dt = cfl h / c0 to the case's end, shortened by the measured share a hull held in
    // the current steps at (this near field has one).
    let case = Case::load(&case_path).unwrap();
    assert!(case.current_u0() > 0.0 && !case.body.is_empty());
    let dt = sph::plan::BODY_IN_CURRENT_DT * case.time.cfl * case.h() / case.c0();
    assert_eq!(rows["dt_over_cfl_h_c0"], "0.9");
    let steps: f64 = rows["steps"].parse().unwrap();
    assert_eq!(steps, (case.time.end / dt).ceil());
    // The wall time at the file's coefh-1.0 mDBC speed, the runs' measured share of it, and the
    // Verlet integrator's measured speed over the Symplectic's (the bench's).
    let wall: f64 = rows["expected_wall_time_s"].parse().unwrap();
    assert_eq!(case.time.integrator, Integrator::Verlet);
    assert_eq!(rows["integrator"], "verlet");
    let expected =
        n * steps / (5.0e5 * sph::plan::RUN_OVER_BENCH * sph::plan::VERLET_OVER_SYMPLECTIC);
    assert!((wall - expected).abs() <= 0.5, "{wall} vs {expected}");
    // dp 0.03 m: H/dp 2.5 and the 0.079 m draft 2.6 dp, both warned of.
    assert!(
        warnings.iter().any(|w| w.starts_with("H/dp = 2.47")),
        "{warnings:?}"
    );
    assert!(
        warnings.iter().any(|w| w.starts_with("draft / dp = 2.62")),
        "{warnings:?}"
    );
    // Beside a finished run (its run.csv as sph writes it: one row under the header), the
    // estimate's error against its wall time scaled to the case's steps.
    let done = dir.path().join("done");
    std::fs::create_dir_all(&done).unwrap();
    flume_schema::csvio::write_record(
        &done.join("run.csv"),
        &[
            ("wall_time_s", format!("{}", 0.5 * wall)),
            ("particle_steps_per_s", "1".into()),
            ("steps", format!("{}", 0.5 * steps)),
            ("simulated_time_s", format!("{}", 0.5 * case.time.end)),
            ("peak_rss_bytes", "5e7".into()),
        ],
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sph"))
        .args([
            "plan",
            case_path.to_str().unwrap(),
            "--speed",
            speed.to_str().unwrap(),
        ])
        .arg("--calibrate")
        .arg(&done)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let row = |k: &str| -> f64 {
        text.lines()
            .find_map(|l| l.strip_prefix(k))
            .unwrap_or_else(|| panic!("no {k} in {text}"))
            .trim()
            .parse()
            .unwrap()
    };
    let err = row("estimate_error_pct");
    assert!(err.abs() < 0.1, "{text}");
    // And its peak memory against the bench's bytes a particle times the particles.
    assert_eq!(row("run_peak_rss_bytes"), 5e7);
    let expected = 100.0 * (row("expected_memory_bytes") / 5e7 - 1.0);
    assert!(
        (row("memory_estimate_error_pct") - expected).abs() < 0.1,
        "{text}"
    );
    // A calm-water start (gencase near-field --wave-start): with --from-calm a case counts
    // only its steps from the calm checkpoint (0.01 s before its wave), the calm water whole.
    let late = dir.path().join("late");
    gencase(&[
        "near-field",
        &s(&root.join("cases/case3.toml")),
        "-o",
        &s(&late),
        "--dp",
        "0.03",
        "--coefh",
        "1.0",
        "--wave-start",
        "2.0",
        "--periods",
        "4",
    ]);
    for (file, from) in [("calm.toml", 0.0), ("case3.toml", 1.99)] {
        let path = late.join(file);
        let case = Case::load(&path).unwrap();
        let (ok, rows, _) = plan_with(&path, &speed, &["--from-calm"]);
        assert!(ok, "{file}");
        let steps: f64 = rows["steps"].parse().unwrap();
        assert_eq!(steps, ((case.time.end - from) / dt).ceil(), "{file}");
        assert_eq!(rows.contains_key("starts_at_s"), from > 0.0, "{file}");
    }
    // Without a speed file, no wall time, and it says how to get one.
    let (ok, rows, warnings) = plan(&case_path, &dir.path().join("none.csv"));
    assert!(ok);
    assert!(!rows.contains_key("expected_wall_time_s"));
    assert!(
        warnings.iter().any(|w| w.contains("make bench")),
        "{warnings:?}"
    );
}

/// A case with `[refine]`: the plan counts both levels (as gencase writes them) and steps with the
/// fine level's h.
#[test]
fn the_plan_of_two_levels_counts_both_and_takes_the_fine_step() {
    let dir = tempfile::tempdir().unwrap();
    let tank = "version = 1\nname = \"tank\"\ndimension = 2\n[resolution]\ndp = 0.02\ncoefh = 1.2\n\
                [fluid]\nc0 = 25.0\n[domain]\nx = [0.0, 0.8]\nz = [-0.3, 0.1]\n[time]\nend = 1.0\n\
                [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\n[refine]\nx = [0.3, 0.5]\n";
    let p = dir.path().join("tank.toml");
    std::fs::write(&p, tank).unwrap();
    let (ok, rows, _) = plan(&p, &dir.path().join("no_speed.csv"));
    assert!(ok);
    let case = Case::load(&p).unwrap();
    let (c, f) = gencase::refine::split(&case, &[], Default::default()).unwrap();
    let n = |k: &str| rows[k].parse::<usize>().unwrap();
    assert_eq!(n("particles_coarse"), c.particles.len());
    assert_eq!(n("particles_fine"), f.particles.len());
    assert_eq!(n("particles"), c.particles.len() + f.particles.len());
    let fine = gencase::refine::fine_case(&case);
    let dt: f64 = rows["dt_s"].parse().unwrap();
    let want = case.time.cfl * fine.h() / case.c0();
    assert!((dt / want - 1.0).abs() < 1e-3, "{dt} against {want}");
    // Each level's particles times its own steps: with time_step_ratio 2 the coarse level's
    // count half.
    let steps: f64 = rows["steps"].parse().unwrap();
    let work = |rows: &HashMap<String, String>| -> f64 { rows["particle_steps"].parse().unwrap() };
    let (nc, nf) = (c.particles.len() as f64, f.particles.len() as f64);
    assert!((work(&rows) / ((nc + nf) * steps) - 1.0).abs() < 1e-3);
    std::fs::write(&p, format!("{tank}time_step_ratio = 2\n")).unwrap();
    let (ok, rows, _) = plan(&p, &dir.path().join("no_speed.csv"));
    assert!(ok);
    assert_eq!(rows["time_step_ratio"], "2");
    let want = (nf + nc / 2.0) * steps;
    assert!((work(&rows) / want - 1.0).abs() < 1e-3, "{rows:?}");
}

/// A 2D case is planned at the 2D bench's speed (`sph bench --dimension 2`), times the 2D runs'
/// measured share of it, scaled from the bench's threads to the run's; a speed file without 2D
/// rows gives no wall time and says why.
#[test]
fn a_2d_case_is_planned_at_the_2d_benchs_speed_and_the_runs_threads() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let case_path = root.join("cases/flume2d_case4.toml");
    let dir = tempfile::tempdir().unwrap();
    let speed = dir.path().join("machine.csv");
    let header =
        "walls,coefh,particles,particle_steps_per_s,bytes_per_particle,date,dimension,threads\n";
    let three = "mdbc,1.5,100000,300000,1100,2026-12-24,3,2\n";
    std::fs::write(&speed, format!("{header}{three}")).unwrap();
    let (ok, rows, warnings) = plan_with(&case_path, &speed, &["--dp", "0.024"]);
    assert!(ok, "{rows:?}");
    assert!(!rows.contains_key("expected_wall_time_s"), "{rows:?}");
    assert!(
        warnings.iter().any(|w| w.contains("no 2D mdbc rows")),
        "{warnings:?}"
    );
    std::fs::write(
        &speed,
        format!("{header}{three}mdbc,1.5,85000,2000000,700,2026-12-24,2,2\n"),
    )
    .unwrap();
    let wall_on = |threads: &str| {
        let (ok, rows, warnings) =
            plan_with(&case_path, &speed, &["--dp", "0.024", "--threads", threads]);
        assert!(ok, "{rows:?}");
        assert_eq!(rows["threads"], threads);
        let work: f64 = rows["particle_steps"].parse().unwrap();
        let wall: f64 = rows["expected_wall_time_s"].parse().unwrap();
        (work, wall, warnings)
    };
    let (work, wall, warnings) = wall_on("2");
    let expected = work / (2.0e6 * sph::plan::RUN_OVER_BENCH_2D);
    assert!(
        (wall - expected).abs() <= 0.5 + 1e-3 * expected,
        "{wall} vs {expected}"
    );
    assert!(
        !warnings.iter().any(|w| w.contains("threads")),
        "{warnings:?}"
    );
    // On one thread, half the bench's speed; on four, twice it, with a warning.
    let (_, one, _) = wall_on("1");
    assert!((one / wall - 2.0).abs() < 1e-2, "{one} vs {wall}");
    let (_, four, warnings) = wall_on("4");
    assert!((four / wall - 0.5).abs() < 1e-2, "{four} vs {wall}");
    assert!(
        warnings.iter().any(|w| w.contains("scaled linearly")),
        "{warnings:?}"
    );
    // The Verlet integrator: the same steps at its measured speed over the Symplectic's.
    let (ok, rows, _) = plan_with(
        &case_path,
        &speed,
        &["--dp", "0.024", "--threads", "2", "--integrator", "verlet"],
    );
    assert!(ok, "{rows:?}");
    assert_eq!(rows["integrator"], "verlet");
    assert_eq!(rows["particle_steps"].parse::<f64>().unwrap(), work);
    let verlet: f64 = rows["expected_wall_time_s"].parse().unwrap();
    let ratio = wall / verlet;
    assert!(
        (ratio - sph::plan::VERLET_OVER_SYMPLECTIC_2D).abs() < 1e-2,
        "{wall} / {verlet}"
    );
}
