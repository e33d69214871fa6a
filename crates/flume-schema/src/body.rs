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

/// A prescribed motion (`[[body]] motion`): the CG position and attitude at increasing times,
/// interpolated linearly between samples; held at the last sample after it.
#[derive(Debug, Clone, PartialEq)]
pub struct PrescribedMotion {
    pub time: Vec<f64>,
    pub position: Vec<[f64; 3]>,
    pub rotation: Vec<[f64; 3]>,
}

impl PrescribedMotion {
    /// Reads the CSV, refusing non-finite values (by the CSV reader), fewer than two samples,
    /// times that do not increase, and gaps (a step over 5 times the median step).
    pub fn read(path: &Path) -> Result<PrescribedMotion, CsvError> {
        let t = Table::read(path)?;
        let col = |c: &str| t.f64_column(c);
        let time = col("time_s")?;
        let cols: Vec<Vec<f64>> = COLUMNS[1..7]
            .iter()
            .map(|c| col(c))
            .collect::<Result<_, _>>()?;
        let row_err = |i: usize, message: String| CsvError::Row {
            path: t.path.clone(),
            line: t.line_of(i),
            message,
        };
        if time.len() < 2 {
            return Err(row_err(
                0,
                "a prescribed motion needs at least two samples".into(),
            ));
        }
        if let Some(i) = (1..time.len()).find(|&i| !(time[i] > time[i - 1])) {
            return Err(row_err(
                i,
                format!(
                    "time {} s does not increase (after {} s)",
                    time[i],
                    time[i - 1]
                ),
            ));
        }
        let mut steps: Vec<f64> = time.windows(2).map(|w| w[1] - w[0]).collect();
        steps.sort_by(f64::total_cmp);
        let median = steps[steps.len() / 2];
        if let Some(i) = (1..time.len()).find(|&i| time[i] - time[i - 1] > 5.0 * median) {
            return Err(row_err(
                i,
                format!(
                    "a gap of {} s in the prescribed motion (median step {median} s)",
                    time[i] - time[i - 1]
                ),
            ));
        }
        let at = |k: usize, i: usize| cols[k][i];
        Ok(PrescribedMotion {
            position: (0..time.len())
                .map(|i| [at(0, i), at(1, i), at(2, i)])
                .collect(),
            rotation: (0..time.len())
                .map(|i| [at(3, i), at(4, i), at(5, i)])
                .collect(),
            time,
        })
    }

    /// Position, attitude (Euler angles), velocity and Euler-angle rates at time t: linear
    /// interpolation, the rates the slopes of the segment (so exact for the angle of a rotation
    /// about one axis); before the first sample the first, after the last the last, at rest.
    pub fn at(&self, t: f64) -> ([f64; 3], [f64; 3], [f64; 3], [f64; 3]) {
        let n = self.time.len();
        if t <= self.time[0] {
            return (self.position[0], self.rotation[0], [0.0; 3], [0.0; 3]);
        }
        if t >= self.time[n - 1] {
            return (
                self.position[n - 1],
                self.rotation[n - 1],
                [0.0; 3],
                [0.0; 3],
            );
        }
        let j = self.time.partition_point(|&x| x <= t);
        let i = j - 1;
        let span = self.time[j] - self.time[i];
        let f = (t - self.time[i]) / span;
        let lerp = |a: [f64; 3], b: [f64; 3]| std::array::from_fn(|k| a[k] + f * (b[k] - a[k]));
        let rate = |a: [f64; 3], b: [f64; 3]| std::array::from_fn(|k| (b[k] - a[k]) / span);
        let (p, r) = (&self.position, &self.rotation);
        (
            lerp(p[i], p[j]),
            lerp(r[i], r[j]),
            rate(p[i], p[j]),
            rate(r[i], r[j]),
        )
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

    #[test]
    fn a_prescribed_motion_refuses_gaps_nan_and_disorder() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.csv");
        let head = "time_s,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n";
        let refused = |rows: &str, needle: &str| {
            std::fs::write(&p, format!("{head}{rows}")).unwrap();
            let e = PrescribedMotion::read(&p).unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        };
        refused("0,0,0,0,0,0,0\n0.1,0,0,NaN,0,0,0\n", "NaN");
        refused(
            "0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0\n0.1,0,0,0,0,0,0\n",
            "does not increase",
        );
        refused(
            "0,0,0,0,0,0,0\n0.1,0,0,0,0,0,0\n0.2,0,0,0,0,0,0\n1.5,0,0,0,0,0,0\n",
            "a gap",
        );
        refused("0,0,0,0,0,0,0\n", "at least two");
        std::fs::write(&p, format!("{head}0,0,0,1,0,0,0\n1,0,0,3,0,0.5,0\n")).unwrap();
        let m = PrescribedMotion::read(&p).unwrap();
        let (pos, rot, v, w) = m.at(0.25);
        assert_eq!((pos[2], rot[1], v[2], w[1]), (1.5, 0.125, 2.0, 0.5));
        assert_eq!(m.at(7.0).0[2], 3.0, "held after the last sample");
    }
}
