//! `paper_comparison.csv`: our group means against the paper's Table 3 (packing fraction,
//! percent, touched convention) and Table 4 (blocks and touched density per type) for block
//! groups, and Table 6 (packing fraction of spherical fillers) for sphere groups, matched by
//! powder and pressure (`paper_table6_spheres.csv`; without that file sphere groups are
//! left out). A sphere group has the paper's settings when every parameter is the paper's
//! and its `F` is 2,000,000.
//!
//! A group is covered when its powder, case and pressure are the paper's by name (built-in
//! names cannot be reused for custom data, see [`crate::spec`]). `paper_settings` says whether
//! every other parameter is the paper's too, as the run applies it ([`same_run`]: a `d_min`
//! of `2 L / N` written out is the paper's, either engine is; a smoke sweep's reduced `F` is not). Types:
//! `large` is class 0 and `small` class 1 of a bimodal powder; for a monomodal powder the
//! paper counts all blocks as one type, listed under `large` for granular and under `small`
//! for fine, so the total goes to the type the paper lists (the one with a non-zero count)
//! and the other type is 0. `diff = mean − paper`, `z = diff / sem` (empty when `sem` is not
//! positive). The paper's values are single realizations with about ±1 point of scatter of
//! their own, which `z` does not include.

use crate::aggregate::{identity, Group, Stats, Table};
use crate::plan::Plan;
use crate::spec::Shape;
use anyhow::Context;
use packing_core::spheres::SPHERE_FAIL_LIMIT;
use packing_core::{ModelParams, RunResult};
use serde::Deserialize;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The default reference folder: `<workspace>/../shared/reference`.
pub fn default_reference() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/reference")
}

/// A `--reference DIR` given on the command line must be a folder, and with `tables` hold
/// readable Tables 3 and 4 (`run` and `aggregate`, whose comparison needs them; `report`
/// notes the tables it lacks): a typo is an input error (exit 2) before anything runs or is
/// written, not a comparison silently skipped (only the default folder may be missing).
pub fn check_given(reference: Option<&Path>, tables: bool) -> Result<(), crate::error::Failure> {
    let Some(dir) = reference else { return Ok(()) };
    let bad = |why: String| crate::error::input(anyhow::anyhow!("invalid --reference = {}: {why}", dir.display()));
    if !dir.is_dir() {
        return Err(bad("not a folder".into()));
    }
    if tables {
        Reference::load(dir).map_err(|e| bad(format!("{e:#}")))?;
    }
    Ok(())
}

#[derive(Deserialize)]
struct Row3 {
    powder: String,
    pressure: String,
    case: String,
    phi_percent: f64,
}

#[derive(Deserialize)]
struct Row4 {
    powder: String,
    pressure: String,
    #[serde(rename = "type")]
    kind: String,
    case: String,
    count: f64,
    density_percent: Option<f64>,
}

type Key = (String, String, String);

/// The paper's Tables 3 and 4.
pub struct Reference {
    table3: HashMap<Key, f64>,
    table4: HashMap<(Key, String), (f64, Option<f64>)>,
    table6: HashMap<(String, String), f64>,
}

#[derive(Deserialize)]
struct Row6 {
    powder: String,
    pressure: String,
    phi_percent: f64,
}

impl Reference {
    /// Reads `paper_table3_packing_fraction.csv` and `paper_table4_particles.csv` from `dir`.
    pub fn load(dir: &Path) -> anyhow::Result<Reference> {
        let p3 = dir.join("paper_table3_packing_fraction.csv");
        let p4 = dir.join("paper_table4_particles.csv");
        let mut table3 = HashMap::new();
        let mut r = csv::Reader::from_path(&p3).with_context(|| format!("cannot read {}", p3.display()))?;
        for row in r.deserialize() {
            let row: Row3 = row.with_context(|| format!("{}: bad row", p3.display()))?;
            table3.insert((row.powder, row.case, row.pressure), row.phi_percent);
        }
        let mut table4 = HashMap::new();
        let mut r = csv::Reader::from_path(&p4).with_context(|| format!("cannot read {}", p4.display()))?;
        for row in r.deserialize() {
            let row: Row4 = row.with_context(|| format!("{}: bad row", p4.display()))?;
            table4.insert(((row.powder, row.case, row.pressure), row.kind), (row.count, row.density_percent));
        }
        let mut table6 = HashMap::new();
        let p6 = dir.join("paper_table6_spheres.csv");
        if p6.is_file() {
            let mut r = csv::Reader::from_path(&p6).with_context(|| format!("cannot read {}", p6.display()))?;
            for row in r.deserialize() {
                let row: Row6 = row.with_context(|| format!("{}: bad row", p6.display()))?;
                table6.insert((row.powder, row.pressure), row.phi_percent);
            }
        }
        Ok(Reference { table3, table4, table6 })
    }
}

/// The paper's parameters for a group of `shape` run with `given`: its pressure and engine (a
/// pressure is compared by name, an engine is no model setting), the paper's F of that shape
/// (spheres: 2,000,000), every other parameter the paper's ([`ModelParams::default`]).
pub fn papers_params(given: &ModelParams, shape: Shape) -> ModelParams {
    let fail_limit = if shape == Shape::Spheres { SPHERE_FAIL_LIMIT } else { ModelParams::default().fail_limit };
    ModelParams { pressure: given.pressure, engine: given.engine, fail_limit, ..ModelParams::default() }
}

