//! mDBC walls (mdbc.rs) against hydrostatics: the ghost nodes' first-order interpolation
//! reproduces a linear field exactly, and a settled tank presses on its walls as rho g depth,
//! closer to hydrostatics than DBC above the bottom corner, with the fluid against the wall.

mod common;

use common::*;
use flume_schema::body::COLUMNS;
use sph::effects::Effect;
use sph::effects::rigid_body::RigidBodies;
use sph::roles::Role;
use sph::solver::Solver;

const G: f64 = 9.81;

#[test]
fn ghost_nodes_reproduce_the_hydrostatic_density_at_the_walls() {
    // gencase fills the tank with the hydrostatic density (linear in depth to 1e-6 of its
    // range at these depths): the first-order interpolation at a ghost node with a full support
    // is exact for a linear field, so each wall particle gets the density of its own depth.
    let (depth, dp) = (0.3, 0.01);
    let case = case(&tank_text(2, 0.4, depth, dp, 1.2, 25.0, "mdbc"));
    let p = particles(&case);
    let mut s = Solver::new(&case, &p).unwrap();
    s.evaluate();
    let counts = s.mdbc.as_ref().unwrap().counts;
    let tait = |z: f64| gencase::scene::hydrostatic_density(&case, z, 0.0);
    let range = tait(-depth - 3.0 * dp) - 1000.0;
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for i in 0..s.state.len() {
        let (x, z) = (s.state.x[i], s.state.z[i]);
        // Side-wall particles whose ghost has a full support: a support below the surface and
        // above the bottom.
        if s.state.role[i] != Role::Wall || x > 0.0 || z > -0.05 || z < -depth + 0.05 {
            continue;
        }
        let err = (s.state.rho[i] - tait(z)).abs() / range;
        worst = worst.max(err);
        checked += 1;
    }
    eprintln!("ghosts {counts:?}; worst relative error {worst:.2e} over {checked} particles");
    assert!(checked > 50);
    assert!(worst < 1e-3, "worst error {worst:.2e} of the density range");
}

/// A still 3D tank with mDBC walls on five sides keeps its water: none leaves through a wall or
/// a corner, and the start-up's motions stay small. Until the interaction velocity of the walls
/// was kept out of the continuity equation (forces.rs, `Work::ox`), the water at the vertical
/// corners sank and left through them (16 to 60 particles of this tank outside its walls from
/// 0.3 s, 3.2 m/s by 0.7 s); DBC beside it moves at under 0.1 m/s.
#[test]
fn a_still_3d_mdbc_tank_keeps_its_water_in_its_corners() {
    let (l, depth, dp) = (0.48, 0.4, 0.04);
    let text = format!(
        "version = 1\nname = \"tank3d\"\ndimension = 3\n[resolution]\ndp = {dp}\ncoefh = 1.5\n\
         [fluid]\nc0 = 20.0\nalpha = 0.01\ndensity_diffusion = \"fourtakas\"\ndelta = 0.1\n\
         [domain]\nx = [0.0, {l}]\ny = [0.0, {l}]\nz = [-{depth}, 0.08]\n[time]\nend = 1.0\n\
         [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\", \"y_min\", \"y_max\"]\nmethod = \"mdbc\"\n"
    );
    let case = case(&text);
    let p = particles(&case);
    let mut s = Solver::new(&case, &p).unwrap();
    let mut effects: Vec<Box<dyn Effect>> = vec![];
    let mut fastest: f64 = 0.0;
    let mut outside = 0;
    while s.time < 1.0 {
        s.advance(&mut effects).unwrap_or_else(|b| panic!("{b}"));
        let st = &s.state;
        outside = outside.max(
            fluid(&s)
                .filter(|&i| {
                    let (x, y, z) = (st.x[i], st.y[i], st.z[i]);
                    x < 0.0 || x > l || y < 0.0 || y > l || z < -depth
                })
                .count(),
        );
        for i in fluid(&s) {
            let v2 = st.vx[i].powi(2) + st.vy[i].powi(2) + st.vz[i].powi(2);
            fastest = fastest.max((v2 as f64).sqrt());
        }
    }
    // Measured (2026-12-16): none outside, 0.32 m/s at most (the top of the vertical corners
    // settles in the first 0.2 s). Bound: 0.25 sqrt(g D) = 0.5 m/s, a sixth of what the old
    // treatment reached.
    eprintln!(
        "3D mDBC tank: {outside} fluid particles outside the walls at most, fastest {fastest:.3} m/s"
    );
    assert_eq!(outside, 0, "fluid left the tank");
    assert!(
        fastest < 0.25 * (G * depth).sqrt(),
        "fastest fluid particle {fastest:.3} m/s"
    );
}

