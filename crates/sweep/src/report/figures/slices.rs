//! Fig. 4: xy sections of packings, the voxel grid (SPEC R11, touched convention, `N³`) at
//! layer `⌊N/2⌋` (its centre at `z = (⌊N/2⌋ + 1/2) L / N`: `L/2` for odd `N`, just above it
//! for even `N`), coloured by class. One packing (the first replica) per case, up to
//! four cases (the paper's I, II, IV, VI first), of bimodal1 with pressure when the folder
//! has it (the paper's choice), else of its first powder and pressure. The panels are square;
//! the figure is wide enough for its title, and the legend below them takes as many rows as
//! its entries need ([`legend::Geometry::rows`]).

use super::legend::{self, Geometry};
use super::style::{self, class_colour, class_name, ClassNames, FONT};
use super::{atomic_png, DrawResult, Figure};
use crate::report::data::{GroupData, Replica};
use packing_core::{Convention, VoxelGrid};
use plotters::prelude::*;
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

/// Picks the groups shown: (powder, pressure), the `[sweep]` values of its first group (plan order) and up to
/// four cases (with two combinations, case I was shown twice, both panels named alike).
pub fn pick<'a, 'b>(groups: &'b [GroupData<'a>]) -> Vec<&'b GroupData<'a>> {
    let done: Vec<&GroupData> = groups.iter().filter(|g| g.has_blocks()).collect();
    let Some(first) = done.first() else { return Vec::new() };
    let powder = if done.iter().any(|g| g.first.powder == "bimodal1") { "bimodal1" } else { first.first.powder.as_str() };
    let pressure = if done.iter().any(|g| g.first.powder == powder && g.first.pressure == "press") {
        "press"
    } else {
        first.first.pressure.as_str()
    };
    let mut mine: Vec<&GroupData> =
        done.into_iter().filter(|g| g.first.powder == powder && g.first.pressure == pressure).collect();
    let Some(values) = mine.first().map(|g| g.first.axes.clone()) else { return mine };
    mine.retain(|g| g.first.axes == values);
    let preferred = |c: &str| match c {
        "I" => 0,
        "II" => 1,
        "IV" => 2,
        "VI" => 3,
        _ => 4 + style::case_rank(c),
    };
    mine.sort_by_key(|g| preferred(&g.first.case));
    mine.truncate(4);
    mine.sort_by_key(|g| style::case_rank(&g.first.case));
    mine
}

/// Writes `fig4_slices.png`; `keys` are the plan's `[sweep]` keys, whose values the caption names.
pub fn draw(root: &Path, groups: &[GroupData], keys: &[String]) -> anyhow::Result<Option<Figure>> {
    let shown = pick(groups);
    let Some(first) = shown.first() else { return Ok(None) };
    let (powder, pressure) = (first.first.powder.clone(), first.first.pressure.clone());
    let file = "fig4_slices.png";
    let path = root.join(file);
    let n = first.replicas[0].result.voxels as usize;
    let k = n / 2;
    atomic_png(&path, |p| plot(p, &shown, n, k))?;
    let cases: Vec<String> = shown.iter().map(|g| case_label(&g.first.case)).collect();
    // The cases shown whose first replica (the one drawn) has a rotated block.
    let rotated: Vec<&str> = shown
        .iter()
        .filter(|g| g.replicas[0].blocks.iter().any(|b| b.theta_x != 0.0 || b.theta_y != 0.0 || b.theta_z != 0.0))
        .map(|g| g.first.case.as_str())
        .collect();
    let rotation = match rotated.len() {
        0 => String::new(),
        n => format!(
            " Rotated blocks ({} {}) show stepped, diagonal boundaries, as their cubes are axis-aligned (SPEC R5).",
            if n == 1 { "case" } else { "cases" },
            rotated.join(", ")
        ),
    };
    Ok(Some(Figure {
        file: file.into(),
        title: "Fig. 4: sections of packings".into(),
        caption: format!(
            "xy sections of the voxel grid ({n}³ voxels, touched convention) at z = {:.3} L (voxel layer {k}) for {powder}, \
             {pressure}, cases {}; first replica of each group; above each panel the φ of the whole packing (touched voxels), not of the \
             section. Colour: the class that fills the voxel; white: matrix.{rotation}{}",
            (k as f64 + 0.5) / n as f64,
            cases.join(", "),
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

/// The legend's text.
fn legend_font() -> FontDesc<'static> {
    style::font(style::LEGEND + 3)
}

/// Legend geometry (px): the swatch is a square of side `sample`, the row height leaves room
/// between swatches of successive rows.
const LEGEND: Geometry = Geometry { sample: 28, sample_gap: 10, entry_gap: 40, row: 40, side: 20 };

/// Room (px) a panel's caption leaves to the panel's edges, both sides together.
const CAPTION_SIDE: u32 = 16;

fn plot(path: &Path, shown: &[&GroupData], n: usize, k: usize) -> DrawResult<()> {
    style::init();
    let panel = 560u32;
    let g0 = shown[0];
    let title = format!("xy sections at z = {:.3} L, {} ({})", (k as f64 + 0.5) / n as f64, g0.first.powder, g0.first.pressure);
    let classes = g0.first.spec.powder.classes.len();
    let monomodal = g0.first.spec.powder.is_monomodal();
    let labels = legend_labels(classes, ClassNames::of(&g0.first.spec.powder, false));
    let widths = legend::label_widths(&labels, &legend_font());
    // Square panels side by side, centred in a figure wide enough for the title too; the
    // legend in as many rows as it needs below them.
    let panels = panel * shown.len() as u32;
    let title_width = style::font(style::TITLE).box_size(&title).map_or(0, |(w, _)| w);
    let width = panels.max(title_width + 2 * LEGEND.side as u32);
    let layout = LEGEND.rows(&widths, width);
    // Captions on two lines take a second line's height more.
    let cases: Vec<(&str, f64)> = shown.iter().map(|g| (g.first.case.as_str(), g.replicas[0].result.phi_touched)).collect();
    let captions = captions(&cases, panel - CAPTION_SIDE);
    let extra: u32 = captions.iter().map(|c| c.iter().skip(1).map(|l| line_height(l.1)).sum()).max().unwrap_or(0);
    let height = panel + 150 + extra + layout.extra_height(&LEGEND) + style::TITLE_MARGIN;
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let body = style::titled(&root, &title)?;
    let (top, legend_area) = body.split_vertically(panel + 60 + extra);
    let pad = (width - panels) / 2;
    let top = top.margin(0, 0, pad, width - panels - pad);
    let cells = top.split_evenly((1, shown.len()));
    for ((g, cell), caption) in shown.iter().zip(&cells).zip(&captions) {
        let rep = &g.replicas[0];
        let side = rep.result.domain;
        let voxels = slice(rep, n, k);
        // All lines but the last above the chart, the last as its caption (the one line of the
        // paper's cases).
        let mut area = cell.clone();
        for (line, size) in &caption[..caption.len() - 1] {
            area = area.titled(line, (FONT, *size))?;
        }
        let (last, size) = &caption[caption.len() - 1];
        let mut chart = ChartBuilder::on(&area)
            .caption(last, (FONT, *size))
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

#[cfg(test)]
mod tests {
    use super::{captions, legend, legend_font, legend_labels, style, ClassNames, CAPTION_SIDE, LEGEND};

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
