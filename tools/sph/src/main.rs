use clap::Parser;
use sph::{Command, Outcome};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = sph::Args::parse();
    sph::init_threads(args.threads);
    let result = sph::on_pool(|| match &args.command {
        Some(Command::Bench(b)) => sph::bench::run(b).map(|()| Outcome::Completed),
        Some(Command::Plan(p)) => sph::plan::run(p).map(|()| Outcome::Completed),
        None => sph::simulate(&args, sph::stop_flag()),
    });
    match result {
        Ok(Outcome::Completed) => ExitCode::SUCCESS,
        Ok(Outcome::Interrupted) => {
            eprintln!("sph: interrupted; checkpoint written, continue with --resume");
            ExitCode::from(130)
        }
        Ok(Outcome::BlowUp(_)) => ExitCode::from(3),
        Err(e) => {
            eprintln!("sph: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
