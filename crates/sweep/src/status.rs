//! `sweep plan` (one line per realization: id, seed, status) and `sweep status` (counts).
//! Both read only the small `done.json`/`error.json` sidecars, never results.

use crate::cli::{PlanArgs, SweepArgs};
use crate::error::{self, Failure};
use crate::layout::{Counts, Layout};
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
            writeln!(out, "{:width$}  {:>20}  {}", r.id, r.seed, layout.status_of(r).word())?;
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
    if layout.realizations().is_dir() {
        for r in &plan.realizations {
            counts.add(layout.status_of(r));
        }
    } else {
        counts.pending = plan.realizations.len();
        eprintln!("note: {} does not exist yet: nothing of this sweep has run there", layout.realizations().display());
    }
    println!(
        "{}: {} realizations: {} done, {} pending, {} stale, {} failed ({})",
        plan.name,
        plan.realizations.len(),
        counts.done,
        counts.pending,
        counts.stale,
        counts.failed,
        layout.root.display()
    );
    Ok(())
}
