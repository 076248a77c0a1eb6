//! Fig. 6: packing fraction against the volume ratio of the powder's classes (SPEC's powder
//! table: bimodal1 33.3, bimodal2 8, bimodal3 3.1, granular 1; `fine` and custom powders
//! have no ratio and are left out), of the block fillers (the paper has no such figure for
//! spheres, whose ratios differ), one series per case, mean ± sem over replicas (bars),
//! with pressure ("press") when the folder has it, else without ("std"), else at the first
//! custom pressure (the caption names those not drawn); each case has its own glyph
//! (the paper's × + ∗ for I, II, VI) and sits a little apart along x. Inset: Δφ = φ_press −
//! φ_std per case (a side panel, so that it never hides a point), its bar
//! `√(sem_press² + sem_std²)`. Values from `summary.csv`.

use super::style::{self, case_colour, volume_ratio, FONT};
use super::{atomic_png, DrawResult, Figure};
use crate::report::tables::Rows;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

/// A point with its error bar.
#[derive(Clone, Copy)]
struct Point {
    x: f64,
    y: f64,
    e: f64,
}

fn get(r: &BTreeMap<String, String>, k: &str) -> Option<f64> {
    r.get(k).and_then(|s| s.parse().ok())
}

/// Fig. 6's data: the pressure of the main panel, its series and the inset's, one per case, the cases in the
/// paper's order, the `[sweep]` values shown, the pressures drawn in neither panel (in plan order), and the
/// points of press or std without the other (`bimodal1 case I`, in the paper's order of cases), which the inset
/// lacks, and the powders of finished block groups that have no place on the axis (`fine`, custom powders), in
/// summary order.
struct Data {
    main_pressure: String,
    series: Vec<(String, Vec<Point>)>,
    inset: Vec<(String, Vec<Point>)>,
    cases: Vec<String>,
    values: Vec<String>,
    others: Vec<String>,
    unpaired: Vec<String>,
    unplaced: Vec<String>,
}

/// The `[sweep]` values (`keys`' columns) of a summary row.
fn values_of(r: &BTreeMap<String, String>, keys: &[String]) -> Vec<String> {
    keys.iter().map(|k| r.get(k).cloned().unwrap_or_default()).collect()
}

