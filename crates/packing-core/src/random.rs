//! The random stream: one ChaCha8 generator per realization, seeded from its 64-bit seed, and
//! the few draws the model needs (SPEC R3, R4).
//!
//! The draws are written here on top of raw `u64` outputs, with transcendental functions from
//! `libm` (pure Rust), so that the same seed gives the same bits on every platform and a
//! `rand` upgrade that changes its distributions cannot change our results. Only the raw
//! ChaCha stream is trusted, and a test pins it.

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The generator behind every realization.
pub type Stream = ChaCha8Rng;

/// The generator for a realization's seed.
pub fn stream(seed: u64) -> Stream {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Uniform in `[0, 1)` with 53 random bits.
#[inline]
pub fn unit(rng: &mut Stream) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Uniform in `[lo, hi)`.
#[inline]
pub fn uniform(rng: &mut Stream, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * unit(rng)
}

/// Uniform in `[-a, a]` (exactly 0 when `a == 0`, without consuming the stream).
#[inline]
pub fn symmetric(rng: &mut Stream, a: f64) -> f64 {
    if a == 0.0 {
        0.0
    } else {
        a * (2.0 * unit(rng) - 1.0)
    }
}

/// An index uniform in `0..n` (bias below `2^-53 n`).
#[inline]
pub fn index(rng: &mut Stream, n: usize) -> usize {
    ((unit(rng) * n as f64) as usize).min(n - 1)
}

/// A standard normal deviate (Marsaglia's polar method; one value per call, the partner
/// value is discarded so that each call's stream use depends on nothing but the stream).
pub fn standard_normal(rng: &mut Stream) -> f64 {
    loop {
        let u = 2.0 * unit(rng) - 1.0;
        let v = 2.0 * unit(rng) - 1.0;
        let s = u * u + v * v;
        if s > 0.0 && s < 1.0 {
            return u * libm::sqrt(-2.0 * libm::log(s) / s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pins the raw stream: if a crate upgrade changes it, every stored result changes.
    #[test]
    fn chacha_stream_is_pinned() {
        let mut rng = stream(7);
        let first: Vec<u64> = (0..3).map(|_| rng.next_u64()).collect();
        assert_eq!(first, PINNED_SEED7, "the ChaCha8 stream for seed 7 changed");
    }

    // Recorded from rand_chacha 0.9.0, ChaCha8Rng::seed_from_u64(7).
    const PINNED_SEED7: [u64; 3] = [PIN0, PIN1, PIN2];
    include!("random_pins.rs");

    #[test]
    fn normal_moments() {
        let mut rng = stream(1);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // Standard errors: 1/sqrt(n) = 0.0022 for the mean, sqrt(2/n) = 0.0032 for the variance.
        assert!(mean.abs() < 4.0 * 0.0023, "mean {mean}");
        assert!((var - 1.0).abs() < 4.0 * 0.0032, "variance {var}");
    }

    #[test]
    fn unit_and_index_ranges() {
        let mut rng = stream(3);
        let mut counts = [0usize; 3];
        for _ in 0..30_000 {
            let u = unit(&mut rng);
            assert!((0.0..1.0).contains(&u));
            counts[index(&mut rng, 3)] += 1;
        }
        // Each count is Binomial(30000, 1/3): sd = 81.6.
        for c in counts {
            assert!((c as f64 - 10_000.0).abs() < 4.0 * 81.7, "{counts:?}");
        }
        assert_eq!(symmetric(&mut rng, 0.0), 0.0);
    }
}
