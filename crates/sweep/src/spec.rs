//! The sweep file (TOML): what to run, before expansion into realizations ([`crate::plan`]).
//!
//! ```toml
//! name = "paper-table3"          # results go to <results>/<name>/
//! seed = 2024                    # master seed: realization seeds are hashed from it
//! replicas = 5
//! powders = ["bimodal1", { name = "mix", classes = [[0.2, 0.2, 0.12], [0.1, 0.1, 0.06]] }]
//! cases = ["I", { name = "tilt10", theta_x = 0.1745 }]
//! pressures = ["std", "press", { name = "diffusion", p = [0.5, 0.5, 0.5] }]
//! [defaults]                     # any packing_core::ModelParams field (the paper's by default)
//! fail_limit = 200000
//! [sweep]                        # any ModelParams field as a list of values to sweep over
//! redraw = ["per_trial", "per_block"]
//! [analysis]                     # which analysis files to write (crate::analyses)
//! rdf = false
//! ```
//!
//! `shape = "spheres"` (or `shape = ["blocks", "spheres"]`) adds sphere fillers (SPEC R17):
//! powders × pressures × `[sweep]` values × replicas, without cases (`cases` is then only
//! needed for blocks); `[spheres] fail_limit` is their `F` (default 2,000,000) and
//! `[spheres] diameter` how a sphere's `n` is rounded from its draw: `"floor"` (R3, the
//! default) or `"round"` (mean diameter equal to the longest side, as the paper's Table 6
//! caption says).
//!
//! Every error names the file, line, column and key, with a hint; [`load`] returns nothing
//! runnable unless the whole file is valid.

use crate::analyses::AnalysisSettings;
use crate::location::{find_key, locate, Location};
use packing_core::powder::{CASE_NAMES, POWDER_NAMES};
use packing_core::spheres::DiameterRule;
use packing_core::{AngleRanges, Case, ModelParams, Powder, SizeClass, PRESS};
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A bad sweep file: where and why, as one line.
#[derive(Debug, Clone, PartialEq)]
pub struct SpecError {
    /// The file.
    pub file: PathBuf,
    /// Where in it, when known.
    pub at: Option<Location>,
    /// What is wrong.
    pub message: String,
    /// What to do about it.
    pub hint: String,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(at) = &self.at {
            write!(f, ": {at}")?;
            if !at.key.is_empty() {
                write!(f, ": key '{}'", at.key)?;
            }
        }
        write!(f, ": {} (hint: {})", self.message, self.hint)
    }
}

impl std::error::Error for SpecError {}

/// A warning about a valid sweep file (it runs), one line in the form of [`SpecError`]: the
/// file, the line and column of what it is about (an entry, or the key that causes it) when
/// the file writes it, and what.
#[derive(Debug, Clone, PartialEq)]
pub struct SpecWarning {
    /// The file.
    pub file: PathBuf,
    /// Where in it, when the file writes what the warning is about (a built-in default it
    /// never wrote has no line).
    pub at: Option<Location>,
    /// What it warns of.
    pub message: String,
}

impl fmt::Display for SpecWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(at) = &self.at {
            write!(f, ": {at}")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// One pressure setting: a name and its `p` vector, or `None` without diffusion (R9, R10).
#[derive(Debug, Clone, PartialEq)]
pub struct PressureSetting {
    /// `std`, `press`, or a user's name.
    pub name: String,
    /// The drift probabilities, `None` for no diffusion.
    pub p: Option<[f64; 3]>,
}

/// The filler shape of a realization.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// The paper's blocks (R1–R12).
    Blocks,
    /// Spherical fillers (R17).
    Spheres,
}

impl Shape {
    /// `blocks` or `spheres`.
    pub fn word(self) -> &'static str {
        match self {
            Shape::Blocks => "blocks",
            Shape::Spheres => "spheres",
        }
    }
}

/// The id part that stands for the case in a sphere realization's id (`fine-sph-press-r01`);
/// no custom case may take it.
pub const SPHERE_ID_PART: &str = "sph";

/// A model parameter swept over a list of values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The `ModelParams` field name.
    pub key: String,
    /// Its values, as written (TOML).
    pub values: Vec<toml::Value>,
}

/// A valid sweep file, resolved: built-in names replaced by their data.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    /// Where it was read from.
    pub file: PathBuf,
    /// The file's text (copied into the results folder).
    pub text: String,
    /// The sweep's name (a folder name).
    pub name: String,
    /// The master seed.
    pub seed: u64,
    /// Replicas per combination.
    pub replicas: u32,
    /// Parameters every realization starts from.
    pub defaults: ModelParams,
    /// Powders, in file order.
    pub powders: Vec<Powder>,
    /// Filler shapes, in file order (default: blocks).
    pub shapes: Vec<Shape>,
    /// Consecutive failures that end a sphere class (`[spheres] fail_limit`).
    pub sphere_fail_limit: u64,
    /// How a sphere's size is rounded from its draw (`[spheres] diameter`, default `floor`).
    pub sphere_diameter: DiameterRule,
    /// Cases, in file order (empty when only spheres run).
    pub cases: Vec<Case>,
    /// Pressure settings, in file order.
    pub pressures: Vec<PressureSetting>,
    /// Swept parameters, sorted by key.
    pub axes: Vec<Axis>,
    /// The `[analysis]` table (defaults: every file, the paper's settings).
    pub analysis: AnalysisSettings,
    /// Byte offsets of each powder, case and pressure entry in the text (for messages).
    pub offsets: Offsets,
}

