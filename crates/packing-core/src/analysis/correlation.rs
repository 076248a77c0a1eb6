//! Orientational correlation functions `g_z, g_x, g_y, g_u`, SPEC R15.
//!
//! As the RDF among all blocks (R13), but each pair in a shell counts with the Lorentzian
//! weight
//!
//! ```text
//! w(Δ) = (Γ/2)² / (Δ² + (Γ/2)²),     Γ = 1e-4 (the paper's),
//! ```
//!
//! of `Δ = θ(i) − θ(j)` for `g_z, g_x, g_y` (radians, no periodic wrap: the angles lie in
//! `[−π/4, π/4]`), and of the angle `α` between the orientation vectors `u` (R4) for `g_u`.
//! The pass takes `α` from the chord `|u_i − u_j| = 2 sin(α/2)` up to 77° (Cephes' `asin`
//! rational form, no square root or division; the differences of nearly equal components
//! are exact, so its weight stays within a few ulp of the true one at the paper's `Γ`, down
//! to the floor that the vectors' norms set, see `u_weight_fraction_chord`), and beyond from
//! `atan2(|u_i × u_j|, u_i · u_j)` (the `atan` a branch-free rational approximation within a
//! few ulp of `libm`'s; its cross product cancels for nearly parallel vectors, which that
//! range excludes). [`angle_between`] is the `atan2` form for every angle. The weight is 1
//! for equal angles, so a set of identically oriented blocks has `g_z = g_x = g_y = g_u = g`.
//! The normalisation is that of `g`: `g_k(r) = V Σ_pairs w / (P V_shell)` with
//! `P = B (B − 1) / 2`.
//!
//! The mean of each function over the shells (the paper's red line) is the plain arithmetic
//! mean over all shells up to `L/2` (or the shorter `r_max`), the narrower last shell included.
//!
//! The paper omits the small blocks of bimodal1: [`Correlation::of`] takes an optional class
//! to restrict the blocks to; the pure [`Correlation::compute`] takes whatever blocks it is
//! given.

use super::pair_functions::{pair_sums, PairSums};
use super::rdf::normalise;
use super::shells::Shells;
use super::NEVER;
use crate::block::Orientation;
use crate::domain::PeriodicBox;
use crate::rsa::Packing;
use serde::{Deserialize, Serialize};
use std::sync::atomic::AtomicBool;

/// The paper's Lorentzian width `Γ = 1e-4` (radians).
pub const PAPER_LORENTZ_WIDTH: f64 = 1e-4;

/// The Lorentzian weight `(Γ/2)² / (Δ² + (Γ/2)²)` of an angle difference `delta`.
#[inline]
pub fn lorentz_weight(delta: f64, width: f64) -> f64 {
    lorentz_weight_h2(delta, 0.25 * width * width)
}

/// [`lorentz_weight`] with `h2 = (Γ/2)²` computed once.
#[inline(always)]
fn lorentz_weight_h2(delta: f64, h2: f64) -> f64 {
    h2 / (delta * delta + h2)
}

/// The angle between two unit vectors, in `[0, π]`: `atan2(|u × v|, u · v)`. For a small
/// angle `α` the cross product cancels, which costs a relative error of about `ε / α`; the
/// R15 pass takes such angles from the chord instead.
#[inline(always)]
pub fn angle_between(u: [f64; 3], v: [f64; 3]) -> f64 {
    let c = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let cross = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let a = atan_nonneg(cross / dot.abs());
    if dot < 0.0 {
        std::f64::consts::PI - a
    } else {
        a
    }
}

/// The Lorentzian weight of the angle between `u` and `v` as the R15 pass computes it
/// ([`u_weight_fraction_either`]), as one quotient.
#[cfg(test)]
#[inline(always)]
fn u_weight(u: [f64; 3], v: [f64; 3], h2: f64) -> f64 {
    let (num, den) = u_weight_fraction_either(u, v, h2);
    num / den
}

/// The fraction of the R15 pass for `u`: [`u_weight_fraction_chord`] up to `CHORD_LIMIT`,
/// [`u_weight_fraction`] beyond, as the pass chooses them (one pair at a time).
#[cfg(test)]
pub(crate) fn u_weight_fraction_either(u: [f64; 3], v: [f64; 3], h2: f64) -> (f64, f64) {
    let (num, den, d2) = u_weight_fraction_chord(u, v, h2);
    if d2 > CHORD_LIMIT {
        u_weight_fraction(u, v, h2)
    } else {
        (num, den)
    }
}

