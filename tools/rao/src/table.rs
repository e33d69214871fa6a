//! RAO rows: from a run folder's wave.csv, motion.csv and run.csv to RAO, error against the
//! experiment and the paper's errors side by side.

use anyhow::{Context, Result};
use flume_schema::csvio::{Quantities, Table};
use flume_schema::reference::{self, ErrPct, RaoRow};
use std::path::Path;

/// Which amplitude the RAO uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Amplitude {
    /// First-harmonic amplitude at the encounter frequency (least squares).
    FirstHarmonic,
    /// Mean half peak-to-trough height per period (the paper's averaging).
    HalfPeakToTrough,
}

impl Amplitude {
    pub fn suffix(self) -> (&'static str, &'static str) {
        match self {
            Amplitude::FirstHarmonic => ("heave_amplitude_m", "pitch_amplitude_rad"),
            Amplitude::HalfPeakToTrough => (
                "heave_half_peak_to_trough_m",
                "pitch_half_peak_to_trough_rad",
            ),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Amplitude::FirstHarmonic => "first_harmonic",
            Amplitude::HalfPeakToTrough => "half_peak_to_trough",
        }
    }
}

/// Cost of a run, from the solver's run log.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cost {
    pub particles: Option<f64>,
    pub steps: Option<f64>,
    pub wall_time_s: Option<f64>,
    pub particle_steps_per_s: Option<f64>,
    pub simulated_time_s: Option<f64>,
}

/// What motion reports beside the amplitudes (motion's loads.rs): phases against the wave
/// crest at the CG, vertical accelerations (g), the resistance in waves and the added
/// resistance; None where motion.csv has none (an older one, a series without forces).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Loads {
    pub heave_phase_deg: Option<f64>,
    pub pitch_phase_deg: Option<f64>,
    pub accel_cg_g: Option<f64>,
    pub accel_cg_a110_g: Option<f64>,
    pub accel_bow_g: Option<f64>,
    pub accel_bow_a110_g: Option<f64>,
    pub resistance_n: Option<f64>,
    pub added_resistance_n: Option<f64>,
    pub added_resistance_coefficient: Option<f64>,
    /// The mean trim in the wave and in the calm water before it [rad]: a planing hull's
    /// resistance follows its trim, so the added resistance is read beside the two.
    pub trim_rad: Option<f64>,
    pub trim_calm_rad: Option<f64>,
    /// How settled the window was: the largest relative departure of one period's first
    /// harmonic from the window's, heave and pitch (motion's period spread).
    pub heave_period_spread: Option<f64>,
    pub pitch_period_spread: Option<f64>,
}

impl Loads {
    /// The motion.csv quantity of each field, in the order of the table's columns.
    pub const QUANTITIES: [&'static str; 13] = [
        "heave_phase_to_wave_deg",
        "pitch_phase_to_wave_deg",
        "accel_cg_amplitude_g",
        "accel_cg_a110_g",
        "accel_bow_amplitude_g",
        "accel_bow_a110_g",
        "resistance_n",
        "added_resistance_n",
        "added_resistance_coefficient",
        "pitch_mean_rad",
        "pitch_calm_rad",
        "heave_period_spread",
        "pitch_period_spread",
    ];

    pub fn values(&self) -> [Option<f64>; 13] {
        [
            self.heave_phase_deg,
            self.pitch_phase_deg,
            self.accel_cg_g,
            self.accel_cg_a110_g,
            self.accel_bow_g,
            self.accel_bow_a110_g,
            self.resistance_n,
            self.added_resistance_n,
            self.added_resistance_coefficient,
            self.trim_rad,
            self.trim_calm_rad,
            self.heave_period_spread,
            self.pitch_period_spread,
        ]
    }

    fn read(q: &Quantities) -> Result<Loads> {
        let mut v = [None; 13];
        for (slot, name) in v.iter_mut().zip(Loads::QUANTITIES) {
            *slot = q.f64(name)?;
        }
        Ok(Loads {
            heave_phase_deg: v[0],
            pitch_phase_deg: v[1],
            accel_cg_g: v[2],
            accel_cg_a110_g: v[3],
            accel_bow_g: v[4],
            accel_bow_a110_g: v[5],
            resistance_n: v[6],
            added_resistance_n: v[7],
            added_resistance_coefficient: v[8],
            trim_rad: v[9],
            trim_calm_rad: v[10],
            heave_period_spread: v[11],
            pitch_period_spread: v[12],
        })
    }
}