/// Where each list entry is written (byte offsets into the sweep file's text).
#[derive(Debug, Clone, Default)]
pub struct Offsets {
    /// One per powder.
    pub powders: Vec<usize>,
    /// One per class of each custom powder (none for a built-in one).
    pub classes: Vec<Vec<usize>>,
    /// One per case.
    pub cases: Vec<usize>,
    /// One per pressure setting (0 for the implied `std`).
    pub pressures: Vec<usize>,
}

impl SweepSpec {
    /// An error at a key of a table (`[analysis]`, `[defaults]`, ...), or at the file when the
    /// key is not written.
    pub fn error_at_key(&self, table: &str, key: &str, message: String, hint: &str) -> SpecError {
        Ctx { file: &self.file, text: &self.text }.key(table, key, None, message, hint)
    }

    /// An error at a byte offset of the file.
    pub fn error_at(&self, offset: usize, message: String, hint: &str) -> SpecError {
        Ctx { file: &self.file, text: &self.text }.at(offset, message, hint)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    name: Spanned<String>,
    seed: u64,
    replicas: Spanned<u32>,
    #[serde(default)]
    defaults: Option<Spanned<ModelParams>>,
    powders: Spanned<Vec<Spanned<Entry<RawPowder>>>>,
    #[serde(default)]
    shape: Option<Spanned<OneOrMany<Shape>>>,
    cases: Option<Spanned<Vec<Spanned<Entry<RawCase>>>>>,
    pressures: Option<Spanned<Vec<Spanned<Entry<RawPressure>>>>>,
    #[serde(default)]
    sweep: BTreeMap<String, Spanned<Vec<toml::Value>>>,
    #[serde(default)]
    analysis: AnalysisSettings,
    spheres: Option<Spanned<RawSpheres>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpheres {
    #[serde(default = "packing_core::spheres::default_sphere_fail_limit")]
    fail_limit: u64,
    #[serde(default)]
    diameter: DiameterRule,
}

/// A single value (written as a string) or a list of them.
enum OneOrMany<T> {
    One(T),
    Many(Vec<T>),
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for OneOrMany<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = OneOrMany<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a name or a list of names")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                T::deserialize(de::value::StrDeserializer::<E>::new(v)).map(OneOrMany::One)
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
                Vec::<T>::deserialize(de::value::SeqAccessDeserializer::new(seq)).map(OneOrMany::Many)
            }
        }
        d.deserialize_any(V(std::marker::PhantomData))
    }
}

