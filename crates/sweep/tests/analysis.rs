//! The analysis files of each realization (SPEC R13–R16) on the real binary: `sweep single`
//! writes rdf.csv, correlation.csv, orientation.csv and kinetics.csv with their headers, the
//! `--no-*` flags and a sweep file's `[analysis]` table switch them off, and changing the
//! `[analysis]` table makes the results stale; `voxel_image` writes voxels.npy.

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
    // R15's means over the shells (the paper's red lines): orientation.csv's corr_mean of
    // each angle is the mean of its function's column in correlation.csv over every shell,
    // corr_mean_g that of g.
    let table = |file: &str| -> Vec<std::collections::HashMap<String, String>> {
        let mut r = csv::Reader::from_path(out.join(file)).unwrap();
        let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        r.records().map(|rec| header.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect()).collect()
    };
    let (shells, angles) = (table("correlation.csv"), table("orientation.csv"));
    let mean = |col: &str| shells.iter().map(|r| r[col].parse::<f64>().unwrap()).sum::<f64>() / shells.len() as f64;
    let value = |row: &std::collections::HashMap<String, String>, col: &str| row[col].parse::<f64>().unwrap();
    assert_eq!(angles.len(), 4, "{orientation}");
    for row in &angles {
        let col = match row["angle"].as_str() {
            "z" => "g_z",
            "x" => "g_x",
            "y" => "g_y",
            "u" => "g_u",
            other => panic!("angle {other}"),
        };
        for (got, want) in [(value(row, "corr_mean"), mean(col)), (value(row, "corr_mean_g"), mean("g"))] {
            assert!((got - want).abs() <= 1e-12 * want.abs(), "{}: {got} against the mean {want}", row["angle"]);
        }
    }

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

/// The label counts of `dir/voxels.npy` over all voxels, with the side `N`.
fn label_fractions(dir: &Path) -> (usize, Vec<f64>) {
    label_fractions_of(&dir.join("voxels.npy"))
}

/// The label counts of a voxel image over all voxels, with the side `N`.
fn label_fractions_of(path: &Path) -> (usize, Vec<f64>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let image = packing_core::VoxelImage::read_npy(std::io::BufReader::new(file)).unwrap();
    let total = (image.n as f64).powi(3);
    (image.n, image.counts(2).iter().map(|&c| c as f64 / total).collect())
}

