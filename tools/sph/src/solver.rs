//! The solver core: state, neighbour grid, the Symplectic (or Verlet) step with a variable dt, the
//! integration of each particle role, DBC walls, the one place where particles are added and
//! removed (between steps), and the blow-up checks. Scene effects plug in through
//! `effects::Effect` at the step's hooks (hooks.rs).
//!
//! Symplectic position Verlet (Leimkuhler 1996, as DualSPHysics), two force evaluations a step:
//!   predictor  r' = r + dt/2 v,  v' = v + dt/2 a(n),  rho' = rho + dt/2 Drho(n)
//!   corrector  v+ = v + dt a('),  r+ = r + dt (v + v+) / 2,
//!              rho+ = rho (2 - e) / (2 + e),  e = -Drho(') / rho' dt   (in f64)
//! Verlet (solver/verlet.rs), `time.integrator = "verlet"`: one force evaluation a step.
//! dt = CFL min(min_a sqrt(h / |a_a|), h / (max(c0, 10 max_a |v_a|) + max_a mu_a)) from the
//! forces at n: the speed guard (as DualSPHysics) keeps a particle faster than c0 / 10 (spray,
//! a slamming hull, a c0 chosen too low) from crossing more than CFL h / 10 a step.
//! Roles (roles.rs): fluid is integrated in full; walls and bodies only in density (DBC: from
//! the continuity equation, clamped at rho0 from below, so a wall never pulls the fluid), a
//! body's effect moves its particles; buffers move with their velocity, which their effect sets.

mod verlet;

use crate::effects::Effect;
use crate::forces::{self, Scheme, Work};
use crate::grid::Grid;
use crate::hooks::{Changes, Stage, StepView};
use crate::kernel::Wendland;
use crate::mdbc::Mdbc;
use crate::roles::{BlockWork, Classes, Role};
use crate::state::{Scratch, State};
use crate::timing::Timers;
use crate::y_images::YBoundary;
use flume_schema::Case;
use flume_schema::case::Integrator;
use flume_schema::particles::ParticleSet;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Blow-up limits: density outside [0.5, 1.5] rho0 or a speed above c0 (the flow is meant to stay
/// below 0.1 c0) stops the run.
pub const DENSITY_BAND: (f32, f32) = (0.5, 1.5);
pub const SPEED_LIMIT_OVER_C0: f32 = 1.0;
/// Master arrays are reordered by cell every this many steps, for locality of the gathers.
pub const REORDER_INTERVAL: u64 = 20;
/// The speed guard of the time step: a particle's speed times this bounds the signal speed.
pub const SPEED_GUARD: f32 = 10.0;

/// A particle file the solver cannot run.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    #[error(
        "particle {index} ({kind}) at ({x}, {y}, {z}) m lies outside the domain x [{}, {}], y [{}, {}], z [{}, {}] m (the case's domain grown by {margin} m for the wall layers): the particle file does not belong to this case (run gencase again)",
        lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]
    )]
    OutsideDomain {
        index: usize,
        kind: &'static str,
        x: f64,
        y: f64,
        z: f64,
        lo: [f64; 3],
        hi: [f64; 3],
        margin: f64,
    },
    #[error("particle {index}: {what}")]
    Invalid { index: usize, what: String },
    #[error(
        "periodic_y: the domain's y width {width} m is under three kernel supports ({min} m at h = {h} m): a particle would meet the same neighbour twice; widen domain.y or refine dp"
    )]
    NarrowPeriod { width: f64, min: f64, h: f64 },
}

#[derive(Debug, Clone, PartialEq)]
pub struct BlowUp {
    pub step: u64,
    pub time: f64,
    pub particle: u32,
    pub quantity: String,
}

impl std::fmt::Display for BlowUp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // A stability check's failure (checks.rs) says so; the core's are blow-ups.
        let what = if self.quantity.starts_with("check ") {
            "failed stability check"
        } else {
            "blow-up"
        };
        write!(
            f,
            "{what} at step {}, t = {:.6} s, particle {}: {}",
            self.step, self.time, self.particle, self.quantity
        )
    }
}

/// Time-step statistics.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DtStats {
    pub min: f64,
    pub max: f64,
    pub sum: f64,
}

impl Default for DtStats {
    fn default() -> Self {
        DtStats {
            min: f64::INFINITY,
            max: 0.0,
            sum: 0.0,
        }
    }
}

/// The core's own account of what it created and removed between steps, for the stability
/// checks' balance (checks.rs): the count comes from the ids (`State::next_id`) and `removed`.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Ledger {
    /// Fluid particles that left the grid in a step (not through an outlet's removal).
    pub lost: u64,
    /// Mass of the particles created and of those removed [kg, or kg/m in 2D], summed in f64 in
    /// the order they were applied (so the same run gives the same bits on any thread count).
    pub mass_created: f64,
    pub mass_removed: f64,
    /// The last fluid particle lost: its id and where it was.
    pub last_lost: Option<(u32, [f64; 3])>,
}

