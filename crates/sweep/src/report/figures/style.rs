//! Shared look of the figures: the embedded font, sizes and colours.

use plotters::coord::combinators::{IntoLogRange, LogCoord};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::style::{FontDesc, FontStyle, IntoFont, RGBColor};
use std::ops::Range;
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

/// The embedded font at `size` px, registered first ([`init`]): a font described before the
/// registration measures nothing (a test of Fig. 7's legend failed when it ran first).
pub fn font(size: u32) -> FontDesc<'static> {
    init();
    (FONT, size).into_font()
}

/// Whether `pressure` is one of a sweep file's own, not the paper's std or press.
pub fn custom_pressure(pressure: &str) -> bool {
    !["std", "press"].contains(&pressure)
}

/// The place of `pressure` among the custom pressures ([`custom_pressure`]) of `pressures`, in
/// their order there (how Figs. 7 and 9 pick its dashes and colour).
pub fn custom_rank<S: AsRef<str>>(pressure: &str, pressures: &[S]) -> usize {
    pressures.iter().map(AsRef::as_ref).filter(|q| custom_pressure(q)).take_while(|q| *q != pressure).count()
}

/// Title size (px).
pub const TITLE: u32 = 26;

/// Room (px) above a figure's title: plotters' `titled` sets the text against the top edge.
pub const TITLE_MARGIN: u32 = 8;

/// `area` with `title` above the rest, [`TITLE_MARGIN`] below the top edge: the area below.
/// A figure that uses it is [`TITLE_MARGIN`] taller.
pub fn titled<DB: plotters::prelude::DrawingBackend>(
    area: &plotters::prelude::DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
) -> super::DrawResult<plotters::prelude::DrawingArea<DB, plotters::coord::Shift>>
where
    DB::ErrorType: 'static,
{
    Ok(area.margin(TITLE_MARGIN, 0, 0, 0).titled(title, (FONT, TITLE))?)
}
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

/// The labelled values of a log axis over `lo..hi` (`0 < lo < hi`) when plotters' own choice
/// is poor, else `None`. Plotters labels the powers of ten only, and under about 2.5 decades
/// adds `2, 3, …, 9` times the powers only above the first one: 1.7 to 50 got 10–50 and
/// nothing below 10, a span under 2 decades one or two labels. With fewer than three powers of
/// ten inside, the labels are `1, 2, 5` times the powers, else `1, 2, …, 9` times them, the
/// first of the two with at least three inside (the finer one whatever it gives).
pub fn log_labels(lo: f64, hi: f64) -> Option<Vec<f64>> {
    let inside = |mantissas: &[f64]| -> Vec<f64> {
        let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        let values = (first..=last).flat_map(|e| mantissas.iter().map(move |m| significant(m * 10f64.powi(e))));
        values.filter(|v| (lo..=hi).contains(v)).collect()
    };
    if inside(&[1.0]).len() >= 3 {
        return None;
    }
    let fine = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
    Some([inside(&[1.0, 2.0, 5.0]), inside(&fine)].into_iter().find(|v| v.len() >= 3).unwrap_or_else(|| inside(&fine)))
}

/// A log axis whose labelled (bold) values are [`log_labels`]' when it gives some, plotters'
/// otherwise; the light grid lines are plotters' in both cases.
pub struct LogAxis {
    inner: LogCoord<f64>,
    labels: Option<Vec<f64>>,
}

impl LogAxis {
    /// The axis over `lo..hi`.
    pub fn new(lo: f64, hi: f64) -> Self {
        Self { inner: (lo..hi).log_scale().into(), labels: log_labels(lo, hi) }
    }
}

impl Ranged for LogAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        match &self.labels {
            Some(labels) if !hint.weight().allow_light_points() => labels.clone(),
            _ => self.inner.key_points(hint),
        }
    }

    fn range(&self) -> Range<f64> {
        self.inner.range()
    }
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

