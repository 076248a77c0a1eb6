//! The analyses of SPEC R13–R16 run on every finished replica (from its `blocks.csv` or
//! `spheres.csv` and its `result.json`) and summarised over the replicas of each group,
//! written next to `summary.csv`:
//!
//! - `rdf_summary.csv`: `g, g_ll, g_ls, g_ss` (R13; and `g_<a>_<b>` of further classes) per
//!   shell, mean ± sem over replicas, of the blocks' centres of mass, or of the spheres'
//!   centres (R17);
//! - `correlation_summary.csv` (blocks): `g, g_z, g_x, g_y, g_u` (R15) per shell, mean ± sem;
//! - `orientation_summary.csv` (blocks): per angle `z, x, y` the R14 `<Δθ>` and variance
//!   (Table 5), and for `z, x, y, u` the mean over the shells of the R15 function (the
//!   paper's red line), each mean ± sem over replicas;
//! - `kinetics_summary.csv`: the exponent `γ` of `φ ~ t^γ` (R16) against trials and against
//!   wall time, mean ± sem, min and max over replicas, with the mean `R²` and the range fitted
//!   (`fit_t_min`, `fit_t_max`: the smallest and largest `t` of any replica's fit, in trials or
//!   in seconds, and `fit_points_mean`, the mean number of samples fitted); blocks and spheres.
//!
//! Settings are the sweep's `[analysis]` shell width `Δr`, cutoff `r_max` and width `Γ`
//! (the paper's `5/256`, `L/2` and `1e-4` by default, as the per-realization files), and the
//! fit over the first class ([`FitRange::FirstClass`]). The RDF uses the SPEC's
//! `ρ₂ = N₂ / V` (see [`packing_core::analysis::rdf`]); a replica of fewer than two blocks
//! (spheres) counts no pairs and has no `g`, as a partial without pairs is absent (its own
//! `rdf.csv` has the library's zeros). R15 takes the blocks of the sweep's
//! `correlation_class`, as each replica's `correlation.csv` does: by default the paper's, which
//! omits the small blocks of `bimodal1` (class 0 only) and uses all blocks of every other
//! powder. Table 5 (R14) always uses all blocks. Mean, sem: [`Stats`] (sample std over `√n`;
//! empty sem for one replica). Rows come in plan order of groups, then function, then shell
//! outward, and the sums run over replicas in replica order, so the same results give the same
//! bytes — except the wall-time fit, which is as variable as the clock.

use super::data::{GroupData, Replica};
use crate::aggregate::{identity, num, write_csv, Stats, Table};
use crate::plan::Plan;
use packing_core::analysis::{fit_kinetics, Correlation, FitAxis, FitRange, OrientationStats, PowerLawFit, Rdf, Shells};
use packing_core::{Orientation, PeriodicBox};
use rayon::prelude::*;
use std::path::Path;

/// Names of the orientational correlation functions, in file order.
pub const CORR_FUNCTIONS: [&str; 5] = ["g", "g_z", "g_x", "g_y", "g_u"];

/// One function of `r` summarised over replicas.
pub struct Curve {
    /// Function name (`g_ll`, `g_z`, `g_0_2`, …).
    pub name: String,
    /// Shell midpoints.
    pub r_mid: Vec<f64>,
    /// The outer edge of the last shell (`L/2`, or the sweep's `r_max`).
    pub r_max: f64,
    /// Per shell, the statistics over the replicas that have the function.
    pub bins: Vec<Option<Stats>>,
}

impl Curve {
    /// Whether any replica had the function.
    pub fn present(&self) -> bool {
        self.bins.iter().any(Option::is_some)
    }
}

/// R14 statistics of one angle (`z`, `x`, `y`) over replicas.
pub struct AngleSummary {
    /// `<Δθ>` (radians).
    pub mean_abs_delta: Option<Stats>,
    /// `<Δθ²> − <Δθ>²` (radians²).
    pub variance: Option<Stats>,
}

/// R16 fits of one axis over replicas.
pub struct FitSummary {
    /// What `φ` is fitted against.
    pub axis: FitAxis,
    /// Each replica's fit (`None` where it could not be fitted), replica order.
    pub fits: Vec<Option<PowerLawFit>>,
    /// `γ` over the replicas with a fit.
    pub gamma: Option<Stats>,
    /// `R²` over the replicas with a fit.
    pub r_squared: Option<Stats>,
}

