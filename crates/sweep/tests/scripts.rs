//! `scripts/parallel-sweep.sh` on the real binary: its exit status is the shards' own code, or
//! 128 + the signal that stopped the script. Skipped (with a note) where GNU parallel is not
//! installed, unless `SWEEP_TESTS_NEED_PARALLEL=1`: then they fail. `.ci/run` installs
//! parallel and sets it, so that CI never passes them without running them.

mod common;
use common::write_sweep;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The script, or `None` (and a note) without GNU parallel.
///
/// # Panics
/// Without GNU parallel when `SWEEP_TESTS_NEED_PARALLEL` is `1`.
fn script() -> Option<PathBuf> {
    let found = Command::new("sh").args(["-c", "command -v parallel"]).stdout(Stdio::null()).status();
    if !found.is_ok_and(|s| s.success()) {
        let needed = std::env::var("SWEEP_TESTS_NEED_PARALLEL").is_ok_and(|v| v == "1");
        assert!(!needed, "GNU parallel is not installed, and SWEEP_TESTS_NEED_PARALLEL=1 asks for its tests");
        eprintln!("note: GNU parallel is not installed: skipping the parallel-sweep.sh test");
        return None;
    }
    Some(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/parallel-sweep.sh"))
}

/// `parallel-sweep.sh FILE SHARDS RESULTS THREADS` with this build's binary (`RESULTS` is
/// `dir/res`), its output into files in `dir`.
fn start(script: &Path, dir: &Path, file: &Path, shards: &str, threads: &str) -> std::process::Child {
    start_in(script, dir, file, shards, &dir.join("res"), threads, &[])
}

/// [`start`] into the results folder `results`, with the variables `env` set (in `dir`, for
/// relative paths).
fn start_in(
    script: &Path,
    dir: &Path,
    file: &Path,
    shards: &str,
    results: &Path,
    threads: &str,
    env: &[(&str, &str)],
) -> std::process::Child {
    let log = |name: &str| std::fs::File::create(dir.join(name)).unwrap();
    Command::new("bash")
        .arg(script)
        .arg(file)
        .arg(shards)
        .arg(results)
        .arg(threads)
        .env("SWEEP_BIN", env!("CARGO_BIN_EXE_sweep"))
        .envs(env.iter().copied())
        .current_dir(dir)
        .stdout(log("stdout"))
        .stderr(log("stderr"))
        .spawn()
        .unwrap()
}

/// The number of finished realizations (`done.json` files) under `results`.
fn done(results: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(results) else { return 0 };
    entries.filter_map(|e| e.ok()).filter(|e| e.path().join("done.json").is_file()).count()
}

/// Three shards that each exit 2 (bad flags) make the script exit 2, the shards' code, not
/// parallel's count of failed shards (3); the final aggregate (of a first, good run) succeeds.
#[test]
fn the_exit_status_is_the_shards_code() {
    let Some(script) = script() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(tmp.path(), "q.toml", &common::tiny("q", "\"fine\"", 1, 50));
    let status = start(&script, tmp.path(), &file, "3", "1").wait().unwrap();
    assert_eq!(status.code(), Some(0), "{}", std::fs::read_to_string(tmp.path().join("stderr")).unwrap());
    let status = start(&script, tmp.path(), &file, "3", "0").wait().unwrap();
    let err = std::fs::read_to_string(tmp.path().join("stderr")).unwrap();
    assert_eq!(status.code(), Some(2), "{err}");
    assert_eq!(err.matches("invalid --threads = 0").count(), 3, "{err}");
    assert!(err.contains("aggregated 4 of 4 realization(s)"), "{err}");
}

/// SIGTERM to the script stops the shards (passed on through parallel), aggregates what
/// finished, and exits 143 (it died at once, leaving parallel and its shards running).
#[test]
fn sigterm_stops_the_shards_and_exits_143() {
    let Some(script) = script() else { return };
    let tmp = tempfile::tempdir().unwrap();
    // 200 realizations of about 0.1 s each: 10 s on two shards.
    let text = "name = 'slow'\nseed = 5\nreplicas = 200\npowders = ['fine']\ncases = ['I']\n[analysis]\nrdf = false\n\
                correlation = false\norientation = false\nkinetics = false\n";
    let file = write_sweep(tmp.path(), "slow.toml", text);
    let realizations = tmp.path().join("res/slow/realizations");
    let mut child = start(&script, tmp.path(), &file, "2", "1");
    let begun = Instant::now();
    while done(&realizations) == 0 && begun.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let stopped = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(stopped.elapsed() < Duration::from_secs(60), "the script did not end");
        std::thread::sleep(Duration::from_millis(50));
    };
    let err = std::fs::read_to_string(tmp.path().join("stderr")).unwrap();
    assert_eq!(status.code(), Some(143), "{err}");
    assert!(err.contains("stopped by signal 15: finished results are kept; run the same command again to resume"), "{err}");
    // The shards have stopped: nothing more finishes, and not everything had.
    let finished = done(&realizations);
    std::thread::sleep(Duration::from_millis(1500));
    assert_eq!(done(&realizations), finished, "no shard runs on after the script ended");
    assert!(finished < 200, "{finished}");
    assert!(err.contains(&format!("aggregated {finished} of 200 realization(s)")), "the final aggregate ran: {err}");
}

