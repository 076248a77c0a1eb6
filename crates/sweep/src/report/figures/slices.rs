//! Fig. 4: xy sections of packings, the voxel grid (SPEC R11, touched convention, `N³`) at
//! layer `⌊N/2⌋` (its centre at `z = (⌊N/2⌋ + 1/2) L / N`: `L/2` for odd `N`, just above it
//! for even `N`), coloured by class. A row per powder of blocks (plan order), so that powders
//! compare at a glance, each with pressure when it has it (the paper's choice), else its first
//! pressure; a column per case, up to [`MAX_CASES`], the same in every row (the paper's I, II,
//! IV, VI first), and up to [`MAX_ROWS`] rows (the first powders); the caption names the cases
//! and powders left out. One packing (the first replica) per panel ([`pick`]). With more than
//! one powder each row is named above it. The panels are square; the figure is wide enough for
//! its title, and the legend below them takes as many rows as its entries need
//! ([`legend::Geometry::rows`]).

use super::legend::{self, Geometry};
use super::style::{self, class_colour, class_name, ClassNames, FONT};
use super::{atomic_png, DrawResult, Figure};
use crate::report::data::{GroupData, Replica};
use packing_core::{Convention, VoxelGrid};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// `II (misaligned)` for the paper's cases, a custom case's name alone.
fn case_label(case: &str) -> String {
    match case_title(case) {
        title if title != case => format!("{case} ({title})"),
        _ => case.to_string(),
    }
}

/// The case names of the paper's cases.
pub fn case_title(case: &str) -> &str {
    match case {
        "I" => "aligned",
        "II" => "misaligned",
        "III" => "tilted x",
        "IV" => "tilted xy",
        "V" => "misaligned, tilted x",
        "VI" => "misaligned, tilted xy",
        other => other,
    }
}

/// The class of every voxel of the slice `k` (row-major `j * n + i`), `None` where empty.
fn slice(rep: &Replica, n: usize, k: usize) -> Vec<Option<usize>> {
    let classes = rep.result.classes.len().max(1);
    let mut out = vec![None; n * n];
    for c in 0..classes {
        let mut grid = VoxelGrid::new(n, rep.result.domain);
        for b in rep.blocks.iter().filter(|b| b.class as usize == c) {
            grid.add_block(&b.block(), rep.result.radius, Convention::Touched);
        }
        for j in 0..n {
            for i in 0..n {
                if out[j * n + i].is_none() && grid.get(i, j, k) {
                    out[j * n + i] = Some(c);
                }
            }
        }
    }
    out
}

/// One row of Fig. 4: a powder, its pressure, and its group of each of the figure's cases
/// (`None` where it has none).
pub struct Row<'b, 'a> {
    pub powder: String,
    pub pressure: String,
    pub cells: Vec<Option<&'b GroupData<'a>>>,
}

/// What Fig. 4 shows: the cases of its columns and its rows, and the powders and the cases (of
/// the rows shown, in the paper's order) it leaves out.
pub struct Shown<'b, 'a> {
    pub cases: Vec<String>,
    pub rows: Vec<Row<'b, 'a>>,
    pub left_out: Vec<String>,
    pub cases_left_out: Vec<String>,
}

/// The most rows (powders) of Fig. 4: one more than the paper's five powders (a row is about
/// 680 px high; a sweep of 20 custom powders drew a figure 13,000 px high).
pub const MAX_ROWS: usize = 6;

/// The most columns (cases) of Fig. 4: the paper's four.
pub const MAX_CASES: usize = 4;

