//! Open boundaries (the case's `[inlet]` and `[outlet]`; Tafuni et al. 2018, the paper's ref.
//! 48): buffer zones of particles whose velocity is imposed and whose density comes from the
//! fluid by a ghost node mirrored across the buffer's inner plane (mdbc.rs does that pass, with
//! the walls' ghosts). Between steps particles cross the planes and change role; the inlet's
//! column is renewed at its outer edge so the inflow never stops, and the outlet's particles are
//! removed past the domain's end. Every crossing is counted, and `mass.csv` balances the mass in
//! the domain against what came in and went out (exactly: the particles' masses are summed in
//! f64).
//!
//! - **Inlet**, x in [x0, x_in] with x_in = x0 + n dp (n: the lattice columns that gencase made
//!   buffer): each buffer particle takes the inlet field's velocity (u, w) at its position and
//!   the stage's time, before each half of the step, so it moves as the field's water does and
//!   its top particles stay on the field's surface. One that reaches x_in becomes fluid. New
//!   buffer particles come in at the outer edge x0, row by row (and in 3D across y as well):
//!   the n rows of the still lattice (z0 + (k + 1/2) dp up to the still level, whose surface
//!   lies at z0 + n dp), stretched over the water's depth at x0 and t by
//!   sigma = 1 + eta(x0, t) / (n dp), so row k lies at z_k = z0 + (k + 1/2) sigma dp and the
//!   column's surface (S = 1/2, half a row over its top row) exactly eta over the still
//!   lattice's (which is z = 0 where the depth is a whole number of dp). Each row
//!   accumulates the inflow through its height, sigma u(x0, z_k) dt (in units of dp), and a
//!   particle is made at x0 + s / sigma each time that reaches dp (s the excess): rows sigma dp
//!   tall, particles dp / sigma apart along x, each still of volume dp^2. So the inflow is the
//!   field's own flux through x0 and its surface the field's, at any phase of the wave,
//!   whatever the water at x_in does. (Rows fixed at the lattice's heights, each emitting while
//!   its centre lay under eta, made the surface that entered dp round(eta / dp), a staircase
//!   whose first harmonic is 0.92 of the wave's at case 4's H/dp 4.9 and 1.07 at case 3's 3.7:
//!   measured 0.92 in case 4's buffer at dp 0.01 m, and the fluid downstream carried the
//!   mismatch as the second wave the current allows; docs/solver.md. An earlier rule
//!   made a new particle n dp behind each one that turned fluid, at its height: that carried the
//!   surface at x_in to x0, where the wave's phase differs, and the paper's case 3 overshot by
//!   half its height with 7 % more inflow; docs/solver.md.) A fluid particle pushed back over
//!   x_in leaves the domain through the inlet (removed: the buffer is full there). The field:
//!   the steady current U0 (no wave) or wavegen's inlet grid (`DIR/inlet.bin`, or its CSV twin
//!   `inlet.csv`: u, w and eta over the buffer, current included).
//! - **Outlet**, x in [x_out, x1] with x_out = x1 - length: a fluid particle that passes x_out
//!   becomes an outlet buffer particle moving at U0 (the paper's choice), its depth the fluid's
//!   as it arrives and its density extrapolated; past x1 it is removed. One that drifts back
//!   over x_out is fluid again.
//!
//! The balance: fluid mass(t) = fluid mass(0) + in - out - lost, where in is the mass turned
//! fluid at the inlet, out the fluid mass that left through either plane, lost the fluid that
//! left the grid anywhere else (a splash over a side without a wall).

use super::field::Field;
use super::{Effect, EffectState, Table};
use crate::hooks::{Changes, StepView};
use crate::roles::Role;
use crate::solver::Solver;
use crate::state::Particle;
use anyhow::Result;
use flume_schema::Case;
use gencase::scene::hydrostatic_density;
use std::path::Path;

/// The inner planes x = const of the inlet and outlet buffers: [inlet, outlet]. The inlet's is
/// the end of the columns gencase made buffer (`Case::inlet_plane`).
pub fn planes(case: &Case, dp: f64) -> [Option<f64>; 2] {
    [
        case.inlet_plane(dp),
        case.outlet.as_ref().map(|o| case.domain.x[1] - o.length),
    ]
}

/// The inlet's rows at its outer edge x0: the still lattice's heights z0 + (k + 1/2) dp, k < nz,
/// stretched over the water's depth (the module header), across y_j = y0 + (j + 1/2) dp (one
/// row of y in 2D), each with the inflow it has accumulated since its last particle.
struct Emitter {
    x0: f64,
    /// The rows' y (0 in 2D).
    y: Vec<f64>,
    z0: f64,
    /// The still lattice's rows: those whose centre lies under the still level z = 0 (a row on
    /// it included, as gencase fills the lattice); their surface is z0 + nz dp.
    nz: usize,
    /// Per row (j * nz + k): inflow [m] since the last particle, in [0, dp) after each step.
    s: Vec<f64>,
    /// A new particle's mass; its density is hydrostatic (gencase's, from the case), which
    /// mDBC's pass replaces by the fluid's before it is first used.
    mass: f32,
    case: Case,
}

