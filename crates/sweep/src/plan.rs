//! Expansion of a sweep file into realizations: powders × shapes (blocks × cases, then
//! spheres without cases) × pressures × swept parameters × replicas, in that order (file
//! order within each). A sphere realization's id has `sph` where a block's has its case
//! (`fine-sph-press-r01`), and its case column is `-`.
//!
//! Identity, not position: a realization's id is `<powder>-<case>-<pressure>-r<NN>`, with a
//! 6-hex-digit hash of the swept values before the replica when `[sweep]` has keys
//! (`fine-I-std-3fa2c1-r01`; 12 digits for combinations whose 6 digits collide, see
//! [`combo_suffixes`]), and its seed is the first 8 bytes of
//! `blake3("sweep seed v1", master seed, id)`. Adding a powder, a case or a replica leaves
//! every other id and seed unchanged. The parameter hash covers the resolved [`RunSpec`],
//! the seed, [`MODEL_VERSION`] and the resolved analysis outputs ([`AnalysisOutputs`]): it
//! tells a finished result from a stale one.

use crate::analyses::AnalysisOutputs;
use crate::spec::{with_value, Shape, SpecError, SpecWarning, SweepSpec, SPHERE_ID_PART};
use packing_core::spheres::{DiameterRule, SphereSpec, SPHERE_MODEL_VERSION};
use packing_core::{Case, ParamError, RunSpec, MODEL_VERSION};

const HINT: &str = "every combination must be a valid model run (SPEC ranges); change the value or drop the combination";

/// The most realizations one sweep file may plan.
pub const MAX_REALIZATIONS: usize = 1_000_000;

/// One realization of a sweep.
#[derive(Debug, Clone)]
pub struct Realization {
    /// Stable readable id, also the folder name.
    pub id: String,
    /// The id without the replica: every realization of one group is averaged together.
    pub group: String,
    /// Powder name.
    pub powder: String,
    /// Filler shape.
    pub shape: Shape,
    /// Case name ([`NO_CASE`] for spheres).
    pub case: String,
    /// Pressure setting name.
    pub pressure: String,
    /// The swept parameters' values, in [`Plan::axis_keys`] order, as written in TOML.
    pub axes: Vec<String>,
    /// 1-based replica number.
    pub replica: u32,
    /// The seed.
    pub seed: u64,
    /// What runs. For spheres, `spec.case` is the aligned case I (unused) and
    /// `spec.params.fail_limit` is the spheres' `F` ([`Realization::sphere_spec`]).
    pub spec: RunSpec,
    /// Spheres only: how the size is rounded from its draw (`[spheres] diameter`).
    pub diameter: DiameterRule,
    /// The analysis files it writes, and their settings.
    pub analysis: AnalysisOutputs,
    /// Hash of the resolved parameters, seed, model version and analysis outputs (16 hex digits).
    pub params_hash: String,
}

/// A sphere realization's spec: the spheres' `F` is `params.fail_limit`.
fn sphere_spec(params: &packing_core::ModelParams, powder: &packing_core::Powder, diameter: DiameterRule) -> SphereSpec {
    SphereSpec { params: params.clone(), powder: powder.clone(), fail_limit: params.fail_limit, diameter }
}

/// The case column of a sphere realization: cases do not apply to spheres.
pub const NO_CASE: &str = "-";

impl Realization {
    /// What a sphere realization runs (its `F` is `spec.params.fail_limit`).
    pub fn sphere_spec(&self) -> SphereSpec {
        sphere_spec(&self.spec.params, &self.spec.powder, self.diameter)
    }

    /// The model version its shape runs: [`MODEL_VERSION`] or [`SPHERE_MODEL_VERSION`].
    pub fn model_version(&self) -> &'static str {
        match self.shape {
            Shape::Blocks => MODEL_VERSION,
            Shape::Spheres => SPHERE_MODEL_VERSION,
        }
    }

    /// The parameter hash: see [`params_hash`] and [`sphere_params_hash`].
    fn hash(&self) -> String {
        match self.shape {
            Shape::Blocks => params_hash(&self.spec, &self.analysis, self.seed),
            Shape::Spheres => sphere_params_hash(&self.sphere_spec(), &self.analysis, self.seed),
        }
    }
}

