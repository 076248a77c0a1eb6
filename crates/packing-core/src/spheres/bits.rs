//! A periodic bitmap of `m³` cells for the prefilter: rows along x packed into `u64` words,
//! written as runs (one row at a time, as balls are marked), read one cell at a time.

/// A periodic `m³` bitmap with a running count of set bits.
#[derive(Debug, Clone)]
pub(super) struct Bits {
    m: usize,
    wpr: usize,
    words: Vec<u64>,
    count: u64,
}

impl Bits {
    pub(super) fn new(m: usize) -> Self {
        let wpr = m.div_ceil(64);
        Self { m, wpr, words: vec![0; wpr * m * m], count: 0 }
    }

    pub(super) fn count(&self) -> u64 {
        self.count
    }

    pub(super) fn cells(&self) -> u64 {
        (self.m as u64).pow(3)
    }

    #[inline]
    pub(super) fn get(&self, i: usize, j: usize, k: usize) -> bool {
        self.words[(k * self.m + j) * self.wpr + i / 64] >> (i % 64) & 1 == 1
    }

    /// The cell `(i, j, k)` of flat index `(k m + j) m + i`.
    #[inline]
    pub(super) fn unflat(&self, f: u32) -> [usize; 3] {
        let f = f as usize;
        [f % self.m, (f / self.m) % self.m, f / (self.m * self.m)]
    }

    #[inline]
    pub(super) fn get_flat(&self, f: u32) -> bool {
        let [i, j, k] = self.unflat(f);
        self.get(i, j, k)
    }

    /// Sets cells `i0..=i1` (unwrapped, `i0 <= i1`) of row `(j, k)` (unwrapped).
    pub(super) fn set_run(&mut self, i0: isize, i1: isize, j: isize, k: isize) {
        let m = self.m as isize;
        let base = (k.rem_euclid(m) as usize * self.m + j.rem_euclid(m) as usize) * self.wpr;
        let len = ((i1 - i0 + 1) as usize).min(self.m);
        let a = i0.rem_euclid(m) as usize;
        if a + len <= self.m {
            self.set_in_row(base, a, a + len);
        } else {
            self.set_in_row(base, a, self.m);
            self.set_in_row(base, 0, a + len - self.m);
        }
    }

    /// Sets bits `a..b` (`a < b <= m`) of the row starting at word `base`.
    #[inline]
    fn set_in_row(&mut self, base: usize, a: usize, b: usize) {
        let (wa, wb) = (a / 64, (b - 1) / 64);
        for w in wa..=wb {
            let lo = if w == wa { a % 64 } else { 0 };
            let hi = if w == wb { (b - 1) % 64 } else { 63 };
            let mask = (u64::MAX << lo) & (u64::MAX >> (63 - hi));
            let word = &mut self.words[base + w];
            self.count += u64::from((mask & !*word).count_ones());
            *word |= mask;
        }
    }

    /// Appends the flat indices of every clear cell.
    pub(super) fn clear_cells(&self, out: &mut Vec<u32>) {
        for row in 0..self.m * self.m {
            for w in 0..self.wpr {
                let valid = if (w + 1) * 64 <= self.m { u64::MAX } else { u64::MAX >> (64 - self.m % 64) };
                let mut free = !self.words[row * self.wpr + w] & valid;
                while free != 0 {
                    let i = w * 64 + free.trailing_zeros() as usize;
                    out.push((row * self.m + i) as u32);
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
    fn runs_wrap_and_count() {
        for m in [5usize, 64, 100, 130] {
            let mut b = Bits::new(m);
            b.set_run(-2, 1, -1, m as isize);
            assert_eq!(b.count(), 4);
            for i in [m - 2, m - 1, 0, 1] {
                assert!(b.get(i, m - 1, 0));
            }
            assert!(!b.get(2, m - 1, 0));
            b.set_run(0, 3 * m as isize, 2, 2);
            assert_eq!(b.count(), 4 + m as u64, "a run longer than the row covers it once");
            b.set_run(0, 1, 2, 2);
            assert_eq!(b.count(), 4 + m as u64);
            let mut free = Vec::new();
            b.clear_cells(&mut free);
            assert_eq!(free.len() as u64, b.cells() - b.count());
            assert!(free.iter().all(|&f| !b.get_flat(f)));
        }
    }
}
