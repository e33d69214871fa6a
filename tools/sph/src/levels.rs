//! Two resolution levels in one run (the case's `[refine]`): a fine box inside a coarse domain,
//! each level its own solver (dp, h, mass, neighbour grid, effects), stepped together with one
//! time step, the smaller of the two levels', or with the coarse level's step n times the fine
//! one's (`[refine] time_step_ratio`, multiple time stepping; docs/solver.md, "Two
//! resolutions").
//!
//! The interface and the levels' parts are gencase's (refine.rs): fine fluid inside the box
//! (interface coordinate s < 0), coarse fluid outside (s >= 0), and on each side of the
//! interface a buffer shell of the level whose region it is not: the fine level's buffer
//! outside the box to w_f, the coarse level's inside to w_c, each a support of its level deep.
//! A buffer particle (role `LevelBuffer`) computes nothing in the pair loop; it is the other
//! level's water as its own level sees it:
//!
//! - **state**: at the start of each step its density and velocity are the other level's,
//!   interpolated from that level's fluid and walls (and with `[refine] two_sided` its buffer,
//!   with what this level gave it, `Levels::two_sided`) at its position by the first-order
//!   consistent interpolation of mDBC (donor.rs), and it moves with that velocity (the core
//!   integrates a buffer's position only);
//! - **conversion** (after the step, between steps): a level's fluid particle that crosses the
//!   interface out of its region becomes its buffer, a buffer particle that crosses in becomes
//!   its fluid; a buffer particle past its shell's far side, or where the other level has no
//!   water (its Shepard sum under donor::DRY) unless it is about to cross in, is removed;
//! - **creation**: where the other level's water flows into a shell across its far side, the
//!   shell is renewed there as the inlet's is (effects/open_boundary.rs): a node of the level's
//!   lattice on that plane accumulates the inflow v . d dt (d into the shell) while the other
//!   level is wet there (its sum at least donor::WET), and makes a buffer particle each time it
//!   reaches dp while the water flows in; a particle removed past the far side gives its dp
//!   back to its node, which makes it again when the water returns.
//!
//! So mass moves between the levels by flux: what one level's fluid loses across the
//! interface the other's gains as its buffer, moving with the same velocity, crosses in. Each
//! level's fluid mass balances exactly against its own conversions (`Tally`); the sum of the two
//! follows the flux through the interface only as well as the buffers' particles stand for the
//! other level's water (`Levels::imbalance`: a still 2D tank gains 0.33 % in 3 s, tests/levels.rs;
//! docs/solver.md says what was tried and what is next). The coupling's samplings (imposing, the
//! exchange's dry test and its far-side nodes) run in parallel, a point a task; the donor
//! refills and the conversions are serial passes.

use crate::donor::{DRY, Donor, Sample, WET};
use crate::effects::{Effect, EffectState};
use crate::hooks::Changes;
use crate::roles::Role;
use crate::solver::{BlowUp, Solver};
use crate::state::{Particle, State};
use gencase::refine::Interface;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// How far over its own dt a fine substep after the first may go before the fine level takes
/// one more substep to reach the coarse level's time: the bound moves by less than this from
/// one step to the next (the CFL number of 0.2 is itself the margin). Held strictly (0), the
/// still tank of tests/levels.rs took 2.3 fine substeps per coarse step instead of 2, a third
/// step whenever the fine dt had dropped a fraction of a percent since the first substep.
const SUBSTEP_SLACK: f64 = 0.02;
/// The least points one thread of the coupling's parallel samplings takes.
const SAMPLE_CHUNK: usize = 64;
/// The flux correction (`Side::correction`), side by side of the interface: the far-side nodes'
/// inflow scaled by 1 + c with c = -(I / T + J / (4 T^2)) / F, I the side's imbalance, J its
/// integral over time, F the inflow its far-side nodes met in the last step and T this time
/// [s]: an imbalance is made up over about T, and the integral takes the standing share away
/// (the proportional term alone left the 2D flume's water 20 kg/m short under waves, where the
/// exchange's own deficit is 3 % of its inflow); 4 T^2 damps the pair critically. It is
/// applied a shell's crossing time (w / u, about 0.05 s at 3.5 m/s) before it shows in the
/// imbalance: a T several crossings long keeps that loop from overshooting.
const CORRECTION_TIME: f64 = 0.2;
/// The bound of c: the inflow made at most this fraction more or less (a still level's noise,
/// whose inflow is near zero, cannot drive it further).
const CORRECTION_MAX: f64 = 0.1;

/// One level: its solver, its effects and the donor that shows its fluid to the other level.
pub struct Level {
    pub solver: Solver,
    pub effects: Vec<Box<dyn Effect>>,
    donor: Donor,
    /// The buffer's depth w [m]; the level's fluid region is s < 0 (fine) or s >= 0 (coarse).
    pub depth: f64,
    fine: bool,
    emitters: Vec<Emitter>,
    pub tally: Tally,
    /// A fluid particle's mass (the level's lattice), for the particles it creates.
    mass: f32,
    /// Scratch of the coupling's parallel passes: the buffer particles' indices and what the
    /// other level's donor gave at each (kept between steps: no allocation once grown).
    buffers: Vec<u32>,
    samples: Vec<Sample>,
    wet: Vec<f64>,
}

/// A level's conversions and creations since the start, with the fluid mass they moved.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Tally {
    /// Buffer particles that became fluid, and their mass.
    pub became_fluid: u64,
    pub mass_in: f64,
    /// Fluid particles that became buffer, and their mass.
    pub became_buffer: u64,
    pub mass_out: f64,
    /// Buffer particles created at the shell's far side, and removed.
    pub created: u64,
    pub removed: u64,
}

