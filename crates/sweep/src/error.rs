//! Exit codes: 0 all done, 1 some realizations failed, 2 bad input (clap's usage code),
//! 130 interrupted by Ctrl-C (the shell's convention for SIGINT).

use std::process::ExitCode;

/// A failure, sorted by the exit code it gets.
#[derive(Debug)]
pub enum Failure {
    /// The input cannot run (flags, files, parameters): exit code 2.
    Input(anyhow::Error),
    /// Something failed while running: exit code 1.
    Run(anyhow::Error),
    /// Stopped by Ctrl-C; the message says how to resume: exit code 130.
    Interrupted(String),
}

impl Failure {
    /// The process exit code.
    pub fn exit_code(&self) -> ExitCode {
        match self {
            Failure::Input(_) => ExitCode::from(2),
            Failure::Run(_) => ExitCode::from(1),
            Failure::Interrupted(_) => ExitCode::from(130),
        }
    }

    /// The message, one line.
    pub fn message(&self) -> String {
        match self {
            Failure::Input(e) | Failure::Run(e) => format!("{e:#}"),
            Failure::Interrupted(m) => m.clone(),
        }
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
