//! A cell list of sphere centres with cells at least `D` wide, so a conflict (R6) can only
//! come from the cells that the cube `[p - D, p + D]` overlaps: two or three per axis.

use super::{SphereIndex, NO_BLOCK};
use crate::domain::{floor_to_isize, trunc_to_index, PeriodicBox};

#[derive(Debug, Clone, Copy)]
struct Entry {
    p: [f64; 3],
    block: u32,
}

/// The exact conflict index of both engines (SPEC R7).
#[derive(Debug, Clone)]
pub struct CellGrid {
    domain: PeriodicBox,
    reach: f64,
    cells_per_side: usize,
    inv_width: f64,
    cells: Vec<Vec<Entry>>,
    len: usize,
}

impl CellGrid {
    /// An empty grid for conflict distance `reach = D` (`0 < D < L / 2`).
    pub fn new(domain: PeriodicBox, reach: f64) -> Self {
        let m = ((domain.side() / reach).floor() as usize).clamp(1, 256);
        Self { domain, reach, cells_per_side: m, inv_width: m as f64 / domain.side(), cells: vec![Vec::new(); m * m * m], len: 0 }
    }

    /// Number of indexed spheres.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no sphere is indexed.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    #[inline]
    fn cell_of(&self, x: f64) -> usize {
        trunc_to_index(x * self.inv_width).min(self.cells_per_side - 1)
    }

    #[inline]
    fn flat(&self, c: [usize; 3]) -> usize {
        (c[2] * self.cells_per_side + c[1]) * self.cells_per_side + c[0]
    }

    /// The cells overlapped along one axis by `[x - D, x + D]`, wrapped, as (first, count).
    #[inline]
    fn span(&self, x: f64) -> (usize, usize) {
        let m = self.cells_per_side as isize;
        let lo = floor_to_isize((x - self.reach) * self.inv_width);
        let hi = floor_to_isize((x + self.reach) * self.inv_width);
        let count = ((hi - lo + 1) as usize).min(self.cells_per_side);
        (lo.rem_euclid(m) as usize, count)
    }
}

/// Reusable buffers for [`CellGrid::any_conflict_batched`].
#[derive(Debug, Clone, Default)]
pub struct BatchScratch {
    /// Open addressing from a cell to its group: `(epoch, cell, group)` per slot; a slot whose
    /// epoch is not the current one is empty, so the table is never cleared.
    table: Vec<(u32, u32, u32)>,
    epoch: u32,
    /// Per group: its cell, and (counts, then ends, then) the start of its members in `order`.
    groups: Vec<(u32, u32)>,
    /// The group of each sphere, then the spheres ordered by group.
    member: Vec<u32>,
    order: Vec<u32>,
    near: Vec<[f64; 3]>,
}

impl BatchScratch {
    /// Groups the spheres by their cells (`cells` yields sphere `i`'s cell), the groups in
    /// order of first appearance ([`Self::members`]). A counting sort through a hash table: linear in the spheres,
    /// where sorting them by cell cost more than the conflict checks it saved.
    fn group(&mut self, cells: impl ExactSizeIterator<Item = u32>) {
        let n = cells.len();
        let size = (2 * n).next_power_of_two().max(16);
        if self.table.len() < size {
            self.table = vec![(0, 0, 0); size];
            self.epoch = 0;
        }
        let size = self.table.len();
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.table.fill((0, 0, 0));
            self.epoch = 1;
        }
        let (epoch, mask, shift) = (self.epoch, size - 1, 32 - size.trailing_zeros());
        self.groups.clear();
        self.member.clear();
        for cell in cells {
            // Fibonacci hashing of the cell index, then linear probing.
            let mut h = (cell.wrapping_mul(0x9e37_79b9) >> shift) as usize;
            let g = loop {
                let slot = &mut self.table[h];
                if slot.0 != epoch {
                    *slot = (epoch, cell, self.groups.len() as u32);
                    self.groups.push((cell, 0));
                    break slot.2;
                }
                if slot.1 == cell {
                    break slot.2;
                }
                h = (h + 1) & mask;
            };
            self.groups[g as usize].1 += 1;
            self.member.push(g);
        }
        let mut end = 0;
        for g in &mut self.groups {
            end += g.1;
            g.1 = end;
        }
        self.order.clear();
        self.order.resize(n, 0);
        // Fill each group from its end backwards (the ends become the starts, then are reset).
        for (i, &g) in self.member.iter().enumerate().rev() {
            let e = &mut self.groups[g as usize].1;
            *e -= 1;
            self.order[*e as usize] = i as u32;
        }
    }

    /// Group `g`'s cell and the range of its members (sphere indices) in `order`, after
    /// [`Self::group`].
    fn members(&self, g: usize) -> (usize, std::ops::Range<usize>) {
        let start = self.groups[g].1 as usize;
        let end = self.groups.get(g + 1).map_or(self.order.len(), |x| x.1 as usize);
        (self.groups[g].0 as usize, start..end)
    }
}