/// One case of the table; None is "no result yet", never zero.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Row {
    pub case: String,
    /// Paper case number (1..5) when the case is one of Table 2.
    pub number: Option<u32>,
    pub lambda_over_lwl: Option<f64>,
    pub wave_height: Option<f64>,
    pub kappa: Option<f64>,
    pub heave_amplitude: Option<f64>,
    pub pitch_amplitude: Option<f64>,
    /// The encounter periods motion fitted the amplitudes over.
    pub periods: Option<f64>,
    pub paper: Option<RaoRow>,
    pub cost: Option<Cost>,
    pub loads: Loads,
}

impl Row {
    pub fn steepness(&self) -> Option<f64> {
        Some(self.kappa? * self.wave_height? / 2.0)
    }
    /// Heave RAO = heave amplitude / (H / 2).
    pub fn heave_rao(&self) -> Option<f64> {
        Some(self.heave_amplitude? / (self.wave_height? / 2.0))
    }
    /// Pitch RAO = pitch amplitude [rad] / (kappa H / 2).
    pub fn pitch_rao(&self) -> Option<f64> {
        Some(self.pitch_amplitude? / self.steepness()?)
    }
    pub fn heave_err_pct(&self) -> Option<f64> {
        let e = self.paper.as_ref()?.exp_heave;
        Some(100.0 * (self.heave_rao()? - e) / e)
    }
    pub fn pitch_err_pct(&self) -> Option<f64> {
        let e = self.paper.as_ref()?.exp_pitch;
        Some(100.0 * (self.pitch_rao()? - e) / e)
    }
}

/// The paper case number of a seakeeping run folder: `case1` to `case5`, alone or followed by a
/// separator and a tag (`case4_dp0.01`, `case4-fine`). Anything else, `flume2d_case2` (a 2D
/// flume without the hull) included, is not a row of Table 4.
pub fn case_number(name: &str) -> Option<u32> {
    let rest = name.strip_prefix("case")?;
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    let tail = &rest[digits.len()..];
    if !(tail.is_empty() || tail.starts_with(['_', '-', '.'])) {
        return None;
    }
    let n: u32 = digits.parse().ok()?;
    (1..=5).contains(&n).then_some(n)
}

fn first_f64(t: &Table, col: &str) -> Option<f64> {
    t.f64_column(col).ok()?.first().copied()
}

/// Reads one run folder. A missing motion.csv or run.csv means no result (or no cost) yet.
pub fn read_run(dir: &Path, amplitude: Amplitude, cost: bool) -> Result<Row> {
    let wave_path = dir.join("wave.csv");
    let wave = if wave_path.exists() {
        Some(Table::read(&wave_path).with_context(|| format!("reading {}", wave_path.display()))?)
    } else {
        None
    };
    let dir_name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let case = wave
        .as_ref()
        .and_then(|w| w.str_column("case").ok()?.first().cloned())
        .filter(|c| !c.is_empty())
        .unwrap_or(dir_name);
    let mut row = Row {
        number: case_number(&case),
        case,
        ..Default::default()
    };
    if let Some(w) = &wave {
        row.wave_height = first_f64(w, "wave_height_m");
        row.kappa = first_f64(w, "kappa_1_m");
        let lwl = reference::hull("length_waterline").expect("Table 1 has L_WL");
        row.lambda_over_lwl = first_f64(w, "lambda_m").map(|l| l / lwl);
    }
    let motion_path = dir.join("motion.csv");
    if motion_path.exists() {
        let q = Quantities::read(&motion_path)?;
        let (h, p) = amplitude.suffix();
        row.heave_amplitude = q.f64(h)?;
        row.pitch_amplitude = q.f64(p)?;
        row.periods = q.f64("periods_used")?;
        row.loads = Loads::read(&q)?;
    }
    let run_path = dir.join("run.csv");
    if cost && run_path.exists() {
        let t = Table::read(&run_path)?;
        row.cost = Some(Cost {
            particles: first_f64(&t, "particles"),
            steps: first_f64(&t, "steps"),
            wall_time_s: first_f64(&t, "wall_time_s"),
            particle_steps_per_s: first_f64(&t, "particle_steps_per_s"),
            simulated_time_s: first_f64(&t, "simulated_time_s"),
        });
    }
    Ok(row)
}

