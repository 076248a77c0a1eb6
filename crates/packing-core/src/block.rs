//! Blocks: lattices of sphere centres, their size and orientation draws (SPEC R2–R5).
//!
//! A block of shape `nx × ny × nz` has its sphere centres at `p0 + R · (i r, j r, k r)`,
//! `0 ≤ i < nx` etc., wrapped into the domain, with `R = Ry(θy) · Rx(θx) · Rz(θz)` (rotation
//! about z first, then x, then y, about fixed world axes through the first sphere). Each
//! sphere stands for an axis-aligned cube of side `2r` (R5).

use crate::domain::PeriodicBox;
use crate::params::SmallDraw;
use crate::powder::{AngleRanges, SizeClass};
use crate::random::{self, Stream};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Sphere counts along the block's own axes (R2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct BlockShape {
    /// `(nx, ny, nz)`, each at least 1.
    pub n: [u32; 3],
}

impl BlockShape {
    /// Number of spheres `nx ny nz`.
    pub fn sphere_count(&self) -> usize {
        self.n.iter().map(|&k| k as usize).product()
    }

    /// Side lengths `l = (n + 1) r` (R2).
    pub fn sides(&self, r: f64) -> [f64; 3] {
        self.n.map(|k| f64::from(k + 1) * r)
    }

    /// Volume of the block's cube union when it is axis-aligned: `Π (n + 1) r`.
    pub fn aligned_volume(&self, r: f64) -> f64 {
        self.sides(r).iter().product()
    }

    /// Size draw of R3 from drawn normals: per axis `n = floor(X)`,
    /// `X ~ Normal((<l> - r) / r, σ²)`; a draw `n < 1` is clamped to 1 or drawn again, as
    /// `rule` says. The engines draw from the equivalent [`crate::sizes::SizeTable`]; this is
    /// its check.
    pub fn draw(rng: &mut Stream, class: &SizeClass, r: f64, sigma2: f64, rule: SmallDraw) -> Self {
        let sd = sigma2.sqrt();
        let n = class.mean_sides.map(|l| {
            let mean = (l - r) / r;
            loop {
                let x = (mean + sd * random::standard_normal(rng)).floor();
                if x >= 1.0 {
                    // Far tails cannot exceed u32 for any valid class (mean < L / r).
                    break x.min(f64::from(u32::MAX)) as u32;
                }
                if rule == SmallDraw::Clamp {
                    break 1;
                }
            }
        });
        BlockShape { n }
    }
}

/// Rotation angles in radians (R4).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Orientation {
    /// Rotation about the world x axis (applied second).
    pub theta_x: f64,
    /// Rotation about the world y axis (applied last).
    pub theta_y: f64,
    /// Rotation about the world z axis (applied first).
    pub theta_z: f64,
}

impl Orientation {
    /// Angle draw of R4: `θz, θx, θy` uniform in their ranges, drawn in that order.
    pub fn draw(rng: &mut Stream, ranges: &AngleRanges) -> Self {
        let theta_z = random::symmetric(rng, ranges.theta_z);
        let theta_x = random::symmetric(rng, ranges.theta_x);
        let theta_y = random::symmetric(rng, ranges.theta_y);
        Orientation { theta_x, theta_y, theta_z }
    }

    /// Whether the block is axis-aligned (all angles zero).
    pub fn is_identity(&self) -> bool {
        self.theta_x == 0.0 && self.theta_y == 0.0 && self.theta_z == 0.0
    }

    /// The rotation `R = Ry(θy) · Rx(θx) · Rz(θz)` (R4), with `libm` trigonometry so the
    /// result is the same on every platform.
    pub fn matrix(&self) -> Matrix3<f64> {
        let (sx, cx) = libm::sincos(self.theta_x);
        let (sy, cy) = libm::sincos(self.theta_y);
        let (sz, cz) = libm::sincos(self.theta_z);
        #[rustfmt::skip]
        let rz = Matrix3::new(cz, -sz, 0.0,
                              sz,  cz, 0.0,
                              0.0, 0.0, 1.0);
        #[rustfmt::skip]
        let rx = Matrix3::new(1.0, 0.0, 0.0,
                              0.0, cx, -sx,
                              0.0, sx,  cx);
        #[rustfmt::skip]
        let ry = Matrix3::new( cy, 0.0, sy,
                              0.0, 1.0, 0.0,
                              -sy, 0.0, cy);
        ry * rx * rz
    }

    /// The orientation vector `u = R · (1, 0, 0)` (R4).
    pub fn axis_u(&self) -> [f64; 3] {
        let u = self.matrix() * Vector3::new(1.0, 0.0, 0.0);
        [u.x, u.y, u.z]
    }
}

