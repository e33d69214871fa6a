//! Rigid bodies: in a vacuum against Newton (free fall, free rotation, a held body), and
//! floating in a tank against Archimedes.

mod common;

use common::*;
use flume_schema::body::COLUMNS;
use flume_schema::particles::{NO_BODY, ParticleKind, ParticleSet};
use sph::effects::Effect;
use sph::effects::rigid_body::RigidBodies;
use sph::solver::Solver;

const G: f64 = 9.81;

/// A 2D case with one body (a square section 0.1 m wide) named "box"; a small fluid block far
/// away makes it a valid scene, the particles are made by the tests.
fn vacuum_case(dof: &str, extra: &str) -> flume_schema::Case {
    case(&format!(
        "version = 1\nname = \"vacuum\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
         [fluid]\nc0 = 20.0\n[domain]\nx = [0.0, 4.0]\nz = [-0.5, 1.0]\nstill_water = false\n\
         [[fluid_block]]\nmin = [0.0, -0.5]\nmax = [0.02, -0.48]\n[time]\nend = 10.0\n\
         [output]\ngauge_interval = 0.0\n\
         [[body]]\nname = \"box\"\nstl = \"box.stl\"\nmass = 10.0\ncog = [0.0, 0.0, 0.0]\n\
         inertia = [1.0, 0.05, 1.0]\ndof = [{dof}]\nposition = [2.0, 0.0, 0.5]\n{extra}"
    ))
}

/// The body's particles alone: a 10 x 10 square of body particles centred on (2, 0.5).
fn square() -> ParticleSet {
    let mut p = ParticleSet {
        dimension: 2,
        dp: 0.01,
        h: 0.01 * 2f64.sqrt(),
        ..Default::default()
    };
    for i in 0..10 {
        for k in 0..10 {
            let x = 2.0 - 0.045 + 0.01 * i as f64;
            let z = 0.5 - 0.045 + 0.01 * k as f64;
            p.push(
                [x, 0.0, z],
                [0.0; 3],
                1000.0,
                0.1,
                ParticleKind::Body,
                0,
                [0.0, 0.0, 1.0],
                [x, 0.0, z],
            );
        }
    }
    p
}

/// Runs `steps` steps and returns the body's last row of body_box.csv and the solver.
fn run(case: &flume_schema::Case, p: &ParticleSet, steps: usize) -> (Vec<f64>, Solver) {
    let mut s = Solver::new(case, p).unwrap();
    let mut effects: Vec<Box<dyn Effect>> = vec![Box::new(RigidBodies::new(case, &s).unwrap())];
    for _ in 0..steps {
        s.advance(&mut effects).unwrap_or_else(|b| panic!("{b}"));
    }
    let t = &effects[0].tables()[0];
    assert_eq!(t.file, "body_box.csv");
    assert_eq!(t.header, COLUMNS);
    (t.rows.last().unwrap().clone(), s)
}

fn column(name: &str) -> usize {
    COLUMNS.iter().position(|c| *c == name).unwrap()
}

#[test]
fn a_body_in_a_vacuum_falls_as_newton_says() {
    let case = vacuum_case("\"heave\"", "");
    let (row, s) = run(&case, &square(), 400);
    let t = row[column("time_s")];
    assert!((t - s.time).abs() < 1e-15 && t > 0.05, "{t}");
    // The Symplectic scheme is exact for a constant acceleration: rounding only.
    let z = 0.5 - 0.5 * G * t * t;
    assert!(
        (row[column("z_m")] - z).abs() < 1e-9,
        "{} vs {z}",
        row[column("z_m")]
    );
    assert!((row[column("vz_m_s")] + G * t).abs() < 1e-9);
    assert_eq!(row[column("x_m")], 2.0, "surge is held");
    // Every particle fell with it, rigidly.
    let (zmin, zmax) = (0..s.state.len())
        .map(|i| s.state.z[i])
        .fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    assert!((zmin - (z - 0.045)).abs() < 1e-9 && (zmax - (z + 0.045)).abs() < 1e-9);
    assert_eq!(row[column("fz_n")], 0.0, "no fluid, no force");
}