/// Eight more colours, for series past [`SERIES`] (Fig. 7's ninth (powder, shape), Fig. 9's
/// pressures past the sixth other): dark or muted tones, each unlike its neighbours and the eight above.
pub const MORE_SERIES: [RGBColor; 8] = [
    RGBColor(51, 34, 136),   // indigo
    RGBColor(136, 34, 85),   // wine
    RGBColor(153, 153, 51),  // olive
    RGBColor(17, 119, 51),   // dark green
    RGBColor(204, 102, 119), // rose
    RGBColor(153, 85, 34),   // brown
    RGBColor(140, 200, 60),  // lime
    RGBColor(0, 96, 100),    // petrol
];

/// The colour of the `k`-th series: [`SERIES`], then [`MORE_SERIES`]; 16 distinct, then again.
pub fn series_colour(k: usize) -> RGBColor {
    let k = k % (SERIES.len() + MORE_SERIES.len());
    if k < SERIES.len() {
        SERIES[k]
    } else {
        MORE_SERIES[k - SERIES.len()]
    }
}

/// Colour of a size class (0: large, 1: small, …).
pub fn class_colour(class: usize) -> RGBColor {
    [RGBColor(31, 88, 160), RGBColor(230, 140, 20), RGBColor(40, 150, 90), RGBColor(170, 60, 140)][class % 4]
}

/// How the report names a powder's classes: in Table 4, the legends of Figs. 4 and 5 and the
/// captions of Fig. 8.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClassNames {
    /// Every class has the same mean sides (the paper's granular and fine): one type.
    Monomodal,
    /// Two classes, class 0 the larger (the paper's bimodal powders): "large" and "small".
    LargeSmall,
    /// Any other powder (more classes, or two of which class 0 is not the larger): by index.
    Indexed,
}

impl ClassNames {
    /// The names of `powder`'s classes. Class 0 is the larger by its mean volume
    /// `lx · ly · lz` for blocks, by its longest mean side (which sets the diameter, R17) for
    /// `spheres`; a custom powder may list its small class first, or two classes of one size.
    pub fn of(powder: &packing_core::Powder, spheres: bool) -> ClassNames {
        let size = |k: usize| {
            let s = powder.classes[k].mean_sides;
            if spheres {
                s[0].max(s[1]).max(s[2])
            } else {
                s[0] * s[1] * s[2]
            }
        };
        if powder.is_monomodal() {
            ClassNames::Monomodal
        } else if powder.classes.len() == 2 && size(0) > size(1) {
            ClassNames::LargeSmall
        } else {
            ClassNames::Indexed
        }
    }
}

/// Human name of class `class` of a powder whose classes are named as `names`.
pub fn class_name(class: usize, names: ClassNames) -> String {
    match (names, class) {
        (ClassNames::Monomodal, _) => "blocks".into(),
        (ClassNames::LargeSmall, 0) => "large blocks (class 0)".into(),
        (ClassNames::LargeSmall, 1) => "small blocks (class 1)".into(),
        _ => format!("class {class}"),
    }
}

/// The paper's case order, for sorting.
pub fn case_rank(case: &str) -> usize {
    ["I", "II", "III", "IV", "V", "VI"].iter().position(|c| *c == case).unwrap_or(99)
}

/// The colours of the custom cases (a sweep file's own `[[cases]]` with angles), in their
/// order among the figure's cases: dark tones unlike the six paper cases' ([`SERIES`]' first six,
/// Okabe–Ito) and unlike each other, also to protan, deutan and tritan eyes (the test
/// `custom_cases_stand_apart` measures it). They were grey and black, hard to tell apart.
pub const CUSTOM_CASES: [RGBColor; 8] = [
    RGBColor(0, 0, 0),      // black
    RGBColor(153, 153, 51), // olive
    RGBColor(51, 34, 136),  // indigo
    RGBColor(136, 34, 85),  // wine
    RGBColor(153, 85, 34),  // brown
    RGBColor(17, 119, 51),  // dark green
    RGBColor(0, 96, 100),   // petrol
    RGBColor(102, 51, 0),   // dark brown
];

