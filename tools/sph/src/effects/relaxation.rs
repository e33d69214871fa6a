//! The relaxation zone (the case's `[relaxation]`; Altomare et al. 2018, the paper's ref. 66):
//! before each step the fluid's velocity in [from, to] is blended towards the steady current,
//! v <- v + c (v_T - v) with v_T = (U0, 0, 0) and c = C(x) min(1, rate dt), so the wave's orbital
//! motion and the hull's wake are turned back into the current before the outlet, which imposes
//! U0 and would reflect what reaches it. Blended in velocity only: the positions follow by the
//! integration, and the pressure field relaxes with them.
//!
//! C is half of a bell with its peak at `to` (the paper puts it on the outlet, the other half
//! falling outside the domain): with s = (x - to) / (to - from) in [-1, 0],
//!
//! ```text
//! b(s) = tanh(beta (s + psi)) - tanh(beta (s - psi)),   C(s) = (b(s) - b(1)) / (b(0) - b(1))
//! ```
//!
//! a smoothed top hat of half-width psi (a fraction of the zone) and edge steepness beta, 1 at
//! `to` and 0 at `from`; past `to` (up to the outlet's buffer), 1. The paper's psi 0.05-0.15 and
//! beta 5-8 make it narrow: at psi 0.1, beta 6 it is 0.5 at s = -0.17 and 1.4 % at s = -0.5.
//! The rate (default 1000 1/s, DualSPHysics's `coefdt`) relaxes a particle at the peak within a
//! millisecond: at dt 1e-4 s a tenth of the way a step.

use super::Effect;
use crate::hooks::StepView;
use crate::roles::Role;
use flume_schema::Case;
use flume_schema::case::Relaxation;

pub struct RelaxationZone {
    zone: Relaxation,
    u0: f32,
    /// b(1) and b(0) - b(1).
    sub: f64,
    div: f64,
}

/// The bell b(s) of the module header.
fn bell(z: &Relaxation, s: f64) -> f64 {
    (z.beta * (s + z.psi)).tanh() - (z.beta * (s - z.psi)).tanh()
}

impl RelaxationZone {
    pub fn new(case: &Case) -> RelaxationZone {
        let zone = case.relaxation.clone().expect("a relaxation zone");
        RelaxationZone::of(zone, case.current_u0() as f32)
    }

    fn of(zone: Relaxation, u0: f32) -> RelaxationZone {
        let sub = bell(&zone, 1.0);
        RelaxationZone {
            u0,
            sub,
            div: bell(&zone, 0.0) - sub,
            zone,
        }
    }

    /// The weight C at x: 0 before `from`, 1 from `to` on.
    pub fn weight(&self, x: f64) -> f64 {
        let z = &self.zone;
        if x < z.from {
            return 0.0;
        }
        if x >= z.to {
            return 1.0;
        }
        let s = (x - z.to) / (z.to - z.from);
        ((bell(z, s) - self.sub) / self.div).clamp(0.0, 1.0)
    }
}

impl Effect for RelaxationZone {
    fn name(&self) -> String {
        "relaxation".to_string()
    }

    fn before_predictor(&mut self, v: &mut StepView<'_>) {
        let k = (self.zone.rate * v.dt).min(1.0);
        for i in 0..v.len() {
            if v.role[i] != Role::Fluid || v.x[i] < self.zone.from {
                continue;
            }
            let c = (self.weight(v.x[i]) * k) as f32;
            v.vx[i] += c * (self.u0 - v.vx[i]);
            v.vy[i] -= c * v.vy[i];
            v.vz[i] -= c * v.vz[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zone(psi: f64, beta: f64) -> RelaxationZone {
        let zone = Relaxation {
            from: 1.0,
            to: 3.0,
            psi,
            beta,
            rate: 1000.0,
        };
        RelaxationZone::of(zone, 1.0)
    }

    #[test]
    fn the_weight_rises_from_nothing_at_from_to_one_at_to() {
        let z = zone(0.1, 6.0);
        assert_eq!(z.weight(0.5), 0.0);
        assert!(z.weight(1.0).abs() < 1e-12);
        assert!((z.weight(3.0) - 1.0).abs() < 1e-12);
        assert_eq!(z.weight(3.5), 1.0);
        // Monotonic between, and narrow at the paper's parameters: 1.4 % half-way.
        let w: Vec<f64> = (0..=200).map(|k| z.weight(1.0 + 0.01 * k as f64)).collect();
        assert!(w.windows(2).all(|p| p[1] >= p[0] - 1e-15));
        let half = z.weight(2.0);
        assert!((half - 0.0138).abs() < 5e-4, "{half}");
        // psi widens the bell.
        assert!(zone(0.5, 6.0).weight(2.0) > 0.4);
    }
}
