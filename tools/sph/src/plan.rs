//! `sph plan`: what a run will cost, before it starts: the particles (built as gencase builds
//! them), the memory, the steps and the wall time at this machine's measured speed, and the
//! rules of thumb a resolution should keep (docs/performance.md, "The near field and planning a
//! run").
//!
//! The speed comes from `sph bench --save` (make bench writes `runs/machine.csv`): particle-steps
//! per second of the benchmark scene for each dimension, wall method and coefh, interpolated
//! linearly in coefh. A case's own effects (open boundaries, relaxation zones, gauges, a body)
//! cost more than the bench's bare dam break: the measured ratio of real runs to the bench
//! (`RUN_OVER_BENCH` in 3D, `RUN_OVER_BENCH_2D` in 2D) is applied, and `--calibrate RUN`
//! measures it again from a finished run.
//! Steps: dt = cfl h / c0 (the acoustic bound the solver's step is set by in these scenes, see
//! solver.rs), so steps = end / dt; a body held in a current steps shorter, by the measured
//! `BODY_IN_CURRENT_DT`.

use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::case::{BoundaryMethod, Integrator};
use flume_schema::csvio::Table;
use flume_schema::particles::ParticleKind;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Real 3D runs' particle-steps/s over the bench's at the same coefh and walls: measured on the
/// near-field flume checks (docs/performance.md, "The near field and planning a run").
pub const RUN_OVER_BENCH: f64 = 0.64;

/// A 3D Verlet run's particle-steps/s over the Symplectic's on the same case and machine (one
/// force evaluation a step instead of two, and one pass of the effects and of the integration):
/// case 3's near field at dp 0.037 m, 0.1 s of its wave from calm water, interleaved S V S V
/// alone on two threads, 121.0 / 76.3 s against 39.3 / 40.2 s (the full runs' calm water: 3.91e5
/// against 7.98e5, 2.04): 1.9 (docs/performance.md, "The Verlet integrator").
pub const VERLET_OVER_SYMPLECTIC: f64 = 1.9;

/// The same in 2D, where the pair loop is less of the step: case 5's 2D twin at dp 0.0156 m,
/// 1 s from rest, 42.1 / 43.9 s against 28.3 / 26.5 s: 1.55.
pub const VERLET_OVER_SYMPLECTIC_2D: f64 = 1.55;

/// The same for 2D runs: the 2D wave-current flume at dp 0.01 m, coefh 1.5, on two threads alone
/// (case 4, 105 000 particles: 2.11e6 particle-steps/s; case 3, 156 000: 2.00e6) over `sph bench
/// --dimension 2 --walls mdbc` at coefh 1.5 on the same two threads (2.245e6, 2026-12-24): 0.94
/// and 0.89 (docs/performance.md, "Planning a 2D run").
pub const RUN_OVER_BENCH_2D: f64 = 0.9;

/// A body in a current (the hull in the near field) steps at this fraction of cfl h / c0 over a
/// run: the flow past the held body raises the viscous term of the step's bound (solver.rs,
/// `time_step`: h / (c0 + max mu)) by about U0. Measured as the mean dt of whole runs (calm water
/// and wave) of the preview's case 1 at dp 0.05 m, U0 3.5 m/s: 0.915, 0.905 and 0.887 at coefh
/// 0.8, 1.0 and 1.2 (their calm water alone 0.909, 0.899, 0.889), where a body in still water
/// (the roll decays at dp 0.03 and 0.04 m) steps at 0.971 and 0.979 and the 2D flume without a
/// body within 0.3 % of cfl h / c0 (docs/performance.md, "The step of a hull in the current").
pub const BODY_IN_CURRENT_DT: f64 = 0.90;

/// Two levels: what a level buffer particle's coupling costs a step (its interpolation from the
/// other level's fluid, the exchange's dry test and far-side nodes), in particle-steps of the
/// pair loop and the rest: the preview's case-1 near field with a fine box at 0.025 m spent 44 %
/// of its step in the coupling with 13 576 of its 59 595 particles in the buffers, so (0.44 /
/// 0.56) x 59 595 / 13 576 = 3.45 (docs/performance.md, "Two resolutions").
pub const LEVEL_BUFFER_COST: f64 = 3.45;

