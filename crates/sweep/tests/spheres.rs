//! Spherical fillers (SPEC R17) on the real binary: `sweep single --shape spheres`, and a
//! sweep of blocks and spheres through run → aggregate → report, whose Table 6 holds the
//! numbers of `summary.csv` and the paper's Table 6.

mod common;
use common::{sweep, write_sweep};
use std::collections::BTreeMap;
use std::path::Path;

type Row = BTreeMap<String, String>;

fn csv_rows(path: &Path) -> Vec<Row> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records().map(|rec| header.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect()).collect()
}

fn num(row: &Row, key: &str) -> f64 {
    row.get(key).unwrap_or_else(|| panic!("no column {key}")).parse().unwrap_or_else(|_| panic!("{key}: not a number"))
}

/// The body rows of the Markdown table under the heading that starts with `heading`.
fn md_table(md: &str, heading: &str) -> Vec<Vec<String>> {
    let start = md.find(heading).unwrap_or_else(|| panic!("no section {heading}"));
    let lines: Vec<&str> =
        md[start..].lines().skip(1).skip_while(|l| !l.starts_with('|')).take_while(|l| l.starts_with('|')).collect();
    lines[2..].iter().map(|l| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect()).collect()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[test]
fn single_writes_a_sphere_realization() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("s");
    // A block realization there first: the sphere run leaves none of its files behind.
    sweep().args(["single", "--powder", "fine", "--fail-limit", "300", "--out"]).arg(&out).assert().code(0);
    assert!(out.join("blocks.csv").is_file());
    sweep()
        .args([
            "single",
            "--shape",
            "spheres",
            "--powder",
            "bimodal1",
            "--pressure",
            "--fail-limit",
            "300",
            "--seed",
            "4",
            "--out",
        ])
        .arg(&out)
        .assert()
        .code(0);
    assert_eq!(names(&out), ["kinetics.csv", "rdf.csv", "result.json", "spheres.csv"]);
    assert!(std::fs::read_to_string(out.join("spheres.csv")).unwrap().starts_with("class,diameter,x,y,z\n"));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap();
    assert_eq!((r["shape"].as_str(), r["fail_limit"].as_u64(), r["seed"].as_u64()), (Some("spheres"), Some(300), Some(4)));
    assert!(r["pressure"].is_array());
    // Cases do not apply to spheres.
    sweep().args(["single", "--shape", "spheres", "--case", "II", "--out"]).arg(tmp.path().join("x")).assert().code(2);
}

