//! The stability checks of a case's `[checks]` (issue "Hard cases stay stable"): invariants
//! verified every `checks.interval` on top of the core's every-step checks (finite positions and
//! velocities, density within [`DENSITY_BAND`](crate::solver::DENSITY_BAND) of rho0, speed
//! under c0; solver.rs). A failed check stops the run as a blow-up does: the check, the step,
//! a particle and the quantity, a snapshot, exit code 3.
//!
//! - **count**: the particles now are those at the start plus those created (the id counter)
//!   minus those removed, exactly (integers).
//! - **mass**: the total mass now equals the start's plus the mass created minus the mass
//!   removed (the core's ledger, solver.rs), to 1e-9 of the total: the sums are of f32 masses in
//!   f64, in a different order, so bitwise equality is not owed, but a particle made or lost
//!   without account changes the total by 1e-6 of it or more at any useful resolution.
//! - **effects**: each effect's own invariant (the open boundaries' balance of particles
//!   created, converted and removed against the mass in the domain, to the same 1e-9).
//! - **lost**: fluid particles that left the domain other than by an outlet's removal, at most
//!   `checks.lost` (0 by default: a closed tank that leaks has a wall too thin for its kernel).
//! - **count band** (optional): the fluid phase's count within `count_band` of its start (an
//!   open flume that does not fill up or drain).
//! - **energy** (optional, closed scenes only; the case refuses it with an inlet, an outlet, a
//!   relaxation zone or a prescribed motion): the fluid's kinetic, potential and elastic (Tait)
//!   energy plus the bodies' kinetic and potential energy (potentials from the domain's floor)
//!   never above the start's by more than `energy_tolerance` of the energy the scene can give up:
//!   the start's less that of its fluid settled flat over the domain's floor. Nothing feeds a
//!   closed scene, the viscosity and the density diffusion only dissipate, so a rise is
//!   numerical; the default 1 % covers what the walls store and give back (DBC walls compress
//!   like the fluid and are not counted): the stability scenes rise by 0.01 % of it at most
//!   (docs/validation.md). Measured against the whole start energy instead, a tank's still water
//!   would hide a body's instability: its hydrostatic energy is hundreds of times a drop's. The
//!   energy to give up is taken as at least 0.1 % of the start's (a still tank has none, and its
//!   lattice's start-up moves some 1e-5 of its energy between kinds).
//!
//! Every check writes a row of `checks.csv`. The sums are over fixed chunks, each summed in
//! order, so a run and its resume write the same bits.

use crate::effects::{Effect, EffectState, Table};
use crate::roles::Role;
use crate::solver::{BlowUp, Solver};
use flume_schema::Case;
use rayon::prelude::*;
use std::cmp::Ordering;

const CHUNK: usize = 4096;
/// Relative tolerance of the mass balances (see the module's note).
pub const MASS_TOLERANCE: f64 = 1e-9;

pub struct Checks {
    interval: f64,
    next: f64,
    gravity: f64,
    /// The height the potential energy is measured from: the domain's bottom.
    z_ref: f64,
    energy: Option<f64>,
    count_band: Option<f64>,
    lost_allowed: u64,
    /// At the start: all particles, the fluid phase, the id counter, the mass and the energy.
    n0: usize,
    fluid0: usize,
    ids0: u32,
    mass0: f64,
    energy0: f64,
    /// The energy the scene can give up (see the module's note).
    energy_free: f64,
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

/// Sum of `f(i)` over `0..n` by fixed chunks, each summed in order (deterministic bits).
fn chunked_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let parts: Vec<f64> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum())
        .collect();
    parts.iter().sum()
}

/// Tait's elastic energy per unit mass, e(rho) = int_rho0^rho p / r^2 dr for
/// p = B ((r / rho0)^gamma - 1), that is B / rho0 [(q^(gamma-1) - 1) / (gamma - 1) + 1 / q - 1]
/// with q = rho / rho0: zero at rho0 and positive on both sides of it.
pub fn elastic_energy(rho: f64, rho0: f64, b: f64, gamma: f64) -> f64 {
    let q = rho / rho0;
    b / rho0 * ((q.powf(gamma - 1.0) - 1.0) / (gamma - 1.0) + 1.0 / q - 1.0)
}

