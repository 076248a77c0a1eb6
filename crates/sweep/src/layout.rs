//! The results folder of a sweep and the state of each realization in it.
//!
//! ```text
//! <results>/<name>/
//!   sweep.toml            copy of the sweep file
//!   manifest.json         the plan: id, seed, params_hash and identity of every realization
//!   summary.csv  timing.csv  paper_comparison.csv        (sweep aggregate)
//!   realizations/<id>/
//!     blocks.csv  result.json                            (the contract of `sweep single`)
//!     done.json           {id, seed, params_hash, version, analysis_s}: written last, marks it finished
//!     error.json          {id, seed, params_hash, error}: the last attempt failed
//! ```
//!
//! A realization is *done* when its `done.json` carries the plan's parameter hash and its files
//! are there ([`Layout::is_complete`]: `result.json`, the packing's table and every analysis
//! file its settings ask for exist and are not empty), *failed* when an `error.json`
//! is there, *stale* when a `done.json` with another hash is there, and *pending* otherwise
//! (never finished, interrupted, or with files lost since: it runs again). A done one whose
//! `result.json` does not parse is run again too, and `status` and `plan` call it *damaged*
//! ([`Layout::result_reads`]).

use crate::plan::{Plan, Realization};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The state of one realization in a results folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Finished with the current parameters.
    Done,
    /// Not run yet (or interrupted).
    Pending,
    /// Finished with other parameters or by another model version: re-run only with
    /// `--rerun-stale`.
    Stale,
    /// The last attempt failed (see its error.json).
    Failed,
}

impl Status {
    /// The word used in listings.
    pub fn word(self) -> &'static str {
        match self {
            Status::Done => "done",
            Status::Pending => "pending",
            Status::Stale => "stale",
            Status::Failed => "failed",
        }
    }
}

/// The sidecar that marks a realization finished.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Done {
    /// Realization id.
    pub id: String,
    /// Its seed.
    pub seed: u64,
    /// The parameter hash it ran with.
    pub params_hash: String,
    /// Model version.
    pub version: String,
    /// Wall-clock seconds of the analyses (computing and writing them; not deterministic),
    /// for `timing.csv`. Absent in results written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub analysis_s: Option<f64>,
}

/// The record of a failed attempt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Failed {
    /// Realization id.
    pub id: String,
    /// Its seed.
    pub seed: u64,
    /// The parameter hash it ran with.
    pub params_hash: String,
    /// What went wrong.
    pub error: String,
}

/// One line of the manifest.
#[derive(Debug, Clone, Serialize)]
pub struct ManifestEntry<'a> {
    /// Realization id.
    pub id: &'a str,
    /// Group (id without the replica).
    pub group: &'a str,
    /// Filler shape (`blocks` or `spheres`).
    pub shape: &'a str,
    /// Powder name.
    pub powder: &'a str,
    /// Case name.
    pub case: &'a str,
    /// Pressure name.
    pub pressure: &'a str,
    /// Swept values.
    pub axes: &'a [String],
    /// Replica (1-based).
    pub replica: u32,
    /// Seed.
    pub seed: u64,
    /// Parameter hash.
    pub params_hash: &'a str,
}

/// The manifest: the whole plan, the same bytes from every process that writes it.
#[derive(Debug, Clone, Serialize)]
pub struct Manifest<'a> {
    /// Sweep name.
    pub name: &'a str,
    /// Model version.
    pub version: &'a str,
    /// Swept parameter names.
    pub axis_keys: &'a [String],
    /// Every realization.
    pub realizations: Vec<ManifestEntry<'a>>,
}

impl<'a> Manifest<'a> {
    /// The manifest of a plan.
    pub fn of(plan: &'a Plan) -> Self {
        Manifest {
            name: &plan.name,
            version: packing_core::MODEL_VERSION,
            axis_keys: &plan.axis_keys,
            realizations: plan
                .realizations
                .iter()
                .map(|r| ManifestEntry {
                    id: &r.id,
                    group: &r.group,
                    shape: r.shape.word(),
                    powder: &r.powder,
                    case: &r.case,
                    pressure: &r.pressure,
                    axes: &r.axes,
                    replica: r.replica,
                    seed: r.seed,
                    params_hash: &r.params_hash,
                })
                .collect(),
        }
    }
}

/// Paths inside one sweep's results folder.
#[derive(Debug, Clone)]
pub struct Layout {
    /// `<results>/<name>`.
    pub root: PathBuf,
}

impl Layout {
    /// The folder of sweep `name` under `results`.
    pub fn new(results: &Path, name: &str) -> Self {
        Layout { root: results.join(name) }
    }

    /// `realizations/`.
    pub fn realizations(&self) -> PathBuf {
        self.root.join("realizations")
    }

    /// One realization's folder.
    pub fn dir(&self, id: &str) -> PathBuf {
        self.realizations().join(id)
    }

    /// The state of a realization (its sidecars, and for a finished one its files: see the
    /// module docs). `status`, `plan`, `run`, `aggregate` and `report` all go by it.
    pub fn status_of(&self, r: &Realization) -> Status {
        self.status_and_done(r).0
    }

    /// [`Layout::status_of`] and the `done.json` it read (for its recorded times).
    pub fn status_and_done(&self, r: &Realization) -> (Status, Option<Done>) {
        let dir = self.dir(&r.id);
        let done: Option<Done> = read_json(&dir.join("done.json"));
        let status = match &done {
            Some(d) if d.params_hash == r.params_hash => {
                if self.is_complete(r) {
                    Status::Done
                } else {
                    Status::Pending
                }
            }
            _ if dir.join("error.json").exists() => Status::Failed,
            Some(_) => Status::Stale,
            None => Status::Pending,
        };
        (status, done)
    }

