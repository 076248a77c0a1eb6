//! The paper's Tables 3–6 as Markdown: ours (mean ± sem over replicas) beside the paper's
//! value and the difference `ours − paper`, one row per group of the results folder.
//!
//! Every number of ours is read from the summaries written beside the report, so the report
//! and the CSV files never disagree: Tables 3, 4 and 6 from `summary.csv`
//! ([`crate::aggregate`]), Table 5 from `orientation_summary.csv`
//! ([`super::analysis_summary`]). Units: φ and densities in percent of the domain volume
//! (touched-voxel convention, the paper's), `<Δθ>` in radians, its variance in radians².
//! Types as in `paper_comparison.csv` ([`crate::paper`]): `large` is class 0 and `small`
//! class 1 of a bimodal powder; a monomodal powder's blocks are all one type, the one the
//! paper lists (large for granular, small for fine), whose density is then `φ` itself.

use super::figures::style::ClassNames;
use anyhow::Context;
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write;
use std::path::Path;

/// A CSV file as rows of column → cell.
pub type Rows = Vec<BTreeMap<String, String>>;

/// Reads a CSV file with a header into rows.
pub fn read_rows(path: &Path) -> anyhow::Result<Rows> {
    let mut r = csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let header: Vec<String> = r.headers()?.iter().map(String::from).collect();
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec.with_context(|| format!("{}: bad row", path.display()))?;
        rows.push(header.iter().cloned().zip(rec.iter().map(String::from)).collect());
    }
    Ok(rows)
}

fn get(row: &BTreeMap<String, String>, key: &str) -> Option<f64> {
    row.get(key).and_then(|s| s.parse().ok())
}

/// (powder, case, pressure, type or angle): a row of the paper's Tables 4 and 5.
pub type Key4 = (String, String, String, String);
/// A Table 4 entry: blocks and density (%, absent for some rows).
pub type CountDensity = (f64, Option<f64>);

/// The paper's tables (`reference/*.csv`), keyed by their identity columns.
#[derive(Default)]
pub struct Paper {
    /// Table 3: (powder, case, pressure) → φ (%).
    pub table3: HashMap<(String, String, String), f64>,
    /// Table 4: (powder, case, pressure, type) → (count, density %).
    pub table4: HashMap<Key4, CountDensity>,
    /// Table 5: (powder, case, pressure, angle) → (`<Δθ>`, variance).
    pub table5: HashMap<Key4, (f64, f64)>,
    /// Table 6: (powder, pressure) → φ (%).
    pub table6: HashMap<(String, String), f64>,
    /// Table 6's keys in file order.
    pub table6_order: Vec<(String, String)>,
}

impl Paper {
    /// Reads the four tables from `dir`; a missing file leaves its table empty and a note.
    pub fn load(dir: &Path, notes: &mut Vec<String>) -> Paper {
        let mut p = Paper::default();
        let mut read = |name: &str| match read_rows(&dir.join(name)) {
            Ok(rows) => rows,
            Err(e) => {
                notes.push(format!("the paper's {name} is not available ({e:#}); give --reference DIR"));
                Vec::new()
            }
        };
        let s = |r: &BTreeMap<String, String>, k: &str| r.get(k).cloned().unwrap_or_default();
        for r in read("paper_table3_packing_fraction.csv") {
            if let Some(v) = get(&r, "phi_percent") {
                p.table3.insert((s(&r, "powder"), s(&r, "case"), s(&r, "pressure")), v);
            }
        }
        for r in read("paper_table4_particles.csv") {
            if let Some(c) = get(&r, "count") {
                p.table4
                    .insert((s(&r, "powder"), s(&r, "case"), s(&r, "pressure"), s(&r, "type")), (c, get(&r, "density_percent")));
            }
        }
        for r in read("paper_table5_angles.csv") {
            if let (Some(m), Some(v)) = (get(&r, "mean_abs_delta"), get(&r, "variance")) {
                p.table5.insert((s(&r, "powder"), s(&r, "case"), s(&r, "pressure"), s(&r, "angle")), (m, v));
            }
        }
        for r in read("paper_table6_spheres.csv") {
            if let Some(v) = get(&r, "phi_percent") {
                p.table6.insert((s(&r, "powder"), s(&r, "pressure")), v);
                p.table6_order.push((s(&r, "powder"), s(&r, "pressure")));
            }
        }
        p
    }
}

/// `mean ± sem` with `digits` decimals after scaling by `scale` (no `±` for one replica).
pub fn pm(mean: Option<f64>, sem: Option<f64>, scale: f64, digits: usize) -> String {
    match (mean, sem) {
        (Some(m), Some(e)) => format!("{:.digits$} ± {:.digits$}", scale * m, scale * e),
        (Some(m), None) => format!("{:.digits$}", scale * m),
        _ => "—".into(),
    }
}