/// The fluid's kinetic, potential (from `z_ref`) and elastic energy [J, or J/m in 2D].
pub fn fluid_energy(s: &Solver, gravity: f64, z_ref: f64) -> f64 {
    let st = &s.state;
    let (rho0, b, gamma) = (s.rho0 as f64, s.b as f64, s.gamma as f64);
    chunked_sum(st.len(), |i| {
        if st.role[i] != Role::Fluid {
            return 0.0;
        }
        let v2 = (st.vx[i] * st.vx[i] + st.vy[i] * st.vy[i] + st.vz[i] * st.vz[i]) as f64;
        st.mass[i] as f64
            * (0.5 * v2 + gravity * (st.z[i] - z_ref) + elastic_energy(st.rho[i], rho0, b, gamma))
    })
}

impl Checks {
    /// The checks of `case`, None without `[checks]`. Made from the run's initial state (before a
    /// resume replaces it), which is where the balances start.
    pub fn new(case: &Case, solver: &Solver, effects: &[Box<dyn Effect>]) -> Option<Checks> {
        let c = case.checks.as_ref()?;
        let s = &solver.state;
        let gravity = case.fluid.gravity;
        let z_ref = case.domain.z[0];
        let mut header: Vec<String> = [
            "time_s",
            "particles",
            "fluid_phase",
            "created",
            "removed",
            "lost",
            "mass_kg",
            "mass_expected_kg",
        ]
        .map(String::from)
        .to_vec();
        if c.energy {
            header.extend(["energy_j", "energy_bound_j"].map(String::from));
        }
        let mut checks = Checks {
            interval: c.interval,
            next: 0.0,
            gravity,
            z_ref,
            energy: c.energy.then_some(c.energy_tolerance),
            count_band: c.count_band,
            lost_allowed: c.lost,
            n0: s.len(),
            fluid0: fluid_phase(solver),
            ids0: s.next_id,
            mass0: s.total_mass(),
            energy0: 0.0,
            energy_free: 0.0,
            header,
            rows: Vec::new(),
        };
        checks.energy0 = checks.energy_now(solver, effects);
        // The fluid settled flat: its volume at rho0 spread over the floor, its centre at half
        // that depth.
        let fluid_mass = s.fluid_mass();
        let d = &case.domain;
        let floor = (d.x[1] - d.x[0]) * d.y.map_or(1.0, |y| y[1] - y[0]);
        let depth = fluid_mass / case.fluid.rho0 / floor;
        // At least 0.1 % of the start's: a still tank can give up nothing, and its lattice's
        // start-up moves some 1e-5 of its energy between kinds (measured in the scenes).
        checks.energy_free =
            (checks.energy0 - fluid_mass * gravity * depth / 2.0).max(1e-3 * checks.energy0);
        Some(checks)
    }

    fn energy_now(&self, solver: &Solver, effects: &[Box<dyn Effect>]) -> f64 {
        fluid_energy(solver, self.gravity, self.z_ref)
            + effects.iter().map(|e| e.energy(self.z_ref)).sum::<f64>()
    }

