//! The diameter draw of SPEC R17: `d = (n + 1) r`, with `n` drawn as in R3 from the class's
//! longest mean side `l`: `n = floor(X)`, `X ~ Normal((l - r) / r, σ²)`, draws `n < 1`
//! clamped or redrawn (`small_draw`). So the mean diameter is about `l − r/2`, where the
//! paper's Table 6 caption says the mean diameters equal the longest sides: R17 leaves this
//! open, and [`DiameterRule::Round`] (`n = round(X)`, mean about `l`) is the other reading.
//!
//! The probabilities are those of one axis of [`SizeTable`] for the cube class `(l, l, l)`;
//! one uniform number is inverted through their cumulative sum, an exact equivalent of
//! drawing that axis (the table's other two axes would cost two draws for nothing).

use crate::params::SmallDraw;
use crate::powder::SizeClass;
use crate::random::{self, Stream};
use crate::sizes::SizeTable;
use serde::{Deserialize, Serialize};

/// How a sphere's `n` comes from its Gaussian draw `X ~ Normal((l − r) / r, σ²)` (SPEC R17;
/// the paper does not say).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DiameterRule {
    /// `n = floor(X)`, as for a block's side (R3), the SPEC's reading: mean diameter about
    /// `l − r/2`.
    #[default]
    Floor,
    /// `n = round(X) = floor(X + 1/2)`: mean diameter about `l`, as the paper's Table 6
    /// caption states ("the average diameters ... are equal to the longest side").
    Round,
}

impl DiameterRule {
    /// The SPEC's rule (left out of records, so that their bytes and hashes stay as before).
    pub fn is_floor(&self) -> bool {
        *self == DiameterRule::Floor
    }

    /// Its name in sweep files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            DiameterRule::Floor => "floor",
            DiameterRule::Round => "round",
        }
    }
}

/// The discrete diameter distribution of one class.
#[derive(Debug, Clone, PartialEq)]
pub struct DiameterTable {
    /// Possible diameters `(n + 1) r`, increasing.
    diameters: Vec<f64>,
    /// Their probabilities.
    probs: Vec<f64>,
    /// `cdf[i] = P(d <= diameters[i])`; the last entry is 1.
    cdf: Vec<f64>,
}

impl DiameterTable {
    /// The table for a class of mean sides `class` (its longest side is used) under
    /// [`DiameterRule::Floor`].
    pub fn new(class: &SizeClass, r: f64, sigma2: f64, rule: SmallDraw) -> Self {
        DiameterTable::with_rule(class, r, sigma2, rule, DiameterRule::Floor)
    }

    /// The table under either [`DiameterRule`]. `round(X) = floor(X + 1/2)`, and `X + 1/2` is
    /// the draw of the side `l + r/2`: [`DiameterRule::Round`] is the floor rule's table of
    /// that side, with the same clamp or redraw of `n < 1`.
    pub fn with_rule(class: &SizeClass, r: f64, sigma2: f64, rule: SmallDraw, diameter: DiameterRule) -> Self {
        let l = match diameter {
            DiameterRule::Floor => longest_side(class),
            DiameterRule::Round => longest_side(class) + 0.5 * r,
        };
        let cube = SizeClass { mean_sides: [l, l, l] };
        let table = SizeTable::new(&cube, r, sigma2, rule);
        let mut diameters = Vec::new();
        let mut probs = Vec::new();
        let mut cdf = Vec::new();
        let mut acc = 0.0;
        for (n, p) in table.probabilities(0) {
            acc += p;
            diameters.push(f64::from(n + 1) * r);
            probs.push(p);
            cdf.push(acc);
        }
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        Self { diameters, probs, cdf }
    }

    /// One diameter draw (one uniform number).
    #[inline]
    pub fn draw(&self, rng: &mut Stream) -> f64 {
        let u = random::unit(rng);
        let i = self.cdf.iter().position(|&c| u < c).unwrap_or(self.cdf.len() - 1);
        self.diameters[i]
    }

    /// `(diameter, probability)` pairs, increasing in diameter (some far-tail entries have
    /// probability 0 to the precision of `f64`).
    pub fn entries(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.diameters.iter().copied().zip(self.probs.iter().copied())
    }

    /// The largest diameter with a positive probability (the largest a draw can give).
    pub fn max_diameter(&self) -> f64 {
        self.entries().filter(|e| e.1 > 0.0).map(|e| e.0).fold(0.0, f64::max)
    }

