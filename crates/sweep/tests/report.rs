//! `sweep report` on the smoke sweep's results, with the real binary: the report and its
//! figures are written, the figures are real PNGs, and every number of ours in report.md's
//! tables is the number of the summary it came from (`summary.csv` for Tables 3 and 4,
//! `orientation_summary.csv` for Table 5), at the printed precision.

mod common;

use common::{sweep, sweeps_dir};
use std::collections::BTreeMap;
use std::path::Path;

type Row = BTreeMap<String, String>;

/// Runs the sweep file `text` of sweep `name` (written as `name.toml` in `dir`) into
/// `dir/results`: its results folder.
fn run_tiny(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let file = common::write_sweep(dir, &format!("{name}.toml"), text);
    let results = dir.join("results");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    results.join(name)
}

fn csv_rows(path: &Path) -> Vec<Row> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records().map(|rec| header.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect()).collect()
}

/// The body rows of the Markdown table under the heading that starts with `heading`.
fn md_table(md: &str, heading: &str) -> Vec<Vec<String>> {
    let start = md.find(heading).unwrap_or_else(|| panic!("no section {heading}"));
    let lines: Vec<&str> =
        md[start..].lines().skip(1).skip_while(|l| !l.starts_with('|')).take_while(|l| l.starts_with('|')).collect();
    assert!(lines.len() >= 2, "{heading}: no table");
    lines[2..].iter().map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect()).collect()
}

/// `"12.34 ± 0.56"` → (12.34, Some(0.56)); `"12.34"` → (12.34, None).
fn pm(cell: &str) -> (f64, Option<f64>) {
    let mut it = cell.split('±').map(|s| s.trim().parse::<f64>().unwrap_or_else(|_| panic!("not a number: {cell}")));
    (it.next().unwrap(), it.next())
}

fn num(row: &Row, key: &str) -> f64 {
    row.get(key).unwrap_or_else(|| panic!("no column {key}")).parse().unwrap_or_else(|_| panic!("{key}: not a number"))
}

/// `printed` is `value` rounded to `digits` decimals.
fn same(printed: f64, value: f64, digits: i32, what: &str) {
    let tol = 0.5 * 10f64.powi(-digits) + 1e-9 * value.abs().max(1.0);
    assert!((printed - value).abs() <= tol, "{what}: report has {printed}, summary has {value}");
}

fn check_pm(cell: &str, row: &Row, col: &str, scale: f64, digits: i32, what: &str) {
    let (m, e) = pm(cell);
    same(m, scale * num(row, &format!("{col}_mean")), digits, what);
    let sem = row[&format!("{col}_sem")].parse::<f64>().ok();
    match (e, sem) {
        (Some(e), Some(s)) => same(e, scale * s, digits, what),
        (None, None) => {}
        other => panic!("{what}: sem printed/present mismatch {other:?}"),
    }
}

fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.len() > 20_000, "{}: only {} bytes", path.display(), bytes.len());
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}: not a PNG", path.display());
    assert_eq!(&bytes[12..16], b"IHDR", "{}: no IHDR", path.display());
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn report_of_the_smoke_sweep_holds_the_summaries_numbers() {
    let tmp = tempfile::tempdir().unwrap();
    sweep().arg("run").arg(sweeps_dir().join("smoke.toml")).arg("--results").arg(tmp.path()).assert().code(0);
    let dir = tmp.path().join("smoke");
    sweep().arg("report").arg(&dir).assert().code(0);

    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md written");
    // Every figure the report links exists and is a real, non-trivial PNG.
    let linked: Vec<&str> = md.match_indices("](").map(|(i, _)| &md[i + 2..i + 2 + md[i + 2..].find(')').unwrap()]).collect();
    for f in [
        "fig4_slices.png",
        "fig5_3d.png",
        "fig6_phi_vs_volume_ratio.png",
        "fig7_kinetics.png",
        "fig8_rdf_bimodal1.png",
        "fig8_rdf_fine.png",
        "fig9_correlation_bimodal1.png",
        "fig9_correlation_fine.png",
    ] {
        assert!(linked.contains(&f), "report.md does not show {f}");
    }
    for f in &linked {
        let (w, h) = png_size(&dir.join(f));
        assert!(w >= 600 && h >= 400, "{f}: {w}x{h}");
    }
    // The captions name what is drawn: Fig. 6 the powders with a volume ratio (bimodal1 alone;
    // fine has none), Fig. 4 the rotated cases among those shown (II; I is aligned).
    assert!(md.contains("(bimodal1 33.3; log scale)") && !md.contains("bimodal2 8"), "{md}");
    assert!(md.contains("Rotated blocks (case II) show") && !md.contains("cases II, VI"), "{md}");
    // No spheres, but the paper's powders: the paper's Table 6 for reference, ten rows.
    assert_eq!(md_table(&md, "## Table 6").iter().filter(|r| r[0].ends_with("(paper only)")).count(), 10, "{md}");

    let summary = csv_rows(&dir.join("summary.csv"));
    let by_group = |g: &str| summary.iter().find(|r| r["group"] == g).unwrap_or_else(|| panic!("no summary row {g}")).clone();
    let paper3 = csv_rows(&common::sweeps_dir().join("../../shared/reference/paper_table3_packing_fraction.csv"));

    // Table 3: one row per finished group, φ (%) = 100 × phi_touched, the paper's value, and
    // the difference of the two.
    let t3 = md_table(&md, "## Table 3");
    assert_eq!(t3.len(), summary.len(), "one Table 3 row per group");
    for row in &t3 {
        let s = by_group(&row[0]);
        assert_eq!(row[1], s["n"]);
        check_pm(&row[2], &s, "phi_touched", 100.0, 2, &format!("Table 3 {}", row[0]));
        let p = paper3
            .iter()
            .find(|p| p["powder"] == s["powder"] && p["case"] == s["case"] && p["pressure"] == s["pressure"])
            .expect("the smoke groups are in the paper");
        same(row[3].parse().unwrap(), num(p, "phi_percent"), 1, "Table 3 paper");
        same(row[4].parse().unwrap(), pm(&row[2]).0 - num(p, "phi_percent"), 2, "Table 3 difference");
    }

    // Table 4: counts and densities per type from the class columns (monomodal: totals).
    let t4 = md_table(&md, "## Table 4");
    assert_eq!(t4.len(), 2 * 4 + 4, "bimodal1: large and small; fine: one type");
    for row in &t4 {
        let s = by_group(&row[0]);
        let what = format!("Table 4 {} {}", row[0], row[1]);
        let (count, density) = match (s["powder"].as_str(), row[1].as_str()) {
            ("fine", "small") => ("count_total", "phi_touched"),
            ("bimodal1", "large") => ("count_0", "density_touched_0"),
            ("bimodal1", "small") => ("count_1", "density_touched_1"),
            other => panic!("unexpected type {other:?}"),
        };
        check_pm(&row[3], &s, count, 1.0, 1, &what);
        check_pm(&row[6], &s, density, 100.0, 2, &what);
    }

    // Table 5: the non-trivial angles (θz of case II) from orientation_summary.csv.
    let orientation = csv_rows(&dir.join("orientation_summary.csv"));
    let t5 = md_table(&md, "## Table 5");
    assert_eq!(t5.len(), 4, "θz of the four case-II groups");
    for row in &t5 {
        let angle = row[1].trim_start_matches('θ');
        let s = orientation.iter().find(|r| r["group"] == row[0] && r["angle"] == angle).expect("orientation row");
        check_pm(&row[3], s, "mean_abs_delta", 1.0, 4, "Table 5 <Δθ>");
        check_pm(&row[6], s, "variance", 1.0, 5, "Table 5 variance");
        // Ours with one decimal more than the paper's four; the differences with four.
        for (cell, decimals) in [(&row[5], 4), (&row[8], 4), (&row[7], 4)] {
            assert_eq!(cell.split_once('.').map(|(_, d)| d.len()), Some(decimals), "Table 5 {}: {cell}", row[0]);
        }
        // Angles drawn uniformly on [-π/4, π/4] (w = π/2) give <Δθ> = w/3 = π/6 (R14), with the
        // standard error of the U-statistic over the pairs of B blocks, averaged over R
        // replicas: Var = (4 (B − 2) ζ1 + 2 ζ2) / (B (B − 1)) / R, ζ1 = w²/180 (the variance
        // of E[|θ − θ'| | θ]) and ζ2 = w²/18 (that of |θ − θ'|). The placed blocks are a
        // selection of the drawn ones, a little less spread, as the paper's Table 5 is too
        // (0.516 std and 0.514 press for bimodal1). The allowance for it is measured apart from
        // this run: π/6 − <Δθz> over paper-table3 as shipped (5 seeds, full size, seed 2023),
        // per group, with its sem: SELECTION below. Allowed: 4 standard errors above π/6, and
        // below the group's selection and 4 standard errors of the two combined. The smoke's F
        // (2,000) is not the full size's; its deficits (0.004 to 0.008) agree with those within
        // their errors.
        const SELECTION: [(&str, f64, f64); 4] = [
            ("bimodal1-II-std", 0.0046, 0.0049),
            ("bimodal1-II-press", 0.0134, 0.0030),
            ("fine-II-std", 0.0049, 0.0006),
            ("fine-II-press", 0.0044, 0.0024),
        ];
        let (_, selection, selection_sem) =
            *SELECTION.iter().find(|s| s.0 == row[0]).unwrap_or_else(|| panic!("no selection measured for {}", row[0]));
        let (m, _) = pm(&row[3]);
        let g = by_group(&row[0]);
        let (b, r) = (num(&g, "count_total_mean"), num(&g, "n"));
        let w = std::f64::consts::FRAC_PI_2;
        let se = ((4.0 * (b - 2.0) * w * w / 180.0 + 2.0 * w * w / 18.0) / (b * (b - 1.0)) / r).sqrt();
        let (low, high) = (w / 3.0 - selection - 4.0 * (se * se + selection_sem * selection_sem).sqrt(), w / 3.0 + 4.0 * se);
        eprintln!(
            "{}: <Δθz> = {m} ({:+.1} SE from w/3; SE {se:.4}; selection {selection} ± {selection_sem}), allowed ({low:.4}, {high:.4})",
            row[0],
            (m - w / 3.0) / se
        );
        assert!(low < m && m < high, "{}: <Δθz> = {m}, not in ({low:.4}, {high:.4}) ({b} blocks, {r} replicas)", row[0]);
    }

    // The analysis summaries: present, every group, fixed order, the same bytes on a re-run.
    let files = ["rdf_summary.csv", "correlation_summary.csv", "orientation_summary.csv", "kinetics_summary.csv"];
    // All four hold data for blocks, so the Files section notes no summary of headers alone.
    assert!(!md.contains("header line"), "{md}");
    let before: Vec<Vec<u8>> = files.iter().map(|f| std::fs::read(dir.join(f)).unwrap()).collect();
    let rdf = csv_rows(&dir.join("rdf_summary.csv"));
    for g in summary.iter().map(|r| &r["group"]) {
        assert!(rdf.iter().any(|r| &r["group"] == g && r["function"] == "g"), "rdf_summary.csv lacks {g}");
    }
    assert!(rdf.iter().filter(|r| r["group"] == "bimodal1-I-std").any(|r| r["function"] == "g_ls"));
    let kinetics = csv_rows(&dir.join("kinetics_summary.csv"));
    assert_eq!(kinetics.len(), 2 * summary.len(), "trials and time fits per group");
    for k in &kinetics {
        let gamma = num(k, "gamma_mean");
        // Against trials γ is a property of the packing; against wall time it moves with the
        // machine's load (a busy core stretches the clock), so only its sign is checked.
        let top = if k["axis"] == "trials" { 3.0 } else { f64::INFINITY };
        assert!(gamma > 0.0 && gamma < top, "{} ({}): γ = {gamma}", k["group"], k["axis"]);
    }
    // The kinetics table: γ (mean ± sem) and R² (mean) of both axes, from kinetics_summary.csv.
    let tk = md_table(&md, "## Kinetics exponent γ");
    assert_eq!(tk.len(), summary.len(), "one kinetics row per group");
    for row in &tk {
        // Each replica's samples fitted, from its kinetics.csv: from the first with φ > 0 to
        // the end of its first class (result.json's trials_per_class[0]).
        let replicas = num(&by_group(&row[0]), "n") as usize;
        let fitted: Vec<Vec<Row>> = (1..=replicas)
            .map(|r| {
                let real = dir.join(format!("realizations/{}-r{r:02}", row[0]));
                let v: serde_json::Value = serde_json::from_slice(&std::fs::read(real.join("result.json")).unwrap()).unwrap();
                let end = v["trials_per_class"][0].as_f64().unwrap();
                let samples = csv_rows(&real.join("kinetics.csv"));
                samples.into_iter().skip_while(|p| num(p, "phi_nominal") <= 0.0).take_while(|p| num(p, "trials") <= end).collect()
            })
            .collect();
        let points = fitted.iter().map(Vec::len).sum::<usize>() as f64 / replicas as f64;
        for (axis, at, column) in [("trials", 2, "trials"), ("time", 5, "time_s")] {
            let k = kinetics.iter().find(|k| k["group"] == row[0] && k["axis"] == axis).expect("a kinetics row");
            let what = format!("kinetics {} {axis}", row[0]);
            assert_eq!(num(k, "n") as usize, replicas, "{what}: every replica fits");
            check_pm(&row[at], k, "gamma", 1.0, 3, &what);
            same(pm(&row[at + 1]).0, num(k, "r_squared_mean"), 3, &what);
            // The range fitted: the smallest first and the largest last sample over replicas.
            let lo = fitted.iter().map(|f| num(&f[0], column)).fold(f64::INFINITY, f64::min);
            let hi = fitted.iter().map(|f| num(f.last().unwrap(), column)).fold(0.0, f64::max);
            assert_eq!((num(k, "fit_t_min"), num(k, "fit_t_max")), (lo, hi), "{what}");
            assert_eq!(num(k, "fit_points_mean"), points, "{what}");
        }
        let trials = kinetics.iter().find(|k| k["group"] == row[0] && k["axis"] == "trials").unwrap();
        assert_eq!(row[1], trials["n"]);
        assert_eq!(row[4], format!("{} to {}", trials["fit_t_min"], trials["fit_t_max"]), "the trials fitted");
    }
    sweep().arg("report").arg(&dir).assert().code(0);
    for (f, b) in files.iter().zip(&before) {
        assert_eq!(&std::fs::read(dir.join(f)).unwrap(), b, "{f} changed on a re-run");
    }
    // The replicas are analysed on all cores: one thread and four give the same bytes, the
    // report and its figures included.
    let mut outputs: Vec<String> = files.iter().map(|f| f.to_string()).collect();
    outputs.push("report.md".into());
    outputs.extend(
        std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|f| f.ends_with(".png")),
    );
    let with = |threads: &str| -> Vec<Vec<u8>> {
        sweep().env("RAYON_NUM_THREADS", threads).arg("report").arg(&dir).assert().code(0);
        outputs.iter().map(|f| std::fs::read(dir.join(f)).unwrap()).collect()
    };
    let (one, four) = (with("1"), with("4"));
    assert!(outputs.len() > files.len() + 5, "{outputs:?}");
    for ((f, a), b) in outputs.iter().zip(&one).zip(&four) {
        assert!(a == b, "{f} differs between one thread and four");
    }
    for (f, b) in files.iter().zip(&before) {
        assert_eq!(&std::fs::read(dir.join(f)).unwrap(), b, "{f} changed with the thread count");
    }
}

