//! The exact prefilter of the sphere engine (SPEC R7 applied to R17): bitmaps over `M³`
//! cells of side `h = L / M`, one per *reference diameter* `d_ref` ("tier"). In the tier of
//! `d_ref`, a cell is marked only when every point of it lies within
//! `(d_j + d_ref) / 2 + d_min` of the centre of some frozen sphere `j` (one that will never
//! move again). The conflict distance grows with the trial's diameter, so a trial sphere of
//! diameter `d >= d_ref` centred in a marked cell surely conflicts, and can be rejected
//! without the exact check. A trial smaller than every tier skips the prefilter.
//!
//! A cell `[i h, (i + 1) h)³` lies in the ball of radius `R` about `c` iff its farthest
//! corner does; rows along x are marked as runs, from the half-chord
//! `sqrt(R² - f_y² - f_z²)` with `f` the farthest distances on y and z. `R` is reduced by
//! `1e-9` so rounding can only leave a cell unmarked, never mark a wrong one.

use super::bits::Bits;
use crate::domain::{ceil_to_isize, floor_to_isize, PeriodicBox};

const SAFETY: f64 = 1e-9;

#[derive(Debug, Clone)]
struct Tier {
    d_ref: f64,
    grid: Bits,
}

/// Bitmaps of cells where a sphere of at least a tier's diameter surely conflicts.
#[derive(Debug, Clone)]
pub struct Prefilter {
    m: usize,
    h: f64,
    inv_h: f64,
    d_min: f64,
    tiers: Vec<Tier>,
}

impl Prefilter {
    /// Empty bitmaps of `m³` cells over `domain` for the reference diameters `tiers`.
    pub fn new(domain: PeriodicBox, d_min: f64, m: usize, tiers: &[f64]) -> Self {
        let m = m.max(1);
        let mut f = Self { m, h: domain.side() / m as f64, inv_h: m as f64 / domain.side(), d_min, tiers: Vec::new() };
        f.set_tiers(tiers);
        f
    }

    /// Replaces the tiers by empty ones for `tiers` (sorted increasing internally); the
    /// caller marks the frozen spheres again.
    pub fn set_tiers(&mut self, tiers: &[f64]) {
        let mut t = tiers.to_vec();
        t.sort_by(f64::total_cmp);
        t.dedup();
        self.tiers = t.into_iter().map(|d_ref| Tier { d_ref, grid: Bits::new(self.m) }).collect();
    }

    /// The reference diameters, increasing.
    pub fn tiers(&self) -> Vec<f64> {
        self.tiers.iter().map(|t| t.d_ref).collect()
    }

    /// The tier that applies to a trial of diameter `d`: the largest `d_ref <= d`.
    #[inline]
    pub fn tier_for(&self, d: f64) -> Option<usize> {
        self.tiers.iter().rposition(|t| t.d_ref <= d)
    }

    /// Whether the cell holding `p` (wrapped) is marked in tier `tier`.
    #[inline]
    pub fn contains(&self, tier: usize, p: [f64; 3]) -> bool {
        let c = |x: f64| ((x * self.inv_h) as usize).min(self.m - 1);
        self.tiers[tier].grid.get(c(p[0]), c(p[1]), c(p[2]))
    }

    /// Fraction of cells marked in tier `tier`.
    pub fn marked_fraction(&self, tier: usize) -> f64 {
        let g = &self.tiers[tier].grid;
        g.count() as f64 / g.cells() as f64
    }

    /// Cells per side `M`.
    pub fn cells_per_side(&self) -> usize {
        self.m
    }

    /// Cell side `h = L / M`.
    pub fn cell_side(&self) -> f64 {
        self.h
    }

    /// Appends the flat indices `(k M + j) M + i` of the cells clear in tier `tier`.
    pub(super) fn clear_cells(&self, tier: usize, out: &mut Vec<u32>) {
        self.tiers[tier].grid.clear_cells(out);
    }

    /// Whether the cell of flat index `f` is marked in tier `tier`.
    #[inline]
    pub(super) fn marked_flat(&self, tier: usize, f: u32) -> bool {
        self.tiers[tier].grid.get_flat(f)
    }

    /// The cell `(i, j, k)` of a flat index.
    #[inline]
    pub(super) fn unflat(&self, tier: usize, f: u32) -> [usize; 3] {
        self.tiers[tier].grid.unflat(f)
    }

    /// Marks, in every tier, the cells where a sphere of the tier's diameter surely
    /// conflicts with the frozen sphere of diameter `d` at `c`.
    pub fn mark(&mut self, c: [f64; 3], d: f64) {
        let (h, inv_h) = (self.h, self.inv_h);
        let d_min = self.d_min;
        for tier in &mut self.tiers {
            let r = 0.5 * (d + tier.d_ref) + d_min - SAFETY;
            mark_ball(&mut tier.grid, c, r, h, inv_h);
        }
    }
}

/// The farthest distance from `x` to the cell `[i h, (i + 1) h]`.
#[inline]
fn far(x: f64, i: isize, h: f64) -> f64 {
    (i as f64 * h - x).abs().max(((i + 1) as f64 * h - x).abs())
}

