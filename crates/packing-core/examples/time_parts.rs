//! Mean wall-clock times of one realization's parts: generation, voxel fractions and the
//! analyses (SPEC R13–R15), over seeds 1..=S, single-threaded.
//!
//! `cargo run --release -p packing-core --example time_parts -- POWDER CASE [std|press] [S] [R_MAX]`
//! (defaults: fine I std 8 half, `half` meaning the paper's `L/2`). Wall-clock figures on a
//! shared machine: compare parts of one run with each other, not runs on different days.

use packing_core::analysis::{Correlation, OrientationStats, PairFunctions, Rdf, PAPER_LORENTZ_WIDTH};
use packing_core::{run, Fractions, Silent};
use std::hint::black_box;

mod common;
use std::time::Instant;

fn main() {
    let preset = common::Preset::from_args("fine", "I");
    let (powder, case, mode, spec) = (&preset.powder, &preset.case, &preset.mode, &preset.spec);
    let seeds: u64 = preset.arg(3, "8").parse().expect("S: a number of seeds");
    let shells = preset.shells(4);
    // Seconds of: generation, fractions, RDF, correlation, orientation statistics; blocks;
    // RDF and correlation in one pass (as `sweep` runs them).
    let mut total = [0.0f64; 7];
    let timed = |total: &mut [f64; 7], k: usize, f: &mut dyn FnMut()| {
        let t = Instant::now();
        f();
        total[k] += t.elapsed().as_secs_f64();
    };
    for seed in 1..=seeds {
        let mut packing = None;
        timed(&mut total, 0, &mut || packing = Some(run(spec, seed, &mut Silent).expect("a valid run")));
        let p = packing.expect("generated");
        timed(&mut total, 1, &mut || _ = black_box(Fractions::of(&p)));
        timed(&mut total, 2, &mut || _ = black_box(Rdf::of_in(&p, shells)));
        timed(&mut total, 3, &mut || _ = black_box(Correlation::of_in(&p, shells, PAPER_LORENTZ_WIDTH, None)));
        timed(&mut total, 4, &mut || _ = black_box(OrientationStats::of(&p)));
        total[5] += p.blocks.len() as f64;
        timed(&mut total, 6, &mut || _ = black_box(PairFunctions::of_in(&p, shells, PAPER_LORENTZ_WIDTH, None)));
    }
    let ms = |k: usize| total[k] / seeds as f64 * 1e3;
    println!(
        "{powder} {case} {mode}, r_max {}, {seeds} seeds: {:.0} blocks; ms per realization: generation {:.1}, fractions {:.1}, rdf {:.1}, correlation {:.1}, orientation {:.1}; rdf and correlation in one pass {:.1}; analyses (one pass and orientation) / generation {:.2}",
        shells.r_max,
        total[5] / seeds as f64,
        ms(0),
        ms(1),
        ms(2),
        ms(3),
        ms(4),
        ms(6),
        (ms(6) + ms(4)) / ms(0)
    );
}
