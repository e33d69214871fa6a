//! The shipped cases against the paper's tables, and every kind of bad input refused with the
//! file, line and field.

use flume_schema::case::{Dispersion, Dof, dispersion_kappa};
use flume_schema::{Case, CaseError, reference};
use std::path::{Path, PathBuf};

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases")
}

fn load(name: &str) -> Case {
    Case::load(&cases_dir().join(name)).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_shipped_case_validates() {
    let mut n = 0;
    for dir in [cases_dir(), cases_dir().join("stability")] {
        for entry in std::fs::read_dir(dir).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().is_some_and(|e| e == "toml") {
                Case::load(&p).unwrap_or_else(|e| panic!("{e}"));
                n += 1;
            }
        }
    }
    assert!(
        n >= 16,
        "expected the 5 seakeeping, 3 flume, roll decay, dam break and 6 stability cases, found {n}"
    );
}

#[test]
fn seakeeping_cases_match_tables_1_and_2() {
    let lwl = reference::hull("length_waterline").unwrap();
    let bwl = reference::hull("beam_waterline").unwrap();
    for row in reference::wave_cases().unwrap() {
        let c = load(&format!("case{}.toml", row.case));
        assert_eq!(c.dimension, 3);
        let w = c.resolved_wave().unwrap();
        assert_eq!(w.omega_gen, row.omega_gen, "case {}", row.case);
        assert_eq!(w.kappa, row.kappa);
        assert_eq!(w.height, row.height);
        assert_eq!(w.depth, row.depth);
        assert_eq!(c.current_u0(), row.towing_speed);
        // Relative wavelength lambda / L_WL as printed (3 decimals in Table 2).
        assert!(
            (w.lambda() / lwl - row.lambda_over_lwl).abs() < 2e-3,
            "case {}",
            row.case
        );
        let b = &c.body[0];
        assert_eq!(b.mass, reference::hull("mass").unwrap());
        assert_eq!(
            b.inertia[0],
            reference::hull("roll_moment_of_inertia").unwrap()
        );
        assert_eq!(
            b.inertia[1],
            reference::hull("pitch_moment_of_inertia").unwrap()
        );
        assert_eq!(b.dof, vec![Dof::Heave, Dof::Pitch]);
        // CG in the STL frame (origin at the keel at the transom, bow to -x).
        assert!(
            (-b.cog[0] / lwl - reference::hull("longitudinal_cg_over_lwl").unwrap()).abs() < 1e-4
        );
        assert!((b.cog[2] / bwl - reference::hull("vertical_cg_over_bwl").unwrap()).abs() < 1e-4);
        // At least two particles per wave height at the default resolution.
        assert!(row.height / c.resolution.dp >= 2.0);
    }
}

#[test]
fn flume_cases_are_2d_cases_2_3_4_without_hull() {
    let table = reference::wave_cases().unwrap();
    for n in [2, 3, 4] {
        let c = load(&format!("flume2d_case{n}.toml"));
        assert_eq!(c.dimension, 2);
        assert!(c.body.is_empty() && c.inlet.is_some() && c.outlet.is_some());
        let row = &table[n - 1];
        let w = c.resolved_wave().unwrap();
        assert_eq!(
            (w.omega_gen, w.kappa, w.height),
            (row.omega_gen, row.kappa, row.height)
        );
    }
}

#[test]
fn effects_list_only_what_the_scene_has() {
    let e = load("dambreak2d.toml").effects();
    assert!(e.iter().any(|s| s.starts_with("walls")));
    assert!(
        !e.iter()
            .any(|s| s == "inlet" || s == "outlet" || s.starts_with("bodies"))
    );
    assert!(
        e.iter().any(|s| s == "artificial_viscosity(alpha=0.02)"),
        "{e:?}"
    );
    assert!(!e.iter().any(|s| s.starts_with("laminar_viscosity")));
    let e = load("stability/dambreak_wall_laminar.toml").effects();
    assert!(e.iter().any(|s| s == "laminar_viscosity(nu=1e-6)"), "{e:?}");
    assert!(!e.iter().any(|s| s.starts_with("artificial_viscosity")));
    let e = load("case4.toml").effects();
    for want in [
        "inlet",
        "outlet",
        "relaxation",
        "periodic_y",
        "current",
        "wave",
    ] {
        assert!(e.iter().any(|s| s == want), "{want} missing from {e:?}");
    }
}

