//! `sweep run`, `status` and `aggregate` on the real binary: exit codes 0, 1 and 2, resume,
//! stale results, determinism across thread counts and shards, Ctrl-C.

mod common;
use common::{done_without_clock, files_named, result_without_clock, sweep, tiny, write_sweep};
use std::ffi::OsString;
use std::path::Path;
use std::process::{Command, Stdio};

fn status_line(file: &Path, results: &Path) -> String {
    let out = sweep().arg("status").arg(file).arg("--results").arg(results).output().unwrap();
    assert!(out.status.success());
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn a_sweep_runs_resumes_and_reports() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "a.toml", &tiny("a", "\"fine\"", 2, 500));
    let results = tmp.path().join("res");
    assert!(status_line(&file, &results).contains("8 realizations: 0 done, 8 pending, 0 stale, 0 failed"));
    sweep().arg("run").arg(&file).arg("--results").arg(&results).args(["--only", "case=I"]).assert().code(0);
    assert!(status_line(&file, &results).contains("4 done, 4 pending"));
    let out = sweep().arg("run").arg(&file).arg("--results").arg(&results).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stderr).contains("4 to run on"), "resumes: runs only the rest");
    assert!(status_line(&file, &results).contains("8 done, 0 pending, 0 stale, 0 failed"));
    let root = results.join("a");
    for f in ["sweep.toml", "manifest.json", "summary.csv", "timing.csv", "paper_comparison.csv"] {
        assert!(root.join(f).is_file(), "{f}");
    }
    assert_eq!(std::fs::read_to_string(root.join("sweep.toml")).unwrap(), std::fs::read_to_string(&file).unwrap());
    let r = root.join("realizations/fine-II-press-r02");
    for f in ["result.json", "blocks.csv", "done.json"] {
        assert!(r.join(f).is_file(), "{f}");
    }
    assert!(std::fs::read_to_string(r.join("blocks.csv"))
        .unwrap()
        .starts_with("class,nx,ny,nz,x0,y0,z0,theta_x,theta_y,theta_z"));
    let summary = std::fs::read_to_string(root.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 5, "a header and one row per group");
    assert!(summary.lines().nth(1).unwrap().starts_with("fine-I-std,blocks,fine,I,std,2,2,"));
    let plan = sweep().arg("plan").arg(&file).arg("--results").arg(&results).output().unwrap();
    let plan = String::from_utf8(plan.stdout).unwrap();
    assert_eq!(plan.lines().filter(|l| l.ends_with("done")).count(), 8, "{plan}");
    // The seed in the plan is the one the result carries.
    let line = plan.lines().find(|l| l.starts_with("fine-II-press-r02")).unwrap();
    let seed: u64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert_eq!(result_without_clock(&r.join("result.json")).seed, seed);
}

/// `timing.csv` holds each group's generation and analysis times from `result.json` and
/// `done.json`; a replica without a recorded analysis time (results of older versions) leaves
/// its group's analysis cells empty, and the others keep theirs.
#[test]
fn timing_holds_the_generation_and_analysis_times() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "t.toml", &tiny("t", "\"fine\"", 2, 500));
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let root = results.join("t");
    let number = |p: &Path, key: &str| -> f64 {
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap();
        v[key].as_f64().unwrap_or_else(|| panic!("{}: {key}", p.display()))
    };
    let read_timing = || {
        let mut r = csv::Reader::from_path(root.join("timing.csv")).unwrap();
        let header = r.headers().unwrap().clone();
        let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
        (header, rows)
    };
    let (header, rows) = read_timing();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
    assert_eq!(rows.len(), 4);
    for row in &rows {
        let group = &row[0];
        let dir = |k: u32| root.join(format!("realizations/{group}-r0{k}"));
        let gen: Vec<f64> = (1..=2).map(|k| number(&dir(k).join("result.json"), "elapsed_s")).collect();
        let ana: Vec<f64> = (1..=2).map(|k| number(&dir(k).join("done.json"), "analysis_s")).collect();
        let cell =
            |name: &str| row[col(name)].parse::<f64>().unwrap_or_else(|_| panic!("{group}: {name} = {:?}", &row[col(name)]));
        assert!(close(cell("elapsed_s_total"), gen[0] + gen[1]), "{group}");
        assert!(close(cell("analysis_s_mean"), (ana[0] + ana[1]) / 2.0), "{group}");
        assert!(close(cell("analysis_s_max"), ana[0].max(ana[1])), "{group}");
        assert!(close(cell("analysis_s_total"), ana[0] + ana[1]), "{group}");
        assert!(close(cell("analysis_per_generation"), (ana[0] + ana[1]) / (gen[0] + gen[1])), "{group}");
    }
    // A done.json as older versions wrote it: still done, its analysis time unknown.
    let old = root.join("realizations/fine-II-std-r02/done.json");
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(&old).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("analysis_s");
    std::fs::write(&old, serde_json::to_vec_pretty(&v).unwrap()).unwrap();
    sweep().arg("aggregate").arg(&file).arg("--results").arg(&results).assert().code(0);
    assert!(status_line(&file, &results).contains("8 done"));
    let (_, rows) = read_timing();
    for row in &rows {
        let blank = row[0] == *"fine-II-std";
        for name in ["analysis_s_mean", "analysis_s_max", "analysis_s_total", "analysis_per_generation"] {
            assert_eq!(row[col(name)].is_empty(), blank, "{}: {name}", &row[0]);
        }
        assert!(!row[col("elapsed_s_total")].is_empty());
    }
}

#[test]
fn bad_flags_are_exit_code_2() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "a.toml", &tiny("a", "\"fine\"", 1, 500));
    let res = tmp.path().join("res");
    let bad: [(&[&str], &str); 10] = [
        (&["--shard", "3/2"], "--shard"),
        // An empty filter would take every realization.
        (&["--only", ""], "invalid --only = '': no term"),
        (&["--only", " , "], "no term"),
        (&["--shard", "x"], "--shard"),
        (&["--threads", "0"], "--threads"),
        // A value taken for a flag: the hint names the flag given, not another command's.
        (&["--threads", "-1"], "goes after '=', e.g. --threads=-1)"),
        (&["--only", "colour=red"], "unknown field 'colour'"),
        // Filters that pick nothing from the whole plan: typos, named with the values there are.
        (&["--only", "powder=nope"], "powder=nope matches no realization of sweep 'a' (its powder values: fine)"),
        (&["--only", "case=I,xyzzy"], "'xyzzy' matches no realization"),
        (&["--only", "case=I,group=fine-II-std"], "no realization of sweep 'a' matches all of its terms"),
    ];
    for (args, message) in bad {
        for sub in ["run", "plan"].into_iter().filter(|&sub| sub == "run" || args[0] != "--threads") {
            let out = sweep().arg(sub).arg(&file).arg("--results").arg(&res).args(args).output().unwrap();
            assert_eq!(out.status.code(), Some(2), "{sub} {args:?}");
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(err.lines().count(), 1, "{sub} {args:?}: {err}");
            assert!(err.contains(message), "{sub} {args:?}: {err}");
        }
    }
    // A filter that the whole plan matches but one shard does not is no error.
    sweep().arg("plan").arg(&file).arg("--results").arg(&res).args(["--only", "replica=1,case=I,pressure=std"]).assert().code(0);
    let empty_shard = ["--only", "group=fine-I-std", "--shard", "2/4"];
    sweep().arg("plan").arg(&file).arg("--results").arg(&res).args(empty_shard).assert().code(0);
    sweep().arg("run").arg(tmp.path().join("missing.toml")).assert().code(2);
    sweep().arg("aggregate").arg(&file).arg("--results").arg(&res).assert().code(2);
    assert!(!res.exists(), "nothing written");
}

