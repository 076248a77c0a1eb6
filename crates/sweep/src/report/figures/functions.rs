//! Fig. 8 (RDF panels, SPEC R13) and Fig. 9 (orientational correlation panels with the mean
//! over the shells, SPEC R15), one PNG per powder. Each curve is the mean over replicas per
//! shell (shell midpoints, the sweep's `Δr`, by default the paper's `5/256`, up to `L/2` or
//! the sweep's `r_max`, where the axis ends), its band ± sem (a curve of one shell, `shell_width`
//! = `r_max`, a dot with its ± sem bar); the values are those of `rdf_summary.csv` and
//! `correlation_summary.csv`.
//!
//! - Fig. 8: rows `g_ll, g_ls, g_ss` (and for three or more classes `g_<a>_<b>` for the pairs
//!   with a class from 2 on) and `g` of all blocks (bimodal) or `g` (monomodal),
//!   columns std / press with one y scale per row, one curve per case (the paper's solid, a
//!   sweep's own cases dashed, in colours of their own: [`style::case_style`]); the thin dashed
//!   grey line is the ideal gas `g = 1`. The same of the spheres' centres (R17) in
//!   `fig8_spheres_rdf_<powder>.png` (a prefix of its own, so that no powder's name can make
//!   it collide with a block figure), one curve per panel.
//! - Fig. 9: rows are the cases, columns `g_x, g_y, g_z, g_u`, one curve per pressure; the
//!   dashed line of the curve's colour is its mean over the shells (the paper's red line).
//!   R15 takes the blocks of the sweep's `correlation_class` (by default bimodal1's large
//!   blocks only, as the paper does), which the title and caption name. A group none of whose
//!   replicas has two of those blocks has no curve, which the caption says; a powder of no group
//!   with a curve has no Fig. 9, which report.md says.
//!
//! Each figure's legend is below its title ([`KeyStrip`]), clear of every panel, in as many
//! centred rows as its entries need; the figure grows by the rows after the first.

use super::legend::{self, Geometry, Layout};
use super::style::{self, case_style, ClassNames, FONT, SERIES};
use super::{atomic_png, ordered, DrawResult, Figure};
use crate::report::analysis_summary::{correlation_class, Curve, GroupAnalysis};
use crate::report::data::GroupData;
use crate::spec::Shape;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// One curve of a panel, solid or in dashes of `dash` (px on, px off).
struct Line<'a> {
    colour: RGBColor,
    dash: Option<(u32, u32)>,
    curve: &'a Curve,
    mean: Option<f64>,
}

/// The highest `mean + sem` of the lines (at least 1 with the ideal gas line).
fn highest(lines: &[Line], ideal_gas: bool) -> f64 {
    lines
        .iter()
        .flat_map(|l| l.curve.bins.iter().flatten().map(|s| s.mean + s.sem.unwrap_or(0.0)))
        .fold(if ideal_gas { 1.0f64 } else { 0.0 }, f64::max)
}

/// The top of a panel's y axis: 10% above the highest curve.
fn y_top(highest: f64) -> f64 {
    if highest > 0.0 {
        highest * 1.1
    } else {
        1.0
    }
}

/// One entry of a figure's legend: a line of a colour, solid or in dashes of `dash` (px on, px
/// off, as its curves), and its label.
struct Key {
    label: String,
    colour: RGBColor,
    dash: Option<(u32, u32)>,
}

/// The pieces `(from, to)` (px) of a legend sample from `left` to `right` drawn in dashes of
/// `dash`: one piece when solid; else dashes from the left, the last cut at `right` and left out
/// when that makes it shorter than half a dash (a stub that looked like a dot).
fn sample_pieces(left: i32, right: i32, dash: Option<(u32, u32)>) -> Vec<(i32, i32)> {
    let Some((on, off)) = dash else { return vec![(left, right)] };
    let (on, off) = (on.max(1) as i32, off as i32);
    let mut pieces: Vec<(i32, i32)> =
        (0..).map(|k| left + k * (on + off)).take_while(|&x| x < right).map(|x| (x, (x + on).min(right))).collect();
    if pieces.len() > 1 && pieces.last().is_some_and(|&(a, b)| 2 * (b - a) < on) {
        pieces.pop();
    }
    pieces
}

/// The dashes (px on, px off) of Fig. 9's mean over the shells, in the panels and the legend.
const MEAN_DASH: (u32, u32) = (10, 6);

/// Tick label size (px) of the panels: larger than [`style::TICK`], as these figures are 1360 and
/// 1840 px wide and shown shrunk.
const PANEL_TICK: u32 = style::TICK + 2;

/// Height (px) of the legend strip below a figure's title with one row of entries.
const KEY_STRIP: u32 = 36;

/// Legend geometry (px): the line sample (long enough for two of the longest custom case dashes,
/// [`style::CUSTOM_CASE_DASHES`]), sample to label, between entries, from one row to the next
/// (each row after the first adds this to the strip), and the margin at each side.
const KEYS: Geometry = Geometry { sample: 34, sample_gap: 8, entry_gap: 34, row: 28, side: 20 };

/// The legend's text (a little larger than [`style::LEGEND`], as the panels' ticks are).
fn key_font() -> FontDesc<'static> {
    style::font(style::LEGEND + 2)
}

/// A figure's legend laid out for its width: the entries in centred rows ([`Geometry::rows`]),
/// as many as they need.
struct KeyStrip<'a> {
    keys: &'a [Key],
    layout: Layout,
}