/// Rows for the given runs, completed with every case of Table 4 that was not given (missing),
/// sorted by paper case and then by name; the experiment and the paper's errors attached.
pub fn assemble(mut runs: Vec<Row>) -> Result<Vec<Row>> {
    let table = reference::rao_table4()?;
    let waves = reference::wave_cases()?;
    for paper in &table {
        if !runs.iter().any(|r| r.number == Some(paper.case)) {
            runs.push(Row {
                case: format!("case{}", paper.case),
                number: Some(paper.case),
                ..Default::default()
            });
        }
    }
    for r in &mut runs {
        let Some(n) = r.number else { continue };
        r.paper = table.iter().find(|p| p.case == n).cloned();
        if let Some(w) = waves.iter().find(|w| w.case == n) {
            // A run without wave.csv still has the paper's wave.
            r.wave_height = r.wave_height.or(Some(w.height));
            r.kappa = r.kappa.or(Some(w.kappa));
        }
        if r.lambda_over_lwl.is_none() {
            r.lambda_over_lwl = r.paper.as_ref().map(|p| p.lambda_over_lwl);
        }
    }
    runs.sort_by(|a, b| {
        (a.number.unwrap_or(u32::MAX), &a.case).cmp(&(b.number.unwrap_or(u32::MAX), &b.case))
    });
    Ok(runs)
}

fn cell(v: Option<f64>) -> String {
    v.map(|v| format!("{v}")).unwrap_or_default()
}

fn err_cell(e: Option<ErrPct>) -> String {
    e.map(|e| e.to_string()).unwrap_or_default()
}

pub fn csv_header(cost: bool) -> Vec<&'static str> {
    let mut h = vec![
        "case",
        "lambda_over_lwl",
        "wave_height_m",
        "kappa_1_m",
        "steepness",
        "amplitude_kind",
        "heave_amplitude_m",
        "heave_rao",
        "exp_heave_rao",
        "heave_err_pct",
        "star_heave_err_pct",
        "paper_sph_heave_err_pct",
        "pitch_amplitude_rad",
        "pitch_rao",
        "exp_pitch_rao",
        "pitch_err_pct",
        "star_pitch_err_pct",
        "paper_sph_pitch_err_pct",
    ];
    h.extend(Loads::QUANTITIES);
    if cost {
        h.extend(["particles", "steps", "wall_time_s", "particle_steps_per_s"]);
    }
    h
}

/// CSV cells of a row, in [`csv_header`] order. Missing values are empty cells.
pub fn csv_cells(r: &Row, amplitude: Amplitude, cost: bool) -> Vec<String> {
    let p = r.paper.as_ref();
    let mut c = vec![
        r.case.clone(),
        cell(r.lambda_over_lwl),
        cell(r.wave_height),
        cell(r.kappa),
        cell(r.steepness()),
        amplitude.name().to_string(),
        cell(r.heave_amplitude),
        cell(r.heave_rao()),
        cell(p.map(|p| p.exp_heave)),
        cell(r.heave_err_pct()),
        err_cell(p.map(|p| p.star_heave_err)),
        err_cell(p.map(|p| p.sph_heave_err)),
        cell(r.pitch_amplitude),
        cell(r.pitch_rao()),
        cell(p.map(|p| p.exp_pitch)),
        cell(r.pitch_err_pct()),
        err_cell(p.map(|p| p.star_pitch_err)),
        err_cell(p.map(|p| p.sph_pitch_err)),
    ];
    c.extend(r.loads.values().map(cell));
    if cost {
        let k = r.cost.unwrap_or_default();
        c.extend([k.particles, k.steps, k.wall_time_s, k.particle_steps_per_s].map(cell));
    }
    c
}

fn fmt(v: Option<f64>, digits: usize) -> String {
    v.map(|v| format!("{v:.digits$}"))
        .unwrap_or_else(|| "—".to_string())
}

fn fmt_err(e: Option<ErrPct>) -> String {
    e.map(|e| e.to_string()).unwrap_or_else(|| "—".to_string())
}

