//! The one-pass R13 + R15 analysis ([`PairFunctions`]) alone, timed repeatedly on fixed
//! packings: the minimum and median over `R` repetitions of the mean over seeds 1..=S, so that
//! small changes of the pass can be compared on a shared machine.
//!
//! `cargo run --release -p packing-core --example time_pass -- POWDER CASE [std|press] [S] [R]`
//! (defaults: fine VI std 4 15).

use packing_core::analysis::{PairFunctions, PAPER_LORENTZ_WIDTH, PAPER_SHELL_WIDTH};
use packing_core::{run, Case, ModelParams, Powder, RunSpec, Silent};
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |k: usize, default: &str| args.get(k).cloned().unwrap_or_else(|| default.to_string());
    let (powder, case, mode) = (arg(0, "fine"), arg(1, "VI"), arg(2, "std"));
    let seeds: u64 = arg(3, "4").parse().expect("S: a number of seeds");
    let reps: usize = arg(4, "15").parse().expect("R: a number of repetitions");
    let mut params = ModelParams::default();
    if mode == "press" {
        params.pressure = Some([1.0, 1.0, 1.0]);
    }
    let spec = RunSpec {
        params,
        powder: Powder::builtin(&powder).expect("a built-in powder"),
        case: Case::builtin(&case).expect("a case I to VI"),
    };
    let packings: Vec<_> = (1..=seeds).map(|seed| run(&spec, seed, &mut Silent).expect("a valid run")).collect();
    let mut times: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            for p in &packings {
                black_box(PairFunctions::of(p, PAPER_SHELL_WIDTH, PAPER_LORENTZ_WIDTH, None));
            }
            t.elapsed().as_secs_f64() * 1e3 / seeds as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    println!("{powder} {case} {mode}, {seeds} seeds x {reps}: one pass ms min {:.1}, median {:.1}", times[0], times[reps / 2]);
}