#[test]
fn report_of_a_folder_that_is_no_sweep_is_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let out = sweep().arg("report").arg(tmp.path()).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("not a sweep's results folder"), "{err}");
    // A folder that does not exist, and the sweep file given by mistake, say so.
    let missing = tmp.path().join("results/nope");
    let out = sweep().arg("report").arg(&missing).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains(&format!("invalid RESULTS_DIR = {}: no such folder", missing.display())), "{err}");
    let file = common::write_sweep(tmp.path(), "t.toml", &common::tiny("t", "\"fine\"", 1, 300));
    let out = sweep().arg("report").arg(&file).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("a file, not a folder") && err.contains("not the sweep file") && err.lines().count() == 1, "{err}");
}

/// A results folder with no finished realization (all interrupted, say) is bad input too:
/// exit 2 (a user saw 1, the code of failed realizations), one line, no report.md.
#[test]
fn report_of_a_folder_with_nothing_finished_is_bad_input() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = run_tiny(tmp.path(), "none", &common::tiny("none", "\"fine\"", 1, 300));
    for entry in std::fs::read_dir(dir.join("realizations")).unwrap() {
        std::fs::remove_file(entry.unwrap().path().join("done.json")).unwrap();
    }
    let out = sweep().arg("report").arg(&dir).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("no finished realization to report on (4 pending") && err.lines().count() == 1, "{err}");
    assert!(!dir.join("report.md").exists());
    // A failed realization among them keeps the exit code of failures, 1.
    std::fs::write(dir.join("realizations/fine-I-std-r01/error.json"), b"{}").unwrap();
    let out = sweep().arg("report").arg(&dir).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("(3 pending, 0 stale, 1 failed;"), "{err}");
    assert!(!dir.join("report.md").exists());
}

