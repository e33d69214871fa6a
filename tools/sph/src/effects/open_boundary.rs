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
//!   the stage's time, before each half of the step. One that reaches x_in becomes fluid, and a
//!   new buffer particle takes its place n dp behind it, at the same height, if that lies below
//!   the field's surface eta there (a column advanced by its own velocity leaves exactly that
//!   slot empty). A fluid particle pushed back over x_in leaves the domain through the inlet
//!   (removed: the buffer's lattice is already full there). The field: the steady current
//!   U0 (no wave) or wavegen's inlet grid (`DIR/inlet.bin`, or its CSV twin `inlet.csv`: u, w
//!   and eta over the buffer, current included).
//! - **Outlet**, x in [x_out, x1] with x_out = x1 - length: a fluid particle that passes x_out
//!   becomes an outlet buffer particle moving at U0 (the paper's choice), its depth the fluid's
//!   as it arrives and its density extrapolated; past x1 it is removed. One that drifts back
//!   over x_out is fluid again.
//!
//! The balance: fluid mass(t) = fluid mass(0) + in - out - lost, where in is the mass turned
//! fluid at the inlet, out the fluid mass that left through either plane, lost the fluid that
//! left the grid anywhere else (a splash over a side without a wall).

use super::{Effect, EffectState, Table};
use crate::hooks::{Changes, StepView};
use crate::roles::Role;
use crate::solver::Solver;
use crate::state::Particle;
use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::inlet::InletGrid;
use std::path::Path;

/// The inner planes x = const of the inlet and outlet buffers: [inlet, outlet]. The inlet's is
/// the end of the columns gencase made buffer (lattice points at x0 + (i + 1/2) dp with
/// x < x0 + length), so the renewal shift is a whole number of dp.
pub fn planes(case: &Case, dp: f64) -> [Option<f64>; 2] {
    let x = case.domain.x;
    [
        inlet_shift(case, dp).map(|shift| x[0] + shift),
        case.outlet.as_ref().map(|o| x[1] - o.length),
    ]
}

/// The inlet's renewal shift n dp, n the lattice columns in it (i with (i + 1/2) dp < length).
fn inlet_shift(case: &Case, dp: f64) -> Option<f64> {
    case.inlet
        .as_ref()
        .map(|i| (i.length / dp - 0.5 - 1e-9).ceil().max(0.0) * dp)
}

/// What the inlet imposes: velocity (u, w) at (x, z, t) and the surface eta(x, t).
pub enum InletField {
    /// A steady uniform current U0 towards +x under a flat surface at z = 0.
    Current(f64),
    /// wavegen's grid: the wave plus the current over the buffer.
    Grid(InletGrid),
}

impl InletField {
    /// The case's field: its wave's grid from `dir` where it has a wave, else its current.
    pub fn of(case: &Case, dir: &Path) -> Result<InletField> {
        if case.wave.is_none() {
            return Ok(InletField::Current(case.current_u0()));
        }
        let bin = dir.join("inlet.bin");
        let csv = dir.join("inlet.csv");
        let path = if bin.exists() || !csv.exists() {
            bin
        } else {
            csv
        };
        let grid = InletGrid::read(&path).with_context(|| {
            format!(
                "reading the inlet grid {} (run wavegen {} -o {} first)",
                path.display(),
                case.path.display(),
                dir.display()
            )
        })?;
        let x_in = planes(case, case.resolution.dp)[0].expect("an inlet");
        let (gx0, gx1) = (grid.x[0], grid.x[grid.nx() - 1]);
        if gx0 > case.domain.x[0] + 1e-9 || gx1 < x_in - 1e-9 {
            bail!(
                "{}: the inlet grid spans x = [{gx0}, {gx1}] m, not the inlet buffer [{}, {x_in}] m: run wavegen again for this case",
                path.display(),
                case.domain.x[0]
            );
        }
        Ok(InletField::Grid(grid))
    }

    /// (u, w) at (x, z, t). The grid's lookups are clamped to its box: a buffer particle lies
    /// inside it but for the fraction of a step by which it passes the plane before it turns
    /// fluid, or a bottom particle half a dp under the grid's lowest row.
    pub fn velocity(&self, x: f64, z: f64, t: f64) -> (f64, f64) {
        match self {
            InletField::Current(u0) => (*u0, 0.0),
            InletField::Grid(g) => {
                let (x, z) = clamp_to(g, x, z);
                g.velocity_at(x, z, t).expect("clamped into the grid")
            }
        }
    }

    /// A new inlet buffer particle at `r`, moving with the field there at time t.
    fn buffer_particle(&self, r: [f64; 3], t: f64, rho: f64, mass: f32) -> Particle {
        let (u, w) = self.velocity(r[0], r[2], t);
        Particle::fluid(Role::InletBuffer, r, [u as f32, 0.0, w as f32], rho, mass)
    }

    pub fn eta(&self, x: f64, t: f64) -> f64 {
        match self {
            InletField::Current(_) => 0.0,
            InletField::Grid(g) => {
                let (x, _) = clamp_to(g, x, 0.0);
                g.eta_at(x, t).expect("clamped into the grid")
            }
        }
    }
}

