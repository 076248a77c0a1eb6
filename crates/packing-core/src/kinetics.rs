//! The kinetics record of SPEC R16: the packing fraction against trials and wall time, at
//! log-spaced trial counts (ten per decade) and at the end of every class.
//!
//! The fraction recorded is the nominal one, `Σ Π (n + 1) r / L³` over placed blocks: exact
//! for aligned blocks, and for rotated ones the volume of the rotated block (the union of
//! axis-aligned cubes, which the voxels measure, differs by the surface roughness of R5).

use serde::{Deserialize, Serialize};

/// One sample of the kinetics record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KineticsPoint {
    /// Insertion trials so far.
    pub trials: u64,
    /// Blocks placed so far.
    pub blocks: usize,
    /// Nominal packing fraction so far.
    pub phi_nominal: f64,
    /// Wall-clock seconds since the start (not deterministic).
    pub time_s: f64,
}

/// Samples at log-spaced trial counts.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Kinetics {
    /// The samples, in order of trials.
    pub points: Vec<KineticsPoint>,
    #[serde(skip)]
    next: u64,
    #[serde(skip)]
    decile: u32,
}

/// Samples per decade of trials.
pub const PER_DECADE: u32 = 10;

impl Kinetics {
    /// An empty record whose first sample is due at trial 1.
    pub fn new() -> Self {
        Self { points: Vec::new(), next: 1, decile: 0 }
    }

    /// Records a sample of the given state for every scheduled trial count up to `t`. The
    /// engines call it after every trial that may place a filler, and after a batch of trials
    /// that surely fail (skipped or rejected in one go) *before* the next such trial: the state
    /// is then the same at every trial count of the batch.
    #[inline]
    pub fn record_until(&mut self, t: u64, blocks: usize, phi_nominal: f64, start: std::time::Instant) {
        if t < self.next {
            return;
        }
        let time_s = start.elapsed().as_secs_f64();
        while self.next <= t {
            let trials = self.next;
            self.advance();
            self.push(KineticsPoint { trials, blocks, phi_nominal, time_s });
        }
    }

    fn advance(&mut self) {
        let at = self.next;
        while self.next <= at {
            self.decile += 1;
            self.next = 10f64.powf(f64::from(self.decile) / f64::from(PER_DECADE)).round() as u64;
        }
    }

    /// Appends a sample of the state now (the end of a class).
    pub fn sample(&mut self, trials: u64, blocks: usize, phi_nominal: f64, start: std::time::Instant) {
        self.push(KineticsPoint { trials, blocks, phi_nominal, time_s: start.elapsed().as_secs_f64() });
    }

    /// Appends a sample (a repeated trial count replaces the previous sample).
    pub fn push(&mut self, p: KineticsPoint) {
        if self.points.last().is_some_and(|q| q.trials == p.trials) {
            self.points.pop();
        }
        self.points.push(p);
    }
}

/// The trial count of every placement of this thread's runs, in order: the ground truth that
/// the tests hold the kinetics record to (tests only; the engines' `place` writes it).
#[cfg(test)]
pub(crate) mod placements {
    use std::cell::RefCell;

    thread_local! {
        static LOG: RefCell<Vec<u64>> = const { RefCell::new(Vec::new()) };
    }

    /// Logs a placement at trial count `trials`.
    pub(crate) fn record(trials: u64) {
        LOG.with(|l| l.borrow_mut().push(trials));
    }

