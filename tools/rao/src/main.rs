use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = rao::Args::parse();
    match rao::run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rao: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
