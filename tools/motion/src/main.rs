use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = motion::Args::parse();
    match motion::run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("motion: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
