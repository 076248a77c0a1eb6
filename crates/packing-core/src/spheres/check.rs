//! A brute-force checker for sphere packings (SPEC R17), independent of the cell lists and
//! prefilter the engine uses: every pair of spheres, minimum image.

use super::grid::conflict;
use super::Sphere;
use crate::domain::PeriodicBox;

/// The first pair `(a, b)`, `a < b`, of spheres in conflict (distance at most
/// `(d_a + d_b) / 2 + d_min`), or `None`.
pub fn find_overlap(spheres: &[Sphere], d_min: f64, domain: &PeriodicBox) -> Option<(usize, usize)> {
    for a in 0..spheres.len() {
        for b in a + 1..spheres.len() {
            let delta = domain.delta(spheres[a].centre, spheres[b].centre);
            if conflict(delta, spheres[a].diameter, spheres[b].diameter, d_min) {
                return Some((a, b));
            }
        }
    }
    None
}
