//! The paper's numbers within a stated tolerance (SPEC R8, R11, R12; issue 2 "Statistics").
//!
//! Full-size realizations (`F = 200,000`, paper settings) over several seeds: the mean
//! touched packing fraction within 2.5 percentage points of the paper's Table 3, and the mean
//! block counts within 10% of its Table 4. The paper's values are single realizations, so
//! each carries about ±1 point of scatter of its own (SPEC "How close a faithful
//! implementation gets"); the tolerances allow for that and for the documented +1.4 point
//! mean offset, but not for a wrong model (a wrong conflict distance, size draw or voxel
//! convention moves these by several points or tens of percent).
//!
//! What this cannot resolve: the standard error of the mean φ over these 8 seeds is about
//! 0.06 points (fine), so the tolerance is some 40 of them, set by the paper's own scatter, not
//! ours. An effect below about 2 points (the redraw rule instead of the clamp, a bias in the
//! fast engine's skipped trials) passes here; the unit tests of each rule, the equivalence test
//! of the two engines (`tests/equivalence.rs`) and the pinned fingerprints are what catch it.

mod common;

use common::*;
use packing_core::{Fractions, ModelParams, Packing};

/// Seeds per powder (issue 2 asks for at least 4).
const SEEDS: [u64; 8] = [101, 102, 103, 104, 105, 106, 107, 108];

/// Full-size realizations of one powder/case, two at a time.
fn realizations(powder: &str, case: &str) -> Vec<(Vec<usize>, Fractions)> {
    let spec = spec(powder, case, ModelParams::default());
    assert_eq!(spec.params.fail_limit, 200_000, "the paper's F");
    let one = |seed: u64| {
        let p: Packing = realize(&spec, seed);
        (p.counts(), Fractions::of(&p))
    };
    std::thread::scope(|s| {
        let handles: Vec<_> = SEEDS
            .chunks(SEEDS.len() / 2)
            .map(|chunk| s.spawn(move || chunk.iter().map(|&seed| one(seed)).collect::<Vec<_>>()))
            .collect();
        handles.into_iter().flat_map(|h| h.join().expect("realization panicked")).collect()
    })
}

fn assert_phi(label: &str, runs: &[(Vec<usize>, Fractions)], paper_percent: f64) {
    let phis: Vec<f64> = runs.iter().map(|(_, f)| 100.0 * f.phi_touched).collect();
    let (mean, sem) = mean_sem(&phis);
    eprintln!("{label}: phi_touched {mean:.2} ± {sem:.2} % (paper {paper_percent} %)");
    assert!(
        (mean - paper_percent).abs() <= 2.5,
        "{label}: mean phi_touched = {mean:.2} ± {sem:.2} % (SE, {} seeds: {phis:.2?}); paper {paper_percent} %, tolerance 2.5 points",
        phis.len()
    );
}

fn assert_count(label: &str, values: &[f64], paper: f64) {
    let (mean, sem) = mean_sem(values);
    eprintln!("{label}: {mean:.1} ± {sem:.1} (paper {paper})");
    assert!(
        (mean - paper).abs() <= 0.10 * paper,
        "{label}: mean count = {mean:.1} ± {sem:.1} (SE, {} seeds: {values:?}); paper {paper}, tolerance 10%",
        values.len()
    );
}

/// Fine powder, case I, no pressure. Paper: φ = 34.1 % (Table 3); 3066 blocks (Table 4,
/// `reference/paper_table4_particles.csv`: `fine,std,small,I,3066,34.1`, the "large" row
/// being 0, since the paper counts a monomodal powder's blocks as one type).
#[test]
fn fine_i_std_matches_the_paper() {
    let runs = realizations("fine", "I");
    assert_phi("fine I std", &runs, 34.1);
    let totals: Vec<f64> = runs.iter().map(|(c, _)| c.iter().sum::<usize>() as f64).collect();
    assert_count("fine I std, all blocks", &totals, 3066.0);
}

/// Bimodal1 powder, case I, no pressure. Paper: φ = 55.1 % (Table 3); 101 large and 1222
/// small blocks (Table 4: `bimodal1,std,large,I,101,41.8` and `bimodal1,std,small,I,1222,13.3`).
#[test]
fn bimodal1_i_std_matches_the_paper() {
    let runs = realizations("bimodal1", "I");
    assert_phi("bimodal1 I std", &runs, 55.1);
    let large: Vec<f64> = runs.iter().map(|(c, _)| c[0] as f64).collect();
    let small: Vec<f64> = runs.iter().map(|(c, _)| c[1] as f64).collect();
    assert_count("bimodal1 I std, large blocks", &large, 101.0);
    assert_count("bimodal1 I std, small blocks", &small, 1222.0);
}
