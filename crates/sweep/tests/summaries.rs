//! The summaries over replicas against their definitions, from each replica's own files
//! (`result.json`, `rdf.csv`, `correlation.csv`, `orientation.csv`, `kinetics.csv`, written
//! by `sweep run`): `summary.csv` (aggregate) and the four analysis summaries of `sweep
//! report` hold, per group, the mean, the sample standard deviation (`n − 1`), the standard
//! error `std / √n`, the minimum and the maximum of each quantity, per shell for the
//! functions; and report.md's Tables 4 and 5 hold the paper's values of their rows.
//!
//! The report's analyses are computed afresh from each replica's `blocks.csv`, so the
//! per-replica files are an independent record of the same values. Case VI draws `θx` and
//! `θy` independently, so that a swapped angle or function shows (the smoke sweep has cases
//! I and II only, where both are 0).

mod common;

use common::{sweep, sweeps_dir, write_sweep};
use std::collections::BTreeMap;
use std::path::Path;

type Row = BTreeMap<String, String>;

const SWEEP: &str = "name = \"sums\"\nseed = 7\nreplicas = 3\npowders = [\"bimodal1\", \"fine\"]\ncases = [\"VI\"]\n\
                     pressures = [\"std\"]\n[defaults]\nfail_limit = 400\n";

fn csv_rows(path: &Path) -> Vec<Row> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records().map(|rec| header.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect()).collect()
}

fn num(row: &Row, key: &str) -> f64 {
    let s = row.get(key).unwrap_or_else(|| panic!("no column {key}"));
    s.parse().unwrap_or_else(|_| panic!("{key}: not a number: {s:?}"))
}

/// The statistics by their definitions: n, mean, std (n − 1), sem, min, max.
fn stats(xs: &[f64]) -> (usize, f64, f64, f64, f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let std = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let (min, max) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    (xs.len(), mean, std, std / n.sqrt(), min, max)
}

fn close(got: f64, want: f64, what: &str) {
    assert!((got - want).abs() <= 1e-9 * want.abs() + 1e-15, "{what}: {got}, by definition {want}");
}

/// The folder of the sweep, run and reported; its groups and each group's replica folders.
fn reported(tmp: &Path) -> (std::path::PathBuf, Vec<(String, Vec<std::path::PathBuf>)>) {
    let file = write_sweep(tmp, "sums.toml", SWEEP);
    sweep().arg("run").arg(&file).arg("--results").arg(tmp.join("results")).assert().code(0);
    let dir = tmp.join("results/sums");
    sweep().arg("report").arg(&dir).assert().code(0);
    let groups = ["bimodal1-VI-std", "fine-VI-std"]
        .map(|g| (g.to_string(), (1..=3).map(|r| dir.join(format!("realizations/{g}-r{r:02}"))).collect()));
    (dir, groups.to_vec())
}

fn result(replica: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(replica.join("result.json")).unwrap()).unwrap()
}