/// Fig. 6's points from `summary` (rows in plan order): finished block groups (not in `spheres`) of a powder with a
/// volume ratio, of one `[sweep]` combination, the first such row's (`keys`: the plan's `[sweep]` keys). Each case
/// then has one point per ratio and pressure, and its Δφ pairs press and std of that combination (with every
/// combination, a case's points at one ratio were joined by its line, and Δφ took the first std for every press).
fn data(summary: &Rows, spheres: &[String], keys: &[String]) -> Option<Data> {
    let finished = |r: &&BTreeMap<String, String>| !spheres.contains(&r["group"]) && get(r, "n").is_some_and(|n| n > 0.0);
    let drawable = |r: &&BTreeMap<String, String>| finished(r) && volume_ratio(&r["powder"]).is_some();
    let off_axis = summary.iter().filter(finished).filter(|r| volume_ratio(&r["powder"]).is_none());
    let unplaced: Vec<String> = super::ordered(off_axis.map(|r| r["powder"].clone()));
    let values = values_of(summary.iter().find(drawable)?, keys);
    // (case, pressure) -> points, over the powders with a volume ratio; the pressures in plan order.
    let mut by: BTreeMap<(usize, String, String), Vec<Point>> = BTreeMap::new();
    let mut pressures: Vec<String> = Vec::new();
    let mut powders: Vec<(f64, String)> = Vec::new();
    for r in summary.iter().filter(drawable).filter(|r| values_of(r, keys) == values) {
        let Some(x) = volume_ratio(&r["powder"]) else { continue };
        let (Some(m), e) = (get(r, "phi_touched_mean"), get(r, "phi_touched_sem")) else { continue };
        if !pressures.contains(&r["pressure"]) {
            pressures.push(r["pressure"].clone());
        }
        if !powders.iter().any(|(y, _)| *y == x) {
            powders.push((x, r["powder"].clone()));
        }
        let key = (style::case_rank(&r["case"]), r["case"].clone(), r["pressure"].clone());
        by.entry(key).or_default().push(Point { x, y: 100.0 * m, e: 100.0 * e.unwrap_or(0.0) });
    }
    if by.is_empty() {
        return None;
    }
    // press, else std, else the first custom pressure (a folder of custom pressures alone drew
    // an empty "std" panel, whose infinite axis range hung the report).
    let main_pressure = ["press", "std"]
        .into_iter()
        .find(|p| pressures.iter().any(|q| q == p))
        .map_or_else(|| pressures[0].clone(), str::to_string);
    let cases: Vec<String> = {
        let mut c: Vec<(usize, String)> = by.keys().map(|k| (k.0, k.1.clone())).collect();
        c.dedup();
        c.into_iter().map(|c| c.1).collect()
    };
    let series: Vec<(String, Vec<Point>)> = cases
        .iter()
        .filter_map(|c| by.iter().find(|(k, _)| &k.1 == c && k.2 == main_pressure).map(|(_, v)| (c.clone(), sorted(v))))
        .collect();
    let inset: Vec<(String, Vec<Point>)> = cases
        .iter()
        .filter_map(|c| {
            let find = |p: &str| by.iter().find(|(k, _)| &k.1 == c && k.2 == p).map(|(_, v)| v.clone());
            let (press, std) = (find("press")?, find("std")?);
            let d: Vec<Point> = press
                .iter()
                .filter_map(|p| std.iter().find(|s| s.x == p.x).map(|s| Point { x: p.x, y: p.y - s.y, e: p.e.hypot(s.e) }))
                .collect();
            (!d.is_empty()).then(|| (c.clone(), sorted(&d)))
        })
        .collect();
    let in_inset = |p: &str| !inset.is_empty() && (p == "press" || p == "std");
    let others = pressures.into_iter().filter(|p| *p != main_pressure && !in_inset(p)).collect();
    // A powder and case of press without std, or std without press: no Δφ (its groups unfinished).
    let has = |c: &str, p: &str, x: f64| by.iter().any(|(k, v)| k.1 == c && k.2 == p && v.iter().any(|q| q.x == x));
    let mut unpaired = Vec::new();
    if !inset.is_empty() {
        for ((_, c, p), v) in by.iter().filter(|(k, _)| k.2 == "press" || k.2 == "std") {
            let other = if p == "press" { "std" } else { "press" };
            for q in v.iter().filter(|q| !has(c, other, q.x)) {
                let powder = powders.iter().find(|(y, _)| *y == q.x).map_or(String::new(), |(_, n)| n.clone());
                unpaired.push(format!("{powder} case {c}"));
            }
        }
    }
    Some(Data { main_pressure, series, inset, cases, values, others, unpaired, unplaced })
}

/// Writes `fig6_phi_vs_volume_ratio.png`.
/// The groups in `spheres` (SPEC R17 fillers, the list the tables leave out too) are not drawn; with `[sweep]` keys
/// (`keys`), the groups of one combination only ([`data`]), which the caption names.
pub fn draw(root: &Path, summary: &Rows, spheres: &[String], keys: &[String]) -> anyhow::Result<Option<Figure>> {
    let Some(Data { main_pressure, series, inset, cases, values, others, unpaired, unplaced }) = data(summary, spheres, keys)
    else {
        return Ok(None);
    };
    let file = "fig6_phi_vs_volume_ratio.png";
    let path = root.join(file);
    atomic_png(&path, |p| plot(p, &series, &inset, &cases, &main_pressure))?;
    // The powders drawn (in the main panel or the inset), with their ratios, in their order.
    let drawn = |x: f64| series.iter().chain(&inset).flat_map(|s| &s.1).any(|q| q.x == x);
    let plotted: Vec<String> = ["bimodal1", "bimodal2", "bimodal3", "granular"]
        .into_iter()
        .filter_map(|p| volume_ratio(p).filter(|&x| drawn(x)).map(|x| format!("{p} {x}")))
        .collect();
    let mut caption = format!(
        "Packing fraction φ (touched voxels, %) against the volume ratio of the large to the small blocks \
         ({}; log scale), {}, one series per case \
         ({}; each case a little apart along x so that its bars show), mean ± sem over replicas.",
        plotted.join(", "),
        match main_pressure.as_str() {
            "press" => "with pressure".to_string(),
            "std" => "without pressure (the folder has no press groups)".to_string(),
            custom => format!("at pressure '{custom}' (the folder has no press or std groups)"),
        },
        glyph_text(&cases)
    );
    if inset.is_empty() {
        caption.push_str(" No inset: the folder lacks std/press pairs.");
    } else {
        caption.push_str(" Right (the paper's inset): Δφ = φ_press − φ_std (points) per case, bars combining both sems.");
        if !unpaired.is_empty() {
            caption.push_str(&format!(" No Δφ for {}: std or press has no finished replica there.", unpaired.join(", ")));
        }
    }
    if !unplaced.is_empty() {
        caption.push_str(&format!(
            " Powders not drawn: {} (the paper's axis places bimodal1 to bimodal3 and granular only).",
            unplaced.join(", ")
        ));
    }
    if !others.is_empty() {
        let names: Vec<String> = others.iter().map(|p| format!("'{p}'")).collect();
        caption.push_str(&format!(" Not drawn: pressure {} (summary.csv has them).", names.join(", ")));
    }
    caption.push_str(&super::combination_text(keys, &values));
    Ok(Some(Figure { file: file.into(), title: "Fig. 6: packing fraction against volume ratio".into(), caption }))
}

