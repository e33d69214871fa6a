//! The inlet grid (docs/formats.md, "inlet.bin"): eta(x, t), u(x, z, t) and w(x, z, t) sampled on
//! a regular space-time grid over exactly one encounter period, written by `wavegen` and read by
//! `sph`. Time is periodic: sample k is at t_k = k T / nt, k = 0..nt-1, and t_nt = T wraps to t_0.
//! Its CSV twin (`inlet.csv`, columns t_s, x_m, z_m, u_m_s, w_m_s, eta_m) is accepted too, so a
//! user's own wave code can feed the solver.

use crate::binfile::{self, BinError, Kind};
use crate::csvio::{CsvError, Table};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

pub const KIND: Kind = Kind {
    magic: *b"FLUMEINL",
    version: 1,
    what: "inlet grid",
};

pub const CSV_HEADER: [&str; 6] = ["t_s", "x_m", "z_m", "u_m_s", "w_m_s", "eta_m"];

#[derive(Debug, thiserror::Error)]
pub enum InletError {
    #[error(transparent)]
    Bin(#[from] BinError),
    #[error(transparent)]
    Csv(#[from] CsvError),
    #[error("{path}: not a regular grid: {message}")]
    Grid { path: String, message: String },
}

/// A lookup the grid cannot answer: it holds the wave only over its own x and z, and an x
/// outside would need the wave's phase there.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LookupError {
    #[error("inlet grid lookup: {what} = {value} is not finite")]
    NotFinite { what: &'static str, value: f64 },
    #[error(
        "inlet grid lookup: {what} = {value} m lies outside the grid's {what} [{lo}, {hi}] m (the grid holds the wave there only)"
    )]
    Outside {
        what: &'static str,
        value: f64,
        lo: f64,
        hi: f64,
    },
}

/// Lookups within this fraction of the first spacing outside an axis are taken at its end
/// (rounding of a position that lies on the grid's edge).
const EDGE: f64 = 1e-9;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InletGrid {
    /// Encounter period T [s].
    pub period: f64,
    /// Number of time samples over one period.
    pub nt: usize,
    /// Grid abscissae [m], increasing.
    pub x: Vec<f64>,
    /// Grid heights [m], increasing; z = 0 (still water level) is one of them.
    pub z: Vec<f64>,
    /// Surface elevation, index [t][x].
    pub eta: Vec<f64>,
    /// Horizontal velocity including the current, index [t][x][z].
    pub u: Vec<f64>,
    /// Vertical velocity, index [t][x][z].
    pub w: Vec<f64>,
}

/// Linear interpolation weights of `v` in the increasing array `a`; outside [a_0, a_n-1] (beyond
/// a rounding margin) an error.
fn bracket(a: &[f64], v: f64, what: &'static str) -> Result<(usize, usize, f64), LookupError> {
    if !v.is_finite() {
        return Err(LookupError::NotFinite { what, value: v });
    }
    let n = a.len();
    let margin = if n > 1 {
        EDGE * (a[1] - a[0])
    } else {
        EDGE * a[0].abs().max(1.0)
    };
    if v < a[0] - margin || v > a[n - 1] + margin {
        return Err(LookupError::Outside {
            what,
            value: v,
            lo: a[0],
            hi: a[n - 1],
        });
    }
    if n == 1 || v <= a[0] {
        return Ok((0, 0, 0.0));
    }
    if v >= a[n - 1] {
        return Ok((n - 1, n - 1, 0.0));
    }
    let j = a.partition_point(|&x| x <= v).min(n - 1);
    let i = j - 1;
    Ok((i, j, (v - a[i]) / (a[j] - a[i])))
}

