//! Linear (Airy) wave on a steady uniform current, derived from the velocity potential.
//!
//! In the frame moving with the water (the towing tank's frame) the wave is the ordinary Airy
//! wave of intrinsic frequency omega (the paddle's omega_GEN) and wavenumber kappa. The flume's
//! frame moves with the hull, against which the water flows at U0 towards +x; with
//! x = x_0 + U0 t the phase kappa x_0 - omega t becomes kappa x - omega_e t with
//! omega_e = omega + kappa U0 (f_enc = f_gen + U0 / lambda), and the potential is
//!
//!   phi(x, z, t) = U0 x + (a omega / kappa) F_c(z) sin(theta),   theta = kappa x - omega_e t,
//!
//! with F_c(z) = cosh(kappa (d + z)) / sinh(kappa d) (finite depth d) or e^{kappa z} (deep), so
//!
//!   eta = a cos(theta),  u = U0 + a omega F_c(z) cos(theta),  w = a omega F_s(z) sin(theta),
//!
//! F_s = F_c' / kappa (sinh(kappa (d + z)) / sinh(kappa d), or e^{kappa z}). It satisfies Laplace's
//! equation, the bottom condition w(-d) = 0 (finite depth), the linearised kinematic condition
//! eta_t + U0 eta_x = w and the linearised dynamic condition phi'_t + U0 phi'_x + g eta = 0 at
//! z = 0 exactly when omega^2 = g kappa tanh(kappa d) (or g kappa): the current enters only through
//! the Doppler shift. (The paper's Eqs. 21-25 mix the two frames; docs/wave_theory.md.)
//!
//! Above z = 0 (under a crest) the profile is the analytic continuation of the same formulas.

use flume_schema::case::{Dispersion, ResolvedWave};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearWave {
    pub amplitude: f64,
    pub kappa: f64,
    /// Intrinsic angular frequency [rad/s].
    pub omega: f64,
    /// Encounter angular frequency in the flume's frame [rad/s].
    pub omega_enc: f64,
    pub u0: f64,
    /// Depth of the wave theory (used by the finite-depth profile).
    pub depth: f64,
    pub dispersion: Dispersion,
    pub gravity: f64,
}

impl LinearWave {
    pub fn new(w: &ResolvedWave, u0: f64) -> LinearWave {
        LinearWave {
            amplitude: w.amplitude(),
            kappa: w.kappa,
            omega: w.omega_gen,
            omega_enc: w.omega_enc(u0),
            u0,
            depth: w.depth,
            dispersion: w.dispersion,
            gravity: w.gravity,
        }
    }

    pub fn period_enc(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega_enc
    }

    pub fn phase(&self, x: f64, t: f64) -> f64 {
        self.kappa * x - self.omega_enc * t
    }

    /// Horizontal-velocity profile F_c(z).
    pub fn fc(&self, z: f64) -> f64 {
        match self.dispersion {
            Dispersion::Deep => (self.kappa * z).exp(),
            Dispersion::Finite => {
                (self.kappa * (self.depth + z)).cosh() / (self.kappa * self.depth).sinh()
            }
        }
    }

    /// Vertical-velocity profile F_s(z).
    pub fn fs(&self, z: f64) -> f64 {
        match self.dispersion {
            Dispersion::Deep => (self.kappa * z).exp(),
            Dispersion::Finite => {
                (self.kappa * (self.depth + z)).sinh() / (self.kappa * self.depth).sinh()
            }
        }
    }

    pub fn eta(&self, x: f64, t: f64) -> f64 {
        self.amplitude * self.phase(x, t).cos()
    }

    /// Wave part of the potential, phi' = phi - U0 x.
    pub fn potential_wave(&self, x: f64, z: f64, t: f64) -> f64 {
        self.amplitude * self.omega / self.kappa * self.fc(z) * self.phase(x, t).sin()
    }

    /// Horizontal velocity including the current.
    pub fn u(&self, x: f64, z: f64, t: f64) -> f64 {
        self.u0 + self.amplitude * self.omega * self.fc(z) * self.phase(x, t).cos()
    }

    pub fn w(&self, x: f64, z: f64, t: f64) -> f64 {
        self.amplitude * self.omega * self.fs(z) * self.phase(x, t).sin()
    }

    /// The wave's mean mass transport per unit width [m^2/s] relative to the current, to second
    /// order in the amplitude (the Stokes transport): the mean over a period of the wave's
    /// horizontal velocity times the surface, a^2 omega / (2 tanh(kappa d)) (a^2 omega / 2 in
    /// deep water), with omega the intrinsic frequency. A closed flume carries it back as a
    /// return current, which the relaxation zones impose (sph's effects/field.rs).
    pub fn stokes_transport(&self) -> f64 {
        // F_c(0) is 1 in deep water and coth(kappa d) at finite depth.
        0.5 * self.amplitude * self.amplitude * self.omega * self.fc(0.0)
    }

