//! `sweep single` on the real binary: the output contract's header, and bad input (issue 2):
//! exit code 2, one line naming the parameter and the value, nothing written.

mod common;
use common::sweep;

#[test]
fn blocks_csv_header_and_result_fields() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    sweep()
        .args(["single", "--powder", "bimodal1", "--case", "I", "--pressure", "--seed", "7", "--fail-limit", "300", "--out"])
        .arg(&out)
        .assert()
        .code(0);
    let blocks = std::fs::read_to_string(out.join("blocks.csv")).unwrap();
    assert!(blocks.starts_with("class,nx,ny,nz,x0,y0,z0,theta_x,theta_y,theta_z"), "{}", &blocks[..80]);
    let result: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    for key in [
        "phi_touched",
        "phi_centre",
        "phi_exact",
        "counts",
        "densities_touched",
        "trials",
        "moves",
        "elapsed_s",
        "seed",
        "radius",
        "domain",
        "voxels",
        "d_min",
        "fail_limit",
        "classes",
        "angle_ranges",
        "pressure",
        "version",
    ] {
        assert!(result.get(key).is_some(), "result.json lacks {key}");
    }
    assert_eq!(result["pressure"], serde_json::json!([1.0, 1.0, 1.0]), "a bare --pressure is the paper's p = 1");
    assert_eq!(result["seed"], 7);
    assert!(result["phi_exact"].is_number(), "case I is aligned: phi_exact is computed");
}

#[test]
fn bad_input_exits_2_naming_the_parameter_and_writes_nothing() {
    let cases: [(&[&str], &str); 24] = [
        (&["--radius", "-0.02"], "radius = -0.02"),
        (&["--radius", "0"], "radius = 0"),
        (&["--fail-limit", "0"], "fail_limit = 0"),
        (&["--powder", "bimodal4"], "--powder = bimodal4"),
        (&["--case", "VII"], "--case = VII: not one of I, II, III, IV, V, VI (a case of your own: --angles TX,TY,TZ"),
        // Built-in names are lower-case powders and upper-case cases; a custom powder may not
        // take a built-in name in another case (as in a sweep file, where it names a folder).
        (
            &["--powder", "Fine"],
            "--powder = Fine: not a built-in powder (bimodal1, bimodal2, bimodal3, granular, fine) (did you mean 'fine'?)",
        ),
        (&["--case", "vi"], "--case = vi: not one of I, II, III, IV, V, VI (did you mean 'VI'?)"),
        (&["--powder", "Fine", "--class", "0.1,0.1,0.1"], "--powder = Fine with --class: that is a built-in powder's name"),
        (&["--angles", "inf,0,0"], "theta_x = inf"),
        (&["--class", "1.2,0.1,0.1"], "lx = 1.2"),
        // A value that starts with a minus sign is taken for a flag (so a forgotten value
        // never swallows the next flag); `--class=-0.1,...` reaches the model's check.
        (&["--class", "-0.1,0.1,0.1"], "unexpected argument '-0'"),
        (&["--class", "-0.1,0.1,0.1"], "goes after '=', e.g. --class=-0.1,0.1,0.1)"),
        (&["--pressure", "-0.1,1,1"], "unexpected argument '-0' found (a value that starts with '-' goes after '='"),
        (&["--class=-0.1,0.1,0.1"], "lx = -0.1"),
        (&["--angles=-0.1,0,0"], "theta_x = -0.1"),
        (&["--class", "--fail-limit", "100"], "a value is required for '--class"),
        // Flags that contradict each other.
        (&["--powder", "fine", "--class", "0.1,0.1,0.1"], "--powder = fine with --class"),
        (&["--case", "I", "--angles", "0.1,0,0"], "--case = I with --angles"),
        (&["--powder", "fine", "--correlation-class", "7"], "--correlation-class = 7: powder 'fine' has 2 class(es)"),
        (&["--diameter", "round"], "--diameter round without --shape spheres"),
        (&["--shape", "spheres", "--correlation-class", "all"], "--correlation-class = all with --shape spheres"),
        // Clap's own errors, on one line too.
        (&["--shape", "spheres", "--diameter", "rond"], "invalid value 'rond' for '--diameter <RULE>'"),
        (&["--bogus"], "unexpected argument '--bogus'"),
        (&["--seed", "x"], "invalid value 'x' for '--seed"),
    ];
    for (args, expected) in cases {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("never");
        let assert = sweep().arg("single").args(args).arg("--out").arg(&out).assert().code(2);
        let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
        assert!(stderr.contains(expected), "{args:?}: expected '{expected}' in: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: one line, got: {stderr}");
        assert!(!out.exists(), "{args:?}: nothing may be written");
    }
}