impl Emitter {
    fn new(case: &Case, solver: &Solver) -> Emitter {
        let dp = solver.dp;
        let d = &case.domain;
        let y = match d.y.filter(|_| solver.dim3) {
            Some([y0, y1]) => {
                let n = ((y1 - y0) / dp - 0.5 + 1e-9).ceil().max(0.0) as usize;
                (0..n).map(|j| y0 + (j as f64 + 0.5) * dp).collect()
            }
            None => vec![0.0],
        };
        let z0 = d.z[0];
        let nz = ((-z0 / dp - 0.5 + 1e-9).floor() + 1.0).max(0.0) as usize;
        let mass = solver
            .state
            .role
            .iter()
            .zip(&solver.state.mass)
            .find(|(r, _)| r.is_fluid())
            .map_or(
                (case.fluid.rho0 * dp.powi(if solver.dim3 { 3 } else { 2 })) as f32,
                |(_, &m)| m,
            );
        Emitter {
            x0: d.x[0],
            // The lattice's rear column lies at x0 + dp / 2: the next particle is due when it
            // has moved dp / 2 on.
            s: vec![0.5 * dp; y.len() * nz],
            y,
            z0,
            nz,
            mass,
            case: case.clone(),
        }
    }

    /// Accumulates the inflow of the step [t - dt, t] (the field at its middle) and makes the
    /// particles that came in. Returns how many.
    fn emit(&mut self, field: &Field, dp: f64, t: f64, dt: f64, changes: &mut Changes) -> u64 {
        let tm = t - 0.5 * dt;
        let Some(sigma) = self.stretch(field, dp, tm) else {
            return 0;
        };
        let mut made = 0;
        for (j, &y) in self.y.iter().enumerate() {
            for k in 0..self.nz {
                let z = self.z0 + (k as f64 + 0.5) * sigma * dp;
                let (u, _) = field.velocity(self.x0, z, tm);
                let s = &mut self.s[j * self.nz + k];
                *s += sigma * u * dt;
                while *s >= dp {
                    *s -= dp;
                    let r = [self.x0 + *s / sigma, y, z];
                    let rho = hydrostatic_density(&self.case, z, field.eta(r[0], t));
                    let (u, w) = field.velocity(r[0], r[2], t);
                    let v = [u as f32, 0.0, w as f32];
                    changes.add(Particle::fluid(Role::InletBuffer, r, v, rho, self.mass));
                    made += 1;
                }
            }
        }
        made
    }

    /// The rows' stretch sigma at time t: the column's surface z0 + nz sigma dp at the field's
    /// eta(x0, t) above the still lattice's surface z0 + nz dp. None where there is no water
    /// (no rows, or a trough to the bottom).
    fn stretch(&self, field: &Field, dp: f64, t: f64) -> Option<f64> {
        let depth = self.nz as f64 * dp;
        let sigma = 1.0 + field.eta(self.x0, t) / depth;
        (self.nz > 0 && sigma > 0.0).then_some(sigma)
    }
}

/// Cumulative counts and masses of the crossings (saved with a checkpoint).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Tally {
    /// Inlet buffer particles made at the inlet's outer edge.
    created: u64,
    /// Inlet buffer particles turned fluid.
    entered: u64,
    /// Fluid particles turned outlet buffer.
    left: u64,
    /// Outlet buffer particles back over the outlet plane (turned fluid again).
    returned: u64,
    /// Outlet buffer particles removed past the domain's end.
    removed_outlet: u64,
    /// Fluid particles pushed back into the inlet buffer (removed).
    removed_inlet: u64,
    /// Buffer particles removed for leaving their buffer the wrong way or the grid.
    removed_buffer: u64,
    /// Fluid particles that left the grid elsewhere (removed by the core).
    lost: u64,
    mass_in: f64,
    mass_out: f64,
    mass_lost: f64,
}

impl Tally {
    const LEN: usize = 11;

    fn to_vec(self) -> Vec<f64> {
        vec![
            self.created as f64,
            self.entered as f64,
            self.left as f64,
            self.returned as f64,
            self.removed_outlet as f64,
            self.removed_inlet as f64,
            self.removed_buffer as f64,
            self.lost as f64,
            self.mass_in,
            self.mass_out,
            self.mass_lost,
        ]
    }

