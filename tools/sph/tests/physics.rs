//! The solver against analytic solutions and experiments: hydrostatic tanks, the dam break of
//! Martin and Moyce (1952), exact mass conservation and energy decay.

mod common;

use common::*;
use flume_schema::particles::ParticleKind;
use sph::roles::Role;
use sph::solver::Solver;

const G: f64 = 9.81;

fn tank_text(dim: u8, width: f64, depth: f64, dp: f64, coefh: f64, c0: f64) -> String {
    common::tank_text(dim, width, depth, dp, coefh, c0, "dbc")
}

/// Settles a tank and checks it against hydrostatics.
fn hydrostatic(dim: u8, width: f64, depth: f64, dp: f64, coefh: f64, settle: f64) {
    let c0 = 10.0 * (G * depth).sqrt() * 1.2;
    let case = case(&tank_text(dim, width, depth, dp, coefh, c0));
    let p = particles(&case);
    let mut s = Solver::new(&case, &p).unwrap();
    let (n0, m0) = (s.state.len(), s.state.total_mass());
    let top0 = fluid(&s).map(|i| s.state.z[i]).fold(f64::MIN, f64::max);
    run_until(&mut s, settle, |_| {});
    assert_eq!(s.removed, 0, "no particle escapes");
    assert_eq!(s.state.len(), n0);
    assert_eq!(s.state.total_mass(), m0, "mass is conserved exactly");
    // At rest: max speed under 1 % of sqrt(g D).
    let vmax = max_speed(&s);
    assert!(
        vmax < 0.01 * (G * depth).sqrt(),
        "{dim}D: max speed {vmax:.4} m/s"
    );
    // Bottom pressure: the bottom fluid layer's mean pressure plus rho0 g dp/2 down to z = -D,
    // within 3 % of rho0 g D.
    let bottom: Vec<usize> = fluid(&s).filter(|&i| s.state.z[i] < -depth + dp).collect();
    let p_layer = bottom
        .iter()
        .map(|&i| s.pressure(s.state.rho[i]) as f64)
        .sum::<f64>()
        / bottom.len() as f64;
    let p_bottom = p_layer + 1000.0 * G * 0.5 * dp;
    let exact = 1000.0 * G * depth;
    assert!(
        (p_bottom - exact).abs() / exact < 0.03,
        "{dim}D: bottom pressure {p_bottom:.1} Pa vs {exact:.1} Pa"
    );
    // The free surface (top fluid layer) stays within dp/2 of where it started.
    let top = fluid(&s).map(|i| s.state.z[i]).fold(f64::MIN, f64::max);
    assert!(
        (top - top0).abs() <= 0.5 * dp,
        "{dim}D: top layer moved {:.5} m",
        top - top0
    );
}

#[test]
fn hydrostatic_tank_2d() {
    hydrostatic(2, 0.4, 0.3, 0.01, 1.2, 1.5);
}

#[test]
fn hydrostatic_tank_3d() {
    hydrostatic(3, 0.2, 0.1, 0.01, 1.0, 0.5);
}

fn dambreak_text(dp: f64, integrator: &str) -> String {
    format!(
        "version = 1\nname = \"db\"\ndimension = 2\n[resolution]\ndp = {dp}\ncoefh = 1.0\n\
         [fluid]\nc0 = 30.0\nalpha = 0.02\n[domain]\nx = [0.0, 1.6]\nz = [0.0, 0.4]\nstill_water = false\n\
         [[fluid_block]]\nmin = [0.0, 0.0]\nmax = [0.1, 0.2]\n[time]\nend = 1.0\nintegrator = \"{integrator}\"\n\
         [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\n"
    )
}

#[test]
fn dam_break_front_matches_martin_and_moyce() {
    dam_break("symplectic");
}

/// The same bounds under the Verlet integrator (one force evaluation a step), which must also
/// take about half the evaluations for the same simulated time.
#[test]
fn dam_break_front_matches_martin_and_moyce_under_verlet() {
    let (steps, evaluations) = dam_break("verlet");
    assert_eq!(evaluations, steps, "one force evaluation a step");
}

