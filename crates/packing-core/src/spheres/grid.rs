//! The exact conflict test of SPEC R17 and the cell list that answers it.
//!
//! Two spheres of diameters `d_i, d_j` conflict when their minimum-image centre distance is
//! at most `(d_i + d_j) / 2 + d_min` ([`conflict`]). A [`SphereGrid`] holds the spheres of
//! one class in cubic cells of side at least `d_hi + d_min`, `d_hi` the largest diameter the
//! class is expected to draw; a query scans the cells that the cube of half-side
//! `d_q / 2 + d_max / 2 + d_min` around it overlaps, with `d_max` the largest diameter ever
//! inserted, so the answer is exact whatever the cell side (two or three cells per axis when
//! the query is no larger than `d_hi`).

use crate::domain::{floor_to_isize, PeriodicBox};

/// The conflict test of R17 on a minimum-image difference `delta`: `|delta| <= s`, with
/// `s = (d_i + d_j) / 2 + d_min` (compared squared; every index and checker uses this).
#[inline]
pub fn conflict(delta: [f64; 3], d_i: f64, d_j: f64, d_min: f64) -> bool {
    let s = 0.5 * (d_i + d_j) + d_min;
    delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2] <= s * s
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    p: [f64; 3],
    d: f64,
    id: u32,
}

/// A cell list of spheres (centre, diameter, id) over the periodic domain.
#[derive(Debug, Clone)]
pub struct SphereGrid {
    domain: PeriodicBox,
    d_min: f64,
    m: usize,
    inv_w: f64,
    cells: Vec<Vec<Entry>>,
    max_d: f64,
    len: usize,
}

impl SphereGrid {
    /// An empty grid whose cells are at least `key` wide (`key > 0`, e.g. `d_hi + d_min`).
    pub fn new(domain: PeriodicBox, d_min: f64, key: f64) -> Self {
        let m = ((domain.side() / key).floor() as usize).clamp(1, 128);
        Self { domain, d_min, m, inv_w: m as f64 / domain.side(), cells: vec![Vec::new(); m * m * m], max_d: 0.0, len: 0 }
    }

    /// Spheres held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the grid is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    #[inline]
    fn cell(&self, p: [f64; 3]) -> usize {
        let c = |x: f64| ((x * self.inv_w) as usize).min(self.m - 1);
        (c(p[2]) * self.m + c(p[1])) * self.m + c(p[0])
    }

    /// Adds sphere `id` of diameter `d` centred at `p` (wrapped).
    pub fn insert(&mut self, id: u32, p: [f64; 3], d: f64) {
        let i = self.cell(p);
        self.cells[i].push(Entry { p, d, id });
        self.max_d = self.max_d.max(d);
        self.len += 1;
    }

    /// Removes sphere `id`, held at `p`; returns whether it was found.
    pub fn remove(&mut self, id: u32, p: [f64; 3]) -> bool {
        let i = self.cell(p);
        let cell = &mut self.cells[i];
        match cell.iter().position(|e| e.id == id) {
            Some(k) => {
                cell.swap_remove(k);
                self.len -= 1;
                true
            }
            None => false,
        }
    }

    /// Moves sphere `id` from `from` to `to`.
    pub fn relocate(&mut self, id: u32, from: [f64; 3], to: [f64; 3]) {
        let (a, b) = (self.cell(from), self.cell(to));
        if a == b {
            if let Some(e) = self.cells[a].iter_mut().find(|e| e.id == id) {
                e.p = to;
            }
            return;
        }
        let k = self.cells[a].iter().position(|e| e.id == id).expect("sphere held in its cell");
        let mut e = self.cells[a].swap_remove(k);
        e.p = to;
        self.cells[b].push(e);
    }

    /// Cells overlapped along one axis by `[x - reach, x + reach]`: (first, count).
    #[inline]
    fn span(&self, x: f64, reach: f64) -> (usize, usize) {
        let m = self.m as isize;
        let lo = floor_to_isize((x - reach) * self.inv_w);
        let hi = floor_to_isize((x + reach) * self.inv_w);
        (lo.rem_euclid(m) as usize, ((hi - lo + 1) as usize).min(self.m))
    }