/// Picks the packings shown: the block groups of one `[sweep]` combination, the first block
/// group's (plan order; with two, each case was shown twice, its panels named alike); a row per
/// powder in plan order, the first [`MAX_ROWS`], at press when the powder has it, else at its
/// first pressure; up to [`MAX_CASES`] cases, those of the rows with the paper's I, II, IV, VI
/// first, then the others in order, shown in the paper's order, and the rows' other cases left
/// out; in each cell the group of that powder, pressure and case (`None` without block groups).
pub fn pick<'b, 'a>(groups: &'b [GroupData<'a>]) -> Option<Shown<'b, 'a>> {
    let mut done: Vec<&GroupData> = groups.iter().filter(|g| g.has_blocks()).collect();
    let values = done.first()?.first.axes.clone();
    done.retain(|g| g.first.axes == values);
    let powders = super::ordered(done.iter().map(|g| g.first.powder.clone()));
    let pressure_of = |powder: &str| {
        let mine = || done.iter().filter(|g| g.first.powder == powder);
        if mine().any(|g| g.first.pressure == "press") {
            "press".to_string()
        } else {
            mine().next().map(|g| g.first.pressure.clone()).unwrap_or_default()
        }
    };
    let mut rows: Vec<(String, String)> = powders.into_iter().map(|p| (pressure_of(&p), p)).map(|(q, p)| (p, q)).collect();
    let left_out = rows.split_off(rows.len().min(MAX_ROWS)).into_iter().map(|r| r.0).collect();
    let at = |g: &GroupData, (powder, pressure): &(String, String)| &g.first.powder == powder && &g.first.pressure == pressure;
    let mut cases = super::ordered(done.iter().filter(|g| rows.iter().any(|r| at(g, r))).map(|g| g.first.case.clone()));
    let preferred = |c: &str| match c {
        "I" => 0,
        "II" => 1,
        "IV" => 2,
        "VI" => 3,
        _ => 4 + style::case_rank(c),
    };
    cases.sort_by_key(|c| preferred(c));
    let mut cases_left_out = cases.split_off(cases.len().min(MAX_CASES));
    cases.sort_by_key(|c| style::case_rank(c));
    cases_left_out.sort_by_key(|c| style::case_rank(c));
    let rows: Vec<Row> = rows
        .into_iter()
        .map(|r| {
            let cells = cases.iter().map(|c| done.iter().copied().find(|g| at(g, &r) && &g.first.case == c)).collect();
            Row { powder: r.0, pressure: r.1, cells }
        })
        .collect();
    (!rows.is_empty()).then_some(Shown { cases, rows, left_out, cases_left_out })
}

/// Writes `fig4_slices.png`; `keys` are the plan's `[sweep]` keys, whose values the caption names.
pub fn draw(root: &Path, groups: &[GroupData], keys: &[String]) -> anyhow::Result<Option<Figure>> {
    let Some(shown) = pick(groups) else { return Ok(None) };
    let panels: Vec<&GroupData> = shown.rows.iter().flat_map(|r| r.cells.iter().flatten().copied()).collect();
    let Some(first) = panels.first() else { return Ok(None) };
    let file = "fig4_slices.png";
    let path = root.join(file);
    let n = first.replicas[0].result.voxels as usize;
    let k = n / 2;
    atomic_png(&path, |p| plot(p, &shown, n, k))?;
    let cases: Vec<String> = shown.cases.iter().map(|c| case_label(c)).collect();
    // The cases shown whose first replica (the one drawn) has a rotated block, in some row.
    let rotated: Vec<String> = super::ordered(
        panels
            .iter()
            .filter(|g| g.replicas[0].blocks.iter().any(|b| b.theta_x != 0.0 || b.theta_y != 0.0 || b.theta_z != 0.0))
            .map(|g| g.first.case.clone()),
    );
    let rotated: Vec<&String> = shown.cases.iter().filter(|c| rotated.contains(c)).collect();
    let rotation = match rotated.len() {
        0 => String::new(),
        n => format!(
            " Rotated blocks ({} {}) show stepped, diagonal boundaries, as their cubes are axis-aligned (SPEC R5).",
            if n == 1 { "case" } else { "cases" },
            rotated.iter().map(|c| c.as_str()).collect::<Vec<_>>().join(", ")
        ),
    };
    let rows: Vec<String> = shown.rows.iter().map(|r| format!("{}, {}", r.powder, r.pressure)).collect();
    let mut layout = match rows.as_slice() {
        [one] => format!(" for {one}"),
        _ => format!(", one row per powder ({})", rows.join("; ")),
    };
    if !shown.left_out.is_empty() {
        layout.push_str(&format!(" (not shown, past the figure's {MAX_ROWS} rows: {})", shown.left_out.join(", ")));
    }
    let mut columns = cases.join(", ");
    if !shown.cases_left_out.is_empty() {
        let label: Vec<String> = shown.cases_left_out.iter().map(|c| case_label(c)).collect();
        columns.push_str(&format!(" (not shown, past the figure's {MAX_CASES} columns: {})", label.join(", ")));
    }
    Ok(Some(Figure {
        file: file.into(),
        title: "Fig. 4: sections of packings".into(),
        caption: format!(
            "xy sections of the voxel grid ({n}³ voxels, touched convention) at z = {:.3} L (voxel layer {k}){layout}, \
             cases {}; first replica of each group; above each panel the φ of the whole packing (touched voxels), not of the \
             section. Colour: the class that fills the voxel; white: matrix.{rotation}{}",
            (k as f64 + 0.5) / n as f64,
            columns,
            super::combination_text(keys, &first.first.axes)
        ),
    }))
}

