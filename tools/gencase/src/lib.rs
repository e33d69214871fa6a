//! gencase: particles from the case's domain and the hull STL (issue #3, not implemented yet).
//!
//! Today it validates the case and the files it names (the hull STL exists, reads, and lies inside
//! the domain), then refuses to go on with a clear "not implemented yet".

use anyhow::{Result, bail};
use flume_schema::Case;
use std::path::PathBuf;

/// gencase: turn a case's domain and hull into SPH particles.
///
/// Reads CASE.toml (and the hull STL it names), writes DIR/particles.bin (the particle file),
/// DIR/particles.vtk (ParaView preview) and DIR/summary.csv. Particle generation is not
/// implemented yet: today gencase checks the case and its hull, then exits with an error.
#[derive(Debug, clap::Parser)]
#[command(version, about, long_about)]
pub struct Args {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Output folder (created if missing).
    #[arg(short, long, default_value = ".")]
    pub output: PathBuf,
    /// Override the case's particle spacing dp [m].
    #[arg(long)]
    pub dp: Option<f64>,
    /// Override the case's coefh (h = coefh sqrt(D) dp).
    #[arg(long)]
    pub coefh: Option<f64>,
}

pub fn run(args: &Args) -> Result<()> {
    let case = Case::load(&args.case)?.with_resolution(args.dp, args.coefh)?;
    case.check_bodies()?;
    bail!(
        "{}: the case is valid, but particle generation is not implemented yet (issue #3)",
        args.case.display()
    )
}