/// `--diameter round`: recorded in result.json, each class's mean diameter about its longest
/// side (0.06 for the fine powder, against `l − r/2` = 0.05 under the default floor rule, which
/// is not recorded), and the drawn diameters follow it; refused without `--shape spheres`.
#[test]
fn the_round_diameter_rule_is_recorded_and_drawn() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |dir: &str, extra: &[&str]| {
        let out = tmp.path().join(dir);
        let mut args = vec!["single", "--shape", "spheres", "--powder", "fine", "--fail-limit", "2000", "--seed", "3"];
        args.extend_from_slice(extra);
        sweep().args(args).arg("--out").arg(&out).assert().code(0);
        let r: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap();
        let drawn: Vec<f64> = std::fs::read_to_string(out.join("spheres.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect();
        let n = drawn.len() as f64;
        let mean = drawn.iter().sum::<f64>() / n;
        let variance = drawn.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (r, mean, (variance / n).sqrt())
    };
    let (floor, floor_drawn, floor_sem) = run("floor", &[]);
    let (round, round_drawn, round_sem) = run("round", &["--diameter", "round"]);
    assert!(floor.get("diameter").is_none(), "the default is not recorded");
    assert_eq!(round["diameter"].as_str(), Some("round"));
    let mean = |r: &serde_json::Value| r["mean_diameters"][0].as_f64().unwrap();
    assert!((mean(&floor) - 0.05).abs() < 0.002, "{}", mean(&floor));
    assert!((mean(&round) - 0.06).abs() < 0.001, "{}", mean(&round));
    // The placed spheres (small ones are placed more easily, so below the draw's mean; the
    // rule's own means differ by 0.01): their mean diameters differ by more than 4 standard
    // errors. One seed each, but thousands of spheres: measured 0.04929 (3,054 spheres, sem
    // 0.00021) against 0.04379 (4,244, sem 0.00013), a gap of 0.0055, 22 combined sems. The
    // sems treat the spheres of one packing as independent, which they are not quite: over
    // seeds 3 to 8 the means scatter by 0.00029 (round) and 0.00019 (floor), about 1.5 times
    // the sems, so the standard error here is 1.5 times the combined sems (the gap some 15 of
    // them). A round rule recorded but not drawn gives a gap of 0.
    const DEPENDENCE: f64 = 1.5;
    let se = DEPENDENCE * (round_sem * round_sem + floor_sem * floor_sem).sqrt();
    eprintln!(
        "placed mean diameters: round {round_drawn:.5} ± {round_sem:.5}, floor {floor_drawn:.5} ± {floor_sem:.5}, SE {se:.5}"
    );
    assert!(
        round_drawn - floor_drawn > 4.0 * se,
        "placed mean diameters: round {round_drawn:.5} ± {round_sem:.5}, floor {floor_drawn:.5} ± {floor_sem:.5}: {:.1} standard errors ({se:.5}) apart",
        (round_drawn - floor_drawn) / se
    );
    let refused = sweep().args(["single", "--diameter", "round", "--out"]).arg(tmp.path().join("blocks")).output().unwrap();
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--diameter"));
    assert!(!tmp.path().join("blocks").exists(), "nothing written");
}

#[test]
fn blocks_and_spheres_run_aggregate_and_fill_table_6() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(
        tmp.path(),
        "sph.toml",
        "name = \"sph\"\nseed = 7\nreplicas = 2\nshape = [\"blocks\", \"spheres\"]\npowders = [\"bimodal1\", \"fine\"]\n\
         cases = [\"I\"]\npressures = [\"std\", \"press\"]\n[defaults]\nfail_limit = 300\n[spheres]\nfail_limit = 300\n",
    );
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let dir = results.join("sph");

    // A sphere realization: no case in its id, its own files, its own F.
    let r = dir.join("realizations/fine-sph-press-r02");
    assert_eq!(names(&r), ["done.json", "kinetics.csv", "rdf.csv", "result.json", "spheres.csv"]);
    let record: serde_json::Value = serde_json::from_slice(&std::fs::read(r.join("result.json")).unwrap()).unwrap();
    assert_eq!(record["fail_limit"].as_u64(), Some(300));

    // summary.csv: a shape column, "-" for the case of spheres; plan order.
    let summary = csv_rows(&dir.join("summary.csv"));
    let groups: Vec<(&str, &str, &str)> =
        summary.iter().map(|r| (r["group"].as_str(), r["shape"].as_str(), r["case"].as_str())).collect();
    assert_eq!(
        groups,
        [
            ("bimodal1-I-std", "blocks", "I"),
            ("bimodal1-I-press", "blocks", "I"),
            ("bimodal1-sph-std", "spheres", "-"),
            ("bimodal1-sph-press", "spheres", "-"),
            ("fine-I-std", "blocks", "I"),
            ("fine-I-press", "blocks", "I"),
            ("fine-sph-std", "spheres", "-"),
            ("fine-sph-press", "spheres", "-"),
        ]
    );
    for s in summary.iter().filter(|s| s["shape"] == "spheres") {
        assert_eq!(s["n"], "2");
        let exact = num(s, "phi_exact_mean");
        assert!(exact > 0.1 && num(s, "phi_touched_mean") > exact, "{}", s["group"]);
    }

    // paper_comparison.csv: Table 6 for the sphere groups, Table 3 and 4 for the blocks.
    let cmp = csv_rows(&dir.join("paper_comparison.csv"));
    let paper6 = csv_rows(&common::sweeps_dir().join("../../shared/reference/paper_table6_spheres.csv"));
    let paper6_of = |s: &Row| {
        let p = paper6.iter().find(|p| p["powder"] == s["powder"] && p["pressure"] == s["pressure"]).expect("in Table 6");
        num(p, "phi_percent")
    };
    for s in summary.iter().filter(|s| s["shape"] == "spheres") {
        let rows: Vec<&Row> = cmp.iter().filter(|c| c["group"] == s["group"]).collect();
        assert_eq!(rows.len(), 1, "{}", s["group"]);
        assert_eq!((rows[0]["table"].as_str(), rows[0]["paper_settings"].as_str()), ("6", "false"));
        assert!((num(rows[0], "paper") - paper6_of(s)).abs() < 1e-9);
        assert!((num(rows[0], "mean") - 100.0 * num(s, "phi_touched_mean")).abs() < 1e-3);
    }
    assert!(cmp.iter().filter(|c| c["shape"] == "blocks").all(|c| c["table"] == "3" || c["table"] == "4"));

    // The report: Table 6 has the sphere groups with summary.csv's numbers; Table 3 the blocks.
    // A figure of an earlier report that this one does not draw goes; other files stay.
    std::fs::write(dir.join("fig8_rdf_gone.png"), b"old").unwrap();
    for mine in ["figures-notes.png", "fig1_my_notes.png", "fig10_mine.png"] {
        std::fs::write(dir.join(mine), b"mine").unwrap();
    }
    sweep().arg("report").arg(&dir).assert().code(0);
    assert!(!dir.join("fig8_rdf_gone.png").exists() && dir.join("fig8_rdf_fine.png").is_file());
    // The RDFs of fine's blocks and of its spheres, side by side.
    assert!(dir.join("fig8_spheres_rdf_fine.png").is_file() && dir.join("fig8_spheres_rdf_bimodal1.png").is_file());
    for mine in ["figures-notes.png", "fig1_my_notes.png", "fig10_mine.png"] {
        assert!(dir.join(mine).is_file(), "{mine} is not the report's");
    }
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    // Fig. 7 draws the kinetics of fine's spheres beside those of its blocks (it drew the blocks
    // alone, though kinetics_summary.csv has both).
    assert!(md.contains("log-log, blocks of case I and spheres") && md.contains("spheres with triangles"), "{md}");
    // kinetics_summary.csv has every group, spheres too, both axes, as the report's table.
    let kinetics = csv_rows(&dir.join("kinetics_summary.csv"));
    for s in &summary {
        let axes: Vec<&str> = kinetics.iter().filter(|k| k["group"] == s["group"]).map(|k| k["axis"].as_str()).collect();
        assert_eq!(axes, ["trials", "time"], "{}", s["group"]);
    }
    let tk = md_table(&md, "## Kinetics exponent γ");
    assert_eq!(
        tk.iter().map(|r| r[0].as_str()).collect::<Vec<_>>(),
        summary.iter().map(|s| s["group"].as_str()).collect::<Vec<_>>()
    );
    let t6 = md_table(&md, "## Table 6");
    let spheres: Vec<&Row> = summary.iter().filter(|s| s["shape"] == "spheres").collect();
    assert_eq!(t6.len(), spheres.len(), "{md}");
    for (row, s) in t6.iter().zip(&spheres) {
        assert_eq!(row[0], s["group"]);
        assert_eq!(row[1], s["n"]);
        let (mean, sem) = row[2].split_once('±').expect("mean ± sem");
        assert_eq!(mean.trim(), format!("{:.2}", 100.0 * num(s, "phi_touched_mean")));
        assert_eq!(sem.trim(), format!("{:.2}", 100.0 * num(s, "phi_touched_sem")));
        assert_eq!(row[3], format!("{:.1}", paper6_of(s)));
        assert_eq!(row[4], format!("{:+.2}", 100.0 * num(s, "phi_touched_mean") - paper6_of(s)));
    }
    let t3 = md_table(&md, "## Table 3");
    let blocks: Vec<&str> = summary.iter().filter(|s| s["shape"] == "blocks").map(|s| s["group"].as_str()).collect();
    assert_eq!(t3.iter().map(|r| r[0].as_str()).collect::<Vec<_>>(), blocks);
    assert!(md.contains("[spheres] fail_limit = 300"), "the report says the spheres' F is not the paper's");
    assert!(md.contains("Sphere sizes: `n = floor(X)`"), "Table 6 states the diameter rule");
}

