//! `sweep run`: the pending realizations of a plan on a rayon pool, each written as it
//! finishes, then the aggregation.
//!
//! Resume: a realization whose `done.json` carries the plan's parameter hash (and whose
//! `result.json` parses) is skipped; a stale one (other hash) among those chosen refuses the
//! run (exit 2, nothing written) unless `--rerun-stale` runs it again; pending and failed
//! ones run. Every file is written atomically, and
//! `done.json` last, so a process killed at any point leaves nothing that looks finished.
//! Several processes may run different shards into one results folder: they share only
//! `sweep.toml` and `manifest.json`, which every process writes with the same bytes.
//! Ctrl-C or SIGTERM asks every running realization to stop (the observer returns `Break`),
//! lets the pool drain and says how to resume; a second Ctrl-C exits at once.

use crate::cli::RunArgs;
use crate::error::{self, Failure};
use crate::layout::{Done, Failed, Layout, Manifest, Status};
use crate::output::{write_atomic, write_json, write_realization, write_sphere_realization, Written};
use crate::plan::{Plan, Realization};
use crate::progress::SweepProgress;
use crate::select::select;
use crate::spec::Shape;
use anyhow::{anyhow, Context};
use packing_core::spheres::run_spheres;
use packing_core::{run, RunError};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// How one realization ended.
enum Outcome {
    Done,
    Failed(String),
    Cancelled,
}

/// The largest `--threads` accepted.
const MAX_THREADS: usize = 4096;

/// The worker count without `--threads`: `RAYON_NUM_THREADS` when it is a positive integer,
/// as rayon's own pools (and so `sweep report`) take it, else every core. Without it,
/// `RAYON_NUM_THREADS=1` left `run` on all cores (the walkthrough's find).
fn default_threads() -> usize {
    let env = std::env::var("RAYON_NUM_THREADS").ok().and_then(|v| v.trim().parse::<usize>().ok()).filter(|&n| n > 0);
    env.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).min(MAX_THREADS)
}

/// Runs `sweep run`.
pub fn main(args: &RunArgs) -> Result<(), Failure> {
    let (spec, plan) = crate::plan::load(&args.sweep.file).map_err(error::input)?;
    let chosen = select(&plan, &args.select).map_err(error::input)?;
    crate::paper::check_given(args.reference.as_deref(), true)?;
    let threads = match args.threads {
        Some(0) => return Err(error::input(anyhow!("invalid --threads = 0: at least one thread is needed"))),
        Some(n) if n > MAX_THREADS => {
            return Err(error::input(anyhow!(
                "invalid --threads = {n}: at most {MAX_THREADS} (one realization runs on one thread)"
            )))
        }
        Some(n) => n,
        None => default_threads(),
    };
    let layout = Layout::new(&args.sweep.results, &plan.name);
    crate::plan::warn(&spec, &plan);
    // (One look at each chosen realization's done.json, for the refusal and the work list.)
    let statuses: Vec<(&Realization, Status, Option<Done>)> = chosen
        .iter()
        .map(|r| {
            let (status, done) = layout.status_and_done(r);
            (*r, status, done)
        })
        .collect();
    if !args.rerun_stale {
        refuse_stale(&args.sweep.file, &layout, &statuses, "nothing was run or written: give --rerun-stale to run them again")
            .map_err(error::input)?;
    }
    // From here a Ctrl-C or SIGTERM sets the flag the run looks at (so that the records
    // `prepare` writes are finished, not left as temporary files).
    let stop = stop_on_ctrl_c("waiting for running realizations to cancel");
    prepare(&layout, &args.sweep.file, &spec.text, &plan).map_err(error::input)?;

    let mut todo = Vec::new();
    let mut already = 0;
    for (r, status, _) in &statuses {
        let dir = layout.dir(&r.id);
        match status {
            Status::Done if layout.result_reads(r) => {
                already += 1;
                if let Err(e) = remove_leftovers(&dir, false) {
                    eprintln!("warning: {e:#}");
                }
            }
            _ => todo.push(*r),
        }
    }
    // No more workers than realizations to run.
    let threads = threads.min(todo.len()).max(1);
    eprintln!("{}: {} to run on {threads} thread(s), {already} already done -> {}", plan.name, todo.len(), layout.root.display());

    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(error::run)?;
    let progress = SweepProgress::new(todo.len());
    let outcomes: Vec<(&Realization, Outcome)> =
        pool.install(|| todo.par_iter().map(|r| (*r, run_one(&layout, r, &stop, &progress))).collect());
    progress.clear();

    let failed: Vec<(&Realization, &String)> =
        outcomes.iter().filter_map(|(r, o)| if let Outcome::Failed(e) = o { Some((*r, e)) } else { None }).collect();
    let done = outcomes.iter().filter(|(_, o)| matches!(o, Outcome::Done)).count();
    let not_run = outcomes.len() - done - failed.len();

    // The summary follows this file, so the folder's record does again (an `aggregate` of
    // another file may have replaced it meanwhile; otherwise nothing is written).
    record(&layout, &args.sweep.file, &spec.text, &plan).map_err(error::run)?;
    crate::aggregate::main_for(&layout, &plan, args.reference.as_deref(), true).map_err(error::run)?;

    if stop.load(Ordering::SeqCst) {
        return Err(Failure::Interrupted(format!(
            "interrupted: {done} realization(s) finished, {not_run} not; finished results are kept: run the same command again to resume ({})",
            resume_command(args)
        )));
    }
    if !failed.is_empty() {
        let (r, e) = failed[0];
        return Err(error::run(anyhow!(
            "{} of {} realization(s) failed (each has an error.json in {}); first: {}: {e}",
            failed.len(),
            outcomes.len(),
            layout.realizations().display(),
            r.id
        )));
    }
    eprintln!("{}: {done} realization(s) run; results in {}", plan.name, layout.root.display());
    Ok(())
}

