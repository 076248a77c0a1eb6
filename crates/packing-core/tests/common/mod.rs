//! Helpers shared by the integration tests: building run specs, an overlap checker of our
//! own (SPEC R4, R6) that works from `blocks.csv` rows alone, and a small hash.
//!
//! Nothing here calls the crate's geometry (`Block::sphere_centres`, `PeriodicBox`,
//! `check::find_conflict`): the sphere centres are recomputed from the rules, so a bug in
//! the crate's rotation, wrap or minimum image cannot hide itself.

#![allow(dead_code)]

use packing_core::io::{read_blocks, write_blocks};
use packing_core::{run, BlockRow, Case, EngineKind, ModelParams, Packing, Powder, RunSpec, Silent};

/// A spec for a built-in powder and case.
pub fn spec(powder: &str, case: &str, params: ModelParams) -> RunSpec {
    RunSpec {
        params,
        powder: Powder::builtin(powder).unwrap_or_else(|| panic!("no built-in powder {powder}")),
        case: Case::builtin(case).unwrap_or_else(|| panic!("no built-in case {case}")),
    }
}

/// Parameters with the given failure limit, pressure and engine, the rest the paper's.
pub fn params(fail_limit: u64, pressure: Option<[f64; 3]>, engine: EngineKind) -> ModelParams {
    ModelParams { fail_limit, pressure, engine, ..ModelParams::default() }
}

/// Runs one realization, panicking with the spec on error.
pub fn realize(spec: &RunSpec, seed: u64) -> Packing {
    run(spec, seed, &mut Silent).unwrap_or_else(|e| panic!("run failed for {spec:?}: {e}"))
}

/// `blocks.csv` as bytes.
pub fn blocks_csv(packing: &Packing) -> Vec<u8> {
    let mut out = Vec::new();
    write_blocks(packing, &mut out).expect("write blocks.csv");
    out
}

/// `blocks.csv` written and read back.
pub fn rows_via_csv(packing: &Packing) -> Vec<BlockRow> {
    let bytes = blocks_csv(packing);
    let header = std::str::from_utf8(&bytes).unwrap().lines().next().unwrap_or("").to_string();
    assert!(
        header.starts_with("class,nx,ny,nz,x0,y0,z0,theta_x,theta_y,theta_z"),
        "blocks.csv header is the output contract: {header}"
    );
    read_blocks(bytes.as_slice()).expect("read blocks.csv")
}

/// `x` wrapped into `[0, l)`.
pub fn wrap(x: f64, l: f64) -> f64 {
    let y = x.rem_euclid(l);
    if y >= l {
        0.0
    } else {
        y
    }
}

/// The minimum image of a difference: `|result| <= l/2`.
pub fn min_image(d: f64, l: f64) -> f64 {
    d - l * (d / l).round()
}

/// `R = Ry(θy) · Rx(θx) · Rz(θz)` (SPEC R4: z first, then x, then y, fixed world axes),
/// written out independently of the crate's matrix code.
pub fn rotation(tx: f64, ty: f64, tz: f64) -> [[f64; 3]; 3] {
    let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    };
    let (sx, cx) = tx.sin_cos();
    let (sy, cy) = ty.sin_cos();
    let (sz, cz) = tz.sin_cos();
    let rz = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]];
    let rx = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]];
    let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
    mul(ry, mul(rx, rz))
}

/// One block's sphere centres, unwrapped (`p0 + R · (i r, j r, k r)`), in any order.
pub fn unwrapped_centres(row: &BlockRow, r: f64) -> Vec<[f64; 3]> {
    let m = rotation(row.theta_x, row.theta_y, row.theta_z);
    let p0 = [row.x0, row.y0, row.z0];
    let mut out = Vec::with_capacity((row.nx * row.ny * row.nz) as usize);
    for k in 0..row.nz {
        for j in 0..row.ny {
            for i in 0..row.nx {
                let v = [f64::from(i) * r, f64::from(j) * r, f64::from(k) * r];
                let mut p = p0;
                for a in 0..3 {
                    p[a] += m[a][0] * v[0] + m[a][1] * v[1] + m[a][2] * v[2];
                }
                out.push(p);
            }
        }
    }
    out
}

/// One block's wrapped sphere centres.
pub fn wrapped_centres(row: &BlockRow, r: f64, l: f64) -> Vec<[f64; 3]> {
    unwrapped_centres(row, r).into_iter().map(|p| p.map(|x| wrap(x, l))).collect()
}

/// A violation found by [`own_conflict_check`].
#[derive(Debug)]
pub struct Overlap {
    /// Block indices (placement order).
    pub blocks: (usize, usize),
    /// The offending sphere centres.
    pub spheres: ([f64; 3], [f64; 3]),
    /// Their minimum-image difference.
    pub delta: [f64; 3],
}

/// Every pair of spheres of different blocks, minimum image, conflict iff
/// `max(|Δx|, |Δy|, |Δz|) <= D` (R6). Pairs of blocks are skipped only when, on some axis,
/// the circle distance between their bounding intervals' midpoints exceeds the two half
/// widths plus `D` (the circle distance is a metric, so every sphere pair is then farther
/// than `D` on that axis and cannot conflict).
pub fn own_conflict_check(rows: &[BlockRow], r: f64, d_min: f64, l: f64) -> Option<Overlap> {
    let reach = 2.0 * r + d_min;
    let spheres: Vec<Vec<[f64; 3]>> = rows.iter().map(|row| unwrapped_centres(row, r)).collect();
    let bounds: Vec<([f64; 3], [f64; 3])> = spheres
        .iter()
        .map(|s| {
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for p in s {
                for a in 0..3 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
            }
            let mid = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
            let half = [0, 1, 2].map(|a| 0.5 * (hi[a] - lo[a]));
            (mid, half)
        })
        .collect();
    for a in 0..rows.len() {
        for b in a + 1..rows.len() {
            let (ma, ha) = bounds[a];
            let (mb, hb) = bounds[b];
            let separated = (0..3).any(|k| min_image(mb[k] - ma[k], l).abs() > ha[k] + hb[k] + reach + 1e-9);
            if separated {
                continue;
            }
            for p in &spheres[a] {
                for q in &spheres[b] {
                    let d = [0, 1, 2].map(|k| min_image(q[k] - p[k], l));
                    if d.iter().all(|x| x.abs() <= reach) {
                        return Some(Overlap { blocks: (a, b), spheres: (*p, *q), delta: d });
                    }
                }
            }
        }
    }
    None
}

/// 64-bit FNV-1a.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Mean and standard error of the mean.
pub fn mean_sem(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}
