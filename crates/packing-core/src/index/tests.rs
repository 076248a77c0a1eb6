//! One suite for every index, checked against brute force over many seeds.

use super::*;
use crate::domain::PeriodicBox;
use crate::random::{self, unit};

const D: f64 = 0.04 + 2.0 / 256.0;

/// Random "blocks" of a few spheres, with a share of them hugging the periodic faces.
fn random_config(seed: u64, blocks: u32, side: f64) -> Vec<(u32, Vec<[f64; 3]>)> {
    let domain = PeriodicBox::new(side);
    let mut rng = random::stream(seed);
    (0..blocks)
        .map(|b| {
            let mut c = [unit(&mut rng) * side, unit(&mut rng) * side, unit(&mut rng) * side];
            if b % 3 == 0 {
                // Within D of a face, on either side.
                let a = random::index(&mut rng, 3);
                c[a] = domain.wrap((unit(&mut rng) - 0.5) * 2.0 * D);
            }
            let n = 1 + random::index(&mut rng, 4);
            let spheres = (0..n).map(|k| domain.wrap3([c[0] + 0.02 * k as f64, c[1], c[2]])).collect();
            (b, spheres)
        })
        .collect()
}

fn probe(rng: &mut random::Stream, side: f64) -> [f64; 3] {
    let mut p = [unit(rng) * side, unit(rng) * side, unit(rng) * side];
    if unit(rng) < 0.3 {
        p[random::index(rng, 3)] = PeriodicBox::new(side).wrap((unit(rng) - 0.5) * 3.0 * D);
    }
    p
}

/// The wrapped sphere centres of a lattice in block order (`i` fastest, then `j`, then `k`):
/// `wrap(origin + axes.offset(i, j, k))`.
fn lattice_centres(domain: &PeriodicBox, origin: [f64; 3], axes: &crate::block::LatticeAxes, n: [u32; 3]) -> Vec<[f64; 3]> {
    let mut centres = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let o = axes.offset(i, j, k);
                centres.push(domain.wrap3([origin[0] + o[0], origin[1] + o[1], origin[2] + o[2]]));
            }
        }
    }
    centres
}

#[test]
fn cell_grid_matches_brute_force() {
    for side in [1.0, 0.2, 2.0] {
        for seed in 0..20 {
            let domain = PeriodicBox::new(side);
            let mut grid = CellGrid::new(domain, D);
            let mut brute = BruteForce::new(domain, D);
            let config = random_config(seed, (200.0 * side * side * side) as u32 + 3, side);
            for (b, s) in &config {
                grid.insert(*b, s);
                brute.insert(*b, s);
            }
            // Remove a few blocks again, to test removal too.
            for (b, s) in config.iter().filter(|(b, _)| b % 5 == 1) {
                grid.remove(*b, s);
                brute.remove(*b, s);
            }
            let kept: usize = config.iter().filter(|(b, _)| b % 5 != 1).map(|(_, s)| s.len()).sum();
            assert_eq!(grid.len(), kept, "side {side} seed {seed}: spheres left after removal");
            let mut rng = random::stream(1000 + seed);
            let (mut hits, mut n) = (0, 0);
            let mut scratch = BatchScratch::default();
            for _ in 0..2000 {
                let p = probe(&mut rng, side);
                let ignore = if unit(&mut rng) < 0.5 { NO_BLOCK } else { random::index(&mut rng, config.len()) as u32 };
                let want = brute.conflicts(p, ignore);
                assert_eq!(grid.conflicts(p, ignore), want, "side {side} seed {seed} p {p:?} ignore {ignore}");
                assert_eq!(grid.conflicts_shifted(p, ignore), want, "shifted: side {side} seed {seed} p {p:?}");
                // A batch of 12 probes around p, batched against one by one.
                let batch: Vec<[f64; 3]> =
                    (0..12).map(|k| domain.wrap3([p[0] + 0.01 * k as f64, p[1], p[2] - 0.013 * k as f64])).collect();
                let one_by_one = batch.iter().any(|&q| brute.conflicts(q, ignore));
                assert_eq!(grid.any_conflict_batched(&batch, ignore, &mut scratch), one_by_one, "batch at {p:?}");
                hits += usize::from(want);
                n += 1;
            }
            assert!(hits > 0 && hits < n, "the probes must see both outcomes ({hits}/{n})");
        }
    }
}

