//! `sweep single`: resolve the flags into a [`RunSpec`], run one realization with a
//! progress display, and write `blocks.csv`, the analysis files ([`crate::analyses`]) and
//! `result.json` atomically.

use crate::analyses::{AnalysisSettings, CorrelationClass};
use crate::cli::{AnalysisArgs, DiameterArg, EngineArg, ModelArgs, RedrawArg, ShapeArg, SingleArgs, SmallDrawArg};
use crate::error::{self, Failure};
use crate::output::{discard, prepare_dir, write_realization, write_sphere_realization};
use crate::progress::SingleProgress;
use crate::runner::stop_on_ctrl_c;
use anyhow::{anyhow, bail, Context};
use packing_core::powder::{CASE_NAMES, POWDER_NAMES};
use packing_core::spheres::{run_spheres, DiameterRule, SphereSpec, SPHERE_FAIL_LIMIT};
use packing_core::{
    run, AngleRanges, Case, Convention, EngineKind, ModelParams, Powder, RedrawRule, RunError, RunSpec, SizeClass, SmallDraw,
};
use std::sync::Arc;

/// Runs `sweep single`.
pub fn main(args: &SingleArgs) -> Result<(), Failure> {
    if args.shape == ShapeArg::Spheres {
        return spheres(args);
    }
    if let Some(d) = args.diameter {
        let name = diameter_rule(d).name();
        return Err(error::input(anyhow!("invalid --diameter {name} without --shape spheres: it sets the spheres' size draw")));
    }
    let spec = resolve(args).map_err(error::input)?;
    spec.params.validate(&spec.powder, &spec.case).map_err(error::input)?;
    let sizes = spec.params.size_warnings(&spec.powder).into_iter().map(|(_, w)| w);
    for w in sizes.chain(default_voxels(&spec.params, args)).chain(spec.params.short_step()) {
        eprintln!("warning: {w}");
    }
    let analysis = analysis_settings(&args.analysis).map_err(error::input)?;
    analysis.validate(spec.params.domain).map_err(|(_, m)| error::input(anyhow!(m)))?;
    analysis
        .check_class(&spec.powder)
        .map_err(|m| error::input(anyhow!("{}", m.replace("correlation_class", "--correlation-class"))))?;
    analysis.check_image(&spec.powder).map_err(|m| error::input(anyhow!("{}", m.replace("voxel_image", "--voxel-image"))))?;
    let outputs = analysis.resolve(&spec.powder);
    warn_of_voxel_memory(&spec.params, &analysis);
    prepare_dir(&args.out, &args.out).map_err(error::input)?;

    let stop = stop_on_ctrl_c(STOPPING);
    let mut progress = SingleProgress::new(&spec, Arc::clone(&stop));
    let packing = match run(&spec, args.seed, &mut progress) {
        Ok(p) => p,
        Err(RunError::Params(e)) => return Err(error::input(e)),
        Err(RunError::Cancelled) => return Err(interrupted(&args.out, false)),
    };
    progress.finish();
    let Some(written) = write_realization(&args.out, &packing, &outputs, &stop).map_err(error::run)? else {
        return Err(interrupted(&args.out, true));
    };
    let result = &written.result;
    eprintln!(
        "{} blocks {:?}, phi touched {:.2}% centre {:.2}%, {} trials, {:.2} s, analyses {:.3} s -> {}",
        packing.blocks.len(),
        result.counts,
        100.0 * result.phi_touched,
        100.0 * result.phi_centre,
        result.trials,
        result.elapsed_s,
        written.analysis_s,
        args.out.display()
    );
    Ok(())
}

/// What the first Ctrl-C says.
const STOPPING: &str = "the realization is cancelled at its next check";

/// The failure of a realization stopped by Ctrl-C, in its generation or after it (then its
/// files are removed, [`discard`]).
fn interrupted(out: &std::path::Path, generated: bool) -> Failure {
    if generated {
        if let Err(e) = discard(out) {
            return error::run(e.context("interrupted before the result was written"));
        }
    }
    Failure::Interrupted(if generated {
        format!(
            "interrupted before the result was written: the realization's files in {} were removed; run the same command again",
            out.display()
        )
    } else {
        format!("interrupted during the generation: nothing was written to {}", out.display())
    })
}