/// The figures are replaced by a rename, as every file of a results folder is (a review
/// found each PNG written in place by plotters, so a report stopped while drawing left a
/// truncated figure): a hard link to an earlier figure keeps that figure's bytes, and no
/// temporary file is left behind.
#[test]
fn figures_are_replaced_not_rewritten_in_place() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = run_tiny(tmp.path(), "fig", &common::tiny("fig", "\"fine\"", 1, 300));
    sweep().arg("report").arg(&dir).assert().code(0);
    let names = |dir: &Path| -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    };
    let figures: Vec<String> = names(&dir).into_iter().filter(|n| n.ends_with(".png")).collect();
    assert!(figures.len() >= 5, "{figures:?}");
    let earlier = b"an earlier figure";
    for f in &figures {
        let kept = tmp.path().join(format!("kept-{f}"));
        std::fs::hard_link(dir.join(f), &kept).unwrap();
        std::fs::write(&kept, earlier).unwrap();
    }
    sweep().arg("report").arg(&dir).assert().code(0);
    for f in &figures {
        assert_eq!(std::fs::read(tmp.path().join(format!("kept-{f}"))).unwrap(), earlier, "{f} was rewritten in place");
        assert_eq!(&std::fs::read(dir.join(f)).unwrap()[..8], b"\x89PNG\r\n\x1a\n", "{f}: not a PNG");
    }
    let left = common::temporary_files(&dir);
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

/// Ctrl-C or SIGTERM while the report draws its figures stops it after that step: exit 130,
/// one line saying `report.md` was not written, no temporary file left (a walkthrough
/// found the `.tmp-….png` of the figure it was drawing when killed at once), and no earlier
/// `report.md` beside the figures that replace its own.
#[cfg(unix)]
#[test]
fn ctrl_c_stops_the_report_without_leaving_a_temporary_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = run_tiny(tmp.path(), "stop", &common::tiny("stop", "\"bimodal1\", \"fine\"", 2, 300));
    // The last of the summaries, written before the figures.
    let last_summary = dir.join("kinetics_summary.csv");
    for signal in ["-INT", "-TERM"] {
        sweep().arg("report").arg(&dir).assert().code(0);
        assert!(dir.join("report.md").is_file());
        let _ = std::fs::remove_file(&last_summary);
        let child = std::process::Command::new(assert_cmd::cargo::cargo_bin("sweep"))
            .arg("report")
            .arg(&dir)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        while !last_summary.is_file() {
            assert!(t0.elapsed().as_secs() < 120, "gave up waiting for the report's summaries");
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
        let ok = std::process::Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
        assert!(ok.success());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(out.status.code(), Some(130), "{signal}: {err}");
        assert!(err.lines().last().unwrap_or_default().starts_with("error: interrupted: "), "{err}");
        assert!(!dir.join("report.md").exists(), "{signal}: the earlier report.md is left: {err}");
        assert!(err.contains("the earlier report.md is removed"), "{err}");
        let left = common::temporary_files(&dir);
        assert!(left.is_empty(), "{signal}: temporary files left: {left:?}");
    }
}

/// With `[analysis] r_max` the report works in the sweep's shells: `rdf_summary.csv` ends at
/// `r_max`, and each of its means is the mean over replicas of the realizations' own
/// `rdf.csv` (the same pass, the same shells).
#[test]
fn report_follows_the_sweeps_cutoff() {
    let tmp = tempfile::tempdir().unwrap();
    let text = format!("{}\n[analysis]\nr_max = 0.15\n", common::tiny("cut", "\"fine\"", 2, 1500));
    let dir = run_tiny(tmp.path(), "cut", &text);
    sweep().arg("report").arg(&dir).assert().code(0);
    let summary = csv_rows(&dir.join("rdf_summary.csv"));
    let g: Vec<&Row> = summary.iter().filter(|r| r["group"] == "fine-I-std" && r["function"] == "g").collect();
    // 0.15 = 7.68 shells of 5/256: seven full ones and a cut one.
    assert_eq!(g.len(), 8);
    let own: Vec<Vec<Row>> = (1..=2).map(|k| csv_rows(&dir.join(format!("realizations/fine-I-std-r{k:02}/rdf.csv")))).collect();
    for (k, row) in g.iter().enumerate() {
        let mean = (num(&own[0][k], "g") + num(&own[1][k], "g")) / 2.0;
        same(num(row, "mean"), mean, 12, &format!("shell {k}"));
        assert_eq!(num(&own[0][k], "r_hi"), if k == 7 { 0.15 } else { (k + 1) as f64 * 5.0 / 256.0 });
    }
}

/// Table 4 lists every class of a custom powder of three classes (a review found classes
/// 2 and up left out), each row holding `summary.csv`'s numbers, and their densities add
/// up to the group's φ.
#[test]
fn table4_lists_every_class_of_a_custom_powder() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"tri\"\nseed = 5\nreplicas = 2\ncases = [\"I\"]\n\
                powders = [{ name = \"tri\", classes = [[0.2, 0.2, 0.12], [0.1, 0.1, 0.06], [0.06, 0.06, 0.04]] }]\n\
                [defaults]\nfail_limit = 1000\n";
    let file = common::write_sweep(tmp.path(), "tri.toml", text);
    let results = tmp.path().join("results");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let dir = results.join("tri");
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let summary = csv_rows(&dir.join("summary.csv"));
    let s = &summary[0];
    let t4 = md_table(&md, "## Table 4");
    let types: Vec<&str> = t4.iter().map(|r| r[1].as_str()).collect();
    assert_eq!(types, ["class 0", "class 1", "class 2"]);
    // Every pair of classes has its RDF (a user found class 2, most blocks, in none): in each
    // realization's rdf.csv, in rdf_summary.csv, and as a row of Fig. 8.
    let header = std::fs::read_to_string(dir.join("realizations/tri-I-std-r01/rdf.csv")).unwrap();
    assert!(header.starts_with("shell,r_lo,r_hi,r_mid,pairs,g,g_ll,g_ls,g_ss,g_0_2,g_1_2,g_2_2\n"), "{header}");
    let mut functions: Vec<String> = csv_rows(&dir.join("rdf_summary.csv")).into_iter().map(|r| r["function"].clone()).collect();
    functions.dedup();
    assert_eq!(functions, ["g", "g_ll", "g_ls", "g_ss", "g_0_2", "g_1_2", "g_2_2"]);
    let (_, h) = png_size(&dir.join("fig8_rdf_tri.png"));
    assert!(h > 7 * 400, "seven rows of panels: {h} px");
    // No spheres and none of the paper's powders: no rows of the paper's Table 6 alone.
    assert!(!md.contains("(paper only)") && md.contains("no results with spherical fillers (`sweeps/paper-table6.toml`"), "{md}");
    let mut total = 0.0;
    for (k, row) in t4.iter().enumerate() {
        check_pm(&row[3], s, &format!("count_{k}"), 1.0, 1, "Table 4 blocks");
        check_pm(&row[6], s, &format!("density_touched_{k}"), 100.0, 2, "Table 4 density");
        total += num(s, &format!("density_touched_{k}_mean"));
    }
    same(total, num(s, "phi_touched_mean"), 12, "the classes' densities add up to φ");
    // A powder of the user's own is no reproduction test (a walkthrough saw the report say it was).
    assert!(md.contains("**Not the paper's settings**: ") && md.contains("powder tri (not one of the paper's)"), "{md}");
    assert!(!md.contains("reproduction test"));
}