impl<'a> KeyStrip<'a> {
    /// The legend of `keys` for a figure `width` px wide.
    fn new(keys: &'a [Key], width: u32) -> Self {
        let labels: Vec<String> = keys.iter().map(|k| k.label.clone()).collect();
        KeyStrip { keys, layout: KEYS.rows(&legend::label_widths(&labels, &key_font()), width) }
    }

    /// The strip's height (px): one row's, and a row's pitch for each further row.
    fn height(&self) -> u32 {
        KEY_STRIP + self.layout.extra_height(&KEYS)
    }

    /// Draws the legend in a strip at the top of `area` (below the title), clear of every panel,
    /// and returns the area below it for the panels.
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DrawingArea<DB, Shift>>
    where
        DB::ErrorType: 'static,
    {
        let (strip, rest) = area.split_vertically(self.height());
        let font = TextStyle::from(key_font()).pos(Pos::new(HPos::Left, VPos::Center));
        for (k, &(x, row)) in self.keys.iter().zip(&self.layout.at) {
            let y = KEY_STRIP as i32 / 2 + KEYS.row * row as i32;
            let line = k.colour.stroke_width(3);
            for (from, to) in sample_pieces(x, x + KEYS.sample, k.dash) {
                strip.draw(&PathElement::new(vec![(from, y), (to, y)], line))?;
            }
            strip.draw(&Text::new(k.label.clone(), (x + KEYS.sample + KEYS.sample_gap, y), font.clone()))?;
        }
        Ok(rest)
    }
}

/// The power of ten a panel's y axis from 0 to `top` is labelled in: `Some(e)` for axes under
/// 0.05 (Fig. 9's correlations of random angles, 1e-6 to 1e-2), whose ticks then read `y / 10^e`
/// with the factor in the axis's description (`g_x(r) / 10⁻³`: ticks `1.0e-3` in every panel
/// were hard to read and to compare), `None` otherwise.
fn y_power(top: f64) -> Option<i32> {
    (top > 0.0 && top < 0.05).then(|| top.log10().floor() as i32)
}

/// `10` and `e` in superscript digits (`10⁻³`).
fn power_of_ten(e: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let digits: String = e.unsigned_abs().to_string().chars().map(|d| DIGITS[d.to_digit(10).unwrap_or(0) as usize]).collect();
    format!("10{}{digits}", if e < 0 { "⁻" } else { "" })
}

/// Height (px) of a panel's x label area without the axis's description (its tick labels).
const X_TICKS: u32 = 30;

/// What the bottom row of panels adds to it for the description, shown there only (every panel
/// has the same x axis; the description under each of Fig. 9's 24 panels crowded it).
const X_DESC: u32 = 24;

/// `area` split into `rows` × `columns` panels, row-major, the last row [`X_DESC`] px taller so
/// that every plot is the same size.
fn panel_grid<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, rows: usize, columns: usize) -> Vec<DrawingArea<DB, Shift>> {
    let (_, h) = area.dim_in_pixel();
    let row = (h.saturating_sub(X_DESC) / rows.max(1) as u32) as i32;
    let breaks: Vec<i32> = (1..rows as i32).map(|r| r * row).collect();
    let row_areas = area.split_by_breakpoints([] as [i32; 0], breaks);
    row_areas.iter().flat_map(|r| r.split_evenly((1, columns))).collect()
}

/// One panel: its y axis from 0 to `top`; the x axis's description when `x_desc` (the bottom
/// row of a figure).
#[allow(clippy::too_many_arguments)]
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    y_desc: &str,
    lines: &[Line],
    top: f64,
    ideal_gas: bool,
    x_desc: bool,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let r_max = lines.iter().map(|l| l.curve.r_max).fold(0.0f64, f64::max);
    let r_max = if r_max > 0.0 { r_max } else { 0.5 };
    let power = y_power(top);
    let y_desc = match power {
        Some(e) => format!("{y_desc} / {}", power_of_ten(e)),
        None => y_desc.to_string(),
    };
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, style::CAPTION))
        .margin(12)
        // Room at the right for the half of the last x tick's label past the axis.
        .margin_right(22)
        .x_label_area_size(X_TICKS + if x_desc { X_DESC } else { 0 })
        .y_label_area_size(66)
        .build_cartesian_2d(0.0..r_max, 0.0..top)?;
    let mut mesh = chart.configure_mesh();
    if x_desc {
        mesh.x_desc("distance r (domain units)");
    }
    mesh.y_desc(y_desc)
        .label_style((FONT, PANEL_TICK))
        .axis_desc_style((FONT, style::LABEL))
        .x_labels(6)
        .y_labels(6)
        .y_label_formatter(&|y| match (*y == 0.0, power) {
            (true, _) => "0".into(),
            (false, Some(e)) => format!("{:.1}", y / 10f64.powi(e)),
            (false, None) => format!("{y:.2}"),
        })
        .light_line_style(BLACK.mix(0.05))
        .draw()?;
    if ideal_gas {
        chart.draw_series(DashedLineSeries::new([(0.0, 1.0), (r_max, 1.0)], 6, 4, BLACK.mix(0.35).stroke_width(1)))?;
    }
    for l in lines {
        let pts: Vec<(f64, f64, f64)> =
            l.curve.r_mid.iter().zip(&l.curve.bins).filter_map(|(&r, s)| s.map(|s| (r, s.mean, s.sem.unwrap_or(0.0)))).collect();
        if pts.is_empty() {
            continue;
        }
        let mut band: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1 + p.2)).collect();
        band.extend(pts.iter().rev().map(|p| (p.0, (p.1 - p.2).max(0.0))));
        chart.draw_series(std::iter::once(Polygon::new(band, l.colour.mix(0.2).filled())))?;
        if let [(r, m, e)] = pts[..] {
            // One shell (Δr = r_max): a line through one point draws nothing, so a dot and its ± sem bar.
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(r, (m - e).max(0.0)), (r, m + e)],
                l.colour.stroke_width(2),
            )))?;
            chart.draw_series(std::iter::once(Circle::new((r, m), 5, l.colour.filled())))?;
        }
        let line = pts.iter().map(|p| (p.0, p.1));
        match l.dash {
            Some((on, off)) => chart.draw_series(DashedLineSeries::new(line, on, off, l.colour.stroke_width(2)))?,
            None => chart.draw_series(LineSeries::new(line, l.colour.stroke_width(2)))?,
        };
        if let Some(m) = l.mean {
            let (on, off) = MEAN_DASH;
            chart.draw_series(DashedLineSeries::new([(0.0, m), (r_max, m)], on, off, l.colour.stroke_width(2)))?;
        }
    }
    Ok(())
}

