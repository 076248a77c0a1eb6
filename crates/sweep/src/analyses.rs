//! Which analyses of SPEC R13–R16 a realization writes next to its result, and with which
//! settings: the `[analysis]` table of a sweep file (and the `--no-*` flags of
//! `sweep single`), resolved per realization into [`AnalysisOutputs`].
//!
//! ```toml
//! [analysis]
//! rdf = true                  # rdf.csv         (R13)
//! correlation = true          # correlation.csv (R15) and the R15 means in orientation.csv
//! orientation = true          # orientation.csv (R14)
//! kinetics = true             # kinetics.csv    (R16 samples)
//! shell_width = 0.01953125    # Δr of R13 and R15, domain units (default 5/256)
//! r_max = 0.25                # R13 and R15 up to this distance (default: the paper's L/2)
//! lorentz_width = 1e-4        # Γ of R15, radians
//! correlation_class = "paper" # "paper" (default), "all", or a class index (0-based)
//! voxel_image = "centre"      # voxels.npy, the labelled voxel grid (absent by default)
//! ```
//!
//! `correlation_class = "paper"` follows the paper, which omits bimodal1's small blocks from
//! R15: class 0 for the built-in `bimodal1`, all blocks for every other powder — the same rule
//! `sweep report` applies ([`crate::report::analysis_summary::correlation_class`]). The
//! resolved outputs enter the parameter hash ([`crate::plan::params_hash`]), so changing
//! them makes the results stale. `r_max` (absent by default, meaning `L/2`) keeps the shells
//! below it, exactly as they are up to `L/2`, and visits only the pairs within it: the cost
//! of R13 and R15 falls from `B²/2` pairs to about `B² (2π/3) r_max³ / L³`, which is what
//! makes them affordable on larger domains. Sphere fillers have no orientations: they write
//! `rdf.csv` (of the sphere centres, by class) and `kinetics.csv` only (and `voxels.npy`).
//!
//! `voxel_image = "touched"` or `"centre"` writes `voxels.npy`, the label of every voxel of
//! the `N³` grid under that convention of R11 ([`packing_core::VoxelImage`]: 0 the matrix,
//! `c + 1` class `c`), for property solvers: `N³` bytes (16 MiB at `N = 256`) per realization,
//! so it is off unless asked for, and absent it leaves the parameter hash as it was.

use packing_core::analysis::{AnalysisParams, PAPER_LORENTZ_WIDTH, PAPER_SHELL_WIDTH};
use packing_core::image::MAX_IMAGE_CLASSES;
use packing_core::params::show;
use packing_core::{Convention, Powder};
use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// The blocks R15 is computed on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CorrelationClass {
    /// The paper's choice: class 0 for bimodal1, all blocks otherwise.
    #[default]
    Paper,
    /// All blocks.
    All,
    /// One class (0-based index).
    Class(u32),
}

impl CorrelationClass {
    /// The class R15 is restricted to for `powder` (`None`: all blocks).
    pub fn for_powder(self, powder: &Powder) -> Option<u32> {
        match self {
            CorrelationClass::Paper => crate::report::analysis_summary::correlation_class(&powder.name),
            CorrelationClass::All => None,
            CorrelationClass::Class(k) => Some(k),
        }
    }

    /// Parses `paper`, `all` or a class index (the `--correlation-class` flag).
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "paper" => Ok(CorrelationClass::Paper),
            "all" => Ok(CorrelationClass::All),
            k => k.parse().map(CorrelationClass::Class).map_err(|_| format!("'{k}' is not paper, all or a class index")),
        }
    }
}

impl Serialize for CorrelationClass {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            CorrelationClass::Paper => s.serialize_str("paper"),
            CorrelationClass::All => s.serialize_str("all"),
            CorrelationClass::Class(k) => s.serialize_u32(*k),
        }
    }
}

impl<'de> Deserialize<'de> for CorrelationClass {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = CorrelationClass;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"paper\", \"all\" or a class index (0, 1, ...)")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                match v {
                    "paper" => Ok(CorrelationClass::Paper),
                    "all" => Ok(CorrelationClass::All),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                u32::try_from(v).map(CorrelationClass::Class).map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                u32::try_from(v).map(CorrelationClass::Class).map_err(|_| E::invalid_value(de::Unexpected::Unsigned(v), &self))
            }
        }
        d.deserialize_any(V)
    }
}

/// The `[analysis]` table of a sweep file (every key optional; the defaults write everything
/// with the paper's settings).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnalysisSettings {
    /// Write `rdf.csv`.
    pub rdf: bool,
    /// Compute R15: write `correlation.csv` and the R15 means in `orientation.csv`.
    pub correlation: bool,
    /// Write `orientation.csv`.
    pub orientation: bool,
    /// Write `kinetics.csv`.
    pub kinetics: bool,
    /// Shell width `Δr` (domain units).
    pub shell_width: f64,
    /// The largest distance of R13 and R15 (domain units); `None`: `L/2`.
    pub r_max: Option<f64>,
    /// Lorentzian width `Γ` (radians).
    pub lorentz_width: f64,
    /// The blocks of R15.
    pub correlation_class: CorrelationClass,
    /// Write `voxels.npy` under this convention of R11.
    #[serde(deserialize_with = "convention_name")]
    pub voxel_image: Option<Convention>,
}