pub struct Solver {
    pub state: State,
    pub dim3: bool,
    /// Initial particle spacing [m].
    pub dp: f64,
    pub time: f64,
    pub step: u64,
    pub dt: DtStats,
    pub removed: u64,
    pub ledger: Ledger,
    pub rho0: f32,
    pub c0: f32,
    pub cfl: f64,
    pub integrator: Integrator,
    /// Verlet: every this many steps a first-order step.
    pub verlet_steps: u32,
    pub kernel: Wendland,
    pub scheme: Scheme,
    /// Tait: p = b ((rho / rho0)^gamma - 1).
    pub b: f32,
    pub gamma: f32,
    pub grid: Grid,
    pub work: Work,
    /// mDBC walls and bodies (None where every boundary is DBC).
    pub mdbc: Option<Mdbc>,
    /// Periodic y or the symmetry plane (y_images.rs).
    pub y_boundary: YBoundary,
    pub timers: Timers,
    scratch: Scratch,
    // Saved start-of-step values.
    x0: Vec<f64>,
    y0: Vec<f64>,
    z0: Vec<f64>,
    v0: Vec<[f32; 3]>,
    rho_start: Vec<f64>,
    gone: Vec<bool>,
    /// The grid's order matches the state (just permuted): the next evaluation need not sort.
    sorted: bool,
    /// Particles that ended the last corrector outside the grid.
    escaped: usize,
    /// What the effects asked for after the step.
    changes: Changes,
    /// A level's strip beside the interface, where its fluid's own pressure leaves the pair term.
    pub strip: Option<Strip>,
}

/// The fine level's fluid beside the two-level interface (levels.rs,
/// `Levels::pressure_difference`, which says why): there a fluid particle a's own pressure
/// enters the pressure term (p_a + p_b) as p_a - 2 f (p_a - keep) where p_a > keep, a share f of
/// the way to the difference form p_b - p_a + 2 keep; f is `share` within `depth` of the
/// interface (inside the box: interface coordinate s < 0) and fades to 0 over the next `depth`.
/// Below `keep` (the free surface's pressures) the term stays symmetric.
#[derive(Debug, Clone, Copy)]
pub struct Strip {
    pub interface: gencase::refine::Interface,
    /// The fine buffer's depth [m].
    pub depth: f64,
    pub share: f32,
    /// The pressure the symmetric form keeps [Pa]: the hydrostatic pressure two smoothing
    /// lengths down.
    pub keep: f32,
}

impl Strip {
    /// The share f of the difference form at `p`.
    fn share(&self, p: [f64; 3]) -> f32 {
        // The distance into the box.
        let d = -self.interface.side(p).0;
        if d < 0.0 {
            return 0.0;
        }
        self.share * (2.0 - d / self.depth).clamp(0.0, 1.0) as f32
    }

    /// A fluid particle's own pressure in the pressure term, at `p` with pressure `pa`.
    fn own(&self, p: [f64; 3], pa: f32) -> f32 {
        pa - 2.0 * self.share(p) * (pa - self.keep).max(0.0)
    }
}