/// A finished realization whose files were removed or emptied since is pending again for
/// `status`, `plan` and `run` alike, and `run` makes it anew (also one whose result.json no
/// longer parses): the summary comes out as before.
/// `report` aggregates afresh, so a damaged `summary.csv` does not reach its tables.
#[test]
fn lost_files_make_a_realization_pending_and_report_aggregates_afresh() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "l.toml", &tiny("l", "\"fine\"", 2, 500));
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let root = results.join("l");
    let summary = std::fs::read(root.join("summary.csv")).unwrap();
    let real = |id: &str| root.join("realizations").join(id);
    std::fs::remove_file(real("fine-I-std-r01").join("rdf.csv")).unwrap();
    std::fs::write(real("fine-II-press-r02").join("blocks.csv"), b"").unwrap();
    std::fs::remove_file(real("fine-II-std-r01").join("result.json")).unwrap();
    assert!(status_line(&file, &results).contains("5 done, 3 pending, 0 stale, 0 failed, 0 damaged"));
    let plan = sweep().arg("plan").arg(&file).arg("--results").arg(&results).output().unwrap();
    let plan = String::from_utf8(plan.stdout).unwrap();
    let pending: Vec<&str> =
        plan.lines().filter(|l| l.ends_with("pending")).map(|l| l.split_whitespace().next().unwrap()).collect();
    assert_eq!(pending, ["fine-I-std-r01", "fine-II-std-r01", "fine-II-press-r02"]);
    // `aggregate` says what the realizations it leaves out are.
    let out = sweep().arg("aggregate").arg(&file).arg("--results").arg(&results).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("aggregated 5 of 8 realization(s) (3 pending: not run yet, interrupted, or being written"), "{err}");
    // A result.json damaged inside passes the metadata check, but `run` reads it, and so do
    // `status` and `plan`, which call it damaged (they counted it done, and `run` ran it again).
    std::fs::write(real("fine-I-press-r02").join("result.json"), b"{\"version\": ").unwrap();
    let out = sweep().arg("status").arg(&file).arg("--results").arg(&results).output().unwrap();
    assert!(out.status.success());
    let line = String::from_utf8(out.stdout).unwrap();
    assert!(line.contains("4 done, 3 pending, 0 stale, 0 failed, 1 damaged"), "{line}");
    let err = String::from_utf8_lossy(&out.stderr);
    let note = format!(
        "1 damaged realization(s) (a done.json, but a result.json that does not read), e.g. {}: `sweep run` runs them again",
        real("fine-I-press-r02").display()
    );
    assert!(err.contains(&note), "{err}");
    let plan = sweep().arg("plan").arg(&file).arg("--results").arg(&results).output().unwrap();
    let plan = String::from_utf8(plan.stdout).unwrap();
    let damaged: Vec<&str> =
        plan.lines().filter(|l| l.ends_with("damaged")).map(|l| l.split_whitespace().next().unwrap()).collect();
    assert_eq!(damaged, ["fine-I-press-r02"]);
    // `aggregate` and `report` stop at it, and say how to have it made again.
    let aggregate: Vec<OsString> = vec!["aggregate".into(), file.clone().into(), "--results".into(), results.clone().into()];
    for args in [aggregate, vec!["report".into(), root.clone().into()]] {
        let out = sweep().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        let hint = format!("(`sweep run` runs {} again)", real("fine-I-press-r02").display());
        assert!(err.contains("fine-I-press-r02/result.json: unreadable result") && err.contains(&hint), "{args:?}: {err}");
    }
    let out = sweep().arg("run").arg(&file).arg("--results").arg(&results).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stderr).contains("4 to run on"), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(status_line(&file, &results).contains("8 done"));
    assert_eq!(std::fs::read(root.join("summary.csv")).unwrap(), summary, "made anew, the same bytes");
    // A blocks.csv damaged inside passes `status` and `run` (which read result.json only), and
    // `report` (which reads the table) stops at it with the same hint.
    let table = real("fine-II-std-r02").join("blocks.csv");
    let good = std::fs::read(&table).unwrap();
    // (Line 3's x0, the fifth field, no longer a number.)
    let text = String::from_utf8(good.clone()).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut fields: Vec<&str> = lines[2].split(',').collect();
    fields[4] = "x";
    lines[2] = fields.join(",");
    std::fs::write(&table, lines.join("\n") + "\n").unwrap();
    let out = sweep().arg("report").arg(&root).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let hint = format!("(remove {} and `sweep run` runs this realization again)", real("fine-II-std-r02").display());
    assert!(err.contains("fine-II-std-r02/blocks.csv: bad block table") && err.contains(&hint), "{err}");
    assert!(err.contains("blocks.csv: bad block table: line 3, column x0: "), "names the line and the column: {err}");
    std::fs::write(&table, good).unwrap();
    // A summary.csv cut short (or left by another run) is remade by the report.
    std::fs::write(root.join("summary.csv"), &summary[..summary.len() / 3]).unwrap();
    sweep().arg("report").arg(&root).assert().code(0);
    assert_eq!(std::fs::read(root.join("summary.csv")).unwrap(), summary);
}

#[test]
fn a_failed_realization_is_recorded_and_the_others_go_on() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "f.toml", &tiny("f", "\"fine\"", 1, 500));
    let results = tmp.path().join("res");
    // An honest I/O failure: a folder where fine-I-std-r01's result.json must go.
    let bad = results.join("f/realizations/fine-I-std-r01/result.json");
    std::fs::create_dir_all(&bad).unwrap();
    let out = sweep().arg("run").arg(&file).arg("--results").arg(&results).args(["--threads", "2"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("1 of 4 realization(s) failed") && err.contains("fine-I-std-r01"), "{err}");
    assert!(status_line(&file, &results).contains("3 done, 0 pending, 0 stale, 1 failed"));
    let record = std::fs::read_to_string(results.join("f/realizations/fine-I-std-r01/error.json")).unwrap();
    assert!(record.contains("result.json"), "{record}");
    // The OS's reason once (the rename's error, not repeated by its wrapper).
    assert_eq!(record.matches("(os error").count(), 1, "{record}");
    // The summary still has the group, with nothing finished in it.
    let summary = std::fs::read_to_string(results.join("f/summary.csv")).unwrap();
    assert!(summary.contains("\nfine-I-std,blocks,fine,I,std,0,1,"), "{summary}");
    // Fixed, it runs on the next attempt.
    std::fs::remove_dir(&bad).unwrap();
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    assert!(status_line(&file, &results).contains("4 done, 0 pending, 0 stale, 0 failed"));
}

