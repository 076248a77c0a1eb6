//! Model parameters with the paper's settings as defaults (SPEC "The paper's settings"),
//! and their validation.
//!
//! Every length is in domain units. [`ModelParams::validate`] turns impossible values into a
//! [`ParamError`] that names the parameter and the value; nothing runs on invalid input.

use crate::powder::{AngleRanges, Case, Powder};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// What to do with a size draw `n < 1` (R3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SmallDraw {
    /// Set `n = 1` (the paper's small blocks, Table 4).
    #[default]
    Clamp,
    /// Draw again until `n >= 1`.
    Redraw,
}

/// When a trial draws a new size and orientation (R8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RedrawRule {
    /// Every trial draws a new size, orientation and position.
    #[default]
    PerTrial,
    /// A drawn block keeps its size and orientation until it is placed.
    PerBlock,
}

/// Which insertion engine runs the trials (R7). Both have the same outcome distribution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EngineKind {
    /// Exact prefilters (occupancy sieve) before the exact cell-list check.
    #[default]
    Fast,
    /// The plain path: every trial drawn in full and checked sphere by sphere.
    Reference,
}

/// The model's parameters (SPEC R1–R12). Defaults are the paper's settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelParams {
    /// Domain side `L` (R1).
    pub domain: f64,
    /// Sphere radius and lattice spacing `r` (R2).
    pub radius: f64,
    /// Variance `σ²` of the size draw (R3).
    pub sigma2: f64,
    /// Voxels per side `N` (R11).
    pub voxels: u32,
    /// Minimal distance of approach; `None` means two voxel widths, `2 L / N` (R6).
    pub d_min: Option<f64>,
    /// Consecutive failed trials that end a class, `F` (R8).
    pub fail_limit: u64,
    /// Scale `F` with the domain volume: `F · (L / 1)³` (for larger domains).
    pub fail_limit_scales_with_volume: bool,
    /// Pressure `p = (p_x, p_y, p_z)`, or `None` for no diffusion (R9, R10).
    pub pressure: Option<[f64; 3]>,
    /// Initial trial-move length on each axis, as a fraction of `L` (R9).
    pub initial_step: f64,
    /// Rule for size draws `n < 1` (R3).
    pub small_draw: SmallDraw,
    /// When a trial redraws size and orientation (R8).
    pub redraw: RedrawRule,
    /// The insertion engine (R7).
    pub engine: EngineKind,
}

impl Default for ModelParams {
    fn default() -> Self {
        Self {
            domain: 1.0,
            radius: 0.02,
            sigma2: 0.3,
            voxels: 256,
            d_min: None,
            fail_limit: 200_000,
            fail_limit_scales_with_volume: false,
            pressure: None,
            initial_step: 0.5,
            small_draw: SmallDraw::Clamp,
            redraw: RedrawRule::PerTrial,
            engine: EngineKind::Fast,
        }
    }
}

/// The paper's "press" setting, `p_x = p_y = p_z = 1` (R10).
pub const PRESS: [f64; 3] = [1.0, 1.0, 1.0];

impl ModelParams {
    /// The resolved minimal distance of approach `d_min` (default `2 L / N`).
    pub fn d_min(&self) -> f64 {
        self.d_min.unwrap_or(2.0 * self.domain / f64::from(self.voxels))
    }

    /// The conflict distance `D = 2r + d_min` (R6).
    pub fn conflict_distance(&self) -> f64 {
        2.0 * self.radius + self.d_min()
    }

    /// The resolved consecutive-failure limit (scaled with the volume when asked).
    pub fn resolved_fail_limit(&self) -> u64 {
        if self.fail_limit_scales_with_volume {
            let v = self.domain * self.domain * self.domain;
            ((self.fail_limit as f64) * v).round().max(1.0) as u64
        } else {
            self.fail_limit
        }
    }

    /// Checks every parameter against the powder and case it will run with.
    pub fn validate(&self, powder: &Powder, case: &Case) -> Result<(), ParamError> {
        let bad = |name: &'static str, value: String, why: &'static str| Err(ParamError::Invalid { name, value, why });
        if !(self.domain.is_finite() && self.domain > 0.0) {
            return bad("domain", self.domain.to_string(), "must be a positive number");
        }
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return bad("radius", self.radius.to_string(), "must be a positive number");
        }
        if !(self.sigma2.is_finite() && self.sigma2 >= 0.0) {
            return bad("sigma2", self.sigma2.to_string(), "must be a non-negative number");
        }
        if self.voxels < 2 || self.voxels > 4096 {
            return bad("voxels", self.voxels.to_string(), "must be between 2 and 4096");
        }
        if let Some(d) = self.d_min {
            if !(d.is_finite() && d > 0.0) {
                return bad("d_min", d.to_string(), "must be a positive number");
            }
        }
        if self.fail_limit == 0 {
            return bad("fail_limit", "0".into(), "must be at least 1");
        }
        if let Some(p) = self.pressure {
            if p.iter().any(|x| !(x.is_finite() && (0.0..=1.0).contains(x))) {
                return bad("pressure", format!("{p:?}"), "each probability must be in [0, 1]");
            }
        }
        if !(self.initial_step.is_finite() && self.initial_step > 0.0 && self.initial_step <= 1.0) {
            return bad("initial_step", self.initial_step.to_string(), "must be in (0, 1] (a fraction of L)");
        }
        if self.conflict_distance() >= 0.5 * self.domain {
            // Name the value the user set: an explicit d_min, else the radius.
            let (name, value) = match self.d_min {
                Some(d) => ("d_min", d),
                None => ("radius", self.radius),
            };
            return bad(name, value.to_string(), "2 r + d_min must be below half the domain side");
        }
        if powder.classes.is_empty() {
            return Err(ParamError::EmptyPowder(powder.name.clone()));
        }
        for (i, c) in powder.classes.iter().enumerate() {
            for (axis, &l) in c.mean_sides.iter().enumerate() {
                if !(l.is_finite() && l > 0.0) {
                    return Err(ParamError::Class { index: i, axis, value: l, why: "must be a positive number" });
                }
                if l >= self.domain {
                    return Err(ParamError::Class { index: i, axis, value: l, why: "a block larger than the domain" });
                }
            }
        }
        check_ranges(&case.ranges)
    }
}