/// The largest squared chord `|u − v|²` that [`u_weight_fraction_chord`] takes: `(2 · 0.625)²`,
/// the end of the Cephes `asin` rational form (angles up to `2 asin(0.625) ≈ 77.4°`).
pub(crate) const CHORD_LIMIT: f64 = 1.5625;

/// The Cephes `asin` rational approximation's numerator coefficients, as published.
#[allow(clippy::excessive_precision)]
const ASIN_P: [f64; 6] = [
    4.253011369004428248960e-3,
    -6.019598008014123785661e-1,
    5.444622390564711410273e0,
    -1.626247967210700244449e1,
    1.956261983317594739197e1,
    -8.198089802484824371615e0,
];
/// Its denominator coefficients (the leading one is 1).
#[allow(clippy::excessive_precision)]
const ASIN_Q: [f64; 5] = [
    -1.474091372988853791896e1,
    7.049610280856842141659e1,
    -1.471791292232726029859e2,
    1.395105614657485689735e2,
    -4.918853881490881290097e1,
];

/// The numerator and denominator of the Lorentzian weight of the angle `α` between the unit
/// vectors `u` and `v`, as [`u_weight_fraction`], from the chord `d² = |u − v|²` without a
/// square root or a division, and `d²` itself: valid for `d² <= CHORD_LIMIT`, where the
/// caller keeps it (and takes [`u_weight_fraction`] beyond).
///
/// `α = 2 asin(y)` with `y = d/2`, and Cephes' `asin(y) = y + y z P(z)/Q(z)`, `z = y² = d²/4`
/// (for `y <= 0.625`), so `α² = d² ((Q + z P) / Q)²` and
/// `w = h² Q² / (d² (Q + z P)² + h² Q²)`. Unit vectors whose norms are `1 + δ` change `α²`
/// relatively by about `δ`, and their mismatch adds `(|u| − |v|)² ~ δ²` to `d²`: a floor that
/// changes `w` relatively by about `δ² / h²`, nothing at the paper's `h² = 2.5e-9` (`δ ~ 1e-16`),
/// but 5e-12 at `h² = 1e-20` (a review's probe; the cross-product form was worse there, as
/// everywhere below 77°). Tested against Kahan's angle within 16 ulp (3 seen).
#[allow(clippy::excessive_precision)]
#[inline(always)]
pub(crate) fn u_weight_fraction_chord(u: [f64; 3], v: [f64; 3], h2: f64) -> (f64, f64, f64) {
    let (a, b, c) = (u[0] - v[0], u[1] - v[1], u[2] - v[2]);
    let d2 = a * a + b * b + c * c;
    let z = 0.25 * d2;
    let p = ((((ASIN_P[0] * z + ASIN_P[1]) * z + ASIN_P[2]) * z + ASIN_P[3]) * z + ASIN_P[4]) * z + ASIN_P[5];
    let q = ((((z + ASIN_Q[0]) * z + ASIN_Q[1]) * z + ASIN_Q[2]) * z + ASIN_Q[3]) * z + ASIN_Q[4];
    let s = q + z * p;
    let hq = h2 * (q * q);
    (hq, d2 * (s * s) + hq, d2)
}

/// The four R15 weights `[w_z, w_x, w_y, w_u]` of a pair with angle differences `dz, dx,
/// dy` and the fraction `hq / eu` for `u` ([`u_weight_fraction_chord`] or
/// [`u_weight_fraction`]), with one division for the four Lorentzians instead of four.
///
/// With `e_c = Δ_c² + h²`, each weight is its numerator (`h²`, or `hq`) times the product of
/// the three other denominators times `1 / (e_z e_x e_y e_u)`. Every `e_c` lies in
/// `[h², Δ_c² + h²]` and `e_u` in `[h² q², ((π q)² + h² q²)]` with `13 < q < 600` (the chord
/// form's `Q` from 13.3 to 49.2 up to 77°, the `atan` form's `q` from 190 to 600 beyond), so the
/// product stays far from underflow and overflow when `h²` is in `[1e-70, 1e20]` and the
/// angles below `1e10` radians in magnitude ([`shared_reciprocal_is_safe`]); otherwise
/// (`shared` false) the four quotients are taken directly. Rounding: a weight takes up to
/// seven roundings against the direct quotient's one, so the two differ relatively by less
/// than about `8ε` (tested against the direct quotients within `8ε`).
#[inline(always)]
pub(crate) fn pair_weights(dz: f64, dx: f64, dy: f64, hq: f64, eu: f64, h2: f64, shared: bool) -> [f64; 4] {
    let ez = dz * dz + h2;
    let ex = dx * dx + h2;
    let ey = dy * dy + h2;
    if !shared {
        return [h2 / ez, h2 / ex, h2 / ey, hq / eu];
    }
    let zx = ez * ex;
    let yu = ey * eu;
    let r = 1.0 / (zx * yu);
    let hr = h2 * r;
    [hr * (ex * yu), hr * (ez * yu), hr * (zx * eu), (hq * r) * (zx * ey)]
}

