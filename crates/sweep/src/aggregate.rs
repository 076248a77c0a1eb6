//! `sweep aggregate`: the finished realizations of a plan summarised per group (every
//! identity field but the replica) into `summary.csv`, their wall-clock into `timing.csv`
//! (generation and analyses), and the paper comparison into `paper_comparison.csv`
//! ([`crate::paper`]). It records the sweep file it follows as the folder's `sweep.toml` and
//! `manifest.json`, as `run` does ([`crate::runner::record`]), so that `report` follows it too.
//!
//! For each quantity `x` over the `n` finished replicas of a group: `mean = Σx / n`,
//! `std` the sample standard deviation (`n - 1` in the denominator; empty for `n < 2`),
//! `sem = std / √n`, `min`, `max`. Sums run over replicas in plan order, and floats are written
//! in shortest round-trip form, so the same results give the same bytes whatever the thread
//! count, sharding or order of completion. A quantity missing in any replica (`phi_exact` of a
//! rotated case, a class the powder lacks) leaves its cells empty.

use crate::cli::AggregateArgs;
use crate::error::{self, Failure};
use crate::layout::{read_result, Done, Layout, Status};
use crate::output::{remove_if_there, write_atomic};
use crate::plan::{Plan, Realization};
use packing_core::RunResult;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// Runs `sweep aggregate`.
pub fn main(args: &AggregateArgs) -> Result<(), Failure> {
    let (spec, plan) = crate::plan::load(&args.sweep.file).map_err(error::input)?;
    crate::paper::check_given(args.reference.as_deref(), true)?;
    let layout = Layout::new(&args.sweep.results, &plan.name);
    if !layout.realizations().is_dir() {
        return Err(error::input(anyhow::anyhow!(
            "invalid --results = {}: no results of sweep '{}' there (run `sweep run` first)",
            args.sweep.results.display(),
            plan.name
        )));
    }
    // Every result stale (the file was edited, or the model changed): the summaries would
    // hold nothing, so nothing is written (a user saw summary.csv replaced by n = 0 rows).
    // Some stale among finished ones are left out with a warning, as `run` leaves those
    // outside its `--only` or `--shard`.
    let statuses: Vec<_> = plan
        .realizations
        .iter()
        .map(|r| {
            let (status, done) = layout.status_and_done(r);
            (r, status, done)
        })
        .collect();
    if !statuses.iter().any(|(_, s, _)| *s == Status::Done) {
        let next = format!(
            "nothing was written (summary.csv would hold none of them): `sweep aggregate` the file they ran with, or \
             `sweep run {} --rerun-stale` to run them again",
            args.sweep.file.display()
        );
        crate::runner::refuse_stale(&args.sweep.file, &layout, &statuses, &next).map_err(error::input)?;
    }
    crate::output::check_writable(&layout.root, "--results").map_err(error::input)?;
    // A Ctrl-C or SIGTERM lets the file being written be finished (killed at once, it left
    // its temporary file in the results folder); it stops before the summaries, or while it
    // reads the results for them.
    let stop = crate::runner::stop_on_ctrl_c("the file being written is finished first");
    // The summaries follow this file: so does the folder's record, which `report` reads.
    crate::runner::record(&layout, &args.sweep.file, &spec.text, &plan).map_err(error::input)?;
    if !main_for_until(&layout, &plan, args.reference.as_deref(), true, &stop).map_err(error::run)? {
        return Err(Failure::Interrupted(format!(
            "interrupted: the summaries in {} were not rewritten; run the same command again",
            layout.root.display()
        )));
    }
    Ok(())
}

/// A group of realizations and the results of those finished.
pub struct Group<'a> {
    /// The first realization (for the identity fields).
    pub first: &'a Realization,
    /// Realizations planned.
    pub planned: usize,
    /// Results of the finished ones, in replica order.
    pub results: Vec<RunResult>,
    /// Wall-clock seconds of their analyses, from `done.json` (`None` where not recorded).
    pub analysis_s: Vec<Option<f64>>,
}

