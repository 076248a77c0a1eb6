//! A cell list of sphere centres with cells at least `D` wide, so a conflict (R6) can only
//! come from the cells that the cube `[p - D, p + D]` overlaps: two or three per axis.

use super::{SphereIndex, NO_BLOCK};
use crate::block::LatticeAxes;
use crate::domain::{ceil_to_isize, floor_to_isize, trunc_to_index, PeriodicBox};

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
        // Cells wider than D by a relative 1e-9 (not just at least D wide), so that two spheres
        // whose difference rounds to D are always in the same or neighbouring cells.
        let m = ((domain.side() / (reach * (1.0 + 1e-9))).floor() as usize).clamp(1, 256);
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

    /// The cells overlapped along one axis by `[x - D, x + D]`, wrapped, as (first, count),
    /// widened by `1e-9` of a cell: a sphere whose difference from `x` rounds to exactly `D`
    /// can lie just beyond `x ± D` in a cell of its own, and the minimum-image test counts it
    /// as a conflict (R6 is inclusive).
    #[inline]
    fn span(&self, x: f64) -> (usize, usize) {
        let m = self.cells_per_side as isize;
        let lo = floor_to_isize((x - self.reach) * self.inv_width - CELL_SLACK);
        let hi = floor_to_isize((x + self.reach) * self.inv_width + CELL_SLACK);
        let count = ((hi - lo + 1) as usize).min(self.cells_per_side);
        (lo.rem_euclid(m) as usize, count)
    }
}

