//! Gauges, sampled every `output.gauge_interval` of simulated time:
//! - elevation: the free surface along the vertical through the gauge's (x, y), found as
//!   DualSPHysics' MeasureTool does: the kernel sum of the fluid phase, S(z) = sum_b V_b W(r - r_b)
//!   (1 inside the water, 0 in the air, 1/2 on a flat surface), sampled every dp/4 upwards from
//!   one support above the bottom (where no wall truncates it), and the first crossing of
//!   S = 1/2 interpolated linearly between samples. A droplet above the surface does not move
//!   it; empty if S < 1/2 already at the start (a dry gauge);
//! - pressure: Shepard interpolation sum p_b W_ab V_b / sum W_ab V_b over fluid particles
//!   within 2h of the probe point; empty if none is there;
//! - velocity: the fluid's (u, w) at the probe point by the same interpolation (two columns);
//! - front: the largest x of any fluid particle plus dp/2, minus the gauge's x.
//!
//! Elevation and pressure sum over the periodic or mirror images of the particles too
//! (y_images.rs), so a gauge on the seam or on the symmetry plane reads as in the whole scene.

use super::{Effect, EffectState, Table};
use crate::hooks::Changes;
use crate::solver::Solver;
use flume_schema::Case;
use flume_schema::case::{Gauge, GaugeKind};
use gencase::refine::Interface;

/// The level of the kernel sum that marks the free surface.
pub const SURFACE_LEVEL: f64 = 0.5;

pub struct Gauges {
    gauges: Vec<Gauge>,
    dp: f64,
    /// Bottom and top of the domain [m].
    z_range: [f64; 2],
    interval: f64,
    next: f64,
    /// Header and rows of gauges.csv (time first); NaN is written as an empty cell.
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Gauges {
    pub fn new(case: &Case, dp: f64) -> Gauges {
        Gauges::of(case.gauge.clone(), case, dp, case.domain.z[0])
    }

    /// Some of the case's gauges, their elevations searched upwards from `bottom` [m] (a level
    /// whose water starts above the domain's bottom, levels.rs).
    pub fn of(gauges: Vec<Gauge>, case: &Case, dp: f64, bottom: f64) -> Gauges {
        let header = header(&gauges);
        Gauges {
            gauges,
            dp,
            z_range: [bottom, case.domain.z[1]],
            interval: case.output.gauge_interval,
            next: 0.0,
            header,
            rows: Vec::new(),
        }
    }

    pub fn sample(&self, s: &Solver) -> Vec<f64> {
        let st = &s.state;
        let n = st.len();
        let half = 0.5 * self.dp;
        let mut row = vec![s.time];
        for g in &self.gauges {
            match g.kind {
                GaugeKind::Elevation => row.push(self.elevation(s, g.x, g.y)),
                GaugeKind::Front => row.push(
                    (0..n)
                        .filter(|&i| st.is_fluid(i))
                        .map(|i| st.x[i] + half - g.x)
                        .fold(f64::NAN, f64::max),
                ),
                GaugeKind::Pressure => {
                    let [p] = shepard(s, g, |i| [s.pressure(st.rho[i]) as f64]);
                    row.push(p);
                }
                GaugeKind::Velocity => {
                    // A mirror image's vy is turned, its vx and vz are not: no sign to mind.
                    row.extend(shepard(s, g, |i| [st.vx[i] as f64, st.vz[i] as f64]));
                }
            }
        }
        row
    }

    /// The free surface above (x, y): the first upward crossing of S(z) = 1/2 (module header).
    pub fn elevation(&self, s: &Solver, x: f64, y: f64) -> f64 {
        let st = &s.state;
        let k = &s.kernel;
        let support = k.support();
        // The fluid-phase particles (and their periodic or mirror images) whose support reaches
        // the vertical, by height.
        let mut near: Vec<(f64, f64, f64)> = (0..st.len())
            .filter(|&i| st.role[i].fluid_phase())
            .flat_map(|i| {
                let (ys, m) = s.y_boundary.copies(st.y[i]);
                (0..m).filter_map(move |c| {
                    let dy = if s.dim3 { ys[c] - y } else { 0.0 };
                    let d2 = (st.x[i] - x).powi(2) + dy * dy;
                    (d2 < support * support).then(|| (st.z[i], d2, st.mass[i] as f64 / st.rho[i]))
                })
            })
            .collect();
        surface_crossing(&mut near, k, self.z_range[0], self.dp)
    }
}

/// The free surface along a vertical (the module header): `near` holds (z, d2, V) of the
/// fluid-phase particles whose support reaches it, d2 their squared horizontal distance from
/// it and V = m / rho; the kernel sum is searched upwards every dp / 4 from one support above
/// `bottom`. NaN for a dry vertical. Shared with `rao envelope`, which reads the surface along
/// a whole flume from the run's snapshots.
pub fn surface_crossing(
    near: &mut [(f64, f64, f64)],
    k: &crate::kernel::Wendland,
    bottom: f64,
    dp: f64,
) -> f64 {
    let support = k.support();
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    let near = &*near;
    let sum = |z: f64| -> f64 {
        let from = near.partition_point(|p| p.0 < z - support);
        near[from..]
            .iter()
            .take_while(|p| p.0 <= z + support)
            .map(|&(zb, d2, vol)| vol * k.w((d2 + (z - zb).powi(2)).sqrt()))
            .sum()
    };
    let dz = 0.25 * dp;
    let mut z = bottom + support;
    let mut below = sum(z);
    if below < SURFACE_LEVEL {
        return f64::NAN;
    }
    let top = near.last().map_or(z, |p| p.0) + support;
    while z < top {
        let above = sum(z + dz);
        if above < SURFACE_LEVEL {
            return z + dz * (below - SURFACE_LEVEL) / (below - above);
        }
        below = above;
        z += dz;
    }
    top
}

/// The header of gauges.csv for these gauges: time, then each one's columns.
fn header(gauges: &[Gauge]) -> Vec<String> {
    std::iter::once("time_s".to_string())
        .chain(gauges.iter().flat_map(columns))
        .collect()
}

/// A gauge's columns in gauges.csv.
fn columns(g: &Gauge) -> Vec<String> {
    match g.kind {
        GaugeKind::Elevation => vec![format!("{}_eta_m", g.name)],
        GaugeKind::Pressure => vec![format!("{}_p_pa", g.name)],
        GaugeKind::Front => vec![format!("{}_front_m", g.name)],
        GaugeKind::Velocity => vec![format!("{}_u_m_s", g.name), format!("{}_w_m_s", g.name)],
    }
}

/// Which level of a two-level run (`[refine]`, levels.rs) a gauge reads.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Owner {
    Coarse,
    Fine,
    /// A front: the farther of the two levels' fronts.
    Both,
}