/// A plane of lattice nodes at a shell's far side, each accumulating the other level's inflow.
struct Emitter {
    /// The axis normal to the plane and the plane's coordinate on it.
    axis: usize,
    at: f64,
    /// Into the shell along the axis: +1 or -1.
    into: f64,
    nodes: Vec<[f64; 3]>,
    /// The nodes' lattice: along each axis the first node's coordinate and the count (1 along
    /// `axis`), x slowest and z fastest in `nodes`.
    first: [f64; 3],
    count: [usize; 3],
    /// Inflow [m] since each node's last particle, in [-dp, dp) (more where particles removed
    /// past the far side gave theirs back, `Emitter::give_back`).
    acc: Vec<f64>,
}

impl Emitter {
    /// A buffer particle at `p` was removed past the shell's far side: its node (the nearest
    /// on the plane) gets its dp back, so it makes the particle again once the other level's
    /// water flows in there. The nodes count the net inflow where they stand, a particle goes
    /// when it crosses: under a wave's orbits a row beside the far side went out and came back
    /// each period, was removed on the way out and never made again. In case 3's 2D flume that
    /// was the top row of the coarse buffer's strip along the box's bottom, half a coarse dp
    /// under its far side where the orbits move 0.6 dp up and down: it reached the downstream
    /// side with a quarter of its water, the side's whole loss (70 kg/m a second, 2026-12-18).
    /// In a steady outflow the node's sum sits at its floor, -dp, and a dp given back does not
    /// lift it to a particle; it keeps at most one particle owed (the sum at most 2 dp), so a
    /// long outflow whose removals outrun the nodes' count cannot pile up particles that a
    /// later inflow would make at once in one place.
    fn give_back(&mut self, p: [f64; 3], dp: f64) {
        if self.acc.is_empty() {
            return;
        }
        let mut idx = [0usize; 3];
        for m in 0..3 {
            if self.count[m] > 1 {
                let j = ((p[m] - self.first[m]) / dp).round().max(0.0) as usize;
                idx[m] = j.min(self.count[m] - 1);
            }
        }
        let n = (idx[0] * self.count[1] + idx[1]) * self.count[2] + idx[2];
        self.acc[n] = (self.acc[n] + dp).min(2.0 * dp);
    }
}

impl Level {
    fn region(&self, s: f64) -> bool {
        if self.fine { s < 0.0 } else { s >= 0.0 }
    }

    /// Beyond the shell's far side.
    fn past_shell(&self, s: f64) -> bool {
        if self.fine {
            s >= self.depth
        } else {
            s <= -self.depth
        }
    }
}

/// What `Levels::save` keeps beside its rows: the imbalance, two tallies of six and the next
/// record's time, then SIDE_SCALARS for each interface side, then the coarse level's step.
const SAVED_SCALARS: usize = 14;
const SIDE_SCALARS: usize = 4;

/// One interface side's account, for the flux correction: what the conversions of both levels
/// there added to the water, its integral, the inflow its far-side nodes (both levels') met in
/// the last exchange and the correction c they scale it by. A conversion belongs to the side
/// its particle is farthest beyond (the one that sets s), so the shell's square past a corner
/// is split between the sides that meet there along its diagonal.
///
/// Side by side since 2026-12-18: one c for the whole interface made the fine level's inflow
/// at the upstream side up to 8 % larger for what the coarse buffer missed at the downstream
/// one (the 2D flume's box filled by 144 kg/m). A level's own particles crossing back and
/// forth at a side cancel in its sum.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Side {
    pub imbalance: f64,
    integral: f64,
    inflow: f64,
    pub correction: f64,
}

impl Side {
    /// c for the next exchange, from the imbalance, its integral and the last inflow; the
    /// integral grows by the imbalance over `dt` unless c is held at its bound (which would
    /// wind it up).
    fn next_correction(&mut self, dt: f64) -> f64 {
        if self.inflow <= 0.0 {
            return 0.0;
        }
        let t = CORRECTION_TIME;
        let c = |j: f64| -(self.imbalance / t + j / (4.0 * t * t)) / self.inflow;
        let j = self.integral + self.imbalance * dt;
        if c(j).abs() <= CORRECTION_MAX {
            self.integral = j;
        }
        c(self.integral).clamp(-CORRECTION_MAX, CORRECTION_MAX)
    }
}

/// The interface's open sides in the emitters' order (axis, then low before high), named
/// `x_lo`, `z_hi`, ... in levels.csv and run.csv.
fn open_sides(iface: &Interface) -> Vec<(usize, usize)> {
    (0..3)
        .flat_map(|k| (0..2).map(move |side| (k, side)))
        .filter(|&(k, side)| iface.open[k][side])
        .collect()
}

/// A side's name in levels.csv and run.csv: `x_lo`, `z_hi`, ...
fn side_name((k, side): (usize, usize)) -> String {
    format!("{}_{}", ["x", "y", "z"][k], ["lo", "hi"][side])
}

/// The index among `open_sides` of a side that Interface::side gave.
fn side_index(sides: &[(usize, usize)], side: (usize, usize)) -> usize {
    sides
        .iter()
        .position(|&a| a == side)
        .expect("Interface::side gives an open side")
}

/// The two levels and their interface.
pub struct Levels {
    pub coarse: Level,
    pub fine: Level,
    pub interface: Interface,
    /// The total fluid mass the conversions of both levels added [kg, or kg/m in 2D]: zero where
    /// the flux each level's buffer carries in matches what the other's fluid lets out.
    pub imbalance: f64,
    /// Each open side's account and flux correction (in `open_sides` order); c stays 0 unless
    /// `correct_flux` (the case's `[refine] flux_correction`).
    pub sides: Vec<Side>,
    side_axes: Vec<(usize, usize)>,
    correct_flux: bool,
    /// Fine steps per coarse step (multiple time stepping; 1: one dt for both).
    substeps: u32,
    /// Wall time of the coupling's passes (donor refills, imposing, exchange).
    pub coupling_time: Duration,
    /// levels.csv: time, each level's fluid mass, the imbalance, each side's and its correction,
    /// every `interval` of simulated time (the case's gauge interval).
    history: Vec<Vec<f64>>,
    header: Vec<String>,
    interval: f64,
    next_record: f64,
}

