//! Voxel packing fractions of spheres (SPEC R11, R12 applied to R17).
//!
//! The domain is cut into `N³` voxels of side `h = L / N`. A sphere of diameter `d` centred
//! at `c` claims:
//! - **touched** (the paper's convention): the voxels it overlaps with positive volume, i.e.
//!   whose closest point to `c` is at distance `< d / 2`;
//! - **centre**: the voxels whose centre lies strictly inside it, at distance `< d / 2`.
//!
//! Rows along x are claimed as runs from the half-chord, and each run's ends are checked
//! against the voxel predicate itself, so rounding in the square root cannot move a voxel
//! in or out. The exact fraction is `Σ (π/6) d³ / L³`: spheres never overlap. Per-class
//! densities are the voxels each class adds, classes marked in order; with `d_min` at least
//! a voxel diagonal (two voxel widths by default) spheres never share a touched voxel.

use super::SpherePacking;
use crate::bitgrid::BitGrid;
use crate::domain::{ceil_to_isize, floor_to_isize};
use crate::voxel::Convention;
use serde::{Deserialize, Serialize};

/// The packing fractions of a finished sphere realization.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SphereFractions {
    /// Touched-voxel fraction (the paper's convention).
    pub phi_touched: f64,
    /// Centre-in-sphere voxel fraction.
    pub phi_centre: f64,
    /// Exact volume fraction `Σ (π/6) d³ / L³`.
    pub phi_exact: f64,
    /// Touched-voxel fraction of each class.
    pub densities_touched: Vec<f64>,
    /// Centre-convention fraction of each class.
    pub densities_centre: Vec<f64>,
    /// Exact volume fraction of each class.
    pub densities_exact: Vec<f64>,
}

/// The distance from `x` to the interval `[lo, hi]` on one axis (0 inside).
#[inline]
fn gap(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo - x
    } else if x > hi {
        x - hi
    } else {
        0.0
    }
}

/// Sets the voxels of `grid` (side `h`, unwrapped indices wrap periodically) that the sphere
/// of diameter `d` at `c` claims under `conv`.
pub fn mark_sphere(grid: &mut BitGrid, h: f64, c: [f64; 3], d: f64, conv: Convention) {
    let rho = 0.5 * d;
    let rho2 = rho * rho;
    // The squared distance that decides voxel i on an axis through x.
    let axis2 = |x: f64, i: isize| -> f64 {
        let lo = i as f64 * h;
        let t = match conv {
            Convention::Touched => gap(x, lo, lo + h),
            Convention::Centre => (lo + 0.5 * h - x).abs(),
        };
        t * t
    };
    let range = |x: f64| floor_to_isize((x - rho) / h) - 1..=floor_to_isize((x + rho) / h) + 1;
    for k in range(c[2]) {
        let ez = axis2(c[2], k);
        if ez >= rho2 {
            continue;
        }
        for j in range(c[1]) {
            let eyz = ez + axis2(c[1], j);
            if eyz >= rho2 {
                continue;
            }
            let inside = |i: isize| eyz + axis2(c[0], i) < rho2;
            // The run from the half-chord, then its ends corrected by the predicate.
            let s = (rho2 - eyz).sqrt();
            let (mut a, mut b) = match conv {
                Convention::Touched => (floor_to_isize((c[0] - s) / h), ceil_to_isize((c[0] + s) / h) - 1),
                Convention::Centre => (floor_to_isize((c[0] - s) / h - 0.5) + 1, ceil_to_isize((c[0] + s) / h - 0.5) - 1),
            };
            while a <= b && !inside(a) {
                a += 1;
            }
            while inside(a - 1) {
                a -= 1;
            }
            while b >= a && !inside(b) {
                b -= 1;
            }
            while inside(b + 1) {
                b += 1;
            }
            if a <= b {
                grid.set_box([a, j, k], [b, j, k]);
            }
        }
    }
}

