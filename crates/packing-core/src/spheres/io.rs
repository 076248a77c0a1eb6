//! Outputs of a sphere realization: the sphere table (`spheres.csv`) and the result record
//! (`result.json`), on the pattern of [`crate::io`]. Writers take any `io::Write`.
//!
//! `spheres.csv` has the header `class,diameter,x,y,z`: class index (0-based), diameter and
//! wrapped centre, floats in shortest round-trip form.

use super::{DiameterRule, SphereFractions, SpherePacking};
use crate::kinetics::KineticsPoint;
use crate::params::{EngineKind, RedrawRule, SmallDraw};
use crate::powder::SizeClass;
use serde::{Deserialize, Serialize};
use std::io;

/// The model version written into every sphere result; bump it when outputs change for a seed.
pub const SPHERE_MODEL_VERSION: &str = concat!("packing-core ", env!("CARGO_PKG_VERSION"), " spheres 3");

/// One row of `spheres.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SphereRow {
    /// Class index (0-based).
    pub class: u32,
    /// Diameter.
    pub diameter: f64,
    /// Centre, x.
    pub x: f64,
    /// Centre, y.
    pub y: f64,
    /// Centre, z.
    pub z: f64,
}

/// Writes `spheres.csv`.
pub fn write_spheres<W: io::Write>(packing: &SpherePacking, out: W) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_writer(out);
    for s in &packing.spheres {
        let [x, y, z] = s.centre;
        w.serialize(SphereRow { class: s.class, diameter: s.diameter, x, y, z })?;
    }
    w.flush()?;
    Ok(())
}

/// Reads `spheres.csv` back.
pub fn read_spheres<R: io::Read>(input: R) -> Result<Vec<SphereRow>, crate::io::TableError> {
    crate::io::read_table(input)
}

/// The contents of a sphere realization's `result.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SphereResult {
    /// Model version that produced it.
    pub version: String,
    /// Always `"spheres"`.
    pub shape: String,
    /// The realization's seed.
    pub seed: u64,
    /// Powder name.
    pub powder: String,
    /// The classes' mean sides, in order (the longest sets the mean diameter).
    pub classes: Vec<SizeClass>,
    /// Each class's mean diameter `E[(n + 1) r]` under the size draw.
    pub mean_diameters: Vec<f64>,
    /// The diameter rule, written only when it is `round` (absent: `floor`).
    #[serde(default, skip_serializing_if = "DiameterRule::is_floor")]
    pub diameter: DiameterRule,
    /// Pressure `p`, or null without diffusion.
    pub pressure: Option<[f64; 3]>,
    /// Domain side `L`.
    pub domain: f64,
    /// Lattice spacing `r` of the size draw.
    pub radius: f64,
    /// Size variance `σ²`.
    pub sigma2: f64,
    /// Voxels per side `N`.
    pub voxels: u32,
    /// Resolved `d_min`.
    pub d_min: f64,
    /// Resolved consecutive-failure limit `F` for spheres.
    pub fail_limit: u64,
    /// Initial step as a fraction of `L`.
    pub initial_step: f64,
    /// Small-draw rule.
    pub small_draw: SmallDraw,
    /// Redraw rule.
    pub redraw: RedrawRule,
    /// Engine.
    pub engine: EngineKind,
    /// Touched-voxel packing fraction (the paper's convention).
    pub phi_touched: f64,
    /// Centre-convention packing fraction.
    pub phi_centre: f64,
    /// Exact volume fraction.
    pub phi_exact: f64,
    /// Spheres per class.
    pub counts: Vec<usize>,
    /// Touched-voxel fraction per class.
    pub densities_touched: Vec<f64>,
    /// Centre-convention fraction per class.
    pub densities_centre: Vec<f64>,
    /// Exact volume fraction per class.
    pub densities_exact: Vec<f64>,
    /// Insertion trials.
    pub trials: u64,
    /// Insertion trials per class.
    pub trials_per_class: Vec<u64>,
    /// Trials and moves the prefilter rejected (0 for the reference engine).
    pub prefilter_rejections: u64,
    /// Diffusion sweeps.
    pub sweeps: u64,
    /// Trial moves attempted.
    pub move_attempts: u64,
    /// Trial moves applied.
    pub moves: u64,
    /// Wall-clock seconds of the generation (not deterministic).
    pub elapsed_s: f64,
    /// Kinetics samples (`phi_nominal` is the exact fraction; `time_s` is not deterministic).
    pub kinetics: Vec<KineticsPoint>,
}

impl SphereResult {
    /// Assembles the record of a finished realization.
    pub fn new(packing: &SpherePacking, f: &SphereFractions) -> Self {
        let spec = &packing.spec;
        let p = &spec.params;
        let s = &packing.stats;
        SphereResult {
            version: SPHERE_MODEL_VERSION.to_string(),
            shape: "spheres".to_string(),
            seed: packing.seed,
            powder: spec.powder.name.clone(),
            classes: spec.powder.classes.clone(),
            mean_diameters: spec.diameter_tables().iter().map(|t| t.mean()).collect(),
            diameter: spec.diameter,
            pressure: p.pressure,
            domain: p.domain,
            radius: p.radius,
            sigma2: p.sigma2,
            voxels: p.voxels,
            d_min: p.d_min(),
            fail_limit: spec.resolved_fail_limit(),
            initial_step: p.initial_step,
            small_draw: p.small_draw,
            redraw: p.redraw,
            engine: p.engine,
            phi_touched: f.phi_touched,
            phi_centre: f.phi_centre,
            phi_exact: f.phi_exact,
            counts: packing.counts(),
            densities_touched: f.densities_touched.clone(),
            densities_centre: f.densities_centre.clone(),
            densities_exact: f.densities_exact.clone(),
            trials: s.trials,
            trials_per_class: s.trials_per_class.clone(),
            prefilter_rejections: s.sieve_rejections,
            sweeps: s.sweeps,
            move_attempts: s.move_attempts,
            moves: s.moves,
            elapsed_s: s.elapsed_s,
            kinetics: packing.kinetics.points.clone(),
        }
    }

    /// A copy with the wall-clock fields zeroed, for comparing runs.
    pub fn without_wall_clock(&self) -> Self {
        let mut r = self.clone();
        r.elapsed_s = 0.0;
        for k in &mut r.kinetics {
            k.time_s = 0.0;
        }
        r
    }
}
