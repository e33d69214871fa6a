//! Particle state, structure of arrays, with each particle's static data (role, body, normal,
//! surface point, id) carried beside its integrated fields through reordering, removal and
//! creation.
//!
//! Precision: positions, density and time are f64.
//! - Positions: in a 10 m flume a step moves a particle by v dt ~ 4 m/s x 1e-4 s = 4e-4 m, while
//!   an f32 position at x = 10 m resolves only 1e-6 m: each step would round the displacement by
//!   up to 0.25 %, a bias that accumulates over 1e5 steps (test
//!   `positions_keep_a_long_carry_exact` in tests/integration.rs).
//! - Density: a wave changes it by a few 1e-8 relative per step (rho g a / c0^2 over a quarter
//!   period of thousands of steps), below the half ulp of an f32 density near 1000 (3e-8
//!   relative): in f32 the change is rounded away every step. In f64 it is kept (test
//!   `a_slow_compression_is_integrated_without_loss`).
//!
//! Velocities, masses and forces are f32: their per-step changes are resolved, and pair sums of
//! ~100 terms lose under 1e-5 relative. The pair loops work on f32 copies of positions (relative
//! to the grid corner, where only differences of nearby particles matter) and density.

use crate::roles::Role;
use flume_schema::particles::{NO_BODY, ParticleKind, ParticleSet};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub vx: Vec<f32>,
    pub vy: Vec<f32>,
    pub vz: Vec<f32>,
    pub rho: Vec<f64>,
    pub mass: Vec<f32>,
    pub role: Vec<Role>,
    /// Identity: the index in the particle file for the particles it had, then fresh numbers from
    /// `next_id` for the particles created during the run. Kept through reordering and removal.
    pub id: Vec<u32>,
    /// Body index (into the case's bodies) or NO_BODY.
    pub body: Vec<u16>,
    /// Solid particles: unit normal of the boundary into the fluid (zero for the fluid phase).
    pub normal: Vec<[f32; 3]>,
    /// Solid particles: nearest point of the boundary surface (the position for the fluid phase).
    pub surface: Vec<[f64; 3]>,
    /// The id the next created particle gets.
    pub next_id: u32,
    /// The Verlet integrator's step before (solver.rs), indexed like the state; empty under
    /// the Symplectic. A checkpoint leaves it out: a resumed Verlet run's first step is one of
    /// its first-order steps.
    #[serde(skip)]
    pub prev: Previous,
}

/// Velocity and density one step back (Verlet's v- and rho-).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Previous {
    pub vx: Vec<f32>,
    pub vy: Vec<f32>,
    pub vz: Vec<f32>,
    pub rho: Vec<f64>,
}

impl Previous {
    pub fn len(&self) -> usize {
        self.vx.len()
    }

    pub fn is_empty(&self) -> bool {
        self.vx.is_empty()
    }

    pub fn clear(&mut self) {
        self.vx.clear();
        self.vy.clear();
        self.vz.clear();
        self.rho.clear();
    }
}

/// One particle, for creation (`Changes::add`) and for reading a particle whole.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Particle {
    pub position: [f64; 3],
    pub velocity: [f32; 3],
    pub rho: f64,
    pub mass: f32,
    pub role: Role,
    pub body: u16,
    pub normal: [f32; 3],
    pub surface: [f64; 3],
}

impl Particle {
    /// A fluid-phase particle of the given role (no body, no normal).
    pub fn fluid(role: Role, position: [f64; 3], velocity: [f32; 3], rho: f64, mass: f32) -> Self {
        Particle {
            position,
            velocity,
            rho,
            mass,
            role,
            body: NO_BODY,
            normal: [0.0; 3],
            surface: position,
        }
    }
}

/// A description of the state's layout, part of the checkpoint's fingerprint: a checkpoint of
/// another layout is refused, never decoded into the wrong fields.
pub const LAYOUT: &str = "x,y,z:f64 vx,vy,vz:f32 rho:f64 mass:f32 role:u8 id:u32 body:u16 normal:3xf32 surface:3xf64 next_id:u32";

