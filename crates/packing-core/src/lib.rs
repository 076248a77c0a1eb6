//! Random packings of small blocks: the model of Sergi, D'Angelo, Scocchi and Ortona,
//! "Random packing of small blocks", as stated rule by rule in the project's SPEC (R1–R17).
//!
//! Blocks are lattices of sphere centres (each standing for an axis-aligned cube of side
//! `2r`) with Gaussian sizes and uniform orientations, added by random sequential addition
//! class by class, optionally followed by a drifted diffusion ("pressure") after every
//! failed trial. A finished [`Packing`] is measured on an `N³` voxel grid ([`Fractions`]).
//!
//! ```
//! use packing_core::{run, Case, Fractions, ModelParams, Powder, RunSpec, Silent};
//!
//! let spec = RunSpec {
//!     params: ModelParams { fail_limit: 200, ..ModelParams::default() },
//!     powder: Powder::builtin("granular").unwrap(),
//!     case: Case::builtin("I").unwrap(),
//! };
//! let packing = run(&spec, 7, &mut Silent).unwrap();
//! let phi = Fractions::of(&packing);
//! assert!(packing.blocks.len() > 10);
//! assert!(phi.phi_touched > 0.05 && phi.phi_exact.is_some());
//! ```

pub mod analysis;
pub mod bitgrid;
pub mod block;
pub mod check;
pub mod domain;
pub mod image;
pub mod index;
pub mod io;
pub mod kinetics;
pub mod params;
pub mod powder;
mod pressure;
pub mod random;
pub mod rsa;
pub mod sizes;
pub mod spheres;
pub mod voxel;

pub use block::{Block, BlockShape, Orientation};
pub use domain::PeriodicBox;
pub use image::VoxelImage;
pub use io::{BlockRow, RunResult, MODEL_VERSION};
pub use params::{EngineKind, ModelParams, ParamError, RedrawRule, SmallDraw, PRESS};
pub use powder::{AngleRanges, Case, Powder, SizeClass};
pub use rsa::{run, Observer, Packing, Progress, RsaStats, RunError, RunSpec, Silent};
pub use voxel::{Convention, Fractions, VoxelGrid};
