//! The insertion loop for spheres (SPEC R8 with R17): class by class, trials until
//! `F` consecutive failures, with one diffusion sweep after each failed trial when pressure
//! is on (R9, in [`super::pressure`]).
//!
//! A trial draws a diameter (one uniform number; under `redraw = "per_block"` a drawn
//! diameter is kept until it is placed), then a centre (three), and is placed when it
//! conflicts with no placed sphere. Both engines draw exactly these numbers in this order;
//! the fast one looks the centre up in the [`Prefilter`] of frozen spheres before the exact
//! [`SphereGrid`] check, and a prefilter hit is a true conflict, so the two engines reject
//! exactly the same trials. Once the prefilter is nearly closed and no sphere is diffusing,
//! the fast engine also skips the trials that surely fail, drawing their number
//! ([`super::skip`]); this changes which random numbers are used, not the distribution of
//! what is placed (with skipping off, both engines give the same packing for a seed).

use super::skip::{OpenLists, TierDraw, OPEN_LIST_BELOW};
use super::{DiameterTable, Prefilter, Sphere, SphereGrid, SpherePacking, SphereSpec};
use crate::domain::PeriodicBox;
use crate::kinetics::Kinetics;
use crate::params::{EngineKind, RedrawRule};
use crate::random::{self, Stream};
use crate::rsa::{Observer, Progress, RsaStats, RunError};
use std::time::Instant;

/// Trials between two progress reports.
const PROGRESS_EVERY: u64 = 1 << 16;

/// A class's diameters with at least this probability get a prefilter tier of their own.
const TIER_MIN_PROB: f64 = 0.01;

/// Cells of a class's grid are `d_hi + d_min` wide, `d_hi` the diameter whose upper tail
/// has this probability (a larger sphere only widens its own queries).
const GRID_KEY_TAIL: f64 = 1e-6;

/// The live state of a sphere realization.
pub(super) struct SphereSim<'a> {
    pub(super) spec: &'a SphereSpec,
    seed: u64,
    pub(super) domain: PeriodicBox,
    pub(super) d_min: f64,
    pub(super) rng: Stream,
    tables: Vec<DiameterTable>,
    pub(super) spheres: Vec<Sphere>,
    /// One exact cell list per class, keyed by the class's largest diameter.
    pub(super) grids: Vec<SphereGrid>,
    /// Frozen spheres' sure-conflict bitmaps (fast engine only).
    pub(super) prefilter: Option<Prefilter>,
    /// Diffusing spheres in placement order, and every sphere's steps (R9).
    pub(super) active: Vec<u32>,
    pub(super) steps: Vec<[f64; 3]>,
    pub(super) stats: RsaStats,
    volume: f64,
    /// Whether doomed trials may be skipped (fast engine, `per_trial` redraws).
    pub(super) skip: bool,
    /// Open fraction below which the open lists are built.
    pub(super) open_below: f64,
    /// The current class's diameter draw split by prefilter tier, and the open lists.
    pub(super) tier_draw: Option<TierDraw>,
    pub(super) open: Option<OpenLists>,
}

/// The outcome of a conflict check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Verdict {
    Free,
    /// Rejected by the prefilter (a true conflict).
    Prefiltered,
    Conflict,
}

/// Runs one sphere realization (R17) with the given seed.
pub fn run_spheres(spec: &SphereSpec, seed: u64, observer: &mut dyn Observer) -> Result<SpherePacking, RunError> {
    spec.validate()?;
    let sim = SphereSim::new(spec, seed);
    sim.run(observer)
}

impl SphereSim<'_> {
    /// The insertion loop (R8).
    pub(super) fn run(mut self, observer: &mut dyn Observer) -> Result<SpherePacking, RunError> {
        let spec = self.spec;
        let seed = self.seed;
        let sim = &mut self;
        let start = Instant::now();
        let mut kinetics = Kinetics::new();
        let fail_limit = spec.resolved_fail_limit();
        let per_block = spec.params.redraw == RedrawRule::PerBlock;
        let pressure = spec.params.pressure.is_some();
        let classes = spec.powder.classes.len();
        let mut next_report = PROGRESS_EVERY;
        for class in 0..classes {
            sim.start_class(class);
            let (mut fails, mut placed) = (0u64, 0usize);
            let class_start = sim.stats.trials;
            let mut pending: Option<f64> = None;
            while fails < fail_limit {
                let trial = if sim.can_skip() {
                    let skipped = sim.skip_doomed(fail_limit - fails);
                    fails += skipped;
                    sim.stats.trials += skipped;
                    sim.stats.sieve_rejections += skipped;
                    sim.stats.open_list_trials += skipped;
                    // The samples due among the skipped trials see the packing before the next one.
                    kinetics.record_until(sim.stats.trials, sim.spheres.len(), sim.phi(), start);
                    if fails >= fail_limit {
                        break;
                    }
                    sim.stats.trials += 1;
                    sim.stats.open_list_trials += 1;
                    sim.open_trial()
                } else {
                    sim.stats.trials += 1;
                    let d = match pending {
                        Some(d) => d,
                        None => sim.tables[class].draw(&mut sim.rng),
                    };
                    Some((sim.draw_position(), d))
                };
                let placed_now = match trial {
                    Some((p, d)) if sim.check(p, d, u32::MAX) == Verdict::Free => {
                        sim.place(Sphere { class: class as u32, diameter: d, centre: p });
                        true
                    }
                    Some((_, d)) => {
                        if per_block {
                            pending = Some(d);
                        }
                        false
                    }
                    None => false,
                };
                if placed_now {
                    pending = None;
                    fails = 0;
                    placed += 1;
                } else {
                    fails += 1;
                    if pressure && !sim.active.is_empty() {
                        sim.sweep();
                    }
                }
                kinetics.record_until(sim.stats.trials, sim.spheres.len(), sim.phi(), start);
                if sim.stats.trials >= next_report {
                    next_report = sim.stats.trials + PROGRESS_EVERY;
                    if observer.progress(&sim.progress(class, placed, fails, fail_limit, false)).is_break() {
                        return Err(RunError::Cancelled);
                    }
                }
            }
            sim.stats.trials_per_class.push(sim.stats.trials - class_start);
            kinetics.sample(sim.stats.trials, sim.spheres.len(), sim.phi(), start);
            if observer.progress(&sim.progress(class, placed, fails, fail_limit, true)).is_break() {
                return Err(RunError::Cancelled);
            }
        }
        sim.stats.elapsed_s = start.elapsed().as_secs_f64();
        Ok(SpherePacking { spec: spec.clone(), seed, spheres: self.spheres, stats: self.stats, kinetics })
    }
}

