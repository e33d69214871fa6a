//! Particle state, structure of arrays.
//!
//! Precision: positions and time are f64. In a 10 m flume a step moves a particle by
//! v dt ~ 4 m/s x 1e-4 s = 4e-4 m, while an f32 position at x = 10 m resolves only 1e-6 m: each
//! step would round the displacement by up to 0.25 %, a bias that accumulates over 1e5 steps
//! (test `f32_positions_drift_in_a_long_flume`). Velocities, densities and forces are f32: their
//! per-step changes are resolved (density ulp 6e-5 kg/m^3 against rho g dp changes of 0.1) and
//! pair sums of ~100 terms lose under 1e-5 relative. The pair loops work on f32 copies of the
//! positions, where only differences of nearby particles matter.

use flume_schema::particles::{ParticleKind, ParticleSet};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub vx: Vec<f32>,
    pub vy: Vec<f32>,
    pub vz: Vec<f32>,
    pub rho: Vec<f32>,
    pub mass: Vec<f32>,
    pub kind: Vec<ParticleKind>,
    /// Original index in the particle file, kept through reordering and removal.
    pub id: Vec<u32>,
}

impl State {
    pub fn from_particles(p: &ParticleSet) -> State {
        State {
            x: p.position.iter().map(|v| v[0]).collect(),
            y: p.position.iter().map(|v| v[1]).collect(),
            z: p.position.iter().map(|v| v[2]).collect(),
            vx: p.velocity.iter().map(|v| v[0] as f32).collect(),
            vy: p.velocity.iter().map(|v| v[1] as f32).collect(),
            vz: p.velocity.iter().map(|v| v[2] as f32).collect(),
            rho: p.density.iter().map(|&v| v as f32).collect(),
            mass: p.mass.iter().map(|&v| v as f32).collect(),
            kind: p.kind.clone(),
            id: (0..p.len() as u32).collect(),
        }
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    pub fn is_fluid(&self, i: usize) -> bool {
        !self.kind[i].is_boundary()
    }

    /// Total mass, summed in f64 in index order.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().map(|&m| m as f64).sum()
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
            .zip(self.kind.par_iter())
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, ((x, y, z, vx, vy, vz, rho), &kind))| {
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
                        kind,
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
        apply(&mut self.rho, perm, &mut scratch.f32a);
        apply(&mut self.mass, perm, &mut scratch.f32a);
        apply(&mut self.kind, perm, &mut scratch.kinds);
        apply(&mut self.id, perm, &mut scratch.u32a);
    }

    /// Removes the particles for which `gone` is true, keeping the order of the others.
    pub fn remove(&mut self, gone: &[bool]) -> usize {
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
        keep(&mut self.kind, gone);
        keep(&mut self.id, gone);
        before - self.len()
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
    pub rho: &'a mut f32,
    pub kind: ParticleKind,
}

/// Reusable buffers for reordering (sized once, reused every time).
#[derive(Default)]
pub struct Scratch {
    pub f64a: Vec<f64>,
    pub f32a: Vec<f32>,
    pub kinds: Vec<ParticleKind>,
    pub u32a: Vec<u32>,
}

#[cfg(test)]
mod tests {
    #[test]
    fn f32_positions_drift_in_a_long_flume() {
        // A particle carried at 3.5 m/s with dt = 1.2e-4 s from x = 9 m for 1e5 steps (12 s).
        let (v, dt, n) = (3.5f64, 1.2e-4f64, 100_000);
        let (mut x64, mut x32) = (9.0f64, 9.0f32);
        for _ in 0..n {
            x64 += v * dt;
            x32 += (v * dt) as f32;
        }
        let exact = 9.0 + v * dt * n as f64;
        assert!((x64 - exact).abs() < 1e-9, "f64 keeps the position");
        // f32 is off by far more than a particle spacing's 1e-3 tolerance would allow.
        assert!(
            (x32 as f64 - exact).abs() > 1e-2,
            "f32 drift {}",
            x32 as f64 - exact
        );
    }
}
