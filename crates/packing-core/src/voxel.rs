//! Voxel packing fractions (SPEC R11, R12).
//!
//! The domain is cut into `N³` voxels of side `h = L / N`. Each sphere stands for the
//! axis-aligned cube `[c - r, c + r]³` (R5). Two conventions count filler voxels:
//! - **touched** (the paper's): a voxel counts when a cube overlaps it with positive volume,
//!   i.e. voxels `i` with `i h < c + r` and `(i + 1) h > c - r` on each axis;
//! - **centre**: a voxel counts when its centre `(i + 1/2) h` lies strictly inside a cube.
//!
//! Per-class densities (Table 4) are the voxels each class adds, classes marked in order;
//! since `d_min` is two voxel widths, blocks never share a touched voxel and the split is
//! exact. The exact volume fraction of the cube union is known when every block is aligned:
//! `Σ (nx + 1)(ny + 1)(nz + 1) r³ / L³`.

use crate::rsa::Packing;
use serde::{Deserialize, Serialize};

/// The packing fractions of a finished realization.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fractions {
    /// Touched-voxel fraction (the paper's convention).
    pub phi_touched: f64,
    /// Centre-in-cube voxel fraction.
    pub phi_centre: f64,
    /// Exact volume fraction, when every block is aligned.
    pub phi_exact: Option<f64>,
    /// Touched-voxel fraction of each class.
    pub densities_touched: Vec<f64>,
    /// Centre-convention fraction of each class.
    pub densities_centre: Vec<f64>,
}

/// Which voxels a cube claims.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convention {
    /// Any overlap of positive volume.
    Touched,
    /// The voxel centre strictly inside the cube.
    Centre,
}

/// A periodic bitmap of `N³` voxels.
#[derive(Debug, Clone)]
pub struct VoxelGrid {
    n: usize,
    words_per_row: usize,
    inv_h: f64,
    bits: Vec<u64>,
    count: u64,
}

impl VoxelGrid {
    /// An empty grid of `n³` voxels over a domain of side `side`.
    pub fn new(n: usize, side: f64) -> Self {
        let words_per_row = n.div_ceil(64);
        Self { n, words_per_row, inv_h: n as f64 / side, bits: vec![0; words_per_row * n * n], count: 0 }
    }

    /// Voxels set so far.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Fraction of voxels set.
    pub fn fraction(&self) -> f64 {
        self.count as f64 / (self.n as f64).powi(3)
    }

    /// Whether voxel `(i, j, k)` is set.
    pub fn get(&self, i: usize, j: usize, k: usize) -> bool {
        let w = (k * self.n + j) * self.words_per_row + i / 64;
        self.bits[w] >> (i % 64) & 1 == 1
    }

    /// The voxel index range `lo..=hi` (unwrapped) claimed on one axis by `[c - r, c + r]`.
    pub fn claimed(&self, c: f64, r: f64, conv: Convention) -> (isize, isize) {
        let a = (c - r) * self.inv_h;
        let b = (c + r) * self.inv_h;
        match conv {
            // i < b and i + 1 > a.
            Convention::Touched => (a.floor() as isize, b.ceil() as isize - 1),
            // a < i + 1/2 < b.
            Convention::Centre => ((a - 0.5).floor() as isize + 1, (b - 0.5).ceil() as isize - 1),
        }
    }

    /// Sets the voxels the cube of half-side `r` at `c` claims.
    pub fn add_cube(&mut self, c: [f64; 3], r: f64, conv: Convention) {
        let rx = self.claimed(c[0], r, conv);
        let ry = self.claimed(c[1], r, conv);
        let rz = self.claimed(c[2], r, conv);
        let n = self.n as isize;
        if rx.0 > rx.1 || ry.0 > ry.1 || rz.0 > rz.1 {
            return;
        }
        let len = (rx.1 - rx.0 + 1).min(n);
        let start = rx.0.rem_euclid(n);
        for k in rz.0..=rz.1.min(rz.0 + n - 1) {
            for j in ry.0..=ry.1.min(ry.0 + n - 1) {
                let row = (k.rem_euclid(n) * n + j.rem_euclid(n)) as usize;
                if start + len <= n {
                    self.set(row, start as usize, (start + len) as usize);
                } else {
                    self.set(row, start as usize, n as usize);
                    self.set(row, 0, (start + len - n) as usize);
                }
            }
        }
    }

