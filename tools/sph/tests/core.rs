//! The core's contracts: particles leave and arrive only between steps, the time step's speed
//! guard, the precision of the density and position integration, roles and static data, and the
//! refusal of particle files that do not belong to the case.

mod common;

use common::*;
use flume_schema::particles::{NO_BODY, ParticleKind, ParticleSet};
use sph::effects::Effect;
use sph::hooks::{Changes, StepView};
use sph::roles::Role;
use sph::solver::{SetupError, Solver};
use sph::state::Particle;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

/// A still 2D tank, 0.3 m wide and 0.2 m deep, open at the top (z = 0.1).
fn tank() -> flume_schema::Case {
    case(
        "version = 1\nname = \"tank\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.2\n\
         [fluid]\nc0 = 20.0\nalpha = 0.1\n[domain]\nx = [0.0, 0.3]\nz = [-0.2, 0.1]\n\
         [time]\nend = 1.0\n[walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\n",
    )
}

fn lowest_fluid_mid_tank(p: &ParticleSet) -> usize {
    (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid)
        .min_by(|&a, &b| {
            let key = |i: usize| (p.position[i][2], (p.position[i][0] - 0.15).abs());
            key(a).partial_cmp(&key(b)).unwrap()
        })
        .unwrap()
}

#[test]
fn a_particle_leaving_mid_step_changes_no_other_particle() {
    // Scene A has one particle more than scene B: a fluid particle placed just inside the
    // bottom of the grid, far below the tank floor (two supports from any other particle), and
    // moving down. It is inside at the first force evaluation and outside after the predictor.
    // It is the lowest particle, so it sorts first: removing it mid-step would shift every
    // other particle's index against the predictor's saved arrays.
    let case = tank();
    let mut pa = particles(&case);
    let leaving = lowest_fluid_mid_tank(&pa);
    let mut pb = ParticleSet {
        dimension: pa.dimension,
        dp: pa.dp,
        h: pa.h,
        ..Default::default()
    };
    for i in (0..pa.len()).filter(|&i| i != leaving) {
        pb.push(
            pa.position[i],
            pa.velocity[i],
            pa.density[i],
            pa.mass[i],
            pa.kind[i],
            pa.body[i],
            pa.normal[i],
            pa.surface[i],
        );
    }
    pa.velocity[leaving] = [0.0, 0.0, -0.5];
    let mut a = Solver::new(&case, &pa).unwrap();
    let mut b = Solver::new(&case, &pb).unwrap();
    // Just inside the grid's bottom: half a step at 0.5 m/s (dt ~ 1e-4 s) takes it out.
    a.state.z[leaving] = a.grid.lo[2] + 1e-6;
    assert!(
        a.grid
            .contains([a.state.x[leaving], 0.0, a.state.z[leaving]])
    );
    let dt_a = a.advance(&mut []).unwrap();
    let dt_b = b.advance(&mut []).unwrap();
    assert!(0.5 * dt_a * 0.5 > 1e-6, "it leaves during the predictor");
    assert_eq!(dt_a.to_bits(), dt_b.to_bits(), "the same time step");
    assert_eq!(a.removed, 1, "removed after the step");
    assert_eq!(a.state.len(), b.state.len());
    for _ in 0..4 {
        a.advance(&mut []).unwrap();
        b.advance(&mut []).unwrap();
    }
    let (sa, sb) = (&a.state, &b.state);
    let differ = (0..sb.len())
        .filter(|&i| {
            (sa.x[i], sa.z[i], sa.vx[i], sa.vz[i], sa.rho[i])
                != (sb.x[i], sb.z[i], sb.vx[i], sb.vz[i], sb.rho[i])
        })
        .count();
    assert_eq!(
        differ, 0,
        "particles not bitwise those of the scene without it"
    );
    assert_eq!(a.removed, 1);
}