#[test]
fn conflict_is_inclusive_at_distance_d() {
    let domain = PeriodicBox::new(1.0);
    let mut grid = CellGrid::new(domain, 0.25);
    grid.insert(0, &[[0.0, 0.5, 0.5]]);
    assert!(grid.conflicts([0.75, 0.5, 0.5], NO_BLOCK), "exactly D across the face conflicts");
    assert!(!grid.conflicts([0.74, 0.5, 0.5], NO_BLOCK));
    assert!(!grid.conflicts([0.75, 0.5, 0.5], 0), "a block never conflicts with itself");
    // On every axis, across the face and within it, for the plain and the shifted query
    // (three cells per side: the shifted one adds the period to the difference) and for a
    // batch of eight spheres whose first one is the probe.
    let mut scratch = BatchScratch::default();
    for axis in 0..3 {
        for (q, p) in [(0.0, 0.75), (0.25, 0.5), (0.75, 0.5)] {
            let mut g = CellGrid::new(domain, 0.25);
            let (mut at_q, mut at_p) = ([0.5; 3], [0.5; 3]);
            at_q[axis] = q;
            at_p[axis] = p;
            g.insert(0, &[at_q]);
            let what = format!("axis {axis}: {q} and {p}");
            assert!(g.conflicts(at_p, NO_BLOCK), "{what}");
            assert!(g.conflicts_shifted(at_p, NO_BLOCK), "shifted, {what}");
            let batch: Vec<[f64; 3]> = (0..8).map(|k| domain.wrap3(at_p.map(|x| x + [0.0, 0.3][usize::from(k > 0)]))).collect();
            assert!(g.any_conflict_batched(&batch, NO_BLOCK, &mut scratch), "batched, {what}");
        }
    }
    // The oracle too: every other index is judged against it, so it must be inclusive itself.
    let mut brute = BruteForce::new(domain, 0.25);
    brute.insert(0, &[[0.0, 0.5, 0.5]]);
    assert!(brute.conflicts([0.75, 0.5, 0.5], NO_BLOCK), "brute force: exactly D across the face conflicts");
    assert!(brute.conflicts([0.25, 0.75, 0.25], NO_BLOCK), "brute force: exactly D on every axis conflicts");
    assert!(!brute.conflicts([0.74, 0.5, 0.5], NO_BLOCK));
    assert!(!brute.conflicts([0.75, 0.5, 0.5], 0), "brute force: a block never conflicts with itself");
}

#[test]
fn sieve_marks_only_true_conflicts() {
    let domain = PeriodicBox::new(1.0);
    for seed in 0..10 {
        let mut sieve = Sieve::new(domain, D, 256);
        let mut brute = BruteForce::new(domain, D);
        for (b, s) in random_config(seed, 150, 1.0) {
            for &c in &s {
                sieve.mark_sphere(c);
            }
            brute.insert(b, &s);
        }
        let frac = sieve.marked_fraction();
        assert!(frac > 0.1, "150 blocks must mark a good part of the domain, got {frac}");
        let mut rng = random::stream(500 + seed);
        let (mut marked, mut missed) = (0, 0);
        for _ in 0..20_000 {
            let p = probe(&mut rng, 1.0);
            let truth = brute.conflicts(p, NO_BLOCK);
            if sieve.contains(p) {
                assert!(truth, "seed {seed}: sieve marked {p:?} but it is free");
                marked += 1;
            } else if truth {
                missed += 1;
            }
        }
        // The sieve is conservative only by a sliver of one cell around each cube.
        assert!(missed * 5 < marked, "sieve too loose: {missed} missed, {marked} marked");
    }
}

