//! Fig. 7: packing fraction against insertion trials, log-log, with the power-law fit
//! `φ = c t^γ` (SPEC R16) of each group's first finished replica over the first class. One
//! curve per powder and pressure (std solid, press dashed), for the aligned case I and the
//! granular and fine powders, as in the paper (the folder's first case when it has no case
//! I, and all its powders when it has neither of the two). The sphere groups (SPEC R17) are
//! drawn too, of the same powders by the same rule ([`shown`]): with blocks, each (powder,
//! shape) has a colour of its own, samples of blocks are dots and of spheres triangles, and
//! the legend names the shape. φ is the nominal fraction the kinetics record holds
//! ([`packing_core::kinetics`]); the legend gives γ mean ± sem over replicas. The legend is below
//! the plot, clear of the data however many curves there are ([`key_layout`]): the curves in
//! columns, the note on the fits in a row of its own; the figure grows by its rows.
//!
//! The paper's axis is its program's run time. Ours is the trial count: deterministic, and
//! what a program with a constant cost per trial would show. Our wall time is not such a
//! clock: it starts with the set-up before the first trial, and the fast engine rejects whole
//! batches of trials at once late in a class, so `φ` against it bends in ways that say
//! nothing of the packing (the `time` rows of `kinetics_summary.csv` keep it).

use super::legend::{self, Geometry, Layout};
use super::style::{self, FONT, SERIES};
use super::{named, DrawResult, Figure};
use crate::report::analysis_summary::GroupAnalysis;
use crate::report::data::GroupData;
use crate::report::tables::pm;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

struct Curve {
    label: String,
    colour: RGBColor,
    dashed: bool,
    spheres: bool,
    points: Vec<(f64, f64)>,
    fit: Option<(f64, f64, f64, f64)>, // c, γ, t_min, t_max
}

/// A group as the choice of curves sees it: whether it holds spheres (R17), its powder and its
/// case (`-` for spheres).
type Identity<'a> = (bool, &'a str, &'a str);

/// The groups Fig. 7 draws, as indices into `groups` (finished groups, plan order): the block
/// groups of case I (else of the folder's first case in the paper's order) and the sphere
/// groups, which have no case; of each shape the granular and fine powders, as in the paper,
/// or all of its powders when it has neither. Also the case of the blocks shown.
fn shown(groups: &[Identity]) -> (Vec<usize>, Option<String>) {
    let case = groups.iter().filter(|g| !g.0).map(|g| g.2).min_by_key(|c| style::case_rank(c));
    let mine = |g: &Identity| g.0 || Some(g.2) == case;
    let paper = ["granular", "fine"];
    let has_paper = |spheres: bool| groups.iter().any(|g| g.0 == spheres && mine(g) && paper.contains(&g.1));
    let picked = (0..groups.len()).filter(|&k| mine(&groups[k]) && (paper.contains(&groups[k].1) || !has_paper(groups[k].0)));
    (picked.collect(), case.map(str::to_string))
}