#[test]
fn the_time_step_covers_a_fast_jet() {
    // A jet of fluid through the air above a still tank at 4 m/s, a fifth of c0: with
    // dt = CFL h / c0 it would cross 0.2 CFL h a step; the speed guard holds it to CFL h / 10.
    let case = tank();
    let mut p = particles(&case);
    let jet: Vec<usize> = (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid && p.position[i][2] > -0.035)
        .filter(|&i| (p.position[i][0] - 0.15).abs() < 0.02)
        .collect();
    assert!(jet.len() >= 8, "{} jet particles", jet.len());
    for &i in &jet {
        // Lifted clear of the water (beyond the kernel support), moving along x.
        p.position[i][2] += 0.09;
        p.velocity[i] = [4.0, 0.0, 0.0];
    }
    let mut s = Solver::new(&case, &p).unwrap();
    let h = s.kernel.h;
    let cfl = s.cfl;
    for _ in 0..30 {
        // The speed at the start of the step, which the step's dt is made for.
        let vmax = max_speed(&s);
        let dt = s.advance(&mut []).unwrap_or_else(|b| panic!("{b}"));
        assert!(
            vmax * dt <= 0.1 * cfl * h * (1.0 + 1e-5),
            "a particle at {vmax} m/s crosses {:.3} h in a step",
            vmax * dt / h
        );
    }
    // The jet flew on untouched: 30 steps at 4 m/s.
    assert!(max_speed(&s) > 3.99);
}

/// A test effect that imposes a density rate on every fluid particle and holds it still.
struct SlowCompression {
    rate: f32,
}

impl Effect for SlowCompression {
    fn name(&self) -> String {
        "slow_compression".into()
    }
    fn before_predictor(&mut self, v: &mut StepView<'_>) {
        self.impose(v);
    }
    fn before_corrector(&mut self, v: &mut StepView<'_>) {
        self.impose(v);
    }
}

impl SlowCompression {
    fn impose(&self, v: &mut StepView<'_>) {
        for i in 0..v.len() {
            if v.role[i] == Role::Fluid {
                v.set_acceleration(i, [0.0; 3]);
                v.set_density_rate(i, self.rate);
            }
        }
    }
}

#[test]
fn a_slow_compression_is_integrated_without_loss() {
    // 0.1 kg/m^3/s is 1e-8 relative a step at dt ~ 1e-4 s: the size of a small wave's density
    // change (rho0 g a / c0^2 over a quarter period of thousands of steps). An f32 factor
    // (2 - e) / (2 + e) rounds it to exactly 1, and an f32 density near 1000 could not hold it
    // either; the f64 integration keeps every step's change.
    let case = tank();
    let mut s = Solver::new(&case, &particles(&case)).unwrap();
    let start: Vec<(u32, f64)> = fluid(&s).map(|i| (s.state.id[i], s.state.rho[i])).collect();
    let mut effects: Vec<Box<dyn Effect>> = vec![Box::new(SlowCompression { rate: 0.1 })];
    for _ in 0..2000 {
        s.advance(&mut effects).unwrap_or_else(|b| panic!("{b}"));
    }
    let expected = 0.1 * s.time;
    assert!(expected > 0.02, "{expected}");
    let mut worst = 0.0f64;
    for i in fluid(&s) {
        let rho0 = start.iter().find(|p| p.0 == s.state.id[i]).unwrap().1;
        worst = worst.max(((s.state.rho[i] - rho0) - expected).abs());
    }
    assert!(
        worst < 1e-6 * expected,
        "density change off by {worst:.3e} kg/m^3 of {expected:.4e}"
    );
}

/// A 2D particle set of one particle (the scenes of the tests that watch one particle alone).
fn lone(case: &flume_schema::Case, kind: ParticleKind, at: [f64; 3], v: [f64; 3]) -> ParticleSet {
    let mut p = ParticleSet {
        dimension: 2,
        dp: case.resolution.dp,
        h: case.h(),
        ..Default::default()
    };
    p.push(at, v, 1000.0, 0.1, kind, NO_BODY, [0.0; 3], at);
    p
}

#[test]
fn positions_keep_a_long_carry_exact() {
    // An inlet-buffer particle moves by its velocity alone: carried at 3.5 m/s for 20 000 steps
    // (about 1.6 s, 5.6 m) from x = 9 m, it ends where x0 + v t says to 1e-9 m. In f32 the
    // position's ulp at 9 m (1e-6 m) against a step of 3e-4 m would round each step by 0.3 %.
    let text = "version = 1\nname = \"carry\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
                [fluid]\nc0 = 20.0\n[domain]\nx = [0.0, 16.0]\nz = [0.0, 0.1]\nstill_water = false\n\
                [[fluid_block]]\nmin = [0.0, 0.0]\nmax = [0.02, 0.02]\n[time]\nend = 10.0\n";
    // The scene's particles are made here: the carried particle alone.
    let case = case(text);
    let p = lone(
        &case,
        ParticleKind::InletBuffer,
        [9.0, 0.0, 0.05],
        [3.5, 0.0, 0.0],
    );
    let mut s = Solver::new(&case, &p).unwrap();
    for _ in 0..20_000 {
        s.advance(&mut []).unwrap_or_else(|b| panic!("{b}"));
    }
    let exact = 9.0 + 3.5f32 as f64 * s.time;
    assert!(s.time > 1.5, "{}", s.time);
    assert!(
        (s.state.x[0] - exact).abs() < 1e-9,
        "x = {} against {exact}",
        s.state.x[0]
    );
    assert_eq!(s.state.z[0], 0.05, "no force moves a buffer particle");
}

