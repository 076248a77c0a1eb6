//! A periodic bitmap of `n³` cells, one bit a cell, rows along x packed into `u64` words:
//! the storage of both the voxel grid (R11) and the fast engine's sieve (R7).

/// Reusable buffers for [`BitGrid::set_union`].
#[derive(Debug, Clone, Default)]
pub struct UnionScratch {
    start: Vec<usize>,
    fill: Vec<usize>,
    entries: Vec<[isize; 4]>,
    cuts: Vec<isize>,
    xs: Vec<(isize, isize)>,
}

/// A periodic `n³` bitmap with a running count of set bits.
#[derive(Debug, Clone)]
pub struct BitGrid {
    n: usize,
    words_per_row: usize,
    bits: Vec<u64>,
    count: u64,
}

impl BitGrid {
    /// An empty grid of `n³` cells.
    pub fn new(n: usize) -> Self {
        let n = n.max(1);
        let words_per_row = n.div_ceil(64);
        Self { n, words_per_row, bits: vec![0; words_per_row * n * n], count: 0 }
    }

    /// Cells per side.
    pub fn side(&self) -> usize {
        self.n
    }

    /// Bits set.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Total cells `n³`.
    pub fn cells(&self) -> u64 {
        (self.n as u64).pow(3)
    }

    /// Memory held, in bytes.
    pub fn bytes(&self) -> usize {
        self.bits.len() * 8
    }

    /// Whether cell `(i, j, k)` is set (indices in `0..n`).
    #[inline]
    pub fn get(&self, i: usize, j: usize, k: usize) -> bool {
        let w = (k * self.n + j) * self.words_per_row + i / 64;
        self.bits[w] >> (i % 64) & 1 == 1
    }

    /// Sets every cell of the periodic box `lo..=hi` (unwrapped indices, any sign); a box
    /// wider than the grid covers it whole.
    pub fn set_box(&mut self, lo: [isize; 3], hi: [isize; 3]) {
        if (0..3).any(|a| lo[a] > hi[a]) {
            return;
        }
        let n = self.n as isize;
        let span = |a: usize| -> (isize, isize) { (lo[a], hi[a].min(lo[a] + n - 1)) };
        let (x0, x1) = span(0);
        let (y0, y1) = span(1);
        let (z0, z1) = span(2);
        // The x masks are the same for every row: compute them once.
        let mut masks: [(usize, u64); 72] = [(0, 0); 72];
        let mut m = 0;
        let start = x0.rem_euclid(n) as usize;
        let len = (x1 - x0 + 1) as usize;
        let push_range = |a: usize, b: usize, masks: &mut [(usize, u64); 72], m: &mut usize| {
            let mut i = a;
            while i < b {
                let off = i % 64;
                let take = (64 - off).min(b - i);
                let mask = if take == 64 { u64::MAX } else { ((1u64 << take) - 1) << off };
                masks[*m] = (i / 64, mask);
                *m += 1;
                i += take;
            }
        };
        if start + len <= self.n {
            push_range(start, start + len, &mut masks, &mut m);
        } else {
            push_range(start, self.n, &mut masks, &mut m);
            push_range(0, start + len - self.n, &mut masks, &mut m);
        }
        let masks = &masks[..m];
        for z in z0..=z1 {
            let zr = z.rem_euclid(n) as usize * self.n;
            for y in y0..=y1 {
                let base = (zr + y.rem_euclid(n) as usize) * self.words_per_row;
                for &(w, mask) in masks {
                    let word = &mut self.bits[base + w];
                    self.count += u64::from((mask & !*word).count_ones());
                    *word |= mask;
                }
            }
        }
    }

