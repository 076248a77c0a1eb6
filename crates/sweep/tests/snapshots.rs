//! Snapshots of the smoke sweep's summary.csv and paper_comparison.csv. Neither holds a
//! wall-clock figure (those are in timing.csv), so nothing needs redacting; a change here is
//! a change of the model's output for these seeds (which should come with a MODEL_VERSION bump)
//! or of the aggregation. The rules of paper_comparison.csv are checked apart from its
//! snapshot, against summary.csv and the paper's tables.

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

/// The rules of `paper_comparison.csv` (sweep README), checked row by row against what they
/// are computed from, without the code that writes the file: the paper's values from the
/// reference tables, our means and sems from `summary.csv` (100 times, for the percentages)
/// or, for a monomodal powder's total density (no column of summary.csv), from the replicas'
/// `result.json`. `diff = mean − paper` and `z = diff / sem`, empty exactly when sem is 0 or
/// n < 2; numbers to 3 decimals, z to 2. The smoke sweep has fine (Table 4 lists its blocks
/// under `small`) with two replicas; a second sweep has granular (listed under `large`) with
/// one, so n < 2.
#[test]
fn paper_comparison_follows_its_rules() {
    let tmp = tempfile::tempdir().unwrap();
    sweep().arg("run").arg(sweeps_dir().join("smoke.toml")).arg("--results").arg(tmp.path()).assert().code(0);
    let granular = common::write_sweep(tmp.path(), "gran.toml", &common::tiny("gran", "\"granular\"", 1, 300));
    sweep().arg("run").arg(&granular).arg("--results").arg(tmp.path()).assert().code(0);
    let smoke = check_paper_comparison(&tmp.path().join("smoke"));
    assert_eq!(smoke, [("bimodal1", 20), ("fine", 20)].map(|(p, n)| (p.to_string(), n)).into());
    let gran = check_paper_comparison(&tmp.path().join("gran"));
    assert_eq!(gran, [("granular".to_string(), 20)].into());
}

type Record = std::collections::HashMap<String, String>;

/// The header and rows of a CSV file, each row by column name.
fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Record>) {
    let mut reader = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let rows = reader.records().map(|r| header.iter().cloned().zip(r.unwrap().iter().map(String::from)).collect()).collect();
    (header, rows)
}

/// Whether `text` is `x` written with `decimals` decimals, rounded to nearest (a tie within
/// 1e-9 of `x` either way: the file's value and ours may differ in their last bits).
fn written_as(text: &str, x: f64, decimals: usize) -> bool {
    let Ok(v) = text.parse::<f64>() else { return false };
    let places = text.split_once('.').map_or(0, |(_, f)| f.len());
    places == decimals && (v - x).abs() <= 0.5 * 10f64.powi(-(decimals as i32)) + 1e-9 * x.abs().max(1.0)
}

/// A number of summary.csv (empty: none, as the sem of one replica).
fn number(row: &Record, column: &str) -> Option<f64> {
    let text = row.get(column).unwrap_or_else(|| panic!("summary.csv has no column {column}"));
    (!text.is_empty()).then(|| text.parse().unwrap_or_else(|_| panic!("{column} = {text}")))
}

/// Mean and sem (`std / √n`, std over `n − 1`; none for one value) of a sample.
fn mean_sem(x: &[f64]) -> (f64, Option<f64>) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let sem = (x.len() > 1).then(|| (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt());
    (mean, sem)
}