impl FitSummary {
    /// The fitted range over all replicas: the smallest `t_min` and the largest `t_max`.
    pub fn range(&self) -> Option<(f64, f64)> {
        let fits = self.fits.iter().flatten();
        let lo = fits.clone().map(|f| f.t_min).reduce(f64::min)?;
        Some((lo, fits.map(|f| f.t_max).fold(lo, f64::max)))
    }

    /// The mean number of points fitted.
    pub fn points(&self) -> Option<f64> {
        let n: Vec<f64> = self.fits.iter().flatten().map(|f| f.points as f64).collect();
        (!n.is_empty()).then(|| n.iter().sum::<f64>() / n.len() as f64)
    }
}

/// Everything the report shows about one group's analyses.
pub struct GroupAnalysis {
    /// R13 curves: `g`, `g_ll`, `g_ls`, `g_ss`, then for three or more classes `g_<a>_<b>`
    /// for the pairs with a class from 2 on (the columns of `rdf.csv`).
    pub rdf: Vec<Curve>,
    /// R15 curves, in [`CORR_FUNCTIONS`] order.
    pub corr: Vec<Curve>,
    /// The class R15 was restricted to.
    pub corr_class: Option<u32>,
    /// Means over the shells of the R15 functions, in [`CORR_FUNCTIONS`] order.
    pub corr_means: Vec<Option<Stats>>,
    /// R14, angles `z, x, y`.
    pub angles: Vec<AngleSummary>,
    /// R16 against trials, then against time.
    pub fits: [FitSummary; 2],
}

/// The class R15 is restricted to for a powder (the paper omits bimodal1's small blocks).
pub fn correlation_class(powder: &str) -> Option<u32> {
    (powder == "bimodal1").then_some(0)
}

struct ReplicaAnalysis {
    rdf: Rdf,
    corr: Correlation,
    orientation: Option<OrientationStats>,
}

/// R13 to R15 of one replica: of its blocks, or R13 alone of its spheres' centres (R17; no
/// orientations, so an empty R15 and no R14).
fn analyse(rep: &Replica, shells: Shells, width: f64, corr_class: Option<u32>) -> ReplicaAnalysis {
    let domain = PeriodicBox::new(rep.result.domain);
    let (centres, types, orientations): (Vec<[f64; 3]>, Vec<u32>, Vec<Orientation>) = if rep.shape == "blocks" {
        let centres = rep.blocks.iter().map(|b| [b.cx, b.cy, b.cz]).collect();
        (centres, rep.blocks.iter().map(|b| b.class).collect(), rep.blocks.iter().map(|b| b.block().orientation).collect())
    } else {
        (rep.spheres.iter().map(|s| [s.x, s.y, s.z]).collect(), rep.spheres.iter().map(|s| s.class).collect(), Vec::new())
    };
    let rdf = Rdf::compute_in(&centres, &types, &domain, shells);
    let (cc, co): (Vec<[f64; 3]>, Vec<Orientation>) = centres
        .iter()
        .zip(&orientations)
        .zip(&types)
        .filter(|(_, &t)| corr_class.is_none_or(|c| t == c))
        .map(|((c, o), _)| (*c, *o))
        .unzip();
    let corr = Correlation::compute_in(&cc, &co, &domain, shells, width, corr_class);
    ReplicaAnalysis { rdf, corr, orientation: OrientationStats::compute(&orientations) }
}

fn curve(name: String, shells: &Shells, per_replica: &[Option<&[f64]>]) -> Curve {
    let bins = shells.count();
    let r_mid = (0..bins).map(|k| 0.5 * (shells.r_lo(k) + shells.r_hi(k))).collect();
    let bins = (0..bins)
        .map(|k| {
            let xs: Vec<f64> = per_replica.iter().flatten().map(|v| v[k]).collect();
            Stats::of(&xs)
        })
        .collect();
    Curve { name, r_mid, r_max: shells.r_max, bins }
}