/// One test for the whole folder (a run and a report take a few seconds): each summary in
/// turn.
#[test]
fn summaries_are_the_statistics_of_the_replicas_files() {
    let tmp = tempfile::tempdir().unwrap();
    let (dir, groups) = reported(tmp.path());

    // summary.csv: each quantity of result.json.
    let summary = csv_rows(&dir.join("summary.csv"));
    assert_eq!(summary.len(), groups.len());
    for (group, replicas) in &groups {
        let row = summary.iter().find(|r| &r["group"] == group).unwrap();
        let results: Vec<serde_json::Value> = replicas.iter().map(|r| result(r)).collect();
        assert_eq!(row["n"], "3");
        type Pick = fn(&serde_json::Value) -> f64;
        let quantities: [(&str, Pick); 8] = [
            ("phi_touched", |v| v["phi_touched"].as_f64().unwrap()),
            ("phi_centre", |v| v["phi_centre"].as_f64().unwrap()),
            ("count_total", |v| v["counts"].as_array().unwrap().iter().map(|c| c.as_f64().unwrap()).sum()),
            ("count_0", |v| v["counts"][0].as_f64().unwrap()),
            ("count_1", |v| v["counts"][1].as_f64().unwrap()),
            ("density_touched_0", |v| v["densities_touched"][0].as_f64().unwrap()),
            ("density_touched_1", |v| v["densities_touched"][1].as_f64().unwrap()),
            ("trials", |v| v["trials"].as_f64().unwrap()),
        ];
        for (name, pick) in quantities {
            let xs: Vec<f64> = results.iter().map(pick).collect();
            let (_, mean, std, sem, min, max) = stats(&xs);
            assert!(std > 0.0 || !name.starts_with("phi"), "{group} {name}: the replicas differ");
            for (stat, want) in [("mean", mean), ("std", std), ("sem", sem), ("min", min), ("max", max)] {
                close(num(row, &format!("{name}_{stat}")), want, &format!("summary.csv {group} {name}_{stat}"));
            }
        }
        // Rotated blocks have no exact fraction (R11): its cells are empty.
        assert!(["mean", "std", "sem", "min", "max"].iter().all(|s| row[&format!("phi_exact_{s}")].is_empty()), "{row:?}");
    }

    // rdf_summary.csv and correlation_summary.csv: per function and shell, the statistics of
    // the replicas' rdf.csv and correlation.csv columns (R15 of bimodal1: class 0 only, as in
    // the replicas' files).
    for (file, each, functions, class) in [
        ("rdf_summary.csv", "rdf.csv", &["g", "g_ll", "g_ls", "g_ss"][..], None),
        ("correlation_summary.csv", "correlation.csv", &["g", "g_z", "g_x", "g_y", "g_u"][..], Some(())),
    ] {
        let table = csv_rows(&dir.join(file));
        for (group, replicas) in &groups {
            let files: Vec<Vec<Row>> = replicas.iter().map(|r| csv_rows(&r.join(each))).collect();
            for &function in functions {
                let rows: Vec<&Row> = table.iter().filter(|r| &r["group"] == group && r["function"] == function).collect();
                assert_eq!(rows.len(), files[0].len(), "{file} {group} {function}: one row per shell");
                for (k, row) in rows.iter().enumerate() {
                    let what = format!("{file} {group} {function} shell {k}");
                    assert_eq!(row["shell"], k.to_string(), "{what}");
                    close(num(row, "r_mid"), num(&files[0][k], "r_mid"), &what);
                    let xs: Vec<f64> = files.iter().map(|f| num(&f[k], function)).collect();
                    let (n, mean, _, sem, _, _) = stats(&xs);
                    assert_eq!(num(row, "n") as usize, n, "{what}");
                    close(num(row, "mean"), mean, &what);
                    close(num(row, "sem"), sem, &what);
                    if class.is_some() {
                        let want = if group.starts_with("bimodal1") { "0" } else { "" };
                        assert_eq!(row["class"], want, "{what}");
                    }
                }
            }
        }
    }

    // orientation_summary.csv: per angle, R14's <Δθ> and variance (z, x, y) and R15's mean
    // over the shells (z, x, y, u), from the replicas' orientation.csv.
    let orientation = csv_rows(&dir.join("orientation_summary.csv"));
    for (group, replicas) in &groups {
        let files: Vec<Vec<Row>> = replicas.iter().map(|r| csv_rows(&r.join("orientation.csv"))).collect();
        for angle in ["z", "x", "y", "u"] {
            let row = orientation.iter().find(|r| &r["group"] == group && r["angle"] == angle).unwrap();
            let of = |col: &str| -> Vec<f64> {
                files.iter().map(|f| num(f.iter().find(|r| r["angle"] == angle).unwrap(), col)).collect()
            };
            let mut columns = vec![("corr_mean", "corr_mean")];
            if angle != "u" {
                columns.extend([("mean_abs_delta", "mean_abs_delta"), ("variance", "variance")]);
            }
            for (summary_col, each_col) in columns {
                let (n, mean, _, sem, _, _) = stats(&of(each_col));
                let what = format!("orientation_summary.csv {group} {angle} {summary_col}");
                assert_eq!(num(row, "n") as usize, n, "{what}");
                close(num(row, &format!("{summary_col}_mean")), mean, &what);
                close(num(row, &format!("{summary_col}_sem")), sem, &what);
            }
        }
    }

    // kinetics_summary.csv: γ of each replica by least squares in log-log over its samples
    // from the first with φ > 0 to the end of its first class, against trials and time.
    let kinetics = csv_rows(&dir.join("kinetics_summary.csv"));
    for (group, replicas) in &groups {
        for (axis, column) in [("trials", "trials"), ("time", "time_s")] {
            let (mut gammas, mut r2s) = (Vec::new(), Vec::new());
            for r in replicas {
                let end = result(r)["trials_per_class"][0].as_f64().unwrap();
                let samples = csv_rows(&r.join("kinetics.csv"));
                let pts: Vec<(f64, f64)> = samples
                    .iter()
                    .filter(|p| num(p, "phi_nominal") > 0.0 && num(p, "trials") <= end && num(p, column) > 0.0)
                    .map(|p| (num(p, column).ln(), num(p, "phi_nominal").ln()))
                    .collect();
                let n = pts.len() as f64;
                let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
                let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
                let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
                let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
                gammas.push(sxy / sxx);
                r2s.push(sxy * sxy / (sxx * syy));
            }
            let row = kinetics.iter().find(|r| &r["group"] == group && r["axis"] == axis).unwrap();
            let (n, mean, _, sem, min, max) = stats(&gammas);
            let what = format!("kinetics_summary.csv {group} {axis}");
            assert_eq!(num(row, "n") as usize, n, "{what}");
            assert!(min < max, "{what}: the replicas' γ differ");
            for (col, want, tol) in
                [("gamma_mean", mean, 1e-9), ("gamma_sem", sem, 1e-6), ("gamma_min", min, 1e-9), ("gamma_max", max, 1e-9)]
            {
                let got = num(row, col);
                assert!((got - want).abs() <= tol * want.abs(), "{what} {col}: {got}, by definition {want}");
            }
            let r2 = r2s.iter().sum::<f64>() / r2s.len() as f64;
            assert!((num(row, "r_squared_mean") - r2).abs() <= 1e-9, "{what}: R² {} against {r2}", row["r_squared_mean"]);
        }
    }

    // report.md's Tables 4 and 5: the paper's value of each row and ours − paper.
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let paper = |file: &str| csv_rows(&sweeps_dir().join("../../shared/reference").join(file));
    let (paper4, paper5) = (paper("paper_table4_particles.csv"), paper("paper_table5_angles.csv"));
    let cells = |heading: &str| -> Vec<Vec<String>> {
        let start = md.find(heading).unwrap_or_else(|| panic!("no section {heading}"));
        let lines: Vec<&str> =
            md[start..].lines().skip(1).skip_while(|l| !l.starts_with('|')).take_while(|l| l.starts_with('|')).collect();
        lines[2..].iter().map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect()).collect()
    };
    let ours = |cell: &str| -> f64 { cell.split('±').next().unwrap().trim().parse().unwrap() };
    let t5 = cells("## Table 5");
    assert_eq!(t5.len(), 6, "θz, θx, θy of both groups: {t5:?}");
    for row in &t5 {
        let (powder, angle) = (row[0].split('-').next().unwrap(), row[1].trim_start_matches('θ'));
        let p = paper5
            .iter()
            .find(|p| p["powder"] == powder && p["case"] == "VI" && p["pressure"] == "std" && p["angle"] == angle)
            .unwrap();
        let s = orientation.iter().find(|r| r["group"] == row[0] && r["angle"] == angle).unwrap();
        let what = format!("Table 5 {} θ{angle}", row[0]);
        assert!((ours(&row[3]) - num(s, "mean_abs_delta_mean")).abs() <= 0.5e-4, "{what}");
        assert!((ours(&row[6]) - num(s, "variance_mean")).abs() <= 0.5e-5, "{what}");
        assert_eq!(row[4].parse::<f64>().unwrap(), num(p, "mean_abs_delta"), "{what}: the paper's <Δθ>");
        assert_eq!(row[7].parse::<f64>().unwrap(), num(p, "variance"), "{what}: the paper's variance");
        for (at, col, paper_col) in [(5, "mean_abs_delta_mean", "mean_abs_delta"), (8, "variance_mean", "variance")] {
            let d = num(s, col) - num(p, paper_col);
            assert!((row[at].parse::<f64>().unwrap() - d).abs() <= 0.51e-4, "{what}: ours − paper {} against {d}", row[at]);
        }
    }
    let t4 = cells("## Table 4");
    assert_eq!(t4.len(), 3, "bimodal1 large and small, fine (one type): {t4:?}");
    for row in &t4 {
        let powder = row[0].split('-').next().unwrap();
        let p = paper4
            .iter()
            .find(|p| p["powder"] == powder && p["case"] == "VI" && p["pressure"] == "std" && p["type"] == row[1])
            .unwrap_or_else(|| panic!("no paper row for {row:?}"));
        let what = format!("Table 4 {} {}", row[0], row[1]);
        assert_eq!(row[4].parse::<f64>().unwrap(), num(p, "count"), "{what}: the paper's count");
        assert_eq!(row[7].parse::<f64>().unwrap(), num(p, "density_percent"), "{what}: the paper's density");
        assert!((row[5].parse::<f64>().unwrap() - (ours(&row[3]) - num(p, "count"))).abs() <= 0.051, "{what}");
        assert!((row[8].parse::<f64>().unwrap() - (ours(&row[6]) - num(p, "density_percent"))).abs() <= 0.0051, "{what}");
    }
}

