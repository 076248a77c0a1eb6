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

use crate::bitgrid::{BitGrid, UnionScratch};
use crate::block::{Block, LatticeAxes};
use crate::domain::{ceil_to_isize, floor_to_isize};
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

/// Which voxels a cube claims (`"touched"` or `"centre"` in serde's formats).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Convention {
    /// Any overlap of positive volume.
    Touched,
    /// The voxel centre strictly inside the cube.
    Centre,
}

/// A periodic bitmap of `N³` voxels of side `h = L / N`.
#[derive(Debug, Clone)]
pub struct VoxelGrid {
    grid: BitGrid,
    /// Whether no voxel has been set since the grid was made or cleared.
    clean: bool,
    inv_h: f64,
    scratch: UnionScratch,
}

impl Convention {
    /// `"touched"` or `"centre"`, as in sweep files.
    pub fn name(self) -> &'static str {
        match self {
            Convention::Touched => "touched",
            Convention::Centre => "centre",
        }
    }
}

impl VoxelGrid {
    /// An empty grid of `n³` voxels over a domain of side `side`.
    pub fn new(n: usize, side: f64) -> Self {
        Self { grid: BitGrid::new(n), clean: true, inv_h: n as f64 / side, scratch: UnionScratch::default() }
    }

    /// Voxels set so far (counted over the whole grid).
    pub fn count(&self) -> u64 {
        self.grid.count()
    }

    /// Fraction of voxels set.
    pub fn fraction(&self) -> f64 {
        self.grid.count() as f64 / self.grid.cells() as f64
    }

    /// The bitmap of the voxels set.
    pub fn bits(&self) -> &BitGrid {
        &self.grid
    }

    /// Whether voxel `(i, j, k)` is set.
    pub fn get(&self, i: usize, j: usize, k: usize) -> bool {
        self.grid.get(i, j, k)
    }

    /// The voxel index range `lo..=hi` (unwrapped) claimed on one axis by the interval
    /// `[a, b]` of a cube or of a union of overlapping cubes.
    pub fn claimed(&self, a: f64, b: f64, conv: Convention) -> (isize, isize) {
        let (a, b) = (a * self.inv_h, b * self.inv_h);
        match conv {
            // i < b and i + 1 > a.
            Convention::Touched => (floor_to_isize(a), ceil_to_isize(b) - 1),
            // a < i + 1/2 < b.
            Convention::Centre => (floor_to_isize(a - 0.5) + 1, ceil_to_isize(b - 0.5) - 1),
        }
    }

    /// Sets the voxels the cube of half-side `r` at `c` claims.
    pub fn add_cube(&mut self, c: [f64; 3], r: f64, conv: Convention) {
        self.add_span(c, c, r, conv);
    }

    /// Sets the voxels claimed by the cubes of an aligned lattice whose corner sphere
    /// centres are `lo..=hi` (unwrapped, spacing below `2 r`: the cubes' union is the box
    /// `[lo - r, hi + r]`, and a voxel meets the union iff it meets one of the cubes).
    pub fn add_span(&mut self, lo: [f64; 3], hi: [f64; 3], r: f64, conv: Convention) {
        let mut a = [0isize; 3];
        let mut b = [0isize; 3];
        for k in 0..3 {
            (a[k], b[k]) = self.claimed(lo[k] - r, hi[k] + r, conv);
        }
        self.clean = false;
        self.grid.set_box(a, b);
    }