#[test]
fn sieve_cell_boundaries_are_exact() {
    // A sphere at the origin: the closed cube [-D, D] wraps over every face.
    let domain = PeriodicBox::new(1.0);
    let mut s = Sieve::new(domain, 0.26, 8);
    s.mark_sphere([0.0, 0.0, 0.0]);
    // Cells of side 1/8: [-0.26, 0.26] covers cells -2, -1, 0, 1 wholly (4 of 8 per axis).
    assert_eq!(s.marked_fraction(), 0.125);
    // A cell that only touches the cube's face is left unmarked (the safety margin).
    let mut t = Sieve::new(domain, 0.25, 8);
    t.mark_sphere([0.0, 0.0, 0.0]);
    assert_eq!(t.marked_fraction(), 1.0 / 64.0);
    assert!(s.contains([0.2, 0.9, 0.76]));
    assert!(!s.contains([0.26, 0.0, 0.0]));
}

#[test]
fn block_marks_are_sound_and_nearly_complete() {
    use crate::{Block, BlockShape, Orientation};
    let domain = PeriodicBox::new(1.0);
    let mut rng = random::stream(77);
    for t in 0..30 {
        let tilt = if t % 3 == 0 { 0.0 } else { 0.087 };
        let orientation = Orientation {
            theta_x: tilt * (2.0 * unit(&mut rng) - 1.0),
            theta_y: tilt * (2.0 * unit(&mut rng) - 1.0),
            theta_z: if t % 5 == 4 { 0.0 } else { 0.785 * (2.0 * unit(&mut rng) - 1.0) },
        };
        let n =
            [1 + random::index(&mut rng, 9) as u32, 1 + random::index(&mut rng, 9) as u32, 1 + random::index(&mut rng, 5) as u32];
        let b =
            Block { class: 0, shape: BlockShape { n }, orientation, origin: [unit(&mut rng), unit(&mut rng), unit(&mut rng)] };
        let centres = b.sphere_centres(0.02, &domain);
        let mut whole = Sieve::new(domain, D, 256);
        whole.mark_block(&b, 0.02);
        let mut each = Sieve::new(domain, D, 256);
        for &c in &centres {
            each.mark_sphere(c);
        }
        let mut brute = BruteForce::new(domain, D);
        brute.insert(0, &centres);
        // Sound: probes in marked cells all conflict.
        let com = b.centre_of_mass(0.02, &domain);
        for _ in 0..4000 {
            let p = domain.wrap3([0, 1, 2].map(|a| com[a] + (unit(&mut rng) - 0.5) * 0.35));
            if whole.contains(p) {
                assert!(brute.conflicts(p, NO_BLOCK), "block mark at {p:?} is free ({b:?})");
            }
        }
        // Nearly complete: the column boxes lose at most a sliver against sphere-by-sphere marks.
        let (w, e) = (whole.marked_fraction(), each.marked_fraction());
        assert!(w >= 0.9 * e, "block marks {w} against sphere marks {e} ({b:?})");
    }
}

/// Lookups in cell units, unwrapped by any whole number of periods (far below zero too, as
/// a block longer than the shift could reach), give the wrapped point's answer; the sure
/// lookup never claims a point that the plain one does not.
#[test]
fn scaled_lookups_match_the_wrapped_point() {
    let domain = PeriodicBox::new(1.0);
    let mut sieve = Sieve::new(domain, D, 64);
    for (_, s) in random_config(3, 60, 1.0) {
        for &c in &s {
            sieve.mark_sphere(c);
        }
    }
    let inv = sieve.inv_cell_side();
    let mut rng = random::stream(11);
    let (mut marked, mut sure) = (0, 0);
    for _ in 0..20_000 {
        let p = probe(&mut rng, 1.0);
        let want = sieve.contains(p);
        let k = (random::index(&mut rng, 13) as f64 - 6.0) * 64.0;
        let u = p.map(|x| x * inv + k);
        assert_eq!(sieve.contains_scaled(u), want, "{p:?} shifted by {k} cells");
        if sieve.contains_scaled_surely(u, 1e-9) {
            assert!(want, "{p:?} shifted by {k} cells");
            sure += 1;
        }
        marked += usize::from(want);
    }
    assert!(sure > 0 && marked > sure / 2, "the probes must see marked cells ({marked}, {sure} sure)");
}