/// sph plan: particles, memory, steps and wall time of a case before it runs.
///
/// Builds the case's particles as gencase would (bodies included), takes the time step from
/// cfl h / c0 and the speed from this machine's benchmark (--speed, written by make bench: 3D
/// or 2D as the case is, scaled from the bench's threads to --threads), and prints the particles
/// by kind, the bytes they will take, the steps, the expected wall time, H/dp
/// of the wave and the particles across the hull's draft and beam; it warns where a rule of thumb
/// is broken (H/dp under 4, a draft under 5 dp). --calibrate RUN compares the estimate with a
/// finished run's run.csv. A case with [refine] counts both levels, takes the fine level's step
/// (both step with it, or the coarse level once every [refine] time_step_ratio of them) and its
/// dp across the hull; H/dp is the coarse level's, where the wave comes in.
///
/// Example:
///   sph plan runs/flume_check/cases/case3_nohull.toml
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct PlanArgs {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Override the case's dp [m].
    #[arg(long)]
    pub dp: Option<f64>,
    /// Override the case's coefh.
    #[arg(long)]
    pub coefh: Option<f64>,
    /// This machine's measured speed (sph bench --save; make bench).
    #[arg(long, default_value = "runs/machine.csv")]
    pub speed: PathBuf,
    /// A finished run of this case: print its cost beside the estimate.
    #[arg(long, conflicts_with = "from_calm")]
    pub calibrate: Option<PathBuf>,
    /// The threads the run will have (default: this process's, RAYON_NUM_THREADS or the
    /// cores); the bench's speed is scaled from its threads to these, linearly (the 2D flume:
    /// 1.07-1.14e6 particle-steps/s on one thread, 2.00-2.11e6 on two).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub threads: Option<u64>,
    /// The case runs from a calm-water checkpoint (sph --start-from, make rao-all): count only
    /// the time from just before its wave starts ([wave] start less 0.01 s, gencase
    /// near-field's calm.toml) to its end. A case that ends before its wave starts (the calm
    /// water itself) is counted whole.
    #[arg(long)]
    pub from_calm: bool,
    /// Override the case's time.integrator, as sph --integrator does.
    #[arg(long, value_name = "NAME")]
    pub integrator: Option<flume_schema::case::Integrator>,
}

/// One row of machine.csv.
#[derive(Debug, Clone, PartialEq)]
pub struct Speed {
    pub walls: String,
    pub coefh: f64,
    pub particles: usize,
    pub particle_steps_per_s: f64,
    pub bytes_per_particle: f64,
    pub date: String,
    /// 2 or 3 (a file written before the 2D bench has no such column: its rows are 3D).
    pub dimension: u8,
    /// The threads the bench ran on (None in a file written before it kept them).
    pub threads: Option<usize>,
}

/// machine.csv's columns, as `sph bench --save` writes them.
pub const SPEED_HEADER: [&str; 8] = [
    "walls",
    "coefh",
    "particles",
    "particle_steps_per_s",
    "bytes_per_particle",
    "date",
    "dimension",
    "threads",
];

impl Speed {
    /// The row's cells in [`SPEED_HEADER`]'s order.
    pub fn cells(&self) -> Vec<String> {
        vec![
            self.walls.clone(),
            format!("{}", self.coefh),
            self.particles.to_string(),
            format!("{:.1}", self.particle_steps_per_s),
            format!("{:.1}", self.bytes_per_particle),
            self.date.clone(),
            self.dimension.to_string(),
            self.threads.map_or(String::new(), |n| n.to_string()),
        ]
    }
}

