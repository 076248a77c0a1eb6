//! Helpers shared by the CLI tests: the real `sweep` binary, scratch folders, small sweeps.
#![allow(dead_code)]

use assert_cmd::Command;
use std::path::{Path, PathBuf};

/// The `sweep` binary under test.
pub fn sweep() -> Command {
    Command::cargo_bin("sweep").expect("the sweep binary is built")
}

/// `sweep run FILE --results RESULTS EXTRA...` started as a child process (for the tests that
/// signal it or run several at once), its stderr going to `stderr`.
pub fn spawn_run(file: &Path, results: &Path, extra: &[&str], stderr: std::process::Stdio) -> std::process::Child {
    std::process::Command::new(assert_cmd::cargo::cargo_bin("sweep"))
        .arg("run")
        .arg(file)
        .arg("--results")
        .arg(results)
        .args(extra)
        .stderr(stderr)
        .spawn()
        .expect("start sweep run")
}

/// The `sweep` binary run as a user whom file permissions bind, for the tests of unwritable
/// folders: this user, unless it is root (whom they do not bind), else the user `nobody`
/// (65534) through util-linux's `setpriv`; `None` as root without `setpriv`, or where
/// `nobody` cannot run the binary (a build under root's private home). `dir` (the test's
/// scratch folder, root's and private) is opened to the others for the second case.
#[cfg(unix)]
pub fn sweep_bound_by_permissions(dir: &Path) -> Option<Command> {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    // (A new file's owner is the effective user, without libc.)
    let probe = tempfile::NamedTempFile::new_in(dir).expect("a file in the scratch folder");
    if probe.as_file().metadata().expect("its metadata").uid() != 0 {
        return Some(sweep());
    }
    let setpriv = ["--reuid=65534", "--regid=65534", "--clear-groups"];
    let bin = assert_cmd::cargo::cargo_bin("sweep");
    let works = std::process::Command::new("setpriv")
        .args(setpriv)
        .arg(&bin)
        .arg("--version")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !works {
        return None;
    }
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o755)).expect("open the scratch folder");
    let mut command = Command::new("setpriv");
    command.args(setpriv).arg(bin);
    Some(command)
}

/// The names of the temporary files (`.tmp-…`, written before a rename) left in `dir`.
pub fn temporary_files(dir: &Path) -> Vec<String> {
    let entries = std::fs::read_dir(dir).expect("a readable folder");
    let names = entries.map(|e| e.expect("a folder entry").file_name().to_string_lossy().into_owned());
    names.filter(|n| n.starts_with(".tmp-")).collect()
}

/// The workspace's `sweeps/` folder.
pub fn sweeps_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../sweeps")
}

/// A small sweep: `powders` × I, II × std, press × `replicas`, with F = `fail_limit`.
pub fn tiny(name: &str, powders: &str, replicas: u32, fail_limit: u64) -> String {
    format!(
        "name = \"{name}\"\nseed = 99\nreplicas = {replicas}\npowders = [{powders}]\ncases = [\"I\", \"II\"]\npressures = [\"std\", \"press\"]\n[defaults]\nfail_limit = {fail_limit}\n"
    )
}

/// Writes a sweep file into `dir` and returns its path.
pub fn write_sweep(dir: &Path, file: &str, text: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, text).expect("write the sweep file");
    p
}

/// Every file under `root` (relative paths, sorted), with the given names only.
pub fn files_named(root: &Path, names: &[&str]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read_dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if names.iter().any(|n| p.file_name().is_some_and(|f| f == *n)) {
                out.push(p.strip_prefix(root).expect("under root").to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// A done.json without its wall-clock field (`analysis_s`), for comparisons.
pub fn done_without_clock(path: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).expect("read done")).expect("parse done");
    let clock = v.as_object_mut().expect("an object").remove("analysis_s");
    assert!(clock.is_some_and(|c| c.as_f64().is_some_and(|s| s >= 0.0)), "{}: analysis_s", path.display());
    v
}

/// A result.json without its wall-clock fields, for comparisons.
pub fn result_without_clock(path: &Path) -> packing_core::RunResult {
    let r: packing_core::RunResult = serde_json::from_slice(&std::fs::read(path).expect("read result")).expect("parse result");
    r.without_wall_clock()
}
