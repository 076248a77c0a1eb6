//! Skipping doomed trials (SPEC R7: "skipping trials that provably fail"), for the fast
//! engine once the prefilter is nearly closed and no sphere is diffusing.
//!
//! A trial draws a diameter, whose tier `t` (the largest reference diameter not above it,
//! see [`super::Prefilter`]) has probability `P_t`, and a centre uniform in the domain. With
//! `L_t` the cells listed as open in tier `t` when its list was built (a superset of the
//! open ones, as marks are never removed), the trial surely fails when its centre is not in
//! a listed cell: probability `q = Σ_t P_t (1 - |L_t| / M³)`. While no trial succeeds the
//! state does not change (no sweep runs: no sphere is active), so the number of such trials
//! before the next other one is geometric, `P(k) = q^k (1 - q)`. That trial is drawn from the
//! conditional distribution: tier `t` with weight `P_t |L_t| / M³` (a diameter below every
//! tier with weight `P_none`, centred anywhere), a listed cell uniformly, a centre uniform in
//! it and a diameter from the tier's conditional distribution; then checked in full. A
//! listed cell marked since is a failed trial, and the list is rebuilt when half of the picks
//! find such cells.

use super::insertion::SphereSim;
use super::DiameterTable;
use crate::random;

/// Below this open fraction in every tier the lists are built.
pub(super) const OPEN_LIST_BELOW: f64 = 1.0 / 16.0;

/// The diameter draw split by prefilter tier.
#[derive(Debug, Clone)]
pub(super) struct TierDraw {
    /// `P_t` for each tier, then `P_none` last.
    weight: Vec<f64>,
    /// For each tier, then for "none": the diameters and their conditional cdf.
    cond: Vec<(Vec<f64>, Vec<f64>)>,
}

impl TierDraw {
    pub(super) fn new(table: &DiameterTable, tiers: &[f64]) -> Self {
        let slot = |d: f64| tiers.iter().rposition(|&t| t <= d).unwrap_or(tiers.len());
        let mut weight = vec![0.0; tiers.len() + 1];
        let mut cond = vec![(Vec::new(), Vec::new()); tiers.len() + 1];
        for (d, p) in table.entries() {
            let s = slot(d);
            weight[s] += p;
            cond[s].0.push(d);
            cond[s].1.push(weight[s]);
        }
        for (s, (_, cdf)) in cond.iter_mut().enumerate() {
            for c in cdf.iter_mut() {
                *c /= weight[s];
            }
            if let Some(last) = cdf.last_mut() {
                *last = 1.0;
            }
        }
        Self { weight, cond }
    }

    /// A diameter from the distribution conditioned on slot `s` (a tier, or `tiers.len()`).
    fn draw(&self, s: usize, rng: &mut random::Stream) -> f64 {
        let (d, cdf) = &self.cond[s];
        let u = random::unit(rng);
        d[cdf.iter().position(|&c| u < c).unwrap_or(cdf.len() - 1)]
    }
}

/// Cells open in each tier when its list was built, and picks that found them marked since.
#[derive(Debug, Clone)]
pub(super) struct OpenLists {
    cells: Vec<Vec<u32>>,
    stale: Vec<usize>,
}