/// The gauges of a two-level run: each gauge read on the level that holds its water, the
/// table in the case's order. A point gauge (pressure, velocity) reads the level whose fluid
/// region holds its point; an elevation gauge whose vertical crosses the refine box reads the
/// fine level (the box must then reach the domain's top, so the free surface is inside it; the
/// fine level's water starts at the box's bottom, less its buffer), any other the coarse one; a
/// front is the farther of the two.
pub struct LevelGauges {
    coarse: Gauges,
    fine: Gauges,
    /// The case's gauges and the level each reads.
    gauges: Vec<Gauge>,
    owner: Vec<Owner>,
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl LevelGauges {
    /// `dp` the levels' [coarse, fine], `w_f` the fine level's buffer depth.
    pub fn new(
        case: &Case,
        dp: [f64; 2],
        iface: &Interface,
        w_f: f64,
    ) -> anyhow::Result<LevelGauges> {
        let dim3 = case.dimension == 3;
        let (bounds, open) = (iface.bounds, iface.open);
        let inside = |k: usize, v: f64| v >= bounds[k][0] && v <= bounds[k][1];
        let mut owner = Vec::new();
        for g in &case.gauge {
            let column = inside(0, g.x) && (!dim3 || inside(1, g.y));
            let o = match g.kind {
                GaugeKind::Front => Owner::Both,
                GaugeKind::Elevation if column => {
                    if open[2][1] {
                        anyhow::bail!(
                            "{}: gauge {:?} at x = {}, y = {} looks for the free surface through the refine box, whose top z = {} lies below the domain's ({}): the surface may leave the box; raise refine.z to the domain's top or move the gauge",
                            case.path.display(),
                            g.name,
                            g.x,
                            g.y,
                            bounds[2][1],
                            case.domain.z[1]
                        );
                    }
                    Owner::Fine
                }
                GaugeKind::Elevation => Owner::Coarse,
                GaugeKind::Pressure | GaugeKind::Velocity => {
                    let y = if dim3 { g.y } else { 0.0 };
                    if iface.s([g.x, y, g.z.expect("validated")]) < 0.0 {
                        Owner::Fine
                    } else {
                        Owner::Coarse
                    }
                }
            };
            owner.push(o);
        }
        let pick = |want: Owner| -> Vec<Gauge> {
            case.gauge
                .iter()
                .zip(&owner)
                .filter(|&(_, &o)| o == want || o == Owner::Both)
                .map(|(g, _)| g.clone())
                .collect()
        };
        let bottom = if open[2][0] {
            bounds[2][0] - w_f
        } else {
            case.domain.z[0]
        };
        Ok(LevelGauges {
            coarse: Gauges::of(pick(Owner::Coarse), case, dp[0], case.domain.z[0]),
            fine: Gauges::of(pick(Owner::Fine), case, dp[1], bottom),
            gauges: case.gauge.clone(),
            owner,
            header: header(&case.gauge),
            rows: Vec::new(),
        })
    }

    /// After a step of both levels: a row on the gauges' interval.
    pub fn after_step(&mut self, coarse: &Solver, fine: &Solver) {
        let t = fine.time;
        if t + 1e-12 < self.coarse.next {
            return;
        }
        let (c, f) = (self.coarse.sample(coarse), self.fine.sample(fine));
        let (mut ic, mut jf) = (1, 1);
        let mut row = vec![t];
        for (g, &o) in self.gauges.iter().zip(&self.owner) {
            let n = columns(g).len();
            match o {
                Owner::Coarse => {
                    row.extend(&c[ic..ic + n]);
                    ic += n;
                }
                Owner::Fine => {
                    row.extend(&f[jf..jf + n]);
                    jf += n;
                }
                Owner::Both => {
                    row.extend((0..n).map(|m| c[ic + m].max(f[jf + m])));
                    ic += n;
                    jf += n;
                }
            }
        }
        self.rows.push(row);
        let next = if self.coarse.interval > 0.0 {
            crate::output::next_multiple(t, self.coarse.interval)
        } else {
            t
        };
        self.coarse.next = next;
    }

    pub fn table(&self) -> Table<'_> {
        Table {
            file: "gauges.csv".into(),
            header: &self.header,
            rows: &self.rows,
        }
    }

