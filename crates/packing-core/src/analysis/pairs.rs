//! All pairs of points closer than a cutoff, with minimum-image distances (SPEC R1).
//!
//! Each unordered pair `i < j` with distance `d < r_max` is visited once, row by row (all
//! partners `j > i` of one `i` together, so that consumers can work on a row in tight,
//! branch-free loops), in an order that depends only on the input. Two methods give the
//! same pairs with bit-identical distances:
//! - a cell list with cells of side at least `r_max`, when at least three cells fit along
//!   the side (then only the 27 neighbouring cells can hold a partner);
//! - every pair otherwise. For the RDF's cutoff `L/2` this is the case: about 52% of all pairs
//!   are closer than `L/2`, so a cell list could skip at most half of the distance
//!   computations; a plain loop over the 4.5 million pairs of a 3,000-block packing takes
//!   a few milliseconds.

use crate::domain::PeriodicBox;

/// Calls `row(i, js, ds)` for every point `i` with the partners `j > i` at minimum-image
/// distance `d < r_max` (`js[t]` at distance `ds[t]`); rows without partners are skipped.
pub fn for_each_row(points: &[[f64; 3]], domain: &PeriodicBox, r_max: f64, mut row: impl FnMut(usize, &[u32], &[f64])) {
    assert!(points.len() < u32::MAX as usize, "point indices must fit in u32");
    let cells = (domain.side() / r_max).floor();
    let w = Wrapped::new(points, domain);
    let mut rows = Rows::new(points.len(), domain, r_max);
    if cells >= 3.0 && points.len() > 64 {
        // Cap the grid so that it never outgrows the points (about one cell per point).
        let m = (cells as usize).min((points.len() as f64).cbrt().ceil() as usize).max(3);
        cell_rows(&w, m, &mut rows, &mut row);
    } else {
        for i in 0..w.x.len() {
            rows.fill(&w, i, (i + 1) as u32..w.x.len() as u32);
            rows.emit(i, &mut row);
        }
    }
}

/// Calls `visit(i, j, d)` for every pair `i < j` of `points` at minimum-image distance
/// `d < r_max`.
pub fn for_each_pair_within(points: &[[f64; 3]], domain: &PeriodicBox, r_max: f64, mut visit: impl FnMut(usize, usize, f64)) {
    for_each_row(points, domain, r_max, |i, js, ds| {
        for (&j, &d) in js.iter().zip(ds) {
            visit(i, j as usize, d);
        }
    });
}

/// Calls `row(i, r2)` for every point `i` but the last, with `r2[t]` the squared
/// minimum-image distance to partner `j = i + 1 + t`: every pair, for cutoffs near `L/2`.
///
/// The shells of R13 and R15 reach `L/2`, where a cell list cannot help (about 52% of all
/// pairs are closer), so this is the all-pairs method over contiguous structure-of-arrays
/// coordinates, in a branch-free loop that the compiler vectorises. The squared distances
/// are bit-identical to those of [`for_each_row`] (whose distances are their square roots),
/// so that [`SquaredShellIndex`](super::shells::SquaredShellIndex) puts every pair in the
/// same shell as [`Shells::index`](super::shells::Shells::index) of its distance.
pub fn for_each_squared_row(points: &[[f64; 3]], domain: &PeriodicBox, mut row: impl FnMut(usize, &[f64])) {
    let w = Wrapped::new(points, domain);
    let n = points.len();
    let l = domain.side();
    let mut r2 = vec![0.0f64; n];
    for i in 0..n.saturating_sub(1) {
        let (xi, yi, zi) = (w.x[i], w.y[i], w.z[i]);
        let out = &mut r2[..n - i - 1];
        let (xs, ys, zs) = (&w.x[i + 1..], &w.y[i + 1..], &w.z[i + 1..]);
        for (((r, &xj), &yj), &zj) in out.iter_mut().zip(xs).zip(ys).zip(zs) {
            let dx = image_abs(xj - xi, l);
            let dy = image_abs(yj - yi, l);
            let dz = image_abs(zj - zi, l);
            *r = dx * dx + dy * dy + dz * dz;
        }
        row(i, out);
    }
}

