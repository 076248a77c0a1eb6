//! The analyses of a real packing and their per-realization CSV files against their
//! definitions, computed here by brute force over every pair (SPEC R13–R16): each column of
//! `rdf.csv`, `correlation.csv` and `orientation.csv` by its name, the R14 statistics of each
//! angle over every block, the R15 means as plain means over the shells, and the R16 fits as
//! a least-squares line through the first class's samples. The other tests check the pair
//! loops and the formulas; these check that each number lands in its own column, angle and
//! class (mutants swapping `x` for `y`, `g_ls` for `g_ss` or `g` for `g_u` passed them).

use packing_core::analysis::correlation::{angle_between, lorentz_weight};
use packing_core::analysis::{
    export, Analysis, AnalysisParams, AngleStats, Correlation, FitAxis, FitRange, KineticsFits, OrientationStats, Shells,
    PAPER_LORENTZ_WIDTH, PAPER_SHELL_WIDTH,
};
use packing_core::kinetics::KineticsPoint;
use packing_core::random::{stream, unit};
use packing_core::{run, Case, ModelParams, Orientation, Packing, Powder, RunSpec, Silent};
use std::collections::HashMap;

type Row = HashMap<String, String>;

/// A small bimodal1 packing with every angle random (case VI): two classes of different
/// counts, and `θx`, `θy` both drawn on `[-π/36, π/36]` but independently.
fn packing() -> Packing {
    let spec = RunSpec {
        params: ModelParams { fail_limit: 2_000, ..ModelParams::default() },
        powder: Powder::builtin("bimodal1").unwrap(),
        case: Case::builtin("VI").unwrap(),
    };
    let p = run(&spec, 11, &mut Silent).unwrap();
    let counts = p.counts();
    assert!(counts[0] >= 20 && counts[1] >= 20 && counts[0] != counts[1], "{counts:?}");
    p
}

fn rows(write: impl FnOnce(&mut Vec<u8>)) -> Vec<Row> {
    let mut bytes = Vec::new();
    write(&mut bytes);
    let mut r = csv::Reader::from_reader(bytes.as_slice());
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records().map(|rec| header.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect()).collect()
}

fn cell(row: &Row, col: &str) -> f64 {
    row[col].parse().unwrap_or_else(|_| panic!("{col}: not a number: {:?}", row[col]))
}

fn close(got: f64, want: f64, what: &str) {
    assert!((got - want).abs() <= 1e-10 * want.abs() + 1e-300, "{what}: {got} against the definition {want}");
}

/// Per shell, by brute force over the pairs `i < j` of `blocks` (their centres of mass): the
/// pairs of each pair of classes `(a, b)`, `a <= b`, and the Lorentzian weight sums of
/// `θz, θx, θy, u`.
struct Brute {
    pairs: HashMap<(u32, u32), Vec<f64>>,
    weights: Vec<[f64; 4]>,
}

fn brute(p: &Packing, class: Option<u32>, shells: &Shells) -> Brute {
    let (domain, r) = (p.domain(), p.spec.params.radius);
    let blocks: Vec<_> = p.blocks.iter().filter(|b| class.is_none_or(|c| b.class == c)).collect();
    let centres: Vec<[f64; 3]> = blocks.iter().map(|b| b.centre_of_mass(r, &domain)).collect();
    let mut pairs: HashMap<(u32, u32), Vec<f64>> = HashMap::new();
    let mut weights = vec![[0.0; 4]; shells.count()];
    for i in 0..blocks.len() {
        for j in i + 1..blocks.len() {
            let d = domain.distance(centres[i], centres[j]);
            if d >= shells.r_max {
                continue;
            }
            // The shell by its definition `[k Δr, (k + 1) Δr)`, the last one cut at r_max.
            let k = ((d / shells.dr).floor() as usize).min(shells.count() - 1);
            let (a, b) = (blocks[i].class.min(blocks[j].class), blocks[i].class.max(blocks[j].class));
            pairs.entry((a, b)).or_insert_with(|| vec![0.0; shells.count()])[k] += 1.0;
            let (oi, oj) = (blocks[i].orientation, blocks[j].orientation);
            let w = |delta: f64| lorentz_weight(delta, PAPER_LORENTZ_WIDTH);
            let sums = &mut weights[k];
            sums[0] += w(oi.theta_z - oj.theta_z);
            sums[1] += w(oi.theta_x - oj.theta_x);
            sums[2] += w(oi.theta_y - oj.theta_y);
            sums[3] += w(angle_between(oi.axis_u(), oj.axis_u()));
        }
    }
    Brute { pairs, weights }
}