/// Writes summary.csv, timing.csv and (with reference tables) paper_comparison.csv. Without
/// readable reference tables an earlier paper_comparison.csv is removed when `drop_stale` is
/// set (`aggregate` and `run`: the summary it came from may have changed) and kept otherwise
/// (`report`, which only refreshes the summaries it reads and may run where the tables that
/// an earlier `aggregate --reference` used are not).
pub fn main_for(layout: &Layout, plan: &Plan, reference: Option<&Path>, drop_stale: bool) -> anyhow::Result<()> {
    let written = main_for_until(layout, plan, reference, drop_stale, &AtomicBool::new(false))?;
    debug_assert!(written, "never stopped");
    Ok(())
}

/// [`main_for`], or `false`, with nothing written, once `stop` is set: looked at before each
/// realization's results are read and once more before the first file is written (the
/// three files take a few ms; a sweep's thousands of results can take seconds to read).
pub fn main_for_until(
    layout: &Layout,
    plan: &Plan,
    reference: Option<&Path>,
    drop_stale: bool,
    stop: &AtomicBool,
) -> anyhow::Result<bool> {
    let stopped = || stop.load(Ordering::SeqCst);
    let mut statuses = Vec::with_capacity(plan.realizations.len());
    for r in &plan.realizations {
        if stopped() {
            return Ok(false);
        }
        statuses.push(layout.status_and_done(r));
    }
    let Some(Collected { groups, stale, unfinished, rerun }) = collect(layout, plan, statuses, stop)? else { return Ok(false) };
    if stopped() {
        return Ok(false);
    }
    let classes = plan.realizations.iter().map(|r| r.spec.powder.classes.len()).max().unwrap_or(0);
    let metrics = metrics(classes);
    write_csv(&layout.root.join("summary.csv"), summary_rows(plan, &groups, &metrics))?;
    write_csv(&layout.root.join("timing.csv"), timing_rows(plan, &groups))?;
    let reference = reference.map(Path::to_path_buf).unwrap_or_else(crate::paper::default_reference);
    match crate::paper::Reference::load(&reference) {
        Ok(table) => write_csv(&layout.root.join("paper_comparison.csv"), crate::paper::rows(plan, &groups, &table))?,
        Err(e) if !drop_stale => eprintln!("note: paper_comparison.csv left as it was: {e:#} (give --reference DIR)"),
        Err(e) => {
            // An earlier comparison would no longer match summary.csv.
            remove_if_there(&layout.root.join("paper_comparison.csv"), "the earlier comparison")?;
            eprintln!("note: skipping paper_comparison.csv: {e:#} (give --reference DIR)")
        }
    }
    let done: usize = groups.iter().map(|g| g.results.len()).sum();
    // What the others are (a user saw "11 of 12" while another process rewrote one).
    let [pending, failed] = unfinished;
    let mut others: Vec<String> = Vec::new();
    if pending > 0 {
        others.push(format!("{pending} pending: not run yet, interrupted, or being written by another process now"));
    }
    if failed > 0 {
        others.push(format!("{failed} failed"));
    }
    if !stale.is_empty() {
        others.push(format!("{} stale", stale.len()));
    }
    let others = if others.is_empty() { String::new() } else { format!(" ({})", others.join(", ")) };
    eprintln!(
        "aggregated {done} of {} realization(s){others} -> {}",
        plan.realizations.len(),
        layout.root.join("summary.csv").display()
    );
    if let Some(first) = rerun.first() {
        eprintln!(
            "warning: {} realization(s) were being run again by another process while they were read (e.g. {first}): \
             counted as pending, left out of the summaries; `sweep aggregate` again once they have finished",
            rerun.len()
        );
    }
    if let Some((first, _)) = stale.first() {
        // Which changed: the parameters (the file they ran with is kept) or the model.
        let other_model = stale.iter().filter(|(_, m)| *m).count();
        let made = match other_model {
            0 => "made with other parameters".to_string(),
            n if n == stale.len() => "made by another model version".to_string(),
            n => format!("made with other parameters or, {n} of them, by another model version"),
        };
        eprintln!(
            "warning: {} result(s) {made} (stale, e.g. {first}) are left out of the summaries; \
             `sweep run --rerun-stale` runs them again (or `sweep aggregate` the file they ran with: the folder keeps \
             earlier ones as sweep-<hash>.toml)",
            stale.len()
        );
    }
    Ok(true)
}