/// The powders of the groups with finished blocks (or spheres), in order.
fn powders(groups: &[GroupData], spheres: bool) -> Vec<String> {
    let mut p: Vec<String> = Vec::new();
    for g in groups.iter().filter(|g| if spheres { g.has_spheres() } else { g.has_blocks() }) {
        if !p.contains(&g.first.powder) {
            p.push(g.first.powder.clone());
        }
    }
    p
}

/// The block groups of one powder with their analyses, of one `[sweep]` combination (its first group's, in plan
/// order: the figures have one curve per case or pressure, and took the first group of each, whatever its
/// combination), the pressures and cases among them (pressures in the plan's order, finished or not, so that a
/// first group without results does not turn the columns round; cases in the paper's order), and the groups of that
/// combination without a finished replica (`case I std`, plan order), whose curves the figures lack.
struct PowderGroups<'a, 'b> {
    mine: Vec<(&'a GroupData<'b>, &'a GroupAnalysis)>,
    pressures: Vec<String>,
    cases: Vec<String>,
    unfinished: Vec<String>,
}

fn powder_groups<'a, 'b>(
    groups: &'a [GroupData<'b>],
    analyses: &'a [GroupAnalysis],
    powder: &str,
    spheres: bool,
) -> PowderGroups<'a, 'b> {
    let shape = |g: &GroupData| if spheres { g.has_spheres() } else { g.has_blocks() };
    let mut mine: Vec<(&GroupData, &GroupAnalysis)> =
        groups.iter().zip(analyses).filter(|(g, _)| g.first.powder == powder && shape(g)).collect();
    let values = mine.first().map(|(g, _)| g.first.axes.clone());
    if let Some(values) = &values {
        mine.retain(|(g, _)| &g.first.axes == values);
    }
    let planned = ordered(groups.iter().filter(|g| g.first.powder == powder).map(|g| &g.first.pressure));
    let pressures = planned.into_iter().filter(|&p| mine.iter().any(|(g, _)| &g.first.pressure == p)).cloned().collect();
    let mut cases = ordered(mine.iter().map(|(g, _)| g.first.case.clone()));
    cases.sort_by_key(|c| style::case_rank(c));
    let kind = if spheres { Shape::Spheres } else { Shape::Blocks };
    let unfinished = groups
        .iter()
        .filter(|g| g.first.powder == powder && g.first.shape == kind && Some(&g.first.axes) == values.as_ref())
        .filter(|g| !g.is_finished())
        .map(|g| group_label(g, spheres))
        .collect();
    PowderGroups { mine, pressures, cases, unfinished }
}

/// A group as the captions of Figs. 8 and 9 name it: `case I std`, or the pressure alone for spheres.
fn group_label(g: &GroupData, spheres: bool) -> String {
    if spheres {
        g.first.pressure.clone()
    } else {
        format!("case {} {}", g.first.case, g.first.pressure)
    }
}

/// The caption's sentence on the groups of a figure without a finished replica (empty when none).
fn unfinished_text(unfinished: &[String]) -> String {
    match unfinished {
        [] => String::new(),
        [_] => format!(" No curve for {}: none of its replicas has finished (pending or failed).", unfinished[0]),
        _ => format!(" No curve for {}: none of their replicas has finished (pending or failed).", unfinished.join(", ")),
    }
}

/// A white canvas of `size` pixels at `path` with a figure title, the area below it.
fn titled_canvas<'a>(
    path: &'a Path,
    size: (u32, u32),
    title: &str,
) -> DrawResult<DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>> {
    style::init();
    let area = BitMapBackend::new(path, size).into_drawing_area();
    area.fill(&WHITE)?;
    style::titled(&area, title)
}

/// The analysis settings of a powder's groups for a caption: `Δr = 5/256` or the sweep's
/// width, and the cutoff when it is not `L/2`.
fn shells_text(group: &GroupData) -> String {
    let p = &group.first.analysis.params;
    let dr = if p.shell_width == packing_core::analysis::PAPER_SHELL_WIDTH {
        "Δr = 5/256".to_string()
    } else {
        format!("Δr = {}", p.shell_width)
    };
    match p.r_max {
        Some(r) => format!("{dr}, up to r_max = {r}"),
        None => format!("{dr}, up to L/2"),
    }
}

