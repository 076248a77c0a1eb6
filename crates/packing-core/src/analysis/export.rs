//! CSV writers of the analyses, one row struct per file (serde, so a file has exactly one
//! schema): `rdf.csv` (R13), `correlation.csv` (R15, per shell), `orientation.csv` (R14 and
//! the R15 means, per angle) and `kinetics.csv` (R16). Rows come in a fixed order (shells
//! outward, angles `z, x, y, u`, kinetics by trials) and floats are written in their
//! shortest round-trip form, so the same analysis always gives the same bytes.

use super::correlation::Correlation;
use super::orientation::{AngleStats, OrientationStats};
use super::rdf::Rdf;
use super::shells::Shells;
use crate::kinetics::KineticsPoint;
use serde::{Deserialize, Serialize};
use std::io;

/// One shell of `rdf.csv`. Partial functions without pairs are empty cells.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RdfRow {
    /// Shell index, from 0.
    pub shell: usize,
    /// Inner radius.
    pub r_lo: f64,
    /// Outer radius (exclusive).
    pub r_hi: f64,
    /// Midpoint `(r_lo + r_hi) / 2`, for plotting.
    pub r_mid: f64,
    /// Unordered pairs of blocks in the shell.
    pub pairs: u64,
    /// `g` among all blocks.
    pub g: f64,
    /// `g_ll` (class 0 with class 0).
    pub g_ll: Option<f64>,
    /// `g_ls` (class 1 around class 0, `ρ₂ = N_s / V`).
    pub g_ls: Option<f64>,
    /// `g_ss` (class 1 with class 1).
    pub g_ss: Option<f64>,
}

/// One shell of `correlation.csv`; all columns are of the same blocks (see
/// [`Correlation::class`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CorrelationRow {
    /// Shell index, from 0.
    pub shell: usize,
    /// Inner radius.
    pub r_lo: f64,
    /// Outer radius (exclusive).
    pub r_hi: f64,
    /// Midpoint.
    pub r_mid: f64,
    /// Unweighted `g` of the same blocks.
    pub g: f64,
    /// `g_z`.
    pub g_z: f64,
    /// `g_x`.
    pub g_x: f64,
    /// `g_y`.
    pub g_y: f64,
    /// `g_u`.
    pub g_u: f64,
}

/// One angle of `orientation.csv`: the R14 pair statistics (empty for `u`, which R14 does
/// not define) and the mean over the shells of the R15 function (empty when not computed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrientationRow {
    /// `z`, `x`, `y` or `u`.
    pub angle: String,
    /// Pairs `P` of the R14 statistics.
    pub pairs: Option<u64>,
    /// `<Δθ>`, radians.
    pub mean_abs_delta: Option<f64>,
    /// `<Δθ²>`, radians².
    pub mean_sq_delta: Option<f64>,
    /// `<Δθ²> − <Δθ>²`, radians².
    pub variance: Option<f64>,
    /// Mean over the shells of `g_angle` (R15).
    pub corr_mean: Option<f64>,
    /// Mean over the shells of the unweighted `g` of the same blocks, for comparison.
    pub corr_mean_g: Option<f64>,
    /// The class the R15 functions were restricted to (empty: all blocks).
    pub corr_class: Option<u32>,
}

fn shell_bounds(s: &Shells, k: usize) -> (f64, f64, f64) {
    let (lo, hi) = (s.r_lo(k), s.r_hi(k));
    (lo, hi, 0.5 * (lo + hi))
}

/// The rows of `rdf.csv`.
pub fn rdf_rows(rdf: &Rdf) -> Vec<RdfRow> {
    let at = |g: Option<&[f64]>, k: usize| g.map(|g| g[k]);
    (0..rdf.shells.count())
        .map(|k| {
            let (r_lo, r_hi, r_mid) = shell_bounds(&rdf.shells, k);
            RdfRow {
                shell: k,
                r_lo,
                r_hi,
                r_mid,
                pairs: rdf.pairs[k],
                g: rdf.g[k],
                g_ll: at(rdf.g_ll(), k),
                g_ls: at(rdf.g_ls(), k),
                g_ss: at(rdf.g_ss(), k),
            }
        })
        .collect()
}

/// The rows of `correlation.csv`.
pub fn correlation_rows(c: &Correlation) -> Vec<CorrelationRow> {
    (0..c.shells.count())
        .map(|k| {
            let (r_lo, r_hi, r_mid) = shell_bounds(&c.shells, k);
            CorrelationRow { shell: k, r_lo, r_hi, r_mid, g: c.g[k], g_z: c.g_z[k], g_x: c.g_x[k], g_y: c.g_y[k], g_u: c.g_u[k] }
        })
        .collect()
}

/// The rows of `orientation.csv`, angles in the order `z, x, y, u`.
pub fn orientation_rows(stats: Option<&OrientationStats>, corr: Option<&Correlation>) -> Vec<OrientationRow> {
    let means = corr.map(Correlation::means);
    let row = |angle: &str, s: Option<&AngleStats>, mean: Option<f64>| OrientationRow {
        angle: angle.to_string(),
        pairs: s.map(|s| s.pairs),
        mean_abs_delta: s.map(|s| s.mean_abs_delta),
        mean_sq_delta: s.map(|s| s.mean_sq_delta),
        variance: s.map(|s| s.variance),
        corr_mean: mean,
        corr_mean_g: means.map(|m| m.g),
        corr_class: corr.and_then(|c| c.class),
    };
    vec![
        row("z", stats.map(|s| &s.z), means.map(|m| m.g_z)),
        row("x", stats.map(|s| &s.x), means.map(|m| m.g_x)),
        row("y", stats.map(|s| &s.y), means.map(|m| m.g_y)),
        row("u", None, means.map(|m| m.g_u)),
    ]
}

fn write_rows<W: io::Write, T: Serialize>(rows: &[T], out: W) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_writer(out);
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    Ok(())
}

/// Writes `rdf.csv`.
pub fn write_rdf<W: io::Write>(rdf: &Rdf, out: W) -> Result<(), csv::Error> {
    write_rows(&rdf_rows(rdf), out)
}

/// Writes `correlation.csv`.
pub fn write_correlation<W: io::Write>(c: &Correlation, out: W) -> Result<(), csv::Error> {
    write_rows(&correlation_rows(c), out)
}

/// Writes `orientation.csv` (a missing part leaves its columns empty).
pub fn write_orientation<W: io::Write>(
    stats: Option<&OrientationStats>,
    corr: Option<&Correlation>,
    out: W,
) -> Result<(), csv::Error> {
    write_rows(&orientation_rows(stats, corr), out)
}

/// Writes `kinetics.csv`: `trials, blocks, phi_nominal, time_s`, one row per sample.
pub fn write_kinetics<W: io::Write>(points: &[KineticsPoint], out: W) -> Result<(), csv::Error> {
    write_rows(points, out)
}
