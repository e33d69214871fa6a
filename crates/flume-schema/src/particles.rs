//! The particle file (docs/formats.md, "particles.bin"): every particle of a scene at t = 0,
//! written by `gencase` and read by `sph`. Structure of arrays; positions in f64 (long domains),
//! everything per particle (mass, density) so the solver need not assume one mass or spacing.
//! Its CSV twin (`particles.csv`) is accepted too.

use crate::binfile::{self, BinError, Kind as FileKind};
use crate::csvio::{CsvError, Table};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

pub const KIND: FileKind = FileKind {
    magic: *b"FLUMEPRT",
    version: 1,
    what: "particle file",
};

/// What a particle is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum ParticleKind {
    Fluid = 0,
    /// Fixed wall (DBC/mDBC boundary particle).
    Wall = 1,
    /// Particle of a rigid body; its index is in `body`.
    Body = 2,
    /// Fluid in the inlet buffer zone.
    InletBuffer = 3,
    /// Fluid in the outlet buffer zone.
    OutletBuffer = 4,
    /// Fluid in the shell where a resolution level takes the other level's water (`[refine]`).
    LevelBuffer = 5,
}

impl ParticleKind {
    pub const ALL: [ParticleKind; 6] = [
        ParticleKind::Fluid,
        ParticleKind::Wall,
        ParticleKind::Body,
        ParticleKind::InletBuffer,
        ParticleKind::OutletBuffer,
        ParticleKind::LevelBuffer,
    ];
    pub fn name(self) -> &'static str {
        match self {
            ParticleKind::Fluid => "fluid",
            ParticleKind::Wall => "wall",
            ParticleKind::Body => "body",
            ParticleKind::InletBuffer => "inlet_buffer",
            ParticleKind::OutletBuffer => "outlet_buffer",
            ParticleKind::LevelBuffer => "level_buffer",
        }
    }
    pub fn from_code(c: u8) -> Option<ParticleKind> {
        ParticleKind::ALL.get(c as usize).copied()
    }
    /// Boundary particles (walls and bodies) carry a normal and a surface point for mDBC.
    pub fn is_boundary(self) -> bool {
        matches!(self, ParticleKind::Wall | ParticleKind::Body)
    }
}

/// No body.
pub const NO_BODY: u16 = u16::MAX;

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ParticleSet {
    /// 2 or 3; in 2D, y is 0 for every particle.
    pub dimension: u8,
    /// Initial spacing and smoothing length [m].
    pub dp: f64,
    pub h: f64,
    pub position: Vec<[f64; 3]>,
    pub velocity: Vec<[f64; 3]>,
    /// Initial density [kg/m^3] (hydrostatic where the particle is under water).
    pub density: Vec<f64>,
    pub mass: Vec<f64>,
    pub kind: Vec<ParticleKind>,
    /// Body index (into the case's `[[body]]` list), or [`NO_BODY`].
    pub body: Vec<u16>,
    /// Boundary particles: unit normal of the boundary surface, pointing into the fluid;
    /// zero for fluid particles.
    pub normal: Vec<[f64; 3]>,
    /// Boundary particles: nearest point of the boundary surface (the mDBC ghost node is its mirror
    /// 2 s - r); equal to the position for fluid particles.
    pub surface: Vec<[f64; 3]>,
}

pub const CSV_HEADER: [&str; 20] = [
    "x_m",
    "y_m",
    "z_m",
    "vx_m_s",
    "vy_m_s",
    "vz_m_s",
    "density_kg_m3",
    "mass_kg",
    "kind",
    "body",
    "nx",
    "ny",
    "nz",
    "sx_m",
    "sy_m",
    "sz_m",
    "dimension",
    "dp_m",
    "h_m",
    "_",
];

