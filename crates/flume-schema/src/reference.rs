//! The validation paper's tables (Capasso et al. 2023), kept in `cases/reference/` with their
//! provenance (cases/reference/README.md) and compiled in, so no stage needs the files at run time.

use crate::csvio::{CsvError, Table};

pub const HULL_CSV: &str = include_str!("../../../cases/reference/c2s_hull.csv");
pub const WAVE_CASES_CSV: &str = include_str!("../../../cases/reference/wave_cases.csv");
pub const RAO_TABLE4_CSV: &str = include_str!("../../../cases/reference/rao_table4.csv");
pub const ROLL_DECAY_CSV: &str = include_str!("../../../cases/reference/roll_decay.csv");
pub const DAMBREAK_CSV: &str =
    include_str!("../../../cases/reference/dambreak_martin_moyce_1952.csv");

/// Table 1: C2s hull quantity by name (`length_waterline`, `mass`, ...).
pub fn hull(quantity: &str) -> Option<f64> {
    let t = Table::parse(HULL_CSV, "c2s_hull.csv").ok()?;
    let names = t.str_column("quantity").ok()?;
    let values = t.f64_column("value").ok()?;
    names.iter().position(|n| n == quantity).map(|i| values[i])
}

/// Table 2: one regular head-wave condition.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveCase {
    pub case: u32,
    pub omega_gen: f64,
    pub kappa: f64,
    pub lambda_over_lwl: f64,
    pub height: f64,
    /// As printed; case 4's is inconsistent with kappa H / 2 (reference README, item 3).
    pub steepness_listed: f64,
    pub depth: f64,
    pub towing_speed: f64,
}

pub fn wave_cases() -> Result<Vec<WaveCase>, CsvError> {
    let t = Table::parse(WAVE_CASES_CSV, "wave_cases.csv")?;
    let c = |n| t.f64_column(n);
    let (case, om, k, l, h, s, d, u) = (
        c("case")?,
        c("omega_gen_rad_s")?,
        c("kappa_1_m")?,
        c("lambda_over_lwl")?,
        c("wave_height_H_m")?,
        c("steepness_listed")?,
        c("water_depth_m")?,
        c("towing_speed_m_s")?,
    );
    Ok((0..case.len())
        .map(|i| WaveCase {
            case: case[i] as u32,
            omega_gen: om[i],
            kappa: k[i],
            lambda_over_lwl: l[i],
            height: h[i],
            steepness_listed: s[i],
            depth: d[i],
            towing_speed: u[i],
        })
        .collect())
}

/// A percentage error as printed in Table 4: a value, or "<1.0" (magnitude below 1 %).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ErrPct {
    Value(f64),
    Below(f64),
}

impl ErrPct {
    pub fn parse(s: &str) -> Option<ErrPct> {
        match s.strip_prefix('<') {
            Some(rest) => rest.trim().parse().ok().map(ErrPct::Below),
            None => s.trim().parse().ok().map(ErrPct::Value),
        }
    }
}

impl std::fmt::Display for ErrPct {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ErrPct::Value(v) => write!(f, "{v:.1}"),
            ErrPct::Below(v) => write!(f, "<{v:.1}"),
        }
    }
}

/// Table 4: experimental RAO and the errors of STAR-CCM+ and of the paper's SPH.
#[derive(Debug, Clone, PartialEq)]
pub struct RaoRow {
    pub case: u32,
    pub lambda_over_lwl: f64,
    pub exp_heave: f64,
    pub star_heave_err: ErrPct,
    pub sph_heave_err: ErrPct,
    pub exp_pitch: f64,
    pub star_pitch_err: ErrPct,
    pub sph_pitch_err: ErrPct,
}