/// Whether [`pair_weights`] may share one reciprocal for `h2 = (Γ/2)²` and these angles.
pub(crate) fn shared_reciprocal_is_safe(h2: f64, angles: &[&[f64]]) -> bool {
    (1e-70..=1e20).contains(&h2) && angles.iter().all(|a| a.iter().all(|x| x.abs() <= 1e10))
}

/// The Cephes `atan` rational approximation's numerator coefficients, as published (beyond
/// f64 precision), shared by [`u_weight_fraction`] and [`atan_nonneg`].
#[allow(clippy::excessive_precision)]
const P: [f64; 5] = [
    -8.750608600031904122785e-1,
    -1.615753718733365076637e1,
    -7.500855792314704667340e1,
    -1.228866684490136173410e2,
    -6.485021904942025371773e1,
];
/// Its denominator coefficients (the leading one is 1).
#[allow(clippy::excessive_precision)]
const Q: [f64; 5] = [
    2.485846490142306297962e1,
    1.650270098316988542046e2,
    4.328810604912902668951e2,
    4.853903996359136964868e2,
    1.945506571482613964425e2,
];

/// The numerator `h² q²` and denominator `(α q)² + h² q²` of the Lorentzian weight of the
/// angle `α = atan2(|u × v|, u · v)` between `u` and `v` (`q` is the Cephes `atan`
/// denominator), for the angles beyond the chord form's range.
///
/// [`lorentz_weight_h2`] of [`angle_between`]`(u, v)` with two divisions instead of five:
/// the argument of the `atan` is reduced straight from the cross and dot products (the
/// octant by `lo = min(c, |d|)` and `hi = max(c, |d|)`, then `t = lo/hi` or
/// `(lo − hi)/(lo + hi)`, by masks and sign flips), and the last two divisions (the Cephes
/// `p/q` and the Lorentzian) are merged: with `α = (a q + t z p)/q`,
/// `w = h² q² / ((a q + t z p)² + h² q²)`. Rounding differs from the two-step form by a few
/// ulp of `α` (no cancellation: `q > 190`, and `t z p / q` is at most a tenth of `t`), which
/// changes `w` by at most about twice that relatively (tested against Kahan's angle).
#[allow(clippy::excessive_precision)]
#[inline(always)]
pub(crate) fn u_weight_fraction(u: [f64; 3], v: [f64; 3], h2: f64) -> (f64, f64) {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    let c = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let cross = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let e = dot.abs();
    // The octant: atan2(cross, e) = atan(lo / hi), or π/2 minus it when cross > e, with
    // lo / hi in [0, 1] (min and max, single instructions); then, above 0.66, the reduction
    // atan(x) = π/4 + atan((x − 1) / (x + 1)) by masks, t in (−0.21, 0.66].
    let swap = e < cross;
    let lo = if e < cross { e } else { cross };
    let hi = if e < cross { cross } else { e };
    let mid = lo > 0.66 * hi;
    let t = (lo - keep(mid, hi)) / (hi + keep(mid, lo));
    let z = t * t;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    // α = A ± (y + t + t z p / q): A = 0, π/2 (swapped) or π (dot negative, not swapped);
    // the sign is − when exactly one of swapped and negative holds.
    let negative = dot < 0.0;
    let flip = negative != swap;
    let a = select(swap, FRAC_PI_2, keep(negative, PI));
    let y = keep(mid, FRAC_PI_4);
    let aq = (a + negate_if(flip, y + t)) * q + negate_if(flip, t * (z * p));
    let hq = h2 * (q * q);
    (hq, aq * aq + hq)
}

