//! Two resolution levels (levels.rs, gencase's refine.rs): a fine box inside a coarse tank.

mod common;

use common::*;
use flume_schema::Case;
use gencase::refine::{Interface, buffer_depth, fine_case, split};
use sph::levels::Levels;
use sph::roles::Role;
use sph::solver::Solver;

const G: f64 = 9.81;

fn levels(case: &Case) -> Levels {
    let (coarse, fine) = split(case, &[], Default::default()).unwrap();
    for (n, s) in [("coarse", &coarse.particles), ("fine", &fine.particles)] {
        let k: Vec<(&str, usize)> = flume_schema::particles::ParticleKind::ALL
            .iter()
            .map(|&k| (k.name(), s.count(k)))
            .collect();
        eprintln!("{n}: {k:?}");
    }
    let fc = fine_case(case);
    let c = Solver::new(case, &coarse.particles).unwrap();
    let f = Solver::new(&fc, &fine.particles).unwrap();
    let mut lv = Levels::new(
        Interface::of(case).unwrap(),
        (c, vec![]),
        (f, vec![]),
        [buffer_depth(case), buffer_depth(&fc)],
    );
    lv.configure(case.refine.as_ref().unwrap());
    lv
}

/// The mean pressure error against rho0 g (0 - z), over the fluid particles of `s` in the band
/// `a <= x < b`, `z0 <= z < z1`, as a fraction of rho0 g depth; and how many.
fn band_error(s: &Solver, x: [f64; 2], z: [f64; 2], depth: f64) -> (f64, usize) {
    let st = &s.state;
    let (mut sum, mut n) = (0.0, 0);
    for i in 0..st.len() {
        if st.role[i] != Role::Fluid {
            continue;
        }
        let (px, pz) = (st.x[i], st.z[i]);
        if px >= x[0] && px < x[1] && pz >= z[0] && pz < z[1] {
            let p = s.pressure(st.rho[i]) as f64;
            sum += (p - 1000.0 * G * (-pz)) / (1000.0 * G * depth);
            n += 1;
        }
    }
    (sum / n.max(1) as f64, n)
}

/// A still 2D tank 0.8 m wide and 0.3 m deep at dp 0.02 m with a fine box (dp 0.01 m) over the
/// middle fifth, its two interfaces crossing the whole depth and the free surface. Bounds:
/// - the pressure beside each interface, coarse against fine, at three depths, averaged over
///   [2, 3] s, within 1 % of rho g depth (the bound; measured 0.2 %);
/// - no flow: the fastest fluid particle over [1, 3] s under 0.05 m/s (3 % of sqrt(g depth); the
///   same tank at one resolution stays under 0.02, and an early coupling that held conversions
///   back sloshed at 0.8 m/s; measured 0.045, a top-row particle beside the interface, 0.031
///   until 2026-12-18, when a buffer particle crossing in there could still be removed as dry);
/// - each level's fluid mass is its start plus what its buffer turned fluid minus what its fluid
///   turned buffer (1e-12 relative, f64 sums in another order); the total within 1 % (measured
///   +0.38 % over 3 s: the flux-based exchange is not exact yet, docs/solver.md) and each
///   level's fluid count within 2 % of its start.
#[test]
fn a_still_tank_across_two_levels_keeps_its_pressure_and_its_mass() {
    still_tank(1, false, 0.0);
}

/// The same with the coarse level stepping once while the fine one steps twice (`[refine]
/// time_step_ratio = 2`), under the same bounds: measured the pressures beside the interface
/// within 0.005 % of rho g depth of the one-dt run's, the fastest particle 0.0449 m/s, the total
/// +0.333 % as there; 11 055 coarse steps, 22 110 fine.
#[test]
fn a_still_tank_across_two_levels_keeps_its_pressure_and_its_mass_with_two_time_steps() {
    still_tank(2, false, 0.0);
}