impl Solver {
    /// A solver for `particles` in `case`'s scene. Refuses particles outside the domain (grown by
    /// the wall layers) and non-finite values: the grid is sized from the domain, never from a
    /// stray particle.
    pub fn new(case: &Case, particles: &ParticleSet) -> Result<Solver, SetupError> {
        let dim3 = case.dimension == 3;
        let h = particles.h;
        let kernel = Wendland::new(h, case.dimension as usize);
        let c0 = case.c0();
        let f = &case.fluid;
        let mdbc = Mdbc::new(case, particles.dp);
        let mut work_of = Role::ALL.map(Role::block_work);
        if mdbc.as_ref().is_some_and(Mdbc::walls) {
            work_of[Role::Wall as usize] = BlockWork::Nothing;
        }
        // The case's bodies take their loads one way (flume_schema checks it): with the pressure
        // integrated over their meshes the pair loop sums only the viscous part on them.
        if case.surface_loads() {
            work_of[Role::Body as usize] = BlockWork::ContinuityAndViscousForce;
        }
        let scheme = Scheme {
            h: h as f32,
            support2: (4.0 * h * h) as f32,
            fac: kernel.f_factor() as f32,
            wfac: kernel.w(0.0) as f32,
            inv_h: (1.0 / h) as f32,
            eta2: (0.01 * h * h) as f32,
            c0: c0 as f32,
            alpha: f.alpha as f32,
            nu: f.nu as f32,
            diff: (2.0 * f.delta * h * c0) as f32,
            rho_h: (f.rho0 * f.gravity / (c0 * c0)) as f32,
            gravity: [0.0, 0.0, -f.gravity as f32],
            diffusion: f.density_diffusion,
            work: work_of,
        };
        let state = State::from_particles(particles);
        // The particles must lie in the domain grown by the wall layers (gencase: as many
        // layers of dp as complete a support 2h), with one dp to spare.
        let dp = particles.dp;
        let slack = ((2.0 * h / dp - 1e-9).ceil() + 1.0) * dp;
        let d = &case.domain;
        let yr = if dim3 {
            d.y.unwrap_or([0.0, 0.0])
        } else {
            [0.0, 0.0]
        };
        let dom_lo = [d.x[0] - slack, yr[0] - slack, d.z[0] - slack];
        let dom_hi = [d.x[1] + slack, yr[1] + slack, d.z[1] + slack];
        check_particles(&state, dom_lo, dom_hi, slack, dim3)?;
        // The grid: that box grown by two supports; a particle that leaves it has left the
        // domain.
        let cell = 2.0 * h / forces::CELLS_PER_SUPPORT as f64;
        let margin = 2.0 * (2.0 * h);
        let (lo, hi): ([f64; 3], [f64; 3]) = (
            std::array::from_fn(|k| {
                if k == 1 && !dim3 {
                    -1.0
                } else {
                    dom_lo[k] - margin
                }
            }),
            std::array::from_fn(|k| {
                if k == 1 && !dim3 {
                    1.0
                } else {
                    dom_hi[k] + margin
                }
            }),
        );
        let n = state.len();
        let mut grid = Grid::new(lo, hi, cell, dim3, Classes::of(&state.role), n);
        let y_boundary = YBoundary::of(case, dim3);
        if let YBoundary::Periodic { y0, y1 } = y_boundary {
            // A block's box is at most a cell (h) wide in y: with a period of three supports
            // its images and itself never reach the same candidate twice.
            let min = 3.0 * 2.0 * h;
            if y1 - y0 < min {
                return Err(SetupError::NarrowPeriod {
                    width: y1 - y0,
                    min,
                    h,
                });
            }
        }
        grid.y_images = y_boundary.relative(lo[1]);
        Ok(Solver {
            dim3,
            dp,
            time: 0.0,
            step: 0,
            dt: DtStats::default(),
            removed: 0,
            ledger: Ledger::default(),
            rho0: f.rho0 as f32,
            c0: c0 as f32,
            cfl: case.time.cfl,
            integrator: case.time.integrator,
            verlet_steps: case.time.verlet_steps,
            kernel,
            scheme,
            b: (f.rho0 * c0 * c0 / f.gamma) as f32,
            gamma: f.gamma as f32,
            grid,
            work: Work::default(),
            mdbc,
            y_boundary,
            timers: Timers::default(),
            scratch: Scratch::default(),
            x0: Vec::with_capacity(n),
            y0: Vec::with_capacity(n),
            z0: Vec::with_capacity(n),
            v0: Vec::with_capacity(n),
            rho_start: Vec::with_capacity(n),
            gone: Vec::with_capacity(n),
            sorted: false,
            escaped: 0,
            changes: Changes::default(),
            strip: None,
            state,
        })
    }

    #[inline]
    pub fn pressure(&self, rho: f64) -> f32 {
        tait(rho as f32, self.rho0, self.b, self.gamma)
    }

    /// Sorts the particles by cell; those outside the grid go last and take part in nothing
    /// until `apply_changes` removes them.
    fn sort_by_cell(&mut self) {
        let s = &self.state;
        self.grid.sort(&s.x, &s.y, &s.z, &s.role);
    }

    /// Sorts by cell (unless the state was just put in cell order), gathers the f32 working copy,
    /// sets the mDBC particles' ghost values and runs the pair loop.
    pub fn evaluate(&mut self) {
        self.evaluate_with(true);
    }

