//! Whole-realization tests of the sphere engine (SPEC R17).

use super::*;
use crate::params::PRESS;
use crate::powder::POWDER_NAMES;
use crate::rsa::Silent;

fn spec(powder: &str, press: bool, fail_limit: u64) -> SphereSpec {
    let params = ModelParams { pressure: press.then_some(PRESS), ..ModelParams::default() };
    SphereSpec { fail_limit, ..SphereSpec::new(params, Powder::builtin(powder).unwrap()) }
}

/// Table 6 at the paper's settings: `cargo test -p packing-core --lib -- --ignored --nocapture table6`
/// (SEEDS env var: seeds per cell, default 3).
#[test]
#[ignore = "minutes: measures the 10 cells of Table 6"]
fn table6_measure() {
    let seeds: u64 = std::env::var("SEEDS").ok().and_then(|s| s.parse().ok()).unwrap_or(3);
    let only = std::env::var("POWDER").ok();
    for press in [false, true] {
        for powder in POWDER_NAMES {
            if only.as_deref().is_some_and(|o| o != powder) {
                continue;
            }
            let spec = spec(powder, press, SPHERE_FAIL_LIMIT);
            let mut phis = Vec::new();
            for seed in 1..=seeds {
                let p = run_spheres(&spec, 1000 + seed, &mut Silent).unwrap();
                let f = SphereFractions::of(&p);
                eprintln!(
                    "{powder} {} seed {seed}: touched {:.2} centre {:.2} exact {:.2} counts {:?} trials {} rejections {} sweeps {} moves {} {:.2} s",
                    if press { "press" } else { "std" },
                    100.0 * f.phi_touched, 100.0 * f.phi_centre, 100.0 * f.phi_exact, p.counts(), p.stats.trials,
                    p.stats.sieve_rejections, p.stats.sweeps, p.stats.moves, p.stats.elapsed_s
                );
                phis.push((f.phi_touched, f.phi_centre, f.phi_exact));
            }
        }
    }
}

#[test]
#[ignore = "timing probe"]
fn probe_mark_cost() {
    let domain = crate::PeriodicBox::new(1.0);
    let mut f = Prefilter::new(domain, 2.0 / 256.0, 256, &[0.04, 0.06, 0.08]);
    let mut rng = crate::random::stream(1);
    let t = std::time::Instant::now();
    for _ in 0..5000 {
        let c = [0; 3].map(|_| crate::random::unit(&mut rng));
        f.mark(c, 0.06);
    }
    eprintln!("mark 5000 x 3 tiers: {:.3} s", t.elapsed().as_secs_f64());
    let t = std::time::Instant::now();
    let mut hits = 0u64;
    for _ in 0..10_000_000 {
        let c = [0; 3].map(|_| crate::random::unit(&mut rng));
        hits += u64::from(f.contains(1, c));
    }
    eprintln!("10M lookups: {:.3} s ({hits})", t.elapsed().as_secs_f64());
}