    /// Sets the voxels a block claims: the union of its spheres' cubes (R5). An aligned
    /// block is one box; a block turned about z alone is a union of vertical columns (its
    /// spheres `(i, j, k)` share `x, y` and their cubes overlap in `z`); otherwise the union
    /// of the cubes is written at once ([`BitGrid::set_union`]).
    pub fn add_block(&mut self, block: &Block, r: f64, conv: Convention) {
        if block.orientation.is_identity() {
            let (lo, hi) = aligned_span(block, r);
            self.add_span(lo, hi, r, conv);
            return;
        }
        let axes = LatticeAxes::new(&block.orientation, r);
        let vertical = block.orientation.theta_x == 0.0 && block.orientation.theta_y == 0.0;
        let [nx, ny, nz] = block.shape.n;
        let o = block.origin;
        let claim = |g: &Self, lo: [f64; 3], hi: [f64; 3]| {
            let mut a = [0isize; 3];
            let mut b = [0isize; 3];
            for k in 0..3 {
                (a[k], b[k]) = g.claimed(lo[k] - r, hi[k] + r, conv);
            }
            (a, b)
        };
        let mut boxes: Vec<([isize; 3], [isize; 3])> = Vec::with_capacity(block.shape.sphere_count());
        for j in 0..ny {
            for i in 0..nx {
                if vertical {
                    let d0 = axes.offset(i, j, 0);
                    let d1 = axes.offset(i, j, nz - 1);
                    let p0 = [o[0] + d0[0], o[1] + d0[1], o[2] + d0[2]];
                    let p1 = [o[0] + d1[0], o[1] + d1[1], o[2] + d1[2]];
                    boxes.push(claim(self, p0, p1));
                } else {
                    // Consecutive spheres of a column whose cubes claim the same x and y
                    // ranges form one box: their z ranges overlap (they are r apart).
                    let column_start = boxes.len();
                    for k in 0..nz {
                        let d = axes.offset(i, j, k);
                        let p = [o[0] + d[0], o[1] + d[1], o[2] + d[2]];
                        let (lo, hi) = claim(self, p, p);
                        if let Some(last) = boxes[column_start..].last_mut() {
                            let same_xy = last.0[..2] == lo[..2] && last.1[..2] == hi[..2];
                            if same_xy && lo[2] <= last.1[2] + 1 && hi[2] >= last.0[2] - 1 {
                                last.0[2] = last.0[2].min(lo[2]);
                                last.1[2] = last.1[2].max(hi[2]);
                                continue;
                            }
                        }
                        boxes.push((lo, hi));
                    }
                }
            }
        }
        self.clean = false;
        self.grid.set_union(&boxes, &mut self.scratch);
    }

    /// The grid of a packing under one convention, with the voxels each class added.
    pub fn of_packing(packing: &Packing, conv: Convention) -> (VoxelGrid, Vec<u64>) {
        let p = &packing.spec.params;
        let mut grid = VoxelGrid::new(p.voxels as usize, p.domain);
        let per_class = grid.fill(packing, conv);
        (grid, per_class)
    }

    /// Clears the grid (unless nothing was set yet), then marks a packing's blocks class by
    /// class under one convention; returns the voxels each class added. (One grid serves
    /// both conventions, so that its memory is mapped once.)
    pub fn fill(&mut self, packing: &Packing, conv: Convention) -> Vec<u64> {
        let p = &packing.spec.params;
        if !self.clean {
            self.grid.clear();
            self.clean = true;
        }
        let grid = self;
        let classes = packing.spec.powder.classes.len();
        let mut per_class = vec![0u64; classes];
        // One count of the whole bitmap per class (the grid starts empty).
        let mut counted = 0;
        for (class, added) in per_class.iter_mut().enumerate() {
            for b in &packing.blocks {
                if b.class as usize == class {
                    grid.add_block(b, p.radius, conv);
                }
            }
            let now = grid.count();
            *added = now - counted;
            counted = now;
        }
        per_class
    }
}

/// The first and last sphere centres of an aligned block, unwrapped: `p0` and
/// `p0 + (n - 1) r`.
pub fn aligned_span(block: &Block, r: f64) -> ([f64; 3], [f64; 3]) {
    let lo = block.origin;
    let hi = [0, 1, 2].map(|a| lo[a] + f64::from(block.shape.n[a] - 1) * r);
    (lo, hi)
}