    /// As `evaluate`; with `fresh_ghosts` false the mDBC particles keep the ghost values of the
    /// last evaluation (the corrector's, `Mdbc::reuse`).
    fn evaluate_with(&mut self, fresh_ghosts: bool) {
        let t = self.timers.start();
        if !std::mem::take(&mut self.sorted) {
            self.sort_by_cell();
        }
        let s = &self.state;
        let n = s.len();
        let w = &mut self.work;
        let order = &self.grid.order;
        let lo = self.grid.lo;
        // Positions relative to the grid corner: f32 keeps 1e-7 relative of a few metres.
        gather(&mut w.x, order, |i| (s.x[i] - lo[0]) as f32);
        gather(&mut w.y, order, |i| (s.y[i] - lo[1]) as f32);
        gather(&mut w.z, order, |i| (s.z[i] - lo[2]) as f32);
        gather(&mut w.vx, order, |i| s.vx[i]);
        gather(&mut w.vy, order, |i| s.vy[i]);
        gather(&mut w.vz, order, |i| s.vz[i]);
        // mDBC writes its particles' viscous offsets over these zeros; a scene whose only ghosts
        // are the buffers' (velocity imposed) has none, and the pair loop runs without them.
        let offsets = self.mdbc.as_ref().is_some_and(Mdbc::mirrors_velocity);
        for o in [&mut w.ox, &mut w.oy, &mut w.oz] {
            o.clear();
            if offsets {
                o.resize(n, 0.0);
            }
        }
        gather(&mut w.rho, order, |i| s.rho[i] as f32);
        gather(&mut w.m, order, |i| s.mass[i]);
        gather(&mut w.role, order, |i| s.role[i]);
        gather(&mut w.fluid_f, order, |i| {
            if s.role[i].fluid_phase() { 1.0 } else { 0.0 }
        });
        let (b, rho0, gamma) = (self.b, self.rho0, self.gamma);
        w.p.resize(n, 0.0);
        w.inv_rho.resize(n, 0.0);
        let rho = &w.rho;
        w.p.par_iter_mut()
            .zip(w.inv_rho.par_iter_mut())
            .enumerate()
            .with_min_len(4096)
            .for_each(|(k, (p, ir))| {
                *p = tait(rho[k], rho0, b, gamma);
                *ir = 1.0 / rho[k];
            });
        self.timers.neighbour_list += t.elapsed();
        if let Some(m) = &mut self.mdbc {
            let t = self.timers.start();
            if fresh_ghosts {
                let eos = (self.rho0, self.b, self.gamma);
                m.apply(w, &self.grid, &mut self.state, &self.scheme, self.dim3, eos);
            } else {
                m.reuse(w, &self.grid);
            }
            self.timers.boundary += t.elapsed();
        }
        // The pressure a fluid particle's own side of the pressure term takes (`Strip`); without
        // a strip the pair loop takes p itself.
        let w = &mut self.work;
        w.p_own.clear();
        if let Some(strip) = &self.strip {
            w.p_own.extend_from_slice(&w.p);
            let s = &self.state;
            let inside = self.grid.inside();
            w.p_own[..inside]
                .par_iter_mut()
                .zip(&order[..inside])
                .with_min_len(4096)
                .for_each(|(p, &i)| {
                    let i = i as usize;
                    if s.role[i] == Role::Fluid {
                        *p = strip.own([s.x[i], s.y[i], s.z[i]], *p);
                    }
                });
        }
        let t = self.timers.start();
        forces::evaluate(&mut self.work, &self.grid, &self.scheme, self.dim3);
        self.timers.interactions += t.elapsed();
        self.timers.evaluations += 1;
    }

    /// Mean neighbours (of every kind) per fluid particle at the last evaluation. Solid
    /// particles are left out: the pair loop only visits their fluid-phase neighbours.
    pub fn mean_neighbours(&self) -> f64 {
        let (sum, count) = self
            .work
            .neighbours
            .iter()
            .zip(&self.work.role)
            .filter(|(_, r)| r.is_fluid())
            .fold((0u64, 0u64), |(s, c), (&k, _)| (s + k as u64, c + 1));
        if count == 0 {
            0.0
        } else {
            sum as f64 / count as f64
        }
    }

    /// The time step from the forces of the last evaluation: the force condition over the
    /// fluid, the viscous and acoustic one over everything that moves, with the speed guard.
    pub fn time_step(&self) -> f64 {
        let h = self.kernel.h as f32;
        let w = &self.work;
        let inside = self.grid.inside();
        let (amax, mumax, v2max) = (0..inside)
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&k| w.role[k].moves())
            .map(|k| {
                let o = &w.out[k];
                let a = if w.role[k].is_fluid() {
                    (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt()
                } else {
                    0.0
                };
                let v2 = w.vx[k] * w.vx[k] + w.vy[k] * w.vy[k] + w.vz[k] * w.vz[k];
                (a, o[4], v2)
            })
            .reduce(
                || (0.0f32, 0.0f32, 0.0f32),
                |a, b| (a.0.max(b.0), a.1.max(b.1), a.2.max(b.2)),
            );
        let dt_f = if amax > 0.0 {
            (h / amax).sqrt() as f64
        } else {
            f64::INFINITY
        };
        let signal = self.c0.max(SPEED_GUARD * v2max.sqrt());
        let dt_cv = (h / (signal + mumax)) as f64;
        // The laminar term's diffusion limit, dt <= 0.125 h^2 / nu (Morris et al. 1997): far
        // above the others for water (nu 1e-6 m^2/s), it binds only for a very viscous fluid.
        let nu = self.scheme.nu as f64;
        let dt_nu = if nu > 0.0 {
            0.125 * self.kernel.h * self.kernel.h / nu
        } else {
            f64::INFINITY
        };
        (self.cfl * dt_f.min(dt_cv)).min(dt_nu)
    }

