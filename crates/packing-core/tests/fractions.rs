//! Packing fractions on real packings (SPEC R11, R12), checked against voxel counts of our
//! own made from `blocks.csv` rows alone.
//!
//! - Every case: the touched and centre counts, total and per class, equal a direct count
//!   over every sphere's cube; no touched voxel is claimed by two classes (R12); the class
//!   densities sum to `phi_touched`.
//! - Aligned case I: each block is a box `(n + 1) r` wide per axis and blocks are `d_min`
//!   (two voxels) apart, so `phi_touched`, `phi_centre` and `phi_exact` have closed forms,
//!   and `phi_exact <= phi_touched`. The centre count is *not* a lower bound of the exact
//!   volume: for aligned boxes at random offsets it is an unbiased estimate of it, so it is
//!   checked to lie within five of its standard deviations (computed block by block).

mod common;

use common::*;
use packing_core::powder::CASE_NAMES;
use packing_core::{BlockRow, EngineKind, Fractions, ModelParams, Packing, PRESS};

/// Voxel index ranges `[lo, hi]` (possibly outside `0..N`, to be wrapped) that a cube
/// `[c - r, c + r]` claims on one axis, in voxel units `u = N / L`.
fn touched(c: f64, r: f64, u: f64) -> (i64, i64) {
    // Positive overlap of [i, i+1) with [a, b]: i < b and i + 1 > a.
    let (a, b) = ((c - r) * u, (c + r) * u);
    (a.floor() as i64, b.ceil() as i64 - 1)
}

fn centred(c: f64, r: f64, u: f64) -> (i64, i64) {
    // Voxel centre i + 1/2 strictly inside (a, b).
    let (a, b) = ((c - r) * u, (c + r) * u);
    ((a - 0.5).floor() as i64 + 1, (b - 0.5).ceil() as i64 - 1)
}

/// A voxel claimed by two classes: its index and the two class indices.
type Shared = ([usize; 3], u8, u8);

/// Our own voxel owner map: `0` empty, else `class + 1`. Returns per-class counts and the
/// first voxel claimed by two classes, if any.
fn own_counts(
    rows: &[BlockRow],
    classes: usize,
    r: f64,
    l: f64,
    n: usize,
    range: fn(f64, f64, f64) -> (i64, i64),
) -> (Vec<u64>, Option<Shared>) {
    let u = n as f64 / l;
    let mut owner = vec![0u8; n * n * n];
    let mut counts = vec![0u64; classes];
    let mut shared = None;
    let ni = n as i64;
    for row in rows {
        let tag = row.class as u8 + 1;
        for c in wrapped_centres(row, r, l) {
            let [(x0, x1), (y0, y1), (z0, z1)] = c.map(|x| range(x, r, u));
            for k in z0..=z1 {
                for j in y0..=y1 {
                    for i in x0..=x1 {
                        let idx = [i.rem_euclid(ni) as usize, j.rem_euclid(ni) as usize, k.rem_euclid(ni) as usize];
                        let cell = &mut owner[(idx[2] * n + idx[1]) * n + idx[0]];
                        if *cell == 0 {
                            *cell = tag;
                            counts[row.class as usize] += 1;
                        } else if *cell != tag && shared.is_none() {
                            shared = Some((idx, *cell - 1, tag - 1));
                        }
                    }
                }
            }
        }
    }
    (counts, shared)
}

fn check_voxels(packing: &Packing, label: &str) -> Fractions {
    let p = &packing.spec.params;
    let n = p.voxels as usize;
    let total = (n as f64).powi(3);
    let classes = packing.spec.powder.classes.len();
    let f = Fractions::of(packing);
    let rows = rows_via_csv(packing);

    let (touched_counts, shared) = own_counts(&rows, classes, p.radius, p.domain, n, touched);
    assert_eq!(shared, None, "{label}: a touched voxel (index, class, class) is shared by two classes (R12)");
    let ours: Vec<f64> = touched_counts.iter().map(|&c| c as f64 / total).collect();
    assert_eq!(f.densities_touched, ours, "{label}: touched densities per class against a direct count");
    assert_eq!(f.phi_touched, touched_counts.iter().sum::<u64>() as f64 / total, "{label}: phi_touched against a direct count");
    let sum: f64 = f.densities_touched.iter().sum();
    assert!((sum - f.phi_touched).abs() < 1e-12, "{label}: densities sum to {sum}, phi_touched {}", f.phi_touched);

    let (centre_counts, _) = own_counts(&rows, classes, p.radius, p.domain, n, centred);
    let ours: Vec<f64> = centre_counts.iter().map(|&c| c as f64 / total).collect();
    assert_eq!(f.densities_centre, ours, "{label}: centre densities per class against a direct count");
    assert_eq!(f.phi_centre, centre_counts.iter().sum::<u64>() as f64 / total, "{label}: phi_centre against a direct count");

    assert!(f.phi_centre < f.phi_touched, "{label}: centre {} not below touched {}", f.phi_centre, f.phi_touched);
    assert!(f.phi_touched > 0.05 && f.phi_touched < 1.0, "{label}: phi_touched = {}", f.phi_touched);
    f
}

