//! Good and bad sweep files side by side (`tests/specs/{good,bad}`): every good file plans,
//! every bad file fails with exit code 2 and the one-line message written in its first line
//! (`#^ expected substring`), naming the file.

mod common;
use common::sweep;
use std::path::Path;

fn files(kind: &str) -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/specs").join(kind);
    let mut v: Vec<_> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    v.retain(|p| p.extension().is_some_and(|e| e == "toml"));
    v.sort();
    assert!(!v.is_empty());
    v
}

#[test]
fn good_files_plan() {
    let scratch = tempfile::tempdir().unwrap();
    for f in files("good") {
        let out = sweep().args(["plan"]).arg(&f).arg("--results").arg(scratch.path()).output().unwrap();
        assert!(out.status.success(), "{}: {}", f.display(), String::from_utf8_lossy(&out.stderr));
        let listing = String::from_utf8(out.stdout).unwrap();
        assert!(listing.lines().count() > 1 && listing.contains("pending"), "{listing}");
    }
}

#[test]
fn bad_files_fail_with_their_message() {
    let scratch = tempfile::tempdir().unwrap();
    for f in files("bad") {
        let text = std::fs::read_to_string(&f).unwrap();
        let expected = text.lines().next().unwrap().strip_prefix("#^").expect("a #^ first line").trim();
        for sub in ["plan", "run", "status"] {
            let out = sweep().arg(sub).arg(&f).arg("--results").arg(scratch.path()).output().unwrap();
            assert_eq!(out.status.code(), Some(2), "{sub} {}", f.display());
            let err = String::from_utf8(out.stderr).unwrap();
            assert_eq!(err.lines().count(), 1, "one line: {err}");
            assert!(err.contains(expected), "{}:\n expected: {expected}\n got: {err}", f.display());
            assert!(err.contains(&*f.to_string_lossy()), "names the file: {err}");
            assert!(err.contains("hint:"), "gives a hint: {err}");
        }
        // Nothing ran: no results folder for the sweep.
        assert_eq!(std::fs::read_dir(scratch.path()).unwrap().count(), 0, "{}", f.display());
    }
}

/// Every sweep file in `sweeps/` plans, with the number of realizations it was written for
/// (the table of sweep files in crates/sweep/README.md; a new file must be added here).
#[test]
fn the_shipped_sweep_files_are_valid() {
    let mut files: Vec<String> = std::fs::read_dir(common::sweeps_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".toml"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 6, "{files:?}");
    for f in &files {
        let path = common::sweeps_dir().join(f);
        let out = sweep().arg("plan").arg(&path).arg("--results").arg("/nonexistent").output().unwrap();
        assert!(out.status.success(), "{f}: {}", String::from_utf8_lossy(&out.stderr));
        let n = String::from_utf8(out.stdout).unwrap().lines().count() - 1;
        let expected = match f.as_str() {
            "smoke.toml" => 2 * 2 * 2 * 2,
            "paper-table3.toml" => 5 * 6 * 2 * 5,
            "paper-table6.toml" | "paper-table6-round.toml" => 5 * 2 * 5,
            "larger-domain.toml" => 2 * 2 * 2 * 3,
            "granular-iv.toml" => 5,
            other => panic!("{other}: no expected size: add it to this test"),
        };
        assert_eq!(n, expected, "{f}");
    }
}