/// Table 4 calls class 0 "large" and class 1 "small" only when class 0 is the larger: a custom
/// powder listing its small class first had its 0.06-wide blocks called large and its
/// 0.2-wide ones small (a walkthrough's find); such classes go by their index.
#[test]
fn table4_names_large_and_small_only_when_class_0_is_the_larger() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"two\"\nseed = 5\nreplicas = 1\ncases = [\"I\"]\n\
                powders = [{ name = \"inv\", classes = [[0.06, 0.06, 0.04], [0.2, 0.2, 0.12]] },\n\
                           { name = \"big_first\", classes = [[0.2, 0.2, 0.12], [0.1, 0.1, 0.06]] }]\n\
                [defaults]\nfail_limit = 1000\n";
    let dir = run_tiny(tmp.path(), "two", text);
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let t4 = md_table(&md, "## Table 4");
    let types: Vec<(&str, &str)> = t4.iter().map(|r| (r[0].as_str(), r[1].as_str())).collect();
    assert_eq!(
        types,
        [("inv-I-std", "class 0"), ("inv-I-std", "class 1"), ("big_first-I-std", "large"), ("big_first-I-std", "small")]
    );
}

/// A custom powder of one type (one class, or classes of one size) is one row of Table 4, its type "all": it was
/// called "large", the paper's type of granular, whatever its size (a 0.1 × 0.1 × 0.02 platelet here). The paper's
/// own monomodal powders keep their types: granular large, fine small.
#[test]
fn table4_calls_a_custom_powder_of_one_type_all() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"one\"\nseed = 5\nreplicas = 1\ncases = [\"I\"]\n\
                powders = [{ name = \"plate\", classes = [[0.1, 0.1, 0.02]] },\n\
                           { name = \"twins\", classes = [[0.1, 0.1, 0.06], [0.1, 0.1, 0.06]] }, \"granular\", \"fine\"]\n\
                [defaults]\nfail_limit = 300\n";
    let dir = run_tiny(tmp.path(), "one", text);
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let t4 = md_table(&md, "## Table 4");
    let types: Vec<(&str, &str)> = t4.iter().map(|r| (r[0].as_str(), r[1].as_str())).collect();
    assert_eq!(types, [("plate-I-std", "all"), ("twins-I-std", "all"), ("granular-I-std", "large"), ("fine-I-std", "small")]);
}

/// Without the paper's bimodal2 I press, Fig. 5 shows the case-I press packing of fewest blocks: of
/// fine and bimodal1 (as in `larger-domain`), bimodal1's, not the first powder's thousands of fine
/// blocks (a walkthrough found them unreadable).
#[test]
fn fig5_shows_the_packing_of_fewest_blocks_without_the_papers() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"view\"\nseed = 2\nreplicas = 1\npowders = [\"fine\", \"bimodal1\"]\ncases = [\"I\"]\n\
                pressures = [\"std\", \"press\"]\n[defaults]\nfail_limit = 300\n";
    let dir = run_tiny(tmp.path(), "view", text);
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let fig5 = caption(&md, "### Fig. 5");
    let blocks = |id: &str| {
        let json = std::fs::read_to_string(dir.join("realizations").join(id).join("result.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        v["counts"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap()).sum::<u64>()
    };
    let ids: Vec<String> = std::fs::read_dir(dir.join("realizations"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|id| id.contains("-I-press-"))
        .collect();
    assert_eq!(ids.len(), 2, "{ids:?}");
    let fewest = ids.iter().min_by_key(|id| blocks(id)).unwrap();
    assert!(fewest.starts_with("bimodal1"), "{ids:?}");
    assert!(fig5.contains(&format!("realization `{fewest}` ({} blocks", blocks(fewest))), "{fig5}");
}

/// A case or pressure of the user's own is listed under "Not the paper's settings" too (a review
/// found a custom pressure called a reproduction test).
#[test]
fn custom_cases_and_pressures_are_not_the_papers_settings() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"own\"\nseed = 5\nreplicas = 1\npowders = [\"fine\"]\n\
                cases = [\"I\", { name = \"tilt\", theta_z = 0.2 }]\n\
                pressures = [\"press\", { name = \"half\", p = [0.3, 0.3, 0.3] }]\n\
                [defaults]\nfail_limit = 300\n";
    let file = common::write_sweep(tmp.path(), "own.toml", text);
    let results = tmp.path().join("results");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let dir = results.join("own");
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let line = md.lines().find(|l| l.starts_with("**Not the paper's settings**: ")).unwrap_or_else(|| panic!("{md}"));
    assert!(line.contains("case tilt (not one of the paper's)"), "{line}");
    assert!(line.contains("pressure half = [0.3, 0.3, 0.3] (not one of the paper's)"), "{line}");
    assert!(!line.contains("case I ") && !line.contains("pressure press"), "{line}");
}

/// Settings that run as the paper's are not listed as differing: `d_min = 2 L / N` written out,
/// F scaled with the volume at `L = 1`, and the reference engine (the same model; a user's
/// explicit `d_min` was called "not the paper's settings" with the same `summary.csv`).
#[test]
fn settings_that_run_as_the_papers_are_the_papers() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"same\"\nseed = 5\nreplicas = 1\npowders = [\"bimodal1\"]\ncases = [\"I\"]\n\
                [defaults]\nfail_limit = 300\nd_min = 0.0078125\nfail_limit_scales_with_volume = true\n\
                engine = \"reference\"\n";
    let dir = run_tiny(tmp.path(), "same", text);
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let line = md.lines().find(|l| l.starts_with("**Not the paper's settings**: ")).unwrap_or_else(|| panic!("{md}"));
    assert!(line.starts_with("**Not the paper's settings**: fail_limit = 300. "), "{line}");
}