    /// The log so far, emptied.
    pub(crate) fn take() -> Vec<u64> {
        LOG.with(|l| std::mem::take(&mut *l.borrow_mut()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{EngineKind, ModelParams, PRESS};
    use crate::powder::Powder;
    use crate::spheres::{run_spheres, SphereSpec};
    use crate::{run, Case, RunSpec, Silent};

    /// Every sample counts exactly the fillers placed by its trial count (the placement log)
    /// and their nominal fraction (their volumes summed in placement order), and the record
    /// ends at the last trial. Both block engines and the sphere engine, with and without
    /// pressure, at the paper's F, where the fast engines skip or reject surely failing trials
    /// in batches. (A review found samples inside a batch given the state after the trial that
    /// followed it: up to 10 of 68 samples of fine I std counted a block placed later.)
    #[test]
    fn samples_count_the_fillers_placed_by_then() {
        let check = |what: &str, points: &[KineticsPoint], volumes: &[f64], trials: u64, domain: f64| {
            let log = placements::take();
            assert_eq!(log.len(), volumes.len(), "{what}: one log entry per filler");
            assert!(log.windows(2).all(|w| w[0] < w[1]), "{what}: one placement per trial");
            let mut phi = vec![0.0];
            for v in volumes {
                phi.push(phi.last().unwrap() + v);
            }
            for p in points {
                let placed = log.partition_point(|&t| t <= p.trials);
                assert_eq!(p.blocks, placed, "{what}: sample at trial {}", p.trials);
                assert_eq!(p.phi_nominal, phi[placed] / (domain * domain * domain), "{what}: trial {}", p.trials);
            }
            assert_eq!(points.last().map(|p| p.trials), Some(trials), "{what}: the last sample");
        };
        for (powder, case, press, engine) in [
            ("fine", "I", false, EngineKind::Fast),
            ("bimodal1", "I", false, EngineKind::Fast),
            ("bimodal2", "VI", false, EngineKind::Fast),
            ("bimodal1", "II", true, EngineKind::Fast),
            ("fine", "I", false, EngineKind::Reference),
        ] {
            let params = ModelParams { pressure: press.then_some(PRESS), engine, ..ModelParams::default() };
            let spec = RunSpec { params, powder: Powder::builtin(powder).unwrap(), case: Case::builtin(case).unwrap() };
            let fail_limit = if engine == EngineKind::Reference { 20_000 } else { spec.params.resolved_fail_limit() };
            let spec = RunSpec { params: ModelParams { fail_limit, ..spec.params }, ..spec };
            for seed in 1..=3 {
                placements::take();
                let p = run(&spec, seed, &mut Silent).unwrap();
                let r = spec.params.radius;
                let volumes: Vec<f64> = p.blocks.iter().map(|b| b.shape.aligned_volume(r)).collect();
                let what = format!("{powder} {case} press={press} {engine:?} seed {seed}");
                check(&what, &p.kinetics.points, &volumes, p.stats.trials, spec.params.domain);
            }
        }
        for (powder, press) in [("fine", false), ("bimodal1", false), ("bimodal1", true)] {
            let params = ModelParams { pressure: press.then_some(PRESS), ..ModelParams::default() };
            let spec = SphereSpec::new(params, Powder::builtin(powder).unwrap());
            for seed in 1..=3 {
                placements::take();
                let p = run_spheres(&spec, seed, &mut Silent).unwrap();
                let volumes: Vec<f64> = p.spheres.iter().map(|s| s.volume()).collect();
                let what = format!("spheres {powder} press={press} seed {seed}");
                check(&what, &p.kinetics.points, &volumes, p.stats.trials, spec.params.domain);
            }
        }
    }

    #[test]
    fn schedule_is_log_spaced() {
        let start = std::time::Instant::now();
        // One trial at a time, and the same range skipped in three jumps, give one schedule.
        let mut k = Kinetics::new();
        for t in 1..=1000 {
            k.record_until(t, 0, 0.0, start);
        }
        let due: Vec<u64> = k.points.iter().map(|p| p.trials).collect();
        assert_eq!(&due[..10], &[1, 2, 3, 4, 5, 6, 8, 10, 13, 16]);
        assert_eq!(*due.last().unwrap(), 1000);
        assert_eq!(due.len(), 28, "{due:?}");
        let mut jumps = Kinetics::new();
        for t in [7, 400, 1000] {
            jumps.record_until(t, 0, 0.0, start);
        }
        assert_eq!(jumps.points.iter().map(|p| p.trials).collect::<Vec<_>>(), due);
    }
}