impl<'a> SphereSim<'a> {
    pub(super) fn new(spec: &'a SphereSpec, seed: u64) -> Self {
        let p = &spec.params;
        let domain = PeriodicBox::new(p.domain);
        let d_min = p.d_min();
        let tables = spec.diameter_tables();
        let grids = tables.iter().map(|t| SphereGrid::new(domain, d_min, t.upper_quantile(GRID_KEY_TAIL) + d_min)).collect();
        // Cells of about d_min (128 per side for the paper's domain), at most 512 per side.
        // Measured (median CPU of 3 seeds, each paper powder std and press): 128 cells take
        // 2.2 to 3.6 times less than 256 (cells of d_min / 2, the voxels), whose tiers of 2 MiB
        // each miss the cache and cost four times the marking; 96 is faster still for the
        // large spheres but 1.5 to 1.7 times slower for the fine powder.
        let m = ((p.domain / d_min).ceil() as usize).clamp(16, 512);
        let prefilter = (p.engine == EngineKind::Fast).then(|| Prefilter::new(domain, d_min, m, &[]));
        Self {
            spec,
            domain,
            d_min,
            rng: random::stream(seed),
            tables,
            spheres: Vec::new(),
            grids,
            prefilter,
            active: Vec::new(),
            steps: Vec::new(),
            stats: RsaStats::default(),
            volume: 0.0,
            skip: p.engine == EngineKind::Fast && p.redraw == RedrawRule::PerTrial,
            open_below: OPEN_LIST_BELOW,
            tier_draw: None,
            open: None,
            seed,
        }
    }

    /// Sets the prefilter tiers to the class's likely diameters and marks the frozen
    /// spheres in them.
    fn start_class(&mut self, class: usize) {
        let Some(f) = &mut self.prefilter else { return };
        let tiers: Vec<f64> = self.tables[class].entries().filter(|e| e.1 >= TIER_MIN_PROB).map(|e| e.0).collect();
        self.tier_draw = Some(TierDraw::new(&self.tables[class], &tiers));
        self.open = None;
        if f.tiers() == tiers {
            return;
        }
        f.set_tiers(&tiers);
        for (id, s) in self.spheres.iter().enumerate() {
            if self.steps[id] == [0.0; 3] {
                f.mark(s.centre, s.diameter);
            }
        }
    }

    fn phi(&self) -> f64 {
        self.volume / self.domain.volume()
    }

    fn progress(&self, class: usize, placed: usize, fails: u64, limit: u64, done: bool) -> Progress {
        Progress {
            class,
            classes: self.spec.powder.classes.len(),
            placed_in_class: placed,
            blocks: self.spheres.len(),
            consecutive_failures: fails,
            fail_limit: limit,
            trials: self.stats.trials,
            phi_nominal: self.phi(),
            class_done: done,
        }
    }

    pub(super) fn draw_position(&mut self) -> [f64; 3] {
        let l = self.domain.side();
        let x = random::unit(&mut self.rng) * l;
        let y = random::unit(&mut self.rng) * l;
        let z = random::unit(&mut self.rng) * l;
        [x, y, z]
    }

    /// Whether a sphere of diameter `d` at `p` conflicts with any placed sphere but
    /// `ignore` (the prefilter holds frozen spheres only, never the one being moved).
    pub(super) fn check(&mut self, p: [f64; 3], d: f64, ignore: u32) -> Verdict {
        if let Some(f) = &self.prefilter {
            if f.tier_for(d).is_some_and(|t| f.contains(t, p)) {
                self.stats.sieve_rejections += 1;
                return Verdict::Prefiltered;
            }
        }
        if self.grids.iter().any(|g| g.conflicts(p, d, ignore)) {
            Verdict::Conflict
        } else {
            Verdict::Free
        }
    }

    /// Places a sphere (no check): active under pressure, else frozen at once.
    pub(super) fn place(&mut self, s: Sphere) {
        #[cfg(test)]
        crate::kinetics::placements::record(self.stats.trials);
        let id = self.spheres.len() as u32;
        self.grids[s.class as usize].insert(id, s.centre, s.diameter);
        self.volume += s.volume();
        self.spheres.push(s);
        if self.spec.params.pressure.is_some() {
            let step = self.spec.params.initial_step * self.domain.side();
            self.steps.push([step; 3]);
            self.active.push(id);
        } else {
            self.steps.push([0.0; 3]);
            self.freeze(id as usize);
        }
    }

    /// Records that sphere `i` will never move again (its steps are zero): it joins the
    /// prefilter.
    pub(super) fn freeze(&mut self, i: usize) {
        self.steps[i] = [0.0; 3];
        if let Some(f) = &mut self.prefilter {
            f.mark(self.spheres[i].centre, self.spheres[i].diameter);
        }
    }
}
