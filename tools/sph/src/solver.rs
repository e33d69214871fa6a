//! The solver core: state, neighbour grid, the Symplectic step with a variable dt, DBC walls,
//! removal of particles that leave the domain, and the blow-up checks. Scene effects plug in
//! through `effects::Effect`.
//!
//! Symplectic position Verlet (Leimkuhler 1996, as DualSPHysics), two force evaluations a step:
//!   predictor  r' = r + dt/2 v,  v' = v + dt/2 a(n),  rho' = rho + dt/2 Drho(n)
//!   corrector  v+ = v + dt a('),  r+ = r + dt (v + v+) / 2,
//!              rho+ = rho (2 - e) / (2 + e),  e = -Drho(') / rho' dt
//! dt = CFL min(min_a sqrt(h / |a_a|), h / (c0 + max_a mu_a)) from the forces at n.
//! DBC walls: density from the continuity equation, clamped at rho0 from below (a wall never
//! pulls the fluid), position and velocity fixed.

use crate::forces::{self, Scheme, Work};
use crate::grid::Grid;
use crate::kernel::Wendland;
use crate::state::{Scratch, State};
use crate::timing::Timers;
use flume_schema::Case;
use flume_schema::particles::ParticleSet;
use rayon::prelude::*;

/// Blow-up limits: density outside [0.5, 1.5] rho0 or a speed above c0 (the flow is meant to stay
/// below 0.1 c0) stops the run.
pub const DENSITY_BAND: (f32, f32) = (0.5, 1.5);
pub const SPEED_LIMIT_OVER_C0: f32 = 1.0;
/// Master arrays are reordered by cell every this many steps, for locality of the gathers.
pub const REORDER_INTERVAL: u64 = 20;

#[derive(Debug, Clone, PartialEq)]
pub struct BlowUp {
    pub step: u64,
    pub time: f64,
    pub particle: u32,
    pub quantity: String,
}

impl std::fmt::Display for BlowUp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "blow-up at step {}, t = {:.6} s, particle {}: {}",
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

pub struct Solver {
    pub state: State,
    pub dim3: bool,
    pub time: f64,
    pub step: u64,
    pub dt: DtStats,
    pub removed: u64,
    pub rho0: f32,
    pub c0: f32,
    pub cfl: f64,
    pub kernel: Wendland,
    pub scheme: Scheme,
    /// Tait: p = b ((rho / rho0)^gamma - 1).
    pub b: f32,
    pub gamma: f32,
    pub grid: Grid,
    pub work: Work,
    pub timers: Timers,
    scratch: Scratch,
    // Saved start-of-step values and predictor-stage densities.
    x0: Vec<f64>,
    y0: Vec<f64>,
    z0: Vec<f64>,
    v0: Vec<[f32; 3]>,
    rho_start: Vec<f32>,
    gone: Vec<bool>,
    /// Neighbours per particle at the last evaluation (mean).
    pub neighbours: f64,
}

