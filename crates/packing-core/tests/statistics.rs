//! The paper's numbers within a stated tolerance (SPEC R8, R11, R12; issue 2 "Statistics").
//!
//! Full-size realizations (`F = 200,000`, paper settings) over several seeds: the mean
//! touched packing fraction within 2.5 percentage points of the paper's Table 3, and the mean
//! block counts within 10% of its Table 4. Not for a wrong model: a wrong conflict distance
//! (`d_min = 1/256`: +7 points on average over Table 3), size draw or voxel convention moves
//! these by several points or tens of percent.
//!
//! Why the φ tolerance is not tied to our standard error, and cannot be made so against the
//! paper: our standard error is small (measured 0.06 points for fine, 0.12 for bimodal1 over
//! these 8 seeds), but what separates one cell of ours from the paper's is mostly a fixed number
//! of that cell that no number of seeds shrinks: the paper's single realization (about ±1 point,
//! SPEC "How close a faithful implementation gets") and whatever else differs in that cell. The
//! SPEC gives its offset only as an average over cells (+1.1 points over the 30 std cells), not
//! per cell. How far one cell strays from that average, measured over the 60 cells of
//! `sweep/tests/table3.rs`: a standard deviation of 1.2 points (1.1 with our own scatter at 2
//! seeds taken out), so the offset of one cell is +1.1 ± 1.1, an allowance set by the paper.
//! 2.5 points is where a faithful implementation puts most cells (SPEC: 44 of 60 within 2, 54
//! within 3; `table3.rs`: 28 of its 30 std cells within 2.5), a systematic allowance, not some
//! number of standard errors. Measured: fine +0.34 ± 0.06, bimodal1 +0.85 ± 0.12, 2.2 and
//! 1.7 points (some 37 and 14 of our standard errors) inside it.
//!
//! Checked when this was written: `d_min = 1/256` gives +9.5 and +7.8 points (fine, bimodal1)
//! and fails by far; `redraw = "per_block"` gives −3.3 and −2.8 and fails, but by 0.8 and 0.3
//! points only.
//!
//! What this cannot resolve: an effect below about 2 points (the redraw rule instead of the
//! clamp, a bias in the fast engine's skipped trials) passes here. The mean offsets of
//! `sweep/tests/table3.rs` (within about 0.5 points of the SPEC's, 4 standard errors), the unit
//! tests of each rule, the equivalence test of the two engines (`tests/equivalence.rs`) and the
//! pinned fingerprints are what catch it.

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
    // A systematic allowance for the paper's single realization and the cell's own offset (see
    // the module's docs), not a number of our standard errors.
    const TOLERANCE: f64 = 2.5;
    let inside = TOLERANCE - (mean - paper_percent).abs();
    eprintln!(
        "{label}: phi_touched {mean:.2} ± {sem:.2} % (paper {paper_percent} %, {inside:.2} points inside the tolerance, {:.0} SE)",
        inside / sem
    );
    assert!(
        inside >= 0.0,
        "{label}: mean phi_touched = {mean:.2} ± {sem:.2} % (SE, {} seeds: {phis:.2?}); paper {paper_percent} %, tolerance {TOLERANCE} points",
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