impl Levels {
    /// The levels from their solvers (built from gencase's refine::split particles) and effects.
    /// `depths` are the buffers' [coarse, fine] (gencase's refine::buffer_depth).
    pub fn new(
        interface: Interface,
        coarse: (Solver, Vec<Box<dyn Effect>>),
        fine: (Solver, Vec<Box<dyn Effect>>),
        depths: [f64; 2],
    ) -> Levels {
        let make = |(solver, effects): (Solver, Vec<Box<dyn Effect>>), depth: f64, fine: bool| {
            let rho0 = solver.rho0 as f64;
            let (mut lo, mut hi) = (solver.grid.lo, solver.grid.hi);
            if !fine {
                // The coarse donor serves the fine level's buffer and far-side nodes, all within
                // w_f outside the box: it copies the coarse water within a support of that band,
                // not the whole domain's.
                let reach = depths[1] + solver.kernel.support();
                let b = interface.bounds;
                for k in 0..3 {
                    if interface.open[k][0] {
                        lo[k] = lo[k].max(b[k][0] - reach);
                    }
                    if interface.open[k][1] {
                        hi[k] = hi[k].min(b[k][1] + reach);
                    }
                }
            }
            let donor = Donor::new(solver.dim3, solver.kernel, rho0, lo, hi)
                .with_y_boundary(solver.y_boundary);
            let mass = lattice_mass(&solver.state)
                .unwrap_or((rho0 * solver.dp.powi(if solver.dim3 { 3 } else { 2 })) as f32);
            Level {
                emitters: emitters(&interface, solver.dp, solver.dim3, depth, fine),
                solver,
                effects,
                donor,
                depth,
                fine,
                tally: Tally::default(),
                mass,
                buffers: Vec::new(),
                samples: Vec::new(),
                wet: Vec::new(),
            }
        };
        let side_axes = open_sides(&interface);
        let coarse = make(coarse, depths[0], false);
        let fine = make(fine, depths[1], true);
        for l in [&coarse, &fine] {
            // Each side's emitter plane is its level's emitter of the same index.
            debug_assert!(
                l.emitters
                    .iter()
                    .map(|e| e.axis)
                    .eq(side_axes.iter().map(|a| a.0))
            );
        }
        let names: Vec<String> = side_axes.iter().map(|&a| side_name(a)).collect();
        let mut header: Vec<String> = [
            "t_s",
            "coarse_fluid_mass",
            "fine_fluid_mass",
            "conversion_imbalance",
        ]
        .map(String::from)
        .to_vec();
        header.extend(names.iter().map(|n| format!("imbalance_{n}")));
        header.extend(names.iter().map(|n| format!("flux_correction_{n}")));
        Levels {
            coarse,
            fine,
            interface,
            imbalance: 0.0,
            sides: vec![Side::default(); side_axes.len()],
            side_axes,
            correct_flux: false,
            substeps: 1,
            coupling_time: Duration::ZERO,
            history: Vec::new(),
            header,
            interval: 0.0,
            next_record: 0.0,
        }
    }

    /// The case's `[refine]` options: the flux correction, the buffers' two sides and the time
    /// step ratio (what `sph` and the tests apply alike).
    pub fn configure(&mut self, refine: &flume_schema::case::Refine) {
        self.correct_flux(refine.flux_correction);
        self.two_sided(refine.two_sided);
        self.time_step_ratio(refine.time_step_ratio);
        self.pressure_difference(refine.pressure_difference);
    }

    /// The share f of the difference form in the pressure term of the fine level's fluid beside
    /// the interface (the case's `[refine] pressure_difference`; 0, the default, leaves the
    /// symmetric form everywhere): the strip of the fine fluid within the fine buffer's depth of
    /// the interface takes f in full, the next buffer depth fades it to 0 (solver.rs, `Strip`).
    ///
    /// Why: a buffer particle moves with the other level's velocity and feels no force, so the
    /// buffer's lattice is not the even one a fluid's pressure keeps, and the fluid beside it
    /// sees sum_b V_b grad W_ab off zero (under a wave's orbits in the 2D tank, -0.06 1/m along
    /// the fine buffer below the box against 0.009 in the box). The symmetric term multiplies
    /// that by 2 p_a / rho_a, the hydrostatic pressure's 10 m^2/s^2 at the box's bottom: a force
    /// of 0.6 m/s^2 that the fluid meets by a change of its density, a head of some 20 Pa
    /// along the interface, and the wave in the box grew by 12 % over the uniform fine run's.
    /// The difference form p_b - p_a takes no force from a uniform pressure whatever the
    /// arrangement; in full it also loses the symmetric term's hold on the fluid's own lattice,
    /// and the fluid beside the box's downstream side fell apart at 4.2 s. At f = 0.5 on the
    /// fine level the tank's wave in the box is the uniform fine run's within -0.9 to +4.4 %
    /// (+12 % before); the same strip on the coarse level too cost the wave past the box 3 %
    /// (docs/solver.md, "The buffers' irregular lattice under the hydrostatic pressure").
    pub fn pressure_difference(&mut self, share: f64) {
        let (l, interface) = (&mut self.fine, self.interface);
        let s = &mut l.solver;
        s.strip = (share > 0.0).then(|| {
            let g = s.scheme.gravity.iter().map(|g| g * g).sum::<f32>().sqrt();
            crate::solver::Strip {
                interface,
                depth: l.depth,
                share: share as f32,
                keep: s.rho0 * g * 2.0 * s.kernel.h as f32,
            }
        });
    }

