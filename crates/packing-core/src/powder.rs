//! Powders and orientation cases: the paper's Tables 1 and 2 as data (SPEC R3, R4, R8).
//!
//! A [`Powder`] is an ordered list of any number of [`SizeClass`]es, filled one after the
//! other (R8). A [`Case`] gives the half-widths `a` of the uniform angle ranges `[-a, a]`
//! (radians). Both are built in by name (`bimodal1` … `fine`, `I` … `VI`) and can be custom.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One size class: the mean side lengths `<l> = (lx, ly, lz)` in domain units (R3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SizeClass {
    /// Mean side lengths `(lx, ly, lz)`.
    pub mean_sides: [f64; 3],
}

/// A named, ordered list of size classes (R8).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Powder {
    /// The powder's name (`bimodal1`, or a user's own).
    pub name: String,
    /// The classes, filled in this order.
    pub classes: Vec<SizeClass>,
}

const LARGE: [f64; 3] = [0.2, 0.2, 0.12];
const SMALL: [f64; 3] = [0.06, 0.06, 0.04];

/// The names of the built-in powders (the paper's Table 1), in the paper's order.
pub const POWDER_NAMES: [&str; 5] = ["bimodal1", "bimodal2", "bimodal3", "granular", "fine"];

impl Powder {
    /// A built-in powder of the paper's Table 1 by name, or `None`.
    pub fn builtin(name: &str) -> Option<Powder> {
        let second = match name {
            "bimodal1" => SMALL,
            "bimodal2" => [0.1, 0.1, 0.06],
            "bimodal3" => [0.14, 0.14, 0.08],
            "granular" => LARGE,
            "fine" => SMALL,
            _ => return None,
        };
        let first = if name == "fine" { SMALL } else { LARGE };
        Some(Powder { name: name.to_string(), classes: vec![SizeClass { mean_sides: first }, SizeClass { mean_sides: second }] })
    }

    /// All five built-in powders.
    pub fn builtins() -> Vec<Powder> {
        POWDER_NAMES.iter().filter_map(|n| Powder::builtin(n)).collect()
    }

    /// Whether every class has the same mean sides (the paper's "granular" and "fine":
    /// its Table 4 counts all blocks of such a powder as one type).
    pub fn is_monomodal(&self) -> bool {
        self.classes.windows(2).all(|w| w[0] == w[1])
    }
}

/// Angle half-widths (radians): each angle is uniform in `[-a, a]` (R4).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AngleRanges {
    /// Half-width for the rotation about x.
    pub theta_x: f64,
    /// Half-width for the rotation about y.
    pub theta_y: f64,
    /// Half-width for the rotation about z.
    pub theta_z: f64,
}

impl AngleRanges {
    /// Whether all half-widths are zero (the aligned case: every block axis-aligned).
    pub fn is_aligned(&self) -> bool {
        self.theta_x == 0.0 && self.theta_y == 0.0 && self.theta_z == 0.0
    }
}

/// A named orientation case (the paper's Table 2, or custom ranges).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// `I` … `VI`, or a user's own name.
    pub name: String,
    /// The angle half-widths.
    pub ranges: AngleRanges,
}

/// The names of the built-in cases, in the paper's order.
pub const CASE_NAMES: [&str; 6] = ["I", "II", "III", "IV", "V", "VI"];

impl Case {
    /// A built-in case of the paper's Table 2 by its roman numeral, or `None`.
    pub fn builtin(name: &str) -> Option<Case> {
        let tilt = PI / 36.0;
        let mis = PI / 4.0;
        let (x, y, z) = match name {
            "I" => (0.0, 0.0, 0.0),
            "II" => (0.0, 0.0, mis),
            "III" => (tilt, 0.0, 0.0),
            "IV" => (tilt, tilt, 0.0),
            "V" => (tilt, 0.0, mis),
            "VI" => (tilt, tilt, mis),
            _ => return None,
        };
        Some(Case { name: name.to_string(), ranges: AngleRanges { theta_x: x, theta_y: y, theta_z: z } })
    }

    /// All six built-in cases.
    pub fn builtins() -> Vec<Case> {
        CASE_NAMES.iter().filter_map(|n| Case::builtin(n)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every built-in powder and case against the SPEC's tables (written out again here).
    #[test]
    fn builtin_tables_match_the_paper() {
        let large = [0.2, 0.2, 0.12];
        let powders: [(&str, [f64; 3], [f64; 3]); 5] = [
            ("bimodal1", large, [0.06, 0.06, 0.04]),
            ("bimodal2", large, [0.1, 0.1, 0.06]),
            ("bimodal3", large, [0.14, 0.14, 0.08]),
            ("granular", large, large),
            ("fine", [0.06, 0.06, 0.04], [0.06, 0.06, 0.04]),
        ];
        for (name, first, second) in powders {
            let p = Powder::builtin(name).unwrap();
            let sides: Vec<[f64; 3]> = p.classes.iter().map(|c| c.mean_sides).collect();
            assert_eq!(sides, [first, second], "{name}");
            assert_eq!(p.name, name);
        }
        let (t, z) = (PI / 36.0, PI / 4.0);
        // (case, θx, θy, θz)
        let cases = [
            ("I", 0.0, 0.0, 0.0),
            ("II", 0.0, 0.0, z),
            ("III", t, 0.0, 0.0),
            ("IV", t, t, 0.0),
            ("V", t, 0.0, z),
            ("VI", t, t, z),
        ];
        for (name, x, y, zz) in cases {
            let r = Case::builtin(name).unwrap().ranges;
            assert_eq!((r.theta_x, r.theta_y, r.theta_z), (x, y, zz), "case {name}");
        }
        assert!(Powder::builtin("fine").unwrap().is_monomodal());
        assert!(!Powder::builtin("bimodal1").unwrap().is_monomodal());
        assert!(Powder::builtin("bimodal4").is_none());
        let vi = Case::builtin("VI").unwrap().ranges;
        assert_eq!((vi.theta_x, vi.theta_y, vi.theta_z), (PI / 36.0, PI / 36.0, PI / 4.0));
        assert!(Case::builtin("I").unwrap().ranges.is_aligned());
        assert_eq!(Powder::builtins().len(), 5);
        assert_eq!(Case::builtins().len(), 6);
    }
}