fn fit_summary(group: &GroupData, axis: FitAxis) -> FitSummary {
    let fits: Vec<Option<PowerLawFit>> = group
        .replicas
        .iter()
        .map(|r| fit_kinetics(&r.result.kinetics, axis, FitRange::FirstClass, r.result.trials_per_class.first().copied()))
        .collect();
    let gamma: Vec<f64> = fits.iter().flatten().map(|f| f.gamma).collect();
    let r2: Vec<f64> = fits.iter().flatten().map(|f| f.r_squared).collect();
    FitSummary { axis, gamma: Stats::of(&gamma), r_squared: Stats::of(&r2), fits }
}

impl GroupAnalysis {
    /// Runs the analyses on every replica of `group` and summarises them.
    pub fn of(group: &GroupData) -> GroupAnalysis {
        let params = &group.first.analysis.params;
        // The sweep's `correlation_class`, resolved for the powder as each replica's
        // correlation.csv (by default the paper's: class 0 of bimodal1, all blocks otherwise).
        let corr_class = params.correlation_class;
        let shells = params.shells(group.first.spec.params.domain);
        // Blocks, or the centres of spheres (R13 only); an empty point set has no RDF.
        // The replicas on all cores; `collect` keeps their order, so the sums below run in
        // replica order whatever the threads.
        let each: Vec<ReplicaAnalysis> = group
            .replicas
            .par_iter()
            .filter(|r| !r.blocks.is_empty() || !r.spheres.is_empty())
            .map(|r| analyse(r, shells, params.lorentz_width, corr_class))
            .collect();
        // `g`, the partials of classes 0 and 1, then those with a class from 2 on (a powder
        // of three or more classes: `g_<a>_<b>`, as in `rdf.csv`).
        let classes = group.first.spec.powder.classes.len() as u32;
        let pairs = [None, Some((0, 0)), Some((0, 1)), Some((1, 1))]
            .into_iter()
            .chain((0..classes).flat_map(|a| (a.max(2)..classes).map(move |b| Some((a, b)))));
        let rdf = pairs
            .map(|pair| {
                let v: Vec<Option<&[f64]>> = each
                    .iter()
                    .map(|a| match pair {
                        // A replica of one block has no pairs: no `g` (the library gives zeros), as
                        // a partial without pairs is absent.
                        None => (a.rdf.counts.iter().sum::<usize>() >= 2).then_some(a.rdf.g.as_slice()),
                        Some((x, y)) => a.rdf.partial(x, y),
                    })
                    .collect();
                let name = pair.map_or("g".to_string(), |(x, y)| packing_core::analysis::export::partial_name(x, y));
                curve(name, &shells, &v)
            })
            .collect();
        let pick = |c: &Correlation, k: usize| -> Vec<f64> { [&c.g, &c.g_z, &c.g_x, &c.g_y, &c.g_u][k].clone() };
        let with_pairs: Vec<&ReplicaAnalysis> = each.iter().filter(|a| a.corr.blocks >= 2).collect();
        let corr = CORR_FUNCTIONS
            .iter()
            .enumerate()
            .map(|(k, &name)| {
                let owned: Vec<Vec<f64>> = with_pairs.iter().map(|a| pick(&a.corr, k)).collect();
                let v: Vec<Option<&[f64]>> = owned.iter().map(|x| Some(x.as_slice())).collect();
                curve(name.to_string(), &shells, &v)
            })
            .collect();
        let corr_means = (0..CORR_FUNCTIONS.len())
            .map(|k| {
                let xs: Vec<f64> = with_pairs
                    .iter()
                    .map(|a| {
                        let m = a.corr.means();
                        [m.g, m.g_z, m.g_x, m.g_y, m.g_u][k]
                    })
                    .collect();
                Stats::of(&xs)
            })
            .collect();
        let angles = (0..3)
            .map(|k| {
                let of = |f: fn(&packing_core::analysis::AngleStats) -> f64| {
                    let xs: Vec<f64> =
                        each.iter().filter_map(|a| a.orientation.as_ref()).map(|o| f([&o.z, &o.x, &o.y][k])).collect();
                    Stats::of(&xs)
                };
                AngleSummary { mean_abs_delta: of(|s| s.mean_abs_delta), variance: of(|s| s.variance) }
            })
            .collect();
        let fits = [fit_summary(group, FitAxis::Trials), fit_summary(group, FitAxis::Time)];
        GroupAnalysis { rdf, corr, corr_class, corr_means, angles, fits }
    }
}

fn stat_cells(s: Option<Stats>) -> [String; 2] {
    [num(s.map(|s| s.mean)), num(s.and_then(|s| s.sem))]
}