#[test]
fn a_free_rotation_about_a_principal_axis_keeps_its_rate() {
    let case = vacuum_case("\"pitch\"", "angular_velocity = [0.0, 3.0, 0.0]\n");
    let (row, s) = run(&case, &square(), 400);
    let t = s.time;
    assert!((row[column("wy_rad_s")] - 3.0).abs() < 1e-12);
    // The attitude turned by w t (the Euler pitch is that angle while it is within +-pi/2).
    let turned = 3.0 * t;
    assert!(turned < std::f64::consts::FRAC_PI_2, "{turned}");
    assert!(
        (row[column("pitch_rad")] - turned).abs() < 1e-9,
        "{}",
        row[column("pitch_rad")]
    );
    // The particles kept their distances from the CG and turned with the body: the corner that
    // started at (+0.045, +0.045) from the CG is now at R_y(w t) of it.
    let c = [2.0, 0.5];
    let k = (0..s.state.len()).find(|&i| s.state.id[i] == 99).unwrap();
    let (dx, dz) = (s.state.x[k] - c[0], s.state.z[k] - c[1]);
    let (sn, cs) = turned.sin_cos();
    let want = (0.045 * cs + 0.045 * sn, -0.045 * sn + 0.045 * cs);
    assert!(
        (dx - want.0).abs() < 1e-9 && (dz - want.1).abs() < 1e-9,
        "{dx} {dz} vs {want:?}"
    );
    assert_eq!(row[column("z_m")], 0.5, "heave is held");
}

#[test]
fn a_held_body_does_not_move_and_cannot_be_given_a_motion() {
    let case = vacuum_case("", "");
    let p = square();
    let (row, s) = run(&case, &p, 200);
    for (name, want) in [
        ("x_m", 2.0),
        ("z_m", 0.5),
        ("pitch_rad", 0.0),
        ("vz_m_s", 0.0),
    ] {
        assert_eq!(row[column(name)], want, "{name}");
    }
    for i in 0..s.state.len() {
        let id = s.state.id[i] as usize;
        assert!((s.state.x[i] - p.position[id][0]).abs() < 1e-12);
        assert!((s.state.z[i] - p.position[id][2]).abs() < 1e-12);
    }
    // An initial velocity along a held degree of freedom is refused by the case check.
    let text = "version = 1\nname = \"v\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
                [fluid]\nc0 = 20.0\n[domain]\nx = [0.0, 4.0]\nz = [-0.5, 1.0]\nstill_water = false\n\
                [[fluid_block]]\nmin = [0.0, -0.5]\nmax = [0.02, -0.48]\n[time]\nend = 1.0\n\
                [[body]]\nname = \"box\"\nstl = \"box.stl\"\nmass = 10.0\ncog = [0.0, 0.0, 0.0]\n\
                inertia = [1.0, 0.05, 1.0]\ndof = [\"heave\"]\nposition = [2.0, 0.0, 0.5]\n\
                velocity = [1.0, 0.0, 0.0]\n";
    let e = flume_schema::Case::from_str_at(text, std::path::Path::new("v.toml")).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("body[0].velocity"), "{e}");
    assert!(e.to_string().contains("Surge is held"), "{e}");
}