/// A panel's caption: the paper's large and small for two classes of which class 0 is the
/// larger; otherwise the partials' classes, as Table 4 names them (`g_<a>_<b>`: class `b`
/// around class `a`).
fn function_desc(name: &str, names: ClassNames) -> String {
    if let Some((a, b)) = name.strip_prefix("g_").and_then(|ab| ab.split_once('_')) {
        return format!("{name}: class {b} around class {a}");
    }
    let desc = match (name, names == ClassNames::LargeSmall) {
        ("g", _) => "g: all blocks",
        ("g_ll", true) => "g_ll: large around large",
        ("g_ls", true) => "g_ls: small around large",
        ("g_ss", true) => "g_ss: small around small",
        ("g_ll", false) => "g_ll: class 0 around class 0",
        ("g_ls", false) => "g_ls: class 1 around class 0",
        ("g_ss", false) => "g_ss: class 1 around class 1",
        ("g_x", _) => "g_x",
        ("g_y", _) => "g_y",
        ("g_z", _) => "g_z",
        _ => "g_u",
    };
    desc.to_string()
}

/// Fig. 8's legend: one entry per case, drawn as its curves ([`case_style`]: custom cases
/// dashed, in colours of their own); the spheres' one curve per panel: one entry.
fn rdf_keys(cases: &[String], drawn: &[&String], spheres: bool) -> Vec<Key> {
    if spheres {
        vec![Key { label: "spheres".into(), colour: SERIES[0], dash: None }]
    } else {
        let key = |c: &&String| {
            let style = case_style(c, cases);
            Key { label: format!("case {c}"), colour: style.colour, dash: style.dash }
        };
        drawn.iter().map(key).collect()
    }
}

/// Fig. 9's colour of pressure `p` of the figure's `pressures`: std blue, press vermillion, the
/// others in their order there [`OTHER_PRESSURES`]' colours (14 distinct: the sixth other
/// pressure was the first's colour again, and with std or press after a custom one, sooner);
/// past those, colours repeat ([`repeated_pressures`], said in the caption).
fn pressure_colour(p: &str, pressures: &[String]) -> RGBColor {
    match p {
        "std" => SERIES[0],
        "press" => SERIES[1],
        _ => style::series_colour(OTHER_PRESSURES[style::custom_rank(p, pressures) % OTHER_PRESSURE_COLOURS]),
    }
}

/// The colours ([`style::series_colour`]) of the pressures other than std and press, in turn:
/// orange and sky blue as earlier reports gave them, then bluish green, reddish purple, black and
/// the rest; grey last, as the legend's entry for the mean over the shells is grey (the third
/// other pressure was grey, its dashed mean like that entry).
const OTHER_PRESSURES: [usize; 14] = [4, 5, 2, 3, 7, 8, 9, 10, 11, 12, 13, 14, 15, 6];

/// How many colours Fig. 9 has for pressures other than std and press.
const OTHER_PRESSURE_COLOURS: usize = OTHER_PRESSURES.len();

/// The pressures of `pressures` whose colour repeats an earlier one's in Fig. 9, with it:
/// `(earlier, later)`, for the caption.
fn repeated_pressures(pressures: &[String]) -> Vec<(String, String)> {
    let others: Vec<&String> = pressures.iter().filter(|q| style::custom_pressure(q)).collect();
    others
        .iter()
        .enumerate()
        .skip(OTHER_PRESSURE_COLOURS)
        .map(|(k, p)| (others[k % OTHER_PRESSURE_COLOURS].to_string(), p.to_string()))
        .collect()
}

/// The caption's sentence on the pressures that share a colour in Fig. 9 (empty when none do).
fn repeats_text(pressures: &[String]) -> String {
    let pairs: Vec<String> = repeated_pressures(pressures).iter().map(|(a, b)| format!("{b} as {a}")).collect();
    if pairs.is_empty() {
        String::new()
    } else {
        format!(
            " Past {} pressures besides std and press the colours repeat, in the legend's order: {}.",
            OTHER_PRESSURE_COLOURS,
            pairs.join(", ")
        )
    }
}

/// Fig. 9's legend: one entry per pressure, then the dashed mean.
fn correlation_keys(pressures: &[String]) -> Vec<Key> {
    let mut keys: Vec<Key> =
        pressures.iter().map(|p| Key { label: p.clone(), colour: pressure_colour(p, pressures), dash: None }).collect();
    keys.push(Key { label: "dashed: its mean over the shells".into(), colour: RGBColor(110, 110, 110), dash: Some(MEAN_DASH) });
    keys
}

