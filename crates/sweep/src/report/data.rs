//! A sweep's results folder read back for the report: the plan (from the folder's copy of
//! the sweep file) and, per group in plan order, the finished replicas with their
//! `result.json` and `blocks.csv` (or `spheres.csv`). Only realizations that are *done* with
//! the plan's parameters enter (see [`crate::layout`]); stale, failed and pending ones are
//! counted.

use crate::layout::{Counts, Layout, Status};
use crate::plan::{Plan, Realization};
use anyhow::Context;
use packing_core::io::read_blocks;
use packing_core::spheres::{read_spheres, SphereRow};
use packing_core::{BlockRow, RunResult};
use std::path::Path;

/// One finished realization.
pub struct Replica {
    /// Realization id.
    pub id: String,
    /// Its result record.
    pub result: RunResult,
    /// Its block table (empty for sphere fillers).
    pub blocks: Vec<BlockRow>,
    /// Its sphere table (empty for block fillers).
    pub spheres: Vec<SphereRow>,
    /// Filler shape from result.json's `shape` field (`"blocks"` when absent).
    pub shape: String,
}

/// The finished replicas of one group (every identity field but the replica).
pub struct GroupData<'a> {
    /// The group's first realization (identity fields, resolved spec).
    pub first: &'a Realization,
    /// Finished replicas, in replica order.
    pub replicas: Vec<Replica>,
}

impl GroupData<'_> {
    /// Whether the group has finished replicas of block fillers (what the block analyses
    /// and pictures need).
    pub fn has_blocks(&self) -> bool {
        self.replicas.first().is_some_and(|r| r.shape == "blocks")
    }

    /// Whether the group has finished replicas.
    pub fn is_finished(&self) -> bool {
        !self.replicas.is_empty()
    }

    /// Whether the group has finished replicas of sphere fillers (SPEC R17).
    pub fn has_spheres(&self) -> bool {
        self.replicas.first().is_some_and(|r| r.shape == "spheres")
    }
}

/// Reads the plan from `<dir>/sweep.toml`.
pub fn plan_of(dir: &Path) -> anyhow::Result<Plan> {
    let file = dir.join("sweep.toml");
    let give = "give the results folder, e.g. results/paper-table3, written by `sweep run`";
    anyhow::ensure!(dir.exists(), "invalid RESULTS_DIR = {}: no such folder ({give})", dir.display());
    anyhow::ensure!(dir.is_dir(), "invalid RESULTS_DIR = {}: a file, not a folder ({give}, not the sweep file)", dir.display());
    anyhow::ensure!(
        file.is_file(),
        "invalid RESULTS_DIR = {}: no sweep.toml there, so it is not a sweep's results folder \
         (give e.g. results/paper-table3, written by `sweep run`)",
        dir.display()
    );
    let (_, plan) = crate::plan::load(&file)?;
    anyhow::ensure!(
        dir.join("realizations").is_dir(),
        "invalid RESULTS_DIR = {}: no realizations/ folder (run `sweep run` first)",
        dir.display()
    );
    Ok(plan)
}

/// The groups of `plan` in plan order with their finished replicas, and the status counts.
pub fn groups<'a>(layout: &Layout, plan: &'a Plan) -> anyhow::Result<(Vec<GroupData<'a>>, Counts)> {
    let statuses = plan.realizations.iter().map(|r| layout.status_and_done(r)).collect();
    groups_of(layout, plan, statuses)
}

/// [`groups`] from the `statuses` of `plan`'s realizations ([`Layout::status_and_done`], in
/// plan order). A realization whose `done.json` has gone or changed once its files are read
/// ([`Layout::still_done`]: another process runs it again) is counted as pending and left out,
/// with a warning naming it, instead of failing the report or mixing in another run's files.
fn groups_of<'a>(
    layout: &Layout,
    plan: &'a Plan,
    statuses: Vec<(Status, Option<crate::layout::Done>)>,
) -> anyhow::Result<(Vec<GroupData<'a>>, Counts)> {
    let mut groups: Vec<GroupData> = Vec::new();
    let mut counts = Counts::default();
    let mut rerun = Vec::new();
    for (r, (status, done)) in plan.realizations.iter().zip(statuses) {
        if groups.last().is_none_or(|g| g.first.group != r.group) {
            groups.push(GroupData { first: r, replicas: Vec::new() });
        }
        let Some(done) = done.filter(|_| status == Status::Done) else {
            counts.add(status);
            continue;
        };
        let replica = read_replica(layout, r);
        if !layout.still_done(r, &done) {
            rerun.push(r.id.as_str());
            counts.add(Status::Pending);
            continue;
        }
        counts.add(Status::Done);
        groups.last_mut().expect("a group").replicas.push(replica?);
    }
    if let Some(first) = rerun.first() {
        eprintln!(
            "warning: {} realization(s) were being run again by another process while they were read (e.g. {first}): \
             counted as pending, left out of the report; `sweep report` again once they have finished",
            rerun.len()
        );
    }
    Ok((groups, counts))
}