#[test]
fn a_changed_parameter_is_stale_and_reruns_only_when_asked() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "s.toml", &tiny("s", "\"fine\"", 1, 500));
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let done = results.join("s/realizations/fine-I-std-r01/done.json");
    let before = std::fs::read_to_string(&done).unwrap();
    // Same sweep, another F: every result is stale; the ids and seeds stay.
    write_sweep(tmp.path(), "s.toml", &tiny("s", "\"fine\"", 1, 600));
    assert!(status_line(&file, &results).contains("0 done, 0 pending, 4 stale, 0 failed"));
    // Without --rerun-stale: refused (exit 2, one line), nothing re-run or rewritten (a
    // review found the summary rewritten without them and the folder's sweep.toml replaced).
    let kept = ["s/summary.csv", "s/sweep.toml", "s/manifest.json"].map(|f| std::fs::read(results.join(f)).unwrap());
    let out = sweep().arg("run").arg(&file).arg("--results").arg(&results).output().unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    let line = err.lines().last().unwrap_or_default();
    assert!(line.starts_with(&format!("error: {}: 4 result(s) in ", file.display())), "{err}");
    assert!(line.contains("fine-I-std-r01") && line.contains("give --rerun-stale") && line.contains("nothing was run"), "{err}");
    assert_eq!(std::fs::read_to_string(&done).unwrap(), before, "not re-run silently");
    let now = ["s/summary.csv", "s/sweep.toml", "s/manifest.json"].map(|f| std::fs::read(results.join(f)).unwrap());
    assert_eq!(now, kept, "nothing rewritten");
    // With every result stale, aggregate refuses too (a user found summary.csv replaced by
    // n = 0 rows) and writes nothing.
    let out = sweep().arg("aggregate").arg(&file).arg("--results").arg(&results).output().unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    let line = err.lines().last().unwrap_or_default();
    assert!(line.starts_with(&format!("error: {}: 4 result(s) in ", file.display())), "{err}");
    assert!(line.contains("nothing was written") && line.contains("--rerun-stale"), "{err}");
    let now = ["s/summary.csv", "s/sweep.toml", "s/manifest.json"].map(|f| std::fs::read(results.join(f)).unwrap());
    assert_eq!(now, kept, "nothing rewritten by aggregate");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).arg("--rerun-stale").assert().code(0);
    assert!(status_line(&file, &results).contains("4 done, 0 pending, 0 stale"));
    assert_ne!(std::fs::read_to_string(&done).unwrap(), before);
    let r = result_without_clock(&results.join("s/realizations/fine-I-std-r01/result.json"));
    assert_eq!(r.fail_limit, 600);
}

/// The refusal covers the realizations asked for: `--only` others runs them (and
/// `aggregate`'s warning names the stale ones left out); results of another model version
/// are named as such (the folder's sweep.toml cannot bring them back).
#[test]
fn stale_results_outside_the_selection_and_of_another_model() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "m.toml", &tiny("m", "\"fine\"", 1, 300));
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    // fine-I-std-r01 as if made by an older model (another version, so another hash).
    let done = results.join("m/realizations/fine-I-std-r01/done.json");
    let mut d: serde_json::Value = serde_json::from_slice(&std::fs::read(&done).unwrap()).unwrap();
    d["version"] = "packing-core 0.0.9 model 0".into();
    d["params_hash"] = "0000000000000000".into();
    std::fs::write(&done, serde_json::to_vec(&d).unwrap()).unwrap();
    let out = sweep().arg("run").arg(&file).arg("--results").arg(&results).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("1 result(s) in ")
            && err.contains("are stale (1 made by another model version (packing-core 0.0.9 model 0, now "),
        "{err}"
    );
    let out = sweep().arg("run").arg(&file).arg("--results").arg(&results).args(["--only", "case=II"]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("warning: 1 result(s) made by another model version (stale, e.g. fine-I-std-r01) are left out"),
        "{err}"
    );
    // `aggregate` among finished results leaves the stale one out the same way (the final
    // aggregate of a sharded `--only` run must not fail), and its closing line counts it.
    let out = sweep().arg("aggregate").arg(&file).arg("--results").arg(&results).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("aggregated 3 of 4 realization(s) (1 stale)") && err.contains("warning: 1 result(s)"), "{err}");
}

/// `run --help` says what `--rerun-stale` re-runs: results of other parameters and of another
/// model version (it said the first only).
#[test]
fn rerun_stale_help_names_both_kinds_of_stale_results() {
    let out = sweep().args(["run", "--help"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let help = String::from_utf8_lossy(&out.stdout).split_whitespace().collect::<Vec<_>>().join(" ");
    let at = help.find("--rerun-stale").unwrap_or_else(|| panic!("{help}"));
    let entry = &help[at..help[at..].find(" --").map_or(help.len(), |i| at + i)];
    assert!(entry.contains("other parameters") && entry.contains("another model version"), "{entry}");
}

/// A run whose selection has no stale results goes on and replaces the folder's copy of the
/// sweep file, but keeps the earlier copy, the record of what the stale results ran with, as
/// `sweep-<hash>.toml` (a review found it overwritten), and the refusal points there.
#[test]
fn earlier_copies_of_the_sweep_file_are_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let results = tmp.path().join("res");
    let v1 = tiny("k", "\"fine\"", 1, 300).replace("cases = [\"I\", \"II\"]", "cases = [\"I\"]");
    assert!(v1.contains("cases = [\"I\"]\n"), "{v1}");
    let file = write_sweep(tmp.path(), "k.toml", &v1);
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let v2 = tiny("k", "\"fine\"", 1, 400);
    write_sweep(tmp.path(), "k.toml", &v2);
    let run = sweep().arg("run").arg(&file).arg("--results").arg(&results).arg("--only").arg("case=II").output().unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{err}");
    assert!(err.contains("warning: 2 result(s) made with other parameters (stale, e.g. fine-I-std-r01)"), "{err}");
    let root = results.join("k");
    assert_eq!(std::fs::read_to_string(root.join("sweep.toml")).unwrap(), v2);
    let kept = || -> Vec<std::path::PathBuf> {
        let names = std::fs::read_dir(&root).unwrap().map(|e| e.unwrap().path());
        names.filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("sweep-")).collect()
    };
    assert_eq!(kept().len(), 1, "{:?}", kept());
    assert_eq!(std::fs::read_to_string(&kept()[0]).unwrap(), v1);
    let out = sweep().arg("run").arg(&file).arg("--results").arg(&results).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("2 made with other parameters") && err.contains("an earlier sweep-<hash>.toml"), "{err}");
    // The same text again moves nothing.
    sweep().arg("run").arg(&file).arg("--results").arg(&results).arg("--rerun-stale").assert().code(0);
    assert_eq!(kept().len(), 1, "{:?}", kept());
}

