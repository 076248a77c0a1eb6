//! The whole of the paper's Table 3 at full size (SPEC R8–R12): `sweeps/paper-table3.toml` as
//! shipped, with 2 replicas instead of 5 and the analyses off, run by the binary, read back
//! from its `paper_comparison.csv`. Every rotated case and every pressure cell, where the
//! other full-size tests (`packing-core/tests/statistics.rs`) cover two cells of case I std.
//!
//! Tolerances, from the paper's own scatter: each of its cells is one realization, about ±1
//! point (SPEC "How close a faithful implementation gets"); ours has a sem of about 0.36
//! points per cell with 2 replicas.
//! - The mean of ours − paper over the 60 cells is within 1.1 points of the documented +1.4
//!   (its standard error is about `√(1² + 0.36²) / √60 = 0.14`, so 1.1 is some 8 of them).
//!   Measured +1.41.
//! - The mean effect of pressure, `φ_press − φ_std` over the 30 pairs of cells, is within
//!   1.5 points of the paper's +3.51 (standard error about `√(2 · 1² + 2 · 0.36²) / √30 =
//!   0.27`: 1.5 is some 5 of them). Measured +4.18. A pressure step that does nothing gives 0.
//! - At least 45 of the 60 cells lie within 3 points (measured 53; 54 with 5 replicas).

mod common;
use common::{sweep, sweeps_dir};
use std::collections::HashMap;

#[test]
fn paper_table3_at_full_size() {
    let tmp = tempfile::tempdir().unwrap();
    let shipped = std::fs::read_to_string(sweeps_dir().join("paper-table3.toml")).unwrap();
    assert_eq!(shipped.matches("\nreplicas = 5\n").count(), 1, "the shipped file's replicas line");
    let text = shipped.replace("\nreplicas = 5\n", "\nreplicas = 2\n")
        + "\n[analysis]\nrdf = false\ncorrelation = false\norientation = false\nkinetics = false\n";
    let file = tmp.path().join("t3.toml");
    std::fs::write(&file, text).unwrap();
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).args(["--threads", "2"]).assert().code(0);

    let mut reader = csv::Reader::from_path(results.join("paper-table3/paper_comparison.csv")).unwrap();
    let headers = reader.headers().unwrap().clone();
    let col = |name: &str| headers.iter().position(|h| h == name).unwrap_or_else(|| panic!("column {name}"));
    let (table, powder, case, pressure, paper, mean, n) =
        (col("table"), col("powder"), col("case"), col("pressure"), col("paper"), col("mean"), col("n"));
    // (powder, case, pressure) -> (paper, ours)
    let mut cells: HashMap<(String, String, String), (f64, f64)> = HashMap::new();
    for row in reader.records() {
        let row = row.unwrap();
        if &row[table] != "3" {
            continue;
        }
        assert_eq!(&row[n], "2", "{row:?}");
        let key = (row[powder].to_string(), row[case].to_string(), row[pressure].to_string());
        let value = (row[paper].parse().unwrap(), row[mean].parse().unwrap());
        assert!(cells.insert(key, value).is_none(), "one row per cell");
    }
    assert_eq!(cells.len(), 60, "5 powders x 6 cases x std/press");

    let diffs: Vec<f64> = cells.values().map(|(paper, ours)| ours - paper).collect();
    let mean_diff = diffs.iter().sum::<f64>() / 60.0;
    assert!((mean_diff - 1.4).abs() <= 1.1, "ours - paper over the cells: {mean_diff:+.2} points");
    let within = diffs.iter().filter(|d| d.abs() <= 3.0).count();
    assert!(within >= 45, "{within} of 60 cells within 3 points");

    let (mut ours_effect, mut paper_effect) = (0.0, 0.0);
    for ((p, c, pressure), &(paper_std, ours_std)) in &cells {
        if pressure == "std" {
            let (paper_press, ours_press) = cells[&(p.clone(), c.clone(), "press".to_string())];
            ours_effect += (ours_press - ours_std) / 30.0;
            paper_effect += (paper_press - paper_std) / 30.0;
        }
    }
    assert!((paper_effect - 3.51).abs() < 0.01, "the paper's mean effect of pressure: {paper_effect}");
    assert!((ours_effect - paper_effect).abs() <= 1.5, "pressure: ours {ours_effect:+.2}, the paper's {paper_effect:+.2} points");
}
