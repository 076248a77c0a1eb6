//! The diffusion sweep of SPEC R9 for spheres, run after every failed insertion trial.
//!
//! Every active sphere, in placement order, gets one trial move of its centre: an axis
//! uniform in x, y, z; the sense toward the centre (`-1` if the centre's coordinate is
//! `> L/2`, else `+1`) with probability `p_a`, else the opposite; the length its current step
//! `s_a` (initially `initial_step · L`). A move that would conflict (R17) is refused and
//! halves `s_a`; the first time a step falls below `d_min` the sphere is frozen for good and
//! joins the prefilter.

use super::insertion::{SphereSim, Verdict};
use crate::random;

impl SphereSim<'_> {
    /// One sweep over the active spheres (R9).
    pub(super) fn sweep(&mut self) {
        let Some(p) = self.spec.params.pressure else { return };
        let half = 0.5 * self.domain.side();
        self.stats.sweeps += 1;
        let mut frozen_any = false;
        for k in 0..self.active.len() {
            let id = self.active[k];
            let i = id as usize;
            let axis = random::index(&mut self.rng, 3);
            let s = self.spheres[i];
            let toward = if s.centre[axis] > half { -1.0 } else { 1.0 };
            let sense = if random::unit(&mut self.rng) < p[axis] { toward } else { -toward };
            let mut to = s.centre;
            to[axis] = self.domain.wrap(to[axis] + sense * self.steps[i][axis]);
            self.stats.move_attempts += 1;
            if self.check(to, s.diameter, id) == Verdict::Free {
                self.grids[s.class as usize].relocate(id, s.centre, to);
                self.spheres[i].centre = to;
                self.stats.moves += 1;
            } else {
                self.steps[i][axis] *= 0.5;
                if self.steps[i][axis] < self.d_min {
                    self.freeze(i);
                    frozen_any = true;
                }
            }
        }
        if frozen_any {
            let steps = &self.steps;
            self.active.retain(|&id| steps[id as usize] != [0.0; 3]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::insertion::SphereSim;
    use super::super::{Sphere, SphereSpec};
    use crate::{ModelParams, Powder};

    fn spec(pressure: [f64; 3], initial_step: f64) -> SphereSpec {
        SphereSpec::new(
            ModelParams { pressure: Some(pressure), initial_step, ..ModelParams::default() },
            Powder::builtin("fine").unwrap(),
        )
    }

    fn off_centre(s: &Sphere) -> f64 {
        s.centre.iter().map(|x| (x - 0.5).abs()).sum()
    }

    #[test]
    fn a_lone_sphere_drifts_toward_the_centre() {
        let spec = spec([1.0; 3], 0.01);
        let mut sim = SphereSim::new(&spec, 3);
        sim.place(Sphere { class: 0, diameter: 0.06, centre: [0.9, 0.85, 0.1] });
        let before = off_centre(&sim.spheres[0]);
        for _ in 0..30 {
            sim.sweep();
        }
        let s = sim.spheres[0];
        // Every move is free and goes 0.01 toward the centre plane of its axis.
        assert_eq!(sim.stats.moves, 30);
        assert!((off_centre(&s) - (before - 0.30)).abs() < 1e-9, "{:?}", s.centre);
        assert!(s.centre[0] <= 0.9 && s.centre[1] <= 0.85 && s.centre[2] >= 0.1);
        assert_eq!(sim.active, vec![0], "a free sphere stays active");
        // The grid followed: the new position conflicts, the old one (at least 0.3 / √3
        // away) is free.
        assert!(sim.grids[0].conflicts(s.centre, 0.06, u32::MAX));
        assert!(!sim.grids[0].conflicts([0.9, 0.85, 0.1], 0.06, u32::MAX));
    }

    #[test]
    fn outward_pressure_drifts_away_and_diffusion_does_not_drift() {
        let spec_out = spec([0.0; 3], 0.01);
        let mut sim = SphereSim::new(&spec_out, 3);
        sim.place(Sphere { class: 0, diameter: 0.06, centre: [0.7, 0.65, 0.3] });
        let before = off_centre(&sim.spheres[0]);
        for _ in 0..10 {
            sim.sweep();
        }
        assert!((off_centre(&sim.spheres[0]) - (before + 0.10)).abs() < 1e-9);
        // p = 1/2: the mean displacement over many lone spheres is zero within its error.
        let spec_half = spec([0.5; 3], 0.001);
        let mut total = 0.0;
        let runs = 400;
        for seed in 0..runs {
            let mut sim = SphereSim::new(&spec_half, seed);
            sim.place(Sphere { class: 0, diameter: 0.06, centre: [0.75, 0.75, 0.75] });
            for _ in 0..100 {
                sim.sweep();
            }
            total += off_centre(&sim.spheres[0]) - 0.75;
        }
        // Each run: 100 steps of ±0.001, sd 0.01; the mean of 400 has sd 0.0005.
        let mean = total / runs as f64;
        assert!(mean.abs() < 4.0 * 0.0005, "pure diffusion drifted by {mean}");
    }

    /// Where the jammed sphere sits.
    const JAMMED: [f64; 3] = [0.6, 0.6, 0.6];

    /// A sphere at `JAMMED`, the only active one, with a blocker toward the centre on each
    /// axis just out of reach (gap 0.001): every move toward the centre is refused.
    fn jammed(spec: &SphereSpec) -> SphereSim<'_> {
        let d_min = spec.params.d_min();
        let mut sim = SphereSim::new(spec, 5);
        sim.place(Sphere { class: 0, diameter: 0.06, centre: JAMMED });
        for axis in 0..3 {
            let mut o = JAMMED;
            o[axis] -= 0.06 + d_min + 0.001;
            sim.place(Sphere { class: 0, diameter: 0.06, centre: o });
        }
        sim.active = vec![0];
        sim
    }

    #[test]
    fn a_jammed_sphere_halves_its_steps_and_freezes() {
        let spec = spec([1.0; 3], 0.02);
        let mut sim = jammed(&spec);
        for _ in 0..20 {
            sim.sweep();
        }
        // Refused moves halve a step: 0.02, 0.01, then 0.005 < d_min freezes the sphere on
        // the second refusal along one axis, after 2 to 4 attempts.
        assert!(sim.active.is_empty(), "the jammed sphere must freeze");
        assert_eq!(sim.stats.moves, 0);
        assert!((2..=4).contains(&sim.stats.move_attempts), "{} attempts", sim.stats.move_attempts);
        assert_eq!(sim.spheres[0].centre, JAMMED);
        assert_eq!(sim.steps[0], [0.0; 3]);
        let attempts = sim.stats.move_attempts;
        sim.sweep();
        assert_eq!(sim.stats.move_attempts, attempts, "a frozen sphere is never moved again");
    }

    /// R9 for spheres: a refused move halves the step of its own axis only. A sphere whose
    /// x moves toward the centre all run into a wall of spheres (one layer, `d + d_min + 0.001`
    /// away in x, spanning y and z wherever its free moves take it) keeps its y and z steps,
    /// and freezes at the third refused x move (`4 d_min` to `d_min / 2`).
    #[test]
    fn a_refused_move_halves_only_its_own_axis() {
        let d_min = ModelParams::default().d_min();
        let s0 = 4.0 * d_min;
        let spec = spec([1.0; 3], s0);
        let mut sim = SphereSim::new(&spec, 9);
        sim.place(Sphere { class: 0, diameter: 0.06, centre: JAMMED });
        for (j, k) in (0..196).map(|t| (t % 14, t / 14)) {
            let centre = [JAMMED[0] - 0.06 - d_min - 0.001, 0.4 + 0.03 * f64::from(j), 0.4 + 0.03 * f64::from(k)];
            sim.place(Sphere { class: 0, diameter: 0.06, centre });
        }
        sim.active = vec![0];
        for _ in 0..300 {
            sim.sweep();
            if sim.active.is_empty() {
                break;
            }
            let refused = sim.stats.move_attempts - sim.stats.moves;
            assert_eq!(sim.steps[0], [s0 * 0.5f64.powi(refused as i32), s0, s0], "after {refused} refused x moves");
        }
        assert!(sim.active.is_empty(), "the sphere must freeze from its x refusals");
        assert_eq!(sim.stats.move_attempts - sim.stats.moves, 3, "frozen at the third refusal");
        assert!(sim.stats.moves > 0, "y and z moves were free");
        assert_eq!(sim.spheres[0].centre[0], JAMMED[0], "never moved along x");
    }

    /// As for blocks, a step of exactly `d_min` is still tried (the freeze is at `< d_min`):
    /// the jammed sphere above, starting at `4 d_min`, is active while a step equals `d_min`
    /// and freezes after 3 to 7 attempts. (An audit's mutant `<= d_min` passed every test but
    /// a pinned fingerprint.)
    #[test]
    fn a_step_of_exactly_d_min_is_still_tried() {
        let d_min = ModelParams::default().d_min();
        let spec = spec([1.0; 3], 4.0 * d_min);
        let mut sim = jammed(&spec);
        let mut at_d_min = false;
        for _ in 0..30 {
            sim.sweep();
            if sim.steps[0].contains(&d_min) {
                assert_eq!(sim.active, vec![0], "a step of d_min is no reason to freeze");
                at_d_min = true;
            }
        }
        assert!(at_d_min, "some step came down to d_min");
        assert!(sim.active.is_empty(), "the jammed sphere must freeze");
        assert!((3..=7).contains(&sim.stats.move_attempts), "{} attempts", sim.stats.move_attempts);
    }
}