fn check_ranges(r: &AngleRanges) -> Result<(), ParamError> {
    for (name, v) in [("theta_x", r.theta_x), ("theta_y", r.theta_y), ("theta_z", r.theta_z)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(ParamError::Invalid {
                name,
                value: v.to_string(),
                why: "an angle half-width must be a finite non-negative number (radians)",
            });
        }
        if v > std::f64::consts::PI {
            return Err(ParamError::Invalid {
                name,
                value: v.to_string(),
                why: "an angle half-width is at most π (radians: π already covers every angle; degrees?)",
            });
        }
    }
    Ok(())
}

/// A parameter that cannot run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// One scalar parameter is out of range.
    #[error("invalid {name} = {value}: {why}")]
    Invalid {
        /// The parameter's name as in the sweep file and on the command line.
        name: &'static str,
        /// The offending value.
        value: String,
        /// What would be valid.
        why: &'static str,
    },
    /// A size class's mean side is impossible.
    #[error("invalid size class {index}: mean side {axis_name} = {value}: {why}", axis_name = ["lx", "ly", "lz"][*axis])]
    Class {
        /// 0-based class index.
        index: usize,
        /// 0, 1, 2 for lx, ly, lz.
        axis: usize,
        /// The offending value.
        value: f64,
        /// What would be valid.
        why: &'static str,
    },
    /// A powder without classes.
    #[error("powder '{0}' has no size classes")]
    EmptyPowder(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok(p: &ModelParams) -> Result<(), ParamError> {
        p.validate(&Powder::builtin("bimodal1").unwrap(), &Case::builtin("I").unwrap())
    }

    #[test]
    fn defaults_are_the_papers_settings() {
        let p = ModelParams::default();
        // The SPEC's settings table and its R3 choices.
        assert_eq!((p.domain, p.radius, p.sigma2, p.voxels), (1.0, 0.02, 0.3, 256));
        assert_eq!((p.fail_limit, p.fail_limit_scales_with_volume, p.initial_step), (200_000, false, 0.5));
        assert_eq!((p.small_draw, p.redraw, p.pressure, p.d_min), (SmallDraw::Clamp, RedrawRule::PerTrial, None, None));
        assert_eq!(p.engine, EngineKind::Fast);
        assert_eq!(PRESS, [1.0; 3]);
        assert_eq!(p.d_min(), 2.0 / 256.0);
        assert_eq!(p.conflict_distance(), 0.04 + 2.0 / 256.0);
        assert_eq!(p.resolved_fail_limit(), 200_000);
        ok(&p).unwrap();
    }

    #[test]
    fn bad_values_name_the_parameter() {
        let p = ModelParams { radius: -0.1, ..Default::default() };
        assert!(ok(&p).unwrap_err().to_string().contains("radius = -0.1"));
        let p = ModelParams { fail_limit: 0, ..Default::default() };
        assert!(ok(&p).unwrap_err().to_string().contains("fail_limit = 0"));
        let p = ModelParams { domain: 0.1, ..Default::default() };
        let e = ok(&p).unwrap_err().to_string();
        assert!(e.contains("radius") || e.contains("larger than the domain"), "{e}");
        let case = Case { name: "x".into(), ranges: AngleRanges { theta_x: f64::NAN, ..Default::default() } };
        let e = ModelParams::default().validate(&Powder::builtin("fine").unwrap(), &case).unwrap_err();
        assert!(e.to_string().contains("theta_x = NaN"), "{e}");
        let big = Powder { name: "big".into(), classes: vec![crate::SizeClass { mean_sides: [1.5, 0.1, 0.1] }] };
        let e = ModelParams { domain: 1.0, ..Default::default() }.validate(&big, &Case::builtin("I").unwrap());
        assert!(e.unwrap_err().to_string().contains("lx = 1.5"));
    }

    #[test]
    fn fail_limit_scales_with_volume() {
        let p = ModelParams { domain: 2.0, fail_limit_scales_with_volume: true, ..Default::default() };
        assert_eq!(p.resolved_fail_limit(), 1_600_000);
    }
}