pub fn rao_table4() -> Result<Vec<RaoRow>, CsvError> {
    let t = Table::parse(RAO_TABLE4_CSV, "rao_table4.csv")?;
    let f = |n| t.f64_column(n);
    let e = |n: &str| -> Result<Vec<ErrPct>, CsvError> {
        let col = t.str_column(n)?;
        col.iter()
            .enumerate()
            .map(|(i, s)| {
                ErrPct::parse(s).ok_or_else(|| CsvError::BadNumber {
                    path: t.path.clone(),
                    line: t.line_of(i),
                    column: n.to_string(),
                    value: s.clone(),
                })
            })
            .collect()
    };
    let (case, l, eh, sh, ph, ep, sp, pp) = (
        f("case")?,
        f("lambda_over_lwl")?,
        f("exp_heave_rao")?,
        e("star_heave_err_pct")?,
        e("sph_heave_err_pct")?,
        f("exp_pitch_rao")?,
        e("star_pitch_err_pct")?,
        e("sph_pitch_err_pct")?,
    );
    Ok((0..case.len())
        .map(|i| RaoRow {
            case: case[i] as u32,
            lambda_over_lwl: l[i],
            exp_heave: eh[i],
            star_heave_err: sh[i],
            sph_heave_err: ph[i],
            exp_pitch: ep[i],
            star_pitch_err: sp[i],
            sph_pitch_err: pp[i],
        })
        .collect())
}

/// One damping ratio of the C2s roll decay (Section 5.1).
#[derive(Debug, Clone, PartialEq)]
pub struct RollDecay {
    /// "experiment" or the code ("DualSPHysics").
    pub source: String,
    /// The SPH resolution; None for the experiment.
    pub dp: Option<f64>,
    pub damping_ratio: f64,
}

/// Section 5.1: the roll damping ratio over the first three oscillations, the experiment's
/// first.
pub fn roll_decay() -> Result<Vec<RollDecay>, CsvError> {
    let t = Table::parse(ROLL_DECAY_CSV, "roll_decay.csv")?;
    let s = t.str_column("source")?;
    let dp = t.f64_column_opt("dp_m")?;
    let z = t.f64_column("damping_ratio")?;
    Ok((0..s.len())
        .map(|i| RollDecay {
            source: s[i].clone(),
            dp: dp[i],
            damping_ratio: z[i],
        })
        .collect())
}

/// Martin and Moyce (1952) surge front: (series, t_star, z_star) rows.
pub fn dambreak() -> Result<Vec<(String, f64, f64)>, CsvError> {
    let t = Table::parse(DAMBREAK_CSV, "dambreak_martin_moyce_1952.csv")?;
    let s = t.str_column("series")?;
    let ts = t.f64_column("t_star")?;
    let zs = t.f64_column("z_star")?;
    Ok((0..s.len()).map(|i| (s[i].clone(), ts[i], zs[i])).collect())
}

/// Martin and Moyce's surge front z* at t*, linearly interpolated in one series
/// ("a2.25in", the larger column, less affected by surface tension; or "a1.125in"); None
/// outside the series' time range.
pub fn martin_moyce_z_star(series: &str, t_star: f64) -> Option<f64> {
    let pts: Vec<(f64, f64)> = dambreak()
        .ok()?
        .into_iter()
        .filter(|r| r.0 == series)
        .map(|r| (r.1, r.2))
        .collect();
    // The front starts at z* = 1 at t* = 0 (the column's own width).
    let mut all = vec![(0.0, 1.0)];
    all.extend(pts);
    let last = all.last()?.0;
    if !(0.0..=last).contains(&t_star) {
        return None;
    }
    let j = all
        .partition_point(|p| p.0 <= t_star)
        .min(all.len() - 1)
        .max(1);
    let (a, b) = (all[j - 1], all[j]);
    Some(a.1 + (b.1 - a.1) * (t_star - a.0) / (b.0 - a.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_parse() {
        assert_eq!(hull("mass"), Some(20.91));
        let w = wave_cases().unwrap();
        assert_eq!(w.len(), 5);
        let r = rao_table4().unwrap();
        assert_eq!(r[0].star_heave_err, ErrPct::Below(1.0));
        assert_eq!(r[3].sph_pitch_err, ErrPct::Value(6.1));
        assert!(dambreak().unwrap().len() > 20);
        let r = roll_decay().unwrap();
        assert_eq!((r[0].source.as_str(), r[0].dp), ("experiment", None));
        assert_eq!((r[2].dp, r[2].damping_ratio), (Some(0.0075), 0.074));
        assert_eq!(martin_moyce_z_star("a2.25in", 0.0), Some(1.0));
        assert!((martin_moyce_z_star("a2.25in", 1.219).unwrap() - 1.474).abs() < 1e-12);
        assert_eq!(martin_moyce_z_star("a2.25in", 20.0), None);
    }
}