/// Closed forms for an aligned packing: a block is the box `[p0 - r, p0 + n r]` per axis.
fn check_aligned(packing: &Packing, f: &Fractions, label: &str) {
    let p = &packing.spec.params;
    let (r, l, n) = (p.radius, p.domain, p.voxels as usize);
    let u = n as f64 / l;
    let rows = rows_via_csv(packing);
    assert!(
        rows.iter().all(|b| b.theta_x == 0.0 && b.theta_y == 0.0 && b.theta_z == 0.0),
        "{label}: case I blocks are not aligned"
    );

    let exact: f64 = rows.iter().map(|b| f64::from((b.nx + 1) * (b.ny + 1) * (b.nz + 1)) * r * r * r).sum::<f64>() / (l * l * l);
    let got = f.phi_exact.unwrap_or_else(|| panic!("{label}: phi_exact is None for aligned blocks"));
    assert!((got - exact).abs() <= 1e-12 * exact, "{label}: phi_exact {got}, Σ(n+1)³r³/L³ = {exact}");

    // Touched voxels of a box: per axis ceil(hi u) - floor(lo u); blocks never share one
    // (they are more than d_min = two voxel widths apart on some axis). Centre voxels: the
    // voxel centres strictly inside the box.
    let mut touched_voxels = 0u64;
    let mut centre_voxels = 0u64;
    // For a box of width w voxels at a uniform random offset, the centre count on one axis
    // is floor(w) + 1 with probability frac(w), else floor(w): mean w, variance f (1 - f).
    // So the centre count is an unbiased estimate of the exact volume (not a lower bound),
    // with a variance we can add up block by block.
    let mut centre_variance = 0.0;
    for b in &rows {
        let mut t = 1u64;
        let mut c = 1u64;
        let (mut m1, mut m2) = (1.0, 1.0);
        for (x0, k) in [(b.x0, b.nx), (b.y0, b.ny), (b.z0, b.nz)] {
            let (lo, hi) = ((x0 - r) * u, (x0 + f64::from(k) * r) * u);
            t *= ((hi.ceil() - lo.floor()) as u64).min(n as u64);
            c *= (((hi - 0.5).ceil() - (lo - 0.5).floor() - 1.0).max(0.0) as u64).min(n as u64);
            let w = f64::from(k + 1) * r * u;
            let frac = w - w.floor();
            m1 *= w;
            m2 *= w * w + frac * (1.0 - frac);
        }
        touched_voxels += t;
        centre_voxels += c;
        centre_variance += m2 - m1 * m1;
    }
    let total = (n as f64).powi(3);
    assert_eq!(f.phi_touched, touched_voxels as f64 / total, "{label}: phi_touched against the box formula");
    assert_eq!(f.phi_centre, centre_voxels as f64 / total, "{label}: phi_centre against the box formula");
    assert!(
        got <= f.phi_touched && f.phi_centre < f.phi_touched,
        "{label}: expected phi_exact {got} <= phi_touched {} and phi_centre {} below it",
        f.phi_touched,
        f.phi_centre
    );
    let sd = centre_variance.sqrt() / total;
    assert!(
        (f.phi_centre - got).abs() <= 5.0 * sd,
        "{label}: phi_centre {} vs phi_exact {got}: {:.1} standard deviations ({sd:e}) apart",
        f.phi_centre,
        (f.phi_centre - got) / sd
    );
}

#[test]
fn aligned_case_closed_forms_reduced() {
    for (i, powder) in ["bimodal1", "bimodal2", "bimodal3", "granular", "fine"].iter().enumerate() {
        for pressure in [None, Some(PRESS)] {
            let spec = spec(powder, "I", params(500, pressure, EngineKind::Fast));
            let packing = realize(&spec, 300 + i as u64);
            let label = format!("{powder} I {pressure:?}");
            let f = check_voxels(&packing, &label);
            check_aligned(&packing, &f, &label);
        }
    }
}

#[test]
fn aligned_case_closed_forms_full_size() {
    for (powder, pressure) in [("bimodal1", None), ("bimodal2", Some(PRESS))] {
        let spec = spec(powder, "I", ModelParams { pressure, ..ModelParams::default() });
        let packing = realize(&spec, 400);
        let label = format!("{powder} I {pressure:?} full size");
        let f = check_voxels(&packing, &label);
        check_aligned(&packing, &f, &label);
    }
}

#[test]
fn rotated_cases_direct_counts() {
    for (i, case) in CASE_NAMES.iter().enumerate().skip(1) {
        for (powder, pressure, engine) in [("bimodal1", Some(PRESS), EngineKind::Fast), ("bimodal3", None, EngineKind::Reference)]
        {
            let spec = spec(powder, case, params(500, pressure, engine));
            let packing = realize(&spec, 500 + i as u64);
            let f = check_voxels(&packing, &format!("{powder} {case} {pressure:?}"));
            assert_eq!(f.phi_exact, None, "{powder} {case}: no exact fraction for rotated blocks");
        }
    }
}
