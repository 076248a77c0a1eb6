//! The report's PNG figures (plotters, bitmap backend), one file per figure of the paper:
//!
//! - [`fraction`]: φ against the volume ratio, with the Δφ = φ_press − φ_std inset (Fig. 6);
//! - [`kinetics`]: φ against insertion trials, log-log, with the power-law fits (Fig. 7);
//! - [`functions`]: RDF panels (Fig. 8, blocks and spheres) and orientational correlation
//!   panels (Fig. 9);
//! - [`slices`]: xy sections of the voxel grid coloured by class (Fig. 4);
//! - [`view3d`]: an isometric rendering of one packing (Fig. 5);
//! - [`legend`]: the legends of Figs. 4, 7, 8 and 9, measured and wrapped to the figure's
//!   width, outside the plots.
//!
//! Text uses DejaVu Sans embedded in the binary (`assets/fonts`, Bitstream Vera licence),
//! registered with plotters' `ab_glyph` feature: no system font, fontconfig or freetype is
//! needed, so figures render the same on any machine. Each function writes its PNG and
//! returns a caption for report.md, or `None` when the folder has no data for it.

pub mod fraction;
pub mod functions;
pub mod kinetics;
pub mod legend;
pub mod slices;
pub mod style;
pub mod view3d;

/// A figure written into the results folder.
pub struct Figure {
    /// File name inside the results folder.
    pub file: String,
    /// Title used as the image's alt text.
    pub title: String,
    /// What it shows (Markdown, one paragraph).
    pub caption: String,
}

/// Removes the figures of an earlier report that this one did not draw (files with the names
/// the report gives its figures, [`is_report_figure`], other than `kept`), so that the folder
/// never shows a figure of results it no longer holds.
pub fn remove_stale(dir: &std::path::Path, kept: &[Figure]) -> anyhow::Result<()> {
    use anyhow::Context;
    for entry in std::fs::read_dir(dir).with_context(|| format!("{}: cannot list", dir.display()))? {
        let name = entry.with_context(|| format!("{}: cannot list", dir.display()))?.file_name();
        let Some(name) = name.to_str() else { continue };
        if is_report_figure(name) && !kept.iter().any(|f| f.file == name) {
            crate::output::remove_if_there(&dir.join(name), "a figure of an earlier report")?;
        }
    }
    Ok(())
}

/// Whether `name` is one the report gives a figure: `fig4_slices.png`, `fig5_3d.png`,
/// `fig6_phi_vs_volume_ratio.png`, `fig7_kinetics.png`, `fig8_rdf_*.png`, `fig8_spheres_rdf_*.png`,
/// `fig9_correlation_*.png`.
pub fn is_report_figure(name: &str) -> bool {
    const FIXED: [&str; 4] = ["fig4_slices.png", "fig5_3d.png", "fig6_phi_vs_volume_ratio.png", "fig7_kinetics.png"];
    let per_powder =
        ["fig8_rdf_", "fig8_spheres_rdf_", "fig9_correlation_"].iter().any(|p| name.starts_with(p) && name.len() > p.len() + 4);
    FIXED.contains(&name) || (per_powder && name.ends_with(".png"))
}

/// Writes the PNG figure `path` atomically, as every file of a results folder is written
/// ([`crate::output::replace_atomically`]): `draw` renders it into a temporary `.png` in the
/// same folder (plotters' bitmap backend writes the file it is given, in place; the suffix
/// tells it the format), which is then synced and renamed to `path`. A report stopped while
/// drawing leaves the earlier figure or the new one, never a truncated PNG. Errors name `path`.
pub fn atomic_png(path: &std::path::Path, draw: impl FnOnce(&std::path::Path) -> DrawResult<()>) -> anyhow::Result<()> {
    crate::output::replace_atomically(path, ".png", |tmp| named(path, draw(tmp.path())))
}

/// The distinct items in order of first appearance.
pub fn ordered<T: PartialEq>(items: impl Iterator<Item = T>) -> Vec<T> {
    let mut v: Vec<T> = Vec::new();
    for x in items {
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v
}

/// The caption's sentence on the one `[sweep]` combination that Figs. 4, 6, 8 and 9 show: `keys` are the plan's
/// `[sweep]` keys, `values` the combination's values in their order (a group's `axes`). These figures have one
/// series per case or pressure, so the groups of other combinations (the same case and pressure) are left out,
/// rather than drawn alike or, in Fig. 6's inset, paired with another combination's std. Empty without keys.
pub fn combination_text(keys: &[String], values: &[String]) -> String {
    if keys.is_empty() {
        return String::new();
    }
    format!(
        " Of the `[sweep]` combinations, {} only (the first with finished groups, in plan order; every combination is \
         in `summary.csv` and the analysis summaries).",
        named_values(keys, values)
    )
}

/// A combination's `[sweep]` values, each with its key: `"sigma2 = 0.3, fail_limit = 2000"`.
pub fn named_values(keys: &[String], values: &[String]) -> String {
    let pairs: Vec<String> = keys.iter().zip(values).map(|(k, v)| format!("{k} = {v}")).collect();
    pairs.join(", ")
}

/// The error type of the drawing code (plotters' errors are generic over the backend).
pub type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// Turns a drawing error into an error naming the file.
pub fn named<T>(file: &std::path::Path, r: DrawResult<T>) -> anyhow::Result<T> {
    r.map_err(|e| anyhow::anyhow!("{}: cannot draw: {e}", file.display()))
}
