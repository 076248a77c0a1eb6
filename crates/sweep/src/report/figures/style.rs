//! Shared look of the figures: the embedded font, sizes and colours.

use plotters::style::{FontStyle, RGBColor};
use std::sync::Once;

/// The font family name figures ask for.
pub const FONT: &str = "sans-serif";

/// DejaVu Sans (Bitstream Vera licence: `assets/fonts/LICENSE-DejaVu.txt`).
static DEJAVU_SANS: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font with plotters (once per process).
pub fn init() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold, FontStyle::Italic, FontStyle::Oblique] {
            if plotters::style::register_font(FONT, style, DEJAVU_SANS).is_err() {
                eprintln!("warning: the embedded font does not parse; figures will lack text");
            }
        }
    });
}

/// Title size (px).
pub const TITLE: u32 = 26;
/// Panel caption size (px).
pub const CAPTION: u32 = 22;
/// Axis description size (px).
pub const LABEL: u32 = 20;
/// Tick label size (px).
pub const TICK: u32 = 16;
/// Legend size (px).
pub const LEGEND: u32 = 17;

/// Colour-blind-safe qualitative colours (Okabe–Ito), for series.
pub const SERIES: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(120, 120, 120), // grey
    RGBColor(0, 0, 0),       // black
];

/// Colour of a size class (0: large, 1: small, …).
pub fn class_colour(class: usize) -> RGBColor {
    [RGBColor(31, 88, 160), RGBColor(230, 140, 20), RGBColor(40, 150, 90), RGBColor(170, 60, 140)][class % 4]
}

/// Human name of a class of a powder with `classes` classes.
pub fn class_name(class: usize, classes: usize, monomodal: bool) -> String {
    match (monomodal, classes, class) {
        (true, _, _) => "blocks".into(),
        (false, 2, 0) => "large blocks (class 0)".into(),
        (false, 2, 1) => "small blocks (class 1)".into(),
        _ => format!("class {class}"),
    }
}

/// The paper's case order, for sorting.
pub fn case_rank(case: &str) -> usize {
    ["I", "II", "III", "IV", "V", "VI"].iter().position(|c| *c == case).unwrap_or(99)
}

/// A stable colour per case name (I–VI in the paper's order, others after).
pub fn case_colour(case: &str, others: &[String]) -> RGBColor {
    let k = case_rank(case);
    if k < 6 {
        SERIES[k]
    } else {
        SERIES[6 + others.iter().position(|c| c == case).unwrap_or(0) % 2]
    }
}

/// The volume ratio of a built-in bimodal powder (SPEC's powder table); `None` otherwise.
pub fn volume_ratio(powder: &str) -> Option<f64> {
    match powder {
        "bimodal1" => Some(33.3),
        "bimodal2" => Some(8.0),
        "bimodal3" => Some(3.1),
        "granular" => Some(1.0),
        _ => None,
    }
}
