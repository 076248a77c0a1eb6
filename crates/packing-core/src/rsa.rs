//! Random sequential addition (SPEC R7, R8): the insertion loop, class by class, with the
//! optional diffusion sweep after each failed trial (R9, in `pressure`).
//!
//! Two engines share this loop and have the same outcome distribution (R7):
//! - **reference**: every trial draws size, orientation and position, builds all its spheres
//!   and checks them one by one against the exact [`CellGrid`];
//! - **fast** (default): the position is drawn first and looked up in the [`Sieve`] of places
//!   that surely conflict with a block that will never move again; only a trial that passes
//!   draws its size and orientation, and every sphere is looked up in the sieve before the
//!   exact check. A sieve hit is a true conflict, so a trial is rejected exactly when the
//!   reference would reject it; skipping the size draw of a trial that fails on its position
//!   changes which random numbers are used, not the distribution of what is placed.

use crate::block::{Block, BlockShape, LatticeAxes, Orientation, APPROX_AXES_ERROR};
use crate::domain::PeriodicBox;
use crate::index::{BatchScratch, CellGrid, Sieve, SphereIndex, NO_BLOCK};
use crate::kinetics::Kinetics;
use crate::params::{EngineKind, ModelParams, ParamError, RedrawRule};
use crate::powder::{Case, Powder};
use crate::random::{self, Stream};
use crate::sizes::SizeTable;
use rand::RngCore;
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use std::time::Instant;
use thiserror::Error;

/// What one realization runs: parameters, powder and case (the seed comes separately).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Model parameters.
    pub params: ModelParams,
    /// The powder (ordered size classes).
    pub powder: Powder,
    /// The orientation case.
    pub case: Case,
}

/// A snapshot for progress displays, passed to an [`Observer`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// 0-based index of the class being filled.
    pub class: usize,
    /// Number of classes in the powder.
    pub classes: usize,
    /// Blocks placed in this class so far.
    pub placed_in_class: usize,
    /// Blocks placed in all.
    pub blocks: usize,
    /// Current run of consecutive failed trials.
    pub consecutive_failures: u64,
    /// The limit `F` that ends the class.
    pub fail_limit: u64,
    /// Trials so far.
    pub trials: u64,
    /// Nominal packing fraction `Σ Π (n + 1) r / L³` so far.
    pub phi_nominal: f64,
    /// Whether this call reports the end of the class.
    pub class_done: bool,
}

/// Receives progress; returning `Break` cancels the realization.
pub trait Observer {
    /// Called every 65,536 trials and at the end of each class.
    fn progress(&mut self, _p: &Progress) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// An observer that ignores everything.
#[derive(Debug, Default, Clone, Copy)]
pub struct Silent;
impl Observer for Silent {}

/// Why a realization did not finish.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RunError {
    /// The parameters cannot run.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// The observer asked to stop.
    #[error("cancelled")]
    Cancelled,
}

/// Counters of one realization.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RsaStats {
    /// Insertion trials in all.
    pub trials: u64,
    /// Insertion trials per class.
    pub trials_per_class: Vec<u64>,
    /// Trials the fast engine rejected from the sieve alone.
    pub sieve_rejections: u64,
    /// Diffusion sweeps run (R9).
    pub sweeps: u64,
    /// Trial moves attempted.
    pub move_attempts: u64,
    /// Trial moves applied.
    pub moves: u64,
    /// Wall-clock seconds (not part of the deterministic output).
    pub elapsed_s: f64,
    /// Trials the fast engine's open list decided (SPEC R7's skip of doomed trials, once few
    /// sieve cells are open): those skipped and those drawn from the list. A diagnostic for
    /// the tests, not written to `result.json` (nor serialized at all).
    #[serde(skip)]
    pub open_list_trials: u64,
}

/// A finished realization: the placed blocks, their spheres, and the counters.
#[derive(Debug, Clone)]
pub struct Packing {
    /// What ran.
    pub spec: RunSpec,
    /// The realization's seed.
    pub seed: u64,
    /// Placed blocks, in placement order, at their final positions.
    pub blocks: Vec<Block>,
    /// Each block's wrapped sphere centres (lattice order).
    pub centres: Vec<Vec<[f64; 3]>>,
    /// Counters.
    pub stats: RsaStats,
    /// The packing fraction against trials and time (R16).
    pub kinetics: Kinetics,
}

impl Packing {
    /// Number of blocks of each class.
    pub fn counts(&self) -> Vec<usize> {
        let mut c = vec![0; self.spec.powder.classes.len()];
        for b in &self.blocks {
            c[b.class as usize] += 1;
        }
        c
    }

    /// The periodic domain.
    pub fn domain(&self) -> PeriodicBox {
        PeriodicBox::new(self.spec.params.domain)
    }
}