    pub fn save(&self) -> EffectState {
        EffectState {
            rows: self.rows.clone(),
            scalars: vec![self.coarse.next],
        }
    }

    pub fn restore(&mut self, state: EffectState) {
        self.rows = state.rows;
        self.coarse.next = state.scalars.first().copied().unwrap_or(0.0);
    }
}

/// The Shepard interpolation sum q_b W_ab V_b / sum W_ab V_b of the fluid's quantities q at a
/// probe (x, y, z), over the particles and their images; NaN where no fluid is within 2h.
fn shepard<const N: usize>(s: &Solver, g: &Gauge, q: impl Fn(usize) -> [f64; N]) -> [f64; N] {
    let st = &s.state;
    let z = g.z.expect("validated");
    let (mut num, mut den) = ([0.0; N], 0.0);
    for i in (0..st.len()).filter(|&i| st.is_fluid(i)) {
        let (ys, m) = s.y_boundary.copies(st.y[i]);
        for &yc in &ys[..m] {
            let dy = if s.dim3 { yc - g.y } else { 0.0 };
            let d2 = (st.x[i] - g.x).powi(2) + dy * dy + (st.z[i] - z).powi(2);
            let w = s.kernel.w(d2.sqrt());
            if w > 0.0 {
                let wv = w * st.mass[i] as f64 / st.rho[i];
                for (n, v) in num.iter_mut().zip(q(i)) {
                    *n += v * wv;
                }
                den += wv;
            }
        }
    }
    if den > 0.0 {
        num.map(|n| n / den)
    } else {
        [f64::NAN; N]
    }
}

impl Effect for Gauges {
    fn name(&self) -> String {
        format!("gauges({})", self.gauges.len())
    }

    fn tables(&self) -> Vec<Table<'_>> {
        vec![Table {
            file: "gauges.csv".into(),
            header: &self.header,
            rows: &self.rows,
        }]
    }

    fn save(&self) -> EffectState {
        EffectState {
            rows: self.rows.clone(),
            scalars: vec![self.next],
        }
    }

    fn restore(&mut self, state: EffectState) {
        self.rows = state.rows;
        self.next = state.scalars.first().copied().unwrap_or(0.0);
    }

    fn after_step(&mut self, s: &Solver, _changes: &mut Changes) {
        if s.time + 1e-12 >= self.next {
            let row = self.sample(s);
            self.rows.push(row);
            // The next sample time on the interval's grid after now (0: every step).
            self.next = if self.interval > 0.0 {
                crate::output::next_multiple(s.time, self.interval)
            } else {
                s.time
            };
        }
    }
}