/// A placed (or trial) block (R2–R4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Block {
    /// 0-based index of its size class in the powder.
    pub class: u32,
    /// Sphere counts.
    pub shape: BlockShape,
    /// Rotation angles.
    pub orientation: Orientation,
    /// The first sphere's centre `p0`, wrapped into the domain.
    pub origin: [f64; 3],
}

/// A bound on `|approximate offset − offset| / ((i + j + k) r)` per coordinate for
/// [`LatticeAxes::approximate`] (see there; with a margin of about 8 over the derivation).
pub const APPROX_AXES_ERROR: f64 = 1e-11;

/// The scaled lattice axes `r R e_x, r R e_y, r R e_z` of a block: sphere `(i, j, k)` sits at
/// `p0 + i a + j b + k c` (R4). Aligned blocks skip the trigonometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeAxes(pub [[f64; 3]; 3]);

impl LatticeAxes {
    /// The axes of an orientation for spacing `r`: the columns of `r R`, `R = Ry Rx Rz`,
    /// written out (the same products as [`Orientation::matrix`], without the matrix
    /// library's general multiplication).
    pub fn new(orientation: &Orientation, r: f64) -> Self {
        if orientation.is_identity() {
            return LatticeAxes([[r, 0.0, 0.0], [0.0, r, 0.0], [0.0, 0.0, r]]);
        }
        let (sx, cx) = libm::sincos(orientation.theta_x);
        let (sy, cy) = libm::sincos(orientation.theta_y);
        let (sz, cz) = libm::sincos(orientation.theta_z);
        // Rx Rz = [[cz, -sz, 0], [cx sz, cx cz, -sx], [sx sz, sx cz, cx]]; then Ry on the left.
        let col = |a: f64, b: f64, c: f64| [r * (cy * a + sy * c), r * b, r * (cy * c - sy * a)];
        LatticeAxes([col(cz, cx * sz, sx * sz), col(-sz, cx * cz, sx * cz), col(0.0, -sx, cx)])
    }

    /// [`LatticeAxes::new`] with the sines and cosines from Taylor polynomials instead of
    /// `libm`, for prefilters that allow for the difference ([`APPROX_AXES_ERROR`]); `None`
    /// when an angle exceeds `π/4`, where the bound is not established.
    ///
    /// With `|θ| <= π/4` the truncation errors are at most `|θ|^15 / 15! < 2.3e-14` (sine,
    /// to `θ^13`) and `|θ|^14 / 14! < 4e-13` (cosine, to `θ^12`); for `|θ| <= 1/8` the
    /// polynomials stop at `θ^7` and `θ^8`, with errors below `|θ|^9 / 9! < 2.1e-14` and
    /// `|θ|^10 / 10! < 2.6e-16`, inside the same bounds. `libm`'s values are within
    /// an ulp of the true ones. An entry of `R` is a product of at most three such factors
    /// (each at most 1), so it differs from the exact axes' entry by less than
    /// `3 · 4e-13 + 1e-15 < 1.3e-12`, and an offset `i a + j b + k c` by less than
    /// `(i + j + k) r · 1.3e-12` per coordinate (a bound, not a measurement: see the test).
    pub fn approximate(orientation: &Orientation, r: f64) -> Option<Self> {
        let q = std::f64::consts::FRAC_PI_4;
        let angles = [orientation.theta_x, orientation.theta_y, orientation.theta_z];
        if angles.iter().any(|a| a.abs() > q) {
            return None;
        }
        // Taylor coefficients ±1/k! (rounded: 1e-16 relative, far inside the bound), by Horner.
        const S: [f64; 6] = [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0, -1.0 / 39_916_800.0, 1.0 / 6_227_020_800.0];
        const C: [f64; 6] = [-0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40_320.0, -1.0 / 3_628_800.0, 1.0 / 479_001_600.0];
        // Up to |θ| = 1/8 (the tilts θx, θy of cases III to VI, at most π/36) the polynomials
        // stop at θ^7 and θ^8 (see the bounds above).
        let sc = |t: f64| {
            let z = t * t;
            let (ps, pc) = if t.abs() <= 0.125 {
                (S[0] + z * (S[1] + z * S[2]), C[0] + z * (C[1] + z * (C[2] + z * C[3])))
            } else {
                (
                    S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])))),
                    C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))),
                )
            };
            (t + t * z * ps, 1.0 + z * pc)
        };
        let (sx, cx) = sc(angles[0]);
        let (sy, cy) = sc(angles[1]);
        let (sz, cz) = sc(angles[2]);
        let col = |a: f64, b: f64, c: f64| [r * (cy * a + sy * c), r * b, r * (cy * c - sy * a)];
        Some(LatticeAxes([col(cz, cx * sz, sx * sz), col(-sz, cx * cz, sx * cz), col(0.0, -sx, cx)]))
    }

    /// The offset `R · (i r, j r, k r)` of sphere `(i, j, k)` from the first sphere.
    #[inline]
    pub fn offset(&self, i: u32, j: u32, k: u32) -> [f64; 3] {
        let [a, b, c] = &self.0;
        let (i, j, k) = (f64::from(i), f64::from(j), f64::from(k));
        [0, 1, 2].map(|d| i * a[d] + j * b[d] + k * c[d])
    }
}