/// The live state of a realization: what the insertion loop and the sweep act on.
pub(crate) struct Simulation<'a> {
    pub(crate) spec: &'a RunSpec,
    pub(crate) domain: PeriodicBox,
    pub(crate) rng: Stream,
    pub(crate) fast: bool,
    pub(crate) blocks: Vec<Block>,
    pub(crate) centres: Vec<Vec<[f64; 3]>>,
    pub(crate) grid: CellGrid,
    /// Blocks that will never move again, as a bitmap (fast engine only).
    pub(crate) sieve: Option<Sieve>,
    /// Active (still diffusing) blocks in placement order, with their steps (R9).
    pub(crate) active: Vec<u32>,
    pub(crate) steps: Vec<[f64; 3]>,
    /// The lattice offsets of each active block, made at its first move (fast engine; empty
    /// otherwise): a move only shifts the origin.
    pub(crate) offsets: Vec<Vec<[f64; 3]>>,
    pub(crate) stats: RsaStats,
    /// Buffers of the fast engine's batched exact check.
    pub(crate) batch: BatchScratch,
    /// The size distribution of each class (R3).
    sizes: Vec<SizeTable>,
    /// Open sieve cells, once few are left (fast engine).
    open: Option<OpenList>,
    /// First-sphere checks and rejections since the open fraction was last judged.
    window: (u64, u64),
    /// Whether the open list went stale and is to be rebuilt at the next trial.
    rebuild_open: bool,
    volume: f64,
    pub(crate) trial_centres: Vec<[f64; 3]>,
}

/// Trials between two progress reports.
const PROGRESS_EVERY: u64 = 1 << 16;

/// Below this fraction of open sieve cells the fast engine keeps a list of them and skips
/// the doomed trials in between (the list then holds at most `M³ / 32` entries).
const OPEN_LIST_BELOW: f64 = 1.0 / 32.0;

/// First-sphere checks over which the open fraction is judged.
const OPEN_WINDOW: u64 = 8192;

/// Sieve cells that were open when the list was built (a superset of the open ones, as
/// marks are never removed), and how many picks found a cell closed since.
struct OpenList {
    cells: Vec<u32>,
    stale: usize,
    /// `ln(1 - q)`, `q = cells.len() / M³` the chance that a trial lands in a listed cell
    /// (computed once: the list does not change while it lives).
    ln_miss: f64,
}

/// Runs one realization (R8) with the given seed.
pub fn run(spec: &RunSpec, seed: u64, observer: &mut dyn Observer) -> Result<Packing, RunError> {
    spec.params.validate(&spec.powder, &spec.case)?;
    let start = Instant::now();
    let mut sim = Simulation::new(spec, seed);
    let mut kinetics = Kinetics::new();
    let p = &spec.params;
    let fail_limit = p.resolved_fail_limit();
    let classes = spec.powder.classes.len();
    let mut next_report = PROGRESS_EVERY;
    for class in 0..classes {
        let mut fails = 0u64;
        let mut placed = 0usize;
        let class_start = sim.stats.trials;
        let mut pending: Option<(BlockShape, Orientation)> = None;
        while fails < fail_limit {
            let placed_now = if sim.can_skip() {
                // Skip the trials whose position surely fails (their number is drawn), then
                // run the first one that lands in a cell the sieve leaves open.
                let skipped = sim.skip_doomed(fail_limit - fails);
                fails += skipped;
                sim.stats.trials += skipped;
                sim.stats.sieve_rejections += skipped;
                sim.stats.open_list_trials += skipped;
                // The samples due among the skipped trials see the packing before the next one.
                kinetics.record_until(sim.stats.trials, sim.blocks.len(), sim.phi_nominal(), start);
                if fails >= fail_limit {
                    break;
                }
                sim.stats.trials += 1;
                sim.stats.open_list_trials += 1;
                match sim.open_position() {
                    Some(origin) => sim.trial_at(class as u32, origin, &mut pending),
                    None => false,
                }
            } else if let Some((rejected, found)) = sim.closed_cell_run(fail_limit - fails) {
                // The trials whose first sphere lands in a marked cell, in one tight loop,
                // then the first one that does not (no sweep is due in between).
                fails += rejected;
                sim.stats.trials += rejected;
                kinetics.record_until(sim.stats.trials, sim.blocks.len(), sim.phi_nominal(), start);
                match found {
                    Some(position) => {
                        sim.stats.trials += 1;
                        sim.trial_at(class as u32, position, &mut pending)
                    }
                    None => break,
                }
            } else {
                sim.stats.trials += 1;
                sim.trial(class as u32, &mut pending)
            };
            if placed_now {
                fails = 0;
                placed += 1;
            } else {
                fails += 1;
                if p.pressure.is_some() && !sim.active.is_empty() {
                    sim.sweep();
                }
            }
            kinetics.record_until(sim.stats.trials, sim.blocks.len(), sim.phi_nominal(), start);
            if sim.stats.trials >= next_report {
                next_report = sim.stats.trials + PROGRESS_EVERY;
                let snap = sim.progress(class, placed, fails, fail_limit, false);
                if observer.progress(&snap).is_break() {
                    return Err(RunError::Cancelled);
                }
            }
        }
        sim.stats.trials_per_class.push(sim.stats.trials - class_start);
        kinetics.sample(sim.stats.trials, sim.blocks.len(), sim.phi_nominal(), start);
        let snap = sim.progress(class, placed, fails, fail_limit, true);
        if observer.progress(&snap).is_break() {
            return Err(RunError::Cancelled);
        }
    }
    sim.stats.elapsed_s = start.elapsed().as_secs_f64();
    Ok(Packing { spec: spec.clone(), seed, blocks: sim.blocks, centres: sim.centres, stats: sim.stats, kinetics })
}