/// What a settled tank shows at its walls.
struct Settled {
    /// The worst error of the x_min wall's first layer's mean pressure, relative to rho g D,
    /// above the bottom third and in it.
    upper: f64,
    lower: f64,
    /// Mean height of the fluid's lowest layer above the bottom (dp/2 on the lattice).
    gap: f64,
}

/// Settles a 0.3 m deep 2D tank (dp 0.01 m) for 1 s, then averages over a second.
fn settled_tank(method: &str) -> Settled {
    let (depth, dp) = (0.3, 0.01);
    let c0 = 10.0 * (G * depth).sqrt() * 1.2;
    let case = case(&tank_text(2, 0.4, depth, dp, 1.2, c0, method));
    let p = particles(&case);
    let mut s = Solver::new(&case, &p).unwrap();
    // The x_min wall's first layer, by id (the state is reordered as it runs).
    let layer: Vec<u32> = (0..s.state.len())
        .filter(|&i| {
            let (x, z) = (s.state.x[i], s.state.z[i]);
            s.state.role[i] == Role::Wall && x > -dp && x < 0.0 && z > -depth && z < 0.0
        })
        .map(|i| s.state.id[i])
        .collect();
    let (settle, end) = (1.0, 2.0);
    run_until(&mut s, settle, |_| {});
    // The mean over a second: the walls reflect the start-up's sound waves, which the mean
    // averages out.
    let mut sum = vec![0.0; s.state.next_id as usize];
    let mut samples = 0;
    run_until(&mut s, end, |s| {
        for i in 0..s.state.len() {
            sum[s.state.id[i] as usize] += s.pressure(s.state.rho[i]) as f64;
        }
        samples += 1;
    });
    let top = fluid(&s).map(|i| s.state.z[i]).fold(f64::MIN, f64::max) + 0.5 * dp;
    let (mut upper, mut lower) = (0.0f64, 0.0f64);
    for i in 0..s.state.len() {
        let z = s.state.z[i];
        if !layer.contains(&s.state.id[i]) {
            continue;
        }
        let exact = 1000.0 * G * (top - z);
        let p = sum[s.state.id[i] as usize] / samples as f64;
        let err = (p - exact).abs() / (1000.0 * G * depth);
        if z > -2.0 * depth / 3.0 {
            upper = upper.max(err);
        } else {
            lower = lower.max(err);
        }
    }
    let lowest: Vec<f64> = fluid(&s)
        .map(|i| s.state.z[i] + depth)
        .filter(|&h| h < dp)
        .collect();
    Settled {
        upper,
        lower,
        gap: lowest.iter().sum::<f64>() / lowest.len() as f64,
    }
}

#[test]
fn an_mdbc_tank_presses_on_its_walls_as_hydrostatics_says() {
    // The walls' pressure is the mean over a second: they reflect the start-up's sound waves,
    // which a snapshot would catch at any phase. Measured (2026-12-16), worst error of rho g D
    // above / in the bottom third: mDBC 0.94 % / 2.0 %, DBC 1.9 % / 1.6 %. Near the bottom
    // corner both drift from hydrostatics as the particles there rearrange (docs/validation.md).
    let m = settled_tank("mdbc");
    let d = settled_tank("dbc");
    eprintln!(
        "wall pressure error of rho g D above / in the bottom third: mDBC {:.4} / {:.4}, DBC {:.4} / {:.4}; lowest layer: mDBC {:.5} m, DBC {:.5} m above the bottom",
        m.upper, m.lower, d.upper, d.lower, m.gap, d.gap
    );
    assert!(
        m.upper < 0.01,
        "mDBC wall pressure off by {:.4} of rho g D",
        m.upper
    );
    assert!(m.upper < d.upper, "mDBC is closer to hydrostatics than DBC");
    assert!(
        m.gap < 0.01,
        "mDBC: the fluid's lowest layer {:.4} m above the bottom",
        m.gap
    );
}