/// `if c { x } else { 0.0 }` as a bit mask (no branch).
#[inline(always)]
fn keep(c: bool, x: f64) -> f64 {
    f64::from_bits(x.to_bits() & u64::from(c).wrapping_neg())
}

/// `if c { -x } else { x }` by the sign bit (no branch).
#[inline(always)]
fn negate_if(c: bool, x: f64) -> f64 {
    f64::from_bits(x.to_bits() ^ (u64::from(c) << 63))
}

/// `if c { a } else { b }` as bit operations (no branch).
#[inline(always)]
fn select(c: bool, a: f64, b: f64) -> f64 {
    let m = u64::from(c).wrapping_neg();
    f64::from_bits((a.to_bits() & m) | (b.to_bits() & !m))
}

/// `atan(x)` for `x >= 0` (including `+∞`), by the Cephes rational approximation (within a
/// few ulp of `libm::atan`, tested): plain arithmetic with selects instead of branches, so
/// that the R15 pair loop does not stall on mispredicted range reductions.
// The coefficients are Cephes' as published, beyond f64 precision.
#[allow(clippy::excessive_precision)]
#[inline(always)]
fn atan_nonneg(x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    const MOREBITS: f64 = 6.123233995736765886130e-17;
    let big = x > 2.414_213_562_373_095_048_80; // tan(3π/8)
    let mid = x > 0.66;
    let (num, den) = if big {
        (-1.0, x)
    } else if mid {
        (x - 1.0, x + 1.0)
    } else {
        (x, 1.0)
    };
    let (y0, extra) = if big {
        (FRAC_PI_2, MOREBITS)
    } else if mid {
        (FRAC_PI_4, 0.5 * MOREBITS)
    } else {
        (0.0, 0.0)
    };
    let t = num / den;
    let z = t * t;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    y0 + ((t * (z * p / q) + t) + extra)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::{stream, unit};
    use std::f64::consts::PI;

    #[test]
    fn fast_atan_matches_libm() {
        let mut rng = stream(9);
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            // Log-uniform over 1e-12 .. 1e12, plus the range-reduction edges.
            let x = match k {
                0 => 0.0,
                1 => 0.66,
                2 => 2.414_213_562_373_095,
                _ => 10f64.powf(24.0 * unit(&mut rng) - 12.0),
            };
            let (a, b) = (atan_nonneg(x), libm::atan(x));
            let err = (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
            worst = worst.max(if b == 0.0 { a.abs() } else { err });
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst relative error {worst:e}");
        assert_eq!(atan_nonneg(f64::INFINITY), std::f64::consts::FRAC_PI_2);
    }

    /// The angle between two vectors by Kahan's `2 atan2(|u − v|, |u + v|)` with `libm`: the
    /// differences of nearly equal components are exact, so unlike `atan2(|u × v|, u · v)`,
    /// whose cross product cancels, it stays within a few ulp of the true angle of the
    /// vectors as given down to the smallest angles.
    fn kahan_angle(u: [f64; 3], v: [f64; 3]) -> f64 {
        let norm = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        2.0 * libm::atan2(norm([u[0] - v[0], u[1] - v[1], u[2] - v[2]]), norm([u[0] + v[0], u[1] + v[1], u[2] + v[2]]))
    }

    /// The chord form and the cross-product form differ by up to about `ε / α` relatively
    /// near `α ~ Γ/2`, where the cross product cancels: against Kahan's angle the chord form
    /// is within 16 ulp (measured: 3) and the cross-product form is not (measured: 1.2e-12,
    /// about 5,000 ulp), so the chord form is the more accurate of the two where it applies.
    #[test]
    fn the_chord_form_is_the_accurate_one_for_small_angles() {
        let mut rng = stream(14);
        let h2 = 0.25 * PAPER_LORENTZ_WIDTH * PAPER_LORENTZ_WIDTH;
        let (mut chord, mut cross) = (0.0f64, 0.0f64);
        for _ in 0..20_000 {
            let o = Orientation { theta_x: unit(&mut rng) - 0.5, theta_y: unit(&mut rng) - 0.5, theta_z: unit(&mut rng) };
            let mut p = o;
            p.theta_z += 10f64.powf(-6.0 + 2.0 * unit(&mut rng));
            let (u, v) = (o.axis_u(), p.axis_u());
            let exact = lorentz_weight_h2(kahan_angle(u, v), h2);
            let (num, den, d2) = u_weight_fraction_chord(u, v, h2);
            assert!(d2 <= CHORD_LIMIT);
            let (a, b) = u_weight_fraction(u, v, h2);
            chord = chord.max((num / den - exact).abs() / exact);
            cross = cross.max((a / b - exact).abs() / exact);
        }
        assert!(chord < 16.0 * f64::EPSILON, "chord form: {chord:e}");
        assert!(cross > chord, "cross-product form {cross:e}, chord form {chord:e}");
    }

    /// The weight of `u` as the pass computes it (the chord form up to 77°, the merged
    /// cross-product form beyond) against the two-step one of Kahan's angle, relatively, over
    /// angles from 0 to π (nearly parallel and antiparallel vectors, the reduction edges,
    /// random): within 16 ulp (about 6 seen).
    #[test]
    fn merged_u_weight_matches_the_two_step_one() {
        let mut rng = stream(12);
        let h2 = 0.25 * PAPER_LORENTZ_WIDTH * PAPER_LORENTZ_WIDTH;
        let mut worst = 0.0f64;
        for k in 0..200_000 {
            let u = Orientation {
                theta_x: 3.0 * unit(&mut rng) - 1.5,
                theta_y: 3.0 * unit(&mut rng) - 1.5,
                theta_z: 6.0 * unit(&mut rng) - 3.0,
            }
            .axis_u();
            // A rotation of u by an angle log-uniform in [1e-9, π] (or about the edges).
            // Edges of the reduction: tan(a) = 0.66, 1 (the octant), 1 / 0.66, tan(3π/8).
            let edge = |x: f64, rng: &mut _| x.atan() + 1e-6 * (unit(rng) - 0.5);
            let a = match k % 6 {
                0 => 10f64.powf(-9.0 + 9.5 * unit(&mut rng)).min(PI),
                1 => edge(0.66, &mut rng),
                2 => edge(2.414_213_562_373_095, &mut rng),
                3 => edge(1.0, &mut rng),
                4 => edge(1.0 / 0.66, &mut rng),
                _ => PI * unit(&mut rng),
            };
            let a = if k % 12 >= 6 { PI - a } else { a };
            let o = Orientation { theta_z: a, ..Default::default() };
            // v: u rotated by `a` in the plane of u and a perpendicular vector.
            let p = o.axis_u();
            let w = [u[1] * 0.3 - u[2] * 0.7, u[2] * 0.2 - u[0] * 0.3, u[0] * 0.7 - u[1] * 0.2];
            let nw = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
            let w = w.map(|x| x / nw);
            let v = [0, 1, 2].map(|c| p[0] * u[c] + p[1] * w[c]);
            let (fast, exact) = (u_weight(u, v, h2), lorentz_weight_h2(kahan_angle(u, v), h2));
            worst = worst.max((fast - exact).abs() / exact);
        }
        assert!(worst < 16.0 * f64::EPSILON, "worst relative error {worst:e}");
        let x = [1.0, 0.0, 0.0];
        assert_eq!(u_weight(x, x, h2), 1.0);
        for (v, a) in [([0.0, 1.0, 0.0], std::f64::consts::FRAC_PI_2), ([-1.0, 0.0, 0.0], PI)] {
            let (fast, exact) = (u_weight(x, v, h2), lorentz_weight_h2(a, h2));
            assert!((fast - exact).abs() <= 4.0 * f64::EPSILON * exact, "{fast:e} vs {exact:e}");
        }
    }

    /// The four weights with one shared reciprocal against the four direct quotients, over
    /// angle differences from 0 (the Lorentzian's top) to far tails, and angles of `u` from 0
    /// to π; then the fallback is the direct form exactly.
    #[test]
    fn shared_reciprocal_weights_match_the_direct_quotients() {
        let mut rng = stream(13);
        let h2 = 0.25 * PAPER_LORENTZ_WIDTH * PAPER_LORENTZ_WIDTH;
        let mut worst = 0.0f64;
        let delta = |rng: &mut _| match (unit(rng) * 4.0) as u32 {
            0 => 0.0,
            1 => 10f64.powf(-12.0 + 11.0 * unit(rng)),
            2 => -10f64.powf(-6.0 + 6.5 * unit(rng)),
            _ => 2.0 * PI * (unit(rng) - 0.5),
        };
        for _ in 0..200_000 {
            let o = |rng: &mut _| Orientation {
                theta_x: 3.0 * unit(rng) - 1.5,
                theta_y: 3.0 * unit(rng) - 1.5,
                theta_z: 6.0 * unit(rng) - 3.0,
            };
            let u = o(&mut rng).axis_u();
            let v = if unit(&mut rng) < 0.3 { u } else { o(&mut rng).axis_u() };
            let (dz, dx, dy) = (delta(&mut rng), delta(&mut rng), delta(&mut rng));
            let (hq, eu) = u_weight_fraction_either(u, v, h2);
            let fast = pair_weights(dz, dx, dy, hq, eu, h2, true);
            let direct = [lorentz_weight_h2(dz, h2), lorentz_weight_h2(dx, h2), lorentz_weight_h2(dy, h2), u_weight(u, v, h2)];
            for c in 0..4 {
                worst = worst.max((fast[c] - direct[c]).abs() / direct[c]);
            }
            assert_eq!(pair_weights(dz, dx, dy, hq, eu, h2, false), direct);
        }
        assert!(worst < 8.0 * f64::EPSILON, "worst relative difference {worst:e}");
        assert!(shared_reciprocal_is_safe(h2, &[&[0.0, -PI, 1e10]]));
        assert!(!shared_reciprocal_is_safe(1e-80, &[]) && !shared_reciprocal_is_safe(h2, &[&[2e10]]));
    }

    #[test]
    fn angle_between_matches_libm_atan2() {
        let mut rng = stream(10);
        for _ in 0..20_000 {
            let o = |rng: &mut _| Orientation {
                theta_x: 3.0 * unit(rng) - 1.5,
                theta_y: 3.0 * unit(rng) - 1.5,
                theta_z: 6.0 * unit(rng) - 3.0,
            };
            let (u, v) = (o(&mut rng).axis_u(), o(&mut rng).axis_u());
            let c = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
            let cross = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
            let dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
            let (a, b) = (angle_between(u, v), libm::atan2(cross, dot));
            assert!((a - b).abs() <= 4.0 * f64::EPSILON * b.max(1e-300), "{a} vs {b}");
        }
        assert_eq!(angle_between([1.0, 0.0, 0.0], [1.0, 0.0, 0.0]), 0.0);
        assert_eq!(angle_between([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]), std::f64::consts::FRAC_PI_2);
        assert_eq!(angle_between([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]), std::f64::consts::PI);
    }
}

/// Orientational correlation functions of one set of blocks (R15).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Correlation {
    /// The shells.
    pub shells: Shells,
    /// The class the blocks were restricted to, if any.
    pub class: Option<u32>,
    /// The Lorentzian width `Γ` used.
    pub width: f64,
    /// Blocks `B` counted.
    pub blocks: usize,
    /// `g` of the same blocks (unweighted), per shell.
    pub g: Vec<f64>,
    /// `g_z` per shell.
    pub g_z: Vec<f64>,
    /// `g_x` per shell.
    pub g_x: Vec<f64>,
    /// `g_y` per shell.
    pub g_y: Vec<f64>,
    /// `g_u` per shell.
    pub g_u: Vec<f64>,
}

