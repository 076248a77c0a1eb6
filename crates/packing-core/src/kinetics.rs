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

    /// Records a sample for every scheduled trial count up to `t` (the state is the same at
    /// each of them: trials skipped in one go change nothing).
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

#[cfg(test)]
mod tests {
    use super::*;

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