/// A built-in name or a custom table.
enum Entry<T> {
    Name(String),
    Custom(T),
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Entry<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = Entry<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a built-in name (a string) or a table with a name")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                Ok(Entry::Name(v.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                T::deserialize(de::value::MapAccessDeserializer::new(map)).map(Entry::Custom)
            }
        }
        d.deserialize_any(V(std::marker::PhantomData))
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPowder {
    name: String,
    classes: Vec<Spanned<[f64; 3]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCase {
    name: String,
    #[serde(default)]
    theta_x: f64,
    #[serde(default)]
    theta_y: f64,
    #[serde(default)]
    theta_z: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPressure {
    name: String,
    p: [f64; 3],
}

/// Reads and checks a sweep file. Expansion and per-realization validation are in
/// [`crate::plan::Plan::new`].
pub fn load(file: &Path) -> Result<SweepSpec, SpecError> {
    let text = std::fs::read_to_string(file).map_err(|e| SpecError {
        file: file.to_path_buf(),
        at: None,
        message: format!("cannot read the sweep file: {e}"),
        hint: "give the path of a .toml sweep file, e.g. sweeps/smoke.toml".into(),
    })?;
    parse(file, text)
}

/// Checks a sweep file's text (`file` names it in messages).
pub fn parse(file: &Path, text: String) -> Result<SweepSpec, SpecError> {
    let ctx = Ctx { file, text: &text };
    let raw: RawSweep = toml::from_str(&text).map_err(|e| ctx.toml_error(&e))?;

    let name = raw.name.get_ref().clone();
    check_name(&name, true).map_err(|why| {
        ctx.at(
            raw.name.span().start,
            format!("invalid name '{name}': {why}"),
            "the sweep's name is a folder name: ASCII letters and digits, '_', '-' and '.', not starting with '.'",
        )
    })?;
    let replicas = *raw.replicas.get_ref();
    if replicas == 0 {
        return Err(ctx.at(raw.replicas.span().start, "replicas = 0: at least one is needed".into(), "set replicas = 1 or more"));
    }
    let defaults = raw.defaults.as_ref().map(|d| d.get_ref().clone()).unwrap_or_default();
    if defaults.pressure.is_some() {
        let at = find_key(&text, Some("defaults"), "pressure").map(|l| l.line);
        return Err(ctx.key(
            "defaults",
            "pressure",
            at,
            "pressure is set per realization by the 'pressures' list, not in [defaults]".into(),
            "remove it and write e.g. pressures = [\"std\", \"press\"] or [{ name = \"p05\", p = [0.5, 0.5, 0.5] }]",
        ));
    }

    let powders = named(
        &ctx,
        &raw.powders,
        "powder",
        |e| match e {
            Entry::Name(n) => Powder::builtin(n).ok_or_else(|| {
                (
                    format!("unknown powder '{n}'{}", same_but_case(n, POWDER_NAMES.iter().copied())),
                    format!(
                        "built-in powders are {}; or write {{ name = \"...\", classes = [[lx, ly, lz], ...] }}",
                        POWDER_NAMES.join(", ")
                    ),
                )
            }),
            Entry::Custom(p) => Ok(Powder {
                name: p.name.clone(),
                classes: p.classes.iter().map(|c| SizeClass { mean_sides: *c.get_ref() }).collect(),
            }),
        },
        |p| &p.name,
        &POWDER_NAMES,
    )?;
    let shapes = match &raw.shape {
        None => vec![Shape::Blocks],
        Some(sp) => {
            let list = match sp.get_ref() {
                OneOrMany::One(s) => vec![*s],
                OneOrMany::Many(v) => v.clone(),
            };
            let at = sp.span().start;
            if list.is_empty() {
                return Err(ctx.at(
                    at,
                    "the list of shapes is empty".into(),
                    "write shape = \"blocks\", \"spheres\" or [\"blocks\", \"spheres\"]",
                ));
            }
            if list.iter().enumerate().any(|(i, s)| list[..i].contains(s)) {
                return Err(ctx.at(at, "a shape is listed twice".into(), "list each shape once"));
            }
            list
        }
    };
    let blocks = shapes.contains(&Shape::Blocks);
    let spheres = shapes.contains(&Shape::Spheres);
    let sphere_fail_limit = match &raw.spheres {
        Some(t) if !spheres => {
            return Err(ctx.at(
                t.span().start,
                "[spheres] is set but no sphere realizations are planned".into(),
                "add shape = \"spheres\" (or [\"blocks\", \"spheres\"]), or remove [spheres]",
            ));
        }
        Some(t) if t.get_ref().fail_limit == 0 => {
            return Err(ctx.key(
                "spheres",
                "fail_limit",
                None,
                "invalid fail_limit = 0: at least one failure must end a class".into(),
                "set [spheres] fail_limit = 1 or more (the paper's is 2000000)",
            ));
        }
        Some(t) => t.get_ref().fail_limit,
        None => packing_core::spheres::SPHERE_FAIL_LIMIT,
    };
    let sphere_diameter = raw.spheres.as_ref().map_or(DiameterRule::Floor, |t| t.get_ref().diameter);
    let no_cases = Spanned::new(0..0, Vec::new());
    let raw_cases = match (&raw.cases, blocks) {
        (Some(c), true) => c,
        (None, true) => {
            return Err(SpecError {
                file: file.to_path_buf(),
                at: Some(Location { line: 1, column: 1, key: "cases".into() }),
                message: "missing field `cases`".into(),
                hint:
                    "block sweeps need cases, e.g. cases = [\"I\", \"II\"] (sphere-only sweeps, shape = \"spheres\", need none)"
                        .into(),
            });
        }
        (Some(c), false) => {
            return Err(ctx.at(
                c.span().start,
                "cases do not apply to spheres, and this sweep has only spheres".into(),
                "remove cases, or add \"blocks\" to shape",
            ));
        }
        (None, false) => &no_cases,
    };
    let cases = if blocks {
        named(
            &ctx,
            raw_cases,
            "case",
            |e| {
                match e {
        Entry::Name(n) => Case::builtin(n).ok_or_else(|| {
            (format!("unknown case '{n}'{}", same_but_case(n, CASE_NAMES.iter().copied())), format!("built-in cases are {}; or write {{ name = \"...\", theta_x = ..., theta_y = ..., theta_z = ... }} (radians)", CASE_NAMES.join(", ")))
        }),
        Entry::Custom(c) => Ok(Case {
            name: c.name.clone(),
            ranges: AngleRanges { theta_x: c.theta_x, theta_y: c.theta_y, theta_z: c.theta_z },
        }),
    }
            },
            |c| &c.name,
            &CASE_NAMES,
        )?
    } else {
        Vec::new()
    };
    if let Some(i) = cases.iter().position(|c| c.name == SPHERE_ID_PART) {
        return Err(ctx.at(
            raw_cases.get_ref()[i].span().start,
            format!("case named '{SPHERE_ID_PART}', the id part of sphere realizations"),
            "give the case another name",
        ));
    }
    let std_only = Spanned::new(0..0, vec![Spanned::new(0..0, Entry::Name("std".to_string()))]);
    let pressures = named(
        &ctx,
        raw.pressures.as_ref().unwrap_or(&std_only),
        "pressure",
        |e| match e {
            Entry::Name(n) => builtin_pressure(n).ok_or_else(|| {
                (
                    format!("unknown pressure '{n}'{}", same_but_case(n, ["std", "press"].into_iter())),
                    "built-in pressures are std (off) and press (p = 1, 1, 1); or write { name = \"...\", p = [px, py, pz] }"
                        .to_string(),
                )
            }),
            Entry::Custom(p) => Ok(PressureSetting { name: p.name.clone(), p: Some(p.p) }),
        },
        |p| &p.name,
        &["std", "press"],
    )?;

    let offsets = Offsets {
        powders: offsets_of(&raw.powders),
        classes: raw
            .powders
            .get_ref()
            .iter()
            .map(|e| match e.get_ref() {
                Entry::Custom(p) => p.classes.iter().map(|c| c.span().start).collect(),
                Entry::Name(_) => Vec::new(),
            })
            .collect(),
        cases: offsets_of(raw_cases),
        pressures: raw.pressures.as_ref().map_or(vec![0], offsets_of),
    };
    let mut axes = Vec::new();
    for (key, values) in &raw.sweep {
        let at = values.span().start;
        if key == "pressure" {
            return Err(ctx.at(
                at,
                "pressure cannot be swept in [sweep]".into(),
                "list the settings in pressures = [...] instead",
            ));
        }
        if values.get_ref().is_empty() {
            return Err(ctx.at(at, format!("[sweep] {key} is an empty list"), "give at least one value, or remove the key"));
        }
        let mut set: Vec<(ModelParams, &toml::Value)> = Vec::new();
        for v in values.get_ref() {
            let p = with_value(&defaults, key, v).map_err(|e| {
                // An unknown key is no fault of its value; pressure is not one to sweep (above).
                let message = if e.starts_with("unknown field") {
                    format!("[sweep] {key}: {}", e.replace(", `pressure`", ""))
                } else {
                    format!("[sweep] {key} = {v}: {e}")
                };
                ctx.at(
                    at,
                    message,
                    "[sweep] keys are model parameters (as in [defaults]) with a list of values of that parameter's type",
                )
            })?;
            if let Some((_, first)) = set.iter().find(|(q, _)| *q == p) {
                return Err(ctx.at(
                    at,
                    format!("[sweep] {key} lists the same value twice ({first} and {v})"),
                    "list each value once; use replicas for repeats",
                ));
            }
            set.push((p, v));
        }
        axes.push(Axis { key: key.clone(), values: values.get_ref().clone() });
    }
    // SPEC R17: spheres end a class after their own F; the blocks' F would do nothing here.
    if !blocks {
        let hint = "set the spheres' F as [spheres] fail_limit instead (the paper's is 2000000)";
        if let Some(values) = raw.sweep.get("fail_limit") {
            let message = "[sweep] fail_limit is the blocks' F, and this sweep has only spheres".into();
            return Err(ctx.at(values.span().start, message, hint));
        }
        if defaults_set(&text, "fail_limit") {
            let message = "fail_limit in [defaults] is the blocks' F, and this sweep has only spheres".into();
            return Err(ctx.key("defaults", "fail_limit", None, message, hint));
        }
    }

    Ok(SweepSpec {
        file: file.to_path_buf(),
        text: text.clone(),
        name,
        seed: raw.seed,
        replicas,
        defaults,
        powders,
        shapes,
        sphere_fail_limit,
        sphere_diameter,
        cases,
        pressures,
        axes,
        analysis: raw.analysis,
        offsets,
    })
}

fn offsets_of<T>(list: &Spanned<Vec<Spanned<T>>>) -> Vec<usize> {
    list.get_ref().iter().map(|e| e.span().start).collect()
}

const NAME_HINT: &str =
    "powder, case and pressure names are id parts: ASCII letters and digits, '_' and '.' ('-' separates the parts), not starting with '.'";

/// The longest powder, case or pressure name: a realization's id joins them (and maybe a
/// `[sweep]` suffix) into one folder name, which most file systems cap at 255 bytes.
pub const MAX_NAME_LEN: usize = 48;

/// The longest sweep name (one folder name).
pub const MAX_SWEEP_NAME_LEN: usize = 200;

/// Whether a name can be a folder name; an id part (`hyphen = false`) has no '-', which
/// separates the parts of an id.
pub fn check_name(name: &str, hyphen: bool) -> Result<(), &'static str> {
    if name.is_empty() {
        return Err("it is empty");
    }
    if hyphen && name.len() > MAX_SWEEP_NAME_LEN {
        return Err("it is longer than 200 characters (it names a folder)");
    }
    if !hyphen && name.len() > MAX_NAME_LEN {
        return Err("it is longer than 48 characters (ids join several names into one folder name)");
    }
    if name.starts_with('.') {
        return Err("it starts with '.'");
    }
    if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.' || (hyphen && c == '-')) {
        return Err(if hyphen {
            "only ASCII letters and digits, '_', '-' and '.' are allowed"
        } else {
            "only ASCII letters and digits, '_' and '.' are allowed"
        });
    }
    Ok(())
}