/// `V C / (P V_shell)` per shell, with the exact shell volume `(4π/3)(r_hi³ − r_lo³)`.
fn normalised(c: &[f64], pairs: f64, shells: &Shells) -> Vec<f64> {
    (0..shells.count())
        .map(|k| {
            let (lo, hi) = (k as f64 * shells.dr, ((k + 1) as f64 * shells.dr).min(shells.r_max));
            c[k] / (pairs * 4.0 / 3.0 * std::f64::consts::PI * (hi.powi(3) - lo.powi(3)))
        })
        .collect()
}

/// `rdf.csv`: every column of every shell by its definition (R13, `ρ₂ = N₂ / V`, `N₂ − 1`
/// within one class).
#[test]
fn rdf_csv_columns_are_their_definitions() {
    let p = packing();
    let a = Analysis::of(&p, &AnalysisParams::default());
    let shells = Shells::new(PAPER_SHELL_WIDTH, 1.0);
    let b = brute(&p, None, &shells);
    let n = p.counts().iter().map(|&c| c as f64).collect::<Vec<_>>();
    let zero = vec![0.0; shells.count()];
    let of = |a: u32, c: u32| b.pairs.get(&(a, c)).unwrap_or(&zero).clone();
    let all: Vec<f64> = (0..shells.count()).map(|k| of(0, 0)[k] + of(0, 1)[k] + of(1, 1)[k]).collect();
    let total = n[0] + n[1];
    let expected = [
        ("g", normalised(&all, total * (total - 1.0) / 2.0, &shells)),
        ("g_ll", normalised(&of(0, 0), n[0] * (n[0] - 1.0) / 2.0, &shells)),
        ("g_ls", normalised(&of(0, 1), n[0] * n[1], &shells)),
        ("g_ss", normalised(&of(1, 1), n[1] * (n[1] - 1.0) / 2.0, &shells)),
    ];
    let table = rows(|v| export::write_rdf(&a.rdf, v).unwrap());
    assert_eq!(table.len(), 26);
    for (k, row) in table.iter().enumerate() {
        let (lo, hi) = (k as f64 * PAPER_SHELL_WIDTH, ((k + 1) as f64 * PAPER_SHELL_WIDTH).min(0.5));
        assert_eq!(row["shell"], k.to_string());
        close(cell(row, "r_lo"), lo, "r_lo");
        close(cell(row, "r_hi"), hi, "r_hi");
        close(cell(row, "r_mid"), 0.5 * (lo + hi), "r_mid");
        assert_eq!(cell(row, "pairs"), all[k], "shell {k}: pairs of all classes");
        for (name, g) in &expected {
            close(cell(row, name), g[k], &format!("shell {k}, {name}"));
        }
    }
    // The three partials differ, so a swapped column cannot pass.
    let at = |name: &str| table.iter().map(|r| cell(r, name)).collect::<Vec<_>>();
    assert!(at("g_ll") != at("g_ls") && at("g_ls") != at("g_ss") && at("g_ll") != at("g_ss"));
}