/// Refuses to run when realizations it was asked to run have results made with other
/// parameters (the sweep file or the model changed since): skipping them would rewrite
/// `summary.csv` without them and the folder's copy of the sweep file with one they were not
/// made with. (`sweep aggregate` refuses the same way when every result is stale.) Nothing
/// is written; the message ends with `next`, what the user can do instead. (Stale results
/// outside `--only` or `--shard` are left to the closing aggregate's warning.)
pub(crate) fn refuse_stale(
    file: &Path,
    layout: &Layout,
    statuses: &[(&Realization, Status, Option<Done>)],
    next: &str,
) -> anyhow::Result<()> {
    let stale: Vec<(&Realization, &Done)> =
        statuses.iter().filter_map(|(r, s, d)| if *s == Status::Stale { d.as_ref().map(|d| (*r, d)) } else { None }).collect();
    if stale.is_empty() {
        return Ok(());
    }
    let ids: Vec<&str> = stale.iter().take(3).map(|(r, _)| r.id.as_str()).collect();
    let more = if stale.len() > 3 { format!(" and {} more", stale.len() - 3) } else { String::new() };
    // Which changed: the model, or the parameters (the file they ran with is kept).
    let other_model: Vec<&(&Realization, &Done)> = stale.iter().filter(|(r, d)| d.version != r.model_version()).collect();
    let mut why = Vec::new();
    if let Some((r, d)) = other_model.first() {
        why.push(format!("{} made by another model version ({}, now {})", other_model.len(), d.version, r.model_version()));
    }
    if other_model.len() < stale.len() {
        why.push(format!(
            "{} made with other parameters (the sweep file changed since they ran; the one they ran with is kept in {} as \
             sweep.toml or an earlier sweep-<hash>.toml)",
            stale.len() - other_model.len(),
            layout.root.display()
        ));
    }
    anyhow::bail!(
        "{}: {} result(s) in {} are stale ({}): {}{more}; {next}",
        file.display(),
        stale.len(),
        layout.root.display(),
        why.join("; "),
        ids.join(", "),
    )
}

/// Warns of realization folders that the plan does not name (kept, and left out of the
/// summaries): results of an earlier version of the sweep file, or of another sweep file
/// with the same `name`.
fn warn_of_others(layout: &Layout, plan: &Plan) {
    let Ok(entries) = std::fs::read_dir(layout.realizations()) else { return };
    let ids: std::collections::HashSet<&str> = plan.realizations.iter().map(|r| r.id.as_str()).collect();
    let mut others: Vec<String> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|name| !name.starts_with('.') && !ids.contains(name.as_str()))
        .collect();
    if others.is_empty() {
        return;
    }
    others.sort();
    let more = if others.len() > 5 { format!(" and {} more", others.len() - 5) } else { String::new() };
    eprintln!(
        "warning: {} realization folder(s) in {} are not in this plan of '{}' (kept, left out of the summaries; \
         an earlier version of the sweep file, or another one with the same name?): {}{more}",
        others.len(),
        layout.realizations().display(),
        plan.name,
        others[..others.len().min(5)].join(", ")
    );
}