/// The built-in pressure settings: `std` (off) and `press` (p = 1 on every axis, R10).
pub fn builtin_pressure(name: &str) -> Option<PressureSetting> {
    match name {
        "std" => Some(PressureSetting { name: "std".into(), p: None }),
        "press" => Some(PressureSetting { name: "press".into(), p: Some(PRESS) }),
        _ => None,
    }
}

/// `params` with `key` set to `value` (through serde, so unknown keys and wrong types fail).
pub fn with_value(params: &ModelParams, key: &str, value: &toml::Value) -> Result<ModelParams, String> {
    let mut table = toml::Table::try_from(params).map_err(|e| e.to_string())?;
    table.insert(key.to_string(), value.clone());
    toml::Value::Table(table).try_into::<ModelParams>().map_err(|e| e.message().trim().replace('\n', " "))
}

struct Ctx<'a> {
    file: &'a Path,
    text: &'a str,
}

impl Ctx<'_> {
    fn at(&self, offset: usize, message: String, hint: &str) -> SpecError {
        SpecError { file: self.file.to_path_buf(), at: Some(locate(self.text, offset)), message, hint: hint.to_string() }
    }

    fn key(&self, table: &str, key: &str, line: Option<usize>, message: String, hint: &str) -> SpecError {
        let at = find_key(self.text, Some(table), key)
            .or_else(|| line.map(|line| Location { line, column: 1, key: format!("{table}.{key}") }));
        SpecError { file: self.file.to_path_buf(), at, message, hint: hint.to_string() }
    }

    fn toml_error(&self, e: &toml::de::Error) -> SpecError {
        let message = e.message().trim().replace('\n', " ");
        let hint = if message.contains("unknown field") {
            "check the spelling; the keys are listed in crates/sweep/README.md"
        } else if message.contains("missing field") {
            "every sweep file needs name, seed, replicas and powders, and cases for blocks"
        } else if message.contains("invalid type") || message.contains("invalid length") {
            "check the value's type (numbers unquoted, names in quotes, vectors as [x, y, z])"
        } else if message.contains("unknown variant") {
            "use one of the listed values"
        } else if message.contains("invalid value") {
            "give a value of the expected type and range (counts and seeds are non-negative integers)"
        } else if message.contains("number too large") || message.contains("number too small") {
            // The TOML parser's own: its integers are signed 64-bit.
            "TOML integers lie in -9223372036854775808 ..= 9223372036854775807 (2^63 - 1): give a smaller one"
        } else {
            "see the sweep file format in crates/sweep/README.md"
        };
        let mut at = e.span().map(|s| (s.start, locate(self.text, s.start)));
        // A missing field is named by the message, not by the span (which covers its table).
        if let (Some(field), Some((start, loc))) =
            (message.strip_prefix("missing field `").and_then(|m| m.split('`').next()), at.as_mut())
        {
            loc.key = if *start == 0 || loc.key.is_empty() { field.to_string() } else { format!("{}.{field}", loc.key) };
        }
        let mut message = message;
        let mut hint = hint.to_string();
        // A field missing in an entry of a list is the entry's, not the file's: show the
        // entry's form (a custom powder without its name was told that every sweep file needs
        // name, seed, replicas and powders: the walkthrough's find).
        if message.starts_with("missing field") {
            if let Some(form) = at.as_ref().and_then(|(_, l)| entry_form(&l.key)) {
                hint = form.to_string();
            }
        }
        // A powder has no composition to give: say so where one is tried (`fractions`, ...).
        if message.contains("unknown field") && at.as_ref().is_some_and(|(_, l)| l.key.starts_with("powders.")) {
            hint = "a custom powder is { name = \"...\", classes = [[lx, ly, lz], ...] }; its composition is not an input: \
                    each class, in order, is added until F consecutive failures (SPEC R8), so the counts and densities \
                    per class come out of the packing (summary.csv, Table 4)"
                .into();
        }
        // A top-level key written below a [table] header belongs to that table in TOML.
        if let Some(top) = at.as_ref().and_then(|(_, l)| top_level_key_in_table(message.as_str(), &l.key)) {
            hint = format!(
                "`{top}` is a top-level key, but in TOML every key below a [table] header belongs to that table: \
                 move `{top} = ...` above the first [table] header"
            );
        }
        // A dotted key (`defaults.fail_limit = 1000`) reaches the TOML library's spans as a
        // borrowed key, which they refuse (toml-rs issue 798): name the form and its fix.
        if message.contains("expected a borrowed string") {
            let line = at.as_ref().and_then(|(_, l)| self.text.lines().nth(l.line - 1)).unwrap_or("");
            let written = line.split('=').next().unwrap_or("").trim();
            message = format!("the dotted key `{written}` is not read in a sweep file");
            hint = match written.split_once('.') {
                Some((table, key)) => format!("write it in its table: a line [{table}], then {key} = ..."),
                None => "write each key in its table, under a [table] header".into(),
            };
        }
        // A key given twice (TOML's "duplicate key"): name it, and where it was first given.
        if let Some(dup) = message.split("duplicate key `").nth(1).and_then(|m| m.split('`').next()).map(str::to_string) {
            let root = message.contains("in document root");
            let line = at.as_ref().map_or(0, |(_, l)| l.line);
            if let Some((_, loc)) = at.as_mut().filter(|(_, l)| l.key.is_empty()) {
                loc.key = dup.clone();
            }
            let header = self.text.lines().nth(line.wrapping_sub(1)).map(|t| t.split('#').next().unwrap_or("").trim());
            let header = header.filter(|t| t.starts_with('['));
            let again = header.map_or("again here".to_string(), |h| format!("again here as the table header {h}"));
            let first = first_given(self.text, &dup).filter(|(l, _)| *l < line);
            message = match (root, first.as_ref()) {
                (true, Some((l, form))) => format!("`{dup}` is given twice: as {form} on line {l}, and {again}"),
                _ => format!("`{dup}` is given twice"),
            };
            // A list given (once at least) as a table header: mixed forms, `key = [...]` and [[key]].
            let mixed = root && (header.is_some() || first.as_ref().is_some_and(|(_, f)| f.starts_with("the table header")));
            hint = match list_form(&dup) {
                Some(form) if mixed => format!(
                    "give every entry of `{dup}` in one form: one list, {form} (a built-in name can only be given there), \
                     or [[{dup}]] tables alone, one per custom entry"
                ),
                _ => "give each key, and each [table] header, once: remove the second or merge the two".into(),
            };
        }
        // `powders = [...]` below a [[powders]] header belongs to that entry (TOML): the same mix.
        if let Some(list) = at.as_ref().and_then(|(_, l)| l.key.split_once('.').filter(|(t, k)| t == k).map(|(t, _)| t)) {
            if let Some(form) = list_form(list).filter(|_| message.contains("unknown field")) {
                hint = format!(
                    "`{list} = [...]` below a [[{list}]] header belongs to that table entry: give every entry of `{list}` in \
                     one form: one list above the first [table] header, {form}, or [[{list}]] tables alone"
                );
            }
        }
        // [defaults] is read as the model's parameters, whose `pressure` is refused there
        // (the `pressures` list sets it): do not offer it.
        if message.contains("unknown field") && at.as_ref().is_some_and(|(_, l)| l.key.starts_with("defaults.")) {
            message = message.replace(", `pressure`", "");
        }
        SpecError { file: self.file.to_path_buf(), at: at.map(|(_, l)| l), message, hint }
    }
}

