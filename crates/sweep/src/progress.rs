//! Progress on stderr: a live line on a terminal, one plain line per class otherwise.

use indicatif::{ProgressBar, ProgressStyle};
use packing_core::{Observer, Progress, RunSpec};
use std::io::IsTerminal;
use std::ops::ControlFlow;

/// The progress display of `sweep single`.
pub struct SingleProgress {
    bar: Option<ProgressBar>,
    label: String,
}

impl SingleProgress {
    /// A display for one realization of `spec`.
    pub fn new(spec: &RunSpec) -> Self {
        let label = format!(
            "{} {} {}",
            spec.powder.name,
            spec.case.name,
            if spec.params.pressure.is_some() { "press" } else { "std" }
        );
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = ProgressBar::new_spinner();
            b.set_style(ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}").expect("valid template"));
            b.enable_steady_tick(std::time::Duration::from_millis(200));
            b
        });
        Self { bar, label }
    }

    /// Clears the live line.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// One line describing a progress snapshot.
pub fn describe(label: &str, p: &Progress) -> String {
    format!(
        "{label}: class {}/{}: {} placed ({} in all), failures {}/{}, phi {:.1}%, {} trials",
        p.class + 1,
        p.classes,
        p.placed_in_class,
        p.blocks,
        p.consecutive_failures,
        p.fail_limit,
        100.0 * p.phi_nominal,
        p.trials
    )
}

impl Observer for SingleProgress {
    fn progress(&mut self, p: &Progress) -> ControlFlow<()> {
        match &self.bar {
            Some(b) => b.set_message(describe(&self.label, p)),
            None if p.class_done => eprintln!("{}", describe(&self.label, p)),
            None => {}
        }
        ControlFlow::Continue(())
    }
}