/// The default-voxels warning ([`crate::spec::default_voxels_warning`]) unless `--voxels` is given.
fn default_voxels(params: &ModelParams, args: &SingleArgs) -> Option<String> {
    crate::spec::default_voxels_warning(params, "--voxels ").filter(|_| args.model.voxels.is_none())
}

/// The voxel memory warning ([`crate::spec::voxel_memory_warning`]) of one realization.
fn warn_of_voxel_memory(params: &ModelParams, analysis: &AnalysisSettings) {
    if let Some(w) = crate::spec::voxel_memory_warning(params.voxels, analysis.voxel_image.is_some(), "for this realization") {
        eprintln!("warning: {w}");
    }
}

/// The model's rule for `--diameter`.
fn diameter_rule(d: DiameterArg) -> DiameterRule {
    match d {
        DiameterArg::Floor => DiameterRule::Floor,
        DiameterArg::Round => DiameterRule::Round,
    }
}

/// `sweep single --shape spheres`: one sphere realization (SPEC R17) into `spheres.csv`,
/// `rdf.csv`, `kinetics.csv` and `result.json`.
fn spheres(args: &SingleArgs) -> Result<(), Failure> {
    if args.case.is_some() || args.angles.is_some() {
        return Err(error::input(anyhow!("invalid --case/--angles with --shape spheres: cases do not apply to spheres")));
    }
    if let Some(class) = &args.analysis.correlation_class {
        return Err(error::input(anyhow!(
            "invalid --correlation-class = {class} with --shape spheres: spheres have no orientations, so no R15"
        )));
    }
    let spec = resolve(args).map_err(error::input)?;
    let fail_limit = args.model.fail_limit.unwrap_or(SPHERE_FAIL_LIMIT);
    let diameter = args.diameter.map_or(DiameterRule::Floor, diameter_rule);
    let spec = SphereSpec { params: ModelParams { fail_limit, ..spec.params }, powder: spec.powder, fail_limit, diameter };
    spec.validate().map_err(error::input)?;
    for w in default_voxels(&spec.params, args).into_iter().chain(spec.params.short_step()) {
        eprintln!("warning: {w}");
    }
    let analysis = analysis_settings(&args.analysis).map_err(error::input)?;
    analysis.validate(spec.params.domain).map_err(|(_, m)| error::input(anyhow!(m)))?;
    analysis.check_image(&spec.powder).map_err(|m| error::input(anyhow!("{}", m.replace("voxel_image", "--voxel-image"))))?;
    warn_of_voxel_memory(&spec.params, &analysis);
    prepare_dir(&args.out, &args.out).map_err(error::input)?;

    let pressure = crate::progress::pressure_label(spec.params.pressure);
    let stop = stop_on_ctrl_c(STOPPING);
    let mut progress = SingleProgress::labelled(format!("{} spheres {pressure}", spec.powder.name), Arc::clone(&stop));
    let packing = match run_spheres(&spec, args.seed, &mut progress) {
        Ok(p) => p,
        Err(RunError::Params(e)) => return Err(error::input(e)),
        Err(RunError::Cancelled) => return Err(interrupted(&args.out, false)),
    };
    progress.finish();
    let outputs = analysis.resolve_spheres();
    let Some(written) = write_sphere_realization(&args.out, &packing, &outputs, &stop).map_err(error::run)? else {
        return Err(interrupted(&args.out, true));
    };
    let result = &written.result;
    eprintln!(
        "{} spheres {:?}, phi touched {:.2}% centre {:.2}% exact {:.2}%, {} trials, {:.2} s, analyses {:.3} s -> {}",
        packing.spheres.len(),
        result.counts,
        100.0 * result.phi_touched,
        100.0 * result.phi_centre,
        100.0 * result.phi_exact.unwrap_or(0.0),
        result.trials,
        result.elapsed_s,
        written.analysis_s,
        args.out.display()
    );
    Ok(())
}

