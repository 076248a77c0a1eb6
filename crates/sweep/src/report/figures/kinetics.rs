//! Fig. 7: packing fraction against insertion trials, log-log, with the power-law fit
//! `φ = c t^γ` (SPEC R16) of each group's first finished replica over the first class. One
//! curve per powder and pressure (std solid, press dashed, others dotted, long-dashed,
//! sparsely dashed: [`dash`]), for the aligned case I and the granular and fine powders, as
//! in the paper (the folder's first case when it has no case I, and all its powders when it
//! has neither of the two). The sphere groups (SPEC R17) are drawn too, of the same powders
//! by the same rule ([`shown`]): each (powder, shape) has a colour of its own (16 distinct:
//! [`curve_styles`]; one powder with more pressures than dashes, a colour per pressure),
//! samples of blocks are dots and of spheres triangles (at most four a decade: [`marked`]), and
//! the legend names the shape. Past 16 curves of both shapes, blocks and spheres get a panel
//! each, one above the other on the same axes, a powder in one colour in both ([`by_shape`]).
//! Curves that still look alike (past 16 colours or 5 dashes) are named in the caption
//! ([`look_alike`]). φ is the nominal fraction the kinetics record holds
//! ([`packing_core::kinetics`]); the legend gives γ mean ± sem over replicas. Each panel's
//! legend is below it, clear of the data however many curves there are ([`key_layout`]): a row
//! per powder and a column per pressure (the figure widens as far as the columns need, up to
//! [`MAX_WIDTH`]), the note on the fits in a row of its own; the figure grows by its rows.
//!
//! The paper's axis is its program's run time. Ours is the trial count: deterministic, and
//! what a program with a constant cost per trial would show. Our wall time is not such a
//! clock: it starts with the set-up before the first trial, and the fast engine rejects whole
//! batches of trials at once late in a class, so `φ` against it bends in ways that say
//! nothing of the packing (the `time` rows of `kinetics_summary.csv` keep it).

use super::legend::{self, Geometry, Layout};
use super::style::{self, FONT};
use super::{atomic_png, ordered, DrawResult, Figure};
use crate::report::analysis_summary::GroupAnalysis;
use crate::report::data::GroupData;
use crate::report::tables::pm;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

struct Curve {
    label: String,
    /// The curve's name in the caption (`fine blocks std`).
    name: String,
    colour: RGBColor,
    dash: Dash,
    spheres: bool,
    /// Its legend cell: its row in its panel (a row per shape, powder and `[sweep]` values), its
    /// pressure's column ([`places`]).
    cell: (usize, usize),
    points: Vec<(f64, f64)>,
    fit: Option<(f64, f64, f64, f64)>, // c, γ, t_min, t_max
}

/// One plot of Fig. 7 with its legend below it: what it shows (in its title) and its curves.
struct Panel {
    what: String,
    curves: Vec<Curve>,
}

/// How the curves of a pressure are drawn: solid (`on` 0) or in dashes of `on` px and gaps of
/// `off` px, their fits in dashes of `fit` px; `name` says it in the caption.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Dash {
    on: u32,
    off: u32,
    fit: (u32, u32),
    name: &'static str,
}

/// std's curves.
const SOLID: Dash = Dash { on: 0, off: 0, fit: (0, 0), name: "solid" };

/// press's curves.
const PRESS: Dash = Dash { on: 8, off: 5, fit: (4, 4), name: "dashed" };

/// The curves of the other pressures, in turn (every one was dashed as press).
const OTHER_DASHES: [Dash; 3] = [
    Dash { on: 2, off: 4, fit: (2, 3), name: "dotted" },
    Dash { on: 16, off: 6, fit: (8, 4), name: "long-dashed" },
    Dash { on: 4, off: 11, fit: (3, 9), name: "sparsely dashed" },
];

/// The dashes of `pressure`'s curves: std solid, press dashed, the others of `pressures`
/// ([`OTHER_DASHES`]) in their order there, distinct for three of them.
fn dash(pressure: &str, pressures: &[&str]) -> Dash {
    match pressure {
        "std" => SOLID,
        "press" => PRESS,
        _ => OTHER_DASHES[style::custom_rank(pressure, pressures) % OTHER_DASHES.len()],
    }
}

/// The series a curve belongs to: a powder, with its shape (`true` for spheres) when one panel
/// holds both shapes (blocks and spheres in panels of their own share a powder's colour), and
/// its group's `[sweep]` values (the combinations of one powder and pressure drew alike, told
/// apart by the legend's order only).
type Series<'a> = (bool, &'a str, &'a [String]);

/// The style of each curve of `curves` (series, pressure; plan order): a colour per series in
/// order of first appearance ([`style::series_colour`]: 16 distinct), dashes per pressure
/// ([`dash`]: std, press and 3 others distinct). With one series only and dashes that repeat
/// (more than 3 other pressures), a colour per pressure instead (as well as its dashes), so
/// that up to 16 pressures of one powder are told apart (`per_pressure`, also returned). Past
/// these, styles repeat: [`look_alike`] finds the curves that share one.
fn curve_styles(curves: &[(Series, &str)]) -> (Vec<(RGBColor, Dash)>, bool) {
    let series = ordered(curves.iter().map(|c| c.0));
    let pressures = ordered(curves.iter().map(|c| c.1));
    let others = pressures.iter().filter(|p| style::custom_pressure(p)).count();
    let per_pressure = series.len() == 1 && others > OTHER_DASHES.len();
    let index = |all: &[&str], p: &str| all.iter().position(|x| *x == p).unwrap_or(0);
    let colour = |c: &(Series, &str)| {
        if per_pressure {
            style::series_colour(index(&pressures, c.1))
        } else {
            style::series_colour(series.iter().position(|x| *x == c.0).unwrap_or(0))
        }
    };
    (curves.iter().map(|c| (colour(c), dash(c.1, &pressures))).collect(), per_pressure)
}