/// Creates the folders and writes the shared files (same bytes from every process).
fn prepare(layout: &Layout, file: &Path, text: &str, plan: &Plan) -> anyhow::Result<()> {
    warn_of_others(layout, plan);
    std::fs::create_dir_all(layout.realizations())
        .with_context(|| format!("invalid --results: cannot create {}", layout.realizations().display()))?;
    // Every realization's folder goes in there: find out now, before any runs, that it can.
    tempfile::tempdir_in(layout.realizations())
        .with_context(|| format!("invalid --results: cannot write into {}", layout.realizations().display()))?;
    record(layout, file, text, plan)
}

/// Writes the folder's record of the sweep its summaries follow: `sweep.toml` (the sweep
/// file's text, which `report` reads) and `manifest.json` (its plan), as `run` and `aggregate`
/// do. An earlier `sweep.toml` of another text is kept first ([`keep_earlier_copy`]), with a
/// note naming the copy and `file`, the sweep file now recorded. A file that already holds
/// these bytes is left as it is (the run's second record, at its end, mostly writes nothing).
pub fn record(layout: &Layout, file: &Path, text: &str, plan: &Plan) -> anyhow::Result<()> {
    let copy = layout.root.join("sweep.toml");
    let holds = |path: &Path, bytes: &[u8]| std::fs::read(path).is_ok_and(|b| b == bytes);
    let kept = keep_earlier_copy(layout, text)?;
    if !holds(&copy, text.as_bytes()) {
        write_atomic(&copy, |w| Ok(w.write_all(text.as_bytes())?))
            .with_context(|| format!("invalid --results: cannot write into {}", layout.root.display()))?;
    }
    let manifest = layout.root.join("manifest.json");
    let mut bytes = serde_json::to_vec_pretty(&Manifest::of(plan))?;
    bytes.push(b'\n');
    if !holds(&manifest, &bytes) {
        write_atomic(&manifest, |w| Ok(w.write_all(&bytes)?))?;
    }
    if let Some(kept) = kept {
        eprintln!(
            "note: {} held another sweep file: kept as {}; the summaries (and `sweep report`) now follow {}",
            copy.display(),
            kept.display(),
            file.display()
        );
    }
    Ok(())
}

/// Before the folder's copy of the sweep file (`sweep.toml`) is replaced by another text, keeps
/// it as `sweep-<hash>.toml` (the first 8 hex digits of its blake3), and returns that path:
/// results made with an earlier version of the file keep their record whatever is run since.
/// (Two processes doing it at once move the same bytes to the same name.)
fn keep_earlier_copy(layout: &Layout, text: &str) -> anyhow::Result<Option<PathBuf>> {
    let copy = layout.root.join("sweep.toml");
    let Ok(earlier) = std::fs::read(&copy) else { return Ok(None) };
    if earlier == text.as_bytes() {
        return Ok(None);
    }
    let kept = layout.root.join(format!("sweep-{}.toml", &blake3::hash(&earlier).to_hex()[..8]));
    match std::fs::rename(&copy, &kept) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(e).with_context(|| format!("cannot keep {} as {}", copy.display(), kept.display()))
        }
        Err(_) => Ok(None),
        Ok(()) => Ok(Some(kept)),
    }
}

/// A flag that the first Ctrl-C or SIGTERM sets (saying "stopping (signal): `message` (Ctrl-C
/// again to quit at once)"), for the run and its analyses to stop cleanly at their next check;
/// a second Ctrl-C exits at once with code 130. A second SIGTERM does not (GNU parallel's
/// default stop sequence sends three, 200 and 100 ms apart), and SIGHUP is left as it was
/// (ignored under `nohup`).
pub fn stop_on_ctrl_c(message: &'static str) -> Arc<AtomicBool> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let say = move |signal: &str| eprintln!("\nstopping ({signal}): {message} (Ctrl-C again to quit at once)");
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        if let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) {
            std::thread::spawn(move || {
                for signal in signals.forever() {
                    let again = flag.swap(true, Ordering::SeqCst);
                    if again && signal == SIGINT {
                        std::process::exit(130);
                    }
                    if !again {
                        say(if signal == SIGINT { "Ctrl-C" } else { "SIGTERM" });
                    }
                }
            });
        }
    }
    #[cfg(not(unix))]
    let _ = ctrlc::set_handler(move || {
        if flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        say("Ctrl-C");
    });
    stop
}

