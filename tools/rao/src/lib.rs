//! rao: heave and pitch RAO of one or many runs against the experiment (Table 4 of the paper).

pub mod cost;
pub mod decay;
pub mod envelope;
pub mod flume_check;
pub mod front;
pub mod mass;
pub mod modes;
pub mod plot;
pub mod rest;
pub mod savitsky;
pub mod stability;
pub mod sweep;
pub mod table;
pub mod waves;

use anyhow::{Context, Result, bail};
use std::path::PathBuf;
use table::Amplitude;

/// rao: response amplitude operators against the towing-tank experiment.
///
/// For each run folder (holding wave.csv from wavegen and motion.csv from motion), computes
/// heave RAO = heave amplitude / (H/2) and pitch RAO = pitch amplitude / (kappa H/2), with the
/// steepness computed from kappa and H, and the error e = (RAO - RAO_exp) / RAO_exp beside the
/// errors of STAR-CCM+ and of the paper's DualSPHysics (Table 4). Every case of Table 4 is listed;
/// one without a result is shown as missing (empty cell, "—"), never as zero.
///
/// Beside them, what motion reports of the loads where its motion.csv has them: heave and
/// pitch phases after the wave's crest at the CG, vertical accelerations at the CG and the bow
/// (first harmonic, mean of the highest tenth of the peaks, in g), the resistance in waves and
/// the added resistance with its coefficient (the experiment's are not in the paper).
///
/// Writes the CSV table (-o), and optionally a Markdown table (--md), a PNG plot of RAO
/// against lambda/L_WL (--plot) and one of the loads (--plot-loads). With --cost, adds each run's particles, steps, wall time and
/// particle-steps per second from its run.csv, so the table shows what accuracy costs in time.
///
/// Example:
///   rao runs/case1 runs/case2 runs/case3 runs/case4 runs/case5 -o runs/rao.csv --md runs/rao.md --plot runs/rao.png --cost
///   rao front runs/dambreak2d --case cases/dambreak2d.toml     # dam-break front against Martin and Moyce
///   rao decay runs/roll_decay --dof roll                         # roll damping against the experiment
///   rao rest runs/hull_rest --case cases/hull_rest.toml          # draft and trim against hydrostatics
///   rao waves runs/flume2d_case3 --case cases/flume2d_case3.toml # the flume's wave against the given one
///   rao sweep runs/sweep/*/flume2d_case3 --plot sweep.png        # its error against wall time
///   rao mass runs/current60                                      # an open flume keeps its water
///   rao cost runs/preview/dp0.05/case1                           # where its wall time went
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
    /// Run folders (each with wave.csv and motion.csv).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// CSV output.
    #[arg(short, long, default_value = "rao.csv")]
    pub output: PathBuf,
    /// Also write the table as Markdown.
    #[arg(long)]
    pub md: Option<PathBuf>,
    /// Also draw RAO against lambda/L_WL as a PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Also draw the loads (accelerations at the CG and the bow, added resistance) against
    /// lambda/L_WL as a PNG.
    #[arg(long)]
    pub plot_loads: Option<PathBuf>,
    /// Add each run's cost (particles, steps, wall time) from its run.csv.
    #[arg(long)]
    pub cost: bool,
    /// Which motion amplitude the RAO uses.
    #[arg(long, value_enum, default_value_t = Amplitude::FirstHarmonic)]
    pub amplitude: Amplitude,
}

#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// The dam-break surge front of a run against Martin and Moyce (1952): front.csv, front.png.
    Front(front::FrontArgs),
    /// The free decay of a body's degree of freedom: damping ratio and period, against the
    /// experiment for roll: decay_<dof>.csv, decay_<dof>_extrema.csv, decay_<dof>.png.
    Decay(decay::DecayArgs),
    /// Where a floating body settles in still water (draft and trim) against the hydrostatics
    /// of its mesh, and its heave and pitch natural periods: rest.csv.
    Rest(rest::RestArgs),
    /// The wave along a flume against the wave it was given: first harmonic, period and mean
    /// level per gauge, decay per wavelength, reflection: waves.csv, waves_summary.csv.
    Waves(waves::WavesArgs),
    /// The first harmonic of the surface along a whole 2D flume from its snapshots, every dx:
    /// envelope.csv, envelope_summary.csv, envelope.png.
    Envelope(envelope::EnvelopeArgs),
    /// Runs of one flume case at several resolutions: the wave's error against wall time, as a
    /// table and a PNG.
    Sweep(sweep::SweepArgs),
    /// An open flume's water over a run: the fluid count against its start, the mass balance:
    /// mass_check.csv.
    Mass(mass::MassArgs),
    /// The stability suite's runs in one table: status, checks, loads: stability.csv (make
    /// stability).
    Stability(stability::StabilityArgs),
    /// The undisturbed near-field flume at the hull's CG against the wave and current it was
    /// given: flume_check.csv (make flume-check).
    FlumeCheck(flume_check::FlumeCheckArgs),
    /// Where a run's wall time went, by part of the step, as a bar chart: cost.png.
    Cost(cost::CostArgs),
    /// A planing hull's calm-water trim, wetted length and sinkage by Savitsky (1964), the
    /// reference of the calm-water run.
    Savitsky(savitsky::SavitskyArgs),
}

pub fn run(args: &Args) -> Result<()> {
    match &args.command {
        Some(Command::Front(f)) => return front::run(f),
        Some(Command::Decay(d)) => return decay::run(d),
        Some(Command::Rest(r)) => return rest::run(r),
        Some(Command::Waves(w)) => return waves::run(w),
        Some(Command::Envelope(e)) => return envelope::run(e),
        Some(Command::Sweep(s)) => return sweep::run(s),
        Some(Command::Mass(m)) => return mass::run(m),
        Some(Command::Stability(s)) => return stability::run(s),
        Some(Command::FlumeCheck(f)) => return flume_check::run(f),
        Some(Command::Savitsky(s)) => return savitsky::run(s),
        Some(Command::Cost(c)) => return cost::run(c),
        None => {}
    }
    let mut runs = Vec::new();
    for dir in &args.runs {
        if !dir.is_dir() {
            bail!("{}: not a run folder", dir.display());
        }
        runs.push(table::read_run(dir, args.amplitude, args.cost)?);
    }
    let rows = table::assemble(runs)?;
    let header = table::csv_header(args.cost);
    flume_schema::atomic::write_atomic(&args.output, |w| {
        writeln!(w, "{}", header.join(","))?;
        for r in &rows {
            writeln!(
                w,
                "{}",
                table::csv_cells(r, args.amplitude, args.cost).join(",")
            )?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", args.output.display()))?;
    let md = table::markdown(&rows, args.amplitude, args.cost);
    if let Some(p) = &args.md {
        flume_schema::atomic::write_bytes_atomic(p, md.as_bytes())
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &args.plot {
        flume_schema::atomic::write_path_atomic(p, |tmp| {
            plot::draw(tmp, &rows).map_err(anyhow::Error::msg)
        })
        .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &args.plot_loads {
        flume_schema::atomic::write_path_atomic(p, |tmp| {
            plot::draw_loads(tmp, &rows).map_err(anyhow::Error::msg)
        })
        .with_context(|| format!("writing {}", p.display()))?;
    }
    eprint!("{md}");
    Ok(())
}