#[derive(Debug, thiserror::Error)]
pub enum ParticleError {
    #[error(transparent)]
    Bin(#[from] BinError),
    #[error(transparent)]
    Csv(#[from] CsvError),
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}

impl ParticleSet {
    pub fn len(&self) -> usize {
        self.position.len()
    }
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends one particle.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        p: [f64; 3],
        v: [f64; 3],
        rho: f64,
        m: f64,
        kind: ParticleKind,
        body: u16,
        n: [f64; 3],
        s: [f64; 3],
    ) {
        self.position.push(p);
        self.velocity.push(v);
        self.density.push(rho);
        self.mass.push(m);
        self.kind.push(kind);
        self.body.push(body);
        self.normal.push(n);
        self.surface.push(s);
    }

    /// Appends every particle of `other` (its dp and h aside: two levels in one view).
    pub fn append(&mut self, other: &ParticleSet) {
        self.position.extend_from_slice(&other.position);
        self.velocity.extend_from_slice(&other.velocity);
        self.density.extend_from_slice(&other.density);
        self.mass.extend_from_slice(&other.mass);
        self.kind.extend_from_slice(&other.kind);
        self.body.extend_from_slice(&other.body);
        self.normal.extend_from_slice(&other.normal);
        self.surface.extend_from_slice(&other.surface);
    }

    pub fn count(&self, kind: ParticleKind) -> usize {
        self.kind.iter().filter(|&&k| k == kind).count()
    }

    /// Checks that every array has one entry per particle, that every value is finite, that
    /// masses and densities are positive, that every boundary particle (wall, body) has a unit
    /// normal, and that no two particles share a position.
    pub fn check(&self) -> Result<(), String> {
        let n = self.len();
        let lens = [
            self.velocity.len(),
            self.density.len(),
            self.mass.len(),
            self.kind.len(),
            self.body.len(),
            self.normal.len(),
            self.surface.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(format!("array lengths {lens:?} differ from {n} positions"));
        }
        if self.dimension != 2 && self.dimension != 3 {
            return Err(format!("dimension {} is not 2 or 3", self.dimension));
        }
        let finite = |v: &[f64; 3]| v.iter().all(|c| c.is_finite());
        for i in 0..n {
            let what = if !finite(&self.position[i]) {
                Some(format!("position {:?} is not finite", self.position[i]))
            } else if !finite(&self.velocity[i]) {
                Some(format!("velocity {:?} is not finite", self.velocity[i]))
            } else if !(self.density[i] > 0.0 && self.density[i].is_finite()) {
                Some(format!("density {} is not positive", self.density[i]))
            } else if !(self.mass[i] > 0.0 && self.mass[i].is_finite()) {
                Some(format!("mass {} is not positive", self.mass[i]))
            } else if !finite(&self.normal[i]) || !finite(&self.surface[i]) {
                Some(format!(
                    "normal {:?} or surface point {:?} is not finite",
                    self.normal[i], self.surface[i]
                ))
            } else if self.kind[i].is_boundary() {
                let nn = self.normal[i].iter().map(|c| c * c).sum::<f64>().sqrt();
                ((nn - 1.0).abs() > 1e-6).then(|| {
                    format!(
                        "{} particle with normal {:?} (length {nn}): a boundary particle needs a unit normal into the fluid",
                        self.kind[i].name(),
                        self.normal[i]
                    )
                })
            } else {
                None
            };
            if let Some(w) = what {
                return Err(format!("particle {i} at {:?}: {w}", self.position[i]));
            }
        }
        // Two particles at one position: sorted by position, equal neighbours.
        let mut order: Vec<u32> = (0..n as u32).collect();
        let key = |i: u32| self.position[i as usize];
        order.sort_unstable_by(|&a, &b| {
            let (p, q) = (key(a), key(b));
            p[0].total_cmp(&q[0])
                .then(p[1].total_cmp(&q[1]))
                .then(p[2].total_cmp(&q[2]))
        });
        if let Some(w) = order.windows(2).find(|w| key(w[0]) == key(w[1])) {
            let (a, b) = (w[0].min(w[1]) as usize, w[0].max(w[1]) as usize);
            return Err(format!(
                "particles {a} ({}) and {b} ({}) are both at {:?}",
                self.kind[a].name(),
                self.kind[b].name(),
                self.position[a]
            ));
        }
        Ok(())
    }

    pub fn write_bin(&self, path: &Path) -> Result<(), ParticleError> {
        Ok(binfile::write(KIND, path, self)?)
    }

    /// Reads `particles.bin`, or its CSV twin when the name ends in `.csv`.
    pub fn read(path: &Path) -> Result<ParticleSet, ParticleError> {
        let set: ParticleSet = if path.extension().is_some_and(|e| e == "csv") {
            Self::from_table(&Table::read(path)?)?
        } else {
            binfile::read(KIND, path)?
        };
        set.check().map_err(|message| ParticleError::Invalid {
            path: path.display().to_string(),
            message,
        })?;
        Ok(set)
    }

    /// The CSV twin: one row per particle; dimension, dp and h repeated on every row (the last
    /// column `_` is reserved and empty).
    pub fn write_csv(&self, out: &mut dyn Write) -> std::io::Result<()> {
        writeln!(out, "{}", CSV_HEADER.join(","))?;
        for i in 0..self.len() {
            let (p, v, n, s) = (
                self.position[i],
                self.velocity[i],
                self.normal[i],
                self.surface[i],
            );
            writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},",
                p[0],
                p[1],
                p[2],
                v[0],
                v[1],
                v[2],
                self.density[i],
                self.mass[i],
                self.kind[i].name(),
                if self.body[i] == NO_BODY {
                    String::new()
                } else {
                    self.body[i].to_string()
                },
                n[0],
                n[1],
                n[2],
                s[0],
                s[1],
                s[2],
                self.dimension,
                self.dp,
                self.h
            )?;
        }
        Ok(())
    }

    pub fn from_table(t: &Table) -> Result<ParticleSet, ParticleError> {
        let f = |c: &str| t.f64_column(c);
        let (x, y, z, vx, vy, vz) = (
            f("x_m")?,
            f("y_m")?,
            f("z_m")?,
            f("vx_m_s")?,
            f("vy_m_s")?,
            f("vz_m_s")?,
        );
        let (rho, m, nx, ny, nz) = (
            f("density_kg_m3")?,
            f("mass_kg")?,
            f("nx")?,
            f("ny")?,
            f("nz")?,
        );
        let (sx, sy, sz) = (f("sx_m")?, f("sy_m")?, f("sz_m")?);
        let (dim, dp, h) = (f("dimension")?, f("dp_m")?, f("h_m")?);
        let kinds = t.str_column("kind")?;
        let bodies = t.str_column("body")?;
        let invalid = |i: usize, message: String| ParticleError::Invalid {
            path: format!("{}:{}", t.path, t.line_of(i)),
            message,
        };
        // Dimension, dp and h come from the rows: a file without rows has none of them (it
        // would read as a 3D set with dp 0).
        if x.is_empty() {
            return Err(ParticleError::Invalid {
                path: t.path.clone(),
                message: "no particles (the CSV has a header and no rows)".to_string(),
            });
        }
        let mut set = ParticleSet {
            dimension: dim.first().copied().unwrap_or(3.0) as u8,
            dp: dp.first().copied().unwrap_or(0.0),
            h: h.first().copied().unwrap_or(0.0),
            ..Default::default()
        };
        for i in 0..x.len() {
            let kind = ParticleKind::ALL
                .into_iter()
                .find(|k| k.name() == kinds[i])
                .ok_or_else(|| invalid(i, format!("kind {:?} is not one of fluid, wall, body, inlet_buffer, outlet_buffer", kinds[i])))?;
            let body = match bodies[i].as_str() {
                "" => NO_BODY,
                b => b
                    .parse()
                    .map_err(|_| invalid(i, format!("body {b:?} is not an index")))?,
            };
            set.push(
                [x[i], y[i], z[i]],
                [vx[i], vy[i], vz[i]],
                rho[i],
                m[i],
                kind,
                body,
                [nx[i], ny[i], nz[i]],
                [sx[i], sy[i], sz[i]],
            );
        }
        Ok(set)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fluid, a wall and a body particle.
    fn sample() -> ParticleSet {
        let mut s = ParticleSet {
            dimension: 3,
            dp: 0.01,
            h: 0.026,
            ..Default::default()
        };
        s.push(
            [0.1, 0.2, -0.3],
            [3.5, 0.0, 0.0],
            1000.3,
            0.001,
            ParticleKind::Fluid,
            NO_BODY,
            [0.0; 3],
            [0.1, 0.2, -0.3],
        );
        s.push(
            [0.1, 0.2, -2.005],
            [0.0; 3],
            1019.0,
            0.001,
            ParticleKind::Wall,
            NO_BODY,
            [0.0, 0.0, 1.0],
            [0.1, 0.2, -2.0],
        );
        s.push(
            [1.0, 0.0, 0.0],
            [0.0; 3],
            1000.0,
            0.001,
            ParticleKind::Body,
            0,
            [0.0, 0.0, -1.0],
            [1.0, 0.0, -0.005],
        );
        s
    }

    #[test]
    fn bin_and_csv_twins_round_trip() {
        let s = sample();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("particles.bin");
        s.write_bin(&p).unwrap();
        assert_eq!(ParticleSet::read(&p).unwrap(), s);
        let c = dir.path().join("particles.csv");
        let mut f = std::fs::File::create(&c).unwrap();
        s.write_csv(&mut f).unwrap();
        drop(f);
        assert_eq!(ParticleSet::read(&c).unwrap(), s);
    }

    #[test]
    fn check_refuses_bad_normals_shared_positions_and_non_finite_values() {
        // Particle 1 is the wall particle.
        let s = sample();
        assert!(s.check().is_ok());
        let refused = |t: &ParticleSet, needle: &str| {
            let e = t.check().unwrap_err();
            assert!(e.contains(needle), "{e}");
        };
        let mut t = s.clone();
        t.normal[1] = [0.0; 3];
        refused(&t, "unit normal");
        let mut t = s.clone();
        t.normal[1] = [0.0, 0.0, 0.5];
        refused(&t, "unit normal");
        let mut t = s.clone();
        t.position[1] = t.position[0];
        refused(&t, "are both at");
        let mut t = s.clone();
        t.velocity[0][1] = f64::NAN;
        refused(&t, "velocity");
        let mut t = s.clone();
        t.surface[1][2] = f64::INFINITY;
        refused(&t, "surface point");
    }

    #[test]
    fn a_particle_csv_without_rows_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let c = dir.path().join("particles.csv");
        std::fs::write(&c, format!("{}\n", CSV_HEADER.join(","))).unwrap();
        let e = ParticleSet::read(&c).unwrap_err().to_string();
        assert!(e.contains("no particles"), "{e}");
    }
}
