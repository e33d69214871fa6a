//! The case file: one TOML file describes one scene (docs/cases.md).
//!
//! Loading is two steps: serde parses the text with `deny_unknown_fields` (typos and wrong types
//! are refused with the file and line), then [`Case::validate`] refuses physically unusable input
//! with the field, the value and the allowed range. Files a case points at (hull STL) are checked
//! by [`Case::check_bodies`], which only the stages that use them call: a stage that has no use for
//! the hull (wavegen) does not need it to exist.

use crate::locate;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

/// The case-file format version this build reads.
pub const CASE_VERSION: u32 = 1;

/// Miche's deep-water breaking limit on H/lambda.
pub const BREAKING_STEEPNESS: f64 = 1.0 / 7.0;
/// Depth-limited breaking: H/d above this breaks (McCowan).
pub const BREAKING_DEPTH_RATIO: f64 = 0.78;
/// Fewest particles across a wave height that can represent the wave at all.
pub const MIN_PARTICLES_PER_WAVE_HEIGHT: f64 = 2.0;
/// Relative mismatch between a given frequency and the one the dispersion relation gives for the
/// given wavenumber that still counts as "consistent". The paper's table rounds to 4 digits
/// (mismatch up to 0.03 %); 0.5 % leaves room for hand rounding and refuses real mistakes.
pub const DISPERSION_TOLERANCE: f64 = 5e-3;
/// Weak compressibility: c0 must be at least this many times the fastest expected flow speed
/// (Mach < 0.1, density variations below about 1 %).
pub const MACH_FACTOR: f64 = 10.0;

/// A validated case. Fields mirror the TOML tables; see docs/cases.md for each key.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub version: u32,
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// 2 (x-z plane) or 3.
    pub dimension: u8,
    pub resolution: Resolution,
    #[serde(default)]
    pub fluid: Fluid,
    pub domain: Domain,
    #[serde(default)]
    pub fluid_block: Vec<Block>,
    pub time: Time,
    #[serde(default)]
    pub output: Output,
    pub walls: Option<Walls>,
    pub wave: Option<Wave>,
    pub current: Option<Current>,
    pub inlet: Option<Inlet>,
    pub outlet: Option<Outlet>,
    /// Relaxation zones, `[[relaxation]]` (sph's effects/relaxation.rs).
    #[serde(default)]
    pub relaxation: Vec<Relaxation>,
    #[serde(default)]
    pub periodic_y: bool,
    #[serde(default)]
    pub symmetry_y0: bool,
    /// The domain's y_max side is a mirror plane (free slip, no wall particles; sph's
    /// y_images.rs): with `symmetry_y0`, the paper's periodic sides for a scene symmetric about
    /// its centre plane, at the cost of no particles.
    #[serde(default)]
    pub mirror_y_max: bool,
    #[serde(default)]
    pub sponge: Vec<Sponge>,
    #[serde(default)]
    pub gauge: Vec<Gauge>,
    #[serde(default)]
    pub body: Vec<Body>,
    /// The stability checks of a run (sph's checks.rs); absent, only the core's every-step
    /// checks run (finite values, density band, speed limit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checks: Option<Checks>,
    /// How `gencase near-field` sizes a near-field flume around this case's hull
    /// (docs/near_field.md); the other stages ignore it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub near_field: Option<NearField>,
    /// A finer resolution level in a box (sph's levels.rs): `[refine]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refine: Option<Refine>,
    /// Where the case was read from (relative paths in it are relative to its folder).
    #[serde(skip)]
    pub path: PathBuf,
    #[serde(skip)]
    source: String,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resolution {
    /// Initial inter-particle distance [m].
    pub dp: f64,
    /// h = coefh sqrt(D dp^2).
    pub coefh: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DiffusionKind {
    /// Fourtakas et al. (2019): diffusion of the density minus its hydrostatic part.
    Fourtakas,
    /// Molteni and Colagrossi (2009).
    MolteniColagrossi,
    None,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    #[serde(default = "d_rho0")]
    pub rho0: f64,
    #[serde(default = "d_gamma")]
    pub gamma: f64,
    /// Numerical speed of sound [m/s]; default: the smallest the Mach limit allows.
    pub c0: Option<f64>,
    #[serde(default = "d_gravity")]
    pub gravity: f64,
    /// Monaghan artificial viscosity coefficient.
    #[serde(default = "d_alpha")]
    pub alpha: f64,
    /// Kinematic viscosity of the laminar term [m^2/s] (Lo and Shao 2002; water: 1e-6), beside
    /// the artificial viscosity (set alpha = 0 for the laminar model alone); 0: no laminar term.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub nu: f64,
    #[serde(default = "d_diffusion")]
    pub density_diffusion: DiffusionKind,
    #[serde(default = "d_delta")]
    pub delta: f64,
}

fn d_rho0() -> f64 {
    1000.0
}
fn d_gamma() -> f64 {
    7.0
}
fn d_gravity() -> f64 {
    9.81
}
fn d_alpha() -> f64 {
    0.01
}
fn d_diffusion() -> DiffusionKind {
    DiffusionKind::Fourtakas
}
fn d_delta() -> f64 {
    0.1
}
fn d_true() -> bool {
    true
}

impl Default for Fluid {
    fn default() -> Self {
        Fluid {
            rho0: d_rho0(),
            gamma: d_gamma(),
            c0: None,
            gravity: d_gravity(),
            alpha: d_alpha(),
            nu: 0.0,
            density_diffusion: d_diffusion(),
            delta: d_delta(),
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    pub x: [f64; 2],
    /// 3D only.
    pub y: Option<[f64; 2]>,
    /// Bottom and top of the domain; with still water, z = 0 is its surface.
    pub z: [f64; 2],
    /// Fill the domain with water from its bottom up to z = 0.
    #[serde(default = "d_true")]
    pub still_water: bool,
}

/// An extra box of fluid (a dam-break column). Coordinates [x, z] in 2D, [x, y, z] in 3D.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Block {
    pub min: Vec<f64>,
    pub max: Vec<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Time {
    /// Simulated time [s].
    pub end: f64,
    #[serde(default = "d_cfl")]
    pub cfl: f64,
    /// The time integrator (sph's solver.rs): "symplectic" (the default, two force evaluations
    /// a step) or "verlet" (one). Written only where not the default, so that a case written
    /// back (gencase near-field) keeps the text, and the run folder, it had before the choice.
    #[serde(default, skip_serializing_if = "Integrator::is_default")]
    pub integrator: Integrator,
    /// Verlet only: every this many steps one first-order step (v+ = v + dt a), which ties the
    /// leapfrog's two interleaved chains of steps back together (DualSPHysics's VerletSteps).
    #[serde(
        default = "d_verlet_steps",
        skip_serializing_if = "is_default_verlet_steps"
    )]
    pub verlet_steps: u32,
}
fn d_cfl() -> f64 {
    0.2
}
fn d_verlet_steps() -> u32 {
    40
}
fn is_default_verlet_steps(n: &u32) -> bool {
    *n == d_verlet_steps()
}

/// How the solver advances a step (sph's solver.rs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Symplectic position Verlet: a predictor and a corrector, two force evaluations a step.
    #[default]
    Symplectic,
    /// Verlet (Monaghan 1989, as DualSPHysics): one force evaluation a step, v+ = v- + 2 dt a.
    Verlet,
}

impl Integrator {
    fn is_default(&self) -> bool {
        *self == Integrator::default()
    }

    pub fn name(self) -> &'static str {
        match self {
            Integrator::Symplectic => "symplectic",
            Integrator::Verlet => "verlet",
        }
    }
}

impl std::str::FromStr for Integrator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        [Integrator::Symplectic, Integrator::Verlet]
            .into_iter()
            .find(|i| i.name() == s)
            .ok_or_else(|| format!("{s:?}: the integrators are symplectic and verlet"))
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Interval between snapshots [s]; 0 writes none.
    #[serde(default)]
    pub snapshot_interval: f64,
    /// Interval between gauge and body samples [s]; 0 samples every step.
    #[serde(default = "d_gauge_interval")]
    pub gauge_interval: f64,
    /// Interval between checkpoints [s] of simulated time; 0 writes only on a signal.
    #[serde(default)]
    pub checkpoint_interval: f64,
    /// Also write snapshots as VTK for ParaView.
    #[serde(default = "d_true")]
    pub vtk: bool,
}
fn d_gauge_interval() -> f64 {
    0.01
}
impl Default for Output {
    fn default() -> Self {
        Output {
            snapshot_interval: 0.0,
            gauge_interval: d_gauge_interval(),
            checkpoint_interval: 0.0,
            vtk: true,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Bottom,
    Top,
    XMin,
    XMax,
    YMin,
    YMax,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryMethod {
    /// Dynamic boundary particles (Crespo et al. 2007).
    Dbc,
    /// Modified DBC (English et al. 2022): ghost nodes mirrored across the wall.
    Mdbc,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Walls {
    pub sides: Vec<Side>,
    #[serde(default = "d_method")]
    pub method: BoundaryMethod,
    /// mDBC: the sides whose wall lets the fluid slide along it (free-slip); the others are
    /// no-slip. A corner particle is free-slip only if every side it belongs to is.
    #[serde(default)]
    pub free_slip: Vec<Side>,
}

/// How an mDBC boundary particle's velocity follows the fluid's at its ghost node.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Slip {
    /// The ghost velocity mirrored about the wall's own: the fluid sticks to the wall.
    #[default]
    NoSlip,
    /// The tangential part of the ghost velocity kept, the normal part mirrored: the fluid
    /// slides along the wall but does not cross it.
    FreeSlip,
}
fn d_method() -> BoundaryMethod {
    BoundaryMethod::Dbc
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dispersion {
    /// omega^2 = g kappa (the paper's choice; vertical profile e^{kappa z}).
    Deep,
    /// omega^2 = g kappa tanh(kappa d) (profile cosh(kappa (d + z)) / sinh(kappa d)).
    Finite,
}

/// A regular wave as generated in still water (the towing tank's wave), before the current.
/// Give one of omega_gen / period / frequency and/or one of kappa / wavelength.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wave {
    pub omega_gen: Option<f64>,
    pub period: Option<f64>,
    pub frequency: Option<f64>,
    pub kappa: Option<f64>,
    pub wavelength: Option<f64>,
    /// Wave height H, crest to trough [m].
    pub height: f64,
    /// Water depth of the wave theory [m]; default: the flume's still-water depth.
    pub depth: Option<f64>,
    #[serde(default = "d_dispersion")]
    pub dispersion: Dispersion,
    /// When the wave starts [s]: before it the inlet and the zones impose the bare current, so
    /// a run's checkpoint from before `start` can start any wave on the same flume (a calm-water
    /// start, `sph --start-from`).
    #[serde(default)]
    pub start: f64,
    /// Over how long the wave's amplitude rises from 0 at `start` to its full height [s]
    /// (a half cosine; 0: at once).
    #[serde(default)]
    pub ramp: f64,
}
impl Dispersion {
    pub fn name(self) -> &'static str {
        match self {
            Dispersion::Deep => "deep",
            Dispersion::Finite => "finite",
        }
    }
}

fn d_dispersion() -> Dispersion {
    Dispersion::Finite
}

/// A wave with every parameter resolved through the dispersion relation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolvedWave {
    /// Intrinsic (generated) angular frequency [rad/s].
    pub omega_gen: f64,
    pub kappa: f64,
    pub height: f64,
    pub depth: f64,
    pub dispersion: Dispersion,
    pub gravity: f64,
    /// The wave's start and ramp [s] (`Wave::start`, `Wave::ramp`).
    pub start: f64,
    pub ramp: f64,
}

/// When the calm water before a wave starting at `start` [s] stops: 0.01 s (tens of steps)
/// before it, to the microsecond, since a run stops at its first step past its end. gencase
/// near-field's calm.toml ends there, and `sph plan --from-calm` counts a case from there.
pub fn calm_water_end(start: f64) -> f64 {
    ((start - 0.01) * 1e6).round() / 1e6
}

impl ResolvedWave {
    /// The share of the wave's amplitude imposed at time t: 0 before `start`, then
    /// (1 - cos(pi (t - start) / ramp)) / 2 over the ramp, then 1.
    pub fn ramp_factor(&self, t: f64) -> f64 {
        if t < self.start {
            0.0
        } else if t >= self.start + self.ramp {
            1.0
        } else {
            0.5 * (1.0 - (std::f64::consts::PI * (t - self.start) / self.ramp).cos())
        }
    }

