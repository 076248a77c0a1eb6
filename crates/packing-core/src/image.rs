//! The voxel image of a finished packing (SPEC R11, R12), for property solvers: the label of
//! every voxel of the `N³` grid, `0` for the matrix and `c + 1` for a voxel of class `c`.
//!
//! The voxels are those R11 counts, under either convention ([`Convention`]): *touched*, the
//! paper's (any overlap of positive volume; its filler fraction is the paper's `φ`), or
//! *centre* (the voxel centre inside the filler; its fraction is close to the true volume
//! fraction). Classes are marked in order, as R12 counts them: where two classes claim one
//! voxel (never, at the default `d_min` of two voxel widths, for touched voxels), the lower
//! class keeps it. So the voxels of label `c + 1` are exactly the voxels class `c` adds in
//! [`Fractions`](crate::Fractions) and [`SphereFractions`](crate::spheres::SphereFractions).
//!
//! [`VoxelImage::write_npy`] writes the NumPy format (version 1.0): unsigned bytes of shape
//! `(N, N, N)` in Fortran order, so that `numpy.load(f)[i, j, k]` is the voxel at `x` index
//! `i`, `y` index `j` and `z` index `k`, and the data after the header is the raw grid with `x`
//! fastest, then `y`, then `z` (byte `(k N + j) N + i`), the order of most raw-volume readers.
//! Voxel `(i, j, k)` covers `[i h, (i + 1) h) × [j h, (j + 1) h) × [k h, (k + 1) h)`, `h = L / N`.

use crate::bitgrid::BitGrid;
use crate::block::Block;
use crate::rsa::Packing;
use crate::spheres::{mark_sphere, Sphere, SpherePacking};
use crate::voxel::{Convention, VoxelGrid};
use std::io::{self, Read, Write};
use thiserror::Error;

/// The most classes a [`VoxelImage`] labels (one byte per voxel, `0` for the matrix).
pub const MAX_IMAGE_CLASSES: usize = 255;

/// The largest side [`VoxelImage::read_npy`] takes: the model's largest `N`.
pub const MAX_IMAGE_SIDE: usize = 4096;

/// The `N³` labels of an image could not be had: the memory would not be reserved (an
/// allocation that fails aborts the process; a reservation that fails is this error).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("cannot have {n}³ bytes of memory for the voxel image")]
pub struct ImageMemoryError {
    /// Voxels per side.
    pub n: usize,
}

/// The NumPy format's magic string.
const NPY_MAGIC: &[u8; 6] = b"\x93NUMPY";

/// The label of every voxel of a packing's grid.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VoxelImage {
    /// Voxels per side `N`.
    pub n: usize,
    /// `labels[(k N + j) N + i]`: `0` for the matrix, `c + 1` for class `c`.
    pub labels: Vec<u8>,
}

impl VoxelImage {
    /// The image of a block packing under `conv` (SPEC R5, R11), or an error when its `N³`
    /// bytes cannot be had.
    ///
    /// # Panics
    /// If the powder has more than [`MAX_IMAGE_CLASSES`] classes.
    pub fn of_packing(packing: &Packing, conv: Convention) -> Result<Self, ImageMemoryError> {
        let p = &packing.spec.params;
        let classes = packing.spec.powder.classes.len();
        VoxelImage::of_blocks(&packing.blocks, classes, p.voxels as usize, p.domain, p.radius, conv)
    }

    /// The image of `blocks` (classes `0..classes`, spheres of radius `r`) on `n³` voxels over
    /// a domain of side `side`, under `conv`.
    ///
    /// # Panics
    /// If `classes` is above [`MAX_IMAGE_CLASSES`], or a block's class is not below it.
    pub fn of_blocks(
        blocks: &[Block],
        classes: usize,
        n: usize,
        side: f64,
        r: f64,
        conv: Convention,
    ) -> Result<Self, ImageMemoryError> {
        assert!(blocks.iter().all(|b| (b.class as usize) < classes), "every block's class below {classes}");
        let mut image = VoxelImage::empty(n, classes)?;
        let mut grid = VoxelGrid::new(n, side);
        for class in 0..classes {
            for b in blocks.iter().filter(|b| b.class as usize == class) {
                grid.add_block(b, r, conv);
            }
            image.label_new(grid.bits(), class);
        }
        Ok(image)
    }