/// The dashes (px on, px off) of the custom cases' curves in Fig. 8, in their order: dashed,
/// dotted, long-dashed. The paper's cases are solid, so a custom case stands out by its line
/// as well as its colour; with [`CUSTOM_CASES`], 24 custom cases get a look of their own.
pub const CUSTOM_CASE_DASHES: [(u32, u32); 3] = [(10, 5), (3, 4), (18, 6)];

/// How a case's curves look: its colour and, for a custom case, its dashes (`None`: solid).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CaseStyle {
    pub colour: RGBColor,
    pub dash: Option<(u32, u32)>,
}

/// A stable style per case name: I–VI solid in the first six of [`SERIES`] in the paper's order,
/// the others of `cases` (the figure's cases) in their order there, the `k`-th in
/// [`CUSTOM_CASES`]`[k % 8]` dashed as [`CUSTOM_CASE_DASHES`]`[k % 3]`.
pub fn case_style(case: &str, cases: &[String]) -> CaseStyle {
    let k = case_rank(case);
    if k < 6 {
        return CaseStyle { colour: SERIES[k], dash: None };
    }
    let rank = cases.iter().filter(|c| case_rank(c) >= 6).take_while(|c| *c != case).count();
    CaseStyle { colour: CUSTOM_CASES[rank % CUSTOM_CASES.len()], dash: Some(CUSTOM_CASE_DASHES[rank % CUSTOM_CASE_DASHES.len()]) }
}

