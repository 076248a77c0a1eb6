//! The size draw of SPEC R3 as a table: per axis, `n = floor(X)` with
//! `X ~ Normal(μ = (<l> - r) / r, σ²)` takes integer values with probabilities
//! `P(n = k) = Φ((k + 1 - μ) / σ) - Φ((k - μ) / σ)`. Draws `n < 1` are clamped to 1 (their
//! mass moves to `k = 1`) or redrawn (the distribution is conditioned on `n >= 1`).
//!
//! One uniform number per axis is inverted through the cumulative table, which gives exactly
//! this distribution (to the rounding of `Φ`, about `1e-16`) at a fraction of the cost of
//! drawing normals; [`crate::BlockShape::draw`] draws the normals themselves and is kept as
//! the check. `Φ` comes from `libm::erfc`, so the tables are the same on every platform.

use crate::block::BlockShape;
use crate::params::SmallDraw;
use crate::powder::SizeClass;
use crate::random::{self, Stream};
use rand::RngCore;

/// Tail mass below which the table is cut (far beyond any draw a run makes).
const TAIL: f64 = 1e-17;

/// The cumulative size distributions of one class, per axis.
#[derive(Debug, Clone, PartialEq)]
pub struct SizeTable {
    /// `cdf[a][i] = P(n <= first[a] + i)` on axis `a`; the last entry is 1.
    cdf: [Vec<f64>; 3],
    first: [u32; 3],
    /// Guide tables: `guide[a][j]` is the first `i` with `cdf[a][i] > j / GUIDE`, where the
    /// search for a uniform `u` in `[j / GUIDE, (j + 1) / GUIDE)` can start.
    guide: [Vec<u16>; 3],
    /// For [`SizeTable::draw_packed`]: `pure[a][j]` is the index `i` that every uniform with
    /// leading bits `j` ([`PREFIX_BITS`] of them) inverts to, or [`IMPURE`] when a step of
    /// the cumulative table falls inside that range.
    pure: [Vec<u16>; 3],
}

/// Leading bits of a uniform that [`SizeTable::draw_packed`] looks up first, per axis.
const PREFIX_BITS: u32 = 10;
/// Bits of a uniform below its leading [`PREFIX_BITS`] (53 in all, as [`random::unit`]).
const REST_BITS: u32 = 53 - PREFIX_BITS;
/// A prefix whose range holds a step of the cumulative table.
const IMPURE: u16 = u16::MAX;

/// Entries of each guide table.
const GUIDE: usize = 64;

/// `2^-53`: a 53-bit integer times this is a uniform of [`random::unit`]'s grid.
const UNIT: f64 = 1.0 / (1u64 << 53) as f64;