/// The report's R15 follows the sweep's `correlation_class`, as each replica's
/// `correlation.csv` does: with `"all"` for bimodal1, `correlation_summary.csv` summarises
/// every block (class column empty), the replicas' files, not the paper's class 0 alone.
#[test]
fn the_report_follows_the_sweeps_correlation_class() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"all\"\nseed = 8\nreplicas = 2\npowders = [\"bimodal1\"]\ncases = [\"VI\"]\npressures = [\"std\"]\n\
                [defaults]\nfail_limit = 400\n[analysis]\ncorrelation_class = \"all\"\n";
    let file = write_sweep(tmp.path(), "all.toml", text);
    sweep().arg("run").arg(&file).arg("--results").arg(tmp.path().join("results")).assert().code(0);
    let dir = tmp.path().join("results/all");
    sweep().arg("report").arg(&dir).assert().code(0);
    let files: Vec<Vec<Row>> =
        (1..=2).map(|r| csv_rows(&dir.join(format!("realizations/bimodal1-VI-std-r{r:02}/correlation.csv")))).collect();
    let table = csv_rows(&dir.join("correlation_summary.csv"));
    for function in ["g", "g_z", "g_u"] {
        let rows: Vec<&Row> = table.iter().filter(|r| r["function"] == function).collect();
        assert_eq!(rows.len(), files[0].len(), "{function}");
        for (k, row) in rows.iter().enumerate() {
            assert_eq!(row["class"], "", "{function} shell {k}: all blocks");
            let xs: Vec<f64> = files.iter().map(|f| num(&f[k], function)).collect();
            close(num(row, "mean"), stats(&xs).1, &format!("correlation_summary.csv {function} shell {k}"));
        }
    }
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let fig9 = md.lines().find(|l| l.contains("g_x, g_y, g_z, g_u (SPEC R15")).expect("Fig. 9's caption");
    assert!(fig9.contains("for bimodal1:") && !fig9.contains("blocks only"), "{fig9}");

    // The small blocks alone: named so in Fig. 9, not as the paper's large blocks.
    let text = text.replace("name = \"all\"", "name = \"small\"").replace("correlation_class = \"all\"", "correlation_class = 1");
    let file = write_sweep(tmp.path(), "small.toml", &text);
    sweep().arg("run").arg(&file).arg("--results").arg(tmp.path().join("results")).assert().code(0);
    let dir = tmp.path().join("results/small");
    sweep().arg("report").arg(&dir).assert().code(0);
    let table = csv_rows(&dir.join("correlation_summary.csv"));
    assert!(table.iter().all(|r| r["class"] == "1"), "class 1 throughout");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let fig9 = md.lines().find(|l| l.contains("g_x, g_y, g_z, g_u (SPEC R15")).expect("Fig. 9's caption");
    assert!(fig9.contains("bimodal1, small blocks only:") && !fig9.contains("as in the paper"), "{fig9}");
}

