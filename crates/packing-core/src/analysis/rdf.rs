//! Radial distribution functions between block types, SPEC R13.
//!
//! Distances are between centres of mass (minimum image), counted in the [`Shells`]
//! `[r, r + Δr)` up to `L/2` (or a shorter `r_max`, [`Rdf::compute_in`]). For types `a`
//! (the centre block) and `b` (its neighbours):
//!
//! ```text
//! g_ab(r) = S_ab(r) / (ρ_b V_shell(r)),   S_ab(r) = C_ab(r) / N_a,
//! ρ_b = N_b / V              (a ≠ b),
//! ρ_b = (N_b − 1) / V        (a = b),
//! ```
//!
//! with `C_ab(r)` the number of ordered pairs (a block of type `a`, another of type `b`) in
//! the shell and `V_shell` the exact shell volume. Hence `g_ab = V C_ab / (N_a N_b V_shell)`
//! for `a ≠ b`: the normalisation is the SPEC's `ρ₂ = N₂ / V`, symmetric (`g_ls = g_sl`), and
//! tends to 1 for two independent uniform sets. The paper's equation writes `N₁ / V` instead,
//! which would multiply `g_ls` by `N_s / N_l`. The function among all blocks, `g`, uses
//! `N (N − 1)`. A uniform random set of points gives `g ≈ 1` in every shell.
//!
//! The types are the size classes (`l` = class 0, `s` = class 1; any number of classes is
//! handled). A partial function is absent when it has no pairs to count (a type with no
//! block, or a single block of a same-type function).

use super::pair_functions::{pair_sums, PairSums};
use super::shells::Shells;
use super::NEVER;
use crate::domain::PeriodicBox;
use crate::rsa::Packing;
use serde::{Deserialize, Serialize};
use std::sync::atomic::AtomicBool;

/// The partial RDF of one pair of types.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PartialRdf {
    /// The centre type (class index), `a <= b`.
    pub a: u32,
    /// The neighbour type.
    pub b: u32,
    /// Unordered pairs counted in each shell.
    pub pairs: Vec<u64>,
    /// `g_ab` per shell; `None` when the pair of types has no pairs at all.
    pub g: Option<Vec<f64>>,
}

/// Radial distribution functions of one packing (R13).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rdf {
    /// The shells.
    pub shells: Shells,
    /// Blocks of each type.
    pub counts: Vec<usize>,
    /// Unordered pairs counted in each shell, all types.
    pub pairs: Vec<u64>,
    /// `g` among all blocks, per shell (zeros with fewer than two blocks).
    pub g: Vec<f64>,
    /// The partial functions for every `a <= b`, in order `(0,0), (0,1), …, (1,1), …`.
    pub partials: Vec<PartialRdf>,
}

impl Rdf {
    /// The RDFs of points `centres` with type labels `types` (same length) in `domain`, with
    /// shells of width `dr` up to `L/2`.
    ///
    /// # Panics
    /// If `centres` and `types` differ in length.
    pub fn compute(centres: &[[f64; 3]], types: &[u32], domain: &PeriodicBox, dr: f64) -> Rdf {
        Rdf::compute_in(centres, types, domain, Shells::new(dr, domain.side()))
    }

    /// [`Rdf::compute`] in the given shells (up to their `r_max <= L/2`).
    ///
    /// # Panics
    /// If `centres` and `types` differ in length.
    pub fn compute_in(centres: &[[f64; 3]], types: &[u32], domain: &PeriodicBox, shells: Shells) -> Rdf {
        Rdf::compute_in_until(centres, types, domain, shells, &NEVER).expect("never stopped")
    }

    /// [`Rdf::compute_in`], or `None` once `stop` is set (looked at before each point's row).
    ///
    /// # Panics
    /// If `centres` and `types` differ in length.
    pub fn compute_in_until(
        centres: &[[f64; 3]],
        types: &[u32],
        domain: &PeriodicBox,
        shells: Shells,
        stop: &AtomicBool,
    ) -> Option<Rdf> {
        assert_eq!(centres.len(), types.len(), "one type label per centre");
        Some(Rdf::from_sums(&pair_sums(centres, types, None, domain, &shells, 0.0, stop)?, shells, domain))
    }

    /// The RDFs from the pair counts of the pass of [`super::pair_functions`].
    pub(crate) fn from_sums(sums: &PairSums, shells: Shells, domain: &PeriodicBox) -> Rdf {
        let (k, counts, hist) = (sums.types, &sums.counts, &sums.hist);
        let bins = shells.count();
        let v = domain.volume();
        let pairs = sums.pairs(bins);
        let mut partials = Vec::new();
        for a in 0..k {
            for b in a..k {
                let h = &hist[(a * k + b) * bins..(a * k + b + 1) * bins];
                let unordered = if a == b { counts[a] * counts[a].saturating_sub(1) / 2 } else { counts[a] * counts[b] };
                partials.push(PartialRdf {
                    a: a as u32,
                    b: b as u32,
                    pairs: h.to_vec(),
                    g: (unordered > 0).then(|| normalise(h.iter().map(|&c| c as f64), &shells, v, unordered as f64)),
                });
            }
        }
        let n: usize = counts.iter().sum();
        let g = normalise(pairs.iter().map(|&c| c as f64), &shells, v, (n * n.saturating_sub(1) / 2).max(1) as f64);
        Rdf { shells, counts: counts.clone(), pairs, g, partials }
    }