/// `[analysis] voxel_image`: every realization, blocks and spheres, writes voxels.npy, whose
/// labels hold exactly the per-class voxel fractions of its result.json under the chosen
/// convention; the key enters the parameter hash (removing it makes the results stale, and
/// running them again removes the file); `sweep single --voxel-image` writes one too; and
/// `sweep image` rebuilds each from the folder's tables, byte for byte.
#[test]
fn voxel_images_hold_the_voxel_fractions_of_their_results() {
    let tmp = tempfile::tempdir().unwrap();
    let base =
        "name = \"vx\"\nseed = 4\nreplicas = 1\npowders = [\"bimodal1\"]\ncases = [\"VI\"]\nshape = [\"blocks\", \"spheres\"]\n\
                [defaults]\nfail_limit = 400\nvoxels = 64\n[spheres]\nfail_limit = 2000\n";
    let file = write_sweep(tmp.path(), "vx.toml", &format!("{base}[analysis]\nvoxel_image = \"centre\"\n"));
    let results = tmp.path().join("res");
    sweep().arg("run").arg(&file).arg("--results").arg(&results).assert().code(0);
    let dirs = ["bimodal1-VI-std-r01", "bimodal1-sph-std-r01"].map(|id| results.join("vx/realizations").join(id));
    for d in &dirs {
        let result: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("result.json")).unwrap()).unwrap();
        let densities: Vec<f64> = serde_json::from_value(result["densities_centre"].clone()).unwrap();
        let (n, fractions) = label_fractions(d);
        assert_eq!(n, 64);
        assert_eq!(fractions[1..], densities[..], "{}", d.display());
        assert!(fractions[1] > 0.05 && fractions[2] > 0.01, "{fractions:?}");
        // `sweep image` rebuilds the same bytes from the folder's tables, after the run.
        // (--out's folder is made with its parents, as for `single --out`.)
        let again = tmp.path().join("new/folders/again.npy");
        sweep().arg("image").arg(d).args(["--convention", "centre", "--out"]).arg(&again).assert().code(0);
        assert!(std::fs::read(&again).unwrap() == std::fs::read(d.join("voxels.npy")).unwrap(), "{}", d.display());
        let touched = tmp.path().join("touched.npy");
        sweep().arg("image").arg(d).args(["--convention", "touched", "--out"]).arg(&touched).arg("--force").assert().code(0);
        let densities: Vec<f64> = serde_json::from_value(result["densities_touched"].clone()).unwrap();
        assert_eq!(label_fractions_of(&touched).1[1..], densities[..], "{}", d.display());
        // The sweep's own image is not replaced without --force.
        let own = std::fs::read(d.join("voxels.npy")).unwrap();
        let out = sweep().arg("image").arg(d).args(["--convention", "touched"]).output().unwrap();
        assert_eq!(out.status.code(), Some(2));
        assert!(String::from_utf8(out.stderr).unwrap().contains("--force"));
        assert!(std::fs::read(d.join("voxels.npy")).unwrap() == own);
        std::fs::remove_file(&again).unwrap();
    }
    // Tables that do not belong to their record are refused (exit 2, one line, no file):
    // a block table cut short, a block moved, a row made of NaN, a size beyond the domain.
    let blocks = std::fs::read_to_string(dirs[0].join("blocks.csv")).unwrap();
    let lines: Vec<&str> = blocks.lines().collect();
    let with_x0 = |x0: &dyn Fn(f64) -> String| {
        let mut fields: Vec<String> = lines[1].split(',').map(String::from).collect();
        fields[4] = x0(fields[4].parse::<f64>().unwrap());
        fields.join(",")
    };
    let (moved, nan) = (with_x0(&|x| format!("{}", (x + 0.3) % 1.0)), with_x0(&|_| "NaN".into()));
    let with_row = |row: &str| [&[lines[0], row][..], &lines[2..]].concat().join("\n");
    let cases = [
        (lines[..lines.len() - 1].join("\n"), "per class, result.json counts"),
        (with_row(&moved), "not the ones the record holds"),
        (with_row(&nan), "row 1 is not a block"),
        (with_row("0,99,1,1,0.1,0.1,0.1,0,0,0,0.1,0.1,0.1,1,0,0"), "row 1 is not a block"),
    ];
    let broken = tmp.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    std::fs::copy(dirs[0].join("result.json"), broken.join("result.json")).unwrap();
    for (table, expected) in cases {
        std::fs::write(broken.join("blocks.csv"), format!("{table}\n")).unwrap();
        let out = sweep().arg("image").arg(&broken).args(["--convention", "centre"]).output().unwrap();
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(out.status.code(), Some(2), "{expected}: {err}");
        assert!(err.contains(expected) && err.lines().count() == 1, "{expected}: {err}");
        assert!(!broken.join("voxels.npy").exists());
    }
    write_sweep(tmp.path(), "vx.toml", base);
    let status = sweep().arg("status").arg(&file).arg("--results").arg(&results).output().unwrap();
    assert!(String::from_utf8(status.stdout).unwrap().contains("0 done, 0 pending, 2 stale"));
    sweep().arg("run").arg(&file).arg("--results").arg(&results).arg("--rerun-stale").assert().code(0);
    for d in &dirs {
        assert!(!d.join("voxels.npy").exists() && d.join("result.json").is_file(), "{}", d.display());
    }

    let one = tmp.path().join("one");
    sweep()
        .args([
            "single",
            "--powder",
            "bimodal1",
            "--case",
            "II",
            "--fail-limit",
            "300",
            "--voxels",
            "32",
            "--voxel-image",
            "touched",
        ])
        .arg("--out")
        .arg(&one)
        .assert()
        .code(0);
    let result = common::result_without_clock(&one.join("result.json"));
    assert_eq!(label_fractions(&one), (32, [&[1.0 - result.phi_touched][..], &result.densities_touched[..]].concat()));
    sweep().args(["single", "--voxel-image", "center", "--out"]).arg(tmp.path().join("x")).assert().code(2);
    // Without --out, `sweep image` writes voxels.npy into the folder: the same bytes.
    let written = std::fs::read(one.join("voxels.npy")).unwrap();
    std::fs::remove_file(one.join("voxels.npy")).unwrap();
    sweep().arg("image").arg(&one).args(["--convention", "touched"]).assert().code(0);
    assert!(std::fs::read(one.join("voxels.npy")).unwrap() == written);

    // `sweep image` on a folder without a realization (a sweep's `realizations/`, say): one
    // line naming the folder and saying which folder to give, exit 2.
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let out = sweep().arg("image").arg(&empty).args(["--convention", "touched"]).output().unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    let said = format!("{}: not a realization's folder (no result.json): give one realization's", empty.display());
    assert!(err.contains(&said) && err.lines().count() == 1, "{err}");
    assert!(!empty.join("voxels.npy").exists());
    std::fs::copy(one.join("result.json"), empty.join("result.json")).unwrap();
    let out = sweep().arg("image").arg(&empty).args(["--convention", "touched"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().contains("blocks.csv: cannot read"));
    assert!(!empty.join("voxels.npy").exists());
    // An --out whose folder cannot be made (a file is in the way): exit 2, nothing made.
    std::fs::write(tmp.path().join("a-file"), b"x").unwrap();
    let out = sweep()
        .arg("image")
        .arg(&one)
        .args(["--convention", "touched", "--out"])
        .arg(tmp.path().join("a-file/no/x.npy"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8(out.stderr).unwrap().contains("invalid --out"));
    assert_eq!(std::fs::read(tmp.path().join("a-file")).unwrap(), b"x");
    // An --out naming a folder that does not exist yet (a trailing /): exit 2, one line,
    // nothing made (it made the folder above, wrote there and failed to rename: exit 1).
    let folder = tmp.path().join("not-yet");
    let out = sweep()
        .arg("image")
        .arg(&one)
        .args(["--convention", "touched", "--out"])
        .arg(format!("{}/sub/", folder.display()))
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("invalid --out") && err.contains("names a folder") && err.lines().count() == 1, "{err}");
    assert!(!folder.exists());
}