#[test]
fn a_body_is_held_until_its_release_and_then_falls_as_newton_says() {
    let case = vacuum_case("\"heave\"", "release = 0.05\n");
    let mut s = Solver::new(&case, &square()).unwrap();
    let mut effects: Vec<Box<dyn Effect>> = vec![Box::new(RigidBodies::new(&case, &s).unwrap())];
    // The first step that starts at or after the release is the first free one.
    let mut freed = None;
    while s.time < 0.15 {
        let t = s.time;
        s.advance(&mut effects).unwrap_or_else(|b| panic!("{b}"));
        if t >= 0.05 && freed.is_none() {
            freed = Some(t);
        }
    }
    let t0 = freed.unwrap();
    let rows = &effects[0].tables()[0].rows;
    for r in rows.iter() {
        let (t, z) = (r[column("time_s")], r[column("z_m")]);
        let want = if t <= t0 {
            0.5
        } else {
            0.5 - 0.5 * G * (t - t0) * (t - t0)
        };
        assert!((z - want).abs() < 1e-9, "t {t}: z {z} against {want}");
    }
    // A release needs a free degree of freedom, a body at rest and no prescribed motion, and
    // comes before the end.
    let base = "version = 1\nname = \"v\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
                [fluid]\nc0 = 20.0\n[domain]\nx = [0.0, 4.0]\nz = [-0.5, 1.0]\nstill_water = false\n\
                [[fluid_block]]\nmin = [0.0, -0.5]\nmax = [0.02, -0.48]\n[time]\nend = 1.0\n\
                [[body]]\nname = \"box\"\nstl = \"box.stl\"\nmass = 10.0\ncog = [0.0, 0.0, 0.0]\n\
                inertia = [1.0, 0.05, 1.0]\nposition = [2.0, 0.0, 0.5]\n";
    for (extra, needle) in [
        ("dof = []\nrelease = 0.1\n", "no free degree"),
        ("dof = [\"heave\"]\nrelease = 2.0\n", "before time.end"),
        ("dof = [\"heave\"]\nrelease = -0.1\n", "must be >= 0"),
        (
            "dof = [\"heave\"]\nrelease = 0.1\nvelocity = [0.0, 0.0, 1.0]\n",
            "starts from rest",
        ),
    ] {
        let text = format!("{base}{extra}");
        let e = flume_schema::Case::from_str_at(&text, std::path::Path::new("v.toml")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("body[0].release"), "{e}");
        assert!(e.to_string().contains(needle), "{e}");
    }
}

/// The water level |x| > `far` from a body at x = 0 (2D): the mean height of the top layer of
/// the fluid there, plus dp / 2.
fn level_beyond(s: &Solver, far: f64) -> f64 {
    let column: Vec<usize> = fluid(s).filter(|&i| s.state.x[i].abs() > far).collect();
    let top = column
        .iter()
        .map(|&i| s.state.z[i])
        .fold(f64::MIN, f64::max);
    let layer: Vec<f64> = column
        .iter()
        .map(|&i| s.state.z[i])
        .filter(|&z| z > top - 0.5 * s.dp)
        .collect();
    layer.iter().sum::<f64>() / layer.len() as f64 + 0.5 * s.dp
}