impl State {
    pub fn from_particles(p: &ParticleSet) -> State {
        State {
            x: p.position.iter().map(|v| v[0]).collect(),
            y: p.position.iter().map(|v| v[1]).collect(),
            z: p.position.iter().map(|v| v[2]).collect(),
            vx: p.velocity.iter().map(|v| v[0] as f32).collect(),
            vy: p.velocity.iter().map(|v| v[1] as f32).collect(),
            vz: p.velocity.iter().map(|v| v[2] as f32).collect(),
            rho: p.density.clone(),
            mass: p.mass.iter().map(|&v| v as f32).collect(),
            role: p.kind.iter().map(|&k| Role::from_kind(k)).collect(),
            id: (0..p.len() as u32).collect(),
            body: p.body.clone(),
            normal: p.normal.iter().map(|n| n.map(|c| c as f32)).collect(),
            surface: p.surface.clone(),
            next_id: p.len() as u32,
            prev: Previous::default(),
        }
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Integrated by the fluid equations.
    #[inline]
    pub fn is_fluid(&self, i: usize) -> bool {
        self.role[i].is_fluid()
    }

    /// The particle file's kind of particle i.
    pub fn kind(&self, i: usize) -> ParticleKind {
        self.role[i].kind()
    }

    /// How many particles have role `r`.
    pub fn count(&self, r: Role) -> usize {
        self.role.iter().filter(|&&q| q == r).count()
    }

    /// Total mass, summed in f64 in index order.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().map(|&m| m as f64).sum()
    }

    /// Mass of the fluid particles, summed in f64 in index order.
    pub fn fluid_mass(&self) -> f64 {
        self.role
            .iter()
            .zip(&self.mass)
            .filter(|(r, _)| r.is_fluid())
            .map(|(_, &m)| m as f64)
            .sum()
    }

    pub fn particle(&self, i: usize) -> Particle {
        Particle {
            position: [self.x[i], self.y[i], self.z[i]],
            velocity: [self.vx[i], self.vy[i], self.vz[i]],
            rho: self.rho[i],
            mass: self.mass[i],
            role: self.role[i],
            body: self.body[i],
            normal: self.normal[i],
            surface: self.surface[i],
        }
    }