/// A stand-in `ssh` in `dir` for GNU parallel's `PARALLEL_SSH`: it runs the command on this
/// machine, from `/` as a login lands in a home folder and with `SHELL` set as sshd sets it
/// (parallel's remote wrapper runs the shard with `$SHELL`). For a shard, it first runs the
/// shell line `on_shard` (with `$host`); parallel also asks each host for its core count
/// (`exec parallel --number-of-threads`), and only its job wrapper (`exec perl ...
/// GNU_Parallel_worker`) is a shard.
fn fake_ssh(dir: &Path, on_shard: &str) -> PathBuf {
    let ssh = format!(
        "#!/bin/sh\nhost=$1; shift\n[ \"$1\" = -- ] && shift\ncase \"$*\" in *GNU_Parallel_worker*) {on_shard};; esac\n\
         cd /\nexport SHELL=/bin/sh\nexec /bin/sh -c \"$*\"\n"
    );
    let fake = write_sweep(dir, "fake-ssh", &ssh);
    assert!(Command::new("chmod").arg("+x").arg(&fake).status().unwrap().success());
    fake
}

/// `SSH_HOSTS`: the shards go through ssh to the hosts named, in the folder of the script's
/// caller (relative paths), each argument intact (a results folder with a space), and the
/// summary is the one of a one-process run. The `ssh` is a stand-in (GNU parallel's
/// `PARALLEL_SSH`) that logs the host and runs the command here, from `/` as a login lands in
/// a home folder, with `SHELL` set as sshd sets it (parallel's remote wrapper runs the shard
/// with `$SHELL`; where the caller has none, as under CI, each shard did nothing and exited 0):
/// what it checks is the script's and parallel's part, not a network.
#[test]
fn ssh_hosts_send_the_shards_through_ssh() {
    let Some(script) = script() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("hosts.log");
    let fake = fake_ssh(tmp.path(), &format!("echo \"$host\" >> '{}'", log.display()));
    let file = write_sweep(tmp.path(), "q.toml", &common::tiny("q", "\"fine\"", 2, 50));
    let env = [("SSH_HOSTS", "h1,h2"), ("PARALLEL_SSH", fake.to_str().unwrap())];
    let relative = Path::new("with space/res");
    let status = start_in(&script, tmp.path(), Path::new("q.toml"), "3", relative, "1", &env).wait().unwrap();
    let results = tmp.path().join(relative);
    let err = std::fs::read_to_string(tmp.path().join("stderr")).unwrap();
    assert_eq!(status.code(), Some(0), "{err}");
    let hosts = std::fs::read_to_string(&log).unwrap_or_default();
    let hosts: Vec<&str> = hosts.lines().collect();
    assert_eq!(hosts.len(), 3, "one ssh job per shard: {hosts:?}");
    assert!(hosts.iter().all(|h| ["h1", "h2"].contains(h)), "{hosts:?}");
    assert_eq!(done(&results.join("q/realizations")), 8, "{err}");
    // The same summary as one process.
    let one = tmp.path().join("one");
    let out = Command::new(env!("CARGO_BIN_EXE_sweep")).arg("run").arg(&file).arg("--results").arg(&one).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary = |root: &Path| std::fs::read(root.join("q/summary.csv")).unwrap();
    assert_eq!(summary(&results), summary(&one));
}

/// `SSH_HOSTS` with hosts that do not share the results folder: every shard exits 0 and the
/// final aggregate here finds nothing. The script exits with the aggregate's code (2) and says
/// that the hosts must write into the folder at the same path. The stand-in `ssh` ends each
/// shard with 0 before it runs, as a host would whose results stay on its own disk.
#[test]
fn ssh_shards_whose_results_are_elsewhere_get_a_hint() {
    let Some(script) = script() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let fake = fake_ssh(tmp.path(), "exit 0");
    let file = write_sweep(tmp.path(), "q.toml", &common::tiny("q", "\"fine\"", 1, 50));
    let env = [("SSH_HOSTS", "h1,h2"), ("PARALLEL_SSH", fake.to_str().unwrap())];
    let status = start_in(&script, tmp.path(), &file, "2", &tmp.path().join("res"), "1", &env).wait().unwrap();
    let err = std::fs::read_to_string(tmp.path().join("stderr")).unwrap();
    assert_eq!(status.code(), Some(2), "{err}");
    assert!(err.contains("no results of sweep 'q' there"), "{err}");
    assert!(err.contains("every shard exited 0, yet the final aggregate failed: with SSH_HOSTS"), "{err}");
    assert_eq!(done(&tmp.path().join("res/q/realizations")), 0, "no shard ran");
}