/// Writes `fig8_rdf_<powder>.png` for every powder of the folder with blocks, and
/// `fig8_spheres_rdf_<powder>.png` for every one with spheres; `axis_keys` are the plan's `[sweep]` keys, whose values
/// shown ([`powder_groups`]) the caption names. A group none of whose replicas has two fillers has no `g` (no pairs),
/// which the caption says; a powder of no group with `g` gets no figure, and is returned after the figures (its
/// panels showed the library's g = 0 of a single block).
pub fn draw_rdf(
    root: &Path,
    groups: &[GroupData],
    analyses: &[GroupAnalysis],
    axis_keys: &[String],
) -> anyhow::Result<(Vec<Figure>, Vec<String>)> {
    let mut figs = Vec::new();
    let mut without = Vec::new();
    let each = [false, true].into_iter().flat_map(|spheres| powders(groups, spheres).into_iter().map(move |p| (p, spheres)));
    for (powder, spheres) in each.collect::<Vec<_>>() {
        let PowderGroups { mine, pressures, cases, unfinished } = powder_groups(groups, analyses, &powder, spheres);
        // The groups without `g`: no replica has two blocks (spheres), so there are no pairs.
        let lacking: Vec<&GroupData> =
            mine.iter().filter(|(_, a)| !a.rdf.iter().any(|c| c.name == "g" && c.present())).map(|(g, _)| *g).collect();
        if lacking.len() == mine.len() {
            without.push(if spheres { format!("{powder} (spheres)") } else { powder });
            continue;
        }
        let filler = if spheres { "spheres" } else { "blocks" };
        let no_curve = if lacking.is_empty() {
            String::new()
        } else {
            let names: Vec<String> = lacking.iter().map(|g| group_label(g, spheres)).collect();
            format!(" No curve for {}: no replica has two {filler} (`rdf_summary.csv` has no rows of them).", names.join(", "))
        };
        let monomodal = mine[0].0.first.spec.powder.is_monomodal();
        // The partials as the group's curves name them (`g` first there, last here).
        let named: Vec<&str> =
            if monomodal { vec!["g"] } else { mine[0].1.rdf.iter().skip(1).map(|c| c.name.as_str()).chain(["g"]).collect() };
        // A partial that no group has (no pairs of its classes in any replica: a class of at most one block) gets
        // no row, which the caption says (its row was drawn empty).
        let has = |f: &str| mine.iter().any(|(_, a)| a.rdf.iter().any(|c| c.name == f && c.present()));
        let (functions, no_row): (Vec<&str>, Vec<&str>) = named.into_iter().partition(|f| has(f));
        let no_row = if no_row.is_empty() {
            String::new()
        } else {
            format!(
                " No row for {}: no replica has pairs of those classes (a class of one or no {filler}; \
                 `rdf_summary.csv` has no rows of them).",
                no_row.join(", ")
            )
        };
        let (prefix, what) = if spheres { ("fig8_spheres_rdf", " spheres") } else { ("fig8_rdf", "") };
        let file = format!("{prefix}_{powder}.png");
        let path = root.join(&file);
        // The legend names the cases with a curve (their colours stay those among all the cases).
        let drawn: Vec<&String> = cases
            .iter()
            .filter(|&c| mine.iter().any(|(g, _)| &g.first.case == c && !lacking.iter().any(|l| std::ptr::eq(*l, *g))))
            .collect();
        let keys = rdf_keys(&cases, &drawn, spheres);
        let w = 680 * pressures.len() as u32;
        let strip = KeyStrip::new(&keys, w);
        let h = 420 * functions.len() as u32 + 50 + strip.height() + style::TITLE_MARGIN;
        atomic_png(&path, |p| -> DrawResult<()> {
            let area = titled_canvas(p, (w, h), &format!("Radial distribution functions, {powder}{what}"))?;
            let area = strip.draw(&area)?;
            let cells = panel_grid(&area, functions.len(), pressures.len());
            for (fi, f) in functions.iter().enumerate() {
                let row: Vec<Vec<Line>> = pressures
                    .iter()
                    .map(|p| {
                        cases
                            .iter()
                            .filter_map(|c| {
                                let (_, a) = mine.iter().find(|(g, _)| &g.first.case == c && &g.first.pressure == p)?;
                                let curve = a.rdf.iter().find(|x| x.name == *f).filter(|x| x.present())?;
                                let style = case_style(c, &cases);
                                let (colour, dash) = if spheres { (SERIES[0], None) } else { (style.colour, style.dash) };
                                Some(Line { colour, dash, curve, mean: None })
                            })
                            .collect()
                    })
                    .collect();
                // One scale per row, so that std and press compare at a glance.
                let top = y_top(row.iter().map(|l| highest(l, true)).fold(0.0, f64::max));
                for (pi, (p, lines)) in pressures.iter().zip(&row).enumerate() {
                    let desc = function_desc(f, ClassNames::of(&mine[0].0.first.spec.powder, spheres));
                    let cap = format!("{}, {p}", if spheres { desc.replace("blocks", "spheres") } else { desc });
                    let bottom = fi + 1 == functions.len();
                    panel(&cells[fi * pressures.len() + pi], &cap, &format!("{f}(r)"), lines, top, true, bottom)?;
                }
            }
            area.present()?;
            Ok(())
        })?;
        figs.push(Figure {
            file,
            title: format!("Fig. 8: radial distribution functions, {powder}{what}"),
            caption: format!(
                "RDFs of the {}, {}, ρ₂ = N₂/V) for {powder}: {} per row, \
                 {} per column (one y scale per row), {}; mean over replicas with a ± sem band. \
                 Dashed grey: the ideal gas g = 1.{}{}{}{}",
                if spheres {
                    "sphere centres (SPEC R13 of R17's spheres; the paper shows none"
                } else {
                    "centres of mass (SPEC R13"
                },
                shells_text(mine[0].0),
                functions.join(", "),
                pressures.join(" / "),
                match (spheres, cases.iter().any(|c| style::case_rank(c) >= 6)) {
                    (true, _) => "one curve per panel",
                    (false, true) => "one curve per case (the paper's solid, the sweep's own dashed)",
                    (false, false) => "one curve per case",
                },
                no_row,
                no_curve,
                unfinished_text(&unfinished),
                super::combination_text(axis_keys, &mine[0].0.first.axes)
            ),
        });
    }
    Ok((figs, without))
}