/// `voxel_image`: the name of a convention, as a string only (serde's enum form would also
/// take a table, and name tables in its error for other types); the names are `Convention`'s
/// own serde names.
fn convention_name<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Convention>, D::Error> {
    use serde::de::IntoDeserializer;
    let name = String::deserialize(d)?;
    Convention::deserialize(name.into_deserializer()).map(Some).map_err(|e: de::value::Error| de::Error::custom(e))
}

impl Default for AnalysisSettings {
    fn default() -> Self {
        AnalysisSettings {
            rdf: true,
            correlation: true,
            orientation: true,
            kinetics: true,
            shell_width: PAPER_SHELL_WIDTH,
            r_max: None,
            lorentz_width: PAPER_LORENTZ_WIDTH,
            correlation_class: CorrelationClass::Paper,
            voxel_image: None,
        }
    }
}

/// The most shells R13 and R15 may have up to `r_max` (their histograms hold a few per pair of
/// classes).
const MAX_SHELLS: f64 = 100_000.0;

impl AnalysisSettings {
    /// Checks that a voxel image, if asked for, can label the classes of `powder`.
    pub fn check_image(&self, powder: &Powder) -> Result<(), String> {
        match self.voxel_image {
            Some(_) if powder.classes.len() > MAX_IMAGE_CLASSES => Err(format!(
                "invalid voxel_image: powder '{}' has {} classes, a voxel image labels at most {MAX_IMAGE_CLASSES}",
                powder.name,
                powder.classes.len()
            )),
            _ => Ok(()),
        }
    }

    /// Checks that a class index in `correlation_class` names a class of `powder`.
    pub fn check_class(&self, powder: &Powder) -> Result<(), String> {
        match self.correlation_class {
            CorrelationClass::Class(k) if k as usize >= powder.classes.len() => Err(format!(
                "invalid correlation_class = {k}: powder '{}' has {} class(es) (0-based)",
                powder.name,
                powder.classes.len()
            )),
            _ => Ok(()),
        }
    }

    /// Checks the widths against a domain of side `domain`: `0 < Δr <= r_max <= L/2`,
    /// `Γ > 0`, finite.
    pub fn validate(&self, domain: f64) -> Result<(), (&'static str, String)> {
        let (dr, half) = (self.shell_width, 0.5 * domain);
        if !(dr.is_finite() && dr > 0.0 && dr <= half) {
            return Err((
                "shell_width",
                format!("invalid shell_width = {}: must be positive and at most L/2 = {}", show(dr), show(half)),
            ));
        }
        if let Some(r) = self.r_max {
            if !(r.is_finite() && r > 0.0 && r <= half) {
                return Err(("r_max", format!("invalid r_max = {}: must be positive and at most L/2 = {}", show(r), show(half))));
            }
            if dr > r {
                return Err(("r_max", format!("invalid r_max = {}: must be at least the shell width {}", show(r), show(dr))));
            }
        }
        let reach = self.r_max.unwrap_or(half);
        if reach / dr > MAX_SHELLS {
            return Err((
                "shell_width",
                format!(
                    "invalid shell_width = {}: at most {MAX_SHELLS} shells up to r_max = {} (the paper's Δr gives 26)",
                    show(dr),
                    show(reach)
                ),
            ));
        }
        let w = self.lorentz_width;
        if !(w.is_finite() && w > 0.0) {
            return Err(("lorentz_width", format!("invalid lorentz_width = {}: must be positive and finite", show(w))));
        }
        Ok(())
    }

    /// What a block realization of `powder` writes.
    pub fn resolve(&self, powder: &Powder) -> AnalysisOutputs {
        AnalysisOutputs {
            rdf: self.rdf,
            correlation: self.correlation,
            orientation: self.orientation,
            kinetics: self.kinetics,
            voxel_image: self.voxel_image,
            params: AnalysisParams {
                shell_width: self.shell_width,
                r_max: self.r_max,
                lorentz_width: self.lorentz_width,
                correlation_class: self.correlation_class.for_powder(powder),
                ..AnalysisParams::default()
            },
        }
    }

    /// What a sphere realization writes: `rdf.csv` and `kinetics.csv` (no orientations).
    pub fn resolve_spheres(&self) -> AnalysisOutputs {
        AnalysisOutputs {
            rdf: self.rdf,
            correlation: false,
            orientation: false,
            kinetics: self.kinetics,
            voxel_image: self.voxel_image,
            params: AnalysisParams {
                shell_width: self.shell_width,
                r_max: self.r_max,
                lorentz_width: PAPER_LORENTZ_WIDTH,
                correlation_class: None,
                ..AnalysisParams::default()
            },
        }
    }
}

