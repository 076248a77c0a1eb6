//! The fast engine's exact prefilter (SPEC R7): a bitmap over `M³` cells of side `h = L / M`
//! in which a cell is marked only when *every* point of it lies within Chebyshev distance
//! `D` of some indexed sphere centre. A trial sphere whose centre falls in a marked cell
//! therefore surely conflicts (R6), and the trial can be rejected without the exact check.
//!
//! A cell `[i h, (i + 1) h)` lies in the closed interval `[a - D, b + D]` iff
//! `i >= (a - D) / h` and `i + 1 <= (b + D) / h`; both bounds are tightened by `1e-9` cells
//! so floating-point rounding can only leave a cell unmarked, never mark a wrong one.
//! An aligned block's spheres are a lattice of spacing `r <= 2D`, so the union of their
//! cubes `[c - D, c + D]` is the box `[p0 - D, p0 + (n - 1) r + D]`, marked in one go.
//! Marks are never removed: only blocks that will not move again are added.

use crate::bitgrid::{BitGrid, UnionScratch};
use crate::block::{Block, LatticeAxes};
use crate::domain::{ceil_to_isize, floor_to_isize, trunc_to_index, PeriodicBox};
use crate::voxel::aligned_span;

const SAFETY: f64 = 1e-9;

/// Periods added to unwrapped cell coordinates in [`Sieve::contains_scaled`]: a trial's
/// spheres mostly lie within a block's extent (below one period) of a wrapped first sphere,
/// so the shifted coordinate is positive (the floor is then the truncation); a longer block
/// (a very wide size distribution) is still looked up right, by the exact floor.
const SHIFT_PERIODS: u64 = 4;

/// Bitmap of cells where a sphere centre surely conflicts.
#[derive(Debug, Clone)]
pub struct Sieve {
    grid: BitGrid,
    inv_h: f64,
    h: f64,
    reach: f64,
    boxes: Vec<([isize; 3], [isize; 3])>,
    scratch: UnionScratch,
}

impl Sieve {
    /// Sieve cells per conflict distance `D` aimed at by [`Sieve::side_for`].
    pub const CELLS_PER_REACH: f64 = 6.0;

    /// The largest side [`Sieve::side_for`] chooses: the fast engine draws a cell as
    /// `3 log2 M` bits of a random word, at least two cells to a word (and 128 MiB of bitmap).
    pub const MAX_SIDE: usize = 1 << 10;

    /// An empty sieve of `cells_per_side³` cells over `domain`, for conflict distance `reach`.
    pub fn new(domain: PeriodicBox, reach: f64, cells_per_side: usize) -> Self {
        let grid = BitGrid::new(cells_per_side);
        let m = grid.side() as f64;
        Self { grid, inv_h: m / domain.side(), h: domain.side() / m, reach, boxes: Vec::new(), scratch: UnionScratch::default() }
    }

    /// The fast engine's sieve side `M` for a domain of side `side` and conflict distance
    /// `reach`: the power of two nearest (on a log scale) to `CELLS_PER_REACH · side / reach`,
    /// within `1..=MAX_SIDE`, so that a cell is about a sixth of `D` whatever the domain.
    ///
    /// A power of two lets the engine draw a first sphere's cell from the bits of one random
    /// word. The size trades the fraction of space the sieve can mark (cells must lie wholly
    /// within `D` of a centre, so finer is better) against the bitmap's place in the cache
    /// (`M³ / 8` bytes, each trial one random lookup). Measured (fast engine, whole process,
    /// paper's `D`, case I std unless named, on a 2-core Xeon with 2 MiB of L2 per core):
    /// - `L = 1` (median CPU over 15–21 seeds of the four benchmark presets): `M = 128`
    ///   (256 KiB) beats 256 (2 MiB) by 5–35%; 64 and 512 are slower still;
    /// - `L = 2` (seed 1): 256 beats 128 and 512 by about 1.7 times, for fine and bimodal1;
    /// - `L = 3` (seed 1): with F scaled by `L³`, 512 beats 256 by 2.2 times for fine and
    ///   loses by 7% for bimodal1; with the paper's F they tie for fine and 512 loses by 22%
    ///   for bimodal1.
    ///
    /// `6 L / D` gives 126, 251 and 377: 128, 256 and 512.
    pub fn side_for(side: f64, reach: f64) -> usize {
        let target = Self::CELLS_PER_REACH * side / reach;
        // (A NaN, which no valid parameters give, also takes the first branch.)
        if target.is_nan() || target <= 1.0 {
            return 1;
        }
        let exponent = libm::round(libm::log2(target));
        if exponent >= f64::from(Self::MAX_SIDE.trailing_zeros()) {
            Self::MAX_SIDE
        } else {
            1 << exponent as u32
        }
    }