    /// Checks the state if a check is due (always at the start and at the run's end when asked
    /// with `force`), and records a row.
    pub fn sample(
        &mut self,
        solver: &Solver,
        effects: &[Box<dyn Effect>],
        force: bool,
    ) -> Result<(), BlowUp> {
        if !force && solver.time + 1e-12 < self.next {
            return Ok(());
        }
        self.next = if self.interval > 0.0 {
            crate::output::next_multiple(solver.time, self.interval)
        } else {
            f64::NEG_INFINITY // every step
        };
        let s = &solver.state;
        let fail = |check: &str, particle: Option<u32>, quantity: String| BlowUp {
            step: solver.step,
            time: solver.time,
            particle: particle.unwrap_or_else(|| fastest(solver)),
            quantity: format!("check {check}: {quantity}"),
        };
        let created = s.next_id.saturating_sub(self.ids0) as i64;
        let n = s.len();
        // Signed: a broken account must fail the check, not overflow.
        let expected_n = self.n0 as i64 + created - solver.removed as i64;
        let mass = s.total_mass();
        let l = &solver.ledger;
        let expected_m = self.mass0 + l.mass_created - l.mass_removed;
        let fluid = fluid_phase(solver);
        let mut row = vec![
            solver.time,
            n as f64,
            fluid as f64,
            created as f64,
            solver.removed as f64,
            l.lost as f64,
            mass,
            expected_m,
        ];
        let energy = self.energy.map(|tol| {
            let e = self.energy_now(solver, effects);
            let bound = self.energy0 + tol * self.energy_free;
            row.extend([e, bound]);
            (e, bound)
        });
        self.rows.push(row);
        if n as i64 != expected_n {
            return Err(fail(
                "count",
                None,
                format!(
                    "{n} particles, but {} at the start + {created} created - {} removed = {expected_n}",
                    self.n0, solver.removed
                ),
            ));
        }
        if (mass - expected_m).abs() > MASS_TOLERANCE * self.mass0.max(expected_m) {
            return Err(fail(
                "mass",
                None,
                format!(
                    "{mass} kg in the domain, but {} at the start + {} created - {} removed = {expected_m}",
                    self.mass0, l.mass_created, l.mass_removed
                ),
            ));
        }
        for e in effects {
            if let Some(what) = e.check() {
                return Err(fail(&e.name(), None, what));
            }
        }
        if l.lost > self.lost_allowed {
            let (id, p) = l.last_lost.unwrap_or_default();
            return Err(fail(
                "lost",
                Some(id),
                format!(
                    "{} fluid particles left the domain (at most {} allowed), the last at ({:.4}, {:.4}, {:.4}) m",
                    l.lost, self.lost_allowed, p[0], p[1], p[2]
                ),
            ));
        }
        if let Some(band) = self.count_band {
            let change = fluid as f64 / self.fluid0 as f64 - 1.0;
            if change.abs() > band {
                return Err(fail(
                    "count_band",
                    None,
                    format!(
                        "{fluid} fluid and buffer particles, {:+.2} % of the {} at the start (band {} %)",
                        100.0 * change,
                        self.fluid0,
                        100.0 * band
                    ),
                ));
            }
        }
        // A NaN energy fails too.
        if let Some((e, bound)) = energy
            && !matches!(
                e.partial_cmp(&bound),
                Some(Ordering::Less | Ordering::Equal)
            )
        {
            return Err(fail(
                "energy",
                None,
                format!(
                    "{e:.6e} J, above {bound:.6e} J: the start's {:.6e} J + {} x the {:.6e} J it can give up (the fastest particle is named)",
                    self.energy0,
                    self.energy.unwrap_or_default(),
                    self.energy_free
                ),
            ));
        }
        Ok(())
    }

    /// The table as checks<suffix>.csv (suffix "" for one level, a level's of two: model.rs).
    pub fn table(&self, suffix: &str) -> Table<'_> {
        Table {
            file: format!("checks{suffix}.csv"),
            header: &self.header,
            rows: &self.rows,
        }
    }

    pub fn save(&self) -> EffectState {
        EffectState {
            rows: self.rows.clone(),
            scalars: vec![self.next],
        }
    }

    pub fn restore(&mut self, state: EffectState) {
        self.rows = state.rows;
        if let Some(&next) = state.scalars.first() {
            self.next = next;
        }
    }
}

fn fluid_phase(solver: &Solver) -> usize {
    solver
        .state
        .role
        .par_iter()
        .filter(|r| r.fluid_phase())
        .count()
}