/// An example of the list `key` (`powders`, `cases` or `pressures`) with a built-in name and a
/// custom entry; `None` for other keys.
fn list_form(key: &str) -> Option<&'static str> {
    match key {
        "powders" => Some("powders = [\"fine\", { name = \"...\", classes = [[lx, ly, lz], ...] }]"),
        "cases" => Some("cases = [\"I\", { name = \"...\", theta_x = ..., theta_y = ..., theta_z = ... }]"),
        "pressures" => Some("pressures = [\"std\", { name = \"...\", p = [px, py, pz] }]"),
        _ => None,
    }
}

/// The first line (1-based) where top-level `key` is given, and how: `key = ...` above every
/// table header, or a table header `[key]` or `[[key]]` (as written).
fn first_given(text: &str, key: &str) -> Option<(usize, String)> {
    let mut in_table = false;
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with('[') && !t.contains('=') {
            in_table = true;
            let name = t.split('#').next().unwrap_or("").trim().trim_start_matches('[').trim_end_matches(']').trim();
            if name == key {
                return Some((i + 1, format!("the table header {}", t.split('#').next().unwrap_or("").trim())));
            }
        } else if !in_table && t.strip_prefix(key).is_some_and(|rest| rest.trim_start().starts_with('=')) {
            return Some((i + 1, format!("`{key} = ...`")));
        }
    }
    None
}

