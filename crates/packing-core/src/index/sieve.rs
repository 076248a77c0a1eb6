//! The fast engine's exact prefilter (SPEC R7): a bitmap over `M³` cells of side `h = L / M`
//! in which a cell is marked only when *every* point of it lies within Chebyshev distance
//! `D` of some indexed sphere centre. A trial sphere whose centre falls in a marked cell
//! therefore surely conflicts (R6), and the trial can be rejected without the exact check.
//!
//! A cell `[i h, (i + 1) h)` lies in the closed interval `[c - D, c + D]` iff
//! `i >= (c - D) / h` and `i + 1 <= (c + D) / h`; both bounds are tightened by `1e-9` cells
//! so floating-point rounding can only leave a cell unmarked, never mark a wrong one.
//! Marks are never removed: only blocks that will not move again are added.

use crate::domain::PeriodicBox;

const SAFETY: f64 = 1e-9;

/// Bitmap of cells where a sphere centre surely conflicts.
#[derive(Debug, Clone)]
pub struct Sieve {
    cells_per_side: usize,
    words_per_row: usize,
    inv_h: f64,
    reach_cells: f64,
    bits: Vec<u64>,
    marked: u64,
}

impl Sieve {
    /// An empty sieve of `cells_per_side³` cells over `domain`, for conflict distance `reach`.
    pub fn new(domain: PeriodicBox, reach: f64, cells_per_side: usize) -> Self {
        let m = cells_per_side.max(1);
        let words_per_row = m.div_ceil(64);
        let inv_h = m as f64 / domain.side();
        Self {
            cells_per_side: m,
            words_per_row,
            inv_h,
            reach_cells: reach * inv_h,
            bits: vec![0; words_per_row * m * m],
            marked: 0,
        }
    }

    /// Memory held by the bitmap, in bytes.
    pub fn bytes(&self) -> usize {
        self.bits.len() * 8
    }

    /// Fraction of cells marked (the probability that a uniform point is rejected).
    pub fn marked_fraction(&self) -> f64 {
        self.marked as f64 / (self.cells_per_side as f64).powi(3)
    }

    #[inline]
    fn cell(&self, x: f64) -> usize {
        ((x * self.inv_h) as usize).min(self.cells_per_side - 1)
    }

    /// Whether a sphere centre at `p` (wrapped) surely conflicts.
    #[inline]
    pub fn contains(&self, p: [f64; 3]) -> bool {
        let (x, y, z) = (self.cell(p[0]), self.cell(p[1]), self.cell(p[2]));
        let word = (z * self.cells_per_side + y) * self.words_per_row + x / 64;
        self.bits[word] >> (x % 64) & 1 == 1
    }

    /// Marks the cells surely within reach of a sphere centre at `c`.
    pub fn mark_sphere(&mut self, c: [f64; 3]) {
        let Some(rx) = self.range(c[0]) else { return };
        let Some(ry) = self.range(c[1]) else { return };
        let Some(rz) = self.range(c[2]) else { return };
        let m = self.cells_per_side as isize;
        for z in rz.0..=rz.1 {
            let zw = z.rem_euclid(m) as usize;
            for y in ry.0..=ry.1 {
                let row = zw * self.cells_per_side + y.rem_euclid(m) as usize;
                self.mark_row(row, rx.0, rx.1);
            }
        }
    }

    /// Cells `lo..=hi` (unwrapped) lying wholly in `[x - D, x + D]`, if any.
    fn range(&self, x: f64) -> Option<(isize, isize)> {
        let u = x * self.inv_h;
        let lo = (u - self.reach_cells + SAFETY).ceil() as isize;
        let hi = (u + self.reach_cells - SAFETY).floor() as isize - 1;
        let hi = hi.min(lo + self.cells_per_side as isize - 1);
        (lo <= hi).then_some((lo, hi))
    }

    fn mark_row(&mut self, row: usize, lo: isize, hi: isize) {
        let m = self.cells_per_side as isize;
        let start = lo.rem_euclid(m);
        let len = hi - lo + 1;
        if start + len <= m {
            self.set_bits(row, start as usize, (start + len) as usize);
        } else {
            self.set_bits(row, start as usize, m as usize);
            self.set_bits(row, 0, (start + len - m) as usize);
        }
    }

    /// Sets bits `[a, b)` of a row.
    fn set_bits(&mut self, row: usize, a: usize, b: usize) {
        let base = row * self.words_per_row;
        let mut i = a;
        while i < b {
            let w = i / 64;
            let off = i % 64;
            let n = (64 - off).min(b - i);
            let mask = if n == 64 { u64::MAX } else { ((1u64 << n) - 1) << off };
            let word = &mut self.bits[base + w];
            self.marked += u64::from((mask & !*word).count_ones());
            *word |= mask;
            i += n;
        }
    }
}