impl<'a> Simulation<'a> {
    pub(crate) fn new(spec: &'a RunSpec, seed: u64) -> Self {
        let p = &spec.params;
        let domain = PeriodicBox::new(p.domain);
        let reach = p.conflict_distance();
        let fast = p.engine == EngineKind::Fast;
        Self {
            spec,
            domain,
            rng: random::stream(seed),
            fast,
            blocks: Vec::new(),
            centres: Vec::new(),
            grid: CellGrid::new(domain, reach),
            sieve: fast.then(|| Sieve::new(domain, reach, Sieve::side_for(domain.side(), reach))),
            active: Vec::new(),
            steps: Vec::new(),
            offsets: Vec::new(),
            stats: RsaStats::default(),
            batch: BatchScratch::default(),
            sizes: spec.powder.classes.iter().map(|c| SizeTable::new(c, p.radius, p.sigma2, p.small_draw)).collect(),
            open: None,
            window: (0, 0),
            rebuild_open: false,
            volume: 0.0,
            trial_centres: Vec::new(),
        }
    }

    fn phi_nominal(&self) -> f64 {
        self.volume / self.domain.volume()
    }

    fn progress(&self, class: usize, placed: usize, fails: u64, limit: u64, done: bool) -> Progress {
        Progress {
            class,
            classes: self.spec.powder.classes.len(),
            placed_in_class: placed,
            blocks: self.blocks.len(),
            consecutive_failures: fails,
            fail_limit: limit,
            trials: self.stats.trials,
            phi_nominal: self.phi_nominal(),
            class_done: done,
        }
    }

    fn draw_shape(&mut self, class: u32) -> (BlockShape, Orientation) {
        // The same distribution either way (`SizeTable::draw_packed`); the fast engine's
        // draw mostly takes one random word instead of three.
        let table = &self.sizes[class as usize];
        let shape = if self.fast { table.draw_packed(&mut self.rng) } else { table.draw(&mut self.rng) };
        let orientation = Orientation::draw(&mut self.rng, &self.spec.case.ranges);
        (shape, orientation)
    }

    fn draw_position(&mut self) -> [f64; 3] {
        let l = self.domain.side();
        let x = random::unit(&mut self.rng) * l;
        let y = random::unit(&mut self.rng) * l;
        let z = random::unit(&mut self.rng) * l;
        [x, y, z]
    }

    /// One insertion trial (R8); places the block and returns `true` on success.
    fn trial(&mut self, class: u32, pending: &mut Option<(BlockShape, Orientation)>) -> bool {
        if self.fast {
            match self.open_cell_position() {
                Some(origin) => self.trial_at(class, origin, pending),
                None => false,
            }
        } else {
            // The reference draws size and orientation first, as a plain reading of R8 does.
            let per_block = self.spec.params.redraw == RedrawRule::PerBlock;
            let drawn = self.shape_for(class, pending, per_block);
            *pending = Some(drawn);
            let origin = self.draw_position();
            self.trial_at(class, origin, pending)
        }
    }

    /// The fast engine's first-sphere draw: a uniform position, or `None` (a failed trial)
    /// when it falls in a marked sieve cell. The sieve has `M = 2^b` cells per side
    /// ([`Sieve::side_for`]), so the cell is drawn first from `3 b` bits of one random word
    /// (exactly uniform), and the position inside it only when the cell is open.
    fn open_cell_position(&mut self) -> Option<[f64; 3]> {
        let sieve = self.sieve.as_ref()?;
        let m = sieve.grid().side();
        debug_assert!(m.is_power_of_two() && m <= Sieve::MAX_SIDE, "the sieve side is a power of two");
        let cell = cell_from_bits(self.rng.next_u64(), m.trailing_zeros());
        self.window.0 += 1;
        if sieve.grid().get(cell[0], cell[1], cell[2]) {
            self.window.1 += 1;
            self.stats.sieve_rejections += 1;
            return None;
        }
        Some(self.position_in(cell))
    }

    /// A first-sphere position uniform in sieve cell `cell` (the fast engine has a sieve).
    fn position_in(&mut self, cell: [usize; 3]) -> [f64; 3] {
        let h = self.sieve.as_ref().map_or(0.0, Sieve::cell_side);
        let mut p = [0.0; 3];
        for a in 0..3 {
            // (A cell index is below `Sieve::MAX_SIDE`: through u32 the conversion is one
            // instruction.)
            p[a] = self.domain.wrap((f64::from(cell[a] as u32) + random::unit(&mut self.rng)) * h);
        }
        p
    }