/// A panel's caption, as lines of text and their font sizes (px): `case I (aligned), packing φ
/// = 60.4%` on one line when every panel's fits its `width` (px), the paper's cases among
/// them; else, for every panel, the case on a line (a smaller font down to
/// [`style::TICK`] - 2, then cut with `…`, until it fits) and φ on a second (long custom names
/// ran into the next panel's caption). A custom case's name is not repeated in parentheses.
fn captions(cases: &[(&str, f64)], width: u32) -> Vec<Vec<(String, u32)>> {
    let size = style::CAPTION - 2;
    let wide = |text: &str, size: u32| style::font(size).box_size(text).map_or(0, |(w, _)| w) > width;
    let head = |case: &str| format!("case {}", case_label(case));
    let phi = |phi: f64| format!("packing φ = {:.1}%", 100.0 * phi);
    let one: Vec<String> = cases.iter().map(|&(c, p)| format!("{}, {}", head(c), phi(p))).collect();
    if !one.iter().any(|line| wide(line, size)) {
        return one.into_iter().map(|line| vec![(line, size)]).collect();
    }
    let fitted = |text: String| -> (String, u32) {
        let smallest = style::TICK - 2;
        let size = (smallest..=size).rev().find(|&s| !wide(&text, s)).unwrap_or(smallest);
        let mut chars: Vec<char> = text.chars().collect();
        let mut text = text;
        while wide(&text, size) && !chars.is_empty() {
            chars.pop();
            text = chars.iter().collect::<String>() + "…";
        }
        (text, size)
    };
    cases.iter().map(|&(c, p)| vec![fitted(head(c)), (phi(p), size)]).collect()
}

/// The height (px) `titled` takes for a line of `size` px (the text's, and up to 5 px above and
/// below it).
fn line_height(size: u32) -> u32 {
    let h = style::font(size).box_size("Cgφ").map_or(size, |(_, h)| h);
    h + 2 * (h / 2).min(5)
}

/// The legend's entries: one per class (one for a monomodal powder, whose classes share a
/// colour), then the matrix.
fn legend_labels(classes: usize, names: ClassNames) -> Vec<String> {
    let shown = if names == ClassNames::Monomodal { 1 } else { classes.max(1) };
    let mut labels: Vec<String> = (0..shown).map(|c| class_name(c, names)).collect();
    labels.push("matrix (empty)".into());
    labels
}

/// The legend's entries for rows of powders (name, classes, how they are named): the one powder's
/// or the powders' alike ([`legend_labels`]); for powders named unlike each other, the names a
/// class colour has in each, joined (`large blocks (class 0); all blocks of granular, fine`),
/// a monomodal powder's blocks named with the powders.
fn rows_legend_labels(powders: &[(&str, usize, ClassNames)]) -> Vec<String> {
    let Some(&(_, classes, names)) = powders.first() else { return legend_labels(1, ClassNames::Monomodal) };
    if powders.iter().all(|p| (p.1, p.2) == (classes, names) || (p.2, names) == (ClassNames::Monomodal, ClassNames::Monomodal)) {
        return legend_labels(classes, names);
    }
    let colours = powders.iter().map(|p| if p.2 == ClassNames::Monomodal { 1 } else { p.1.max(1) }).max().unwrap_or(1);
    let mut labels: Vec<String> = (0..colours)
        .map(|c| {
            let named = powders.iter().filter(|p| p.2 != ClassNames::Monomodal && c < p.1).map(|p| class_name(c, p.2));
            let mut parts = super::ordered(named);
            let mono: Vec<&str> = powders.iter().filter(|p| p.2 == ClassNames::Monomodal).map(|p| p.0).collect();
            if c == 0 && !mono.is_empty() {
                parts.push(format!("all blocks of {}", mono.join(", ")));
            }
            parts.join("; ")
        })
        .collect();
    labels.push("matrix (empty)".into());
    labels
}

