//! Finished packings are valid (SPEC R1, R4, R6, R7, R8, R9): no two blocks conflict, by the
//! crate's brute-force checker and by our own one working from `blocks.csv` alone; every
//! block is where its row says; the counters are consistent with R8 and R9 (bounds only:
//! the exact end of each class after `F` failures and the one sweep per failed trial are
//! tested against a log of the placements in `rsa.rs`).
//!
//! All five powders × six cases × std/press, for both engines, with a reduced `F`; then a
//! few full-size realizations (`F = 200,000`).

mod common;

use common::*;
use packing_core::check::find_conflict;
use packing_core::powder::{CASE_NAMES, POWDER_NAMES};
use packing_core::{EngineKind, ModelParams, Packing, PRESS};

/// Everything that must hold for a finished packing; returns the violations found.
fn violations(packing: &Packing) -> Vec<String> {
    let mut bad = Vec::new();
    let p = &packing.spec.params;
    let (r, l, d_min) = (p.radius, p.domain, p.d_min());
    let domain = packing.domain();
    let ranges = packing.spec.case.ranges;
    let classes = packing.spec.powder.classes.len();

    if let Some((a, b)) = find_conflict(&packing.blocks, r, d_min, &domain) {
        bad.push(format!("check::find_conflict: blocks {a} and {b} overlap: {:?} / {:?}", packing.blocks[a], packing.blocks[b]));
    }

    // blocks.csv round trip: the rows describe exactly the blocks in memory.
    let rows = rows_via_csv(packing);
    if rows.len() != packing.blocks.len() {
        bad.push(format!("blocks.csv has {} rows for {} blocks", rows.len(), packing.blocks.len()));
        return bad;
    }
    for (i, (row, b)) in rows.iter().zip(&packing.blocks).enumerate() {
        if row.block() != *b {
            bad.push(format!("row {i} reads back as {:?}, block is {b:?}", row.block()));
        }
    }

    // Our own check on centres recomputed from the rows (R4, R6).
    if let Some(o) = own_conflict_check(&rows, r, d_min, l) {
        bad.push(format!(
            "own check: blocks {:?} overlap: spheres {:?} and {:?}, min-image delta {:?} (D = {})",
            o.blocks,
            o.spheres.0,
            o.spheres.1,
            o.delta,
            2.0 * r + d_min
        ));
    }

    // The engine's sphere centres are the ones the row describes (nothing drifted apart
    // in the pressure moves), in lattice order, wrapped into [0, L).
    for (i, (row, stored)) in rows.iter().zip(&packing.centres).enumerate() {
        let ours = wrapped_centres(row, r, l);
        if ours.len() != stored.len() {
            bad.push(format!("block {i}: {} stored spheres, {} from its row", stored.len(), ours.len()));
            continue;
        }
        for (s, (a, b)) in ours.iter().zip(stored).enumerate() {
            let far = (0..3).any(|k| min_image(a[k] - b[k], l).abs() > 1e-12);
            let outside = b.iter().any(|&x| !(0.0..l).contains(&x));
            if far || outside {
                bad.push(format!("block {i} sphere {s}: stored {b:?}, recomputed {a:?}"));
                break;
            }
        }
    }

    // Blocks themselves: classes in order (R8), sizes >= 1 (R3), angles in range and
    // origins wrapped (R4).
    let mut last_class = 0;
    for (i, row) in rows.iter().enumerate() {
        if (row.class as usize) >= classes || row.class < last_class {
            bad.push(format!("block {i}: class {} after class {last_class} ({classes} classes)", row.class));
        }
        last_class = row.class;
        if row.nx < 1 || row.ny < 1 || row.nz < 1 {
            bad.push(format!("block {i}: empty lattice {:?}", (row.nx, row.ny, row.nz)));
        }
        for (v, a, name) in [
            (row.theta_x, ranges.theta_x, "theta_x"),
            (row.theta_y, ranges.theta_y, "theta_y"),
            (row.theta_z, ranges.theta_z, "theta_z"),
        ] {
            if v.is_nan() || v.abs() > a {
                bad.push(format!("block {i}: {name} = {v} outside [-{a}, {a}]"));
            }
        }
        if [row.x0, row.y0, row.z0].iter().any(|&x| !(0.0..l).contains(&x)) {
            bad.push(format!("block {i}: origin {:?} not in [0, L)", (row.x0, row.y0, row.z0)));
        }
        // R4: the centre of mass is the mean of the unwrapped sphere centres, wrapped (the
        // centres of R13), and u = R (1, 0, 0), both from this file's own rotation.
        let spheres = unwrapped_centres(row, r);
        let mean = |a: usize| spheres.iter().map(|p| p[a]).sum::<f64>() / spheres.len() as f64;
        let centre = [row.cx, row.cy, row.cz];
        if (0..3).any(|a| min_image(centre[a] - mean(a), l).abs() > 1e-12) || centre.iter().any(|&x| !(0.0..l).contains(&x)) {
            bad.push(format!("block {i}: centre of mass {centre:?}, mean of its spheres {:?}", [0, 1, 2].map(mean)));
        }
        let m = rotation(row.theta_x, row.theta_y, row.theta_z);
        let u = [row.ux, row.uy, row.uz];
        if (0..3).any(|a| (u[a] - m[a][0]).abs() > 1e-12) {
            bad.push(format!("block {i}: u = {u:?}, R (1, 0, 0) = {:?}", [m[0][0], m[1][0], m[2][0]]));
        }
    }

    // Counters (R8, R9).
    let s = &packing.stats;
    let counts = packing.counts();
    if counts[0] == 0 {
        bad.push("the first class placed no block".into());
    }
    if s.trials_per_class.len() != classes
        || s.trials_per_class.iter().sum::<u64>() != s.trials
        || s.trials_per_class.iter().any(|&t| t < p.fail_limit)
    {
        bad.push(format!("trials per class {:?} (total {}, F = {})", s.trials_per_class, s.trials, p.fail_limit));
    }
    // Every placement is one successful trial; a class ends after F failures in a row.
    if (packing.blocks.len() as u64) + (classes as u64) * p.fail_limit > s.trials {
        bad.push(format!("{} blocks and {classes} × F failures need more than {} trials", packing.blocks.len(), s.trials));
    }
    match p.pressure {
        None => {
            if s.sweeps != 0 || s.moves != 0 || s.move_attempts != 0 {
                bad.push(format!("diffusion without pressure: {s:?}"));
            }
        }
        Some(_) => {
            if s.sweeps == 0 || s.moves == 0 || s.moves > s.move_attempts {
                bad.push(format!("pressure on but no diffusion: {s:?}"));
            }
            // At most one sweep per failed trial (R9): never two without a trial between.
            if s.sweeps > s.trials - packing.blocks.len() as u64 {
                bad.push(format!("{} sweeps for {} failed trials", s.sweeps, s.trials - packing.blocks.len() as u64));
            }
        }
    }
    bad
}