/// All realizations of a sweep, in plan order.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The sweep's name.
    pub name: String,
    /// The swept parameter names (sorted).
    pub axis_keys: Vec<String>,
    /// The realizations.
    pub realizations: Vec<Realization>,
}

impl Plan {
    /// Expands a sweep and validates every realization's parameters (SPEC's ranges) before
    /// anything runs.
    pub fn new(s: &SweepSpec) -> Result<Plan, SpecError> {
        // Counted before anything is expanded: the swept combinations alone can be too many.
        let per_powder = s.shapes.iter().map(|&shape| if shape == Shape::Blocks { s.cases.len() } else { 1 }).sum::<usize>();
        let planned = [s.powders.len(), per_powder, s.pressures.len(), s.replicas as usize]
            .into_iter()
            .chain(s.axes.iter().map(|a| a.values.len()))
            .try_fold(1usize, |acc, k| acc.checked_mul(k))
            .unwrap_or(usize::MAX);
        if planned > MAX_REALIZATIONS {
            return Err(SpecError {
                file: s.file.clone(),
                at: crate::location::find_key(&s.text, None, "replicas"),
                message: format!(
                    "this sweep plans {} realizations (powders × cases × pressures × [sweep] values × replicas), more than {MAX_REALIZATIONS}",
                    if planned == usize::MAX { "too many".to_string() } else { planned.to_string() }
                ),
                hint: "split it into several sweep files, or use fewer replicas or swept values".into(),
            });
        }
        let combos = axis_combinations(s);
        let suffixes = if s.axes.is_empty() { Vec::new() } else { combo_suffixes(s, &combos) };
        let aligned = Case::builtin("I").expect("case I is built in");
        let mut realizations = Vec::new();
        for (pi, powder) in s.powders.iter().enumerate() {
            // (shape, case index, case) in plan order: blocks × cases, then spheres (no case).
            let mut slots: Vec<(Shape, Option<usize>, &Case)> = Vec::new();
            for &shape in &s.shapes {
                match shape {
                    Shape::Blocks => slots.extend(s.cases.iter().enumerate().map(|(ci, c)| (shape, Some(ci), c))),
                    Shape::Spheres => slots.push((shape, None, &aligned)),
                }
            }
            for &(shape, ci, case) in &slots {
                let (case_name, id_part) = match ci {
                    Some(_) => (case.name.clone(), case.name.clone()),
                    None => (NO_CASE.to_string(), SPHERE_ID_PART.to_string()),
                };
                for (qi, pressure) in s.pressures.iter().enumerate() {
                    for (ki, combo) in combos.iter().enumerate() {
                        let mut params = s.defaults.clone();
                        for (axis, value) in s.axes.iter().zip(combo) {
                            params = with_value(&params, &axis.key, value).map_err(|e| error(s, &e))?;
                        }
                        params.pressure = pressure.p;
                        if shape == Shape::Spheres {
                            params.fail_limit = s.sphere_fail_limit;
                        }
                        let checked = match shape {
                            Shape::Blocks => params.validate(powder, case),
                            Shape::Spheres => sphere_spec(&params, powder, s.sphere_diameter).validate(),
                        };
                        checked.map_err(|e| {
                            // The group, and the swept values that make it (its id has only a hash).
                            let swept: Vec<String> =
                                s.axes.iter().zip(combo).map(|(a, v)| format!("{} = {}", a.key, display_value(v))).collect();
                            let with = if swept.is_empty() { String::new() } else { format!(" ({})", swept.join(", ")) };
                            let message = format!("{}-{id_part}-{}{with}: {e}", powder.name, pressure.name);
                            let offset = match &e {
                                ParamError::Class { .. } | ParamError::EmptyPowder(_) => Some(s.offsets.powders[pi]),
                                ParamError::Invalid { name, .. } if name.starts_with("theta_") => {
                                    ci.map(|ci| s.offsets.cases[ci])
                                }
                                ParamError::Invalid { name: "pressure", .. } => Some(s.offsets.pressures[qi]),
                                ParamError::Invalid { .. } => None,
                            };
                            match offset {
                                Some(o) => s.error_at(o, message, HINT),
                                None => error(s, &message),
                            }
                        })?;
                        check_analysis(s, &params, powder)?;
                        let analysis = match shape {
                            Shape::Blocks => s.analysis.resolve(powder),
                            Shape::Spheres => s.analysis.resolve_spheres(),
                        };
                        let spec = RunSpec { params, powder: powder.clone(), case: case.clone() };
                        let axes: Vec<String> = combo.iter().map(display_value).collect();
                        let mut group = format!("{}-{id_part}-{}", powder.name, pressure.name);
                        if let Some(suffix) = suffixes.get(ki) {
                            group = format!("{group}-{suffix}");
                        }
                        for replica in 1..=s.replicas {
                            let id = format!("{group}-r{replica:02}");
                            let seed = seed_of(s.seed, &id);
                            let mut r = Realization {
                                id,
                                group: group.clone(),
                                shape,
                                powder: powder.name.clone(),
                                case: case_name.clone(),
                                pressure: pressure.name.clone(),
                                axes: axes.clone(),
                                replica,
                                seed,
                                spec: spec.clone(),
                                diameter: s.sphere_diameter,
                                analysis,
                                params_hash: String::new(),
                            };
                            r.params_hash = r.hash();
                            realizations.push(r);
                        }
                    }
                }
            }
        }
        let mut ids: Vec<&str> = realizations.iter().map(|r| r.id.as_str()).collect();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(error(s, &format!("two realizations have the id {}", w[0])));
        }
        Ok(Plan { name: s.name.clone(), axis_keys: s.axes.iter().map(|a| a.key.clone()).collect(), realizations })
    }

    /// The realizations of shard `k` of `n` (1-based; round robin in plan order).
    pub fn shard(&self, k: usize, n: usize) -> Vec<&Realization> {
        self.realizations.iter().enumerate().filter(|(i, _)| i % n == k - 1).map(|(_, r)| r).collect()
    }
}

