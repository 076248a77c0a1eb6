//! `sweep`: the command-line front end of packing-core. `main` reads as the pipeline:
//! parse the flags, run the subcommand, turn its outcome into an exit code.
//!
//! - `single`: one realization into a folder ([`single`]);
//! - `plan`, `status`: a sweep file's realizations and their state ([`status`]);
//! - `run`: a sweep's pending realizations on all cores, resumable ([`runner`]);
//! - `aggregate`: summaries and the paper comparison ([`aggregate`], [`paper`]);
//! - `report`: the paper's tables and figures from a results folder ([`report`]);
//! - `image`: a finished realization's voxel image from its files ([`image`]).

mod aggregate;
mod analyses;
mod cli;
mod error;
mod image;
mod layout;
mod location;
mod output;
mod paper;
mod plan;
mod progress;
mod report;
mod runner;
mod select;
mod single;
mod spec;
mod status;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return error::usage(e),
    };
    let outcome = match &cli.command {
        cli::Command::Single(args) => single::main(args),
        cli::Command::Plan(args) => status::plan(args),
        cli::Command::Run(args) => runner::main(args),
        cli::Command::Status(args) => status::status(args),
        cli::Command::Aggregate(args) => aggregate::main(args),
        cli::Command::Report(args) => report::main(args),
        cli::Command::Image(args) => image::main(args),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message());
            f.exit_code()
        }
    }
}