// ---- bad input --------------------------------------------------------------------------------

const BASE: &str = "flume2d_case2.toml";

fn base_text() -> String {
    std::fs::read_to_string(cases_dir().join(BASE)).unwrap()
}

/// Loads `text` as if it were a file named bad.toml in the cases folder.
fn try_text(text: &str) -> Result<Case, CaseError> {
    Case::from_str_at(text, &cases_dir().join("bad.toml"))
}

fn replaced(from: &str, to: &str) -> String {
    let t = base_text();
    assert!(t.contains(from), "base case lacks {from:?}");
    t.replacen(from, to, 1)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.trim_start().starts_with(needle))
        .unwrap()
        + 1
}

fn expect_err(text: &str, field: &str, needle: &str, at: &str) {
    let Err(e) = try_text(text) else {
        panic!("must be refused: {needle}")
    };
    let msg = e.to_string();
    assert_eq!(e.field.as_deref(), Some(field), "{msg}");
    assert!(msg.contains(needle), "{msg:?} should contain {needle:?}");
    assert_eq!(e.line, Some(line_of(text, at)), "{msg}");
    assert!(!msg.contains('\n'), "one line: {msg:?}");
    assert!(msg.starts_with(&cases_dir().join("bad.toml").display().to_string()));
}

#[test]
fn unknown_key_is_refused_with_its_line() {
    let t = replaced("coefh = 1.5", "coefh = 1.5\ncoefhh = 2");
    expect_err(&t, "resolution.coefhh", "unknown field `coefhh`", "coefhh");
}

#[test]
fn wrong_type_is_refused() {
    let t = replaced("\ndp = 0.01", "\ndp = \"fine\"");
    expect_err(&t, "resolution.dp", "invalid type", "dp = \"fine\"");
}

#[test]
fn non_positive_dp_is_refused() {
    let t = replaced("\ndp = 0.01", "\ndp = -0.01");
    expect_err(
        &t,
        "resolution.dp",
        "must be a finite number > 0",
        "dp = -0.01",
    );
    let t = replaced("\ndp = 0.01", "\ndp = 0.0");
    expect_err(&t, "resolution.dp", "> 0", "dp = 0.0");
}

#[test]
fn a_negative_or_huge_viscosity_is_refused() {
    let t = replaced("alpha = 0.01", "alpha = 0.01\nnu = -1e-6");
    expect_err(&t, "fluid.nu", "allowed range is [0, 0.1]", "nu = -1e-6");
    let t = replaced("alpha = 0.01", "alpha = 0.01\nnu = 5.0");
    expect_err(&t, "fluid.nu", "allowed range", "nu = 5.0");
    // Water's, with no artificial viscosity: the laminar model.
    let t = replaced("alpha = 0.01", "alpha = 0.0\nnu = 1e-6");
    assert_eq!(try_text(&t).unwrap().fluid.nu, 1e-6);
}

#[test]
fn checks_that_cannot_hold_are_refused() {
    // The base case is an open flume: energy comes in at its inlet.
    let t = base_text() + "\n[checks]\nenergy = true\n";
    expect_err(
        &t,
        "checks.energy",
        "closed scene, and this one has an inlet",
        "energy = true",
    );
    let t = base_text() + "\n[checks]\ncount_band = 1.5\n";
    expect_err(&t, "checks.count_band", "in (0, 1)", "count_band = 1.5");
    let t = base_text() + "\n[checks]\ninterval = -1.0\n";
    expect_err(&t, "checks.interval", "", "interval = -1.0");
    let t = base_text() + "\n[checks]\nlost = 2\nenergies = true\n";
    expect_err(&t, "checks.energies", "unknown field", "energies = true");
}

#[test]
fn breaking_wave_is_refused() {
    let t = replaced("height = 0.044", "height = 0.7");
    expect_err(&t, "wave.height", "breaking wave", "height = 0.7");
}

#[test]
fn too_few_particles_per_wave_height_are_refused() {
    let t = replaced("\ndp = 0.01", "\ndp = 0.025");
    expect_err(
        &t,
        "resolution.dp",
        "particles per wave height",
        "dp = 0.025",
    );
}