/// Lengths of the id part of a `[sweep]` combination, in hex digits: the first at which no
/// other combination shares it.
const SUFFIX_LENGTHS: [usize; 3] = [6, 12, 64];

/// The id part of each `[sweep]` combination: the first 6 hex digits of
/// `blake3("key=value;" for each swept key)`, or 12 (64 if need be) for the combinations whose
/// 6 digits another combination of the sweep shares (a sweep of 1,000 combinations has such a
/// pair with a chance of about 3%, one of 5,000 about 50%). A combination's part changes only
/// when a value added to the sweep shares its digits, or when the combination it shared them
/// with is removed: then it runs again under the other id.
fn combo_suffixes(s: &SweepSpec, combos: &[Vec<toml::Value>]) -> Vec<String> {
    let hashes: Vec<String> = combos
        .iter()
        .map(|combo| {
            let canon: String = s.axes.iter().zip(combo).map(|(a, v)| format!("{}={v};", a.key)).collect();
            blake3::hash(canon.as_bytes()).to_hex().to_string()
        })
        .collect();
    let mut shared: Vec<std::collections::HashMap<&str, usize>> = vec![Default::default(); SUFFIX_LENGTHS.len()];
    for h in &hashes {
        for (count, &len) in shared.iter_mut().zip(&SUFFIX_LENGTHS) {
            *count.entry(&h[..len]).or_default() += 1;
        }
    }
    hashes
        .iter()
        .map(|h| {
            let len = SUFFIX_LENGTHS.iter().zip(&shared).find(|(&len, count)| count[&h[..len]] == 1).map_or(64, |(&len, _)| len);
            h[..len].to_string()
        })
        .collect()
}

fn error(s: &SweepSpec, message: &str) -> SpecError {
    // A parameter error names the parameter: point at it in [defaults] or [sweep].
    let key = message.split("invalid ").nth(1).and_then(|r| r.split([' ', '=']).next()).unwrap_or("");
    let at = s.param_at(key);
    SpecError { file: s.file.clone(), at, message: message.to_string(), hint: HINT.into() }
}

/// Checks the `[analysis]` table against one realization's domain and powder.
fn check_analysis(s: &SweepSpec, params: &packing_core::ModelParams, powder: &packing_core::Powder) -> Result<(), SpecError> {
    s.analysis.validate(params.domain).map_err(|(key, m)| {
        s.error_at_key("analysis", key, m, "0 < Δr <= r_max <= L/2 and Γ > 0; remove the key for the paper's value")
    })?;
    s.analysis.check_class(powder).map_err(|m| {
        s.error_at_key(
            "analysis",
            "correlation_class",
            m,
            "give a class index every powder has, \"all\", or \"paper\" (class 0 for bimodal1, else all)",
        )
    })?;
    s.analysis
        .check_image(powder)
        .map_err(|m| s.error_at_key("analysis", "voxel_image", m, "remove voxel_image for powders of so many classes"))
}