    /// Turns the flux correction on or off (off by default).
    pub fn correct_flux(&mut self, on: bool) {
        self.correct_flux = on;
    }

    /// Each level's buffer interpolated from both sides of the interface (the case's `[refine]
    /// two_sided`; off by default): each donor holds its level's buffer too, with what the other
    /// level gave it at the step's start. Beside the interface a level's fluid ends, so without
    /// it the buffer there is an extrapolation from a support the interface cuts; the fine
    /// buffer (w_f, a fine support, half a coarse one) lies wholly within a coarse support of
    /// the interface. Under a wave's orbits without a current, which carry the water back and
    /// forth across the box's sides every period, it does better than one-sided and is still
    /// wrong: in the closed 2D tank with a beach that absorbs (a progressive wave) the wave in the
    /// box came out up to 68 % under the one-level run's one-sided and 8 to 29 % over two-sided
    /// (2 to 13 % over since the fine shell's corners are fed through both their faces, `emitters`),
    /// and a floating box in it heaved 5.7 % under the uniform fine run's two-sided (4.3 % with
    /// the corners fed; with the tank's first, reflective beach: 10.3 % under one-sided, 2.9 %
    /// two-sided; docs/validation.md, "Two resolutions", "A beach that absorbs" and "The fine
    /// shell's corners"). With a current it does harm, hence the default:
    /// a dam break's front past the interface 2.0 to 2.8 % behind the uniform coarse run's (0.1
    /// to 0.7 % ahead one-sided) with 0.6 % of its water lost through the interface by 0.3 s,
    /// and the 2D wave-current flume's wave past the box 7.2 % over the uniform fine run's (0.5 %
    /// under one-sided).
    pub fn two_sided(&mut self, on: bool) {
        self.coarse.donor.set_buffer(on);
        self.fine.donor.set_buffer(on);
    }

    /// Multiple time stepping: the coarse level takes one step while the fine one takes `n`
    /// (the case's `[refine] time_step_ratio`; 1, the default, steps both with one dt).
    pub fn time_step_ratio(&mut self, n: u32) {
        self.substeps = n.max(1);
    }

    /// Records levels.csv every `interval` s of simulated time (0: every step).
    pub fn record_every(&mut self, interval: f64) {
        self.interval = interval;
    }