/// `correlation.csv` (R15 of class 0, as the paper's bimodal1) and `orientation.csv`: every
/// column by its definition, and the R14 statistics of every block (all classes) per angle.
#[test]
fn correlation_and_orientation_csv_columns_are_their_definitions() {
    let p = packing();
    let params = AnalysisParams { correlation_class: Some(0), ..AnalysisParams::default() };
    let a = Analysis::of(&p, &params);
    let shells = Shells::new(PAPER_SHELL_WIDTH, 1.0);
    let b = brute(&p, Some(0), &shells);
    let n = p.counts()[0] as f64;
    let pairs = n * (n - 1.0) / 2.0;
    let count = b.pairs[&(0, 0)].clone();
    let channel = |c: usize| b.weights.iter().map(|w| w[c]).collect::<Vec<f64>>();
    let expected = [
        ("g", normalised(&count, pairs, &shells)),
        ("g_z", normalised(&channel(0), pairs, &shells)),
        ("g_x", normalised(&channel(1), pairs, &shells)),
        ("g_y", normalised(&channel(2), pairs, &shells)),
        ("g_u", normalised(&channel(3), pairs, &shells)),
    ];
    assert_eq!(a.correlation.blocks, p.counts()[0]);
    let table = rows(|v| export::write_correlation(&a.correlation, v).unwrap());
    assert_eq!(table.len(), shells.count());
    for (k, row) in table.iter().enumerate() {
        assert_eq!(row["shell"], k.to_string());
        let (lo, hi) = (k as f64 * PAPER_SHELL_WIDTH, ((k + 1) as f64 * PAPER_SHELL_WIDTH).min(0.5));
        close(cell(row, "r_mid"), 0.5 * (lo + hi), "r_mid");
        for (name, g) in &expected {
            close(cell(row, name), g[k], &format!("shell {k}, {name}"));
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let means: HashMap<&str, f64> = expected.iter().map(|(name, g)| (*name, mean(g))).collect();
    // The four weighted functions differ from each other and from g.
    let distinct: Vec<u64> = means.values().map(|m| m.to_bits()).collect();
    assert!(distinct.iter().enumerate().all(|(i, x)| !distinct[..i].contains(x)), "{means:?}");

    // orientation.csv: R14 over every block of both classes, R15's means of class 0.
    let table = rows(|v| export::write_orientation(a.orientation.as_ref(), Some(&a.correlation), v).unwrap());
    type Angle = fn(&Orientation) -> f64;
    let angles: [(&str, Angle); 3] = [("z", |o| o.theta_z), ("x", |o| o.theta_x), ("y", |o| o.theta_y)];
    assert_eq!(table.iter().map(|r| r["angle"].as_str()).collect::<Vec<_>>(), ["z", "x", "y", "u"]);
    for (row, (angle, f)) in table.iter().zip(angles) {
        let values: Vec<f64> = p.blocks.iter().map(|b| f(&b.orientation)).collect();
        let (mut s1, mut s2) = (0.0, 0.0);
        for i in 0..values.len() {
            for j in i + 1..values.len() {
                s1 += (values[i] - values[j]).abs();
                s2 += (values[i] - values[j]).powi(2);
            }
        }
        let m = values.len() as f64 * (values.len() as f64 - 1.0) / 2.0;
        assert_eq!(cell(row, "pairs"), m, "{angle}");
        close(cell(row, "mean_abs_delta"), s1 / m, angle);
        close(cell(row, "mean_sq_delta"), s2 / m, angle);
        close(cell(row, "variance"), s2 / m - (s1 / m).powi(2), angle);
    }
    let (x, y) = (cell(&table[1], "mean_abs_delta"), cell(&table[2], "mean_abs_delta"));
    assert!(x != y, "θx and θy are drawn independently: {x} {y}");
    assert!(["pairs", "mean_abs_delta", "mean_sq_delta", "variance"].iter().all(|c| table[3][*c].is_empty()));
    for (row, name) in table.iter().zip(["g_z", "g_x", "g_y", "g_u"]) {
        close(cell(row, "corr_mean"), means[name], &format!("corr_mean of {}", row["angle"]));
        close(cell(row, "corr_mean_g"), means["g"], "corr_mean_g");
        assert_eq!(row["corr_class"], "0");
    }
}

/// R14 of each angle is that angle's statistics, for orientations whose three angles have
/// three different spreads; and a packing's are those of all its blocks, both classes.
#[test]
fn orientation_stats_take_each_angle_of_every_block() {
    let mut rng = stream(21);
    let o: Vec<Orientation> = (0..300)
        .map(|_| Orientation {
            theta_z: 0.7 * (unit(&mut rng) - 0.5),
            theta_x: 0.1 * (unit(&mut rng) - 0.5),
            theta_y: 0.3 * (unit(&mut rng) - 0.5),
        })
        .collect();
    let p = packing();
    let placed: Vec<Orientation> = p.blocks.iter().map(|b| b.orientation).collect();
    for (what, o, stats) in [("synthetic", &o, OrientationStats::compute(&o)), ("packing", &placed, OrientationStats::of(&p))] {
        let s = stats.unwrap();
        let of = |f: fn(&Orientation) -> f64| AngleStats::of_pairs(&o.iter().map(f).collect::<Vec<_>>()).unwrap();
        for (name, got, want) in [("z", s.z, of(|o| o.theta_z)), ("x", s.x, of(|o| o.theta_x)), ("y", s.y, of(|o| o.theta_y))] {
            assert_eq!(got.pairs, want.pairs, "{what} {name}");
            close(got.mean_abs_delta, want.mean_abs_delta, &format!("{what} {name}"));
            close(got.variance, want.variance, &format!("{what} {name}"));
        }
    }
}

/// R15's means over the shells are the plain means of each function over all its shells,
/// the narrower last one included, field by field.
#[test]
fn correlation_means_are_the_plain_means_of_each_function() {
    let mut rng = stream(22);
    let centres: Vec<[f64; 3]> = (0..600).map(|_| [0.0; 3].map(|_| unit(&mut rng))).collect();
    // Few distinct angles, so that every weighted function is far from zero and they differ.
    let few: Vec<Orientation> = (0..5)
        .map(|k| Orientation { theta_z: 0.1 * k as f64, theta_x: 0.02 * (k % 3) as f64, theta_y: 0.03 * (k % 2) as f64 })
        .collect();
    let o: Vec<Orientation> = (0..centres.len()).map(|i| few[(i * 7 + i / 3) % 5]).collect();
    let domain = packing_core::PeriodicBox::new(1.0);
    let c = Correlation::compute(&centres, &o, &domain, PAPER_SHELL_WIDTH, PAPER_LORENTZ_WIDTH, None);
    let m = c.means();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / 26.0;
    for (name, got, v) in
        [("g", m.g, &c.g), ("g_z", m.g_z, &c.g_z), ("g_x", m.g_x, &c.g_x), ("g_y", m.g_y, &c.g_y), ("g_u", m.g_u, &c.g_u)]
    {
        assert_eq!(v.len(), 26);
        close(got, mean(v), name);
    }
    let all = [m.g, m.g_z, m.g_x, m.g_y, m.g_u];
    assert!(all.iter().enumerate().all(|(i, x)| !all[..i].contains(x) && *x > 0.05), "{all:?}");
}

/// Least squares of `ln φ` on `ln t` by the textbook formulas: (slope, intercept, points).
fn line(pts: &[(f64, f64)]) -> (f64, f64, usize) {
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), &(t, phi)| (a + t.ln(), b + phi.ln()));
    let (sxx, sxy) = pts.iter().fold((0.0, 0.0), |(a, b), &(t, phi)| (a + t.ln() * t.ln(), b + t.ln() * phi.ln()));
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    (slope, (sy - slope * sx) / n, pts.len())
}