    /// The image of a sphere packing under `conv` (SPEC R17, R11), or an error when its `N³`
    /// bytes cannot be had.
    ///
    /// # Panics
    /// If the powder has more than [`MAX_IMAGE_CLASSES`] classes.
    pub fn of_spheres(packing: &SpherePacking, conv: Convention) -> Result<Self, ImageMemoryError> {
        let p = &packing.spec.params;
        let classes = packing.spec.powder.classes.len();
        VoxelImage::of_sphere_list(&packing.spheres, classes, p.voxels as usize, p.domain, conv)
    }

    /// The image of `spheres` (classes `0..classes`) on `n³` voxels over a domain of side
    /// `side`, under `conv`.
    ///
    /// # Panics
    /// If `classes` is above [`MAX_IMAGE_CLASSES`], or a sphere's class is not below it.
    pub fn of_sphere_list(
        spheres: &[Sphere],
        classes: usize,
        n: usize,
        side: f64,
        conv: Convention,
    ) -> Result<Self, ImageMemoryError> {
        assert!(spheres.iter().all(|s| (s.class as usize) < classes), "every sphere's class below {classes}");
        let h = side / n as f64;
        let mut image = VoxelImage::empty(n, classes)?;
        let mut grid = BitGrid::new(n);
        for class in 0..classes {
            for s in spheres.iter().filter(|s| s.class as usize == class) {
                mark_sphere(&mut grid, h, s.centre, s.diameter, conv);
            }
            image.label_new(&grid, class);
        }
        Ok(image)
    }

    /// All matrix, the memory reserved fallibly.
    fn empty(n: usize, classes: usize) -> Result<Self, ImageMemoryError> {
        assert!(classes <= MAX_IMAGE_CLASSES, "a voxel image labels at most {MAX_IMAGE_CLASSES} classes, not {classes}");
        let len = n.checked_pow(3).ok_or(ImageMemoryError { n })?;
        let mut labels = Vec::new();
        labels.try_reserve_exact(len).map_err(|_| ImageMemoryError { n })?;
        labels.resize(len, 0);
        Ok(VoxelImage { n, labels })
    }

    /// Labels `class + 1` the voxels set in `grid` that have no label yet.
    fn label_new(&mut self, grid: &BitGrid, class: usize) {
        let label = u8::try_from(class + 1).expect("at most 255 classes");
        grid.for_each_set(|f| {
            let v = &mut self.labels[f];
            if *v == 0 {
                *v = label;
            }
        });
    }

    /// Voxels of each label `0..=classes` (`counts[0]` the matrix).
    pub fn counts(&self, classes: usize) -> Vec<u64> {
        let mut counts = vec![0u64; classes + 1];
        for &v in &self.labels {
            counts[v as usize] += 1;
        }
        counts
    }

    /// The label of voxel `(i, j, k)`.
    pub fn get(&self, i: usize, j: usize, k: usize) -> u8 {
        self.labels[(k * self.n + j) * self.n + i]
    }

    /// Writes the image in the NumPy `.npy` format (see the module's documentation).
    pub fn write_npy<W: Write>(&self, mut out: W) -> io::Result<()> {
        let n = self.n;
        let dict = format!("{{'descr': '|u1', 'fortran_order': True, 'shape': ({n}, {n}, {n}), }}");
        // Magic (6), version (2), header length (2), then the dictionary padded with spaces
        // and ended by a newline so that the data starts at a multiple of 64 bytes.
        let unpadded = NPY_MAGIC.len() + 4 + dict.len() + 1;
        let header_len = dict.len() + 1 + unpadded.next_multiple_of(64) - unpadded;
        let header_len16 = u16::try_from(header_len).expect("a short header");
        out.write_all(NPY_MAGIC)?;
        out.write_all(&[1, 0])?;
        out.write_all(&header_len16.to_le_bytes())?;
        out.write_all(dict.as_bytes())?;
        out.write_all(&vec![b' '; header_len - dict.len() - 1])?;
        out.write_all(b"\n")?;
        out.write_all(&self.labels)
    }