/// `aggregate` of another sweep file of the same name (fewer replicas, say) records that file
/// in the folder, as `run` does, keeping the earlier copy: `sweep.toml`, `manifest.json` and
/// `summary.csv` then agree, and `report`, which reads the folder's `sweep.toml`, follows it (a
/// new user's walkthrough saw `report` go back to the run's file).
#[test]
fn aggregate_records_the_sweep_file_it_follows() {
    let tmp = tempfile::tempdir().unwrap();
    let results = tmp.path().join("res");
    let v2 = tiny("a", "\"fine\"", 2, 300);
    let file = write_sweep(tmp.path(), "a.toml", &v2);
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let v1 = v2.replace("replicas = 2", "replicas = 1");
    assert_ne!(v1, v2);
    let smaller = write_sweep(tmp.path(), "a1.toml", &v1);
    let out = sweep().arg("aggregate").arg(&smaller).arg("--results").arg(&results).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("held another sweep file: kept as") && err.contains("now follow"), "{err}");
    let root = results.join("a");
    assert_eq!(std::fs::read_to_string(root.join("sweep.toml")).unwrap(), v1);
    let kept: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("sweep-"))
        .collect();
    assert_eq!(kept.len(), 1, "{kept:?}");
    assert_eq!(std::fs::read_to_string(&kept[0]).unwrap(), v2);
    let manifest: serde_json::Value = serde_json::from_slice(&std::fs::read(root.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["realizations"].as_array().unwrap().len(), 4, "four groups of one replica");
    let n_column = |csv: &str| -> Vec<String> {
        let mut rows = csv.lines().map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>());
        let header = rows.next().unwrap();
        let at = header.iter().position(|h| h == "n").unwrap();
        rows.map(|r| r[at].clone()).collect()
    };
    let summary = || std::fs::read_to_string(root.join("summary.csv")).unwrap();
    assert_eq!(n_column(&summary()), ["1"; 4]);
    sweep().arg("report").arg(&root).assert().code(0);
    assert_eq!(n_column(&summary()), ["1"; 4], "report follows the recorded file");
    // The same file again: nothing kept, no note.
    let out = sweep().arg("aggregate").arg(&smaller).arg("--results").arg(&results).output().unwrap();
    assert!(!String::from_utf8_lossy(&out.stderr).contains("held another"));
}

/// A run that ends after an `aggregate` of another file of the same name has replaced the
/// folder's record records its own file again with its summary, so `sweep.toml`,
/// `manifest.json` and `summary.csv` agree (a review found the aggregate's file left there).
/// The run is far longer than the test (1,600 realizations of about 50 ms on one thread), and
/// a Ctrl-C ends it once the aggregate is done: it records and aggregates on its way out too,
/// and the test does not depend on how fast the machine is.
#[cfg(unix)]
#[test]
fn a_run_records_its_file_again_when_it_aggregates() {
    let tmp = tempfile::tempdir().unwrap();
    let results = tmp.path().join("res");
    let a = tiny("c", "\"fine\"", 400, 200_000);
    let file = write_sweep(tmp.path(), "c.toml", &a);
    let b = a.replace("replicas = 400", "replicas = 1");
    let other = write_sweep(tmp.path(), "c1.toml", &b);
    let mut child = common::spawn_run(&file, &results, &["--threads", "1"], Stdio::null());
    // Once the run has made its first realization, aggregate the other file.
    let root = results.join("c");
    let started = std::time::Instant::now();
    let done = || {
        std::fs::read_dir(root.join("realizations"))
            .map_or(0, |d| d.flatten().filter(|e| e.path().join("done.json").exists()).count())
    };
    while done() == 0 {
        assert!(started.elapsed().as_secs() < 60, "no realization finished");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    sweep().arg("aggregate").arg(&other).arg("--results").arg(&results).assert().code(0);
    assert_eq!(std::fs::read_to_string(root.join("sweep.toml")).unwrap(), b);
    assert!(child.try_wait().unwrap().is_none(), "the run of 1,600 realizations ended before the aggregate");
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    assert_eq!(child.wait().unwrap().code(), Some(130));
    assert_eq!(std::fs::read_to_string(root.join("sweep.toml")).unwrap(), a);
    let manifest: serde_json::Value = serde_json::from_slice(&std::fs::read(root.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["realizations"].as_array().unwrap().len(), 1600);
    // planned = 400 in every group, and n the realizations finished.
    let mut reader = csv::Reader::from_path(root.join("summary.csv")).unwrap();
    let header = reader.headers().unwrap().clone();
    let column = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (n, planned) = (column("n"), column("planned"));
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().all(|r| &r[planned] == "400"), "{rows:?}");
    let finished: usize = rows.iter().map(|r| r[n].parse::<usize>().unwrap()).sum();
    assert_eq!(finished, done());
}

#[test]
fn threads_and_shards_give_identical_results() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "d.toml", &tiny("d", "\"bimodal1\", \"fine\"", 2, 500));
    let run = |dir: &str, extra: &[&str]| {
        sweep().arg("run").arg(&file).arg("--results").arg(tmp.path().join(dir)).args(extra).assert().code(0);
    };
    run("t1", &["--threads", "1"]);
    run("t2", &["--threads", "2"]);
    // Two shards at once into one folder, then the aggregate.
    let shard = |k: &str| common::spawn_run(&file, &tmp.path().join("sh"), &["--shard", k, "--threads", "1"], Stdio::null());
    let (mut a, mut b) = (shard("1/2"), shard("2/2"));
    assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
    sweep().arg("aggregate").arg(&file).arg("--results").arg(tmp.path().join("sh")).assert().code(0);

    let root = |d: &str| tmp.path().join(d).join("d");
    let names = files_named(
        &root("t1"),
        &["result.json", "blocks.csv", "done.json", "summary.csv", "paper_comparison.csv", "manifest.json", "sweep.toml"],
    );
    assert_eq!(names.len(), 16 * 3 + 4);
    for other in ["t2", "sh"] {
        assert_eq!(
            files_named(
                &root(other),
                &["result.json", "blocks.csv", "done.json", "summary.csv", "paper_comparison.csv", "manifest.json", "sweep.toml"]
            ),
            names
        );
        for n in &names {
            let (x, y) = (root("t1").join(n), root(other).join(n));
            if n.ends_with("result.json") {
                assert_eq!(result_without_clock(&x), result_without_clock(&y), "{other}/{}", n.display());
            } else if n.ends_with("done.json") {
                assert_eq!(done_without_clock(&x), done_without_clock(&y), "{other}/{}", n.display());
            } else {
                assert_eq!(std::fs::read(&x).unwrap(), std::fs::read(&y).unwrap(), "{other}/{}", n.display());
            }
        }
    }
}