    /// Whether realization `r` is still done as `done` (the `done.json` read when its status was
    /// taken) says: its `done.json` holds the same record now. A run removes `done.json` first,
    /// then `result.json`, and writes them again in the other order, so a file of `r` read
    /// between that status and this check, when it holds, is of the run that `done` records;
    /// when it does not, another process (a shard, a Slurm task) is running `r` again.
    pub fn still_done(&self, r: &Realization, done: &Done) -> bool {
        read_json::<Done>(&self.dir(&r.id).join("done.json")).as_ref() == Some(done)
    }

    /// `error` about a damaged table (`blocks.csv`, `spheres.csv`) of realization `id`, with
    /// what to do: remove its folder, and `sweep run` runs it again (`run` and `status` read
    /// `result.json` alone, and take the realization for done).
    pub fn damaged(&self, id: &str, error: anyhow::Error) -> anyhow::Error {
        anyhow::anyhow!("{error:#} (remove {} and `sweep run` runs this realization again)", self.dir(id).display())
    }

    /// `error` about realization `id`'s `result.json` that does not read: `sweep run` runs it
    /// again as it is ([`Layout::result_reads`]; `status` calls it damaged).
    pub fn damaged_result(&self, id: &str, error: anyhow::Error) -> anyhow::Error {
        anyhow::anyhow!("{error:#} (`sweep run` runs {} again)", self.dir(id).display())
    }

    /// Whether realization `r`'s `result.json` reads as a result ([`read_result`]). `run` skips a
    /// done realization only when it does, and `status` and `plan` call one that does not
    /// *damaged*: its files are all there ([`Layout::is_complete`]) but its `result.json` was cut
    /// short or overwritten since, and `run` runs it again.
    pub fn result_reads(&self, r: &Realization) -> bool {
        read_result(&self.dir(&r.id).join("result.json"), &r.case).is_ok()
    }

    /// Whether a finished realization's files are all there: `result.json`, its table
    /// (`blocks.csv` or `spheres.csv`) and the analysis files its settings ask for exist and
    /// are not empty. Metadata only. (Every file is written atomically, so only a file removed or
    /// emptied since can fail this; one damaged inside is found when it is read: `run`,
    /// `status` and `plan` parse `result.json`, [`Layout::result_reads`], and `run` runs the
    /// realization again if it does not parse.)
    pub fn is_complete(&self, r: &Realization) -> bool {
        let dir = self.dir(&r.id);
        let table = match r.shape {
            crate::spec::Shape::Blocks => "blocks.csv",
            crate::spec::Shape::Spheres => "spheres.csv",
        };
        let present = |f: &str| std::fs::metadata(dir.join(f)).is_ok_and(|m| m.is_file() && m.len() > 0);
        present("result.json")
            && present(table)
            && crate::analyses::FILES.iter().filter(|f| r.analysis.writes(f)).all(|f| present(f))
    }
}

/// Reads a small JSON file; `None` when it is missing or does not parse.
pub fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Option<T> {
    let bytes = std::fs::read(path).ok()?;
    serde_json::from_slice(&bytes).ok()
}

/// Reads a realization's `result.json` as a block [`packing_core::RunResult`]; a sphere record
/// (`"shape": "spheres"`, SPEC R17) gets the block record's fields it lacks (`case` as
/// given, zero angle ranges, `sieve_rejections` = its `prefilter_rejections`), so the
/// summaries read both alike. Returns the record and its shape (`"blocks"` when absent).
pub fn read_result(path: &Path, case: &str) -> anyhow::Result<(packing_core::RunResult, String)> {
    use anyhow::Context;
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let raw: serde_json::Value = serde_json::from_str(&text).with_context(|| format!("{}: unreadable result", path.display()))?;
    as_run_result(raw, case).with_context(|| format!("{}: unreadable result", path.display()))
}

/// A result record (block or sphere, as JSON) as a block [`packing_core::RunResult`]; see
/// [`read_result`].
pub fn as_run_result(mut raw: serde_json::Value, case: &str) -> anyhow::Result<(packing_core::RunResult, String)> {
    let shape = raw.get("shape").and_then(|s| s.as_str()).unwrap_or("blocks").to_string();
    if shape != "blocks" {
        if let Some(o) = raw.as_object_mut() {
            o.entry("case").or_insert_with(|| serde_json::json!(case));
            o.entry("angle_ranges").or_insert_with(|| serde_json::json!({"theta_x": 0.0, "theta_y": 0.0, "theta_z": 0.0}));
            let prefilter = o.get("prefilter_rejections").cloned().unwrap_or(serde_json::json!(0));
            o.entry("sieve_rejections").or_insert(prefilter);
        }
    }
    Ok((serde_json::from_value(raw)?, shape))
}

/// Counts of each status.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    /// Done.
    pub done: usize,
    /// Pending.
    pub pending: usize,
    /// Stale.
    pub stale: usize,
    /// Failed.
    pub failed: usize,
}

impl Counts {
    /// Adds one status.
    pub fn add(&mut self, s: Status) {
        match s {
            Status::Done => self.done += 1,
            Status::Pending => self.pending += 1,
            Status::Stale => self.stale += 1,
            Status::Failed => self.failed += 1,
        }
    }
}