/// The Markdown table: this project's RAO and error beside the experiment and the paper's errors.
pub fn markdown(rows: &[Row], amplitude: Amplitude, cost: bool) -> String {
    let mut s = String::new();
    s += &format!(
        "RAO from the {} amplitude; errors e = (RAO - RAO_exp) / RAO_exp in %. \"—\" = no result yet.\n\n",
        amplitude.name().replace('_', " ")
    );
    let mut head = vec![
        "case",
        "λ/L_WL",
        "heave RAO exp",
        "heave RAO",
        "e heave",
        "e STAR",
        "e paper SPH",
        "pitch RAO exp",
        "pitch RAO",
        "e pitch",
        "e STAR",
        "e paper SPH",
    ];
    if cost {
        head.extend(["particles", "steps", "wall time [s]", "particle-steps/s"]);
    }
    s += &format!("| {} |\n", head.join(" | "));
    s += &format!("|{}\n", " --- |".repeat(head.len()));
    for r in rows {
        let p = r.paper.as_ref();
        let mut c = vec![
            r.case.clone(),
            fmt(r.lambda_over_lwl, 2),
            fmt(p.map(|p| p.exp_heave), 2),
            fmt(r.heave_rao(), 3),
            fmt(r.heave_err_pct(), 1),
            fmt_err(p.map(|p| p.star_heave_err)),
            fmt_err(p.map(|p| p.sph_heave_err)),
            fmt(p.map(|p| p.exp_pitch), 2),
            fmt(r.pitch_rao(), 3),
            fmt(r.pitch_err_pct(), 1),
            fmt_err(p.map(|p| p.star_pitch_err)),
            fmt_err(p.map(|p| p.sph_pitch_err)),
        ];
        if cost {
            let k = r.cost.unwrap_or_default();
            c.extend([
                fmt(k.particles, 0),
                fmt(k.steps, 0),
                fmt(k.wall_time_s, 1),
                k.particle_steps_per_s
                    .map(|v| format!("{v:.3e}"))
                    .unwrap_or_else(|| "—".into()),
            ]);
        }
        s += &format!("| {} |\n", c.join(" | "));
    }
    s += "\nPhases of heave and pitch after the wave's crest at the CG (the linear theory's wave \
          there); vertical accelerations (gravity excluded) at the CG and the bow, first \
          harmonic and the mean of the highest tenth of the peaks; the resistance in waves and \
          the added resistance over calm water, C_AW = R_AW / (rho g (H/2)^2 B^2 / L), beside \
          the mean trim in the wave and in the calm water before it (a planing hull's \
          resistance follows its trim, about W tan(trim)); how settled each fit was, the largest \
          departure of one encounter period's first harmonic from the window's (motion warns \
          above its --settle-tol, 5 %). The experiment's are not in the paper.\n\n";
    // Each column's title, digits and unit factor, in Loads::values order: the trims in
    // degrees, as the phases are, the spreads in %.
    let deg = 180.0 / std::f64::consts::PI;
    let columns: [(&str, usize, f64); Loads::QUANTITIES.len()] = [
        ("heave lag [deg]", 1, 1.0),
        ("pitch lag [deg]", 1, 1.0),
        ("a CG [g]", 3, 1.0),
        ("a CG 1/10 [g]", 3, 1.0),
        ("a bow [g]", 3, 1.0),
        ("a bow 1/10 [g]", 3, 1.0),
        ("R [N]", 2, 1.0),
        ("R_AW [N]", 2, 1.0),
        ("C_AW", 3, 1.0),
        ("trim [deg]", 2, deg),
        ("calm trim [deg]", 2, deg),
        ("heave spread [%]", 2, 100.0),
        ("pitch spread [%]", 2, 100.0),
    ];
    let head: Vec<&str> = std::iter::once("case")
        .chain(columns.iter().map(|c| c.0))
        .collect();
    s += &format!("| {} |\n", head.join(" | "));
    s += &format!("|{}\n", " --- |".repeat(head.len()));
    for r in rows {
        let cells: Vec<String> = std::iter::once(r.case.clone())
            .chain(
                r.loads
                    .values()
                    .iter()
                    .zip(&columns)
                    .map(|(v, &(_, d, unit))| fmt(v.map(|v| v * unit), d)),
            )
            .collect();
        s += &format!("| {} |\n", cells.join(" | "));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::case_number;

    #[test]
    fn only_the_seakeeping_cases_are_table_4_rows() {
        assert_eq!(case_number("case4"), Some(4));
        assert_eq!(case_number("case1_dp0.01"), Some(1));
        assert_eq!(case_number("case5-fine"), Some(5));
        for other in [
            "flume2d_case2",
            "case6",
            "case",
            "case42",
            "mycase3",
            "case3x",
            "dambreak2d",
        ] {
            assert_eq!(case_number(other), None, "{other}");
        }
    }
}
