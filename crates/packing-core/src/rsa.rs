//! Random sequential addition (SPEC R7, R8): the insertion loop, class by class, with the
//! optional diffusion sweep after each failed trial (R9, in [`crate::pressure`]).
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

use crate::block::{lattice_offsets, Block, BlockShape, Orientation};
use crate::domain::PeriodicBox;
use crate::index::{CellGrid, Sieve, SphereIndex, NO_BLOCK};
use crate::kinetics::{Kinetics, KineticsPoint};
use crate::params::{EngineKind, ModelParams, ParamError, RedrawRule};
use crate::powder::{Case, Powder};
use crate::random::{self, Stream};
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
    pub(crate) stats: RsaStats,
    volume: f64,
    offsets: Vec<[f64; 3]>,
    pub(crate) move_offsets: Vec<[f64; 3]>,
    pub(crate) trial_centres: Vec<[f64; 3]>,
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
    for class in 0..classes {
        let mut fails = 0u64;
        let mut placed = 0usize;
        let mut class_trials = 0u64;
        let mut pending: Option<(BlockShape, Orientation)> = None;
        while fails < fail_limit {
            class_trials += 1;
            sim.stats.trials += 1;
            if sim.trial(class as u32, &mut pending) {
                fails = 0;
                placed += 1;
            } else {
                fails += 1;
                if p.pressure.is_some() && !sim.active.is_empty() {
                    sim.sweep();
                }
            }
            let t = sim.stats.trials;
            if kinetics.due(t) {
                kinetics.push(KineticsPoint {
                    trials: t,
                    blocks: sim.blocks.len(),
                    phi_nominal: sim.phi_nominal(),
                    time_s: start.elapsed().as_secs_f64(),
                });
            }
            if t % 65_536 == 0 {
                let snap = sim.progress(class, placed, fails, fail_limit, false);
                if observer.progress(&snap).is_break() {
                    return Err(RunError::Cancelled);
                }
            }
        }
        sim.stats.trials_per_class.push(class_trials);
        kinetics.push(KineticsPoint {
            trials: sim.stats.trials,
            blocks: sim.blocks.len(),
            phi_nominal: sim.phi_nominal(),
            time_s: start.elapsed().as_secs_f64(),
        });
        let snap = sim.progress(class, placed, fails, fail_limit, true);
        if observer.progress(&snap).is_break() {
            return Err(RunError::Cancelled);
        }
    }
    sim.stats.elapsed_s = start.elapsed().as_secs_f64();
    Ok(Packing {
        spec: spec.clone(),
        seed,
        blocks: sim.blocks,
        centres: sim.centres,
        stats: sim.stats,
        kinetics,
    })
}

impl<'a> Simulation<'a> {
    fn new(spec: &'a RunSpec, seed: u64) -> Self {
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
            sieve: fast.then(|| Sieve::new(domain, reach, p.voxels as usize)),
            active: Vec::new(),
            steps: Vec::new(),
            stats: RsaStats::default(),
            volume: 0.0,
            offsets: Vec::new(),
            move_offsets: Vec::new(),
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
        let p = &self.spec.params;
        let size_class = &self.spec.powder.classes[class as usize];
        let shape = BlockShape::draw(&mut self.rng, size_class, p.radius, p.sigma2, p.small_draw);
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
        let per_block = self.spec.params.redraw == RedrawRule::PerBlock;
        let (shape, orientation, origin);
        if self.fast {
            origin = self.draw_position();
            if self.sieve.as_ref().is_some_and(|s| s.contains(origin)) {
                self.stats.sieve_rejections += 1;
                return false;
            }
            (shape, orientation) = self.shape_for(class, pending, per_block);
        } else {
            (shape, orientation) = self.shape_for(class, pending, per_block);
            origin = self.draw_position();
        }
        let r = self.spec.params.radius;
        if !per_block || self.offsets.is_empty() {
            lattice_offsets(&shape, &orientation, r, &mut self.offsets);
        }
        self.trial_centres.clear();
        for o in &self.offsets {
            let c = self.domain.wrap3([origin[0] + o[0], origin[1] + o[1], origin[2] + o[2]]);
            self.trial_centres.push(c);
        }
        if let Some(s) = &self.sieve {
            if self.trial_centres.iter().any(|&c| s.contains(c)) {
                self.stats.sieve_rejections += 1;
                return false;
            }
        }
        if self.grid.any_conflict(&self.trial_centres, NO_BLOCK) {
            return false;
        }
        *pending = None;
        self.offsets.clear();
        self.place(Block { class, shape, orientation, origin });
        true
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
            self.offsets.clear();
            s
        } else {
            self.draw_shape(class)
        }
    }

    fn place(&mut self, block: Block) {
        let id = self.blocks.len() as u32;
        let centres = std::mem::take(&mut self.trial_centres);
        self.grid.insert(id, &centres);
        self.volume += block.shape.aligned_volume(self.spec.params.radius);
        if self.spec.params.pressure.is_some() {
            let s = self.spec.params.initial_step * self.domain.side();
            self.active.push(id);
            self.steps.push([s; 3]);
        } else {
            self.freeze(&centres);
            self.steps.push([0.0; 3]);
        }
        self.blocks.push(block);
        self.centres.push(centres);
    }

    /// Records that a block will never move again: its spheres join the sieve.
    pub(crate) fn freeze(&mut self, centres: &[[f64; 3]]) {
        if let Some(s) = &mut self.sieve {
            for &c in centres {
                s.mark_sphere(c);
            }
        }
    }
}