    /// Sets every cell of the union of periodic boxes `lo..=hi` (unwrapped indices; boxes
    /// meant to overlap must use the same unwrapping). Same result as calling
    /// [`BitGrid::set_box`] for each box, with far fewer row writes when the boxes overlap
    /// much, as the cubes of one block do: per `y` row, the boxes are cut into `z` segments
    /// and their `x` intervals merged before writing.
    pub fn set_union(&mut self, boxes: &[([isize; 3], [isize; 3])], scratch: &mut UnionScratch) {
        let boxes_ok = || boxes.iter().filter(|(lo, hi)| (0..3).all(|a| lo[a] <= hi[a]));
        let Some(y_min) = boxes_ok().map(|b| b.0[1]).min() else { return };
        let y_max = boxes_ok().map(|b| b.1[1]).max().unwrap_or(y_min);
        // Bucket the (box, y) entries by y: a counting sort, as the rows are few.
        let rows = (y_max - y_min + 1) as usize;
        let start = &mut scratch.start;
        start.clear();
        start.resize(rows + 1, 0);
        for (lo, hi) in boxes_ok() {
            for y in lo[1]..=hi[1] {
                start[(y - y_min) as usize + 1] += 1;
            }
        }
        for k in 0..rows {
            start[k + 1] += start[k];
        }
        let entries = &mut scratch.entries;
        entries.clear();
        entries.resize(start[rows], [0; 4]);
        let fill = &mut scratch.fill;
        fill.clear();
        fill.extend_from_slice(&start[..rows]);
        for (lo, hi) in boxes_ok() {
            for y in lo[1]..=hi[1] {
                let slot = &mut fill[(y - y_min) as usize];
                entries[*slot] = [lo[2], hi[2], lo[0], hi[0]];
                *slot += 1;
            }
        }
        for row in 0..rows {
            let y = y_min + row as isize;
            let group = &entries[start[row]..start[row + 1]];
            if group.is_empty() {
                continue;
            }
            let cuts = &mut scratch.cuts;
            cuts.clear();
            for e in group {
                cuts.push(e[0]);
                cuts.push(e[1] + 1);
            }
            cuts.sort_unstable();
            cuts.dedup();
            for w in cuts.windows(2) {
                let (z0, z1) = (w[0], w[1] - 1);
                let xs = &mut scratch.xs;
                xs.clear();
                xs.extend(group.iter().filter(|e| e[0] <= z0 && e[1] >= z1).map(|e| (e[2], e[3])));
                xs.sort_unstable();
                let mut k = 0;
                while k < xs.len() {
                    let (a, mut b) = xs[k];
                    k += 1;
                    while k < xs.len() && xs[k].0 <= b + 1 {
                        b = b.max(xs[k].1);
                        k += 1;
                    }
                    self.set_box([a, y, z0], [b, y, z1]);
                }
            }
        }
    }

    /// The flat index `(k n + j) n + i` of a cell, for [`BitGrid::get_flat`].
    #[inline]
    pub fn flat(&self, i: usize, j: usize, k: usize) -> u64 {
        ((k * self.n + j) * self.n + i) as u64
    }

    /// Whether the cell of flat index `f` is set.
    #[inline]
    pub fn get_flat(&self, f: u64) -> bool {
        let n = self.n as u64;
        let i = (f % n) as usize;
        let row = (f / n) as usize;
        self.bits[row * self.words_per_row + i / 64] >> (i % 64) & 1 == 1
    }

    /// The cell `(i, j, k)` of a flat index.
    #[inline]
    pub fn unflat(&self, f: u64) -> [usize; 3] {
        let n = self.n as u64;
        [(f % n) as usize, ((f / n) % n) as usize, (f / (n * n)) as usize]
    }

    /// Appends the flat index of every clear cell, in order.
    pub fn clear_cells(&self, out: &mut Vec<u32>) {
        out.clear();
        for row in 0..self.n * self.n {
            for w in 0..self.words_per_row {
                let mut free = !self.bits[row * self.words_per_row + w];
                let valid = self.n - w * 64;
                if valid < 64 {
                    free &= (1u64 << valid) - 1;
                }
                while free != 0 {
                    let b = free.trailing_zeros() as usize;
                    out.push((row * self.n + w * 64 + b) as u32);
                    free &= free - 1;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_wrap_and_count() {
        let mut g = BitGrid::new(100);
        g.set_box([98, -1, 5], [100, 0, 5]);
        assert_eq!(g.count(), 3 * 2);
        assert!(g.get(98, 99, 5) && g.get(99, 0, 5) && g.get(0, 99, 5) && !g.get(1, 0, 5));
        g.set_box([99, 0, 5], [99, 0, 5]);
        assert_eq!(g.count(), 6, "setting a set bit does not count twice");
        let mut free = Vec::new();
        g.clear_cells(&mut free);
        assert_eq!(free.len() as u64, g.cells() - 6);
        assert!(free.iter().all(|&f| !g.get_flat(u64::from(f))));
        let mut h = BitGrid::new(7);
        h.set_box([-20, 0, 0], [20, 0, 0]);
        assert_eq!(h.count(), 7, "a box wider than the grid covers the row once");
        assert_eq!(h.unflat(h.flat(3, 4, 5)), [3, 4, 5]);
    }

    #[test]
    fn union_equals_box_by_box() {
        let mut rng = crate::random::stream(9);
        for _ in 0..200 {
            let mut boxes = Vec::new();
            for _ in 0..1 + crate::random::index(&mut rng, 30) {
                let lo = [0; 3].map(|_| crate::random::index(&mut rng, 40) as isize - 10);
                let hi = lo.map(|x| x + crate::random::index(&mut rng, 12) as isize - 1);
                boxes.push((lo, hi));
            }
            let mut a = BitGrid::new(33);
            let mut b = BitGrid::new(33);
            for &(lo, hi) in &boxes {
                a.set_box(lo, hi);
            }
            b.set_union(&boxes, &mut UnionScratch::default());
            assert_eq!(a.count(), b.count());
            assert_eq!(a.bits, b.bits);
        }
    }
}