/// The lattice offsets `R · (i r, j r, k r)` of a shape and orientation, in the order
/// `i` fastest, then `j`, then `k`: the block's sphere order everywhere in the crate.
pub fn lattice_offsets(shape: &BlockShape, orientation: &Orientation, r: f64, out: &mut Vec<[f64; 3]>) {
    out.clear();
    let axes = LatticeAxes::new(orientation, r);
    let [nx, ny, nz] = shape.n;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                out.push(axes.offset(i, j, k));
            }
        }
    }
}

impl Block {
    /// The wrapped sphere centres (R4), in lattice order.
    pub fn sphere_centres(&self, r: f64, domain: &PeriodicBox) -> Vec<[f64; 3]> {
        let mut off = Vec::with_capacity(self.shape.sphere_count());
        lattice_offsets(&self.shape, &self.orientation, r, &mut off);
        off.iter().map(|o| domain.wrap3([self.origin[0] + o[0], self.origin[1] + o[1], self.origin[2] + o[2]])).collect()
    }

    /// The centre of mass: the mean of the unwrapped sphere centres, then wrapped (R4).
    pub fn centre_of_mass(&self, r: f64, domain: &PeriodicBox) -> [f64; 3] {
        // The mean of a lattice is its midpoint: p0 + R · ((n - 1) r / 2).
        let half = Vector3::new(f64::from(self.shape.n[0] - 1), f64::from(self.shape.n[1] - 1), f64::from(self.shape.n[2] - 1))
            * (0.5 * r);
        let c = self.orientation.matrix() * half;
        domain.wrap3([self.origin[0] + c.x, self.origin[1] + c.y, self.origin[2] + c.z])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn approximate_axes_stay_within_their_bound() {
        let mut rng = random::stream(17);
        // All angles up to π/4, then all within the short polynomials' branch (up to 1/8),
        // each with a share at the edge; the worst entry error of each part.
        let mut worst = [0.0f64; 2];
        for (q, t) in (0..400_000).map(|t| (if t < 200_000 { std::f64::consts::FRAC_PI_4 } else { 0.125 }, t)) {
            let edge = |a: f64| if t % 7 == 0 { a.signum() * q } else { a };
            let o = Orientation {
                theta_x: edge(random::symmetric(&mut rng, q)),
                theta_y: edge(random::symmetric(&mut rng, q)),
                theta_z: edge(random::symmetric(&mut rng, q)),
            };
            let (exact, approx) = (LatticeAxes::new(&o, 1.0), LatticeAxes::approximate(&o, 1.0).unwrap());
            for c in 0..3 {
                for d in 0..3 {
                    let part = usize::from(q < 0.5);
                    worst[part] = worst[part].max((exact.0[c][d] - approx.0[c][d]).abs());
                }
            }
        }
        assert!(worst[0] < APPROX_AXES_ERROR / 8.0, "worst entry error {:e}", worst[0]);
        // The short branch's own bound: three factors with errors below 2.1e-14, plus
        // rounding (a dropped term would show as 1e-12 or more).
        assert!(worst[1] < 7e-14, "worst entry error with |θ| <= 1/8: {:e}", worst[1]);
        let wide = Orientation { theta_x: 0.0, theta_y: 0.0, theta_z: 0.8 };
        assert!(LatticeAxes::approximate(&wide, 1.0).is_none());
    }
    use std::f64::consts::FRAC_PI_2;

    fn close(a: [f64; 3], b: [f64; 3]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn rotation_order_is_z_then_x_then_y() {
        // Rz(90°) takes x to y; then Rx(90°) takes y to z; then Ry(90°) takes z to x.
        let o = Orientation { theta_x: FRAC_PI_2, theta_y: FRAC_PI_2, theta_z: FRAC_PI_2 };
        assert!(close(o.axis_u(), [1.0, 0.0, 0.0]), "{:?}", o.axis_u());
        // z alone: x -> y.
        let oz = Orientation { theta_z: FRAC_PI_2, ..Default::default() };
        assert!(close(oz.axis_u(), [0.0, 1.0, 0.0]));
        // z then x: x -> y -> z.
        let ozx = Orientation { theta_z: FRAC_PI_2, theta_x: FRAC_PI_2, ..Default::default() };
        assert!(close(ozx.axis_u(), [0.0, 0.0, 1.0]));
        // The other order (x first) would leave x on x after Rx, then Rz takes it to y.
        let m = ozx.matrix();
        let ey = m * Vector3::new(0.0, 1.0, 0.0);
        // y -> (Rz) -x -> (Rx) -x.
        assert!(close([ey.x, ey.y, ey.z], [-1.0, 0.0, 0.0]));
    }

    /// R4: each angle uniform on its whole range `[-a, a]`: over 30,000 draws the mean is 0 and
    /// the variance `a²/3`, each within 4 standard errors (`a/√(3n)` and `√(4a⁴/45n)`), and the
    /// largest `|θ|` comes within `a/1000` of `a` (missed with probability `e^-30`). (An audit's
    /// mutant drawing on `0.8 · [-a, a]` passed the bound `|θ| <= a` of every other test.)
    #[test]
    fn angles_are_uniform_on_their_whole_range() {
        let ranges = AngleRanges { theta_x: std::f64::consts::PI / 36.0, theta_y: 0.3, theta_z: std::f64::consts::FRAC_PI_4 };
        let mut rng = random::stream(23);
        let n = 30_000;
        let draws: Vec<Orientation> = (0..n).map(|_| Orientation::draw(&mut rng, &ranges)).collect();
        for (a, pick, name) in [
            (ranges.theta_x, (|o: &Orientation| o.theta_x) as fn(&Orientation) -> f64, "theta_x"),
            (ranges.theta_y, |o: &Orientation| o.theta_y, "theta_y"),
            (ranges.theta_z, |o: &Orientation| o.theta_z, "theta_z"),
        ] {
            let v: Vec<f64> = draws.iter().map(pick).collect();
            let nf = n as f64;
            let mean = v.iter().sum::<f64>() / nf;
            let var = v.iter().map(|x| x * x).sum::<f64>() / nf;
            let max = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert!(mean.abs() < 4.0 * a / (3.0 * nf).sqrt(), "{name}: mean {mean}");
            let se = (4.0 * a.powi(4) / (45.0 * nf)).sqrt();
            assert!((var - a * a / 3.0).abs() < 4.0 * se, "{name}: variance {var} against {}", a * a / 3.0);
            assert!(max <= a && max > a * (1.0 - 1e-3), "{name}: largest |θ| {max} of {a}");
        }
    }

    #[test]
    fn lattice_axes_are_the_matrix_columns() {
        let mut rng = random::stream(2);
        for _ in 0..100 {
            let o = Orientation::draw(&mut rng, &AngleRanges { theta_x: 1.0, theta_y: 2.0, theta_z: 3.0 });
            let m = o.matrix() * 0.02;
            let axes = LatticeAxes::new(&o, 0.02);
            for k in 0..3 {
                let c = [m[(0, k)], m[(1, k)], m[(2, k)]];
                assert!(close(axes.0[k], c), "{o:?} column {k}: {:?} vs {c:?}", axes.0[k]);
            }
        }
    }

    /// R4 for the tilted cases without a turn about z (III and IV): `θz = 0` does not make a
    /// block aligned, its lattice axes are still the columns of `r R`, and a tilt about x
    /// alone moves the `j` axis out of the xy plane by `r sin θx`. (A mutant taking every
    /// block with `θz = 0` as aligned passed every other unit test, whose draws all had
    /// `θz != 0`; only the packings integration tests' own geometry check caught it.)
    #[test]
    fn lattices_tilted_without_a_z_turn_are_rotated() {
        let r = 0.02;
        let tilt = std::f64::consts::PI / 36.0;
        let mut rng = random::stream(8);
        for ranges in
            [AngleRanges { theta_x: tilt, ..Default::default() }, AngleRanges { theta_x: tilt, theta_y: tilt, theta_z: 0.0 }]
        {
            for _ in 0..50 {
                let o = Orientation::draw(&mut rng, &ranges);
                assert!(o.theta_z == 0.0 && o.theta_x != 0.0, "{o:?}");
                let m = o.matrix() * r;
                let axes = LatticeAxes::new(&o, r);
                for k in 0..3 {
                    let c = [m[(0, k)], m[(1, k)], m[(2, k)]];
                    assert!(close(axes.0[k], c), "{o:?} column {k}: {:?} vs {c:?}", axes.0[k]);
                }
            }
        }
        let o = Orientation { theta_x: tilt, ..Default::default() };
        let j = LatticeAxes::new(&o, r).0[1];
        assert!(close(j, [0.0, r * tilt.cos(), r * tilt.sin()]), "the j axis tilted about x: {j:?}");
    }

    #[test]
    fn lattice_counts_and_extents() {
        let domain = PeriodicBox::new(1.0);
        let b =
            Block { class: 0, shape: BlockShape { n: [9, 8, 5] }, orientation: Orientation::default(), origin: [0.95, 0.1, 0.5] };
        let s = b.sphere_centres(0.02, &domain);
        assert_eq!(s.len(), 360);
        assert!(close(b.shape.sides(0.02), [0.2, 0.18, 0.12]));
        assert!(s.iter().all(|p| p.iter().all(|&x| (0.0..1.0).contains(&x))));
        // The last sphere is (8 r, 7 r, 4 r) from the first, wrapped across x = 1.
        let last = s[359];
        assert!(close(last, [0.95 + 0.16 - 1.0, 0.1 + 0.14, 0.5 + 0.08]), "{last:?}");
        let com = b.centre_of_mass(0.02, &domain);
        assert!(close(com, [0.95 + 0.08 - 1.0, 0.1 + 0.07, 0.5 + 0.04]), "{com:?}");
    }

    #[test]
    fn size_draw_mean_matches_the_gaussian() {
        // E[floor(X)] for X ~ N(mu, s²) with mu = 9 integer is mu - 1/2 by symmetry.
        let mut rng = random::stream(11);
        let class = SizeClass { mean_sides: [0.2, 0.2, 0.12] };
        let n = 20_000;
        let mut sum = [0.0; 3];
        let mut sq = [0.0; 3];
        for _ in 0..n {
            let s = BlockShape::draw(&mut rng, &class, 0.02, 0.3, SmallDraw::Clamp);
            for a in 0..3 {
                let v = f64::from(s.n[a]);
                sum[a] += v;
                sq[a] += v * v;
            }
        }
        for (a, expected) in [(0, 8.5), (1, 8.5), (2, 4.5)] {
            let mean = sum[a] / n as f64;
            let var = sq[a] / n as f64 - mean * mean;
            let sem = (var / n as f64).sqrt();
            assert!((mean - expected).abs() < 4.0 * sem, "axis {a}: {mean} vs {expected} (sem {sem})");
        }
    }

    #[test]
    fn small_draw_clamps_or_redraws() {
        // Mean n = 1 (l = 2r): about half the raw draws are below 1.
        let class = SizeClass { mean_sides: [0.04, 0.04, 0.04] };
        let mut rng = random::stream(5);
        let clamp: Vec<_> = (0..40_000).map(|_| BlockShape::draw(&mut rng, &class, 0.02, 0.3, SmallDraw::Clamp)).collect();
        let redraw: Vec<_> = (0..40_000).map(|_| BlockShape::draw(&mut rng, &class, 0.02, 0.3, SmallDraw::Redraw)).collect();
        let stats = |v: &[BlockShape]| {
            let n = v.len() as f64;
            let m = v.iter().map(|s| f64::from(s.n[0])).sum::<f64>() / n;
            let var = v.iter().map(|s| (f64::from(s.n[0]) - m).powi(2)).sum::<f64>() / (n - 1.0);
            (m, (var / n).sqrt())
        };
        assert!(clamp.iter().chain(&redraw).all(|s| s.n.iter().all(|&k| k >= 1)));
        // The expected means from the Gaussian X ~ N(1, 0.3), n = floor(X): clamping puts
        // all of X < 2 at n = 1; redrawing keeps X >= 1 only, P(X >= 1) = 1/2.
        let phi = |x: f64| 0.5 * (1.0 + libm::erf((x - 1.0) / (2.0 * 0.3f64).sqrt()));
        let above = |k: u32| f64::from(k) * (phi(f64::from(k) + 1.0) - phi(f64::from(k)));
        let clamp_mean = phi(2.0) + (2..20).map(above).sum::<f64>();
        let redraw_mean = (1..20).map(above).sum::<f64>() / 0.5;
        for ((m, se), want, rule) in [(stats(&clamp), clamp_mean, "clamp"), (stats(&redraw), redraw_mean, "redraw")] {
            assert!((m - want).abs() < 4.0 * se, "{rule}: mean n {m} ± {se}, expected {want}");
        }
        assert!(redraw_mean > clamp_mean + 0.02, "redraw gives larger blocks: {redraw_mean} vs {clamp_mean}");
    }
}