/// Writes the four summary files into `root`.
pub fn write(root: &Path, plan: &Plan, groups: &[GroupData], analyses: &[GroupAnalysis]) -> anyhow::Result<()> {
    let (id_header, _) = identity(plan, &plan.realizations[0]);
    let header = |extra: &[&str]| -> Vec<String> {
        let mut h = id_header.clone();
        h.extend(extra.iter().map(|s| s.to_string()));
        h
    };
    let mut rdf = Table { header: header(&["function", "shell", "r_mid", "n", "mean", "sem"]), rows: Vec::new() };
    let mut corr = Table { header: header(&["class", "function", "shell", "r_mid", "n", "mean", "sem"]), rows: Vec::new() };
    let mut orient = Table {
        header: header(&[
            "angle",
            "n",
            "mean_abs_delta_mean",
            "mean_abs_delta_sem",
            "variance_mean",
            "variance_sem",
            "corr_mean_mean",
            "corr_mean_sem",
        ]),
        rows: Vec::new(),
    };
    let mut kin = Table {
        header: header(&[
            "axis",
            "n",
            "gamma_mean",
            "gamma_sem",
            "gamma_min",
            "gamma_max",
            "r_squared_mean",
            "fit_t_min",
            "fit_t_max",
            "fit_points_mean",
        ]),
        rows: Vec::new(),
    };
    // R13 of every finished group (the centres of spheres too); R14 and R15 of the blocks.
    for (g, a) in groups.iter().zip(analyses).filter(|(g, _)| g.is_finished()) {
        let (_, id) = identity(plan, g.first);
        let class = a.corr_class.map(|c| c.to_string()).unwrap_or_default();
        let both = [(&mut rdf, &a.rdf, None), (&mut corr, &a.corr, Some(&class))];
        for (table, curves, lead) in both.into_iter().take(if g.has_blocks() { 2 } else { 1 }) {
            for c in curves.iter().filter(|c| c.present()) {
                for (k, s) in c.bins.iter().enumerate() {
                    let mut row = id.clone();
                    row.extend(lead.cloned());
                    row.extend([c.name.to_string(), k.to_string(), num(Some(c.r_mid[k]))]);
                    row.push(s.map(|s| s.n).unwrap_or(0).to_string());
                    row.extend(stat_cells(*s));
                    table.rows.push(row);
                }
            }
        }
        if !g.has_blocks() {
            continue;
        }
        for (k, angle) in ["z", "x", "y", "u"].iter().enumerate() {
            let stats = a.angles.get(k);
            let n = stats.and_then(|s| s.mean_abs_delta).map(|s| s.n).or(a.corr_means[k + 1].map(|s| s.n)).unwrap_or(0);
            let mut row = id.clone();
            row.extend([angle.to_string(), n.to_string()]);
            row.extend(stat_cells(stats.and_then(|s| s.mean_abs_delta)));
            row.extend(stat_cells(stats.and_then(|s| s.variance)));
            row.extend(stat_cells(a.corr_means[k + 1]));
            orient.rows.push(row);
        }
    }
    // The kinetics of every finished group, spheres too.
    for (g, a) in groups.iter().zip(analyses).filter(|(g, _)| g.is_finished()) {
        let (_, id) = identity(plan, g.first);
        for f in &a.fits {
            let mut row = id.clone();
            let axis = match f.axis {
                FitAxis::Trials => "trials",
                FitAxis::Time => "time",
            };
            row.extend([axis.to_string(), f.gamma.map(|s| s.n).unwrap_or(0).to_string()]);
            row.extend(stat_cells(f.gamma));
            row.extend([num(f.gamma.map(|s| s.min)), num(f.gamma.map(|s| s.max)), num(f.r_squared.map(|s| s.mean))]);
            let range = f.range();
            row.extend([num(range.map(|r| r.0)), num(range.map(|r| r.1)), num(f.points())]);
            kin.rows.push(row);
        }
    }
    write_csv(&root.join("rdf_summary.csv"), rdf)?;
    write_csv(&root.join("correlation_summary.csv"), corr)?;
    write_csv(&root.join("orientation_summary.csv"), orient)?;
    write_csv(&root.join("kinetics_summary.csv"), kin)?;
    Ok(())
}
