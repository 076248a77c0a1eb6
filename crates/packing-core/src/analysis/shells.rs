//! Spherical shells `[r, r + Δr)` around a block, from `r = 0` up to `r_max` (SPEC R13, R15):
//! the paper's `r_max = L/2`, or a shorter cutoff ([`Shells::up_to`]).
//!
//! Shell `k` is `[k Δr, min((k + 1) Δr, r_max))`: all shells have width `Δr` except the last,
//! which is cut at `r_max` when `r_max` is not a multiple of `Δr` (the paper's `Δr = 5/256`,
//! `L = 1`: 25 full shells and a last one of width `0.6 Δr`). Up to `L/2` every shell lies
//! inside the minimum-image cube, so its volume is the exact `(4π/3)(r_hi³ − r_lo³)` and a
//! uniform random set of points fills it in proportion. With `r_max < L/2` the shells are
//! the same ones as with `L/2` (bit for bit the same counts), only fewer, the last perhaps
//! cut at `r_max`.

use serde::{Deserialize, Serialize};

/// The paper's shell width `Δr = 5/256` (SPEC R13).
pub const PAPER_SHELL_WIDTH: f64 = 5.0 / 256.0;

/// The shells of an RDF: width `dr`, cut at `r_max` (`L/2` unless chosen shorter).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Shells {
    /// Shell width `Δr`.
    pub dr: f64,
    /// The largest distance counted (exclusive), at most `L/2`.
    pub r_max: f64,
}

impl Shells {
    /// Shells of width `dr` up to `L/2` for a domain of side `side`. The caller guarantees
    /// `0 < dr` and `side > 0`, both finite.
    pub fn new(dr: f64, side: f64) -> Self {
        debug_assert!(dr > 0.0 && dr.is_finite() && side > 0.0 && side.is_finite());
        Shells { dr, r_max: 0.5 * side }
    }

    /// Shells of width `dr` up to `r_max`. The caller guarantees `0 < dr` and
    /// `0 < dr <= r_max <= L/2`, all finite.
    pub fn up_to(dr: f64, r_max: f64) -> Self {
        debug_assert!(dr > 0.0 && dr.is_finite() && r_max > 0.0 && r_max.is_finite());
        Shells { dr, r_max }
    }

    /// Number of shells, the last one possibly narrower.
    pub fn count(&self) -> usize {
        // A relative tolerance keeps `L/2 = k Δr` (up to rounding) at exactly k shells.
        let q = self.r_max / self.dr;
        let k = q.floor();
        let n = if q - k > 1e-9 * q.max(1.0) { k + 1.0 } else { k };
        (n as usize).max(1)
    }

    /// The inner radius of shell `k`.
    pub fn r_lo(&self, k: usize) -> f64 {
        k as f64 * self.dr
    }

    /// The outer radius of shell `k` (`r_max` for the last).
    pub fn r_hi(&self, k: usize) -> f64 {
        if k + 1 >= self.count() {
            self.r_max
        } else {
            (k + 1) as f64 * self.dr
        }
    }

    /// The exact shell volume `(4π/3)(r_hi³ − r_lo³)`.
    pub fn volume(&self, k: usize) -> f64 {
        let (a, b) = (self.r_lo(k), self.r_hi(k));
        4.0 / 3.0 * std::f64::consts::PI * (b * b * b - a * a * a)
    }

    /// The shell holding distance `d`, or `None` when `d >= r_max` (or `d` is not a number).
    #[inline]
    pub fn index(&self, d: f64) -> Option<usize> {
        self.indexer().index(d)
    }

    /// A precomputed [`Shells::index`] for pair loops.
    pub fn indexer(&self) -> ShellIndex {
        ShellIndex { dr: self.dr, r_max: self.r_max, last: self.count() - 1 }
    }
}

/// [`Shells::index`] with the shell count computed once.
#[derive(Debug, Clone, Copy)]
pub struct ShellIndex {
    dr: f64,
    r_max: f64,
    last: usize,
}

impl ShellIndex {
    /// The shell holding distance `d`, or `None` when `d >= r_max` (or `d` is not a number).
    #[inline(always)]
    pub fn index(&self, d: f64) -> Option<usize> {
        // Written so that NaN also falls outside.
        if d < self.r_max {
            Some(self.bin(d))
        } else {
            None
        }
    }

    /// The shell of a distance known to be in `[0, r_max)`.
    #[inline(always)]
    pub fn bin(&self, d: f64) -> usize {
        // `d / dr` of a distance just below `r_max` may round up to the count.
        ((d / self.dr) as usize).min(self.last)
    }
}