/// The legend's text.
fn legend_font() -> FontDesc<'static> {
    style::font(style::LEGEND + 3)
}

/// Legend geometry (px): the swatch is a square of side `sample`, the row height leaves room
/// between swatches of successive rows.
const LEGEND: Geometry = Geometry { sample: 28, sample_gap: 10, entry_gap: 40, row: 40, side: 20 };

/// Room (px) a panel's caption leaves to the panel's edges, both sides together.
const CAPTION_SIDE: u32 = 16;

/// Height (px) of a row's name above it (figures of more than one powder).
const ROW_NAME: u32 = 36;

fn plot(path: &Path, shown: &Shown, n: usize, k: usize) -> DrawResult<()> {
    style::init();
    let panel = 560u32;
    let columns = shown.cases.len().max(1);
    let several = shown.rows.len() > 1;
    let z = (k as f64 + 0.5) / n as f64;
    let title = match shown.rows.as_slice() {
        [one] => format!("xy sections at z = {z:.3} L, {} ({})", one.powder, one.pressure),
        rows if rows.iter().all(|r| r.pressure == rows[0].pressure) => {
            format!("xy sections at z = {z:.3} L, one row per powder ({})", rows[0].pressure)
        }
        _ => format!("xy sections at z = {z:.3} L, one row per powder"),
    };
    // Each row's powder, by the first group drawn in it.
    let described: Vec<(&str, usize, ClassNames)> = shown
        .rows
        .iter()
        .filter_map(|r| {
            let powder = &r.cells.iter().flatten().next()?.first.spec.powder;
            Some((r.powder.as_str(), powder.classes.len(), ClassNames::of(powder, false)))
        })
        .collect();
    let labels = rows_legend_labels(&described);
    let widths = legend::label_widths(&labels, &legend_font());
    // Square panels side by side, centred in a figure wide enough for the title too; the
    // legend in as many rows as it needs below them.
    let panels = panel * columns as u32;
    let title_width = style::font(style::TITLE).box_size(&title).map_or(0, |(w, _)| w);
    let width = panels.max(title_width + 2 * LEGEND.side as u32);
    let layout = LEGEND.rows(&widths, width);
    // Captions on two lines take a second line's height more (all panels alike).
    let cases: Vec<(&str, f64)> = shown
        .rows
        .iter()
        .flat_map(|r| r.cells.iter().flatten().map(|g| (g.first.case.as_str(), g.replicas[0].result.phi_touched)))
        .collect();
    let lines = captions(&cases, panel - CAPTION_SIDE);
    let extra: u32 = lines.iter().map(|c| c.iter().skip(1).map(|l| line_height(l.1)).sum()).max().unwrap_or(0);
    let mut lines = lines.into_iter();
    let row_height = panel + 60 + extra + if several { ROW_NAME } else { 0 };
    let rows = shown.rows.len() as u32;
    let height = rows * row_height + 90 + layout.extra_height(&LEGEND) + style::TITLE_MARGIN;
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let body = style::titled(&root, &title)?;
    let (grid, legend_area) = body.split_vertically(rows * row_height);
    let pad = (width - panels) / 2;
    let name_font = TextStyle::from(style::font(style::TITLE - 2)).pos(Pos::new(HPos::Center, VPos::Center));
    let row_areas = grid.split_evenly((shown.rows.len(), 1));
    for (row, row_area) in shown.rows.iter().zip(&row_areas) {
        let row_area = if several {
            let (name, rest) = row_area.split_vertically(ROW_NAME);
            let name_text = format!("{} ({})", row.powder, row.pressure);
            name.draw(&Text::new(name_text, (width as i32 / 2, ROW_NAME as i32 / 2 + 2), name_font.clone()))?;
            rest
        } else {
            row_area.clone()
        };
        let top = row_area.margin(0, 0, pad, width - panels - pad);
        let cells = top.split_evenly((1, columns));
        for (g, cell) in row.cells.iter().zip(&cells) {
            let Some(g) = g else { continue };
            let caption = lines.next().unwrap_or_default();
            section(cell, g, &caption, n, k)?;
        }
    }
    // Legend: one swatch per class, then the matrix's (an outline).
    for (c, (label, &(x, row))) in labels.iter().zip(&layout.at).enumerate() {
        let y = 20 + LEGEND.row * row as i32;
        let corners = [(x, y), (x + LEGEND.sample, y + LEGEND.sample)];
        if c + 1 < labels.len() {
            legend_area.draw(&Rectangle::new(corners, class_colour(c).filled()))?;
        } else {
            legend_area.draw(&Rectangle::new(corners, BLACK.mix(0.5)))?;
        }
        legend_area.draw(&Text::new(label.clone(), (x + LEGEND.sample + LEGEND.sample_gap, y + 2), legend_font()))?;
    }
    root.present()?;
    Ok(())
}

