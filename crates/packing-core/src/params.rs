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

/// The largest domain side in radii, `L / r` (the paper's is 50): 10 times the paper's side,
/// 1,000 times its volume (about 3 million blocks of the fine powder). A run's memory grows as
/// `(L / r)³`: the sieve of the fast engine alone takes 128 MiB there.
pub const MAX_SIDE_IN_RADII: f64 = 500.0;

/// The largest size variance `σ²` (units of `r²`; the paper's is 0.3). With
/// [`MAX_SIDE_IN_RADII`] it keeps every size table of R3 below 2¹⁶ entries.
pub const MAX_SIGMA2: f64 = 1e4;

impl ModelParams {
    /// The resolved minimal distance of approach `d_min` (default `2 L / N`).
    pub fn d_min(&self) -> f64 {
        self.d_min.unwrap_or(2.0 * self.domain / f64::from(self.voxels))
    }

    /// These parameters as a run applies them: `d_min` resolved ([`Self::d_min`]) and `F`
    /// resolved ([`Self::resolved_fail_limit`], the scaling then off). Two sets that resolve
    /// alike give the same run: `d_min = 0.0078125` written out is the paper's default.
    pub fn resolved(&self) -> ModelParams {
        ModelParams {
            d_min: Some(self.d_min()),
            fail_limit: self.resolved_fail_limit(),
            fail_limit_scales_with_volume: false,
            ..self.clone()
        }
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

    /// Mean sides that the size draw of R3 cannot follow, for a warning (the run is valid):
    /// a side is `(n + 1) r` with `n >= 1`, so a mean side below `2 r` gives blocks of side
    /// `2 r` in most draws (clamped or redrawn), thicker than asked. Each with its class's index.
    pub fn thin_sides(&self, powder: &Powder) -> Vec<(usize, String)> {
        let mut out = Vec::new();
        for (i, c) in powder.classes.iter().enumerate() {
            for (axis, &l) in c.mean_sides.iter().enumerate() {
                if l < 2.0 * self.radius {
                    let (name, side, least) = (&powder.name, ["lx", "ly", "lz"][axis], show(2.0 * self.radius));
                    out.push((i, format!(
                        "powder '{name}' class {i}: mean side {side} = {} is below the smallest block side 2 r = {least} (R3: \
                         sides are (n + 1) r with n >= 1), so its blocks come out about {least} thick; lower radius for thinner blocks",
                        show(l)
                    )));
                }
            }
        }
        out
    }

    /// The warnings of a block powder's sizes (the run is valid): [`ModelParams::thin_sides`],
    /// then [`ModelParams::wide_blocks`], each with the index of the class it is about.
    pub fn size_warnings(&self, powder: &Powder) -> Vec<(usize, String)> {
        [self.thin_sides(powder), self.wide_blocks(powder)].concat()
    }

    /// A warning for pressure runs whose first moves are under a tenth of `d_min` (the run is
    /// valid), for blocks (R9) and spheres (R17) alike. R9 halves a step only on a refused
    /// move, so a filler drifts `initial_step · L` per sweep until it meets another; the
    /// run's time grows about as `1 / initial_step` (measured, fine VI press: 0.2 s at 1e-3,
    /// 1.3 s at 1e-4, 16 s at 1e-5). Below about `1e-16` a move changes no coordinate, never
    /// conflicts, and no block ever freezes.
    pub fn short_step(&self) -> Option<String> {
        let first = self.initial_step * self.domain;
        let d_min = self.d_min();
        (self.pressure.is_some() && first < 0.1 * d_min).then(|| {
            format!(
                "initial_step = {}: first moves of initial_step · L = {} are under a tenth of d_min = {} (R9: a step is \
                 halved only when a move is refused), so the fillers crawl until they meet: the run's time grows \
                 about as 1 / initial_step",
                show(self.initial_step),
                show(first),
                show(d_min)
            )
        })
    }

    /// Classes whose blocks can reach across the domain, for a warning (the run is valid):
    /// with sides drawn up to 6 standard deviations above the mean (R3; one draw in about
    /// 10⁹ goes farther), the spheres' centres of a block span up to `(n − 1) r` per axis,
    /// and a span of `L − D` or more (along the diagonal, whatever the orientation) can put
    /// a sphere within `D` of its own block's periodic image, which R6 does not check. Each
    /// with its class's index.
    pub fn wide_blocks(&self, powder: &Powder) -> Vec<(usize, String)> {
        let (r, sd, d) = (self.radius, self.sigma2.sqrt(), self.conflict_distance());
        let reach = self.domain - d;
        let mut out = Vec::new();
        for (i, c) in powder.classes.iter().enumerate() {
            let span = |l: f64| ((l - r) / r + 6.0 * sd).floor().max(1.0) * r - r;
            let diagonal = c.mean_sides.iter().map(|&l| span(l).powi(2)).sum::<f64>().sqrt();
            if diagonal >= reach {
                out.push((
                    i,
                    format!(
                        "powder '{}' class {i}: its blocks' sphere centres can span {:.3} across (R3, 6 standard deviations \
                     above the mean sides), at least L - D = {:.3} (D = 2 r + d_min): such a block can come within D of its \
                     own periodic image, which R6 does not check; use a larger domain",
                        powder.name, diagonal, reach
                    ),
                ));
            }
        }
        out
    }

    /// The voxels' side `L / N` in units of the paper's, `1 / 256` (R11): 1 at the paper's
    /// settings, 2 for `L = 2` with the default `N = 256` (and `d_min = 2 L / N` doubles with
    /// it unless it is set).
    pub fn voxel_size_in_papers(&self) -> f64 {
        256.0 * self.domain / f64::from(self.voxels)
    }

    /// Checks every parameter against the powder and case it will run with: each in its
    /// range, and at most [`MAX_SIDE_IN_RADII`] radii along the side and a size variance of at
    /// most [`MAX_SIGMA2`], which bound the memory of a run and the size tables of R3.
    pub fn validate(&self, powder: &Powder, case: &Case) -> Result<(), ParamError> {
        let bad = |name: &'static str, value: String, why: &'static str| Err(ParamError::Invalid { name, value, why });
        if !(self.domain.is_finite() && self.domain > 0.0) {
            return bad("domain", show(self.domain), "must be a positive number");
        }
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return bad("radius", show(self.radius), "must be a positive number");
        }
        if !(self.sigma2.is_finite() && (0.0..=MAX_SIGMA2).contains(&self.sigma2)) {
            return bad("sigma2", show(self.sigma2), "must be in [0, 1e4] (a variance in units of r², the paper's is 0.3)");
        }
        // (A relative 1e-12 keeps an exact 500 radii, e.g. 9 / 0.018, from failing by rounding.)
        if self.domain / self.radius > MAX_SIDE_IN_RADII * (1.0 + 1e-12) {
            // Name the value the user changed: the radius if it is not the paper's, else L.
            let ratio = show(self.domain / self.radius);
            let (name, value) = if self.radius != ModelParams::default().radius {
                ("radius", format!("{} (domain / radius = {ratio})", show(self.radius)))
            } else {
                ("domain", format!("{} (domain / radius = {ratio})", show(self.domain)))
            };
            return bad(name, value, "domain / radius must be at most 500 (10 times the paper's; memory grows as its cube)");
        }
        if self.voxels < 2 || self.voxels > 4096 {
            return bad("voxels", self.voxels.to_string(), "must be between 2 and 4096");
        }
        if let Some(d) = self.d_min {
            if !(d.is_finite() && d > 0.0) {
                return bad("d_min", show(d), "must be a positive number");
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
            return bad("initial_step", show(self.initial_step), "must be in (0, 1] (a fraction of L)");
        }
        if self.conflict_distance() >= 0.5 * self.domain {
            // Name the value the user set (a sweep file's message points at its key): an
            // explicit d_min; else, with d_min = 2 L / N, the voxels when that alone is at
            // least 2 r (so coarse a grid that no domain takes it), the radius if it is not
            // the paper's, and otherwise the domain, too small for the paper's radius.
            let (name, value) = match self.d_min {
                Some(d) => ("d_min", show(d)),
                None if self.d_min() >= 2.0 * self.radius => ("voxels", self.voxels.to_string()),
                None if self.radius != ModelParams::default().radius => ("radius", show(self.radius)),
                None => ("domain", show(self.domain)),
            };
            return bad(name, value, "2 r + d_min must be below half the domain side");
        }
        if powder.classes.is_empty() {
            return Err(ParamError::EmptyPowder(powder.name.clone()));
        }
        for (i, c) in powder.classes.iter().enumerate() {
            for (axis, &l) in c.mean_sides.iter().enumerate() {
                if !(l.is_finite() && l > 0.0) {
                    return Err(ParamError::Class { index: i, axis, value: l, why: "must be a positive number" });
                }
                // (Equal to L is refused too: such blocks reach across the domain, and R6 never checks a block
                // against its own periodic image.)
                if l >= self.domain {
                    return Err(ParamError::Class { index: i, axis, value: l, why: "must be smaller than the domain side L" });
                }
            }
        }
        check_ranges(&case.ranges)
    }
}

/// A parameter's value for a message: as written for ordinary magnitudes, in exponent form for
/// huge and tiny ones (`1e300`, not three hundred digits).
pub fn show(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-6..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

fn check_ranges(r: &AngleRanges) -> Result<(), ParamError> {
    for (name, v) in [("theta_x", r.theta_x), ("theta_y", r.theta_y), ("theta_z", r.theta_z)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(ParamError::Invalid {
                name,
                value: show(v),
                why: "an angle half-width must be a finite non-negative number (radians)",
            });
        }
        if v > std::f64::consts::PI {
            return Err(ParamError::Invalid {
                name,
                value: show(v),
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
        assert!(e.contains("radius") || e.contains("smaller than the domain side"), "{e}");
        let case = Case { name: "x".into(), ranges: AngleRanges { theta_x: f64::NAN, ..Default::default() } };
        let e = ModelParams::default().validate(&Powder::builtin("fine").unwrap(), &case).unwrap_err();
        assert!(e.to_string().contains("theta_x = NaN"), "{e}");
        let big = Powder { name: "big".into(), classes: vec![crate::SizeClass { mean_sides: [1.5, 0.1, 0.1] }] };
        let e = ModelParams { domain: 1.0, ..Default::default() }.validate(&big, &Case::builtin("I").unwrap());
        assert!(e.unwrap_err().to_string().contains("lx = 1.5"));
        // A mean side equal to L is refused as well, and the message says the rule (it said
        // "a block larger than the domain" of a block exactly as long as the domain).
        let equal = Powder { name: "equal".into(), classes: vec![crate::SizeClass { mean_sides: [0.1, 1.0, 0.1] }] };
        let e = ModelParams { domain: 1.0, ..Default::default() }.validate(&equal, &Case::builtin("I").unwrap());
        let e = e.unwrap_err().to_string();
        assert_eq!(e, "invalid size class 0: mean side ly = 1: must be smaller than the domain side L");
    }

    /// The bounds that keep a run's memory and its size tables finite (a review found
    /// `sigma2 = 1e300` and `domain = 1e6` accepted, then aborting on allocation): each
    /// limit itself is accepted, the next value above it is not, and huge values show in
    /// exponent form.
    #[test]
    fn memory_bounds_are_checked() {
        let powder = Powder::builtin("fine").unwrap();
        let ok = |p: &ModelParams| p.validate(&powder, &Case::builtin("I").unwrap());
        // (`f64::next_up` is newer than the crate's rust-version.)
        let next_up = |x: f64| f64::from_bits(x.to_bits() + 1);
        let at = |sigma2: f64, domain: f64| ModelParams { sigma2, domain, ..Default::default() };
        ok(&at(MAX_SIGMA2, 1.0)).unwrap();
        ok(&at(0.3, MAX_SIDE_IN_RADII * 0.02)).unwrap();
        let e = ok(&at(1e300, 1.0)).unwrap_err().to_string();
        assert!(e.contains("sigma2 = 1e300"), "{e}");
        assert!(ok(&at(next_up(MAX_SIGMA2), 1.0)).is_err());
        let e = ok(&at(0.3, 1e6)).unwrap_err().to_string();
        assert!(e.contains("domain = 1000000 (domain / radius = 50000000)"), "{e}");
        assert!(ok(&at(0.3, MAX_SIDE_IN_RADII * 0.02 * (1.0 + 1e-9))).is_err());
        // 9 / 0.018 is 500 plus rounding: accepted; a radius the user set is the one named.
        ok(&ModelParams { domain: 9.0, radius: 0.018, ..Default::default() }).unwrap();
        let e = ok(&ModelParams { radius: 0.001, ..Default::default() }).unwrap_err().to_string();
        assert!(e.contains("invalid radius = 0.001 (domain / radius = 1000)"), "{e}");
        // The largest tables allowed fit the u16 indices of the guide tables.
        let class = crate::SizeClass { mean_sides: [MAX_SIDE_IN_RADII * 0.02 * 0.99; 3] };
        let t = crate::sizes::SizeTable::new(&class, 0.02, MAX_SIGMA2, SmallDraw::Clamp);
        assert!(t.probabilities(0).len() < u16::MAX as usize, "{}", t.probabilities(0).len());
    }

    /// A conflict distance `2 r + d_min` of half the domain or more names the parameter the
    /// user set (a review found `voxels = 4` and `[sweep] domain = [1.0, 0.05]` blamed on the
    /// radius, which the sweep file did not set, so its message had no line).
    #[test]
    fn a_too_large_conflict_distance_names_what_was_set() {
        let named = |p: ModelParams| ok(&p).unwrap_err().to_string();
        let e = named(ModelParams { voxels: 4, ..Default::default() });
        assert_eq!(e, "invalid voxels = 4: 2 r + d_min must be below half the domain side");
        let e = named(ModelParams { domain: 0.05, ..Default::default() });
        assert_eq!(e, "invalid domain = 0.05: 2 r + d_min must be below half the domain side");
        let e = named(ModelParams { radius: 0.3, ..Default::default() });
        assert_eq!(e, "invalid radius = 0.3: 2 r + d_min must be below half the domain side");
        let e = named(ModelParams { d_min: Some(0.5), voxels: 4, ..Default::default() });
        assert_eq!(e, "invalid d_min = 0.5: 2 r + d_min must be below half the domain side");
    }

    /// A mean side below `2 r` is named (the built-in powders have none).
    #[test]
    fn thin_sides_are_named() {
        let p = ModelParams::default();
        for powder in Powder::builtins() {
            assert_eq!(p.thin_sides(&powder), [], "{}", powder.name);
        }
        let flake = Powder { name: "flake".into(), classes: vec![crate::SizeClass { mean_sides: [0.2, 0.2, 0.01] }] };
        let w = p.thin_sides(&flake);
        assert_eq!(w.len(), 1);
        assert_eq!(w[0].0, 0);
        assert!(w[0].1.contains("class 0: mean side lz = 0.01 is below the smallest block side 2 r = 0.04"), "{}", w[0].1);
        let two = Powder {
            name: "two".into(),
            classes: [[0.2, 0.2, 0.12], [0.2, 0.02, 0.12]].map(|m| crate::SizeClass { mean_sides: m }).into(),
        };
        assert_eq!(p.thin_sides(&two).iter().map(|w| w.0).collect::<Vec<_>>(), [1], "the class's index");
        assert!(ModelParams { radius: 0.004, ..p }.thin_sides(&flake).is_empty());
    }

    /// Blocks that can reach across the domain are named: none of the built-in powders at the
    /// paper's settings; bimodal1's large class at `L = 0.21`, where its mean side 0.2 is
    /// allowed and draws of 0.22 are common.
    #[test]
    fn wide_blocks_are_named() {
        let p = ModelParams::default();
        for powder in Powder::builtins() {
            assert_eq!(p.wide_blocks(&powder), [], "{}", powder.name);
        }
        let bimodal1 = Powder::builtin("bimodal1").unwrap();
        let small = ModelParams { domain: 0.21, voxels: 54, ..p };
        let w = small.wide_blocks(&bimodal1);
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!(w[0].0, 0);
        assert!(w[0].1.starts_with("powder 'bimodal1' class 0: its blocks' sphere centres can span"), "{}", w[0].1);
        // The 6-σ span of class 0: (floor(9 + 6 √0.3) - 1) r = 11 r per axis on x and y,
        // (floor(5 + 6 √0.3) - 1) r = 7 r on z: √(2 · 0.22² + 0.14²) = 0.3412.
        let span = (2.0 * 0.22f64.powi(2) + 0.14f64.powi(2)).sqrt();
        let at = |domain: f64| ModelParams { domain, voxels: 256, d_min: Some(0.01), ..p }.wide_blocks(&bimodal1).len();
        assert_eq!((at(span + 0.05 - 1e-9), at(span + 0.05 + 1e-9)), (1, 0), "L - D against the span, D = 0.05");
    }

    /// Short first steps are named for pressure runs only, strictly below a tenth of `d_min`.
    #[test]
    fn short_steps_are_named() {
        let press = ModelParams { pressure: Some([1.0; 3]), ..Default::default() };
        assert_eq!(press.short_step(), None, "the paper's 0.5");
        // d_min = 2/256 = 0.0078125: a tenth is 0.00078125, and `0.1 * d_min` rounds to the
        // same double as that literal (a power-of-two scaling of 0.1), so this is the boundary.
        assert_eq!(0.1 * press.d_min(), 0.00078125);
        assert_eq!(ModelParams { initial_step: 0.00078125, ..press }.short_step(), None, "exactly a tenth");
        assert_eq!(ModelParams { initial_step: 0.00079, ..press }.short_step(), None);
        let w = ModelParams { initial_step: 0.00078, ..press }.short_step().expect("under a tenth of d_min");
        assert!(w.starts_with("initial_step = 0.00078: first moves of initial_step · L = 0.00078 are under"), "{w}");
        assert!(w.contains("d_min = 0.0078125"), "{w}");
        let bigger = ModelParams { domain: 2.0, voxels: 512, initial_step: 0.0003, ..press };
        assert!(bigger.short_step().unwrap().contains("initial_step · L = 0.0006 "), "{:?}", bigger.short_step());
        assert_eq!(ModelParams { initial_step: 1e-300, ..Default::default() }.short_step(), None, "no pressure");
    }

    #[test]
    fn parameters_that_run_alike_resolve_alike() {
        let paper = ModelParams::default();
        let written = ModelParams { d_min: Some(2.0 / 256.0), ..ModelParams::default() };
        assert_ne!(written, paper);
        assert_eq!(written.resolved(), paper.resolved());
        let scaled_at_one = ModelParams { fail_limit_scales_with_volume: true, ..ModelParams::default() };
        assert_eq!(scaled_at_one.resolved(), paper.resolved(), "F · 1³ is F");
        let scaled = ModelParams { domain: 2.0, fail_limit_scales_with_volume: true, ..ModelParams::default() };
        let explicit = ModelParams { domain: 2.0, fail_limit: 1_600_000, ..ModelParams::default() };
        assert_eq!(scaled.resolved(), explicit.resolved());
        assert_ne!(ModelParams { d_min: Some(0.005), ..ModelParams::default() }.resolved(), paper.resolved());
        assert_ne!(ModelParams { voxels: 512, ..ModelParams::default() }.resolved(), paper.resolved(), "d_min follows N");
    }

    #[test]
    fn fail_limit_scales_with_volume() {
        let p = ModelParams { domain: 2.0, fail_limit_scales_with_volume: true, ..Default::default() };
        assert_eq!(p.resolved_fail_limit(), 1_600_000);
    }
}