/// `|image(d)|` for a difference `d` of two coordinates in `[0, L)`: `min(|d|, L − |d|)`.
/// The same value: for `|d| > L/2` the image is `d ∓ L`, whose magnitude is the correctly
/// rounded `L − |d|`; at `|d| = L/2` both are `L/2` (exact); below, `L − |d| > |d|`.
#[inline(always)]
fn image_abs(d: f64, l: f64) -> f64 {
    let a = d.abs();
    let b = l - a;
    // Not `f64::min`, whose NaN handling costs a blend (no NaN can occur here).
    if b < a {
        b
    } else {
        a
    }
}

/// The minimum image of a difference of two coordinates in `[0, L)` (`h = L/2`): the same
/// value as `PeriodicBox::min_image` for such inputs, as a select instead of a division.
#[inline(always)]
fn image(d: f64, l: f64, h: f64) -> f64 {
    d - if d >= h { l } else { 0.0 } + if d < -h { l } else { 0.0 }
}

/// Coordinates wrapped into `[0, L)`, one array per axis.
struct Wrapped {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
}

impl Wrapped {
    fn new(points: &[[f64; 3]], domain: &PeriodicBox) -> Self {
        let axis = |a: usize| points.iter().map(|p| domain.wrap(p[a])).collect();
        Wrapped { x: axis(0), y: axis(1), z: axis(2) }
    }
}

/// The buffers of one row.
struct Rows {
    l: f64,
    h: f64,
    r_max: f64,
    r2max: f64,
    js: Vec<u32>,
    ds: Vec<f64>,
    len: usize,
}

impl Rows {
    fn new(n: usize, domain: &PeriodicBox, r_max: f64) -> Self {
        // The squared test keeps every pair with d < r_max (and perhaps a few on the edge,
        // which the exact test on `d` then drops).
        let r2max = r_max * r_max * (1.0 + 4.0 * f64::EPSILON);
        Rows { l: domain.side(), h: 0.5 * domain.side(), r_max, r2max, js: vec![0; n], ds: vec![0.0; n], len: 0 }
    }

    /// Appends the partners among `candidates` of point `i` (branch-free compaction).
    #[inline]
    fn push(&mut self, w: &Wrapped, i: usize, candidates: impl Iterator<Item = u32>) {
        let (l, h) = (self.l, self.h);
        let image = |d: f64| image(d, l, h);
        let (xi, yi, zi) = (w.x[i], w.y[i], w.z[i]);
        let mut k = self.len;
        for j in candidates {
            let ju = j as usize;
            let dx = image(w.x[ju] - xi);
            let dy = image(w.y[ju] - yi);
            let dz = image(w.z[ju] - zi);
            let r2 = dx * dx + dy * dy + dz * dz;
            self.js[k] = j;
            self.ds[k] = r2;
            k += usize::from(r2 <= self.r2max);
        }
        self.len = k;
    }

    fn fill(&mut self, w: &Wrapped, i: usize, candidates: std::ops::Range<u32>) {
        self.len = 0;
        self.push(w, i, candidates);
    }

    /// Takes square roots, drops the edge cases with `d >= r_max`, and hands the row over.
    fn emit(&mut self, i: usize, row: &mut impl FnMut(usize, &[u32], &[f64])) {
        let n = self.len;
        for d in &mut self.ds[..n] {
            *d = d.sqrt();
        }
        let mut k = 0;
        for t in 0..n {
            let (j, d) = (self.js[t], self.ds[t]);
            self.js[k] = j;
            self.ds[k] = d;
            k += usize::from(d < self.r_max);
        }
        if k > 0 {
            row(i, &self.js[..k], &self.ds[..k]);
        }
    }
}

