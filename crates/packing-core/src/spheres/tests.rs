//! Whole-realization tests of the sphere engine (SPEC R17): overlap-free packings for every
//! powder with and without pressure, engine equivalence, outputs, and the paper's Table 6.

use super::insertion::SphereSim;
use super::*;
use crate::params::{EngineKind, PRESS};
use crate::powder::{SizeClass, POWDER_NAMES};
use crate::rsa::Silent;

fn spec(powder: &str, press: bool, fail_limit: u64) -> SphereSpec {
    let params = ModelParams { pressure: press.then_some(PRESS), ..ModelParams::default() };
    SphereSpec { fail_limit, ..SphereSpec::new(params, Powder::builtin(powder).unwrap()) }
}

fn mean_sem(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Runs with `skip` on or off (the fast engine's skipping of doomed trials).
fn run_with(spec: &SphereSpec, seed: u64, skip: bool, open_below: Option<f64>) -> SpherePacking {
    let mut sim = SphereSim::new(spec, seed);
    sim.skip &= skip;
    if let Some(o) = open_below {
        sim.open_below = o;
    }
    sim.run(&mut Silent).unwrap()
}

#[test]
fn every_powder_packs_without_overlap() {
    // Reduced F, with and without pressure, checked pair by pair. The fast engine (the
    // reference one gives the same packings without skipping, tested below), plus the
    // reference engine on one powder.
    for powder in POWDER_NAMES {
        for press in [false, true] {
            let engines: &[EngineKind] =
                if powder == "bimodal2" { &[EngineKind::Fast, EngineKind::Reference] } else { &[EngineKind::Fast] };
            for &engine in engines {
                let mut s = spec(powder, press, 20_000);
                s.params.engine = engine;
                let p = run_spheres(&s, 41, &mut Silent).unwrap();
                let label = format!("{powder} press={press} {engine:?}");
                assert!(p.counts()[0] > 50, "{label}: {:?}", p.counts());
                assert_eq!(find_overlap(&p.spheres, s.params.d_min(), &p.domain()), None, "{label}");
                let l = s.params.domain;
                assert!(p.spheres.iter().all(|s| s.centre.iter().all(|&x| (0.0..l).contains(&x))), "{label}");
                if press {
                    assert!(p.stats.moves > 0 && p.stats.sweeps > 0, "{label}: pressure moved nothing");
                }
            }
        }
    }
}

#[test]
fn the_prefilter_changes_nothing_without_skipping() {
    // Same random numbers in the same order: the prefilter only short-cuts checks whose
    // answer it knows, so the packings are identical.
    for (powder, press) in [("bimodal1", false), ("bimodal2", true), ("fine", true), ("granular", false)] {
        let fast = spec(powder, press, 10_000);
        let mut reference = fast.clone();
        reference.params.engine = EngineKind::Reference;
        let a = run_with(&fast, 7, false, None);
        let b = run_spheres(&reference, 7, &mut Silent).unwrap();
        assert_eq!(a.spheres, b.spheres, "{powder} press={press}");
        assert_eq!((a.stats.trials, a.stats.moves), (b.stats.trials, b.stats.moves));
        assert!(a.stats.sieve_rejections > a.stats.trials / 2, "the prefilter must do most of the work");
        assert_eq!(b.stats.sieve_rejections, 0);
    }
}

#[test]
fn skipping_doomed_trials_keeps_the_distribution() {
    // Skipping draws other random numbers, so the check is statistical: over 24 seeds per
    // engine, the mean count, mean diameter and packing fraction agree within 4 standard
    // errors of their difference. The lists are forced on from the start (open_below = 1)
    // on a coarse prefilter (d_min = 0.02: 100³ cells) so that skipping does most trials.
    let mut s = spec("bimodal3", false, 3_000);
    s.params.d_min = Some(0.02);
    let stats = |skip: bool| {
        let mut n = Vec::new();
        let mut d = Vec::new();
        let mut phi = Vec::new();
        for seed in 0..24 {
            let p = run_with(&s, 500 + seed, skip, Some(1.0));
            assert_eq!(find_overlap(&p.spheres, 0.02, &p.domain()), None);
            n.push(p.spheres.len() as f64);
            d.push(p.spheres.iter().map(|s| s.diameter).sum::<f64>() / p.spheres.len() as f64);
            phi.push(SphereFractions::of(&p).phi_exact);
        }
        [mean_sem(&n), mean_sem(&d), mean_sem(&phi)]
    };
    let (with, without) = (stats(true), stats(false));
    for (k, name) in ["count", "mean diameter", "phi_exact"].iter().enumerate() {
        let ((a, sa), (b, sb)) = (with[k], without[k]);
        let se = (sa * sa + sb * sb).sqrt();
        assert!((a - b).abs() <= 4.0 * se, "{name}: skipping {a} ± {sa}, plain {b} ± {sb}");
    }
}

/// R8 and R9 as R17 takes them over, against the placement log: each class ends after
/// exactly `F` trials without a placement (the counter starts again at every placement), and
/// with pressure a sweep follows every failed trial once a sphere is placed (`d_min = 1e-300`
/// keeps every sphere active: its steps would need about 3,000 refusals to fall below it).
/// Both engines std, the reference one pressed (the fast one's prefilter would take
/// `512³` cells at this `d_min`; both share the loop), two seeds each, `F = 100`.
#[test]
fn classes_end_after_f_failures_and_every_failure_sweeps() {
    for (engine, press) in [(EngineKind::Fast, false), (EngineKind::Reference, false), (EngineKind::Reference, true)] {
        let fail_limit = 100;
        let mut s = spec("bimodal2", press, fail_limit);
        s.params.engine = engine;
        if press {
            s.params.d_min = Some(1e-300);
        }
        for seed in 4..=5 {
            let what = format!("{engine:?} press={press} seed {seed}");
            crate::kinetics::placements::take();
            let p = run_spheres(&s, seed, &mut Silent).unwrap();
            let log = crate::kinetics::placements::take();
            assert_eq!(log.len(), p.spheres.len());
            assert!(p.counts().iter().all(|&c| c > 0), "{what}: {:?}", p.counts());
            let mut end = 0;
            for (class, &trials) in p.stats.trials_per_class.iter().enumerate() {
                let start = end;
                end += trials;
                let last = (0..p.spheres.len()).rev().find(|&i| p.spheres[i].class == class as u32).map(|i| log[i]);
                let since = last.map_or(end - start, |t| end - t);
                assert_eq!(since, fail_limit, "{what}: class {class} ends F trials after its last placement");
            }
            assert_eq!(end, p.stats.trials);
            let expected = if press { p.stats.trials - p.spheres.len() as u64 - (log[0] - 1) } else { 0 };
            assert_eq!(p.stats.sweeps, expected, "{what}: one sweep per failed trial after the first placement");
        }
    }
}

#[test]
fn same_seed_same_packing_and_outputs_round_trip() {
    let s = spec("bimodal2", true, 10_000);
    let a = run_spheres(&s, 3, &mut Silent).unwrap();
    let b = run_spheres(&s, 3, &mut Silent).unwrap();
    assert_eq!(a.spheres, b.spheres);
    let fa = SphereFractions::of(&a);
    let ra = SphereResult::new(&a, &fa).without_wall_clock();
    assert_eq!(ra, SphereResult::new(&b, &SphereFractions::of(&b)).without_wall_clock());
    // The record: resolved parameters, per-class numbers adding up.
    assert_eq!((ra.shape.as_str(), ra.fail_limit, ra.counts.iter().sum::<usize>()), ("spheres", 10_000, a.spheres.len()));
    assert!((ra.densities_touched.iter().sum::<f64>() - ra.phi_touched).abs() < 1e-12);
    assert!((ra.densities_exact.iter().sum::<f64>() - ra.phi_exact).abs() < 1e-12);
    // Voxel centres sample the volume: the centre fraction is the exact one to within
    // the voxel noise (a sphere's count of voxel centres misses its volume by about its
    // radius in voxels, some 1e-6 of the domain, with either sign: the bound of 0.005 only
    // rules out a mix-up of conventions); touched adds a shell of about half a voxel, some
    // `φ (6 / d) (h / 2)` = 3 points for diameters `d` near 0.1 (`h = 1/256`).
    assert!((ra.phi_centre - ra.phi_exact).abs() < 0.005, "{} vs {}", ra.phi_centre, ra.phi_exact);
    assert!(ra.phi_touched > ra.phi_exact + 0.02);
    // JSON: serde_json's default parser may be off by one ulp (no `float_roundtrip`).
    let json = serde_json::to_string(&ra).unwrap();
    let back: SphereResult = serde_json::from_str(&json).unwrap();
    assert_eq!((&back.counts, back.trials, back.seed, &back.version), (&ra.counts, ra.trials, ra.seed, &ra.version));
    assert!((back.phi_touched - ra.phi_touched).abs() < 1e-15 && (back.phi_exact - ra.phi_exact).abs() < 1e-15);
    // spheres.csv, floats round-trip exactly.
    let mut csv = Vec::new();
    write_spheres(&a, &mut csv).unwrap();
    assert!(csv.starts_with(b"class,diameter,x,y,z\n"));
    let rows = read_spheres(csv.as_slice()).unwrap();
    assert_eq!(rows.len(), a.spheres.len());
    for (r, s) in rows.iter().zip(&a.spheres) {
        assert_eq!((r.class, r.diameter, [r.x, r.y, r.z]), (s.class, s.diameter, s.centre));
    }
}

#[test]
fn parameters_are_validated_and_the_limit_is_the_spheres_own() {
    let s = spec("fine", false, 0);
    assert!(s.validate().unwrap_err().to_string().contains("fail_limit = 0"));
    let big = Powder { name: "big".into(), classes: vec![SizeClass { mean_sides: [0.45, 0.1, 0.1] }] };
    let e = SphereSpec::new(ModelParams::default(), big).validate().unwrap_err().to_string();
    assert!(e.contains("lx = 0.45") && e.contains("L/2"), "{e}");
    let mut s = SphereSpec::new(ModelParams { fail_limit: 7, ..ModelParams::default() }, Powder::builtin("fine").unwrap());
    assert_eq!(SPHERE_FAIL_LIMIT, 2_000_000, "SPEC R17's F");
    assert_eq!(s.resolved_fail_limit(), SPHERE_FAIL_LIMIT, "the blocks' F does not apply");
    s.params.domain = 2.0;
    s.params.fail_limit_scales_with_volume = true;
    assert_eq!(s.resolved_fail_limit(), 8 * SPHERE_FAIL_LIMIT);
    let toml_like: SphereSpec =
        serde_json::from_str(r#"{"params": {}, "powder": {"name": "fine", "classes": [{"mean_sides": [0.06, 0.06, 0.04]}]}}"#)
            .unwrap();
    assert_eq!(toml_like.fail_limit, SPHERE_FAIL_LIMIT);
}

/// The cells `(powder, press, paper φ)` of Table 6 for `powders`.
fn cells_of(powders: &[&str]) -> Vec<(&'static str, bool, f64)> {
    PAPER_ALL.iter().filter(|c| powders.contains(&c.0)).flat_map(|&(p, std, press)| [(p, false, std), (p, true, press)]).collect()
}

/// Touched φ (percent) of full-size realizations (F = 2,000,000) of each cell, one per seed,
/// with the diameter rule `rule`; the cells on threads of their own.
fn touched_phis(cells: &[(&str, bool, f64)], seeds: &[u64], rule: DiameterRule) -> Vec<Vec<f64>> {
    std::thread::scope(|scope| {
        let handles: Vec<_> = cells
            .iter()
            .map(|&(powder, press, _)| {
                scope.spawn(move || {
                    let s = SphereSpec { diameter: rule, ..spec(powder, press, SPHERE_FAIL_LIMIT) };
                    seeds
                        .iter()
                        .map(|&seed| 100.0 * SphereFractions::of(&run_spheres(&s, seed, &mut Silent).unwrap()).phi_touched)
                        .collect()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("realization panicked")).collect()
    })
}

/// The paper's Table 6 (touched voxels, percent): (powder, std, press), all ten cells.
const PAPER_ALL: [(&str, f64, f64); 5] = [
    ("bimodal1", 57.9, 59.8),
    ("bimodal2", 53.2, 54.8),
    ("bimodal3", 48.3, 50.3),
    ("granular", 38.5, 41.6),
    ("fine", 37.9, 42.0),
];

/// Table 6, every cell, full-size realizations (F = 2,000,000, paper settings), 4 seeds per
/// cell, with the round diameter rule (mean diameters equal to the longest sides, as Table 6's
/// caption says) and with the SPEC's floor rule on the same seeds.
///
/// The model is not tuned to these values. The paper leaves the details of its spheres open
/// (how exactly the diameter is drawn, how voxels are counted), and its values are single
/// realizations (about ±1 point each), fixed numbers that no number of our seeds averages out:
/// the tolerances against the paper are systematic allowances, not numbers of our standard
/// errors. Measured at these seeds with `round`: the mean |ours − paper| over the ten cells is
/// 0.86 points, the largest 1.9 (bimodal1 std, low), the sems 0.03 to 0.35
/// (`sweeps/paper-table6-round.toml`, other seeds: 0.91 and 1.6). The tolerance per cell, 2.5
/// points, covers that, our scatter and the paper's single realizations; the mean over the
/// cells, at most 1.3 points, is the sharper check. With `floor`, granular and bimodal3 (whose
/// spheres are large enough for the rule to matter little) stay within the 2.5 points too.
/// Neither covers a wrong model: leaving out `d_min`, using the diameter as a radius, or
/// counting voxel centres moves φ by 4 to 40 points.
///
/// Round against floor, paired by cell and seed: floor's mean |ours − paper| is larger than
/// round's by more than 4 standard errors, `√(Σ sem_floor² + sem_round²) / 10` (the sems of
/// the cells' means, the two rules taken as independent: the same seed draws other diameters,
/// so the packings part at once; any correlation left would make the true error smaller), and
/// floor fails round's checks: its mean |diff| exceeds the 1.3, and some cell is more than 2.5
/// points off. Measured at these seeds: round 0.86 ± 0.06, floor 1.55 ± 0.07 (1.75 over
/// `paper-table6`), floor − round 0.69 ± 0.10 points, 7.2 standard errors; floor's 1.55 is
/// 0.25 above the 1.3, 3.6 of its standard errors (the paired difference is the sharper
/// check); fine press with floor is 2.87 ± 0.03 points low, 12 standard errors beyond the 2.5.
#[test]
fn table6_round_rule_within_tolerance_in_every_cell_and_floor_is_worse() {
    const SEEDS: [u64; 4] = [71, 72, 73, 74];
    const TOLERANCE: f64 = 2.5;
    const MEAN_TOLERANCE: f64 = 1.3;
    let cells = cells_of(&POWDER_NAMES);
    let (round, floor) = std::thread::scope(|scope| {
        let floor = scope.spawn(|| touched_phis(&cells, &SEEDS, DiameterRule::Floor));
        (touched_phis(&cells, &SEEDS, DiameterRule::Round), floor.join().expect("floor realizations panicked"))
    });
    // Per rule: the mean |ours − paper| over the cells, and the variance of that mean.
    let (mut abs_diff, mut variance, mut floor_outside) = ([0.0; 2], [0.0; 2], Vec::new());
    let count = cells.len() as f64;
    for (((powder, press, paper), round), floor) in cells.iter().zip(&round).zip(&floor) {
        let label = format!("{powder} {}", if *press { "press" } else { "std" });
        for (k, (rule, phis)) in [("round", round), ("floor", floor)].into_iter().enumerate() {
            let (mean, sem) = mean_sem(phis);
            eprintln!("{label} {rule}: phi_touched {mean:.2} ± {sem:.2} % (paper {paper} %, diff {:+.2})", mean - paper);
            if rule == "floor" && (mean - paper).abs() > TOLERANCE {
                floor_outside.push(label.clone());
            }
            if rule == "round" || ["granular", "bimodal3"].contains(powder) {
                assert!(
                    (mean - paper).abs() <= TOLERANCE,
                    "{label} {rule}: phi_touched = {mean:.2} ± {sem:.2} % (sem, seeds {SEEDS:?}: {phis:.2?}); paper {paper} %, tolerance {TOLERANCE} points"
                );
            }
            abs_diff[k] += (mean - paper).abs() / count;
            variance[k] += sem * sem / (count * count);
        }
    }
    let [round_diff, floor_diff] = abs_diff;
    let se = (variance[0] + variance[1]).sqrt();
    eprintln!(
        "mean |diff|: round {round_diff:.2} ± {:.2}, floor {floor_diff:.2} ± {:.2} points; floor − round {:.2} ± {se:.2} ({:.1} SE)",
        variance[0].sqrt(),
        variance[1].sqrt(),
        floor_diff - round_diff,
        (floor_diff - round_diff) / se
    );
    assert!(
        round_diff <= MEAN_TOLERANCE,
        "mean |ours − paper| = {round_diff:.2} points over the ten cells with round, tolerance {MEAN_TOLERANCE}"
    );
    assert!(floor_diff > MEAN_TOLERANCE, "floor's mean |ours − paper| = {floor_diff:.2} points, within round's {MEAN_TOLERANCE}");
    assert!(!floor_outside.is_empty(), "with floor every cell is within {TOLERANCE} points of the paper");
    assert!(
        floor_diff - round_diff > 4.0 * se,
        "mean |ours − paper|: floor {floor_diff:.2}, round {round_diff:.2} points, not 4 standard errors ({se:.2}) apart"
    );
}

/// Table 6 at the paper's settings, all ten cells:
/// `SEEDS=5 cargo test -p packing-core --lib -- --ignored --nocapture table6_measure`.
#[test]
#[ignore = "about a minute: measures the 10 cells of Table 6"]
fn table6_measure() {
    let seeds: u64 = std::env::var("SEEDS").ok().and_then(|s| s.parse().ok()).unwrap_or(3);
    for press in [false, true] {
        for powder in POWDER_NAMES {
            let s = spec(powder, press, SPHERE_FAIL_LIMIT);
            for seed in 1..=seeds {
                let p = run_spheres(&s, 1000 + seed, &mut Silent).unwrap();
                let f = SphereFractions::of(&p);
                eprintln!(
                    "{powder} {} seed {seed}: touched {:.2} centre {:.2} exact {:.2} counts {:?} trials {} rejections {} sweeps {} moves {} {:.2} s",
                    if press { "press" } else { "std" },
                    100.0 * f.phi_touched,
                    100.0 * f.phi_centre,
                    100.0 * f.phi_exact,
                    p.counts(),
                    p.stats.trials,
                    p.stats.sieve_rejections,
                    p.stats.sweeps,
                    p.stats.moves,
                    p.stats.elapsed_s
                );
            }
        }
    }
}