    /// The largest diameter whose upper tail `P(d >= it)` is at least `tail`.
    pub fn upper_quantile(&self, tail: f64) -> f64 {
        let mut best = self.diameters[0];
        let mut above = 1.0;
        for (d, p) in self.entries() {
            if above >= tail {
                best = d;
            }
            above -= p;
        }
        best
    }

    /// The mean diameter.
    pub fn mean(&self) -> f64 {
        self.entries().map(|(d, p)| d * p).sum()
    }
}

/// The longest mean side of a class, the mean sphere size's reference (R17).
pub fn longest_side(class: &SizeClass) -> f64 {
    class.mean_sides.iter().copied().fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_one_axis_of_the_block_size_table() {
        let class = SizeClass { mean_sides: [0.2, 0.2, 0.12] };
        let t = DiameterTable::new(&class, 0.02, 0.3, SmallDraw::Clamp);
        let blocks = SizeTable::new(&SizeClass { mean_sides: [0.2; 3] }, 0.02, 0.3, SmallDraw::Clamp);
        for ((d, p), (n, q)) in t.entries().zip(blocks.probabilities(0)) {
            assert_eq!(d, f64::from(n + 1) * 0.02);
            assert_eq!(p, q);
        }
        // mu = 9: n is 8 or 9 with probability 0.466 each, so d is 0.18 or 0.2.
        assert!((t.mean() - 0.19).abs() < 0.002, "{}", t.mean());
        assert_eq!(t.upper_quantile(0.3), 0.2);
        assert!(t.max_diameter() <= 0.32);
        // The longest side, on whichever axis it lies (R17): the same table.
        for sides in [[0.12, 0.2, 0.2], [0.12, 0.06, 0.2], [0.2, 0.04, 0.04]] {
            assert_eq!(longest_side(&SizeClass { mean_sides: sides }), 0.2, "{sides:?}");
            assert_eq!(DiameterTable::new(&SizeClass { mean_sides: sides }, 0.02, 0.3, SmallDraw::Clamp), t, "{sides:?}");
        }
    }

    /// `Round` moves each probability to the rounded `n` of the same Gaussian: `P(n) =
    /// Φ(n + 1/2) − Φ(n − 1/2)` (computed here from `libm::erf`, not from the size table), and
    /// the mean diameter to the longest side.
    #[test]
    fn the_round_rule_rounds_the_same_gaussian() {
        let (r, sigma2) = (0.02, 0.3);
        let class = SizeClass { mean_sides: [0.2, 0.2, 0.12] };
        let t = DiameterTable::with_rule(&class, r, sigma2, SmallDraw::Clamp, DiameterRule::Round);
        let mu = (0.2 - r) / r;
        let phi = |x: f64| 0.5 * (1.0 + libm::erf((x - mu) / (2.0 * sigma2).sqrt()));
        for (d, p) in t.entries() {
            let n = (d / r).round() - 1.0;
            // n = 1 also takes the clamped draws below it (none to this precision at mu = 9).
            let expected = phi(n + 0.5) - if n <= 1.0 { 0.0 } else { phi(n - 0.5) };
            assert!((p - expected).abs() < 1e-12, "d = {d}: {p} vs {expected}");
        }
        assert!((t.mean() - 0.2).abs() < 1e-9, "{}", t.mean());
        let floor = DiameterTable::new(&class, r, sigma2, SmallDraw::Clamp);
        assert!((floor.mean() - (0.2 - 0.5 * r)).abs() < 1e-9, "{}", floor.mean());
        assert_eq!(DiameterTable::with_rule(&class, r, sigma2, SmallDraw::Clamp, DiameterRule::Floor), floor);
    }

    #[test]
    fn draws_follow_the_table() {
        let class = SizeClass { mean_sides: [0.06, 0.06, 0.04] };
        let t = DiameterTable::new(&class, 0.02, 0.3, SmallDraw::Clamp);
        let mut rng = random::stream(5);
        let n = 100_000;
        let draws: Vec<f64> = (0..n).map(|_| t.draw(&mut rng)).collect();
        for (d, p) in t.entries() {
            let seen = draws.iter().filter(|&&x| x == d).count() as f64 / n as f64;
            let se = (p * (1.0 - p) / n as f64).sqrt();
            assert!((seen - p).abs() <= 4.5 * se + 1e-5, "d = {d}: table {p}, drawn {seen}");
        }
        // Clamped: d >= 2r; P(d = 2r) = P(X < 2) = 1/2 for mu = 2.
        assert!(draws.iter().all(|&d| d >= 0.04 - 1e-15));
        assert!((t.entries().next().unwrap().1 - 0.5).abs() < 1e-12);
    }
}