/// Table 5 lists a custom case's angles that vary, though the paper has no row for them (its
/// cell then "—"), and leaves out the angles whose range is zero.
#[test]
fn table5_lists_a_custom_case_without_a_paper_row() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"tilt\"\nseed = 9\nreplicas = 2\npowders = [\"bimodal2\"]\n\
                cases = [{ name = \"tilt\", theta_x = 0.3 }]\npressures = [\"std\"]\n[defaults]\nfail_limit = 400\n";
    let file = write_sweep(tmp.path(), "tilt.toml", text);
    sweep().arg("run").arg(&file).arg("--results").arg(tmp.path().join("results")).assert().code(0);
    let dir = tmp.path().join("results/tilt");
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| bimodal2-tilt-std | θ")).collect();
    assert_eq!(rows.len(), 1, "θx alone varies: {rows:?}");
    let cells: Vec<&str> = rows[0].split('|').map(str::trim).collect();
    assert_eq!(cells[2], "θx", "{rows:?}");
    assert_eq!(cells[5], "—", "no paper value: {rows:?}");
    // Ours: the mean of the replicas' orientation.csv, as in orientation_summary.csv.
    let table = csv_rows(&dir.join("orientation_summary.csv"));
    let x = table.iter().find(|r| r["group"] == "bimodal2-tilt-std" && r["angle"] == "x").expect("a θx row");
    let ours: f64 = cells[4].split('±').next().unwrap().trim().parse().unwrap();
    assert!((ours - num(x, "mean_abs_delta_mean")).abs() < 5e-5, "{} against {}", cells[4], x["mean_abs_delta_mean"]);
    // A third of the width 0.6 (R14), `<Δθx> = w/3 = 0.2`, within 4 standard errors of the
    // U-statistic over the pairs of B blocks averaged over R replicas (as report.rs's Table 5
    // check: Var = (4 (B − 2) ζ1 + 2 ζ2) / (B (B − 1)) / R, ζ1 = w²/180, ζ2 = w²/18), less the
    // selection of the insertion below: the placed blocks are a little less spread than the
    // drawn ones. The allowance for it is measured apart from this run, over paper-table3 as
    // shipped (5 seeds, full size): bimodal2's largest, θz of case II std, 0.0432 ± 0.0076
    // (sem) below π/6, 8.2 ± 1.5% of `w/3`, scaled to this w: 0.0165 ± 0.0029. A proxy: no
    // shipped sweep tilts by 0.3 (θx of cases III and V, w = π/18, comes out 0.4 to 3% low for
    // bimodal2). Allowed below: that selection and 4 standard errors of it and ours combined.
    let summary = csv_rows(&dir.join("summary.csv"));
    let g = summary.iter().find(|r| r["group"] == "bimodal2-tilt-std").expect("a summary row");
    let (b, r) = (num(g, "count_total_mean"), num(g, "n"));
    let w = 0.6;
    let se = ((4.0 * (b - 2.0) * w * w / 180.0 + 2.0 * w * w / 18.0) / (b * (b - 1.0)) / r).sqrt();
    let (selection, selection_sem) =
        (w / 3.0 * 0.0432 / (std::f64::consts::PI / 6.0), w / 3.0 * 0.0076 / (std::f64::consts::PI / 6.0));
    let (low, high) = (w / 3.0 - selection - 4.0 * (se * se + selection_sem * selection_sem).sqrt(), w / 3.0 + 4.0 * se);
    eprintln!(
        "<Δθx> = {ours} ({:+.1} SE from w/3; {b} blocks, {r} replicas, SE {se:.4}), allowed ({low:.4}, {high:.4})",
        (ours - w / 3.0) / se
    );
    assert!(low < ours && ours < high, "<Δθx> = {ours}, not in ({low:.4}, {high:.4}) ({b} blocks, {r} replicas)");
}
