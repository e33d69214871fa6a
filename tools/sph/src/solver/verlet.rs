//! The Verlet integrator (Monaghan 1989; DualSPHysics's default): one force evaluation a step
//! where the Symplectic takes two, so about half the pair loops for the same CFL time step.
//!
//!   r+ = r + dt v + dt^2 / 2 a,   v+ = v- + 2 dt a,   rho+ = rho- + 2 dt Drho   (a, Drho at t)
//!
//! v- and rho- are the step before (`State::prev`). The leapfrog's even and odd steps form two
//! chains that only the forces couple; every `verlet_steps` steps (and on the first step, and
//! the first after a resume or wherever the step before is unknown) a first-order step
//! v+ = v + dt a, rho+ = rho + dt Drho ties them back together, as DualSPHysics does every
//! VerletSteps (40). dt varies from step to step as under the Symplectic; the leapfrog takes the
//! step's own dt on both sides, as DualSPHysics does.
//!
//! What the effects change in v at t (relaxation zones blend it to the wave's, open boundaries
//! set the buffers', hooks.rs) must reach both chains, or the step before would undo half of
//! it: `verlet_prepare` holds the step before as a difference from v before the hooks run, and
//! the step adds the difference back to v after them.
//!
//! Walls and bodies under DBC take their density the same way, clamped at rho0 from below;
//! mDBC's particles get theirs from the ghosts at every evaluation; buffers move with the
//! velocity their effect set for t + dt/2; bodies are moved by their effect.

use super::{Solver, move_by};
use crate::roles::Role;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

impl Solver {
    /// Before the hooks: whether this step is a first-order one, and (where it is not) the step
    /// before made a difference from the velocity now.
    pub(super) fn verlet_prepare(&mut self) -> bool {
        let s = &mut self.state;
        let n = s.len();
        // `State::consistent`: the step before's arrays are all empty or all of the state's length.
        let known = s.prev.len() == n;
        if !known {
            let p = &mut s.prev;
            p.clear();
            p.vx.resize(n, 0.0);
            p.vy.resize(n, 0.0);
            p.vz.resize(n, 0.0);
            p.rho.resize(n, 0.0);
        }
        let first_order = !known || self.step.is_multiple_of(self.verlet_steps.max(1) as u64);
        if !first_order {
            let p = &mut s.prev;
            for (pv, v) in [(&mut p.vx, &s.vx), (&mut p.vy, &s.vy), (&mut p.vz, &s.vz)] {
                pv.par_iter_mut()
                    .zip(v.par_iter())
                    .with_min_len(4096)
                    .for_each(|(pv, &v)| *pv -= v);
            }
        }
        first_order
    }

    /// The step itself, after the hooks (the forces of the step's one evaluation, at t).
    pub(super) fn verlet(&mut self, dt: f64, first_order: bool) {
        let out = &self.work.out;
        let rank = &self.grid.rank;
        let grid = &self.grid;
        let rho0 = self.rho0 as f64;
        let dim3 = self.dim3;
        let mdbc = self.mdbc.as_ref();
        // The velocity's and density's step: dt from v and rho now, 2 dt from the step before.
        let from_prev = !first_order;
        let kr = if first_order { dt } else { 2.0 * dt };
        let kv = kr as f32;
        let escaped = AtomicUsize::new(0);
        let s = &mut self.state;
        let p = &mut s.prev;
        (
            &mut s.x, &mut s.y, &mut s.z, &mut s.vx, &mut s.vy, &mut s.vz, &mut s.rho, &mut p.vx,
            &mut p.vy, &mut p.vz, &mut p.rho,
        )
            .into_par_iter()
            .zip(s.role.par_iter().zip(s.body.par_iter()))
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, (f, (&role, &body)))| {
                let (x, y, z, vx, vy, vz, rho, pvx, pvy, pvz, prho) = f;
                let o = out[rank[i] as usize];
                let v = [*vx, *vy, *vz];
                // The step before's velocity, a difference from v (verlet_prepare).
                let d = [*pvx, *pvy, *pvz];
                [*pvx, *pvy, *pvz] = v;
                let rho_before = std::mem::replace(prho, *rho);
                let rho_from = if from_prev { rho_before } else { *rho };
                match role {
                    Role::Wall | Role::Body if mdbc.is_some_and(|m| m.covers(role, body)) => {
                        return;
                    }
                    Role::Wall | Role::Body => {
                        *rho = (rho_from + kr * o[3] as f64).max(rho0);
                        return;
                    }
                    Role::InletBuffer | Role::OutletBuffer | Role::LevelBuffer => {
                        move_by(x, y, z, v, dt, dim3);
                    }
                    Role::Fluid => {
                        let half_dt2 = 0.5 * dt * dt;
                        *x += dt * v[0] as f64 + half_dt2 * o[0] as f64;
                        *z += dt * v[2] as f64 + half_dt2 * o[2] as f64;
                        let base = |k: usize| if from_prev { v[k] + d[k] } else { v[k] };
                        *vx = base(0) + kv * o[0];
                        *vz = base(2) + kv * o[2];
                        if dim3 {
                            *y += dt * v[1] as f64 + half_dt2 * o[1] as f64;
                            *vy = base(1) + kv * o[1];
                        }
                        *rho = rho_from + kr * o[3] as f64;
                    }
                }
                if !grid.contains([*x, *y, *z]) {
                    escaped.fetch_add(1, Ordering::Relaxed);
                }
            });
        self.escaped = escaped.into_inner();
    }
}