    /// Whether a sphere of diameter `d` at `p` conflicts with a held sphere other than
    /// `ignore` (R17).
    pub fn conflicts(&self, p: [f64; 3], d: f64, ignore: u32) -> bool {
        if self.len == 0 {
            return false;
        }
        // A small margin keeps a conflict at exactly the reach from falling between cells.
        let reach = 0.5 * (d + self.max_d) + self.d_min + 1e-12;
        let (x0, nx) = self.span(p[0], reach);
        let (y0, ny) = self.span(p[1], reach);
        let (z0, nz) = self.span(p[2], reach);
        let m = self.m;
        for dz in 0..nz {
            let cz = (z0 + dz) % m;
            for dy in 0..ny {
                let cy = (y0 + dy) % m;
                for dx in 0..nx {
                    let cx = (x0 + dx) % m;
                    for e in &self.cells[(cz * m + cy) * m + cx] {
                        if e.id != ignore && conflict(self.domain.delta(p, e.p), d, e.d, self.d_min) {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random;

    /// The grid against a scan of every sphere, for random spheres and queries, with cell
    /// sides from much smaller to larger than the conflict distance.
    #[test]
    fn grid_matches_brute_force() {
        let domain = PeriodicBox::new(1.0);
        let d_min = 2.0 / 256.0;
        for (seed, key) in [(1u64, 0.05), (2, 0.13), (3, 0.3), (4, 0.9)] {
            let mut rng = random::stream(seed);
            let mut grid = SphereGrid::new(domain, d_min, key);
            let mut held = Vec::new();
            for id in 0..300u32 {
                let p = [0; 3].map(|_| random::unit(&mut rng));
                let d = 0.02 * (2 + random::index(&mut rng, 10)) as f64;
                grid.insert(id, p, d);
                held.push((id, p, d));
            }
            let mut hits = 0;
            for q in 0..3000 {
                let p = [0; 3].map(|_| random::unit(&mut rng));
                let d = 0.02 * (2 + random::index(&mut rng, 10)) as f64;
                let ignore = if q % 3 == 0 { (q % 300) as u32 } else { u32::MAX };
                let brute = held.iter().any(|&(id, c, dc)| id != ignore && conflict(domain.delta(p, c), d, dc, d_min));
                assert_eq!(grid.conflicts(p, d, ignore), brute, "seed {seed} key {key} query {q}");
                hits += usize::from(brute);
            }
            assert!(hits > 100 && hits < 2900, "a test with both outcomes: {hits}");
            // Moves and removals keep it exact.
            for &(id, p, _) in held.iter().take(100) {
                let to = [0; 3].map(|_| random::unit(&mut rng));
                grid.relocate(id, p, to);
                assert!(grid.remove(id, to));
            }
            assert_eq!(grid.len(), 200);
        }
    }

    /// R17's reach is the mean of the two diameters plus `d_min`: with unequal diameters (0.25
    /// and 0.125, `d_min` 0.0625) it is 0.25, not `max + d_min` (0.3125) nor `min + d_min`
    /// (0.1875); the distances are exact in binary.
    #[test]
    fn conflict_reach_is_the_mean_diameter_plus_d_min() {
        let at = |x: f64| [x, 0.0, 0.0];
        assert!(conflict(at(0.25), 0.25, 0.125, 0.0625));
        assert!(!conflict(at(0.25 + 1.0 / 1024.0), 0.25, 0.125, 0.0625));
        assert!(!conflict(at(0.28125), 0.125, 0.25, 0.0625), "not max(d_i, d_j) + d_min");
        assert!(conflict(at(0.1875), 0.125, 0.25, 0.0625));
        let domain = PeriodicBox::new(1.0);
        let mut g = SphereGrid::new(domain, 0.0625, 0.25);
        g.insert(0, [0.0625, 0.5, 0.5], 0.25);
        assert!(g.conflicts([0.8125, 0.5, 0.5], 0.125, u32::MAX), "0.25 across x = 0");
        assert!(!g.conflicts([0.8125 - 1.0 / 1024.0, 0.5, 0.5], 0.125, u32::MAX));
    }

    #[test]
    fn conflict_at_the_exact_distance_across_a_face() {
        let domain = PeriodicBox::new(1.0);
        let mut g = SphereGrid::new(domain, 0.125, 0.3);
        g.insert(0, [0.0625, 0.5, 0.5], 0.25);
        // Distance 0.375 across x = 0 equals (0.25 + 0.25) / 2 + 0.125: a conflict.
        assert!(g.conflicts([0.6875, 0.5, 0.5], 0.25, u32::MAX));
        assert!(!g.conflicts([0.6875 - 1.0 / 64.0, 0.5, 0.5], 0.25, u32::MAX));
        assert!(!g.conflicts([0.6875, 0.5, 0.5], 0.25, 0), "ignores its own sphere");
    }
}
