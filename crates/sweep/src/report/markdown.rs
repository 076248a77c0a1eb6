//! Assembles `report.md`: what the folder holds, the paper's Tables 3–6 beside ours, the
//! kinetics exponents, and the figures with their captions.

use super::analysis_summary::GroupAnalysis;
use super::data::GroupData;
use super::figures::style::ClassNames;
use super::figures::{self, Figure};
use super::tables::{self, Paper};
use crate::layout::Counts;
use crate::plan::Plan;
use packing_core::spheres::DiameterRule;
use std::collections::HashMap;
use std::fmt::Write;
use std::path::Path;

/// Parameters of a group that differ from the paper's (pressure aside), as `key = value`, as
/// the run applies them ([`packing_core::ModelParams::resolved`]: a `d_min` of `2 L / N`
/// written out is the paper's, a scaled F is named by its value), whichever engine (as
/// [`crate::paper::same_run`]).
fn non_paper(group: &GroupData) -> Vec<String> {
    let given = &group.first.spec.params;
    let paper = crate::paper::papers_params(given, group.first.shape);
    let p = &given.resolved();
    let (Ok(serde_json::Value::Object(a)), Ok(serde_json::Value::Object(b))) =
        (serde_json::to_value(p), serde_json::to_value(paper.resolved()))
    else {
        return Vec::new();
    };
    let spheres = group.first.shape == crate::spec::Shape::Spheres;
    let mut differing: Vec<String> = a
        .iter()
        .filter(|(k, v)| b.get(*k) != Some(v))
        .map(|(k, v)| if spheres && k == "fail_limit" { format!("[spheres] fail_limit = {v}") } else { format!("{k} = {v}") })
        .collect();
    // A powder or case of the user's own has no paper values to test against.
    let powder = &group.first.spec.powder;
    if packing_core::Powder::builtin(&powder.name).as_ref() != Some(powder) {
        differing.push(format!("powder {} (not one of the paper's)", powder.name));
    }
    let case = &group.first.spec.case;
    if !spheres && packing_core::Case::builtin(&case.name).as_ref() != Some(case) {
        differing.push(format!("case {} (not one of the paper's)", case.name));
    }
    // The paper's pressures are std (none) and press, p = (1, 1, 1) (R10).
    if let Some(p) = p.pressure.filter(|&p| p != packing_core::PRESS) {
        differing.push(format!("pressure {} = {p:?} (not one of the paper's)", group.first.pressure));
    }
    differing
}

/// The paragraph naming the values of each `[sweep]` combination after the hash that ends its groups' names (the
/// tables name a group by its id alone, `bimodal1-I-std-c68d8a`, which said nothing of its values), in plan order;
/// empty without `[sweep]` keys.
fn combinations_text(plan: &Plan) -> String {
    if plan.axis_keys.is_empty() {
        return String::new();
    }
    let mut seen: Vec<(&str, String)> = Vec::new();
    for r in &plan.realizations {
        let hash = r.group.rsplit('-').next().unwrap_or_default();
        let values = figures::named_values(&plan.axis_keys, &r.axes);
        if !seen.iter().any(|(h, v)| *h == hash && *v == values) {
            seen.push((hash, values));
        }
    }
    let each: Vec<String> = seen.iter().map(|(h, v)| format!("`{h}` {v}")).collect();
    format!(
        "The groups of a `[sweep]` combination end in a hash of its values (columns of `summary.csv`): {}.\n\n",
        each.join("; ")
    )
}

/// Groups named at most in [`unfinished_text`]; past them, their number.
const MAX_UNFINISHED_NAMED: usize = 12;

/// The paragraph naming the groups without a finished replica, which the tables and figures
/// leave out (their rows in the summaries have `n = 0`); empty when every group has one.
fn unfinished_text(unfinished: &[&str]) -> String {
    if unfinished.is_empty() {
        return String::new();
    }
    let named: Vec<String> = unfinished.iter().take(MAX_UNFINISHED_NAMED).map(|g| format!("`{g}`")).collect();
    let more = match unfinished.len().saturating_sub(MAX_UNFINISHED_NAMED) {
        0 => String::new(),
        n => format!(" and {n} more"),
    };
    format!(
        "Not in the tables and figures yet, having no finished replica (pending, stale or failed; `sweep plan` \
         lists each realization's status): {}{more}.\n\n",
        named.join(", ")
    )
}

