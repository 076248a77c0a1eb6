//! Spherical shells `[r, r + Δr)` around a block, from `r = 0` up to `L/2` (SPEC R13, R15).
//!
//! Shell `k` is `[k Δr, min((k + 1) Δr, L/2))`: all shells have width `Δr` except the last,
//! which is cut at `L/2` when `L/2` is not a multiple of `Δr` (the paper's `Δr = 5/256`,
//! `L = 1`: 25 full shells and a last one of width `0.6 Δr`). Up to `L/2` every shell lies
//! inside the minimum-image cube, so its volume is the exact `(4π/3)(r_hi³ − r_lo³)` and a
//! uniform random set of points fills it in proportion.

use serde::{Deserialize, Serialize};

/// The paper's shell width `Δr = 5/256` (SPEC R13).
pub const PAPER_SHELL_WIDTH: f64 = 5.0 / 256.0;

/// The shells of an RDF: width `dr`, cut at `r_max = L/2`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Shells {
    /// Shell width `Δr`.
    pub dr: f64,
    /// The largest distance counted (exclusive), `L/2`.
    pub r_max: f64,
}

impl Shells {
    /// Shells of width `dr` up to `L/2` for a domain of side `side`. The caller guarantees
    /// `0 < dr` and `side > 0`, both finite.
    pub fn new(dr: f64, side: f64) -> Self {
        debug_assert!(dr > 0.0 && dr.is_finite() && side > 0.0 && side.is_finite());
        Shells { dr, r_max: 0.5 * side }
    }

    /// Number of shells, the last one possibly narrower.
    pub fn count(&self) -> usize {
        // A relative tolerance keeps `L/2 = k Δr` (up to rounding) at exactly k shells.
        let q = self.r_max / self.dr;
        let k = q.floor();
        let n = if q - k > 1e-9 * q.max(1.0) { k + 1.0 } else { k };
        (n as usize).max(1)
    }

    /// The inner radius of shell `k`.
    pub fn r_lo(&self, k: usize) -> f64 {
        k as f64 * self.dr
    }

    /// The outer radius of shell `k` (`L/2` for the last).
    pub fn r_hi(&self, k: usize) -> f64 {
        if k + 1 >= self.count() {
            self.r_max
        } else {
            (k + 1) as f64 * self.dr
        }
    }

    /// The exact shell volume `(4π/3)(r_hi³ − r_lo³)`.
    pub fn volume(&self, k: usize) -> f64 {
        let (a, b) = (self.r_lo(k), self.r_hi(k));
        4.0 / 3.0 * std::f64::consts::PI * (b * b * b - a * a * a)
    }

    /// The shell holding distance `d`, or `None` when `d >= L/2` (or `d` is not a number).
    #[inline]
    pub fn index(&self, d: f64) -> Option<usize> {
        self.indexer().index(d)
    }

    /// A precomputed [`Shells::index`] for pair loops.
    pub fn indexer(&self) -> ShellIndex {
        ShellIndex { dr: self.dr, r_max: self.r_max, last: self.count() - 1 }
    }
}

/// [`Shells::index`] with the shell count computed once.
#[derive(Debug, Clone, Copy)]
pub struct ShellIndex {
    dr: f64,
    r_max: f64,
    last: usize,
}

impl ShellIndex {
    /// The shell holding distance `d`, or `None` when `d >= L/2` (or `d` is not a number).
    #[inline(always)]
    pub fn index(&self, d: f64) -> Option<usize> {
        // Written so that NaN also falls outside.
        if d < self.r_max {
            Some(self.bin(d))
        } else {
            None
        }
    }

    /// The shell of a distance known to be in `[0, L/2)`.
    #[inline(always)]
    pub fn bin(&self, d: f64) -> usize {
        // `d / dr` of a distance just below `L/2` may round up to the count.
        ((d / self.dr) as usize).min(self.last)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_shells_cut_at_half_the_box() {
        let s = Shells::new(PAPER_SHELL_WIDTH, 1.0);
        assert_eq!(s.count(), 26);
        assert_eq!(s.r_hi(25), 0.5);
        assert!((s.r_lo(25) - 25.0 * 5.0 / 256.0).abs() < 1e-15);
        let total: f64 = (0..s.count()).map(|k| s.volume(k)).sum();
        assert!((total - 4.0 / 3.0 * std::f64::consts::PI * 0.125).abs() < 1e-12);
        assert_eq!(s.index(0.0), Some(0));
        assert_eq!(s.index(0.4999999), Some(25));
        assert_eq!(s.index(0.5), None);
        assert_eq!(s.index(f64::NAN), None);
        // An exact multiple gives no sliver shell.
        assert_eq!(Shells::new(0.1, 1.0).count(), 5);
    }
}
