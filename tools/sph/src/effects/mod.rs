//! Scene effects. The step runs only the effects the case names: `assemble` reads the case and
//! returns them, each in its own file. Adding an effect means one file and one line here.
//!
//! The core (solver.rs) always has: the pair loop with the scheme's terms (pressure, artificial
//! viscosity, gravity, the chosen density diffusion), the integration of each role, DBC walls
//! and removal of particles that leave the domain. Effects hook in at the step's boundaries
//! (hooks.rs): before the predictor and before the corrector, with dt known, on a view of the
//! arrays that cannot resize them (to change accelerations or impose velocities: body forces,
//! sponges, relaxation, buffers), and after the step (to sample, or to ask for particles to be
//! created, removed or given another role, which the solver does between steps).

pub mod field;
pub mod gauges;
pub mod open_boundary;
pub mod relaxation;
pub mod rigid_body;
pub mod sponge;
pub mod surface_pressure;

use crate::hooks::{Changes, Stage, StepView};
use crate::solver::Solver;
use anyhow::Result;
use flume_schema::Case;
use std::path::Path;

/// What an effect keeps across a checkpoint: its table rows and scalars (next sample time, ...).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EffectState {
    pub rows: Vec<Vec<f64>>,
    pub scalars: Vec<f64>,
}

/// A CSV table an effect writes into the run folder.
pub struct Table<'a> {
    pub file: String,
    pub header: &'a [String],
    pub rows: &'a [Vec<f64>],
}

/// A mark a snapshot shows beside the particles: a named segment (a body's CG and its axes).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    pub name: String,
    pub from: [f64; 3],
    pub to: [f64; 3],
    /// What the segment is (VTK `kind`).
    pub kind: u8,
}

pub trait Effect: Send {
    fn name(&self) -> String;
    /// Marks for the snapshots (snapshots/bodies_NNNNN.vtk): a body's CG and axes.
    fn markers(&self) -> Vec<Marker> {
        Vec::new()
    }
    /// The tables the effect writes (gauges.csv, body_<name>.csv, ...).
    fn tables(&self) -> Vec<Table<'_>> {
        Vec::new()
    }
    fn save(&self) -> EffectState {
        EffectState::default()
    }
    fn restore(&mut self, _state: EffectState) {}
    /// After the force evaluation at the start of the step, dt known, before the predictor.
    fn before_predictor(&mut self, _step: &mut StepView<'_>) {}
    /// After the force evaluation at the predicted state, before the corrector.
    fn before_corrector(&mut self, _step: &mut StepView<'_>) {}
    /// The Verlet integrator's one hook, after its one force evaluation (at t): the predictor's
    /// hook, then the corrector's on the same forces at the corrector's stage time t + dt/2, so
    /// a body takes its whole step on the forces at t and a buffer moves with its velocity at
    /// t + dt/2. An effect whose two hooks each add to the forces (sponges) acts once instead.
    fn before_step(&mut self, step: &mut StepView<'_>) {
        step.stage = Stage::Predictor;
        self.before_predictor(step);
        step.stage = Stage::Corrector;
        self.before_corrector(step);
    }
    /// After each complete step (and its checks): sample the state, ask for changes.
    fn after_step(&mut self, _solver: &Solver, _changes: &mut Changes) {}
    /// Totals for the run log (name, value).
    fn totals(&self) -> Vec<(String, String)> {
        Vec::new()
    }
    /// The mechanical energy the effect holds outside the fluid's particles, its potential
    /// measured from height `z_ref` (a rigid body's kinetic and potential energy), for the
    /// stability checks' energy bound (checks.rs) [J, or J/m in 2D].
    fn energy(&self, _z_ref: f64) -> f64 {
        0.0
    }
    /// An invariant of the effect's own that no longer holds (the open boundaries' balance),
    /// for the stability checks (checks.rs).
    fn check(&self) -> Option<String> {
        None
    }
    /// Fluid mass that the coupling of two levels (levels.rs) turned into this level's fluid
    /// (positive) or out of it (negative) between steps: the open boundaries' balance counts it
    /// with its start, since it neither entered nor left through them.
    fn fluid_converted(&mut self, _mass: f64) {}
}

/// The effects of a scene, in the order their hooks run: bodies first (they move their
/// particles), then the open boundaries (they impose the buffers' velocities), then the
/// relaxation zone (it blends the fluid's velocity), then sponges
/// (they change accelerations), then the gauges (they sample). `dir` is the run folder (the
/// inlet grid is read from it). Periodic y and the symmetry plane are not effects of this list:
/// they are images in the neighbour search (y_images.rs), which the solver sets up from the case.
pub fn assemble(case: &Case, solver: &Solver, dir: &Path) -> Result<Vec<Box<dyn Effect>>> {
    let mut effects: Vec<Box<dyn Effect>> = Vec::new();
    if !case.body.is_empty() {
        effects.push(Box::new(rigid_body::RigidBodies::new(case, solver)?));
    }
    if case.inlet.is_some() || case.outlet.is_some() {
        effects.push(Box::new(open_boundary::OpenBoundaries::new(
            case, solver, dir,
        )?));
    }
    if !case.relaxation.is_empty() {
        effects.push(Box::new(relaxation::RelaxationZones::new(case, dir)?));
    }
    if !case.sponge.is_empty() {
        effects.push(Box::new(sponge::Sponges::new(case)));
    }
    if !case.gauge.is_empty() {
        effects.push(Box::new(gauges::Gauges::new(case, solver.dp)));
    }
    Ok(effects)
}