/// A test effect that creates one inlet-buffer particle and removes one fluid particle after
/// step 3.
struct CreateAndRemove {
    removed_id: Arc<AtomicU32>,
}

impl Effect for CreateAndRemove {
    fn name(&self) -> String {
        "create_and_remove".into()
    }
    fn after_step(&mut self, s: &Solver, changes: &mut Changes) {
        if s.step == 3 {
            let mut p = Particle::fluid(
                Role::InletBuffer,
                [0.05, 0.0, 0.05],
                [0.25, 0.0, 0.0],
                1000.0,
                0.1,
            );
            p.normal = [0.0, 0.0, 1.0];
            changes.add(p);
            let i = fluid(s).next().unwrap();
            self.removed_id.store(s.state.id[i], Ordering::SeqCst);
            changes.remove(i);
        }
    }
}

#[test]
fn created_particles_get_fresh_ids_and_keep_their_own_data() {
    let case = tank();
    let p = particles(&case);
    let n0 = p.len();
    let mut s = Solver::new(&case, &p).unwrap();
    let removed_id = Arc::new(AtomicU32::new(u32::MAX));
    let mut effects: Vec<Box<dyn Effect>> = vec![Box::new(CreateAndRemove {
        removed_id: removed_id.clone(),
    })];
    for _ in 0..3 {
        s.advance(&mut effects).unwrap_or_else(|b| panic!("{b}"));
    }
    assert_eq!(
        s.state.len(),
        n0,
        "nothing changes mid-run before step 3's end"
    );
    let t3 = s.time;
    // Twenty steps take the state through a reorder (every 20 steps).
    for _ in 0..20 {
        s.advance(&mut effects).unwrap_or_else(|b| panic!("{b}"));
    }
    assert_eq!(s.state.len(), n0);
    assert_eq!(s.removed, 1);
    assert!(s.state.consistent());
    let k = s.state.id.iter().position(|&id| id as usize == n0).unwrap();
    assert_eq!(s.state.role[k], Role::InletBuffer);
    assert_eq!(s.state.next_id as usize, n0 + 1);
    // It moved with its velocity from the end of step 3 on.
    let x = 0.05 + 0.25f32 as f64 * (s.time - t3);
    assert!((s.state.x[k] - x).abs() < 1e-12, "{} vs {x}", s.state.x[k]);
    // Its static data, and every original particle's, are in the snapshot.
    let snap = sph::output::snapshot_set(&s);
    let j = (0..snap.len())
        .find(|&j| snap.kind[j] == ParticleKind::InletBuffer)
        .unwrap();
    assert_eq!(snap.normal[j], [0.0, 0.0, 1.0]);
    let removed = removed_id.load(Ordering::SeqCst);
    assert!((removed as usize) < n0 && !s.state.id.contains(&removed));
    for i in 0..s.state.len() {
        let id = s.state.id[i] as usize;
        if id < n0 {
            assert_eq!(s.state.kind(i), p.kind[id]);
            assert_eq!(snap.surface[i], p.surface[id]);
            assert_eq!(snap.normal[i], p.normal[id].map(|c| c as f32 as f64));
        }
    }
    // A solver started from the file and given this state (as --resume does) goes on exactly
    // as this one: the buffer's role gets its sort class, the id counter goes on.
    let mut r = Solver::new(&case, &p).unwrap();
    r.restore_state(s.state.clone());
    (r.time, r.step) = (s.time, s.step);
    for _ in 0..25 {
        s.advance(&mut []).unwrap();
        r.advance(&mut []).unwrap();
    }
    assert_eq!(r.state, s.state, "bitwise the same run");
}

#[test]
fn particles_outside_the_domain_are_refused_before_anything_is_sized() {
    let case = tank();
    for (k, v) in [(0usize, 1e6), (2, -1e7)] {
        let mut p = particles(&case);
        p.position[7][k] = v;
        let e = Solver::new(&case, &p).err().expect("refused");
        assert!(
            matches!(e, SetupError::OutsideDomain { index: 7, .. }),
            "{e}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains("particle 7") && msg.contains("outside the domain"),
            "{msg}"
        );
        assert!(msg.contains(&format!("{v}")), "{msg}");
    }
    let mut p = particles(&case);
    p.velocity[3][0] = f64::NAN;
    let e = Solver::new(&case, &p).err().expect("refused");
    assert!(e.to_string().contains("non-finite"), "{e}");
}

