//! The whole of the paper's Table 3 at full size (SPEC R8–R12): `sweeps/paper-table3.toml` as
//! shipped, with 2 replicas instead of 5 and the analyses off, run by the binary, read back
//! from its `paper_comparison.csv`. Every rotated case and every pressure cell, where the
//! other full-size tests (`packing-core/tests/statistics.rs`) cover two cells of case I std.
//!
//! What is compared: the SPEC's offsets of a faithful implementation from the paper ("How
//! close a faithful implementation gets": ours − paper +1.1 points on average over the 30 std
//! cells, +1.7 over the 30 press cells, +1.4 over all 60, from four seeds per cell). They were
//! measured against the same fixed numbers of the paper as ours are, so the paper's own ±1 point
//! of scatter per cell is in both alike and is no part of the tolerance. What is:
//! - our standard error, `√(Σ sem²) / cells` from the cells' sems (2 replicas each): measured
//!   0.107 points (std), 0.083 (press), 0.068 (all);
//! - the SPEC's own: its offsets are means of four seeds per cell of the same model, so their
//!   standard error is ours × √(2 / 4) (the scatter of one realization estimated from ours);
//! - the SPEC's rounding to one decimal, 0.05 (0.1 for a difference of two of its numbers).
//!
//! The tolerance is 4 of the combined standard errors plus the rounding, computed from the
//! data here: about 0.58 points (std), 0.46 (press), 0.38 (all). Measured at these seeds:
//! +1.07, +1.74, +1.41. The mean effect of pressure, `φ_press − φ_std` over the 30 pairs of
//! cells, is the paper's (+3.51) plus the SPEC's press − std offsets, 1.7 − 1.1 = 0.6: within 4
//! standard errors (√(Σ sem_std² + sem_press²) / 30 = 0.135 for ours, × √1.5 with the SPEC's)
//! plus 0.1 of rounding, about 0.76 points. Measured +4.18, 0.07 above +4.11. A pressure step
//! that does nothing gives 0. Checked when these bounds were set: `redraw = "per_block"` gives
//! −3.3 and −2.1 points (std, press), `d_min = 1/256` +7.1 and +9.2, both far out; the blocks'
//! round rule of README ("Spheres"), +1.9 points on average, would be 0.5 above the 1.4 (the
//! old tolerance here, 1.1 points, let it pass). `small_draw = "redraw"` does not show in φ
//! (+1.17, +1.69): it changes the small blocks' counts (Table 4), not the packing fraction.
//!
//! At least 45 of the 60 cells lie within 3 points of the paper (measured 53; the SPEC's
//! implementation 54). This count does hold the paper's scatter (how many cells it puts beyond
//! 3 points), so it is a coarse check: 45 is 4 binomial standard errors (√(60 · 0.9 · 0.1) =
//! 2.3) below the SPEC's 54.

mod common;
use common::{sweep, sweeps_dir};
use std::collections::HashMap;

/// Replicas per cell in this run (the shipped file has 5).
const REPLICAS: f64 = 2.0;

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
    let (table, powder, case, pressure, paper, mean, sem, n) =
        (col("table"), col("powder"), col("case"), col("pressure"), col("paper"), col("mean"), col("sem"), col("n"));
    // (powder, case, pressure) -> (paper, ours, our sem)
    let mut cells: HashMap<(String, String, String), (f64, f64, f64)> = HashMap::new();
    for row in reader.records() {
        let row = row.unwrap();
        if &row[table] != "3" {
            continue;
        }
        assert_eq!(row[n].parse::<f64>().unwrap(), REPLICAS, "{row:?}");
        let key = (row[powder].to_string(), row[case].to_string(), row[pressure].to_string());
        let value = (row[paper].parse().unwrap(), row[mean].parse().unwrap(), row[sem].parse().unwrap());
        assert!(cells.insert(key, value).is_none(), "one row per cell");
    }
    assert_eq!(cells.len(), 60, "5 powders x 6 cases x std/press");

    // The SPEC's offsets are means of 4 seeds per cell: their standard error is ours × √(2 / 4).
    let spec_share = (1.0 + REPLICAS / 4.0).sqrt();
    let mut failures = Vec::new();
    for (label, spec_offset) in [("std", 1.1), ("press", 1.7), ("all", 1.4)] {
        let chosen: Vec<&(f64, f64, f64)> =
            cells.iter().filter(|((_, _, pressure), _)| label == "all" || pressure == label).map(|(_, cell)| cell).collect();
        let count = chosen.len() as f64;
        let mean_diff = chosen.iter().map(|(paper, ours, _)| ours - paper).sum::<f64>() / count;
        let se = chosen.iter().map(|(_, _, s)| s * s).sum::<f64>().sqrt() / count;
        let tolerance = 4.0 * se * spec_share + 0.05;
        let line = format!(
            "{label}: ours − paper {mean_diff:+.3} ± {se:.3} points (SE, {count} cells); SPEC {spec_offset:+.1}, tolerance {tolerance:.3} ({:.1} of our SE off)",
            (mean_diff - spec_offset) / se
        );
        eprintln!("{line}");
        if (mean_diff - spec_offset).abs() > tolerance {
            failures.push(line);
        }
    }
    let within = cells.values().filter(|(paper, ours, _)| (ours - paper).abs() <= 3.0).count();
    eprintln!("{within} of 60 cells within 3 points");
    if within < 45 {
        failures.push(format!("{within} of 60 cells within 3 points, at least 45 expected"));
    }

    let (mut ours_effect, mut paper_effect, mut variance) = (0.0, 0.0, 0.0);
    for ((p, c, pressure), &(paper_std, ours_std, sem_std)) in &cells {
        if pressure == "std" {
            let (paper_press, ours_press, sem_press) = cells[&(p.clone(), c.clone(), "press".to_string())];
            ours_effect += (ours_press - ours_std) / 30.0;
            paper_effect += (paper_press - paper_std) / 30.0;
            variance += (sem_std * sem_std + sem_press * sem_press) / (30.0 * 30.0);
        }
    }
    assert!((paper_effect - 3.51).abs() < 0.01, "the paper's mean effect of pressure: {paper_effect}");
    // The SPEC's offsets, press +1.7 and std +1.1, put a faithful effect 0.6 above the paper's.
    let (expected, se) = (paper_effect + 1.7 - 1.1, variance.sqrt());
    let tolerance = 4.0 * se * spec_share + 0.1;
    let line = format!(
        "pressure: ours {ours_effect:+.3} ± {se:.3} points (SE, 30 pairs), the paper's {paper_effect:+.3}, expected {expected:+.3}, tolerance {tolerance:.3}"
    );
    eprintln!("{line}");
    if (ours_effect - expected).abs() > tolerance {
        failures.push(line);
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