/// A folder of spheres alone (as `paper-table6`): the report says it has no block results
/// instead of empty Tables 3–5, names the spheres' model version, summarises and draws the
/// RDFs of the sphere centres and the kinetics of the spheres (no Fig. 6, whose volume
/// ratios are the blocks').
#[test]
fn a_report_of_spheres_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_sweep(
        tmp.path(),
        "s.toml",
        "name = \"s\"\nseed = 5\nreplicas = 2\nshape = \"spheres\"\npowders = [\"bimodal1\", \"fine\"]\n\
         pressures = [\"std\", \"press\"]\n[spheres]\nfail_limit = 300\n",
    );
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let dir = results.join("s");
    // A stale sphere figure of an earlier report goes.
    std::fs::write(dir.join("fig8_spheres_rdf_gone.png"), b"old").unwrap();
    sweep().arg("report").arg(&dir).assert().code(0);
    assert!(!dir.join("fig8_spheres_rdf_gone.png").exists());
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("## Tables 3–5: block fillers\n\nThis folder has no finished results with block fillers."), "{md}");
    assert!(!md.contains("## Table 3:") && !md.contains("aligned angles"), "{md}");
    let version = format!("model `{}`", packing_core::spheres::SPHERE_MODEL_VERSION);
    assert!(md.contains(&version), "{md}");
    assert_eq!(md_table(&md, "## Table 6").len(), 4);
    // R13 of the sphere centres by class: rdf_summary.csv's mean per shell is the mean of the
    // replicas' rdf.csv (the same functions of the same centres and classes); no R14, R15 rows.
    let rdf = csv_rows(&dir.join("rdf_summary.csv"));
    for (group, functions) in [("bimodal1-sph-std", &["g", "g_ll", "g_ls", "g_ss"][..]), ("fine-sph-press", &["g"][..])] {
        let per: Vec<Vec<Row>> = (1..=2).map(|k| csv_rows(&dir.join(format!("realizations/{group}-r{k:02}/rdf.csv")))).collect();
        for f in functions {
            let rows: Vec<&Row> = rdf.iter().filter(|r| r["group"] == group && r["function"] == *f).collect();
            assert_eq!(rows.len(), per[0].len(), "{group} {f}: one row per shell");
            for (k, row) in rows.iter().enumerate() {
                let mean = 0.5 * (num(&per[0][k], f) + num(&per[1][k], f));
                assert!((num(row, "mean") - mean).abs() <= 1e-12 * mean.max(1.0), "{group} {f} shell {k}");
            }
            assert!(rows.iter().any(|r| num(r, "mean") > 1.2), "{group} {f}: a first peak");
        }
    }
    // R14 and R15 are the blocks': their summaries are written with the header line only (the
    // same files in every report folder), and report.md's Files section says so.
    assert_eq!(csv_rows(&dir.join("correlation_summary.csv")).len(), 0);
    assert_eq!(csv_rows(&dir.join("orientation_summary.csv")).len(), 0);
    let files = &md[md.find("## Files").expect("a Files section")..];
    assert!(
        files.contains("Here `correlation_summary.csv` and `orientation_summary.csv` hold their header lines only: ")
            && files.contains("spheres have no orientation"),
        "{files}"
    );
    let figures: Vec<String> = names(&dir).into_iter().filter(|f| f.ends_with(".png")).collect();
    assert_eq!(figures, ["fig7_kinetics.png", "fig8_spheres_rdf_bimodal1.png", "fig8_spheres_rdf_fine.png"]);
    assert!(md.contains("(fig7_kinetics.png)") && md.contains("log-log, spheres"), "{md}");
    // A spheres.csv damaged inside stops the report (which reads it), with what to do.
    let real = dir.join("realizations/fine-sph-std-r01");
    std::fs::write(real.join("spheres.csv"), b"class,diameter\n0,x\n").unwrap();
    let out = sweep().arg("report").arg(&dir).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let hint = format!("(remove {} and `sweep run` runs this realization again)", real.display());
    assert!(err.contains("fine-sph-std-r01/spheres.csv: bad sphere table") && err.contains(&hint), "{err}");
}