/// Without `--threads`, `run` takes `RAYON_NUM_THREADS` as `report` does (it ran on every core
/// whatever the variable said: the walkthrough's find); `--threads` wins over it, and a value
/// that is no positive integer is left to the default.
#[test]
fn rayon_num_threads_sets_the_default_worker_count() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "e.toml", &tiny("e", "\"fine\"", 1, 100));
    let threads = |dir: &str, env: &str, extra: &[&str]| {
        let out = sweep()
            .env("RAYON_NUM_THREADS", env)
            .arg("run")
            .arg(&file)
            .arg("--results")
            .arg(tmp.path().join(dir))
            .args(extra)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(0));
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        let line = err.lines().find(|l| l.contains(" to run on ")).unwrap_or_else(|| panic!("{err}")).to_string();
        line.split(" to run on ").nth(1).unwrap().split(' ').next().unwrap().parse::<usize>().unwrap()
    };
    assert_eq!(threads("a", "1", &[]), 1);
    assert_eq!(threads("b", "1", &["--threads", "2"]), 2);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()).min(4);
    assert_eq!(threads("c", "0", &[]), cores);
    assert_eq!(threads("d", "two", &[]), cores);
}

/// Waits (up to two minutes, a bound and not a test of speed) until `ready` holds.
#[cfg(unix)]
fn wait_until(what: &str, ready: impl Fn() -> bool) {
    let t0 = std::time::Instant::now();
    while !ready() {
        assert!(t0.elapsed().as_secs() < 120, "gave up waiting for {what}");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

/// Ctrl-C stops every running realization, the one in its analyses too: the signal goes
/// out once a realization has written its `blocks.csv` (its pass over 3 billion pairs then
/// takes seconds), none may finish, the cancelled ones keep no file, and the summary is
/// written. SIGTERM (`kill`, Slurm's time limit) does the same.
#[cfg(unix)]
#[test]
fn ctrl_c_stops_cleanly_and_says_how_to_resume() {
    for signal in ["-INT", "-TERM"] {
        stops_cleanly_on(signal);
    }
}

/// A `sweep run` under way in `dir` on `threads` threads, long by construction: the fine
/// powder at the paper's F on a domain 27 times the paper's (about 80,000 blocks: seconds of
/// generation, class 0 alone 4 s here, then R13 and R15 over 3 billion pairs).
#[cfg(unix)]
struct LongRun {
    file: std::path::PathBuf,
    results: std::path::PathBuf,
    child: std::process::Child,
    /// Its realizations' folders' parent.
    folders: std::path::PathBuf,
}

#[cfg(unix)]
fn long_run(dir: &Path, threads: &str) -> LongRun {
    let text = tiny("c", "\"fine\"", 1, 200_000) + "domain = 3.0\nvoxels = 768\n";
    let file = write_sweep(dir, "c.toml", &text);
    let results = dir.join("res");
    let child = common::spawn_run(&file, &results, &["--threads", threads], Stdio::piped());
    let folders = results.join("c/realizations");
    LongRun { file, results, child, folders }
}

#[cfg(unix)]
fn stops_cleanly_on(signal: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let LongRun { file, results, child, folders } = long_run(tmp.path(), "2");
    let analysing =
        || std::fs::read_dir(&folders).is_ok_and(|d| d.filter_map(|e| e.ok()).any(|e| e.path().join("blocks.csv").is_file()));
    wait_until("a realization in its analyses", analysing);
    let ok = std::process::Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
    assert!(ok.success());
    if signal == "-TERM" {
        // GNU parallel's default stop sends a second SIGTERM 200 ms after the first: it must not cut the
        // clean stop short (only a second Ctrl-C quits at once). 3 ms: late enough not to be
        // merged with the first, early enough to find the process stopping (a mutant that
        // quits on any second signal failed 4 of 4). (Gone already: no matter.)
        std::thread::sleep(std::time::Duration::from_millis(3));
        let _ = std::process::Command::new("kill").args([signal, &child.id().to_string()]).status();
    }
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{signal}");
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("interrupted") && err.contains("run the same command again to resume"), "{err}");
    assert!(err.contains("0 realization(s) finished"), "{err}");
    // Cancelled realizations are named but not counted as ended ("[1/4] cancelled" read as done).
    assert!(err.lines().any(|l| l.starts_with("cancelled c") || l.starts_with("cancelled fine")), "{err}");
    assert!(!err.contains("] cancelled"), "{err}");
    // (A cancelled realization keeps what it wrote, but neither result.json nor done.json:
    // pending. Another process may be finishing the same realization's files.)
    assert_eq!(common::files_named(&folders, &["done.json", "result.json"]), Vec::<std::path::PathBuf>::new());
    assert!(!common::files_named(&folders, &["blocks.csv"]).is_empty(), "{signal}: what a cancelled realization wrote stays");
    assert!(results.join("c/summary.csv").is_file(), "{signal}: the summary is written");
    let status = status_line(&file, &results);
    assert!(status.contains("0 done") && status.contains("0 failed"), "a cancelled realization is not a failure: {status}");
}

/// `sweep run` stopped in a realization's generation: exit 130, the realization cancelled
/// (named, not counted as ended), the others not started, and its folder empty (the
/// generation writes nothing), so that `sweep status` counts it pending. SIGTERM does the
/// same. (The test above stops a realization in its analyses.)
#[cfg(unix)]
#[test]
fn ctrl_c_stops_run_in_a_generation() {
    for signal in ["-INT", "-TERM"] {
        let tmp = tempfile::tempdir().unwrap();
        let LongRun { file, results, child, folders } = long_run(tmp.path(), "1");
        // A realization's folder is made just before its generation starts.
        let begun = || std::fs::read_dir(&folders).is_ok_and(|mut d| d.next().is_some());
        wait_until("a realization's generation", begun);
        let ok = Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
        assert!(ok.success());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(out.status.code(), Some(130), "{signal}: {err}");
        assert!(err.contains("interrupted: 0 realization(s) finished, 4 not"), "{signal}: {err}");
        assert!(err.lines().any(|l| l.starts_with("cancelled fine-")), "{signal}: {err}");
        let made: Vec<_> = std::fs::read_dir(&folders).unwrap().map(|e| e.unwrap().path()).collect();
        assert_eq!(made.len(), 1, "{signal}: one realization had begun: {made:?}");
        let inside: Vec<_> = std::fs::read_dir(&made[0]).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert!(inside.is_empty(), "{signal}: the generation wrote {inside:?}");
        let status = status_line(&file, &results);
        assert!(status.contains("0 done") && status.contains("0 failed"), "{signal}: {status}");
    }
}

/// `sweep single` stops in its analyses too: exit 130, one line saying so, and the folder
/// keeps none of the realization's files (not the new `blocks.csv`, not an earlier run's
/// `rdf.csv`), but keeps a user's. SIGTERM does the same.
#[cfg(unix)]
#[test]
fn ctrl_c_stops_single_in_its_analyses() {
    for signal in ["-INT", "-TERM"] {
        single_stops_on(signal);
    }
}

#[cfg(unix)]
fn single_stops_on(signal: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("one");
    std::fs::create_dir(&out_dir).unwrap();
    for earlier in ["rdf.csv", "notes.txt"] {
        std::fs::write(out_dir.join(earlier), b"earlier").unwrap();
    }
    let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("sweep"))
        .args(["single", "--powder", "fine", "--domain", "3", "--voxels", "768", "--out"])
        .arg(&out_dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_until("the analyses of sweep single", || out_dir.join("blocks.csv").is_file());
    let ok = std::process::Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
    assert!(ok.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{signal}");
    let err = String::from_utf8(out.stderr).unwrap();
    let last = err.lines().last().unwrap_or_default();
    assert!(last.starts_with("error: interrupted before the result was written") && last.contains("were removed"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&out_dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, ["notes.txt"], "{signal}");
}

/// `sweep single` stopped in its generation writes nothing: exit 130, one line saying so, and
/// an `--out` folder that did not exist (nor its parent) is left, empty (README, "A Ctrl-C
/// during the generation writes nothing either"). SIGTERM does the same.
#[cfg(unix)]
#[test]
fn ctrl_c_stops_single_in_its_generation() {
    for signal in ["-INT", "-TERM"] {
        single_stops_in_generation_on(signal);
    }
}

#[cfg(unix)]
fn single_stops_in_generation_on(signal: &str) {
    use std::io::BufRead;
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("new").join("one");
    // fine's two classes (of the same sides) at the paper's F on a domain 27 times the
    // paper's: about 80,000 blocks in class 0 (4 s here), then 1,000 more in class 1 over 37
    // million trials (2 s). The signal goes out once stderr has the line that ends class 0:
    // the Ctrl-C handler is installed by then and class 1 has seconds to go.
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("sweep"))
        .args(["single", "--powder", "fine", "--domain", "3", "--voxels", "768", "--out"])
        .arg(&out_dir)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = std::sync::Arc::new(std::sync::Mutex::new(Vec::<String>::new()));
    let reader = {
        let lines = std::sync::Arc::clone(&lines);
        let stderr = std::io::BufReader::new(child.stderr.take().unwrap());
        std::thread::spawn(move || stderr.lines().for_each(|l| lines.lock().unwrap().push(l.unwrap())))
    };
    let seen = |what: &str| lines.lock().unwrap().iter().any(|l| l.contains(what));
    wait_until("the end of class 0 in sweep single", || seen("class 1/2:") || seen("error:"));
    let ok = std::process::Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
    assert!(ok.success());
    let status = child.wait().unwrap();
    reader.join().unwrap();
    let err = lines.lock().unwrap().join("\n");
    // A signal that came too late (after the generation: the run ended, or stopped in its
    // analyses, its files removed) fails here, not passes: only the generation's message will do.
    let late = if err.contains("class 2/2:") { " (class 1 had ended: the signal came after the generation)" } else { "" };
    assert_eq!(status.code(), Some(130), "{signal}{late}: {err}");
    let last = err.lines().last().unwrap_or_default();
    let expected = format!("error: interrupted during the generation: nothing was written to {}", out_dir.display());
    assert_eq!(last, expected, "{signal}{late}: {err}");
    assert!(out_dir.is_dir(), "{signal}: the --out folder is left");
    let left: Vec<_> = std::fs::read_dir(&out_dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "{signal}: {left:?}");
}

/// `sweep image` stopped while it writes leaves no temporary file behind (a walkthrough found
/// a hidden `.tmp-…` of up to N³ bytes in the `--out` folder): exit 130, one line saying the
/// image was not written, and the folder as it was. SIGTERM does the same.
#[cfg(unix)]
#[test]
fn ctrl_c_stops_image_without_leaving_a_temporary_file() {
    let tmp = tempfile::tempdir().unwrap();
    let one = tmp.path().join("one");
    // A small packing on a fine grid: the image is 512³ bytes (128 MiB), whose temporary file
    // stood for 0.6 s here (strace, from its creation to the rename), 60 polls of 10 ms. (768³,
    // 452 MiB in memory and in the temporary folder, was needlessly large.)
    sweep().args(["single", "--powder", "fine", "--fail-limit", "300", "--voxels", "512", "--out"]).arg(&one).assert().code(0);
    for signal in ["-INT", "-TERM"] {
        let folder = tmp.path().join(format!("img{signal}"));
        std::fs::create_dir(&folder).unwrap();
        let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("sweep"))
            .arg("image")
            .arg(&one)
            .args(["--convention", "touched", "--out"])
            .arg(folder.join("v.npy"))
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let writing = || std::fs::read_dir(&folder).is_ok_and(|mut d| d.next().is_some());
        wait_until("sweep image writing", writing);
        let ok = std::process::Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
        assert!(ok.success());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(out.status.code(), Some(130), "{signal}: {err}");
        assert!(err.lines().last().unwrap_or_default().starts_with("error: interrupted: the image was not written"), "{err}");
        let left: Vec<_> = std::fs::read_dir(&folder).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert!(left.is_empty(), "{signal}: {left:?}");
    }
}

/// `sweep aggregate` stopped by Ctrl-C or SIGTERM finishes the file it is writing and leaves
/// no temporary file (killed at once, it left a `.tmp-…` in the results folder): the signal
/// goes out once it has written `manifest.json`, before the summaries; it exits 130 (or 0
/// when it had finished them: a signal that lands after the last check cannot be told from
/// none, so one of the two signals, not both, must find it still at work; the summaries come
/// about 0.3 s after `manifest.json` here, polled every 0.2 ms).
#[cfg(unix)]
#[test]
fn ctrl_c_stops_aggregate_without_leaving_a_temporary_file() {
    let tmp = tempfile::tempdir().unwrap();
    let text = tiny("agg", "\"fine\"", 60, 100) + "[analysis]\nrdf = false\ncorrelation = false\n";
    let file = write_sweep(tmp.path(), "agg.toml", &text);
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let root = results.join("agg");
    let mut stopped = 0;
    for signal in ["-INT", "-TERM"] {
        std::fs::remove_file(root.join("manifest.json")).unwrap();
        let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("sweep"))
            .arg("aggregate")
            .arg(&file)
            .arg("--results")
            .arg(&results)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        while !root.join("manifest.json").is_file() {
            assert!(t0.elapsed().as_secs() < 120, "gave up waiting for aggregate");
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        let _ = std::process::Command::new("kill").args([signal, &child.id().to_string()]).status();
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8(out.stderr).unwrap();
        assert!(matches!(out.status.code(), Some(0 | 130)), "{signal}: {:?} {err}", out.status);
        if out.status.code() == Some(130) {
            assert!(err.lines().last().unwrap_or_default().contains("interrupted: the summaries in"), "{signal}: {err}");
            stopped += 1;
        }
        let left = common::temporary_files(&root);
        assert!(left.is_empty(), "{signal}: temporary files left: {left:?}");
    }
    assert!(stopped > 0, "neither signal found the aggregate at work: nothing was tested");
}

/// SIGHUP is left as it was: under `nohup` (which ignores it) a run goes on when it comes;
/// Ctrl-C then stops it as usual.
#[cfg(unix)]
#[test]
fn nohup_keeps_a_run_going_on_sighup() {
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("one");
    let mut child = std::process::Command::new("nohup")
        .arg(assert_cmd::cargo::cargo_bin("sweep"))
        .args(["single", "--powder", "fine", "--domain", "3", "--voxels", "768", "--out"])
        .arg(&out_dir)
        .current_dir(tmp.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    wait_until("the analyses of sweep single", || out_dir.join("blocks.csv").is_file());
    let pid = child.id().to_string();
    let kill = |signal: &str| std::process::Command::new("kill").args([signal, &pid]).status().unwrap();
    assert!(kill("-HUP").success());
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert!(child.try_wait().unwrap().is_none(), "SIGHUP under nohup stopped the run");
    assert!(kill("-INT").success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", String::from_utf8_lossy(&out.stderr));
}

/// A `--reference` folder given on the command line that cannot be read is exit code 2 for
/// `run`, `aggregate` and `report`, before anything is written: the earlier
/// `paper_comparison.csv` stays (a review found `aggregate --reference <typo>` removing it).
#[test]
fn a_bad_reference_folder_is_an_input_error() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "r.toml", &tiny("r", "\"fine\"", 1, 300));
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let comparison = results.join("r/paper_comparison.csv");
    let before = std::fs::read(&comparison).unwrap();
    let bad = tmp.path().join("no-such-folder");
    for sub in ["run", "aggregate"] {
        let assert = sweep().arg(sub).arg(&file).arg("--results").arg(&results).arg("--reference").arg(&bad).assert().code(2);
        let err = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
        assert!(err.contains("invalid --reference") && err.lines().count() == 1, "{sub}: {err}");
    }
    sweep().arg("report").arg(results.join("r")).arg("--reference").arg(&bad).assert().code(2);
    assert!(!results.join("r/report.md").exists());
    assert_eq!(std::fs::read(&comparison).unwrap(), before);
}

/// A pressure with the same values as `press` under another name is warned of by `plan` and
/// `run` (allowed: its groups differ only in their seeds), at its entry's line and column.
#[test]
fn entries_with_the_same_values_are_warned_of() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"v\"\nseed = 1\nreplicas = 1\npowders = [\"fine\"]\ncases = [\"I\"]\n\
                pressures = [\"press\", { name = \"p1\", p = [1.0, 1.0, 1.0] }]\n[defaults]\nfail_limit = 200\n";
    let file = write_sweep(tmp.path(), "v.toml", text);
    let results = tmp.path().join("res");
    for command in ["plan", "run"] {
        let out = sweep().arg(command).arg(&file).arg("--results").arg(&results).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{command}: {err}");
        let warning = format!("warning: {}: line 6, column 23: pressure 'p1' has the same values as 'press'", file.display());
        assert_eq!(err.matches(&warning).count(), 1, "{command}: {err}");
    }
}