/// Custom classes without `--powder` are named "custom" in result.json, not after the
/// default built-in powder.
#[test]
fn custom_classes_are_named_custom_by_default() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("c");
    sweep().args(["single", "--class", "0.1,0.1,0.06", "--fail-limit", "300", "--out"]).arg(&out).assert().code(0);
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(r["powder"].as_str(), Some("custom"));
    assert_eq!(r["classes"].as_array().map(Vec::len), Some(1));
}

/// `--out` is made with its parents (as `mkdir -p`, so that the README's `--out out/b1` runs
/// on a fresh checkout); a regular file where the folder or one of its parents should be is
/// exit code 2, naming the flag, with nothing written.
#[test]
fn output_folder_is_made_with_its_parents_or_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let deep = tmp.path().join("no").join("such").join("dir");
    sweep().args(["single", "--powder", "fine", "--fail-limit", "300", "--out"]).arg(&deep).assert().code(0);
    assert!(deep.join("result.json").is_file());
    let file = tmp.path().join("file");
    std::fs::write(&file, "x").unwrap();
    for out in [file.clone(), file.join("below")] {
        let assert = sweep().args(["single", "--powder", "fine", "--fail-limit", "300", "--out"]).arg(&out).assert().code(2);
        let err = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
        assert!(err.contains("invalid --out") && err.lines().count() == 1, "{err}");
        assert!(err.contains(&format!("{} is a file, not a folder", file.display())), "{err}");
    }
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
}

/// A folder with a `result.json` holds one whole realization: a second run into the same
/// folder removes the first one's `result.json` before it writes anything, so that when it
/// fails midway (here `rdf.csv` cannot be replaced: a folder sits there) the folder does not
/// pass the new `blocks.csv` off as the old result's (a review found such a mixed folder after a
/// Ctrl-C in the analyses).
#[test]
fn a_failed_rerun_leaves_no_result_json() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let single = |seed: &str| {
        sweep().args(["single", "--powder", "fine", "--fail-limit", "300", "--seed", seed, "--out"]).arg(&out).assert()
    };
    single("1").code(0);
    let first = std::fs::read(out.join("blocks.csv")).unwrap();
    std::fs::remove_file(out.join("rdf.csv")).unwrap();
    std::fs::create_dir(out.join("rdf.csv")).unwrap();
    let assert = single("2").code(1);
    let err = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(err.contains("rdf.csv"), "{err}");
    assert!(!out.join("result.json").exists(), "the first run's result.json must be gone");
    assert_ne!(std::fs::read(out.join("blocks.csv")).unwrap(), first, "the second run got as far as its blocks");
}

/// `rdf.csv` has a column for every pair of the powder's classes, also when a class placed no
/// block or sphere (a review found the columns following the classes that placed one: a
/// last class of blocks too large to fit gave a file of two classes); its cells are empty.
#[test]
fn rdf_columns_follow_the_powders_classes() {
    let tmp = tempfile::tempdir().unwrap();
    // (Spheres must stay below L/2 with d_min: 0.3 for them.)
    for (shape, large) in [("blocks", "0.45,0.45,0.45"), ("spheres", "0.3,0.3,0.3")] {
        let classes = ["--class", "0.03,0.03,0.03", "--class", "0.02,0.02,0.02", "--class", large];
        let out = tmp.path().join(shape);
        sweep()
            .args(["single", "--shape", shape, "--powder", "tri", "--fail-limit", "300", "--seed", "1", "--out"])
            .arg(&out)
            .args(classes)
            .assert()
            .code(0);
        let result: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
        assert_eq!(result["counts"][2], 0, "{shape}: the large class places nothing: {}", result["counts"]);
        let rdf = std::fs::read_to_string(out.join("rdf.csv")).unwrap();
        let mut lines = rdf.lines();
        assert_eq!(lines.next(), Some("shell,r_lo,r_hi,r_mid,pairs,g,g_ll,g_ls,g_ss,g_0_2,g_1_2,g_2_2"), "{shape}");
        for line in lines {
            assert!(line.ends_with(",,,") && !line.ends_with(",,,,"), "{shape}: {line}");
        }
    }
}

/// A domain that the blocks can reach across is warned of (bimodal1's mean side 0.2 at
/// `L = 0.21`), and the run goes on (exit 0); at the paper's domain it is not.
#[test]
fn blocks_that_reach_across_the_domain_are_warned_of() {
    let tmp = tempfile::tempdir().unwrap();
    let warning = "powder 'bimodal1' class 0: its blocks' sphere centres can span";
    for (domain, warns) in [("0.21", true), ("1", false)] {
        let out = tmp.path().join(domain);
        let mut cmd = sweep();
        cmd.args(["single", "--powder", "bimodal1", "--domain", domain, "--voxels", "54", "--fail-limit", "50", "--out"]);
        let output = cmd.arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(0), "{err}");
        assert_eq!(err.matches(warning).count(), usize::from(warns), "L = {domain}: {err}");
    }
}