impl Correlation {
    /// The functions of blocks with centres of mass `centres` and orientations
    /// `orientations` (same length) in `domain`, shells of width `dr`, Lorentzian width
    /// `width`. `class` is only recorded.
    ///
    /// # Panics
    /// If `centres` and `orientations` differ in length.
    pub fn compute(
        centres: &[[f64; 3]],
        orientations: &[Orientation],
        domain: &PeriodicBox,
        dr: f64,
        width: f64,
        class: Option<u32>,
    ) -> Correlation {
        Correlation::compute_in(centres, orientations, domain, Shells::new(dr, domain.side()), width, class)
    }

    /// [`Correlation::compute`] in the given shells (up to their `r_max <= L/2`).
    ///
    /// # Panics
    /// If `centres` and `orientations` differ in length.
    pub fn compute_in(
        centres: &[[f64; 3]],
        orientations: &[Orientation],
        domain: &PeriodicBox,
        shells: Shells,
        width: f64,
        class: Option<u32>,
    ) -> Correlation {
        Correlation::compute_in_until(centres, orientations, domain, shells, width, class, &NEVER).expect("never stopped")
    }

    /// [`Correlation::compute_in`], or `None` once `stop` is set (looked at before each
    /// point's row).
    ///
    /// # Panics
    /// If `centres` and `orientations` differ in length.
    pub fn compute_in_until(
        centres: &[[f64; 3]],
        orientations: &[Orientation],
        domain: &PeriodicBox,
        shells: Shells,
        width: f64,
        class: Option<u32>,
        stop: &AtomicBool,
    ) -> Option<Correlation> {
        assert_eq!(centres.len(), orientations.len(), "one orientation per centre");
        let types = vec![0u32; centres.len()];
        let sums = pair_sums(centres, &types, Some(orientations), domain, &shells, width, stop)?;
        Some(Correlation::from_sums(&sums, shells, domain, width, class))
    }