/// Runs, writes and records one realization.
fn run_one(layout: &Layout, r: &Realization, stop: &AtomicBool, progress: &SweepProgress) -> Outcome {
    if stop.load(Ordering::SeqCst) {
        return Outcome::Cancelled;
    }
    let mut line = progress.start(&r.id, stop);
    let dir = layout.dir(&r.id);
    let attempt = (|| -> anyhow::Result<Option<Written>> {
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        clear_previous(&dir)?;
        let written = match r.shape {
            Shape::Blocks => {
                let packing = guarded(|| run(&r.spec, r.seed, &mut line))?;
                let Some(packing) = packing else { return Ok(None) };
                let Some(written) = analysed(|| write_realization(&dir, &packing, &r.analysis, stop))? else { return Ok(None) };
                written
            }
            Shape::Spheres => {
                let packing = guarded(|| run_spheres(&r.sphere_spec(), r.seed, &mut line))?;
                let Some(packing) = packing else { return Ok(None) };
                let Some(written) = analysed(|| write_sphere_realization(&dir, &packing, &r.analysis, stop))? else {
                    return Ok(None);
                };
                written
            }
        };
        let version = r.model_version();
        let done = Done {
            id: r.id.clone(),
            seed: r.seed,
            params_hash: r.params_hash.clone(),
            version: version.into(),
            analysis_s: Some(written.analysis_s),
        };
        write_json(&dir.join("done.json"), &done)?;
        Ok(Some(written))
    })();
    match attempt {
        Ok(Some(Written { result: res, analysis_s })) => {
            let counts: Vec<String> = res.counts.iter().map(usize::to_string).collect();
            let msg = format!(
                "done {}: phi touched {:.2}%, {} {}, {:.1} s (analyses {:.2} s)",
                r.id,
                100.0 * res.phi_touched,
                r.shape.word(),
                counts.join("+"),
                res.elapsed_s,
                analysis_s
            );
            progress.finish(line, &msg);
            Outcome::Done
        }
        Ok(None) => {
            progress.cancel(line, &format!("cancelled {}", r.id));
            Outcome::Cancelled
        }
        Err(e) => {
            let error = format!("{e:#}");
            let record = Failed { id: r.id.clone(), seed: r.seed, params_hash: r.params_hash.clone(), error: error.clone() };
            if dir.is_dir() {
                if let Err(w) = write_json(&dir.join("error.json"), &record) {
                    eprintln!("warning: {}: cannot record the error: {w:#}", r.id);
                }
            }
            progress.finish(line, &format!("FAILED {}: {error}", r.id));
            Outcome::Failed(error)
        }
    }
}

/// Runs the model, turning a panic into an error and a cancellation into `None`.
fn guarded<T>(f: impl FnOnce() -> Result<T, RunError>) -> anyhow::Result<Option<T>> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Err(p) => Err(anyhow!("the model panicked: {}", panic_message(&p))),
        Ok(Ok(x)) => Ok(Some(x)),
        Ok(Err(RunError::Cancelled)) => Ok(None),
        Ok(Err(e)) => Err(e.into()),
    }
}

/// The analyses and the writing of a realization, with a panic (a bug) made into this
/// realization's error, as [`guarded`] does for the generation, instead of one that ends the
/// whole sweep. The passes over the pairs stay on this thread
/// ([`packing_core::analysis::on_one_thread`]): the other threads run realizations of their
/// own, and `analysis_s` is this realization's alone.
fn analysed<T>(f: impl FnOnce() -> anyhow::Result<Option<T>>) -> anyhow::Result<Option<T>> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| packing_core::analysis::on_one_thread(f)))
        .unwrap_or_else(|p| Err(anyhow!("the analyses panicked: {}", panic_message(&p))))
}

/// How old a temporary file must be before a run takes it for the leftover of a killed one.
/// Each lives only while one file is written and synced (seconds at most), so a younger one
/// may be another process's that runs the same realization at this moment.
const LEFTOVER_AGE: std::time::Duration = std::time::Duration::from_secs(600);

/// Removes what an earlier attempt left: its markers and its temporary files (those older
/// than [`LEFTOVER_AGE`]; a younger one is left for the process writing it).
fn clear_previous(dir: &Path) -> anyhow::Result<()> {
    remove_leftovers(dir, true)
}