    /// When the wave reaches its full height [s].
    pub fn full_from(&self) -> f64 {
        self.start + self.ramp
    }

    pub fn lambda(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.kappa
    }
    pub fn amplitude(&self) -> f64 {
        0.5 * self.height
    }
    /// Steepness kappa H / 2 (computed, never read from a table).
    pub fn steepness(&self) -> f64 {
        self.kappa * self.amplitude()
    }
    /// Doppler-shifted frequency seen in the frame where the current U0 flows towards +x and
    /// the wave travels with it: omega_enc = omega_gen + kappa U0, i.e. f_enc = f_gen + U0/lambda.
    pub fn omega_enc(&self, u0: f64) -> f64 {
        self.omega_gen + self.kappa * u0
    }
    /// Peak orbital speed at the surface, a omega (coth(kappa d) for finite depth).
    pub fn orbital_speed(&self) -> f64 {
        let s = match self.dispersion {
            Dispersion::Deep => 1.0,
            Dispersion::Finite => 1.0 / (self.kappa * self.depth).tanh(),
        };
        self.amplitude() * self.omega_gen * s
    }
}

/// omega from kappa through the dispersion relation.
pub fn dispersion_omega(kappa: f64, depth: f64, g: f64, d: Dispersion) -> f64 {
    match d {
        Dispersion::Deep => (g * kappa).sqrt(),
        Dispersion::Finite => (g * kappa * (kappa * depth).tanh()).sqrt(),
    }
}

/// kappa from omega through the dispersion relation (Newton's method on the finite-depth form,
/// started from the deep-water root; it converges monotonically since tanh is concave).
pub fn dispersion_kappa(omega: f64, depth: f64, g: f64, d: Dispersion) -> f64 {
    let deep = omega * omega / g;
    if d == Dispersion::Deep {
        return deep;
    }
    let mut k = deep.max(omega / (g * depth).sqrt());
    for _ in 0..100 {
        let t = (k * depth).tanh();
        let f = g * k * t - omega * omega;
        let df = g * t + g * k * depth * (1.0 - t * t);
        let step = f / df;
        k -= step;
        if step.abs() < 1e-15 * k {
            break;
        }
    }
    k
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Current {
    /// Steady current towards +x [m/s] (the towing speed).
    pub u0: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inlet {
    /// Buffer depth along x from the domain's x_min [m]; at least one kernel support (2h).
    pub length: f64,
    /// Time samples of the inlet grid over one encounter period.
    #[serde(default = "d_grid_nt")]
    pub grid_nt: usize,
}
fn d_grid_nt() -> usize {
    128
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outlet {
    /// Buffer depth along x up to the domain's x_max [m]; at least one kernel support (2h).
    pub length: f64,
}

/// A relaxation zone: a half-bell weight C(s; psi, beta) rising from 0 at one end of [from, to]
/// along its `axis` to 1 at the other (`peak`), blending the fluid's velocity towards the zone's
/// target (sph's effects/relaxation.rs).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Relaxation {
    pub from: f64,
    pub to: f64,
    /// The coordinate [from, to] is along: x (a zone across the flume, the default), y (beside
    /// a near field, at its side wall) or z (under it, at its bottom).
    #[serde(default)]
    pub axis: Axis,
    /// A y or z zone's extent along x; by default the open water between the buffers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_range: Option<[f64; 2]>,
    /// What the velocity is blended towards.
    #[serde(default)]
    pub target: RelaxTarget,
    /// The end where the weight is 1: `to` for an outlet's zone (the paper's), `from` for a zone
    /// on a region's upstream side.
    #[serde(default)]
    pub peak: ZoneEnd,
    #[serde(default = "d_psi")]
    pub psi: f64,
    #[serde(default = "d_beta")]
    pub beta: f64,
    /// Relaxation rate at the weight's peak [1/s]: a step blends C min(1, rate dt) of the way
    /// to the target (DualSPHysics's `coefdt`, 1000 by default there too).
    #[serde(default = "d_relax_rate")]
    pub rate: f64,
}
impl Relaxation {
    /// The x the zone acts over: [from, to] for an x zone, else its `x_range` or, without one,
    /// `open` (the case's open water between the buffers, `Case::open_water`).
    pub fn x_extent(&self, open: [f64; 2]) -> [f64; 2] {
        match self.axis {
            Axis::X => [self.from, self.to],
            _ => self.x_range.unwrap_or(open),
        }
    }
}

/// A relaxation zone's target field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RelaxTarget {
    /// The steady current (U0, 0, 0): the paper's outlet zone, which absorbs the wave.
    #[default]
    Current,
    /// The undisturbed wave plus current, the field the inlet imposes (needs a [wave]).
    Wave,
}

/// One end of a relaxation zone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ZoneEnd {
    From,
    #[default]
    To,
}

fn d_relax_rate() -> f64 {
    1000.0
}
fn d_psi() -> f64 {
    0.1
}
fn d_beta() -> f64 {
    6.0
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    #[default]
    X,
    Y,
    Z,
}

impl Axis {
    /// The coordinate's index in [x, y, z].
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
        }
    }
}

/// `[refine]`: a box of the domain simulated at dp / ratio (the fine level), the rest at dp (the
/// coarse level), each level its own particles, h and neighbour grid, coupled through buffer
/// shells a kernel support deep on each side of the box's faces (sph's levels.rs). A side of
/// the box that reaches the domain's bound (or lies beyond it) is no interface: there the fine
/// level meets the domain's own boundary. Bodies are in the fine level only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Refine {
    pub x: [f64; 2],
    /// 3D only; absent: the whole width.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<[f64; 2]>,
    /// Absent: the whole depth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<[f64; 2]>,
    /// dp of the coarse level over dp of the fine one.
    #[serde(default = "d_refine_ratio")]
    pub ratio: u32,
    /// The exchange's flux correction, side by side of the box (sph's levels.rs,
    /// docs/solver.md): off by default, since in a 2D wave flume it keeps the water but not
    /// the wave (one correction for all sides, until 2026-12-18, piled water into the box).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub flux_correction: bool,
    /// The coarse level's time step over the fine level's (multiple time stepping, sph's
    /// levels.rs): 1 (the default) steps both with the smaller dt; n, from 2 up to `ratio`, lets
    /// the coarse level take one step while the fine one takes n, the two synchronised at the
    /// interface at the end of each coarse step.
    #[serde(default = "d_one", skip_serializing_if = "is_one_u32")]
    pub time_step_ratio: u32,
    /// Each level's buffer interpolated from both sides of the interface: from the other level's
    /// fluid and its buffer (this level's water as the other level holds it), not from its
    /// fluid alone (sph's levels.rs, `Levels::two_sided`; docs/solver.md). Off by default: under
    /// a wave without a current (the orbits carry the water back and forth across the
    /// interface) it does better than one-sided but is not right yet (a floating box's heave
    /// 4.3 % under the uniform fine run's in a progressive wave since the fine shell's corners
    /// are fed through both faces, 5.7 % before), and with a current it slows what crosses (a
    /// dam break's front 2-3 %).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub two_sided: bool,
    /// The share f of the difference form in the pressure term of the fine level's fluid beside
    /// the interface (sph's levels.rs, `Levels::pressure_difference`; docs/solver.md, "The
    /// buffers' irregular lattice under the hydrostatic pressure"): within the fine buffer's
    /// depth of the interface a fine fluid particle's own pressure enters p_a + p_b as p_a - 2
    /// f (p_a - p_k) (p_k the hydrostatic pressure two smoothing lengths down, so the free
    /// surface keeps the symmetric form), fading to the symmetric form over the next buffer
    /// depth. 0 (the default): symmetric everywhere; at most 0.5 (the whole difference form, 1,
    /// let the fluid beside the interface fall apart under a wave's orbits).
    #[serde(default, skip_serializing_if = "is_zero_f64")]
    pub pressure_difference: f64,
}
fn is_zero_f64(x: &f64) -> bool {
    *x == 0.0
}
fn d_refine_ratio() -> u32 {
    2
}
fn d_one() -> u32 {
    1
}
fn is_one_u32(n: &u32) -> bool {
    *n == 1
}

