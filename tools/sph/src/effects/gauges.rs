//! Gauges, sampled every `output.gauge_interval` of simulated time:
//! - elevation: the top of the highest fluid particle within dp/2 of the gauge's (x, y)
//!   horizontally, i.e. its z + dp/2 (the particle's cell reaches that high); empty if none;
//! - pressure: Shepard interpolation sum p_b W_ab V_b / sum W_ab V_b over fluid particles
//!   within 2h of the probe point; empty if none is there;
//! - front: the largest x of any fluid particle plus dp/2, minus the gauge's x.

use super::{Effect, EffectState, Table};
use crate::solver::Solver;
use anyhow::Result;
use flume_schema::Case;
use flume_schema::case::{Gauge, GaugeKind};

pub struct Gauges {
    gauges: Vec<Gauge>,
    dp: f64,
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
            header.push(match g.kind {
                GaugeKind::Elevation => format!("{}_eta_m", g.name),
                GaugeKind::Pressure => format!("{}_p_pa", g.name),
                GaugeKind::Front => format!("{}_front_m", g.name),
            });
        }
        Gauges {
            gauges: case.gauge.clone(),
            dp,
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
            let v = match g.kind {
                GaugeKind::Elevation => (0..n)
                    .filter(|&i| {
                        st.is_fluid(i)
                            && (st.x[i] - g.x).abs() <= half
                            && (!s.dim3 || (st.y[i] - g.y).abs() <= half)
                    })
                    .map(|i| st.z[i] + half)
                    .fold(f64::NAN, f64::max),
                GaugeKind::Front => (0..n)
                    .filter(|&i| st.is_fluid(i))
                    .map(|i| st.x[i] + half - g.x)
                    .fold(f64::NAN, f64::max),
                GaugeKind::Pressure => {
                    let z = g.z.expect("validated");
                    let (mut num, mut den) = (0.0, 0.0);
                    for i in (0..n).filter(|&i| st.is_fluid(i)) {
                        let dy = if s.dim3 { st.y[i] - g.y } else { 0.0 };
                        let r = ((st.x[i] - g.x).powi(2) + dy * dy + (st.z[i] - z).powi(2)).sqrt();
                        let w = s.kernel.w(r);
                        if w > 0.0 {
                            let vol = st.mass[i] as f64 / st.rho[i] as f64;
                            num += s.pressure(st.rho[i]) as f64 * w * vol;
                            den += w * vol;
                        }
                    }
                    if den > 0.0 { num / den } else { f64::NAN }
                }
            };
            row.push(v);
        }
        row
    }
}

impl Effect for Gauges {
    fn name(&self) -> String {
        format!("gauges({})", self.gauges.len())
    }

    fn table(&self) -> Option<Table<'_>> {
        Some(Table {
            file: "gauges.csv",
            header: &self.header,
            rows: &self.rows,
        })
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

    fn after_step(&mut self, s: &mut Solver) -> Result<()> {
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
        Ok(())
    }
}
