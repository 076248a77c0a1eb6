//! The command line (clap derive). Parsing only: resolving flags into a model run happens in
//! [`crate::single`].

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Random packings of small blocks (Sergi et al.): one realization, or whole sweeps.
#[derive(Debug, Parser)]
#[command(name = "sweep", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one realization and write blocks.csv (spheres.csv), result.json and the analyses into a folder.
    Single(SingleArgs),
    /// List a sweep's realizations: id, seed and status.
    Plan(PlanArgs),
    /// Run a sweep's pending realizations in parallel, then aggregate.
    Run(RunArgs),
    /// Count a sweep's done, pending, stale, failed and damaged realizations.
    Status(SweepArgs),
    /// Write summary.csv, timing.csv and paper_comparison.csv from the finished realizations.
    Aggregate(AggregateArgs),
    /// Write report.md (the paper's tables and figures) into a sweep's results folder.
    Report(ReportArgs),
    /// Write the voxel image (voxels.npy) of a finished realization from its folder's files.
    Image(ImageArgs),
}

/// `sweep image`.
#[derive(Debug, Args)]
pub struct ImageArgs {
    /// A realization's folder: `sweep single`'s --out, or results/<name>/realizations/<id>.
    #[arg(value_name = "REALIZATION_DIR")]
    pub dir: PathBuf,
    /// Which voxels a filler claims (SPEC R11).
    #[arg(long, value_enum, value_name = "CONVENTION")]
    pub convention: VoxelImageArg,
    /// The file to write (default: REALIZATION_DIR/voxels.npy).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Replace the file if it exists (e.g. the image a sweep wrote with the other convention).
    #[arg(long)]
    pub force: bool,
}

/// The sweep file and its results folder (every sweep subcommand).
#[derive(Debug, Args, Clone)]
pub struct SweepArgs {
    /// The sweep file (TOML), e.g. sweeps/smoke.toml.
    pub file: PathBuf,
    /// Results folder; the sweep writes into <DIR>/<name>/.
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub results: PathBuf,
}

/// Which realizations of the plan to act on.
#[derive(Debug, Args, Clone, Default)]
pub struct Selection {
    /// Only realizations matching every comma-separated term: `key=value` on powder, shape,
    /// case, pressure, replica or group (exact), or a substring of the id.
    #[arg(long, value_name = "FILTER")]
    pub only: Option<String>,
    /// Shard K of N (1-based): every N-th realization of the plan, starting at the K-th.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
}

/// `sweep plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Sweep file and results folder.
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// Which realizations.
    #[command(flatten)]
    pub select: Selection,
}

/// `sweep run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Sweep file and results folder.
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// Which realizations.
    #[command(flatten)]
    pub select: Selection,
    /// Worker threads (default: RAYON_NUM_THREADS when set to a positive integer, else all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Re-run stale realizations: those whose result was made with other parameters or by
    /// another model version.
    #[arg(long)]
    pub rerun_stale: bool,
    /// Folder of the paper's reference tables, for paper_comparison.csv (default: the workspace's
    /// ../shared/reference).
    #[arg(long, value_name = "DIR")]
    pub reference: Option<PathBuf>,
}

/// `sweep aggregate`.
#[derive(Debug, Args)]
pub struct AggregateArgs {
    /// Sweep file and results folder.
    #[command(flatten)]
    pub sweep: SweepArgs,
    /// Folder of the paper's reference tables (default: the workspace's ../shared/reference).
    #[arg(long, value_name = "DIR")]
    pub reference: Option<PathBuf>,
}

/// `sweep report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// A sweep's results folder, e.g. results/paper-table3.
    #[arg(value_name = "RESULTS_DIR")]
    pub dir: PathBuf,
    /// Folder of the paper's reference tables (default: the workspace's ../shared/reference).
    #[arg(long, value_name = "DIR")]
    pub reference: Option<PathBuf>,
}

/// `sweep single`: one realization.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct SingleArgs {
    /// Powder: bimodal1 (the default), bimodal2, bimodal3, granular, fine; with --class, the
    /// custom powder's name (default "custom"; not a built-in name).
    #[arg(long)]
    pub powder: Option<String>,
    /// A custom size class "lx,ly,lz" (mean sides); repeat for more classes, in order.
    #[arg(long = "class", value_name = "LX,LY,LZ")]
    pub classes: Vec<String>,
    /// Filler shape: the paper's blocks, or spheres (SPEC R17; no case, F = 2,000,000
    /// unless --fail-limit is given).
    #[arg(long, value_enum, default_value = "blocks")]
    pub shape: ShapeArg,
    /// Spheres only: how a sphere's n is rounded from its Gaussian draw: floor (SPEC R3/R17,
    /// mean diameter about l - r/2) or round (mean diameter l, as the paper's Table 6 says).
    #[arg(long, value_enum, value_name = "RULE")]
    pub diameter: Option<DiameterArg>,
    /// Orientation case: I, II, III, IV, V, VI (default I; blocks only).
    #[arg(long = "case")]
    pub case: Option<String>,
    /// Custom angle half-widths "theta_x,theta_y,theta_z" in radians (instead of --case).
    #[arg(long, value_name = "TX,TY,TZ")]
    pub angles: Option<String>,
    /// Pressure: bare flag for the paper's p = 1 on every axis, or "px,py,pz".
    #[arg(long, num_args = 0..=1, default_missing_value = "1,1,1", value_name = "PX,PY,PZ")]
    pub pressure: Option<String>,
    /// The realization's seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder (created, with its parents, if need be).
    #[arg(long)]
    pub out: PathBuf,
    /// Model parameter overrides.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Which analysis files to write.
    #[command(flatten)]
    pub analysis: AnalysisArgs,
}

