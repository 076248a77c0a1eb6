//! The one-pass R13 + R15 analysis ([`PairFunctions`]) alone, timed repeatedly on fixed
//! packings: the minimum and median over `R` repetitions of the mean over seeds 1..=S, so that
//! small changes of the pass can be compared on a shared machine.
//!
//! `cargo run --release -p packing-core --example time_pass -- POWDER CASE [std|press] [S] [R] [R_MAX]`
//! (defaults: fine VI std 4 15 half, `half` meaning the paper's `L/2`).

use packing_core::analysis::{PairFunctions, PAPER_LORENTZ_WIDTH};
use packing_core::{run, Silent};
use std::hint::black_box;

mod common;
use std::time::Instant;

fn main() {
    let preset = common::Preset::from_args("fine", "VI");
    let (powder, case, mode, spec) = (&preset.powder, &preset.case, &preset.mode, &preset.spec);
    let seeds: u64 = preset.arg(3, "4").parse().expect("S: a number of seeds");
    let reps: usize = preset.arg(4, "15").parse().expect("R: a number of repetitions");
    let shells = preset.shells(5);
    let packings: Vec<_> = (1..=seeds).map(|seed| run(spec, seed, &mut Silent).expect("a valid run")).collect();
    let mut times: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            for p in &packings {
                black_box(PairFunctions::of_in(p, shells, PAPER_LORENTZ_WIDTH, None));
            }
            t.elapsed().as_secs_f64() * 1e3 / seeds as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    println!(
        "{powder} {case} {mode}, r_max {}, {seeds} seeds x {reps}: one pass ms min {:.1}, median {:.1}",
        shells.r_max,
        times[0],
        times[reps / 2]
    );
}
