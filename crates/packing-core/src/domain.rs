//! The periodic cubic domain of SPEC R1.
//!
//! For a cube of side `L`, [`PeriodicBox::wrap`] maps any coordinate into `[0, L)` and
//! [`PeriodicBox::min_image`] maps any difference into `[-L/2, L/2)`. All lengths are in
//! domain units (the paper's `L = 1`).

use serde::{Deserialize, Serialize};

/// A periodic cube of side `L` (SPEC R1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PeriodicBox {
    side: f64,
}

impl PeriodicBox {
    /// A cube of side `side`; the caller guarantees `side > 0` and finite
    /// (the parameters are validated before a box is built).
    pub fn new(side: f64) -> Self {
        debug_assert!(side > 0.0 && side.is_finite());
        Self { side }
    }

    /// The side length `L`.
    pub fn side(&self) -> f64 {
        self.side
    }

    /// The volume `L³`.
    pub fn volume(&self) -> f64 {
        self.side * self.side * self.side
    }

    /// Wraps a coordinate into `[0, L)`.
    #[inline]
    pub fn wrap(&self, x: f64) -> f64 {
        let l = self.side;
        if (0.0..l).contains(&x) {
            return x;
        }
        // The periods to take off: `floor(x / L)`, exactly, without a library call where the
        // quotient is small enough for `floor_to_isize` (always, for coordinates of a block
        // near the domain).
        let q = x / l;
        let k = if q.abs() < 1e15 { floor_to_isize(q) as f64 } else { q.floor() };
        let y = x - l * k;
        // `x` slightly below a multiple of `L` can round up to exactly `L`.
        if y >= l || y < 0.0 {
            0.0
        } else {
            y
        }
    }

    /// Wraps a point component-wise into `[0, L)³`.
    #[inline]
    pub fn wrap3(&self, p: [f64; 3]) -> [f64; 3] {
        [self.wrap(p[0]), self.wrap(p[1]), self.wrap(p[2])]
    }

    /// The minimum image of a difference, in `[-L/2, L/2)`.
    #[inline]
    pub fn min_image(&self, d: f64) -> f64 {
        let l = self.side;
        let h = 0.5 * l;
        if (-h..h).contains(&d) {
            return d;
        }
        let m = d - l * (d / l + 0.5).floor();
        if m >= h {
            m - l
        } else {
            m
        }
    }

    /// The minimum-image difference vector `b - a`.
    #[inline]
    pub fn delta(&self, a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [self.min_image(b[0] - a[0]), self.min_image(b[1] - a[1]), self.min_image(b[2] - a[2])]
    }

    /// Euclidean minimum-image distance between two points.
    #[inline]
    pub fn distance(&self, a: [f64; 3], b: [f64; 3]) -> f64 {
        let d = self.delta(a, b);
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    }