/// The ids of stale realizations, each with whether another model version made it.
type Stale<'a> = Vec<(&'a str, bool)>;

/// What [`collect`] found.
struct Collected<'a> {
    /// The groups in plan order, with the finished results.
    groups: Vec<Group<'a>>,
    /// The stale realizations (left out).
    stale: Stale<'a>,
    /// The numbers pending (those of `rerun` included) and failed.
    unfinished: [usize; 2],
    /// The ids of realizations done when their status was taken but no longer once their
    /// `result.json` was read: another process is running them again (left out, as pending).
    rerun: Vec<&'a str>,
}

/// The groups of `plan` in plan order, with the finished results read from disk, from the
/// `statuses` of its realizations ([`Layout::status_and_done`], in plan order). A realization
/// whose `done.json` has gone or changed since its status was taken is being run again by
/// another process (which removes its `result.json` too): it is counted as pending and named in
/// `rerun`, neither failing the summaries nor mixing in another run's result.
fn collect<'a>(
    layout: &Layout,
    plan: &'a Plan,
    statuses: Vec<(Status, Option<Done>)>,
    stop: &AtomicBool,
) -> anyhow::Result<Option<Collected<'a>>> {
    let mut groups: Vec<Group> = Vec::new();
    let mut stale = Vec::new();
    let mut unfinished = [0usize; 2];
    let mut rerun = Vec::new();
    for (r, status) in plan.realizations.iter().zip(statuses) {
        if stop.load(Ordering::SeqCst) {
            return Ok(None);
        }
        if groups.last().is_none_or(|g| g.first.group != r.group) {
            groups.push(Group { first: r, planned: 0, results: Vec::new(), analysis_s: Vec::new() });
        }
        let g = groups.last_mut().expect("a group");
        g.planned += 1;
        match status {
            (Status::Done, Some(done)) => {
                let read = read_result(&layout.dir(&r.id).join("result.json"), &r.case);
                if !layout.still_done(r, &done) {
                    rerun.push(r.id.as_str());
                    unfinished[0] += 1;
                    continue;
                }
                let (result, _) = read.map_err(|e| layout.damaged_result(&r.id, e))?;
                g.results.push(result);
                g.analysis_s.push(done.analysis_s);
            }
            // (Done always has its done.json.)
            (Status::Done, None) => unfinished[0] += 1,
            (Status::Stale, done) => stale.push((r.id.as_str(), done.is_some_and(|d| d.version != r.model_version()))),
            (Status::Pending, _) => unfinished[0] += 1,
            (Status::Failed, _) => unfinished[1] += 1,
        }
    }
    Ok(Some(Collected { groups, stale, unfinished, rerun }))
}

/// A quantity summarised per group.
#[derive(Debug, Clone, Copy)]
pub enum Metric {
    /// Touched-voxel packing fraction.
    PhiTouched,
    /// Centre-convention packing fraction.
    PhiCentre,
    /// Exact packing fraction.
    PhiExact,
    /// All blocks.
    CountTotal,
    /// Blocks of one class.
    Count(usize),
    /// Touched density of one class.
    Density(usize),
    /// Insertion trials.
    Trials,
}

impl Metric {
    /// Column prefix.
    pub fn name(self) -> String {
        match self {
            Metric::PhiTouched => "phi_touched".into(),
            Metric::PhiCentre => "phi_centre".into(),
            Metric::PhiExact => "phi_exact".into(),
            Metric::CountTotal => "count_total".into(),
            Metric::Count(k) => format!("count_{k}"),
            Metric::Density(k) => format!("density_touched_{k}"),
            Metric::Trials => "trials".into(),
        }
    }

    /// Its value in one result.
    pub fn value(self, r: &RunResult) -> Option<f64> {
        match self {
            Metric::PhiTouched => Some(r.phi_touched),
            Metric::PhiCentre => Some(r.phi_centre),
            Metric::PhiExact => r.phi_exact,
            Metric::CountTotal => Some(r.counts.iter().sum::<usize>() as f64),
            Metric::Count(k) => r.counts.get(k).map(|&c| c as f64),
            Metric::Density(k) => r.densities_touched.get(k).copied(),
            Metric::Trials => Some(r.trials as f64),
        }
    }
}

