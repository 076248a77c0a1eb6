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

#[cfg(test)]
mod tests {
    use super::*;

    /// R17 is inclusive: two spheres whose centre distance is exactly `(d_i + d_j)/2 + d_min`
    /// overlap (binary-exact values: diameters 0.25 and 0.5, `d_min = 0.125`, distance 0.5,
    /// across a periodic face), and a sixteenth more does not.
    #[test]
    fn an_overlap_at_exactly_the_reach_is_found() {
        let domain = PeriodicBox::new(2.0);
        let at = |x: f64| {
            vec![
                Sphere { class: 0, diameter: 0.25, centre: [1.75, 1.0, 1.0] },
                Sphere { class: 1, diameter: 0.5, centre: [x, 1.0, 1.0] },
            ]
        };
        assert_eq!(find_overlap(&at(0.25), 0.125, &domain), Some((0, 1)), "exactly the reach across the face");
        assert_eq!(find_overlap(&at(0.3125), 0.125, &domain), None, "a sixteenth beyond");
    }
}