impl Solver {
    pub fn new(case: &Case, particles: &ParticleSet) -> Solver {
        let dim3 = case.dimension == 3;
        let h = particles.h;
        let kernel = Wendland::new(h, case.dimension as usize);
        let c0 = case.c0();
        let f = &case.fluid;
        let scheme = Scheme {
            h: h as f32,
            support2: (4.0 * h * h) as f32,
            fac: kernel.f_factor() as f32,
            inv_h: (1.0 / h) as f32,
            eta2: (0.01 * h * h) as f32,
            c0: c0 as f32,
            alpha: f.alpha as f32,
            diff: (2.0 * f.delta * h * c0) as f32,
            rho_h: (f.rho0 * f.gravity / (c0 * c0)) as f32,
            gravity: [0.0, 0.0, -f.gravity as f32],
            diffusion: f.density_diffusion,
        };
        let state = State::from_particles(particles);
        // The grid: the particles' box at the start, grown by a margin of cells; a particle that
        // leaves it has left the domain.
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in &particles.position {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let d = &case.domain;
        let yr = d.y.unwrap_or([0.0, 0.0]);
        for (k, r) in [d.x, yr, d.z].iter().enumerate() {
            lo[k] = lo[k].min(r[0]);
            hi[k] = hi[k].max(r[1]);
        }
        let cell = 2.0 * h / forces::CELLS_PER_SUPPORT as f64;
        let margin = 2.0 * (2.0 * h);
        let (lo, hi): ([f64; 3], [f64; 3]) = (
            std::array::from_fn(|k| {
                if k == 1 && !dim3 {
                    -1.0
                } else {
                    lo[k] - margin
                }
            }),
            std::array::from_fn(|k| if k == 1 && !dim3 { 1.0 } else { hi[k] + margin }),
        );
        let n = state.len();
        let grid = Grid::new(lo, hi, cell, dim3, n);
        Solver {
            dim3,
            time: 0.0,
            step: 0,
            dt: DtStats::default(),
            removed: 0,
            rho0: f.rho0 as f32,
            c0: c0 as f32,
            cfl: case.time.cfl,
            kernel,
            scheme,
            b: (f.rho0 * c0 * c0 / f.gamma) as f32,
            gamma: f.gamma as f32,
            grid,
            work: Work::default(),
            timers: Timers::default(),
            scratch: Scratch::default(),
            x0: Vec::with_capacity(n),
            y0: Vec::with_capacity(n),
            z0: Vec::with_capacity(n),
            v0: Vec::with_capacity(n),
            rho_start: Vec::with_capacity(n),
            gone: Vec::with_capacity(n),
            neighbours: 0.0,
            state,
        }
    }

    #[inline]
    pub fn pressure(&self, rho: f32) -> f32 {
        tait(rho, self.rho0, self.b, self.gamma)
    }

    /// Sorts the particles by cell, first removing (and counting) those outside the grid: they
    /// left the domain.
    fn sort_by_cell(&mut self) {
        fn sort(g: &mut Grid, s: &State) -> usize {
            g.sort(&s.x, &s.y, &s.z, |i| !s.is_fluid(i))
        }
        if sort(&mut self.grid, &self.state) > 0 {
            self.grid.mark_outside(&mut self.gone);
            let n = self.state.remove(&self.gone);
            self.removed += n as u64;
            let left = sort(&mut self.grid, &self.state);
            assert_eq!(left, 0, "the particles left are inside the grid");
        }
    }

    /// Sorts by cell, gathers the f32 working copy and runs the pair loop.
    pub fn evaluate(&mut self) {
        let t = self.timers.start();
        self.sort_by_cell();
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
        gather(&mut w.rho, order, |i| s.rho[i]);
        gather(&mut w.m, order, |i| s.mass[i]);
        w.fluid.resize(n, false);
        w.fluid
            .par_iter_mut()
            .enumerate()
            .with_min_len(4096)
            .for_each(|(k, f)| *f = s.is_fluid(order[k] as usize));
        gather(
            &mut w.fluid_f,
            order,
            |i| if s.is_fluid(i) { 1.0 } else { 0.0 },
        );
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
        let t = self.timers.start();
        forces::evaluate(&mut self.work, &self.grid, &self.scheme, self.dim3);
        self.timers.interactions += t.elapsed();
        self.timers.evaluations += 1;
    }

    /// Mean neighbours (of every kind) per fluid particle at the last evaluation. Boundary
    /// particles are left out: the pair loop only visits their fluid neighbours.
    pub fn mean_neighbours(&self) -> f64 {
        let (sum, count) = self
            .work
            .neighbours
            .iter()
            .zip(&self.work.fluid)
            .filter(|(_, f)| **f)
            .fold((0u64, 0u64), |(s, c), (&k, _)| (s + k as u64, c + 1));
        if count == 0 {
            0.0
        } else {
            sum as f64 / count as f64
        }
    }

    /// The time step from the forces of the last evaluation.
    fn time_step(&self) -> f64 {
        let h = self.kernel.h as f32;
        let c0 = self.c0;
        let (amax, mumax) = self
            .work
            .out
            .par_iter()
            .zip(self.work.fluid.par_iter())
            .with_min_len(4096)
            .filter(|(_, f)| **f)
            .map(|(o, _)| ((o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt(), o[4]))
            .reduce(|| (0.0f32, 0.0f32), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        let dt_f = if amax > 0.0 {
            (h / amax).sqrt() as f64
        } else {
            f64::INFINITY
        };
        let dt_cv = (h / (c0 + mumax)) as f64;
        self.cfl * dt_f.min(dt_cv)
    }

    /// One Symplectic step; `before_integration` lets effects adjust the accelerations after each
    /// force evaluation (stage 0: predictor, 1: corrector). Call it from the thread pool
    /// (`crate::on_pool`) where speed matters: from outside, each of its parallel loops hands its
    /// work over to the pool and sleeps until it is done.
    pub fn advance(
        &mut self,
        mut before_integration: impl FnMut(&mut Solver, u8),
    ) -> Result<f64, BlowUp> {
        if self.step.is_multiple_of(REORDER_INTERVAL) && !self.state.is_empty() {
            let t = self.timers.start();
            self.sort_by_cell();
            let order = std::mem::take(&mut self.grid.order);
            self.state.permute(&order, &mut self.scratch);
            self.grid.order = order;
            self.timers.neighbour_list += t.elapsed();
        }
        self.evaluate();
        before_integration(self, 0);
        let dt = self.time_step();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(self.find_blow_up().unwrap_or(BlowUp {
                step: self.step,
                time: self.time,
                particle: 0,
                quantity: format!("time step {dt}"),
            }));
        }
        let t = self.timers.start();
        self.predictor(dt);
        self.timers.integration += t.elapsed();
        self.evaluate();
        before_integration(self, 1);
        let t = self.timers.start();
        self.corrector(dt);
        self.timers.integration += t.elapsed();
        self.time += dt;
        self.step += 1;
        self.dt.min = self.dt.min.min(dt);
        self.dt.max = self.dt.max.max(dt);
        self.dt.sum += dt;
        let t = self.timers.start();
        let r = match self.find_blow_up() {
            Some(b) => Err(b),
            None => Ok(dt),
        };
        self.timers.checks += t.elapsed();
        r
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
        let rho0 = self.rho0;
        let hf = half as f32;
        let dim3 = self.dim3;
        s.par_update(|i, p| {
            let o = out[rank[i] as usize];
            if p.kind.is_boundary() {
                *p.rho = (*p.rho + hf * o[3]).max(rho0);
                return;
            }
            *p.x += half * *p.vx as f64;
            if dim3 {
                *p.y += half * *p.vy as f64;
            }
            *p.z += half * *p.vz as f64;
            *p.vx += hf * o[0];
            if dim3 {
                *p.vy += hf * o[1];
            }
            *p.vz += hf * o[2];
            *p.rho += hf * o[3];
        });
    }

    fn corrector(&mut self, dt: f64) {
        let s = &mut self.state;
        let out = &self.work.out;
        let rank = &self.grid.rank;
        let rho0 = self.rho0;
        let dtf = dt as f32;
        let dim3 = self.dim3;
        let (x0, y0, z0, v0, rs) = (&self.x0, &self.y0, &self.z0, &self.v0, &self.rho_start);
        s.par_update(|i, p| {
            let o = out[rank[i] as usize];
            // Density: rho+ = rho (2 - e) / (2 + e) with e = -Drho' / rho' dt.
            let e = -(o[3] / *p.rho) * dtf;
            let new_rho = rs[i] * (2.0 - e) / (2.0 + e);
            if p.kind.is_boundary() {
                *p.rho = new_rho.max(rho0);
                return;
            }
            *p.rho = new_rho;
            let v = v0[i];
            let nvx = v[0] + dtf * o[0];
            let nvy = if dim3 { v[1] + dtf * o[1] } else { 0.0 };
            let nvz = v[2] + dtf * o[2];
            *p.x = x0[i] + dt * 0.5 * (v[0] + nvx) as f64;
            if dim3 {
                *p.y = y0[i] + dt * 0.5 * (v[1] + nvy) as f64;
            }
            *p.z = z0[i] + dt * 0.5 * (v[2] + nvz) as f64;
            *p.vx = nvx;
            *p.vy = nvy;
            *p.vz = nvz;
        });
    }

    /// NaN or Inf, a density out of the band, or a speed over the limit.
    pub fn find_blow_up(&self) -> Option<BlowUp> {
        let s = &self.state;
        let (lo, hi) = (DENSITY_BAND.0 * self.rho0, DENSITY_BAND.1 * self.rho0);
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
                s.rho[bad], s.kind[bad], s.x[bad], s.y[bad], s.z[bad]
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