/// One panel: the section of `g`'s first replica under its caption's lines.
fn section<DB: DrawingBackend>(
    cell: &DrawingArea<DB, plotters::coord::Shift>,
    g: &GroupData,
    caption: &[(String, u32)],
    n: usize,
    k: usize,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let rep = &g.replicas[0];
    let side = rep.result.domain;
    let monomodal = g.first.spec.powder.is_monomodal();
    let voxels = slice(rep, n, k);
    // All lines but the last above the chart, the last as its caption (the one line of the
    // paper's cases).
    let mut area = cell.clone();
    for (line, size) in &caption[..caption.len().saturating_sub(1)] {
        area = area.titled(line, (FONT, *size))?;
    }
    let (last, size) = caption.last().cloned().unwrap_or_default();
    let mut chart = ChartBuilder::on(&area)
        .caption(last, (FONT, size))
        .margin(10)
        // Room at the right for the half of the last x tick's label past the axis.
        .margin_right(24)
        .x_label_area_size(45)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..side, 0.0..side)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("x (domain units, L = {side})"))
        .y_desc("y (domain units)")
        .x_labels(5)
        .y_labels(5)
        .label_style((FONT, style::TICK))
        .axis_desc_style((FONT, style::LABEL - 2))
        .draw()?;
    let h = side / n as f64;
    // One rectangle per run of equal class along x.
    let mut rects = Vec::new();
    for j in 0..n {
        let mut i = 0;
        while i < n {
            let Some(c) = voxels[j * n + i] else {
                i += 1;
                continue;
            };
            let start = i;
            while i < n && voxels[j * n + i] == Some(c) {
                i += 1;
            }
            rects.push(Rectangle::new(
                [(start as f64 * h, j as f64 * h), (i as f64 * h, (j + 1) as f64 * h)],
                // A monomodal powder's classes share one colour (the legend's).
                class_colour(if monomodal { 0 } else { c }).filled(),
            ));
        }
    }
    chart.draw_series(rects)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{captions, legend, legend_font, legend_labels, rows_legend_labels, style, ClassNames, CAPTION_SIDE, LEGEND};

    /// Panel captions fit their panel: the paper's on one line as before, long custom names on
    /// two lines, the case's in a smaller font or cut when need be (they ran into each other).
    #[test]
    fn captions_fit_their_panels() {
        let width = 560 - CAPTION_SIDE;
        let wide = |(text, size): &(String, u32)| style::font(*size).box_size(text).unwrap().0 > width;
        let paper = [("I", 0.604), ("II", 0.554), ("IV", 1.0), ("VI", 0.529)];
        let lines = captions(&paper, width);
        assert_eq!(lines[3], [("case VI (misaligned, tilted xy), packing φ = 52.9%".to_string(), style::CAPTION - 2)]);
        assert!(lines.iter().all(|c| c.len() == 1));
        for name in ["tilt10", "slightly_tilted_about_x_axis", "misaligned_about_z_and_tilted_and_a_good_deal_more_besides"] {
            let cases = [("I", 0.6), (name, 0.55)];
            let lines = captions(&cases, width);
            for c in &lines {
                assert!(!c.iter().any(wide), "{name}: {c:?}");
            }
            if name.len() > 30 {
                assert_eq!(lines[1].len(), 2, "{name}: {lines:?}");
                assert_eq!(
                    lines[0],
                    [("case I (aligned)".into(), style::CAPTION - 2), ("packing φ = 60.0%".into(), style::CAPTION - 2)]
                );
                assert!(lines[1][0].0.starts_with(&format!("case {}", &name[..30])), "{lines:?}");
            } else {
                // Without the name again in parentheses, it fits one line.
                let one = format!("case {name}, packing φ = 55.0%");
                assert_eq!(lines[1], [(one, style::CAPTION - 2)]);
            }
        }
    }

    /// A row per powder shares one legend: powders named alike give their names as before; a
    /// bimodal and monomodal powders, whose blocks share class 0's colour, give both names to it
    /// (the monomodal blocks named with their powders), so that no colour has two entries.
    #[test]
    fn rows_of_powders_share_one_legend() {
        let (mono, large_small, indexed) = (ClassNames::Monomodal, ClassNames::LargeSmall, ClassNames::Indexed);
        let one = rows_legend_labels(&[("bimodal1", 2, large_small)]);
        assert_eq!(one, legend_labels(2, large_small));
        let bimodals = [("bimodal1", 2, large_small), ("bimodal2", 2, large_small), ("bimodal3", 2, large_small)];
        assert_eq!(rows_legend_labels(&bimodals), legend_labels(2, large_small));
        assert_eq!(rows_legend_labels(&[("granular", 2, mono), ("fine", 2, mono)]), ["blocks", "matrix (empty)"]);
        let paper = [("bimodal1", 2, large_small), ("bimodal2", 2, large_small), ("granular", 2, mono), ("fine", 2, mono)];
        assert_eq!(
            rows_legend_labels(&paper),
            ["large blocks (class 0); all blocks of granular, fine", "small blocks (class 1)", "matrix (empty)"]
        );
        let mixed = rows_legend_labels(&[("bimodal1", 2, large_small), ("tri", 3, indexed)]);
        assert_eq!(mixed, ["large blocks (class 0); class 0", "small blocks (class 1); class 1", "class 2", "matrix (empty)"]);
        // Every entry fits a figure of one to four panels.
        for panels in 1..=4 {
            let labels = rows_legend_labels(&paper);
            let widths = legend::label_widths(&labels, &legend_font());
            let width = 560 * panels;
            legend::assert_fits(
                &LEGEND,
                &LEGEND.rows(&widths, width),
                &widths,
                width,
                &format!("paper's powders, {panels} panel(s)"),
            );
        }
    }

    /// Every entry of the legend lies inside the figure and clear of its neighbours, for one to
    /// four panels of 560 px and powders of one to four classes (one case of bimodal1 ran its
    /// matrix entry off the right edge).
    #[test]
    fn the_legend_fits_the_figure() {
        let (mono, large_small, indexed) = (ClassNames::Monomodal, ClassNames::LargeSmall, ClassNames::Indexed);
        for (classes, names) in [(1, mono), (2, mono), (2, large_small), (2, indexed), (3, indexed), (4, indexed)] {
            let labels = legend_labels(classes, names);
            let widths = legend::label_widths(&labels, &legend_font());
            for panels in 1..=4 {
                let width = 560 * panels;
                let layout = LEGEND.rows(&widths, width);
                legend::assert_fits(&LEGEND, &layout, &widths, width, &format!("{classes} classes, {panels} panel(s)"));
                // One row whenever it fits: two panels hold every legend here.
                if panels >= 2 {
                    assert_eq!(layout.rows, 1, "{classes} classes, {panels} panel(s): {layout:?}");
                }
            }
        }
    }
}
