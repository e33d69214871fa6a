//! Body time series (docs/formats.md, "body_<name>.csv"): written by `sph`, one file per body,
//! read by `motion`. Positions are those of the centre of gravity; angles follow
//! docs/conventions.md (pitch bow up positive, radians).

use crate::csvio::{CsvError, Table};
use std::path::Path;

/// The contract's columns, in the order `sph` writes them.
pub const COLUMNS: [&str; 19] = [
    "time_s",
    "x_m",
    "y_m",
    "z_m",
    "roll_rad",
    "pitch_rad",
    "yaw_rad",
    "vx_m_s",
    "vy_m_s",
    "vz_m_s",
    "wx_rad_s",
    "wy_rad_s",
    "wz_rad_s",
    "fx_n",
    "fy_n",
    "fz_n",
    "mx_nm",
    "my_nm",
    "mz_nm",
];

/// One sample of a body's state and of the fluid's force and moment on it (about the CG).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodySample {
    pub time: f64,
    pub position: [f64; 3],
    /// roll, pitch, yaw.
    pub rotation: [f64; 3],
    pub velocity: [f64; 3],
    pub angular_velocity: [f64; 3],
    pub force: [f64; 3],
    pub moment: [f64; 3],
}

impl BodySample {
    pub fn values(&self) -> [f64; 19] {
        let mut v = [0.0; 19];
        v[0] = self.time;
        for (k, part) in [
            self.position,
            self.rotation,
            self.velocity,
            self.angular_velocity,
            self.force,
            self.moment,
        ]
        .iter()
        .enumerate()
        {
            v[1 + 3 * k..4 + 3 * k].copy_from_slice(part);
        }
        v
    }
}

/// Writes a whole series atomically.
pub fn write(path: &Path, samples: &[BodySample]) -> std::io::Result<()> {
    crate::atomic::write_atomic(path, |w| {
        writeln!(w, "{}", COLUMNS.join(","))?;
        for s in samples {
            crate::csvio::write_row(w, &s.values())?;
        }
        Ok(())
    })
}

/// The columns `motion` needs from a body series: time, CG height and pitch. Other columns of
/// the contract may be absent, so a series from another program needs only these three.
#[derive(Debug, Clone, PartialEq)]
pub struct HeavePitch {
    pub path: String,
    pub time: Vec<f64>,
    pub z: Vec<f64>,
    pub pitch: Vec<f64>,
}

impl HeavePitch {
    pub fn from_table(t: &Table) -> Result<HeavePitch, CsvError> {
        Ok(HeavePitch {
            path: t.path.clone(),
            time: t.f64_column("time_s")?,
            z: t.f64_column("z_m")?,
            pitch: t.f64_column("pitch_rad")?,
        })
    }

    /// Reads a body CSV (`-` for standard input).
    pub fn read(path: &Path) -> Result<HeavePitch, CsvError> {
        HeavePitch::from_table(&Table::read(path)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_series_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("body_hull.csv");
        let s: Vec<BodySample> = (0..5)
            .map(|i| BodySample {
                time: i as f64 * 0.1,
                position: [1.0, 0.0, 0.1 * i as f64],
                rotation: [0.0, -0.01 * i as f64, 0.0],
                ..Default::default()
            })
            .collect();
        write(&p, &s).unwrap();
        let hp = HeavePitch::read(&p).unwrap();
        assert_eq!(hp.time, vec![0.0, 0.1, 0.2, 0.30000000000000004, 0.4]);
        assert_eq!(hp.pitch[2], -0.02);
        let t = Table::read(&p).unwrap();
        assert_eq!(t.header, COLUMNS.to_vec());
    }
}
