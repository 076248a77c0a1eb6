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

/// A command line that does not parse: clap's message on one line, exit code 2 (help and
/// version requests print as clap prints them).
pub fn usage(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    // `--pressure -0.1,1,1` reads `-0.1,1,1` as flags: say how to pass such a value (clap's
    // own tip, `-- -0.1,1,1`, would make it a positional argument).
    let negative = |s: &str| s.strip_prefix('-').is_some_and(|r| r.starts_with(|c: char| c.is_ascii_digit() || c == '.'));
    let negative_value = e.kind() == ErrorKind::UnknownArgument
        && e.get(clap::error::ContextKind::InvalidArg).is_some_and(|v| negative(&v.to_string()));
    eprintln!("{}", one_line(&e.render().to_string(), negative_value));
    ExitCode::from(2)
}

/// Clap's message without its usage block and help pointer, on one line; for a value taken
/// for a flag, our hint instead of clap's tip.
fn one_line(text: &str, negative_value: bool) -> String {
    let mut kept: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:"))
        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
        .filter(|l| !(negative_value && l.starts_with("tip:")))
        .collect();
    if negative_value {
        kept.push("(a value that starts with '-' goes after '=', e.g. --pressure=-0.1,1,1)");
    }
    format!("{} (see --help)", kept.join(" "))
}

/// Marks an error as bad input.
pub fn input<E: Into<anyhow::Error>>(e: E) -> Failure {
    Failure::Input(e.into())
}

/// Marks an error as a run failure.
pub fn run<E: Into<anyhow::Error>>(e: E) -> Failure {
    Failure::Run(e.into())
}
