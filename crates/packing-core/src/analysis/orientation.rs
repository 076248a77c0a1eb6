//! Orientation statistics over all pairs of blocks, SPEC R14 (the paper's Table 5).
//!
//! For one angle `θ` (radians) of `B` blocks, over the `P = B (B − 1) / 2` pairs:
//!
//! ```text
//! <Δθ>  = (1/P) Σ_{i<j} |θ(i) − θ(j)|,
//! <Δθ²> = (1/P) Σ_{i<j} (θ(i) − θ(j))²,      variance = <Δθ²> − <Δθ>².
//! ```
//!
//! Both sums are computed exactly in `O(B log B)`: with the values sorted increasingly and
//! centred on their mean `m`, `Σ_{i<j} |θ(i) − θ(j)| = Σ_j (2j − B + 1)(θ(j) − m)`
//! (0-based `j`), and `Σ_{i<j} (θ(i) − θ(j))² = B Σ_j (θ(j) − m)²`. For angles uniform on a
//! width `w`, `<Δθ> = w/3` and the variance is `w²/18`.

use crate::block::Orientation;
use crate::rsa::Packing;
use serde::{Deserialize, Serialize};

/// Pair statistics of one angle (R14).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AngleStats {
    /// Pairs `P = B (B − 1) / 2`.
    pub pairs: u64,
    /// `<Δθ>`, radians.
    pub mean_abs_delta: f64,
    /// `<Δθ²>`, radians².
    pub mean_sq_delta: f64,
    /// `<Δθ²> − <Δθ>²`, radians² (clamped at 0 against rounding).
    pub variance: f64,
}

impl AngleStats {
    /// The statistics of `values` over all pairs, or `None` with fewer than two values.
    pub fn of(values: &[f64]) -> Option<AngleStats> {
        let b = values.len();
        if b < 2 {
            return None;
        }
        let n = b as f64;
        let m = values.iter().sum::<f64>() / n;
        let mut sorted: Vec<f64> = values.iter().map(|&x| x - m).collect();
        sorted.sort_by(f64::total_cmp);
        let abs_sum: f64 = sorted.iter().enumerate().map(|(j, &x)| (2.0 * j as f64 - n + 1.0) * x).sum();
        let sq_sum = n * sorted.iter().map(|&x| x * x).sum::<f64>();
        let p = n * (n - 1.0) / 2.0;
        let mean_abs_delta = (abs_sum / p).max(0.0);
        let mean_sq_delta = sq_sum / p;
        Some(AngleStats {
            pairs: (b as u64) * (b as u64 - 1) / 2,
            mean_abs_delta,
            mean_sq_delta,
            variance: (mean_sq_delta - mean_abs_delta * mean_abs_delta).max(0.0),
        })
    }

    /// The same statistics by the direct double sum over pairs (`O(B²)`, the test oracle).
    pub fn of_pairs(values: &[f64]) -> Option<AngleStats> {
        let b = values.len();
        if b < 2 {
            return None;
        }
        let (mut s1, mut s2) = (0.0, 0.0);
        for (i, &x) in values.iter().enumerate() {
            for &y in &values[i + 1..] {
                s1 += (x - y).abs();
                s2 += (x - y) * (x - y);
            }
        }
        let p = (b * (b - 1) / 2) as f64;
        let (m1, m2) = (s1 / p, s2 / p);
        Some(AngleStats { pairs: p as u64, mean_abs_delta: m1, mean_sq_delta: m2, variance: (m2 - m1 * m1).max(0.0) })
    }
}

/// The statistics of the three angles (one row of the paper's Table 5 per angle).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrientationStats {
    /// Of `θz`.
    pub z: AngleStats,
    /// Of `θx`.
    pub x: AngleStats,
    /// Of `θy`.
    pub y: AngleStats,
}

impl OrientationStats {
    /// The statistics of `orientations` over all pairs, or `None` with fewer than two.
    pub fn compute(orientations: &[Orientation]) -> Option<OrientationStats> {
        let of = |f: fn(&Orientation) -> f64| AngleStats::of(&orientations.iter().map(f).collect::<Vec<_>>());
        Some(OrientationStats { z: of(|o| o.theta_z)?, x: of(|o| o.theta_x)?, y: of(|o| o.theta_y)? })
    }

    /// The statistics of all blocks of a packing (all classes, as in Table 5).
    pub fn of(packing: &Packing) -> Option<OrientationStats> {
        let o: Vec<Orientation> = packing.blocks.iter().map(|b| b.orientation).collect();
        OrientationStats::compute(&o)
    }
}