/// A first step under a tenth of `d_min` is warned of by `plan` once, for the pressures that
/// move fillers (R9), and by `single` with a pressure; never without one. Blocks and spheres
/// alike (R17 takes R9 over), in a sweep file (at the line of `initial_step`) and in
/// `single --shape spheres`.
#[test]
fn short_first_steps_are_warned_of() {
    let tmp = tempfile::tempdir().unwrap();
    let warning = "initial_step = 0.0001: first moves of initial_step · L = 0.0001 are under a tenth of d_min";
    let base = "name = \"s\"\nseed = 1\nreplicas = 2\npowders = [\"fine\"]\n";
    let files = [
        ("cases = [\"I\", \"II\"]\npressures = [\"std\", \"press\"]", true),
        ("cases = [\"I\", \"II\"]\npressures = [\"std\"]", false),
        ("shape = \"spheres\"\npressures = [\"std\", { name = \"half\", p = [0.5, 0.5, 0.5] }]", true),
        ("shape = \"spheres\"\npressures = [\"std\"]", false),
    ];
    for (k, (lists, warns)) in files.into_iter().enumerate() {
        let text = format!("{base}{lists}\n[defaults]\ninitial_step = 0.0001\n");
        let file = write_sweep(tmp.path(), &format!("s{k}.toml"), &text);
        let out = sweep().arg("plan").arg(&file).arg("--results").arg(tmp.path().join("res")).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{err}");
        assert_eq!(err.matches(warning).count(), usize::from(warns), "{lists}: {err}");
        let at = format!("warning: {}: line 8, column 1: {warning}", file.display());
        assert_eq!(err.matches(&at).count(), usize::from(warns), "{lists}: {err}");
    }
    // (A few trials of bimodal1: the warning comes before the run, and short steps make
    // pressed runs slow.)
    for shape in ["blocks", "spheres"] {
        for (pressure, warns) in [(Some("--pressure"), true), (None, false)] {
            let out_dir = tmp.path().join(format!("single-{shape}-{warns}"));
            let mut cmd = sweep();
            cmd.args(["single", "--shape", shape, "--powder", "bimodal1", "--fail-limit", "5", "--initial-step", "0.0001"]);
            cmd.args(pressure).arg("--out").arg(&out_dir);
            let out = cmd.output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(0), "{err}");
            assert_eq!(err.matches(warning).count(), usize::from(warns), "{shape} {pressure:?}: {err}");
        }
    }
}

