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

/// A value rounded to 3 significant digits: plotters places a log axis's ticks at powers of ten
/// computed by `powf`, a few ulps off (`0.0010000000000000002`).
fn significant(v: f64) -> f64 {
    format!("{v:.2e}").parse().unwrap_or(v)
}

/// The label of a tick on a log axis, its value in plain decimals from 0.001 to 9999 (`0.001`,
/// `0.01`, `0.1`, `1`, `20`) and in exponent form beyond (`1e4`, `2e-4`).
pub fn log_tick(v: f64) -> String {
    let v = significant(v);
    if (1e-3..1e4).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The label of a tick on a log axis in exponent form (`1e0`, `1e3`, `2.5e3`), for axes that
/// span many decades.
pub fn exp_tick(v: f64) -> String {
    format!("{:e}", significant(v))
}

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

#[cfg(test)]
mod tests {
    use super::{exp_tick, log_tick};

    /// Log-axis ticks show their value (a fixed number of decimals made 0.001 "0.00").
    #[test]
    fn log_ticks_show_their_value() {
        let powers: Vec<String> = (-5..=5).map(|k| log_tick(10f64.powf(f64::from(k)))).collect();
        assert_eq!(powers, ["1e-5", "1e-4", "0.001", "0.01", "0.1", "1", "10", "100", "1000", "1e4", "1e5"]);
        assert_eq!(log_tick(0.0010000000000000002), "0.001");
        assert_eq!(log_tick(0.0009999999999999998), "0.001");
        assert_eq!(log_tick(2e-4), "2e-4");
        assert_eq!(log_tick(0.03), "0.03");
        assert_eq!(log_tick(25.0), "25");
        assert_eq!(log_tick(0.25), "0.25");
    }

    /// Exponent-form ticks keep the mantissa (`{:.0e}` made 2500 "2e3").
    #[test]
    fn exponent_ticks_show_their_value() {
        let powers: Vec<String> = (0..=7).map(|k| exp_tick(10f64.powf(f64::from(k)))).collect();
        assert_eq!(powers, ["1e0", "1e1", "1e2", "1e3", "1e4", "1e5", "1e6", "1e7"]);
        assert_eq!(exp_tick(2.5e3), "2.5e3");
        assert_eq!(exp_tick(2999.9999999999995), "3e3");
        assert_eq!(exp_tick(0.001), "1e-3");
    }
}