    /// levels.csv's table.
    pub fn table(&self) -> crate::effects::Table<'_> {
        crate::effects::Table {
            file: "levels.csv".into(),
            header: &self.header,
            rows: &self.history,
        }
    }

    fn record(&mut self) {
        let t = self.time();
        if t + 1e-12 < self.next_record {
            return;
        }
        let m = self.fluid_mass();
        let mut row = vec![t, m[0], m[1], self.imbalance];
        row.extend(self.sides.iter().map(|s| s.imbalance));
        row.extend(self.sides.iter().map(|s| s.correction));
        self.history.push(row);
        self.next_record = if self.interval > 0.0 {
            crate::output::next_multiple(t, self.interval)
        } else {
            t
        };
    }

    /// The interface's open sides, as levels.csv names them (`x_lo`, ...), in `sides` order.
    pub fn side_names(&self) -> Vec<String> {
        self.side_axes.iter().map(|&a| side_name(a)).collect()
    }

    /// The coupling's state for a checkpoint: the imbalance, each level's tally, the next
    /// record's time and each side's account; the rows each level's emitters' accumulators,
    /// then levels.csv's (the solvers and effects are saved by their own).
    pub fn save(&self) -> EffectState {
        let mut scalars = vec![self.imbalance];
        let mut rows = Vec::new();
        for l in [&self.coarse, &self.fine] {
            let t = &l.tally;
            scalars.extend([
                t.became_fluid as f64,
                t.mass_in,
                t.became_buffer as f64,
                t.mass_out,
                t.created as f64,
                t.removed as f64,
            ]);
            rows.extend(l.emitters.iter().map(|e| e.acc.clone()));
        }
        scalars.push(self.next_record);
        for s in &self.sides {
            scalars.extend([s.imbalance, s.integral, s.inflow, s.correction]);
        }
        // The coarse level's own step count (it steps less often than the fine one's with
        // multiple time stepping; its reorders follow it).
        scalars.push(self.coarse.solver.step as f64);
        rows.extend(self.history.iter().cloned());
        EffectState { rows, scalars }
    }

    /// Restores what `save` wrote (the same interface and lattices: the checkpoint's
    /// fingerprint has checked the case and the particles).
    pub fn restore(&mut self, state: &EffectState) -> Result<(), String> {
        let (s, rows) = (&state.scalars, &state.rows);
        let emitters = self.coarse.emitters.len() + self.fine.emitters.len();
        // Checkpoints from before 2026-12-18 (13, 16 or 17 numbers) are refused: their
        // emitter planes lacked their last row and column.
        // Then the coarse level's step count, since 2026-12-18 (before it, the fine one's).
        let scalars = SAVED_SCALARS + SIDE_SCALARS * self.sides.len();
        if !(scalars..=scalars + 1).contains(&s.len()) || rows.len() < emitters {
            return Err(format!(
                "its coupling holds {} numbers and {} rows, the levels {scalars} and at least {emitters} emitter planes (a checkpoint from before 2026-12-18: start the run again)",
                s.len(),
                rows.len(),
            ));
        }
        self.imbalance = s[0];
        let mut planes = rows.iter();
        for (k, l) in [&mut self.coarse, &mut self.fine].into_iter().enumerate() {
            let t = &s[1 + 6 * k..7 + 6 * k];
            l.tally = Tally {
                became_fluid: t[0] as u64,
                mass_in: t[1],
                became_buffer: t[2] as u64,
                mass_out: t[3],
                created: t[4] as u64,
                removed: t[5] as u64,
            };
            for e in &mut l.emitters {
                let acc = planes.next().expect("counted");
                if acc.len() != e.acc.len() {
                    return Err(format!(
                        "an emitter plane of {} nodes for the level's {} (a checkpoint from before 2026-12-18, whose planes lacked their last row and column: start the run again)",
                        acc.len(),
                        e.acc.len()
                    ));
                }
                e.acc.clone_from(acc);
            }
        }
        self.next_record = s[SAVED_SCALARS - 1];
        for (side, v) in self
            .sides
            .iter_mut()
            .zip(s[SAVED_SCALARS..].chunks(SIDE_SCALARS))
        {
            *side = Side {
                imbalance: v[0],
                integral: v[1],
                inflow: v[2],
                correction: v[3],
            };
        }
        if let Some(&step) = s.get(scalars) {
            self.coarse.solver.step = step as u64;
        }
        self.history = planes.cloned().collect();
        Ok(())
    }

    /// The fine level's step count, the run's (with multiple time stepping the coarse level
    /// counts its own, fewer).
    pub fn step(&self) -> u64 {
        self.fine.solver.step
    }

    pub fn time(&self) -> f64 {
        self.fine.solver.time
    }

    /// One step of both levels, then the conversions and creations. The buffers take the other
    /// level's values once a step, at its start: the evaluation at t + dt/2 sees them dt/2 old.
    /// Imposing again there (as until 2026-12-17) cost a third of a 3D near field's step and
    /// changed the still tank's pressure jump by under 0.01 % of rho g depth, its fastest
    /// particle by 1 %, and the dam break's front past the interface by 0.2 to 0.5 %
    /// (tests/levels.rs).
    ///
    /// With one time step (`time_step_ratio` 1) both levels step with the smaller of their dt,
    /// each finishing its step in turn. With n substeps the coarse level takes its whole step
    /// first, dt = min(dt_coarse, n dt_fine), from the fine water at t; then the fine level
    /// steps to the same t + dt in n substeps (more where its own dt falls under dt / n on the
    /// way, by more than SUBSTEP_SLACK), its buffer taking at each substep's start the coarse
    /// water interpolated linearly in time between the coarse step's start and end (`impose`).
    /// The exchange then runs once, both levels at t + dt, with the coarse
    /// step's dt. Returns dt (the coarse step's).
    pub fn advance(&mut self) -> Result<f64, BlowUp> {
        // The last step's exchange changed both states after its refill: fill the donors anew.
        let t = Instant::now();
        self.refill();
        self.impose();
        self.coupling_time += t.elapsed();
        let dt_c = self.coarse.solver.begin_step(&self.coarse.effects)?;
        let dt_f = self.fine.solver.begin_step(&self.fine.effects)?;
        let dt = if self.substeps <= 1 {
            // The levels read each other only at the step's start (the donors), so each takes
            // its whole step in turn.
            let dt = dt_c.min(dt_f);
            finish_step(&mut self.coarse, dt)?;
            finish_step(&mut self.fine, dt)?;
            dt
        } else {
            let n = self.substeps as f64;
            let dt = dt_c.min(n * dt_f);
            finish_step(&mut self.coarse, dt)?;
            let t = Instant::now();
            self.coarse.donor.refill(&self.coarse.solver.state);
            self.coupling_time += t.elapsed();
            let (t0, t1) = (self.fine.solver.time, self.coarse.solver.time);
            finish_step(&mut self.fine, dt / n)?;
            let mut held = 0.0;
            while t1 - self.fine.solver.time > 1e-9 * dt {
                let t = Instant::now();
                // The buffer holds the coarse water at t0 + dt w_held (w_held 0 at the first
                // substep); it moves to t0 + dt w by the share of the way left to t1.
                let w = (self.fine.solver.time - t0) / dt;
                impose(
                    &mut self.fine,
                    &self.coarse.donor,
                    (w - held) / (1.0 - held),
                );
                held = w;
                self.coupling_time += t.elapsed();
                let own = self.fine.solver.begin_step(&self.fine.effects)?;
                let left = t1 - self.fine.solver.time;
                let sub = left / (left / (own * (1.0 + SUBSTEP_SLACK))).ceil().max(1.0);
                finish_step(&mut self.fine, sub)?;
            }
            // The substeps' sum may miss t1 by rounding: the levels share one clock.
            self.fine.solver.time = t1;
            dt
        };
        let t = Instant::now();
        if self.substeps <= 1 {
            self.refill();
        } else {
            // The coarse donor holds the coarse level at t + dt already.
            self.fine.donor.refill(&self.fine.solver.state);
        }
        let iface = self.interface;
        for side in &mut self.sides {
            side.correction = if self.correct_flux {
                side.next_correction(dt)
            } else {
                0.0
            };
            side.inflow = 0.0;
        }
        let mut flow = Flow {
            imbalance: self.imbalance,
            sides: &mut self.sides,
            axes: &self.side_axes,
        };
        exchange(&mut self.coarse, &self.fine.donor, &iface, dt, &mut flow);
        exchange(&mut self.fine, &self.coarse.donor, &iface, dt, &mut flow);
        self.imbalance = flow.imbalance;
        self.record();
        self.coupling_time += t.elapsed();
        Ok(dt)
    }

    fn refill(&mut self) {
        self.coarse.donor.refill(&self.coarse.solver.state);
        self.fine.donor.refill(&self.fine.solver.state);
    }

    /// Each level's buffer takes the other level's density and velocity.
    fn impose(&mut self) {
        impose(&mut self.coarse, &self.fine.donor, 1.0);
        impose(&mut self.fine, &self.coarse.donor, 1.0);
    }

    /// The fluid mass of both levels [kg, or kg/m in 2D], summed in f64 in index order.
    pub fn fluid_mass(&self) -> [f64; 2] {
        [
            self.coarse.solver.state.fluid_mass(),
            self.fine.solver.state.fluid_mass(),
        ]
    }
}