/// A floating box released above its draft: (its heave period, its mean draft).
fn floating_box(method: &str) -> (f64, f64) {
    // A 0.3 m x 0.2 m box of relative density 0.5 (30 kg per metre of width) in a 2D tank
    // 1.2 m wide and 0.4 m deep: its Archimedes draft is 0.1 m. Released 0.019 m above that (its
    // faces on the lattice's cell faces), it heaves about its equilibrium at the natural period
    //   T = 2 pi sqrt((m + a33) / (rho g B)),
    // with the hydrostatic stiffness rho g B and, for the added mass, that of the semicircle of
    // diameter B at high frequency, a33 = rho pi B^2 / 8 (35.3 kg/m): T = 0.935 s.
    let dir = tempfile::tempdir().unwrap();
    let stl = box_stl(dir.path(), [-0.15, -0.1, -0.1], [0.15, 0.1, 0.1]);
    let text = format!(
        "version = 1\nname = \"float\"\ndimension = 2\n[resolution]\ndp = 0.0125\ncoefh = 1.2\n\
         [fluid]\nc0 = 20.0\nalpha = 0.05\n[domain]\nx = [-0.6, 0.6]\nz = [-0.4, 0.3]\n\
         [time]\nend = 3.0\n[output]\ngauge_interval = 0.005\n\
         [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\nmethod = \"{method}\"\n\
         [[body]]\nname = \"box\"\nstl = \"{}\"\nmass = 30.0\ncog = [0.0, 0.0, 0.0]\n\
         inertia = [1.0, 1.0, 1.0]\ndof = [\"heave\"]\nposition = [0.0, 0.0, 0.025]\n",
        stl.display(),
    );
    let case = case(&text);
    let p = particles_with_body(&case, &stl);
    assert!(p.count(ParticleKind::Body) > 100);
    assert!(p.body.iter().all(|&b| b == 0 || b == NO_BODY));
    let mut s = Solver::new(&case, &p).unwrap();
    let mut effects: Vec<Box<dyn Effect>> = vec![Box::new(RigidBodies::new(&case, &s).unwrap())];
    // The water level beside the box: the box displaces more water as it sinks, which lifts
    // the level (by 6 mm here), and the heave radiates waves, so the level is measured at every
    // step: the mean height of the top layer of the water 0.15 m or more from the box, plus dp/2.
    let mut levels = Vec::new();
    // Troughs at about T/2, 3T/2 and 5T/2.
    while s.time < 2.6 {
        s.advance(&mut effects).unwrap_or_else(|b| panic!("{b}"));
        levels.push((s.time, level_beyond(&s, 0.3)));
    }
    let rows = &effects[0].tables()[0].rows;
    let (t, z): (Vec<f64>, Vec<f64>) = rows
        .iter()
        .map(|r| (r[column("time_s")], r[column("z_m")]))
        .unzip();
    // The troughs of the heave (local minima of the CG height): two successive ones are one
    // damped period apart (damping changes the period by under 1 % at these rates), and the
    // mean between them is the equilibrium.
    let troughs: Vec<f64> = (1..t.len() - 1)
        .filter(|&i| z[i] < z[i - 1] && z[i] <= z[i + 1])
        .map(|i| t[i])
        .collect();
    assert!(troughs.len() >= 2, "troughs {troughs:?}");
    let period = troughs[1] - troughs[0];
    // The draft below the water level: the box's height and the level are both means over the
    // last whole period, from trough to trough (a window that is not a whole period sees the
    // heave still going on: [1.5, 2.5] s, 1 s against a 1.01 s period, took two troughs and
    // read the draft 2 mm deep).
    let (from, to) = (troughs[troughs.len() - 2], troughs[troughs.len() - 1]);
    let mean = |v: &[(f64, f64)]| {
        let w: Vec<f64> = v
            .iter()
            .filter(|p| p.0 >= from && p.0 < to)
            .map(|p| p.1)
            .collect();
        w.iter().sum::<f64>() / w.len() as f64
    };
    let level = mean(&levels);
    let cg: Vec<(f64, f64)> = t.iter().copied().zip(z.iter().copied()).collect();
    let draft = level - (mean(&cg) - 0.1);
    eprintln!("{method}: period {period:.4} s, draft {draft:.5} m below the level {level:.5} m");
    (period, draft)
}

#[test]
fn a_floating_box_heaves_at_its_natural_period_about_its_draft() {
    let (period, draft) = floating_box("mdbc");
    let estimate = 2.0
        * std::f64::consts::PI
        * ((30.0 + 1000.0 * std::f64::consts::PI * 0.09 / 8.0) / (1000.0 * G * 0.3)).sqrt();
    // Measured (dp = 0.0125 m, 2026-12-16): mDBC 1.010 s, DBC 0.970 s; bound 10 %. The
    // estimate's added mass is the semicircle's, at infinite frequency: a box of beam-draft
    // ratio 3 has a larger one at this frequency, so both lie above it.
    assert!(
        (period - estimate).abs() < 0.1 * estimate,
        "heave period {period:.4} s against {estimate:.4} s"
    );
    // Measured below the measured level, both means over the last period: mDBC 0.0995 m.
    // Bound: 2 % (the issue's).
    assert!(
        (draft - 0.1).abs() < 0.02 * 0.1,
        "draft {draft:.5} m against 0.1 m"
    );
}

/// The relative error of the buoyancy of a held 2D box (0.3 m wide, 0.1 m draft, mDBC) against
/// Archimedes on the measured level, at spacing dp and coefh: the mean vertical force over
/// [0.5, 1.5] s after the release of the still water, and h.
fn held_box_buoyancy_error(dp: f64, coefh: f64) -> (f64, f64) {
    held_box_error(dp, coefh, "pairs")
}