fn clamp_to(g: &InletGrid, x: f64, z: f64) -> (f64, f64) {
    (
        x.clamp(g.x[0], g.x[g.nx() - 1]),
        z.clamp(g.z[0], g.z[g.nz() - 1]),
    )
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
    /// (outer edge x0, inner plane x_in, renewal shift n dp) of the inlet.
    inlet: Option<(f64, f64, f64)>,
    /// (inner plane x_out, end x1) of the outlet.
    outlet: Option<(f64, f64)>,
    field: InletField,
    /// The outlet's imposed velocity (U0).
    u_out: f32,
    dp: f64,
    /// y range of the inlet's columns (0, 0 in 2D) and their count along x and y.
    y0: f64,
    columns: [usize; 2],
    /// Per column of the inlet buffer: its top particle's height and index (reused each step).
    tops: Vec<(f64, usize)>,
    tally: Tally,
    /// Fluid mass at the start of the run [kg].
    mass0: f64,
    interval: f64,
    next_sample: f64,
    rows: Vec<Vec<f64>>,
    header: Vec<String>,
}

/// Mass of the fluid particles [kg], in f64.
fn fluid_mass(s: &crate::state::State) -> f64 {
    s.role
        .iter()
        .zip(&s.mass)
        .filter(|(r, _)| r.is_fluid())
        .map(|(_, &m)| m as f64)
        .sum()
}

impl OpenBoundaries {
    pub fn new(case: &Case, solver: &Solver, dir: &Path) -> Result<OpenBoundaries> {
        let [pin, pout] = planes(case, solver.dp);
        let x = case.domain.x;
        let shift = inlet_shift(case, solver.dp).unwrap_or(0.0);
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
        let mut ob = OpenBoundaries {
            inlet: pin.map(|p| (x[0], p, shift)),
            outlet: pout.map(|p| (p, x[1])),
            field: InletField::of(case, dir)?,
            u_out: case.current_u0() as f32,
            dp: solver.dp,
            y0: if solver.dim3 {
                case.domain.y.map_or(0.0, |y| y[0])
            } else {
                0.0
            },
            columns: [
                (shift / solver.dp).round() as usize + 2,
                if solver.dim3 {
                    case.domain
                        .y
                        .map_or(1, |y| ((y[1] - y[0]) / solver.dp).ceil() as usize + 1)
                } else {
                    1
                },
            ],
            tops: Vec::new(),
            tally: Tally::default(),
            mass0: fluid_mass(&solver.state),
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
        let m = fluid_mass(s);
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

    /// Keeps the inlet buffer's surface on the field's: each column's top particle is removed
    /// once it is dp / 2 above eta, and a particle is added a dp above it once eta is dp / 2 above
    /// it (so the top stays within dp / 2 of eta - dp / 2, the lattice's own place under a flat
    /// surface). The imposed velocity alone cannot do it: a column is renewed from the particles
    /// that cross the plane, so its height at a fixed x follows the integral of w there, which is
    /// eta times omega / omega_enc (0.56 in the test's wave, 0.41 in the paper's case 3), not eta.
    fn follow_surface(&mut self, solver: &Solver, changes: &mut Changes) {
        let Some((x0, p, _)) = self.inlet else {
            return;
        };
        let s = &solver.state;
        let (dp, t) = (self.dp, solver.time);
        let [nx, ny] = self.columns;
        self.tops.clear();
        self.tops.resize(nx * ny, (f64::MIN, usize::MAX));
        for i in 0..s.len() {
            if s.role[i] != Role::InletBuffer || s.x[i] < x0 || s.x[i] >= p {
                continue;
            }
            let ix = (((s.x[i] - x0) / dp) as usize).min(nx - 1);
            let iy = (((s.y[i] - self.y0) / dp).max(0.0) as usize).min(ny - 1);
            let top = &mut self.tops[iy * nx + ix];
            if s.z[i] > top.0 {
                *top = (s.z[i], i);
            }
        }
        let tally = &mut self.tally;
        // A margin of rounding: the lattice's top row lies dp / 2 under a flat surface to the
        // last bit or two, and must stay as it is.
        let margin = 1e-3 * dp;
        for &(z, i) in &self.tops {
            if i == usize::MAX {
                continue;
            }
            let eta = self.field.eta(s.x[i], t);
            if z > eta + 0.5 * dp + margin {
                changes.remove(i);
                tally.removed_buffer += 1;
            } else if z + 0.5 * dp < eta - margin {
                let r = [s.x[i], s.y[i], z + dp];
                changes.add(self.field.buffer_particle(r, t, s.rho[i], s.mass[i]));
                tally.created += 1;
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

    fn tables(&self) -> Vec<Table<'_>> {
        vec![Table {
            file: "mass.csv".into(),
            header: &self.header,
            rows: &self.rows,
        }]
    }

    fn save(&self) -> EffectState {
        let mut scalars = self.tally.to_vec();
        scalars.extend([self.mass0, self.next_sample]);
        EffectState {
            rows: self.rows.clone(),
            scalars,
        }
    }

    fn restore(&mut self, s: EffectState) {
        self.tally = Tally::from_slice(&s.scalars[..Tally::LEN]);
        self.mass0 = s.scalars[Tally::LEN];
        self.next_sample = s.scalars[Tally::LEN + 1];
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
        self.follow_surface(solver, changes);
        let s = &solver.state;
        let t = solver.time;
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
                    } else if self.inlet.is_some_and(|(_, p, _)| x < p) {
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
                    let Some((x0, p, shift)) = self.inlet else {
                        continue;
                    };
                    if x >= p && in_grid {
                        changes.set_role(i, Role::Fluid);
                        tally.entered += 1;
                        tally.mass_in += m;
                        // (y is 0 in 2D: the state never moves it there.)
                        let xn = x - shift;
                        if z < self.field.eta(xn, t) {
                            let p = self
                                .field
                                .buffer_particle([xn, y, z], t, s.rho[i], s.mass[i]);
                            changes.add(p);
                            tally.created += 1;
                        }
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