/// The shell of a *squared* distance, exactly [`Shells::index`] of its square root, without
/// the square root and the division.
///
/// `r² ↦ shell of √r²` is monotone, so it is fixed by the thresholds `T_k`, the smallest
/// `r²` (as `f64`) whose shell is at least `k` (found by bisection on the bit patterns, which
/// order non-negative floats), `T_count` being the first `r²` with `√r² >= r_max`. A lookup
/// table on the leading bits of `r²` (exponent and a few mantissa bits, so that each cell
/// holds at most one threshold) gives a first guess that one comparison with the next
/// threshold corrects; if no such table is small enough, the correction is a loop.
#[derive(Debug, Clone)]
pub struct SquaredShellIndex {
    /// `thresholds[k]` for `k = 1..=count` (bits), `thresholds[0] = 0`, then `u64::MAX`.
    thresholds: Vec<u64>,
    /// Each table cell `c`: `[next, first]`, the shell `first` of its smallest `r²` and the
    /// threshold after it, `thresholds[first + 1]` (bits), side by side (one load).
    cells: Vec<[u64; 2]>,
    shift: u32,
    base: u64,
    /// Every cell holds at most one threshold.
    single: bool,
}

impl SquaredShellIndex {
    /// The table for `shells` in a periodic box of side `side`.
    pub fn new(shells: &Shells, side: f64) -> Self {
        let index = shells.indexer();
        let count = shells.count() as u32;
        // The definition: the shell of `√r²`, `count` outside.
        let shell = |bits: u64| index.index(f64::from_bits(bits).sqrt()).map_or(count, |k| k as u32);
        let inf = f64::INFINITY.to_bits();
        let mut thresholds = vec![0u64];
        for k in 1..=count {
            // The smallest bits in [0, inf] with shell >= k (shell(inf) = count >= k).
            let (mut lo, mut hi) = (0u64, inf);
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if shell(mid) >= k {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            thresholds.push(lo);
        }
        thresholds.push(u64::MAX);
        // The table reaches past r_max² to the largest squared minimum-image distance 3L²/4
        // (3 r_max² at L/2; at most 64 r_max², to keep it small), so that the clamp to its
        // last cell is a branch never taken: taken for the 48% of the pairs beyond L/2, in
        // random order, it cost 12 of the 22 ms of counting the fine powder's pairs.
        let top = (0.75 * side * side).min(64.0 * shells.r_max * shells.r_max).to_bits();
        let build = |mantissa_bits: u32| {
            let shift = 52 - mantissa_bits;
            let base = thresholds[1] >> shift;
            let end = (thresholds[count as usize] >> shift).max(top >> shift);
            let len = (end - base + 2) as usize;
            let mut cells = Vec::with_capacity(len);
            let mut single = true;
            for c in 0..len as u64 {
                let lo = if c == 0 { 0 } else { (base + c) << shift };
                let hi = if c + 1 == len as u64 { inf } else { ((base + c + 1) << shift) - 1 };
                let first = shell(lo);
                cells.push([thresholds[first as usize + 1], u64::from(first)]);
                single &= shell(hi) <= first + 1;
            }
            SquaredShellIndex { thresholds: thresholds.clone(), cells, shift, base, single }
        };
        (3..=12).map(build).find(|t| t.single && t.cells.len() <= 1 << 16).unwrap_or_else(|| build(12))
    }

    /// The smallest `r²` with `√r² >= r_max`: `r² < cutoff()` exactly when the distance is in
    /// a shell.
    pub fn cutoff(&self) -> f64 {
        f64::from_bits(self.thresholds[self.thresholds.len() - 2])
    }

    /// The shell of the distance `√r2` for a non-negative `r2`, or `count` when `√r2 >= r_max`.
    #[inline(always)]
    pub fn bin(&self, r2: f64) -> u32 {
        let bits = r2.to_bits();
        let mut k = self.guess(bits);
        if !self.single {
            while bits >= self.thresholds[k as usize + 1] {
                k += 1;
            }
        }
        k
    }

    /// The table's answer for the bits of `r²`: the shell when every cell holds at most one
    /// threshold.
    #[inline(always)]
    fn guess(&self, bits: u64) -> u32 {
        self.lean_table().guess(bits)
    }

    #[inline(always)]
    fn lean_table(&self) -> SingleShellIndex<'_> {
        SingleShellIndex { cells: &self.cells, shift: self.shift, base: self.base }
    }

    /// The index as a small copyable value for tight loops, when every table cell holds at
    /// most one threshold (as for the paper's shells): then [`SingleShellIndex::bin`] is
    /// [`SquaredShellIndex::bin`] without the correction loop.
    pub fn single(&self) -> Option<SingleShellIndex<'_>> {
        self.single.then(|| self.lean_table())
    }
}

