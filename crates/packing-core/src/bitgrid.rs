//! A periodic bitmap of `n³` cells, one bit a cell, rows along x packed into `u64` words:
//! the storage of both the voxel grid (R11) and the fast engine's sieve (R7).

/// Reusable buffers for [`BitGrid::set_union`].
#[derive(Debug, Clone, Default)]
pub struct UnionScratch {
    /// The local bitmap, all zero between calls (its words are taken as they are written
    /// out, so that it never needs clearing).
    local: Vec<u64>,
    /// One `z` layer of `local`: the union of some boxes' `x, y` footprints.
    plane: Vec<u64>,
    footprints: Vec<Footprint>,
    /// `(z0, z1, box)`: parts of boxes by their `z` range, for grouping.
    parts: Vec<(u32, u32, u32)>,
    /// The parts in another order, and counts per layer, for sorting them.
    parts_tmp: Vec<(u32, u32, u32)>,
    layer_counts: Vec<u32>,
    sorted: Vec<[isize; 6]>,
    start: Vec<usize>,
    fill: Vec<usize>,
    xs: Vec<(isize, isize)>,
}

/// Boxes of the same `z` range over several layers that [`BitGrid::set_union`] builds in one
/// plane instead of box by box (below, the plane's clearing and copying cost more).
const GROUP_MIN: usize = 3;

/// One box of a local bitmap (`BitGrid::set_union_local`): rows `y0 .. y0 + ny`, words
/// `wa..=wb` of each with the first and last word's masks, layers `z0..=z1`.
#[derive(Debug, Clone, Copy, Default)]
struct Footprint {
    y0: usize,
    ny: usize,
    wa: usize,
    wb: usize,
    fm: u64,
    lm: u64,
    z0: usize,
    z1: usize,
}

impl Footprint {
    /// ORs the footprint into one layer of `out`, its first row starting at word `start`
    /// (rows `wl` words apart).
    #[inline]
    fn or_into(&self, out: &mut [u64], start: usize, wl: usize) {
        let ny = self.ny;
        let mut column = |w: usize, mask: u64| {
            let mut i = start + w;
            for _ in 0..ny {
                out[i] |= mask;
                i += wl;
            }
        };
        if self.wa == self.wb {
            column(self.wa, self.fm & self.lm);
        } else {
            column(self.wa, self.fm);
            for w in self.wa + 1..self.wb {
                column(w, u64::MAX);
            }
            column(self.wb, self.lm);
        }
    }
}

/// Moves `from` into `to` in order of `key` (each below `layers`), stably: a counting sort.
fn sort_by_layer(
    from: &mut Vec<(u32, u32, u32)>,
    to: &mut Vec<(u32, u32, u32)>,
    counts: &mut Vec<u32>,
    layers: usize,
    key: impl Fn(&(u32, u32, u32)) -> u32,
) {
    counts.clear();
    counts.resize(layers + 1, 0);
    for p in from.iter() {
        counts[key(p) as usize + 1] += 1;
    }
    for k in 0..layers {
        counts[k + 1] += counts[k];
    }
    to.clear();
    to.resize(from.len(), (0, 0, 0));
    for p in from.iter() {
        let slot = &mut counts[key(p) as usize];
        to[*slot as usize] = *p;
        *slot += 1;
    }
    from.clear();
}

/// Bitmaps at least this large (in words: 256 KiB) give their storage back for reuse when
/// dropped ([`SPARE`]).
const SPARE_MIN_WORDS: usize = 1 << 15;

/// Spare bitmaps kept per thread.
const SPARE_MAX: usize = 2;