    /// The bitmap.
    pub fn grid(&self) -> &BitGrid {
        &self.grid
    }

    /// Cell side `h`.
    pub fn cell_side(&self) -> f64 {
        self.h
    }

    /// Memory held by the bitmap, in bytes.
    pub fn bytes(&self) -> usize {
        self.grid.bytes()
    }

    /// Fraction of cells marked (the probability that a uniform point is rejected), counted
    /// over the whole bitmap.
    pub fn marked_fraction(&self) -> f64 {
        self.grid.count() as f64 / self.grid.cells() as f64
    }

    #[inline]
    fn cell(&self, x: f64) -> usize {
        trunc_to_index(x * self.inv_h).min(self.grid.side() - 1)
    }

    /// Whether a sphere centre at `p` (wrapped) surely conflicts.
    #[inline]
    pub fn contains(&self, p: [f64; 3]) -> bool {
        self.grid.get(self.cell(p[0]), self.cell(p[1]), self.cell(p[2]))
    }

    /// [`Sieve::contains_scaled`] of a point known only to within `margin` cells on each
    /// axis: `true` only when the whole `margin`-neighbourhood lies in one cell and that
    /// cell is marked, so that any point within `margin` of `u` surely conflicts. (`false`
    /// proves nothing.)
    #[inline]
    pub fn contains_scaled_surely(&self, u: [f64; 3], margin: f64) -> bool {
        debug_assert!(margin > 0.0, "a point is known to within a positive margin");
        let mut cell = [0usize; 3];
        for a in 0..3 {
            let (c, frac) = self.scaled_cell_truncated(u[a]);
            if !(frac >= margin && frac <= 1.0 - margin) {
                return false;
            }
            cell[a] = c;
        }
        self.grid.get(cell[0], cell[1], cell[2])
    }

    /// [`Sieve::scaled_cell`] by truncation, for [`Sieve::contains_scaled_surely`]: the same
    /// for a shifted coordinate that is positive (the case but for blocks longer than
    /// `SHIFT_PERIODS` periods); otherwise the position is negative or 0, which that check
    /// rejects (`margin > 0`) before it looks at the cell. One conversion fewer than the floor.
    #[inline(always)]
    fn scaled_cell_truncated(&self, x: f64) -> (usize, f64) {
        let m = self.grid.side() as u64;
        let x = x + (SHIFT_PERIODS * m) as f64;
        let t = x as i64;
        let f = t as u64;
        ((if m & (m - 1) == 0 { f & (m - 1) } else { f % m }) as usize, x - t as f64)
    }

    /// The cell index (modulo `M`) of an unwrapped coordinate in cell units, and its
    /// position within the cell, in `[0, 1)`, for [`Sieve::contains_scaled`].
    #[inline(always)]
    fn scaled_cell(&self, x: f64) -> (usize, f64) {
        let m = self.grid.side();
        let x = x + (SHIFT_PERIODS * m as u64) as f64;
        // The exact floor (of either sign, below 2^62 in magnitude: a coordinate is at most
        // a few periods of at most 2^21 cells) by the signed conversion, one instruction on
        // x86-64 where the unsigned one and the library floor take several; then modulo M.
        let t = floor_to_isize(x);
        let c = if m.is_power_of_two() { t as usize & (m - 1) } else { t.rem_euclid(m as isize) as usize };
        (c, x - t as f64)
    }

    /// `1 / h`: coordinates times this are in cell units, as [`Sieve::contains_scaled`] takes them.
    pub fn inv_cell_side(&self) -> f64 {
        self.inv_h
    }