    /// |w| amplitude at height z relative to its surface value (how far from zero the vertical
    /// velocity is at a flume bottom shallower than the theory's depth).
    pub fn w_ratio(&self, z: f64) -> f64 {
        self.fs(z) / self.fs(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flume_schema::case::{ResolvedWave, dispersion_omega};

    fn waves() -> Vec<LinearWave> {
        let mut out = Vec::new();
        for (disp, depth) in [
            (Dispersion::Deep, 4.25),
            (Dispersion::Finite, 2.0),
            (Dispersion::Finite, 0.4),
        ] {
            let kappa = 1.7;
            let rw = ResolvedWave {
                omega_gen: dispersion_omega(kappa, depth, 9.81, disp),
                kappa,
                height: 0.07,
                depth,
                dispersion: disp,
                gravity: 9.81,
                start: 0.0,
                ramp: 0.0,
            };
            out.push(LinearWave::new(&rw, 3.5));
        }
        out
    }

    /// Central difference with step e: error O(e^2 f''' / 6), far below the tolerances used.
    fn d(f: impl Fn(f64) -> f64, v: f64, e: f64) -> f64 {
        (f(v + e) - f(v - e)) / (2.0 * e)
    }

    #[test]
    fn velocities_are_the_potential_gradient_and_satisfy_laplace() {
        for wv in waves() {
            let scale = wv.amplitude * wv.omega;
            for &(x, z, t) in &[(0.3, -0.2, 0.1), (1.1, -0.05, 0.7), (-0.4, -0.35, 2.3)] {
                let e = 1e-5;
                let phi = |x: f64, z: f64| wv.u0 * x + wv.potential_wave(x, z, t);
                let ux = d(|x| phi(x, z), x, e);
                let wz = d(|z| phi(x, z), z, e);
                assert!(
                    (ux - wv.u(x, z, t)).abs() < 1e-6 * scale.max(1.0),
                    "u = phi_x"
                );
                assert!((wz - wv.w(x, z, t)).abs() < 1e-6 * scale, "w = phi_z");
                let lap = d(|x| wv.u(x, z, t), x, e) + d(|z| wv.w(x, z, t), z, e);
                assert!(lap.abs() < 1e-6 * scale * wv.kappa, "continuity: {lap}");
            }
        }
    }

    #[test]
    fn stokes_transport_is_the_mean_flux_between_the_still_level_and_the_surface() {
        // To second order the mean flux through a fixed section is that of the wave's velocity
        // at z = 0 over the height eta (below z = 0 the first-order velocity averages to zero):
        // the mean of (u - U0) eta over an encounter period, sampled evenly (exact for a
        // trigonometric product).
        for wv in waves() {
            let n = 64;
            let (x, tp) = (0.37, wv.period_enc());
            let mean = (0..n)
                .map(|i| {
                    let t = tp * i as f64 / n as f64;
                    (wv.u(x, 0.0, t) - wv.u0) * wv.eta(x, t)
                })
                .sum::<f64>()
                / n as f64;
            let m = wv.stokes_transport();
            assert!((mean - m).abs() < 1e-12 * m.max(1e-12), "{mean} vs {m}");
            assert!(m > 0.0);
        }
    }

    #[test]
    fn free_surface_and_bottom_conditions_hold() {
        for wv in waves() {
            let scale = wv.amplitude * wv.omega;
            for &(x, t) in &[(0.0, 0.0), (0.37, 0.11), (2.0, 1.3)] {
                let e = 1e-5;
                // Kinematic: eta_t + U0 eta_x = w at z = 0.
                let kin =
                    d(|t| wv.eta(x, t), t, e) + wv.u0 * d(|x| wv.eta(x, t), x, e) - wv.w(x, 0.0, t);
                assert!(kin.abs() < 1e-6 * scale, "kinematic residual {kin}");
                // Dynamic: phi'_t + U0 phi'_x + g eta = 0 at z = 0.
                let dynm = d(|t| wv.potential_wave(x, 0.0, t), t, e)
                    + wv.u0 * d(|x| wv.potential_wave(x, 0.0, t), x, e)
                    + wv.gravity * wv.eta(x, t);
                assert!(
                    dynm.abs() < 1e-6 * wv.gravity * wv.amplitude,
                    "dynamic residual {dynm}"
                );
                if wv.dispersion == Dispersion::Finite {
                    assert!(wv.w(x, -wv.depth, t).abs() < 1e-12, "bottom");
                }
                // Periodic in the encounter period.
                let tp = t + wv.period_enc();
                assert!((wv.eta(x, tp) - wv.eta(x, t)).abs() < 1e-12);
                assert!((wv.u(x, -0.1, tp) - wv.u(x, -0.1, t)).abs() < 1e-12);
            }
        }
    }
}