    /// Updates every particle in parallel through `f(index, particle)`.
    pub fn par_update(&mut self, f: impl Fn(usize, ParticleMut<'_>) + Sync + Send) {
        use rayon::prelude::*;
        (
            &mut self.x,
            &mut self.y,
            &mut self.z,
            &mut self.vx,
            &mut self.vy,
            &mut self.vz,
            &mut self.rho,
        )
            .into_par_iter()
            .zip(self.role.par_iter().zip(self.body.par_iter()))
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, ((x, y, z, vx, vy, vz, rho), (&role, &body)))| {
                f(
                    i,
                    ParticleMut {
                        x,
                        y,
                        z,
                        vx,
                        vy,
                        vz,
                        rho,
                        role,
                        body,
                    },
                )
            });
    }

    /// Applies a permutation: new particle s is old particle perm[s]. `scratch` avoids allocation.
    pub fn permute(&mut self, perm: &[u32], scratch: &mut Scratch) {
        fn apply<T: Copy>(v: &mut Vec<T>, perm: &[u32], tmp: &mut Vec<T>) {
            tmp.clear();
            tmp.extend(perm.iter().map(|&i| v[i as usize]));
            std::mem::swap(v, tmp);
        }
        apply(&mut self.x, perm, &mut scratch.f64a);
        apply(&mut self.y, perm, &mut scratch.f64a);
        apply(&mut self.z, perm, &mut scratch.f64a);
        apply(&mut self.vx, perm, &mut scratch.f32a);
        apply(&mut self.vy, perm, &mut scratch.f32a);
        apply(&mut self.vz, perm, &mut scratch.f32a);
        apply(&mut self.rho, perm, &mut scratch.f64a);
        apply(&mut self.mass, perm, &mut scratch.f32a);
        apply(&mut self.role, perm, &mut scratch.roles);
        apply(&mut self.id, perm, &mut scratch.u32a);
        apply(&mut self.body, perm, &mut scratch.u16a);
        apply(&mut self.normal, perm, &mut scratch.f32x3);
        apply(&mut self.surface, perm, &mut scratch.f64x3);
        let p = &mut self.prev;
        if !p.is_empty() {
            apply(&mut p.vx, perm, &mut scratch.f32a);
            apply(&mut p.vy, perm, &mut scratch.f32a);
            apply(&mut p.vz, perm, &mut scratch.f32a);
            apply(&mut p.rho, perm, &mut scratch.f64a);
        }
    }

    /// Removes the particles for which `gone` is true, keeping the order of the others. Only
    /// between steps (`Solver::apply_changes`): mid-step, saved arrays are indexed like the state.
    pub(crate) fn remove(&mut self, gone: &[bool]) -> usize {
        fn keep<T: Copy>(v: &mut Vec<T>, gone: &[bool]) {
            let mut w = 0;
            for r in 0..v.len() {
                if !gone[r] {
                    v[w] = v[r];
                    w += 1;
                }
            }
            v.truncate(w);
        }
        let before = self.len();
        keep(&mut self.x, gone);
        keep(&mut self.y, gone);
        keep(&mut self.z, gone);
        keep(&mut self.vx, gone);
        keep(&mut self.vy, gone);
        keep(&mut self.vz, gone);
        keep(&mut self.rho, gone);
        keep(&mut self.mass, gone);
        keep(&mut self.role, gone);
        keep(&mut self.id, gone);
        keep(&mut self.body, gone);
        keep(&mut self.normal, gone);
        keep(&mut self.surface, gone);
        let p = &mut self.prev;
        if !p.is_empty() {
            keep(&mut p.vx, gone);
            keep(&mut p.vy, gone);
            keep(&mut p.vz, gone);
            keep(&mut p.rho, gone);
        }
        before - self.len()
    }

    /// Appends a particle with a fresh id (returned). Only between steps.
    pub(crate) fn push(&mut self, p: &Particle) -> u32 {
        let id = self.next_id;
        self.next_id = self
            .next_id
            .checked_add(1)
            .expect("fewer than 2^32 particles created in one run");
        self.x.push(p.position[0]);
        self.y.push(p.position[1]);
        self.z.push(p.position[2]);
        self.vx.push(p.velocity[0]);
        self.vy.push(p.velocity[1]);
        self.vz.push(p.velocity[2]);
        self.rho.push(p.rho);
        self.mass.push(p.mass);
        self.role.push(p.role);
        self.id.push(id);
        self.body.push(p.body);
        self.normal.push(p.normal);
        self.surface.push(p.surface);
        // A new particle's step before is its own state (its first Verlet step leapfrogs from
        // where it was created).
        let q = &mut self.prev;
        if !q.is_empty() {
            q.vx.push(p.velocity[0]);
            q.vy.push(p.velocity[1]);
            q.vz.push(p.velocity[2]);
            q.rho.push(p.rho);
        }
        id
    }

    /// Every array has one entry per particle.
    pub fn consistent(&self) -> bool {
        let n = self.len();
        [
            self.y.len(),
            self.z.len(),
            self.vx.len(),
            self.vy.len(),
            self.vz.len(),
            self.rho.len(),
            self.mass.len(),
            self.role.len(),
            self.id.len(),
            self.body.len(),
            self.normal.len(),
            self.surface.len(),
        ]
        .iter()
        .all(|&l| l == n)
            && (self.prev.is_empty()
                || [
                    self.prev.vx.len(),
                    self.prev.vy.len(),
                    self.prev.vz.len(),
                    self.prev.rho.len(),
                ]
                .iter()
                .all(|&l| l == n))
    }
}

/// One particle's integrated fields, for `State::par_update`.
pub struct ParticleMut<'a> {
    pub x: &'a mut f64,
    pub y: &'a mut f64,
    pub z: &'a mut f64,
    pub vx: &'a mut f32,
    pub vy: &'a mut f32,
    pub vz: &'a mut f32,
    pub rho: &'a mut f64,
    pub role: Role,
    pub body: u16,
}

/// Reusable buffers for reordering (sized once, reused every time).
#[derive(Default)]
pub struct Scratch {
    pub f64a: Vec<f64>,
    pub f32a: Vec<f32>,
    pub roles: Vec<Role>,
    pub u32a: Vec<u32>,
    pub u16a: Vec<u16>,
    pub f32x3: Vec<[f32; 3]>,
    pub f64x3: Vec<[f64; 3]>,
}