/// The same with each level's buffer interpolated from both sides of the interface (`[refine]
/// two_sided`, as the floating box in waves of `make waves2d-box` runs; at two time steps), under
/// the same bounds: measured the pressures in the three bands beside the interface coarse +0.28,
/// +0.61, +1.01 % and fine +0.39, +0.66, +1.07 % of rho g depth off hydrostatic (one-sided
/// +0.21, +0.56, +0.97 and +0.25, +0.59, +0.93), the fastest particle 0.0119 m/s (one-sided
/// 0.0449), the total +0.042 % (one-sided +0.333 %).
#[test]
fn a_still_tank_across_two_levels_keeps_its_pressure_and_its_mass_two_sided() {
    still_tank(2, true, 0.0);
}

/// The same two-sided with half the difference form in the fine fluid's pressure term beside
/// the interface (`[refine] pressure_difference = 0.5`, as the wave tank of `make waves2d-tank`
/// runs): the strip's form must hold the still water as the symmetric one does, the free surface
/// beside the interface included (where the symmetric form is kept), under the same bounds.
/// Measured: the pressures in the three bands coarse +0.27, +0.57, +0.98 % and fine +0.47,
/// +0.69, +1.15 % of rho g depth off hydrostatic (symmetric: +0.28, +0.61, +1.01 and +0.39,
/// +0.66, +1.07), the fastest particle 0.0107 m/s (0.0119), the total +0.042 % (the same).
#[test]
fn a_still_tank_across_two_levels_keeps_its_pressure_and_its_mass_with_the_pressure_difference() {
    still_tank(2, true, 0.5);
}

fn still_tank(time_step_ratio: u32, two_sided: bool, pressure_difference: f64) {
    let (width, depth, dp) = (0.8, 0.3, 0.02);
    let text = tank_text(2, width, depth, dp, 1.2, 25.0, "mdbc")
        + &format!(
            "[refine]\nx = [0.3, 0.5]\ntime_step_ratio = {time_step_ratio}\ntwo_sided = {two_sided}\n\
             pressure_difference = {pressure_difference}\n"
        );
    let case = case(&text);
    let mut lv = levels(&case);
    let m0 = lv.fluid_mass();
    let n0 = [
        lv.coarse.solver.state.count(Role::Fluid),
        lv.fine.solver.state.count(Role::Fluid),
    ];
    let bands = [[-0.1, -0.05], [-0.175, -0.125], [-0.25, -0.2]];
    let (mut samples, mut step) = (0, 0u64);
    let mut err = [[0.0f64; 2]; 3];
    let mut fastest = 0.0f32;
    while lv.time() < 3.0 {
        lv.advance().unwrap_or_else(|b| panic!("{b}"));
        step += 1;
        if lv.time() > 1.0 {
            for l in [&lv.coarse, &lv.fine] {
                let st = &l.solver.state;
                for i in 0..st.len() {
                    if st.role[i] == Role::Fluid {
                        let v = (st.vx[i].powi(2) + st.vz[i].powi(2)).sqrt();
                        fastest = fastest.max(v);
                    }
                }
            }
        }
        if lv.time() > 2.0 && step % 10 == 0 {
            samples += 1;
            // A support of each level beside the interface x = 0.3 (the coarse h is 0.034 m).
            for (k, zr) in bands.iter().enumerate() {
                err[k][0] += band_error(&lv.coarse.solver, [0.25, 0.3], *zr, depth).0;
                err[k][1] += band_error(&lv.fine.solver, [0.3, 0.325], *zr, depth).0;
            }
        }
    }
    for (k, e) in err.iter().enumerate() {
        let (c, f) = (e[0] / samples as f64, e[1] / samples as f64);
        eprintln!(
            "z in {:?}: coarse {:+.3} %, fine {:+.3} % of rho g depth",
            bands[k],
            100.0 * c,
            100.0 * f
        );
        assert!(
            (c - f).abs() < 0.01,
            "pressure jump {:.3} %",
            100.0 * (c - f)
        );
    }
    eprintln!(
        "fastest fluid particle over [1, 3] s: {fastest:.4} m/s; steps coarse {}, fine {}",
        lv.coarse.solver.step, lv.fine.solver.step
    );
    assert!(fastest < 0.05);
    let m = lv.fluid_mass();
    for (k, l) in [&lv.coarse, &lv.fine].iter().enumerate() {
        let t = &l.tally;
        eprintln!("level {k}: {t:?}");
        let expected = m0[k] + t.mass_in - t.mass_out;
        assert!(
            (m[k] - expected).abs() < 1e-12 * m0[k],
            "{} against {expected}",
            m[k]
        );
        let n = l.solver.state.count(Role::Fluid);
        assert!(
            (n as f64 / n0[k] as f64 - 1.0).abs() < 0.02,
            "{n} fluid against {}",
            n0[k]
        );
    }
    let total = (m[0] + m[1]) / (m0[0] + m0[1]) - 1.0;
    eprintln!(
        "total fluid mass {:+.3} % ({:+.4} kg/m from the conversions)",
        100.0 * total,
        lv.imbalance
    );
    assert!((lv.imbalance - (m[0] + m[1] - m0[0] - m0[1])).abs() < 1e-9);
    assert!(total.abs() < 0.01);
}