/// machine.csv's rows. The `dimension` and `threads` columns came later: a file without them
/// has 3D rows of unknown threads.
pub fn read_speeds(path: &Path) -> Result<Vec<Speed>> {
    let t = Table::read(path)?;
    let walls = t.str_column("walls")?;
    let coefh = t.f64_column("coefh")?;
    let particles = t.f64_column("particles")?;
    let ps = t.f64_column("particle_steps_per_s")?;
    let bytes = t.f64_column("bytes_per_particle")?;
    let date = t.str_column("date")?;
    let dimension = if t.has_column("dimension") {
        t.f64_column("dimension")?
    } else {
        vec![3.0; walls.len()]
    };
    let threads = if t.has_column("threads") {
        t.f64_column_opt("threads")?
    } else {
        vec![None; walls.len()]
    };
    for i in 0..walls.len() {
        if dimension[i] != 2.0 && dimension[i] != 3.0 {
            bail!(
                "{}:{}: dimension {} (2 or 3)",
                path.display(),
                t.line_of(i),
                dimension[i]
            );
        }
        if let Some(n) = threads[i].filter(|&n| n < 1.0 || n.fract() != 0.0) {
            bail!(
                "{}:{}: threads {n} (a whole number from 1)",
                path.display(),
                t.line_of(i)
            );
        }
    }
    Ok((0..walls.len())
        .map(|i| Speed {
            walls: walls[i].clone(),
            coefh: coefh[i],
            particles: particles[i] as usize,
            particle_steps_per_s: ps[i],
            bytes_per_particle: bytes[i],
            date: date[i].clone(),
            dimension: dimension[i] as u8,
            threads: threads[i].map(|n| n as usize),
        })
        .collect())
}

/// The bench's speed (and bytes per particle) in `dimension` for `walls` at `coefh`: linear
/// between the measured coefh, the nearest end outside them.
pub fn speed_at(speeds: &[Speed], dimension: u8, walls: &str, coefh: f64) -> Option<(f64, f64)> {
    let mut v: Vec<&Speed> = speeds
        .iter()
        .filter(|s| s.dimension == dimension && s.walls == walls)
        .collect();
    v.sort_by(|a, b| a.coefh.total_cmp(&b.coefh));
    let (first, last) = (v.first()?, v.last()?);
    if coefh <= first.coefh {
        return Some((first.particle_steps_per_s, first.bytes_per_particle));
    }
    if coefh >= last.coefh {
        return Some((last.particle_steps_per_s, last.bytes_per_particle));
    }
    let k = v.windows(2).position(|w| coefh <= w[1].coefh)?;
    let (a, b) = (v[k], v[k + 1]);
    let s = (coefh - a.coefh) / (b.coefh - a.coefh);
    Some((
        a.particle_steps_per_s + s * (b.particle_steps_per_s - a.particle_steps_per_s),
        a.bytes_per_particle + s * (b.bytes_per_particle - a.bytes_per_particle),
    ))
}

/// What a run will cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub rows: Vec<(String, String)>,
    pub warnings: Vec<String>,
    pub particles: usize,
    pub steps: f64,
    /// Expected wall time [s], where the machine's speed is known.
    pub wall_time: Option<f64>,
    /// Expected peak memory [bytes]: the bench's bytes a particle times the particles.
    pub memory: Option<f64>,
}