fn metrics(classes: usize) -> Vec<Metric> {
    let mut m = vec![Metric::PhiTouched, Metric::PhiCentre, Metric::PhiExact, Metric::CountTotal];
    m.extend((0..classes).map(Metric::Count));
    m.extend((0..classes).map(Metric::Density));
    m.push(Metric::Trials);
    m
}

/// Mean, std, sem, min, max of a sample, summed in the order given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stats {
    /// Sample size.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (`None` for n < 2).
    pub std: Option<f64>,
    /// Standard error of the mean (`None` for n < 2).
    pub sem: Option<f64>,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Stats {
    /// The statistics of `xs` (`None` when empty).
    pub fn of(xs: &[f64]) -> Option<Stats> {
        let n = xs.len();
        if n == 0 {
            return None;
        }
        let mean = xs.iter().sum::<f64>() / n as f64;
        let (std, sem) = if n > 1 {
            let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
            (Some(var.sqrt()), Some(var.sqrt() / (n as f64).sqrt()))
        } else {
            (None, None)
        };
        let min = xs.iter().copied().fold(f64::INFINITY, f64::min);
        let max = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(Stats { n, mean, std, sem, min, max })
    }

    /// The statistics of a metric over a group (`None` if any result lacks it).
    pub fn of_metric(results: &[RunResult], m: Metric) -> Option<Stats> {
        let xs: Option<Vec<f64>> = results.iter().map(|r| m.value(r)).collect();
        Stats::of(&xs?)
    }
}

/// A CSV table: header and rows built side by side from one list of columns.
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Cells.
    pub rows: Vec<Vec<String>>,
}

/// Shortest round-trip form; empty for `None`.
pub fn num(x: Option<f64>) -> String {
    x.map(|x| format!("{x}")).unwrap_or_default()
}

/// The identity columns of a group: group, shape, powder, case (`-` for spheres), pressure,
/// swept parameters.
pub fn identity(plan: &Plan, first: &Realization) -> (Vec<String>, Vec<String>) {
    let mut header: Vec<String> = ["group", "shape", "powder", "case", "pressure"].map(String::from).to_vec();
    header.extend(plan.axis_keys.iter().cloned());
    let mut row = vec![
        first.group.clone(),
        first.shape.word().to_string(),
        first.powder.clone(),
        first.case.clone(),
        first.pressure.clone(),
    ];
    row.extend(first.axes.iter().cloned());
    (header, row)
}

fn summary_rows(plan: &Plan, groups: &[Group], metrics: &[Metric]) -> Table {
    let mut header = Vec::new();
    let mut rows = Vec::new();
    for g in groups {
        let (h, mut row) = identity(plan, g.first);
        header = h;
        header.extend(["n", "planned"].map(String::from));
        row.push(g.results.len().to_string());
        row.push(g.planned.to_string());
        for &m in metrics {
            let s = Stats::of_metric(&g.results, m);
            for (stat, v) in [
                ("mean", s.map(|s| s.mean)),
                ("std", s.and_then(|s| s.std)),
                ("sem", s.and_then(|s| s.sem)),
                ("min", s.map(|s| s.min)),
                ("max", s.map(|s| s.max)),
            ] {
                header.push(format!("{}_{stat}", m.name()));
                row.push(num(v));
            }
        }
        rows.push(row);
    }
    Table { header, rows }
}