/// The rest of a level's step after `begin_step`: predictor, evaluation at t + dt/2, corrector.
fn finish_step(level: &mut Level, dt: f64) -> Result<(), BlowUp> {
    level.solver.predict(&mut level.effects, dt);
    level.solver.evaluate_predicted();
    level.solver.correct(&mut level.effects, dt)
}

/// A fluid particle's mass (the first one's), None without fluid.
fn lattice_mass(s: &State) -> Option<f32> {
    (0..s.len())
        .find(|&i| s.role[i] == Role::Fluid)
        .map(|i| s.mass[i])
}

/// A level's buffer particles, listed in `level.buffers` in index order.
fn list_buffers(level: &mut Level) {
    let s = &level.solver.state;
    level.buffers.clear();
    level.buffers.extend(
        (0..s.len())
            .filter(|&i| s.role[i] == Role::LevelBuffer)
            .map(|i| i as u32),
    );
}

/// `out[k] = value(point(k))` for k < n, in parallel (each point alone: the same bits whatever
/// the threads); `out` keeps its capacity between steps.
fn sample_each<T: Clone + Default + Send>(
    out: &mut Vec<T>,
    n: usize,
    point: impl Fn(usize) -> [f64; 3] + Sync,
    value: impl Fn([f64; 3]) -> T + Sync,
) {
    out.resize(n, T::default());
    out.par_iter_mut()
        .enumerate()
        .with_min_len(SAMPLE_CHUNK)
        .for_each(|(k, o)| *o = value(point(k)));
}

/// Where buffer particle k of `buffers` is in `state`.
fn buffer_point(state: &State, buffers: &[u32]) -> impl Fn(usize) -> [f64; 3] + Sync {
    move |k| {
        let i = buffers[k] as usize;
        [state.x[i], state.y[i], state.z[i]]
    }
}

/// Each buffer particle of `level` takes w of the other level's density and velocity at its
/// place (`donor`) and keeps 1 - w of its own; a point where the other level has no water keeps
/// its own. At a step's start w = 1 (exactly the donor's values). At the fine level's later
/// substeps with multiple time stepping the particle's own values are the coarse water at an
/// earlier time of the coarse step and `donor` the coarse water at its end, so w moves the
/// buffer linearly in time: one interpolation a particle, as at the start (sampling the start's
/// donor again at the particle's new place, a tenth of h away, gave the 2D flume's wave the
/// same to 1.2 % for 1.5 times the interpolations).
fn impose(level: &mut Level, donor: &Donor, w: f64) {
    list_buffers(level);
    let point = buffer_point(&level.solver.state, &level.buffers);
    sample_each(&mut level.samples, level.buffers.len(), point, |p| {
        donor.at(p)
    });
    let state = &mut level.solver.state;
    let mix = |own: f64, other: f64| (1.0 - w) * own + w * other;
    for (&i, smp) in level.buffers.iter().zip(&level.samples) {
        if smp.shepard <= 0.0 {
            continue;
        }
        let i = i as usize;
        state.rho[i] = mix(state.rho[i], smp.rho);
        state.vx[i] = mix(state.vx[i] as f64, smp.v[0]) as f32;
        state.vy[i] = mix(state.vy[i] as f64, smp.v[1]) as f32;
        state.vz[i] = mix(state.vz[i] as f64, smp.v[2]) as f32;
    }
}

/// What the exchange of both levels in a step carries: the imbalance the conversions add to,
/// and each side's account (its imbalance, the correction c its far-side nodes' inflow is
/// scaled by, 1 + c, and the inflow they met).
struct Flow<'a> {
    imbalance: f64,
    sides: &'a mut [Side],
    axes: &'a [(usize, usize)],
}

