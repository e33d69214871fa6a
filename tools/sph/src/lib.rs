//! sph: the weakly compressible SPH solver of the flume (docs/solver.md).

pub mod bench;
pub mod checks;
mod disjoint;
pub mod donor;
pub mod effects;
pub mod forces;
pub mod grid;
pub mod hooks;
pub mod kernel;
pub mod levels;
pub mod lock;
pub mod mdbc;
pub mod model;
pub mod output;
pub mod plan;
pub mod roles;
pub mod solver;
pub mod state;
pub mod timing;
pub mod y_images;

use anyhow::{Context, Result, anyhow, bail};
use flume_schema::Case;
use flume_schema::case::Integrator;
use indicatif::{ProgressBar, ProgressStyle};
use model::Model;
use output::{Checkpoint, RunLog};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// sph: run the weakly compressible SPH solver on a prepared case.
///
/// Reads CASE.toml and DIR/particles.bin (from gencase; --particles names another file, .bin or
/// its .csv twin). Runs the scheme of the paper (Wendland kernel, symmetric pressure term and
/// Monaghan viscosity, continuity with density diffusion, Tait, Symplectic with a variable dt,
/// DBC walls) with only the effects the case names, and writes into DIR:
///   run.csv        the run log: particles, steps, dt min/mean/max, wall time, particle-steps
///                  per second and the share of each part of the step;
///   gauges.csv     the case's gauges every output.gauge_interval;
///   snapshots/     snap_NNNNN.bin/.vtk every output.snapshot_interval, times.csv (each
///                  one's time) and run.pvd (open it in ParaView: the whole run as one time
///                  series); with bodies, bodies_NNNNN.vtk and bodies.pvd (each body's
///                  axes from its CG); a blow-up writes snap_blowup.bin/.vtk in DIR itself;
///   gauges.vtk     where the gauges are, to open beside the snapshots;
///   checkpoint.bin every output.checkpoint_interval and on SIGINT/SIGTERM; --resume goes on
///                  from it and gives the same result as a run without the stop.
/// Progress: a bar on a terminal; without one (a log file, a batch job) a line at every 2 % of
/// the simulated time with the speed and the time to go; --quiet prints neither.
/// A NaN, a density outside [0.5, 1.5] rho0 or a speed above c0 stops the run with a message
/// naming the step, time, particle and quantity, after a final snapshot (exit code 3); so does
/// a failed stability check of the case's [checks] (count and mass balance, particles lost,
/// count band, energy bound; each check's row in checks.csv).
/// A case with [refine] runs two resolutions (docs/solver.md, "Two resolutions"): DIR holds
/// particles_fine.bin beside particles.bin (gencase writes both), each level writes its
/// snapshots (snap_fine_NNNNN.bin; the VTK holds both, with their level) and its checks
/// (checks_fine.csv), run.csv counts both and their exchange, one checkpoint holds both.
///
/// sph bench runs the solver benchmark (a 3D dam break or its 2D section, particle-steps per
/// second).
#[derive(Debug, clap::Parser)]
#[command(
    version,
    about,
    long_about,
    verbatim_doc_comment,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
pub struct Args {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Case file (TOML).
    #[arg(required = true)]
    pub case: Option<PathBuf>,
    /// Run folder: holds particles.bin; every output goes there.
    #[arg(short, long, default_value = ".")]
    pub output: PathBuf,
    /// Particle file to start from (default DIR/particles.bin).
    #[arg(long)]
    pub particles: Option<PathBuf>,
    /// Override the case's particle spacing dp [m] (must match the particle file).
    #[arg(long)]
    pub dp: Option<f64>,
    /// Override the case's coefh.
    #[arg(long)]
    pub coefh: Option<f64>,
    /// Override the case's time.cfl (halve it to test that a result does not hang on dt).
    #[arg(long)]
    pub cfl: Option<f64>,
    /// Override the case's time.integrator: symplectic (two force evaluations a step) or verlet
    /// (one).
    #[arg(long, value_name = "NAME")]
    pub integrator: Option<Integrator>,
    /// Override the case's [refine] time_step_ratio: the fine level's steps per coarse step
    /// (1: one dt for both levels; 2 up to the dp ratio: multiple time stepping).
    #[arg(long, value_name = "N")]
    pub time_step_ratio: Option<u32>,
    /// Continue from DIR/checkpoint.bin.
    #[arg(long)]
    pub resume: bool,
    /// Start from another run's checkpoint: a copy of this case's own, or a calm-water start,
    /// the checkpoint of a case on the same flume (the same case but for its [wave], name,
    /// description and end) taken before either wave started (docs/near_field.md).
    #[arg(long, value_name = "CHECKPOINT", conflicts_with = "resume")]
    pub start_from: Option<PathBuf>,
    /// Stop at this simulated time instead of the case's time.end [s].
    #[arg(long)]
    pub end: Option<f64>,
    /// Stop after this many steps (in all, counting those before a resume).
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// The solver benchmark: a 3D dam break (or its 2D section) at coefh 0.8 (the preview's),
    /// 1.0, 1.2 and 1.5.
    Bench(bench::BenchArgs),
    /// What a case will cost before it runs: particles, memory, steps, wall time at this
    /// machine's measured speed, H/dp and the hull's draft and beam in dp, with warnings.
    Plan(plan::PlanArgs),
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Completed,
    Interrupted,
    BlowUp(solver::BlowUp),
}