/// `[near_field]`: the near-field flume's distances, each a multiple of a length of the scene:
/// the hull's waterline length L_WL and its beam B at rest, and the decay depth 1/kappa of the
/// longest wave of the cases sized together (docs/near_field.md says why each default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NearField {
    /// The upstream wave zone (peaked at the inlet's plane), in L_WL.
    pub wave_zone: f64,
    /// The upstream wave zone's weight C(s; psi, beta) (relaxation's): the paper's narrow bell
    /// (0.1, 6) holds the wave only in the zone's first fifth; a wide one (0.5, 2) tapers it
    /// off over the whole zone, which releases the wave to the free water with less of the
    /// second wave the inlet sheds (docs/validation.md, "The near field's 2D twin").
    pub wave_zone_psi: f64,
    pub wave_zone_beta: f64,
    /// Free water from the wave zone's end to the bow, in L_WL.
    pub ahead: f64,
    /// The side's mirror plane's distance from the centre plane, in B.
    pub beside: f64,
    /// A wave zone along the side wall, its width in B (0: none, the wall alone, as the paper's
    /// periodic sides are).
    pub side_zone: f64,
    /// The water's depth, in 1/kappa.
    pub below: f64,
    /// The bottom's wave zone, its thickness in 1/kappa (0: none, a bare free-slip bottom).
    pub bottom_zone: f64,
    /// Free water from the transom to the outlet's current zone, in L_WL. The zone, which takes
    /// the wave out, reaches about 1.5 m (two 1/kappa of case 1) upstream: closer, it lowers
    /// and delays the wave at the hull (docs/validation.md, "The near field's 2D twin").
    pub behind: f64,
    /// The outlet's current zone, in L_WL.
    pub outlet_zone: f64,
    /// The inlet's and the outlet's buffer [m]; by default the kernel support and one dp, at
    /// least 0.15 m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub buffer: Option<f64>,
    /// A fine box around the hull at the near field's dp / `refine` (a `[refine]` of that
    /// ratio); 0, the default: one resolution throughout.
    pub refine: u32,
    /// The fine box's water around the hull at rest, ahead of the bow, behind the transom,
    /// beside the chine and below the keel, in kernel supports 2h of the coarse level (at
    /// least the coarse buffer's depth and a fine support); the box reaches the domain's top
    /// (an elevation gauge through it reads the fine level), and the side's mirror plane where
    /// less than a coarse support of coarse water would be left beside it.
    pub refine_margin: f64,
}

impl Default for NearField {
    fn default() -> NearField {
        NearField {
            wave_zone: 0.4,
            wave_zone_psi: 0.5,
            wave_zone_beta: 2.0,
            ahead: 0.1,
            beside: 1.5,
            side_zone: 0.0,
            below: 2.0,
            bottom_zone: 0.3,
            behind: 1.1,
            outlet_zone: 0.5,
            buffer: None,
            refine: 0,
            refine_margin: 1.7,
        }
    }
}

/// `[checks]`: invariants sph verifies every `interval` (checks.rs, docs/solver.md), on top of the
/// every-step ones; a run that fails one stops as on a blow-up (snapshot, exit code 3).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checks {
    /// Seconds between checks; 0 (the default) for every step.
    #[serde(default)]
    pub interval: f64,
    /// The fluid's and the bodies' energy (kinetic, potential, elastic) never above its start by
    /// more than `energy_tolerance` of the energy the scene can give up (the start's less that of
    /// its fluid settled flat on the domain's floor). Only for a closed scene: nothing enters,
    /// nothing is forced.
    #[serde(default)]
    pub energy: bool,
    #[serde(default = "default_energy_tolerance")]
    pub energy_tolerance: f64,
    /// The particle count within this fraction of its start (an open flume's steady count).
    pub count_band: Option<f64>,
    /// How many fluid particles may leave the domain other than through an outlet.
    #[serde(default)]
    pub lost: u64,
}

fn default_energy_tolerance() -> f64 {
    0.01
}

/// A damping layer: no damping at `from`, full `rate` [1/s] at `to` (the wall side), the rate
/// rising as the `power` of the distance from `from` (1: linear, the default; 2: quadratic, which
/// reflects less of a wave the layer's length or more: docs/validation.md, "Sponges").
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sponge {
    pub axis: Axis,
    pub from: f64,
    pub to: f64,
    pub rate: f64,
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub power: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GaugeKind {
    /// Free-surface elevation at (x, y).
    Elevation,
    /// Pressure at (x, y, z).
    Pressure,
    /// Surge front: distance along +x from `x` to the most advanced fluid particle.
    Front,
    /// Fluid velocity (u, w) at (x, y, z).
    Velocity,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gauge {
    pub name: String,
    pub kind: GaugeKind,
    pub x: f64,
    #[serde(default)]
    pub y: f64,
    /// Probe height, for pressure gauges.
    pub z: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dof {
    Surge,
    Sway,
    Heave,
    Roll,
    Pitch,
    Yaw,
}

impl Dof {
    pub const ALL: [Dof; 6] = [
        Dof::Surge,
        Dof::Sway,
        Dof::Heave,
        Dof::Roll,
        Dof::Pitch,
        Dof::Yaw,
    ];

    /// The name in case files.
    pub fn name(self) -> &'static str {
        ["surge", "sway", "heave", "roll", "pitch", "yaw"][self as usize]
    }

    /// The DOF by its case-file name.
    pub fn parse(name: &str) -> Option<Dof> {
        Dof::ALL.into_iter().find(|d| d.name() == name)
    }

    /// Its column of a body series (docs/formats.md, `body_<name>.csv`).
    pub fn column(self) -> &'static str {
        ["x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad"][self as usize]
    }

    /// A rotation (rad), not a translation (m).
    pub fn is_angle(self) -> bool {
        matches!(self, Dof::Roll | Dof::Pitch | Dof::Yaw)
    }
}

/// A rigid body from a closed STL surface.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    pub name: String,
    /// STL path, relative to the case file's folder.
    pub stl: PathBuf,
    pub mass: f64,
    /// Centre of gravity in the STL's own coordinates [m].
    pub cog: [f64; 3],
    /// Principal moments of inertia about the CG [kg m^2]: I_xx, I_yy, I_zz.
    pub inertia: [f64; 3],
    /// Free degrees of freedom; the others are held.
    pub dof: Vec<Dof>,
    /// Where the CG is placed in the domain at t = 0 [m].
    pub position: [f64; 3],
    /// Initial attitude [rad]: roll about x, pitch (trim, bow up positive) about y, yaw about z.
    #[serde(default)]
    pub rotation: [f64; 3],
    /// Initial velocity of the CG [m/s]; non-zero only along free degrees of freedom.
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Initial angular velocity [rad/s] about x, y, z; non-zero only along free ones.
    #[serde(default)]
    pub angular_velocity: [f64; 3],
    /// A constant external force on the CG [N] (world frame), beside weight and the fluid.
    #[serde(default)]
    pub force: [f64; 3],
    /// Prescribed motion: a CSV of `time_s, x_m, y_m, z_m, roll_rad, pitch_rad, yaw_rad` (the
    /// body series' columns), relative to the case file; the body follows it instead of the
    /// loads (forced-oscillation tests), and `dof` must then be empty.
    pub motion: Option<PathBuf>,
    /// The body's boundary condition; default: the walls' method (DBC without walls).
    pub boundary: Option<BoundaryMethod>,
    /// mDBC: whether the fluid sticks to the body or slides along it.
    #[serde(default)]
    pub slip: Slip,
    /// The body is held where it starts until this time [s], then free in `dof`: the fluid
    /// settles around it first (the lattice's start-up currents, the free surface finding its
    /// level at the hull) and the body is released into still water, as a towing tank's model is
    /// let go (DualSPHysics's FtPause). Its loads are written from t = 0. Default 0, and then
    /// not serialised, so that a case without it keeps the fingerprint a checkpoint made before
    /// the field existed holds (`sph --resume`).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub release: f64,
    /// The STL's unit in metres: 0.001 for a file in millimetres. The mesh is scaled by it as
    /// it is read; `cog` is in metres in the scaled frame. Default 1 (not serialised then, so
    /// existing checkpoints keep their fingerprint).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub stl_scale: f64,
    /// Vertices closer than this [m, after stl_scale] are welded into one (a CAD export's
    /// slightly mismatched seams). Default 0: only vertices of equal value (+0 and -0 too).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub weld: f64,
    /// Which lattice the body's particles stand on (gencase). Default `flume`, and then not
    /// serialised (existing checkpoints keep their fingerprint).
    #[serde(default, skip_serializing_if = "BodyLattice::is_flume")]
    pub lattice: BodyLattice,
    /// How the fluid's pressure on the body is summed (sph's effects/surface_pressure.rs).
    /// Default `pairs`, and then not serialised (existing checkpoints keep their fingerprint).
    #[serde(default, skip_serializing_if = "BodyLoads::is_pairs")]
    pub loads: BodyLoads,
}

/// How a body's pressure load is found. The viscous part is the pair loop's either way.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyLoads {
    /// The pair loop's symmetric pressure term summed over the body's particles (as
    /// DualSPHysics does): where the fluid's support is cut at the body's waterline it adds a
    /// force of about 0.1 rho g h^2 per waterline in still water (docs/validation.md, "Buoyancy
    /// against h / draft").
    #[default]
    Pairs,
    /// The pressure of the fluid integrated over the body's mesh: at points spread over its
    /// triangles, the density of the nearest body particle's mDBC ghost node extrapolated
    /// linearly to the point (its first-order gradient), through the equation of state. mDBC
    /// bodies only.
    Surface,
}

impl BodyLoads {
    fn is_pairs(&self) -> bool {
        *self == BodyLoads::Pairs
    }
}