    /// [`Sieve::contains`] of a point given in cell units and unwrapped (`u = x / h` for any
    /// real `x`, within a few periods of the domain), for the fast engine's first checks.
    ///
    /// The cell is `floor(u)` taken modulo `M`, with no wrapped coordinate computed: `u` is
    /// shifted by `SHIFT_PERIODS` periods and floored exactly without a call to `floor` (on
    /// targets without a rounding instruction), for any sign. Whatever way
    /// `u` was rounded (a few ulp of the shifted value: below `1e-12` cells), the answer stays
    /// sure: a marked cell lies `1e-9` cells inside the reach on every side (see the module
    /// notes), so a point that rounding put in it by mistake is still within the reach of a
    /// sphere.
    #[inline]
    pub fn contains_scaled(&self, u: [f64; 3]) -> bool {
        self.grid.get(self.scaled_cell(u[0]).0, self.scaled_cell(u[1]).0, self.scaled_cell(u[2]).0)
    }

    /// Marks the cells surely within reach of a sphere centre at `c`.
    pub fn mark_sphere(&mut self, c: [f64; 3]) {
        self.mark_span(c, c);
    }

    /// Marks the cells surely within reach of a block's spheres. An aligned block is one
    /// box. A rotated one is cut into its lattice columns `(i, j)`: a column's box takes the
    /// *intersection* of its spheres' `x` and `y` cell ranges and the *union* of their `z`
    /// ranges (contiguous, as the spheres are `r` apart and reach `D > r`), so every cell in
    /// it lies wholly in the reach of one sphere; the columns' union is written at once.
    pub fn mark_block(&mut self, block: &Block, r: f64) {
        if block.orientation.is_identity() {
            let (lo, hi) = aligned_span(block, r);
            self.mark_span(lo, hi);
            return;
        }
        let axes = LatticeAxes::new(&block.orientation, r);
        let [nx, ny, nz] = block.shape.n;
        let o = block.origin;
        // A reach spans at least 2D/h - 2 cells and consecutive spheres of a column are at
        // most r apart (r/h + 1 cells of shift): the ranges chain when 2D - r >= 4h.
        let chain = 2.0 * self.reach - r >= 4.0 * self.h;
        self.boxes.clear();
        for j in 0..ny {
            for i in 0..nx {
                // A column's spheres drift linearly in k, so their cell ranges move
                // monotonically: the intersection in x, y is that of the two end spheres;
                // the z ranges chain without gaps when consecutive spheres are closer (in
                // cells) than a range is long, checked once in `chain`.
                let d0 = axes.offset(i, j, 0);
                let d1 = axes.offset(i, j, nz - 1);
                let (lo0, hi0) = self.reach_cells([o[0] + d0[0], o[1] + d0[1], o[2] + d0[2]]);
                let (lo1, hi1) = self.reach_cells([o[0] + d1[0], o[1] + d1[1], o[2] + d1[2]]);
                if chain {
                    let lo = [lo0[0].max(lo1[0]), lo0[1].max(lo1[1]), lo0[2].min(lo1[2])];
                    let hi = [hi0[0].min(hi1[0]), hi0[1].min(hi1[1]), hi0[2].max(hi1[2])];
                    self.boxes.push((lo, hi));
                } else {
                    for k in 0..nz {
                        let d = axes.offset(i, j, k);
                        self.boxes.push(self.reach_cells([o[0] + d[0], o[1] + d[1], o[2] + d[2]]));
                    }
                }
            }
        }
        self.grid.set_union(&self.boxes, &mut self.scratch);
    }

    /// The cells `lo..=hi` (unwrapped) lying wholly in `[c - D, c + D]` on each axis.
    fn reach_cells(&self, c: [f64; 3]) -> ([isize; 3], [isize; 3]) {
        self.reach_cells_span(c, c)
    }

    fn reach_cells_span(&self, lo: [f64; 3], hi: [f64; 3]) -> ([isize; 3], [isize; 3]) {
        let mut a = [0isize; 3];
        let mut b = [0isize; 3];
        for k in 0..3 {
            a[k] = ceil_to_isize((lo[k] - self.reach) * self.inv_h + SAFETY);
            b[k] = floor_to_isize((hi[k] + self.reach) * self.inv_h - SAFETY) - 1;
        }
        (a, b)
    }

    /// Marks the cells surely within reach of an aligned lattice spanning `lo..=hi`
    /// (unwrapped corner sphere centres; lattice spacing at most `2 D`).
    pub fn mark_span(&mut self, lo: [f64; 3], hi: [f64; 3]) {
        let (a, b) = self.reach_cells_span(lo, hi);
        self.grid.set_box(a, b);
    }
}
