//! Relaxation zones (the case's `[[relaxation]]`; Altomare et al. 2018, the paper's ref. 66):
//! before each step the fluid's velocity in each zone [from, to] is blended towards the zone's
//! target, v <- v + c (v_T - v) with c = C(s) min(1, rate dt), s the particle's coordinate along
//! the zone's axis: x for a zone across the flume (the paper's), y for one beside a near field
//! (at its side wall), z for one under it (at its bottom, where it makes the water move as the
//! deep water below it would). A y or z zone acts over its `x_range` (by default the open water
//! between the buffers). A particle in two zones is blended by each in turn, in the case's
//! order. The target (effects/field.rs):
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
use flume_schema::case::{Axis, RelaxTarget, Relaxation, ZoneEnd};
use std::path::Path;

/// One zone: its weight's constants and its target field.
pub struct Zone {
    zone: Relaxation,
    field: Field,
    /// The x the zone acts over ([from, to] for an x zone).
    x_range: [f64; 2],
    /// b(1) and b(0) - b(1).
    sub: f64,
    div: f64,
}

/// The bell b(s) of the module header.
fn bell(z: &Relaxation, s: f64) -> f64 {
    (z.beta * (s + z.psi)).tanh() - (z.beta * (s - z.psi)).tanh()
}

impl Zone {
    fn of(zone: Relaxation, field: Field, open: [f64; 2]) -> Zone {
        let sub = bell(&zone, 1.0);
        let x_range = zone.x_extent(open);
        Zone {
            field,
            x_range,
            sub,
            div: bell(&zone, 0.0) - sub,
            zone,
        }
    }

    /// The weight C at the coordinate c along the zone's axis: 0 outside the zone, 1 at its
    /// peak end.
    pub fn weight(&self, c: f64) -> f64 {
        let z = &self.zone;
        if c < z.from || c > z.to {
            return 0.0;
        }
        let s = match z.peak {
            ZoneEnd::To => (c - z.to) / (z.to - z.from),
            ZoneEnd::From => (z.from - c) / (z.to - z.from),
        };
        ((bell(z, s) - self.sub) / self.div).clamp(0.0, 1.0)
    }

    /// The weight at a point: 0 outside the zone's x range.
    pub fn weight_at(&self, x: f64, y: f64, z: f64) -> f64 {
        if x < self.x_range[0] || x > self.x_range[1] {
            return 0.0;
        }
        self.weight([x, y, z][self.zone.axis.index()])
    }
}

/// The case's zones.
pub struct RelaxationZones {
    zones: Vec<Zone>,
}

impl RelaxationZones {
    /// The case's zones, each with its field (`dir`: the run folder, for a wave's grid).
    pub fn new(case: &Case, dir: &Path) -> Result<RelaxationZones> {
        let open = case.open_water();
        let zones = case
            .relaxation
            .iter()
            .map(|z| {
                let [x0, x1] = z.x_extent(open);
                let field = match z.target {
                    RelaxTarget::Current => Field::Current(case.current_u0()),
                    RelaxTarget::Wave => Field::for_zone(case, dir, x0, x1)?,
                };
                Ok(Zone::of(z.clone(), field, open))
            })
            .collect::<Result<_>>()?;
        Ok(RelaxationZones { zones })
    }
}

impl Effect for RelaxationZones {
    fn name(&self) -> String {
        let targets: Vec<String> = self
            .zones
            .iter()
            .map(|z| match z.zone.axis {
                Axis::X => z.field.describe().to_string(),
                a => format!("{}:{}", a.name(), z.field.describe()),
            })
            .collect();
        format!("relaxation({})", targets.join(";"))
    }

    fn before_predictor(&mut self, v: &mut StepView<'_>) {
        let t = v.time;
        for z in &self.zones {
            let k = (z.zone.rate * v.dt).min(1.0);
            for i in 0..v.len() {
                if v.role[i] != Role::Fluid {
                    continue;
                }
                let c = z.weight_at(v.x[i], v.y[i], v.z[i]) * k;
                if c == 0.0 {
                    continue;
                }
                let c = c as f32;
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
            axis: Axis::X,
            x_range: None,
            target: RelaxTarget::Current,
            peak,
            psi,
            beta,
            rate: 1000.0,
        };
        Zone::of(zone, Field::Current(1.0), [0.0, 4.0])
    }

    #[test]
    fn a_bottom_zone_weighs_by_height_over_its_x_range_only() {
        let zone = Relaxation {
            from: -1.0,
            to: -0.7,
            axis: Axis::Z,
            x_range: Some([0.5, 2.5]),
            target: RelaxTarget::Current,
            peak: ZoneEnd::From,
            psi: 0.1,
            beta: 6.0,
            rate: 1000.0,
        };
        let z = Zone::of(zone, Field::Current(1.0), [0.0, 4.0]);
        // The same bell as an x zone's, along z, peaked at the bottom.
        let x_zone = zone_at(0.1, 6.0, ZoneEnd::From);
        for k in 0..=30 {
            let c = -1.0 + 0.01 * k as f64;
            let along_x = x_zone.weight(1.0 + (c + 1.0) * 2.0 / 0.3);
            assert!(
                (z.weight_at(1.0, 0.3, c) - along_x).abs() < 1e-12,
                "z = {c}"
            );
        }
        assert!((z.weight_at(1.0, 0.0, -1.0) - 1.0).abs() < 1e-12);
        assert_eq!(z.weight_at(1.0, 0.0, -0.5), 0.0);
        // Outside its x range, nothing; y plays no part.
        assert_eq!(z.weight_at(0.4, 0.0, -1.0), 0.0);
        assert_eq!(z.weight_at(2.6, 0.0, -1.0), 0.0);
        assert_eq!(z.weight_at(2.0, 9.0, -1.0), z.weight_at(2.0, 0.0, -1.0));
        // An x zone ignores y and z.
        assert_eq!(x_zone.weight_at(2.0, 5.0, -3.0), x_zone.weight(2.0));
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