/// The lattice a body's particles are made on.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BodyLattice {
    /// The flume's own lattice, the fluid's: the body's particles are the lattice points inside
    /// the placed mesh, one dp from the fluid's everywhere. A body started at an angle (a
    /// heeled hull) then stands on a lattice turned against its own axes, so its particles are
    /// not symmetric as its mesh is (a staircase of up to dp on either chine).
    #[default]
    Flume,
    /// The body's own axes: the particles are made with the mesh upright at `position` (on the
    /// flume's lattice, symmetric about a centre plane on a lattice plane or midway between two)
    /// and then turned by `rotation` about the CG with their surface points and normals; the
    /// fluid leaves empty the flume's lattice points inside the placed mesh and those closer
    /// than gencase's minimum gap to a body particle. For a body released at an angle it should
    /// come back to: the roll decay's heeled hull.
    Body,
}

impl BodyLattice {
    fn is_flume(&self) -> bool {
        *self == BodyLattice::Flume
    }
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn one() -> f64 {
    1.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

/// A case-file error: the file, the line when known, the field and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseError {
    pub file: PathBuf,
    pub line: Option<usize>,
    pub field: Option<String>,
    pub message: String,
}

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ": {field}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for CaseError {}

/// A validation finding before the file and line are attached.
#[derive(Debug)]
struct Issue {
    field: String,
    message: String,
}

fn issue(field: impl Into<String>, message: impl Into<String>) -> Issue {
    Issue {
        field: field.into(),
        message: message.into(),
    }
}

type Check = Result<(), Issue>;

fn finite_positive(field: &str, v: f64) -> Check {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(issue(field, format!("= {v}: must be a finite number > 0")))
    }
}

fn in_range(field: &str, v: f64, lo: f64, hi: f64) -> Check {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(issue(
            field,
            format!("= {v}: allowed range is [{lo}, {hi}]"),
        ))
    }
}

fn interval(field: &str, r: [f64; 2]) -> Check {
    if r[0].is_finite() && r[1].is_finite() && r[0] < r[1] {
        Ok(())
    } else {
        Err(issue(
            field,
            format!("= {r:?}: needs [min, max] with min < max"),
        ))
    }
}

impl Case {
    /// Reads and validates a case file.
    pub fn load(path: &Path) -> Result<Case, CaseError> {
        let source = std::fs::read_to_string(path).map_err(|e| CaseError {
            file: path.to_path_buf(),
            line: None,
            field: None,
            message: format!("cannot read case file: {e}"),
        })?;
        Case::from_str_at(&source, path)
    }

    /// Parses and validates case text; `path` names it in errors and anchors relative paths.
    pub fn from_str_at(source: &str, path: &Path) -> Result<Case, CaseError> {
        let mut case: Case = toml::from_str(source).map_err(|e| {
            let line = e
                .span()
                .map(|s| source[..s.start.min(source.len())].matches('\n').count() + 1);
            let mut message = e.message().trim().replace('\n', " ");
            let field = line.and_then(|l| locate::field_at_line(source, l));
            if field.as_deref() == Some("relaxation") && message.contains("expected a sequence") {
                message += ": relaxation zones are a list, `[[relaxation]]` (one table each)";
            }
            CaseError {
                file: path.to_path_buf(),
                line,
                field,
                message,
            }
        })?;
        case.path = path.to_path_buf();
        case.source = source.to_string();
        case.validate()?;
        Ok(case)
    }

    /// Overrides the resolution (the Makefile's DP and COEFH) and validates again.
    pub fn with_resolution(
        mut self,
        dp: Option<f64>,
        coefh: Option<f64>,
    ) -> Result<Case, CaseError> {
        if let Some(dp) = dp {
            self.resolution.dp = dp;
        }
        if let Some(c) = coefh {
            self.resolution.coefh = c;
        }
        self.validate().map_err(|mut e| {
            let overridden = match e.field.as_deref() {
                Some("resolution.dp") => dp.is_some(),
                Some("resolution.coefh") => coefh.is_some(),
                _ => false,
            };
            if overridden {
                e.message += " (the value given on the command line)";
            }
            e
        })?;
        Ok(self)
    }

    fn error(&self, i: Issue) -> CaseError {
        CaseError {
            file: self.path.clone(),
            line: locate::find_line(&self.source, &i.field),
            field: Some(i.field),
            message: i.message,
        }
    }

