//! A sweep killed with SIGKILL midway and run again ends with the same summary.csv, byte for
//! byte, as an uninterrupted run: nothing half-written looks finished.

mod common;
use common::{sweep, tiny, write_sweep};

#[cfg(unix)]
#[test]
fn sigkill_midway_then_rerun_gives_the_same_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "k.toml", &tiny("k", "\"bimodal1\", \"fine\"", 3, 2000));
    sweep().arg("run").arg(&file).arg("--results").arg(tmp.path().join("whole")).assert().code(0);

    let killed = tmp.path().join("killed");
    let mut child = common::spawn_run(&file, &killed, &["--threads", "1"], std::process::Stdio::null());
    let realizations = killed.join("k/realizations");
    let done = || {
        std::fs::read_dir(&realizations)
            .map(|d| d.filter(|e| e.as_ref().unwrap().path().join("done.json").exists()).count())
            .unwrap_or(0)
    };
    let t0 = std::time::Instant::now();
    while done() < 3 && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let n = done();
    assert!((3..24).contains(&n), "killed midway ({n} of 24 done)");

    let out = sweep().arg("run").arg(&file).arg("--results").arg(&killed).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains(&format!("{} to run on", 24 - n)) || n == done(), "{err}");
    let read = |d: &str| std::fs::read(tmp.path().join(d).join("k/summary.csv")).unwrap();
    assert_eq!(read("whole"), read("killed"));
    // Written only where the paper's reference tables are found.
    let read = |d: &str| std::fs::read(tmp.path().join(d).join("k/paper_comparison.csv")).ok();
    assert_eq!(read("whole"), read("killed"));
}

/// Two processes running the same realizations into one folder at once only duplicate work
/// (crates/sweep/README.md, "Beyond one machine"): neither fails, no `error.json` is left,
/// and the summary is that of one run. (A run used to remove the other's temporary files
/// just before it renamed them into place: every attempt of the helper's showed failures.)
/// Each must have run realizations itself: then the second planned its work before the
/// first had finished, and the two overlapped.
#[test]
fn two_runs_at_once_on_one_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "c.toml", &tiny("c", "\"bimodal1\", \"fine\"", 3, 2000));
    sweep().arg("run").arg(&file).arg("--results").arg(tmp.path().join("one")).assert().code(0);
    let both = tmp.path().join("both");
    let spawn = || common::spawn_run(&file, &both, &["--threads", "1"], std::process::Stdio::piped());
    let (a, b) = (spawn(), spawn());
    for child in [a, b] {
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{err}");
        assert!(!err.contains("FAILED"), "{err}");
        let ran = err.lines().find_map(|l| l.strip_prefix("c: ")?.split_once(" realization(s) run;")?.0.parse::<usize>().ok());
        assert!(ran.is_some_and(|n| n > 0), "this run ran nothing itself: the two did not overlap\n{err}");
    }
    assert_eq!(common::files_named(&both, &["error.json"]), Vec::<std::path::PathBuf>::new());
    sweep().arg("aggregate").arg(&file).arg("--results").arg(&both).assert().code(0);
    let read = |d: &str| std::fs::read(tmp.path().join(d).join("c/summary.csv")).unwrap();
    assert_eq!(read("one"), read("both"));
}