/// On another domain than the paper's `L = 1` the paper's block counts, which grow as `L³`,
/// are not compared (a user saw z = 492 for fine on `L = 2`): `paper_comparison.csv` has no
/// count rows for those groups and Table 4 no paper count, while the densities are compared
/// on both domains and the counts on `L = 1`.
#[test]
fn counts_are_compared_with_the_paper_only_on_its_domain() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"dom\"\nseed = 2\nreplicas = 1\npowders = [\"bimodal1\"]\ncases = [\"I\"]\n\
                [defaults]\nfail_limit = 300\n[sweep]\ndomain = [1.0, 1.25]\n";
    let file = common::write_sweep(tmp.path(), "dom.toml", text);
    let results = tmp.path().join("results");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let dir = results.join("dom");
    sweep().arg("report").arg(&dir).assert().code(0);
    let rows = csv_rows(&dir.join("paper_comparison.csv"));
    let quantities = |domain: f64| -> Vec<String> {
        let mut q: Vec<String> =
            rows.iter().filter(|r| r["domain"].parse::<f64>().unwrap() == domain).map(|r| r["quantity"].clone()).collect();
        q.sort();
        q.dedup();
        q
    };
    assert_eq!(quantities(1.0), ["count", "density_percent", "phi_percent"]);
    assert_eq!(quantities(1.25), ["density_percent", "phi_percent"]);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let t4 = md_table(&md, "## Table 4");
    let groups: Vec<&str> = t4.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(t4.len(), 4, "two types in each of two groups: {groups:?}");
    for row in &t4 {
        let larger = row[0] != t4[0][0];
        assert_eq!(row[4] == "—", larger, "paper count {row:?}");
        assert_ne!(row[7], "—", "paper density {row:?}");
    }
    assert!(md.contains("are compared by density only"), "{md}");
}

/// The text of report.md from the heading that starts with `heading` to the next `## `.
fn md_section<'a>(md: &'a str, heading: &str) -> &'a str {
    let start = md.find(heading).unwrap_or_else(|| panic!("no section {heading}"));
    let rest = &md[start + heading.len()..];
    &md[start..start + heading.len() + rest.find("\n## ").unwrap_or(rest.len())]
}

/// Without the paper's tables (`--reference` to an empty folder) and without spheres, Table 6
/// has neither our rows nor the paper's: no "for reference" followed by a table with no rows
/// (an audit found one), but a sentence saying so beside the notes on the missing files.
#[test]
fn table6_without_spheres_or_the_papers_values_has_no_empty_table() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = run_tiny(tmp.path(), "t", &common::tiny("t", "\"fine\"", 1, 300));
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    sweep().arg("report").arg(&dir).arg("--reference").arg(&empty).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("Note: the paper's paper_table6_spheres.csv is not available"), "{md}");
    let t6 = md_section(&md, "## Table 6");
    assert!(!t6.contains("for reference") && !t6.lines().any(|l| l.starts_with('|')), "{t6}");
    assert!(t6.contains("no results with spherical fillers") && t6.contains("Table 6 is not available"), "{t6}");
}

/// Fig. 6's caption names the powders it draws: with press groups the main panel shows press,
/// so a powder that has std results only (bimodal2 here, its press results removed) is
/// neither drawn nor named (a review found it named).
#[test]
fn fig6_names_only_the_powders_it_draws() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"six\"\nseed = 3\nreplicas = 1\npowders = [\"bimodal1\", \"bimodal2\"]\ncases = [\"I\"]\n\
                pressures = [\"std\", \"press\"]\n[defaults]\nfail_limit = 300\n";
    let file = common::write_sweep(tmp.path(), "six.toml", text);
    let results = tmp.path().join("results");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let dir = results.join("six");
    std::fs::remove_dir_all(dir.join("realizations/bimodal2-I-press-r01")).unwrap();
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("(bimodal1 33.3; log scale), with pressure"), "{md}");
}

/// The caption under the figure heading that starts with `heading` (the paragraph after its image).
fn caption<'a>(md: &'a str, heading: &str) -> &'a str {
    let start = md.find(heading).unwrap_or_else(|| panic!("no figure {heading}"));
    let rest = &md[start..];
    let image = rest.find("\n![").unwrap_or_else(|| panic!("{heading}: no image"));
    let after = &rest[image + 1..];
    let body = &after[after.find("\n\n").unwrap() + 2..];
    &body[..body.find('\n').unwrap_or(body.len())]
}