    /// Chebyshev (max-norm) minimum-image distance, the metric of the overlap rule R6.
    #[inline]
    pub fn chebyshev(&self, a: [f64; 3], b: [f64; 3]) -> f64 {
        let d = self.delta(a, b);
        d[0].abs().max(d[1].abs()).max(d[2].abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_stays_in_half_open_range() {
        let b = PeriodicBox::new(1.0);
        assert_eq!(b.wrap(0.0), 0.0);
        assert_eq!(b.wrap(1.0), 0.0);
        assert_eq!(b.wrap(-0.25), 0.75);
        assert_eq!(b.wrap(2.5), 0.5);
        assert!(b.wrap(-1e-18) < 1.0, "tiny negatives must not wrap to L");
        let b3 = PeriodicBox::new(3.0);
        assert_eq!(b3.wrap(3.5), 0.5);
        assert_eq!(b3.wrap(-0.5), 2.5);
    }

    #[test]
    fn min_image_at_the_edges() {
        let b = PeriodicBox::new(1.0);
        assert_eq!(b.min_image(0.5), -0.5, "L/2 maps to -L/2 (half-open range)");
        assert_eq!(b.min_image(-0.5), -0.5);
        assert!((b.min_image(0.9) - -0.1).abs() < 1e-15);
        assert!((b.min_image(-0.9) - 0.1).abs() < 1e-15);
        assert!((b.min_image(2.3) - 0.3).abs() < 1e-12);
        assert!((b.chebyshev([0.01, 0.5, 0.5], [0.99, 0.5, 0.5]) - 0.02).abs() < 1e-15);
    }
}

/// `floor(x)` as an integer, exactly (for `|x| < 2^62`), without a call: targets without a
/// rounding instruction (baseline x86-64) call a library `floor` for `f64::floor`. Truncation
/// toward zero is exact, and one exact comparison corrects it for negative non-integers.
#[inline(always)]
pub fn floor_to_isize(x: f64) -> isize {
    let t = x as isize;
    if (t as f64) > x {
        t - 1
    } else {
        t
    }
}

/// `x` truncated to an index, for a non-negative `x` below `2^62` (a cell from a wrapped
/// coordinate): the same value as `x as usize`, with the signed conversion (one instruction
/// on x86-64) where the unsigned one takes a few more for its upper half-range. Negative
/// inputs give 0, as `as usize` does.
#[inline(always)]
pub fn trunc_to_index(x: f64) -> usize {
    (x as isize).max(0) as usize
}

/// `ceil(x)` as an integer, exactly (for `|x| < 2^62`), as [`floor_to_isize`].
#[inline(always)]
pub fn ceil_to_isize(x: f64) -> isize {
    let t = x as isize;
    if (t as f64) < x {
        t + 1
    } else {
        t
    }
}

#[cfg(test)]
mod rounding_tests {
    use super::*;

    /// The wrap with the exact floor gives what the library floor gives, at and around
    /// multiples of the period too.
    #[test]
    fn wrap_matches_the_library_floor() {
        let library = |l: f64, x: f64| {
            if (0.0..l).contains(&x) {
                return x;
            }
            let y = x - l * (x / l).floor();
            if y >= l || y < 0.0 {
                0.0
            } else {
                y
            }
        };
        let mut rng = crate::random::stream(5);
        for l in [1.0, 0.7, 2.5, 1.0 / 3.0] {
            let b = PeriodicBox::new(l);
            let mut xs: Vec<f64> = (0..20_000).map(|_| (crate::random::unit(&mut rng) - 0.5) * 6.0 * l).collect();
            for k in -3..=3 {
                let m = f64::from(k) * l;
                // The multiple and its neighbours an ulp or so away.
                let e = m.abs() * f64::EPSILON;
                xs.extend([m, m + e, m - e, m + 0.5 * e, m - 0.5 * e, m + 1e-17, m - 1e-17]);
            }
            xs.extend([1e16, -1e16, 1e300, -1e300]);
            for x in xs {
                assert_eq!(b.wrap(x).to_bits(), library(l, x).to_bits(), "L {l}, x {x:e}");
            }
        }
    }

    #[test]
    fn index_truncation_matches_the_unsigned_cast() {
        for x in [0.0, -0.0, 0.3, 0.999_999_999_999, 1.0, 255.999_999_999_99, 256.0, 1e6 + 0.5, -0.5, -3.0, f64::NAN] {
            assert_eq!(trunc_to_index(x), x as usize, "{x}");
        }
    }

    #[test]
    fn floor_and_ceil_match_the_library_ones() {
        let mut rng = crate::random::stream(23);
        let specials = [0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 1e-300, -1e-300, 4.0 - 1e-15, -4.0 + 1e-15, 1e15 + 0.5, -1e15 - 0.5];
        for k in 0..200_000 {
            let x = if k < specials.len() {
                specials[k]
            } else {
                let scale = [1.0, 300.0, 1e6][k % 3];
                (crate::random::unit(&mut rng) * 2.0 - 1.0) * scale
            };
            assert_eq!(floor_to_isize(x), x.floor() as isize, "floor {x:e}");
            assert_eq!(ceil_to_isize(x), x.ceil() as isize, "ceil {x:e}");
        }
    }
}