/// A test effect that records the fluid's load on body 0 at the first force evaluation.
struct Loads {
    centre: [f64; 3],
    seen: Arc<std::sync::Mutex<Vec<sph::hooks::BodyLoad>>>,
}

impl Effect for Loads {
    fn name(&self) -> String {
        "loads".into()
    }
    fn before_predictor(&mut self, v: &mut StepView<'_>) {
        let mut loads = Vec::new();
        v.body_loads(&[self.centre], &mut loads);
        self.seen.lock().unwrap().push(loads[0]);
    }
}

#[test]
fn a_submerged_body_feels_its_buoyancy() {
    // A square of 8 x 8 body particles (0.08 m, the particles' own cells) in the middle of a
    // still tank 0.2 m deep, in hydrostatic equilibrium at t = 0: the fluid's force on it,
    // summed from the body blocks, is Archimedes' rho0 g A upwards (per metre, 2D), and its
    // moment about the square's centre vanishes by symmetry. Measured: 61.80 N/m against
    // 62.78 (1.6 % low: a DBC body meets the water a fraction of dp off its particles' cells);
    // bound 5 %.
    let case = tank();
    let mut p = particles(&case);
    let (cx, cz) = (0.15, -0.1);
    let mut n = 0;
    for i in 0..p.len() {
        let [x, _, z] = p.position[i];
        if p.kind[i] == ParticleKind::Fluid && (x - cx).abs() < 0.04 && (z - cz).abs() < 0.04 {
            p.kind[i] = ParticleKind::Body;
            p.body[i] = 0;
            p.normal[i] = [0.0, 0.0, 1.0];
            n += 1;
        }
    }
    assert_eq!(n, 64);
    let mut s = Solver::new(&case, &p).unwrap();
    let seen = Arc::new(std::sync::Mutex::new(Vec::new()));
    let mut effects: Vec<Box<dyn Effect>> = vec![Box::new(Loads {
        centre: [cx, 0.0, cz],
        seen: seen.clone(),
    })];
    s.advance(&mut effects).unwrap();
    let l = seen.lock().unwrap()[0];
    let buoyancy = 1000.0 * 9.81 * 0.08 * 0.08;
    assert!(
        (l.force[2] - buoyancy).abs() < 0.05 * buoyancy,
        "vertical force {:.2} N/m against rho g A = {buoyancy:.2} N/m",
        l.force[2]
    );
    assert!(
        l.force[0].abs() < 0.01 * buoyancy,
        "sideways {}",
        l.force[0]
    );
    assert!(
        l.moment[1].abs() < 0.01 * buoyancy * 0.08,
        "moment {}",
        l.moment[1]
    );
}