#[test]
fn inconsistent_frequency_and_wavenumber_are_refused() {
    let t = replaced("omega_gen = 3.77", "omega_gen = 3.9");
    expect_err(
        &t,
        "wave.omega_gen",
        "inconsistent with wave.kappa",
        "omega_gen = 3.9",
    );
    let t = replaced("omega_gen = 3.77", "omega_gen = 3.77\nperiod = 1.6");
    expect_err(&t, "wave.period", "give only one of", "period = 1.6");
}

#[test]
fn other_physically_unusable_input_is_refused() {
    let t = replaced("version = 1", "version = 2");
    expect_err(&t, "version", "case version 1", "version = 2");
    let t = replaced("z = [-1.98, 0.6]", "z = [-1.98, 0.6]\ny = [0.0, 1.0]");
    expect_err(&t, "domain.y", "2D case", "y = [0.0, 1.0]");
    // The first "length" is the inlet's.
    let t = replaced("length = 0.15", "length = 0.02");
    expect_err(&t, "inlet.length", "kernel support", "length = 0.02");
    let t = replaced("c0 = 45.0", "c0 = 20.0");
    expect_err(&t, "fluid.c0", "Mach", "c0 = 20.0");
    // Relaxation zones: inside the open water, a wave to relax to, no two overlapping.
    let t = replaced("to = 8.83", "to = 8.9");
    expect_err(&t, "relaxation[0].to", "reaches into a buffer", "to = 8.9");
    let t = replaced("from = 6.504", "from = 6.504\ntarget = \"wave\"").replace(
        "[wave]\nomega_gen = 3.77\nkappa = 1.449\nheight = 0.044\ndepth = 4.25\ndispersion = \"deep\"\n",
        "",
    );
    expect_err(&t, "relaxation[0].target", "no [wave]", "target = \"wave\"");
    let t = replaced(
        "to = 8.83",
        "to = 8.83\n\n[[relaxation]]\nfrom = 3.0\nto = 7.0\ntarget = \"wave\"\npeak = \"from\"",
    );
    expect_err(
        &t,
        "relaxation[1].from",
        "overlaps relaxation[0]",
        "from = 3.0",
    );
    // A sponge's ramp: an exponent past 4 is a wall of drag at `to`, one under 0.5 a step at `from`.
    let t = format!(
        "{}\n[[sponge]]\naxis = \"x\"\nfrom = 7.0\nto = 8.0\nrate = 5.0\npower = 9.0\n",
        base_text()
    );
    expect_err(&t, "sponge[0].power", "ramp's exponent", "power = 9.0");
    let t = replaced("x = [0.0, ", "x = [9.0, ");
    let e = try_text(&t).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("domain.x"), "{e}");
    // The integrators: two names, a first-order step at least every 10 000, and Verlet not with
    // two levels (which step through the Symplectic's stages).
    let t = replaced("end = 11.0", "end = 11.0\nintegrator = \"leapfrog\"");
    expect_err(&t, "time.integrator", "unknown variant", "integrator");
    let t = replaced(
        "end = 11.0",
        "end = 11.0\nintegrator = \"verlet\"\nverlet_steps = 0",
    );
    expect_err(&t, "time.verlet_steps", "[1, 10000]", "verlet_steps");
    assert!(
        try_text(&replaced(
            "end = 11.0",
            "end = 11.0\nintegrator = \"verlet\""
        ))
        .is_ok()
    );
    let t = std::fs::read_to_string(cases_dir().join("flume2d_case3_refine.toml"))
        .unwrap()
        .replacen("end = 6.0", "end = 6.0\nintegrator = \"verlet\"", 1);
    expect_err(&t, "time.integrator", "two levels", "integrator");
}

/// A closed ASCII STL box, written by the test.
fn box_stl(path: &Path, lo: [f64; 3], hi: [f64; 3]) {
    std::fs::write(
        path,
        flume_schema::mesh::Mesh::cuboid(lo, hi).to_ascii_stl(),
    )
    .unwrap();
}