    fn from_slice(v: &[f64]) -> Tally {
        Tally {
            created: v[0] as u64,
            entered: v[1] as u64,
            left: v[2] as u64,
            returned: v[3] as u64,
            removed_outlet: v[4] as u64,
            removed_inlet: v[5] as u64,
            removed_buffer: v[6] as u64,
            lost: v[7] as u64,
            mass_in: v[8],
            mass_out: v[9],
            mass_lost: v[10],
        }
    }
}

pub struct OpenBoundaries {
    /// (outer edge x0, inner plane x_in) of the inlet.
    inlet: Option<(f64, f64)>,
    /// (inner plane x_out, end x1) of the outlet.
    outlet: Option<(f64, f64)>,
    field: Field,
    /// The outlet's imposed velocity (U0).
    u_out: f32,
    dp: f64,
    /// The inlet's rows at its outer edge.
    emitter: Option<Emitter>,
    /// The time of the last step's end (a step's dt is the difference).
    last_time: f64,
    tally: Tally,
    /// Fluid mass at the start of the run [kg].
    mass0: f64,
    interval: f64,
    next_sample: f64,
    rows: Vec<Vec<f64>>,
    header: Vec<String>,
}

impl OpenBoundaries {
    pub fn new(case: &Case, solver: &Solver, dir: &Path) -> Result<OpenBoundaries> {
        let [pin, pout] = planes(case, solver.dp);
        let x = case.domain.x;
        let header = [
            "time_s",
            "fluid_particles",
            "inlet_particles",
            "outlet_particles",
            "fluid_mass_kg",
            "mass_in_kg",
            "mass_out_kg",
            "mass_lost_kg",
            "imbalance_kg",
            "created",
            "entered",
            "left",
            "removed_outlet",
            "removed_inlet",
        ]
        .map(String::from)
        .to_vec();
        let field = Field::for_inlet(case, dir)?;
        let mut ob = OpenBoundaries {
            inlet: pin.map(|p| (x[0], p)),
            outlet: pout.map(|p| (p, x[1])),
            emitter: pin.map(|_| Emitter::new(case, solver)),
            field,
            u_out: case.current_u0() as f32,
            dp: solver.dp,
            last_time: solver.time,
            tally: Tally::default(),
            mass0: solver.state.fluid_mass(),
            interval: case.output.gauge_interval,
            next_sample: 0.0,
            rows: Vec::new(),
            header,
        };
        ob.sample(solver);
        Ok(ob)
    }

    /// The balance's terms at the solver's time, before this step's changes (so the state and
    /// the tally agree).
    fn sample(&mut self, solver: &Solver) {
        let s = &solver.state;
        let count = |r: Role| s.role.iter().filter(|&&x| x == r).count() as f64;
        let m = s.fluid_mass();
        let t = &self.tally;
        let expected = self.mass0 + t.mass_in - t.mass_out - t.mass_lost;
        self.rows.push(vec![
            solver.time,
            count(Role::Fluid),
            count(Role::InletBuffer),
            count(Role::OutletBuffer),
            m,
            t.mass_in,
            t.mass_out,
            t.mass_lost,
            m - expected,
            t.created as f64,
            t.entered as f64,
            t.left as f64,
            t.removed_outlet as f64,
            t.removed_inlet as f64,
        ]);
        self.next_sample = crate::output::next_multiple(solver.time, self.interval);
    }

    /// Imposes the buffers' velocities at the stage's time.
    fn impose(&self, v: &mut StepView<'_>) {
        let t = v.stage_time();
        for i in 0..v.len() {
            match v.role[i] {
                Role::InletBuffer => {
                    let (u, w) = self.field.velocity(v.x[i], v.z[i], t);
                    v.vx[i] = u as f32;
                    v.vy[i] = 0.0;
                    v.vz[i] = w as f32;
                }
                Role::OutletBuffer => {
                    v.vx[i] = self.u_out;
                    v.vy[i] = 0.0;
                    v.vz[i] = 0.0;
                }
                _ => {}
            }
        }
    }
}

impl Effect for OpenBoundaries {
    fn name(&self) -> String {
        match (self.inlet.is_some(), self.outlet.is_some()) {
            (true, true) => "open_boundaries(inlet+outlet)",
            (true, false) => "open_boundaries(inlet)",
            _ => "open_boundaries(outlet)",
        }
        .to_string()
    }

