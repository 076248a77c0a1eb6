//! The diffusion sweep of SPEC R9 ("pressure"), run after every failed insertion trial.
//!
//! Every active block, in placement order, gets one trial move: an axis uniform in x, y, z;
//! the sense toward the centre (`-1` if the first sphere's coordinate is `> L/2`, else `+1`)
//! with probability `p_a`, else the opposite; the length its current step `s_a` (initially
//! `initial_step · L`). A move that would conflict (R6) is refused and halves `s_a`; the
//! first time a step falls below `d_min` the block is frozen for good. `p = 1` on every axis
//! is the paper's "press"; `0.5` is pure diffusion (R10).
//!
//! The cost of a sweep is proportional to the number of active blocks only: frozen blocks
//! are dropped from the active list, and in the fast engine they join the sieve, which
//! prefilters the moves of the others too.

use crate::block::{lattice_offsets, LatticeAxes};
use crate::index::SphereIndex;
use crate::random;
use crate::rsa::Simulation;

impl Simulation<'_> {
    /// One sweep over the active blocks (R9).
    pub(crate) fn sweep(&mut self) {
        let Some(p) = self.spec.params.pressure else { return };
        let d_min = self.spec.params.d_min();
        let half = 0.5 * self.domain.side();
        let r = self.spec.params.radius;
        self.stats.sweeps += 1;
        let mut moved = std::mem::take(&mut self.trial_centres);
        let mut frozen_any = false;
        for k in 0..self.active.len() {
            let id = self.active[k];
            let b = id as usize;
            let axis = random::index(&mut self.rng, 3);
            let toward = if self.blocks[b].origin[axis] > half { -1.0 } else { 1.0 };
            let sense = if random::unit(&mut self.rng) < p[axis] { toward } else { -toward };
            let delta = sense * self.steps[b][axis];
            self.stats.move_attempts += 1;
            // The moved spheres are rebuilt from the moved origin, so the stored centres are
            // always exactly `wrap(p0 + R · offset)` of the block as written out.
            let mut origin = self.blocks[b].origin;
            origin[axis] = self.domain.wrap(origin[axis] + delta);
            let block = &self.blocks[b];
            let domain = self.domain;
            // A sphere at lattice offset `o` of the moved block.
            let place = |o: [f64; 3]| domain.wrap3([origin[0] + o[0], origin[1] + o[1], origin[2] + o[2]]);
            let blocked = if self.fast {
                // Corners first against the sieve of frozen blocks, then (a large block) exactly
                // one by one (a refused move is mostly refused there), then every sphere:
                // against the sieve, then exactly from the side of the foreign spheres near
                // the moved block (`CellGrid::lattice_conflict`, the mover left in the grid and
                // its own entries skipped). The spheres come from the block's lattice offsets,
                // made once: the same values as `wrap(p0 + R · offset)` computed afresh.
                if self.offsets[b].is_empty() {
                    lattice_offsets(&block.shape, &block.orientation, r, &mut self.offsets[b]);
                }
                let offsets = &self.offsets[b];
                let [nx, ny, _] = block.shape.n;
                let at = |i: u32, j: u32, k: u32| place(offsets[((k * ny + j) * nx + i) as usize]);
                let sieve = self.sieve.as_ref();
                let few = block.shape.sphere_count() <= 8;
                corners(block.shape.n).any(|(i, j, k)| sieve.is_some_and(|s| s.contains(at(i, j, k))))
                    || (!few && corners(block.shape.n).any(|(i, j, k)| self.grid.conflicts_shifted(at(i, j, k), id)))
                    || {
                        moved.clear();
                        moved.extend(offsets.iter().map(|&o| place(o)));
                        if few {
                            moved.iter().any(|&c| self.grid.conflicts_shifted(c, id))
                        } else {
                            sieve.is_some_and(|s| moved.iter().any(|&c| s.contains(c))) || {
                                let axes = LatticeAxes::new(&block.orientation, r);
                                self.grid.lattice_conflict(origin, &axes, block.shape.n, &moved, id, &mut self.batch)
                            }
                        }
                    }
            } else {
                // The reference: every moved sphere checked in lattice order, the mover
                // staying in the grid (its own spheres are skipped by their id).
                let axes = LatticeAxes::new(&block.orientation, r);
                fill_lattice(&mut moved, block.shape.n, |i, j, k| place(axes.offset(i, j, k)));
                self.grid.any_conflict(&moved, id)
            };
            if blocked {
                self.steps[b][axis] *= 0.5;
                if self.steps[b][axis] < d_min {
                    self.steps[b] = [0.0; 3];
                    frozen_any = true;
                }
            } else {
                self.grid.remove(id, &self.centres[b]);
                self.grid.insert(id, &moved);
                self.stats.moves += 1;
                std::mem::swap(&mut self.centres[b], &mut moved);
                self.blocks[b].origin = origin;
            }
        }
        if frozen_any {
            let mut still = Vec::with_capacity(self.active.len());
            for k in 0..self.active.len() {
                let id = self.active[k];
                if self.steps[id as usize][0] == 0.0 {
                    self.freeze(id as usize);
                } else {
                    still.push(id);
                }
            }
            self.active = still;
        }
        self.trial_centres = moved;
    }
}