/// Writes `fig9_correlation_<powder>.png` for every powder of the folder with an R15 curve; `axis_keys` as for
/// [`draw_rdf`]. R15 needs two blocks of those it takes: a group none of whose replicas has them has no curve (and
/// no rows in `correlation_summary.csv`), which the caption says; a powder of no group with a curve gets no figure,
/// and is returned after the figures (they were drawn, panels empty, without a word).
pub fn draw_correlation(
    root: &Path,
    groups: &[GroupData],
    analyses: &[GroupAnalysis],
    axis_keys: &[String],
) -> anyhow::Result<(Vec<Figure>, Vec<String>)> {
    const SHOWN: [(&str, usize); 4] = [("g_x", 2), ("g_y", 3), ("g_z", 1), ("g_u", 4)];
    let mut figs = Vec::new();
    let mut without = Vec::new();
    for powder in powders(groups, false) {
        let PowderGroups { mine, pressures, cases, unfinished } = powder_groups(groups, analyses, &powder, false);
        // The groups with no R15 curve, by case (the paper's order) and pressure.
        let mut lacking: Vec<String> = Vec::new();
        for c in &cases {
            for p in &pressures {
                let group = mine.iter().find(|(g, _)| &g.first.case == c && &g.first.pressure == p);
                if group.is_some_and(|(_, a)| !a.corr.iter().any(Curve::present)) {
                    lacking.push(format!("case {c} {p}"));
                }
            }
        }
        if lacking.len() == mine.len() {
            without.push(powder);
            continue;
        }
        let no_curve = if lacking.is_empty() {
            String::new()
        } else {
            format!(
                " No curve for {}: no replica has two blocks of those R15 takes (`correlation_summary.csv` has no rows \
                 of them).",
                lacking.join(", ")
            )
        };
        let class = mine[0].1.corr_class;
        let file = format!("fig9_correlation_{powder}.png");
        let path = root.join(&file);
        let keys = correlation_keys(&pressures);
        let w = 4 * 460;
        let strip = KeyStrip::new(&keys, w);
        let h = 340 * cases.len() as u32 + 50 + strip.height() + style::TITLE_MARGIN;
        // The blocks R15 took, by the names Table 4 gives their class.
        let which = class.map(|k| match (ClassNames::of(&mine[0].0.first.spec.powder, false), k) {
            (ClassNames::LargeSmall, 0) => "large blocks only".to_string(),
            (ClassNames::LargeSmall, 1) => "small blocks only".to_string(),
            _ => format!("class {k} only"),
        });
        atomic_png(&path, |p| -> DrawResult<()> {
            let title = match &which {
                Some(w) => format!("Orientational correlation functions, {powder} ({w})"),
                None => format!("Orientational correlation functions, {powder}"),
            };
            let area = titled_canvas(p, (w, h), &title)?;
            let area = strip.draw(&area)?;
            let cells = panel_grid(&area, cases.len(), SHOWN.len());
            for (ci, c) in cases.iter().enumerate() {
                for (fi, (f, k)) in SHOWN.iter().enumerate() {
                    let lines: Vec<Line> = pressures
                        .iter()
                        .filter_map(|p| {
                            let (_, a) = mine.iter().find(|(g, _)| &g.first.case == c && &g.first.pressure == p)?;
                            let curve = a.corr.iter().find(|x| x.name == *f).filter(|x| x.present())?;
                            let colour = pressure_colour(p, &pressures);
                            Some(Line { colour, dash: None, curve, mean: a.corr_means[*k].map(|s| s.mean) })
                        })
                        .collect();
                    panel(
                        &cells[ci * SHOWN.len() + fi],
                        &format!("{}, case {c}", function_desc(f, ClassNames::Indexed)),
                        &format!("{f}(r)"),
                        &lines,
                        y_top(highest(&lines, false)),
                        false,
                        ci + 1 == cases.len(),
                    )?;
                }
            }
            area.present()?;
            Ok(())
        })?;
        figs.push(Figure {
            file,
            title: format!("Fig. 9: orientational correlation functions, {powder}"),
            caption: format!(
                "g_x, g_y, g_z, g_u (SPEC R15, Lorentzian Γ = {:e}, {}) for {powder}{}: one row per case, \
                 one curve per pressure ({}), mean over replicas with a ± sem band; the dashed line of the same colour \
                 is the mean over the shells (the paper's red line; `orientation_summary.csv`, `corr_mean_*`). \
                 Aligned angles give the Lorentzian's maximum, so there g_k equals g; random angles give g_k near 0 \
                 (an axis that ends below 0.05 reads in a power of ten: on `g_x(r) / 10⁻³` the tick 2.0 is 2 × 10⁻³).{}{}{}{}",
                mine[0].0.first.analysis.params.lorentz_width,
                shells_text(mine[0].0),
                match (&which, class == correlation_class(&mine[0].0.first.powder)) {
                    (Some(w), true) => format!(", {w} (as in the paper)"),
                    (Some(w), false) => format!(", {w}"),
                    (None, _) => String::new(),
                },
                pressures.join(", "),
                repeats_text(&pressures),
                no_curve,
                unfinished_text(&unfinished),
                super::combination_text(axis_keys, &mine[0].0.first.axes)
            ),
        });
    }
    Ok((figs, without))
}

#[cfg(test)]
mod tests {
    use super::{case_style, panel_grid, power_of_ten, sample_pieces, style, y_power, X_DESC};
    use super::{
        correlation_keys, function_desc, legend, rdf_keys, repeated_pressures, repeats_text, ClassNames, KeyStrip, KEYS,
        KEY_STRIP,
    };
    use plotters::prelude::{BitMapBackend, IntoDrawingArea};
    use std::collections::HashSet;