/// The form of a custom entry of `powders`, `cases` or `pressures`, for a field missing in
/// one (`key` as located, e.g. `powders.name`); `None` elsewhere.
fn entry_form(key: &str) -> Option<&'static str> {
    match key.split('.').next()? {
        _ if !key.contains('.') => None,
        "powders" => Some("a custom powder is { name = \"...\", classes = [[lx, ly, lz], ...] }"),
        "cases" => {
            Some("a custom case is { name = \"...\", theta_x = ..., theta_y = ..., theta_z = ... } (missing angles are 0)")
        }
        "pressures" => Some("a custom pressure is { name = \"...\", p = [px, py, pz] }"),
        _ => None,
    }
}

/// The top-level key that an "unknown field" error at `key` (`table.k`, of a `[table]` header:
/// `[defaults]`, `[spheres]` or `[analysis]`) names, if it is one.
fn top_level_key_in_table<'k>(message: &str, key: &'k str) -> Option<&'k str> {
    const TOP: [&str; 7] = ["name", "seed", "replicas", "powders", "shape", "cases", "pressures"];
    let (table, k) = key.split_once('.')?;
    let header = ["defaults", "spheres", "analysis"].contains(&table);
    (message.contains("unknown field") && header && TOP.contains(&k)).then_some(k)
}

impl SweepSpec {
    /// Warnings for entries with other names but the same values as an earlier one (a custom
    /// pressure equal to `press`, a custom case equal to `I`, two powders with the same
    /// classes): allowed, since their realizations get their own seeds, but they repeat work
    /// that more replicas of one entry would do, and the paper's tables match by name only.
    /// Each is at the later entry, the one that repeats the values.
    pub fn same_values(&self) -> Vec<SpecWarning> {
        fn pairs<T>(
            items: &[T],
            offsets: &[usize],
            same: impl Fn(&T, &T) -> bool,
            name: impl Fn(&T) -> &str,
            what: &str,
        ) -> Vec<(usize, String)> {
            let mut out = Vec::new();
            for (k, b) in items.iter().enumerate() {
                if let Some(a) = items[..k].iter().find(|a| same(a, b)) {
                    out.push((
                        offsets[k],
                        format!(
                            "{what} '{}' has the same values as '{}': their groups differ only in their seeds (more replicas of one do the same)",
                            name(b),
                            name(a)
                        ),
                    ));
                }
            }
            out
        }
        let o = &self.offsets;
        let mut out = pairs(&self.powders, &o.powders, |a, b| a.classes == b.classes, |p| &p.name, "powder");
        out.extend(pairs(&self.cases, &o.cases, |a, b| a.ranges == b.ranges, |c| &c.name, "case"));
        out.extend(pairs(&self.pressures, &o.pressures, |a, b| a.p == b.p, |p| &p.name, "pressure"));
        out.into_iter().map(|(at, w)| self.warning_at(at, w)).collect()
    }