/// `a`, `a and b`, `a, b and c`.
fn and_list(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// The curves of one panel that look alike, drawn with the same colour, dashes and marker
/// (`spheres`): groups of two or more indices into `looks`, in order.
fn look_alike(looks: &[(RGBColor, Dash, bool)]) -> Vec<Vec<usize>> {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (k, look) in looks.iter().enumerate() {
        match groups.iter_mut().find(|g| looks[g[0]] == *look) {
            Some(g) => g.push(k),
            None => groups.push(vec![k]),
        }
    }
    groups.retain(|g| g.len() > 1);
    groups
}

/// A curve of Fig. 7 as its place in the figure sees it: whether it is of spheres, its powder,
/// its group's `[sweep]` values and its pressure.
type Place<'a> = (bool, &'a str, &'a [String], &'a str);

/// Where each of `curves` (plan order) goes: its panel, 0, or with `split` 1 for spheres (blocks
/// in the upper panel, as the caption says, even when the sweep file lists spheres first), and
/// its legend cell: a row per (shape, powder, `[sweep]` values) of its panel in order of first
/// appearance, a column per pressure of the figure. Two curves share a cell only when all four
/// are the same (groups of a `[sweep]` once shared one, their labels drawn over each other).
fn places(curves: &[Place], split: bool) -> Vec<(usize, (usize, usize))> {
    let pressures = ordered(curves.iter().map(|c| c.3));
    let panel = |c: &Place| usize::from(split && c.0);
    let rows: Vec<Vec<(bool, &str, &[String])>> =
        (0..2).map(|k| ordered(curves.iter().filter(|c| panel(c) == k).map(|c| (c.0, c.1, c.2)))).collect();
    let at = |all: &[(bool, &str, &[String])], c: &Place| all.iter().position(|x| *x == (c.0, c.1, c.2)).unwrap_or(0);
    let column = |c: &Place| pressures.iter().position(|p| *p == c.3).unwrap_or(0);
    curves.iter().map(|c| (panel(c), (at(&rows[panel(c)], c), column(c)))).collect()
}

/// Most curves Fig. 7 draws in one panel when it has both shapes; past it, blocks and spheres
/// get a panel each, one above the other on the same axes ([`by_shape`]).
const ONE_PANEL_MOST: usize = 16;