/// A domain other than the paper's with `voxels` left at its default 256 is warned of, once,
/// by `plan` and `single` (coarser voxels and a larger `d_min`, which a review found lowering
/// φ by 6 points at L = 2 without a word), at the line of `domain` in a sweep file; not when
/// `voxels` is given, in `[defaults]`, `[sweep]` or `--voxels`, nor at the paper's domain.
#[test]
fn default_voxels_on_another_domain_are_warned_of() {
    let tmp = tempfile::tempdir().unwrap();
    let warning = "with the default voxels = 256 (R11): voxels 2.000 times the paper's side (L / N against 1/256)";
    let base = "name = \"d\"\nseed = 1\nreplicas = 2\npowders = [\"fine\"]\ncases = [\"I\", \"II\"]\n";
    for (k, (extra, warns)) in [
        ("[defaults]\ndomain = 2.0\n", true),
        ("[defaults]\ndomain = 2.0\nvoxels = 512\n", false),
        ("[defaults]\ndomain = 2.0\n[sweep]\nvoxels = [256, 512]\n", false),
        ("[defaults]\nvoxels = 256\n", false),
        ("", false),
    ]
    .into_iter()
    .enumerate()
    {
        let file = write_sweep(tmp.path(), &format!("d{k}.toml"), &format!("{base}{extra}"));
        let out = sweep().arg("plan").arg(&file).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{extra}: {err}");
        assert_eq!(err.matches(warning).count(), usize::from(warns), "{extra}: {err}");
        if warns {
            assert!(err.contains("give voxels = 512 to keep the paper's"), "{err}");
            assert!(err.contains(&format!("warning: {}: line 7, column 1: domain = 2 with", file.display())), "{err}");
        }
    }
    for (voxels, warns, shape) in [
        (None, true, "blocks"),
        (Some("512"), false, "blocks"),
        (Some("256"), false, "blocks"),
        (None, true, "spheres"),
        (Some("512"), false, "spheres"),
    ] {
        let mut cmd = sweep();
        cmd.args(["single", "--shape", shape, "--powder", "fine", "--domain", "2", "--fail-limit", "50", "--no-rdf"]);
        if shape == "blocks" {
            cmd.arg("--no-correlation");
        }
        cmd.arg("--out").arg(tmp.path().join(format!("one-{shape}-{voxels:?}")));
        if let Some(v) = voxels {
            cmd.args(["--voxels", v]);
        }
        let out = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{err}");
        assert_eq!(err.matches(warning).count(), usize::from(warns), "--voxels {voxels:?}: {err}");
        if warns {
            assert!(err.contains("give --voxels 512 to keep the paper's"), "{err}");
        }
    }
}

