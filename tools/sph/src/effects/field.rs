//! The field the effects impose, one interface for the inlet buffer and the relaxation zones:
//! the velocity (u, w) at (x, z, t) and the surface eta(x, t) of the steady current, or of the
//! wave on it.
//!
//! Where it comes from: the inlet reads the run folder's grid (`inlet.bin` from wavegen, or its
//! CSV twin `inlet.csv`, which a user's own wave code may write), which must cover its buffer. A
//! relaxation zone with the `wave` target takes the same grid where the grid covers it, and
//! otherwise evaluates the wave's linear theory itself (wavegen's `LinearWave`, the formulas the
//! grid samples), so a zone anywhere in the flume needs no grid over the water between. A
//! user's own field (`inlet.csv` with no `inlet.bin`) must cover every wave zone: the theory
//! would be another wave there, and the case is refused.

use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::inlet::InletGrid;
use std::path::Path;
use wavegen::theory::LinearWave;

pub enum Field {
    /// A steady uniform current U0 towards +x under a flat surface at z = 0.
    Current(f64),
    /// A sampled grid: the wave plus the current over its box.
    Grid(InletGrid, Ramp),
    /// The wave's linear theory on the current.
    Theory(LinearWave, Ramp),
}

/// The wave's start and ramp (`[wave] start`, `ramp`): the wave part of the field (its velocity
/// less the current, its surface) times the ramp's factor; before the start the field is the
/// bare current, exactly, whatever the wave.
///
/// A relaxation zone's field also carries the wave's return current: a zone sets each
/// particle's velocity to the field at the particle, and a particle that follows the wave's
/// orbits meets more forward velocity under the crests than backward under the troughs, so the
/// zone would carry the wave's Stokes transport M = a^2 omega / (2 tanh(kappa d)) with its water
/// and pump it out of itself: in a closed tank the first half metre of a wave-making zone stood
/// 29 mm low over [12, 20] s and the water beyond it 3-5 mm high (docs/validation.md, "Sponges"). A towing tank is closed, and carries
/// M back as a current -M / D over its depth D (second-order wavemaker theory): the zone imposes
/// it, scaled as M by the square of the ramp. In the 3.5 m/s flume it is 2e-4 of the current.
/// The inlet imposes the field as it is (its buffer fills from the outside, not from itself).
#[derive(Debug, Clone, Copy)]
pub struct Ramp {
    wave: flume_schema::case::ResolvedWave,
    u0: f64,
    /// The full wave's return current [m/s] (negative: against the wave), or 0.
    back: f64,
}

impl Ramp {
    fn of(case: &Case) -> Ramp {
        Ramp {
            wave: case.resolved_wave().expect("a wave field has a wave"),
            u0: case.current_u0(),
            back: 0.0,
        }
    }

    /// A zone's: with the return current of the wave over the flume's still-water depth.
    fn with_return_current(case: &Case) -> Ramp {
        let r = Ramp::of(case);
        let d = case.water_depth();
        let m = LinearWave::new(&r.wave, r.u0).stokes_transport();
        Ramp {
            back: if d > 0.0 { -m / d } else { 0.0 },
            ..r
        }
    }

    /// (u, w) and eta of the full wave, ramped at t.
    #[inline]
    fn velocity(&self, (u, w): (f64, f64), t: f64) -> (f64, f64) {
        let r = self.wave.ramp_factor(t);
        if r == 1.0 {
            (u + self.back, w)
        } else {
            (self.u0 + r * (u - self.u0) + r * r * self.back, r * w)
        }
    }

    #[inline]
    fn eta(&self, eta: f64, t: f64) -> f64 {
        self.wave.ramp_factor(t) * eta
    }
}

/// The run folder's grid: inlet.bin, or inlet.csv where there is no inlet.bin; and whether it is
/// the CSV twin (a user's field).
fn read_grid(case: &Case, dir: &Path) -> Result<(InletGrid, std::path::PathBuf, bool)> {
    let bin = dir.join("inlet.bin");
    let csv = dir.join("inlet.csv");
    let user = !bin.exists() && csv.exists();
    let path = if user { csv } else { bin };
    let grid = InletGrid::read(&path).with_context(|| {
        format!(
            "reading the inlet grid {} (run wavegen {} -o {} first)",
            path.display(),
            case.path.display(),
            dir.display()
        )
    })?;
    Ok((grid, path, user))
}

fn covers(g: &InletGrid, from: f64, to: f64) -> bool {
    g.x[0] <= from + 1e-9 && g.x[g.nx() - 1] >= to - 1e-9
}

impl Field {
    /// The inlet's field: its wave's grid from `dir` where the case has a wave, else its current.
    pub fn for_inlet(case: &Case, dir: &Path) -> Result<Field> {
        if case.wave.is_none() {
            return Ok(Field::Current(case.current_u0()));
        }
        let (grid, path, _) = read_grid(case, dir)?;
        let x_in = case.inlet_plane(case.resolution.dp).expect("an inlet");
        if !covers(&grid, case.domain.x[0], x_in) {
            bail!(
                "{}: the inlet grid spans x = [{}, {}] m, not the inlet buffer [{}, {x_in}] m: run wavegen again for this case",
                path.display(),
                grid.x[0],
                grid.x[grid.nx() - 1],
                case.domain.x[0]
            );
        }
        Ok(Field::Grid(grid, Ramp::of(case)))
    }