/// The cell-list method with `m ≥ 3` cells per axis, each of side `L/m ≥ r_max`.
fn cell_rows(w: &Wrapped, m: usize, rows: &mut Rows, row: &mut impl FnMut(usize, &[u32], &[f64])) {
    let n = w.x.len();
    let l = rows.l;
    let cell_of = |x: f64| ((x / l * m as f64) as usize).min(m - 1);
    let key = |i: usize| [cell_of(w.x[i]), cell_of(w.y[i]), cell_of(w.z[i])];
    let flat = |c: [usize; 3]| (c[2] * m + c[1]) * m + c[0];
    // Counting sort of the points by cell: `start[c]..start[c + 1]` indexes `order`.
    let mut start = vec![0usize; m * m * m + 1];
    for i in 0..n {
        start[flat(key(i)) + 1] += 1;
    }
    for c in 0..m * m * m {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut order = vec![0u32; n];
    for i in 0..n {
        let c = flat(key(i));
        order[fill[c]] = i as u32;
        fill[c] += 1;
    }
    for i in 0..n {
        let c = key(i);
        rows.len = 0;
        for dz in [m - 1, 0, 1] {
            for dy in [m - 1, 0, 1] {
                for dx in [m - 1, 0, 1] {
                    let cell = flat([(c[0] + dx) % m, (c[1] + dy) % m, (c[2] + dz) % m]);
                    let later = order[start[cell]..start[cell + 1]].iter().copied().filter(|&j| j as usize > i);
                    rows.push(w, i, later);
                }
            }
        }
        rows.emit(i, row);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::{stream, unit};

    /// The all-pairs method whatever the cutoff.
    fn all_rows(points: &[[f64; 3]], domain: &PeriodicBox, r_max: f64, mut visit: impl FnMut(usize, usize, f64)) {
        let w = Wrapped::new(points, domain);
        let mut rows = Rows::new(points.len(), domain, r_max);
        for i in 0..points.len() {
            rows.fill(&w, i, (i + 1) as u32..points.len() as u32);
            rows.emit(i, &mut |i, js: &[u32], ds: &[f64]| {
                for (&j, &d) in js.iter().zip(ds) {
                    visit(i, j as usize, d);
                }
            });
        }
    }

    #[test]
    fn cell_list_finds_the_same_pairs_as_brute_force() {
        let domain = PeriodicBox::new(2.0);
        for seed in 0..20 {
            let mut rng = stream(seed);
            let n = 70 + 40 * seed as usize;
            let pts: Vec<[f64; 3]> = (0..n).map(|_| [0.0; 3].map(|_| 2.0 * unit(&mut rng))).collect();
            for r_max in [0.1, 0.3, 0.6] {
                let (mut a, mut b) = (Vec::new(), Vec::new());
                all_rows(&pts, &domain, r_max, |i, j, d| a.push((i, j, d.to_bits())));
                for_each_pair_within(&pts, &domain, r_max, |i, j, d| b.push((i, j, d.to_bits())));
                // The definition, with the box's own minimum image.
                let mut c = Vec::new();
                for i in 0..n {
                    for j in i + 1..n {
                        let d = domain.distance(pts[i], pts[j]);
                        if d < r_max {
                            c.push((i, j, d.to_bits()));
                        }
                    }
                }
                a.sort_unstable();
                b.sort_unstable();
                assert_eq!(a, c, "seed {seed}, r_max {r_max}: all pairs against the definition");
                assert_eq!(a, b, "seed {seed}, r_max {r_max}: cell list against all pairs");
            }
        }
    }

    /// The vectorised squared distances are those of the row buffers, bit for bit, and their
    /// roots those of the box's own minimum image (of the wrapped points).
    #[test]
    fn squared_rows_match_the_row_buffers() {
        for (side, seed) in [(1.0, 1u64), (2.0, 2), (0.37, 3)] {
            let domain = PeriodicBox::new(side);
            let mut rng = stream(seed);
            // Some points outside the box, some on the half-box edges.
            let mut pts: Vec<[f64; 3]> = (0..300).map(|_| [0.0; 3].map(|_| side * (3.0 * unit(&mut rng) - 1.0))).collect();
            pts.push([0.0; 3]);
            pts.push([0.5 * side, 0.0, 0.5 * side]);
            pts.push([side, -0.5 * side, 0.25 * side]);
            let w = Wrapped::new(&pts, &domain);
            let mut rows = Rows::new(pts.len(), &domain, f64::INFINITY);
            for_each_squared_row(&pts, &domain, |i, r2| {
                rows.fill(&w, i, (i + 1) as u32..pts.len() as u32);
                assert_eq!(rows.len, r2.len());
                for (t, &x) in r2.iter().enumerate() {
                    assert_eq!(x.to_bits(), rows.ds[t].to_bits(), "side {side}, pair {i}, {}", i + 1 + t);
                    let (a, b) = (domain.wrap3(pts[i]), domain.wrap3(pts[i + 1 + t]));
                    assert_eq!(x.sqrt().to_bits(), domain.distance(a, b).to_bits());
                }
            });
        }
    }
}