impl CellGrid {
    /// Whether a sphere at `p` conflicts (R6) with an indexed sphere not of block `ignore`:
    /// the same answer as [`SphereIndex::conflicts`], with each neighbour cell across a
    /// periodic face shifted by one period instead of a minimum image per sphere (three or
    /// more cells per side; otherwise the plain query). The fast engine's single-sphere check.
    #[inline]
    pub fn conflicts_shifted(&self, p: [f64; 3], ignore: u32) -> bool {
        let m = self.cells_per_side;
        if m < 3 {
            return self.conflicts(p, ignore);
        }
        let l = self.domain.side();
        let d = self.reach;
        // Per axis: the first cell (unwrapped), the count, and the period shift of each.
        let span = |x: f64| -> (isize, usize) {
            let lo = floor_to_isize((x - d) * self.inv_width);
            let hi = floor_to_isize((x + d) * self.inv_width);
            (lo, (hi - lo + 1) as usize)
        };
        let wrap = |c: isize| -> (usize, f64) {
            if c < 0 {
                ((c + m as isize) as usize, -l)
            } else if c >= m as isize {
                ((c - m as isize) as usize, l)
            } else {
                (c as usize, 0.0)
            }
        };
        let (x0, nx) = span(p[0]);
        let (y0, ny) = span(p[1]);
        let (z0, nz) = span(p[2]);
        for dz in 0..nz as isize {
            let (cz, sz) = wrap(z0 + dz);
            for dy in 0..ny as isize {
                let (cy, sy) = wrap(y0 + dy);
                let row = (cz * m + cy) * m;
                for dx in 0..nx as isize {
                    let (cx, sx) = wrap(x0 + dx);
                    for e in &self.cells[row + cx] {
                        if e.block != ignore
                            && (e.p[0] + sx - p[0]).abs() <= d
                            && (e.p[1] + sy - p[1]).abs() <= d
                            && (e.p[2] + sz - p[2]).abs() <= d
                        {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }

    /// Whether any of `centres` conflicts (R6) with an indexed sphere not of block `ignore`:
    /// the same answer as [`SphereIndex::any_conflict`], with the spheres grouped by cell so
    /// that the foreign spheres around a cell are gathered once for all the spheres in it
    /// (a block's spheres share few cells). The fast engine's exact check.
    pub fn any_conflict_batched(&self, centres: &[[f64; 3]], ignore: u32, scratch: &mut BatchScratch) -> bool {
        if ignore == NO_BLOCK {
            self.batched::<false>(centres, ignore, scratch)
        } else {
            self.batched::<true>(centres, ignore, scratch)
        }
    }

    /// [`CellGrid::any_conflict_batched`], with the entries of `ignore` filtered out of the
    /// gathered neighbours only when `FILTER` (without, the gathering is a plain copy).
    fn batched<const FILTER: bool>(&self, centres: &[[f64; 3]], ignore: u32, scratch: &mut BatchScratch) -> bool {
        if centres.len() < 8 {
            return centres.iter().any(|&p| self.conflicts_shifted(p, ignore));
        }
        let m = self.cells_per_side;
        scratch.group(centres.iter().map(|p| self.flat([self.cell_of(p[0]), self.cell_of(p[1]), self.cell_of(p[2])]) as u32));
        let d = self.reach;
        for g in 0..scratch.groups.len() {
            let (cell, members) = scratch.members(g);
            let (cx, cy, cz) = (cell % m, (cell / m) % m, cell / (m * m));
            let near = &mut scratch.near;
            near.clear();
            let l = self.domain.side();
            if m >= 3 {
                // With three or more cells per side, a neighbour across a face is shifted by
                // one period, so plain differences are the minimum images. The three
                // neighbours of a cell index along an axis, and their shifts:
                let around = |c: usize| -> ([usize; 3], [f64; 3]) {
                    let (lo, s_lo) = if c == 0 { (m - 1, -l) } else { (c - 1, 0.0) };
                    let (hi, s_hi) = if c == m - 1 { (0, l) } else { (c + 1, 0.0) };
                    ([lo, c, hi], [s_lo, 0.0, s_hi])
                };
                let ((xs, sxs), (ys, sys), (zs, szs)) = (around(cx), around(cy), around(cz));
                for (&z, &sz) in zs.iter().zip(&szs) {
                    for (&y, &sy) in ys.iter().zip(&sys) {
                        let row = (z * m + y) * m;
                        for (&x, &sx) in xs.iter().zip(&sxs) {
                            let cell = &self.cells[row + x];
                            if FILTER {
                                near.extend(
                                    cell.iter().filter(|e| e.block != ignore).map(|e| [e.p[0] + sx, e.p[1] + sy, e.p[2] + sz]),
                                );
                            } else {
                                near.extend(cell.iter().map(|e| [e.p[0] + sx, e.p[1] + sy, e.p[2] + sz]));
                            }
                        }
                    }
                }
            } else {
                // One or two cells per side: every cell, compared by minimum images below.
                for z in 0..m {
                    for y in 0..m {
                        for x in 0..m {
                            near.extend(self.cells[(z * m + y) * m + x].iter().filter(|e| e.block != ignore).map(|e| e.p));
                        }
                    }
                }
            }
            if !near.is_empty() {
                for &i in &scratch.order[members] {
                    let p = centres[i as usize];
                    let hit = if m < 3 {
                        near.iter().any(|q| {
                            self.domain.min_image(q[0] - p[0]).abs() <= d
                                && self.domain.min_image(q[1] - p[1]).abs() <= d
                                && self.domain.min_image(q[2] - p[2]).abs() <= d
                        })
                    } else {
                        near.iter().any(|q| (q[0] - p[0]).abs() <= d && (q[1] - p[1]).abs() <= d && (q[2] - p[2]).abs() <= d)
                    };
                    if hit {
                        return true;
                    }
                }
            }
        }
        false
    }
}

impl SphereIndex for CellGrid {
    fn insert(&mut self, block: u32, centres: &[[f64; 3]]) {
        for &p in centres {
            let i = self.flat([self.cell_of(p[0]), self.cell_of(p[1]), self.cell_of(p[2])]);
            self.cells[i].push(Entry { p, block });
        }
        self.len += centres.len();
    }

    /// The block's entries go cell by cell: each cell its centres fall in is swept once per
    /// run of consecutive centres in it (a block's spheres come in lattice order, a few to a
    /// cell along each row), instead of a search for every centre.
    fn remove(&mut self, block: u32, centres: &[[f64; 3]]) {
        let mut last = usize::MAX;
        for &p in centres {
            let i = self.flat([self.cell_of(p[0]), self.cell_of(p[1]), self.cell_of(p[2])]);
            if i != last {
                let cell = &mut self.cells[i];
                let before = cell.len();
                cell.retain(|e| e.block != block);
                self.len -= before - cell.len();
                last = i;
            }
        }
    }

    #[inline]
    fn conflicts(&self, p: [f64; 3], ignore: u32) -> bool {
        let m = self.cells_per_side;
        let (x0, nx) = self.span(p[0]);
        let (y0, ny) = self.span(p[1]);
        let (z0, nz) = self.span(p[2]);
        let d = self.reach;
        for dz in 0..nz {
            let cz = (z0 + dz) % m;
            for dy in 0..ny {
                let cy = (y0 + dy) % m;
                for dx in 0..nx {
                    let cx = (x0 + dx) % m;
                    for e in &self.cells[(cz * m + cy) * m + cx] {
                        if e.block != ignore
                            && self.domain.min_image(e.p[0] - p[0]).abs() <= d
                            && self.domain.min_image(e.p[1] - p[1]).abs() <= d
                            && self.domain.min_image(e.p[2] - p[2]).abs() <= d
                        {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }
}
