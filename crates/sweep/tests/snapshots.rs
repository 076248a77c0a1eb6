//! Snapshots of the smoke sweep's summary.csv and paper_comparison.csv. Neither holds a
//! wall-clock figure (those are in timing.csv), so nothing needs redacting; a change here is
//! a change of the model's output for these seeds (which should come with a MODEL_VERSION bump)
//! or of the aggregation.

mod common;
use common::{sweep, sweeps_dir};

#[test]
fn smoke_sweep_summary_and_paper_comparison() {
    let tmp = tempfile::tempdir().unwrap();
    sweep().arg("run").arg(sweeps_dir().join("smoke.toml")).arg("--results").arg(tmp.path()).assert().code(0);
    let read = |f: &str| std::fs::read_to_string(tmp.path().join("smoke").join(f)).unwrap();
    let timing = read("timing.csv");
    assert!(timing.starts_with("group,shape,powder,case,pressure,n,elapsed_s_mean"), "{timing}");
    insta::assert_snapshot!("smoke_summary_csv", read("summary.csv"));
    insta::assert_snapshot!("smoke_paper_comparison_csv", read("paper_comparison.csv"));
}