/// The id of the fastest fluid particle (the likely seat of a global check's failure).
fn fastest(solver: &Solver) -> u32 {
    let s = &solver.state;
    (0..s.len())
        .filter(|&i| s.role[i] == Role::Fluid)
        .map(|i| (s.vx[i].powi(2) + s.vy[i].powi(2) + s.vz[i].powi(2), s.id[i]))
        .fold((f32::NEG_INFINITY, 0), |a, b| if b.0 > a.0 { b } else { a })
        .1
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// A still 2D tank with every check on, its solver and its checks at the start.
    fn tank() -> (Solver, Checks) {
        let text = "version = 1\nname = \"tank\"\ndimension = 2\n[resolution]\ndp = 0.02\ncoefh = 1.0\n\
                    [fluid]\nc0 = 20.0\n[domain]\nx = [0.0, 0.4]\nz = [-0.2, 0.1]\n[time]\nend = 1.0\n\
                    [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\n\
                    [checks]\nenergy = true\ncount_band = 0.01\n";
        let case = Case::from_str_at(text, Path::new("tank.toml")).unwrap();
        let p = gencase::scene::build(&case, &[]).unwrap().particles;
        let s = Solver::new(&case, &p).unwrap();
        let c = Checks::new(&case, &s, &[]).unwrap();
        (s, c)
    }

    fn fails(s: &Solver, c: &mut Checks) -> String {
        c.sample(s, &[], true).unwrap_err().quantity
    }

    #[test]
    fn an_untouched_state_passes_and_each_broken_invariant_is_named() {
        let (mut s, mut c) = tank();
        c.sample(&s, &[], true).unwrap();
        assert_eq!(c.rows.len(), 1);
        let first = (0..s.state.len())
            .find(|&i| s.state.role[i] == Role::Fluid)
            .unwrap();

        // A particle vanished without the core's account.
        let mut t = tank();
        let mut gone = vec![false; t.0.state.len()];
        gone[first] = true;
        t.0.state.remove(&gone);
        assert!(fails(&t.0, &mut t.1).starts_with("check count"));

        // One made, counted by its id, but its mass not in the ledger.
        let mut t = tank();
        let p = t.0.state.particle(first);
        t.0.state.push(&p);
        assert!(fails(&t.0, &mut t.1).starts_with("check mass"));

        // Mass from nowhere.
        let mut t = tank();
        t.0.state.mass[first] *= 1.001;
        assert!(fails(&t.0, &mut t.1).starts_with("check mass"));

        // A leak.
        let mut t = tank();
        t.0.ledger.lost = 1;
        t.0.ledger.last_lost = Some((7, [0.1, 0.0, 0.3]));
        let e = t.1.sample(&t.0, &[], true).unwrap_err();
        assert!(e.quantity.starts_with("check lost"), "{}", e.quantity);
        assert_eq!(e.particle, 7, "names the lost particle");

        // Energy from nowhere: a still tank can give up nothing (its water is flat already: the
        // bound is its start energy and the lattice's start-up), and twenty 0.4 kg/m particles
        // thrown at 2 m/s bring 16 J/m.
        for i in (0..s.state.len())
            .filter(|&i| s.state.role[i] == Role::Fluid)
            .take(20)
        {
            s.state.vx[i] = 2.0;
        }
        let e = c.sample(&s, &[], true).unwrap_err();
        assert!(e.quantity.starts_with("check energy"), "{}", e.quantity);
    }

    #[test]
    fn the_elastic_energy_is_the_work_of_the_pressure() {
        // de/drho = p / rho^2: a centred difference against Tait's pressure.
        let (rho0, b, gamma) = (1000.0, 1.0e5, 7.0);
        for rho in [980.0, 1000.5, 1020.0] {
            let d = 1e-3;
            let de = (elastic_energy(rho + d, rho0, b, gamma)
                - elastic_energy(rho - d, rho0, b, gamma))
                / (2.0 * d);
            let p = b * ((rho / rho0).powf(gamma) - 1.0);
            assert!((de - p / (rho * rho)).abs() < 1e-6 * (p / (rho * rho)).abs().max(1e-9));
        }
        assert_eq!(elastic_energy(rho0, rho0, b, gamma), 0.0);
    }
}