    /// The fast engine's trials in a row whose first sphere falls in a marked sieve cell,
    /// drawn `⌊64 / 3b⌋` to a random word (each a uniform cell from `3 b` bits, `M = 2^b`:
    /// five for `M = 16`, four for 32, three for 64 and 128, two for 256 to 1024; the
    /// leftover bits are dropped): how many there were, and the first
    /// sphere's position (uniform in its cell) of the trial that found an open cell, or
    /// `None` when `cap` trials failed first. `None` instead (and nothing drawn) where it
    /// does not apply: the reference engine, or a sweep due after every failure (pressure
    /// with an active block). Each trial is the same as [`Simulation::trial`]'s first step;
    /// only the bookkeeping is batched.
    fn closed_cell_run(&mut self, cap: u64) -> Option<(u64, Option<[f64; 3]>)> {
        if !self.fast || (self.spec.params.pressure.is_some() && !self.active.is_empty()) {
            return None;
        }
        let grid = self.sieve.as_ref()?.grid();
        let m = grid.side();
        let bits = m.trailing_zeros();
        debug_assert!(m.is_power_of_two() && bits <= 10, "at least two cells to a word ({m} per side)");
        // (One cell per word when `M = 1`: no bit is needed, and the trial still counts.)
        let per_word = if bits == 0 { 1 } else { 64 / (3 * bits) };
        let mut rejected = 0u64;
        // The cell `(x, y, z)` from bits `x | y << b | z << 2b` of a word is the flat index
        // `(z M + y) M + x` itself; with rows of whole words it is the bit's storage index.
        let whole_words = m % 64 == 0;
        let flat_mask = (1u64 << (3 * bits)) - 1;
        let found = 'draw: loop {
            let word = self.rng.next_u64();
            for part in 0..per_word {
                let w = word >> (part * 3 * bits);
                let marked = if whole_words {
                    grid.get_flat_in_words((w & flat_mask) as usize)
                } else {
                    let [x, y, z] = cell_from_bits(w, bits);
                    grid.get(x, y, z)
                };
                if !marked {
                    break 'draw Some(cell_from_bits(w, bits));
                }
                rejected += 1;
                if rejected >= cap {
                    break 'draw None;
                }
            }
        };
        self.window.0 += rejected + u64::from(found.is_some());
        self.window.1 += rejected;
        self.stats.sieve_rejections += rejected;
        let position = found.map(|cell| self.position_in(cell));
        Some((rejected, position))
    }

    /// The rest of a trial once its first sphere's position is drawn.
    pub(crate) fn trial_at(&mut self, class: u32, origin: [f64; 3], pending: &mut Option<(BlockShape, Orientation)>) -> bool {
        let per_block = self.spec.params.redraw == RedrawRule::PerBlock;
        let (shape, orientation) = if !self.fast && !per_block {
            pending.take().expect("the reference drew the shape")
        } else {
            self.shape_for(class, pending, per_block)
        };
        let r = self.spec.params.radius;
        if self.fast && self.approximate_corners_doom(&shape, &orientation, origin) {
            self.stats.sieve_rejections += 1;
            return false;
        }
        let axes = LatticeAxes::new(&orientation, r);
        let at = |i, j, k| {
            let o = axes.offset(i, j, k);
            self.domain.wrap3([origin[0] + o[0], origin[1] + o[1], origin[2] + o[2]])
        };
        let [nx, ny, nz] = shape.n;
        if let Some(s) = &self.sieve {
            // The corners first, the far one first (the first sphere has passed already),
            // then every other sphere of a large block: a trial that fails mostly fails
            // there, before the whole lattice is built. In cell units, unwrapped
            // (`Sieve::contains_scaled`): no wrapped position is needed to reject.
            let inv = s.inv_cell_side();
            let u0 = origin.map(|x| x * inv);
            let cell_at = |i, j, k| {
                let o = axes.offset(i, j, k);
                [u0[0] + o[0] * inv, u0[1] + o[1] * inv, u0[2] + o[2] * inv]
            };
            let mut doomed = crate::pressure::corners(shape.n).skip(1).any(|(i, j, k)| s.contains_scaled(cell_at(i, j, k)));
            if !doomed && shape.sphere_count() >= 27 {
                doomed = (0..nz)
                    .step_by(2)
                    .any(|k| (0..ny).step_by(2).any(|j| (0..nx).step_by(2).any(|i| s.contains_scaled(cell_at(i, j, k)))));
            }
            if doomed {
                self.stats.sieve_rejections += 1;
                return false;
            }
        }
        self.trial_centres.clear();
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let c = at(i, j, k);
                    if self.sieve.as_ref().is_some_and(|s| s.contains(c)) {
                        self.stats.sieve_rejections += 1;
                        return false;
                    }
                    self.trial_centres.push(c);
                }
            }
        }
        let conflict = if self.fast {
            // The corners one by one (a conflict there ends the check at once), then all.
            let n = self.trial_centres.len();
            let corner_hit = n > 8
                && [n - 1, nx as usize - 1, 0].iter().any(|&i| self.grid.conflicts_shifted(self.trial_centres[i], NO_BLOCK));
            corner_hit || self.grid.lattice_conflict(origin, &axes, shape.n, &self.trial_centres, NO_BLOCK, &mut self.batch)
        } else {
            self.grid.any_conflict(&self.trial_centres, NO_BLOCK)
        };
        if conflict {
            return false;
        }
        *pending = None;
        self.place(Block { class, shape, orientation, origin });
        true
    }

    /// The fast engine's first look at a trial's corners, with [`LatticeAxes::approximate`]
    /// (polynomial sines and cosines, a quarter of `libm`'s cost): `true` when a corner is
    /// surely in a marked sieve cell, allowing for the approximation's bounded error
    /// ([`APPROX_AXES_ERROR`]) and the rounding of the cell coordinates (`1e-9` cells), so
    /// that the exact corner lies in the same marked cell. Most trials that reach this
    /// point fail here (the far corner alone rejects about 85% in the rotated, pressed
    /// cases), without the exact axes being computed; the rest go on to the exact checks.
    fn approximate_corners_doom(&self, shape: &BlockShape, orientation: &Orientation, origin: [f64; 3]) -> bool {
        if orientation.is_identity() {
            return false; // the exact axes cost nothing
        }
        let r = self.spec.params.radius;
        let (Some(s), Some(axes)) = (&self.sieve, LatticeAxes::approximate(orientation, r)) else { return false };
        let inv = s.inv_cell_side();
        let u0 = origin.map(|x| x * inv);
        crate::pressure::corners(shape.n).skip(1).any(|(i, j, k)| {
            let o = axes.offset(i, j, k);
            let margin = f64::from(i + j + k) * r * APPROX_AXES_ERROR * inv + 1e-9;
            s.contains_scaled_surely([u0[0] + o[0] * inv, u0[1] + o[1] * inv, u0[2] + o[2] * inv], margin)
        })
    }

    /// Whether doomed trials may be skipped: the fast engine, no sweep due after a failure
    /// (no diffusion, or no active block), and a sieve closed enough to keep the open list.
    fn can_skip(&mut self) -> bool {
        if !self.fast || !self.active.is_empty() {
            return false;
        }
        let Some(sieve) = &self.sieve else { return false };
        if self.open.is_none() {
            // Judge the open fraction by the first-sphere rejections seen lately (counting
            // the bitmap's bits would cost more than the trials it could save), or rebuild
            // at once a list that went stale.
            let seen = self.window.0;
            if !self.rebuild_open {
                if seen < OPEN_WINDOW {
                    return false;
                }
                let open_rate = 1.0 - self.window.1 as f64 / seen as f64;
                self.window = (0, 0);
                if open_rate >= OPEN_LIST_BELOW {
                    return false;
                }
            }
            self.rebuild_open = false;
            if sieve.grid().cells() > u64::from(u32::MAX) {
                return false;
            }
            let mut cells = Vec::new();
            sieve.grid().clear_cells(&mut cells);
            if cells.len() as f64 > 2.0 * OPEN_LIST_BELOW * sieve.grid().cells() as f64 {
                return false; // the estimate was off: not worth keeping
            }
            let q = cells.len() as f64 / sieve.grid().cells() as f64;
            self.open = Some(OpenList { cells, stale: 0, ln_miss: libm::log1p(-q) });
        }
        true
    }

    /// Draws how many trials in a row put their first sphere in a cell that was already
    /// marked when the open list was built (each such trial surely fails), capped at `cap`.
    /// Each trial lands in a listed cell with probability `q = listed / M³`, independently,
    /// so the count is geometric: `P(k) = (1 - q)^k q`.
    fn skip_doomed(&mut self, cap: u64) -> u64 {
        let (listed, ln_miss) = match &self.open {
            Some(o) => (o.cells.len(), o.ln_miss),
            None => return 0,
        };
        if listed == 0 {
            return cap;
        }
        if ln_miss == f64::NEG_INFINITY {
            return 0; // q = 1: every cell is listed
        }
        let u = 1.0 - random::unit(&mut self.rng); // in (0, 1]
        let k = (libm::log(u) / ln_miss).floor();
        if k >= cap as f64 {
            cap
        } else {
            k as u64
        }
    }

    /// A first-sphere position uniform in a cell drawn uniformly from the open list, or
    /// `None` (a failed trial) when that cell has been marked since the list was built.
    fn open_position(&mut self) -> Option<[f64; 3]> {
        let open = self.open.as_mut()?;
        let sieve = self.sieve.as_ref()?;
        let k = random::index(&mut self.rng, open.cells.len());
        let f = u64::from(open.cells[k]);
        if sieve.grid().get_flat(f) {
            self.stats.sieve_rejections += 1;
            open.stale += 1;
            if open.stale * 2 > open.cells.len() {
                self.open = None;
                self.rebuild_open = true; // at the next trial
            }
            return None;
        }
        let cell = sieve.grid().unflat(f);
        Some(self.position_in(cell))
    }

    fn shape_for(
        &mut self,
        class: u32,
        pending: &mut Option<(BlockShape, Orientation)>,
        per_block: bool,
    ) -> (BlockShape, Orientation) {
        if per_block {
            if let Some(s) = *pending {
                return s;
            }
            let s = self.draw_shape(class);
            *pending = Some(s);
            s
        } else {
            self.draw_shape(class)
        }
    }

    /// Places a block without any check (for constructed configurations in tests).
    #[cfg(test)]
    pub(crate) fn insert_unchecked(&mut self, block: Block) {
        self.trial_centres = block.sphere_centres(self.spec.params.radius, &self.domain);
        self.place(block);
    }

    fn place(&mut self, block: Block) {
        #[cfg(test)]
        crate::kinetics::placements::record(self.stats.trials);
        let id = self.blocks.len() as u32;
        let centres = std::mem::take(&mut self.trial_centres);
        self.grid.insert(id, &centres);
        self.volume += block.shape.aligned_volume(self.spec.params.radius);
        self.offsets.push(Vec::new());
        if self.spec.params.pressure.is_some() {
            let s = self.spec.params.initial_step * self.domain.side();
            self.active.push(id);
            self.steps.push([s; 3]);
            self.blocks.push(block);
            self.centres.push(centres);
        } else {
            self.steps.push([0.0; 3]);
            self.blocks.push(block);
            self.centres.push(centres);
            self.freeze(id as usize);
        }
    }

    /// Records that block `b` will never move again: its spheres join the sieve
    /// ([`Sieve::mark_block`]).
    pub(crate) fn freeze(&mut self, b: usize) {
        self.offsets[b] = Vec::new();
        if let Some(s) = &mut self.sieve {
            s.mark_block(&self.blocks[b], self.spec.params.radius);
        }
    }
}