/// Whether `params` run the model as `paper` does: alike once resolved
/// ([`ModelParams::resolved`]: `d_min = 2 L / N` written out, or F scaled at `L = 1`, is the
/// paper's), whichever engine (both have the same outcome distribution, R7).
pub fn same_run(params: &ModelParams, paper: &ModelParams) -> bool {
    ModelParams { engine: paper.engine, ..params.resolved() } == paper.resolved()
}

/// The comparison rows of every covered group with at least one finished realization.
pub fn rows(plan: &Plan, groups: &[Group], reference: &Reference) -> Table {
    let (mut header, _) = identity(plan, &plan.realizations[0]);
    header.extend(["paper_settings", "table", "quantity", "type", "paper", "n", "mean", "sem", "diff", "z"].map(String::from));
    let mut rows = Vec::new();
    for g in groups.iter().filter(|g| !g.results.is_empty()) {
        let r = g.first;
        let key: Key = (r.powder.clone(), r.case.clone(), r.pressure.clone());
        let spheres = r.shape == Shape::Spheres;
        let phi =
            if spheres { reference.table6.get(&(r.powder.clone(), r.pressure.clone())) } else { reference.table3.get(&key) };
        let Some(&phi) = phi else { continue };
        let paper_settings = same_run(&r.spec.params, &papers_params(&r.spec.params, r.shape));
        let (_, id) = identity(plan, r);
        let mut push = |table: &str, quantity: &str, kind: &str, paper: Option<f64>, ours: &dyn Fn(&RunResult) -> f64| {
            let Some(paper) = paper else { return };
            let xs: Vec<f64> = g.results.iter().map(ours).collect();
            let s = Stats::of(&xs).expect("a finished realization");
            let diff = s.mean - paper;
            let z = s.sem.filter(|&e| e > 0.0).map(|e| diff / e);
            let mut row = id.clone();
            row.extend([paper_settings.to_string(), table.into(), quantity.into(), kind.into()]);
            row.extend([fmt(paper), s.n.to_string(), fmt(s.mean), s.sem.map(fmt).unwrap_or_default(), fmt(diff)]);
            row.push(z.map(|z| format!("{z:.2}")).unwrap_or_default());
            rows.push(row);
        };
        if spheres {
            push("6", "phi_percent", "", Some(phi), &|x| 100.0 * x.phi_touched);
            continue;
        }
        push("3", "phi_percent", "", Some(phi), &|x| 100.0 * x.phi_touched);
        let monomodal = r.spec.powder.is_monomodal();
        let large = reference.table4.get(&(key.clone(), "large".into())).copied();
        let small = reference.table4.get(&(key.clone(), "small".into())).copied();
        // The class whose blocks the paper lists under each type (None: counted as 0).
        let (large_class, small_class) = if !monomodal {
            (Some(0), Some(1))
        } else if large.is_some_and(|l| l.0 == 0.0) {
            (None, Some(usize::MAX))
        } else {
            (Some(usize::MAX), None)
        };
        for (kind, paper, class) in [("large", large, large_class), ("small", small, small_class)] {
            let Some((count, density)) = paper else { continue };
            let pick_count = move |x: &RunResult| match class {
                None => 0.0,
                Some(usize::MAX) => x.counts.iter().sum::<usize>() as f64,
                Some(k) => x.counts.get(k).copied().unwrap_or(0) as f64,
            };
            let pick_density = move |x: &RunResult| match class {
                None => 0.0,
                Some(usize::MAX) => 100.0 * x.densities_touched.iter().sum::<f64>(),
                Some(k) => 100.0 * x.densities_touched.get(k).copied().unwrap_or(0.0),
            };
            // The paper's counts are those of its domain (L = 1); they grow as L³, its
            // densities do not.
            if r.spec.params.domain == ModelParams::default().domain {
                push("4", "count", kind, Some(count), &pick_count);
            }
            push("4", "density_percent", kind, density, &pick_density);
        }
    }
    Table { header, rows }
}

fn fmt(x: f64) -> String {
    format!("{x:.3}")
}

#[cfg(test)]
mod tests {
    use super::same_run;
    use packing_core::{EngineKind, ModelParams};

    /// A group runs as the paper's when its parameters resolve alike, whichever engine; any
    /// other value of a model parameter is not the paper's.
    #[test]
    fn paper_settings_compare_the_parameters_as_run() {
        let paper = ModelParams::default();
        let alike = ModelParams {
            d_min: Some(0.0078125),
            fail_limit_scales_with_volume: true,
            engine: EngineKind::Reference,
            ..ModelParams::default()
        };
        assert!(same_run(&alike, &paper));
        for other in [
            ModelParams { d_min: Some(0.005), ..ModelParams::default() },
            ModelParams { fail_limit: 300, ..ModelParams::default() },
            ModelParams { domain: 2.0, voxels: 512, fail_limit_scales_with_volume: true, ..ModelParams::default() },
            ModelParams { redraw: packing_core::RedrawRule::PerBlock, ..ModelParams::default() },
        ] {
            assert!(!same_run(&other, &paper), "{other:?}");
        }
    }
}