    /// A warning at a byte offset of the file (an entry's, from [`Offsets`]).
    pub fn warning_at(&self, offset: usize, message: String) -> SpecWarning {
        SpecWarning { file: self.file.clone(), at: Some(locate(&self.text, offset)), message }
    }

    /// Where the file sets the model parameter `key`: in `[sweep]`, which every realization
    /// takes it from when it is there, else in `[defaults]`; `None` when it is the built-in
    /// default.
    pub fn param_at(&self, key: &str) -> Option<Location> {
        ["sweep", "defaults"].iter().find_map(|t| find_key(&self.text, Some(t), key))
    }

    /// Whether the file sets the model parameter `key` itself, in `[defaults]` or `[sweep]`.
    pub fn sets(&self, key: &str) -> bool {
        defaults_set(&self.text, key) || self.axes.iter().any(|a| a.key == key)
    }
}

/// `" (did you mean 'fine'?)"` when `name` is one of `names` but for its case, else nothing.
pub(crate) fn same_but_case<'a>(name: &str, mut names: impl Iterator<Item = &'a str>) -> String {
    names.find(|b| b.eq_ignore_ascii_case(name)).map_or(String::new(), |b| format!(" (did you mean '{b}'?)"))
}

/// Whether a sweep file's text sets the model parameter `key` in `[defaults]`.
fn defaults_set(text: &str, key: &str) -> bool {
    text.parse::<toml::Table>()
        .ok()
        .is_some_and(|t| t.get("defaults").and_then(toml::Value::as_table).is_some_and(|d| d.contains_key(key)))
}

/// A warning for parameters whose voxels are not the paper's size when the user left `N` at
/// its default (`how`: how to set it, `voxels = ` or `--voxels `): `N = 256` whatever the
/// domain, so a larger `L` gets coarser voxels and, unless `d_min` is set, a larger `d_min`.
pub fn default_voxels_warning(p: &ModelParams, how: &str) -> Option<String> {
    let ratio = p.voxel_size_in_papers();
    if (ratio - 1.0).abs() < 1e-9 {
        return None;
    }
    let keep = (256.0 * p.domain).round().clamp(2.0, 4096.0);
    let d_min = if p.d_min.is_none() { format!(", and d_min = 2 L / N = {} with them", p.d_min()) } else { String::new() };
    Some(format!(
        "domain = {} with the default voxels = {} (R11): voxels {ratio:.3} times the paper's side (L / N against \
         1/256){d_min}; give {how}{keep} to keep the paper's voxels (or {how}{} to keep these without this warning)",
        p.domain, p.voxels, p.voxels
    ))
}

/// The memory per realization above which [`voxel_memory_warning`] warns (2 GiB).
const VOXEL_MEMORY_WARNING: f64 = 2.0 * (1u64 << 30) as f64;

/// A warning for a voxel grid whose memory alone passes 2 GiB per realization: the bit grid
/// of `N³ / 8` bytes (measured: 140 MiB peak for a whole bimodal1 realization at `N = 1024`),
/// and with `image` (`voxel_image`) `N³` bytes more (1.19 GB at `N = 1024`). `per` names what
/// holds one at a time (a realization, or each of `run`'s threads).
pub fn voxel_memory_warning(voxels: u32, image: bool, per: &str) -> Option<String> {
    let cells = f64::from(voxels).powi(3);
    let bytes = cells / 8.0 + if image { cells } else { 0.0 };
    (bytes > VOXEL_MEMORY_WARNING).then(|| {
        let gib = |b: f64| b / (1u64 << 30) as f64;
        let image = if image {
            format!(" and the voxel image {:.0} GiB ({:.0} GiB in all)", gib(cells), gib(bytes))
        } else {
            String::new()
        };
        format!(
            "voxels = {voxels}: the voxel grid takes {:.1} GiB{image} {per} (R11: N³ voxels; memory grows as N³)",
            gib(cells / 8.0)
        )
    })
}

