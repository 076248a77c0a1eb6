//! `sweep report RESULTS_DIR`: the paper's tables and figures from a sweep's results folder
//! (e.g. `results/paper-table3`), written into that folder:
//!
//! ```text
//! report.md                       Tables 3–6 (ours ± sem beside the paper's) and the figures
//! rdf_summary.csv  correlation_summary.csv  orientation_summary.csv  kinetics_summary.csv
//! fig4_slices.png  fig5_3d.png  fig6_phi_vs_volume_ratio.png  fig7_kinetics.png
//! fig8_rdf_<powder>.png  fig8_spheres_rdf_<powder>.png  fig9_correlation_<powder>.png
//! ```
//!
//! All four summaries are written for every folder: for spheres alone the two of the blocks'
//! orientations (R14, R15), `correlation_summary.csv` and `orientation_summary.csv`, hold
//! their header lines only, and report.md's Files section says so.
//!
//! The pipeline: read the plan from the folder's `sweep.toml` and the finished replicas
//! ([`data`]); aggregate them afresh into `summary.csv`, `timing.csv` and
//! `paper_comparison.csv` ([`crate::aggregate`], so the tables always hold the realizations
//! the report reads, whatever an earlier `sweep aggregate` or a copy left there); run
//! the analyses on every replica and write their summaries ([`analysis_summary`]); draw the
//! figures ([`figures`]); assemble `report.md` from the summaries ([`tables`], [`markdown`]).

pub mod analysis_summary;
pub mod data;
pub mod figures;
pub mod markdown;
pub mod tables;

use crate::cli::ReportArgs;
use crate::error::{self, Failure};
use crate::layout::Layout;
use crate::output::write_atomic;
use analysis_summary::GroupAnalysis;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Runs `sweep report`.
pub fn main(args: &ReportArgs) -> Result<(), Failure> {
    let plan = data::plan_of(&args.dir).map_err(error::input)?;
    crate::paper::check_given(args.reference.as_deref(), false)?;
    crate::output::check_writable(&args.dir, "RESULTS_DIR").map_err(error::input)?;
    let layout = Layout { root: args.dir.clone() };
    let (groups, counts) = data::groups(&layout, &plan).map_err(error::run)?;
    // Nothing to report on is bad input (exit 2, nothing written), as for `aggregate`; but
    // failed realizations keep their exit 1.
    nothing_finished(&args.dir, &counts).map_err(if counts.failed > 0 { error::run } else { error::input })?;
    // A Ctrl-C or SIGTERM stops the report after the step it is in, each file written whole
    // (killed at once, it left the temporary file of the figure it was drawing).
    let stop = crate::runner::stop_on_ctrl_c("the report stops after the step it is in");
    if !run(&layout, &plan, &groups, &counts, args.reference.as_deref(), &stop).map_err(error::run)? {
        return Err(Failure::Interrupted(format!(
            "interrupted: {} was not written (the summaries and figures written before stay, the earlier report.md is \
             removed); run the same command again",
            args.dir.join("report.md").display()
        )));
    }
    Ok(())
}

/// An error when no realization of the folder has finished.
fn nothing_finished(dir: &std::path::Path, counts: &crate::layout::Counts) -> anyhow::Result<()> {
    anyhow::ensure!(
        counts.done > 0,
        "{}: no finished realization to report on ({} pending, {} stale, {} failed; run `sweep run` first, \
         with --rerun-stale for results made by other parameters or another model version; stale results made \
         with an earlier sweep file it kept as sweep-<hash>.toml are reported after `sweep aggregate` of that file)",
        dir.display(),
        counts.pending,
        counts.stale,
        counts.failed
    );
    Ok(())
}

/// Removes an earlier `report.md`, then aggregates, summarises, draws and writes
/// `report.md`; `false` when `stop` was set (a Ctrl-C), looked at between these steps:
/// `report.md` is then not written.
fn run(
    layout: &Layout,
    plan: &crate::plan::Plan,
    groups: &[data::GroupData],
    counts: &crate::layout::Counts,
    reference: Option<&std::path::Path>,
    stop: &AtomicBool,
) -> anyhow::Result<bool> {
    let dir = &layout.root;
    let stopped = || stop.load(Ordering::SeqCst);
    // An earlier report.md describes the summaries and figures that this report replaces: it
    // goes first, so that a report stopped halfway leaves none, not one that no longer
    // matches the files beside it.
    crate::output::remove_if_there(&dir.join("report.md"), "the earlier report.md")?;
    if !crate::aggregate::main_for_until(layout, plan, reference, false, stop)? {
        return Ok(false);
    }
    // Groups and their replicas on all cores, collected in plan order.
    let analyses: Vec<GroupAnalysis> = groups.par_iter().map(GroupAnalysis::of).collect();
    if stopped() {
        return Ok(false);
    }
    analysis_summary::write(dir, plan, groups, &analyses)?;
    let reference = reference.map(std::path::Path::to_path_buf).unwrap_or_else(crate::paper::default_reference);
    let text = markdown::build(dir, plan, groups, &analyses, counts, &reference)?;
    if stopped() {
        return Ok(false);
    }
    write_atomic(&dir.join("report.md"), |w| Ok(std::io::Write::write_all(w, text.as_bytes())?))?;
    eprintln!("report of {} realization(s) -> {}", counts.done, dir.join("report.md").display());
    Ok(true)
}