/// Marks the cells lying wholly in the closed ball of radius `r` about `c`.
fn mark_ball(grid: &mut Bits, c: [f64; 3], r: f64, h: f64, inv_h: f64) {
    if r <= 0.0 {
        return;
    }
    // Cells wholly inside [x - s, x + s] on an axis: ceil((x - s) / h) ..= floor((x + s) / h) - 1.
    // (Exact integer rounding: without a rounding instruction `f64::ceil` is a library call.)
    let inner = |x: f64, s: f64| (ceil_to_isize((x - s) * inv_h), floor_to_isize((x + s) * inv_h) - 1);
    let (z0, z1) = inner(c[2], r);
    for k in z0..=z1 {
        let fz = far(c[2], k, h);
        let rz = r * r - fz * fz;
        if rz <= 0.0 {
            continue;
        }
        let (y0, y1) = inner(c[1], rz.sqrt());
        for j in y0..=y1 {
            let fy = far(c[1], j, h);
            let ry = rz - fy * fy;
            if ry <= 0.0 {
                continue;
            }
            let (i0, i1) = inner(c[0], ry.sqrt());
            if i0 <= i1 {
                grid.set_run(i0, i1, j, k);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random;
    use crate::spheres::grid::{conflict, SphereGrid};

    /// Soundness: a marked cell is a sure conflict. Random frozen spheres are marked; for
    /// random trial spheres whose cell is marked in their tier, the exact grid must agree,
    /// at many points of that cell (its corners included, pulled inside by 1e-12).
    #[test]
    fn a_marked_cell_is_always_a_true_conflict() {
        let domain = PeriodicBox::new(1.0);
        let d_min = 2.0 / 256.0;
        for (seed, m) in [(11u64, 256usize), (12, 100), (13, 37)] {
            let mut rng = random::stream(seed);
            let tiers = [0.04, 0.1, 0.18];
            let mut f = Prefilter::new(domain, d_min, m, &tiers);
            let mut grid = SphereGrid::new(domain, d_min, 0.3);
            for id in 0..60u32 {
                let c = [0; 3].map(|_| random::unit(&mut rng));
                let d = 0.02 * (2 + random::index(&mut rng, 9)) as f64;
                f.mark(c, d);
                grid.insert(id, c, d);
            }
            let h = 1.0 / m as f64;
            let (mut marked, mut tested) = (0, 0);
            for _ in 0..20_000 {
                let p = [0; 3].map(|_| random::unit(&mut rng));
                let d = 0.02 * (2 + random::index(&mut rng, 9)) as f64;
                let Some(t) = f.tier_for(d) else { continue };
                tested += 1;
                if !f.contains(t, p) {
                    continue;
                }
                marked += 1;
                assert!(grid.conflicts(p, d, u32::MAX), "seed {seed}: marked but free at {p:?}, d = {d}");
                // Every corner of the cell, too.
                let cell = p.map(|x| (x / h).floor());
                for corner in 0..8 {
                    let q = [0, 1, 2].map(|a| {
                        let up = (corner >> a) & 1 == 1;
                        domain.wrap(if up { (cell[a] + 1.0) * h - 1e-12 } else { cell[a] * h + 1e-12 })
                    });
                    assert!(grid.conflicts(q, d, u32::MAX), "seed {seed}: corner {q:?} of a marked cell is free");
                }
            }
            assert!(marked > tested / 10, "the prefilter must catch something: {marked} of {tested}");
        }
    }

    /// Tightness: the marked set of a lone sphere is the set of cells wholly in the ball,
    /// counted directly.
    #[test]
    fn marks_exactly_the_cells_inside_the_ball() {
        let domain = PeriodicBox::new(1.0);
        let m = 64;
        let h = 1.0 / m as f64;
        let c = [0.01, 0.5, 0.97]; // across two periodic faces
        let mut f = Prefilter::new(domain, 0.01, m, &[0.05]);
        f.mark(c, 0.15);
        let r: f64 = 0.5 * (0.15 + 0.05) + 0.01;
        let mut direct = 0;
        for k in 0..m {
            for j in 0..m {
                for i in 0..m {
                    let idx = [i, j, k];
                    let inside = (0..8).all(|corner| {
                        let q = [0, 1, 2].map(|a| (idx[a] + ((corner >> a) & 1)) as f64 * h);
                        let dd = domain.delta(c, q);
                        conflict(dd, 0.15, 0.05, 0.01) && (dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2]).sqrt() < r - 1e-6
                    });
                    direct += usize::from(inside);
                    if inside {
                        assert!(f.tiers[0].grid.get(i, j, k), "cell {idx:?} inside the ball but unmarked");
                    }
                }
            }
        }
        let count = f.tiers[0].grid.count() as usize;
        assert!(count >= direct && count <= direct + 200, "{count} marked, {direct} surely inside");
        assert!(f.tier_for(0.04).is_none() && f.tier_for(0.05) == Some(0));
    }
}