/// The colour of a case ([`case_style`]), for Figs. 6 and 8.
pub fn case_colour(case: &str, cases: &[String]) -> RGBColor {
    case_style(case, cases).colour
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
    use super::{case_colour, case_style, class_name, exp_tick, log_labels, log_tick, series_colour, ClassNames, LogAxis};
    use super::{CUSTOM_CASES, SERIES};
    use packing_core::{Powder, SizeClass};
    use plotters::coord::combinators::{IntoLogRange, LogCoord};
    use plotters::coord::ranged1d::{BoldPoints, LightPoints, Ranged};
    use std::collections::HashSet;

    fn powder(classes: &[[f64; 3]]) -> Powder {
        Powder { name: "p".into(), classes: classes.iter().map(|&mean_sides| SizeClass { mean_sides }).collect() }
    }

    /// Large and small only for two classes of which class 0 is the larger (by volume for
    /// blocks, by the longest side for spheres); a powder listing its small class first had
    /// its small blocks called large (a walkthrough's find).
    #[test]
    fn classes_are_large_and_small_only_when_class_0_is_the_larger() {
        let (big, small) = ([0.2, 0.2, 0.12], [0.06, 0.06, 0.04]);
        for p in Powder::builtins() {
            let expected = if p.is_monomodal() { ClassNames::Monomodal } else { ClassNames::LargeSmall };
            assert_eq!(ClassNames::of(&p, false), expected, "{}", p.name);
            assert_eq!(ClassNames::of(&p, true), expected, "{} spheres", p.name);
        }
        assert_eq!(ClassNames::of(&powder(&[small, big]), false), ClassNames::Indexed);
        assert_eq!(ClassNames::of(&powder(&[big, small, small]), false), ClassNames::Indexed);
        assert_eq!(ClassNames::of(&powder(&[big]), false), ClassNames::Monomodal);
        // Rods of a smaller volume than plates, but a longer side: the spheres' larger class.
        let (rod, plate) = ([0.4, 0.04, 0.04], [0.2, 0.2, 0.04]);
        assert_eq!(ClassNames::of(&powder(&[rod, plate]), false), ClassNames::Indexed);
        assert_eq!(ClassNames::of(&powder(&[rod, plate]), true), ClassNames::LargeSmall);
        assert_eq!(class_name(0, ClassNames::Indexed), "class 0");
        assert_eq!(class_name(1, ClassNames::LargeSmall), "small blocks (class 1)");
        assert_eq!(class_name(1, ClassNames::Monomodal), "blocks");
    }

    /// A log axis under 2.5 decades gets at least three labels spread over it (plotters gave
    /// 1.7–50 the labels 10–50 only, 0.5–50 just 1 and 10); wider ones keep plotters' choice.
    #[test]
    fn narrow_log_axes_get_three_labels() {
        assert_eq!(log_labels(1.7, 50.0), Some(vec![2.0, 5.0, 10.0, 20.0, 50.0]));
        assert_eq!(log_labels(0.5, 50.0), Some(vec![0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0]));
        assert_eq!(log_labels(20.0, 45.0), Some(vec![20.0, 30.0, 40.0]));
        assert_eq!(log_labels(0.2, 0.7).map(|v| v.len()), Some(6));
        for k in 0..40 {
            let lo = 0.013 * 1.37f64.powi(k);
            let hi = lo * 10f64.powf(1.5);
            let labels = log_labels(lo, hi).unwrap_or_else(|| panic!("{lo}..{hi}: plotters' labels"));
            assert!(labels.len() >= 3, "{lo}..{hi}: {labels:?}");
            assert!(labels.iter().all(|v| (lo..=hi).contains(v)), "{lo}..{hi}: {labels:?}");
            // Spread: some label in the lower and the upper third of the span (in log).
            let third = |v: &f64| ((v / lo).log10() / (hi / lo).log10() * 3.0) as usize;
            assert!(labels.iter().any(|v| third(v) == 0) && labels.iter().any(|v| third(v) >= 2), "{lo}..{hi}: {labels:?}");
        }
        // The paper's sweeps: 4 decades and more, plotters' powers of ten.
        assert_eq!(log_labels(0.004, 75.0), None);
        assert_eq!(log_labels(0.006, 36.0), None);
        // The axis labels those values; its light lines, and all of a wide axis, are plotters'.
        let plotters = |lo: f64, hi: f64| -> LogCoord<f64> { (lo..hi).log_scale().into() };
        let (narrow, wide) = (LogAxis::new(1.7, 50.0), LogAxis::new(0.004, 75.0));
        assert_eq!(narrow.key_points(BoldPoints(10)), [2.0, 5.0, 10.0, 20.0, 50.0]);
        assert_eq!(plotters(1.7, 50.0).key_points(BoldPoints(10)), [10.0, 20.0, 30.0, 40.0, 50.0]);
        let light = || LightPoints::new(10, 100);
        assert_eq!(narrow.key_points(light()), plotters(1.7, 50.0).key_points(light()));
        assert_eq!(wide.key_points(BoldPoints(10)), plotters(0.004, 75.0).key_points(BoldPoints(10)));
        assert_eq!(wide.key_points(light()), plotters(0.004, 75.0).key_points(light()));
    }

    /// 16 series get 16 colours; the paper's six cases keep theirs, solid, and custom cases after
    /// them each get a look of their own, dashed (the third was grey again, the fourth black).
    #[test]
    fn series_and_cases_get_distinct_colours() {
        let colours: HashSet<_> = (0..16).map(|k| (series_colour(k).0, series_colour(k).1, series_colour(k).2)).collect();
        assert_eq!(colours.len(), 16);
        let mut cases: Vec<String> = ["I", "II", "III", "IV", "V", "VI"].iter().map(|c| c.to_string()).collect();
        cases.extend((0..24).map(|k| format!("tilt{k}")));
        let rgb = |c: plotters::style::RGBColor| (c.0, c.1, c.2);
        let looks: HashSet<_> = cases.iter().map(|c| case_style(c, &cases)).map(|s| (rgb(s.colour), s.dash)).collect();
        assert_eq!(looks.len(), cases.len());
        let custom_colours: HashSet<_> = cases[6..14].iter().map(|c| rgb(case_colour(c, &cases))).collect();
        assert_eq!(custom_colours.len(), 8);
        assert!(cases[..6].iter().all(|c| case_style(c, &cases).dash.is_none()));
        assert!(cases[6..].iter().all(|c| case_style(c, &cases).dash.is_some()));
        // A custom case's rank counts the custom cases only, wherever the paper's stand.
        let custom = ["tiltA".to_string(), "I".into(), "tiltB".into(), "tiltC".into()];
        let colours: Vec<_> = custom.iter().map(|c| rgb(case_colour(c, &custom))).collect();
        assert_eq!(colours, [(0, 0, 0), (0, 114, 178), (153, 153, 51), (51, 34, 136)]);
    }

    /// CIELAB (D65) of an sRGB colour as an eye of `kind` sees it: normal (`None`), or protan,
    /// deutan or tritan (Machado, Oliveira and Fernandes 2009, severity 1, on linear RGB).
    fn seen(c: plotters::style::RGBColor, kind: usize) -> [f64; 3] {
        const M: [[[f64; 3]; 3]; 3] = [
            [[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216], [-0.003882, -0.048116, 1.051998]],
            [[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413], [-0.011820, 0.042940, 0.968881]],
            [[1.255528, -0.076749, -0.178779], [-0.078411, 0.930809, 0.147602], [0.004733, 0.691367, 0.303900]],
        ];
        let linear = |v: u8| {
            let v = f64::from(v) / 255.0;
            if v <= 0.04045 {
                v / 12.92
            } else {
                ((v + 0.055) / 1.055).powf(2.4)
            }
        };
        let mut rgb = [linear(c.0), linear(c.1), linear(c.2)];
        if kind > 0 {
            let m = M[kind - 1];
            rgb = [0, 1, 2].map(|i| (m[i][0] * rgb[0] + m[i][1] * rgb[1] + m[i][2] * rgb[2]).clamp(0.0, 1.0));
        }
        let xyz = [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]];
        let white = [0.9505, 1.0, 1.089];
        let f = |i: usize| {
            let t = (xyz[i][0] * rgb[0] + xyz[i][1] * rgb[1] + xyz[i][2] * rgb[2]) / white[i];
            if t > (6.0f64 / 29.0).powi(3) {
                t.cbrt()
            } else {
                t / (3.0 * (6.0f64 / 29.0).powi(2)) + 4.0 / 29.0
            }
        };
        [116.0 * f(1) - 16.0, 500.0 * (f(0) - f(1)), 200.0 * (f(1) - f(2))]
    }

    /// The smallest CIELAB distance (ΔE*ab) of two colours to a normal, protan, deutan or tritan eye.
    fn apart(a: plotters::style::RGBColor, b: plotters::style::RGBColor) -> f64 {
        (0..4)
            .map(|kind| (0..3).map(|i| (seen(a, kind)[i] - seen(b, kind)[i]).powi(2)).sum::<f64>().sqrt())
            .fold(f64::MAX, f64::min)
    }

    /// The custom cases' colours stand apart from the paper cases' (ΔE*ab at least 12 to every
    /// eye: the old grey was 11 from bluish green to a deutan eye), the first four from each
    /// other by at least 30, the rest by 5 (their dashes differ too); one only is achromatic
    /// (C*ab under 15: grey and black differed in lightness alone, and looked alike as thin lines
    /// over bands); all are dark enough for lines on white (L* under 65).
    #[test]
    fn custom_cases_stand_apart() {
        let grey = plotters::style::RGBColor(120, 120, 120);
        assert!(SERIES[..6].iter().any(|&p| apart(grey, p) < 12.0), "the check finds the old grey too close");
        let chroma = |c| {
            let [_, a, b] = seen(c, 0);
            a.hypot(b)
        };
        assert_eq!(CUSTOM_CASES.iter().filter(|&&c| chroma(c) < 15.0).count(), 1, "achromatic custom colours");
        assert!(chroma(grey) < 15.0);
        for (k, &c) in CUSTOM_CASES.iter().enumerate() {
            assert!(seen(c, 0)[0] < 65.0, "custom case {k}: L* {}", seen(c, 0)[0]);
            for (j, &p) in SERIES[..6].iter().enumerate() {
                assert!(apart(c, p) >= 12.0, "custom case {k} and paper case {j}: {}", apart(c, p));
            }
            for (j, &d) in CUSTOM_CASES[..k].iter().enumerate() {
                let least = if k < 4 { 30.0 } else { 5.0 };
                assert!(apart(c, d) >= least, "custom cases {j} and {k}: {}", apart(c, d));
            }
        }
    }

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