/// The furthest fluid particle of a solver (the surge front), -inf without fluid.
fn front(s: &Solver) -> f64 {
    let st = &s.state;
    (0..st.len())
        .filter(|&i| st.role[i] == Role::Fluid)
        .map(|i| st.x[i])
        .fold(f64::NEG_INFINITY, f64::max)
}

/// A dam break whose front crosses from the fine level into the coarse one: column 0.2 x 0.4 m in
/// a 1 m tank, the fine box (dp 0.01 m) over its first 0.35 m, the rest at 0.02 m, against the
/// whole tank at each dp (docs/validation.md, "Two resolutions"). Bounds: while the front is in
/// the box (0.1 s) it is the uniform fine run's within 1 % (the bound; measured 0.00 %);
/// once it has crossed (0.2 to 0.3 s) the uniform coarse run's within 1 % (measured 0.1-0.6 %:
/// the interface costs the front nothing measurable, and its speed is then the coarse
/// resolution's, 3-5 % behind the fine one's); the water of both levels within 0.5 % of the
/// column's at every sample (measured -0.5 kg/m of 80 at most, what has left one level's fluid
/// as its buffer and not yet entered the other's).
#[test]
fn a_dam_break_front_crosses_from_the_fine_level_to_the_coarse() {
    dam_break(1);
}

/// The same with the coarse level stepping once while the fine one steps twice, under the same
/// bounds (measured: 0.2838 m at 0.1 s, 0.7078 m at 0.3 s against the one-dt run's 0.2837 and
/// 0.7037).
#[test]
fn a_dam_break_front_crosses_from_the_fine_level_to_the_coarse_with_two_time_steps() {
    dam_break(2);
}

fn dam_break(time_step_ratio: u32) {
    let text = |dp: f64, refine: &str| {
        format!(
            "version = 1\nname = \"db\"\ndimension = 2\n[resolution]\ndp = {dp}\ncoefh = 1.2\n\
             [fluid]\nc0 = 40.0\nalpha = 0.02\n[domain]\nx = [0.0, 1.0]\nz = [0.0, 0.6]\nstill_water = false\n\
             [[fluid_block]]\nmin = [0.0, 0.0]\nmax = [0.2, 0.4]\n[time]\nend = 0.3\n\
             [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\nmethod = \"mdbc\"\n{refine}"
        )
    };
    let uniform = case(&text(0.01, ""));
    let mut s = Solver::new(&uniform, &particles(&uniform)).unwrap();
    let coarse = case(&text(0.02, ""));
    let mut sc = Solver::new(&coarse, &particles(&coarse)).unwrap();
    let mut fx: Vec<Box<dyn sph::effects::Effect>> = vec![];
    let two = case(&text(
        0.02,
        &format!("[refine]\nx = [0.0, 0.35]\ntime_step_ratio = {time_step_ratio}\n"),
    ));
    let mut lv = levels(&two);
    for t in [0.1, 0.15, 0.2, 0.25, 0.3] {
        while s.time < t {
            s.advance(&mut fx).unwrap_or_else(|b| panic!("{b}"));
        }
        while sc.time < t {
            sc.advance(&mut fx).unwrap_or_else(|b| panic!("{b}"));
        }
        while lv.time() < t {
            lv.advance().unwrap_or_else(|b| panic!("{b}"));
        }
        let f2 = front(&lv.coarse.solver).max(front(&lv.fine.solver));
        let m = lv.fluid_mass();
        eprintln!(
            "t {t}: front uniform fine {:.4} m, uniform coarse {:.4} m, two levels {f2:.4} m; mass {:.3} + {:.3}; {:?} {:?}",
            front(&s),
            front(&sc),
            m[0],
            m[1],
            lv.coarse.tally,
            lv.fine.tally
        );
        let against = if t <= 0.1 { front(&s) } else { front(&sc) };
        if t <= 0.1 || t >= 0.2 {
            assert!(
                (f2 / against - 1.0).abs() < 0.01,
                "t {t}: front {f2} against {against}"
            );
        }
        let water = 1000.0 * 0.2 * 0.4;
        assert!(((m[0] + m[1]) / water - 1.0).abs() < 0.005, "t {t}: {m:?}");
    }
}

