//! Spherical fillers, the paper's Table 6 (SPEC R17): the same powders, size draw, insertion
//! loop, pressure and voxel measures as the blocks, with spheres.
//!
//! - A sphere of class `c` has diameter `d = (n + 1) r`, `n` drawn as in R3 from the class's
//!   longest mean side ([`DiameterTable`]; or rounded instead, [`SphereSpec::diameter`]); its
//!   centre is uniform in the periodic domain.
//! - Two spheres conflict when their minimum-image centre distance is at most
//!   `(d_i + d_j) / 2 + d_min` ([`conflict`]).
//! - A class ends after [`SphereSpec::fail_limit`] consecutive failed trials (default
//!   [`SPHERE_FAIL_LIMIT`] = 2,000,000, the paper's; [`ModelParams::fail_limit`], the blocks'
//!   `F`, is not used; `fail_limit_scales_with_volume` scales this one the same way).
//! - Pressure (R9) moves the sphere's centre: an axis uniform in x, y, z, toward the centre
//!   (`-1` if the centre's coordinate is `> L/2`, else `+1`) with probability `p_a`, the step
//!   halved on a refused move, the sphere frozen the first time a step falls below `d_min`;
//!   one sweep over the active spheres in placement order after every failed trial.
//! - Voxels (R11, R12): "touched" when the sphere overlaps the voxel with positive volume,
//!   "centre" when the voxel centre is strictly inside; the exact fraction is
//!   `Σ (π/6) d³ / L³` (spheres never overlap). See [`SphereFractions`].
//!
//! Parameters of [`ModelParams`] that apply: `domain`, `radius`, `sigma2`, `voxels`, `d_min`,
//! `fail_limit_scales_with_volume`, `pressure`, `initial_step`, `small_draw`, `redraw`
//! (`per_block` keeps a drawn diameter until it is placed) and `engine` (`fast` uses the exact
//! [`Prefilter`], `reference` the plain cell-list check; both draw the same random numbers in
//! the same order, so they give the same packing for a seed). Orientation cases do not apply.
//!
//! ```
//! use packing_core::spheres::{run_spheres, SphereFractions, SphereSpec};
//! use packing_core::{ModelParams, Powder, Silent};
//!
//! let spec = SphereSpec { fail_limit: 2_000, ..SphereSpec::new(ModelParams::default(), Powder::builtin("fine").unwrap()) };
//! let packing = run_spheres(&spec, 7, &mut Silent).unwrap();
//! let phi = SphereFractions::of(&packing);
//! assert!(packing.spheres.len() > 100);
//! assert!(phi.phi_exact > 0.1 && phi.phi_touched > phi.phi_exact);
//! ```

mod bits;
mod check;
mod diameter;
mod grid;
mod insertion;
mod io;
mod prefilter;
mod pressure;
mod skip;
mod voxel;

#[cfg(test)]
mod tests;

pub use check::find_overlap;
pub use diameter::{longest_side, DiameterRule, DiameterTable};
pub use grid::{conflict, SphereGrid};
pub use insertion::run_spheres;
pub use io::{read_spheres, write_spheres, SphereResult, SphereRow, SPHERE_MODEL_VERSION};
pub use prefilter::Prefilter;
pub use voxel::{mark_sphere, SphereFractions};

use crate::domain::PeriodicBox;
use crate::kinetics::Kinetics;
use crate::params::{ModelParams, ParamError};
use crate::powder::{Case, Powder};
use crate::rsa::RsaStats;
use serde::{Deserialize, Serialize};

/// The paper's consecutive-failure limit for spheres (its Table 6 caption).
pub const SPHERE_FAIL_LIMIT: u64 = 2_000_000;

/// [`SPHERE_FAIL_LIMIT`], for `#[serde(default = ...)]`.
pub fn default_sphere_fail_limit() -> u64 {
    SPHERE_FAIL_LIMIT
}