/// R16 of a packing: against trials and against time, over the samples from the first with
/// `φ > 0` to the end of the first class (`trials_per_class[0]`), not the whole record.
#[test]
fn kinetics_fits_of_a_packing_cover_the_first_class() {
    let p = packing();
    let fits = KineticsFits::of(&p, FitRange::FirstClass);
    assert_eq!(fits, Analysis::of(&p, &AnalysisParams::default()).kinetics);
    let end = p.stats.trials_per_class[0];
    assert!(end < p.stats.trials, "two classes of trials");
    let chosen: Vec<&KineticsPoint> = p.kinetics.points.iter().filter(|k| k.phi_nominal > 0.0 && k.trials <= end).collect();
    assert_eq!(chosen.last().unwrap().trials, end, "the record samples the end of the first class");
    for (axis, fit, t) in [
        (FitAxis::Trials, fits.trials.unwrap(), (|k: &KineticsPoint| k.trials as f64) as fn(&KineticsPoint) -> f64),
        (FitAxis::Time, fits.time.unwrap(), |k: &KineticsPoint| k.time_s),
    ] {
        let pts: Vec<(f64, f64)> = chosen.iter().map(|k| (t(k), k.phi_nominal)).filter(|&(t, _)| t > 0.0).collect();
        let (slope, intercept, n) = line(&pts);
        assert_eq!(fit.axis, axis);
        assert_eq!(fit.points, n, "{axis:?}");
        assert_eq!((fit.t_min, fit.t_max), (pts[0].0, pts[n - 1].0), "{axis:?}");
        assert!((fit.gamma - slope).abs() < 1e-9, "{axis:?}: γ {} against {slope}", fit.gamma);
        assert!((fit.prefactor.ln() - intercept).abs() < 1e-8, "{axis:?}: prefactor {}", fit.prefactor);
    }
}

