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
    /// The pair loop's results in cell order, reached through `rank`.
    pub(crate) out: &'a mut [[f32; 5]],
    pub(crate) rank: &'a [u32],
    /// The inverse of `rank`: the particle whose results are at each place of `out`.
    pub(crate) order: &'a [u32],
}

/// What a parallel hook reads of one particle: position, velocity, role.
#[derive(Debug, Clone, Copy)]
pub struct ParticleAt {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub v: [f32; 3],
    pub role: Role,
}

/// Particles per rayon task in the hooks' parallel passes: a pass does little per particle.
const HOOK_MIN_LEN: usize = 2048;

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

    /// Sets each particle's velocity to what `f(i, particle)` returns (None: unchanged), over
    /// the particles in parallel. Every particle's update reads only its own values, so the
    /// result is the same on any number of threads as in a serial loop.
    pub fn par_set_velocity(&mut self, f: impl Fn(usize, ParticleAt) -> Option<[f32; 3]> + Sync) {
        use rayon::prelude::*;
        let (x, y, z, role) = (&*self.x, &*self.y, &*self.z, self.role);
        (&mut *self.vx, &mut *self.vy, &mut *self.vz)
            .into_par_iter()
            .enumerate()
            .with_min_len(HOOK_MIN_LEN)
            .for_each(|(i, (vx, vy, vz))| {
                let p = ParticleAt {
                    x: x[i],
                    y: y[i],
                    z: z[i],
                    v: [*vx, *vy, *vz],
                    role: role[i],
                };
                if let Some(v) = f(i, p) {
                    (*vx, *vy, *vz) = (v[0], v[1], v[2]);
                }
            });
    }

    /// Adds what `f(i, particle)` returns (None: nothing) to each particle's acceleration, over
    /// the pair loop's results in parallel (in their cell order, each place's particle found
    /// through `order`); as `par_set_velocity`, the same on any number of threads.
    pub fn par_add_acceleration(
        &mut self,
        f: impl Fn(usize, ParticleAt) -> Option<[f32; 3]> + Sync,
    ) {
        use rayon::prelude::*;
        let (x, y, z, role) = (&*self.x, &*self.y, &*self.z, self.role);
        let (vx, vy, vz, order) = (&*self.vx, &*self.vy, &*self.vz, self.order);
        debug_assert_eq!(order.len(), self.out.len());
        self.out
            .par_iter_mut()
            .enumerate()
            .with_min_len(HOOK_MIN_LEN)
            .for_each(|(j, o)| {
                let i = order[j] as usize;
                let p = ParticleAt {
                    x: x[i],
                    y: y[i],
                    z: z[i],
                    v: [vx[i], vy[i], vz[i]],
                    role: role[i],
                };
                if let Some(a) = f(i, p) {
                    for d in 0..3 {
                        o[d] += a[d];
                    }
                }
            });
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

#[cfg(test)]
mod tests {
    use super::*;

    /// n particles whose results sit in `out` in a scrambled order (rank a permutation, order
    /// its inverse), as after particles moved between sorts.
    struct Arrays {
        x: Vec<f64>,
        y: Vec<f64>,
        z: Vec<f64>,
        vx: Vec<f32>,
        vy: Vec<f32>,
        vz: Vec<f32>,
        rho: Vec<f64>,
        mass: Vec<f32>,
        role: Vec<Role>,
        id: Vec<u32>,
        body: Vec<u16>,
        normal: Vec<[f32; 3]>,
        surface: Vec<[f64; 3]>,
        out: Vec<[f32; 5]>,
        rank: Vec<u32>,
        order: Vec<u32>,
    }

    impl Arrays {
        fn new(n: usize) -> Arrays {
            // A permutation far from the identity: i -> (7919 i + 13) mod n, n prime to 7919.
            let rank: Vec<u32> = (0..n).map(|i| ((7919 * i + 13) % n) as u32).collect();
            let mut order = vec![0; n];
            for (i, &r) in rank.iter().enumerate() {
                order[r as usize] = i as u32;
            }
            let f = |i: usize, k: f64| ((i as f64 * k).sin() * 3.0) as f32;
            Arrays {
                x: (0..n).map(|i| i as f64 * 0.01).collect(),
                y: vec![0.0; n],
                z: (0..n).map(|i| -(i as f64 * 0.003)).collect(),
                vx: (0..n).map(|i| f(i, 0.7)).collect(),
                vy: (0..n).map(|i| f(i, 1.3)).collect(),
                vz: (0..n).map(|i| f(i, 2.1)).collect(),
                rho: vec![1000.0; n],
                mass: vec![1.0; n],
                role: (0..n)
                    .map(|i| if i % 5 == 0 { Role::Wall } else { Role::Fluid })
                    .collect(),
                id: (0..n as u32).collect(),
                body: vec![0; n],
                normal: vec![[0.0; 3]; n],
                surface: vec![[0.0; 3]; n],
                out: (0..n)
                    .map(|j| [f(j, 0.3), f(j, 0.5), f(j, 0.9), 0.0, 0.0])
                    .collect(),
                rank,
                order,
            }
        }

        fn view(&mut self) -> StepView<'_> {
            StepView {
                time: 0.0,
                dt: 1e-4,
                stage: Stage::Predictor,
                dim3: true,
                x: &mut self.x,
                y: &mut self.y,
                z: &mut self.z,
                vx: &mut self.vx,
                vy: &mut self.vy,
                vz: &mut self.vz,
                rho: &mut self.rho,
                mass: &self.mass,
                role: &self.role,
                id: &self.id,
                body: &self.body,
                normal: &mut self.normal,
                surface: &mut self.surface,
                out: &mut self.out,
                rank: &self.rank,
                order: &self.order,
            }
        }
    }

    /// A drag on the fluid only, depending on the particle's own position and velocity.
    fn drag(_: usize, p: ParticleAt) -> Option<[f32; 3]> {
        (p.role == Role::Fluid && p.x > 0.2).then(|| {
            let k = (p.x - 0.2) as f32;
            [-k * p.v[0], -k * p.v[1], -k * p.v[2]]
        })
    }

    #[test]
    fn parallel_hooks_reach_each_particles_own_results_on_any_number_of_threads() {
        let n = 20_000;
        for threads in [1, 2, 5] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut a = Arrays::new(n);
            let before = a.out.clone();
            pool.install(|| a.view().par_add_acceleration(drag));
            // The serial reference, through rank: particle i's results are at out[rank[i]].
            for i in 0..n {
                let j = a.rank[i] as usize;
                let p = ParticleAt {
                    x: a.x[i],
                    y: a.y[i],
                    z: a.z[i],
                    v: [a.vx[i], a.vy[i], a.vz[i]],
                    role: a.role[i],
                };
                let mut want = before[j];
                if let Some(d) = drag(i, p) {
                    for k in 0..3 {
                        want[k] = before[j][k] + d[k];
                    }
                }
                assert_eq!(a.out[j], want, "particle {i} on {threads} threads");
            }
            // Velocities: set where asked, left bit for bit elsewhere.
            let old = (a.vx.clone(), a.vy.clone(), a.vz.clone());
            pool.install(|| {
                a.view().par_set_velocity(|i, p| {
                    (p.role == Role::Fluid).then(|| [p.v[0] + i as f32, p.v[1], -p.v[2]])
                })
            });
            for i in 0..n {
                let want = if a.role[i] == Role::Fluid {
                    [old.0[i] + i as f32, old.1[i], -old.2[i]]
                } else {
                    [old.0[i], old.1[i], old.2[i]]
                };
                assert_eq!([a.vx[i], a.vy[i], a.vz[i]], want, "particle {i}");
            }
        }
    }
}