/// With a `[sweep]` key, Figs. 4, 6, 8 and 9 (one series per case or pressure) show the first combination and
/// say so: Fig. 4 drew each case twice, both panels named alike, Figs. 8 and 9 the first group of each case and
/// pressure without saying which, and Fig. 6 joined both combinations' points at each ratio, its inset taking
/// the first combination's std for every press (the pairing itself: `fraction`'s unit test).
#[test]
fn figures_of_one_series_per_case_name_the_sweep_combination_they_show() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"swept\"\nseed = 3\nreplicas = 1\npowders = [\"bimodal1\", \"bimodal2\"]\ncases = [\"I\", \"II\"]\n\
                pressures = [\"std\", \"press\"]\n[sweep]\nfail_limit = [300, 600]\n";
    let dir = run_tiny(tmp.path(), "swept", text);
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let shown = "Of the `[sweep]` combinations, fail_limit = 300 only";
    let fig4 = caption(&md, "### Fig. 4");
    let rows = "one row per powder (bimodal1, press; bimodal2, press), cases I (aligned), II (misaligned); first replica";
    assert!(fig4.contains(rows), "{fig4}");
    for heading in ["### Fig. 4", "### Fig. 6", "### Fig. 8: radial distribution functions, bimodal1", "### Fig. 9"] {
        let c = caption(&md, heading);
        assert!(c.contains(shown), "{heading}: {c}");
    }
    // Fig. 7 draws every combination, each named in its legend, and says nothing of the kind.
    assert!(!caption(&md, "### Fig. 7").contains(shown));
}

/// report.md names the values of each `[sweep]` combination after the hash its groups' names end in: its tables name
/// a group by its id alone (`bimodal1-I-std-c68d8a`), and only `summary.csv` said which values that was.
#[test]
fn report_names_the_values_behind_each_sweep_hash() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"hashes\"\nseed = 3\nreplicas = 1\npowders = [\"bimodal1\"]\ncases = [\"I\"]\n\
                [sweep]\nfail_limit = [300, 600]\nsigma2 = [0.3]\n";
    let dir = run_tiny(tmp.path(), "hashes", text);
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let rows = csv_rows(&dir.join("summary.csv"));
    assert_eq!(rows.len(), 2);
    for r in &rows {
        let hash = r["group"].rsplit('-').next().unwrap();
        let named = format!("`{hash}` fail_limit = {}, sigma2 = {}", r["fail_limit"], r["sigma2"]);
        assert!(md.contains(&named), "no {named} in\n{md}");
    }
}

/// A folder of custom pressures alone (no press, no std) is reported, Fig. 6 at the first of
/// them, its caption naming the other: the report hung there, drawing an empty "std" panel
/// whose axis range was infinite.
#[test]
fn a_report_of_custom_pressures_alone_draws_fig6_at_the_first() {
    let tmp = tempfile::tempdir().unwrap();
    let text = common::tiny("custom", "\"bimodal1\", \"granular\"", 1, 300).replace(
        "pressures = [\"std\", \"press\"]",
        "pressures = [{ name = \"diffusion\", p = [0.5, 0.5, 0.5] }, { name = \"half\", p = [0.75, 0.75, 0.75] }]",
    );
    assert!(text.contains("diffusion"));
    let dir = run_tiny(tmp.path(), "custom", &text);
    sweep().arg("report").arg(&dir).timeout(std::time::Duration::from_secs(300)).assert().code(0);
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(dir.join("fig6_phi_vs_volume_ratio.png").is_file());
    assert!(report.contains("at pressure 'diffusion' (the folder has no press or std groups)"), "{report}");
    assert!(report.contains("Not drawn: pressure 'half'"), "{report}");
}

/// Fig. 4 draws at most six rows, the first six powders, and its caption names the others (a
/// sweep of many custom powders drew a row for each: 20 powders, 13,000 px high).
#[test]
fn fig4_draws_six_rows_and_names_the_powders_past_them() {
    let tmp = tempfile::tempdir().unwrap();
    let powders: Vec<String> = (1..=8).map(|k| format!("{{ name = \"p{k}\", classes = [[0.1, 0.1, 0.{k:02}]] }}")).collect();
    let text = format!(
        "name = \"rows\"\nseed = 3\nreplicas = 1\npowders = [{}]\ncases = [\"I\"]\npressures = [\"std\"]\n[defaults]\n\
         fail_limit = 100\nvoxels = 64\n",
        powders.join(", ")
    );
    let dir = run_tiny(tmp.path(), "rows", &text);
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let fig4 = caption(&md, "### Fig. 4");
    let rows =
        "one row per powder (p1, std; p2, std; p3, std; p4, std; p5, std; p6, std) (not shown, past the figure's 6 rows: p7, p8)";
    assert!(fig4.contains(rows), "{fig4}");
    // Six rows high: as high as the figure of the first six powders alone.
    let height = |dir: &Path| {
        let png = std::fs::read(dir.join("fig4_slices.png")).unwrap();
        u32::from_be_bytes(png[20..24].try_into().unwrap())
    };
    let six =
        text.replace(", { name = \"p7\", classes = [[0.1, 0.1, 0.07]] }, { name = \"p8\", classes = [[0.1, 0.1, 0.08]] }", "");
    assert!(!six.contains("p7"), "{six}");
    let other = tempfile::tempdir().unwrap();
    let six_dir = run_tiny(other.path(), "rows", &six);
    sweep().arg("report").arg(&six_dir).assert().code(0);
    assert_eq!(height(&dir), height(&six_dir));
}