/// Removes the temporary files older than [`LEFTOVER_AGE`] from a realization's folder, and
/// with `markers` its `done.json` and `error.json`. A finished realization's folder gets the
/// first on every later run: a run killed while writing a file and resumed within
/// [`LEFTOVER_AGE`] leaves that young file when it finishes the realization, which no run
/// would look at again.
fn remove_leftovers(dir: &Path, markers: bool) -> anyhow::Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let entry = entry?;
        let name = entry.file_name();
        let name = name.to_string_lossy();
        let leftover = || {
            let modified = entry.metadata().and_then(|m| m.modified());
            // (A time in the future, a clock skew between hosts, counts as young.)
            modified.is_ok_and(|t| t.elapsed().is_ok_and(|age| age > LEFTOVER_AGE))
        };
        if (markers && (name == "done.json" || name == "error.json")) || (name.starts_with(".tmp-") && leftover()) {
            match std::fs::remove_file(entry.path()) {
                // (Another process may have removed it first.)
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(e).with_context(|| format!("cannot remove {}", entry.path().display()));
                }
                _ => {}
            }
        }
    }
    Ok(())
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

fn resume_command(args: &RunArgs) -> String {
    let mut cmd = format!("sweep run {} --results {}", args.sweep.file.display(), args.sweep.results.display());
    if let Some(o) = &args.select.only {
        cmd += &format!(" --only '{o}'");
    }
    if let Some(s) = &args.select.shard {
        cmd += &format!(" --shard {s}");
    }
    if args.rerun_stale {
        cmd += " --rerun-stale";
    }
    cmd
}

/// Runs the sweep of `text` (`sweep run`, one thread) into a new scratch folder, and returns
/// the folder, the plan and its layout (for the tests of the readers of a results folder).
#[cfg(test)]
pub(crate) fn run_sweep_for_test(text: &str) -> (tempfile::TempDir, Plan, Layout) {
    use clap::Parser;
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("sweep.toml");
    std::fs::write(&file, text).unwrap();
    let results = tmp.path().join("res");
    let argv =
        ["sweep".as_ref(), "run".as_ref(), file.as_os_str(), "--results".as_ref(), results.as_os_str(), "--threads".as_ref()];
    let cli = crate::cli::Cli::try_parse_from(argv.into_iter().chain(["1".as_ref()])).unwrap();
    let crate::cli::Command::Run(args) = cli.command else { panic!("a run") };
    main(&args).map_err(|f| f.message()).unwrap();
    let (_, plan) = crate::plan::load(&file).unwrap();
    let layout = Layout::new(&results, &plan.name);
    (tmp, plan, layout)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, SystemTime};

    /// A realization's folder after a killed run: markers, temporary files and results.
    const NAMES: [&str; 6] = ["done.json", "error.json", ".tmp-old", ".tmp-young", "result.json", "blocks.csv"];

    /// Which of [`NAMES`] are left in a folder that held them all (`.tmp-old` older than
    /// [`LEFTOVER_AGE`]) after `clear` ran on it.
    fn left_after(clear: impl FnOnce(&Path)) -> Vec<bool> {
        let dir = tempfile::tempdir().unwrap();
        for name in NAMES {
            std::fs::write(dir.path().join(name), b"x").unwrap();
        }
        let old = SystemTime::now() - LEFTOVER_AGE - Duration::from_secs(60);
        std::fs::File::options().write(true).open(dir.path().join(".tmp-old")).unwrap().set_modified(old).unwrap();
        clear(dir.path());
        NAMES.iter().map(|n| dir.path().join(n).exists()).collect()
    }

    /// (Review) A realization's analyses keep their passes over the pairs on its thread (its
    /// `analysis_s` its own), for their closure only, a panic included.
    #[test]
    fn the_analyses_keep_their_passes_on_their_thread() {
        use packing_core::analysis::kept_on_one_thread;
        assert!(!kept_on_one_thread());
        assert_eq!(analysed(|| Ok(Some(kept_on_one_thread()))).unwrap(), Some(true));
        assert!(!kept_on_one_thread(), "after the analyses");
        let e = analysed::<()>(|| panic!("a bug")).unwrap_err();
        assert!(e.to_string().contains("the analyses panicked: a bug"), "{e}");
        assert!(!kept_on_one_thread(), "after a panic in the analyses");
    }

    /// The markers and the old temporary files go; a young temporary file (perhaps another
    /// process's, about to be renamed into place) and the results stay.
    #[test]
    fn clearing_keeps_young_temporary_files() {
        let left = left_after(|d| clear_previous(d).unwrap());
        assert_eq!(left, [false, false, false, true, true, true], "{NAMES:?}");
    }

    /// A finished realization keeps its markers and results; only its old temporary files go.
    #[test]
    fn a_finished_realization_loses_only_old_temporary_files() {
        let left = left_after(|d| remove_leftovers(d, false).unwrap());
        assert_eq!(left, [true, true, false, true, true, true], "{NAMES:?}");
    }
}