    /// Folder that relative paths in the case are taken from.
    pub fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }

    /// Smoothing length h = coefh sqrt(D dp^2).
    pub fn h(&self) -> f64 {
        self.resolution.coefh * (self.dimension as f64).sqrt() * self.resolution.dp
    }

    /// Kernel support radius 2h.
    pub fn support(&self) -> f64 {
        2.0 * self.h()
    }

    /// The inlet's inner plane at spacing dp: the end of the lattice columns gencase makes
    /// buffer (points x0 + (i + 1/2) dp below x0 + length), x0 + n dp; None without an inlet.
    /// sph's open boundary turns its particles fluid there and `rao waves` measures from it.
    pub fn inlet_plane(&self, dp: f64) -> Option<f64> {
        self.inlet
            .as_ref()
            .map(|i| self.domain.x[0] + (i.length / dp - 0.5 - 1e-9).ceil().max(0.0) * dp)
    }

    /// Still-water depth of the flume (0 when the domain starts dry).
    pub fn water_depth(&self) -> f64 {
        if self.domain.still_water {
            -self.domain.z[0]
        } else {
            0.0
        }
    }

    /// Tallest column of fluid at rest: the still water or the highest fluid block.
    pub fn fluid_height(&self) -> f64 {
        let zi = self.dimension as usize - 1;
        self.fluid_block
            .iter()
            .map(|b| b.max[zi] - self.domain.z[0])
            .fold(self.water_depth(), f64::max)
    }

    pub fn current_u0(&self) -> f64 {
        self.current.as_ref().map_or(0.0, |c| c.u0)
    }

    /// The wave with all parameters resolved, if the case has one.
    pub fn resolved_wave(&self) -> Option<ResolvedWave> {
        self.wave
            .as_ref()
            .map(|w| self.resolve(w).expect("validated"))
    }

    fn resolve(&self, w: &Wave) -> Result<ResolvedWave, Issue> {
        let g = self.fluid.gravity;
        let depth = w.depth.unwrap_or(self.water_depth());
        finite_positive("wave.depth", depth)?;
        let given: Vec<(&str, f64)> = [
            ("omega_gen", w.omega_gen),
            ("period", w.period.map(|t| 2.0 * std::f64::consts::PI / t)),
            (
                "frequency",
                w.frequency.map(|f| 2.0 * std::f64::consts::PI * f),
            ),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| (k, v)))
        .collect();
        let kappas: Vec<(&str, f64)> = [
            ("kappa", w.kappa),
            (
                "wavelength",
                w.wavelength.map(|l| 2.0 * std::f64::consts::PI / l),
            ),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| (k, v)))
        .collect();
        for (k, v) in [
            ("omega_gen", w.omega_gen),
            ("period", w.period),
            ("frequency", w.frequency),
            ("kappa", w.kappa),
            ("wavelength", w.wavelength),
        ] {
            if let Some(v) = v {
                finite_positive(&format!("wave.{k}"), v)?;
            }
        }
        if given.len() > 1 {
            return Err(issue(
                format!("wave.{}", given[1].0),
                format!(
                    "give only one of omega_gen, period, frequency (found {} and {})",
                    given[0].0, given[1].0
                ),
            ));
        }
        if kappas.len() > 1 {
            return Err(issue(
                "wave.wavelength",
                "give only one of kappa, wavelength",
            ));
        }
        let (omega, kappa) = match (given.first(), kappas.first()) {
            (None, None) => {
                return Err(issue(
                    "wave",
                    "needs a frequency (omega_gen, period or frequency) or a wavenumber (kappa or wavelength)",
                ));
            }
            (Some(&(_, om)), None) => (om, dispersion_kappa(om, depth, g, w.dispersion)),
            (None, Some(&(_, k))) => (dispersion_omega(k, depth, g, w.dispersion), k),
            (Some(&(name, om)), Some(&(kname, k))) => {
                let om_d = dispersion_omega(k, depth, g, w.dispersion);
                let rel = (om - om_d).abs() / om_d;
                if rel > DISPERSION_TOLERANCE {
                    return Err(issue(
                        format!("wave.{name}"),
                        format!(
                            "inconsistent with wave.{kname}: the {} dispersion relation gives omega = {om_d:.4} rad/s for kappa = {k:.4} 1/m, the case gives {om:.4} ({:.2} % off, allowed {:.1} %)",
                            w.dispersion.name(),
                            100.0 * rel,
                            100.0 * DISPERSION_TOLERANCE
                        ),
                    ));
                }
                (om, k)
            }
        };
        Ok(ResolvedWave {
            omega_gen: omega,
            kappa,
            height: w.height,
            depth,
            dispersion: w.dispersion,
            gravity: g,
            start: w.start,
            ramp: w.ramp,
        })
    }

    /// The fastest speed the scene is expected to reach [m/s]: U0 plus the wave's orbital
    /// speed in a flume, and the front of a collapsing fluid block, 2 sqrt(g H) with H its top
    /// above the domain's bottom (Ritter's ideal dam-break front, which a released column
    /// approaches), whichever is larger.
    pub fn fastest_speed(&self) -> f64 {
        let wave = self.resolved_wave().map_or(0.0, |w| w.orbital_speed());
        let flow = self.current_u0().abs() + wave;
        let zi = self.dimension as usize - 1;
        let front = self
            .fluid_block
            .iter()
            .map(|b| 2.0 * (self.fluid.gravity * (b.max[zi] - self.domain.z[0]).max(0.0)).sqrt())
            .fold(0.0, f64::max);
        flow.max(front)
    }

    /// The smallest c0 the Mach limit allows: 10 times the fastest expected speed, and at
    /// least 10 sqrt(g H_fluid), so that the hydrostatic compression rho0 g H / (rho0 c0^2) of
    /// the deepest water stays under 1 % even where nothing moves.
    pub fn c0_min(&self) -> f64 {
        let column = (self.fluid.gravity * self.fluid_height()).sqrt();
        MACH_FACTOR * self.fastest_speed().max(column)
    }

    /// The speed of sound in use: the case's c0, or [`Case::c0_min`].
    pub fn c0(&self) -> f64 {
        self.fluid.c0.unwrap_or_else(|| self.c0_min())
    }

    /// The effects the scene calls for, in the order the solver applies them. Names hold no
    /// commas or spaces, so they can be listed in a CSV cell.
    pub fn effects(&self) -> Vec<String> {
        let snake = |s: String| {
            let mut out = String::new();
            for (i, ch) in s.chars().enumerate() {
                if ch.is_uppercase() {
                    if i > 0 {
                        out.push('_');
                    }
                    out.extend(ch.to_lowercase());
                } else {
                    out.push(ch);
                }
            }
            out
        };
        let mut e = vec![format!("{}d", self.dimension), "gravity".to_string()];
        if self.fluid.alpha > 0.0 {
            e.push(format!("artificial_viscosity(alpha={})", self.fluid.alpha));
        }
        if self.fluid.nu > 0.0 {
            e.push(format!("laminar_viscosity(nu={:e})", self.fluid.nu));
        }
        match self.fluid.density_diffusion {
            DiffusionKind::None => {}
            k => e.push(format!(
                "density_diffusion({}:delta={})",
                snake(format!("{k:?}")),
                self.fluid.delta
            )),
        }
        if let Some(w) = &self.walls {
            let sides: Vec<String> = w.sides.iter().map(|s| snake(format!("{s:?}"))).collect();
            e.push(format!(
                "walls({}:{})",
                snake(format!("{:?}", w.method)),
                sides.join("+")
            ));
        }
        if !self.body.is_empty() {
            e.push(format!(
                "bodies({}{})",
                self.body.len(),
                if self.surface_loads() {
                    ", surface_pressure"
                } else {
                    ""
                }
            ));
        }
        for (on, name) in [
            (self.current.is_some(), "current"),
            (self.wave.is_some(), "wave"),
            (self.inlet.is_some(), "inlet"),
            (self.outlet.is_some(), "outlet"),
            (!self.relaxation.is_empty(), "relaxation"),
            (self.periodic_y, "periodic_y"),
            (self.symmetry_y0, "symmetry_y0"),
            (self.mirror_y_max, "mirror_y_max"),
        ] {
            if on {
                e.push(name.to_string());
            }
        }
        if !self.sponge.is_empty() {
            e.push(format!("sponge({})", self.sponge.len()));
        }
        if !self.gauge.is_empty() {
            e.push(format!("gauges({})", self.gauge.len()));
        }
        if self.checks.is_some() {
            e.push("checks".to_string());
        }
        e
    }

    /// Checks every rule that needs only the case text. Called by `load`.
    pub fn validate(&self) -> Result<(), CaseError> {
        self.check().map_err(|i| self.error(i))
    }

    fn check(&self) -> Check {
        if self.version != CASE_VERSION {
            return Err(issue(
                "version",
                format!(
                    "= {}: this build reads case version {CASE_VERSION}",
                    self.version
                ),
            ));
        }
        if self.name.trim().is_empty() {
            return Err(issue("name", "must not be empty"));
        }
        if self.dimension != 2 && self.dimension != 3 {
            return Err(issue(
                "dimension",
                format!("= {}: allowed values are 2 and 3", self.dimension),
            ));
        }
        let three_d = self.dimension == 3;
        let r = &self.resolution;
        finite_positive("resolution.dp", r.dp)?;
        in_range("resolution.coefh", r.coefh, 0.5, 3.0)?;

        let f = &self.fluid;
        finite_positive("fluid.rho0", f.rho0)?;
        in_range("fluid.gamma", f.gamma, 1.0, 10.0)?;
        in_range("fluid.gravity", f.gravity, 0.0, 100.0)?;
        in_range("fluid.alpha", f.alpha, 0.0, 1.0)?;
        in_range("fluid.nu", f.nu, 0.0, 0.1)?;
        in_range("fluid.delta", f.delta, 0.0, 1.0)?;

        let d = &self.domain;
        interval("domain.x", d.x)?;
        interval("domain.z", d.z)?;
        match (three_d, d.y) {
            (true, None) => return Err(issue("domain", "a 3D case needs domain.y = [min, max]")),
            (false, Some(_)) => {
                return Err(issue(
                    "domain.y",
                    "a 2D case lies in the x-z plane: remove domain.y",
                ));
            }
            (true, Some(y)) => interval("domain.y", y)?,
            _ => {}
        }
        let min_extent = 4.0 * r.dp;
        for (name, ext) in [("domain.x", d.x[1] - d.x[0]), ("domain.z", d.z[1] - d.z[0])]
            .into_iter()
            .chain(d.y.map(|y| ("domain.y", y[1] - y[0])))
        {
            if ext < min_extent {
                return Err(issue(
                    name,
                    format!("extent {ext} m is under 4 particles (4 dp = {min_extent} m)"),
                ));
            }
        }
        if d.still_water && !(d.z[0] < 0.0 && d.z[1] > 0.0) {
            return Err(issue(
                "domain.z",
                format!(
                    "= {:?}: still water fills from the bottom to z = 0, so needs z_min < 0 < z_max (or still_water = false)",
                    d.z
                ),
            ));
        }
        if d.still_water && -d.z[0] < 2.0 * r.dp {
            return Err(issue("domain.z", "still water shallower than 2 dp"));
        }
        self.check_blocks()?;
        if !d.still_water && self.fluid_block.is_empty() {
            return Err(issue(
                "domain.still_water",
                "= false and no fluid_block: the scene has no fluid",
            ));
        }

        finite_positive("time.end", self.time.end)?;
        in_range("time.cfl", self.time.cfl, 1e-3, 1.0)?;
        in_range(
            "time.verlet_steps",
            self.time.verlet_steps as f64,
            1.0,
            10_000.0,
        )?;
        if self.time.integrator == Integrator::Verlet && self.refine.is_some() {
            return Err(issue(
                "time.integrator",
                "= \"verlet\" with [refine]: two levels step together through the Symplectic's predictor and corrector (sph's levels.rs); use \"symplectic\"",
            ));
        }
        let o = &self.output;
        in_range(
            "output.snapshot_interval",
            o.snapshot_interval,
            0.0,
            f64::MAX,
        )?;
        in_range("output.gauge_interval", o.gauge_interval, 0.0, f64::MAX)?;
        in_range(
            "output.checkpoint_interval",
            o.checkpoint_interval,
            0.0,
            f64::MAX,
        )?;

        if let Some(c) = &self.current {
            in_range("current.u0", c.u0, 0.0, 100.0)?;
        }
        self.check_wave()?;
        self.check_walls()?;
        self.check_open_boundaries()?;
        self.check_y_treatment()?;
        self.check_sponges()?;
        self.check_near_field()?;
        self.check_refine()?;
        self.check_gauges()?;
        self.check_body_fields()?;
        self.check_checks()?;

        if let Some(c0) = f.c0 {
            finite_positive("fluid.c0", c0)?;
            let min = self.c0_min();
            if c0 < min * (1.0 - 1e-9) {
                return Err(issue(
                    "fluid.c0",
                    format!(
                        "= {c0}: below {min:.2} m/s, 10 times the fastest expected speed ({:.2} m/s: current plus orbital speed, or a collapsing column's front 2 sqrt(g H)) and 10 sqrt(g H) of the deepest water (Mach < 0.1 keeps density variations under 1 %)",
                        self.fastest_speed()
                    ),
                ));
            }
        }
        Ok(())
    }

    fn check_blocks(&self) -> Check {
        let n = self.dimension as usize;
        for (i, b) in self.fluid_block.iter().enumerate() {
            let f = format!("fluid_block[{i}]");
            if b.min.len() != n || b.max.len() != n {
                return Err(issue(
                    format!("{f}.min"),
                    format!(
                        "needs {n} coordinates ({}) in a {n}D case",
                        if n == 2 { "x, z" } else { "x, y, z" }
                    ),
                ));
            }
            let ranges = self.domain_ranges();
            for (k, range) in ranges.iter().enumerate() {
                if !(b.min[k] < b.max[k]) {
                    return Err(issue(
                        format!("{f}.max"),
                        format!("max must exceed min in coordinate {k}"),
                    ));
                }
                if b.min[k] < range[0] - 1e-12 || b.max[k] > range[1] + 1e-12 {
                    return Err(issue(
                        format!("{f}.max"),
                        format!("block {:?}..{:?} leaves the domain", b.min, b.max),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Domain ranges per coordinate in file order: [x, z] in 2D, [x, y, z] in 3D.
    pub fn domain_ranges(&self) -> Vec<[f64; 2]> {
        let d = &self.domain;
        match d.y {
            Some(y) if self.dimension == 3 => vec![d.x, y, d.z],
            _ => vec![d.x, d.z],
        }
    }

    fn check_wave(&self) -> Check {
        let Some(w) = &self.wave else { return Ok(()) };
        finite_positive("wave.height", w.height)?;
        in_range("wave.start", w.start, 0.0, f64::MAX)?;
        in_range("wave.ramp", w.ramp, 0.0, f64::MAX)?;
        let rw = self.resolve(w)?;
        if self.domain.still_water
            && w.dispersion == Dispersion::Finite
            && rw.depth < self.water_depth() - 1e-9
        {
            return Err(issue(
                "wave.depth",
                format!(
                    "= {}: the finite-depth profile is undefined below z = -{} but the flume is {} m deep",
                    rw.depth,
                    rw.depth,
                    self.water_depth()
                ),
            ));
        }
        let hl = w.height / rw.lambda();
        if hl > BREAKING_STEEPNESS {
            return Err(issue(
                "wave.height",
                format!(
                    "= {} m: breaking wave, H/lambda = {hl:.3} exceeds 1/7 = {BREAKING_STEEPNESS:.3} (lambda = {:.3} m)",
                    w.height,
                    rw.lambda()
                ),
            ));
        }
        if w.height > BREAKING_DEPTH_RATIO * rw.depth {
            return Err(issue(
                "wave.height",
                format!(
                    "= {} m: depth-limited breaking, H/d = {:.3} exceeds {BREAKING_DEPTH_RATIO}",
                    w.height,
                    w.height / rw.depth
                ),
            ));
        }
        let per_h = w.height / self.resolution.dp;
        if per_h < MIN_PARTICLES_PER_WAVE_HEIGHT {
            return Err(issue(
                "resolution.dp",
                format!(
                    "= {}: only {per_h:.2} particles per wave height H = {} m (need at least {MIN_PARTICLES_PER_WAVE_HEIGHT}; the literature recommends 10)",
                    self.resolution.dp, w.height
                ),
            ));
        }
        Ok(())
    }

    fn check_walls(&self) -> Check {
        let Some(w) = &self.walls else { return Ok(()) };
        for (i, s) in w.sides.iter().enumerate() {
            let f = "walls.sides";
            if w.sides[..i].contains(s) {
                return Err(issue(f, format!("{s:?} listed twice")));
            }
            let y_side = matches!(s, Side::YMin | Side::YMax);
            if y_side && self.dimension == 2 {
                return Err(issue(f, format!("{s:?}: a 2D case has no y walls")));
            }
            if y_side && self.periodic_y {
                return Err(issue(f, format!("{s:?}: periodic_y replaces the y walls")));
            }
            if *s == Side::YMin && self.symmetry_y0 {
                return Err(issue(
                    f,
                    "y_min: the symmetry plane replaces the y_min wall",
                ));
            }
            if *s == Side::YMax && self.mirror_y_max {
                return Err(issue(f, "y_max: the mirror plane replaces the y_max wall"));
            }
            if *s == Side::XMin && self.inlet.is_some() {
                return Err(issue(f, "x_min: the inlet is there"));
            }
            if *s == Side::XMax && self.outlet.is_some() {
                return Err(issue(f, "x_max: the outlet is there"));
            }
        }
        for (i, s) in w.free_slip.iter().enumerate() {
            let f = "walls.free_slip";
            if !w.sides.contains(s) {
                return Err(issue(f, format!("{s:?} is not one of walls.sides")));
            }
            if w.free_slip[..i].contains(s) {
                return Err(issue(f, format!("{s:?} listed twice")));
            }
            if w.method == BoundaryMethod::Dbc {
                return Err(issue(
                    f,
                    "free-slip walls need method = \"mdbc\" (a DBC wall has no ghost velocity to keep)",
                ));
            }
        }
        Ok(())
    }

    fn check_open_boundaries(&self) -> Check {
        let support = self.support();
        let len = self.domain.x[1] - self.domain.x[0];
        if let Some(i) = &self.inlet {
            if !(i.length >= support) {
                return Err(issue(
                    "inlet.length",
                    format!(
                        "= {}: the buffer must be at least one kernel support deep (2h = {support:.4} m)",
                        i.length
                    ),
                ));
            }
            if i.length > 0.5 * len {
                return Err(issue(
                    "inlet.length",
                    format!("= {}: longer than half the domain", i.length),
                ));
            }
            if i.grid_nt < 8 {
                return Err(issue(
                    "inlet.grid_nt",
                    format!("= {}: at least 8 samples per period", i.grid_nt),
                ));
            }
            if self.wave.is_none() && self.current.is_none() {
                return Err(issue(
                    "inlet",
                    "an inlet needs a [wave] or a [current] to impose",
                ));
            }
            if !self.domain.still_water {
                return Err(issue(
                    "inlet",
                    "an inlet feeds still water: domain.still_water must be true",
                ));
            }
        }
        if let Some(o) = &self.outlet {
            if !(o.length >= support) {
                return Err(issue(
                    "outlet.length",
                    format!(
                        "= {}: the buffer must be at least one kernel support deep (2h = {support:.4} m)",
                        o.length
                    ),
                ));
            }
            if o.length > 0.5 * len {
                return Err(issue(
                    "outlet.length",
                    format!("= {}: longer than half the domain", o.length),
                ));
            }
        }
        if (self.inlet.is_some() || self.outlet.is_some())
            && self
                .walls
                .as_ref()
                .is_some_and(|w| w.method == BoundaryMethod::Dbc)
        {
            // A DBC wall particle by an open end sees the flow from one side only: its density
            // (integrated by continuity) grows until the run stops (measured: the bottom's last
            // column under a 1 m/s outlet left the density band within 0.1 s).
            return Err(issue(
                "walls.method",
                "= \"dbc\": open boundaries need mDBC walls (\"mdbc\"): a DBC wall particle by an open end sees the flow from one side only and its density grows without bound",
            ));
        }
        // The open water between the buffers (a zone may touch a buffer, not reach into it:
        // the buffer's velocity is imposed, the zone's blending would fight it).
        let open = self.open_water();
        let tol = 1e-9 * len;
        for (k, r) in self.relaxation.iter().enumerate() {
            let f = |name: &str| format!("relaxation[{k}].{name}");
            let range = self.axis_range(r.axis, &f("axis"))?;
            let a = r.axis.name();
            if !(r.from < r.to) || r.from < range[0] - tol || r.to > range[1] + tol {
                return Err(issue(
                    f("to"),
                    format!(
                        "zone [{}, {}] must satisfy from < to inside the domain {a} = {range:?}",
                        r.from, r.to
                    ),
                ));
            }
            match (r.axis, r.x_range) {
                (Axis::X, Some(_)) => {
                    return Err(issue(
                        f("x_range"),
                        "an x zone's extent along x is [from, to]: remove x_range",
                    ));
                }
                (_, Some(xr)) if !(xr[0] < xr[1]) => {
                    return Err(issue(f("x_range"), format!("= {xr:?}: must be increasing")));
                }
                _ => {}
            }
            let along = r.x_extent(open);
            if along[0] < open[0] - tol || along[1] > open[1] + tol {
                return Err(issue(
                    f(if r.axis == Axis::X { "to" } else { "x_range" }),
                    format!(
                        "zone x = [{}, {}] reaches into a buffer: the open water between the inlet and the outlet is [{}, {}] m",
                        along[0], along[1], open[0], open[1]
                    ),
                ));
            }
            if r.target == RelaxTarget::Wave && self.wave.is_none() {
                return Err(issue(
                    f("target"),
                    "= \"wave\": the case has no [wave] to relax to",
                ));
            }
            // Zones along one axis may not overlap; a y or z zone may cross an x zone (a
            // particle in both is blended by each in turn, in the case's order).
            if let Some((j, o)) = self.relaxation[..k]
                .iter()
                .enumerate()
                .find(|(_, o)| o.axis == r.axis && r.from < o.to - tol && o.from < r.to - tol)
            {
                return Err(issue(
                    f("from"),
                    format!(
                        "zone [{}, {}] overlaps relaxation[{j}] [{}, {}]",
                        r.from, r.to, o.from, o.to
                    ),
                ));
            }
            in_range(&f("psi"), r.psi, 1e-3, 1.0)?;
            in_range(&f("beta"), r.beta, 0.1, 50.0)?;
            in_range(&f("rate"), r.rate, 1e-3, 1e6)?;
        }
        Ok(())
    }

    /// The open water along x between the inlet's and the outlet's buffers (the domain's x
    /// where there is neither).
    pub fn open_water(&self) -> [f64; 2] {
        let x = self.domain.x;
        [
            self.inlet.as_ref().map_or(x[0], |i| x[0] + i.length),
            self.outlet.as_ref().map_or(x[1], |o| x[1] - o.length),
        ]
    }

    fn check_y_treatment(&self) -> Check {
        if self.dimension == 2 && self.periodic_y {
            return Err(issue("periodic_y", "a 2D case has no y direction"));
        }
        if self.dimension == 2 && self.symmetry_y0 {
            return Err(issue("symmetry_y0", "a 2D case has no y direction"));
        }
        if self.dimension == 2 && self.mirror_y_max {
            return Err(issue("mirror_y_max", "a 2D case has no y direction"));
        }
        if self.mirror_y_max && self.periodic_y {
            return Err(issue(
                "mirror_y_max",
                "cannot combine a mirror plane at y_max with periodic_y",
            ));
        }
        if self.mirror_y_max {
            let y = self.domain.y.expect("3D");
            if !(y[1] - y[0] >= 2.0 * self.support()) {
                return Err(issue(
                    "domain.y",
                    format!(
                        "= {y:?}: a mirror plane at y_max needs the domain at least two kernel supports wide ({:.4} m), so no particle sees two images",
                        2.0 * self.support()
                    ),
                ));
            }
        }
        if self.symmetry_y0 {
            let y = self.domain.y.expect("3D");
            if y[0] != 0.0 {
                return Err(issue(
                    "domain.y",
                    format!(
                        "= {y:?}: with symmetry_y0 the domain is the y >= 0 half, so y_min must be 0"
                    ),
                ));
            }
            if self.periodic_y {
                return Err(issue(
                    "symmetry_y0",
                    "cannot combine the y = 0 symmetry plane with periodic_y",
                ));
            }
            // Only a body symmetric about y = 0 can be cut there: its CG on the plane, no roll
            // and no yaw (gencase checks that its mesh is symmetric too).
            for (i, b) in self.body.iter().enumerate() {
                let f = format!("body[{i}]");
                if b.position[1] != 0.0 {
                    return Err(issue(
                        format!("{f}.position"),
                        format!(
                            "y = {}: with symmetry_y0 the body's CG must lie on the plane y = 0",
                            b.position[1]
                        ),
                    ));
                }
                if b.rotation[0] != 0.0 || b.rotation[2] != 0.0 {
                    return Err(issue(
                        format!("{f}.rotation"),
                        format!(
                            "roll {} and yaw {} rad: with symmetry_y0 the body may only pitch (roll and yaw would make it lopsided about y = 0)",
                            b.rotation[0], b.rotation[2]
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    fn check_checks(&self) -> Check {
        let Some(c) = &self.checks else { return Ok(()) };
        in_range("checks.interval", c.interval, 0.0, f64::MAX)?;
        finite_positive("checks.energy_tolerance", c.energy_tolerance)?;
        if let Some(b) = c.count_band
            && !(b > 0.0 && b < 1.0)
        {
            return Err(issue(
                "checks.count_band",
                format!("= {b}: a fraction of the starting count, in (0, 1)"),
            ));
        }
        if c.energy {
            // What feeds energy in that the check cannot count.
            let fed = [
                (self.inlet.is_some(), "an inlet"),
                (self.outlet.is_some(), "an outlet"),
                (!self.relaxation.is_empty(), "relaxation zones"),
                (
                    self.body.iter().any(|b| b.motion.is_some()),
                    "a body with a prescribed motion",
                ),
            ];
            if let Some((_, what)) = fed.iter().find(|(on, _)| *on) {
                return Err(issue(
                    "checks.energy",
                    format!(
                        "the energy bound is for a closed scene, and this one has {what} (energy comes in or goes out uncounted): leave energy out"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The domain's extent along an axis (a 2D case has no y).
    fn axis_range(&self, axis: Axis, field: &str) -> Result<[f64; 2], Issue> {
        Ok(match axis {
            Axis::X => self.domain.x,
            Axis::Y => match self.domain.y {
                Some(y) => y,
                None => return Err(issue(field, "a 2D case has no y axis")),
            },
            Axis::Z => self.domain.z,
        })
    }

    fn check_near_field(&self) -> Check {
        let Some(n) = &self.near_field else {
            return Ok(());
        };
        let f = |name: &str| format!("near_field.{name}");
        for (name, v) in [
            ("wave_zone", n.wave_zone),
            ("ahead", n.ahead),
            ("side_zone", n.side_zone),
            ("bottom_zone", n.bottom_zone),
            ("behind", n.behind),
        ] {
            in_range(&f(name), v, 0.0, 100.0)?;
        }
        for (name, v) in [
            ("beside", n.beside),
            ("below", n.below),
            ("outlet_zone", n.outlet_zone),
        ] {
            finite_positive(&f(name), v)?;
        }
        if let Some(b) = n.buffer {
            finite_positive(&f("buffer"), b)?;
        }
        // The ranges a relaxation zone's psi and beta take (the zone is written with them).
        in_range(&f("wave_zone_psi"), n.wave_zone_psi, 1e-3, 1.0)?;
        in_range(&f("wave_zone_beta"), n.wave_zone_beta, 0.1, 50.0)?;
        if n.side_zone >= n.beside - 0.5 {
            return Err(issue(
                f("side_zone"),
                format!(
                    "= {}: the side zone must leave water beside the hull (beside = {} B, the hull's half-beam 0.5 B)",
                    n.side_zone, n.beside
                ),
            ));
        }
        if n.bottom_zone >= n.below {
            return Err(issue(
                f("bottom_zone"),
                format!(
                    "= {}: thicker than the water (below = {})",
                    n.bottom_zone, n.below
                ),
            ));
        }
        Ok(())
    }

    fn check_refine(&self) -> Check {
        let Some(r) = &self.refine else {
            return Ok(());
        };
        interval("refine.x", r.x)?;
        if let Some(y) = r.y {
            if self.dimension != 3 {
                return Err(issue("refine.y", "is for a 3D case only"));
            }
            interval("refine.y", y)?;
        }
        if let Some(z) = r.z {
            interval("refine.z", z)?;
        }
        if !(2..=4).contains(&r.ratio) {
            return Err(issue(
                "refine.ratio",
                format!("= {}: allowed values are 2, 3 and 4", r.ratio),
            ));
        }
        if !(0.0..=0.5).contains(&r.pressure_difference) {
            return Err(issue(
                "refine.pressure_difference",
                format!(
                    "= {}: from 0 (the symmetric pressure term) to 0.5 (half of the difference form beside the interface)",
                    r.pressure_difference
                ),
            ));
        }
        if !(1..=r.ratio).contains(&r.time_step_ratio) {
            return Err(issue(
                "refine.time_step_ratio",
                format!(
                    "= {}: from 1 (one time step for both levels) up to refine.ratio = {} (the coarse level's dt is at most ratio times the fine one's)",
                    r.time_step_ratio, r.ratio
                ),
            ));
        }
        let d = &self.domain;
        let b = self.refine_box_given().expect("refine present");
        let dom = [d.x, d.y.unwrap_or([0.0, 0.0]), d.z];
        for (k, name) in [(0, "x"), (1, "y"), (2, "z")] {
            if k == 1 && self.dimension != 3 {
                continue;
            }
            if b[k][1] <= dom[k][0] || b[k][0] >= dom[k][1] {
                return Err(issue(
                    format!("refine.{name}"),
                    format!("= {:?}: outside the domain's {name} = {:?}", b[k], dom[k]),
                ));
            }
        }
        if self.refine_interfaces().iter().flatten().all(|s| !s) {
            return Err(issue(
                "refine",
                "the box covers the whole domain: no interface, so no coarse level",
            ));
        }
        if self.dimension == 3 && d.y.is_none() {
            return Err(issue("refine", "a 3D case with [refine] needs domain.y"));
        }
        Ok(())
    }

    /// The refine box [x, y, z] (y [0, 0] in 2D; an absent y or z the domain's), as given.
    pub fn refine_box_given(&self) -> Option<[[f64; 2]; 3]> {
        let r = self.refine.as_ref()?;
        let d = &self.domain;
        let y = if self.dimension == 3 {
            r.y.or(d.y).unwrap_or([0.0, 0.0])
        } else {
            [0.0, 0.0]
        };
        Some([r.x, y, r.z.unwrap_or(d.z)])
    }

    /// The refine box as the levels use it: each side strictly inside the domain moved to the
    /// nearest face of the lattice's cells (the domain's lower corner plus a whole number of
    /// dp). A fine lattice of dp / ratio from the same corner has those faces too, so the two
    /// levels' cells tile the water with no gap and no overlap; a side between faces would leave
    /// up to a coarse dp of water in neither level or in both. The fine level's case
    /// (gencase's refine::fine_case) holds the box already moved, which its finer faces keep.
    pub fn refine_box(&self) -> Option<[[f64; 2]; 3]> {
        let mut b = self.refine_box_given()?;
        let d = &self.domain;
        let dom = [d.x, d.y.unwrap_or([0.0, 0.0]), d.z];
        let dp = self.resolution.dp;
        for k in 0..3 {
            for side in 0..2 {
                let v = b[k][side];
                if v > dom[k][0] && v < dom[k][1] {
                    b[k][side] = dom[k][0] + ((v - dom[k][0]) / dp).round() * dp;
                }
            }
        }
        Some(b)
    }

    /// Which sides of the refine box are interfaces between the levels: [axis][low, high], true
    /// where the side lies strictly inside the domain (y never in 2D).
    pub fn refine_interfaces(&self) -> [[bool; 2]; 3] {
        let Some(b) = self.refine_box() else {
            return [[false; 2]; 3];
        };
        let d = &self.domain;
        let dom = [d.x, d.y.unwrap_or([0.0, 0.0]), d.z];
        std::array::from_fn(|k| {
            if k == 1 && self.dimension != 3 {
                return [false; 2];
            }
            [b[k][0] > dom[k][0], b[k][1] < dom[k][1]]
        })
    }

    fn check_sponges(&self) -> Check {
        for (i, s) in self.sponge.iter().enumerate() {
            let f = format!("sponge[{i}]");
            let range = self.axis_range(s.axis, &format!("{f}.axis"))?;
            let (lo, hi) = (s.from.min(s.to), s.from.max(s.to));
            if s.from == s.to || lo < range[0] - 1e-12 || hi > range[1] + 1e-12 {
                return Err(issue(
                    format!("{f}.to"),
                    format!(
                        "layer [{}, {}] must have from != to inside {range:?}",
                        s.from, s.to
                    ),
                ));
            }
            finite_positive(&format!("{f}.rate"), s.rate)?;
            if !(s.power.is_finite() && (0.5..=4.0).contains(&s.power)) {
                return Err(issue(
                    format!("{f}.power"),
                    format!(
                        "= {}: the ramp's exponent must be within [0.5, 4] (1 linear, 2 quadratic)",
                        s.power
                    ),
                ));
            }
        }
        Ok(())
    }

    fn check_gauges(&self) -> Check {
        for (i, g) in self.gauge.iter().enumerate() {
            let f = format!("gauge[{i}]");
            if self.gauge[..i].iter().any(|o| o.name == g.name) {
                return Err(issue(
                    format!("{f}.name"),
                    format!("{:?} is used twice", g.name),
                ));
            }
            if !(g.x >= self.domain.x[0] && g.x <= self.domain.x[1]) {
                return Err(issue(
                    format!("{f}.x"),
                    format!("= {}: outside the domain x = {:?}", g.x, self.domain.x),
                ));
            }
            if let Some(y) = self.domain.y
                && !(g.y >= y[0] && g.y <= y[1])
            {
                return Err(issue(
                    format!("{f}.y"),
                    format!("= {}: outside the domain y = {y:?}", g.y),
                ));
            }
            match (g.kind, g.z) {
                (GaugeKind::Pressure | GaugeKind::Velocity, None) => {
                    return Err(issue(f, "a pressure or velocity gauge needs z"));
                }
                (GaugeKind::Pressure | GaugeKind::Velocity, Some(z))
                    if !(z >= self.domain.z[0] && z <= self.domain.z[1]) =>
                {
                    return Err(issue(
                        format!("{f}.z"),
                        format!("= {z}: outside the domain z = {:?}", self.domain.z),
                    ));
                }
                (GaugeKind::Elevation, Some(_)) => {
                    return Err(issue(
                        format!("{f}.z"),
                        "an elevation gauge spans the water column: remove z",
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn check_body_fields(&self) -> Check {
        for (i, b) in self.body.iter().enumerate() {
            let f = format!("body[{i}]");
            if self.body[..i].iter().any(|o| o.name == b.name) {
                return Err(issue(
                    format!("{f}.name"),
                    format!("{:?} is used twice", b.name),
                ));
            }
            finite_positive(&format!("{f}.mass"), b.mass)?;
            finite_positive(&format!("{f}.stl_scale"), b.stl_scale)?;
            in_range(&format!("{f}.weld"), b.weld, 0.0, 0.1)?;
            for (k, v) in b.inertia.iter().enumerate() {
                if !(v.is_finite() && *v > 0.0) {
                    return Err(issue(
                        format!("{f}.inertia"),
                        format!("component {k} = {v}: must be > 0"),
                    ));
                }
            }
            for (k, v) in b
                .cog
                .iter()
                .chain(&b.position)
                .chain(&b.rotation)
                .chain(&b.velocity)
                .chain(&b.angular_velocity)
                .enumerate()
            {
                if !v.is_finite() {
                    return Err(issue(
                        format!("{f}.position"),
                        format!("value {k} = {v} is not finite"),
                    ));
                }
            }
            if b.rotation
                .iter()
                .any(|a| a.abs() > std::f64::consts::FRAC_PI_2)
            {
                return Err(issue(
                    format!("{f}.rotation"),
                    format!("= {:?}: angles are in radians, at most pi/2", b.rotation),
                ));
            }
            for (k, dof) in b.dof.iter().enumerate() {
                if b.dof[..k].contains(dof) {
                    return Err(issue(format!("{f}.dof"), format!("{dof:?} listed twice")));
                }
                if self.dimension == 2 && matches!(dof, Dof::Sway | Dof::Roll | Dof::Yaw) {
                    return Err(issue(
                        format!("{f}.dof"),
                        format!("{dof:?} is out of the x-z plane of a 2D case"),
                    ));
                }
                if self.symmetry_y0 && matches!(dof, Dof::Sway | Dof::Roll | Dof::Yaw) {
                    return Err(issue(
                        format!("{f}.dof"),
                        format!("{dof:?} breaks the y = 0 symmetry"),
                    ));
                }
            }
            if b.loads == BodyLoads::Surface && self.body_boundary(i) != BoundaryMethod::Mdbc {
                return Err(issue(
                    format!("{f}.loads"),
                    "\"surface\" integrates the mDBC ghost nodes' pressure: the body needs boundary = \"mdbc\" (or mDBC walls)",
                ));
            }
            if self.body[..i].iter().any(|o| o.loads != b.loads) {
                return Err(issue(
                    format!("{f}.loads"),
                    format!(
                        "{:?} against body[0]'s {:?}: every body of a case takes its loads the same way (the pair loop's body blocks are of one kind)",
                        b.loads, self.body[0].loads
                    ),
                ));
            }
            if self.dimension == 2 && b.position[1] != 0.0 {
                return Err(issue(
                    format!("{f}.position"),
                    "a 2D case cuts the body at y = 0: position[1] must be 0",
                ));
            }
            if b.motion.is_some() && !b.dof.is_empty() {
                return Err(issue(
                    format!("{f}.motion"),
                    format!(
                        "a prescribed motion moves every degree of freedom: leave dof empty (it lists {:?})",
                        b.dof
                    ),
                ));
            }
            if !b.force.iter().all(|v| v.is_finite()) {
                return Err(issue(format!("{f}.force"), "a component is not finite"));
            }
            if !(b.release.is_finite() && b.release >= 0.0 && b.release < self.time.end) {
                return Err(issue(
                    format!("{f}.release"),
                    format!(
                        "= {}: must be >= 0 and before time.end = {}",
                        b.release, self.time.end
                    ),
                ));
            }
            if b.release > 0.0 {
                if b.motion.is_some() {
                    return Err(issue(
                        format!("{f}.release"),
                        "a body with a prescribed motion follows it from t = 0: leave release out",
                    ));
                }
                if b.dof.is_empty() {
                    return Err(issue(
                        format!("{f}.release"),
                        "the body has no free degree of freedom to release (dof is empty)",
                    ));
                }
                if b.velocity
                    .iter()
                    .chain(&b.angular_velocity)
                    .any(|v| *v != 0.0)
                {
                    return Err(issue(
                        format!("{f}.release"),
                        "a body held until its release starts from rest: leave velocity and angular_velocity 0",
                    ));
                }
            }
            if b.slip == Slip::FreeSlip && self.body_boundary(i) == BoundaryMethod::Dbc {
                return Err(issue(
                    format!("{f}.slip"),
                    "free_slip needs the mDBC boundary (boundary = \"mdbc\", or walls.method = \"mdbc\")",
                ));
            }
            // An initial motion along a held degree of freedom asks for what cannot happen.
            for (key, v, dofs) in [
                ("velocity", b.velocity, [Dof::Surge, Dof::Sway, Dof::Heave]),
                (
                    "angular_velocity",
                    b.angular_velocity,
                    [Dof::Roll, Dof::Pitch, Dof::Yaw],
                ),
            ] {
                if let Some(k) = (0..3).find(|&k| v[k] != 0.0 && !b.dof.contains(&dofs[k])) {
                    return Err(issue(
                        format!("{f}.{key}"),
                        format!(
                            "component {} = {} but {:?} is held (dof = {:?}): free it or leave the component 0",
                            ["x", "y", "z"][k],
                            v[k],
                            dofs[k],
                            b.dof
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Body i's boundary method: its own, else the walls', else DBC.
    pub fn body_boundary(&self, i: usize) -> BoundaryMethod {
        self.body[i]
            .boundary
            .or(self.walls.as_ref().map(|w| w.method))
            .unwrap_or(BoundaryMethod::Dbc)
    }

    /// Whether the case's bodies take their pressure load from their surface (`loads =
    /// "surface"`; every body of a case takes it the same way, `validate` checks).
    pub fn surface_loads(&self) -> bool {
        self.body
            .first()
            .is_some_and(|b| b.loads == BodyLoads::Surface)
    }

    /// Whether any wall or body uses mDBC.
    pub fn uses_mdbc(&self) -> bool {
        self.walls
            .as_ref()
            .is_some_and(|w| w.method == BoundaryMethod::Mdbc)
            || (0..self.body.len()).any(|i| self.body_boundary(i) == BoundaryMethod::Mdbc)
    }

    /// Path of a body's prescribed-motion CSV, resolved against the case folder.
    pub fn body_motion(&self, i: usize) -> Option<PathBuf> {
        self.body[i].motion.as_ref().map(|p| {
            if p.is_absolute() {
                p.clone()
            } else {
                self.dir().join(p)
            }
        })
    }

    /// Path of a body's STL, resolved against the case folder.
    /// Body `i`'s mesh as the case means it: read, welded (its `weld`, or `weld` when given,
    /// in metres) and scaled to metres by its `stl_scale`; with how many vertices were welded.
    pub fn body_mesh(
        &self,
        i: usize,
        weld: Option<f64>,
    ) -> Result<(crate::mesh::Mesh, usize), crate::mesh::MeshError> {
        let b = &self.body[i];
        let tol = weld.unwrap_or(b.weld) / b.stl_scale;
        let (mut mesh, merged) = crate::mesh::Mesh::read_welded(&self.body_stl(i), tol)?;
        if b.stl_scale != 1.0 {
            for v in &mut mesh.vertices {
                *v = v.map(|c| c * b.stl_scale);
            }
        }
        Ok((mesh, merged))
    }

    /// The case as TOML (every field, defaults included), to be read back by `from_str_at`.
    pub fn to_toml(&self) -> Result<String, toml::ser::Error> {
        toml::to_string(self)
    }

    pub fn body_stl(&self, i: usize) -> PathBuf {
        let p = &self.body[i].stl;
        if p.is_absolute() {
            p.clone()
        } else {
            self.dir().join(p)
        }
    }

    /// Checks the files the bodies name: the STL exists and reads, and the placed body lies inside
    /// the domain. Stages that use bodies (gencase, sph) call this; others need not.
    pub fn check_bodies(&self) -> Result<(), CaseError> {
        for (i, b) in self.body.iter().enumerate() {
            let path = self.body_stl(i);
            let field = format!("body[{i}].stl");
            if !path.is_file() {
                return Err(self.error(issue(
                    field,
                    format!("STL file not found: {}", path.display()),
                )));
            }
            let (mesh, _) = self
                .body_mesh(i, None)
                .map_err(|e| self.error(issue(field.clone(), e.to_string())))?;
            let (lo, hi) = mesh.placed_bounds(b.cog, b.position, b.rotation);
            let d = &self.domain;
            let y = d.y.unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
            // In 2D the body is cut at y = 0, so only x and z must fit.
            let ranges = [d.x, y, d.z];
            for k in 0..3 {
                if lo[k] < ranges[k][0] || hi[k] > ranges[k][1] {
                    let axis = ["x", "y", "z"][k];
                    let sym = if k == 1 && self.symmetry_y0 {
                        " (with symmetry_y0 the body is cut at y = 0 first)"
                    } else {
                        ""
                    };
                    if k == 1 && self.symmetry_y0 && hi[1] <= y[1] {
                        continue;
                    }
                    return Err(self.error(issue(
                        format!("body[{i}].position"),
                        format!(
                            "hull outside the domain: it spans {axis} = [{:.4}, {:.4}] but the domain is [{}, {}]{sym}{}",
                            lo[k], hi[k], ranges[k][0], ranges[k][1],
                            if hi[k] - lo[k] > ranges[k][1] - ranges[k][0] {
                                format!(" (it is larger than the domain: is the STL in metres? stl_scale = {})", b.stl_scale)
                            } else {
                                String::new()
                            }
                        ),
                    )));
                }
            }
            // A relaxation zone's forcing would act on the hull's own flow (and hold the hull's
            // water to a field the hull disturbs): the zones keep clear of the body at rest.
            let open = self.open_water();
            for (k, z) in self.relaxation.iter().enumerate() {
                let (axis, xr) = (z.axis.index(), z.x_extent(open));
                let across = z.from < hi[axis] && lo[axis] < z.to;
                let along = xr[0] < hi[0] && lo[0] < xr[1];
                if across && along {
                    return Err(self.error(issue(
                        format!("relaxation[{k}]"),
                        format!(
                            "the zone {} = [{}, {}] reaches the body {:?} at rest ({} = [{:.4}, {:.4}]): its forcing would act on the hull's own flow; move the zone clear of it",
                            z.axis.name(),
                            z.from,
                            z.to,
                            b.name,
                            z.axis.name(),
                            lo[axis],
                            hi[axis]
                        ),
                    )));
                }
            }
        }
        Ok(())
    }
}
