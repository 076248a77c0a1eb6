//! CSV writers of the analyses, one row struct per file (serde, so a file has exactly one
//! schema): `rdf.csv` (R13), `correlation.csv` (R15, per shell), `orientation.csv` (R14 and
//! the R15 means, per angle) and `kinetics.csv` (R16). Rows come in a fixed order (shells
//! outward, angles `z, x, y, u`, kinetics by trials) and floats are written in their
//! shortest round-trip form, so the same analysis always gives the same bytes.

use super::correlation::Correlation;
use super::orientation::{AngleStats, OrientationStats};
use super::rdf::{PartialRdf, Rdf};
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

/// The name of the partial function of classes `a <= b` in `rdf.csv`: `g_ll`, `g_ls`, `g_ss`
/// for the pairs of classes 0 and 1, `g_<a>_<b>` for the pairs with a class from 2 on.
pub fn partial_name(a: u32, b: u32) -> String {
    match (a, b) {
        (0, 0) => "g_ll".into(),
        (0, 1) => "g_ls".into(),
        (1, 1) => "g_ss".into(),
        _ => format!("g_{a}_{b}"),
    }
}

/// The partial functions of a powder of three or more classes beyond `g_ll`, `g_ls`, `g_ss`
/// (the pairs with a class from 2 on), in the order of [`Rdf::partials`].
pub fn extra_partials(rdf: &Rdf) -> Vec<&PartialRdf> {
    rdf.partials.iter().filter(|p| p.b >= 2).collect()
}

/// Writes `rdf.csv`: the columns of [`RdfRow`], then for a powder of three or more classes
/// one column per further pair of classes, `g_<a>_<b>` ([`extra_partials`], empty cells
/// where a pair has no pairs at all). Both parts are written by serde, line by line side by
/// side (numbers only, so no field holds a line break), so the first columns are those of a
/// two-class file, byte for byte.
pub fn write_rdf<W: io::Write>(rdf: &Rdf, mut out: W) -> Result<(), csv::Error> {
    let extra = extra_partials(rdf);
    if extra.is_empty() {
        return write_rows(&rdf_rows(rdf), out);
    }
    let mut base = Vec::new();
    write_rows(&rdf_rows(rdf), &mut base)?;
    let mut more = csv::WriterBuilder::new().has_headers(false).from_writer(Vec::new());
    more.write_record(extra.iter().map(|p| partial_name(p.a, p.b)))?;
    for k in 0..rdf.shells.count() {
        more.serialize(extra.iter().map(|p| p.g.as_ref().map(|g| g[k])).collect::<Vec<Option<f64>>>())?;
    }
    let more = more.into_inner().map_err(|e| csv::Error::from(e.into_error()))?;
    for (a, b) in base.split(|&c| c == b'\n').zip(more.split(|&c| c == b'\n')).filter(|(a, _)| !a.is_empty()) {
        out.write_all(a)?;
        out.write_all(b",")?;
        out.write_all(b)?;
        out.write_all(b"\n")?;
    }
    out.flush()?;
    Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::PeriodicBox;
    use crate::random::{stream, unit};

    fn written(rdf: &Rdf, rows: bool) -> String {
        let mut v = Vec::new();
        if rows {
            write_rows(&rdf_rows(rdf), &mut v).unwrap();
        } else {
            write_rdf(rdf, &mut v).unwrap();
        }
        String::from_utf8(v).unwrap()
    }

    /// A powder of three classes gets a column for every further pair of classes (a user
    /// found class 2, most of the blocks, in no partial function); the first columns are
    /// those of two classes, byte for byte, and a pair without pairs is empty.
    #[test]
    fn rdf_csv_has_every_pair_of_classes() {
        let mut rng = stream(11);
        let centres: Vec<[f64; 3]> = (0..400).map(|_| [0.0; 3].map(|_| unit(&mut rng))).collect();
        // Class 2 for most points; a single point of class 3, so that g_3_3 has no pairs.
        let mut types: Vec<u32> = (0..400).map(|k| [0, 1, 2, 2][k % 4]).collect();
        types[7] = 3;
        let rdf = Rdf::compute(&centres, &types, &PeriodicBox::new(1.0), 5.0 / 256.0);
        let text = written(&rdf, false);
        let lines: Vec<&str> = text.lines().collect();
        let names = "g_0_2,g_0_3,g_1_2,g_1_3,g_2_2,g_2_3,g_3_3";
        assert_eq!(lines[0], format!("shell,r_lo,r_hi,r_mid,pairs,g,g_ll,g_ls,g_ss,{names}"));
        let base = written(&rdf, true);
        for (k, (line, b)) in lines.iter().zip(base.lines()).enumerate().skip(1) {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells[..9].join(","), b, "row {k}");
            for (c, (a, bb)) in [(0, 2), (0, 3), (1, 2), (1, 3), (2, 2), (2, 3)].into_iter().enumerate() {
                assert_eq!(cells[9 + c].parse::<f64>().unwrap(), rdf.partial(a, bb).unwrap()[k - 1], "row {k}, g_{a}_{bb}");
            }
            assert_eq!(cells[15], "", "g_3_3 has no pairs");
        }
        // A class that placed nothing: its partials follow the powder's classes, empty.
        let few: Vec<u32> = types.iter().map(|&t| t.min(1)).collect();
        let padded = Rdf::compute(&centres, &few, &PeriodicBox::new(1.0), 5.0 / 256.0).with_types(3);
        assert_eq!(padded.counts.len(), 3);
        let text = written(&padded, false);
        assert!(text.starts_with("shell,r_lo,r_hi,r_mid,pairs,g,g_ll,g_ls,g_ss,g_0_2,g_1_2,g_2_2\n"), "{text}");
        assert!(text.lines().skip(1).all(|l| l.ends_with(",,,")), "{text}");
        assert_eq!(padded.with_types(2).partials.len(), 6, "never fewer types");
        // Two classes: the columns of RdfRow alone.
        let two: Vec<u32> = types.iter().map(|&t| t % 2).collect();
        let rdf = Rdf::compute(&centres, &two, &PeriodicBox::new(1.0), 5.0 / 256.0);
        assert_eq!(written(&rdf, false), written(&rdf, true));
        assert!(extra_partials(&rdf).is_empty());
    }
}