/// The distinct corner spheres `(i, j, k)` of a lattice of `n` spheres per axis, the first
/// sphere and the far corner first, one by one (a check mostly ends at the first or second).
///
/// The corners are the 8 patterns of `0` or `n - 1` per axis, in a fixed order; on an axis
/// with one sphere both are 0, and a pattern equal to an earlier one is left out.
#[inline]
pub(crate) fn corners(n: [u32; 3]) -> impl Iterator<Item = (u32, u32, u32)> {
    // Bit 0 picks n_x - 1 (else 0), bit 1 n_y - 1, bit 2 n_z - 1.
    const ORDER: [u8; 8] = [0b000, 0b111, 0b001, 0b010, 0b100, 0b011, 0b101, 0b110];
    let (a, b, c) = (n[0] - 1, n[1] - 1, n[2] - 1);
    let live = u8::from(a > 0) | u8::from(b > 0) << 1 | u8::from(c > 0) << 2;
    let mut seen = 0u8;
    ORDER
        .into_iter()
        .filter(move |&p| {
            // The pattern's value is that of its bits on the live axes.
            let bit = 1u8 << (p & live);
            let new = seen & bit == 0;
            seen |= bit;
            new
        })
        .map(move |p| (if p & 1 != 0 { a } else { 0 }, if p & 2 != 0 { b } else { 0 }, if p & 4 != 0 { c } else { 0 }))
}