/// Writes `fig7_kinetics.png`.
pub fn draw(root: &Path, groups: &[GroupData], analyses: &[GroupAnalysis]) -> anyhow::Result<Option<Figure>> {
    let done: Vec<(&GroupData, &GroupAnalysis)> = groups.iter().zip(analyses).filter(|(g, _)| g.is_finished()).collect();
    let ids: Vec<Identity> =
        done.iter().map(|(g, _)| (g.has_spheres(), g.first.powder.as_str(), g.first.case.as_str())).collect();
    let (picked, case) = shown(&ids);
    let both = picked.iter().any(|&k| ids[k].0) && picked.iter().any(|&k| !ids[k].0);
    // A colour per powder and shape, in plan order.
    let mut series: Vec<(bool, &str)> = Vec::new();
    let mut powders: Vec<String> = Vec::new();
    let mut curves = Vec::new();
    for &k in &picked {
        let ((g, a), (spheres, powder, _)) = (done[k], ids[k]);
        if !series.contains(&(spheres, powder)) {
            series.push((spheres, powder));
        }
        if !powders.iter().any(|p| p == powder) {
            powders.push(powder.to_string());
        }
        let colour = SERIES[series.iter().position(|s| *s == (spheres, powder)).unwrap_or(0) % SERIES.len()];
        let rep = &g.replicas[0];
        let points: Vec<(f64, f64)> = rep
            .result
            .kinetics
            .iter()
            .filter(|p| p.trials > 0 && p.phi_nominal > 0.0)
            .map(|p| (p.trials as f64, 100.0 * p.phi_nominal))
            .collect();
        if points.len() < 2 {
            continue;
        }
        let fit = a.fits[0].fits[0].map(|f| (100.0 * f.prefactor, f.gamma, f.t_min, f.t_max));
        let (gamma, r2) = (a.fits[0].gamma, a.fits[0].r_squared);
        let shape = if !both {
            ""
        } else if spheres {
            " spheres"
        } else {
            " blocks"
        };
        let label = format!(
            "{powder}{shape} {}: γ = {}, R² {}",
            g.first.pressure,
            pm(gamma.map(|s| s.mean), gamma.and_then(|s| s.sem), 1.0, 3),
            pm(r2.map(|s| s.mean), None, 1.0, 2)
        );
        curves.push(Curve { label, colour, dashed: g.first.pressure != "std", spheres, points, fit });
    }
    if curves.is_empty() {
        return Ok(None);
    }
    let (blocks, spheres) = (curves.iter().any(|c| !c.spheres), curves.iter().any(|c| c.spheres));
    let case = case.unwrap_or_default();
    let what = match (blocks, spheres) {
        (true, true) => format!("blocks of case {case} and spheres"),
        (false, true) => "spheres".to_string(),
        _ => format!("case {case}"),
    };
    let file = "fig7_kinetics.png";
    let path = root.join(file);
    named(&path, plot(&path, &curves, &what))?;
    let fillers = match (blocks, spheres) {
        (true, true) => "blocks or spheres",
        (false, true) => "spheres",
        _ => "blocks",
    };
    Ok(Some(Figure {
        file: file.into(),
        title: "Fig. 7: packing fraction against trials".into(),
        caption: format!(
            "Nominal packing fraction φ (%) against insertion trials t, log-log, {what}: std solid, press dashed{} \
             (first replica of each group; {}). Thin lines in a darker shade of each curve's colour (dashed for press): its power-law \
             fit φ = c t^γ over the first class (the large {fillers} of a bimodal powder, the first of the two equal \
             classes, nearly all {fillers}, of a monomodal one), drawn over the fitted range and cut at the top of the plot; \
             the legend's γ and R² are the means over replicas (± sem for γ; `kinetics_summary.csv`, axis `trials`). The \
             paper's axis is its program's run time; the trial count stands for it: ours is deterministic, while our wall time \
             starts with the set-up before the first trial and, with the fast engine, has late trials \
             rejected in batches. The nominal φ is the fillers' volume over the domain's, below the \
             touched-voxel φ of the tables{}.",
            if blocks && spheres { "; blocks with round markers, spheres with triangles, in colours of their own" } else { "" },
            powders.join(" and "),
            if blocks { " (fine I: about 26% against 34%)" } else { "" }
        ),
    }))
}

/// A sample's marker at `at` (pixels from its anchor): a dot for blocks, a triangle for spheres.
fn marker<DB: DrawingBackend>(at: (i32, i32), colour: RGBColor, spheres: bool) -> DynElement<'static, DB, (i32, i32)> {
    if spheres {
        TriangleMarker::new(at, 5, colour.filled()).into_dyn()
    } else {
        Circle::new(at, 3, colour.filled()).into_dyn()
    }
}

/// The figure's width and the plot's height (px); the legend adds its height below the plot.
const WIDTH: u32 = 1000;
const PLOT_HEIGHT: u32 = 720;

/// Legend geometry (px): the sample (a line with a marker at each end), sample to label, between
/// columns, from one row to the next, and the margin at each side.
const KEYS: Geometry = Geometry { sample: 30, sample_gap: 8, entry_gap: 40, row: 26, side: 20 };

/// Room (px) above the legend's first row and below its last.
const KEYS_PAD: u32 = 6;

/// The legend's entry for the fits.
const FIT_LABEL: &str = "thin: power-law fits φ = c t^γ (first class), in a darker shade";