impl InletGrid {
    pub fn nx(&self) -> usize {
        self.x.len()
    }
    pub fn nz(&self) -> usize {
        self.z.len()
    }
    pub fn dt(&self) -> f64 {
        self.period / self.nt as f64
    }
    pub fn idx_eta(&self, k: usize, i: usize) -> usize {
        k * self.nx() + i
    }
    pub fn idx(&self, k: usize, i: usize, j: usize) -> usize {
        (k * self.nx() + i) * self.nz() + j
    }
    /// Time sample index k of t (periodic), with k + 1 wrapped.
    pub fn time_bracket(&self, t: f64) -> Result<(usize, usize, f64), LookupError> {
        if !t.is_finite() {
            return Err(LookupError::NotFinite {
                what: "t",
                value: t,
            });
        }
        let s = (t / self.dt()).rem_euclid(self.nt as f64);
        let k0 = (s.floor() as usize).min(self.nt - 1);
        Ok((k0, (k0 + 1) % self.nt, s - k0 as f64))
    }

    /// Surface elevation at (x, t): linear in x and periodic-linear in t. An x outside the grid
    /// (or a non-finite x or t) is an error, never a clamped value with the wrong phase.
    pub fn eta_at(&self, x: f64, t: f64) -> Result<f64, LookupError> {
        let (k0, k1, ft) = self.time_bracket(t)?;
        let (i0, i1, fx) = bracket(&self.x, x, "x")?;
        let at = |k| {
            let a = self.eta[self.idx_eta(k, i0)];
            let b = self.eta[self.idx_eta(k, i1)];
            a + fx * (b - a)
        };
        Ok(at(k0) + ft * (at(k1) - at(k0)))
    }

    /// (u, w) at (x, z, t): trilinear, periodic in t. Outside the grid in x or z (or a
    /// non-finite coordinate) an error.
    pub fn velocity_at(&self, x: f64, z: f64, t: f64) -> Result<(f64, f64), LookupError> {
        let (k0, k1, ft) = self.time_bracket(t)?;
        let (i0, i1, fx) = bracket(&self.x, x, "x")?;
        let (j0, j1, fz) = bracket(&self.z, z, "z")?;
        let field = |f: &[f64]| {
            let at = |k| {
                let c = |i| {
                    let a = f[self.idx(k, i, j0)];
                    a + fz * (f[self.idx(k, i, j1)] - a)
                };
                c(i0) + fx * (c(i1) - c(i0))
            };
            at(k0) + ft * (at(k1) - at(k0))
        };
        Ok((field(&self.u), field(&self.w)))
    }

    /// Checks the array sizes against the axes.
    pub fn check_shape(&self) -> Result<(), String> {
        let (nt, nx, nz) = (self.nt, self.nx(), self.nz());
        if nt == 0 || nx == 0 || nz == 0 {
            return Err(format!("empty grid (nt = {nt}, nx = {nx}, nz = {nz})"));
        }
        if !(self.period > 0.0 && self.period.is_finite()) {
            return Err(format!("period {} is not positive", self.period));
        }
        if self.eta.len() != nt * nx || self.u.len() != nt * nx * nz || self.w.len() != nt * nx * nz
        {
            return Err("array lengths do not match nt, nx, nz".into());
        }
        for (name, a) in [("x", &self.x), ("z", &self.z)] {
            if a.windows(2).any(|p| !(p[1] > p[0])) {
                return Err(format!("{name} axis is not strictly increasing"));
            }
        }
        Ok(())
    }

    pub fn write_bin(&self, path: &Path) -> Result<(), InletError> {
        Ok(binfile::write(KIND, path, self)?)
    }

    /// Reads `inlet.bin`, or its CSV twin when the name ends in `.csv`.
    pub fn read(path: &Path) -> Result<InletGrid, InletError> {
        let grid: InletGrid = if path.extension().is_some_and(|e| e == "csv") {
            Self::from_table(&Table::read(path)?)?
        } else {
            binfile::read(KIND, path)?
        };
        grid.check_shape().map_err(|message| InletError::Grid {
            path: path.display().to_string(),
            message,
        })?;
        Ok(grid)
    }