/// A uniform current through a fine box: the open 2D flume of tests/open_boundary.rs (0.3 m
/// deep, free-slip bottom) 2 m long at dp 0.02 m, U0 3 m/s (c0 30 m/s), with `[refine] x =
/// [0.6, 1.3], z = [-0.2, 0.1]` at 0.01 m: water enters the box through its upstream side,
/// leaves through its downstream one, and runs along its bottom. Bounds, over 1.2 s (the water
/// crosses the box five times):
/// - the conversions' imbalance, the water the two levels' exchange made or lost: its mean over
///   [0.6, 1.2] s within 3 coarse particles of zero (1.2 kg/m; measured +0.6 particles, and +0.2
///   with the flux correction of levels.rs; until 2026-12-18, when the fine buffer's top row
///   was removed as dry before it crossed and the upstream side lost 1.0 % of the water, -13.4
///   without the correction and -2.6 with it), and never more than 20 (a coarse column, 15,
///   crosses at once; measured 8.0, 7.0 with the correction; 32 and 12.2 before) after the
///   first 0.2 s, without the correction (the default) and with it;
/// - the coarse level's open boundaries balance exactly with its conversions (the stability
///   checks' tolerance, 1e-9: each row of mass.csv);
/// - the current in the box (its fine fluid, a fine support clear of the interfaces, the
///   bottom interface's and the surface's) within 3 % of U0 at the end.
#[test]
fn a_current_through_the_fine_box_keeps_the_water_of_both_levels() {
    for correct in [false, true] {
        current_through_the_box(correct, 1);
    }
}

/// The same (without the correction) with the coarse level stepping once while the fine one
/// steps twice, under the same bounds (measured: at most 5.0 coarse particles after 0.2 s, the
/// mean +0.6).
#[test]
fn a_current_through_the_fine_box_keeps_the_water_of_both_levels_with_two_time_steps() {
    current_through_the_box(false, 2);
}