    fn set(&mut self, row: usize, a: usize, b: usize) {
        let base = row * self.words_per_row;
        let mut i = a;
        while i < b {
            let off = i % 64;
            let take = (64 - off).min(b - i);
            let mask = if take == 64 { u64::MAX } else { ((1u64 << take) - 1) << off };
            let w = &mut self.bits[base + i / 64];
            self.count += u64::from((mask & !*w).count_ones());
            *w |= mask;
            i += take;
        }
    }

    /// The grid of a packing under one convention, with the voxels each class added.
    pub fn of_packing(packing: &Packing, conv: Convention) -> (VoxelGrid, Vec<u64>) {
        let p = &packing.spec.params;
        let mut grid = VoxelGrid::new(p.voxels as usize, p.domain);
        let classes = packing.spec.powder.classes.len();
        let mut per_class = vec![0u64; classes];
        for (class, added) in per_class.iter_mut().enumerate() {
            let before = grid.count();
            for (b, centres) in packing.blocks.iter().zip(&packing.centres) {
                if b.class as usize == class {
                    for &c in centres {
                        grid.add_cube(c, p.radius, conv);
                    }
                }
            }
            *added = grid.count() - before;
        }
        (grid, per_class)
    }
}

impl Fractions {
    /// Measures a finished packing (R11, R12).
    pub fn of(packing: &Packing) -> Self {
        let p = &packing.spec.params;
        let total = f64::from(p.voxels).powi(3);
        let (touched, per_touched) = VoxelGrid::of_packing(packing, Convention::Touched);
        let phi_touched = touched.fraction();
        drop(touched);
        let (centre, per_centre) = VoxelGrid::of_packing(packing, Convention::Centre);
        let aligned = packing.blocks.iter().all(|b| b.orientation.is_identity());
        let phi_exact = aligned.then(|| {
            packing.blocks.iter().map(|b| b.shape.aligned_volume(p.radius)).sum::<f64>() / packing.domain().volume()
        });
        Fractions {
            phi_touched,
            phi_centre: centre.fraction(),
            phi_exact,
            densities_touched: per_touched.iter().map(|&c| c as f64 / total).collect(),
            densities_centre: per_centre.iter().map(|&c| c as f64 / total).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_on_voxel_boundaries() {
        // N = 8 over L = 1: h = 1/8 (binary-exact). The cube [0.25, 0.5]³ lies on voxel faces.
        let mut g = VoxelGrid::new(8, 1.0);
        g.add_cube([0.375, 0.375, 0.375], 0.125, Convention::Touched);
        assert_eq!(g.count(), 8, "touching a face is not overlapping it");
        let mut c = VoxelGrid::new(8, 1.0);
        c.add_cube([0.375, 0.375, 0.375], 0.125, Convention::Centre);
        assert_eq!(c.count(), 8, "the centres 0.3125 and 0.4375 are inside");
    }

    #[test]
    fn touched_against_centre_off_grid() {
        // Cube [0.23, 0.43] per axis, h = 0.1: touched voxels 2, 3, 4; centres 0.25, 0.35 inside.
        let mut g = VoxelGrid::new(10, 1.0);
        g.add_cube([0.33, 0.33, 0.33], 0.1, Convention::Touched);
        assert_eq!(g.count(), 27);
        let mut c = VoxelGrid::new(10, 1.0);
        c.add_cube([0.33, 0.33, 0.33], 0.1, Convention::Centre);
        assert_eq!(c.count(), 8);
        assert!(c.get(2, 3, 2) && !c.get(4, 3, 3));
    }

    #[test]
    fn cube_across_a_periodic_face() {
        // h = 1/8. x: [-0.0625, 0.1875] wraps to voxels 7, 0, 1; y, z: [0.375, 0.625], voxels 3, 4.
        let mut g = VoxelGrid::new(8, 1.0);
        g.add_cube([0.0625, 0.5, 0.5], 0.125, Convention::Touched);
        assert_eq!(g.count(), 3 * 2 * 2);
        assert!(g.get(7, 3, 4) && g.get(0, 4, 3) && g.get(1, 3, 3) && !g.get(2, 3, 3));
        // A grid not a multiple of 64 wide, wrapping across the row end:
        // x [0.985, 1.005] -> voxels 98, 99, 0; y, z [0.495, 0.515] -> 49, 50, 51.
        let mut h = VoxelGrid::new(100, 1.0);
        h.add_cube([0.995, 0.505, 0.505], 0.01, Convention::Touched);
        assert_eq!(h.count(), 27);
        assert!(h.get(99, 49, 51) && h.get(0, 50, 50) && h.get(98, 51, 49) && !h.get(1, 50, 50));
    }
}
