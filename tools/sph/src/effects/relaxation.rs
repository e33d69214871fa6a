//! Relaxation zones (the case's `[[relaxation]]`; Altomare et al. 2018, the paper's ref. 66):
//! before each step the fluid's velocity in each zone [from, to] is blended towards the zone's
//! target, v <- v + c (v_T - v) with c = C(x) min(1, rate dt). The target (effects/field.rs):
//!
//! - `current`: v_T = (U0, 0, 0), the paper's outlet zone: the wave's orbital motion and the
//!   hull's wake are turned back into the current before the outlet, which imposes U0 and would
//!   reflect what reaches it;
//! - `wave`: v_T = (u, 0, w) of the undisturbed wave on the current, the field the inlet imposes,
//!   so a zone can hold the incident wave anywhere around a small region (or make it from a bare
//!   current: the zone's test).
//!
//! Blended in velocity only: the positions follow by the integration, the surface and the
//! pressure with them.
//!
//! C is half of a bell with its peak at the zone's `peak` end (`to` by default: the paper puts it
//! on the outlet, the other half falling outside the domain): with s the distance from the peak
//! in zone lengths, s = (x - to) / (to - from) or (from - x) / (to - from), in [-1, 0],
//!
//! ```text
//! b(s) = tanh(beta (s + psi)) - tanh(beta (s - psi)),   C(s) = (b(s) - b(1)) / (b(0) - b(1))
//! ```
//!
//! a smoothed top hat of half-width psi (a fraction of the zone) and edge steepness beta, 1 at
//! the peak and 0 at the other end; 0 outside the zone. The paper's psi 0.05-0.15 and beta 5-8
//! make it narrow: at psi 0.1, beta 6 it is 0.5 at s = -0.17 and 1.4 % at s = -0.5. The rate
//! (default 1000 1/s, DualSPHysics's `coefdt`) relaxes a particle at the peak within a
//! millisecond: at dt 1e-4 s a tenth of the way a step.

use super::Effect;
use super::field::Field;
use crate::hooks::StepView;
use crate::roles::Role;
use anyhow::Result;
use flume_schema::Case;
use flume_schema::case::{RelaxTarget, Relaxation, ZoneEnd};
use std::path::Path;

/// One zone: its weight's constants and its target field.
pub struct Zone {
    zone: Relaxation,
    field: Field,
    /// b(1) and b(0) - b(1).
    sub: f64,
    div: f64,
}

/// The bell b(s) of the module header.
fn bell(z: &Relaxation, s: f64) -> f64 {
    (z.beta * (s + z.psi)).tanh() - (z.beta * (s - z.psi)).tanh()
}

impl Zone {
    fn of(zone: Relaxation, field: Field) -> Zone {
        let sub = bell(&zone, 1.0);
        Zone {
            field,
            sub,
            div: bell(&zone, 0.0) - sub,
            zone,
        }
    }

    /// The weight C at x: 0 outside the zone, 1 at its peak end.
    pub fn weight(&self, x: f64) -> f64 {
        let z = &self.zone;
        if x < z.from || x > z.to {
            return 0.0;
        }
        let s = match z.peak {
            ZoneEnd::To => (x - z.to) / (z.to - z.from),
            ZoneEnd::From => (z.from - x) / (z.to - z.from),
        };
        ((bell(z, s) - self.sub) / self.div).clamp(0.0, 1.0)
    }
}

/// The case's zones.
pub struct RelaxationZones {
    zones: Vec<Zone>,
}

impl RelaxationZones {
    /// The case's zones, each with its field (`dir`: the run folder, for a wave's grid).
    pub fn new(case: &Case, dir: &Path) -> Result<RelaxationZones> {
        let zones = case
            .relaxation
            .iter()
            .map(|z| {
                let field = match z.target {
                    RelaxTarget::Current => Field::Current(case.current_u0()),
                    RelaxTarget::Wave => Field::for_zone(case, dir, z.from, z.to)?,
                };
                Ok(Zone::of(z.clone(), field))
            })
            .collect::<Result<_>>()?;
        Ok(RelaxationZones { zones })
    }
}

impl Effect for RelaxationZones {
    fn name(&self) -> String {
        let targets: Vec<&str> = self.zones.iter().map(|z| z.field.describe()).collect();
        format!("relaxation({})", targets.join(";"))
    }

    fn before_predictor(&mut self, v: &mut StepView<'_>) {
        let t = v.time;
        for z in &self.zones {
            let k = (z.zone.rate * v.dt).min(1.0);
            for i in 0..v.len() {
                if v.role[i] != Role::Fluid || v.x[i] < z.zone.from || v.x[i] > z.zone.to {
                    continue;
                }
                let c = (z.weight(v.x[i]) * k) as f32;
                let (u, w) = z.field.velocity(v.x[i], v.z[i], t);
                v.vx[i] += c * (u as f32 - v.vx[i]);
                v.vy[i] -= c * v.vy[i];
                v.vz[i] += c * (w as f32 - v.vz[i]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zone_at(psi: f64, beta: f64, peak: ZoneEnd) -> Zone {
        let zone = Relaxation {
            from: 1.0,
            to: 3.0,
            target: RelaxTarget::Current,
            peak,
            psi,
            beta,
            rate: 1000.0,
        };
        Zone::of(zone, Field::Current(1.0))
    }

    fn zone(psi: f64, beta: f64) -> Zone {
        zone_at(psi, beta, ZoneEnd::To)
    }

    #[test]
    fn the_weight_rises_from_nothing_at_from_to_one_at_to() {
        let z = zone(0.1, 6.0);
        assert_eq!(z.weight(0.5), 0.0);
        assert!(z.weight(1.0).abs() < 1e-12);
        assert!((z.weight(3.0) - 1.0).abs() < 1e-12);
        assert_eq!(z.weight(3.5), 0.0);
        // Monotonic between, and narrow at the paper's parameters: 1.4 % half-way.
        let w: Vec<f64> = (0..=200).map(|k| z.weight(1.0 + 0.01 * k as f64)).collect();
        assert!(w.windows(2).all(|p| p[1] >= p[0] - 1e-15));
        let half = z.weight(2.0);
        assert!((half - 0.0138).abs() < 5e-4, "{half}");
        // psi widens the bell.
        assert!(zone(0.5, 6.0).weight(2.0) > 0.4);
        // Peaked at `from`: the mirror image.
        let m = zone_at(0.1, 6.0, ZoneEnd::From);
        for k in 0..=200 {
            let x = 1.0 + 0.01 * k as f64;
            assert!((m.weight(x) - z.weight(4.0 - x)).abs() < 1e-12, "x = {x}");
        }
    }
}
