//! Sponge layers (the case's `[[sponge]]`), for closed tanks without open boundaries (the roll
//! decay): the fluid's velocity is damped by a drag dv/dt = -k(s) v added to its acceleration at
//! both force evaluations of the step, so the Symplectic scheme integrates it as it does every
//! force. k rises from 0 at the layer's `from` to its `rate` at `to` (and stays there beyond),
//! along the layer's axis, as the `power` of the distance from `from`: a ramp, so that the layer
//! itself reflects little of the wave it absorbs (a quadratic one, less than a linear one of the
//! same length and best rate: docs/validation.md, "Sponges").

use super::Effect;
use crate::hooks::StepView;
use crate::roles::Role;
use flume_schema::Case;
use flume_schema::case::{Axis, Sponge};

pub struct Sponges {
    layers: Vec<Sponge>,
}

impl Sponges {
    pub fn new(case: &Case) -> Sponges {
        Sponges {
            layers: case.sponge.clone(),
        }
    }

    /// The damping rate [1/s] at (x, y, z): the largest of the layers'.
    pub fn rate(&self, x: f64, y: f64, z: f64) -> f64 {
        self.layers
            .iter()
            .map(|l| {
                let s = match l.axis {
                    Axis::X => x,
                    Axis::Y => y,
                    Axis::Z => z,
                };
                let f = ((s - l.from) / (l.to - l.from)).clamp(0.0, 1.0);
                l.rate * f.powf(l.power)
            })
            .fold(0.0, f64::max)
    }

    fn damp(&self, v: &mut StepView<'_>) {
        for i in 0..v.len() {
            if v.role[i] != Role::Fluid {
                continue;
            }
            let k = self.rate(v.x[i], v.y[i], v.z[i]) as f32;
            if k > 0.0 {
                let a = v.acceleration(i);
                v.set_acceleration(
                    i,
                    [a[0] - k * v.vx[i], a[1] - k * v.vy[i], a[2] - k * v.vz[i]],
                );
            }
        }
    }
}

impl Effect for Sponges {
    fn name(&self) -> String {
        format!("sponges({})", self.layers.len())
    }
    fn before_predictor(&mut self, v: &mut StepView<'_>) {
        self.damp(v);
    }
    fn before_corrector(&mut self, v: &mut StepView<'_>) {
        self.damp(v);
    }
    fn before_step(&mut self, v: &mut StepView<'_>) {
        self.damp(v);
    }
}