/// `run`, `aggregate` and `report` into a folder they cannot write are bad input (exit 2)
/// and change nothing, and so is `single --out` below such a folder, which creates
/// nothing; `status` of a folder where nothing has run says so. (The read-only part needs a
/// user whom permissions bind: as root, the commands run as `nobody` through `setpriv`; it
/// is skipped, with a note, only as root without `setpriv`.)
#[cfg(unix)]
#[test]
fn unwritable_folders_are_bad_input_and_status_says_when_nothing_ran() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "w.toml", &tiny("w", "\"fine\"", 1, 200));
    let results = tmp.path().join("res");
    let out = sweep().arg("status").arg(&file).arg("--results").arg(&results).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("does not exist yet: nothing of this sweep has run there"), "{err}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("0 done, 4 pending"));
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let root = results.join("w");
    let summary = std::fs::read(root.join("summary.csv")).unwrap();
    std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o555)).unwrap();
    let Some(_) = common::sweep_bound_by_permissions(tmp.path()) else {
        eprintln!("note: root without setpriv: the unwritable-folder checks are skipped");
        std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o755)).unwrap();
        return;
    };
    let bound = || common::sweep_bound_by_permissions(tmp.path()).unwrap();
    let aggregate = bound().arg("aggregate").arg(&file).arg("--results").arg(&results).output().unwrap();
    let report = bound().arg("report").arg(&root).output().unwrap();
    let below = root.join("p/q");
    let single = bound().args(["single", "--powder", "fine", "--fail-limit", "50", "--out"]).arg(&below).output().unwrap();
    let run = bound().arg("run").arg(&file).arg("--results").arg(&results).output().unwrap();
    let cases = [
        ("--results = ", "the folder is not writable", aggregate),
        ("RESULTS_DIR = ", "the folder is not writable", report),
        ("--out = ", "cannot create the folder", single),
        ("--results: ", "cannot write into", run),
    ];
    for (what, message, out) in cases {
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(&format!("invalid {what}")) && err.contains(message), "{err}");
        assert_eq!(err.lines().count(), 1, "one line: {err}");
    }
    assert_eq!(std::fs::read(root.join("summary.csv")).unwrap(), summary);
    assert!(!root.join("report.md").exists() && !root.join("p").exists());
    std::fs::set_permissions(&root, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// A powder with a mean side below `2 r` is warned of by `plan` and `run`, once (a review
/// found `plan` silent), at the class's entry.
#[test]
fn thin_sides_are_warned_of_by_plan_and_run() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"t\"\nseed = 1\nreplicas = 2\ncases = [\"I\"]\n\
                powders = [{ name = \"flake\", classes = [[0.2, 0.2, 0.01]] }]\n[defaults]\nfail_limit = 100\n";
    let file = write_sweep(tmp.path(), "t.toml", text);
    for command in ["plan", "run"] {
        let out = sweep().arg(command).arg(&file).arg("--results").arg(tmp.path().join("res")).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{command}: {err}");
        let warning = "powder 'flake' class 0: mean side lz = 0.01 is below the smallest block side 2 r = 0.04";
        let warning = format!("warning: {}: line 5, column 41: {warning}", file.display());
        assert_eq!(err.matches(&warning).count(), 1, "{command}: {err}");
    }
}

/// Realization folders that the plan does not name are kept and named in a warning (a review
/// found another sweep file with the same name taking the folder over without a word).
#[test]
fn folders_outside_the_plan_are_kept_with_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let results = tmp.path().join("res");
    let two = write_sweep(tmp.path(), "two.toml", &tiny("w", "\"fine\"", 2, 300));
    sweep().arg("run").arg(&two).arg("--results").arg(&results).assert().code(0);
    let one = write_sweep(tmp.path(), "one.toml", &tiny("w", "\"fine\"", 1, 300));
    let assert = sweep().arg("run").arg(&one).arg("--results").arg(&results).assert().code(0);
    let err = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(err.contains("warning: 4 realization folder(s)") && err.contains("fine-I-press-r02"), "{err}");
    assert!(results.join("w/realizations/fine-I-std-r02/result.json").is_file(), "kept");
}

/// `plan` warns of a voxel grid past 2 GiB per realization before anything runs (a user found
/// `voxels = 4096` accepted in silence), at the line of `voxels`, and counts the voxel image; a
/// paper-sized grid has no such warning.
#[test]
fn plan_warns_of_large_voxel_grids() {
    let tmp = tempfile::tempdir().unwrap();
    let warnings = |extra: &str| {
        let text = format!("{}voxels = 4096\n{extra}", tiny("v", "\"fine\"", 1, 300));
        let file = write_sweep(tmp.path(), "v.toml", &text);
        let out = sweep().arg("plan").arg(&file).arg("--results").arg(tmp.path()).output().unwrap();
        assert_eq!(out.status.code(), Some(0));
        String::from_utf8(out.stderr).unwrap()
    };
    let err = warnings("");
    assert!(
        err.contains("v.toml: line 9, column 1: voxels = 4096: the voxel grid takes 8.0 GiB per realization, one for each of `run`'s threads"),
        "{err}"
    );
    let err = warnings("[analysis]\nvoxel_image = \"touched\"\n");
    assert!(err.contains("8.0 GiB and the voxel image 64 GiB (72 GiB in all)"), "{err}");
    let file = write_sweep(tmp.path(), "p.toml", &tiny("p", "\"fine\"", 1, 300));
    let out = sweep().arg("plan").arg(&file).arg("--results").arg(tmp.path()).output().unwrap();
    assert!(!String::from_utf8(out.stderr).unwrap().contains("GiB"));
}

/// A later run removes from a finished realization's folder the temporary files older than 10
/// minutes (a run killed while writing one and resumed within the 10 minutes left it there), and
/// keeps the younger ones, the markers and the results.
#[test]
fn a_later_run_removes_old_leftovers_of_finished_realizations() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "a.toml", &tiny("a", "\"fine\"", 1, 300));
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).args(["--only", "case=I"]).assert().code(0);
    let dir = results.join("a/realizations/fine-I-std-r01");
    for name in [".tmp-old", ".tmp-young"] {
        std::fs::write(dir.join(name), b"x").unwrap();
    }
    let old = std::time::SystemTime::now() - std::time::Duration::from_secs(11 * 60);
    std::fs::File::options().write(true).open(dir.join(".tmp-old")).unwrap().set_modified(old).unwrap();
    let out = sweep().arg("run").arg(&file).arg("--results").arg(&results).args(["--only", "case=I"]).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stderr).contains("0 realization(s) run"), "nothing reruns");
    assert!(!dir.join(".tmp-old").exists());
    for f in [".tmp-young", "done.json", "result.json", "blocks.csv"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
}