/// [`SquaredShellIndex`] whose cells hold at most one threshold each: a shift, a subtraction,
/// one table load and one comparison per squared distance. A copy of its fields (a slice and
/// two integers), so that a loop keeps them in registers.
#[derive(Debug, Clone, Copy)]
pub struct SingleShellIndex<'a> {
    cells: &'a [[u64; 2]],
    shift: u32,
    base: u64,
}

impl SingleShellIndex<'_> {
    /// [`SquaredShellIndex::bin`].
    #[inline(always)]
    pub fn bin(self, r2: f64) -> u32 {
        self.guess(r2.to_bits())
    }

    #[inline(always)]
    fn guess(self, bits: u64) -> u32 {
        let c = ((bits >> self.shift).saturating_sub(self.base) as usize).min(self.cells.len() - 1);
        let [next, first] = self.cells[c];
        first as u32 + u32::from(bits >= next)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_shells_cut_at_half_the_box() {
        let s = Shells::new(PAPER_SHELL_WIDTH, 1.0);
        assert_eq!(s.count(), 26);
        assert_eq!(s.r_hi(25), 0.5);
        assert!((s.r_lo(25) - 25.0 * 5.0 / 256.0).abs() < 1e-15);
        let total: f64 = (0..s.count()).map(|k| s.volume(k)).sum();
        assert!((total - 4.0 / 3.0 * std::f64::consts::PI * 0.125).abs() < 1e-12);
        assert_eq!(s.index(0.0), Some(0));
        assert_eq!(s.index(0.4999999), Some(25));
        assert_eq!(s.index(0.5), None);
        assert_eq!(s.index(f64::NAN), None);
        // An exact multiple gives no sliver shell.
        assert_eq!(Shells::new(0.1, 1.0).count(), 5);
    }

    /// The table's shell of `r²` is the shell of `√r²`, around every threshold and at random,
    /// for the paper's shells and for others (the finest force the loop).
    #[test]
    fn squared_index_matches_the_shell_of_the_root() {
        use crate::random::{stream, unit};
        let mut rng = stream(11);
        let mut looped = false;
        for (dr, side) in [(PAPER_SHELL_WIDTH, 1.0), (0.1, 1.0), (0.013, 2.7), (1e-4, 1.0), (2e-5, 1.0), (0.7, 1.0), (0.01, 0.3)]
        {
            let shells = Shells::new(dr, side);
            let t = SquaredShellIndex::new(&shells, side);
            looped |= t.single().is_none();
            let count = shells.count() as u32;
            let def = |r2: f64| shells.index(r2.sqrt()).map_or(count, |k| k as u32);
            let mut probes = vec![0.0, f64::MIN_POSITIVE, 1e-300, 3.0 * side * side, f64::INFINITY];
            for &th in &t.thresholds[1..t.thresholds.len() - 1] {
                for off in -3i64..=3 {
                    probes.push(f64::from_bits((th as i64 + off).max(0) as u64));
                }
            }
            for _ in 0..20_000 {
                let r = 0.75 * side * unit(&mut rng);
                probes.push(r * r);
            }
            for r2 in probes {
                assert_eq!(t.bin(r2), def(r2), "dr {dr}, side {side}, r2 {r2:e}");
                if let Some(single) = t.single() {
                    assert_eq!(single.bin(r2), def(r2), "dr {dr}, side {side}, r2 {r2:e}");
                }
                assert_eq!(r2 < t.cutoff(), def(r2) < count, "dr {dr}, side {side}, r2 {r2:e}");
            }
            if dr == PAPER_SHELL_WIDTH {
                assert!(t.single().is_some() && t.cells.len() < 1000, "{} cells", t.cells.len());
            }
        }
        // (1e-4 no longer needs the loop since the table reaches 3L²/4: 2e-5 does.)
        assert!(looped, "no case needs the correction loop");
    }

    /// The table reaches the largest squared minimum-image distance `3L²/4` without
    /// clamping to its last cell (whose clamp is then a branch never taken), for cutoffs down
    /// to `L/8`.
    #[test]
    fn the_table_covers_every_squared_distance_in_the_box() {
        let cases =
            [(PAPER_SHELL_WIDTH, 1.0, 0.5), (PAPER_SHELL_WIDTH, 2.0, 1.0), (0.1, 1.0, 0.5), (PAPER_SHELL_WIDTH, 1.0, 0.125)];
        for (dr, side, r_max) in cases {
            let t = SquaredShellIndex::new(&Shells::up_to(dr, r_max), side);
            let far = (0.75 * side * side).to_bits();
            let cell = (far >> t.shift) - t.base;
            assert!((cell as usize) < t.cells.len() - 1, "dr {dr}, L {side}, r_max {r_max}: cell {cell} of {}", t.cells.len());
        }
    }
}