fn case_with_body(dir: &Path, position: &str) -> Case {
    box_stl(&dir.join("box.stl"), [-0.2, -0.1, 0.0], [0.2, 0.1, 0.2]);
    let text = std::fs::read_to_string(cases_dir().join("case4.toml"))
        .unwrap()
        .replace("hull/c2s_parametric.stl", "box.stl")
        .replace("cog = [-0.5674, 0.0, 0.1984]", "cog = [0.0, 0.0, 0.1]")
        .lines()
        .map(|l| {
            if l.starts_with("position = ") {
                format!("position = {position}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let p = dir.join("withbox.toml");
    std::fs::write(&p, text).unwrap();
    Case::load(&p).unwrap()
}

#[test]
fn missing_stl_and_hull_outside_domain_are_refused() {
    let e = load("case1.toml");
    if !e.body_stl(0).exists() {
        let err = e.check_bodies().unwrap_err();
        assert!(err.to_string().contains("STL file not found"), "{err}");
        assert_eq!(err.field.as_deref(), Some("body[0].stl"));
    }
    let dir = tempfile::tempdir().unwrap();
    case_with_body(dir.path(), "[3.0, 0.0, 0.0]")
        .check_bodies()
        .unwrap();
    let err = case_with_body(dir.path(), "[3.0, 0.0, 0.55]")
        .check_bodies()
        .unwrap_err();
    assert!(err.to_string().contains("hull outside the domain"), "{err}");
    assert!(err.to_string().contains("z = ["), "{err}");
    let err = case_with_body(dir.path(), "[-0.1, 0.0, 0.0]")
        .check_bodies()
        .unwrap_err();
    assert!(err.to_string().contains("x = ["), "{err}");
}

#[test]
fn wave_accepts_any_consistent_parameter_pair() {
    let g = 9.81;
    let with = |wave: &str| {
        let t = base_text();
        let start = t.find("[wave]").unwrap();
        let end = t[start..].find("\n\n").unwrap() + start;
        try_text(&format!("{}[wave]\n{wave}{}", &t[..start], &t[end..]))
            .unwrap_or_else(|e| panic!("{e}"))
    };
    // Period only, finite depth: kappa solves omega^2 = g kappa tanh(kappa d).
    let c = with("period = 1.5\nheight = 0.05\ndispersion = \"finite\"\n");
    let w = c.resolved_wave().unwrap();
    // The base flume is 1.98 m deep (a whole number of its dps).
    let depth = 1.98;
    let om = 2.0 * std::f64::consts::PI / 1.5;
    assert!((g * w.kappa * (w.kappa * depth).tanh() - om * om).abs() < 1e-10);
    assert_eq!(w.depth, depth, "depth defaults to the flume's");
    // Wavelength only, deep: omega = sqrt(g kappa).
    let c = with("wavelength = 3.0\nheight = 0.05\ndispersion = \"deep\"\n");
    let w = c.resolved_wave().unwrap();
    assert!((w.omega_gen - (g * 2.0 * std::f64::consts::PI / 3.0).sqrt()).abs() < 1e-12);
    // Frequency and wavelength together, consistent.
    let k = dispersion_kappa(
        2.0 * std::f64::consts::PI * 0.8,
        depth,
        g,
        Dispersion::Finite,
    );
    let c = with(&format!(
        "frequency = 0.8\nwavelength = {}\nheight = 0.05\n",
        2.0 * std::f64::consts::PI / k
    ));
    assert!((c.resolved_wave().unwrap().kappa - k).abs() < 1e-12);
    // Shallow water: the finite-depth root differs from the deep one.
    let ks = dispersion_kappa(2.0, 0.3, g, Dispersion::Finite);
    assert!((g * ks * (ks * 0.3).tanh() - 4.0).abs() < 1e-10 && ks > 4.0 / g);
}

#[test]
fn c0_covers_a_collapsing_columns_front() {
    // A 0.2 m column on a dry bed: 10 sqrt(g H) = 14.0 m/s would do for the water at rest, but
    // the released front runs at up to 2 sqrt(g H) = 2.80 m/s, so c0 must reach 28.0 m/s.
    let text = |c0: f64| {
        format!(
            "version = 1\nname = \"db\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
             [fluid]\nc0 = {c0}\n[domain]\nx = [0.0, 1.6]\nz = [0.0, 0.4]\nstill_water = false\n\
             [[fluid_block]]\nmin = [0.0, 0.0]\nmax = [0.1, 0.2]\n[time]\nend = 1.0\n"
        )
    };
    let e = try_text(&text(20.0)).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("fluid.c0"), "{e}");
    assert!(e.to_string().contains("28.01"), "{e}");
    let ok = try_text(&text(28.1)).unwrap();
    let front = 2.0 * (9.81f64 * 0.2).sqrt();
    assert!((ok.fastest_speed() - front).abs() < 1e-12);
    assert!((ok.c0_min() - 10.0 * front).abs() < 1e-9);
    // Still water alone: 10 sqrt(g D) (the hydrostatic compression under 1 %).
    let tank = "version = 1\nname = \"t\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
                [domain]\nx = [0.0, 1.0]\nz = [-0.5, 0.1]\n[time]\nend = 1.0\n";
    let t = try_text(tank).unwrap();
    assert!((t.c0_min() - 10.0 * (9.81f64 * 0.5).sqrt()).abs() < 1e-9);
}

#[test]
fn free_slip_walls_must_be_mdbc_walls_the_case_has() {
    // The shipped case slides on its bottom (the towing tank's frame).
    let t = replaced("free_slip = [\"bottom\"]", "free_slip = [\"x_max\"]");
    expect_err(&t, "walls.free_slip", "not one of walls.sides", "free_slip");
    let t = replaced("method = \"mdbc\"", "method = \"dbc\"");
    expect_err(&t, "walls.free_slip", "need method = \"mdbc\"", "free_slip");
    let t = replaced("free_slip = [\"bottom\"]", "free_slip = [\"bottom\"]");
    let c = try_text(&t).unwrap();
    assert_eq!(
        c.walls.unwrap().free_slip,
        vec![flume_schema::case::Side::Bottom]
    );
}

#[test]
fn a_wave_that_starts_late_ramps_in_by_half_a_cosine() {
    let t = base_text();
    let start = t.find("[wave]").unwrap();
    let end = t[start..].find("\n\n").unwrap() + start;
    let with = |extra: &str| {
        try_text(&format!(
            "{}[wave]\nperiod = 1.5\nheight = 0.05\n{extra}{}",
            &t[..start],
            &t[end..]
        ))
    };
    let w = with("start = 2.0\nramp = 1.0\n")
        .unwrap()
        .resolved_wave()
        .unwrap();
    assert_eq!(w.ramp_factor(0.0), 0.0);
    assert_eq!(w.ramp_factor(2.0), 0.0);
    assert!((w.ramp_factor(2.5) - 0.5).abs() < 1e-15);
    assert!(
        (w.ramp_factor(2.25) - 0.5 * (1.0 - (0.25 * std::f64::consts::PI).cos())).abs() < 1e-15
    );
    assert_eq!(w.ramp_factor(3.0), 1.0);
    assert_eq!(w.full_from(), 3.0);
    // No ramp: full height from the start on; by default from t = 0.
    let w = with("start = 1.0\n").unwrap().resolved_wave().unwrap();
    assert_eq!((w.ramp_factor(0.999), w.ramp_factor(1.0)), (0.0, 1.0));
    assert_eq!(
        with("").unwrap().resolved_wave().unwrap().ramp_factor(0.0),
        1.0
    );
    let err = with("ramp = -1.0\n").unwrap_err().to_string();
    assert!(err.contains("wave.ramp"), "{err}");
}

#[test]
fn a_relaxation_zone_that_reaches_the_hull_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    // case4's outlet zone is [4.507, 5.73]; the 0.4 m box put in it.
    let err = case_with_body(dir.path(), "[5.0, 0.0, 0.0]")
        .check_bodies()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("relaxation[0]") && err.contains("reaches the body"),
        "{err}"
    );
    // Clear of it, accepted; and every shipped hull case keeps its zones clear.
    case_with_body(dir.path(), "[3.0, 0.0, 0.0]")
        .check_bodies()
        .unwrap();
    for c in [
        "case1.toml",
        "case2.toml",
        "case3.toml",
        "case4.toml",
        "case5.toml",
    ] {
        let case = load(c);
        if case.body_stl(0).exists() {
            case.check_bodies().unwrap_or_else(|e| panic!("{c}: {e}"));
        }
    }
}

#[test]
fn surface_loads_need_an_mdbc_body() {
    let dof = "dof = [\"heave\", \"pitch\"]";
    let base = std::fs::read_to_string(cases_dir().join("case4.toml")).unwrap();
    assert!(base.contains(dof));
    let t = base.replacen(dof, &format!("{dof}\nloads = \"surface\""), 1);
    let c = try_text(&t).unwrap();
    assert_eq!(c.body[0].loads, flume_schema::case::BodyLoads::Surface);
    let t = base.replacen(
        dof,
        &format!("{dof}\nboundary = \"dbc\"\nloads = \"surface\""),
        1,
    );
    expect_err(&t, "body[0].loads", "needs boundary = \"mdbc\"", "loads = ");
}
