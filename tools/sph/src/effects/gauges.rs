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
        let mut header = vec!["time_s".to_string()];
        for g in &case.gauge {
            match g.kind {
                GaugeKind::Elevation => header.push(format!("{}_eta_m", g.name)),
                GaugeKind::Pressure => header.push(format!("{}_p_pa", g.name)),
                GaugeKind::Front => header.push(format!("{}_front_m", g.name)),
                GaugeKind::Velocity => {
                    header.push(format!("{}_u_m_s", g.name));
                    header.push(format!("{}_w_m_s", g.name));
                }
            }
        }
        Gauges {
            gauges: case.gauge.clone(),
            dp,
            z_range: case.domain.z,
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
        near.sort_by(|a, b| a.0.total_cmp(&b.0));
        let sum = |z: f64| -> f64 {
            let from = near.partition_point(|p| p.0 < z - support);
            near[from..]
                .iter()
                .take_while(|p| p.0 <= z + support)
                .map(|&(zb, d2, vol)| vol * k.w((d2 + (z - zb).powi(2)).sqrt()))
                .sum()
        };
        let dz = 0.25 * self.dp;
        let mut z = self.z_range[0] + support;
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
