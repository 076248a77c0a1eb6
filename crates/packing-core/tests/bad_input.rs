//! Bad input (issue 2, "Bad input"): `run` refuses parameters that cannot run with
//! `RunError::Params`, naming the parameter and the value, before doing any work.

mod common;

use common::*;
use packing_core::{run, AngleRanges, Case, ModelParams, ParamError, Powder, RunError, RunSpec, Silent, SizeClass};

fn error_of(spec: &RunSpec) -> ParamError {
    match run(spec, 1, &mut Silent) {
        Err(RunError::Params(e)) => e,
        Err(e) => panic!("expected a parameter error, got {e:?}"),
        Ok(p) => panic!("expected a parameter error, got a packing of {} blocks for {spec:?}", p.blocks.len()),
    }
}

/// `run` fails with `ParamError::Invalid { name, .. }` and a message naming it and the value.
fn assert_invalid(spec: &RunSpec, name: &str, value: &str) {
    let e = error_of(spec);
    match &e {
        ParamError::Invalid { name: n, value: v, .. } => {
            assert_eq!((*n, v.as_str()), (name, value), "{e}");
        }
        other => panic!("expected an invalid {name}, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(msg.contains(name) && msg.contains(value), "message must name {name} and {value}: {msg}");
}

fn with(params: ModelParams) -> RunSpec {
    spec("bimodal1", "I", params)
}

#[test]
fn radius_must_be_positive() {
    for r in [0.0, -0.02] {
        assert_invalid(&with(ModelParams { radius: r, ..ModelParams::default() }), "radius", &r.to_string());
    }
    assert_invalid(&with(ModelParams { radius: f64::NAN, ..ModelParams::default() }), "radius", "NaN");
}

#[test]
fn fail_limit_must_be_at_least_one() {
    assert_invalid(&with(ModelParams { fail_limit: 0, ..ModelParams::default() }), "fail_limit", "0");
}

#[test]
fn angle_half_widths_must_be_finite() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for (axis, ranges) in [
            ("theta_x", AngleRanges { theta_x: bad, ..AngleRanges::default() }),
            ("theta_y", AngleRanges { theta_y: bad, ..AngleRanges::default() }),
            ("theta_z", AngleRanges { theta_z: bad, ..AngleRanges::default() }),
        ] {
            let spec = RunSpec {
                params: ModelParams::default(),
                powder: Powder::builtin("fine").unwrap(),
                case: Case { name: "custom".into(), ranges },
            };
            assert_invalid(&spec, axis, &bad.to_string());
        }
    }
}

#[test]
fn a_block_larger_than_the_domain_is_refused() {
    // A custom class wider than the unit domain, on each axis.
    for axis in 0..3 {
        let mut sides = [0.1, 0.1, 0.1];
        sides[axis] = 1.5;
        let spec = RunSpec {
            params: ModelParams::default(),
            powder: Powder {
                name: "big".into(),
                classes: vec![SizeClass { mean_sides: [0.06, 0.06, 0.04] }, SizeClass { mean_sides: sides }],
            },
            case: Case::builtin("I").unwrap(),
        };
        let e = error_of(&spec);
        assert!(
            matches!(e, ParamError::Class { index: 1, axis: a, value, .. } if a == axis && value == 1.5),
            "class 1 axis {axis}: {e:?}"
        );
        let name = ["lx", "ly", "lz"][axis];
        assert!(e.to_string().contains(name) && e.to_string().contains("1.5"), "message must name {name} = 1.5: {e}");
    }
    // The paper's large blocks (0.2, 0.2, 0.12) in a domain of side 0.15.
    let spec = with(ModelParams { domain: 0.15, ..ModelParams::default() });
    let e = error_of(&spec);
    assert!(matches!(e, ParamError::Class { index: 0, axis: 0, .. }), "domain 0.15: {e:?}");
}

#[test]
fn other_impossible_parameters_are_refused() {
    let d = ModelParams::default;
    assert_invalid(&with(ModelParams { domain: 0.0, ..d() }), "domain", "0");
    assert_invalid(&with(ModelParams { sigma2: -0.3, ..d() }), "sigma2", "-0.3");
    assert_invalid(&with(ModelParams { d_min: Some(0.0), ..d() }), "d_min", "0");
    assert_invalid(&with(ModelParams { voxels: 1, ..d() }), "voxels", "1");
    assert_invalid(&with(ModelParams { initial_step: 0.0, ..d() }), "initial_step", "0");
    let e = error_of(&with(ModelParams { pressure: Some([1.0, 1.5, 1.0]), ..d() }));
    assert!(matches!(e, ParamError::Invalid { name: "pressure", .. }), "{e:?}");
    let e = error_of(&with(ModelParams { pressure: Some([f64::NAN, 1.0, 1.0]), ..d() }));
    assert!(matches!(e, ParamError::Invalid { name: "pressure", .. }), "{e:?}");
    let empty =
        RunSpec { params: d(), powder: Powder { name: "none".into(), classes: vec![] }, case: Case::builtin("I").unwrap() };
    assert!(matches!(error_of(&empty), ParamError::EmptyPowder(_)));
    let negative = RunSpec {
        params: d(),
        powder: Powder { name: "neg".into(), classes: vec![SizeClass { mean_sides: [0.1, -0.1, 0.1] }] },
        case: Case::builtin("I").unwrap(),
    };
    assert!(matches!(error_of(&negative), ParamError::Class { index: 0, axis: 1, .. }));
    let negative_angle = RunSpec {
        params: d(),
        powder: Powder::builtin("fine").unwrap(),
        case: Case { name: "neg".into(), ranges: AngleRanges { theta_z: -0.1, ..AngleRanges::default() } },
    };
    assert!(matches!(error_of(&negative_angle), ParamError::Invalid { name: "theta_z", .. }));
}

#[test]
fn valid_edge_values_run() {
    // F = 1 is the smallest valid limit; p = 0 and p = 1 are valid probabilities.
    let spec = with(ModelParams { fail_limit: 1, pressure: Some([0.0, 1.0, 0.5]), ..ModelParams::default() });
    let p = run(&spec, 3, &mut Silent).expect("F = 1 runs");
    // Each class ends at its first failure: its placements, then one failed trial.
    let placed = p.counts();
    for (c, &t) in p.stats.trials_per_class.iter().enumerate() {
        assert_eq!(t, placed[c] as u64 + 1, "class {c}: {t} trials for {} blocks", placed[c]);
    }
}