/// Reads a done realization's `result.json` and its table, whose rows must be the fillers `result.json` counts;
/// errors say how to have it made again.
fn read_replica(layout: &Layout, r: &Realization) -> anyhow::Result<Replica> {
    let dir = layout.dir(&r.id);
    let read = crate::layout::read_result(&dir.join("result.json"), &r.case);
    let (result, shape) = read.map_err(|e| layout.damaged_result(&r.id, e))?;
    let table = |name: &str| -> anyhow::Result<std::io::BufReader<std::fs::File>> {
        let path = dir.join(name);
        let file = std::fs::File::open(&path).with_context(|| format!("{}: cannot read", path.display()));
        Ok(std::io::BufReader::new(file.map_err(|e| layout.damaged(&r.id, e))?))
    };
    let bad = |name: &str, kind: &str, e: packing_core::io::TableError| {
        layout.damaged(&r.id, anyhow::Error::new(e).context(format!("{}: bad {kind} table", dir.join(name).display())))
    };
    let (blocks, spheres) = if shape == "blocks" {
        (read_blocks(table("blocks.csv")?).map_err(|e| bad("blocks.csv", "block", e))?, Vec::new())
    } else {
        (Vec::new(), read_spheres(table("spheres.csv")?).map_err(|e| bad("spheres.csv", "sphere", e))?)
    };
    // A table cut short at a line's end parses: its rows must be the fillers result.json counts.
    let (name, rows) = if shape == "blocks" { ("blocks.csv", blocks.len()) } else { ("spheres.csv", spheres.len()) };
    let placed: usize = result.counts.iter().sum();
    if rows != placed {
        let path = dir.join(name);
        let e =
            anyhow::anyhow!("{}: {rows} rows, but result.json counts {placed} (cut short, or overwritten since)", path.display());
        return Err(layout.damaged(&r.id, e));
    }
    Ok(Replica { id: r.id.clone(), result, blocks, spheres, shape })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A realization that another process runs again between the listing of the finished
    /// ones and the reading of their files (a shard removes `done.json` first, then
    /// `result.json`) is left out as pending, neither failing the report (it did: "unreadable
    /// result") nor mixing in the files of another run; those still done as listed are read.
    #[test]
    fn a_realization_run_again_while_read_is_left_out() {
        let text = "name = 'r'\nseed = 3\nreplicas = 3\npowders = ['fine']\ncases = ['I']\n[defaults]\nfail_limit = 50\n\
                    [analysis]\nrdf = false\ncorrelation = false\norientation = false\nkinetics = false\n";
        let (_tmp, plan, layout) = crate::runner::run_sweep_for_test(text);
        let statuses: Vec<_> = plan.realizations.iter().map(|r| layout.status_and_done(r)).collect();
        // Realization 1: a rerun has begun (done.json, then result.json removed).
        let dir = layout.dir(&plan.realizations[1].id);
        std::fs::remove_file(dir.join("done.json")).unwrap();
        std::fs::remove_file(dir.join("result.json")).unwrap();
        let (groups, counts) = groups_of(&layout, &plan, statuses).map_err(|e| format!("{e:#}")).unwrap();
        assert_eq!((counts.done, counts.pending), (2, 1));
        let ids: Vec<&str> = groups[0].replicas.iter().map(|r| r.id.as_str()).collect();
        assert_eq!(ids, [plan.realizations[0].id.as_str(), plan.realizations[2].id.as_str()]);
    }

    /// A block table cut short at a line's end still parses: the report drew its sections, 3D view, RDFs and
    /// Table 5 from 10 of a realization's blocks without a word. Its rows are checked against `result.json`'s
    /// counts, and such a table is damaged, an error naming it (exit 1), as a table cut mid-line is.
    #[test]
    fn a_block_table_cut_short_at_a_line_end_is_damaged() {
        let text = "name = 'cut'\nseed = 3\nreplicas = 2\npowders = ['fine']\ncases = ['I']\n[defaults]\nfail_limit = 50\n\
                    [analysis]\nrdf = false\ncorrelation = false\norientation = false\nkinetics = false\n";
        let (_tmp, plan, layout) = crate::runner::run_sweep_for_test(text);
        let (read, _) = groups(&layout, &plan).map_err(|e| format!("{e:#}")).unwrap();
        let placed: usize = read[0].replicas[1].result.counts.iter().sum();
        assert!(placed > 10 && read[0].replicas[1].blocks.len() == placed);
        let path = layout.dir(&plan.realizations[1].id).join("blocks.csv");
        let table = std::fs::read_to_string(&path).unwrap();
        let kept: Vec<&str> = table.lines().take(11).collect();
        std::fs::write(&path, kept.join("\n") + "\n").unwrap();
        let err = groups(&layout, &plan).err().map(|e| format!("{e:#}")).unwrap_or_default();
        assert!(err.contains("blocks.csv") && err.contains(&format!("10 rows, but result.json counts {placed}")), "{err}");
    }
}