/// Checks every row of `root`'s `paper_comparison.csv` and that it has exactly the rows the
/// README promises; returns the number of rows per powder.
fn check_paper_comparison(root: &std::path::Path) -> std::collections::BTreeMap<String, usize> {
    let reference = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/reference");
    let (_, table3) = read_csv(&reference.join("paper_table3_packing_fraction.csv"));
    let (_, table4) = read_csv(&reference.join("paper_table4_particles.csv"));
    let (_, summary) = read_csv(&root.join("summary.csv"));
    let (header, comparison) = read_csv(&root.join("paper_comparison.csv"));
    let columns = "group,shape,powder,case,pressure,paper_settings,table,quantity,type,paper,n,mean,sem,diff,z";
    assert_eq!(header.join(","), columns);
    // Each replica's densities, by group (a realization's folder is `<group>-r<replica>`).
    let mut densities: std::collections::HashMap<String, Vec<Vec<f64>>> = Default::default();
    for entry in std::fs::read_dir(root.join("realizations")).unwrap() {
        let dir = entry.unwrap().path();
        let name = dir.file_name().unwrap().to_string_lossy().into_owned();
        let (group, _) = name.rsplit_once("-r").unwrap();
        let result: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("result.json")).unwrap()).unwrap();
        let d = result["densities_touched"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        densities.entry(group.to_string()).or_default().push(d);
    }

    // The rows expected: (group, table, quantity, type) -> (paper, mean, sem), sem None for one replica.
    let mut expected = Vec::new();
    for s in &summary {
        let (group, powder, case, pressure) = (&s["group"], &s["powder"], &s["case"], &s["pressure"]);
        let n = number(s, "n").unwrap() as usize;
        assert_eq!(s["shape"], "blocks", "{group}: the smoke sweeps have no spheres");
        let same = |r: &&Record| r["powder"] == *powder && r["case"] == *case && r["pressure"] == *pressure;
        let Some(phi) = table3.iter().find(same) else { continue };
        let paper = |r: &Record, c: &str| r[c].parse::<f64>().unwrap();
        let percent =
            |column: &str| (100.0 * number(s, column).unwrap(), number(s, &column.replace("_mean", "_sem")).map(|e| 100.0 * e));
        let plain = |column: &str| (number(s, column).unwrap(), number(s, &column.replace("_mean", "_sem")));
        expected.push((group.clone(), "3", "phi_percent", "", paper(phi, "phi_percent"), n, percent("phi_touched_mean")));
        let types: Vec<&Record> = table4.iter().filter(|r| same(r)).collect();
        let monomodal = powder == "fine" || powder == "granular";
        for kind in ["large", "small"] {
            let Some(row) = types.iter().find(|r| r["type"] == kind) else { continue };
            // Which of our classes the paper's type counts: bimodal large 0 and small 1; a
            // monomodal powder's total under the type the paper lists it under (its non-zero
            // count: small for fine, large for granular), nothing under the other.
            let listed = paper(row, "count") != 0.0;
            if monomodal {
                assert_eq!(
                    listed,
                    (powder == "fine") == (kind == "small"),
                    "{group} {kind}: Table 4 lists fine as small, granular as large"
                );
            }
            let zero = (0.0, (n > 1).then_some(0.0));
            let (count, density) = match (monomodal, listed, kind) {
                (true, false, _) => (zero, zero),
                (true, true, _) => {
                    let totals: Vec<f64> = densities[group].iter().map(|d| 100.0 * d.iter().sum::<f64>()).collect();
                    assert_eq!(totals.len(), n, "{group}: replicas");
                    (plain("count_total_mean"), mean_sem(&totals))
                }
                (false, _, "large") => (plain("count_0_mean"), percent("density_touched_0_mean")),
                (false, _, _) => (plain("count_1_mean"), percent("density_touched_1_mean")),
            };
            expected.push((group.clone(), "4", "count", kind, paper(row, "count"), n, count));
            if !row["density_percent"].is_empty() {
                expected.push((group.clone(), "4", "density_percent", kind, paper(row, "density_percent"), n, density));
            }
        }
    }

    let key = |r: &Record| format!("{} {} {} {}", r["group"], r["table"], r["quantity"], r["type"]);
    let found: Vec<String> = comparison.iter().map(key).collect();
    let wanted: Vec<String> = expected.iter().map(|e| format!("{} {} {} {}", e.0, e.1, e.2, e.3)).collect();
    assert_eq!(found, wanted, "{}: the rows, in order", root.display());
    let mut per_powder = std::collections::BTreeMap::new();
    for (row, (group, _, _, _, paper, n, (mean, sem))) in comparison.iter().zip(&expected) {
        let line: Vec<&str> = header.iter().map(|c| row[c].as_str()).collect();
        let what = format!("{}: {}", root.display(), line.join(","));
        *per_powder.entry(row["powder"].clone()).or_insert(0) += 1;
        assert_eq!(row["group"], *group);
        assert_eq!(row["paper_settings"], "false", "{what}: a reduced F is not the paper's settings");
        assert!(written_as(&row["paper"], *paper, 3), "{what}: paper {paper}");
        assert_eq!(row["n"], n.to_string(), "{what}");
        assert!(written_as(&row["mean"], *mean, 3), "{what}: mean {mean}");
        match sem {
            Some(e) => assert!(written_as(&row["sem"], *e, 3), "{what}: sem {e}"),
            None => assert_eq!(row["sem"], "", "{what}: no sem of one replica"),
        }
        let diff = mean - paper;
        assert!(written_as(&row["diff"], diff, 3), "{what}: diff {diff}");
        match sem.filter(|&e| e != 0.0) {
            Some(e) => assert!(written_as(&row["z"], diff / e, 2), "{what}: z {}", diff / e),
            None => assert_eq!(row["z"], "", "{what}: no z without a positive sem"),
        }
    }
    per_powder
}
