//! sph: the weakly compressible SPH solver (issue #4, not implemented yet).

use anyhow::{Result, bail};
use flume_schema::Case;
use std::path::PathBuf;

/// sph: run the weakly compressible SPH solver on a prepared case.
///
/// Reads CASE.toml, DIR/particles.bin (from gencase) and, for cases with an inlet,
/// DIR/inlet.bin (from wavegen). Writes into DIR: body_<name>.csv (body time series),
/// gauges.csv, run.csv (run log with the timing breakdown), snapshots and checkpoints.
/// The solver is not implemented yet: today sph checks the case, then exits with an error.
#[derive(Debug, clap::Parser)]
#[command(version, about, long_about)]
pub struct Args {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Run folder holding particles.bin and inlet.bin; outputs go there too.
    #[arg(short, long, default_value = ".")]
    pub output: PathBuf,
    /// Override the case's particle spacing dp [m] (must match gencase's).
    #[arg(long)]
    pub dp: Option<f64>,
    /// Override the case's coefh.
    #[arg(long)]
    pub coefh: Option<f64>,
    /// Continue from the run folder's checkpoint.
    #[arg(long)]
    pub resume: bool,
}

pub fn run(args: &Args) -> Result<()> {
    let case = Case::load(&args.case)?.with_resolution(args.dp, args.coefh)?;
    case.check_bodies()?;
    bail!(
        "{}: the case is valid ({}), but the solver is not implemented yet (issue #4)",
        args.case.display(),
        case.effects().join(", ")
    )
}