/// `--r-max` keeps the shells below it: rdf.csv and correlation.csv end at `r_max`, each row
/// before the last the same as with the paper's `L/2` (same pairs, same `g`), the last cut
/// at `r_max`; a cutoff beyond `L/2` is refused before anything is written.
#[test]
fn r_max_keeps_the_shells_below_it() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |dir: &Path, extra: &[&str]| {
        sweep()
            .args(["single", "--powder", "fine", "--case", "VI", "--seed", "5", "--fail-limit", "2000", "--out"])
            .arg(dir)
            .args(extra)
            .assert()
            .code(0);
    };
    let (half, cut) = (tmp.path().join("half"), tmp.path().join("cut"));
    run(&half, &[]);
    // 0.2 = 10.24 shells of 5/256: ten full ones and a cut one.
    run(&cut, &["--r-max", "0.2"]);
    for file in ["rdf.csv", "correlation.csv"] {
        let read = |d: &Path| std::fs::read_to_string(d.join(file)).unwrap();
        let (a, b) = (read(&half), read(&cut));
        let (a, b): (Vec<&str>, Vec<&str>) = (a.lines().collect(), b.lines().collect());
        assert_eq!(b.len(), 1 + 11, "{file}: header and 11 shells");
        let [lo, hi]: [f64; 2] = std::array::from_fn(|c| b[11].split(',').nth(1 + c).unwrap().parse().unwrap());
        assert_eq!((lo, hi), (10.0 * 5.0 / 256.0, 0.2), "{file}: the last shell");
        if file == "rdf.csv" {
            // Counts and g are sums of integers: the same bytes in every full shell.
            assert_eq!(a[..11], b[..11], "{file}");
        } else {
            // Weight sums in another order of the pairs: equal to rounding.
            for (x, y) in a[1..11].iter().zip(&b[1..11]) {
                for (p, q) in x.split(',').zip(y.split(',')).skip(4) {
                    let (p, q): (f64, f64) = (p.parse().unwrap(), q.parse().unwrap());
                    assert!((p - q).abs() <= 1e-12 * p.abs(), "{file}: {x} vs {y}");
                }
            }
        }
    }
    let bad = tmp.path().join("bad");
    let out = sweep().args(["single", "--powder", "fine", "--r-max", "0.6", "--out"]).arg(&bad).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains("invalid r_max = 0.6: must be positive and at most L/2 = 0.5"), "{err}");
    assert!(!bad.exists(), "nothing written");
}
