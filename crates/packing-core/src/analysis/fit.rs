//! The power-law fit `φ ~ t^γ` of the kinetics record, SPEC R16 (the paper's Fig. 7).
//!
//! A least-squares straight line through `(ln t, ln φ)`: `ln φ = ln c + γ ln t`, every point
//! with equal weight, `R²` that of the line in log-log. `t` is the trial count or the wall
//! time; the record is log-spaced in trials (ten points per decade), so against trials every
//! decade weighs the same.
//!
//! The default range ([`FitRange::FirstClass`]) is the points from the first with `φ > 0` up
//! to the end of the first class (trial count `trials_per_class[0]`, which the record always
//! samples): the addition of the large blocks, the regime the paper fits. Points with
//! `t <= 0` or `φ <= 0` never enter a fit. [`FitRange::Between`] fits the points with
//! `t_min <= t <= t_max` instead, in the units of the chosen axis.

use crate::kinetics::KineticsPoint;
use crate::rsa::Packing;
use serde::{Deserialize, Serialize};

/// What `φ` is fitted against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitAxis {
    /// Insertion trials.
    Trials,
    /// Wall-clock seconds (not deterministic).
    Time,
}

/// Which points enter the fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FitRange {
    /// From the first point with `φ > 0` to the end of the first class.
    #[default]
    FirstClass,
    /// The points with `t_min <= t <= t_max` on the fitted axis.
    Between {
        /// Smallest `t` included.
        t_min: f64,
        /// Largest `t` included.
        t_max: f64,
    },
}

/// A fitted power law `φ = c t^γ`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerLawFit {
    /// The axis `t`.
    pub axis: FitAxis,
    /// The exponent `γ`.
    pub gamma: f64,
    /// The prefactor `c`.
    pub prefactor: f64,
    /// Smallest `t` fitted.
    pub t_min: f64,
    /// Largest `t` fitted.
    pub t_max: f64,
    /// Points fitted.
    pub points: usize,
    /// Coefficient of determination of the line in log-log (1 when every `φ` is equal).
    pub r_squared: f64,
}

/// Least squares of `ln y = ln c + γ ln x` over the points with `x > 0` and `y > 0` (both
/// finite); `None` unless at least two distinct `x` remain.
pub fn fit_power_law(xs: &[f64], ys: &[f64], axis: FitAxis) -> Option<PowerLawFit> {
    let pts: Vec<(f64, f64, f64)> = xs
        .iter()
        .zip(ys)
        .filter(|(&x, &y)| x > 0.0 && y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(&x, &y)| (x, x.ln(), y.ln()))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let mx = pts.iter().map(|p| p.1).sum::<f64>() / n;
    // A flat record (every y equal) is γ = 0 and R² = 1 exactly: its mean, rounded, differs
    // from the value by an ulp, which gave γ of order 1e-32 and R² of 1e-16 (the rounding's noise).
    let flat = pts.iter().all(|p| p.2 == pts[0].2);
    let my = if flat { pts[0].2 } else { pts.iter().map(|p| p.2).sum::<f64>() / n };
    let sxx: f64 = pts.iter().map(|p| (p.1 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.1 - mx) * (p.2 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.2 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let gamma = sxy / sxx;
    let ln_c = my - gamma * mx;
    let sse: f64 = pts.iter().map(|p| (p.2 - ln_c - gamma * p.1).powi(2)).sum();
    let r_squared = if syy > 0.0 { 1.0 - sse / syy } else { 1.0 };
    Some(PowerLawFit {
        axis,
        gamma,
        prefactor: ln_c.exp(),
        t_min: pts.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
        t_max: pts.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max),
        points: pts.len(),
        r_squared,
    })
}

/// Fits the kinetics `points` against `axis` over `range`; `first_class_trials` is the trial
/// count at the end of the first class (needed by [`FitRange::FirstClass`]; `None` means the
/// whole record).
pub fn fit_kinetics(
    points: &[KineticsPoint],
    axis: FitAxis,
    range: FitRange,
    first_class_trials: Option<u64>,
) -> Option<PowerLawFit> {
    let t = |p: &KineticsPoint| match axis {
        FitAxis::Trials => p.trials as f64,
        FitAxis::Time => p.time_s,
    };
    let chosen: Vec<&KineticsPoint> = match range {
        FitRange::FirstClass => {
            let start = points.iter().position(|p| p.phi_nominal > 0.0)?;
            points[start..].iter().take_while(|p| first_class_trials.is_none_or(|end| p.trials <= end)).collect()
        }
        FitRange::Between { t_min, t_max } => points.iter().filter(|p| (t_min..=t_max).contains(&t(p))).collect(),
    };
    let xs: Vec<f64> = chosen.iter().map(|p| t(p)).collect();
    let ys: Vec<f64> = chosen.iter().map(|p| p.phi_nominal).collect();
    fit_power_law(&xs, &ys, axis)
}

/// The fits of a packing's kinetics against trials and against time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KineticsFits {
    /// `φ ~ trials^γ`.
    pub trials: Option<PowerLawFit>,
    /// `φ ~ time^γ`.
    pub time: Option<PowerLawFit>,
}

impl KineticsFits {
    /// Both fits of a packing's record over `range`.
    pub fn of(packing: &Packing, range: FitRange) -> KineticsFits {
        let end = packing.stats.trials_per_class.first().copied();
        let pts = &packing.kinetics.points;
        KineticsFits {
            trials: fit_kinetics(pts, FitAxis::Trials, range, end),
            time: fit_kinetics(pts, FitAxis::Time, range, end),
        }
    }
}