/// The glyph of each case drawn (`cases`, as [`panel`] draws them), e.g. "× I (the paper's, aligned), ▲ III",
/// the paper's three named as in its figure. (The caption described the paper's three whichever cases were drawn.)
fn glyph_text(cases: &[String]) -> String {
    let each: Vec<String> = cases
        .iter()
        .map(|c| {
            let (glyph, paper) = match style::case_rank(c) {
                0 => ("×", " (the paper's, aligned)"),
                1 => ("+", " (the paper's, misaligned)"),
                2 => ("▲", ""),
                3 => ("□", ""),
                4 => ("◆", ""),
                5 => ("∗", " (the paper's, misaligned and tilted xy)"),
                _ => ("•", ""),
            };
            format!("{glyph} {c}{paper}")
        })
        .collect();
    each.join(", ")
}

/// The tick label of a built-in powder's volume ratio.
fn ratio_label(x: f64) -> String {
    let name = ["bimodal1", "bimodal2", "bimodal3", "granular"].into_iter().find(|p| volume_ratio(p) == Some(x));
    match name {
        Some(p) => format!("{x} ({p})"),
        None => format!("{x}"),
    }
}

fn sorted(v: &[Point]) -> Vec<Point> {
    let mut v = v.to_vec();
    v.sort_by(|a, b| a.x.total_cmp(&b.x));
    v
}

/// The y range of `series`, widened by `pad` of its span (at least 2 points); 0 to 1 without
/// finite points (plotters loops for ever on an infinite range).
fn range(series: &[(String, Vec<Point>)], pad: f64) -> (f64, f64) {
    let lo = series.iter().flat_map(|s| s.1.iter().map(|p| p.y - p.e)).fold(f64::INFINITY, f64::min);
    let hi = series.iter().flat_map(|s| s.1.iter().map(|p| p.y + p.e)).fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let span = (hi - lo).max(2.0);
    (lo - pad * span, hi + pad * span)
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    series: &[(String, Vec<Point>)],
    cases: &[String],
    y_desc: &str,
    big: bool,
    legend: bool,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let (y0, y1) = range(series, if legend { 0.35 } else { 0.15 });
    let (label, tick) = if big { (style::LABEL, style::TICK) } else { (style::TICK, style::TICK - 2) };
    let mut chart = ChartBuilder::on(area)
        .margin(if big { 20 } else { 8 })
        .x_label_area_size(if big { 50 } else { 38 })
        .y_label_area_size(if big { 70 } else { 56 })
        .build_cartesian_2d((0.7f64..50.0).log_scale().with_key_points(vec![1.0, 3.1, 8.0, 33.3]), y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("volume ratio (large : small)")
        .y_desc(y_desc)
        .label_style((FONT, tick))
        .axis_desc_style((FONT, label))
        .x_label_formatter(&|x| if big { ratio_label(*x) } else { format!("{x}") })
        .y_label_formatter(&|y| format!("{y:.1}"))
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    for (i, (case, pts)) in series.iter().enumerate() {
        let k = style::case_rank(case);
        let colour = case_colour(case, cases);
        // Each case a little apart along x (2.5% per case, centred), so that bars at one
        // ratio do not cover each other; the tick marks the ratio itself.
        let shift = 1.025f64.powf(i as f64 - 0.5 * (series.len() as f64 - 1.0));
        let pts: Vec<Point> = pts.iter().map(|p| Point { x: p.x * shift, ..*p }).collect();
        chart.draw_series(
            pts.iter().map(|p| PathElement::new(vec![(p.x, p.y - p.e), (p.x, p.y + p.e)], colour.stroke_width(2))),
        )?;
        chart.draw_series(LineSeries::new(pts.iter().map(|p| (p.x, p.y)), colour.mix(0.6).stroke_width(1)))?;
        // A glyph per case, also in the legend: the paper's × (I, aligned), + (II, misaligned)
        // and ∗ (VI, misaligned and tilted xy), then ▲ (III), □ (IV), ◆ (V), • (others).
        macro_rules! glyphs {
            ($($shape:expr),+) => {{
                let s = chart.draw_series(pts.iter().map(|p| EmptyElement::at((p.x, p.y)) $(+ $shape)+))?;
                if legend {
                    s.label(format!("case {case}")).legend(move |(x, y)| EmptyElement::at((x + 10, y)) $(+ $shape)+);
                }
            }};
        }
        let line = colour.stroke_width(3);
        let (across, up) =
            (move || PathElement::new(vec![(-7, 0), (7, 0)], line), move || PathElement::new(vec![(0, -7), (0, 7)], line));
        match k {
            0 => glyphs!(Cross::new((0, 0), 6, line)),
            1 => glyphs!(across(), up()),
            2 => glyphs!(TriangleMarker::new((0, 0), 8, colour.filled())),
            3 => glyphs!(Rectangle::new([(-5, -5), (5, 5)], line)),
            4 => glyphs!(Polygon::new(vec![(0, -7), (7, 0), (0, 7), (-7, 0)], colour.filled())),
            5 => glyphs!(across(), up(), Cross::new((0, 0), 6, line)),
            _ => glyphs!(Circle::new((0, 0), 6, colour.filled())),
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.5))
            .label_font((FONT, style::LEGEND))
            .draw()?;
    } else {
        chart.draw_series(LineSeries::new([(0.7, 0.0), (50.0, 0.0)], BLACK.mix(0.4)))?;
    }
    Ok(())
}

