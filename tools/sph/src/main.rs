use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = sph::Args::parse();
    match sph::run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sph: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
