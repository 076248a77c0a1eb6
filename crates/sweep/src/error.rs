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
    let negative_value = (e.kind() == ErrorKind::UnknownArgument)
        .then(|| e.get(clap::error::ContextKind::InvalidArg).map(|v| v.to_string()))
        .flatten()
        .filter(|v| negative(v))
        .map(|v| negative_hint(&std::env::args().collect::<Vec<_>>(), &v));
    eprintln!("{}", one_line(&e.render().to_string(), negative_value.as_deref()));
    ExitCode::from(2)
}

/// Our hint for a value taken for a flag (`bad`, as clap names it: `-0` of `-0.1,1,1`), with
/// the flag and the value of the command line (`args`) it came after: `--threads=-1`, not
/// another command's flag.
fn negative_hint(args: &[String], bad: &str) -> String {
    let given = args.windows(2).find(|w| w[1].starts_with(bad) && w[0].starts_with("--") && !w[0].contains('='));
    let example = given.map_or_else(|| "--pressure=-0.1,1,1".to_string(), |w| format!("{}={}", w[0], w[1]));
    format!("(a value that starts with '-' goes after '=', e.g. {example})")
}

/// Clap's message without its usage block and help pointer, on one line; for a value taken
/// for a flag, our hint (`negative_hint`) instead of clap's tip.
fn one_line(text: &str, negative_hint: Option<&str>) -> String {
    let mut kept: Vec<&str> = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:"))
        .filter(|l| !l.is_empty() && !l.starts_with("For more information"))
        .filter(|l| !(negative_hint.is_some() && l.starts_with("tip:")))
        .collect();
    kept.extend(negative_hint);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The hint for a value taken for a flag names the flag it was given to (a user found
    /// `sweep run FILE --threads -1` told to write `--pressure=-0.1,1,1`, a flag `run` has not).
    #[test]
    fn the_negative_value_hint_names_the_flag_given() {
        let args = |a: &[&str]| a.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let hint = negative_hint(&args(&["sweep", "run", "x.toml", "--threads", "-1"]), "-1");
        assert_eq!(hint, "(a value that starts with '-' goes after '=', e.g. --threads=-1)");
        let hint = negative_hint(&args(&["sweep", "single", "--class", "-0.1,0.1,0.1", "--out", "o"]), "-0");
        assert!(hint.ends_with("e.g. --class=-0.1,0.1,0.1)"), "{hint}");
        let hint = negative_hint(&args(&["sweep", "single", "--pressure", "-0.1,1,1"]), "-0");
        assert!(hint.ends_with("e.g. --pressure=-0.1,1,1)"), "{hint}");
        // Without a flag before it, the general example.
        assert!(negative_hint(&args(&["sweep", "-1"]), "-1").ends_with("e.g. --pressure=-0.1,1,1)"));
    }
}