fn plot(
    path: &Path,
    series: &[(String, Vec<Point>)],
    inset: &[(String, Vec<Point>)],
    cases: &[String],
    pressure: &str,
) -> DrawResult<()> {
    style::init();
    let width = if inset.is_empty() { 1000 } else { 1500 };
    let root = BitMapBackend::new(path, (width, 760 + style::TITLE_MARGIN)).into_drawing_area();
    root.fill(&WHITE)?;
    let title = format!("Packing fraction against volume ratio ({pressure})");
    let body = style::titled(&root, &title)?;
    // The paper's inset as a side panel, so that it never hides a point.
    let (main, side) = body.split_horizontally(1000);
    panel(&main, series, cases, "packing fraction φ (%)", true, true)?;
    if !inset.is_empty() {
        let side = side.margin(60, 120, 10, 10);
        side.draw(&Text::new("Δφ = φ_press − φ_std", (70, 0), style::font(style::CAPTION)))?;
        panel(&side.margin(30, 0, 0, 0), inset, cases, "Δφ (points)", false, false)?;
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{data, volume_ratio, BTreeMap};

    /// A finished summary row of case I: `phi` a fraction, sem 0.01.
    fn row(powder: &str, pressure: &str, fail_limit: &str, phi: f64) -> BTreeMap<String, String> {
        [
            ("group", format!("{powder}-I-{pressure}-{fail_limit}")),
            ("powder", powder.into()),
            ("case", "I".into()),
            ("pressure", pressure.into()),
            ("fail_limit", fail_limit.into()),
            ("n", "2".into()),
            ("phi_touched_mean", phi.to_string()),
            ("phi_touched_sem", "0.01".into()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }

    /// With a `[sweep]` key, Fig. 6 draws the first combination alone: one point per ratio, and each Δφ is press
    /// minus std of that combination (its inset took the first std for the press of every combination, 11.6
    /// points for bimodal1 at F = 50000 where press − std is 4.5, and the main panel joined both combinations'
    /// points at one ratio).
    #[test]
    fn fig6_pairs_press_and_std_of_one_sweep_combination() {
        let mut rows = Vec::new();
        for (powder, base) in [("bimodal1", 0.47), ("bimodal2", 0.46)] {
            for (pressure, gain) in [("std", 0.0), ("press", 0.07)] {
                for (f, more) in [("2000", 0.0), ("50000", 0.07)] {
                    rows.push(row(powder, pressure, f, base + gain + more));
                }
            }
        }
        let keys = vec!["fail_limit".to_string()];
        let d = data(&rows, &[], &keys).unwrap();
        assert_eq!(d.values, ["2000"]);
        assert_eq!(d.main_pressure, "press");
        let phi = |powder: &str, pressure: &str| {
            let r = rows.iter().find(|r| r["powder"] == powder && r["pressure"] == pressure && r["fail_limit"] == "2000");
            100.0 * r.unwrap()["phi_touched_mean"].parse::<f64>().unwrap()
        };
        let (series, inset) = (&d.series[0].1, &d.inset[0].1);
        assert_eq!((d.series.len(), series.len(), d.inset.len(), inset.len()), (1, 2, 1, 2));
        for p in ["bimodal1", "bimodal2"] {
            let x = volume_ratio(p).unwrap();
            let main = series.iter().find(|q| q.x == x).unwrap();
            assert_eq!(main.y, phi(p, "press"), "{p}");
            let delta = inset.iter().find(|q| q.x == x).unwrap();
            assert!((delta.y - (phi(p, "press") - phi(p, "std"))).abs() < 1e-12, "{p}: Δφ {}", delta.y);
            assert!((delta.e - 2f64.sqrt()).abs() < 1e-12, "{p}: bar {}", delta.e);
        }
        assert!(d.others.is_empty() && d.unpaired.is_empty(), "{:?} {:?}", d.others, d.unpaired);
        // Without `[sweep]` keys every row is drawn, as before.
        let plain: Vec<_> = rows.iter().filter(|r| r["fail_limit"] == "2000").cloned().collect();
        let d = data(&plain, &[], &[]).unwrap();
        assert!(d.values.is_empty() && d.series[0].1.len() == 2 && d.inset[0].1.len() == 2);
    }

    /// A powder whose std groups have not finished has no Δφ, and the caption's list names it (the inset lacked
    /// its point without a word); press without std and std without press alike.
    #[test]
    fn fig6_names_the_powders_without_a_press_std_pair() {
        let rows = vec![
            row("bimodal1", "press", "", 0.5),
            row("bimodal2", "std", "", 0.42),
            row("bimodal2", "press", "", 0.47),
            row("granular", "std", "", 0.3),
        ];
        let d = data(&rows, &[], &[]).unwrap();
        assert_eq!(d.inset[0].1.len(), 1, "bimodal2 alone has both");
        assert_eq!(d.unpaired, ["bimodal1 case I", "granular case I"]);
    }

    /// Powders off the axis (`fine`, custom ones) are listed for the caption, once each and in summary order, and
    /// the glyph text names the cases drawn, not the paper's three whatever the cases.
    #[test]
    fn fig6_lists_the_powders_off_its_axis_and_the_glyphs_of_its_cases() {
        let rows = vec![row("tri", "std", "", 0.5), row("granular", "std", "", 0.3), row("fine", "std", "", 0.4)];
        let mut more = rows.clone();
        more.push(row("tri", "press", "", 0.52));
        let d = data(&more, &[], &[]).unwrap();
        assert_eq!(d.unplaced, ["tri", "fine"]);
        assert!(data(&rows[..1].to_vec(), &[], &[]).is_none(), "nothing on the axis: no figure");
        let cases: Vec<String> = ["I", "III", "VI", "tilt10"].map(String::from).to_vec();
        assert_eq!(
            super::glyph_text(&cases),
            "× I (the paper's, aligned), ▲ III, ∗ VI (the paper's, misaligned and tilted xy), • tilt10"
        );
    }

    /// Custom pressures: the main panel is press, else std, else the first custom pressure (a folder of custom
    /// pressures alone drew an empty std panel, and the report hung on its infinite axis range), and the caption's
    /// list holds the pressures drawn in neither panel.
    #[test]
    fn fig6_draws_a_custom_pressure_when_there_is_no_press_or_std() {
        let rows: Vec<_> = ["diffusion", "half"]
            .into_iter()
            .enumerate()
            .flat_map(|(k, p)| [row("bimodal1", p, "", 0.4 + 0.01 * k as f64), row("granular", p, "", 0.3)])
            .collect();
        let d = data(&rows, &[], &[]).unwrap();
        assert_eq!((d.main_pressure.as_str(), d.others.as_slice()), ("diffusion", ["half".to_string()].as_slice()));
        assert_eq!(d.series[0].1.iter().map(|q| q.y).collect::<Vec<_>>(), [30.0, 40.0]);
        assert!(d.inset.is_empty());
        let mut more = rows.clone();
        more.push(row("bimodal1", "std", "", 0.45));
        let d = data(&more, &[], &[]).unwrap();
        assert_eq!((d.main_pressure.as_str(), d.others.len()), ("std", 2));
        more.push(row("bimodal1", "press", "", 0.5));
        let d = data(&more, &[], &[]).unwrap();
        assert_eq!((d.main_pressure.as_str(), d.inset.len(), d.others.len()), ("press", 1, 2), "std is in the inset");
        assert_eq!(super::range(&[], 0.1), (0.0, 1.0));
    }
}