/// Every combination of the swept values (one empty combination without axes).
fn axis_combinations(s: &SweepSpec) -> Vec<Vec<toml::Value>> {
    let mut combos = vec![Vec::new()];
    for axis in &s.axes {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                axis.values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push(v.clone());
                    c
                })
            })
            .collect();
    }
    combos
}

/// A swept value as written, without the quotes of strings.
fn display_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The seed of a realization: hashed from the master seed and its id, never its position.
pub fn seed_of(master: u64, id: &str) -> u64 {
    let mut h = blake3::Hasher::new();
    h.update(b"sweep seed v1\0");
    h.update(&master.to_le_bytes());
    h.update(id.as_bytes());
    let bytes: [u8; 8] = h.finalize().as_bytes()[..8].try_into().expect("8 bytes");
    u64::from_le_bytes(bytes)
}

/// The parameter hash: resolved spec, seed, model version and analysis outputs.
pub fn params_hash(spec: &RunSpec, analysis: &AnalysisOutputs, seed: u64) -> String {
    hash_of(MODEL_VERSION, seed, &serde_json::to_string(spec).expect("a RunSpec serializes"), analysis)
}

/// The parameter hash of a sphere realization: resolved [`SphereSpec`], seed,
/// [`SPHERE_MODEL_VERSION`] and analysis outputs.
pub fn sphere_params_hash(spec: &SphereSpec, analysis: &AnalysisOutputs, seed: u64) -> String {
    hash_of(SPHERE_MODEL_VERSION, seed, &serde_json::to_string(spec).expect("a SphereSpec serializes"), analysis)
}

/// The hash of both shapes: `version`, the seed, the spec's JSON and the analysis outputs.
fn hash_of(version: &str, seed: u64, spec_json: &str, analysis: &AnalysisOutputs) -> String {
    let mut h = blake3::Hasher::new();
    h.update(version.as_bytes());
    h.update(b"\0");
    h.update(&seed.to_le_bytes());
    h.update(spec_json.as_bytes());
    h.update(b"\0analysis\0");
    h.update(serde_json::to_string(analysis).expect("analysis outputs serialize").as_bytes());
    h.finalize().to_hex()[..16].to_string()
}