/// The text of report.md; draws the figures into `dir` on the way.
pub fn build(
    dir: &Path,
    plan: &Plan,
    groups: &[GroupData],
    analyses: &[GroupAnalysis],
    counts: &Counts,
    reference: &Path,
) -> anyhow::Result<String> {
    let summary = tables::read_rows(&dir.join("summary.csv"))?;
    let orientation = tables::read_rows(&dir.join("orientation_summary.csv"))?;
    let mut notes = Vec::new();
    let paper = Paper::load(reference, &mut notes);
    let spheres: Vec<String> = groups.iter().filter(|g| g.has_spheres()).map(|g| g.first.group.clone()).collect();
    let names: HashMap<String, ClassNames> =
        groups.iter().map(|g| (g.first.group.clone(), ClassNames::of(&g.first.spec.powder, false))).collect();

    // The model versions the finished results were made with (blocks and spheres differ).
    let mut versions: Vec<&str> = groups.iter().flat_map(|g| &g.replicas).map(|r| r.result.version.as_str()).collect();
    versions.sort_unstable();
    versions.dedup();
    let versions = if versions.is_empty() { packing_core::MODEL_VERSION.to_string() } else { versions.join("`, `") };
    let blocks = groups.iter().any(GroupData::has_blocks);

    let mut out = String::new();
    let w = &mut out;
    let _ = writeln!(w, "# Report: sweep `{}`\n", plan.name);
    let _ = writeln!(
        w,
        "Realizations: {} done, {} pending, {} stale, {} failed (of {} planned, in {} groups); model `{}`. \
         Only finished realizations enter. Remake with `sweep report {}`.\n",
        counts.done,
        counts.pending,
        counts.stale,
        counts.failed,
        plan.realizations.len(),
        groups.len(),
        versions,
        dir.display()
    );
    let unfinished: Vec<&str> = groups.iter().filter(|g| !g.is_finished()).map(|g| g.first.group.as_str()).collect();
    let _ = write!(w, "{}", unfinished_text(&unfinished));
    let mut differing: Vec<String> = groups.iter().filter(|g| g.is_finished()).flat_map(non_paper).collect();
    differing.sort();
    differing.dedup();
    if differing.is_empty() {
        let _ = writeln!(
            w,
            "Every group runs with the paper's settings (SPEC), so the comparison with the paper is a reproduction test.\n"
        );
    } else {
        let _ = writeln!(
            w,
            "**Not the paper's settings**: {}. The differences to the paper below are then no test of the model.\n",
            differing.join(", ")
        );
    }
    let _ = write!(w, "{}", combinations_text(plan));
    let _ = writeln!(
        w,
        "Ours: mean ± sem (standard error of the mean) over the n finished replicas of each group \
         (no ± for n = 1). The paper's values are single realizations with about ±1 point of scatter \
         of their own. Packing fractions and densities count touched voxels (SPEC R11), in percent.\n"
    );
    for n in &notes {
        let _ = writeln!(w, "Note: {n}.\n");
    }

    if blocks {
        let _ = writeln!(
            w,
            "## Table 3: packing fraction\n\nφ (%) per group; `summary.csv` columns `phi_touched_mean`, `phi_touched_sem` \
             (fractions there, × 100 here).\n"
        );
        let _ = writeln!(w, "{}", tables::table3(&summary, &paper, &spheres));
        if summary.iter().any(|r| r.get("group").is_some_and(|g| g == "granular-IV-press")) {
            let _ = writeln!(
                w,
                "granular IV press: the paper's text gives φ = 42.2% for it as the mean of five realizations, \
                 the one average it reports; its Table 3 (above) has 41.3%.\n"
            );
        }
        let _ = writeln!(
            w,
            "## Table 4: blocks and density per type\n\nBlocks and touched density (%) of each type (class 0 large, 1 \
             small, when a powder has two and class 0 is the larger; any other lists each by its index); `summary.csv` columns \
             `count_<class>_*`, `density_touched_<class>_*` (monomodal powders: `count_total_*`, `phi_touched_*`, \
             one row: large for granular and small for fine, as the paper lists them, all for a custom one; densities are \
             fractions there, × 100 here).\n"
        );
        let default_domain = packing_core::ModelParams::default().domain;
        let other_domain: Vec<String> = groups
            .iter()
            .filter(|g| g.is_finished() && g.has_blocks() && g.first.spec.params.domain != default_domain)
            .map(|g| g.first.group.clone())
            .collect();
        let _ = writeln!(w, "{}", tables::table4(&summary, &paper, &names, &spheres, &other_domain));
        if !other_domain.is_empty() {
            let _ = writeln!(
                w,
                "The paper's block counts are those of its domain, L = 1, and grow as L³: the groups on another \
                 domain ({}) are compared by density only.\n",
                other_domain.join(", ")
            );
        }
        let _ = writeln!(
            w,
            "## Table 5: orientation differences\n\n⟨Δθ⟩ over all pairs of blocks (rad) and its variance (rad²), SPEC R14; \
             `orientation_summary.csv`. For angles uniform on a width w: ⟨Δθ⟩ = w/3, variance w²/18 \
             (θz on [−π/4, π/4]: 0.5236 and 0.1371). Angles whose range is zero in a case are left out \
             (0 by construction, and 0 in the paper).\n"
        );
        let zero_range: HashMap<String, Vec<&str>> = groups
            .iter()
            .map(|g| {
                let a = g.first.spec.case.ranges;
                let zero = [("z", a.theta_z), ("x", a.theta_x), ("y", a.theta_y)].into_iter().filter(|x| x.1 == 0.0).map(|x| x.0);
                (g.first.group.clone(), zero.collect())
            })
            .collect();
        let table5 = tables::table5(&orientation, &paper, &zero_range, &spheres);
        if table5.lines().count() <= 2 {
            let _ = writeln!(w, "Every block group here has aligned angles only (⟨Δθ⟩ = 0, as in the paper).\n");
        } else {
            let _ = writeln!(w, "{table5}");
        }
    } else {
        let _ = writeln!(w, "## Tables 3–5: block fillers\n\nThis folder has no finished results with block fillers.\n");
    }
    let _ = writeln!(w, "## Table 6: spherical fillers\n\nφ (%) of sphere packings (SPEC R17); `summary.csv`.\n");
    let mut rules: Vec<DiameterRule> =
        plan.realizations.iter().filter(|r| r.shape == crate::spec::Shape::Spheres).map(|r| r.diameter).collect();
    rules.dedup();
    for rule in rules {
        let _ = writeln!(
            w,
            "Sphere sizes: {}.\n",
            match rule {
                DiameterRule::Floor =>
                    "`n = floor(X)` as for a block's side (R3, the SPEC's reading of R17), so a \
                                        class's mean diameter is about `l − r/2` for its longest mean side `l`",
                DiameterRule::Round =>
                    "`n = round(X)` (`[spheres] diameter = \"round\"`), so a class's mean diameter \
                                        is about its longest mean side `l`, as the paper's Table 6 caption says",
            }
        );
    }
    // Without spheres, the paper's values are shown for reference when some group has one
    // of the paper's powders (a user's own powders alone got ten rows of the paper's only).
    let papers_powder = |g: &&GroupData| {
        let powder = &g.first.spec.powder;
        packing_core::Powder::builtin(&powder.name).as_ref() == Some(powder)
    };
    if spheres.is_empty() && !groups.iter().filter(|g| g.is_finished()).any(|g| papers_powder(&g)) {
        let _ =
            writeln!(w, "This folder has no results with spherical fillers (`sweeps/paper-table6.toml` makes the paper's).\n");
    } else if spheres.is_empty() && paper.table6_order.is_empty() {
        // Nor the paper's Table 6 to show in their place (its file is missing: a note above).
        let _ = writeln!(
            w,
            "This folder has no results with spherical fillers (`sweeps/paper-table6.toml` makes the paper's), \
             and the paper's Table 6 is not available.\n"
        );
    } else {
        if spheres.is_empty() {
            let _ = writeln!(w, "This folder has no results with spherical fillers; the paper's values for reference:\n");
        }
        let _ = writeln!(w, "{}", tables::table6(&summary, &paper, &spheres));
    }

    let _ = writeln!(
        w,
        "## Kinetics exponent γ\n\nγ of φ ~ t^γ (SPEC R16), least squares in log-log over the first class's \
         trials (from the first φ > 0 to the end of the first class: the large fillers of a bimodal powder, the \
         first of the two equal classes, nearly all fillers, of a monomodal one); \
         `kinetics_summary.csv`; γ mean ± sem, R² mean over replicas, and the trials fitted (from the \
         smallest of any replica's fit to the largest); n counts the replicas with a fit against trials. Against trials the value is deterministic. \
         The local slope falls from about 1 in the first decades to nearly 0 at the end of a class, so one \
         power law is a rough description (R² well below 1): γ depends on the range fitted (the library's \
         `fit_kinetics` takes any range of trials). Against wall time, γ varies with the machine and has no physical \
         meaning here: the clock starts with the set-up before the first trial, and the fast engine (the \
         default) rejects late trials in batches, so late trials cost less time than early ones.\n"
    );
    let _ = writeln!(
        w,
        "| group | n | γ (trials) | R² (trials) | trials fitted | γ (time) | R² (time) |\n\
         | --- | --- | --- | --- | --- | --- | --- |"
    );
    for (g, a) in groups.iter().zip(analyses).filter(|(g, _)| g.is_finished()) {
        let [t, s] = &a.fits;
        let _ = writeln!(
            w,
            "| {} | {} | {} | {} | {} | {} | {} |",
            g.first.group,
            t.gamma.map_or(0, |s| s.n),
            tables::pm(t.gamma.map(|s| s.mean), t.gamma.and_then(|s| s.sem), 1.0, 3),
            tables::pm(t.r_squared.map(|s| s.mean), None, 1.0, 3),
            t.range().map_or("—".to_string(), |(lo, hi)| format!("{lo:.0} to {hi:.0}")),
            tables::pm(s.gamma.map(|s| s.mean), s.gamma.and_then(|s| s.sem), 1.0, 3),
            tables::pm(s.r_squared.map(|s| s.mean), None, 1.0, 3),
        );
    }
    let _ = writeln!(w);

    let _ = writeln!(
        w,
        "## Figures\n\nNumbered as the SPEC numbers the paper's figures (Fig. 4 the sections … Fig. 9 the \
         orientational correlations); the paper's LaTeX source numbers each one lower (Fig. 3 the \
         sections … Fig. 8 the correlations).\n"
    );
    let mut figs: Vec<Figure> = Vec::new();
    figs.extend(figures::slices::draw(dir, groups, &plan.axis_keys)?);
    figs.extend(figures::view3d::draw(dir, groups)?);
    figs.extend(figures::fraction::draw(dir, &summary, &spheres, &plan.axis_keys)?);
    figs.extend(figures::kinetics::draw(dir, groups, analyses, &plan.axis_keys)?);
    let (rdfs, without_rdf) = figures::functions::draw_rdf(dir, groups, analyses, &plan.axis_keys)?;
    figs.extend(rdfs);
    let (correlations, without) = figures::functions::draw_correlation(dir, groups, analyses, &plan.axis_keys)?;
    figs.extend(correlations);
    figures::remove_stale(dir, &figs)?;
    if figs.is_empty() {
        let _ = writeln!(w, "No figures: no finished group has what they show.\n");
    }
    for f in &figs {
        let _ = writeln!(w, "### {}\n\n![{}]({})\n\n{}\n", f.title, f.title, f.file, f.caption);
    }
    if !without_rdf.is_empty() {
        let _ = writeln!(
            w,
            "No Fig. 8 for {}: no replica has two fillers, so no pairs (`rdf_summary.csv` has no rows of them).\n",
            without_rdf.join(", ")
        );
    }
    if !without.is_empty() {
        let _ = writeln!(
            w,
            "No Fig. 9 for {}: no replica has two blocks of those R15 takes (`correlation_summary.csv` has no rows of \
             them).\n",
            without.join(", ")
        );
    }
    let _ = writeln!(
        w,
        "## Files\n\n`summary.csv` (φ, counts, densities, trials per group), `paper_comparison.csv`, `timing.csv` \
         (from `sweep aggregate`); `rdf_summary.csv`, `correlation_summary.csv`, `orientation_summary.csv`, \
         `kinetics_summary.csv` (from this report: per shell, angle or fit axis, over replicas).{}",
        header_only_note(dir, &orientation, blocks)?
    );
    Ok(out)
}