/// The sphere centres of a lattice in block order (`i` fastest, then `j`, then `k`).
fn fill_lattice(out: &mut Vec<[f64; 3]>, n: [u32; 3], at: impl Fn(u32, u32, u32) -> [f64; 3]) {
    out.clear();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                out.push(at(i, j, k));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::corners;
    use crate::rsa::{RunSpec, Simulation};
    use crate::{Block, BlockShape, Case, ModelParams, Orientation, Powder};

    fn spec(pressure: [f64; 3], initial_step: f64) -> RunSpec {
        RunSpec {
            params: ModelParams { pressure: Some(pressure), initial_step, ..ModelParams::default() },
            powder: Powder::builtin("fine").unwrap(),
            case: Case::builtin("I").unwrap(),
        }
    }

    fn cube(origin: [f64; 3]) -> Block {
        Block { class: 0, shape: BlockShape { n: [3, 3, 3] }, orientation: Orientation::default(), origin }
    }

    /// Sum over axes of the distance of the first sphere from the centre plane.
    fn off_centre(b: &Block) -> f64 {
        b.origin.iter().map(|x| (x - 0.5).abs()).sum()
    }

    /// Every corner once, the first sphere first and then the far corner, for every shape
    /// with one to three spheres per axis.
    #[test]
    fn corners_are_distinct_and_complete() {
        for n in (0..27).map(|t| [1 + t % 3, 1 + t / 3 % 3, 1 + t / 9]) {
            let got: Vec<_> = corners(n).collect();
            let mut want: Vec<(u32, u32, u32)> = (0..8)
                .map(|p| [0, 1, 2].map(|a| if p >> a & 1 == 1 { n[a] - 1 } else { 0 }))
                .map(|[i, j, k]| (i, j, k))
                .collect();
            want.sort_unstable();
            want.dedup();
            let mut sorted = got.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, want, "n {n:?}: {got:?}");
            assert_eq!(got[0], (0, 0, 0), "n {n:?}");
            if want.len() > 1 {
                assert_eq!(got[1], (n[0] - 1, n[1] - 1, n[2] - 1), "n {n:?}: the far corner second");
            }
        }
    }

    #[test]
    fn a_lone_block_drifts_toward_the_centre() {
        let spec = spec([1.0; 3], 0.01);
        let mut sim = Simulation::new(&spec, 3);
        sim.insert_unchecked(cube([0.9, 0.85, 0.1]));
        let before = off_centre(&sim.blocks[0]);
        for _ in 0..30 {
            sim.sweep();
        }
        let b = sim.blocks[0];
        // Every move is free and goes 0.01 toward the centre plane of its axis.
        assert_eq!(sim.stats.moves, 30);
        assert!((off_centre(&b) - (before - 0.30)).abs() < 1e-9, "{:?}", b.origin);
        assert!(b.origin[0] <= 0.9 && b.origin[1] <= 0.85 && b.origin[2] >= 0.1);
        assert_eq!(sim.active, vec![0], "a free block stays active");
        // The spheres moved with the block.
        assert_eq!(sim.centres[0], b.sphere_centres(0.02, &sim.domain));
    }

    /// R9 axis by axis: each move picks x, y or z uniformly, then goes toward the centre with
    /// that axis's probability `p_a`. With p = (1, 0, 1/2) and 3,000 free moves of a lone
    /// block, x moves only inward, y only outward, z both ways: the moves per axis are
    /// Binomial(3000, 1/3) (mean 1000, sd 25.8) and z's net displacement, in steps, has
    /// mean 0 and sd √n_z. Each is checked within 4 sd.
    #[test]
    fn each_axis_moves_uniformly_with_its_own_probability() {
        let step = 1e-4;
        let spec = spec([1.0, 0.0, 0.5], step);
        let mut sim = Simulation::new(&spec, 11);
        let start = [0.85, 0.6, 0.7];
        sim.insert_unchecked(cube(start));
        let sweeps = 3000;
        for _ in 0..sweeps {
            sim.sweep();
        }
        assert_eq!(sim.stats.moves, sweeps, "every move of a lone block is free");
        let end = sim.blocks[0].origin;
        let steps = |a: usize| (end[a] - start[a]) / step;
        // All of x's moves went toward the centre (down from 0.85), all of y's away (up from 0.6).
        let (nx, ny) = (-steps(0), steps(1));
        for (n, name) in [(nx, "x"), (ny, "y")] {
            assert!((n - n.round()).abs() < 1e-6 && n > 0.0, "{name}: {n} steps, not all one way");
        }
        let nz = sweeps as f64 - nx.round() - ny.round();
        let sd = (sweeps as f64 * (1.0 / 3.0) * (2.0 / 3.0)).sqrt();
        for (n, name) in [(nx, "x"), (ny, "y"), (nz, "z")] {
            assert!((n - 1000.0).abs() < 4.0 * sd, "{name}: {n} moves of {sweeps}, expected 1000 ± {sd:.1}");
        }
        assert!(steps(2).abs() < 4.0 * nz.sqrt(), "z drifted {} steps in {nz} moves with p_z = 1/2", steps(2));
    }

    /// R9's sense is judged from the first sphere: a block whose first sphere lies just below
    /// `L/2` but whose centre of mass lies above it still drifts up. (An audit's mutant that
    /// judged from the centre of mass passed every test but a pinned fingerprint.)
    #[test]
    fn toward_the_centre_is_judged_from_the_first_sphere() {
        let spec = spec([1.0; 3], 0.001);
        let mut sim = Simulation::new(&spec, 7);
        let start = [0.49; 3];
        sim.insert_unchecked(cube(start));
        let com = sim.blocks[0].centre_of_mass(0.02, &sim.domain);
        assert!(com.iter().all(|&c| c > 0.5), "the centre of mass {com:?} lies beyond L/2");
        for _ in 0..9 {
            sim.sweep();
        }
        // Nine free moves of 0.001, each up one axis (no axis gets past 0.499).
        let end = sim.blocks[0].origin;
        assert!(end.iter().zip(&start).all(|(e, s)| e >= s), "{end:?}");
        let up: f64 = end.iter().zip(&start).map(|(e, s)| e - s).sum();
        assert!((up - 0.009).abs() < 1e-12, "moved {up} in all");
    }

    /// R9's toward-the-centre sense is `-1` only for a coordinate *above* `L/2`: a first
    /// sphere exactly at `L/2` is moved up (`+1`), on whichever axis is drawn (twelve seeds,
    /// one move each, every axis among them).
    #[test]
    fn a_first_sphere_exactly_at_half_the_side_moves_up() {
        let spec = spec([1.0; 3], 0.001);
        let mut axes_seen = [false; 3];
        for seed in 0..12 {
            let mut sim = Simulation::new(&spec, seed);
            sim.insert_unchecked(cube([0.5; 3]));
            sim.sweep();
            assert_eq!(sim.stats.moves, 1, "seed {seed}: a lone block moves freely");
            let o = sim.blocks[0].origin;
            let axis = (0..3).find(|&a| o[a] != 0.5).expect("one coordinate moved");
            assert_eq!(o[axis], 0.5 + 0.001, "seed {seed}: axis {axis} did not move up by its step from L/2: {o:?}");
            axes_seen[axis] = true;
        }
        assert_eq!(axes_seen, [true; 3], "every axis was drawn");
    }

    /// R9: a refused move halves the step of the axis it was tried on, `s_a`, and no other.
    /// A block blocked toward the centre along x only (its y and z moves are free) keeps
    /// its y and z steps while its x step halves at each refused x move, and freezes at
    /// the third refusal (`4 d_min` to `d_min / 2`), never having moved along x. (The
    /// blocker is a wall one sphere thick, `D + 0.001` away in x, wide enough in y and z to
    /// stay in reach wherever those free moves take the block.)
    #[test]
    fn a_refused_move_halves_only_its_own_axis() {
        let d_min = ModelParams::default().d_min();
        let s0 = 4.0 * d_min;
        let spec = spec([1.0; 3], s0);
        let d = spec.params.conflict_distance();
        let mut sim = Simulation::new(&spec, 9);
        sim.insert_unchecked(cube(JAMMED));
        let wall = [JAMMED[0] - d - 0.001, 0.4, 0.4];
        sim.insert_unchecked(Block {
            class: 0,
            shape: BlockShape { n: [1, 25, 25] },
            orientation: Orientation::default(),
            origin: wall,
        });
        sim.active = vec![0];
        for _ in 0..300 {
            sim.sweep();
            if sim.active.is_empty() {
                break;
            }
            let refused = sim.stats.move_attempts - sim.stats.moves;
            assert_eq!(sim.steps[0], [s0 * 0.5f64.powi(refused as i32), s0, s0], "after {refused} refused x moves");
        }
        assert!(sim.active.is_empty(), "the block must freeze from its x refusals");
        assert_eq!(sim.stats.move_attempts - sim.stats.moves, 3, "frozen at the third refusal");
        assert!(sim.stats.moves > 0, "y and z moves were free");
        assert_eq!(sim.blocks[0].origin[0], JAMMED[0], "never moved along x");
    }

    #[test]
    fn outward_pressure_drifts_away() {
        let spec = spec([0.0; 3], 0.01);
        let mut sim = Simulation::new(&spec, 3);
        sim.insert_unchecked(cube([0.7, 0.65, 0.3]));
        let before = off_centre(&sim.blocks[0]);
        for _ in 0..10 {
            sim.sweep();
        }
        assert!((off_centre(&sim.blocks[0]) - (before + 0.10)).abs() < 1e-9);
    }

    /// R9: a placed block's first step on every axis is `initial_step · L`, a fraction of the
    /// domain's side whatever it is.
    #[test]
    fn the_first_step_is_a_fraction_of_the_side() {
        for (side, initial) in [(1.0, 0.5), (2.0, 0.5), (3.0, 0.1)] {
            let mut spec = spec([1.0; 3], initial);
            spec.params.domain = side;
            let mut sim = Simulation::new(&spec, 1);
            sim.insert_unchecked(cube([0.3, 0.3, 0.3]));
            assert_eq!(sim.steps[0], [initial * side; 3], "L = {side}");
        }
    }

    /// Where the jammed block sits.
    const JAMMED: [f64; 3] = [0.6, 0.6, 0.6];

    /// A block at `JAMMED`, the only active one, with a blocker on each side toward the centre
    /// just out of reach (gap D + 0.001): every move toward the centre is refused.
    fn jammed(spec: &RunSpec) -> Simulation<'_> {
        let d = spec.params.conflict_distance();
        let mut sim = Simulation::new(spec, 5);
        sim.insert_unchecked(cube(JAMMED));
        for axis in 0..3 {
            let mut o = JAMMED;
            o[axis] -= 0.04 + d + 0.001;
            sim.insert_unchecked(cube(o));
        }
        sim.active = vec![0];
        sim
    }

    #[test]
    fn a_jammed_block_halves_its_steps_and_freezes() {
        let spec = spec([1.0; 3], 0.02);
        let mut sim = jammed(&spec);
        // Only the refused axis's step halves (R9's s_a): while the block is active, the
        // halvings read off its three steps add up to the refused attempts, at most one each.
        for _ in 0..20 {
            sim.sweep();
            if !sim.active.is_empty() {
                let halvings: Vec<f64> = sim.steps[0].iter().map(|&s| (0.02 / s).log2()).collect();
                assert!(halvings.iter().all(|&h| h == 0.0 || h == 1.0), "steps {:?}", sim.steps[0]);
                assert_eq!(halvings.iter().sum::<f64>(), sim.stats.move_attempts as f64, "steps {:?}", sim.steps[0]);
            }
        }
        // Each refused move halves a step: 0.02, 0.01, then 0.005 < d_min freezes the block
        // on the second refusal along one axis, after 2 to 4 attempts.
        assert!(sim.active.is_empty(), "the jammed block must freeze");
        assert_eq!(sim.stats.moves, 0);
        assert!((2..=4).contains(&sim.stats.move_attempts), "{} attempts", sim.stats.move_attempts);
        assert_eq!(sim.blocks[0].origin, JAMMED);
        let attempts = sim.stats.move_attempts;
        sim.sweep();
        assert_eq!(sim.stats.move_attempts, attempts, "a frozen block is never moved again");
    }

    /// R9 freezes a block when a step falls *below* `d_min`: a step of exactly `d_min` is still
    /// tried. The paper's steps reach it exactly (`0.5 / 2⁶ = 2/256`); here the jammed block of
    /// the test above starts at `4 d_min`, so it freezes at the third refusal along one axis,
    /// after 3 to 7 attempts, and is active while a step equals `d_min`. (An audit's mutant
    /// freezing at `<= d_min` passed every test but a pinned fingerprint.)
    #[test]
    fn a_step_of_exactly_d_min_is_still_tried() {
        let d_min = ModelParams::default().d_min();
        assert_eq!(0.5 / 64.0, d_min, "the paper's steps reach d_min exactly");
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
        assert!(sim.active.is_empty(), "the jammed block must freeze");
        assert!((3..=7).contains(&sim.stats.move_attempts), "{} attempts", sim.stats.move_attempts);
    }
}