/// A level's conversions, removals and creations after a step (`other` shows the other level).
/// Each conversion changes the total fluid mass by its particle's mass (in: +m, out: -m), summed
/// into `flow.imbalance` and told to the level's effects (`Effect::fluid_converted`).
///
/// Holding a conversion back while `imbalance` is over half a coarse particle (which would keep
/// the total exact to that at any time) was tried and not kept: a fluid particle held past the
/// interface overlaps the buffer that already stands for that water, a buffer particle held
/// inside leaves a hole in the fluid: in a still 2D tank (tests/levels.rs) the fastest particle
/// over [1, 3] s then reached 0.095 m/s against 0.031 without the hold, and the pressure beside
/// the interface differed by 0.26 % of rho g depth against 0.06 % (0.8 m/s and 1 % while the
/// donor still left the walls out).
fn exchange(level: &mut Level, other: &Donor, iface: &Interface, dt: f64, flow: &mut Flow<'_>) {
    let mut changes = Changes::default();
    // The other level's Shepard sum at each buffer particle, in parallel: whether it is dry.
    list_buffers(level);
    let point = buffer_point(&level.solver.state, &level.buffers);
    sample_each(&mut level.wet, level.buffers.len(), point, |p| {
        other.shepard(p)
    });
    let mut wet = level.buffers.iter().zip(&level.wet).peekable();
    let mut dry = |i: usize| shepard_at(&mut wet, i) < DRY;
    let mut converted = 0.0;
    let (axes, dp, fine) = (flow.axes, level.solver.dp, level.fine);
    let s = &level.solver.state;
    let crossing =
        |i: usize, si, side| crossing_in(fine, dp, si, side, [s.vx[i], s.vy[i], s.vz[i]]);
    for i in 0..s.len() {
        let role = s.role[i];
        if role != Role::Fluid && role != Role::LevelBuffer {
            continue;
        }
        let p = [s.x[i], s.y[i], s.z[i]];
        let (si, side) = iface.side(p);
        let inside = level.region(si);
        let m = s.mass[i] as f64;
        let past = level.past_shell(si);
        match role {
            Role::Fluid if !inside => {
                changes.set_role(i, Role::LevelBuffer);
                level.tally.became_buffer += 1;
                level.tally.mass_out += m;
                converted -= m;
                flow.sides[side_index(axes, side)].imbalance -= m;
            }
            Role::LevelBuffer if inside => {
                changes.set_role(i, Role::Fluid);
                level.tally.became_fluid += 1;
                level.tally.mass_in += m;
                converted += m;
                flow.sides[side_index(axes, side)].imbalance += m;
            }
            Role::LevelBuffer if past || (!crossing(i, si, side) && dry(i)) => {
                changes.remove(i);
                level.tally.removed += 1;
                if past {
                    level.emitters[side_index(axes, side)].give_back(p, dp);
                }
            }
            _ => {}
        }
    }
    flow.imbalance += converted;
    if converted != 0.0 {
        for fx in &mut level.effects {
            fx.fluid_converted(converted);
        }
    }
    for (e, side) in level.emitters.iter_mut().zip(flow.sides.iter_mut()) {
        let nodes = &e.nodes;
        sample_each(
            &mut level.samples,
            nodes.len(),
            |k| nodes[k],
            |p| other.at(p),
        );
        for (n, node) in e.nodes.iter().enumerate() {
            let smp = level.samples[n];
            if smp.shepard < WET {
                e.acc[n] = 0.5 * dp;
                continue;
            }
            // Not clamped at 0, which would rectify a still level's noise into inflow; floored a
            // dp back so a long outflow does not delay the next inflow. An inflow is scaled by
            // the side's correction (Side::correction), which makes up what its conversions lost.
            let mut u = smp.v[e.axis] * e.into;
            if u > 0.0 {
                side.inflow += u / dp * level.mass as f64;
                u *= 1.0 + side.correction;
            }
            // Particles only while the water flows in: a dp given back by a removal waits for it.
            e.acc[n] = (e.acc[n] + u * dt).max(-dp);
            while u > 0.0 && e.acc[n] >= dp {
                e.acc[n] -= dp;
                let mut r = *node;
                r[e.axis] = e.at + e.into * e.acc[n];
                let v = smp.v.map(|c| c as f32);
                changes.add(Particle::fluid(
                    Role::LevelBuffer,
                    r,
                    v,
                    smp.rho,
                    level.mass,
                ));
                level.tally.created += 1;
            }
        }
    }
    level.solver.apply_changes(&mut changes);
}

/// Whether a buffer particle of the fine or coarse level (`fine`, spacing `dp`) at interface
/// coordinate `s`, set by `side`, moving at `v`, is about to become its level's fluid: within a
/// dp of the interface and moving across it into the level's region. Such a
/// particle is not removed as dry. Beside the interface the other level's water ends (beyond
/// it is this level's fluid), so the other level's Shepard sum there is cut by the interface as
/// well as by the surface: the fine buffer's top row in the 3D near field went under DRY within
/// its last 25 mm before it crossed and half of it was removed, 3 % of the box's inflow, and in
/// a current through a 2D box (tests/levels.rs) the upstream side lost 1 % of its water so. A
/// buffer particle leaving the interface (the level's own water that has just crossed out, at a
/// dam break's front) is still removed where the other level is dry: kept, it stood in the
/// front's way with the velocity of no water, and the front reached the coarse level 2-5 % late
/// (the other tries, docs/solver.md).
fn crossing_in(fine: bool, dp: f64, s: f64, (k, side): (usize, usize), v: [f32; 3]) -> bool {
    if s.abs() >= dp {
        return false;
    }
    // ds/dt: the velocity along the side's outward normal.
    let ds = if side == 0 { -v[k] } else { v[k] } as f64;
    if fine { ds < 0.0 } else { ds > 0.0 }
}

/// The other level's Shepard sum at buffer particle `i`, from the list of (index, sum) in index
/// order that the exchange walks with its particles.
fn shepard_at<'a>(
    wet: &mut std::iter::Peekable<impl Iterator<Item = (&'a u32, &'a f64)>>,
    i: usize,
) -> f64 {
    while let Some(&(&j, &w)) = wet.peek() {
        if j as usize == i {
            return w;
        }
        if j as usize > i {
            break;
        }
        wet.next();
    }
    unreachable!("every buffer particle has its sum")
}