/// `ours × scale − paper` with a sign, rounded to `digits` decimals; a difference that rounds
/// to zero is printed unsigned (`0.0000`, not `-0.0000`).
fn diff(ours: Option<f64>, paper: Option<f64>, scale: f64, digits: usize) -> String {
    match (ours, paper) {
        (Some(o), Some(p)) => {
            let d = format!("{:+.digits$}", scale * o - p);
            if d[1..].bytes().all(|b| b == b'0' || b == b'.') {
                d[1..].to_string()
            } else {
                d
            }
        }
        _ => "—".into(),
    }
}

fn paper_cell(p: Option<f64>, digits: usize) -> String {
    p.map(|p| format!("{p:.digits$}")).unwrap_or_else(|| "—".into())
}

fn head(out: &mut String, cols: &[&str]) {
    let _ = writeln!(out, "| {} |", cols.join(" | "));
    let _ = writeln!(out, "|{}", cols.iter().map(|_| " --- |").collect::<String>());
}

fn key3(r: &BTreeMap<String, String>) -> (String, String, String) {
    let s = |k: &str| r.get(k).cloned().unwrap_or_default();
    (s("powder"), s("case"), s("pressure"))
}

fn finished(r: &BTreeMap<String, String>) -> bool {
    get(r, "n").is_some_and(|n| n > 0.0)
}

/// One row of Tables 3 and 6: the group, its replicas, our touched φ (%) ± sem, the paper's
/// value `p` and the difference.
fn phi_row(out: &mut String, r: &BTreeMap<String, String>, p: Option<f64>) {
    let (m, e) = (get(r, "phi_touched_mean"), get(r, "phi_touched_sem"));
    let _ = writeln!(
        out,
        "| {} | {} | {} | {} | {} |",
        r["group"],
        r["n"],
        pm(m, e, 100.0, 2),
        paper_cell(p, 1),
        diff(m, p, 100.0, 2)
    );
}

/// Table 3: packing fraction (%) per group of block fillers.
pub fn table3(summary: &Rows, paper: &Paper, spheres: &[String]) -> String {
    let mut out = String::new();
    head(&mut out, &["group", "n", "φ ours (%)", "φ paper (%)", "ours − paper (points)"]);
    for r in summary.iter().filter(|r| finished(r) && !spheres.contains(&r["group"])) {
        phi_row(&mut out, r, paper.table3.get(&key3(r)).copied());
    }
    out
}

/// Table 4: blocks and touched density (%) per type and group. The groups of `other_domain`
/// (another domain than the paper's `L = 1`) get no paper count: counts grow as `L³`.
pub fn table4(
    summary: &Rows,
    paper: &Paper,
    names: &HashMap<String, ClassNames>,
    spheres: &[String],
    other_domain: &[String],
) -> String {
    let mut out = String::new();
    head(
        &mut out,
        &[
            "group",
            "type",
            "n",
            "blocks ours",
            "blocks paper",
            "Δ blocks",
            "density ours (%)",
            "density paper (%)",
            "Δ density (points)",
        ],
    );
    for r in summary.iter().filter(|r| finished(r) && !spheres.contains(&r["group"])) {
        let (powder, case, pressure) = key3(r);
        let key = |t: &str| (powder.clone(), case.clone(), pressure.clone(), t.to_string());
        let (large, small) = (paper.table4.get(&key("large")).copied(), paper.table4.get(&key("small")).copied());
        // (type, count column, density column, paper value)
        let mut rows: Vec<(String, String, String, Option<CountDensity>)> = Vec::new();
        let names = names.get(&r["group"]).copied().unwrap_or(ClassNames::Indexed);
        if names == ClassNames::Monomodal {
            // The paper lists granular under large and fine under small; a custom powder of one type (one class, or
            // classes of one size) is neither: it was called large, whatever its size.
            let kind = if packing_core::Powder::builtin(&powder).is_none() {
                "all"
            } else if large.is_some_and(|l| l.0 == 0.0) || powder == "fine" {
                "small"
            } else {
                "large"
            };
            rows.push((kind.into(), "count_total".into(), "phi_touched".into(), if kind == "small" { small } else { large }));
        } else {
            // Every class of the powder: the paper's two are "large" and "small"; a custom
            // powder of more classes, or of two whose class 0 is not the larger, names each by
            // its index.
            let has = |k: usize| r.get(&format!("count_{k}_mean")).is_some_and(|v| !v.is_empty());
            let classes = (0..).take_while(|&k| has(k)).count();
            for k in 0..classes {
                let (kind, p) = match (names, k) {
                    (ClassNames::LargeSmall, 0) => ("large".to_string(), large),
                    (ClassNames::LargeSmall, _) => ("small".to_string(), small),
                    _ => (format!("class {k}"), None),
                };
                rows.push((kind, format!("count_{k}"), format!("density_touched_{k}"), p));
            }
        }
        for (kind, count, density, p) in rows {
            let (cm, ce) = (get(r, &format!("{count}_mean")), get(r, &format!("{count}_sem")));
            let (dm, de) = (get(r, &format!("{density}_mean")), get(r, &format!("{density}_sem")));
            let pc = p.map(|p| p.0).filter(|_| !other_domain.contains(&r["group"]));
            let pd = p.and_then(|p| p.1);
            let _ = writeln!(
                out,
                "| {} | {kind} | {} | {} | {} | {} | {} | {} | {} |",
                r["group"],
                r["n"],
                pm(cm, ce, 1.0, 1),
                paper_cell(pc, 0),
                diff(cm, pc, 1.0, 1),
                pm(dm, de, 100.0, 2),
                paper_cell(pd, 1),
                diff(dm, pd, 100.0, 2)
            );
        }
    }
    out
}