/// The fast engine's sieve side: a power of two near `6 L / D` (128, 256, 512 for the paper's
/// `D` and `L = 1, 2, 3`), within `1..=MAX_SIDE`, and growing with the domain.
#[test]
fn sieve_side_is_the_power_of_two_nearest_six_cells_per_reach() {
    assert_eq!([1.0, 2.0, 3.0].map(|l| Sieve::side_for(l, D)), [128, 256, 512]);
    // Nearest on a log scale: the boundary is 256 √2 = 362.04 cells; 363 rounds up, 361 down.
    let k = Sieve::CELLS_PER_REACH;
    assert_eq!(Sieve::side_for(363.0 * D / k, D), 512);
    assert_eq!(Sieve::side_for(361.0 * D / k, D), 256);
    assert_eq!(Sieve::side_for(1.0, 10.0), 1, "a reach beyond the domain");
    assert_eq!(Sieve::side_for(1.0, 1e-9), Sieve::MAX_SIDE, "capped");
    let mut last = 1;
    for step in 1..400 {
        let side = 0.05 * step as f64;
        let m = Sieve::side_for(side, D);
        assert!(m.is_power_of_two() && m <= Sieve::MAX_SIDE && m >= last, "L = {side}: {m}");
        // Within a factor √2 of the aim, unless capped.
        let cells_per_reach = m as f64 * D / side;
        assert!(m == Sieve::MAX_SIDE || (k / 2f64.sqrt()..=k * 2f64.sqrt()).contains(&cells_per_reach), "L = {side}: {m}");
        last = m;
    }
}

/// A block's lattice checked from the foreign spheres' side gives the answer of checking its
/// spheres one by one, for rotated lattices of every size class of the paper, at every
/// distance from their neighbours and across the periodic faces.
#[test]
fn lattice_conflict_matches_one_by_one() {
    use crate::block::LatticeAxes;
    use crate::{BlockShape, Orientation};
    let r = 0.02;
    // (0.2: four cells per side, where a large lattice's box spans nearly the whole side and
    // the check falls back to the batched one.)
    for side in [1.0, 0.45, 0.2] {
        let domain = PeriodicBox::new(side);
        let (mut hits, mut tried) = (0, 0);
        for seed in 0..40 {
            let mut rng = random::stream(7000 + seed);
            let mut grid = CellGrid::new(domain, D);
            let mut brute = BruteForce::new(domain, D);
            let lattice = |rng: &mut random::Stream| {
                let n = [2 + random::index(rng, 9) as u32, 1 + random::index(rng, 9) as u32, 1 + random::index(rng, 5) as u32];
                let o = Orientation {
                    theta_x: random::symmetric(rng, 0.0873),
                    theta_y: random::symmetric(rng, 0.0873),
                    theta_z: random::symmetric(rng, std::f64::consts::FRAC_PI_4),
                };
                let origin = [unit(rng) * side, unit(rng) * side, unit(rng) * side];
                let axes = LatticeAxes::new(&o, r);
                let centres = lattice_centres(&domain, origin, &axes, n);
                (BlockShape { n }, axes, origin, centres)
            };
            for b in 0..(12.0 * side * side * side) as u32 + 1 {
                let (_, _, _, centres) = lattice(&mut rng);
                grid.insert(b, &centres);
                brute.insert(b, &centres);
            }
            let mut scratch = BatchScratch::default();
            for _ in 0..200 {
                let (shape, axes, origin, centres) = lattice(&mut rng);
                let ignore = if unit(&mut rng) < 0.3 { random::index(&mut rng, 3) as u32 } else { NO_BLOCK };
                let want = centres.iter().any(|&c| brute.conflicts(c, ignore));
                let got = grid.lattice_conflict(origin, &axes, shape.n, &centres, ignore, &mut scratch);
                assert_eq!(got, want, "side {side} seed {seed}: {shape:?} at {origin:?}, ignoring {ignore}");
                hits += usize::from(want);
                tried += 1;
            }
        }
        assert!(hits > tried / 20 && hits < tried * 19 / 20, "side {side}: both outcomes must be seen ({hits}/{tried})");
    }
}