pub fn init_threads(threads: Option<usize>) {
    if let Some(n) = threads {
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
    }
}

/// Runs `work` on one of the pool's threads. A parallel loop started from outside the pool hands
/// its job over and sleeps until a worker has finished it (a thread wake-up, tens of
/// microseconds on a virtual machine); a step starts about fifteen of them, which made the
/// bookkeeping of a 9 000-particle 2D run cost as much as its pair loop. Started from a worker,
/// the same loops split and join without sleeping.
pub fn on_pool<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    let mut result = None;
    rayon::scope(|_| result = Some(work()));
    result.expect("rayon::scope runs its closure")
}

/// Checks a case after a command-line override, naming the command line as the value's source.
pub fn validate_override(case: &Case) -> Result<()> {
    case.validate()
        .map_err(|e| anyhow!("{e} (the value given on the command line)"))
}

/// Runs a case into `dir`. The caller maps the outcome to an exit code.
pub fn simulate(args: &Args, stop: Arc<AtomicBool>) -> Result<Outcome> {
    let case_path = args.case.as_ref().expect("clap requires a case");
    let mut case = Case::load(case_path)?.with_resolution(args.dp, args.coefh)?;
    if let Some(cfl) = args.cfl {
        case.time.cfl = cfl;
        validate_override(&case)?;
    }
    if let Some(i) = args.integrator {
        case.time.integrator = i;
        validate_override(&case)?;
    }
    if let Some(n) = args.time_step_ratio {
        let Some(r) = case.refine.as_mut() else {
            bail!(
                "--time-step-ratio {n}: {} has no [refine], so one level and one time step",
                case_path.display()
            );
        };
        r.time_step_ratio = n;
        validate_override(&case)?;
    }
    let dir = &args.output;
    // The run folder exists before the run starts, not only at the first snapshot.
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating the run folder {}", dir.display()))?;
    // Held until the run returns, however it ends.
    let _lock = lock::RunLock::take(dir)?;
    let model::Loaded {
        mut model,
        initial,
        fingerprint,
    } = Model::load(&case, case_path, dir, args.particles.clone())?;
    // What the run needs of the particle files; the sets themselves are not kept (the solver
    // holds its own state), so a run's memory is the solver's.
    let particles_initial: usize = initial.iter().map(|s| s.len()).sum();
    let (dp0, h0) = (initial[0].dp, initial[0].h);
    drop(initial);
    // From the initial state, where the balances start (a resume restores its rows); one a level.
    let mut checks: Vec<checks::Checks> = model
        .parts()
        .iter()
        .filter_map(|p| checks::Checks::new(&case, p.solver, p.effects))
        .collect();
    let end = args.end.unwrap_or(case.time.end);
    let out = &case.output;
    let (mut next_snap, mut snaps) = (0.0f64, 0u64);
    let mut next_chk = output::next_multiple(0.0, out.checkpoint_interval);
    let (mut particle_steps, mut wall_before) = (0.0f64, 0.0f64);
    let chk_path = dir.join("checkpoint.bin");
    // The last checkpoint written or resumed from (time, step): a failed write (a full disk)
    // names it, since it stays whole (output is atomic) and the run can go on from it.
    let mut last_chk: Option<(f64, u64)> = None;
    let source = match (&args.start_from, args.resume) {
        (Some(p), _) => Some(p.clone()),
        (None, true) => Some(chk_path.clone()),
        (None, false) => None,
    };
    if let Some(source) = &source {
        let c = Checkpoint::read(source)?;
        let mut differs = c.fingerprint.differences(&fingerprint);
        if c.case != case.name {
            differs.insert(
                0,
                format!("it is of case {:?}, not {:?}", c.case, case.name),
            );
        }
        let fits = model.fits(&c.levels, &c.coupling);
        if let Err(why) = &fits {
            differs.push(why.clone());
        }
        // Another case's checkpoint on the same flume, before either wave: a calm-water start.
        let calm = !differs.is_empty() && args.start_from.is_some() && fits.is_ok();
        if calm {
            match c.fingerprint.calm_start(&fingerprint, c.time) {
                Ok(()) => {
                    eprintln!(
                        "sph: {}: a calm-water start from {} (case {:?}, t = {:.6} s, step {}, {:.0} s of wall time, counted in this run's totals)",
                        case.name,
                        source.display(),
                        c.case,
                        c.time,
                        c.step,
                        c.wall_before
                    );
                    differs.clear();
                }
                Err(why) => differs = vec![format!("not a calm-water start either: {why}")],
            }
        }
        if !differs.is_empty() {
            let again = if args.start_from.is_some() {
                "start without --start-from"
            } else {
                "start again without --resume"
            };
            bail!(
                "{}: refusing to resume: {}; {again}",
                source.display(),
                differs.join("; ")
            );
        }
        model.restore(c.time, c.step, c.levels, c.coupling, &mut checks)?;
        particle_steps = c.particle_steps;
        wall_before = c.wall_before;
        next_snap = c.next_snapshot;
        snaps = c.snapshots;
        next_chk = c.next_checkpoint;
        last_chk = Some((c.time, c.step));
        eprintln!(
            "sph: resuming {} at t = {:.6} s, step {}",
            case.name,
            model.time(),
            model.step()
        );
    }
    // The case lists every effect it has, those the core runs and those in `effects`.
    output::write_gauges_vtk(dir, &case)?;
    let names = case.effects();
    let levels: Vec<String> = model
        .parts()
        .iter()
        .map(|p| {
            format!(
                "{} particles, dp {} m, h {:.5} m",
                p.solver.state.len(),
                p.solver.dp,
                p.solver.kernel.h
            )
        })
        .collect();
    eprintln!(
        "sph: {}: {}{}, c0 {} m/s, {}, {} threads; effects: {}",
        case.name,
        if levels.len() > 1 {
            "two levels: coarse "
        } else {
            ""
        },
        levels.join(", fine "),
        case.c0(),
        match case.time.integrator {
            Integrator::Verlet => format!(
                "verlet (first-order every {} steps)",
                case.time.verlet_steps
            ),
            i => i.name().to_string(),
        },
        rayon::current_num_threads(),
        names.join(", ")
    );
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new((end * 1e4).ceil() as u64);
        b.set_style(
            ProgressStyle::with_template("sph [{bar:30}] {msg} eta {eta}")
                .unwrap()
                .progress_chars("=> "),
        );
        b
    };
    let start = Instant::now();
    // Without a terminal (a log file, a batch job) the bar is not drawn: a line at every 2 % of
    // the simulated time instead, so a run of hours says how far it is.
    let plain = !args.quiet && !std::io::stderr().is_terminal();
    let (t_begin, ps_begin) = (model.time(), particle_steps);
    let note_every = (end - t_begin) / 50.0;
    let mut next_note = t_begin + note_every;
    let log = |model: &Model, status: &str, particle_steps: f64, wall: f64| -> Result<()> {
        output::write_run_log(
            &dir.join("run.csv"),
            &RunLog {
                case: &case.name,
                status,
                effects: names.clone(),
                particles_initial,
                particle_steps,
                wall,
                totals: model.totals(),
            },
            model,
        )
    };
    let snapshot_due = out.snapshot_interval > 0.0;
    let kept = |e: anyhow::Error, last: Option<(f64, u64)>, now: f64| match last {
        Some((t, step)) => anyhow!(
            "{e:#}; the run stopped at t = {now:.6} s, and its last checkpoint {} (t = {t:.6} s, step {step}) is whole: make room and run again with --resume",
            chk_path.display()
        ),
        None => anyhow!("{e:#}; the run stopped at t = {now:.6} s, before its first checkpoint"),
    };
    let outcome = loop {
        let time = model.time();
        if !checks.is_empty() {
            let t = Instant::now();
            let parts = model.parts();
            let result = checks
                .iter_mut()
                .zip(&parts)
                .try_for_each(|(ch, p)| ch.sample(p.solver, p.effects, false));
            drop(parts);
            model.timers_mut().checks += t.elapsed();
            if let Err(b) = result {
                break Outcome::BlowUp(b);
            }
        }
        if snapshot_due && time + 1e-12 >= next_snap {
            let t = Instant::now();
            let markers = model.markers();
            output::write_indexed_snapshot(dir, snaps, &model.parts(), out.vtk, &markers)
                .map_err(|e| kept(e, last_chk, time))?;
            snaps += 1;
            next_snap = output::next_multiple(time, out.snapshot_interval);
            model.timers_mut().output += t.elapsed();
        }
        let interrupted = stop.load(Ordering::SeqCst);
        let done = time + 1e-12 >= end || args.max_steps.is_some_and(|m| model.step() >= m);
        // A checkpoint on schedule, on a signal, and at the end (to extend a run with --resume).
        if interrupted || done || time + 1e-12 >= next_chk {
            let t = Instant::now();
            let following = output::next_multiple(time, out.checkpoint_interval);
            let (levels, coupling) = model.save(&checks);
            Checkpoint {
                case: case.name.clone(),
                fingerprint,
                dp: dp0,
                h: h0,
                time,
                step: model.step(),
                particle_steps,
                wall_before: wall_before + start.elapsed().as_secs_f64(),
                next_snapshot: next_snap,
                snapshots: snaps,
                next_checkpoint: following,
                levels,
                coupling,
            }
            .write(&chk_path)
            .map_err(|e| kept(e, last_chk, time))?;
            last_chk = Some((time, model.step()));
            model
                .write_tables(dir, &checks)
                .map_err(|e| kept(e, last_chk, time))?;
            next_chk = following;
            model.timers_mut().output += t.elapsed();
        }
        if interrupted {
            break Outcome::Interrupted;
        }
        if done {
            break Outcome::Completed;
        }
        let before = model.work();
        match model.advance() {
            Ok(dt) => {
                particle_steps += model.work_since(before);
                let time = model.time();
                if plain && note_every > 0.0 && time >= next_note {
                    let wall = start.elapsed().as_secs_f64();
                    let done = (time - t_begin) / (end - t_begin);
                    eprintln!(
                        "sph: t {time:.4} / {end} s ({:.0} %), step {}, dt {dt:.2e} s, {:.3e} particle-steps/s, {wall:.0} s so far, about {:.0} s to go",
                        100.0 * time / end,
                        model.step(),
                        (particle_steps - ps_begin) / wall.max(1e-9),
                        wall * (1.0 - done) / done.max(1e-12),
                    );
                    while next_note <= time {
                        next_note += note_every;
                    }
                }
                if model.step().is_multiple_of(20) {
                    bar.set_position((time * 1e4) as u64);
                    bar.set_message(format!(
                        "t {time:.4}/{end} s, dt {dt:.2e} s, {} particles",
                        model.len()
                    ));
                }
            }
            Err(b) => break Outcome::BlowUp(b),
        }
    };
    bar.finish_and_clear();
    let wall = wall_before + start.elapsed().as_secs_f64();
    model
        .write_tables(dir, &checks)
        .map_err(|e| kept(e, last_chk, model.time()))?;
    let status = match &outcome {
        Outcome::Completed => "completed",
        Outcome::Interrupted => "interrupted",
        Outcome::BlowUp(_) => "blowup",
    };
    if let Outcome::BlowUp(b) = &outcome {
        output::write_snapshot(dir, "snap_blowup", None, &model.parts(), true)?;
        eprintln!("sph: {b}; wrote {}", dir.join("snap_blowup.vtk").display());
    }
    log(&model, status, particle_steps, wall)?;
    eprintln!(
        "sph: {status} at t = {:.6} s after {} steps in {:.1} s: {:.3e} particle-steps/s, {} particles ({} removed)",
        model.time(),
        model.step(),
        wall,
        particle_steps / wall.max(1e-9),
        model.len(),
        model.removed()
    );
    Ok(outcome)
}

/// Installs the SIGINT/SIGTERM handler that asks the run to checkpoint and stop.
pub fn stop_flag() -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let _ = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst));
    stop
}