/// R13's partial functions are absent only without pairs to count: two blocks of one class
/// make one pair (present), a single block none (absent); and every distance below `r_max`
/// is in a shell, the last one when `r_max` is a hair above a multiple of `Δr` (where
/// `d / Δr` reaches the shell count).
#[test]
fn partials_with_one_pair_and_the_last_shell() {
    use packing_core::analysis::Rdf;
    let domain = packing_core::PeriodicBox::new(1.0);
    let pts = [[0.1, 0.1, 0.1], [0.2, 0.1, 0.1], [0.6, 0.6, 0.6]];
    let rdf = Rdf::compute(&pts, &[0, 0, 1], &domain, PAPER_SHELL_WIDTH);
    let shells = Shells::new(PAPER_SHELL_WIDTH, 1.0);
    let k = shells.index(0.1).unwrap();
    let g_ll = rdf.g_ll().expect("two blocks of class 0: one pair");
    close(g_ll[k], 1.0 / shells.volume(k), "g_ll of one pair");
    assert!(rdf.g_ss().is_none(), "a single block of class 1 has no pair");
    assert!(rdf.g_ls().is_some());

    let hair = Shells::up_to(0.1, 0.5 + 1e-12);
    assert_eq!(hair.count(), 5);
    for d in [0.45, 0.5, 0.5 + 5e-13] {
        assert_eq!(hair.index(d), Some(4), "d = {d}: below r_max, so in the last shell");
    }
    assert_eq!(hair.index(0.5 + 1e-12), None);
}

/// `g_u` weighs the angle between the vectors `u` even when one component of `u` is the same
/// for every block: blocks rotated about z by `±a` only share `u_x = cos a`, and the angle
/// between two of them is `|Δθz|` (0 or `2a`), so `g_u = g_z`, about half of `g`.
#[test]
fn g_u_weighs_u_when_only_some_components_vary() {
    let mut rng = stream(23);
    let centres: Vec<[f64; 3]> = (0..500).map(|_| [0.0; 3].map(|_| unit(&mut rng))).collect();
    let o: Vec<Orientation> =
        (0..centres.len()).map(|i| Orientation { theta_z: if i % 2 == 0 { 0.3 } else { -0.3 }, ..Default::default() }).collect();
    let domain = packing_core::PeriodicBox::new(1.0);
    let c = Correlation::compute(&centres, &o, &domain, PAPER_SHELL_WIDTH, PAPER_LORENTZ_WIDTH, None);
    for k in 0..c.g.len() {
        close(c.g_u[k], c.g_z[k], &format!("shell {k}: g_u against g_z"));
        assert!(c.g_u[k] <= 0.75 * c.g[k], "shell {k}: g_u {} against g {}", c.g_u[k], c.g[k]);
    }
}

/// A flat record (every `φ` equal) fits `γ = 0` exactly, and its `R²` is 1 as documented
/// (no variance to explain, none left unexplained), not 0.
#[test]
fn a_flat_record_fits_gamma_zero_with_r_squared_one() {
    let fit = packing_core::analysis::fit_power_law(&[1.0, 10.0, 100.0], &[0.3; 3], FitAxis::Trials).unwrap();
    assert_eq!((fit.gamma, fit.r_squared, fit.points), (0.0, 1.0, 3));
    close(fit.prefactor, 0.3, "prefactor");
    // Seven points of 0.2: the mean of their logarithms, rounded, is an ulp off ln 0.2 (γ came
    // out −2e-32 and R² 1e-16, as for a custom powder whose first class is a single block).
    let xs: Vec<f64> = (0..7).map(|k| 10f64.powi(k)).collect();
    let fit = packing_core::analysis::fit_power_law(&xs, &[0.2; 7], FitAxis::Trials).unwrap();
    assert_eq!((fit.gamma, fit.r_squared, fit.points), (0.0, 1.0, 7));
    close(fit.prefactor, 0.2, "prefactor");
}

/// R16's record holds each trial count once: the end-of-class sample at a trial count the
/// schedule already sampled replaces that sample (a duplicate row would weigh the point
/// twice in the fit), and a packing's record is strictly increasing in trials.
#[test]
fn the_kinetics_record_holds_each_trial_count_once() {
    let start = std::time::Instant::now();
    let mut k = packing_core::kinetics::Kinetics::new();
    k.record_until(10, 3, 0.01, start);
    assert_eq!(k.points.last().map(|p| (p.trials, p.blocks)), Some((10, 3)));
    k.sample(10, 4, 0.02, start);
    let trials: Vec<u64> = k.points.iter().map(|p| p.trials).collect();
    assert!(trials.windows(2).all(|w| w[0] < w[1]), "{trials:?}");
    assert_eq!(k.points.last().map(|p| (p.trials, p.blocks, p.phi_nominal)), Some((10, 4, 0.02)));
    let p = packing();
    assert!(p.kinetics.points.windows(2).all(|w| w[0].trials < w[1].trials));
}