fn current_through_the_box(correct: bool, time_step_ratio: u32) {
    let text = format!(
        "{}[refine]\nx = [0.6, 1.3]\nz = [-0.2, 0.1]\ntime_step_ratio = {time_step_ratio}\n",
        current_text(2.0, 0.02, 3.0, 1.2).replace("c0 = 20.0", "c0 = 30.0")
    );
    let case = case(&text);
    let (coarse, fine) = split(&case, &[], Default::default()).unwrap();
    let fc = fine_case(&case);
    let c = Solver::new(&case, &coarse.particles).unwrap();
    let f = Solver::new(&fc, &fine.particles).unwrap();
    let dir = std::env::temp_dir();
    let ce = sph::effects::assemble(&case, &c, &dir).unwrap();
    let mut fine_only = fc.clone();
    (fine_only.inlet, fine_only.outlet) = (None, None);
    let fe = sph::effects::assemble(&fine_only, &f, &dir).unwrap();
    let mut lv = Levels::new(
        Interface::of(&case).unwrap(),
        (c, ce),
        (f, fe),
        [buffer_depth(&case), buffer_depth(&fc)],
    );
    lv.correct_flux(correct);
    lv.time_step_ratio(time_step_ratio);
    let m_c = lv.coarse.solver.state.mass[0] as f64;
    let (mut worst, mut sum, mut spent) = (0.0f64, 0.0, 0.0);
    sph::on_pool(|| {
        while lv.time() < 1.2 {
            let dt = lv.advance().unwrap_or_else(|b| panic!("{b}"));
            if lv.time() > 0.2 {
                worst = worst.max(lv.imbalance.abs());
            }
            if lv.time() > 0.6 {
                (sum, spent) = (sum + lv.imbalance * dt, spent + dt);
            }
        }
    });
    let mean = sum / spent;
    let (header, rows) = table_of(&lv.coarse.effects, "mass.csv");
    let imb = header.iter().position(|h| h == "imbalance_kg").unwrap();
    let fm = header.iter().position(|h| h == "fluid_mass_kg").unwrap();
    for r in &rows {
        assert!(
            r[imb].abs() < 1e-9 * r[fm],
            "coarse open boundaries off their balance at t = {}: {} kg/m",
            r[0],
            r[imb]
        );
    }
    let t = (&lv.coarse.tally, &lv.fine.tally);
    eprintln!(
        "time step ratio {time_step_ratio}, correction {correct}: steps coarse {}, fine {}; imbalance at most {worst:.3} kg/m after 0.2 s ({:.1} coarse particles), its mean over [0.6, 1.2] s {mean:.3} ({:.1}), {:.3} at the end; sides {:?}: {:?}; coarse {:?}, fine {:?}",
        lv.coarse.solver.step,
        lv.fine.solver.step,
        worst / m_c,
        mean / m_c,
        lv.imbalance,
        lv.side_names(),
        lv.sides,
        t.0,
        t.1
    );
    assert!(mean.abs() < 3.0 * m_c, "imbalance's mean {mean} kg/m");
    assert!(worst < 20.0 * m_c, "imbalance up to {worst} kg/m");
    // The current in the box.
    let s = &lv.fine.solver;
    let h = s.kernel.h as f64;
    let st = &s.state;
    let (mut worst_u, mut n) = (0.0f64, 0);
    for i in 0..st.len() {
        let (x, z) = (st.x[i], st.z[i]);
        if st.role[i] != Role::Fluid || x < 0.6 + 2.0 * h || x > 1.3 - 2.0 * h {
            continue;
        }
        if z < -0.2 + 2.0 * h || z > -2.0 * h {
            continue;
        }
        worst_u = worst_u.max((st.vx[i] as f64 / 3.0 - 1.0).abs());
        n += 1;
    }
    eprintln!("the box's current: |u - U0| / U0 up to {worst_u:.4} over {n} particles");
    assert!(n > 500 && worst_u < 0.03, "{worst_u} over {n}");
}

/// A block of water without gravity drifting diagonally through a fine box open on every side:
/// its density is rho0 and its pressure zero everywhere, so nothing acts on any particle and the
/// block moves as a whole whatever the particles' spacing, and what the exchange does is seen
/// alone. Past each corner of the box the fine shell has a square (in 3D a cube) whose far
/// boundary lies on two (three) far-side planes; below the box's upstream corner the water enters
/// it through all of them, below the downstream one through the bottom's alone. Bounds, over the
/// second half of the run, after the water has moved twice the fine shell's depth (so every
/// buffer particle there has been made by the far-side nodes):
/// - the square (cube) below the upstream corner, the d inflow faces' particles together, holds
///   on average what its lattice of nodes makes within 1 %, and never less than the least of it.
///   Each face's plane makes a layer of particles on its nodes (at half cells) at one phase
///   phi in [0, 1) of the drift by dp, every face at the same one, so with w the shell's depth
///   in dp a face's particles in the square at phi are those n layers in with n + phi < w and
///   with the other coordinates, n + j + 1/2 + phi, under w (j the node): d sum_n (w - n)^(d-1)
///   over n < w while phi < 1/2, d sum_n (w - 1 - n)^(d-1) over n < w - 1 after. 2D (w = 5):
///   30 then 20, on average 25, the lattice's count; 3D (w = 4): 90 then 42, on average 66,
///   3 % over the lattice's 64: where the faces' layers meet (along the square's diagonal, the
///   cube's diagonal planes) each layer's staircase holds a little more than its share (measured:
///   2D 25.05, least 20; 3D 66.2, least 42; while each corner belonged to one plane alone, until
///   2026-12-18, the 2D squares below the box's bottom corners held 12.5 on average, the 3D cubes
///   10 to 32 below its lower faces: the water that came in through the other faces was never
///   made);
/// - every other corner's square or cube its lattice's count (25, 64) on average within 1 %,
///   never under three quarters of it (a face's layer in transit; measured 3D 63.9 to 64.2, the
///   least 48);
/// - the fine fluid, whose inflow and outflow are equal, within 1 % of its start on average
///   (measured: 2D 720 -> 723 at the end; 3D 8 002 on average, 7 786 to 8 218: the three faces'
///   layers cross in at another phase than the box's own lattice crosses out, so the count swings
///   by a layer of each face; read at the end alone, 2026-12-18, the 3D run seemed to gain 2.7 %);
/// - every fluid particle of both levels moves at the block's velocity to 1e-5 m/s (a buffer's
///   interpolation of a uniform field is exact).
#[test]
fn water_drifting_through_the_fine_box_keeps_the_fine_shells_corners_full() {
    drift_through_the_box(false);
}

