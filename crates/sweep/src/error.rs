//! Exit codes: 0 all done, 1 some realizations failed, 2 bad input (clap's usage code).

use std::process::ExitCode;

/// A failure, sorted by the exit code it gets.
#[derive(Debug)]
pub enum Failure {
    /// The input cannot run (flags, files, parameters): exit code 2.
    Input(anyhow::Error),
    /// Something failed while running: exit code 1.
    Run(anyhow::Error),
}

impl Failure {
    /// The process exit code.
    pub fn exit_code(&self) -> ExitCode {
        match self {
            Failure::Input(_) => ExitCode::from(2),
            Failure::Run(_) => ExitCode::from(1),
        }
    }

    /// The message, one line.
    pub fn message(&self) -> String {
        let e = match self {
            Failure::Input(e) | Failure::Run(e) => e,
        };
        format!("{e:#}")
    }
}

/// Marks an error as bad input.
pub fn input<E: Into<anyhow::Error>>(e: E) -> Failure {
    Failure::Input(e.into())
}

/// Marks an error as a run failure.
pub fn run<E: Into<anyhow::Error>>(e: E) -> Failure {
    Failure::Run(e.into())
}