/// For the Files section: which of the blocks' analysis summaries (R14, R15) hold their
/// header line alone, as they do for a folder of spheres only. They are written all the same,
/// so that every report folder has the same files.
fn header_only_note(dir: &Path, orientation: &tables::Rows, blocks: bool) -> anyhow::Result<String> {
    let correlation = tables::read_rows(&dir.join("correlation_summary.csv"))?;
    let empty: Vec<&str> =
        [("correlation_summary.csv", correlation.is_empty()), ("orientation_summary.csv", orientation.is_empty())]
            .into_iter()
            .filter_map(|(f, e)| e.then_some(f))
            .collect();
    if empty.is_empty() {
        return Ok(String::new());
    }
    let files = empty.iter().map(|f| format!("`{f}`")).collect::<Vec<_>>().join(" and ");
    let holds = if empty.len() == 1 { "holds its header line" } else { "hold their header lines" };
    let why = if blocks {
        "no finished block group has these analyses"
    } else {
        "this folder has no finished results with block fillers, and spheres have no orientation (R14, R15)"
    };
    Ok(format!(" Here {files} {holds} only: {why}."))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unfinished_groups_are_named_up_to_the_cap_then_counted() {
        assert_eq!(unfinished_text(&[]), "");
        let one = unfinished_text(&["fine-I-std"]);
        assert!(one.ends_with("lists each realization's status): `fine-I-std`.\n\n"), "{one}");
        let names: Vec<String> = (0..MAX_UNFINISHED_NAMED + 3).map(|k| format!("g{k:02}")).collect();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        let many = unfinished_text(&names);
        let last = format!("`g{:02}`", MAX_UNFINISHED_NAMED - 1);
        assert!(many.contains(&format!("{last} and 3 more.")), "{many}");
        assert!(!many.contains(&format!("`g{MAX_UNFINISHED_NAMED:02}`")), "{many}");
    }
}