/// The plan of `case` run from `from` [s] (0, or a calm-water checkpoint's time) to its end on
/// `threads` threads.
pub fn plan(case: &Case, speeds: Option<&[Speed]>, from: f64, threads: usize) -> Result<Plan> {
    case.check_bodies()?;
    let surfaces = (0..case.body.len())
        .map(|i| gencase::load_body(case, i, false, None, None))
        .collect::<Result<Vec<_>>>()?;
    // Two levels (`[refine]`): both counted, the step the fine level's (they step together), the
    // hull's draft and beam in the fine dp (the bodies are the fine level's).
    let (mut all, fine) = if case.refine.is_some() {
        let (c, f) = gencase::refine::split(case, &surfaces, Default::default())?;
        (c.particles, Some(f.particles))
    } else {
        (gencase::scene::build(case, &surfaces)?.particles, None)
    };
    if let Some(f) = &fine {
        all.append(f);
    }
    let set = &all;
    let n = set.len();
    let dp = case.resolution.dp;
    let fine_case = gencase::refine::fine_case(case);
    let (body_dp, h) = (fine_case.resolution.dp, fine_case.h());
    let in_current = !case.body.is_empty() && case.current_u0() > 0.0;
    let flow = if in_current { BODY_IN_CURRENT_DT } else { 1.0 };
    let dt = flow * case.time.cfl * h / case.c0();
    let simulated = ((case.time.end - from) * 1e9).round() / 1e9;
    let steps = (simulated / dt).ceil();
    // Multiple time stepping (`[refine] time_step_ratio` n): the coarse level steps once every n
    // fine steps, and the coupling runs once a coarse step.
    let substeps = case.refine.as_ref().map_or(1, |r| r.time_step_ratio.max(1)) as f64;
    let coarse_n = n - fine.as_ref().map_or(0, |f| f.len());
    let work = (n - coarse_n) as f64 * steps + coarse_n as f64 * steps / substeps;
    let mut rows: Vec<(String, String)> = vec![
        ("case".into(), case.name.clone()),
        ("dimension".into(), case.dimension.to_string()),
        ("dp_m".into(), format!("{dp}")),
        ("coefh".into(), format!("{}", case.resolution.coefh)),
        ("h_m".into(), format!("{:.5}", case.h())),
        ("particles".into(), n.to_string()),
    ];
    for (kind, name) in [
        (ParticleKind::Fluid, "fluid"),
        (ParticleKind::Wall, "wall"),
        (ParticleKind::Body, "body"),
        (ParticleKind::InletBuffer, "inlet"),
        (ParticleKind::OutletBuffer, "outlet"),
        (ParticleKind::LevelBuffer, "level_buffer"),
    ] {
        rows.push((format!("particles_{name}"), set.count(kind).to_string()));
    }
    if let Some(f) = &fine {
        rows.push(("fine_dp_m".into(), format!("{body_dp}")));
        rows.push(("fine_h_m".into(), format!("{h:.5}")));
        rows.push(("particles_coarse".into(), (n - f.len()).to_string()));
        rows.push(("particles_fine".into(), f.len().to_string()));
        rows.push(("time_step_ratio".into(), format!("{substeps}")));
    }
    rows.push(("integrator".into(), case.time.integrator.name().into()));
    rows.push(("dt_s".into(), format!("{dt:.4e}")));
    if in_current {
        rows.push(("dt_over_cfl_h_c0".into(), format!("{flow}")));
    }
    if from > 0.0 {
        rows.push(("starts_at_s".into(), format!("{from}")));
    }
    rows.push(("simulated_time_s".into(), format!("{simulated}")));
    rows.push(("steps".into(), format!("{steps:.0}")));
    rows.push(("particle_steps".into(), format!("{work:.3e}")));
    let mut warnings = Vec::new();
    let walls = match case.walls.as_ref().map(|w| w.method) {
        Some(BoundaryMethod::Mdbc) => "mdbc",
        _ => "dbc",
    };
    let mut wall_time = None;
    let mut memory = None;
    let dim = case.dimension;
    rows.push(("threads".into(), threads.to_string()));
    // The bench's rows for this case's dimension and walls.
    let bench: Option<Vec<Speed>> = speeds.map(|s| {
        s.iter()
            .filter(|r| r.dimension == dim && r.walls == walls)
            .cloned()
            .collect()
    });
    if let Some(b) = bench
        .iter()
        .flatten()
        .filter_map(|r| r.threads)
        .find(|&b| b < threads)
    {
        warnings.push(format!(
            "the bench ran on {b} threads and this plan is for {threads}: its speed is scaled linearly, which more threads seldom reach"
        ));
    }
    // The same at the run's threads: linear in them from each row's own (a file without them:
    // taken as the run's).
    let at_threads = |b: &[Speed]| -> Vec<Speed> {
        b.iter()
            .map(|r| Speed {
                particle_steps_per_s: r.particle_steps_per_s * threads as f64
                    / r.threads.unwrap_or(threads) as f64,
                ..r.clone()
            })
            .collect()
    };
    let coefh = case.resolution.coefh;
    match bench.as_deref() {
        None => warnings.push(
            "no measured speed of this machine (run make bench, which writes runs/machine.csv): no wall time".into(),
        ),
        Some(b) => match (speed_at(b, dim, walls, coefh), speed_at(&at_threads(b), dim, walls, coefh)) {
            (Some((raw, _)), Some((ps, bytes))) => {
                let over = if dim == 2 {
                    RUN_OVER_BENCH_2D
                } else {
                    RUN_OVER_BENCH
                } * match (case.time.integrator, dim) {
                    (Integrator::Symplectic, _) => 1.0,
                    (Integrator::Verlet, 2) => VERLET_OVER_SYMPLECTIC_2D,
                    (Integrator::Verlet, _) => VERLET_OVER_SYMPLECTIC,
                };
                let rate = ps * over;
                let buffers = set.count(ParticleKind::LevelBuffer) as f64;
                let secs = (work + LEVEL_BUFFER_COST * buffers * steps / substeps) / rate;
                wall_time = Some(secs);
                rows.push(("bench_particle_steps_per_s".into(), format!("{raw:.4e}")));
                rows.push(("expected_particle_steps_per_s".into(), format!("{rate:.4e}")));
                if buffers > 0.0 {
                    // The rate is the pair loop's; the coupling adds its buffers' cost on top.
                    rows.push((
                        "level_buffer_cost_particle_steps".into(),
                        format!("{LEVEL_BUFFER_COST}"),
                    ));
                }
                rows.push(("expected_wall_time_s".into(), format!("{secs:.0}")));
                rows.push(("expected_wall_time".into(), human(secs)));
                memory = Some(bytes * n as f64);
                rows.push((
                    "expected_memory_bytes".into(),
                    format!("{:.3e}", bytes * n as f64),
                ));
            }
            _ => warnings.push(format!(
                "the machine's speed file has no {dim}D {walls} rows (make bench measures 3D dbc and mdbc, 2D mdbc): no wall time"
            )),
        },
    }
    if let Some(w) = case.resolved_wave() {
        let r = w.height / dp;
        rows.push(("wave_height_over_dp".into(), format!("{r:.2}")));
        rows.push((
            "wavelength_over_dp".into(),
            format!("{:.1}", w.lambda() / dp),
        ));
        if r < 4.0 {
            warnings.push(format!(
                "H/dp = {r:.2}: under 4 particles per wave height the wave loses height on its way (docs/validation.md)"
            ));
        }
    }
    if !case.body.is_empty() && !in_current {
        warnings.push(
            "with a body the step is also set by its motion: expect a few % more steps than cfl h / c0 gives (the roll decays: 2-3 %)".into(),
        );
    }
    if !case.body.is_empty() && case.dimension == 3 {
        let hull = gencase::near_field::HullAtRest::of(case)?;
        let d = hull.draft / body_dp;
        rows.push(("draft_over_dp".into(), format!("{d:.2}")));
        rows.push(("beam_over_dp".into(), format!("{:.1}", hull.beam / body_dp)));
        rows.push((
            "waterline_over_dp".into(),
            format!("{:.1}", hull.l_wl / body_dp),
        ));
        if d < 5.0 {
            warnings.push(format!(
                "draft / dp = {d:.2}: under 5 particles across the draft the hull's wetted surface and its pressure are coarse"
            ));
        }
    }
    Ok(Plan {
        rows,
        warnings,
        particles: n,
        steps,
        wall_time,
        memory,
    })
}

