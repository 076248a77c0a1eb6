//! The analysis files of each realization (SPEC R13–R16) on the real binary: `sweep single`
//! writes rdf.csv, correlation.csv, orientation.csv and kinetics.csv with their headers, the
//! `--no-*` flags and a sweep file's `[analysis]` table switch them off, and changing the
//! `[analysis]` table makes the results stale.

mod common;
use common::{sweep, tiny, write_sweep};
use std::path::Path;

const HEADERS: [(&str, &str); 4] = [
    ("rdf.csv", "shell,r_lo,r_hi,r_mid,pairs,g,g_ll,g_ls,g_ss"),
    ("correlation.csv", "shell,r_lo,r_hi,r_mid,g,g_z,g_x,g_y,g_u"),
    ("orientation.csv", "angle,pairs,mean_abs_delta,mean_sq_delta,variance,corr_mean,corr_mean_g,corr_class"),
    ("kinetics.csv", "trials,blocks,phi_nominal,time_s"),
];

fn first_line(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).lines().next().unwrap_or("").to_string()
}

#[test]
fn single_writes_the_four_analysis_files_and_no_rdf_suppresses_one() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("one");
    sweep()
        .args(["single", "--powder", "bimodal1", "--case", "II", "--seed", "3", "--fail-limit", "500", "--out"])
        .arg(&out)
        .assert()
        .code(0);
    for (file, header) in HEADERS {
        assert_eq!(first_line(&out.join(file)), header, "{file}");
    }
    // 26 shells of 5/256 up to L/2 (the last one cut), one row each.
    assert_eq!(std::fs::read_to_string(out.join("rdf.csv")).unwrap().lines().count(), 27);
    // The paper's R15 for bimodal1: large blocks (class 0) only.
    let orientation = std::fs::read_to_string(out.join("orientation.csv")).unwrap();
    assert!(orientation.lines().skip(1).all(|l| l.ends_with(",0")), "{orientation}");

    // Again into the same folder without rdf.csv: the old one goes, the others stay.
    sweep()
        .args(["single", "--powder", "bimodal1", "--case", "II", "--seed", "3", "--fail-limit", "500", "--no-rdf", "--out"])
        .arg(&out)
        .assert()
        .code(0);
    assert!(!out.join("rdf.csv").exists());
    for f in ["correlation.csv", "orientation.csv", "kinetics.csv", "blocks.csv", "result.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }

    let none = tmp.path().join("none");
    sweep()
        .args([
            "single",
            "--powder",
            "fine",
            "--fail-limit",
            "300",
            "--no-rdf",
            "--no-correlation",
            "--no-orientation",
            "--no-kinetics",
            "--out",
        ])
        .arg(&none)
        .assert()
        .code(0);
    let mut names: Vec<String> =
        std::fs::read_dir(&none).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    assert_eq!(names, ["blocks.csv", "result.json"]);

    sweep().args(["single", "--correlation-class", "big", "--out"]).arg(tmp.path().join("x")).assert().code(2);
}

#[test]
fn an_analysis_table_switches_files_off_and_changes_make_results_stale() {
    let tmp = tempfile::tempdir().unwrap();
    let base = tiny("an", "\"fine\"", 1, 400);
    let file = write_sweep(tmp.path(), "an.toml", &format!("{base}[analysis]\nrdf = false\n"));
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let dirs: Vec<_> = std::fs::read_dir(results.join("an/realizations")).unwrap().map(|e| e.unwrap().path()).collect();
    assert_eq!(dirs.len(), 4);
    for d in &dirs {
        assert!(!d.join("rdf.csv").exists(), "{}", d.display());
        for (file, header) in &HEADERS[1..] {
            assert_eq!(first_line(&d.join(file)), *header, "{}", d.display());
        }
    }
    // Back to the defaults: the analysis settings are part of the parameter hash.
    write_sweep(tmp.path(), "an.toml", &base);
    let status = sweep().arg("status").arg(&file).arg("--results").arg(&results).output().unwrap();
    assert!(String::from_utf8(status.stdout).unwrap().contains("0 done, 0 pending, 4 stale"));
    sweep().arg("run").arg(&file).arg("--results").arg(&results).arg("--rerun-stale").assert().code(0);
    for d in &dirs {
        assert_eq!(first_line(&d.join("rdf.csv")), HEADERS[0].1);
    }
}