/// `held_box_buoyancy_error` with the body's loads summed as `loads` says (docs/cases.md).
fn held_box_error(dp: f64, coefh: f64, loads: &str) -> (f64, f64) {
    let dir = tempfile::tempdir().unwrap();
    // Faces on the lattice's cell faces at both spacings (dp 0.05 and 0.025 divide 0.15, 0.1 and
    // the domain's bounds), so that the body's particles fill the mesh exactly.
    let stl = box_stl(dir.path(), [-0.15, -0.1, -0.1], [0.15, 0.1, 0.1]);
    let text = format!(
        "version = 1\nname = \"held\"\ndimension = 2\n[resolution]\ndp = {dp}\ncoefh = {coefh}\n\
         [fluid]\nc0 = 20.0\nalpha = 0.05\n[domain]\nx = [-1.0, 1.0]\nz = [-0.4, 0.3]\n\
         [time]\nend = 1.5\n[output]\ngauge_interval = 0.005\n\
         [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\nmethod = \"mdbc\"\n\
         [[body]]\nname = \"box\"\nstl = \"{}\"\nmass = 30.0\ncog = [0.0, 0.0, 0.0]\n\
         inertia = [1.0, 1.0, 1.0]\ndof = []\nposition = [0.0, 0.0, 0.0]\nloads = \"{loads}\"\n",
        stl.display(),
    );
    let case = case(&text);
    let p = particles_with_body(&case, &stl);
    let mut s = Solver::new(&case, &p).unwrap();
    let mut effects: Vec<Box<dyn Effect>> = vec![Box::new(RigidBodies::new(&case, &s).unwrap())];
    let mut levels = Vec::new();
    while s.time < 1.5 {
        s.advance(&mut effects).unwrap_or_else(|b| panic!("{b}"));
        if s.time > 0.5 {
            levels.push(level_beyond(&s, 0.6));
        }
    }
    let level = levels.iter().sum::<f64>() / levels.len() as f64;
    let rows = &effects[0].tables()[0].rows;
    let fz: Vec<f64> = rows
        .iter()
        .filter(|r| r[column("time_s")] > 0.5)
        .map(|r| r[column("fz_n")])
        .collect();
    let fz = fz.iter().sum::<f64>() / fz.len() as f64;
    let archimedes = 1000.0 * G * 0.3 * (level + 0.1);
    let error = fz / archimedes - 1.0;
    eprintln!(
        "{loads}: dp {dp} coefh {coefh}: h {:.4} m, draft / h {:.2}, force {fz:.2} N/m against {archimedes:.2}: {:+.2} %",
        s.kernel.h,
        (level + 0.1) / s.kernel.h,
        100.0 * error
    );
    (error, s.kernel.h)
}

#[test]
fn a_held_box_buoyancy_converges_to_archimedes_as_h_shrinks_against_its_draft() {
    // The sum of the pair forces on a body over-counts its buoyancy where the fluid's kernel
    // support is cut by the free surface at the body's side (docs/validation.md, "Buoyancy
    // against h / draft"): about 0.1 rho g h^2 per waterline, and a little at the bottom. The
    // error is a function of h / draft, not of dp alone, so the smaller coefh is the more
    // accurate at one dp. Measured (2026-12-16): coefh 1.5, dp 0.05 and 0.025 m: +13.3 and
    // +3.9 %; coefh 1.0: +4.0 and +1.0 %.
    let coarse_wide = held_box_buoyancy_error(0.05, 1.5);
    let fine_wide = held_box_buoyancy_error(0.025, 1.5);
    let coarse_narrow = held_box_buoyancy_error(0.05, 1.0);
    let fine_narrow = held_box_buoyancy_error(0.025, 1.0);
    for e in [coarse_wide, fine_wide, coarse_narrow, fine_narrow] {
        // Too much, never too little: the sign of the effect.
        assert!(e.0 > 0.0, "buoyancy error {:+.4} at h {:.4}", e.0, e.1);
    }
    // Halving h cuts the error by more than half (first order or better; measured 3.4 and 4).
    assert!(
        fine_wide.0 < 0.5 * coarse_wide.0,
        "{fine_wide:?} {coarse_wide:?}"
    );
    assert!(
        fine_narrow.0 < 0.5 * coarse_narrow.0,
        "{fine_narrow:?} {coarse_narrow:?}"
    );
    // At one dp, the narrower kernel is the closer.
    assert!(coarse_narrow.0 < coarse_wide.0 && fine_narrow.0 < fine_wide.0);
    // Within 2 % at h / draft under 0.4 (the paper's hull at dp 0.01 m: 0.33).
    assert!(fine_narrow.0 < 0.02, "{fine_narrow:?}");
}

