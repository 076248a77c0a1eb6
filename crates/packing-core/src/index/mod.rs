//! Spatial indexes over placed sphere centres, answering the conflict test of SPEC R6:
//! two spheres of different blocks conflict iff `max(|Δx|, |Δy|, |Δz|) <= D` (minimum image),
//! `D = 2r + d_min`.
//!
//! [`CellGrid`] is the exact index both engines use; [`BruteForce`] is its test oracle;
//! [`Sieve`] is a conservative bitmap of places where a sphere centre surely conflicts,
//! the fast engine's prefilter (a marked cell is always a true conflict; an unmarked one
//! proves nothing).

mod brute;
mod grid;
mod sieve;

pub use brute::BruteForce;
pub use grid::{BatchScratch, CellGrid};
pub use sieve::Sieve;

/// Block id meaning "ignore no block".
pub const NO_BLOCK: u32 = u32::MAX;

/// An exact index of sphere centres tagged by the block they belong to.
pub trait SphereIndex {
    /// Adds the spheres of block `block`.
    fn insert(&mut self, block: u32, centres: &[[f64; 3]]);
    /// Removes the spheres of block `block` (the same centres it was inserted with: an index
    /// may remove every entry of the block in the places those centres fall in).
    fn remove(&mut self, block: u32, centres: &[[f64; 3]]);
    /// Whether a sphere at `p` conflicts (R6) with any indexed sphere not of block `ignore`.
    fn conflicts(&self, p: [f64; 3], ignore: u32) -> bool;
    /// Whether any of `centres` conflicts, ignoring block `ignore`.
    fn any_conflict(&self, centres: &[[f64; 3]], ignore: u32) -> bool {
        centres.iter().any(|&p| self.conflicts(p, ignore))
    }
}

#[cfg(test)]
mod tests;
