//! Checkers for tests and users: a brute-force search for overlapping blocks (SPEC R6),
//! independent of every index the engines use.

use crate::block::Block;
use crate::domain::PeriodicBox;

/// The first pair of blocks `(a, b)` with a pair of spheres in conflict (R6), by brute force
/// over every pair of spheres of different blocks (blocks far apart are skipped by a bound
/// on their extent, which cannot hide a conflict).
pub fn find_conflict(blocks: &[Block], radius: f64, d_min: f64, domain: &PeriodicBox) -> Option<(usize, usize)> {
    let reach = 2.0 * radius + d_min;
    let centres: Vec<Vec<[f64; 3]>> = blocks.iter().map(|b| b.sphere_centres(radius, domain)).collect();
    let coms: Vec<[f64; 3]> = blocks.iter().map(|b| b.centre_of_mass(radius, domain)).collect();
    // Half the lattice diagonal bounds every sphere's distance from the centre of mass.
    let half_diag: Vec<f64> = blocks
        .iter()
        .map(|b| {
            let s = b.shape.n.map(|k| f64::from(k - 1) * radius);
            0.5 * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt()
        })
        .collect();
    for a in 0..blocks.len() {
        for b in a + 1..blocks.len() {
            // Chebyshev distance <= Euclidean: a conflict needs centres within this bound.
            if domain.distance(coms[a], coms[b]) > half_diag[a] + half_diag[b] + reach * 3f64.sqrt() + 1e-9 {
                continue;
            }
            for &p in &centres[a] {
                if centres[b].iter().any(|&q| domain.chebyshev(p, q) <= reach) {
                    return Some((a, b));
                }
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BlockShape, Orientation};

    /// One sphere (`n = 1, 1, 1`) at `p`.
    fn sphere(p: [f64; 3]) -> Block {
        Block { class: 0, shape: BlockShape { n: [1, 1, 1] }, orientation: Orientation::default(), origin: p }
    }

    /// R6 is inclusive: spheres exactly `D` apart on one axis (here across a periodic face,
    /// binary-exact values: `L = 4`, `r = 0.25`, `d_min = 0.5`, `D = 1`) conflict, and a
    /// little more than `D` does not.
    #[test]
    fn a_conflict_at_exactly_d_is_found() {
        let domain = PeriodicBox::new(4.0);
        let at = |x: f64| vec![sphere([3.5, 1.0, 1.0]), sphere([x, 1.5, 0.5])];
        assert_eq!(find_conflict(&at(0.5), 0.25, 0.5, &domain), Some((0, 1)), "exactly D across the face");
        assert_eq!(find_conflict(&at(0.5625), 0.25, 0.5, &domain), None, "D + 1/16");
    }

    /// R6 bounds the largest of `|Δx|, |Δy|, |Δz|`, so a conflict can lie along a diagonal,
    /// `√3 D` apart in Euclidean distance: found for spheres and for blocks whose nearest
    /// spheres are corners, at `0.99 D` on every axis (and not at `1.01 D` on one of them).
    #[test]
    fn diagonal_conflicts_are_found() {
        let (r, d_min) = (0.02, 2.0 / 256.0);
        let d = 2.0 * r + d_min;
        let domain = PeriodicBox::new(1.0);
        let near = 0.99 * d;
        assert_eq!(find_conflict(&[sphere([0.3; 3]), sphere([0.3 + near; 3])], r, d_min, &domain), Some((0, 1)));
        let big = |origin: [f64; 3]| Block {
            class: 0,
            shape: BlockShape { n: [4, 3, 2] },
            orientation: Orientation::default(),
            origin,
        };
        // The far corner of the first block is (3 r, 2 r, r) from its first sphere.
        let corner = [0.2 + 3.0 * r, 0.2 + 2.0 * r, 0.2 + r];
        let blocks = [big([0.2; 3]), big(corner.map(|c| c + near))];
        assert_eq!(find_conflict(&blocks, r, d_min, &domain), Some((0, 1)), "corner to corner");
        let apart = [big([0.2; 3]), big([corner[0] + 1.01 * d, corner[1] + near, corner[2] + near])];
        assert_eq!(find_conflict(&apart, r, d_min, &domain), None, "beyond D on x");
    }
}