/// The emitter planes of a level: one per interface side, at its shell's far side, its nodes
/// on the level's lattice across the whole face of the shell's far boundary there. The fine
/// shell lies outside the box, so its far boundary is the box grown by w_f at every open side
/// and each plane spans its face of that grown box: past a corner of the box the shell's
/// square (an edge's strip or a vertex's cube in 3D) has a face on each of the planes that meet
/// there, and each makes the water that flows in through its own face. Until 2026-12-18 a
/// corner strip belonged to the plane of the lower axis alone, so the water that came into the
/// fine shell's corner across the other face was never made: under a progressive wave's orbits
/// the fine buffer's square below each bottom corner of the 2D tank's box emptied, the fine
/// fluid at the corner, beside the hole, was pushed at up to 17 m/s^2 (its particles' sum V
/// grad W 300 times the interior's), and a vortex grew on each vertical side of the box from
/// its corner, the fine water rising at 0.1 to 0.2 m/s beside the coarse water sinking
/// (docs/validation.md, "The fine shell's corners"). The coarse shell lies inside, its far
/// boundary the box shrunk by w_c, whose faces are the planes shrunk at every open side.
fn emitters(iface: &Interface, dp: f64, dim3: bool, depth: f64, fine: bool) -> Vec<Emitter> {
    let b = iface.bounds;
    let mut out = Vec::new();
    for k in 0..3 {
        for side in 0..2 {
            if !iface.open[k][side] {
                continue;
            }
            // Outward normal of the side along k: -1 at the low side, +1 at the high one. The
            // fine shell lies outside (its far side at w_f beyond the side, inflow inward), the
            // coarse shell inside (its far side w_c inside, inflow outward).
            let out_sign = if side == 0 { -1.0 } else { 1.0 };
            let (at, into) = if fine {
                (b[k][side] + out_sign * depth, -out_sign)
            } else {
                (b[k][side] - out_sign * depth, out_sign)
            };
            // The node ranges along the other axes.
            let mut ranges: [Vec<f64>; 3] = [vec![0.0], vec![0.0], vec![0.0]];
            for (m, range) in ranges.iter_mut().enumerate() {
                if m == k || (m == 1 && !dim3) {
                    continue;
                }
                // The fine shell's far boundary is the box grown by its depth at every open side,
                // the coarse shell's the box shrunk by it.
                let grow = |side: usize| {
                    let d = if iface.open[m][side] { depth } else { 0.0 };
                    if fine { d } else { -d }
                };
                let (lo, hi) = (b[m][0] - grow(0), b[m][1] + grow(1));
                // A node a cell of dp (the sides lie on the lattice's faces): until 2026-12-18 the
                // rounding here was down, so every plane lost its last row and column, in the 3D
                // near field the column beside the mirror plane, 1/28 of the fine level's inflow
                // and 1/14 of the coarse one's.
                let n = ((hi - lo) / dp + 1e-9).floor().max(0.0) as usize;
                *range = (0..n).map(|j| lo + (j as f64 + 0.5) * dp).collect();
            }
            let mut nodes = Vec::new();
            for &x in &ranges[0] {
                for &y in &ranges[1] {
                    for &z in &ranges[2] {
                        let mut p = [x, y, z];
                        p[k] = at;
                        nodes.push(p);
                    }
                }
            }
            let acc = vec![0.5 * dp; nodes.len()];
            let first = std::array::from_fn(|m| ranges[m].first().copied().unwrap_or(0.0));
            let count = std::array::from_fn(|m| ranges[m].len());
            out.push(Emitter {
                first,
                count,
                axis: k,
                at,
                into,
                nodes,
                acc,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A conversion belongs to the side its particle is farthest beyond, in the emitters' order.
    #[test]
    fn a_point_belongs_to_the_side_it_is_farthest_beyond() {
        let iface = Interface {
            bounds: [[0.65, 2.85], [0.0, 0.7], [-0.4, 0.5]],
            open: [[true, true], [false, false], [true, false]],
        };
        let sides = open_sides(&iface);
        assert_eq!(sides, [(0, 0), (0, 1), (2, 0)]);
        let at = |p| side_index(&sides, iface.side(p).1);
        assert_eq!(at([0.6, 0.3, -0.1]), 0);
        assert_eq!(at([0.7, 0.3, -0.1]), 0, "inside, nearest the upstream side");
        assert_eq!(at([2.9, 0.69, -0.1]), 1);
        assert_eq!(at([1.5, 0.3, -0.45]), 2);
        // Beyond a corner, the larger distance.
        assert_eq!(at([2.86, 0.3, -0.42]), 2);
        assert_eq!(at([2.88, 0.3, -0.41]), 1);
    }

    /// Each far-side plane's nodes, a cell of dp each, tile the plane's rectangle exactly: the
    /// interface's sides and the buffers' depths are whole dp, so a node short is a row of the
    /// level's inflow missing (as it was until 2026-12-18: 0.7 m / 0.025 m is 28 cells, and the
    /// rounding made 27). The near field's box: x sides open, y from the symmetry plane to the
    /// mirror plane, z open at the bottom only; in 2D the same without y.
    #[test]
    fn the_far_side_nodes_tile_each_plane() {
        for dim3 in [true, false] {
            let iface = Interface {
                bounds: [[0.65, 2.85], [0.0, 0.7000000000000001], [-0.4, 0.5]],
                open: [[true, true], [false, false], [true, false]],
            };
            for (dp, depth, fine) in [(0.025, 0.1, true), (0.05, 0.2, false)] {
                let planes = emitters(&iface, dp, dim3, depth, fine);
                assert_eq!(planes.len(), 3);
                for e in &planes {
                    // The plane's extent along each other axis: the box's side, grown by the
                    // fine shell's depth at every open side (its face of the shell's far
                    // boundary, corner squares included) or shrunk by the coarse shell's.
                    let mut area = 1.0;
                    for m in 0..3 {
                        if m == e.axis || (m == 1 && !dim3) {
                            continue;
                        }
                        let grow = |side: usize| match (iface.open[m][side], fine) {
                            (false, _) => 0.0,
                            (true, true) => depth,
                            (true, false) => -depth,
                        };
                        let lo = iface.bounds[m][0] - grow(0);
                        let hi = iface.bounds[m][1] + grow(1);
                        area *= hi - lo;
                        for n in &e.nodes {
                            assert!(n[m] > lo && n[m] < hi, "{n:?} outside [{lo}, {hi}]");
                        }
                    }
                    let cell = if dim3 { dp * dp } else { dp };
                    let cells = area / cell;
                    assert!(
                        (e.nodes.len() as f64 - cells).abs() < 1e-6,
                        "dim3 {dim3}, dp {dp}, axis {}: {} nodes for {cells} cells",
                        e.axis,
                        e.nodes.len()
                    );
                }
            }
        }
    }
}