/// The analysis files of `sweep single` (all written by default, with the paper's settings).
#[derive(Debug, Args, Default, Clone)]
pub struct AnalysisArgs {
    /// Do not write rdf.csv (R13).
    #[arg(long)]
    pub no_rdf: bool,
    /// Do not compute R15: no correlation.csv, no R15 means in orientation.csv.
    #[arg(long)]
    pub no_correlation: bool,
    /// Do not write orientation.csv (R14).
    #[arg(long)]
    pub no_orientation: bool,
    /// Do not write kinetics.csv (R16 samples).
    #[arg(long)]
    pub no_kinetics: bool,
    /// R13 and R15 up to this distance (domain units, at most L/2; default: the paper's L/2).
    #[arg(long, value_name = "R")]
    pub r_max: Option<f64>,
    /// The blocks of R15: "paper" (class 0 for bimodal1, else all; the default), "all", or a
    /// class index. Not with --shape spheres (they have no orientations).
    #[arg(long, value_name = "paper|all|K")]
    pub correlation_class: Option<String>,
    /// Also write voxels.npy, the label of every voxel (0 matrix, c + 1 class c), under this
    /// convention of SPEC R11 (N³ bytes: 16 MiB at N = 256).
    #[arg(long, value_enum, value_name = "CONVENTION")]
    pub voxel_image: Option<VoxelImageArg>,
}

/// `--voxel-image`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum VoxelImageArg {
    /// The paper's voxels: any overlap with a filler (its phi).
    Touched,
    /// The voxels whose centre lies inside a filler (close to the true volume fraction).
    Centre,
}

impl From<VoxelImageArg> for packing_core::Convention {
    fn from(a: VoxelImageArg) -> Self {
        match a {
            VoxelImageArg::Touched => packing_core::Convention::Touched,
            VoxelImageArg::Centre => packing_core::Convention::Centre,
        }
    }
}

/// Overrides of the model's parameters (defaults: the paper's settings).
#[derive(Debug, Args, Default, Clone)]
pub struct ModelArgs {
    /// Domain side L.
    #[arg(long)]
    pub domain: Option<f64>,
    /// Sphere radius r.
    #[arg(long)]
    pub radius: Option<f64>,
    /// Size variance sigma².
    #[arg(long)]
    pub sigma2: Option<f64>,
    /// Voxels per side N.
    #[arg(long)]
    pub voxels: Option<u32>,
    /// Minimal distance of approach (default 2 L / N).
    #[arg(long)]
    pub d_min: Option<f64>,
    /// Consecutive failed trials that end a class (F).
    #[arg(long)]
    pub fail_limit: Option<u64>,
    /// Scale F with the domain volume L³.
    #[arg(long)]
    pub fail_limit_scales_with_volume: bool,
    /// Initial trial-move length, as a fraction of L.
    #[arg(long)]
    pub initial_step: Option<f64>,
    /// What to do with size draws n < 1.
    #[arg(long, value_enum)]
    pub small_draw: Option<SmallDrawArg>,
    /// When trials redraw size and orientation.
    #[arg(long, value_enum)]
    pub redraw: Option<RedrawArg>,
    /// Insertion engine.
    #[arg(long, value_enum)]
    pub engine: Option<EngineArg>,
}

/// `--shape`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ShapeArg {
    /// Blocks (the paper's fillers).
    Blocks,
    /// Spheres (the paper's Table 6).
    Spheres,
}

/// `--diameter`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DiameterArg {
    /// n = floor(X), as a block's side (the default).
    Floor,
    /// n = round(X): mean diameter equal to the longest side.
    Round,
}

/// `--small-draw`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SmallDrawArg {
    /// Set n = 1.
    Clamp,
    /// Draw again.
    Redraw,
}

/// `--redraw`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum RedrawArg {
    /// Every trial draws a new size and orientation.
    PerTrial,
    /// Keep a drawn block until it is placed.
    PerBlock,
}

/// `--engine`.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum EngineArg {
    /// Exact prefilters, then the exact check (default).
    Fast,
    /// Every trial checked in full.
    Reference,
}