impl SphereSim<'_> {
    /// Whether doomed trials may be skipped now (building the lists when due).
    pub(super) fn can_skip(&mut self) -> bool {
        if !self.skip || !self.active.is_empty() {
            return false;
        }
        let (Some(f), Some(_)) = (&self.prefilter, &self.tier_draw) else { return false };
        if self.open.is_none() {
            let tiers = f.tiers().len();
            if tiers == 0 || (0..tiers).any(|t| 1.0 - f.marked_fraction(t) >= self.open_below) {
                return false;
            }
            let cells = (0..tiers)
                .map(|t| {
                    let mut c = Vec::new();
                    f.clear_cells(t, &mut c);
                    c
                })
                .collect();
            self.open = Some(OpenLists { cells, stale: vec![0; tiers] });
        }
        true
    }

    fn listed_weights(&self) -> (f64, impl Iterator<Item = f64> + '_) {
        let f = self.prefilter.as_ref().expect("skipping needs the prefilter");
        let total = (f.cells_per_side() as f64).powi(3);
        let draw = self.tier_draw.as_ref().expect("skipping needs the tier draw");
        let open = self.open.as_ref().expect("skipping needs the open lists");
        let none = *draw.weight.last().unwrap_or(&0.0);
        let w = open.cells.iter().zip(&draw.weight).map(move |(c, p)| p * c.len() as f64 / total);
        (none, w)
    }

    /// Draws how many trials in a row surely fail (centre in an unlisted cell of their
    /// tier), capped at `cap`.
    pub(super) fn skip_doomed(&mut self, cap: u64) -> u64 {
        let (none, w) = self.listed_weights();
        let pass = none + w.sum::<f64>();
        if pass <= 0.0 {
            return cap;
        }
        if pass >= 1.0 {
            return 0;
        }
        // The number of doomed trials before one that is not: P(k) = q^k (1 - q).
        let u = 1.0 - random::unit(&mut self.rng); // in (0, 1]
        let k = (libm::log(u) / libm::log1p(-pass)).floor();
        if k >= cap as f64 {
            cap
        } else {
            k as u64
        }
    }

    /// The trial after a skip: `(centre, diameter)` drawn given that it is not surely
    /// doomed, or `None` (a failed trial) when its listed cell has been marked since.
    pub(super) fn open_trial(&mut self) -> Option<([f64; 3], f64)> {
        let (none, w) = self.listed_weights();
        let weights: Vec<f64> = w.collect();
        let pass = none + weights.iter().sum::<f64>();
        let mut u = random::unit(&mut self.rng) * pass;
        let tier = weights.iter().position(|&x| {
            if u < x {
                true
            } else {
                u -= x;
                false
            }
        });
        let draw = self.tier_draw.as_ref().expect("tier draw");
        let Some(t) = tier else {
            // A diameter below every tier: no cell is doomed for it.
            let d = draw.draw(weights.len(), &mut self.rng);
            return Some((self.draw_position(), d));
        };
        let f = self.prefilter.as_ref().expect("prefilter");
        let open = self.open.as_mut().expect("open lists");
        let k = random::index(&mut self.rng, open.cells[t].len());
        let cell = open.cells[t][k];
        if f.marked_flat(t, cell) {
            self.stats.sieve_rejections += 1;
            open.stale[t] += 1;
            if open.stale[t] * 2 > open.cells[t].len() {
                open.cells[t].clear();
                f.clear_cells(t, &mut open.cells[t]);
                open.stale[t] = 0;
            }
            return None;
        }
        let ijk = f.unflat(t, cell);
        let h = f.cell_side();
        let mut p = [0.0; 3];
        for a in 0..3 {
            p[a] = self.domain.wrap((ijk[a] as f64 + random::unit(&mut self.rng)) * h);
        }
        let d = draw.draw(t, &mut self.rng);
        Some((p, d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::SmallDraw;
    use crate::powder::SizeClass;

    #[test]
    fn tier_split_preserves_the_distribution() {
        let table = DiameterTable::new(&SizeClass { mean_sides: [0.2, 0.2, 0.12] }, 0.02, 0.3, SmallDraw::Clamp);
        let tiers = [0.16, 0.18, 0.2];
        let t = TierDraw::new(&table, &tiers);
        assert!((t.weight.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // P(d >= 0.2) = P(n >= 9) = 1/2 for mu = 9.
        assert!((t.weight[2] - 0.5).abs() < 1e-9, "{:?}", t.weight);
        let mut rng = random::stream(2);
        for _ in 0..1000 {
            let d = t.draw(1, &mut rng);
            assert_eq!(d, 0.18);
            assert!(t.draw(2, &mut rng) >= 0.2 && t.draw(3, &mut rng) < 0.16);
        }
    }
}