    /// Writes the CSV twin, one row per (t, x, z) node with eta at that (x, t).
    pub fn write_csv(&self, out: &mut dyn Write) -> std::io::Result<()> {
        writeln!(out, "{}", CSV_HEADER.join(","))?;
        for k in 0..self.nt {
            let t = k as f64 * self.dt();
            for i in 0..self.nx() {
                let eta = self.eta[self.idx_eta(k, i)];
                for j in 0..self.nz() {
                    let n = self.idx(k, i, j);
                    crate::csvio::write_row(
                        out,
                        &[t, self.x[i], self.z[j], self.u[n], self.w[n], eta],
                    )?;
                }
            }
        }
        Ok(())
    }

    /// Rebuilds a grid from CSV rows. The rows may come in any order but must fill a regular
    /// (t, x, z) grid with uniform time steps; the period is nt times the time step. A single
    /// time sample (at t = 0) is a steady field, a current without a wave, as wavegen writes it:
    /// its period is arbitrary and read as 1 s.
    pub fn from_table(t: &Table) -> Result<InletGrid, InletError> {
        // -0 and 0 are one coordinate (adding 0 turns -0 into 0): the axes are sorted and
        // searched in the total order, in which they differ (found by fuzzing: a node at
        // x = -0 beside one at x = 0 made the lookup panic).
        let cols: Vec<Vec<f64>> = CSV_HEADER
            .iter()
            .map(|c| {
                t.f64_column(c)
                    .map(|v| v.into_iter().map(|x| x + 0.0).collect())
            })
            .collect::<Result<_, _>>()?;
        let grid_err = |message: String| InletError::Grid {
            path: t.path.clone(),
            message,
        };
        let axis = |v: &[f64]| {
            let mut a = v.to_vec();
            a.sort_by(f64::total_cmp);
            a.dedup();
            a
        };
        let (ts, xs, zs) = (axis(&cols[0]), axis(&cols[1]), axis(&cols[2]));
        let (nt, nx, nz) = (ts.len(), xs.len(), zs.len());
        if nt * nx * nz != t.rows.len() {
            return Err(grid_err(format!(
                "{} rows but {nt} times x {nx} x x {nz} z = {} nodes",
                t.rows.len(),
                nt * nx * nz
            )));
        }
        let dt = if nt == 1 { 1.0 } else { ts[1] - ts[0] };
        if ts
            .windows(2)
            .any(|p| ((p[1] - p[0]) - dt).abs() > 1e-9 * dt.max(1.0))
            || ts[0].abs() > 1e-12
        {
            return Err(grid_err(
                "times must start at 0 and be evenly spaced".into(),
            ));
        }
        let mut g = InletGrid {
            period: dt * nt as f64,
            nt,
            x: xs,
            z: zs,
            eta: vec![f64::NAN; nt * nx],
            u: vec![f64::NAN; nt * nx * nz],
            w: vec![f64::NAN; nt * nx * nz],
        };
        let find = |a: &[f64], v: f64| {
            a.binary_search_by(|p| p.total_cmp(&v))
                .expect("every coordinate is on its axis, made from the same column")
        };
        for r in 0..t.rows.len() {
            let k = find(&ts, cols[0][r]);
            let i = find(&g.x, cols[1][r]);
            let j = find(&g.z, cols[2][r]);
            let n = g.idx(k, i, j);
            if !g.u[n].is_nan() {
                return Err(grid_err(format!("line {}: node given twice", t.line_of(r))));
            }
            g.u[n] = cols[3][r];
            g.w[n] = cols[4][r];
            let e = g.idx_eta(k, i);
            if !g.eta[e].is_nan() && g.eta[e] != cols[5][r] {
                return Err(grid_err(format!(
                    "line {}: eta differs between heights at the same (t, x)",
                    t.line_of(r)
                )));
            }
            g.eta[e] = cols[5][r];
        }
        Ok(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> InletGrid {
        let (nt, x, z) = (4, vec![0.0, 0.5], vec![-1.0, 0.0, 0.1]);
        let n = nt * x.len() * z.len();
        InletGrid {
            period: 2.0,
            nt,
            eta: (0..nt * x.len()).map(|i| i as f64 * 0.01).collect(),
            u: (0..n).map(|i| 1.0 + i as f64).collect(),
            w: (0..n).map(|i| -(i as f64)).collect(),
            x,
            z,
        }
    }

    #[test]
    fn csv_twin_round_trips_and_time_wraps() {
        let g = sample();
        let mut buf = Vec::new();
        g.write_csv(&mut buf).unwrap();
        let t = Table::parse(std::str::from_utf8(&buf).unwrap(), "mem.csv").unwrap();
        let back = InletGrid::from_table(&t).unwrap();
        assert_eq!(back, g);
        // Periodic in t: t and t + T interpolate identically, and the last interval blends into sample 0.
        assert!((g.eta_at(0.2, 0.3).unwrap() - g.eta_at(0.2, 2.3).unwrap()).abs() < 1e-12);
        // Halfway between sample 3 (t=1.5) and sample 0 (t=2.0).
        let mid = g.eta_at(0.0, 1.75).unwrap();
        assert!((mid - 0.5 * (g.eta[g.idx_eta(3, 0)] + g.eta[g.idx_eta(0, 0)])).abs() < 1e-12);
    }

    #[test]
    fn lookups_outside_the_grid_or_not_finite_are_errors() {
        let g = sample();
        // x in [0, 0.5], z in [-1, 0.1].
        assert!(g.velocity_at(0.5, 0.1, 0.3).is_ok(), "the edges are inside");
        assert!(
            g.eta_at(-1e-12, 0.3).is_ok(),
            "rounding at the edge is forgiven"
        );
        for (x, z, t, what) in [
            (7.0, 0.0, 0.3, "x = 7"),
            (-0.1, 0.0, 0.3, "x = -0.1"),
            (0.2, 0.5, 0.3, "z = 0.5"),
            (f64::NAN, 0.0, 0.3, "x = NaN"),
            (0.2, 0.0, f64::INFINITY, "t = inf"),
        ] {
            let e = g.velocity_at(x, z, t).unwrap_err().to_string();
            assert!(e.contains(what), "{e}");
        }
        assert!(
            g.eta_at(7.0, 0.0)
                .unwrap_err()
                .to_string()
                .contains("outside")
        );
        assert!(g.eta_at(0.2, f64::NAN).is_err());
    }

    #[test]
    fn a_steady_grid_round_trips_through_csv() {
        // A current without a wave: one time sample, as wavegen writes it.
        let (x, z) = (vec![0.0, 0.5], vec![-1.0, 0.0]);
        let g = InletGrid {
            period: 1.0,
            nt: 1,
            eta: vec![0.0; 2],
            u: vec![1.2; 4],
            w: vec![0.0; 4],
            x,
            z,
        };
        let mut buf = Vec::new();
        g.write_csv(&mut buf).unwrap();
        let t = Table::parse(std::str::from_utf8(&buf).unwrap(), "steady.csv").unwrap();
        assert_eq!(InletGrid::from_table(&t).unwrap(), g);
        assert_eq!(g.velocity_at(0.3, -0.4, 12.7).unwrap(), (1.2, 0.0));
    }

    #[test]
    fn minus_zero_and_zero_are_one_coordinate() {
        // Found by fuzzing (tools/sph/tests/fuzz.rs): the same node written once at z = -0 and
        // once at z = 0 panicked the lookup; now it is the node given twice.
        let text = "t_s,x_m,z_m,u_m_s,w_m_s,eta_m\n0,0,-0,1,0,0\n0,0,0,1,0,0\n";
        let t = Table::parse(text, "inlet.csv").unwrap();
        let e = InletGrid::from_table(&t).unwrap_err().to_string();
        assert!(e.contains("inlet.csv"), "{e}");
        let text = "t_s,x_m,z_m,u_m_s,w_m_s,eta_m\n0,-0,-1,1,0,0\n0,-0,0,1,0,0\n";
        let g = InletGrid::from_table(&Table::parse(text, "inlet.csv").unwrap()).unwrap();
        assert_eq!(g.x, vec![0.0]);
    }

    #[test]
    fn truncated_bin_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("inlet.bin");
        sample().write_bin(&p).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
        let e = InletGrid::read(&p).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
    }
}