thread_local! {
    /// The storage of large bitmaps dropped on this thread (a realization's sieve and voxel
    /// grid), for the next bitmap of the same size (the next realization's on this thread,
    /// in a sweep): cleared memory already mapped, where fresh memory is faulted in page by
    /// page (512 faults for a 2 MiB grid, about a millisecond of a realization's CPU time).
    static SPARE: std::cell::RefCell<Vec<Vec<u64>>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// A periodic `n³` bitmap.
#[derive(Debug, Clone)]
pub struct BitGrid {
    n: usize,
    words_per_row: usize,
    bits: Vec<u64>,
}

impl Drop for BitGrid {
    fn drop(&mut self) {
        if self.bits.len() >= SPARE_MIN_WORDS {
            let bits = std::mem::take(&mut self.bits);
            // (During a thread's teardown the spares may be gone already: then just free.)
            let _ = SPARE.try_with(|s| {
                let mut s = s.borrow_mut();
                if s.len() < SPARE_MAX {
                    s.push(bits);
                }
            });
        }
    }
}

impl BitGrid {
    /// An empty grid of `n³` cells.
    pub fn new(n: usize) -> Self {
        let n = n.max(1);
        let words_per_row = n.div_ceil(64);
        let len = words_per_row * n * n;
        let spare = if len >= SPARE_MIN_WORDS {
            SPARE.with(|s| {
                let mut s = s.borrow_mut();
                s.iter().position(|b| b.len() == len).map(|k| s.swap_remove(k))
            })
        } else {
            None
        };
        let bits = match spare {
            Some(mut bits) => {
                bits.fill(0);
                bits
            }
            None => vec![0; len],
        };
        Self { n, words_per_row, bits }
    }

    /// Clears every cell.
    pub fn clear(&mut self) {
        self.bits.fill(0);
    }

    /// Cells per side.
    pub fn side(&self) -> usize {
        self.n
    }

    /// Bits set, counted over the whole bitmap (`n³ / 64` words: call it rarely).
    pub fn count(&self) -> u64 {
        self.bits.iter().map(|w| u64::from(w.count_ones())).sum()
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
        let n = self.n;
        let len = |a: usize| ((hi[a] - lo[a] + 1) as usize).min(n);
        let first = |a: usize| lo[a].rem_euclid(n as isize) as usize;
        let (nx, ny, nz) = (len(0), len(1), len(2));
        let (x0, y0, z0) = (first(0), first(1), first(2));
        // The x range as at most two runs within a row, each as words with end masks.
        let mut runs = [(0usize, 0usize, 0u64, 0u64); 2];
        let mut count = 0;
        let mut add_run = |a: usize, b: usize| {
            let (wa, wb) = (a / 64, (b - 1) / 64);
            let first_mask = u64::MAX << (a % 64);
            let last_mask = u64::MAX >> (63 - (b - 1) % 64);
            runs[count] = (wa, wb, first_mask, last_mask);
            count += 1;
        };
        if x0 + nx <= n {
            add_run(x0, x0 + nx);
        } else {
            add_run(x0, n);
            add_run(0, x0 + nx - n);
        }
        let runs = &runs[..count];
        let mut z = z0;
        for _ in 0..nz {
            let mut y = y0;
            for _ in 0..ny {
                let base = (z * n + y) * self.words_per_row;
                for &(wa, wb, fm, lm) in runs {
                    if wa == wb {
                        self.or_word(base + wa, fm & lm);
                    } else {
                        self.or_word(base + wa, fm);
                        for w in wa + 1..wb {
                            self.or_word(base + w, u64::MAX);
                        }
                        self.or_word(base + wb, lm);
                    }
                }
                y += 1;
                if y == n {
                    y = 0;
                }
            }
            z += 1;
            if z == n {
                z = 0;
            }
        }
    }

    #[inline(always)]
    fn or_word(&mut self, i: usize, mask: u64) {
        self.bits[i] |= mask;
    }

    /// Sets every cell of the union of periodic boxes `lo..=hi` (unwrapped indices; boxes
    /// meant to overlap must use the same unwrapping). Same result as calling
    /// [`BitGrid::set_box`] for each box, with far fewer row writes when the boxes overlap
    /// much, as the cubes of one block do: boxes with the same `z` range are grouped, and
    /// in each group the `x` intervals of every `y` row are merged before writing.
    pub fn set_union(&mut self, boxes: &[([isize; 3], [isize; 3])], scratch: &mut UnionScratch) {
        // A few boxes are written directly: a local bitmap would cost more to clear and merge
        // than their overlap saves.
        if boxes.len() <= 8 {
            for &(lo, hi) in boxes {
                self.set_box(lo, hi);
            }
            return;
        }
        if self.n % 64 == 0 && self.set_union_local(boxes, scratch) {
            return;
        }
        self.set_union_rows(boxes, scratch);
    }

    /// [`BitGrid::set_union`] through a local bitmap over the boxes' bounds, aligned to the
    /// grid's words (rows must be whole words): the boxes are OR-ed in locally, without
    /// wrapping or counting, and the local rows then once into the grid. Returns `false`
    /// (doing nothing) when the bounds are too large for a local bitmap.
    fn set_union_local(&mut self, boxes: &[([isize; 3], [isize; 3])], scratch: &mut UnionScratch) -> bool {
        let valid = |b: &&([isize; 3], [isize; 3])| (0..3).all(|a| b.0[a] <= b.1[a]);
        let mut lo = [isize::MAX; 3];
        let mut hi = [isize::MIN; 3];
        for b in boxes.iter().filter(valid) {
            for a in 0..3 {
                lo[a] = lo[a].min(b.0[a]);
                hi[a] = hi[a].max(b.1[a]);
            }
        }
        if lo[0] > hi[0] {
            return true;
        }
        let xbase = lo[0].div_euclid(64) * 64;
        let wl = ((hi[0] - xbase) / 64 + 1) as usize;
        let (ly, lz) = ((hi[1] - lo[1] + 1) as usize, (hi[2] - lo[2] + 1) as usize);
        if wl * ly * lz > 1 << 22 {
            return false;
        }
        let len = wl * ly * lz;
        if scratch.local.len() < len {
            scratch.local.resize(len, 0);
        }
        let local = &mut scratch.local[..len];
        debug_assert!(local.iter().all(|&w| w == 0), "the local bitmap is left clear");
        // Each box's footprint: its rows and the words and masks of each row.
        let footprints = &mut scratch.footprints;
        footprints.clear();
        footprints.extend(boxes.iter().filter(valid).map(|b| {
            let (x0, x1) = ((b.0[0] - xbase) as usize, (b.1[0] - xbase) as usize);
            Footprint {
                y0: (b.0[1] - lo[1]) as usize,
                ny: (b.1[1] - b.0[1] + 1) as usize,
                wa: x0 / 64,
                wb: x1 / 64,
                fm: u64::MAX << (x0 % 64),
                lm: u64::MAX >> (63 - x1 % 64),
                z0: (b.0[2] - lo[2]) as usize,
                z1: (b.1[2] - lo[2]) as usize,
            }
        }));
        // The layers every box covers (the core): when there are several, the union of the
        // boxes' footprints is built once in a plane and copied into each of them (columns
        // of a rotated block share most of their z range).
        let core_lo = footprints.iter().map(|f| f.z0).max().unwrap_or(0);
        let core_hi = footprints.iter().map(|f| f.z1).min().unwrap_or(0);
        let core = if core_hi > core_lo { core_lo..core_hi + 1 } else { 0..0 };
        let plane = &mut scratch.plane;
        plane.clear();
        plane.resize(wl * ly, 0);
        if !core.is_empty() {
            for f in footprints.iter() {
                f.or_into(plane, f.y0 * wl, wl);
            }
            for z in core.clone() {
                // Nothing was written into the core layers yet.
                local[z * ly * wl..(z + 1) * ly * wl].copy_from_slice(plane);
            }
        }
        // The rest of each box (all of it without a core), grouped by z range: a group of
        // several boxes with the same range over several layers (the cubes of one layer of a
        // tilted block) is also built once in the plane and OR-ed into its layers.
        let parts = &mut scratch.parts;
        parts.clear();
        for (i, f) in footprints.iter().enumerate() {
            let i = i as u32;
            if core.is_empty() {
                parts.push((f.z0 as u32, f.z1 as u32, i));
            } else {
                if f.z0 < core.start {
                    parts.push((f.z0 as u32, core.start as u32 - 1, i));
                }
                if f.z1 >= core.end {
                    parts.push((core.end as u32, f.z1 as u32, i));
                }
            }
        }
        // By z range only (the order within a group does not change the union): a counting
        // sort by the last layer, then a stable one by the first (layers are local, < lz).
        sort_by_layer(parts, &mut scratch.parts_tmp, &mut scratch.layer_counts, lz, |p| p.1);
        sort_by_layer(&mut scratch.parts_tmp, parts, &mut scratch.layer_counts, lz, |p| p.0);
        let mut g = 0;
        while g < parts.len() {
            let (z0, z1) = (parts[g].0 as usize, parts[g].1 as usize);
            let end = g + parts[g..].iter().take_while(|p| p.0 as usize == z0 && p.1 as usize == z1).count();
            let group = &parts[g..end];
            if group.len() >= GROUP_MIN && z1 > z0 {
                let fs = || group.iter().map(|p| &footprints[p.2 as usize]);
                let y_lo = fs().map(|f| f.y0).min().unwrap_or(0);
                let y_hi = fs().map(|f| f.y0 + f.ny).max().unwrap_or(0);
                let rows = y_lo * wl..y_hi * wl;
                plane[rows.clone()].fill(0);
                for f in fs() {
                    f.or_into(plane, f.y0 * wl, wl);
                }
                for z in z0..=z1 {
                    let base = z * ly * wl;
                    for (d, &s) in local[base + rows.start..base + rows.end].iter_mut().zip(&plane[rows.clone()]) {
                        *d |= s;
                    }
                }
            } else {
                for p in group {
                    let f = &footprints[p.2 as usize];
                    for z in z0..=z1 {
                        f.or_into(local, (z * ly + f.y0) * wl, wl);
                    }
                }
            }
            g = end;
        }
        let n = self.n;
        let wpr = self.words_per_row;
        let w0 = (xbase / 64).rem_euclid(wpr as isize) as usize;
        let y_first = lo[1].rem_euclid(n as isize) as usize;
        let mut gz = lo[2].rem_euclid(n as isize) as usize;
        let mut rows = scratch.local[..len].chunks_exact_mut(wl);
        for _ in 0..lz {
            let mut gy = y_first;
            for _ in 0..ly {
                let base = (gz * n + gy) * wpr;
                let row = rows.next().unwrap_or(&mut []);
                let mut w = w0;
                for m in row {
                    // Taken: the local bitmap is left clear for the next call.
                    let m = std::mem::take(m);
                    if m != 0 {
                        self.or_word(base + w, m);
                    }
                    w += 1;
                    if w == wpr {
                        w = 0;
                    }
                }
                gy += 1;
                if gy == n {
                    gy = 0;
                }
            }
            gz += 1;
            if gz == n {
                gz = 0;
            }
        }
        true
    }

    /// [`BitGrid::set_union`] row by row, for any grid width.
    fn set_union_rows(&mut self, boxes: &[([isize; 3], [isize; 3])], scratch: &mut UnionScratch) {
        let sorted = &mut scratch.sorted;
        sorted.clear();
        sorted.extend(
            boxes
                .iter()
                .filter(|(lo, hi)| (0..3).all(|a| lo[a] <= hi[a]))
                .map(|&(lo, hi)| [lo[2], hi[2], lo[1], hi[1], lo[0], hi[0]]),
        );
        sorted.sort_unstable();
        let mut g = 0;
        while g < sorted.len() {
            let (z0, z1) = (sorted[g][0], sorted[g][1]);
            let end = g + sorted[g..].iter().take_while(|b| b[0] == z0 && b[1] == z1).count();
            // Within the group, bucket (y, x interval) by y: a counting sort, as rows are few.
            let group = &sorted[g..end];
            let y_min = group.iter().map(|b| b[2]).min().unwrap_or(0);
            let y_max = group.iter().map(|b| b[3]).max().unwrap_or(0);
            let rows = (y_max - y_min + 1) as usize;
            let start = &mut scratch.start;
            start.clear();
            start.resize(rows + 1, 0);
            for b in group {
                for y in b[2]..=b[3] {
                    start[(y - y_min) as usize + 1] += 1;
                }
            }
            for k in 0..rows {
                start[k + 1] += start[k];
            }
            let xs = &mut scratch.xs;
            xs.clear();
            xs.resize(start[rows], (0, 0));
            let fill = &mut scratch.fill;
            fill.clear();
            fill.extend_from_slice(&start[..rows]);
            for b in group {
                for y in b[2]..=b[3] {
                    let slot = &mut fill[(y - y_min) as usize];
                    xs[*slot] = (b[4], b[5]);
                    *slot += 1;
                }
            }
            for row in 0..rows {
                let y = y_min + row as isize;
                let line = &mut xs[start[row]..start[row + 1]];
                line.sort_unstable();
                let mut k = 0;
                while k < line.len() {
                    let (a, mut b) = line[k];
                    k += 1;
                    while k < line.len() && line[k].0 <= b + 1 {
                        b = b.max(line[k].1);
                        k += 1;
                    }
                    self.set_box([a, y, z0], [b, y, z1]);
                }
            }
            g = end;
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

    /// [`BitGrid::get_flat`] for a side that is a multiple of 64 (rows of whole words, so
    /// that bit `f` of the storage is cell `f`): one load and a bit test.
    ///
    /// # Panics
    /// (In debug builds) if the side is not a multiple of 64.
    #[inline(always)]
    pub fn get_flat_in_words(&self, f: usize) -> bool {
        debug_assert!(self.n % 64 == 0, "rows must be whole words");
        self.bits[f / 64] >> (f % 64) & 1 == 1
    }

    /// The cell `(i, j, k)` of a flat index.
    #[inline]
    pub fn unflat(&self, f: u64) -> [usize; 3] {
        let n = self.n as u64;
        [(f % n) as usize, ((f / n) % n) as usize, (f / (n * n)) as usize]
    }

    /// Calls `f(flat)` with the flat index `(k n + j) n + i` of every set cell, in order.
    pub fn for_each_set(&self, mut f: impl FnMut(usize)) {
        for row in 0..self.n * self.n {
            for w in 0..self.words_per_row {
                let mut set = self.bits[row * self.words_per_row + w];
                let valid = self.n - w * 64;
                if valid < 64 {
                    set &= (1u64 << valid) - 1;
                }
                while set != 0 {
                    f(row * self.n + w * 64 + set.trailing_zeros() as usize);
                    set &= set - 1;
                }
            }
        }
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

    /// A grid made from a dropped one's storage starts clear, and clones are independent.
    #[test]
    fn reused_storage_starts_clear() {
        // (Tests share threads: start from no spares.)
        SPARE.with(|s| s.borrow_mut().clear());
        let mut g = BitGrid::new(128);
        assert!(g.bits.len() >= SPARE_MIN_WORDS, "the test must take the reuse path");
        g.set_box([0, 0, 0], [127, 127, 127]);
        let copy = g.clone();
        let storage = g.bits.as_ptr();
        drop(g);
        let fresh = BitGrid::new(128);
        assert_eq!(fresh.bits.as_ptr(), storage, "the dropped grid's storage is reused");
        assert_eq!(fresh.count(), 0, "reused storage must be cleared");
        assert_eq!(copy.count(), 128 * 128 * 128);
        let other = BitGrid::new(32);
        assert_eq!(other.count(), 0);
    }

    #[test]
    fn flat_lookups_match_cell_lookups() {
        let mut g = BitGrid::new(64);
        g.set_box([-3, 5, 60], [9, 7, 66]);
        g.set_box([30, -2, 0], [33, 1, 2]);
        for f in 0..64usize.pow(3) {
            let [i, j, k] = g.unflat(f as u64);
            assert_eq!(g.get_flat_in_words(f), g.get(i, j, k), "cell {f}");
            assert_eq!(g.get_flat(f as u64), g.get(i, j, k), "cell {f}");
        }
    }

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
        // The set cells in order, rows of partial words (100, 7) and of whole ones (64).
        for (grid, n) in [(&g, 100usize), (&h, 7)] {
            let mut set = Vec::new();
            grid.for_each_set(|f| set.push(f));
            let want: Vec<usize> = (0..n.pow(3)).filter(|&f| grid.get_flat(f as u64)).collect();
            assert_eq!(set, want, "n {n}");
        }
        let mut w = BitGrid::new(64);
        w.set_box([60, 63, 0], [67, 63, 1]);
        let mut set = Vec::new();
        w.for_each_set(|f| set.push(f));
        assert_eq!(set.len(), 16);
        assert!(set.iter().all(|&f| w.get_flat(f as u64)) && set.windows(2).all(|p| p[0] < p[1]));
    }

    /// `set_union` of `boxes` on an `n³` grid sets what `set_box` of each sets.
    fn assert_union_is_box_by_box(n: usize, boxes: &[([isize; 3], [isize; 3])], scratch: &mut UnionScratch, round: usize) {
        let mut a = BitGrid::new(n);
        let mut b = BitGrid::new(n);
        for &(lo, hi) in boxes {
            a.set_box(lo, hi);
        }
        b.set_union(boxes, scratch);
        assert_eq!(a.bits, b.bits, "round {round}");
    }

    #[test]
    fn union_of_columns_sharing_a_z_core_equals_box_by_box() {
        // Tall boxes whose z ranges all overlap (the columns of a rotated block): the local
        // bitmap builds their shared layers from one plane. One scratch for all rounds, boxes
        // across the periodic faces, and a few empty boxes among them.
        let mut rng = crate::random::stream(10);
        let mut scratch = UnionScratch::default();
        for round in 0..200 {
            let mut boxes = Vec::new();
            for _ in 0..9 + crate::random::index(&mut rng, 40) {
                let lo = [
                    crate::random::index(&mut rng, 50) as isize - 20,
                    crate::random::index(&mut rng, 50) as isize - 20,
                    crate::random::index(&mut rng, 6) as isize - 3,
                ];
                let hi = [
                    lo[0] + crate::random::index(&mut rng, 24) as isize,
                    lo[1] + crate::random::index(&mut rng, 24) as isize,
                    20 + crate::random::index(&mut rng, 50) as isize,
                ];
                boxes.push((lo, hi));
            }
            if round % 7 == 0 {
                boxes.push(([5, 5, 5], [4, 9, 9]));
            }
            assert_union_is_box_by_box(64, &boxes, &mut scratch, round);
        }
    }

    #[test]
    fn union_of_boxes_in_few_z_ranges_equals_box_by_box() {
        // Many boxes sharing a few z ranges (the cubes of one layer of a tilted block), no
        // range common to all: the groups are built in the plane.
        let mut rng = crate::random::stream(11);
        let mut scratch = UnionScratch::default();
        for round in 0..200 {
            let ranges = [(0isize, 10isize), (1, 11), (3, 13), (-2, 4), (60, 70)];
            let mut boxes = Vec::new();
            for _ in 0..9 + crate::random::index(&mut rng, 60) {
                let (z0, z1) = ranges[crate::random::index(&mut rng, ranges.len())];
                let lo = [crate::random::index(&mut rng, 80) as isize - 10, crate::random::index(&mut rng, 80) as isize - 10, z0];
                let hi = [
                    lo[0] + crate::random::index(&mut rng, 12) as isize,
                    lo[1] + crate::random::index(&mut rng, 12) as isize,
                    z1,
                ];
                boxes.push((lo, hi));
            }
            assert_union_is_box_by_box(64, &boxes, &mut scratch, round);
        }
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
            // A width that takes the row-by-row path and one that takes the local bitmap.
            for n in [33, 64] {
                let mut a = BitGrid::new(n);
                let mut b = BitGrid::new(n);
                for &(lo, hi) in &boxes {
                    a.set_box(lo, hi);
                }
                b.set_union(&boxes, &mut UnionScratch::default());
                assert_eq!(a.count(), b.count());
                assert_eq!(a.bits, b.bits);
                let mut c = BitGrid::new(n);
                c.set_union_rows(&boxes, &mut UnionScratch::default());
                assert_eq!(a.bits, c.bits);
            }
        }
    }
}