/// Whether Fig. 7 puts the curves of blocks and of spheres (`spheres` of each curve) in panels
/// of their own: when it has both and more than [`ONE_PANEL_MOST`] curves.
fn by_shape(spheres: &[bool]) -> bool {
    spheres.iter().any(|&s| s) && spheres.iter().any(|&s| !s) && spheres.len() > ONE_PANEL_MOST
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

/// The caption's sentence naming the powders and block cases of finished groups (`ids`) that Fig. 7 has no curve of
/// (`drawn`: the powders with a curve; `case`: the blocks' case shown), empty when there are none. (bimodal1's groups
/// beside granular's were left out without a word.)
fn left_out_text(ids: &[Identity], drawn: &[String], case: &str) -> String {
    let powders: Vec<String> =
        ordered(ids.iter().map(|g| g.1).filter(|p| !drawn.iter().any(|d| d == p))).into_iter().map(String::from).collect();
    let cases: Vec<String> =
        ordered(ids.iter().filter(|g| !g.0).map(|g| g.2).filter(|&c| c != case)).into_iter().map(String::from).collect();
    let mut parts = Vec::new();
    if !powders.is_empty() {
        parts.push(format!("{} {}", if powders.len() == 1 { "powder" } else { "powders" }, and_list(&powders)));
    }
    if !cases.is_empty() {
        parts.push(format!("{} {}", if cases.len() == 1 { "case" } else { "cases" }, and_list(&cases)));
    }
    if parts.is_empty() {
        return String::new();
    }
    format!(
        " Not drawn: {} (as the paper, the figure shows granular and fine, when the folder has them, in case I or the \
         folder's first case; every group's γ is in `kinetics_summary.csv`).",
        parts.join("; ")
    )
}

/// A curve's `[sweep]` values as its label gives them: `" (sigma2 = 0.3, fail_limit = 2000)"`, or
/// nothing without `[sweep]` keys.
fn values_text(keys: &[String], values: &[String]) -> String {
    if values.is_empty() {
        return String::new();
    }
    format!(" ({})", super::named_values(keys, values))
}

/// Writes `fig7_kinetics.png`; `axis_keys` are the plan's `[sweep]` keys, which the curves' labels name
/// with their values.
pub fn draw(
    root: &Path,
    groups: &[GroupData],
    analyses: &[GroupAnalysis],
    axis_keys: &[String],
) -> anyhow::Result<Option<Figure>> {
    let done: Vec<(&GroupData, &GroupAnalysis)> = groups.iter().zip(analyses).filter(|(g, _)| g.is_finished()).collect();
    let ids: Vec<Identity> =
        done.iter().map(|(g, _)| (g.has_spheres(), g.first.powder.as_str(), g.first.case.as_str())).collect();
    let (picked, case) = shown(&ids);
    let both = picked.iter().any(|&k| ids[k].0) && picked.iter().any(|&k| !ids[k].0);
    let drawn: Vec<(usize, Vec<(f64, f64)>)> =
        picked.iter().map(|&k| (k, samples(done[k].0))).filter(|(_, points)| points.len() >= 2).collect();
    let shapes: Vec<bool> = drawn.iter().map(|&(k, _)| ids[k].0).collect();
    let drawn_shapes = |spheres: bool| shapes.contains(&spheres);
    let split = by_shape(&shapes);
    // A colour per powder, shape and `[sweep]` combination (per powder and combination when the
    // shapes have panels of their own), dashes per pressure, in plan order.
    let keys: Vec<(Series, &str)> = drawn
        .iter()
        .map(|&(k, _)| {
            let first = &done[k].0.first;
            ((ids[k].0 && !split, ids[k].1, first.axes.as_slice()), first.pressure.as_str())
        })
        .collect();
    let (styles, per_pressure) = curve_styles(&keys);
    let place: Vec<Place> = drawn
        .iter()
        .map(|&(k, _)| (ids[k].0, ids[k].1, done[k].0.first.axes.as_slice(), done[k].0.first.pressure.as_str()))
        .collect();
    let places = places(&place, split);
    let mut powders: Vec<String> = Vec::new();
    let mut pressures: Vec<(&str, Dash)> = Vec::new();
    let case = case.unwrap_or_default();
    let (blocks, spheres) = (drawn_shapes(false), drawn_shapes(true));
    let figure_what = match (blocks, spheres) {
        (true, true) => format!("blocks of case {case} and spheres"),
        (false, true) => "spheres".to_string(),
        _ => format!("case {case}"),
    };
    let mut panels: Vec<Panel> = if split {
        [format!("blocks of case {case}"), "spheres".to_string()].map(|what| Panel { what, curves: Vec::new() }).into()
    } else {
        vec![Panel { what: figure_what.clone(), curves: Vec::new() }]
    };
    for (((k, points), (colour, dash)), (panel, cell)) in drawn.into_iter().zip(styles).zip(places) {
        let ((g, a), (spheres, powder, _)) = (done[k], ids[k]);
        if !powders.iter().any(|p| p == powder) {
            powders.push(powder.to_string());
        }
        if !pressures.iter().any(|p| p.0 == g.first.pressure) {
            pressures.push((g.first.pressure.as_str(), dash));
        }
        let fit = a.fits[0].fits[0].map(|f| (100.0 * f.prefactor, f.gamma, f.t_min, f.t_max));
        let (gamma, r2) = (a.fits[0].gamma, a.fits[0].r_squared);
        let shape = match (both, spheres) {
            (false, _) => "",
            (true, true) => " spheres",
            (true, false) => " blocks",
        };
        // (The `[sweep]` values tell apart the groups of one powder and pressure; named, since
        // "(0.3, 2000)" does not say which value is which.)
        let values = values_text(axis_keys, &g.first.axes);
        let name = format!("{powder}{shape} {}{values}", g.first.pressure);
        let label = format!(
            "{}: γ = {}, R² {}",
            if split { format!("{powder} {}{values}", g.first.pressure) } else { name.clone() },
            pm(gamma.map(|s| s.mean), gamma.and_then(|s| s.sem), 1.0, 3),
            pm(r2.map(|s| s.mean), None, 1.0, 2)
        );
        panels[panel].curves.push(Curve { label, name, colour, dash, spheres, cell, points, fit });
    }
    if panels[0].curves.is_empty() {
        return Ok(None);
    }
    let what = figure_what;
    let custom = pressures.iter().any(|p| style::custom_pressure(p.0));
    let dashes: Vec<String> = pressures.iter().map(|(p, d)| format!("{p} {}", d.name)).collect();
    // Curves that look alike, said in the caption (past 16 colours or 5 dashes).
    let mut alike: Vec<String> = Vec::new();
    for panel in &panels {
        let looks: Vec<(RGBColor, Dash, bool)> = panel.curves.iter().map(|c| (c.colour, c.dash, c.spheres)).collect();
        for group in look_alike(&looks) {
            let names: Vec<&str> = group.iter().map(|&k| panel.curves[k].name.as_str()).collect();
            alike.push(names.join(" and "));
        }
    }
    let file = "fig7_kinetics.png";
    let path = root.join(file);
    atomic_png(&path, |p| plot(p, &panels))?;
    let fillers = match (blocks, spheres) {
        (true, true) => "blocks or spheres",
        (false, true) => "spheres",
        _ => "blocks",
    };
    let shapes = if split {
        "; blocks (round markers) in the upper panel, spheres (triangles) in the lower, on the same axes, each powder in \
         one colour in both"
    } else if blocks && spheres {
        "; blocks with round markers, spheres with triangles, in colours of their own"
    } else {
        ""
    };
    let colours = if per_pressure { "; one powder, so each pressure has a colour of its own too" } else { "" };
    let repeats = if alike.is_empty() {
        String::new()
    } else {
        format!(
            " Past 16 colours and 5 dashes the styles repeat: these curves look alike (the legend's order tells them \
             apart): {}.",
            alike.join("; ")
        )
    };
    Ok(Some(Figure {
        file: file.into(),
        title: "Fig. 7: packing fraction against trials".into(),
        caption: format!(
            "Nominal packing fraction φ (%) against insertion trials t, log-log, {what}: {}{shapes}{colours} \
             (first replica of each group; {}). Thin lines in a darker shade of each curve's colour ({}): its power-law \
             fit φ = c t^γ over the first class (the large {fillers} of a bimodal powder, the first of the two equal \
             classes, nearly all {fillers}, of a monomodal one), drawn over the fitted range and cut at the top of the plot; \
             the legend's γ and R² are the means over replicas (± sem for γ; `kinetics_summary.csv`, axis `trials`). The \
             paper's axis is its program's run time; the trial count stands for it: ours is deterministic, while our wall time \
             starts with the set-up before the first trial and, with the fast engine, has late trials \
             rejected in batches. The nominal φ is the fillers' volume over the domain's, below the \
             touched-voxel φ of the tables{}.{repeats}{}",
            dashes.join(", "),
            and_list(&powders),
            if custom { "in its curve's dashes, finer" } else { "dashed for press" },
            if blocks { " (at the paper's settings, fine I: about 26% against 34%)" } else { "" },
            left_out_text(&ids, &powders, &case)
        ),
    }))
}

/// The samples of a group's first replica: (trials, φ in %) with both above 0.
fn samples(g: &GroupData) -> Vec<(f64, f64)> {
    let kinetics = g.replicas[0].result.kinetics.iter();
    kinetics.filter(|p| p.trials > 0 && p.phi_nominal > 0.0).map(|p| (p.trials as f64, 100.0 * p.phi_nominal)).collect()
}

/// Most markers a curve gets per decade of trials ([`marked`]).
const MARKS_PER_DECADE: f64 = 4.0;

/// The samples of a curve (trials, φ; trials rising) that get a marker: the first, then each one
/// at least a [`MARKS_PER_DECADE`]th of a decade of trials past the last marked, and the last. A
/// marker on every sample (about ten a decade) hid the dashes that tell the pressures apart.
fn marked(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut kept: Vec<(f64, f64)> = Vec::new();
    for (k, &p) in points.iter().enumerate() {
        let far = kept.last().is_none_or(|q| (p.0 / q.0).log10() >= 1.0 / MARKS_PER_DECADE - 1e-9);
        if far || k + 1 == points.len() {
            kept.push(p);
        }
    }
    kept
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

/// The widest Fig. 7 gets (px) so that its legend has a column per pressure ([`width`]).
const MAX_WIDTH: u32 = 1600;

/// The figure's width (px) for legend labels at most `widest` px wide and `members` pressures:
/// [`WIDTH`], or wider, up to [`MAX_WIDTH`], as much as a column per pressure needs (three
/// pressures' columns of labels as long as the paper's powders give need about 1250 px).
fn width(keys: &Geometry, widest: u32, members: usize) -> u32 {
    let columns = members.max(1) as i32;
    let needed = 2 * keys.side + columns * keys.entry_width(widest) + (columns - 1) * keys.entry_gap;
    (needed.max(0) as u32).clamp(WIDTH, MAX_WIDTH)
}
const PLOT_HEIGHT: u32 = 720;

/// Legend geometry (px): the sample (a line with a marker at each end), sample to label, between
/// columns, from one row to the next, and the margin at each side.
const KEYS: Geometry = Geometry { sample: 30, sample_gap: 8, entry_gap: 40, row: 26, side: 20 };

/// The same with a longer sample, for curves of pressures other than std and press, so that
/// the sample shows their dashes (two of its 22 px made long dashes look like press's).
const LONG_KEYS: Geometry = Geometry { sample: 54, ..KEYS };

/// The legend's geometry for `curves`.
fn keys(curves: &[&Curve]) -> Geometry {
    if curves.iter().any(|c| c.dash != SOLID && c.dash != PRESS) {
        LONG_KEYS
    } else {
        KEYS
    }
}

/// The dashes of a legend's sample from `left` to `right` (px) as `(from, to)`: one piece when
/// solid, else a gap of `off + 1` px (the press sample's 8, 6, 8 of earlier reports) centred,
/// then dashes and gaps outwards, cut at both ends.
fn key_dashes(left: i32, right: i32, dash: Dash) -> Vec<(i32, i32)> {
    if dash.on == 0 {
        return vec![(left, right)];
    }
    let (on, gap) = (dash.on as i32, dash.off as i32 + 1);
    let middle = (left + right) / 2;
    let (mut pieces, mut end, mut start) = (Vec::new(), middle - gap / 2, middle - gap / 2 + gap);
    while end > left {
        pieces.insert(0, ((end - on).max(left), end));
        end -= on + gap;
    }
    while start < right {
        pieces.push((start, (start + on).min(right)));
        start += on + gap;
    }
    pieces
}

/// Room (px) above the legend's first row and below its last.
const KEYS_PAD: u32 = 6;

/// The legend's entry for the fits.
const FIT_LABEL: &str = "thin: power-law fits φ = c t^γ (first class), in a darker shade";

/// The legend's text, in the embedded font ([`style::font`]: registered first, or the labels
/// would get [`legend::label_widths`]' guess).
fn key_font() -> FontDesc<'static> {
    style::font(style::LEGEND)
}

/// The legend's layout for curves labelled `labels`, each in its `cells` (its series' row in
/// the panel, its pressure's index among the figure's `members`): with one pressure, the curves
/// in a grid of columns ([`Geometry::columns`]); with more, a row per series and a column per
/// pressure, as many as fit, a series taking more rows when they do not ([`Geometry::table`]:
/// a plain grid put the third pressure of a powder under its first and the next powder's std
/// under its press). Columns are at least `widest` px of label wide, so that those of two
/// panels line up, across a figure `width` px wide. Then, when `fits`, the fits' entry centred
/// in a row of its own (as long as two curves' entries, it would take a column of its own).
#[allow(clippy::too_many_arguments)]
fn key_layout(
    keys: &Geometry,
    labels: &[String],
    cells: &[(usize, usize)],
    members: usize,
    fits: bool,
    widest: u32,
    width: u32,
) -> Layout {
    let widths: Vec<u32> = legend::label_widths(labels, &key_font()).into_iter().map(|w| w.max(widest)).collect();
    let mut layout = if members <= 1 { keys.columns(&widths, width) } else { keys.table(&widths, cells, members, width) };
    if fits {
        let (x, _) = keys.rows(&legend::label_widths(&[FIT_LABEL.to_string()], &key_font()), width).at[0];
        layout.at.push((x, if labels.is_empty() { 0 } else { layout.rows }));
        layout.rows += usize::from(!labels.is_empty());
    }
    layout
}

/// The legend's height (px) for `layout`.
fn key_height(layout: &Layout) -> u32 {
    2 * KEYS_PAD + layout.rows as u32 * KEYS.row as u32
}

/// Draws the panels one above the other, each a plot and its legend, on the same axes.
fn plot(path: &Path, panels: &[Panel]) -> DrawResult<()> {
    style::init();
    let curves: Vec<&Curve> = panels.iter().flat_map(|p| p.curves.iter()).collect();
    let keys = keys(&curves);
    let members = 1 + curves.iter().map(|c| c.cell.1).max().unwrap_or(0);
    let labels: Vec<String> = curves.iter().map(|c| c.label.clone()).collect();
    let widest = legend::label_widths(&labels, &key_font()).into_iter().max().unwrap_or(0);
    let width = if members > 1 { width(&keys, widest, members) } else { WIDTH };
    let layouts: Vec<Layout> = panels
        .iter()
        .map(|p| {
            let labels: Vec<String> = p.curves.iter().map(|c| c.label.clone()).collect();
            let cells: Vec<(usize, usize)> = p.curves.iter().map(|c| c.cell).collect();
            key_layout(&keys, &labels, &cells, members, p.curves.iter().any(|c| c.fit.is_some()), widest, width)
        })
        .collect();
    let heights: Vec<u32> = layouts.iter().map(|l| PLOT_HEIGHT + key_height(l)).collect();
    let root = BitMapBackend::new(path, (width, heights.iter().sum())).into_drawing_area();
    root.fill(&WHITE)?;
    let (mut t0, mut t1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for &(t, y) in curves.iter().flat_map(|c| c.points.iter()) {
        (t0, t1, y0, y1) = (t0.min(t), t1.max(t), y0.min(y), y1.max(y));
    }
    let top = (y1 * 1.5).min(100.0);
    let mut rest = root.clone();
    for ((panel, layout), height) in panels.iter().zip(&layouts).zip(heights) {
        let (area, below) = rest.split_vertically(height);
        rest = below;
        let (plot_area, key_area) = area.split_vertically(PLOT_HEIGHT);
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(format!("Packing fraction against trials ({})", panel.what), (FONT, style::TITLE))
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
        for c in &panel.curves {
            let style = c.colour.stroke_width(2);
            if c.dash.on > 0 {
                chart.draw_series(DashedLineSeries::new(c.points.iter().copied(), c.dash.on, c.dash.off, style))?;
            } else {
                chart.draw_series(LineSeries::new(c.points.iter().copied(), style))?;
            }
            chart
                .draw_series(marked(&c.points).into_iter().map(|p| EmptyElement::at(p) + marker((0, 0), c.colour, c.spheres)))?;
        }
        for c in &panel.curves {
            if let Some((a, gamma, lo, hi)) = c.fit {
                // Up to the top of the plot, at most 100% (a poor fit may pass the data's range).
                let pts: Vec<(f64, f64)> = (0..=40)
                    .map(|k| lo * (hi / lo).powf(k as f64 / 40.0))
                    .map(|t| (t, a * t.powf(gamma)))
                    .take_while(|&(_, y)| y <= top)
                    .collect();
                // The curve's colour, darker, thin; dashed as its curve is, finer.
                let RGBColor(r, g, b) = c.colour;
                let dark = RGBColor((f64::from(r) * 0.55) as u8, (f64::from(g) * 0.55) as u8, (f64::from(b) * 0.55) as u8);
                if c.dash.on > 0 {
                    chart.draw_series(DashedLineSeries::new(pts, c.dash.fit.0, c.dash.fit.1, dark.stroke_width(1)))?;
                } else {
                    chart.draw_series(LineSeries::new(pts, dark.stroke_width(1)))?;
                }
            }
        }
        draw_keys(&key_area, &keys, layout, &panel.curves)?;
    }
    root.present()?;
    Ok(())
}

/// Draws the legend of `curves` laid out as `layout` in `area`: each curve's sample as it is
/// drawn (solid or dashed, its markers at both ends), then the fits' thin line when `layout`
/// has its entry.
fn draw_keys<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    keys: &Geometry,
    layout: &Layout,
    curves: &[Curve],
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let font = TextStyle::from(key_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let entries = curves.iter().map(Some).chain(std::iter::once(None));
    for (curve, &(x, row)) in entries.zip(&layout.at) {
        let y = (KEYS_PAD + keys.row as u32 / 2) as i32 + keys.row * row as i32;
        let (left, right) = (x + 4, x + keys.sample - 4);
        let label = match curve {
            Some(c) => {
                let line = c.colour.stroke_width(2);
                for (from, to) in key_dashes(left, right, c.dash) {
                    area.draw(&PathElement::new(vec![(from, y), (to, y)], line))?;
                }
                area.draw(&(EmptyElement::at((left, y)) + marker((0, 0), c.colour, c.spheres)))?;
                area.draw(&(EmptyElement::at((right, y)) + marker((0, 0), c.colour, c.spheres)))?;
                c.label.clone()
            }
            None => {
                area.draw(&PathElement::new(vec![(left, y), (right, y)], BLACK.mix(0.8).stroke_width(1)))?;
                FIT_LABEL.to_string()
            }
        };
        area.draw(&Text::new(label, (x + keys.sample + keys.sample_gap, y), font.clone()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{and_list, by_shape, curve_styles, key_dashes, key_font, key_height, key_layout, legend, look_alike, places};
    use super::{left_out_text, marked, shown, values_text, Place};
    use super::{width, FIT_LABEL, KEYS, LONG_KEYS, MAX_WIDTH, OTHER_DASHES, PRESS, SOLID, WIDTH};
    use std::collections::HashSet;

    /// The `[sweep]` values of a group of a sweep without `[sweep]` keys.
    const NONE: &[String] = &[];

    /// Every curve of 8 powders of blocks and spheres under std, press and three other
    /// pressures has a style of its own: a colour per (shape, powder), 16 of them (they came
    /// round again after 8, only the markers told blocks from spheres), and dashes per pressure
    /// (every pressure but std was dashed as press).
    #[test]
    fn curves_get_distinct_styles() {
        let powders: Vec<String> = (0..8).map(|k| format!("powder{k}")).collect();
        let pressures = ["std", "weak", "press", "strong", "medium"];
        let mut curves = Vec::new();
        for p in &powders {
            for spheres in [false, true] {
                curves.extend(pressures.iter().map(|&q| ((spheres, p.as_str(), NONE), q)));
            }
        }
        let (styles, per_pressure) = curve_styles(&curves);
        assert!(!per_pressure);
        let rgb = |c: plotters::style::RGBColor| (c.0, c.1, c.2);
        let colours: HashSet<_> = styles.iter().map(|s| rgb(s.0)).collect();
        assert_eq!(colours.len(), 16);
        let dashes: Vec<_> = styles[..5].iter().map(|s| s.1).collect();
        assert_eq!(dashes, [SOLID, OTHER_DASHES[0], PRESS, OTHER_DASHES[1], OTHER_DASHES[2]]);
        assert!(styles.chunks(5).all(|c| c.iter().map(|s| s.1).eq(dashes.iter().copied())), "dashes per pressure");
        // The paper's std and press: blue and vermillion for granular and fine, as before.
        let (paper, _) = curve_styles(&[
            ((false, "granular", NONE), "std"),
            ((false, "granular", NONE), "press"),
            ((false, "fine", NONE), "std"),
        ]);
        assert_eq!(
            paper.iter().map(|s| (rgb(s.0), s.1)).collect::<Vec<_>>(),
            [((0, 114, 178), SOLID), ((0, 114, 178), PRESS), ((213, 94, 0), SOLID)]
        );
    }

    /// The groups of a `[sweep]` that differ only in its values get colours of their own (they
    /// drew alike, told apart by the legend's order only); a combination keeps its colour under
    /// every pressure.
    #[test]
    fn sweep_combinations_get_colours_of_their_own() {
        let (low, high) = (vec!["0.3".to_string()], vec!["0.5".to_string()]);
        let curves = [
            ((false, "fine", low.as_slice()), "std"),
            ((false, "fine", low.as_slice()), "press"),
            ((false, "fine", high.as_slice()), "std"),
            ((false, "fine", high.as_slice()), "press"),
        ];
        let (styles, per_pressure) = curve_styles(&curves);
        assert!(!per_pressure);
        assert_eq!(styles[0].0, styles[1].0);
        assert_eq!(styles[2].0, styles[3].0);
        assert_ne!(styles[0].0, styles[2].0);
        assert!(look_alike(&styles.iter().map(|s| (s.0, s.1, false)).collect::<Vec<_>>()).is_empty());
    }

    /// The legend's samples show the dashes: press's as before (8, a gap of 6, 8), the other
    /// pressures' distinct from it and from each other on the longer sample.
    #[test]
    fn key_samples_show_the_dashes() {
        assert_eq!(key_dashes(4, 26, PRESS), [(4, 12), (18, 26)]);
        assert_eq!(key_dashes(4, 26, SOLID), [(4, 26)]);
        let (left, right) = (4, LONG_KEYS.sample - 4);
        let mut all = vec![key_dashes(left, right, PRESS)];
        all.extend(OTHER_DASHES.iter().map(|&d| key_dashes(left, right, d)));
        for (k, pieces) in all.iter().enumerate() {
            assert!(pieces.len() >= 2, "{k}: {pieces:?}");
            assert!(pieces.iter().all(|&(a, b)| left <= a && a < b && b <= right), "{k}: {pieces:?}");
            assert!(pieces.windows(2).all(|w| w[0].1 < w[1].0), "{k}: {pieces:?}");
        }
        assert_eq!(all.iter().collect::<HashSet<_>>().len(), all.len());
        // The long dashes show at least one whole dash, longer than press's.
        assert!(key_dashes(left, right, OTHER_DASHES[1]).iter().any(|&(a, b)| b - a == 16));
    }

    /// The legend, below the plot, keeps every entry inside the figure for 1 to 16 curves
    /// (inside the plot, at its lower right, it covered the data of a sweep with two powders of
    /// blocks and spheres): labels as long as the paper's powders give go two a row, longer
    /// ones one a row; the fits' entry has a row of its own; the figure grows by the rows.
    #[test]
    fn the_legend_fits_below_the_plot() {
        for (keys, powder, columns) in [(KEYS, "bimodal1", 2), (KEYS, "a_custom_powder_name", 1), (LONG_KEYS, "bimodal1", 2)] {
            for n in 1..=16usize {
                let labels: Vec<String> =
                    (0..n).map(|k| format!("{powder} spheres press: γ = 0.58{k} ± 0.008, R² 0.91")).collect();
                let cells: Vec<(usize, usize)> = (0..n).map(|k| (k / 2, k % 2)).collect();
                let layout = key_layout(&keys, &labels, &cells, 2, true, 0, WIDTH);
                let mut all = labels.clone();
                all.push(FIT_LABEL.to_string());
                let widths = legend::label_widths(&all, &key_font());
                let what = format!("{n} curves of {powder}");
                legend::assert_fits(&keys, &layout, &widths, WIDTH, &what);
                assert_eq!(layout.rows, n.div_ceil(columns) + 1, "{what}: {layout:?}");
                assert_eq!(layout.at[n].1, layout.rows - 1, "{what}: the fits' entry last, alone");
                assert_eq!(key_height(&layout), 2 * super::KEYS_PAD + layout.rows as u32 * KEYS.row as u32);
            }
        }
        assert_eq!(key_layout(&KEYS, &["granular std".to_string()], &[(0, 0)], 1, false, 0, WIDTH).rows, 1);
        assert_eq!(key_layout(&LONG_KEYS, &["granular std".to_string()], &[(0, 0)], 1, false, 0, WIDTH).rows, 1);
    }

    /// With three pressures, each powder's legend entries are a row and each pressure a column
    /// (a grid of two columns put the third pressure under the first and the next powder's std
    /// under press, every other row starting with another pressure): the figure widens to
    /// fit three columns of labels as long as the paper's powders give, at most to
    /// `MAX_WIDTH`; two pressures keep the 1000 px and the layout of earlier reports.
    #[test]
    fn pressures_line_up_in_columns() {
        let pressures = ["std", "press", "half"];
        let powders = ["granular spheres", "bimodal1 blocks", "fine spheres", "a_custom_powder"];
        let mut labels = Vec::new();
        let mut cells = Vec::new();
        for (g, powder) in powders.iter().enumerate() {
            for (m, p) in pressures.iter().enumerate() {
                labels.push(format!("{powder} {p}: γ = 0.58{m} ± 0.008, R² 0.91"));
                cells.push((g, m));
            }
        }
        let widths = legend::label_widths(&labels, &key_font());
        let widest = *widths.iter().max().unwrap();
        let figure = width(&LONG_KEYS, widest, 3);
        assert!(WIDTH < figure && figure <= MAX_WIDTH, "{figure}");
        let layout = key_layout(&LONG_KEYS, &labels, &cells, 3, true, widest, figure);
        let mut all = widths.clone();
        all.extend(legend::label_widths(&[FIT_LABEL.to_string()], &key_font()));
        legend::assert_fits(&LONG_KEYS, &layout, &all, figure, "3 pressures");
        for (k, &(g, m)) in cells.iter().enumerate() {
            assert_eq!(layout.at[k].1, g, "a row per powder: {layout:?}");
            assert_eq!(layout.at[k].0, layout.at[m].0, "a column per pressure: {layout:?}");
        }
        assert_eq!(layout.rows, powders.len() + 1);
        // Two pressures: as wide as ever, std and press side by side.
        assert_eq!(width(&KEYS, widest, 2), WIDTH);
        // Many pressures: at most MAX_WIDTH, a powder's pressures on rows of their own.
        let nine: Vec<(usize, usize)> = (0..18).map(|k| (k / 9, k % 9)).collect();
        let many = key_layout(&LONG_KEYS, &vec![labels[0].clone(); 18], &nine, 9, false, widest, width(&LONG_KEYS, widest, 9));
        assert_eq!(width(&LONG_KEYS, widest, 9), MAX_WIDTH);
        assert!(many.at[..9].iter().all(|a| a.1 < many.at[9].1), "{many:?}");
        assert!((0..18).all(|k| many.at[k].0 == many.at[k % 9 % 3].0), "{many:?}");
        // Panels line up: a panel of short labels takes the columns of the widest.
        let short =
            key_layout(&LONG_KEYS, &["fine std".to_string(), "fine press".into()], &[(0, 0), (0, 1)], 3, false, widest, figure);
        assert_eq!(short.at[..2], layout.at[..2]);
    }

    /// Past 16 (shape, powder) series or 5 pressures styles repeat, and the figure finds the
    /// curves that look alike for its caption (they were silently the same); one powder with
    /// more than three other pressures gets a colour per pressure, 16 of them distinct.
    #[test]
    fn look_alike_curves_are_found() {
        let powders: Vec<String> = (0..17).map(|k| format!("pw{k}")).collect();
        let curves: Vec<(super::Series, &str)> = powders.iter().map(|p| ((false, p.as_str(), NONE), "std")).collect();
        let (styles, _) = curve_styles(&curves);
        let looks: Vec<_> = styles.iter().map(|s| (s.0, s.1, false)).collect();
        assert_eq!(look_alike(&looks), [vec![0, 16]]);
        assert_eq!(look_alike(&looks[..16]), Vec::<Vec<usize>>::new());
        // The marker tells blocks from spheres.
        let mixed = [(looks[0].0, looks[0].1, false), (looks[0].0, looks[0].1, true)];
        assert!(look_alike(&mixed).is_empty());
        // One powder under std, press and seven others: nine styles.
        let names: Vec<String> = (0..7).map(|k| format!("q{k}")).collect();
        let mut pressures = vec!["std", "press"];
        pressures.extend(names.iter().map(String::as_str));
        let one: Vec<(super::Series, &str)> = pressures.iter().map(|&p| ((false, "fine", NONE), p)).collect();
        let (styles, per_pressure) = curve_styles(&one);
        assert!(per_pressure);
        assert!(look_alike(&styles.iter().map(|s| (s.0, s.1, false)).collect::<Vec<_>>()).is_empty());
        // Three others: the dashes tell them apart; the powder keeps one colour.
        let (styles, per_pressure) = curve_styles(&one[..5]);
        assert!(!per_pressure && styles.iter().all(|s| s.0 == styles[0].0));
        // Two powders under seven others: dashes repeat, and so do the looks.
        let two: Vec<(super::Series, &str)> =
            ["a", "b"].iter().flat_map(|&w| pressures.iter().map(move |&p| ((false, w, NONE), p))).collect();
        let (styles, _) = curve_styles(&two);
        assert_eq!(look_alike(&styles.iter().map(|s| (s.0, s.1, false)).collect::<Vec<_>>()).len(), 2 * 3);
    }

    /// Blocks go to the upper panel and spheres to the lower, whichever comes first in the plan
    /// (`shape = ["spheres", "blocks"]` put the spheres above, under a caption that says
    /// otherwise); the groups of a `[sweep]` get legend cells of their own (they shared one, their
    /// labels drawn over each other); a row per (shape, powder, values), a column per pressure.
    #[test]
    fn curves_get_their_panels_and_cells() {
        let (none, per_trial, per_block) = (Vec::new(), vec!["\"per_trial\"".to_string()], vec!["\"per_block\"".to_string()]);
        let spheres_first: Vec<Place> = vec![
            (true, "a", &none, "std"),
            (true, "a", &none, "press"),
            (false, "a", &none, "std"),
            (false, "a", &none, "press"),
            (true, "b", &none, "press"),
            (false, "b", &none, "std"),
        ];
        let split = places(&spheres_first, true);
        assert_eq!(split, [(1, (0, 0)), (1, (0, 1)), (0, (0, 0)), (0, (0, 1)), (1, (1, 1)), (0, (1, 0))]);
        // One panel: a row per shape and powder.
        let one = places(&spheres_first, false);
        assert_eq!(one.iter().map(|p| p.1).collect::<Vec<_>>(), [(0, 0), (0, 1), (1, 0), (1, 1), (2, 1), (3, 0)]);
        let swept: Vec<Place> = vec![
            (false, "a", &per_trial, "std"),
            (false, "a", &per_trial, "press"),
            (false, "a", &per_block, "std"),
            (false, "a", &per_block, "press"),
        ];
        let cells: Vec<_> = places(&swept, false);
        assert_eq!(cells, [(0, (0, 0)), (0, (0, 1)), (0, (1, 0)), (0, (1, 1))]);
    }

    /// Blocks and spheres get a panel each past 16 curves; fewer, or one shape, one panel.
    #[test]
    fn shapes_get_panels_past_sixteen_curves() {
        let both = |n: usize| (0..n).map(|k| k % 2 == 1).collect::<Vec<bool>>();
        assert!(!by_shape(&both(16)));
        assert!(by_shape(&both(17)));
        assert!(by_shape(&both(30)));
        assert!(!by_shape(&[false; 30]));
        assert!(!by_shape(&[true; 30]));
    }

    /// Markers go at most four a decade, the first and last samples among them (one on each of
    /// about ten samples a decade hid the dashes); a short curve keeps all of its samples.
    #[test]
    fn markers_are_spread_out() {
        let mut points: Vec<(f64, f64)> = (1..10).map(|t| (f64::from(t), 1.0)).collect();
        points.extend((10..=60).map(|k| (10f64.powf(f64::from(k) / 10.0), 2.0)));
        let kept = marked(&points);
        assert_eq!(kept.first(), points.first());
        assert_eq!(kept.last(), points.last());
        assert!(kept.len() <= 6 * 4 + 2, "{} markers over 6 decades", kept.len());
        assert!(kept.len() >= 6 * 3, "{} markers over 6 decades", kept.len());
        for pair in kept[..kept.len() - 1].windows(2) {
            assert!((pair[1].0 / pair[0].0).log10() >= 0.25 - 1e-9, "{pair:?}");
        }
        let short = [(1.0, 1.0), (1.5, 2.0)];
        assert_eq!(marked(&short), short);
        assert!(marked(&[]).is_empty());
    }

    /// The caption lists the powders as prose.
    #[test]
    fn lists_read_as_prose() {
        let list = |items: &[&str]| and_list(&items.iter().map(|s| s.to_string()).collect::<Vec<_>>());
        assert_eq!(list(&[]), "");
        assert_eq!(list(&["fine"]), "fine");
        assert_eq!(list(&["granular", "fine"]), "granular and fine");
        assert_eq!(list(&["pw0", "pw1", "pw2"]), "pw0, pw1 and pw2");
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

    /// The caption names the powders without a curve and the block cases not shown, once each; nothing when every
    /// group is drawn.
    #[test]
    fn fig7_names_the_powders_and_cases_it_leaves_out() {
        let (b, s) = (false, true);
        let ids =
            [(b, "bimodal1", "I"), (b, "bimodal1", "II"), (s, "bimodal1", "-"), (b, "granular", "I"), (b, "granular", "II")];
        let drawn = ["granular".to_string()];
        assert_eq!(
            left_out_text(&ids, &drawn, "I"),
            " Not drawn: powder bimodal1; case II (as the paper, the figure shows granular and fine, when the folder has \
             them, in case I or the folder's first case; every group's γ is in `kinetics_summary.csv`)."
        );
        let two = [(b, "bimodal1", "I"), (b, "bimodal2", "I"), (b, "fine", "I")];
        assert!(left_out_text(&two, &["fine".to_string()], "I").starts_with(" Not drawn: powders bimodal1 and bimodal2 (as"));
        assert_eq!(left_out_text(&ids[3..4], &drawn, "I"), "");
    }

    /// A curve's label names each `[sweep]` value with its key, and adds nothing without keys.
    #[test]
    fn labels_name_the_sweep_values() {
        let owned = |items: &[&str]| items.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(
            values_text(&owned(&["sigma2", "fail_limit"]), &owned(&["0.3", "2000"])),
            " (sigma2 = 0.3, fail_limit = 2000)"
        );
        assert_eq!(values_text(&[], &[]), "");
    }
}
