//! Fig. 4: xy sections of packings, the voxel grid (SPEC R11, touched convention, `N³`) at
//! layer `⌊N/2⌋` (its centre at `z = (⌊N/2⌋ + 1/2) L / N`: `L/2` for odd `N`, just above it
//! for even `N`), coloured by class. One packing (the first replica) per case, up to
//! four cases (the paper's I, II, IV, VI first), of bimodal1 with pressure when the folder
//! has it (the paper's choice), else of its first powder and pressure.

use super::style::{self, class_colour, class_name, FONT};
use super::{named, DrawResult, Figure};
use crate::report::data::{GroupData, Replica};
use packing_core::{Convention, VoxelGrid};
use plotters::prelude::*;
use std::path::Path;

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

/// Picks the groups shown: (powder, pressure) and up to four cases.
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

/// Writes `fig4_slices.png`.
pub fn draw(root: &Path, groups: &[GroupData]) -> anyhow::Result<Option<Figure>> {
    let shown = pick(groups);
    let Some(first) = shown.first() else { return Ok(None) };
    let (powder, pressure) = (first.first.powder.clone(), first.first.pressure.clone());
    let file = "fig4_slices.png";
    let path = root.join(file);
    let n = first.replicas[0].result.voxels as usize;
    let k = n / 2;
    named(&path, plot(&path, &shown, n, k))?;
    let cases: Vec<String> = shown.iter().map(|g| format!("{} ({})", g.first.case, case_title(&g.first.case))).collect();
    Ok(Some(Figure {
        file: file.into(),
        title: "Fig. 4: sections of packings".into(),
        caption: format!(
            "xy sections of the voxel grid ({n}³ voxels, touched convention) at z = {:.3} L (voxel layer {k}) for {powder}, \
             {pressure}, cases {}; first replica of each group; above each panel the φ of the whole packing (touched voxels), not of the \
             section. Colour: the class that fills the voxel; white: matrix. \
             Rotated blocks (cases II, VI) show stepped, diagonal boundaries, as their cubes are axis-aligned (SPEC R5).",
            (k as f64 + 0.5) / n as f64,
            cases.join(", ")
        ),
    }))
}

fn plot(path: &Path, shown: &[&GroupData], n: usize, k: usize) -> DrawResult<()> {
    style::init();
    let panel = 560u32;
    let root = BitMapBackend::new(path, (panel * shown.len() as u32, panel + 150)).into_drawing_area();
    root.fill(&WHITE)?;
    let g0 = shown[0];
    let title = format!("xy sections at z = {:.3} L, {} ({})", (k as f64 + 0.5) / n as f64, g0.first.powder, g0.first.pressure);
    let body = root.titled(&title, (FONT, style::TITLE))?;
    let (top, legend_area) = body.split_vertically(panel + 60);
    let cells = top.split_evenly((1, shown.len()));
    let classes = g0.first.spec.powder.classes.len();
    let monomodal = g0.first.spec.powder.is_monomodal();
    for (g, cell) in shown.iter().zip(&cells) {
        let rep = &g.replicas[0];
        let side = rep.result.domain;
        let voxels = slice(rep, n, k);
        let mut chart = ChartBuilder::on(cell)
            .caption(
                format!(
                    "case {} ({}), packing φ = {:.1}%",
                    g.first.case,
                    case_title(&g.first.case),
                    100.0 * rep.result.phi_touched
                ),
                (FONT, style::CAPTION - 2),
            )
            .margin(10)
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
    // Legend: one swatch per class.
    let mut x = 40;
    for c in 0..classes.max(1) {
        if monomodal && c > 0 {
            break;
        }
        legend_area.draw(&Rectangle::new([(x, 20), (x + 28, 48)], class_colour(c).filled()))?;
        let label = class_name(c, classes, monomodal);
        legend_area.draw(&Text::new(label.clone(), (x + 38, 22), (FONT, style::LEGEND + 3).into_font()))?;
        x += 60 + 12 * label.len() as i32;
    }
    legend_area.draw(&Rectangle::new([(x, 20), (x + 28, 48)], BLACK.mix(0.5)))?;
    legend_area.draw(&Text::new("matrix (empty)", (x + 38, 22), (FONT, style::LEGEND + 3).into_font()))?;
    root.present()?;
    Ok(())
}
