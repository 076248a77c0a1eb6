//! The fast engine against the reference path (SPEC R7): the outcomes must have the same
//! distribution. For each preset, 24 seeds run with both engines (different random numbers
//! are used, so the realizations differ one by one); the means of the touched packing
//! fraction and of every class's block count must agree within 3 standard errors of their
//! difference, and a two-sample Kolmogorov-Smirnov test of the packing fractions must not
//! reject at the 1% level. The failure limit is reduced to keep the test quick; the engines
//! must agree at any limit.
//!
//! The fast engine's open list (kept once under 1/32 of the sieve's cells are open; the
//! doomed trials in between skipped by a geometric draw) is reached at these limits by fine I
//! std and bimodal1 II press, which assert that it decided some of their trials
//! (`RsaStats::open_list_trials`: 23 and 3 million of them over the 24 seeds when this was
//! written); bimodal3 VI std and granular IV press per_block never reach it.
//!
//! Its resolving power: with 24 seeds per engine the standard error of the difference of the
//! mean φ is about 0.1 point, so a bias of the fast engine below about 0.3 points (3 of them)
//! can pass; an audit's off-by-one in the skipped-trial count moved fine φ by 0.15 points and
//! passed here. Such biases are for the unit tests of each shortcut to catch (for that one,
//! `rsa::tests::skipped_trials_are_geometric`).

use packing_core::{run, Case, EngineKind, Fractions, ModelParams, Powder, RedrawRule, RunSpec, Silent, PRESS};

const SEEDS: u64 = 24;

struct Sample {
    phi: Vec<f64>,
    counts: Vec<Vec<f64>>,
    /// The trials the open list decided, over all seeds (`RsaStats::open_list_trials`).
    open_list_trials: u64,
}

fn sample(spec: &RunSpec, engine: EngineKind) -> Sample {
    let mut spec = spec.clone();
    spec.params.engine = engine;
    let seeds: Vec<u64> = (0..SEEDS).map(|s| 1000 + s).collect();
    // Two threads: the results do not depend on where a realization runs.
    let results: Vec<(f64, Vec<usize>, u64)> = std::thread::scope(|scope| {
        let handles: Vec<_> = seeds
            .chunks(SEEDS as usize / 2)
            .map(|chunk| {
                let spec = &spec;
                scope.spawn(move || {
                    chunk
                        .iter()
                        .map(|&seed| {
                            let p = run(spec, seed, &mut Silent).expect("valid preset");
                            (Fractions::of(&p).phi_touched, p.counts(), p.stats.open_list_trials)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().expect("no panic")).collect()
    });
    let classes = spec.powder.classes.len();
    Sample {
        phi: results.iter().map(|r| r.0).collect(),
        counts: (0..classes).map(|c| results.iter().map(|r| r.1[c] as f64).collect()).collect(),
        open_list_trials: results.iter().map(|r| r.2).sum(),
    }
}

fn mean_sem(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Two-sample Kolmogorov-Smirnov statistic `sup |F1 - F2|`.
fn ks_statistic(a: &[f64], b: &[f64]) -> f64 {
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d) = (0, 0, 0.0f64);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

/// Critical value of the two-sample KS statistic at the 1% level (asymptotic, c = 1.628).
fn ks_critical(n: usize, m: usize) -> f64 {
    1.628 * ((n + m) as f64 / (n * m) as f64).sqrt()
}

fn agree(name: &str, what: &str, a: &[f64], b: &[f64]) {
    let (ma, sa) = mean_sem(a);
    let (mb, sb) = mean_sem(b);
    let se = (sa * sa + sb * sb).sqrt();
    let z = if se > 0.0 {
        (ma - mb) / se
    } else if ma == mb {
        0.0
    } else {
        f64::INFINITY
    };
    eprintln!("{name} {what}: fast {ma:.5} ± {sa:.5}, reference {mb:.5} ± {sb:.5}, z = {z:.2}");
    assert!(z.abs() <= 3.0, "{name} {what}: fast {ma} ± {sa} against reference {mb} ± {sb} (z = {z:.2})");
}

/// Checks `spec`'s outcomes with both engines; `open_list`: the fast engine must reach its
/// open list (or this would not test it).
fn check(name: &str, spec: RunSpec, open_list: bool) {
    let fast = sample(&spec, EngineKind::Fast);
    let reference = sample(&spec, EngineKind::Reference);
    eprintln!("{name}: open-list trials: fast {}, reference {}", fast.open_list_trials, reference.open_list_trials);
    assert_eq!(reference.open_list_trials, 0, "{name}: the reference engine has no open list");
    if open_list {
        assert!(fast.open_list_trials > 0, "{name}: the fast engine's open list never ran, so this does not test it");
    }
    agree(name, "phi_touched", &fast.phi, &reference.phi);
    for (c, (f, r)) in fast.counts.iter().zip(&reference.counts).enumerate() {
        agree(name, &format!("count[{c}]"), f, r);
    }
    let d = ks_statistic(&fast.phi, &reference.phi);
    let crit = ks_critical(fast.phi.len(), reference.phi.len());
    eprintln!("{name}: KS D = {d:.3} (1% critical value {crit:.3})");
    assert!(d < crit, "{name}: KS rejects equality of the phi distributions (D = {d:.3} >= {crit:.3})");
}

fn preset(powder: &str, case: &str, pressure: bool, fail_limit: u64) -> RunSpec {
    RunSpec {
        params: ModelParams { fail_limit, pressure: pressure.then_some(PRESS), ..ModelParams::default() },
        powder: Powder::builtin(powder).unwrap(),
        case: Case::builtin(case).unwrap(),
    }
}

#[test]
fn ks_statistic_is_right_on_known_samples() {
    assert_eq!(ks_statistic(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), 0.0);
    assert_eq!(ks_statistic(&[1.0, 2.0], &[3.0, 4.0]), 1.0);
    assert!((ks_statistic(&[1.0, 3.0], &[2.0, 4.0]) - 0.5).abs() < 1e-12);
}

#[test]
fn engines_agree_fine_aligned() {
    check("fine I std", preset("fine", "I", false, 20_000), true);
}

#[test]
fn engines_agree_bimodal1_rotated_with_pressure() {
    check("bimodal1 II press", preset("bimodal1", "II", true, 5_000), true);
}

#[test]
fn engines_agree_bimodal3_tilted() {
    check("bimodal3 VI std", preset("bimodal3", "VI", false, 20_000), false);
}

#[test]
fn engines_agree_granular_per_block_redraw() {
    let mut spec = preset("granular", "IV", true, 5_000);
    spec.params.redraw = RedrawRule::PerBlock;
    check("granular IV press per_block", spec, false);
}
