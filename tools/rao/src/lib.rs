//! rao (issue #5, not implemented yet).
use anyhow::{Result, bail};
use std::path::PathBuf;

/// rao: not implemented yet (issue #5).
#[derive(Debug, clap::Parser)]
#[command(version, about)]
pub struct Args {
    /// Input file.
    pub input: PathBuf,
}

pub fn run(_args: &Args) -> Result<()> {
    bail!("rao is not implemented yet (issue #5)")
}