impl SphereFractions {
    /// Measures a finished packing (R11, R12).
    pub fn of(packing: &SpherePacking) -> Self {
        let p = &packing.spec.params;
        let n = p.voxels as usize;
        let h = p.domain / n as f64;
        let total = (n as f64).powi(3);
        let classes = packing.spec.powder.classes.len();
        let measure = |conv: Convention| {
            let mut grid = BitGrid::new(n);
            let mut per_class = vec![0.0; classes];
            for (class, share) in per_class.iter_mut().enumerate() {
                let before = grid.count();
                for s in packing.spheres.iter().filter(|s| s.class as usize == class) {
                    mark_sphere(&mut grid, h, s.centre, s.diameter, conv);
                }
                *share = (grid.count() - before) as f64 / total;
            }
            (grid.count() as f64 / total, per_class)
        };
        let (phi_touched, densities_touched) = measure(Convention::Touched);
        let (phi_centre, densities_centre) = measure(Convention::Centre);
        let v = packing.domain().volume();
        let mut densities_exact = vec![0.0; classes];
        for s in &packing.spheres {
            densities_exact[s.class as usize] += s.volume() / v;
        }
        SphereFractions {
            phi_touched,
            phi_centre,
            phi_exact: densities_exact.iter().sum(),
            densities_touched,
            densities_centre,
            densities_exact,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random;

    fn count(n: usize, c: [f64; 3], d: f64, conv: Convention) -> BitGrid {
        let mut g = BitGrid::new(n);
        mark_sphere(&mut g, 1.0 / n as f64, c, d, conv);
        g
    }

    #[test]
    fn sphere_on_voxel_boundaries() {
        // N = 8, h = 1/8: a sphere of radius h about a voxel corner overlaps the eight voxels
        // around the corner; their face neighbours' closest point is at distance h, which is
        // not < h. The eight voxel centres are at h √3 / 2 < h, inside.
        let t = count(8, [0.5, 0.5, 0.5], 0.25, Convention::Touched);
        assert_eq!(t.count(), 8);
        let c = count(8, [0.5, 0.5, 0.5], 0.25, Convention::Centre);
        assert_eq!(c.count(), 8);
        // Radius 1.5 h about the same corner: of the 4³ voxels of [-2h, 2h]³, the closest
        // distance is h times the root of the number of axes on which the voxel is an outer
        // one: 8 inner (0), 24 with one outer axis (h), 24 with two (1.41 h) are in; the 8
        // with three (1.73 h) are out: 56.
        let t = count(8, [0.5, 0.5, 0.5], 0.375, Convention::Touched);
        assert_eq!(t.count(), 56);
        // Centres at (±h/2, ±h/2, ±h/2) (distance 0.87 h) and (±3h/2, ±h/2, ±h/2)
        // (distance 1.66 h > 1.5 h): only the inner 8.
        let c = count(8, [0.5, 0.5, 0.5], 0.375, Convention::Centre);
        assert_eq!(c.count(), 8);
    }

    #[test]
    fn sphere_centred_in_a_voxel() {
        // h = 1/8, centre at the middle of voxel (4, 4, 4), radius h: touched are the voxel,
        // its 6 face neighbours (closest h/2), 12 edge neighbours (h/√2 = 0.71 h) and 8
        // corner neighbours (h √3 / 2 = 0.87 h): 27. Centre convention: the voxel's own
        // centre (0) and the face neighbours' at exactly h (not strictly inside): 1.
        let c0 = [0.5625; 3];
        assert_eq!(count(8, c0, 0.25, Convention::Touched).count(), 27);
        assert_eq!(count(8, c0, 0.25, Convention::Centre).count(), 1);
        // A hair larger: the face neighbours' centres enter.
        assert_eq!(count(8, c0, 0.25 + 1e-9, Convention::Centre).count(), 7);
    }

    #[test]
    fn sphere_across_periodic_faces() {
        // The corner sphere at the domain's corner (0, 0, 0), radius h: the eight voxels
        // 0 and 7 on each axis.
        let t = count(8, [0.0, 0.0, 0.0], 0.25, Convention::Touched);
        assert_eq!(t.count(), 8);
        for i in [0, 7] {
            for j in [0, 7] {
                for k in [0, 7] {
                    assert!(t.get(i, j, k), "voxel ({i}, {j}, {k})");
                }
            }
        }
        // Centred in voxel (0, 4, 4) with radius h: its x neighbours are voxels 7 and 1.
        let t = count(8, [0.0625, 0.5625, 0.5625], 0.25, Convention::Touched);
        assert_eq!(t.count(), 27);
        assert!(t.get(7, 4, 4) && t.get(7, 3, 5) && t.get(1, 5, 5) && !t.get(2, 4, 4) && !t.get(6, 4, 4));
    }

    /// The row-run marking against the predicate on every voxel, for random spheres.
    #[test]
    fn runs_equal_the_voxel_predicate() {
        let n = 40;
        let h = 1.0 / n as f64;
        let mut rng = random::stream(9);
        for _ in 0..40 {
            let c = [0; 3].map(|_| random::unit(&mut rng));
            let d = 0.02 + 0.3 * random::unit(&mut rng);
            for conv in [Convention::Touched, Convention::Centre] {
                let g = count(n, c, d, conv);
                let mut direct = 0u64;
                for k in 0..n {
                    for j in 0..n {
                        for i in 0..n {
                            let idx = [i, j, k];
                            // The nearest periodic image of the voxel on each axis.
                            let e: f64 = (0..3)
                                .map(|a| {
                                    let lo = idx[a] as f64 * h;
                                    (-1..=1)
                                        .map(|w| {
                                            let lo = lo + f64::from(w);
                                            let t = match conv {
                                                Convention::Touched => gap(c[a], lo, lo + h),
                                                Convention::Centre => (lo + 0.5 * h - c[a]).abs(),
                                            };
                                            t * t
                                        })
                                        .fold(f64::INFINITY, f64::min)
                                })
                                .sum();
                            let inside = e < 0.25 * d * d;
                            direct += u64::from(inside);
                            assert_eq!(g.get(i, j, k), inside, "{conv:?} c {c:?} d {d} voxel {idx:?}");
                        }
                    }
                }
                assert_eq!(g.count(), direct);
            }
        }
    }
}