    /// A wave zone's field over [from, to]: the run folder's grid where it covers the zone, else
    /// the linear theory; a user's grid (inlet.csv alone) that does not cover it is refused.
    pub fn for_zone(case: &Case, dir: &Path, from: f64, to: f64) -> Result<Field> {
        let Some(w) = case.resolved_wave() else {
            return Ok(Field::Current(case.current_u0()));
        };
        if dir.join("inlet.bin").exists() || dir.join("inlet.csv").exists() {
            let (grid, path, user) = read_grid(case, dir)?;
            if covers(&grid, from, to) {
                // A user's field is imposed as given: its own theory says what its mean flow is.
                let ramp = if user {
                    Ramp::of(case)
                } else {
                    Ramp::with_return_current(case)
                };
                return Ok(Field::Grid(grid, ramp));
            }
            if user {
                bail!(
                    "{}: the wave field spans x = [{}, {}] m and does not cover the relaxation zone [{from}, {to}] m, whose target is the wave: a user's field must cover every wave zone (the solver's own linear theory would be another wave there)",
                    path.display(),
                    grid.x[0],
                    grid.x[grid.nx() - 1]
                );
            }
        }
        Ok(Field::Theory(
            LinearWave::new(&w, case.current_u0()),
            Ramp::with_return_current(case),
        ))
    }

    /// (u, w) at (x, z, t). A grid's lookups are clamped to its box: an inlet buffer particle
    /// lies inside it but for the fraction of a step by which it passes the plane before it turns
    /// fluid, or a bottom particle half a dp under the grid's lowest row.
    pub fn velocity(&self, x: f64, z: f64, t: f64) -> (f64, f64) {
        match self {
            Field::Current(u0) => (*u0, 0.0),
            Field::Grid(g, r) => {
                let (x, z) = clamp_to(g, x, z);
                r.velocity(g.velocity_at(x, z, t).expect("clamped into the grid"), t)
            }
            Field::Theory(w, r) => r.velocity((w.u(x, z, t), w.w(x, z, t)), t),
        }
    }

    pub fn eta(&self, x: f64, t: f64) -> f64 {
        match self {
            Field::Current(_) => 0.0,
            Field::Grid(g, r) => {
                let (x, _) = clamp_to(g, x, 0.0);
                r.eta(g.eta_at(x, t).expect("clamped into the grid"), t)
            }
            Field::Theory(w, r) => r.eta(w.eta(x, t), t),
        }
    }

    /// What it is, for the run log.
    pub fn describe(&self) -> &'static str {
        match self {
            Field::Current(_) => "current",
            Field::Grid(..) => "wave+current(grid)",
            Field::Theory(..) => "wave+current(theory)",
        }
    }
}

fn clamp_to(g: &InletGrid, x: f64, z: f64) -> (f64, f64) {
    (
        x.clamp(g.x[0], g.x[g.nx() - 1]),
        z.clamp(g.z[0], g.z[g.nz() - 1]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed tank of `make sponge2d`: a 1.25 s wave 0.04 m high in 0.4 m of still water,
    /// made by a zone over [0, 2] m, no inlet grid.
    fn tank() -> Case {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/sponge2d.toml");
        Case::load(&path).unwrap()
    }

    #[test]
    fn a_wave_zone_imposes_the_theory_with_its_return_current() {
        let case = tank();
        let dir = tempfile::tempdir().unwrap();
        let zone = Field::for_zone(&case, dir.path(), 0.0, 2.0).unwrap();
        let inlet_like = Field::Theory(
            LinearWave::new(&case.resolved_wave().unwrap(), 0.0),
            Ramp::of(&case),
        );
        let w = case.resolved_wave().unwrap();
        let lw = LinearWave::new(&w, 0.0);
        // M = a^2 omega / (2 tanh(kappa d)) over the 0.4 m depth, by hand: a = 0.02 m, the
        // 1.25 s wave's kappa from the dispersion relation at d = 0.4 m.
        let omega = 2.0 * std::f64::consts::PI / 1.25;
        let m = 0.02f64.powi(2) * omega / (2.0 * (lw.kappa * 0.4).tanh());
        let back = -m / 0.4;
        assert!((back + 3.0e-3).abs() < 0.1e-3, "{back}");
        let t_full = w.full_from() + 0.3;
        for &(x, z) in &[(0.3, -0.1), (1.2, -0.35), (1.9, 0.01)] {
            let (u, wz) = zone.velocity(x, z, t_full);
            let (u1, w1) = inlet_like.velocity(x, z, t_full);
            assert!((u - (u1 + back)).abs() < 1e-12 * m, "u at ({x}, {z})");
            assert_eq!(wz, w1);
            // Half-way up the ramp, a quarter of it (M goes as the amplitude squared).
            let t = w.start + 0.5 * w.ramp;
            assert!((w.ramp_factor(t) - 0.5).abs() < 1e-12);
            let (u, _) = zone.velocity(x, z, t);
            let (u1, _) = inlet_like.velocity(x, z, t);
            assert!(
                (u - (u1 + 0.25 * back)).abs() < 1e-12,
                "ramped at ({x}, {z})"
            );
            // Before the wave: the bare current (still water), exactly.
            assert_eq!(zone.velocity(x, z, w.start - 0.1), (0.0, 0.0));
        }
    }
}