    /// The functions from the counts and weight sums of the pass of
    /// [`super::pair_functions`] (which was given the orientations).
    pub(crate) fn from_sums(
        sums: &PairSums,
        shells: Shells,
        domain: &PeriodicBox,
        width: f64,
        class: Option<u32>,
    ) -> Correlation {
        let bins = shells.count();
        let count: Vec<f64> = sums.pairs(bins).iter().map(|&c| c as f64).collect();
        let weights = sums.weights.as_deref().unwrap_or(&[]);
        // A channel that does not vary weighs every pair exactly 1: its sums are the counts.
        let column = |c: usize| -> Vec<f64> {
            if sums.varies[c] {
                weights.iter().map(|w| w[c]).collect()
            } else {
                count.clone()
            }
        };
        let n: usize = sums.counts.iter().sum();
        let pairs = (n * n.saturating_sub(1) / 2).max(1) as f64;
        let v = domain.volume();
        let col = |x: Vec<f64>| normalise(x.into_iter(), &shells, v, pairs);
        Correlation {
            shells,
            class,
            width,
            blocks: n,
            g: col(count.clone()),
            g_z: col(column(0)),
            g_x: col(column(1)),
            g_y: col(column(2)),
            g_u: col(column(3)),
        }
    }

    /// The functions of a packing's blocks, all of them or those of `class` only.
    pub fn of(packing: &Packing, dr: f64, width: f64, class: Option<u32>) -> Correlation {
        Correlation::of_in(packing, Shells::new(dr, packing.domain().side()), width, class)
    }

