//! `sweep plan` (one line per realization: id, seed, status) and `sweep status` (counts).
//! Both read the small `done.json`/`error.json` sidecars and the sizes of the files, and of a
//! done realization its `result.json` (a few kB), as `run` does before it skips one: a done
//! realization whose `result.json` does not read is *damaged*, and `run` runs it again.

use crate::cli::{PlanArgs, SweepArgs};
use crate::error::{self, Failure};
use crate::layout::{Counts, Layout, Status};
use crate::plan::Realization;
use crate::select::select;
use std::io::Write;

/// Runs `sweep plan`.
pub fn plan(args: &PlanArgs) -> Result<(), Failure> {
    let (spec, plan) = crate::plan::load(&args.sweep.file).map_err(error::input)?;
    crate::plan::warn(&spec, &plan);
    let chosen = select(&plan, &args.select).map_err(error::input)?;
    let layout = Layout::new(&args.sweep.results, &plan.name);
    let width = chosen.iter().map(|r| r.id.len()).max().unwrap_or(2).max(2);
    let mut out = std::io::stdout().lock();
    let mut write = || -> std::io::Result<()> {
        writeln!(out, "{:width$}  {:>20}  status", "id", "seed")?;
        for r in &chosen {
            writeln!(out, "{:width$}  {:>20}  {}", r.id, r.seed, word(&layout, r))?;
        }
        out.flush()
    };
    // A closed pipe (`sweep plan ... | head`) is not an error.
    let _ = write();
    Ok(())
}

/// Runs `sweep status`.
pub fn status(args: &SweepArgs) -> Result<(), Failure> {
    let (_, plan) = crate::plan::load(&args.file).map_err(error::input)?;
    let layout = Layout::new(&args.results, &plan.name);
    let mut counts = Counts::default();
    let mut damaged = Vec::new();
    if layout.realizations().is_dir() {
        for r in &plan.realizations {
            match layout.status_of(r) {
                Status::Done if !layout.result_reads(r) => damaged.push(r.id.as_str()),
                status => counts.add(status),
            }
        }
    } else {
        counts.pending = plan.realizations.len();
        eprintln!("note: {} does not exist yet: nothing of this sweep has run there", layout.realizations().display());
    }
    println!(
        "{}: {} realizations: {} done, {} pending, {} stale, {} failed, {} damaged ({})",
        plan.name,
        plan.realizations.len(),
        counts.done,
        counts.pending,
        counts.stale,
        counts.failed,
        damaged.len(),
        layout.root.display()
    );
    if let Some(first) = damaged.first() {
        eprintln!(
            "note: {} damaged realization(s) (a done.json, but a result.json that does not read), e.g. {}: `sweep run` runs \
             them again",
            damaged.len(),
            layout.dir(first).display()
        );
    }
    Ok(())
}

/// The status word of `r` in `plan`'s listing: [`Status::word`], or `damaged` for a done
/// realization whose `result.json` does not read ([`Layout::result_reads`]).
fn word(layout: &Layout, r: &Realization) -> &'static str {
    match layout.status_of(r) {
        Status::Done if !layout.result_reads(r) => "damaged",
        status => status.word(),
    }
}