/// Two spheres whose difference rounds to exactly `D` conflict (R6 is inclusive) even when
/// the foreign one lies just beyond `x − D`, in a cell of its own, and `L / D` is a whole
/// number of cells. (Found by review: `0.24999999999999997 − 0.5` rounds to `−0.25`.)
#[test]
fn a_difference_that_rounds_to_d_conflicts_across_cells() {
    use crate::block::LatticeAxes;
    let (side, d) = (3.0, 0.25);
    let domain = PeriodicBox::new(side);
    let q = [1.0, 1.0, 0.249_999_999_999_999_97];
    let p = [1.0, 1.0, 0.5];
    assert_eq!(domain.min_image(q[2] - p[2]).abs(), d, "the difference rounds to D");
    let mut grid = CellGrid::new(domain, d);
    grid.insert(1, &[q]);
    assert!(grid.conflicts(p, NO_BLOCK));
    assert!(grid.conflicts_shifted(p, NO_BLOCK));
    // A block of 4³ spheres 0.05 apart whose first sphere is p.
    let axes = LatticeAxes([[0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.05]]);
    let centres = lattice_centres(&domain, p, &axes, [4, 4, 4]);
    let mut scratch = BatchScratch::default();
    assert!(grid.any_conflict(&centres, NO_BLOCK));
    assert!(grid.any_conflict_batched(&centres, NO_BLOCK, &mut scratch));
    assert!(grid.lattice_conflict(p, &axes, [4, 4, 4], &centres, NO_BLOCK, &mut scratch));
}

/// Across a periodic face the shifted checks round as the minimum image does: two pairs from
/// review where `(q ± L) − p` and `min_image(q − p)` differ by an ulp about `D`, one a
/// conflict the shifted form missed and one it reported falsely. Every check must agree
/// with the box's own minimum-image test.
#[test]
fn shifted_checks_round_as_the_minimum_image() {
    use crate::block::LatticeAxes;
    let check = |l: f64, d: f64, axes: LatticeAxes, origin: [f64; 3], n: [u32; 3], q: [f64; 3]| {
        let domain = PeriodicBox::new(l);
        let centres = lattice_centres(&domain, origin, &axes, n);
        let mut grid = CellGrid::new(domain, d);
        let mut brute = BruteForce::new(domain, d);
        grid.insert(1, &[q]);
        brute.insert(1, &[q]);
        let want = brute.any_conflict(&centres, NO_BLOCK);
        let mut scratch = BatchScratch::default();
        assert_eq!(grid.any_conflict(&centres, NO_BLOCK), want, "conflicts");
        assert_eq!(centres.iter().any(|&c| grid.conflicts_shifted(c, NO_BLOCK)), want, "conflicts_shifted");
        assert_eq!(grid.any_conflict_batched(&centres, NO_BLOCK, &mut scratch), want, "batched");
        assert_eq!(grid.lattice_conflict(origin, &axes, n, &centres, NO_BLOCK, &mut scratch), want, "lattice");
        want
    };
    let missed = check(
        1.23456789e-1,
        3.0392404713633484e-2,
        LatticeAxes([
            [0.00025427990610163616, -0.0002548153222933004, 1.6509931204633e-5],
            [0.0002542799061016361, 0.0002548153222933005, 1.6509931204632996e-5],
            [-2.3348568623438758e-5, -0.0, 0.00035960609184789095],
        ]),
        [0.12345678899999997, 0.10612722267973992, 0.0617283945],
        [10, 9, 5],
        [0.11406826311993609, 0.012808023071080123, 0.09383989241150381],
    );
    assert!(missed, "a conflict at exactly D");
    let false_alarm = check(
        0.2,
        5.615784099341449e-2,
        LatticeAxes([
            [0.02608933305675115, 0.0, 0.002283402549652128],
            [-0.0, 0.02618906692782021, 0.0],
            [-0.002283402549652128, -0.0, 0.02608933305675115],
        ]),
        [0.19999999999999998, 0.19999999999999996, 0.07699841111624378],
        [15, 1, 6],
        [0.1438421590065855, 0.05615784099341444, 0.12600514644030986],
    );
    assert!(!false_alarm, "a pair an ulp beyond D");
}