/// The run the flags describe (not yet validated against the model's ranges).
pub fn resolve(args: &SingleArgs) -> anyhow::Result<RunSpec> {
    let powder = if args.classes.is_empty() {
        let name = args.powder.as_deref().unwrap_or("bimodal1");
        Powder::builtin(name).ok_or_else(|| {
            let hint = crate::spec::same_but_case(name, POWDER_NAMES.iter().copied());
            anyhow!("invalid --powder = {name}: not a built-in powder (bimodal1, bimodal2, bimodal3, granular, fine){hint}; give --class for custom classes")
        })?
    } else {
        let name = args.powder.as_deref().unwrap_or("custom");
        // As in a sweep file, where the name is a folder's: case-insensitive.
        if POWDER_NAMES.iter().any(|b| b.eq_ignore_ascii_case(name)) {
            bail!("invalid --powder = {name} with --class: that is a built-in powder's name; name the custom classes otherwise (e.g. --powder mine), or drop --class");
        }
        let classes = args
            .classes
            .iter()
            .map(|c| Ok(SizeClass { mean_sides: triple(c).with_context(|| format!("invalid --class = {c}"))? }))
            .collect::<anyhow::Result<Vec<_>>>()?;
        Powder { name: name.to_string(), classes }
    };
    if let (Some(case), Some(_)) = (&args.case, &args.angles) {
        bail!("invalid --case = {case} with --angles: give one of them (--angles sets a custom case)");
    }
    let case = match &args.angles {
        Some(a) => {
            let [theta_x, theta_y, theta_z] = triple(a).with_context(|| format!("invalid --angles = {a}"))?;
            Case { name: "custom".into(), ranges: AngleRanges { theta_x, theta_y, theta_z } }
        }
        None => {
            let name = args.case.as_deref().unwrap_or("I");
            Case::builtin(name).ok_or_else(|| {
                let mut hint = crate::spec::same_but_case(name, CASE_NAMES.iter().copied());
                if hint.is_empty() {
                    hint = " (a case of your own: --angles TX,TY,TZ, its half-widths in radians)".into();
                }
                anyhow!("invalid --case = {name}: not one of I, II, III, IV, V, VI{hint}")
            })?
        }
    };
    let mut params = apply(ModelParams::default(), &args.model);
    if let Some(p) = &args.pressure {
        params.pressure = Some(triple(p).with_context(|| format!("invalid --pressure = {p}"))?);
    }
    Ok(RunSpec { params, powder, case })
}

/// The analysis settings the flags describe (the paper's widths).
pub fn analysis_settings(a: &AnalysisArgs) -> anyhow::Result<AnalysisSettings> {
    let correlation_class = match a.correlation_class.as_deref() {
        None => CorrelationClass::default(),
        Some(class) => CorrelationClass::parse(class).map_err(|e| anyhow!("invalid --correlation-class = {class}: {e}"))?,
    };
    Ok(AnalysisSettings {
        rdf: !a.no_rdf,
        correlation: !a.no_correlation,
        orientation: !a.no_orientation,
        kinetics: !a.no_kinetics,
        correlation_class,
        r_max: a.r_max,
        voxel_image: a.voxel_image.map(Convention::from),
        ..AnalysisSettings::default()
    })
}

/// Applies the command-line overrides to a parameter set.
pub fn apply(mut p: ModelParams, m: &ModelArgs) -> ModelParams {
    if let Some(v) = m.domain {
        p.domain = v;
    }
    if let Some(v) = m.radius {
        p.radius = v;
    }
    if let Some(v) = m.sigma2 {
        p.sigma2 = v;
    }
    if let Some(v) = m.voxels {
        p.voxels = v;
    }
    if m.d_min.is_some() {
        p.d_min = m.d_min;
    }
    if let Some(v) = m.fail_limit {
        p.fail_limit = v;
    }
    p.fail_limit_scales_with_volume |= m.fail_limit_scales_with_volume;
    if let Some(v) = m.initial_step {
        p.initial_step = v;
    }
    if let Some(v) = m.small_draw {
        p.small_draw = match v {
            SmallDrawArg::Clamp => SmallDraw::Clamp,
            SmallDrawArg::Redraw => SmallDraw::Redraw,
        };
    }
    if let Some(v) = m.redraw {
        p.redraw = match v {
            RedrawArg::PerTrial => RedrawRule::PerTrial,
            RedrawArg::PerBlock => RedrawRule::PerBlock,
        };
    }
    if let Some(v) = m.engine {
        p.engine = match v {
            EngineArg::Fast => EngineKind::Fast,
            EngineArg::Reference => EngineKind::Reference,
        };
    }
    p
}

/// Parses "a,b,c" into three numbers.
fn triple(s: &str) -> anyhow::Result<[f64; 3]> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|_| anyhow!("'{}' is not a number", x.trim())))
        .collect::<anyhow::Result<_>>()?;
    v.try_into().map_err(|v: Vec<f64>| anyhow!("expected three comma-separated numbers, got {}", v.len()))
}