/// The legend's text.
fn key_font() -> FontDesc<'static> {
    (FONT, style::LEGEND).into_font()
}

/// The legend's layout for curves labelled `labels`: the curves in a grid of columns
/// ([`Geometry::columns`]; a std curve and its press beside it when a powder has both), then,
/// when `fits`, the fits' entry centred in a row of its own (as long as two curves' entries, it
/// would take a column of its own).
fn key_layout(labels: &[String], fits: bool) -> Layout {
    let mut layout = KEYS.columns(&legend::label_widths(labels, &key_font()), WIDTH);
    if fits {
        let (x, _) = KEYS.rows(&legend::label_widths(&[FIT_LABEL.to_string()], &key_font()), WIDTH).at[0];
        layout.at.push((x, if labels.is_empty() { 0 } else { layout.rows }));
        layout.rows += usize::from(!labels.is_empty());
    }
    layout
}

/// The legend's height (px) for `layout`.
fn key_height(layout: &Layout) -> u32 {
    2 * KEYS_PAD + layout.rows as u32 * KEYS.row as u32
}

fn plot(path: &Path, curves: &[Curve], what: &str) -> DrawResult<()> {
    style::init();
    let labels: Vec<String> = curves.iter().map(|c| c.label.clone()).collect();
    let fits = curves.iter().any(|c| c.fit.is_some());
    let layout = key_layout(&labels, fits);
    let root = BitMapBackend::new(path, (WIDTH, PLOT_HEIGHT + key_height(&layout))).into_drawing_area();
    root.fill(&WHITE)?;
    let (plot_area, key_area) = root.split_vertically(PLOT_HEIGHT);
    let all = curves.iter().flat_map(|c| c.points.iter());
    let (mut t0, mut t1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for &(t, y) in all {
        (t0, t1, y0, y1) = (t0.min(t), t1.max(t), y0.min(y), y1.max(y));
    }
    let top = (y1 * 1.5).min(100.0);
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(format!("Packing fraction against trials ({what})"), (FONT, style::TITLE))
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(75)
        .build_cartesian_2d((t0 / 1.5..t1 * 1.5).log_scale(), style::LogAxis::new(y0 / 1.5, top))?;
    chart
        .configure_mesh()
        .x_desc("insertion trials t")
        .y_desc("nominal packing fraction φ (%)")
        .label_style((FONT, style::TICK))
        .axis_desc_style((FONT, style::LABEL))
        .x_label_formatter(&|x| style::exp_tick(*x))
        .y_label_formatter(&|y| style::log_tick(*y))
        .light_line_style(BLACK.mix(0.05))
        .draw()?;
    for c in curves {
        let style = c.colour.stroke_width(2);
        if c.dashed {
            chart.draw_series(DashedLineSeries::new(c.points.iter().copied(), 8, 5, style))?;
        } else {
            chart.draw_series(LineSeries::new(c.points.iter().copied(), style))?;
        }
        chart.draw_series(c.points.iter().map(|&p| EmptyElement::at(p) + marker((0, 0), c.colour, c.spheres)))?;
    }
    for c in curves {
        if let Some((a, gamma, lo, hi)) = c.fit {
            // Up to the top of the plot, at most 100% (a poor fit may pass the data's range).
            let pts: Vec<(f64, f64)> = (0..=40)
                .map(|k| lo * (hi / lo).powf(k as f64 / 40.0))
                .map(|t| (t, a * t.powf(gamma)))
                .take_while(|&(_, y)| y <= top)
                .collect();
            // The curve's colour, darker, thin; dashed as its curve is.
            let RGBColor(r, g, b) = c.colour;
            let dark = RGBColor((f64::from(r) * 0.55) as u8, (f64::from(g) * 0.55) as u8, (f64::from(b) * 0.55) as u8);
            if c.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 4, 4, dark.stroke_width(1)))?;
            } else {
                chart.draw_series(LineSeries::new(pts, dark.stroke_width(1)))?;
            }
        }
    }
    // The legend below the plot: each curve's sample as it is drawn (solid or dashed, its
    // markers at both ends), then the fits' thin line.
    let font = TextStyle::from(key_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let entries = curves.iter().map(Some).chain(fits.then_some(None));
    for (curve, &(x, row)) in entries.zip(&layout.at) {
        let y = (KEYS_PAD + KEYS.row as u32 / 2) as i32 + KEYS.row * row as i32;
        let (left, right) = (x + 4, x + KEYS.sample - 4);
        let label = match curve {
            Some(c) => {
                let line = c.colour.stroke_width(2);
                let gap = if c.dashed { 6 } else { 0 };
                let middle = (left + right) / 2;
                key_area.draw(&PathElement::new(vec![(left, y), (middle - gap / 2, y)], line))?;
                key_area.draw(&PathElement::new(vec![(middle + gap / 2, y), (right, y)], line))?;
                key_area.draw(&(EmptyElement::at((left, y)) + marker((0, 0), c.colour, c.spheres)))?;
                key_area.draw(&(EmptyElement::at((right, y)) + marker((0, 0), c.colour, c.spheres)))?;
                c.label.clone()
            }
            None => {
                key_area.draw(&PathElement::new(vec![(left, y), (right, y)], BLACK.mix(0.8).stroke_width(1)))?;
                FIT_LABEL.to_string()
            }
        };
        key_area.draw(&Text::new(label, (x + KEYS.sample + KEYS.sample_gap, y), font.clone()))?;
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{key_font, key_height, key_layout, legend, shown, FIT_LABEL, KEYS, WIDTH};

    /// The legend, below the plot, keeps every entry inside the figure for 1 to 16 curves
    /// (inside the plot, at its lower right, it covered the data of a sweep with two powders of
    /// blocks and spheres): labels as long as the paper's powders give go two a row, longer
    /// ones one a row; the fits' entry has a row of its own; the figure grows by the rows.
    #[test]
    fn the_legend_fits_below_the_plot() {
        for (powder, columns) in [("bimodal1", 2), ("a_custom_powder_name", 1)] {
            for n in 1..=16usize {
                let labels: Vec<String> =
                    (0..n).map(|k| format!("{powder} spheres press: γ = 0.58{k} ± 0.008, R² 0.91")).collect();
                let layout = key_layout(&labels, true);
                let mut all = labels.clone();
                all.push(FIT_LABEL.to_string());
                let widths = legend::label_widths(&all, &key_font());
                let what = format!("{n} curves of {powder}");
                legend::assert_fits(&KEYS, &layout, &widths, WIDTH, &what);
                assert_eq!(layout.rows, n.div_ceil(columns) + 1, "{what}: {layout:?}");
                assert_eq!(layout.at[n].1, layout.rows - 1, "{what}: the fits' entry last, alone");
                assert_eq!(key_height(&layout), 2 * super::KEYS_PAD + layout.rows as u32 * KEYS.row as u32);
            }
        }
        assert_eq!(key_layout(&["granular std".to_string()], false).rows, 1);
    }

    /// Both shapes are drawn: the blocks of case I and the spheres, of the paper's powders when
    /// a shape has them, else all of its powders.
    #[test]
    fn fig7_shows_blocks_and_spheres() {
        let (b, s) = (false, true);
        let both = [
            (b, "bimodal1", "I"),
            (b, "bimodal1", "II"),
            (s, "bimodal1", "-"),
            (b, "fine", "II"),
            (b, "fine", "I"),
            (s, "fine", "-"),
        ];
        assert_eq!(shown(&both), (vec![4, 5], Some("I".into())));
        let spheres = [(s, "bimodal1", "-"), (s, "granular", "-"), (s, "fine", "-")];
        assert_eq!(shown(&spheres), (vec![1, 2], None));
        // Fine's blocks of the first case; the spheres of other powders, all of them.
        let mixed = [(b, "fine", "VI"), (b, "bimodal1", "VI"), (s, "bimodal1", "-"), (s, "bimodal2", "-"), (b, "fine", "tilt")];
        assert_eq!(shown(&mixed), (vec![0, 2, 3], Some("VI".into())));
        let custom = [(b, "tri", "II"), (b, "tri", "I")];
        assert_eq!(shown(&custom), (vec![1], Some("I".into())));
        assert_eq!(shown(&[]), (vec![], None));
    }
}