impl Fractions {
    /// Measures a finished packing (R11, R12).
    pub fn of(packing: &Packing) -> Self {
        let p = &packing.spec.params;
        let total = f64::from(p.voxels).powi(3);
        // The voxels set are the classes' added ones summed (no count of the grids again).
        let (mut grid, per_touched) = VoxelGrid::of_packing(packing, Convention::Touched);
        let phi_touched = per_touched.iter().sum::<u64>() as f64 / total;
        let per_centre = grid.fill(packing, Convention::Centre);
        let phi_centre = per_centre.iter().sum::<u64>() as f64 / total;
        drop(grid);
        let aligned = packing.blocks.iter().all(|b| b.orientation.is_identity());
        let phi_exact = aligned
            .then(|| packing.blocks.iter().map(|b| b.shape.aligned_volume(p.radius)).sum::<f64>() / packing.domain().volume());
        Fractions {
            phi_touched,
            phi_centre,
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

    /// R11's exact fraction `Σ (nx+1)(ny+1)(nz+1) r³ / L³` holds for aligned blocks only:
    /// given for a packing of aligned blocks, withheld when any one block is rotated (here
    /// one of two, by the smallest tilt of the paper's cases, about x alone).
    #[test]
    fn the_exact_fraction_needs_every_block_aligned() {
        use crate::rsa::{Packing, RsaStats, RunSpec};
        use crate::{BlockShape, Case, ModelParams, Orientation, Powder};
        let spec = RunSpec {
            params: ModelParams::default(),
            powder: Powder::builtin("fine").unwrap(),
            case: Case::builtin("I").unwrap(),
        };
        let domain = crate::PeriodicBox::new(1.0);
        let packing = |tilt: f64| {
            let block = |origin: [f64; 3], theta_x: f64| Block {
                class: 0,
                shape: BlockShape { n: [3, 2, 1] },
                orientation: Orientation { theta_x, ..Default::default() },
                origin,
            };
            let blocks = vec![block([0.2; 3], 0.0), block([0.6; 3], tilt)];
            let centres = blocks.iter().map(|b| b.sphere_centres(0.02, &domain)).collect();
            Packing {
                spec: spec.clone(),
                seed: 0,
                blocks,
                centres,
                stats: RsaStats::default(),
                kinetics: crate::kinetics::Kinetics::new(),
            }
        };
        let exact = Fractions::of(&packing(0.0)).phi_exact.expect("aligned blocks have an exact fraction");
        // Two blocks of (3+1)(2+1)(1+1) r³ in L = 1: 3.84e-4, up to rounding (1e-15 is some
        // 2e-12 of it, far above the few ulps that the order of the products can change).
        assert!((exact - 2.0 * 4.0 * 3.0 * 2.0 * 0.02f64.powi(3)).abs() < 1e-15, "{exact}");
        assert_eq!(Fractions::of(&packing(std::f64::consts::PI / 36.0)).phi_exact, None, "one block tilted");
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

    /// A block's voxels, written at once, are those of its cubes written one by one.
    fn assert_block_claims_its_cubes(b: &Block, domain: &crate::PeriodicBox) {
        let centres = b.sphere_centres(0.02, domain);
        for conv in [Convention::Touched, Convention::Centre] {
            let mut whole = VoxelGrid::new(256, 1.0);
            whole.add_block(b, 0.02, conv);
            let mut each = VoxelGrid::new(256, 1.0);
            for &c in &centres {
                each.add_cube(c, 0.02, conv);
            }
            assert_eq!(whole.count(), each.count(), "{conv:?} {b:?}");
        }
    }

    #[test]
    fn aligned_box_equals_the_union_of_its_cubes() {
        use crate::{BlockShape, Orientation, PeriodicBox};
        let domain = PeriodicBox::new(1.0);
        let mut rng = crate::random::stream(3);
        for _ in 0..50 {
            let u = |rng: &mut crate::random::Stream| crate::random::unit(rng);
            let n = [
                1 + crate::random::index(&mut rng, 9) as u32,
                1 + crate::random::index(&mut rng, 9) as u32,
                1 + crate::random::index(&mut rng, 5) as u32,
            ];
            let b = Block {
                class: 0,
                shape: BlockShape { n },
                orientation: Orientation::default(),
                origin: [u(&mut rng), u(&mut rng), u(&mut rng)],
            };
            assert_block_claims_its_cubes(&b, &domain);
        }
    }

    #[test]
    fn rotated_block_union_equals_its_cubes() {
        use crate::{BlockShape, Orientation, PeriodicBox};
        let domain = PeriodicBox::new(1.0);
        let mut rng = crate::random::stream(4);
        for t in 0..40 {
            let u = |rng: &mut crate::random::Stream| crate::random::unit(rng);
            let tilt = if t % 2 == 0 { 0.0 } else { 0.087 };
            let orientation = Orientation {
                theta_x: tilt * (2.0 * u(&mut rng) - 1.0),
                theta_y: tilt * (2.0 * u(&mut rng) - 1.0),
                theta_z: 0.785 * (2.0 * u(&mut rng) - 1.0),
            };
            let n = [
                1 + crate::random::index(&mut rng, 9) as u32,
                1 + crate::random::index(&mut rng, 9) as u32,
                1 + crate::random::index(&mut rng, 5) as u32,
            ];
            let b = Block { class: 0, shape: BlockShape { n }, orientation, origin: [u(&mut rng), u(&mut rng), u(&mut rng)] };
            assert_block_claims_its_cubes(&b, &domain);
        }
    }
}