    /// One step of the case's integrator with the effects' hooks (hooks.rs), then the changes
    /// they asked for and the removal of the particles that left the grid (`apply_changes`).
    /// Returns dt. Call it from the thread pool (`crate::on_pool`) where speed matters: from
    /// outside, each of its parallel loops hands its work over to the pool and sleeps until it
    /// is done.
    pub fn advance(&mut self, effects: &mut [Box<dyn Effect>]) -> Result<f64, BlowUp> {
        let dt = self.begin_step(effects)?;
        match self.integrator {
            Integrator::Symplectic => {
                self.predict(effects, dt);
                self.evaluate_predicted();
                self.correct(effects, dt)?;
            }
            Integrator::Verlet => {
                let first_order = self.verlet_prepare();
                self.hook(effects, None, dt);
                let t = self.timers.start();
                self.verlet(dt, first_order);
                self.timers.integration += t.elapsed();
                self.finish_step(effects, dt)?;
            }
        }
        Ok(dt)
    }

    /// The step's first part: the periodic reorder, the force evaluation at t and the time step
    /// it allows. `advance` is this, `predict`, `evaluate_predicted` and `correct`; two levels
    /// of resolution (levels.rs) begin both, then finish each with the dt they agree on.
    pub fn begin_step(&mut self, effects: &[Box<dyn Effect>]) -> Result<f64, BlowUp> {
        if self.timers.effects.len() != effects.len() {
            self.name_effects(effects);
        }
        if self.step.is_multiple_of(REORDER_INTERVAL) && !self.state.is_empty() {
            let t = self.timers.start();
            self.sort_by_cell();
            let order = std::mem::take(&mut self.grid.order);
            self.state.permute(&order, &mut self.scratch);
            self.grid.order = order;
            self.grid.permuted();
            self.sorted = true;
            self.timers.neighbour_list += t.elapsed();
        }
        self.evaluate();
        let dt = self.time_step();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(self.find_blow_up().unwrap_or(BlowUp {
                step: self.step,
                time: self.time,
                particle: 0,
                quantity: format!("time step {dt}"),
            }));
        }
        Ok(dt)
    }

    /// The effects' predictor hooks and the predictor's half step.
    pub fn predict(&mut self, effects: &mut [Box<dyn Effect>], dt: f64) {
        self.hook(effects, Some(Stage::Predictor), dt);
        let t = self.timers.start();
        self.predictor(dt);
        self.timers.integration += t.elapsed();
    }

    /// The force evaluation at the predicted state (mDBC's ghosts reused).
    pub fn evaluate_predicted(&mut self) {
        self.evaluate_with(false);
    }

    /// The effects' corrector hooks, the corrector, the checks, the effects' after-step hooks and
    /// the changes they asked for.
    pub fn correct(&mut self, effects: &mut [Box<dyn Effect>], dt: f64) -> Result<(), BlowUp> {
        self.hook(effects, Some(Stage::Corrector), dt);
        let t = self.timers.start();
        self.corrector(dt);
        self.timers.integration += t.elapsed();
        self.finish_step(effects, dt)
    }

    /// The step's end under either integrator: the particles that crossed a y side put back,
    /// the clock, the checks, the effects' after-step hooks and the changes they asked for.
    fn finish_step(&mut self, effects: &mut [Box<dyn Effect>], dt: f64) -> Result<(), BlowUp> {
        let t = self.timers.start();
        self.put_back_y();
        self.timers.integration += t.elapsed();
        self.time += dt;
        self.step += 1;
        self.dt.min = self.dt.min.min(dt);
        self.dt.max = self.dt.max.max(dt);
        self.dt.sum += dt;
        let t = self.timers.start();
        let blow_up = self.find_blow_up();
        self.timers.checks += t.elapsed();
        if let Some(b) = blow_up {
            return Err(b);
        }
        let mut changes = std::mem::take(&mut self.changes);
        for (k, e) in effects.iter_mut().enumerate() {
            let t = Instant::now();
            e.after_step(self, &mut changes);
            self.timers.effects[k].1 += t.elapsed();
        }
        let t = self.timers.start();
        self.apply_changes(&mut changes);
        self.changes = changes;
        self.timers.integration += t.elapsed();
        Ok(())
    }

    /// Starts the time share of each effect (the run log lists them, run or not).
    pub fn name_effects(&mut self, effects: &[Box<dyn Effect>]) {
        self.timers.effects = effects
            .iter()
            .map(|e| (e.name(), std::time::Duration::ZERO))
            .collect();
    }

    /// Runs every effect's hook for `stage` on a view of the arrays; `None`: the Verlet's one
    /// hook (`Effect::before_step`).
    fn hook(&mut self, effects: &mut [Box<dyn Effect>], stage: Option<Stage>, dt: f64) {
        if effects.is_empty() {
            return;
        }
        let (time, dim3) = (self.time, self.dim3);
        let s = &mut self.state;
        let mut view = StepView {
            time,
            dt,
            stage: stage.unwrap_or(Stage::Predictor),
            dim3,
            x: &mut s.x,
            y: &mut s.y,
            z: &mut s.z,
            vx: &mut s.vx,
            vy: &mut s.vy,
            vz: &mut s.vz,
            rho: &mut s.rho,
            mass: &s.mass,
            role: &s.role,
            id: &s.id,
            body: &s.body,
            normal: &mut s.normal,
            surface: &mut s.surface,
            ghost_fields: self.mdbc.as_ref().map_or(&[], Mdbc::fields),
            out: &mut self.work.out,
            rank: &self.grid.rank,
        };
        for (k, e) in effects.iter_mut().enumerate() {
            let t = Instant::now();
            match stage {
                Some(Stage::Predictor) => e.before_predictor(&mut view),
                Some(Stage::Corrector) => e.before_corrector(&mut view),
                None => e.before_step(&mut view),
            }
            self.timers.effects[k].1 += t.elapsed();
        }
    }

    /// Replaces the state (from a checkpoint): the sort gets a class for every role in it.
    pub fn restore_state(&mut self, state: State) {
        self.state = state;
        self.cover_roles();
        self.sorted = false;
        self.escaped = 0;
    }

    /// Gives every role in the state a class in the sort: a role that appeared gets one, one
    /// that vanished keeps its own.
    fn cover_roles(&mut self) {
        let now = Classes::of(&self.state.role);
        let had = self.grid.classes;
        if Role::ALL.iter().any(|&r| now.has(r) && !had.has(r)) {
            self.grid
                .set_classes(Classes::new(Role::ALL.map(|r| now.has(r) || had.has(r))));
        }
    }

    /// The one place where particles are created, removed or change role: between steps.
    /// Removes the particles that left the grid (counted in `removed`) and applies `changes`
    /// (roles, removals, then creations, which get fresh ids), then empties it.
    pub fn apply_changes(&mut self, changes: &mut Changes) {
        if self.escaped == 0 && changes.is_empty() {
            return;
        }
        let s = &mut self.state;
        for &(i, role) in &changes.retag {
            s.role[i as usize] = role;
        }
        let n = s.len();
        self.gone.clear();
        self.gone.resize(n, false);
        let ledger = &mut self.ledger;
        if self.escaped > 0 {
            let g = &self.grid;
            let (x, y, z) = (&s.x, &s.y, &s.z);
            self.gone
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(i, gone)| *gone = !g.contains([x[i], y[i], z[i]]));
            // Rare (a particle leaving the grid): a serial pass, in index order.
            for i in (0..n).filter(|&i| self.gone[i]) {
                ledger.mass_removed += s.mass[i] as f64;
                if s.role[i] == Role::Fluid {
                    ledger.lost += 1;
                    ledger.last_lost = Some((s.id[i], [s.x[i], s.y[i], s.z[i]]));
                }
            }
        }
        for &i in &changes.remove {
            let gone = &mut self.gone[i as usize];
            if !*gone {
                *gone = true;
                ledger.mass_removed += s.mass[i as usize] as f64;
            }
        }
        self.removed += s.remove(&self.gone) as u64;
        for p in &changes.add {
            s.push(p);
            ledger.mass_created += p.mass as f64;
        }
        self.escaped = 0;
        self.cover_roles();
        self.sorted = false;
        changes.clear();
    }

    /// Fluid-phase particles that crossed a periodic side or the symmetry plane in the step,
    /// put back (y_images.rs).
    fn put_back_y(&mut self) {
        let yb = self.y_boundary;
        if yb == YBoundary::None {
            return;
        }
        let s = &mut self.state;
        if s.prev.is_empty() {
            s.y.par_iter_mut()
                .zip(s.vy.par_iter_mut())
                .zip(s.role.par_iter())
                .with_min_len(4096)
                .for_each(|((y, vy), role)| {
                    if role.fluid_phase() {
                        yb.put_back(y, vy);
                    }
                });
            return;
        }
        // Verlet: a particle mirrored back has its vy turned, and its step before turns with
        // it, or its next step would leapfrog from the unmirrored side.
        s.y.par_iter_mut()
            .zip(s.vy.par_iter_mut())
            .zip(s.prev.vy.par_iter_mut())
            .zip(s.role.par_iter())
            .with_min_len(4096)
            .for_each(|(((y, vy), prev_vy), role)| {
                if role.fluid_phase() && yb.put_back(y, vy) {
                    *prev_vy = -*prev_vy;
                }
            });
    }

    fn predictor(&mut self, dt: f64) {
        let s = &mut self.state;
        let n = s.len();
        let half = 0.5 * dt;
        self.x0.clear();
        self.x0.extend_from_slice(&s.x);
        self.y0.clear();
        self.y0.extend_from_slice(&s.y);
        self.z0.clear();
        self.z0.extend_from_slice(&s.z);
        self.v0.clear();
        self.v0.extend((0..n).map(|i| [s.vx[i], s.vy[i], s.vz[i]]));
        self.rho_start.clear();
        self.rho_start.extend_from_slice(&s.rho);
        let out = &self.work.out;
        let rank = &self.grid.rank;
        let rho0 = self.rho0 as f64;
        let hf = half as f32;
        let dim3 = self.dim3;
        let mdbc = self.mdbc.as_ref();
        s.par_update(|i, p| {
            let o = out[rank[i] as usize];
            match p.role {
                // mDBC sets their density at the step's first evaluation (`Mdbc::apply`).
                Role::Wall | Role::Body if mdbc.is_some_and(|m| m.covers(p.role, p.body)) => {
                    return;
                }
                Role::Wall | Role::Body => {
                    *p.rho = (*p.rho + half * o[3] as f64).max(rho0);
                    return;
                }
                Role::InletBuffer | Role::OutletBuffer | Role::LevelBuffer => {
                    move_by(p.x, p.y, p.z, [*p.vx, *p.vy, *p.vz], half, dim3);
                    return;
                }
                Role::Fluid => {}
            }
            move_by(p.x, p.y, p.z, [*p.vx, *p.vy, *p.vz], half, dim3);
            *p.vx += hf * o[0];
            if dim3 {
                *p.vy += hf * o[1];
            }
            *p.vz += hf * o[2];
            *p.rho += half * o[3] as f64;
        });
    }

    fn corrector(&mut self, dt: f64) {
        let s = &mut self.state;
        let out = &self.work.out;
        let rank = &self.grid.rank;
        let rho0 = self.rho0 as f64;
        let dtf = dt as f32;
        let dim3 = self.dim3;
        let (x0, y0, z0, v0, rs) = (&self.x0, &self.y0, &self.z0, &self.v0, &self.rho_start);
        let grid = &self.grid;
        let escaped = AtomicUsize::new(0);
        let mdbc = self.mdbc.as_ref();
        s.par_update(|i, p| {
            let o = out[rank[i] as usize];
            let v = v0[i];
            let new_v = match p.role {
                Role::Wall | Role::Body if mdbc.is_some_and(|m| m.covers(p.role, p.body)) => {
                    return;
                }
                Role::Wall | Role::Body => {
                    *p.rho = symplectic_density(rs[i], *p.rho, o[3], dt).max(rho0);
                    return;
                }
                // Buffers keep the velocity their effect set (or had).
                Role::InletBuffer | Role::OutletBuffer | Role::LevelBuffer => [*p.vx, *p.vy, *p.vz],
                Role::Fluid => {
                    *p.rho = symplectic_density(rs[i], *p.rho, o[3], dt);
                    [
                        v[0] + dtf * o[0],
                        if dim3 { v[1] + dtf * o[1] } else { 0.0 },
                        v[2] + dtf * o[2],
                    ]
                }
            };
            *p.x = x0[i] + dt * 0.5 * (v[0] + new_v[0]) as f64;
            if dim3 {
                *p.y = y0[i] + dt * 0.5 * (v[1] + new_v[1]) as f64;
            }
            *p.z = z0[i] + dt * 0.5 * (v[2] + new_v[2]) as f64;
            *p.vx = new_v[0];
            *p.vy = new_v[1];
            *p.vz = new_v[2];
            if !grid.contains([*p.x, *p.y, *p.z]) {
                escaped.fetch_add(1, Ordering::Relaxed);
            }
        });
        self.escaped = escaped.into_inner();
    }

    /// NaN or Inf, a density out of the band, or a speed over the limit.
    pub fn find_blow_up(&self) -> Option<BlowUp> {
        let s = &self.state;
        let (lo, hi) = (
            (DENSITY_BAND.0 * self.rho0) as f64,
            (DENSITY_BAND.1 * self.rho0) as f64,
        );
        let vmax2 = (SPEED_LIMIT_OVER_C0 * self.c0).powi(2);
        let bad = (0..s.len())
            .into_par_iter()
            .with_min_len(4096)
            .find_first(|&i| {
                let v2 = s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i];
                let healthy = s.x[i].is_finite()
                    && s.y[i].is_finite()
                    && s.z[i].is_finite()
                    && v2.is_finite();
                let in_band = s.rho[i] >= lo && s.rho[i] <= hi;
                !(healthy && in_band && v2 <= vmax2)
            })?;
        let v = (s.vx[bad].powi(2) + s.vy[bad].powi(2) + s.vz[bad].powi(2)).sqrt();
        let quantity = if !(s.x[bad].is_finite() && s.y[bad].is_finite() && s.z[bad].is_finite()) {
            format!(
                "position ({}, {}, {}) is not finite",
                s.x[bad], s.y[bad], s.z[bad]
            )
        } else if !v.is_finite() {
            "velocity is not finite".to_string()
        } else if !(s.rho[bad] >= lo && s.rho[bad] <= hi) {
            format!(
                "density {} kg/m^3 outside [{lo}, {hi}] ({:?} at {:.4}, {:.4}, {:.4})",
                s.rho[bad], s.role[bad], s.x[bad], s.y[bad], s.z[bad]
            )
        } else {
            format!(
                "speed {v:.3} m/s above {SPEED_LIMIT_OVER_C0} c0 = {} m/s",
                SPEED_LIMIT_OVER_C0 * self.c0
            )
        };
        Some(BlowUp {
            step: self.step,
            time: self.time,
            particle: s.id[bad],
            quantity,
        })
    }
}