#[test]
fn an_external_force_accelerates_a_body_as_newton_says() {
    // 5 N on 10 kg along x, surge free: x = 2 + 0.25 t^2 (gravity acts on the held heave).
    let case = vacuum_case("\"surge\"", "force = [5.0, 0.0, 0.0]\n");
    let (row, s) = run(&case, &square(), 300);
    let x = 2.0 + 0.25 * s.time * s.time;
    assert!(
        (row[column("x_m")] - x).abs() < 1e-9,
        "{} vs {x}",
        row[column("x_m")]
    );
    assert_eq!(row[column("z_m")], 0.5);
}

#[test]
fn a_prescribed_motion_is_followed() {
    // Heave z = 0.5 + 0.01 sin(2 pi t / 0.04) and pitch 0.2 t, sampled every millisecond.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("motion.csv");
    let mut text = String::from("time_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n");
    let z = |t: f64| 0.5 + 0.01 * (2.0 * std::f64::consts::PI * t / 0.04).sin();
    for i in 0..=200 {
        let t = i as f64 * 1e-3;
        text += &format!("{t},2.0,0.0,{},0.0,{},0.0\n", z(t), 0.2 * t);
    }
    std::fs::write(&path, text).unwrap();
    let case = vacuum_case("", &format!("motion = \"{}\"\n", path.display()));
    let (row, s) = run(&case, &square(), 300);
    let t = s.time;
    assert!(t < 0.2, "{t}");
    // The linear interpolation of the samples at t.
    let (i, f) = ((t / 1e-3).floor(), (t / 1e-3).fract());
    let want = z(i * 1e-3) + f * (z((i + 1.0) * 1e-3) - z(i * 1e-3));
    assert!(
        (row[column("z_m")] - want).abs() < 1e-12,
        "{} vs {want}",
        row[column("z_m")]
    );
    assert!((row[column("pitch_rad")] - 0.2 * t).abs() < 1e-12);
    assert!((row[column("wy_rad_s")] - 0.2).abs() < 1e-9);
    // A prescribed body may not also list free degrees of freedom.
    let e = std::panic::catch_unwind(|| {
        vacuum_case("\"heave\"", &format!("motion = \"{}\"\n", path.display()))
    });
    assert!(e.is_err(), "refused by the case check");
}

#[test]
fn a_held_box_surface_pressure_has_no_waterline_force() {
    // The pressure integrated over the mesh from the mDBC ghosts (effects/surface_pressure.rs)
    // leaves out the waterline force of the pair sums, which dominates where the draft is under
    // 2 h. Measured (2026-12-25), surface against pairs: dp 0.05 m coefh 1.5 (draft / h 0.93)
    // +5.35 % against +13.3 %; dp 0.025 m coefh 1.5 (1.87) +2.10 against +3.9; dp 0.05 m coefh
    // 1.0 (1.41) +2.37 against +4.0; dp 0.025 m coefh 1.0 (2.83) +1.62 against +1.0. What is
    // left is the water's own pressure at the bottom, some 4 % of its head high by the wall.
    let pairs = held_box_error(0.05, 1.5, "pairs").0;
    let mut errors = Vec::new();
    for (dp, coefh) in [(0.05, 1.5), (0.025, 1.5), (0.05, 1.0), (0.025, 1.0)] {
        errors.push(held_box_error(dp, coefh, "surface").0);
    }
    // Where the waterline force dominates the pair sum (draft under h), under half of it.
    assert!(
        errors[0].abs() < 0.5 * pairs,
        "surface {:+.4} against pairs {pairs:+.4} at dp 0.05 m, coefh 1.5",
        errors[0]
    );
    // Within 6 % of Archimedes at every one (the pairs: 13.3 %), within 2.5 % from a draft of
    // 1.4 h (the pairs: 4 %).
    for (k, e) in errors.iter().enumerate() {
        assert!(e.abs() < 0.06, "surface error {e:+.4} at configuration {k}");
        if k > 0 {
            assert!(
                e.abs() < 0.025,
                "surface error {e:+.4} at configuration {k}"
            );
        }
    }
}