    /// Fig. 9's pressures get distinct colours: std and press theirs, and 14 others, wherever
    /// std and press stand among them (the sixth other was the first's colour again, and with
    /// std between two others the fifth); past 14 the caption names the repeats.
    #[test]
    fn pressures_get_distinct_colours() {
        let names = |n: usize| (0..n).map(|k| format!("q{k}")).collect::<Vec<String>>();
        let rgb = |k: &super::Key| (k.colour.0, k.colour.1, k.colour.2);
        for n in 0..=14 {
            let mut pressures = names(n);
            pressures.insert(n / 2, "std".into());
            pressures.insert(n.min(1), "press".into());
            let keys = correlation_keys(&pressures);
            let colours: HashSet<_> = keys[..pressures.len()].iter().map(rgb).collect();
            assert_eq!(colours.len(), pressures.len(), "{pressures:?}");
            assert!(repeated_pressures(&pressures).is_empty() && repeats_text(&pressures).is_empty());
            let std = pressures.iter().position(|p| p == "std").unwrap();
            assert_eq!(rgb(&keys[std]), (0, 114, 178));
        }
        // The colours of std, press and one other are those of earlier reports.
        let three = correlation_keys(&["std".into(), "press".into(), "half".into()]);
        assert_eq!(three[..3].iter().map(rgb).collect::<Vec<_>>(), [(0, 114, 178), (213, 94, 0), (230, 159, 0)]);
        // No pressure but the 14th other is grey, as the mean's legend entry is.
        let thirteen = names(13);
        let keys = correlation_keys(&thirteen);
        let mean = rgb(keys.last().unwrap());
        let grey = |c: (u8, u8, u8)| c.0 == c.1 && c.1 == c.2 && c.0 > 60;
        assert!(grey(mean));
        assert!(keys[..13].iter().all(|k| !grey(rgb(k))), "a grey pressure among the first 13 others");
        let sixteen = names(16);
        assert_eq!(repeated_pressures(&sixteen), [("q0".into(), "q14".into()), ("q1".into(), "q15".into())]);
        assert!(repeats_text(&sixteen).contains("q14 as q0, q15 as q1"), "{}", repeats_text(&sixteen));
    }

    /// Fig. 8's legend of `cases`, every one drawn.
    fn all_keys(cases: &[String]) -> Vec<super::Key> {
        rdf_keys(cases, &cases.iter().collect::<Vec<_>>(), false)
    }

    /// Fig. 8's legend leaves out a case without a curve (its only group has one block), and the
    /// others keep the colours of their curves, which are those among all the cases.
    #[test]
    fn fig8_legend_names_the_cases_drawn() {
        let cases: Vec<String> = ["I", "II", "mine"].iter().map(|c| c.to_string()).collect();
        let keys = rdf_keys(&cases, &[&cases[1], &cases[2]], false);
        let labels: Vec<&str> = keys.iter().map(|k| k.label.as_str()).collect();
        assert_eq!(labels, ["case II", "case mine"]);
        for (key, case) in keys.iter().zip(&cases[1..]) {
            assert_eq!(key.colour, case_style(case, &cases).colour, "{case}");
        }
    }

    /// Every entry of Fig. 8's and Fig. 9's legends lies inside the figure, for 1 to 8 cases or
    /// pressures with long custom names (one row ran past the right edge of Fig. 8, 680 px wide
    /// with one pressure), and the strip grows by a row's pitch for each row after the first.
    #[test]
    fn the_key_strip_fits_the_figure() {
        for n in 1..=8 {
            let names: Vec<String> = (0..n).map(|k| format!("a_very_long_custom_case_name_{k}")).collect();
            let paper: Vec<String> =
                ["I", "II", "III", "IV", "V", "VI", "VII", "VIII"][..n].iter().map(|c| c.to_string()).collect();
            let figures = [
                ("Fig. 8, long names", all_keys(&names), 680),
                ("Fig. 8, paper's cases", all_keys(&paper), 680),
                ("Fig. 8, two pressures", all_keys(&names), 2 * 680),
                ("Fig. 9", correlation_keys(&names), 4 * 460),
            ];
            for (what, keys, width) in figures {
                let strip = KeyStrip::new(&keys, width);
                let labels: Vec<String> = keys.iter().map(|k| k.label.clone()).collect();
                let widths = legend::label_widths(&labels, &super::key_font());
                legend::assert_fits(&KEYS, &strip.layout, &widths, width, &format!("{what}, {n} entries"));
                assert_eq!(strip.height(), KEY_STRIP + (strip.layout.rows as u32 - 1) * KEYS.row as u32, "{what}");
            }
        }
        // The paper's six cases on one pressure no longer fit one row of 680 px; four do.
        let six: Vec<String> = ["I", "II", "III", "IV", "V", "VI"].iter().map(|c| c.to_string()).collect();
        assert_eq!(KeyStrip::new(&all_keys(&six), 680).layout.rows, 2);
        assert_eq!(KeyStrip::new(&all_keys(&six[..4]), 680).layout.rows, 1);
        assert_eq!(KeyStrip::new(&all_keys(&six), 1360).layout.rows, 1);
    }

