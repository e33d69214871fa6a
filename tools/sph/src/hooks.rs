//! What effects see and may do at the step's boundaries (docs/solver.md, "Hooks").
//!
//! A step is: force evaluation at t, `before_predictor` (dt known), predictor, force evaluation
//! at t + dt/2, `before_corrector`, corrector, blow-up checks, `after_step`, then
//! `Solver::apply_changes`. During the step an effect works on a [`StepView`]: slices of the
//! particle arrays, which it can change but not resize, so the core's saved start-of-step arrays
//! stay indexed like the state. After the step it reads the solver and asks, through
//! [`Changes`], for particles to be created, removed or given another role; the solver applies
//! every change in one place between steps, together with the removal of the particles that
//! left the grid.

use crate::mdbc::GhostField;
use crate::roles::Role;
use crate::state::Particle;

/// Which force evaluation a hook follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// After the evaluation at the start of the step (time t), before the predictor.
    Predictor,
    /// After the evaluation at the predicted state (time t + dt/2), before the corrector.
    Corrector,
}

/// The particle arrays during a step: every field can change, none can grow or shrink.
pub struct StepView<'a> {
    /// Time at the start of the step [s].
    pub time: f64,
    /// This step's time step [s].
    pub dt: f64,
    pub stage: Stage,
    pub dim3: bool,
    pub x: &'a mut [f64],
    pub y: &'a mut [f64],
    pub z: &'a mut [f64],
    pub vx: &'a mut [f32],
    pub vy: &'a mut [f32],
    pub vz: &'a mut [f32],
    pub rho: &'a mut [f64],
    pub mass: &'a [f32],
    pub role: &'a [Role],
    pub id: &'a [u32],
    pub body: &'a [u16],
    /// A body's effect turns its particles' normals and surface points with it (mDBC uses them).
    pub normal: &'a mut [[f32; 3]],
    pub surface: &'a mut [[f64; 3]],
    /// The body particles' mDBC ghost fields (state index, field) where the bodies' pressure
    /// load is their surface's (effects/surface_pressure.rs); empty otherwise.
    pub ghost_fields: &'a [(u32, GhostField)],
    /// The pair loop's results in cell order, reached through `rank`.
    pub(crate) out: &'a mut [[f32; 5]],
    pub(crate) rank: &'a [u32],
}

impl StepView<'_> {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// The stage's evaluation time: t for the predictor, t + dt/2 for the corrector.
    pub fn stage_time(&self) -> f64 {
        match self.stage {
            Stage::Predictor => self.time,
            Stage::Corrector => self.time + 0.5 * self.dt,
        }
    }

    /// Particle i's acceleration from the pair loop (with gravity for fluid; for a body
    /// particle, the fluid's force on it per unit mass).
    #[inline]
    pub fn acceleration(&self, i: usize) -> [f32; 3] {
        let o = self.out[self.rank[i] as usize];
        [o[0], o[1], o[2]]
    }

    #[inline]
    pub fn set_acceleration(&mut self, i: usize, a: [f32; 3]) {
        let o = &mut self.out[self.rank[i] as usize];
        o[..3].copy_from_slice(&a);
    }

    /// Particle i's density rate of change from the pair loop.
    #[inline]
    pub fn density_rate(&self, i: usize) -> f32 {
        self.out[self.rank[i] as usize][3]
    }

    #[inline]
    pub fn set_density_rate(&mut self, i: usize, d: f32) {
        self.out[self.rank[i] as usize][3] = d;
    }

    /// The fluid's force and moment on each body, summed in f64 over its particles from the
    /// pair loop's body blocks: F_k = sum m_a a_a, M_k = sum (r_a - c_k) x m_a a_a about
    /// `centres[k]`. `loads[k]` receives body k's (force, moment); the bodies are those with an
    /// index below `centres.len()` (the case's bodies). O(N): one pass over the particles.
    pub fn body_loads(&self, centres: &[[f64; 3]], loads: &mut Vec<BodyLoad>) {
        loads.clear();
        loads.resize(centres.len(), BodyLoad::default());
        for i in 0..self.len() {
            let k = self.body[i] as usize;
            if self.role[i] != Role::Body || k >= centres.len() {
                continue;
            }
            let a = self.acceleration(i);
            let m = self.mass[i] as f64;
            let f = [m * a[0] as f64, m * a[1] as f64, m * a[2] as f64];
            let c = centres[k];
            let r = [self.x[i] - c[0], self.y[i] - c[1], self.z[i] - c[2]];
            let l = &mut loads[k];
            for d in 0..3 {
                l.force[d] += f[d];
            }
            l.moment[0] += r[1] * f[2] - r[2] * f[1];
            l.moment[1] += r[2] * f[0] - r[0] * f[2];
            l.moment[2] += r[0] * f[1] - r[1] * f[0];
        }
    }
}

/// The fluid's force [N] and moment [N m] on one body (per metre of width in 2D).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyLoad {
    pub force: [f64; 3],
    pub moment: [f64; 3],
}

/// Changes asked for after a step, applied by `Solver::apply_changes` in this order: roles,
/// removals, creations. Indices are those of the state after the step, before any change.
#[derive(Debug, Default)]
pub struct Changes {
    pub(crate) retag: Vec<(u32, Role)>,
    pub(crate) remove: Vec<u32>,
    pub(crate) add: Vec<Particle>,
}

impl Changes {
    /// Gives particle i another role (a fluid particle entering an outlet buffer, say).
    pub fn set_role(&mut self, i: usize, role: Role) {
        self.retag.push((i as u32, role));
    }

    /// Removes particle i (counted in `Solver::removed`).
    pub fn remove(&mut self, i: usize) {
        self.remove.push(i as u32);
    }

    /// Creates a particle; it gets a fresh id.
    pub fn add(&mut self, p: Particle) {
        self.add.push(p);
    }

    pub fn is_empty(&self) -> bool {
        self.retag.is_empty() && self.remove.is_empty() && self.add.is_empty()
    }

    pub(crate) fn clear(&mut self) {
        self.retag.clear();
        self.remove.clear();
        self.add.clear();
    }
}