/// What one sphere realization runs (the seed comes separately).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSpec {
    /// Model parameters (see the module docs for those that apply).
    pub params: ModelParams,
    /// The powder: each class's longest mean side sets its mean diameter.
    pub powder: Powder,
    /// Consecutive failed trials that end a class, `F` for spheres (default 2,000,000).
    #[serde(default = "default_sphere_fail_limit")]
    pub fail_limit: u64,
    /// How `n` comes from the Gaussian draw: `floor` (R3, the default) or `round` (mean
    /// diameter equal to the longest side). Left out of the record when `floor`, so the
    /// parameter hashes of earlier sweeps stay valid.
    #[serde(default, skip_serializing_if = "DiameterRule::is_floor")]
    pub diameter: DiameterRule,
}

impl SphereSpec {
    /// A spec with the paper's sphere limit `F = 2,000,000`.
    pub fn new(params: ModelParams, powder: Powder) -> Self {
        Self { params, powder, fail_limit: SPHERE_FAIL_LIMIT, diameter: DiameterRule::Floor }
    }

    /// The resolved limit: `fail_limit`, times `(L / 1)³` when
    /// `params.fail_limit_scales_with_volume` is set (as for blocks).
    pub fn resolved_fail_limit(&self) -> u64 {
        let p = ModelParams { fail_limit: self.fail_limit, ..self.params.clone() };
        p.resolved_fail_limit()
    }

    /// The diameter distribution of each class.
    pub fn diameter_tables(&self) -> Vec<DiameterTable> {
        let p = &self.params;
        let rule = self.diameter;
        self.powder.classes.iter().map(|c| DiameterTable::with_rule(c, p.radius, p.sigma2, p.small_draw, rule)).collect()
    }

    /// Checks the parameters: those of [`ModelParams::validate`], the limit, and that the
    /// largest drawable sphere's conflict distance `d_max + d_min` stays below `L / 2`
    /// (the minimum image must be the only image in reach).
    pub fn validate(&self) -> Result<(), ParamError> {
        let aligned = Case::builtin("I").expect("case I is built in");
        let p = ModelParams { fail_limit: self.fail_limit, ..self.params.clone() };
        p.validate(&self.powder, &aligned)?;
        for (index, table) in self.diameter_tables().iter().enumerate() {
            let d = table.max_diameter();
            if d + p.d_min() >= 0.5 * p.domain {
                let class = &self.powder.classes[index];
                let axis = (0..3).max_by(|&a, &b| class.mean_sides[a].total_cmp(&class.mean_sides[b])).unwrap_or(0);
                return Err(ParamError::Class {
                    index,
                    axis,
                    value: class.mean_sides[axis],
                    why: "spheres this large can reach two images of each other (largest diameter + d_min must be below L/2)",
                });
            }
        }
        Ok(())
    }
}

/// A placed sphere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sphere {
    /// Class index (0-based).
    pub class: u32,
    /// Diameter `d = (n + 1) r`.
    pub diameter: f64,
    /// Centre, wrapped into `[0, L)³`.
    pub centre: [f64; 3],
}

impl Sphere {
    /// Its volume `(π/6) d³`.
    pub fn volume(&self) -> f64 {
        std::f64::consts::FRAC_PI_6 * self.diameter.powi(3)
    }
}

/// A finished sphere realization.
#[derive(Debug, Clone)]
pub struct SpherePacking {
    /// What ran.
    pub spec: SphereSpec,
    /// The realization's seed.
    pub seed: u64,
    /// Placed spheres in placement order, at their final positions.
    pub spheres: Vec<Sphere>,
    /// Counters (`sieve_rejections` counts the trials and moves the prefilter rejected).
    pub stats: RsaStats,
    /// The exact packing fraction against trials and time (R16); `blocks` counts spheres.
    pub kinetics: Kinetics,
}

impl SpherePacking {
    /// Spheres of each class.
    pub fn counts(&self) -> Vec<usize> {
        let mut c = vec![0; self.spec.powder.classes.len()];
        for s in &self.spheres {
            c[s.class as usize] += 1;
        }
        c
    }

    /// The periodic domain.
    pub fn domain(&self) -> PeriodicBox {
        PeriodicBox::new(self.spec.params.domain)
    }
}