/// Resolves a list of named entries, rejecting unknown names, bad names and duplicates.
fn named<R, T>(
    ctx: &Ctx,
    list: &Spanned<Vec<Spanned<Entry<R>>>>,
    what: &str,
    resolve: impl Fn(&Entry<R>) -> Result<T, (String, String)>,
    name_of: impl Fn(&T) -> &String,
    builtins: &[&str],
) -> Result<Vec<T>, SpecError> {
    if list.get_ref().is_empty() {
        return Err(ctx.at(list.span().start, format!("the list of {what}s is empty"), "give at least one"));
    }
    let mut out: Vec<T> = Vec::new();
    for entry in list.get_ref() {
        let at = entry.span().start;
        let item = resolve(entry.get_ref()).map_err(|(m, h)| ctx.at(at, m, &h))?;
        let name = name_of(&item);
        check_name(name, false).map_err(|why| ctx.at(at, format!("invalid {what} name '{name}': {why}"), NAME_HINT))?;
        if matches!(entry.get_ref(), Entry::Custom(_)) && builtins.iter().any(|b| b.eq_ignore_ascii_case(name)) {
            return Err(ctx.at(at, format!("custom {what} named '{name}', a built-in name"), "give the custom one another name"));
        }
        if let Some(o) = out.iter().find(|o| name_of(o).eq_ignore_ascii_case(name)) {
            let message = if name_of(o) == name {
                format!("{what} '{name}' is listed twice")
            } else {
                format!("{what} '{name}' and '{}' differ only in case", name_of(o))
            };
            return Err(ctx.at(
                at,
                message,
                "list each once (names that differ only in case share a folder on case-insensitive file systems); use replicas for repeats",
            ));
        }
        out.push(item);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The voxel memory warning starts above 2 GiB per realization: the bit grid's `N³/8`
    /// bytes, and `N³` more with the voxel image (a user found `voxels = 4096` accepted in
    /// silence: 8 GiB, 72 with the image).
    #[test]
    fn large_voxel_grids_are_warned_of() {
        assert_eq!(voxel_memory_warning(2048, false, "per realization"), None, "1 GiB");
        assert_eq!(voxel_memory_warning(1024, true, "per realization"), None, "1.125 GiB");
        let w = voxel_memory_warning(4096, false, "per realization").unwrap();
        assert!(w.starts_with("voxels = 4096: the voxel grid takes 8.0 GiB per realization (R11"), "{w}");
        let w = voxel_memory_warning(2048, true, "per realization").unwrap();
        assert!(w.contains("1.0 GiB and the voxel image 8 GiB (9 GiB in all) per realization"), "{w}");
    }

    /// Entries with other names and the same values are warned of, each once, naming the
    /// earlier one; distinct entries are not.
    #[test]
    fn entries_with_the_same_values_are_warned_of() {
        let text = "name = 'd'\nseed = 1\nreplicas = 1\n\
                    powders = ['fine', { name = 'f2', classes = [[0.1, 0.1, 0.02]] }, { name = 'f3', classes = [[0.1, 0.1, 0.02]] }]\n\
                    cases = ['I', 'II', { name = 'flat', theta_x = 0.0, theta_y = 0.0, theta_z = 0.0 }]\n\
                    pressures = ['std', 'press', { name = 'p1', p = [1.0, 1.0, 1.0] }, { name = 'p2', p = [1.0, 1.0, 0.5] }]\n";
        let spec = parse(Path::new("t.toml"), text.to_string()).unwrap();
        let warnings = spec.same_values();
        assert_eq!(warnings.len(), 3, "{warnings:#?}");
        // Each at the later entry: its line, and its column in the list.
        let column = |line: usize, entry: &str| text.lines().nth(line - 1).unwrap().find(entry).unwrap() + 1;
        for (w, line, entry, message) in [
            (&warnings[0], 4, "{ name = 'f3'", "powder 'f3' has the same values as 'f2'"),
            (&warnings[1], 5, "{ name = 'flat'", "case 'flat' has the same values as 'I'"),
            (&warnings[2], 6, "{ name = 'p1'", "pressure 'p1' has the same values as 'press'"),
        ] {
            let at = format!("t.toml: line {line}, column {}: ", column(line, entry));
            assert!(w.to_string().starts_with(&format!("{at}{message}")), "{w}");
        }
        // An entry of [[powders]] tables is at its header.
        let tables = "name = 'd'\nseed = 1\nreplicas = 1\ncases = ['I']\n[[powders]]\nname = 'a'\nclasses = [[0.1, 0.1, 0.02]]\n\
                      [[powders]]\nname = 'b'\nclasses = [[0.1, 0.1, 0.02]]\n";
        let warnings = parse(Path::new("t.toml"), tables.to_string()).unwrap().same_values();
        assert_eq!(warnings.len(), 1, "{warnings:#?}");
        assert!(warnings[0].to_string().starts_with("t.toml: line 8, column 1: powder 'b' has the same values as 'a'"));
        let distinct = "name = 'd'\nseed = 1\nreplicas = 1\npowders = ['fine', 'granular']\ncases = ['I', 'II']\n";
        assert!(parse(Path::new("t.toml"), distinct.to_string()).unwrap().same_values().is_empty());
    }

    /// The blocks' `fail_limit` is refused in every spelling of a spheres-only sweep (shape as a
    /// string or a one-item list; in `[defaults]`, inline or as a table, or in `[sweep]`) and
    /// accepted wherever blocks run too (SPEC R17: spheres take `[spheres] fail_limit`).
    #[test]
    fn the_blocks_fail_limit_is_refused_only_without_blocks() {
        let base = "name = 'f'\nseed = 1\nreplicas = 1\npowders = ['fine']\n";
        let set =
            ["[defaults]\nfail_limit = 1000\n", "defaults = { fail_limit = 1000 }\n", "[sweep]\nfail_limit = [1000, 2000]\n"];
        for shape in ["'spheres'", "['spheres']", "'blocks'", "['blocks', 'spheres']", "['spheres', 'blocks']"] {
            let blocks = shape.contains("blocks");
            let cases = if blocks { "cases = ['I']\n" } else { "" };
            for tail in set {
                let text = format!("{base}shape = {shape}\n{cases}{tail}");
                let parsed = parse(Path::new("t.toml"), text.clone());
                match parsed {
                    Ok(_) => assert!(blocks, "{text}: accepted without blocks"),
                    Err(e) => {
                        assert!(!blocks, "{text}: {e}");
                        assert!(e.message.contains("is the blocks' F, and this sweep has only spheres"), "{text}: {e}");
                    }
                }
            }
        }
    }
}