/// The corrector's density, rho+ = rho_n (2 - e) / (2 + e) with e = -Drho' / rho' dt, in f64:
/// in f32 the factor rounds a change below about 6e-8 relative (a wave's few 1e-8 a step) to
/// nothing, and an f32 density could not hold it either (state.rs).
#[inline]
pub fn symplectic_density(rho_start: f64, rho_mid: f64, drho: f32, dt: f64) -> f64 {
    let e = -(drho as f64 / rho_mid) * dt;
    rho_start * (2.0 - e) / (2.0 + e)
}

#[inline(always)]
fn move_by(x: &mut f64, y: &mut f64, z: &mut f64, v: [f32; 3], dt: f64, dim3: bool) {
    *x += dt * v[0] as f64;
    if dim3 {
        *y += dt * v[1] as f64;
    }
    *z += dt * v[2] as f64;
}

/// Finite values, and positions within [lo, hi] (y only in 3D).
fn check_particles(
    s: &State,
    lo: [f64; 3],
    hi: [f64; 3],
    margin: f64,
    dim3: bool,
) -> Result<(), SetupError> {
    let within =
        |p: [f64; 3]| (0..3).all(|k| (k == 1 && !dim3) || (p[k] >= lo[k] && p[k] <= hi[k]));
    let bad = (0..s.len()).into_par_iter().find_first(|&i| {
        let finite = s.vx[i].is_finite()
            && s.vy[i].is_finite()
            && s.vz[i].is_finite()
            && s.rho[i].is_finite()
            && s.mass[i].is_finite();
        !(within([s.x[i], s.y[i], s.z[i]]) && finite)
    });
    let Some(i) = bad else { return Ok(()) };
    let p = [s.x[i], s.y[i], s.z[i]];
    if p.iter().all(|v| v.is_finite()) && !within(p) {
        return Err(SetupError::OutsideDomain {
            index: i,
            kind: s.role[i].kind().name(),
            x: p[0],
            y: p[1],
            z: p[2],
            lo,
            hi,
            margin,
        });
    }
    Err(SetupError::Invalid {
        index: i,
        what: format!(
            "non-finite value: position ({}, {}, {}), velocity ({}, {}, {}), density {}, mass {}",
            p[0], p[1], p[2], s.vx[i], s.vy[i], s.vz[i], s.rho[i], s.mass[i]
        ),
    })
}

/// Tait's equation of state, p = b ((rho / rho0)^gamma - 1), with gamma = 7 by multiplications.
#[inline]
pub fn tait(rho: f32, rho0: f32, b: f32, gamma: f32) -> f32 {
    let r = rho / rho0;
    let rg = if gamma == 7.0 {
        let r2 = r * r;
        r2 * r2 * r2 * r
    } else {
        r.powf(gamma)
    };
    b * (rg - 1.0)
}

/// out[k] = f(order[k]), in parallel, reusing out's allocation.
fn gather<T: Send + Copy + Default>(
    out: &mut Vec<T>,
    order: &[u32],
    f: impl Fn(usize) -> T + Sync,
) {
    out.resize(order.len(), T::default());
    out.par_iter_mut()
        .zip(order.par_iter())
        .with_min_len(4096)
        .for_each(|(o, &i)| *o = f(i as usize));
}