    /// The RDFs of a packing's centres of mass, typed by size class.
    pub fn of(packing: &Packing, dr: f64) -> Rdf {
        Rdf::of_in(packing, Shells::new(dr, packing.domain().side()))
    }

    /// [`Rdf::of`] in the given shells.
    pub fn of_in(packing: &Packing, shells: Shells) -> Rdf {
        Rdf::of_in_until(packing, shells, &NEVER).expect("never stopped")
    }

    /// [`Rdf::of_in`], or `None` once `stop` is set (looked at before each block's row).
    /// Every class of the powder is a type ([`Rdf::with_types`]), blocks or none.
    pub fn of_in_until(packing: &Packing, shells: Shells, stop: &AtomicBool) -> Option<Rdf> {
        let (centres, types) = centres_and_classes(packing);
        let rdf = Rdf::compute_in_until(&centres, &types, &packing.domain(), shells, stop)?;
        Some(rdf.with_types(packing.spec.powder.classes.len()))
    }

    /// The same functions with at least `k` types: a type above the largest label (a class
    /// that placed no block) gets its count 0 and its partials, without pairs and absent, so
    /// that the partials follow the powder's classes, not those that placed blocks.
    pub fn with_types(mut self, k: usize) -> Rdf {
        if k <= self.counts.len() {
            return self;
        }
        self.counts.resize(k, 0);
        let bins = self.shells.count();
        let mut partials = Vec::with_capacity(k * (k + 1) / 2);
        for a in 0..k as u32 {
            for b in a..k as u32 {
                let known = self.partials.iter().position(|p| p.a == a && p.b == b);
                partials.push(match known {
                    Some(i) => self.partials[i].clone(),
                    None => PartialRdf { a, b, pairs: vec![0; bins], g: None },
                });
            }
        }
        self.partials = partials;
        self
    }

    /// The partial function `g_ab` (either order), if it has pairs.
    pub fn partial(&self, a: u32, b: u32) -> Option<&[f64]> {
        let (a, b) = (a.min(b), a.max(b));
        self.partials.iter().find(|p| p.a == a && p.b == b).and_then(|p| p.g.as_deref())
    }

    /// `g_ll`: among the blocks of class 0.
    pub fn g_ll(&self) -> Option<&[f64]> {
        self.partial(0, 0)
    }

    /// `g_ls`: class-1 blocks around class-0 blocks (symmetric, see the module docs).
    pub fn g_ls(&self) -> Option<&[f64]> {
        self.partial(0, 1)
    }

    /// `g_ss`: among the blocks of class 1.
    pub fn g_ss(&self) -> Option<&[f64]> {
        self.partial(1, 1)
    }
}

/// `g = V C / (P V_shell)` with `P` the number of unordered pairs of the two sets (`N_a N_b`,
/// or `N (N − 1) / 2` within one set) and `C` the unordered pairs in the shell: the same as
/// `S / (ρ₂ V_shell)` of R13.
pub(crate) fn normalise(hist: impl Iterator<Item = f64>, shells: &Shells, volume: f64, pairs: f64) -> Vec<f64> {
    hist.enumerate().map(|(s, c)| volume * c / (pairs * shells.volume(s))).collect()
}

/// A packing's centres of mass (R4) and class labels, in placement order.
pub fn centres_and_classes(packing: &Packing) -> (Vec<[f64; 3]>, Vec<u32>) {
    let domain = packing.domain();
    let r = packing.spec.params.radius;
    packing.blocks.iter().map(|b| (b.centre_of_mass(r, &domain), b.class)).unzip()
}

#[cfg(test)]
mod empty_tests {
    use super::*;

    #[test]
    fn no_points_give_no_pairs_and_no_panic() {
        let domain = PeriodicBox::new(1.0);
        let rdf = Rdf::compute(&[], &[], &domain, 5.0 / 256.0);
        assert!(rdf.counts.is_empty());
        assert!(rdf.pairs.iter().all(|&p| p == 0));
        let none = super::super::correlation::Correlation::compute(&[], &[], &domain, 5.0 / 256.0, 1e-4, None);
        assert!(none.g.iter().all(|g| !g.is_finite() || *g == 0.0));
        let one = Rdf::compute(&[[0.5, 0.5, 0.5]], &[0], &domain, 5.0 / 256.0);
        assert_eq!(one.counts, vec![1]);
        assert!(one.pairs.iter().all(|&p| p == 0));
    }
}
