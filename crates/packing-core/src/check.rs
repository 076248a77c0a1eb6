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