    /// Reads an image that [`VoxelImage::write_npy`] wrote (unsigned bytes, Fortran order, a
    /// cube of side at most [`MAX_IMAGE_SIDE`]); anything else is an `InvalidData` error. The
    /// memory grows with the data read, never ahead of it on the header's word.
    pub fn read_npy<R: Read>(mut input: R) -> io::Result<Self> {
        let bad = |what: &str| io::Error::new(io::ErrorKind::InvalidData, format!("not a voxel image: {what}"));
        let mut head = [0u8; 10];
        input.read_exact(&mut head)?;
        if &head[..6] != NPY_MAGIC || head[6] != 1 {
            return Err(bad("no NumPy 1.x magic"));
        }
        let mut dict = vec![0u8; u16::from_le_bytes([head[8], head[9]]) as usize];
        input.read_exact(&mut dict)?;
        let dict = String::from_utf8(dict).map_err(|_| bad("the header is not text"))?;
        if !dict.contains("'descr': '|u1'") || !dict.contains("'fortran_order': True") {
            return Err(bad("not unsigned bytes in Fortran order"));
        }
        let shape = dict.split("'shape': (").nth(1).and_then(|s| s.split(')').next()).ok_or_else(|| bad("no shape"))?;
        let sides: Vec<usize> = shape
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(str::parse)
            .collect::<Result<_, _>>()
            .map_err(|_| bad("shape"))?;
        let n = match sides[..] {
            [a, b, c] if a == b && b == c => a,
            _ => return Err(bad("the shape is not a cube")),
        };
        if n > MAX_IMAGE_SIDE {
            return Err(bad("the side is above 4096"));
        }
        let len = n.checked_pow(3).ok_or_else(|| bad("the shape is too large"))?;
        let mut labels = Vec::new();
        input.take(len as u64 + 1).read_to_end(&mut labels)?;
        if labels.len() != len {
            return Err(bad("the data is not N³ bytes"));
        }
        Ok(VoxelImage { n, labels })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{run, Case, Fractions, ModelParams, Powder, RunSpec, Silent};

    fn bimodal(case: &str, seed: u64) -> Packing {
        let spec = RunSpec {
            params: ModelParams { fail_limit: 300, voxels: 64, ..ModelParams::default() },
            powder: Powder::builtin("bimodal1").unwrap(),
            case: Case::builtin(case).unwrap(),
        };
        run(&spec, seed, &mut Silent).unwrap()
    }

    /// Each label counts the voxels its class adds in R11/R12 (both conventions, aligned and
    /// turned blocks), and a voxel is labelled exactly where the class-by-class grid is set.
    #[test]
    fn labels_count_the_voxels_each_class_adds() {
        for (case, seed) in [("I", 1), ("VI", 2)] {
            let packing = bimodal(case, seed);
            let f = Fractions::of(&packing);
            let total = 64f64.powi(3);
            for (conv, densities) in [(Convention::Touched, &f.densities_touched), (Convention::Centre, &f.densities_centre)] {
                let image = VoxelImage::of_packing(&packing, conv).unwrap();
                let counts = image.counts(2);
                assert!(counts[1] > 0 && counts[2] > 0, "case {case}: {counts:?}");
                for c in 0..2 {
                    assert_eq!(counts[c + 1] as f64, densities[c] * total, "case {case}, {conv:?}, class {c}");
                }
                let (grid, _) = VoxelGrid::of_packing(&packing, conv);
                for k in 0..64 {
                    for j in 0..64 {
                        for i in 0..64 {
                            assert_eq!(image.get(i, j, k) != 0, grid.get(i, j, k), "case {case}, {conv:?}, voxel {i} {j} {k}");
                        }
                    }
                }
            }
        }
    }

    /// One aligned block of 3 × 2 × 1 spheres at `p0 = (9, 9, 9) / 32`, `r = 1/16`, on `N = 8`
    /// (`h = 1/8`, all binary-exact): its cubes' union is `[7, 15] × [7, 13] × [7, 11] / 32`,
    /// which touches voxels 1..=3, 1..=3 and 1..=2 (18) and holds the centres `(2 m + 1) / 16`
    /// of voxels 2..=3, 2 and 2 (2).
    #[test]
    fn an_aligned_block_labels_the_voxels_the_rule_says() {
        use crate::block::{BlockShape, Orientation};
        let block =
            Block { class: 0, shape: BlockShape { n: [3, 2, 1] }, orientation: Orientation::default(), origin: [9.0 / 32.0; 3] };
        let image = |conv| VoxelImage::of_blocks(std::slice::from_ref(&block), 1, 8, 1.0, 1.0 / 16.0, conv).unwrap();
        let (touched, centre) = (image(Convention::Touched), image(Convention::Centre));
        for k in 0..8 {
            for j in 0..8 {
                for i in 0..8 {
                    let t = (1..=3).contains(&i) && (1..=3).contains(&j) && (1..=2).contains(&k);
                    let c = (2..=3).contains(&i) && j == 2 && k == 2;
                    assert_eq!((touched.get(i, j, k), centre.get(i, j, k)), (u8::from(t), u8::from(c)), "voxel {i} {j} {k}");
                }
            }
        }
        assert_eq!((touched.counts(1), centre.counts(1)), (vec![512 - 18, 18], vec![510, 2]));
        // A block of class 1 over it, one voxel further in x (the model never places it, the
        // image takes it): the shared voxels stay class 0's, R12's order.
        let over = Block { class: 1, origin: [13.0 / 32.0, 9.0 / 32.0, 9.0 / 32.0], ..block };
        let both = VoxelImage::of_blocks(&[over, block], 2, 8, 1.0, 1.0 / 16.0, Convention::Touched).unwrap();
        assert_eq!(both.counts(2), [512 - 24, 18, 6]);
        assert_eq!((both.get(3, 1, 1), both.get(4, 3, 2), both.get(5, 1, 1)), (1, 2, 0));
    }

    /// The sphere image against the sphere fractions, class by class.
    #[test]
    fn sphere_labels_count_the_voxels_each_class_adds() {
        use crate::spheres::{run_spheres, SphereFractions, SphereSpec};
        let params = ModelParams { fail_limit: 2_000, voxels: 64, ..ModelParams::default() };
        let spec = SphereSpec::new(params, Powder::builtin("bimodal1").unwrap());
        let packing = run_spheres(&spec, 3, &mut Silent).unwrap();
        let f = SphereFractions::of(&packing);
        for (conv, densities) in [(Convention::Touched, &f.densities_touched), (Convention::Centre, &f.densities_centre)] {
            let counts = VoxelImage::of_spheres(&packing, conv).unwrap().counts(2);
            assert!(counts[1] > 0 && counts[2] > 0, "{counts:?}");
            for c in 0..2 {
                assert_eq!(counts[c + 1] as f64, densities[c] * 64f64.powi(3), "{conv:?}, class {c}");
            }
        }
    }

    /// The file: NumPy's header layout (magic, version 1.0, a header padded to 64 bytes and
    /// ended by a newline), then the labels; read back the same; damaged files refused.
    #[test]
    fn npy_round_trips_and_has_numpys_layout() {
        let image = VoxelImage { n: 3, labels: (0..27).map(|v| (v % 3) as u8).collect() };
        let mut bytes = Vec::new();
        image.write_npy(&mut bytes).unwrap();
        assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
        let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + header_len) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
        assert!(header.starts_with("{'descr': '|u1', 'fortran_order': True, 'shape': (3, 3, 3), }"), "{header}");
        assert!(header.ends_with('\n'));
        assert_eq!(&bytes[10 + header_len..], &image.labels[..]);
        assert_eq!(VoxelImage::read_npy(&bytes[..]).unwrap(), image);
        assert!(VoxelImage::read_npy(&bytes[..bytes.len() - 1]).is_err(), "truncated");
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(VoxelImage::read_npy(&longer[..]).is_err(), "extra data");
        let mut other = bytes.clone();
        other[12..16].copy_from_slice(b"<f8'");
        assert!(VoxelImage::read_npy(&other[..]).is_err(), "another dtype");
        // A header that claims a huge cube, with no data: an error, not an allocation of it.
        let huge = VoxelImage { n: 100_000, labels: Vec::new() };
        let mut header = Vec::new();
        assert!(huge.write_npy(&mut header).is_ok());
        assert!(VoxelImage::read_npy(&header[..]).unwrap_err().to_string().contains("above 4096"));
        let big = VoxelImage { n: 4096, labels: Vec::new() };
        let mut header = Vec::new();
        assert!(big.write_npy(&mut header).is_ok());
        assert!(VoxelImage::read_npy(&header[..]).unwrap_err().to_string().contains("not N³ bytes"));
    }
}