/// The warnings of a sweep (`plan` and `run`), each once, in plan order: powders with sides
/// below `2 r`, voxels not of the paper's size by default
/// ([`crate::spec::default_voxels_warning`]), short first steps with a pressure
/// ([`packing_core::ModelParams::short_step`]), voxel grids of more than 2 GiB, then entries with
/// the same values under other names ([`SweepSpec::same_values`]). Each is at the line it is
/// about: the powder's entry, or the key that causes it (`domain`, `initial_step`, `voxels`) in
/// `[sweep]` or `[defaults]`, where the file writes it.
pub fn warnings(spec: &SweepSpec, plan: &Plan) -> Vec<SpecWarning> {
    /// What a warning is about: an entry (its byte offset) or a model parameter's key.
    enum About {
        Entry(Option<usize>),
        Param(&'static str),
    }
    let mut warned = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    let voxels_set = spec.sets("voxels");
    let swept = if spec.axes.iter().any(|a| a.key == "domain") {
        " (a [sweep] of domain takes every voxels value with every domain: give each domain its own sweep file)"
    } else {
        ""
    };
    for r in &plan.realizations {
        let params = &r.spec.params;
        let mut ws = Vec::new();
        if r.shape == Shape::Blocks {
            // At the class's entry in a custom powder, else at the powder's.
            let index = spec.powders.iter().position(|p| p.name == r.powder);
            let at = |class: usize| {
                let i = index?;
                Some(spec.offsets.classes[i].get(class).copied().unwrap_or(spec.offsets.powders[i]))
            };
            ws.extend(params.size_warnings(&r.spec.powder).into_iter().map(|(class, w)| (w, About::Entry(at(class)))));
        }
        let voxels = crate::spec::default_voxels_warning(params, "voxels = ").filter(|_| !voxels_set);
        ws.extend(voxels.map(|w| (w + swept, About::Param("domain"))));
        ws.extend(params.short_step().map(|w| (w, About::Param("initial_step"))));
        let per = "per realization, one for each of `run`'s threads (--threads)";
        let memory = crate::spec::voxel_memory_warning(params.voxels, r.analysis.voxel_image.is_some(), per);
        ws.extend(memory.map(|w| (w, About::Param("voxels"))));
        // Located once each, when new: a plan can have a million realizations.
        for (w, about) in ws {
            if warned.insert(w.clone()) {
                out.push(match about {
                    About::Entry(Some(offset)) => spec.warning_at(offset, w),
                    About::Entry(None) => SpecWarning { file: spec.file.clone(), at: None, message: w },
                    About::Param(key) => SpecWarning { file: spec.file.clone(), at: spec.param_at(key), message: w },
                });
            }
        }
    }
    out.extend(spec.same_values());
    out
}

/// Prints [`warnings`] to stderr, one line each: `warning: <file>: line N, column M: ...`.
pub fn warn(spec: &SweepSpec, plan: &Plan) {
    for w in warnings(spec, plan) {
        eprintln!("warning: {w}");
    }
}

/// Reads a sweep file and expands it; nothing is valid unless all of it is.
pub fn load(file: &std::path::Path) -> Result<(SweepSpec, Plan), SpecError> {
    let spec = crate::spec::load(file)?;
    let plan = Plan::new(&spec)?;
    Ok((spec, plan))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn plan(text: &str) -> Plan {
        Plan::new(&crate::spec::parse(Path::new("t.toml"), text.to_string()).unwrap()).unwrap()
    }

    #[test]
    fn seeds_follow_identity_not_position() {
        let a = plan("name='a'\nseed=1\nreplicas=2\npowders=['fine']\ncases=['I']\n");
        let b = plan("name='a'\nseed=1\nreplicas=3\npowders=['granular','fine']\ncases=['II','I']\npressures=['press','std']\n");
        assert_eq!(a.realizations.len(), 2);
        assert_eq!(b.realizations.len(), 24);
        for r in &a.realizations {
            let same = b.realizations.iter().find(|x| x.id == r.id).unwrap();
            assert_eq!((same.seed, &same.params_hash), (r.seed, &r.params_hash));
        }
        assert_eq!(a.realizations[0].id, "fine-I-std-r01");
        assert_ne!(a.realizations[0].seed, a.realizations[1].seed);
        let c = plan("name='a'\nseed=2\nreplicas=2\npowders=['fine']\ncases=['I']\n");
        assert_ne!(c.realizations[0].seed, a.realizations[0].seed);
    }

    /// The parameter hash covers the model version of each shape (so that results of another
    /// model are stale), besides the seed, the spec and the analysis outputs.
    #[test]
    fn the_parameter_hash_covers_the_model_version() {
        let p = plan("name='a'\nseed=1\nreplicas=1\nshape=['blocks','spheres']\npowders=['fine']\ncases=['I']\n");
        let (b, s) = (&p.realizations[0], &p.realizations[1]);
        let json = |r: &Realization| match r.shape {
            Shape::Blocks => serde_json::to_string(&r.spec).unwrap(),
            Shape::Spheres => serde_json::to_string(&r.sphere_spec()).unwrap(),
        };
        for (r, version) in [(b, MODEL_VERSION), (s, SPHERE_MODEL_VERSION)] {
            assert_eq!(r.params_hash, hash_of(version, r.seed, &json(r), &r.analysis), "{}", r.id);
            assert_ne!(r.params_hash, hash_of("another model", r.seed, &json(r), &r.analysis));
            assert_ne!(r.params_hash, hash_of(version, r.seed + 1, &json(r), &r.analysis));
        }
    }

    #[test]
    fn swept_axes_add_a_hash_and_set_the_parameter() {
        let p = plan("name='a'\nseed=1\nreplicas=1\npowders=['fine']\ncases=['I']\n[sweep]\nfail_limit=[500, 1000]\n");
        assert_eq!(p.realizations.len(), 2);
        let r = &p.realizations[1];
        assert!(r.id.starts_with("fine-I-std-") && r.id.ends_with("-r01") && r.id.len() == "fine-I-std-123456-r01".len());
        assert_eq!(r.spec.params.fail_limit, 1000);
        assert_eq!(r.axes, vec!["1000".to_string()]);
        assert_ne!(p.realizations[0].group, r.group);
    }

    /// `fail_limit = 2730` and `3812` share their 6 hex digits (`5099b1`, found by search): both
    /// get 12, the others of the sweep keep 6, and a sweep without the pair is unchanged.
    #[test]
    fn colliding_combinations_get_longer_ids() {
        let sweep = |values: &str| {
            plan(&format!("name='a'\nseed=1\nreplicas=1\npowders=['fine']\ncases=['I']\n[sweep]\nfail_limit=[{values}]\n"))
        };
        let p = sweep("500, 2730, 1000, 3812");
        let ids: Vec<&str> = p.realizations.iter().map(|r| r.id.as_str()).collect();
        let short = "fine-I-std-123456-r01".len();
        let lengths: Vec<usize> = ids.iter().map(|id| id.len()).collect();
        assert_eq!(lengths, [short, short + 6, short, short + 6], "{ids:?}");
        assert_eq!(&ids[1][11..17], &ids[3][11..17], "{ids:?}: the pair shares 6 digits");
        assert_ne!(ids[1], ids[3]);
        let without = sweep("500, 1000, 3812");
        assert_eq!(without.realizations[0].id, ids[0]);
        assert_eq!(without.realizations[1].id, ids[2]);
        assert_eq!(without.realizations[2].id.len(), short);
        assert_eq!(&without.realizations[2].id[..17], &ids[3][..17]);
    }

    #[test]
    fn spheres_have_no_cases_and_their_own_fail_limit() {
        let p = plan("name='a'\nseed=1\nreplicas=1\nshape=['blocks','spheres']\npowders=['fine']\ncases=['I','II']\n[defaults]\nfail_limit=500\n");
        let ids: Vec<&str> = p.realizations.iter().map(|r| r.id.as_str()).collect();
        assert_eq!(ids, ["fine-I-std-r01", "fine-II-std-r01", "fine-sph-std-r01"]);
        let s = &p.realizations[2];
        assert_eq!((s.shape, s.case.as_str()), (Shape::Spheres, NO_CASE));
        assert_eq!(s.sphere_spec().fail_limit, packing_core::spheres::SPHERE_FAIL_LIMIT);
        assert_eq!(p.realizations[0].spec.params.fail_limit, 500);
        assert!(!s.analysis.correlation && !s.analysis.orientation && s.analysis.rdf);
        // Blocks' seeds and hashes do not depend on whether spheres are planned too.
        let b = plan("name='a'\nseed=1\nreplicas=1\npowders=['fine']\ncases=['I','II']\n[defaults]\nfail_limit=500\n");
        assert_eq!(
            (b.realizations[0].seed, &b.realizations[0].params_hash),
            (p.realizations[0].seed, &p.realizations[0].params_hash)
        );
        let own = plan("name='a'\nseed=1\nreplicas=1\nshape='spheres'\npowders=['fine']\n[spheres]\nfail_limit=900\n");
        assert_eq!(own.realizations[0].sphere_spec().fail_limit, 900);
        assert_eq!(own.realizations[0].seed, s.seed);
        assert_ne!(own.realizations[0].params_hash, s.params_hash);
    }

    /// `[spheres] diameter`: `floor` is the default and leaves the hash as it was (results of
    /// earlier versions stay done); `round` reaches the spec and changes the hash, not the seed.
    #[test]
    fn the_diameter_rule_enters_the_hash_only_when_round() {
        use packing_core::spheres::DiameterRule;
        let base = "name='a'\nseed=1\nreplicas=1\nshape='spheres'\npowders=['fine']\n";
        let none = plan(base);
        let floor = plan(&format!("{base}[spheres]\ndiameter='floor'\n"));
        let round = plan(&format!("{base}[spheres]\ndiameter='round'\n"));
        let (n, f, r) = (&none.realizations[0], &floor.realizations[0], &round.realizations[0]);
        assert_eq!((n.diameter, f.diameter, r.diameter), (DiameterRule::Floor, DiameterRule::Floor, DiameterRule::Round));
        assert_eq!(n.params_hash, f.params_hash);
        assert_ne!(n.params_hash, r.params_hash);
        assert_eq!(n.seed, r.seed);
        assert_eq!(r.sphere_spec().diameter, DiameterRule::Round);
        assert_eq!(r.sphere_spec().fail_limit, packing_core::spheres::SPHERE_FAIL_LIMIT);
        let json = |r: &Realization| serde_json::to_string(&r.sphere_spec()).unwrap();
        assert!(!json(n).contains("diameter") && json(r).contains("\"diameter\":\"round\""), "{}", json(r));
    }

    /// Each warning names the line it is about, once: a custom powder's class for its sizes (in
    /// a list or a [[powders]] table, its classes on one line or several), and the key that
    /// causes the others, where the file sets it
    /// (`[defaults]`, inline or as a table, or `[sweep]`, which every realization takes first).
    #[test]
    fn warnings_name_the_line_they_are_about() {
        let printed = |text: &str| {
            let spec = crate::spec::parse(Path::new("t.toml"), text.to_string()).unwrap();
            let plan = Plan::new(&spec).unwrap();
            warnings(&spec, &plan).iter().map(ToString::to_string).collect::<Vec<_>>()
        };
        let base = "name = 'w'\nseed = 1\nreplicas = 2\ncases = ['I', 'II']\npressures = ['std', 'press']\n";
        let ws = printed(&format!(
            "{base}powders = [\n  'fine',\n  {{ name = 'flake', classes = [\n    [0.2, 0.2, 0.12],\n    [0.2, 0.2, 0.01],\n  ] }},\n]\n\
             [defaults]\ndomain = 2.0\ninitial_step = 0.0001\n"
        ));
        let expected = [
            "t.toml: line 14, column 1: domain = 2 with the default voxels = 256",
            "t.toml: line 15, column 1: initial_step = 0.0001: first moves",
            "t.toml: line 10, column 5: powder 'flake' class 1: mean side lz = 0.01 is below",
        ];
        assert_eq!(ws.len(), expected.len(), "{ws:#?}");
        for (w, e) in ws.iter().zip(expected) {
            assert!(w.starts_with(e), "{w}\n expected: {e}");
        }
        let ws = printed(&format!(
            "{base}defaults = {{ initial_step = 0.00001, voxels = 4096 }}\n\
             [[powders]]\nname = 'flake'\nclasses = [[0.2, 0.2, 0.01]]\n[sweep]\ndomain = [1.0, 2.0]\n"
        ));
        let expected = [
            "t.toml: line 9, column 12: powder 'flake' class 0: mean side lz = 0.01 is below",
            "t.toml: line 6, column 1: voxels = 4096: the voxel grid takes 8.0 GiB",
            "t.toml: line 6, column 1: initial_step = 0.00001: first moves of initial_step · L = 0.00001 ",
            "t.toml: line 6, column 1: initial_step = 0.00001: first moves of initial_step · L = 0.00002 ",
        ];
        assert_eq!(ws.len(), expected.len(), "{ws:#?}");
        for (w, e) in ws.iter().zip(expected) {
            assert!(w.starts_with(e), "{w}\n expected: {e}");
        }
        let ws = printed(&format!("{base}powders = ['fine']\n[defaults]\ndomain = 2.0\n[sweep]\ndomain = [2.0, 3.0]\n"));
        assert_eq!(ws.len(), 2, "{ws:#?}");
        assert!(
            ws[0].starts_with("t.toml: line 10, column 1: domain = 2 with the default voxels")
                && ws[0].ends_with("own sweep file)"),
            "{}",
            ws[0]
        );
        assert!(ws[1].starts_with("t.toml: line 10, column 1: domain = 3 with the default voxels"), "{}", ws[1]);
    }

    #[test]
    fn shards_partition_the_plan() {
        let p = plan("name='a'\nseed=1\nreplicas=5\npowders=['fine']\ncases=['I', 'II']\n");
        let mut ids: Vec<_> = (1..=3).flat_map(|k| p.shard(k, 3)).map(|r| r.id.clone()).collect();
        ids.sort();
        let mut all: Vec<_> = p.realizations.iter().map(|r| r.id.clone()).collect();
        all.sort();
        assert_eq!(ids, all);
    }
}