/// The analysis files one realization writes, and their settings (part of its parameter hash).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AnalysisOutputs {
    /// `rdf.csv`.
    pub rdf: bool,
    /// `correlation.csv` (and R15 means in `orientation.csv`).
    pub correlation: bool,
    /// `orientation.csv`.
    pub orientation: bool,
    /// `kinetics.csv`.
    pub kinetics: bool,
    /// `voxels.npy` under this convention (not serialised when absent, so that the hashes of
    /// results made before it existed stay as they were).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub voxel_image: Option<Convention>,
    /// The settings, with the correlation class resolved for the powder.
    pub params: AnalysisParams,
}

/// The analysis files, in writing order.
pub const FILES: [&str; 5] = ["rdf.csv", "correlation.csv", "orientation.csv", "kinetics.csv", "voxels.npy"];

impl AnalysisOutputs {
    /// Whether `file` (one of [`FILES`]) is written.
    pub fn writes(&self, file: &str) -> bool {
        match file {
            "rdf.csv" => self.rdf,
            "correlation.csv" => self.correlation,
            "orientation.csv" => self.orientation,
            "kinetics.csv" => self.kinetics,
            "voxels.npy" => self.voxel_image.is_some(),
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The resolved outputs enter the parameter hash as JSON: without `r_max` they serialise
    /// exactly as before it existed (so results made then are not stale), with it the key
    /// appears (so they are).
    #[test]
    fn r_max_enters_the_hash_only_when_set() {
        let fine = Powder::builtin("fine").unwrap();
        let json = |s: AnalysisSettings| serde_json::to_string(&s.resolve(&fine)).unwrap();
        let plain = json(AnalysisSettings::default());
        assert!(!plain.contains("r_max"), "{plain}");
        let cut = json(AnalysisSettings { r_max: Some(0.25), ..AnalysisSettings::default() });
        assert!(cut.contains("\"r_max\":0.25"), "{cut}");
        assert_eq!(cut.replace(",\"r_max\":0.25", ""), plain);
        let t: AnalysisSettings = toml::from_str("r_max = 0.2").unwrap();
        assert_eq!(t.r_max, Some(0.2));
        assert_eq!(t.validate(1.0), Ok(()));
        assert_eq!(t.validate(0.3).unwrap_err().0, "r_max");
    }

    /// `voxel_image` likewise: absent, the resolved outputs serialise as before it existed.
    #[test]
    fn a_voxel_image_enters_the_hash_only_when_asked_for() {
        let fine = Powder::builtin("fine").unwrap();
        let json = |s: AnalysisSettings| serde_json::to_string(&s.resolve(&fine)).unwrap();
        let plain = json(AnalysisSettings::default());
        assert!(!plain.contains("voxel"), "{plain}");
        for bad in ["voxel_image = true", "voxel_image = { touched = {} }", "voxel_image = \"center\""] {
            let e = toml::from_str::<AnalysisSettings>(bad).unwrap_err().to_string();
            assert!(e.contains("expected a string") || e.contains("expected `touched` or `centre`"), "{bad}: {e}");
        }
        let t: AnalysisSettings = toml::from_str("voxel_image = \"touched\"").unwrap();
        assert_eq!(t.voxel_image, Some(Convention::Touched));
        assert_eq!(json(t).replace(",\"voxel_image\":\"touched\"", ""), plain);
        assert!(t.resolve_spheres().writes("voxels.npy") && !AnalysisSettings::default().resolve(&fine).writes("voxels.npy"));
        let many = Powder { name: "many".into(), classes: vec![fine.classes[0]; 256] };
        assert!(t.check_image(&many).unwrap_err().contains("256 classes"));
        assert_eq!(t.check_image(&fine), Ok(()));
    }

    #[test]
    fn the_paper_rule_restricts_bimodal1_only() {
        let s = AnalysisSettings::default();
        assert_eq!(s.resolve(&Powder::builtin("bimodal1").unwrap()).params.correlation_class, Some(0));
        assert_eq!(s.resolve(&Powder::builtin("bimodal2").unwrap()).params.correlation_class, None);
        let all = AnalysisSettings { correlation_class: CorrelationClass::All, ..s };
        assert_eq!(all.resolve(&Powder::builtin("bimodal1").unwrap()).params.correlation_class, None);
        let t: AnalysisSettings = toml::from_str("correlation_class = 1\nrdf = false").unwrap();
        assert_eq!((t.correlation_class, t.rdf, t.kinetics), (CorrelationClass::Class(1), false, true));
        assert!(toml::from_str::<AnalysisSettings>("correlation_class = \"large\"").is_err());
        assert_eq!(CorrelationClass::parse("2"), Ok(CorrelationClass::Class(2)));
    }
}