/// A 3D box 0.2 x 0.12 x 0.12 m held at a 0.06 m draft (3 dp, 1.7 h) in a tank 0.5 x 0.32 x
/// 0.2 m deep (mDBC), whole or as its y >= 0 half on the symmetry plane, its loads summed as
/// `loads` says: its mean vertical force over [0.15, 0.3] s and Archimedes' on the level
/// measured 0.17 m or more from its centre.
fn held_box_3d(half: bool, loads: &str) -> (f64, f64) {
    let dir = tempfile::tempdir().unwrap();
    let body = format!("dof = []\nposition = [0.0, 0.0, 0.0]\nloads = \"{loads}\"\n");
    let (text, stl) = box_in_3d_tank(dir.path(), half, 0.3, &body);
    let c = case(&text);
    let p = particles_with_body(&c, &stl);
    let mut s = Solver::new(&c, &p).unwrap();
    let mut effects: Vec<Box<dyn Effect>> = vec![Box::new(RigidBodies::new(&c, &s).unwrap())];
    let mut levels = Vec::new();
    while s.time < 0.3 {
        s.advance(&mut effects).unwrap_or_else(|b| panic!("{b}"));
        if s.time > 0.15 {
            levels.push(level_beyond(&s, 0.17));
        }
    }
    let level = levels.iter().sum::<f64>() / levels.len() as f64;
    let rows = &effects[0].tables()[0].rows;
    let fz: Vec<f64> = rows
        .iter()
        .filter(|r| r[column("time_s")] > 0.15)
        .map(|r| r[column("fz_n")])
        .collect();
    let fz = fz.iter().sum::<f64>() / fz.len() as f64;
    (fz, 1000.0 * G * 0.2 * 0.12 * (level + 0.06))
}

#[test]
fn a_held_3d_box_s_surface_pressure_is_archimedes_whole_and_on_the_symmetry_plane() {
    let (whole, a_whole) = held_box_3d(false, "surface");
    let (half, a_half) = held_box_3d(true, "surface");
    let (pairs, a_pairs) = held_box_3d(false, "pairs");
    eprintln!(
        "held 3D box: surface whole {whole:.3} N ({:+.2} %), half {half:.3} N ({:+.2} %), pairs whole {pairs:.3} N ({:+.2} %)",
        100.0 * (whole / a_whole - 1.0),
        100.0 * (half / a_half - 1.0),
        100.0 * (pairs / a_pairs - 1.0)
    );
    // Measured (2026-12-25): surface +3.44 % whole and half, pairs +19.75 % (over [0.25, 0.5] s:
    // +3.86 and +19.88 %)
    // (in 3D the waterline runs round the box: 0.64 m of it on 0.024 m^2 of waterplane).
    let (e, e_pairs) = (whole / a_whole - 1.0, pairs / a_pairs - 1.0);
    // The half on the symmetry plane (its loads doubled) is the whole, to the lattice's
    // symmetry: bound 0.5 %.
    assert!(
        (half - whole).abs() < 0.005 * whole,
        "half {half} N against whole {whole} N"
    );
    // Within 6 % of Archimedes, and under half the pair sum's error.
    assert!(e.abs() < 0.06, "surface error {e:+.4}");
    assert!(
        e.abs() < 0.5 * e_pairs,
        "surface {e:+.4} against pairs {e_pairs:+.4}"
    );
}