    fn totals(&self) -> Vec<(String, String)> {
        let t = &self.tally;
        let last = self.rows.last().map_or(0.0, |r| r[8]);
        [
            ("open_created", t.created.to_string()),
            ("open_entered", t.entered.to_string()),
            ("open_left", t.left.to_string()),
            ("open_returned", t.returned.to_string()),
            ("open_removed_outlet", t.removed_outlet.to_string()),
            ("open_removed_inlet", t.removed_inlet.to_string()),
            ("open_removed_buffer", t.removed_buffer.to_string()),
            ("open_lost", t.lost.to_string()),
            ("open_mass_in_kg", format!("{}", t.mass_in)),
            ("open_mass_out_kg", format!("{}", t.mass_out)),
            ("open_mass_lost_kg", format!("{}", t.mass_lost)),
            ("open_imbalance_kg", format!("{last}")),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }

    /// The balance of the last sample: the fluid's mass against its start plus what entered
    /// minus what left and was lost, to the checks' tolerance (checks.rs).
    fn check(&self) -> Option<String> {
        let r = self.rows.last()?;
        let (mass, imbalance) = (r[4], r[8]);
        let scale = self.mass0.max(mass);
        (imbalance.abs() > crate::checks::MASS_TOLERANCE * scale).then(|| {
            format!(
                "the fluid's mass {mass} kg is off its balance (start + in - out - lost) by {imbalance:e} kg at t = {} s",
                r[0]
            )
        })
    }

    fn tables(&self) -> Vec<Table<'_>> {
        vec![Table {
            file: "mass.csv".into(),
            header: &self.header,
            rows: &self.rows,
        }]
    }

    fn save(&self) -> EffectState {
        let mut scalars = self.tally.to_vec();
        scalars.extend([self.mass0, self.next_sample, self.last_time]);
        if let Some(e) = &self.emitter {
            scalars.extend(&e.s);
        }
        EffectState {
            rows: self.rows.clone(),
            scalars,
        }
    }

    fn fluid_converted(&mut self, mass: f64) {
        self.mass0 += mass;
    }

    fn restore(&mut self, s: EffectState) {
        self.tally = Tally::from_slice(&s.scalars[..Tally::LEN]);
        self.mass0 = s.scalars[Tally::LEN];
        self.next_sample = s.scalars[Tally::LEN + 1];
        self.last_time = s.scalars[Tally::LEN + 2];
        if let Some(e) = &mut self.emitter {
            let old = &s.scalars[Tally::LEN + 3..];
            if old.len() == e.s.len() {
                e.s.copy_from_slice(old);
            } else {
                // A checkpoint from before the rows were stretched (they reached the field's
                // crest): rows above the still level took inflow only under crests, so each
                // column's common rows carry over and the rest are dropped.
                let ny = e.y.len().max(1);
                let nz_old = old.len() / ny;
                for j in 0..ny {
                    for k in 0..e.nz.min(nz_old) {
                        e.s[j * e.nz + k] = old[j * nz_old + k];
                    }
                }
            }
        }
        self.rows = s.rows;
    }

    fn before_predictor(&mut self, v: &mut StepView<'_>) {
        self.impose(v);
    }

    fn before_corrector(&mut self, v: &mut StepView<'_>) {
        self.impose(v);
    }

    fn after_step(&mut self, solver: &Solver, changes: &mut Changes) {
        if solver.time + 1e-12 >= self.next_sample {
            self.sample(solver);
        }
        if let Some(e) = &mut self.emitter {
            let dt = solver.time - self.last_time;
            self.tally.created += e.emit(&self.field, self.dp, solver.time, dt, changes);
        }
        self.last_time = solver.time;
        let s = &solver.state;
        let tally = &mut self.tally;
        for i in 0..s.len() {
            let (x, y, z) = (s.x[i], s.y[i], s.z[i]);
            let m = s.mass[i] as f64;
            let in_grid = solver.grid.contains([x, y, z]);
            match s.role[i] {
                Role::Fluid => {
                    if !in_grid {
                        // The core removes it; counted here.
                        tally.lost += 1;
                        tally.mass_lost += m;
                    } else if self.inlet.is_some_and(|(_, p)| x < p) {
                        changes.remove(i);
                        tally.removed_inlet += 1;
                        tally.mass_out += m;
                    } else if self.outlet.is_some_and(|(p, _)| x > p) {
                        changes.set_role(i, Role::OutletBuffer);
                        tally.left += 1;
                        tally.mass_out += m;
                    }
                }
                Role::InletBuffer => {
                    let Some((x0, p)) = self.inlet else {
                        continue;
                    };
                    if x >= p && in_grid {
                        changes.set_role(i, Role::Fluid);
                        tally.entered += 1;
                        tally.mass_in += m;
                    } else if x < x0 || !in_grid {
                        changes.remove(i);
                        tally.removed_buffer += 1;
                    }
                }
                Role::OutletBuffer => {
                    let Some((p, x1)) = self.outlet else {
                        continue;
                    };
                    if x > x1 || !in_grid {
                        changes.remove(i);
                        tally.removed_outlet += 1;
                    } else if x < p {
                        changes.set_role(i, Role::Fluid);
                        tally.returned += 1;
                        tally.mass_out -= m;
                    }
                }
                _ => {}
            }
        }
    }
}