/// The sieve cell `(x, y, z)` of bits `x | y << b | z << 2b` of a random word (the low `3 b`
/// bits; `M = 2^b` cells per side).
#[inline(always)]
fn cell_from_bits(word: u64, bits: u32) -> [usize; 3] {
    let mask = (1u64 << bits) - 1;
    [0, 1, 2].map(|a| ((word >> (a * bits)) & mask) as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's settings with the fine powder, case I, no pressure: a sieve of 128 cells.
    fn fine_spec() -> RunSpec {
        RunSpec { params: ModelParams::default(), powder: Powder::builtin("fine").unwrap(), case: Case::builtin("I").unwrap() }
    }

    /// R6 on both engines' trials with one-sphere blocks (mean sides below `2 r` and a narrow
    /// size draw, so `n = 1` on every axis): after a fixed number of trials, whatever the
    /// class's failures, no two placed blocks conflict. (A reference engine that skipped a
    /// trial's first sphere placed every trial here: its runs never ended, so only a test
    /// with a bound on the trials fails rather than hangs.)
    #[test]
    fn one_sphere_blocks_never_conflict() {
        for engine in [EngineKind::Fast, EngineKind::Reference] {
            let params = ModelParams { engine, sigma2: 0.01, ..ModelParams::default() };
            let grain = Powder { name: "grain".into(), classes: vec![crate::SizeClass { mean_sides: [0.03; 3] }] };
            let spec = RunSpec { params: params.clone(), powder: grain, case: Case::builtin("I").unwrap() };
            let mut sim = Simulation::new(&spec, 3);
            let mut pending = None;
            let placed = (0..3_000).filter(|_| sim.trial(0, &mut pending)).count();
            assert!(sim.blocks.iter().all(|b| b.shape.sphere_count() == 1), "{engine:?}: one sphere each");
            assert!((100..3_000).contains(&placed), "{engine:?}: {placed} of 3,000 trials placed");
            let (r, d_min) = (params.radius, params.d_min());
            let clash = crate::check::find_conflict(&sim.blocks, r, d_min, &PeriodicBox::new(params.domain));
            assert_eq!(clash, None, "{engine:?}");
        }
    }

    /// R8's redraw rules, on both engines' trials: per block, a rejected block keeps its size
    /// and orientation until it is placed (the block placed after failures is the one they
    /// kept), and the next block is drawn afresh; per trial, no trial keeps anything.
    #[test]
    fn per_block_redraw_keeps_the_rejected_block() {
        for engine in [EngineKind::Fast, EngineKind::Reference] {
            for rule in [RedrawRule::PerBlock, RedrawRule::PerTrial] {
                let params = ModelParams { engine, redraw: rule, ..ModelParams::default() };
                let spec = RunSpec { params, powder: Powder::builtin("bimodal1").unwrap(), case: Case::builtin("VI").unwrap() };
                let mut sim = Simulation::new(&spec, 17);
                let mut pending = None;
                // What the failures since the last placement kept.
                let mut kept: Option<(BlockShape, Orientation)> = None;
                let (mut kept_and_placed, mut failures) = (0, 0);
                for _ in 0..20_000 {
                    if sim.trial(0, &mut pending) {
                        let b = sim.blocks.last().unwrap();
                        if let Some(k) = kept.take() {
                            assert_eq!((b.shape, b.orientation), k, "{engine:?}: the kept block is the one placed");
                            kept_and_placed += 1;
                        }
                        assert_eq!(pending, None, "{engine:?} {rule:?}: a placement keeps nothing");
                        continue;
                    }
                    failures += 1;
                    match rule {
                        RedrawRule::PerBlock => {
                            // (The fast engine may reject on the first sphere alone, before
                            // any size is drawn.)
                            if let Some(k) = kept {
                                assert_eq!(pending, Some(k), "{engine:?}: a failure keeps the block");
                            }
                            kept = pending;
                        }
                        RedrawRule::PerTrial => assert_eq!(pending, None, "{engine:?}: per trial keeps nothing"),
                    }
                }
                assert!(failures > 1000, "{engine:?} {rule:?}: {failures} failures");
                if rule == RedrawRule::PerBlock {
                    assert!(kept_and_placed > 20, "{engine:?}: {kept_and_placed} kept blocks placed");
                }
            }
        }
    }

    /// R8's end of a class and R9's sweeps, against the placement log: each class ends after
    /// exactly `F` trials without a placement (the counter starts again at every placement),
    /// and with pressure a sweep follows every failed trial once a block is placed. (A block
    /// freezes once its steps have halved from `L/2` to below `d_min`, here `1e-300`: about
    /// 3,000 refused moves, more than these short runs (F = 100) have failures, so blocks stay active
    /// from the first placement on.) Both engines, std and press.
    #[test]
    fn classes_end_after_f_failures_and_every_failure_sweeps() {
        for engine in [EngineKind::Fast, EngineKind::Reference] {
            for press in [false, true] {
                let fail_limit = 100;
                let d_min = if press { Some(1e-300) } else { None };
                let pressure = press.then_some(crate::params::PRESS);
                let params = ModelParams { engine, fail_limit, d_min, pressure, domain: 0.4, ..ModelParams::default() };
                // A small domain of large blocks, so that sweeps over ever-active blocks stay cheap.
                let classes = [0.16, 0.08].map(|l| crate::powder::SizeClass { mean_sides: [l, l, 0.5 * l] }).to_vec();
                let powder = Powder { name: "big".into(), classes };
                let spec = RunSpec { params, powder, case: Case::builtin("II").unwrap() };
                for seed in 4..=6 {
                    let what = format!("{engine:?} press={press} seed {seed}");
                    crate::kinetics::placements::take();
                    let p = run(&spec, seed, &mut Silent).unwrap();
                    let log = crate::kinetics::placements::take();
                    assert_eq!(log.len(), p.blocks.len());
                    let mut end = 0;
                    for (class, &trials) in p.stats.trials_per_class.iter().enumerate() {
                        let start = end;
                        end += trials;
                        let last = (0..p.blocks.len()).rev().find(|&b| p.blocks[b].class == class as u32).map(|b| log[b]);
                        let since = last.map_or(end - start, |t| end - t);
                        assert_eq!(since, fail_limit, "{what}: class {class} ends F trials after its last placement");
                    }
                    assert_eq!(end, p.stats.trials);
                    let expected = if press { p.stats.trials - p.blocks.len() as u64 - (log[0] - 1) } else { 0 };
                    assert_eq!(p.stats.sweeps, expected, "{what}: one sweep per failed trial after the first placement");
                }
            }
        }
    }

    /// The skipped count of `skip_doomed` is geometric, `P(k) = (1 − q)^k q`, for an open list
    /// of a known `q`: over 100,000 draws at q = 0.01, the mean within 4 standard errors of
    /// `(1 − q)/q` and a chi-square over six bins of `k` below its 0.1% point (20.5 for 5
    /// degrees of freedom); under a cap the count never exceeds it and reaches it with
    /// probability `(1 − q)^cap`.
    #[test]
    fn skipped_trials_are_geometric() {
        let q = 0.01;
        let spec = fine_spec();
        let mut sim = Simulation::new(&spec, 21);
        sim.open = Some(OpenList { cells: vec![0; 7], stale: 0, ln_miss: libm::log1p(-q) });
        let n = 100_000;
        let draws: Vec<u64> = (0..n).map(|_| sim.skip_doomed(u64::MAX)).collect();
        let mean = draws.iter().sum::<u64>() as f64 / n as f64;
        let se = ((1.0 - q) / (q * q) / n as f64).sqrt();
        assert!((mean - (1.0 - q) / q).abs() < 4.0 * se, "mean {mean}, expected {} ± {se}", (1.0 - q) / q);
        // P(a <= k < b) = (1 − q)^a − (1 − q)^b.
        let tail = |k: u64| (1.0 - q).powf(k as f64);
        let edges = [0, 1, 10, 50, 100, 200, u64::MAX];
        let mut chi2 = 0.0;
        for w in edges.windows(2) {
            let seen = draws.iter().filter(|&&k| (w[0]..w[1]).contains(&k)).count() as f64;
            let expected = n as f64 * (tail(w[0]) - if w[1] == u64::MAX { 0.0 } else { tail(w[1]) });
            chi2 += (seen - expected).powi(2) / expected;
        }
        assert!(chi2 < 20.5, "chi-square {chi2} over bins {edges:?}");
        let cap = 50;
        let capped: Vec<u64> = (0..n).map(|_| sim.skip_doomed(cap)).collect();
        assert!(capped.iter().all(|&k| k <= cap));
        let at_cap = capped.iter().filter(|&&k| k == cap).count() as f64 / n as f64;
        let p = tail(cap);
        assert!((at_cap - p).abs() < 4.0 * (p * (1.0 - p) / n as f64).sqrt(), "P(k = cap) {at_cap}, expected {p}");
    }

    /// The closed-cell run against a replay of its random words by hand: three 21-bit cells
    /// `x | y << 7 | z << 14` from the low bits of each word up, the leftover bit dropped, a
    /// cell looked up in the sieve's bitmap, the run ending at the first open cell or after
    /// `cap` rejections, then the position uniform in that cell from three more words. The
    /// count, the position's bits and the stream position afterwards must agree exactly, for
    /// caps that end the run within a word, on a word's last cell, and never.
    #[test]
    fn closed_cell_run_replays_the_random_words() {
        let spec = fine_spec();
        let mut sim = Simulation::new(&spec, 9);
        let mut marks = random::stream(10);
        let sieve = sim.sieve.as_mut().unwrap();
        for _ in 0..2500 {
            sieve.mark_sphere([0; 3].map(|_| random::unit(&mut marks)));
        }
        let marked = sieve.marked_fraction();
        assert!((0.5..0.95).contains(&marked), "a mostly marked sieve: {marked}");
        let h = sieve.cell_side();
        let (mut found, mut capped) = (0, 0);
        for round in 0..3000 {
            let cap = [1, 2, 3, 4, 5, 7, u64::MAX][round % 7];
            let mut replay = sim.rng.clone();
            let (k, position) = sim.closed_cell_run(cap).expect("the fast engine without pressure");
            let grid = sim.sieve.as_ref().unwrap().grid();
            let (mut rejected, mut cell) = (0u64, None);
            'words: loop {
                let word = replay.next_u64();
                for part in 0..3 {
                    let w = word >> (21 * part);
                    let c = [w & 127, (w >> 7) & 127, (w >> 14) & 127].map(|c| c as usize);
                    if !grid.get(c[0], c[1], c[2]) {
                        cell = Some(c);
                        break 'words;
                    }
                    rejected += 1;
                    if rejected >= cap {
                        break 'words;
                    }
                }
            }
            assert_eq!(k, rejected, "round {round}, cap {cap}: rejections");
            let want = cell.map(|c| c.map(|c| sim.domain.wrap((c as f64 + random::unit(&mut replay)) * h)));
            assert_eq!(position.map(|p| p.map(f64::to_bits)), want.map(|p| p.map(f64::to_bits)), "round {round}, cap {cap}");
            assert_eq!(sim.rng.next_u64(), replay.next_u64(), "round {round}: the stream position after the run");
            found += usize::from(want.is_some());
            capped += usize::from(want.is_none());
        }
        assert!(found > 500 && capped > 500, "both endings: {found} found, {capped} capped");
    }

    /// The closed-cell run at `M = 128` (three cells to a random word): with the cells
    /// `x < 64` marked, the number of rejections before an open cell is geometric with
    /// `p = 1/2` (mean 1, variance 2), and the open cell found is uniform over the other
    /// half, on each axis (so every third of a word is used, and uniformly).
    #[test]
    fn closed_cell_run_draws_uniform_cells_three_to_a_word() {
        let spec = fine_spec();
        let mut sim = Simulation::new(&spec, 5);
        let sieve = sim.sieve.as_mut().unwrap();
        assert_eq!(sieve.grid().side(), 128);
        let (d, h) = (spec.params.conflict_distance(), 1.0 / 128.0);
        // Cells 0..=63 in x, every cell in y and z (see `Sieve::mark_span`).
        sieve.mark_span([d - 0.5 * h, d - 0.5 * h, d - 0.5 * h], [64.5 * h - d, 128.5 * h - d, 128.5 * h - d]);
        assert_eq!(sieve.marked_fraction(), 0.5);
        let n = 30_000;
        let mut rejected = Vec::with_capacity(n);
        let mut bins = [[0u32; 128]; 3];
        for _ in 0..n {
            let (k, found) = sim.closed_cell_run(u64::MAX).expect("the fast engine without pressure");
            let p = found.expect("an open cell");
            assert!(p[0] >= 0.5 && p[0] < 1.0, "{p:?} is in a marked cell");
            rejected.push(k as f64);
            for a in 0..3 {
                bins[a][(p[a] * 128.0) as usize] += 1;
            }
        }
        let mean = rejected.iter().sum::<f64>() / n as f64;
        let var = rejected.iter().map(|k| (k - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        // Standard errors: sqrt(2 / n) = 0.0082 for the mean, sqrt((38 - 4) / n) = 0.034 for
        // the variance (the geometric law's fourth central moment is 38 here).
        assert!((mean - 1.0).abs() < 4.0 * 0.0082, "mean rejections {mean}");
        assert!((var - 2.0).abs() < 4.0 * 0.034, "variance {var}");
        // Chi-square over the open cells of each axis: 64 bins in x, 128 in y and z; the
        // bound is the mean plus 5 standard deviations (sqrt(2 df)), a tail of about 1e-5 for
        // these skewed laws.
        for (a, b) in bins.iter().enumerate() {
            let cells: Vec<u32> = if a == 0 { b[64..].to_vec() } else { b.to_vec() };
            let expected = n as f64 / cells.len() as f64;
            let chi2: f64 = cells.iter().map(|&c| (c as f64 - expected).powi(2) / expected).sum();
            let df = (cells.len() - 1) as f64;
            assert!(chi2 < df + 5.0 * (2.0 * df).sqrt(), "axis {a}: chi-square {chi2:.1} over {df} degrees of freedom");
        }
    }
}
