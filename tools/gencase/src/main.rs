use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = gencase::Args::parse();
    match gencase::run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gencase: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