/// Runs the dam break until the front reaches the far wall; returns the steps and the force
/// evaluations it took.
fn dam_break(integrator: &str) -> (u64, u64) {
    // a = 0.1 m at dp = a / 25.
    let (a, dp) = (0.1, 0.004);
    let case = case(&dambreak_text(dp, integrator));
    let mut s = Solver::new(&case, &particles(&case)).unwrap();
    let m0 = s.state.total_mass();
    let scale = (2.0 * G / a).sqrt();
    // Martin and Moyce's early front is retarded by the release of the column (the model's is
    // free at once) and their whole run slowed by viscosity, surface tension and the side walls
    // of a narrow tank, which a 2D inviscid model has none of: their two column sizes themselves
    // differ by up to 9.4 %, and refining the model moves its front further ahead (towards the
    // inviscid limit), by 13-16 % early and 4-9 % late (docs/validation.md). Their 2.25 in
    // series also jumps from z* = 4.94 to 5.88 between t* = 4.03 and 4.42, faster than the
    // ideal-fluid front can move (dz*/dt* = 2): scatter. So: within 10 % after that
    // (t* >= 4.45), within 20 % from t* = 1, and never faster than Ritter's ideal-fluid front,
    // z* = 1 + 2 t*.
    let (mut worst_late, mut worst_all) = ((0.0f64, 0.0f64), (0.0f64, 0.0f64));
    let mut compared = 0;
    let mut next = 0.0;
    let mut pmax = 0.0f64;
    while s.time < 1.0 {
        s.advance(&mut []).unwrap_or_else(|b| panic!("{b}"));
        if s.time < next {
            continue;
        }
        next += 0.005;
        let front = fluid(&s)
            .map(|i| s.state.x[i] + 0.5 * dp)
            .fold(0.0, f64::max);
        // Stop when the front reaches the opposite wall.
        if front >= 1.6 - dp {
            break;
        }
        let t_star = s.time * scale;
        assert!(
            front / a <= 1.0 + 2.0 * t_star + 0.05,
            "front {:.3} ahead of Ritter at t* = {t_star:.2}",
            front / a
        );
        // Wall pressure stays bounded: no particle pressure above 10 rho0 g (2a).
        pmax = fluid(&s)
            .map(|i| s.pressure(s.state.rho[i]) as f64)
            .fold(pmax, f64::max);
        if let Some(exp) = flume_schema::reference::martin_moyce_z_star("a2.25in", t_star)
            && t_star >= 1.0
        {
            let e = (front / a - exp) / exp;
            compared += 1;
            if e.abs() > worst_all.0.abs() {
                worst_all = (e, t_star);
            }
            if t_star >= 4.45 && e.abs() > worst_late.0.abs() {
                worst_late = (e, t_star);
            }
        }
    }
    assert!(compared > 50, "compared {compared} samples");
    assert!(
        worst_late.0.abs() < 0.10,
        "front off by {:.1} % at t* = {:.2}",
        100.0 * worst_late.0,
        worst_late.1
    );
    assert!(
        worst_all.0.abs() < 0.20,
        "front off by {:.1} % at t* = {:.2}",
        100.0 * worst_all.0,
        worst_all.1
    );
    assert!(
        pmax < 10.0 * 1000.0 * G * 2.0 * a,
        "pressure peak {pmax:.0} Pa"
    );
    assert_eq!(
        s.removed, 0,
        "no particle leaves before the front reaches the wall"
    );
    assert_eq!(s.state.total_mass(), m0, "mass is conserved exactly");
    eprintln!(
        "{integrator}: worst front error {:.1} % (t* {:.2}) late, {:.1} % (t* {:.2}) from t* = 1; {} steps, {} evaluations",
        100.0 * worst_late.0,
        worst_late.1,
        100.0 * worst_all.0,
        worst_all.1,
        s.step,
        s.timers.evaluations
    );
    (s.step, s.timers.evaluations)
}

#[test]
fn sloshing_energy_decays_and_never_grows() {
    // A column collapsing in a closed box sloshes; with no energy input, the fluid's mechanical
    // plus elastic energy can only fall (viscosity and diffusion dissipate it).
    let text = "version = 1\nname = \"slosh\"\ndimension = 2\n[resolution]\ndp = 0.005\ncoefh = 1.2\n\
         [fluid]\nc0 = 25.0\nalpha = 0.02\n[domain]\nx = [0.0, 0.4]\nz = [0.0, 0.3]\nstill_water = false\n\
         [[fluid_block]]\nmin = [0.0, 0.0]\nmax = [0.2, 0.15]\n[time]\nend = 1.0\n\
         [walls]\nsides = [\"bottom\", \"top\", \"x_min\", \"x_max\"]\n";
    let case = case(text);
    let mut s = Solver::new(&case, &particles(&case)).unwrap();
    let e0 = fluid_energy(&s, G);
    // Potential energy released if the water settled flat at depth 0.075 m.
    let rest = {
        let m: f64 = fluid(&s).map(|i| s.state.mass[i] as f64).sum();
        m * G * 0.075 / 2.0
    };
    let avail = e0 - rest;
    let mut prev = e0;
    let mut rises = 0.0f64;
    let mut next = 0.0;
    run_until(&mut s, 1.0, |s| {
        if s.time >= next {
            next += 0.01;
            let e = fluid_energy(s, G);
            rises = rises.max(e - prev);
            prev = prev.min(e);
        }
    });
    let e1 = fluid_energy(&s, G);
    // Never above its lowest earlier value by more than 1 % of the available energy (DBC walls
    // store and return a little elastic energy), and most of it gone after 1 s of sloshing.
    assert!(
        rises < 0.01 * avail,
        "energy rose by {:.3} % of the available",
        100.0 * rises / avail
    );
    assert!(
        e1 < e0 - 0.3 * avail,
        "energy {e1} after 1 s, {e0} at the start, {avail} available"
    );
    assert!(s.state.count(Role::Fluid) > 0);
}

#[test]
fn a_particle_leaving_the_domain_is_removed_and_counted() {
    // One fluid particle, lifted clear of the water (beyond the kernel support), thrown up at
    // 3 m/s out of the open-topped tank (top at z = 0.1 m).
    let case = case(&tank_text(2, 0.2, 0.1, 0.01, 1.2, 15.0));
    let mut p = particles(&case);
    // A top-layer particle mid-tank, away from the side walls (which reach up to the top).
    let i = (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid && p.position[i][2] > -0.01)
        .min_by(|&a, &b| {
            (p.position[a][0] - 0.1)
                .abs()
                .total_cmp(&(p.position[b][0] - 0.1).abs())
        })
        .unwrap();
    p.position[i][2] = 0.06;
    p.velocity[i] = [0.0, 0.0, 3.0];
    let mut s = Solver::new(&case, &p).unwrap();
    let (n0, m0) = (s.state.len(), s.state.total_mass());
    let mut zmax = 0.0f64;
    run_until(&mut s, 0.1, |s| {
        if let Some(k) = s.state.id.iter().position(|&id| id as usize == i) {
            zmax = zmax.max(s.state.z[k]);
        }
    });
    assert_eq!(
        s.removed, 1,
        "the thrown particle left and was counted (it reached z = {zmax})"
    );
    assert_eq!(s.state.len(), n0 - 1);
    assert!((s.state.total_mass() - (m0 - p.mass[i] as f32 as f64)).abs() < 1e-12);
}