#[test]
fn a_sponge_damps_the_velocity_at_its_rate() {
    // A lone fluid particle in the air, inside the full-rate part of a sponge along x (rate
    // 5 1/s from x = 1.5 m on): its horizontal velocity decays as exp(-5 t), gravity acting on
    // the vertical only. The Symplectic scheme integrates the drag to O((k dt)^2) a step.
    let text = "version = 1\nname = \"sponge\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
                [fluid]\nc0 = 20.0\n[domain]\nx = [0.0, 3.0]\nz = [-2.0, 0.5]\nstill_water = false\n\
                [[fluid_block]]\nmin = [0.0, -2.0]\nmax = [0.02, -1.98]\n[time]\nend = 1.0\n\
                [[sponge]]\naxis = \"x\"\nfrom = 1.0\nto = 1.5\nrate = 5.0\n";
    let layer = case(text);
    let p = lone(
        &layer,
        ParticleKind::Fluid,
        [2.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
    );
    let mut s = Solver::new(&layer, &p).unwrap();
    let mut effects: Vec<Box<dyn Effect>> =
        vec![Box::new(sph::effects::sponge::Sponges::new(&layer))];
    while s.time < 0.2 {
        s.advance(&mut effects).unwrap_or_else(|b| panic!("{b}"));
    }
    let want = (-5.0 * s.time).exp();
    assert!(
        (s.state.vx[0] as f64 - want).abs() < 1e-4,
        "vx = {} against {want}",
        s.state.vx[0]
    );
    // The ramp: nothing before `from`, half the rate halfway, the rate from `to` on.
    let sp = sph::effects::sponge::Sponges::new(&layer);
    assert_eq!(sp.rate(0.9, 0.0, 0.0), 0.0);
    assert!((sp.rate(1.25, 0.0, 0.0) - 2.5).abs() < 1e-12);
    assert_eq!(sp.rate(2.5, 0.0, 0.0), 5.0);
    // A quadratic ramp (`power = 2`): a quarter of the rate halfway, the same ends.
    let quadratic = case(&text.replace("rate = 5.0\n", "rate = 5.0\npower = 2.0\n"));
    let sq = sph::effects::sponge::Sponges::new(&quadratic);
    assert_eq!(sq.rate(0.9, 0.0, 0.0), 0.0);
    assert!((sq.rate(1.25, 0.0, 0.0) - 1.25).abs() < 1e-12);
    assert_eq!(sq.rate(2.5, 0.0, 0.0), 5.0);
}

/// The Verlet integrator (one force evaluation a step) is exact for a constant acceleration at a
/// constant dt, through its first-order steps and its leapfrog ones: a lone fluid particle in
/// free fall ends where z0 + w0 t - g t^2 / 2 says. Crossing the symmetry plane it comes back
/// mirrored, its vy turned and its step before with it, so that it keeps moving away from the
/// plane (with the step before unturned, its next leapfrog step would send it back).
#[test]
fn verlet_carries_a_free_fall_exactly_and_mirrors_it_at_the_symmetry_plane() {
    // c0 45 m/s keeps the speed guard (10 |v| < 45 m/s) off: dt is the acoustic one throughout.
    let text = "version = 1\nname = \"fall\"\ndimension = 3\nsymmetry_y0 = true\n\
                [resolution]\ndp = 0.01\ncoefh = 1.0\n[fluid]\nc0 = 45.0\nalpha = 0.0\n\
                [domain]\nx = [0.0, 0.5]\ny = [0.0, 0.5]\nz = [-0.4, 0.1]\nstill_water = false\n\
                [[fluid_block]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.02, 0.02, 0.02]\n\
                [time]\nend = 1.0\nintegrator = \"verlet\"\n";
    let case = case(text);
    let g = 9.81;
    let fall = |at: [f64; 3], v: [f64; 3]| {
        let mut p = lone(&case, ParticleKind::Fluid, at, v);
        p.dimension = 3;
        // So light that its mirror image, met as it crosses the plane, does not push it.
        p.mass[0] = 1e-9;
        let mut s = Solver::new(&case, &p).unwrap();
        for _ in 0..3000 {
            s.advance(&mut []).unwrap_or_else(|b| panic!("{b}"));
        }
        assert!(s.time > 0.2, "{}", s.time);
        assert_eq!(s.state.x[0], at[0]);
        assert_eq!(s.timers.evaluations, s.step, "one force evaluation a step");
        s
    };
    // Away from the plane: dt stays the acoustic one, and the fall is exact.
    let (at, v) = ([0.25, 0.25, 0.0], [0.0, 0.0, 0.3]);
    let s = fall(at, v);
    let t = s.time;
    assert!(s.dt.max - s.dt.min < 1e-12 * s.dt.max, "{:?}", s.dt);
    let z = at[2] + v[2] as f32 as f64 * t - 0.5 * g * t * t;
    // f32 velocities: 1e-7 relative of 3 m/s over 0.3 s.
    assert!(
        (s.state.z[0] - z).abs() < 1e-6,
        "z {} against {z}",
        s.state.z[0]
    );
    // The f32 velocity's 3000 additions, each rounded by up to half an ulp (1.2e-7 near 2 m/s):
    // up to 3.6e-4 m/s in all, a few 1e-5 as they fall (1.4e-5 on 2026-12-25).
    let w = v[2] as f32 - (g * t) as f32;
    assert!(
        (s.state.vz[0] - w).abs() < 1e-4,
        "w {} against {w}",
        s.state.vz[0]
    );
    // Across the plane (where meeting its image shortens dt for a while): mirrored once.
    let (at, v) = ([0.25, 0.003, 0.0], [0.0, -0.5, 0.3]);
    let s = fall(at, v);
    let y = (at[1] + v[1] as f32 as f64 * s.time).abs();
    assert!(
        (s.state.y[0] - y).abs() < 1e-9,
        "y {} against {y}",
        s.state.y[0]
    );
    assert_eq!(
        s.state.vy[0], 0.5,
        "mirrored once, away from the plane since"
    );
}