    /// Axes under 0.05 read in the power of ten below their top, so that their ticks run from 1
    /// to 10 (they read `1.0e-3`, `2.0e-3`, … in every panel); RDF-sized axes keep plain values.
    #[test]
    fn small_axes_read_in_powers_of_ten() {
        assert_eq!(y_power(4.5e-3), Some(-3));
        assert_eq!(y_power(1.1e-2), Some(-2));
        assert_eq!(y_power(2.6e-6), Some(-6));
        assert_eq!(y_power(0.049), Some(-2));
        assert_eq!(y_power(0.05), None);
        assert_eq!(y_power(1.65), None);
        assert_eq!(y_power(0.0), None);
        assert_eq!(power_of_ten(-3), "10⁻³");
        assert_eq!(power_of_ten(-12), "10⁻¹²");
        assert_eq!(power_of_ten(4), "10⁴");
    }

    /// The panels' plots are all the same size: every row as high, the bottom one taller by the
    /// x axis's description it alone shows; the columns as wide.
    #[test]
    fn panels_share_one_size() {
        let mut buffer = vec![0u8; 1840 * 2000 * 3];
        let area = BitMapBackend::with_buffer(&mut buffer, (1840, 2000)).into_drawing_area();
        for (rows, columns) in [(6, 4), (4, 2), (1, 2), (1, 1)] {
            let cells = panel_grid(&area, rows, columns);
            assert_eq!(cells.len(), rows * columns);
            let size = |k: usize| cells[k].dim_in_pixel();
            let (w, h) = size(0);
            for k in 0..cells.len() {
                let (cw, ch) = size(k);
                assert!(cw.abs_diff(w) <= 1, "{rows} × {columns}: cell {k} {cw} wide, not {w}");
                let expected = if k / columns + 1 == rows && rows > 1 { h + X_DESC } else { h };
                assert!(ch.abs_diff(expected) <= rows as u32, "{rows} × {columns}: cell {k} {ch} high, not {expected}");
            }
            let bottom = cells[cells.len() - 1].get_base_pixel().1 + size(cells.len() - 1).1 as i32;
            assert_eq!(bottom, 2000, "{rows} × {columns}: the grid fills the area");
        }
    }

    /// A legend sample shows its dashes: Fig. 9's mean as before (10, a gap of 6, 10), the
    /// custom cases' distinct; solid is one piece.
    #[test]
    fn samples_show_their_dashes() {
        assert_eq!(sample_pieces(0, 26, None), [(0, 26)]);
        assert_eq!(sample_pieces(0, 26, Some((10, 6))), [(0, 10), (16, 26)]);
        assert_eq!(sample_pieces(0, KEYS.sample, Some((10, 6))), [(0, 10), (16, 26)], "no 2 px stub at the end");
        let custom: Vec<_> = style::CUSTOM_CASE_DASHES.iter().map(|&d| sample_pieces(0, KEYS.sample, Some(d))).collect();
        // Each shows at least one whole dash and the start of a second of at least half a dash.
        for (pieces, &(on, _)) in custom.iter().zip(&style::CUSTOM_CASE_DASHES) {
            assert!(pieces.len() >= 2 && pieces.iter().all(|&(a, b)| a < b && b <= KEYS.sample), "{custom:?}");
            assert!(pieces[1].1 - pieces[1].0 >= on as i32 / 2, "{pieces:?}");
        }
        assert_eq!(custom.iter().collect::<HashSet<_>>().len(), custom.len());
    }

    /// A curve of one shell (`shell_width` = `r_max`, or `r_max` under one Δr) shows as a dot with its ± sem bar: a line
    /// through one point drew nothing, and every panel of Figs. 8 and 9 came out empty.
    #[test]
    fn a_curve_of_one_shell_is_drawn() {
        use crate::aggregate::Stats;
        let (w, h) = (680u32, 420u32);
        let colour = plotters::prelude::RGBColor(0, 114, 178);
        for (r_mid, r_max) in [(0.25, 0.5), (0.00005, 0.0001)] {
            for sem in [None, Some(0.05)] {
                let stats = Stats { n: 2, mean: 0.8, std: sem, sem, min: 0.75, max: 0.85 };
                let curve = super::Curve { name: "g".into(), r_mid: vec![r_mid], r_max, bins: vec![Some(stats)] };
                let lines = [super::Line { colour, dash: None, curve: &curve, mean: None }];
                let mut buffer = vec![255u8; (w * h * 3) as usize];
                {
                    let area = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
                    style::init();
                    super::panel(&area, "g: all blocks, std", "g(r)", &lines, 1.1, true, true).unwrap();
                    area.present().unwrap();
                }
                let drawn = buffer.chunks(3).filter(|p| p == &[colour.0, colour.1, colour.2]).count();
                assert!(drawn > 20, "r_max {r_max}, sem {sem:?}: {drawn} pixels of the curve's colour");
            }
        }
    }

    /// The partials are named large and small for two classes of which class 0 is the larger,
    /// by class otherwise (as Table 4 names them).
    #[test]
    fn partials_are_named_by_class_beyond_two_classes() {
        let (large_small, indexed) = (ClassNames::LargeSmall, ClassNames::Indexed);
        assert_eq!(function_desc("g_ss", large_small), "g_ss: small around small");
        assert_eq!(function_desc("g_ls", large_small), "g_ls: small around large");
        assert_eq!(function_desc("g_ll", indexed), "g_ll: class 0 around class 0");
        assert_eq!(function_desc("g_ls", indexed), "g_ls: class 1 around class 0");
        assert_eq!(function_desc("g_ss", indexed), "g_ss: class 1 around class 1");
        assert_eq!(function_desc("g", indexed), "g: all blocks");
        assert_eq!(function_desc("g_0_2", indexed), "g_0_2: class 2 around class 0");
        assert_eq!(function_desc("g_2_2", indexed), "g_2_2: class 2 around class 2");
    }
}