/// How far (in cells) the cell ranges of a query reach beyond `x ± D`: far above the
/// rounding of the coordinates (about `1e-15` of a cell), far below a cell.
const CELL_SLACK: f64 = 1e-9;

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
    /// The gathered neighbours across a periodic face, with their cells' period shifts.
    near_face: Vec<([f64; 3], [f64; 3])>,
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
    ///
    /// Across a face the shift is added to the difference, `(q − p) ± L`, which is exactly
    /// `min_image(q − p)` (one rounding of the same two values); `(q ± L) − p` could differ
    /// by an ulp and judge a pair at a distance that rounds to `D` otherwise (found by review).
    /// Within a face the plain difference is the minimum image wherever either can be
    /// within `D` (`D` is at most a cell, a cell at most `L/3`).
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
            let lo = floor_to_isize((x - d) * self.inv_width - CELL_SLACK);
            let hi = floor_to_isize((x + d) * self.inv_width + CELL_SLACK);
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
                            && (e.p[0] - p[0] + sx).abs() <= d
                            && (e.p[1] - p[1] + sy).abs() <= d
                            && (e.p[2] - p[2] + sz).abs() <= d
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
            let near_face = &mut scratch.near_face;
            near_face.clear();
            let l = self.domain.side();
            if m >= 3 {
                // With three or more cells per side, the plain difference of a neighbour in a
                // cell not across a face is its minimum image (wherever either can be within
                // D); across a face the cell's period shift is added to the difference, which
                // rounds as the minimum image does. The three neighbours of a cell index
                // along an axis, and their shifts:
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
                            let cell = self.cells[row + x].iter().filter(|e| !FILTER || e.block != ignore);
                            if sx == 0.0 && sy == 0.0 && sz == 0.0 {
                                near.extend(cell.map(|e| e.p));
                            } else {
                                near_face.extend(cell.map(|e| (e.p, [sx, sy, sz])));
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
            if !near.is_empty() || !near_face.is_empty() {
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
                            || near_face.iter().any(|(q, s)| {
                                (q[0] - p[0] + s[0]).abs() <= d
                                    && (q[1] - p[1] + s[1]).abs() <= d
                                    && (q[2] - p[2] + s[2]).abs() <= d
                            })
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

/// The fewest spheres for which [`CellGrid::lattice_conflict`] looks from the foreign side:
/// for the fine powder's blocks of about 18 spheres in a dense packing the batched check was
/// about 8% faster (fine I std at `L = 3`, interleaved), for blocks of 108 and 405 spheres in
/// the pressed bimodal powders the foreign side is the faster by far.
pub const LATTICE_CHECK_MIN: usize = 64;

impl CellGrid {
    /// Whether any sphere of a block conflicts (R6) with an indexed sphere not of block
    /// `ignore`: the same answer as [`SphereIndex::any_conflict`] of `centres`, found from the
    /// foreign spheres' side. `centres` are the block's wrapped sphere centres in lattice
    /// order (`i` fastest, then `j`, then `k`), `origin + axes.offset(i, j, k)` wrapped, for
    /// `n` spheres per axis; `origin` is the first sphere's (wrapped) centre.
    ///
    /// A block's neighbourhood is mostly empty (in bimodal3 VI press, three in four of the
    /// cells that a checked block's spheres fall in have no foreign sphere in any of their 27
    /// neighbouring cells, counted over seeds 1–3), so instead of looking
    /// around each sphere this takes the foreign spheres within `D` of the block's bounding
    /// box and tests each only against the block's spheres that can be within `D` of it:
    /// with `λ_c` its lattice coordinate `c_c · (q − p0) / r²` (`c_c` the lattice axis of
    /// length `r`), a sphere `(i, j, k)` within `D` of `q` on every axis has
    /// `|i − λ_x| <= D ‖c_x‖₁ / r²`, and so on. The box and the index ranges are widened by
    /// far more than their rounding (`1e-9 L`, `1e-6` of an index), so every foreign sphere
    /// within `D` of a block sphere is met with that sphere in its range, and each pair is
    /// tested exactly as [`SphereIndex::conflicts`] does, by minimum images of the stored
    /// coordinates. The entries of `ignore` (a moving block left in the grid) are skipped as
    /// they are met.
    ///
    /// Falls back to [`CellGrid::any_conflict_batched`] for blocks of fewer than
    /// `LATTICE_CHECK_MIN` spheres, when the grid has fewer than three cells per side, or
    /// when the widened box spans nearly the whole domain on an axis (then a cell could be
    /// met twice).
    pub fn lattice_conflict(
        &self,
        origin: [f64; 3],
        axes: &LatticeAxes,
        n: [u32; 3],
        centres: &[[f64; 3]],
        ignore: u32,
        scratch: &mut BatchScratch,
    ) -> bool {
        debug_assert_eq!(centres.len(), (n[0] * n[1] * n[2]) as usize, "one centre per lattice site");
        let m = self.cells_per_side;
        if m < 3 || centres.len() < LATTICE_CHECK_MIN {
            return self.any_conflict_batched(centres, ignore, scratch);
        }
        let l = self.domain.side();
        let d = self.reach;
        let width = l / m as f64;
        // The bounding box of the lattice, unwrapped from the origin: on each axis, the sum
        // of each lattice axis's most negative and most positive reach. (Written with plain
        // comparisons: rustc 1.95 at opt-level 3 miscompiled the same box built with
        // `f64::min` and `f64::max` over the eight corners, dropping a corner.)
        let cols = &axes.0;
        let mut lo = origin;
        let mut hi = origin;
        for (c, col) in cols.iter().enumerate() {
            let ext = f64::from(n[c] - 1);
            for a in 0..3 {
                let v = ext * col[a];
                if v < 0.0 {
                    lo[a] += v;
                } else {
                    hi[a] += v;
                }
            }
        }
        let slack = 1e-9 * l;
        let lo = lo.map(|x| x - d - slack);
        let hi = hi.map(|x| x + d + slack);
        if (0..3).any(|a| hi[a] - lo[a] >= l - 2.0 * width) {
            return self.any_conflict_batched(centres, ignore, scratch);
        }
        // Lattice coordinates and reaches: λ_c = c_c · w / r², |i − λ_c| <= D ‖c_c‖₁ / r².
        let inv_r2 = cols.map(|c| 1.0 / (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]));
        let reach: [f64; 3] =
            std::array::from_fn(|c| d * (cols[c][0].abs() + cols[c][1].abs() + cols[c][2].abs()) * inv_r2[c] + 1e-6);
        let mi = m as isize;
        // The cells meeting `[lo, hi]` on one axis, unwrapped: (stored index, period shift).
        let cells = |lo: f64, hi: f64| {
            let first = floor_to_isize(lo * self.inv_width);
            let last = floor_to_isize(hi * self.inv_width);
            (first..=last).map(move |c| {
                let k = c.div_euclid(mi);
                ((c - k * mi) as usize, k as f64 * l)
            })
        };
        let [nx, ny, nz] = n.map(|v| v as usize);
        // The lattice indices within `reach` of `lam` on an axis of `count` sites, if any.
        let range = |lam: f64, reach: f64, count: usize| {
            let first = ceil_to_isize(lam - reach).max(0);
            let last = floor_to_isize(lam + reach).min(count as isize - 1);
            (first <= last).then_some(first as usize..=last as usize)
        };
        for (z, sz) in cells(lo[2], hi[2]) {
            for (y, sy) in cells(lo[1], hi[1]) {
                let row = (z * m + y) * m;
                for (x, sx) in cells(lo[0], hi[0]) {
                    for e in &self.cells[row + x] {
                        let q = [e.p[0] + sx, e.p[1] + sy, e.p[2] + sz];
                        let inside = (0..3).all(|a| q[a] >= lo[a] && q[a] <= hi[a]);
                        if !inside || e.block == ignore {
                            continue;
                        }
                        let w = [q[0] - origin[0], q[1] - origin[1], q[2] - origin[2]];
                        let lam: [f64; 3] =
                            std::array::from_fn(|c| (cols[c][0] * w[0] + cols[c][1] * w[1] + cols[c][2] * w[2]) * inv_r2[c]);
                        let (Some(is), Some(js), Some(ks)) =
                            (range(lam[0], reach[0], nx), range(lam[1], reach[1], ny), range(lam[2], reach[2], nz))
                        else {
                            continue;
                        };
                        for k in ks {
                            for j in js.clone() {
                                let base = (k * ny + j) * nx;
                                for p in &centres[base + is.start()..=base + is.end()] {
                                    if (0..3).all(|a| self.domain.min_image(e.p[a] - p[a]).abs() <= d) {
                                        return true;
                                    }
                                }
                            }
                        }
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