    /// [`Correlation::of`] in the given shells.
    pub fn of_in(packing: &Packing, shells: Shells, width: f64, class: Option<u32>) -> Correlation {
        Correlation::of_in_until(packing, shells, width, class, &NEVER).expect("never stopped")
    }

    /// [`Correlation::of_in`], or `None` once `stop` is set (looked at before each block's
    /// row).
    pub fn of_in_until(
        packing: &Packing,
        shells: Shells,
        width: f64,
        class: Option<u32>,
        stop: &AtomicBool,
    ) -> Option<Correlation> {
        let domain = packing.domain();
        let r = packing.spec.params.radius;
        let (centres, orientations): (Vec<_>, Vec<_>) = packing
            .blocks
            .iter()
            .filter(|b| class.is_none_or(|c| b.class == c))
            .map(|b| (b.centre_of_mass(r, &domain), b.orientation))
            .unzip();
        Correlation::compute_in_until(&centres, &orientations, &domain, shells, width, class, stop)
    }

    /// Means over the shells of `(g, g_z, g_x, g_y, g_u)` (the paper's red lines).
    pub fn means(&self) -> CorrelationMeans {
        let mean = |v: &[f64]| if v.is_empty() { 0.0 } else { v.iter().sum::<f64>() / v.len() as f64 };
        CorrelationMeans {
            g: mean(&self.g),
            g_z: mean(&self.g_z),
            g_x: mean(&self.g_x),
            g_y: mean(&self.g_y),
            g_u: mean(&self.g_u),
        }
    }
}

/// The mean of each function over the shells (R15).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CorrelationMeans {
    /// Of `g` (same blocks).
    pub g: f64,
    /// Of `g_z`.
    pub g_z: f64,
    /// Of `g_x`.
    pub g_x: f64,
    /// Of `g_y`.
    pub g_y: f64,
    /// Of `g_u`.
    pub g_u: f64,
}
