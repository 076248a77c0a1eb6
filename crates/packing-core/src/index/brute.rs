//! Every pair checked: the oracle for the other indexes (SPEC R6).

use super::SphereIndex;
use crate::domain::PeriodicBox;

/// A flat list of sphere centres, checked one by one.
#[derive(Debug, Clone)]
pub struct BruteForce {
    domain: PeriodicBox,
    reach: f64,
    entries: Vec<([f64; 3], u32)>,
}

impl BruteForce {
    /// An empty index for conflict distance `reach = D`.
    pub fn new(domain: PeriodicBox, reach: f64) -> Self {
        Self { domain, reach, entries: Vec::new() }
    }
}

impl SphereIndex for BruteForce {
    fn insert(&mut self, block: u32, centres: &[[f64; 3]]) {
        self.entries.extend(centres.iter().map(|&p| (p, block)));
    }

    fn remove(&mut self, block: u32, _centres: &[[f64; 3]]) {
        self.entries.retain(|e| e.1 != block);
    }

    fn conflicts(&self, p: [f64; 3], ignore: u32) -> bool {
        self.entries.iter().any(|&(q, b)| b != ignore && self.domain.chebyshev(p, q) <= self.reach)
    }
}
