use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = wavegen::Args::parse();
    match wavegen::run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("wavegen: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