fn timing_rows(plan: &Plan, groups: &[Group]) -> Table {
    let mut header = Vec::new();
    let mut rows = Vec::new();
    for g in groups {
        let (h, mut row) = identity(plan, g.first);
        header = h;
        let xs: Vec<f64> = g.results.iter().map(|r| r.elapsed_s).collect();
        let s = Stats::of(&xs);
        // The analyses' times only when every replica has one (results of older versions
        // lack it).
        let analyses: Option<Vec<f64>> = g.analysis_s.iter().copied().collect();
        let a = analyses.as_deref().and_then(Stats::of);
        let total = |v: &[f64]| v.iter().sum::<f64>();
        let analysis_total = analyses.as_deref().map(total);
        let ratio = analysis_total.filter(|_| total(&xs) > 0.0).map(|t| t / total(&xs));
        for (name, v) in [
            ("n", Some(g.results.len() as f64)),
            ("elapsed_s_mean", s.map(|s| s.mean)),
            ("elapsed_s_min", s.map(|s| s.min)),
            ("elapsed_s_max", s.map(|s| s.max)),
            ("elapsed_s_total", s.map(|_| total(&xs))),
            ("analysis_s_mean", a.map(|a| a.mean)),
            ("analysis_s_max", a.map(|a| a.max)),
            ("analysis_s_total", analysis_total.filter(|_| a.is_some())),
            ("analysis_per_generation", ratio),
        ] {
            header.push(name.into());
            row.push(num(v));
        }
        rows.push(row);
    }
    Table { header, rows }
}

/// Writes a table atomically (no file when there are no rows and no header).
pub fn write_csv(path: &Path, t: Table) -> anyhow::Result<()> {
    write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record(&t.header)?;
        for row in &t.rows {
            out.write_record(row)?;
        }
        out.flush()?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A realization that another process runs again between the listing of the finished
    /// ones and the reading of their results (a shard removes `done.json` first, then
    /// `result.json`) is left out as pending and named, neither failing the aggregate (it did:
    /// "unreadable result") nor mixing in the result of another run (one with other
    /// parameters, finished meanwhile); those still done as listed are read.
    #[test]
    fn a_realization_run_again_while_read_is_left_out() {
        let text = "name = 'r'\nseed = 3\nreplicas = 4\npowders = ['fine']\ncases = ['I']\n[defaults]\nfail_limit = 50\n\
                    [analysis]\nrdf = false\ncorrelation = false\norientation = false\nkinetics = false\n";
        let (_tmp, plan, layout) = crate::runner::run_sweep_for_test(text);
        let statuses: Vec<_> = plan.realizations.iter().map(|r| layout.status_and_done(r)).collect();
        assert!(statuses.iter().all(|(s, _)| *s == Status::Done));
        let dir = |k: usize| layout.dir(&plan.realizations[k].id);
        // Realization 1: a rerun has begun (done.json, then result.json removed).
        std::fs::remove_file(dir(1).join("done.json")).unwrap();
        std::fs::remove_file(dir(1).join("result.json")).unwrap();
        // Realization 2: a rerun with other parameters has finished.
        let mut other: Done = crate::layout::read_json(&dir(2).join("done.json")).unwrap();
        other.params_hash = "another".into();
        let mut result: serde_json::Value = crate::layout::read_json(&dir(2).join("result.json")).unwrap();
        result["phi_touched"] = serde_json::json!(0.99);
        std::fs::write(dir(2).join("result.json"), serde_json::to_vec(&result).unwrap()).unwrap();
        std::fs::write(dir(2).join("done.json"), serde_json::to_vec(&other).unwrap()).unwrap();
        let c = collect(&layout, &plan, statuses, &AtomicBool::new(false)).map_err(|e| format!("{e:#}")).unwrap().unwrap();
        assert_eq!(c.rerun, [plan.realizations[1].id.as_str(), plan.realizations[2].id.as_str()]);
        assert_eq!(c.unfinished, [2, 0]);
        assert_eq!(c.groups.len(), 1);
        assert_eq!(c.groups[0].results.len(), 2);
        assert!(c.groups[0].results.iter().all(|r| r.phi_touched != 0.99), "no result of another run");
        assert_eq!(c.groups[0].planned, 4);
    }

    #[test]
    fn stats_by_hand() {
        let s = Stats::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!(s.mean, 2.5);
        let std = (5.0f64 / 3.0).sqrt();
        assert!((s.std.unwrap() - std).abs() < 1e-15);
        assert!((s.sem.unwrap() - std / 2.0).abs() < 1e-15);
        assert_eq!((s.min, s.max), (1.0, 4.0));
        let one = Stats::of(&[7.0]).unwrap();
        assert_eq!((one.mean, one.std, one.sem), (7.0, None, None));
        assert!(Stats::of(&[]).is_none());
    }
}