fn human(secs: f64) -> String {
    if secs < 120.0 {
        format!("{secs:.0} s")
    } else if secs < 7200.0 {
        format!("{:.0} min", secs / 60.0)
    } else {
        format!("{:.1} h", secs / 3600.0)
    }
}

pub fn run(args: &PlanArgs) -> Result<()> {
    let mut case = Case::load(&args.case)?.with_resolution(args.dp, args.coefh)?;
    if let Some(i) = args.integrator {
        case.time.integrator = i;
        crate::validate_override(&case)?;
    }
    let speeds = if args.speed.exists() {
        Some(read_speeds(&args.speed)?)
    } else {
        None
    };
    let from = match case.resolved_wave() {
        Some(w) if args.from_calm && w.start > 0.0 && case.time.end > w.start => {
            flume_schema::case::calm_water_end(w.start)
        }
        _ => 0.0,
    };
    let threads = args
        .threads
        .map_or_else(rayon::current_num_threads, |n| n as usize);
    let mut p = plan(&case, speeds.as_deref(), from, threads)?;
    if let Some(run) = &args.calibrate {
        // run.csv is one row under its header (output.rs).
        let q = Table::read(&run.join("run.csv"))?;
        let get = |k: &str| -> Result<f64> {
            q.f64_column(k)?
                .first()
                .copied()
                .with_context(|| format!("{}: no row", q.path))
        };
        let (wall, ps, steps, simulated) = (
            get("wall_time_s")?,
            get("particle_steps_per_s")?,
            get("steps")?,
            get("simulated_time_s")?,
        );
        p.rows
            .push(("run_wall_time_s".into(), format!("{wall:.0}")));
        p.rows
            .push(("run_particle_steps_per_s".into(), format!("{ps:.4e}")));
        p.rows.push(("run_steps".into(), format!("{steps:.0}")));
        p.rows
            .push(("run_simulated_time_s".into(), format!("{simulated}")));
        // Peak resident memory: the run's against the bench's bytes a particle (a run.csv of a
        // machine that does not report it has the column empty).
        let rss = get("peak_rss_bytes").ok().filter(|r| r.is_finite());
        if let Some(rss) = rss {
            p.rows
                .push(("run_peak_rss_bytes".into(), format!("{rss:.3e}")));
            if let Some(m) = p.memory {
                p.rows.push((
                    "memory_estimate_error_pct".into(),
                    format!("{:.1}", 100.0 * (m / rss - 1.0)),
                ));
            }
        }
        if let Some(e) = p.wall_time {
            // The run's wall time scaled to the case's end by simulated time (a run stopped
            // early): the plan's step count is on trial too, not only its speed.
            let whole = wall * case.time.end / simulated.max(1e-12);
            p.rows.push((
                "estimate_error_pct".into(),
                format!("{:.1}", 100.0 * (e / whole - 1.0)),
            ));
        }
    }
    if p.particles == 0 {
        bail!("{}: the case makes no particles", args.case.display());
    }
    let mut out = std::io::stdout().lock();
    let width = p.rows.iter().map(|r| r.0.len()).max().unwrap_or(0);
    for (k, v) in &p.rows {
        writeln!(out, "{k:<width$}  {v}")?;
    }
    for w in &p.warnings {
        writeln!(out, "warning: {w}")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_speed_is_interpolated_in_coefh_and_held_outside() {
        let row = |walls: &str, coefh: f64, ps: f64| Speed {
            walls: walls.into(),
            coefh,
            particles: 1000,
            particle_steps_per_s: ps,
            bytes_per_particle: 100.0 * coefh,
            date: "2026-12-24".into(),
            dimension: 3,
            threads: Some(2),
        };
        let s = vec![
            row("mdbc", 1.5, 4.0e5),
            row("mdbc", 1.0, 8.0e5),
            row("dbc", 1.0, 1.0e6),
        ];
        assert_eq!(speed_at(&s, 3, "mdbc", 1.25), Some((6.0e5, 125.0)));
        assert_eq!(speed_at(&s, 3, "mdbc", 2.0), Some((4.0e5, 150.0)));
        assert_eq!(speed_at(&s, 3, "mdbc", 0.8), Some((8.0e5, 100.0)));
        assert_eq!(speed_at(&s, 3, "dbc", 1.5), Some((1.0e6, 100.0)));
        assert_eq!(speed_at(&s, 3, "other", 1.0), None);
        // A dimension's rows only.
        assert_eq!(speed_at(&s, 2, "mdbc", 1.0), None);
        let mut s2 = s.clone();
        s2.push(Speed {
            dimension: 2,
            ..row("mdbc", 1.5, 3.0e6)
        });
        assert_eq!(speed_at(&s2, 2, "mdbc", 1.0), Some((3.0e6, 150.0)));
        assert_eq!(speed_at(&s2, 3, "mdbc", 1.5), Some((4.0e5, 150.0)));
    }
}