/// All six cases × std/press of one powder, reduced `F`; reports every failing combination.
fn all_cases(powder: &str, engine: EngineKind) {
    let mut failures = Vec::new();
    for (ci, case) in CASE_NAMES.iter().enumerate() {
        for pressure in [None, Some(PRESS)] {
            let spec = spec(powder, case, params(400, pressure, engine));
            let seed = 1000 + ci as u64 * 2 + u64::from(pressure.is_some());
            let packing = realize(&spec, seed);
            for v in violations(&packing) {
                failures.push(format!(
                    "{powder} {case} {} {engine:?} seed {seed}: {v}",
                    if pressure.is_some() { "press" } else { "std" }
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{} violations:\n{}", failures.len(), failures.join("\n"));
}

macro_rules! reduced {
    ($($name:ident: $powder:literal, $engine:ident;)*) => {$(
        #[test]
        fn $name() {
            all_cases($powder, EngineKind::$engine);
        }
    )*};
}

reduced! {
    reduced_bimodal1_fast: "bimodal1", Fast;
    reduced_bimodal2_fast: "bimodal2", Fast;
    reduced_bimodal3_fast: "bimodal3", Fast;
    reduced_granular_fast: "granular", Fast;
    reduced_fine_fast: "fine", Fast;
    reduced_bimodal1_reference: "bimodal1", Reference;
    reduced_bimodal2_reference: "bimodal2", Reference;
    reduced_bimodal3_reference: "bimodal3", Reference;
    reduced_granular_reference: "granular", Reference;
    reduced_fine_reference: "fine", Reference;
}

/// The `reduced!` list above names every built-in powder with both engines (read from this
/// file, so that a line deleted from the list fails here).
#[test]
fn the_reduced_tests_cover_every_builtin() {
    assert_eq!(CASE_NAMES.len(), 6);
    let text = include_str!("packings.rs");
    for powder in POWDER_NAMES {
        for engine in ["Fast", "Reference"] {
            let line = format!("reduced_{powder}_{}: \"{powder}\", {engine};", engine.to_lowercase());
            assert!(text.contains(&line), "the reduced tests lack `{line}`");
        }
    }
}

fn full_size(powder: &str, case: &str, pressure: Option<[f64; 3]>, engine: EngineKind, seed: u64) {
    let spec = spec(powder, case, ModelParams { pressure, engine, ..ModelParams::default() });
    assert_eq!(spec.params.fail_limit, 200_000);
    let packing = realize(&spec, seed);
    let v = violations(&packing);
    assert!(v.is_empty(), "{powder} {case} {pressure:?} {engine:?} seed {seed}:\n{}", v.join("\n"));
}

#[test]
fn full_size_fine_i_std() {
    full_size("fine", "I", None, EngineKind::Fast, 11);
}

#[test]
fn full_size_bimodal1_ii_press() {
    full_size("bimodal1", "II", Some(PRESS), EngineKind::Fast, 12);
}

#[test]
fn full_size_bimodal3_vi_press() {
    full_size("bimodal3", "VI", Some(PRESS), EngineKind::Fast, 13);
}

#[test]
fn full_size_granular_iv_press_reference_engine() {
    full_size("granular", "IV", Some(PRESS), EngineKind::Reference, 14);
}

/// The two checkers can fail: a pair of blocks just inside the conflict distance `D` across
/// the periodic face is caught, the same pair just outside it is not (R1, R6).
#[test]
fn checkers_catch_an_overlap_across_the_periodic_face() {
    use packing_core::{BlockRow, PeriodicBox};
    let (r, d_min, l) = (0.02, 2.0 / 256.0, 1.0);
    let reach = 2.0 * r + d_min;
    let row = |x0: f64, tz: f64| BlockRow {
        class: 0,
        nx: 3,
        ny: 3,
        nz: 2,
        x0,
        y0: 0.5,
        z0: 0.001,
        theta_x: 0.0,
        theta_y: 0.0,
        theta_z: tz,
        cx: 0.0,
        cy: 0.0,
        cz: 0.0,
        ux: 0.0,
        uy: 0.0,
        uz: 0.0,
    };
    let domain = PeriodicBox::new(l);
    for (factor, conflict) in [(0.999, true), (1.001, false)] {
        // B's first sphere is beyond A's last sphere (x0 + 2r) by factor × D, wrapped.
        let a = row(0.97, 0.0);
        let b = row(wrap(0.97 + 2.0 * r + factor * reach, l), 0.0);
        // Across the z face: a block at x0 = 0.3 and one below it, wrapped to the top.
        let c = BlockRow { z0: wrap(0.001 - r - factor * reach, l), ..row(0.3, 0.0) };
        for rows in [vec![a, b], vec![a, row(0.3, 0.0), c]] {
            let own = own_conflict_check(&rows, r, d_min, l);
            let blocks: Vec<_> = rows.iter().map(|x| x.block()).collect();
            let theirs = find_conflict(&blocks, r, d_min, &domain);
            assert_eq!(own.is_some(), conflict, "own check, factor {factor}: {own:?}");
            assert_eq!(theirs.is_some(), conflict, "find_conflict, factor {factor}: {theirs:?}");
        }
    }
    // A rotated copy of a block moved by less than D in y always conflicts.
    let a = row(0.5, 0.7);
    let b = BlockRow { y0: 0.5 + 0.9 * reach, ..a };
    assert!(own_conflict_check(&[a, b], r, d_min, l).is_some());
    assert!(find_conflict(&[a.block(), b.block()], r, d_min, &domain).is_some());
}