fn phi(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

impl SizeTable {
    /// The tables of a class.
    pub fn new(class: &SizeClass, r: f64, sigma2: f64, rule: SmallDraw) -> Self {
        let sd = sigma2.sqrt();
        let mut cdf: [Vec<f64>; 3] = Default::default();
        let mut first = [1u32; 3];
        for a in 0..3 {
            let mu = (class.mean_sides[a] - r) / r;
            if sd == 0.0 {
                first[a] = mu.floor().max(1.0) as u32;
                cdf[a] = vec![1.0];
                continue;
            }
            // P(X < k) for integer k.
            let below = |k: f64| phi((k - mu) / sd);
            let lost = below(1.0);
            let scale = match rule {
                SmallDraw::Clamp => 1.0,
                SmallDraw::Redraw => 1.0 / (1.0 - lost),
            };
            let mut k = 1.0f64;
            let mut c = Vec::new();
            loop {
                let p = match rule {
                    SmallDraw::Clamp => below(k + 1.0),
                    SmallDraw::Redraw => (below(k + 1.0) - lost) * scale,
                };
                if 1.0 - p < TAIL || k > mu + 40.0 * sd {
                    c.push(1.0);
                    break;
                }
                c.push(p);
                k += 1.0;
            }
            cdf[a] = c;
        }
        let guide = [0, 1, 2].map(|a| {
            let c = &cdf[a];
            (0..GUIDE)
                .map(|j| {
                    let u = j as f64 / GUIDE as f64;
                    c.iter().position(|&p| p > u).unwrap_or(c.len() - 1) as u16
                })
                .collect()
        });
        let mut table = SizeTable { cdf, first, guide, pure: Default::default() };
        table.pure = [0, 1, 2].map(|a| {
            let at = |v: u64| table.invert(a, v as f64 * UNIT);
            (0..1u64 << PREFIX_BITS)
                .map(|j| {
                    // The smallest and the largest 53-bit uniform with these leading bits.
                    let (lo, hi) = (at(j << REST_BITS), at(((j + 1) << REST_BITS) - 1));
                    if lo == hi {
                        lo as u16
                    } else {
                        IMPURE
                    }
                })
                .collect()
        });
        table
    }

    /// The first index `i` with `u < cdf[a][i]` (the last one if none).
    #[inline]
    fn invert(&self, a: usize, u: f64) -> usize {
        let c = &self.cdf[a];
        let start = self.guide[a][((u * GUIDE as f64) as usize).min(GUIDE - 1)] as usize;
        c[start..].iter().position(|&p| u < p).map_or(c.len() - 1, |k| start + k)
    }

    /// `P(n = first + i)` on axis `a`, for tests and reports.
    pub fn probabilities(&self, a: usize) -> Vec<(u32, f64)> {
        let c = &self.cdf[a];
        (0..c.len()).map(|i| (self.first[a] + i as u32, c[i] - if i == 0 { 0.0 } else { c[i - 1] })).collect()
    }

    /// One size draw: a uniform number per axis, inverted through the table.
    pub fn draw(&self, rng: &mut Stream) -> BlockShape {
        // Axes in order x, y, z: one uniform each (the order is part of the stream's use).
        let n = [0, 1, 2].map(|a| self.first[a] + self.invert(a, random::unit(rng)) as u32);
        BlockShape { n }
    }

    /// One size draw with exactly the distribution of [`SizeTable::draw`], from one random
    /// word in almost every draw (the fast engine's).
    ///
    /// `draw` inverts a 53-bit uniform `v / 2^53` per axis. Its leading `PREFIX_BITS` bits
    /// are uniform, and the rest are uniform and independent of them; so the leading bits of
    /// all three axes are taken from one word, and the rest are drawn (one more word) only
    /// when the table does not already know the answer from the leading bits alone, which
    /// is when a step of the cumulative distribution falls in their range (about one prefix
    /// in a hundred for the paper's classes).
    pub fn draw_packed(&self, rng: &mut Stream) -> BlockShape {
        let word = rng.next_u64();
        let n = [0, 1, 2].map(|a| {
            let j = (word >> (a as u32 * PREFIX_BITS)) & ((1 << PREFIX_BITS) - 1);
            let i = match self.pure[a][j as usize] {
                IMPURE => {
                    let v = (j << REST_BITS) | (rng.next_u64() >> (64 - REST_BITS));
                    self.invert(a, v as f64 * UNIT)
                }
                i => i as usize,
            };
            self.first[a] + i as u32
        });
        BlockShape { n }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_matches_drawn_normals() {
        // The table against floor(X) of drawn normals, for both small-draw rules and a class
        // whose draws often fall below 1.
        for (sides, rule) in [
            ([0.2, 0.2, 0.12], SmallDraw::Clamp),
            ([0.06, 0.06, 0.04], SmallDraw::Clamp),
            ([0.06, 0.06, 0.04], SmallDraw::Redraw),
        ] {
            let class = SizeClass { mean_sides: sides };
            let table = SizeTable::new(&class, 0.02, 0.3, rule);
            let mut rng = random::stream(21);
            let n = 60_000;
            let mut counts = std::collections::BTreeMap::<(usize, u32), usize>::new();
            for _ in 0..n {
                let s = BlockShape::draw(&mut rng, &class, 0.02, 0.3, rule);
                for a in 0..3 {
                    *counts.entry((a, s.n[a])).or_default() += 1;
                }
            }
            for a in 0..3 {
                let probs = table.probabilities(a);
                let total: f64 = probs.iter().map(|p| p.1).sum();
                assert!((total - 1.0).abs() < 1e-12);
                for (k, p) in probs {
                    let seen = *counts.get(&(a, k)).unwrap_or(&0) as f64 / n as f64;
                    let se = (p * (1.0 - p) / n as f64).sqrt();
                    assert!((seen - p).abs() <= 4.5 * se + 1e-4, "{sides:?} {rule:?} axis {a} n={k}: table {p}, drawn {seen}");
                }
            }
            // And the table's own draws have the table's mean.
            let mean: f64 = (0..n).map(|_| f64::from(table.draw(&mut rng).n[0])).sum::<f64>() / n as f64;
            let expect: f64 = table.probabilities(0).iter().map(|&(k, p)| f64::from(k) * p).sum();
            assert!((mean - expect).abs() < 0.02, "{mean} vs {expect}");
        }
    }

    #[test]
    fn packed_draw_inverts_the_same_uniforms() {
        // Every 53-bit uniform whose prefix the table calls pure inverts to the table's
        // answer (so `draw_packed` has `draw`'s distribution exactly), the prefixes at the
        // table's edges included; and few prefixes need the second word.
        for (sides, rule) in [([0.2, 0.2, 0.12], SmallDraw::Clamp), ([0.06, 0.06, 0.04], SmallDraw::Redraw)] {
            let t = SizeTable::new(&SizeClass { mean_sides: sides }, 0.02, 0.3, rule);
            let mut rng = random::stream(5);
            for a in 0..3 {
                let impure = t.pure[a].iter().filter(|&&i| i == IMPURE).count();
                assert!(impure > 0 && impure <= 24, "{sides:?} axis {a}: {impure} impure prefixes");
                for k in 0..200_000u64 {
                    let v = match k {
                        0 => 0,
                        1 => (1 << 53) - 1,
                        _ => rng.next_u64() >> 11,
                    };
                    let j = (v >> REST_BITS) as usize;
                    if t.pure[a][j] != IMPURE {
                        assert_eq!(t.pure[a][j] as usize, t.invert(a, v as f64 * UNIT), "{sides:?} axis {a} v {v}");
                    }
                }
            }
            // And the two draws agree in their frequencies.
            let n = 100_000;
            let mut counts = std::collections::BTreeMap::<(u8, usize, u32), f64>::new();
            for _ in 0..n {
                for (which, s) in [(0u8, t.draw(&mut rng)), (1, t.draw_packed(&mut rng))] {
                    for a in 0..3 {
                        *counts.entry((which, a, s.n[a])).or_default() += 1.0 / n as f64;
                    }
                }
            }
            for a in 0..3 {
                for (k, p) in t.probabilities(a) {
                    let (d, q) = (counts.get(&(0, a, k)).copied().unwrap_or(0.0), counts.get(&(1, a, k)).copied().unwrap_or(0.0));
                    let se = (2.0 * p * (1.0 - p) / n as f64).sqrt();
                    assert!((d - q).abs() <= 4.5 * se + 1e-9, "{sides:?} axis {a} n={k}: {d} vs {q}");
                }
            }
        }
    }

    /// R3 draws each axis on its own: in both draws the sizes of two axes are uncorrelated.
    /// Over 40,000 draws of each of two classes, every pair of axes has a sample correlation
    /// within 4.5 standard errors (`1/√n`, 0.0225) of 0. (A mutant taking all three axes of
    /// the packed draw from the same leading bits kept every marginal frequency right.)
    #[test]
    fn axes_are_drawn_independently() {
        for sides in [[0.2, 0.2, 0.12], [0.06, 0.06, 0.04]] {
            let t = SizeTable::new(&SizeClass { mean_sides: sides }, 0.02, 0.3, SmallDraw::Clamp);
            let mut rng = random::stream(31);
            let n = 40_000;
            for (name, packed) in [("draw", false), ("draw_packed", true)] {
                let draws: Vec<[f64; 3]> = (0..n)
                    .map(|_| if packed { t.draw_packed(&mut rng) } else { t.draw(&mut rng) })
                    .map(|s| s.n.map(f64::from))
                    .collect();
                let mean = |a: usize| draws.iter().map(|d| d[a]).sum::<f64>() / n as f64;
                let m = [mean(0), mean(1), mean(2)];
                let cov = |a: usize, b: usize| draws.iter().map(|d| (d[a] - m[a]) * (d[b] - m[b])).sum::<f64>() / n as f64;
                for (a, b) in [(0, 1), (0, 2), (1, 2)] {
                    let corr = cov(a, b) / (cov(a, a) * cov(b, b)).sqrt();
                    assert!(corr.abs() < 4.5 / (n as f64).sqrt(), "{sides:?} {name}: axes {a} and {b} correlate, {corr}");
                }
            }
        }
    }

    #[test]
    fn clamp_puts_the_lost_mass_on_one() {
        // mu = 1: half of the draws are below 1.
        let class = SizeClass { mean_sides: [0.04, 0.04, 0.04] };
        let t = SizeTable::new(&class, 0.02, 0.3, SmallDraw::Clamp);
        let p1 = t.probabilities(0)[0];
        assert_eq!(p1.0, 1);
        assert!((p1.1 - (phi(1.0 / 0.3f64.sqrt()))).abs() < 1e-12, "{p1:?}");
        let zero = SizeTable::new(&class, 0.02, 0.0, SmallDraw::Clamp);
        assert_eq!(zero.probabilities(2), vec![(1, 1.0)]);
    }
}
