//! `sweep`: the command-line front end of packing-core. `main` reads as the pipeline:
//! parse the flags, run the subcommand, turn its outcome into an exit code.

mod cli;
mod error;
mod output;
mod progress;
mod single;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    let outcome = match &cli.command {
        cli::Command::Single(args) => single::main(args),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message());
            f.exit_code()
        }
    }
}
