//! Progress on stderr: a live line on a terminal, one plain line per class otherwise.

use indicatif::{ProgressBar, ProgressStyle};
use packing_core::{Observer, Progress, RunSpec};
use std::io::IsTerminal;
use std::ops::ControlFlow;

/// The progress display of `sweep single`.
pub struct SingleProgress {
    bar: Option<ProgressBar>,
    label: String,
    /// Set by Ctrl-C: the run stops at its next report.
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl SingleProgress {
    /// A display for one realization of `spec`, stopping it once `stop` is set.
    pub fn new(spec: &RunSpec, stop: std::sync::Arc<std::sync::atomic::AtomicBool>) -> Self {
        let label = format!("{} {} {}", spec.powder.name, spec.case.name, pressure_label(spec.params.pressure));
        Self::labelled(label, stop)
    }

    /// A display whose lines start with `label`, stopping the run once `stop` is set.
    pub fn labelled(label: String, stop: std::sync::Arc<std::sync::atomic::AtomicBool>) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = ProgressBar::new_spinner();
            b.set_style(ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}").expect("valid template"));
            b.enable_steady_tick(std::time::Duration::from_millis(200));
            b
        });
        Self { bar, label, stop }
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
        "{label}: class {}/{}: {} placed ({} in all), failures {}/{}, phi nominal {:.1}%, {} trials",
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
        if self.stop.load(std::sync::atomic::Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// The progress display of `sweep run`: on a terminal an overall bar (done/total, ETA) and a
/// line per running realization; otherwise one plain log line per start and finish.
pub struct SweepProgress {
    multi: Option<(indicatif::MultiProgress, ProgressBar)>,
    total: usize,
    finished: std::sync::atomic::AtomicUsize,
}

impl SweepProgress {
    /// A display for `total` realizations to run.
    pub fn new(total: usize) -> Self {
        let multi = std::io::stderr().is_terminal().then(|| {
            let m = indicatif::MultiProgress::new();
            let bar = m.add(ProgressBar::new(total as u64));
            bar.set_style(
                ProgressStyle::with_template("[{elapsed_precise}] {bar:40} {pos}/{len} done, ETA {eta} {msg}")
                    .expect("valid template"),
            );
            bar.enable_steady_tick(std::time::Duration::from_millis(500));
            (m, bar)
        });
        Self { multi, total, finished: 0.into() }
    }

    /// A realization starts: its own line (terminal) or a log line.
    pub fn start<'a>(&self, id: &str, stop: &'a std::sync::atomic::AtomicBool) -> RealizationProgress<'a> {
        let bar = match &self.multi {
            Some((m, _)) => {
                let b = m.add(ProgressBar::new_spinner());
                b.set_style(ProgressStyle::with_template("  {spinner} {msg}").expect("valid template"));
                b.set_message(format!("{id}: starting"));
                Some(b)
            }
            None => {
                eprintln!("start {id}");
                None
            }
        };
        RealizationProgress { bar, label: id.to_string(), stop }
    }

    /// A realization ended (done or failed) with a one-line message, counted as `[n/total]`.
    pub fn finish(&self, line: RealizationProgress<'_>, message: &str) {
        let n = self.finished.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
        self.end(line, &format!("[{n}/{}] {message}", self.total), true);
    }

    /// A realization was cancelled: its message, not counted (a user read "[4/12] cancelled"
    /// with 3 done as 4 done).
    pub fn cancel(&self, line: RealizationProgress<'_>, message: &str) {
        self.end(line, message, false);
    }

    fn end(&self, line: RealizationProgress<'_>, text: &str, counted: bool) {
        match (&self.multi, line.bar) {
            (Some((m, overall)), Some(b)) => {
                b.finish_and_clear();
                m.remove(&b);
                if counted {
                    overall.inc(1);
                }
                let _ = m.println(text);
            }
            _ => eprintln!("{text}"),
        }
    }

    /// Removes the bars.
    pub fn clear(&self) {
        if let Some((m, overall)) = &self.multi {
            overall.finish_and_clear();
            let _ = m.clear();
        }
    }
}

/// The observer of one running realization in a sweep: updates its line, and asks the model
/// to stop (ControlFlow::Break) once Ctrl-C was pressed.
pub struct RealizationProgress<'a> {
    bar: Option<ProgressBar>,
    label: String,
    stop: &'a std::sync::atomic::AtomicBool,
}

impl Observer for RealizationProgress<'_> {
    fn progress(&mut self, p: &Progress) -> ControlFlow<()> {
        if let Some(b) = &self.bar {
            b.set_message(describe(&self.label, p));
        }
        if self.stop.load(std::sync::atomic::Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    }
}

/// The pressure as `single`'s progress lines name it (R9, R10): `std` without one, `press` at
/// the paper's `p = (1, 1, 1)`, the probabilities otherwise.
pub fn pressure_label(p: Option<[f64; 3]>) -> String {
    match p {
        None => "std".into(),
        Some([1.0, 1.0, 1.0]) => "press".into(),
        Some([x, y, z]) => format!("p = ({x}, {y}, {z})"),
    }
}

#[cfg(test)]
mod tests {
    use super::pressure_label;

    /// Only the paper's p = (1, 1, 1) is "press"; other pressures show their probabilities.
    #[test]
    fn pressures_are_labelled_by_their_probabilities() {
        assert_eq!(pressure_label(None), "std");
        assert_eq!(pressure_label(Some([1.0; 3])), "press");
        assert_eq!(pressure_label(Some([0.5, 0.5, 1.0])), "p = (0.5, 0.5, 1)");
    }
}