/// Table 5: `<Δθ>` (rad) and its variance (rad²) per angle and group. An angle whose range
/// is zero in the group's case (`zero_range`: group → angles) is left out when the paper's
/// value is zero too: both are 0 by construction.
pub fn table5(orientation: &Rows, paper: &Paper, zero_range: &HashMap<String, Vec<&str>>, spheres: &[String]) -> String {
    let mut out = String::new();
    head(&mut out, &["group", "angle", "n", "⟨Δθ⟩ ours (rad)", "⟨Δθ⟩ paper", "Δ", "variance ours (rad²)", "variance paper", "Δ"]);
    for r in orientation.iter().filter(|r| finished(r) && r["angle"] != "u" && !spheres.contains(&r["group"])) {
        let (powder, case, pressure) = key3(r);
        let p = paper.table5.get(&(powder, case, pressure, r["angle"].clone())).copied();
        let trivial = zero_range.get(&r["group"]).is_some_and(|z| z.contains(&r["angle"].as_str()));
        if trivial && p.is_none_or(|p| p == (0.0, 0.0)) {
            continue;
        }
        let (mm, me) = (get(r, "mean_abs_delta_mean"), get(r, "mean_abs_delta_sem"));
        let (vm, ve) = (get(r, "variance_mean"), get(r, "variance_sem"));
        let _ = writeln!(
            out,
            "| {} | θ{} | {} | {} | {} | {} | {} | {} | {} |",
            r["group"],
            r["angle"],
            r["n"],
            pm(mm, me, 1.0, 4),
            paper_cell(p.map(|p| p.0), 4),
            diff(mm, p.map(|p| p.0), 1.0, 4),
            // One more decimal than the paper's for ours: the tilt variances are about 0.0017
            // with sems near 1e-5, which four decimals print as ± 0.0000.
            pm(vm, ve, 1.0, 5),
            paper_cell(p.map(|p| p.1), 4),
            diff(vm, p.map(|p| p.1), 1.0, 4)
        );
    }
    out
}

/// Table 6: packing fraction (%) of spherical fillers; the paper's values alone when the
/// folder has no sphere results.
pub fn table6(summary: &Rows, paper: &Paper, spheres: &[String]) -> String {
    let mut out = String::new();
    head(&mut out, &["group", "n", "φ ours (%)", "φ paper (%)", "ours − paper (points)"]);
    let mut any = false;
    for r in summary.iter().filter(|r| finished(r) && spheres.contains(&r["group"])) {
        any = true;
        let (powder, _, pressure) = key3(r);
        phi_row(&mut out, r, paper.table6.get(&(powder, pressure)).copied());
    }
    if !any {
        for (powder, pressure) in &paper.table6_order {
            let v = paper.table6[&(powder.clone(), pressure.clone())];
            let _ = writeln!(out, "| {powder}-{pressure} (paper only) | 0 | — | {v:.1} | — |");
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_carry_a_sign_unless_they_round_to_zero() {
        assert_eq!(diff(Some(1.2), Some(1.0), 1.0, 2), "+0.20");
        assert_eq!(diff(Some(0.9), Some(1.0), 1.0, 2), "-0.10");
        assert_eq!(diff(Some(0.00169), Some(0.0017), 1.0, 4), "0.0000");
        assert_eq!(diff(Some(0.0017004), Some(0.0017), 1.0, 4), "0.0000");
        assert_eq!(diff(Some(0.5), Some(50.0), 100.0, 1), "0.0");
        assert_eq!(diff(None, Some(1.0), 1.0, 2), "—");
    }
}