/// Figs. 8 and 9 draw no empty panels: R13 and R15 need two blocks (R15 of those it takes), and aligned blocks of side
/// 0.6 fit once in the unit cell (rotated ones twice). A powder of no such group gets no figure, which report.md says;
/// one of some groups gets its figure, whose caption names those without a curve (Fig. 9's panels were drawn empty,
/// legend and all, without a word; Fig. 8 drew the library's g = 0 of a single block as if it were a result).
#[test]
fn figs8_and_9_leave_out_groups_without_two_blocks_and_say_so() {
    let tmp = tempfile::tempdir().unwrap();
    let text =
        "name = \"slab\"\nseed = 99\nreplicas = 2\npowders = [{ name = \"slab\", classes = [[0.6, 0.6, 0.6]] }, \"fine\"]\n\
                cases = [\"I\", \"II\"]\npressures = [\"std\", \"press\"]\n[defaults]\nfail_limit = 300\n";
    let dir = run_tiny(tmp.path(), "slab", text);
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let fig9 = caption(&md, "### Fig. 9: orientational correlation functions, slab");
    assert!(fig9.contains("No curve for case I std, case I press: no replica has two blocks of those R15 takes"), "{fig9}");
    assert!(!caption(&md, "### Fig. 9: orientational correlation functions, fine").contains("No curve"));
    let rows = csv_rows(&dir.join("correlation_summary.csv"));
    assert!(rows.iter().all(|r| r["group"] != "slab-I-std" && r["group"] != "slab-I-press"));
    assert!(rows.iter().any(|r| r["group"] == "slab-II-std"));
    let fig8 = caption(&md, "### Fig. 8: radial distribution functions, slab");
    assert!(fig8.contains("No curve for case I std, case I press: no replica has two blocks"), "{fig8}");
    assert!(!caption(&md, "### Fig. 8: radial distribution functions, fine").contains("No curve"));
    let rows = csv_rows(&dir.join("rdf_summary.csv"));
    assert!(rows.iter().all(|r| r["group"] != "slab-I-std" && r["group"] != "slab-I-press"));
    assert!(rows.iter().any(|r| r["group"] == "slab-II-std" && r["function"] == "g"));
    // Case I alone: no figure for slab, and report.md says why.
    let text = text.replace("cases = [\"I\", \"II\"]", "cases = [\"I\"]").replace("\"slab\"\nseed", "\"slab1\"\nseed");
    let dir = run_tiny(tmp.path(), "slab1", &text);
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(!dir.join("fig9_correlation_slab.png").exists());
    assert!(dir.join("fig9_correlation_fine.png").is_file());
    assert!(md.contains("No Fig. 9 for slab: no replica has two blocks of those R15 takes"), "{md}");
    assert!(!dir.join("fig8_rdf_slab.png").exists());
    assert!(dir.join("fig8_rdf_fine.png").is_file());
    assert!(md.contains("No Fig. 8 for slab: no replica has two fillers"), "{md}");
}

/// A partial RDF that no replica has gets no row in Fig. 8, and the caption names it: here the large class, second,
/// finds no room after the small one (its rows were drawn empty, on an axis of its own, without a word).
#[test]
fn fig8_leaves_out_the_partials_no_replica_has_and_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"inv\"\nseed = 4\nreplicas = 2\npowders = [{ name = \"inv\", classes = [[0.06, 0.06, 0.04], \
                [0.2, 0.2, 0.1]] }]\ncases = [\"I\"]\n[defaults]\nfail_limit = 300\ndomain = 0.5\nvoxels = 128\n";
    let dir = run_tiny(tmp.path(), "inv", text);
    let summary = csv_rows(&dir.join("summary.csv"));
    assert_eq!(summary[0]["count_1_max"], "0", "the large class placed no block");
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let fig8 = caption(&md, "### Fig. 8: radial distribution functions, inv");
    assert!(fig8.contains("for inv: g_ll, g per row"), "{fig8}");
    assert!(fig8.contains("No row for g_ls, g_ss: no replica has pairs of those classes"), "{fig8}");
    let functions: Vec<String> = csv_rows(&dir.join("rdf_summary.csv")).into_iter().map(|r| r["function"].clone()).collect();
    assert!(functions.iter().all(|f| f == "g_ll" || f == "g"), "{functions:?}");
}

/// Fig. 4 draws at most four cases, the paper's I, II, IV, VI first, and its caption names the
/// cases past them (III and V were left out without a word).
#[test]
fn fig4_names_the_cases_past_its_four_columns() {
    let tmp = tempfile::tempdir().unwrap();
    let text = "name = \"cols\"\nseed = 3\nreplicas = 1\npowders = [{ name = \"p\", classes = [[0.1, 0.1, 0.05]] }]\n\
                cases = [\"I\", \"II\", \"III\", \"IV\", \"V\", \"VI\"]\npressures = [\"std\"]\n[defaults]\nfail_limit = 100\n\
                voxels = 64\n";
    let dir = run_tiny(tmp.path(), "cols", text);
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let fig4 = caption(&md, "### Fig. 4");
    let columns = "cases I (aligned), II (misaligned), IV (tilted xy), VI (misaligned, tilted xy) (not shown, past the \
                   figure's 4 columns: III (tilted x), V (misaligned, tilted x))";
    assert!(fig4.contains(columns), "{fig4}");
}

/// Figs. 8 and 9 have their pressure columns in the plan's order, std then press, also when a
/// powder's first group (case I, std) has no results yet: the order followed the first finished
/// group, and the columns came out as press, then std. Their captions name that group, whose
/// curve they lack (it was missing without a word).
#[test]
fn figs8_and_9_keep_the_plans_pressure_order_when_the_first_group_is_unfinished() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = run_tiny(tmp.path(), "order", &common::tiny("order", "\"bimodal1\"", 1, 300));
    std::fs::remove_dir_all(dir.join("realizations/bimodal1-I-std-r01")).unwrap();
    sweep().arg("report").arg(&dir).assert().code(0);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let fig8 = caption(&md, "### Fig. 8");
    assert!(fig8.contains("std / press per column"), "{fig8}");
    let fig9 = caption(&md, "### Fig. 9");
    assert!(fig9.contains("one curve per pressure (std, press)"), "{fig9}");
    // Both name the group without a curve.
    let missing = "No curve for case I std: none of its replicas has finished (pending or failed).";
    assert!(fig8.contains(missing) && fig9.contains(missing), "{fig8}\n{fig9}");
    // The head names it too, since the tables leave it out.
    let head = "Not in the tables and figures yet, having no finished replica (pending, stale or failed; \
                `sweep plan` lists each realization's status): `bimodal1-I-std`.";
    assert!(md.contains(head), "{md}");
    let table3 = &md[md.find("## Table 3").unwrap()..md.find("## Table 4").unwrap()];
    assert!(table3.contains("| bimodal1-I-press |") && !table3.contains("bimodal1-I-std"), "{table3}");
}
