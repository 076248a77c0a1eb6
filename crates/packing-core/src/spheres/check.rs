//! A brute-force checker for sphere packings (SPEC R17), independent of the cell lists and
//! prefilter the engine uses, and of its conflict test: every pair of spheres, minimum image,
//! R17's rule written out again (the distance itself, not its square).

use super::Sphere;
use crate::domain::PeriodicBox;

/// The first pair `(a, b)`, `a < b`, of spheres in conflict (distance at most
/// `(d_a + d_b) / 2 + d_min`), or `None`.
pub fn find_overlap(spheres: &[Sphere], d_min: f64, domain: &PeriodicBox) -> Option<(usize, usize)> {
    for a in 0..spheres.len() {
        for b in a + 1..spheres.len() {
            let (da, db) = (spheres[a].diameter, spheres[b].diameter);
            if domain.distance(spheres[a].centre, spheres[b].centre) <= (da + db) / 2.0 + d_min {
                return Some((a, b));
            }
        }
    }
    None
}