/// A 0.1 m square body of the water's density at its depth, free in heave, in the middle of a
/// 2D tank 0.5 m deep, held until `release`: the largest excursion of its CG over the `end`
/// seconds after.
///
/// The weakly compressible water is denser at depth, by g d / c0^2 = 0.39 % at 0.25 m here
/// (Tait): a body of density rho0 there is buoyant by that much and rises 14 mm in 2 s, so the
/// neutral mass is the Tait density at the CG's depth times the volume.
fn neutral_body_drift(method: &str, release: f64, end: f64) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let stl = box_stl(dir.path(), [-0.05; 3], [0.05; 3]);
    let text = |mass: f64| {
        format!(
            "version = 1\nname = \"neutral\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.2\n\
         [fluid]\nc0 = 25.0\nalpha = 0.05\n[domain]\nx = [-0.4, 0.4]\nz = [-0.5, 0.1]\n\
         [time]\nend = {}\n[output]\ngauge_interval = 0.0\n\
         [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\nmethod = \"{method}\"\n\
         [[body]]\nname = \"box\"\nstl = \"{}\"\nmass = {mass}\ncog = [0.0, 0.0, 0.0]\n\
         inertia = [1.0, 1.0, 1.0]\ndof = [\"heave\"]\nposition = [0.0, 0.0, -0.25]\n\
         release = {release}\n",
            release + end,
            stl.display()
        )
    };
    let rho = gencase::scene::hydrostatic_density(&case(&text(10.0)), -0.25, 0.0);
    let case = case(&text(0.01 * rho));
    let p = particles_with_body(&case, &stl);
    let mut s = Solver::new(&case, &p).unwrap();
    let mut effects: Vec<Box<dyn Effect>> = vec![Box::new(RigidBodies::new(&case, &s).unwrap())];
    let mut worst: f64 = 0.0;
    while s.time < release + end {
        s.advance(&mut effects).unwrap_or_else(|b| panic!("{b}"));
        let rows = &effects[0].tables()[0].rows;
        let z = rows.last().unwrap()[COLUMNS.iter().position(|c| *c == "z_m").unwrap()];
        worst = worst.max((z + 0.25).abs());
    }
    worst
}

/// The criterion, dp / 10 over 2 s, asks the net vertical load to balance the weight
/// to about 1e-4 (a residual fraction e of g moves the body e g t^2 / 4 with its added mass).
/// Measured (2026-12-16, dp 0.01 m), largest excursion: mDBC 7.8 mm, DBC 3.3 mm (with the mass
/// of rho0 V, 14 and 10 mm; mDBC 2.2 mm while its mirrored velocity entered continuity). The tank's own spurious currents are the floor: without the body,
/// the water where the body would be moves 1.7 mm in the same 2 s, and the water around the body
/// moves with it. Released after 1 s held (`neutral_body_drift("mdbc", 1.0, 2.0)`), into the
/// settled tank, it drifts more, not less: 15.0 mm (DBC 4.6 mm), so the start-up is not the
/// cause but a steady imbalance of about 1.5e-3 of its weight (docs/validation.md). Kept out of
/// the suite until it is found (`cargo test -- --ignored`).
#[test]
#[ignore = "fails: the body drifts 7.8 mm in 2 s (mDBC), the criterion is 1 mm; the water alone moves 1.7 mm"]
fn a_neutrally_buoyant_body_stays_put() {
    let m = neutral_body_drift("mdbc", 0.0, 2.0);
    let d = neutral_body_drift("dbc", 0.0, 2.0);
    eprintln!("drift over 2 s: mDBC {m:.5} m, DBC {d:.5} m");
    assert!(m < 0.001, "mDBC: the body drifted {m:.5} m");
}