/// The same in 3D: a box open on its six sides, its eight corner cubes.
#[test]
fn water_drifting_through_a_3d_fine_box_keeps_the_fine_shells_corners_full() {
    drift_through_the_box(true);
}

fn drift_through_the_box(dim3: bool) {
    // 2D: dp 0.02 m (fine 0.01, its shell 0.05 m deep), the box x [0.4, 0.7], z [0.36, 0.6]; 3D:
    // dp 0.04 m, coefh 1.0 (fine 0.02, its shell 0.08 m deep), the box [0.4, 0.8] on each axis,
    // c0 2.5 m/s: with the pressure zero c0 sets the time step alone, and ten times the drift
    // keeps it a small fraction of a dp (the 3D run takes a quarter of its time at 10 m/s).
    let v = 0.25;
    let text = if dim3 {
        "version = 1\nname = \"drift\"\ndimension = 3\n[resolution]\ndp = 0.04\ncoefh = 1.0\n\
         [fluid]\nc0 = 2.5\ngravity = 0.0\n[domain]\nx = [-0.2, 1.2]\ny = [-0.2, 1.2]\nz = [-0.2, 1.2]\n\
         still_water = false\n[[fluid_block]]\nmin = [-0.1, -0.1, -0.1]\nmax = [0.9, 0.9, 0.9]\n\
         [time]\nend = 0.64\n[walls]\nsides = []\n[refine]\nx = [0.4, 0.8]\ny = [0.4, 0.8]\nz = [0.4, 0.8]\n"
    } else {
        "version = 1\nname = \"drift\"\ndimension = 2\n[resolution]\ndp = 0.02\ncoefh = 1.5\n\
         [fluid]\nc0 = 10.0\ngravity = 0.0\n[domain]\nx = [0.0, 1.2]\nz = [0.0, 1.0]\nstill_water = false\n\
         [[fluid_block]]\nmin = [0.1, 0.1]\nmax = [0.9, 0.8]\n[time]\nend = 0.4\n\
         [walls]\nsides = []\n[refine]\nx = [0.4, 0.7]\nz = [0.36, 0.6]\n"
    };
    let case = case(text);
    let r = case.refine.clone().unwrap();
    let lo = [r.x[0], r.y.map_or(0.0, |y| y[0]), r.z.unwrap()[0]];
    let hi = [r.x[1], r.y.map_or(0.0, |y| y[1]), r.z.unwrap()[1]];
    let mut lv = levels(&case);
    let wf = buffer_depth(&fine_case(&case));
    let dpf = lv.fine.solver.dp;
    let axes: Vec<usize> = if dim3 { vec![0, 1, 2] } else { vec![0, 2] };
    let (w, d) = ((wf / dpf).round() as usize, axes.len() as u32);
    let full = w.pow(d);
    let m = 1 << d;
    // The upstream corner's count while the faces' phase is under a half and after (the doc).
    let layers = |w: usize| d as usize * (0..w).map(|n| (w - n).pow(d - 1)).sum::<usize>();
    let (most, least_made) = (layers(w), layers(w - 1));
    let made = (most + least_made) as f64 / 2.0;
    let end = 2.0 * wf / v;
    for l in [&mut lv.coarse, &mut lv.fine] {
        let st = &mut l.solver.state;
        for i in 0..st.len() {
            st.vx[i] = v as f32;
            st.vy[i] = if dim3 { v as f32 } else { 0.0 };
            st.vz[i] = v as f32;
        }
    }
    let fluid = |s: &Solver| s.state.count(Role::Fluid);
    let n0 = fluid(&lv.fine.solver);
    // Each corner region (below or above the box along every axis, within the shell's depth),
    // numbered by its bits, 1 for above, in the order of `axes`.
    let corners = |s: &Solver| -> Vec<usize> {
        let st = &s.state;
        let mut n = vec![0; m];
        'particles: for i in 0..st.len() {
            if st.role[i] != Role::LevelBuffer {
                continue;
            }
            let p = [st.x[i], st.y[i], st.z[i]];
            let mut k = 0;
            for (b, &a) in axes.iter().enumerate() {
                let below = p[a] < lo[a] && p[a] > lo[a] - wf;
                let above = p[a] > hi[a] && p[a] < hi[a] + wf;
                if !(below || above) {
                    continue 'particles;
                }
                if above {
                    k |= 1 << b;
                }
            }
            n[k] += 1;
        }
        n
    };
    assert_eq!(corners(&lv.fine.solver), vec![full; m]);
    // Each corner's count, its least and its mean over the second half of the run; the fine
    // fluid's mean there.
    let (mut least, mut sum, mut steps) = (vec![usize::MAX; m], vec![0.0; m], 0);
    let (mut fine_sum, mut fine_range) = (0.0, (usize::MAX, 0));
    sph::on_pool(|| {
        while lv.time() < end {
            lv.advance().unwrap_or_else(|b| panic!("{b}"));
            if lv.time() > end / 2.0 {
                for (k, c) in corners(&lv.fine.solver).into_iter().enumerate() {
                    least[k] = least[k].min(c);
                    sum[k] += c as f64;
                }
                let n = fluid(&lv.fine.solver);
                fine_sum += n as f64;
                fine_range = (fine_range.0.min(n), fine_range.1.max(n));
                steps += 1;
            }
        }
    });
    let mean: Vec<f64> = sum.iter().map(|s| s / steps as f64).collect();
    let n1 = fine_sum / steps as f64;
    eprintln!(
        "dim3 {dim3}: corners (bit per axis, 1 above) least {least:?}, mean {mean:?} of {full} \
         (upstream {made} made, {least_made} at least); fine fluid {n0} -> {n1:.1} on average, \
         {fine_range:?}; imbalance {:.3}; coarse {:?}, fine {:?}",
        lv.imbalance, lv.coarse.tally, lv.fine.tally
    );
    for l in [&lv.coarse, &lv.fine] {
        let st = &l.solver.state;
        for i in 0..st.len() {
            if st.role[i] == Role::Fluid {
                let dv = [st.vx[i], st.vy[i], st.vz[i]]
                    .iter()
                    .zip([v, if dim3 { v } else { 0.0 }, v])
                    .map(|(&a, b)| (a as f64 - b).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(
                    dv < 1e-5,
                    "a fluid particle at {dv} m/s off the block's velocity"
                );
            }
        }
    }
    for k in 0..m {
        // Corner 0 lies below the box on every axis: the upstream one.
        let (expected, floor) = if k == 0 {
            (made, least_made)
        } else {
            (full as f64, (3 * full).div_ceil(4))
        };
        assert!(
            (mean[k] / expected - 1.0).abs() < 0.01 && least[k] >= floor,
            "corner {k}: {} particles on average against {expected}, {} at least against {floor}",
            mean[k],
            least[k]
        );
    }
    assert!(
        (n1 / n0 as f64 - 1.0).abs() < 0.01,
        "fine fluid {n0} -> {n1} on average"
    );
}
