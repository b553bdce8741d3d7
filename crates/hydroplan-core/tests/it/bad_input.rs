//! Bad input gets a typed error naming the problem: never a panic.

use crate::common;

use std::path::Path;

use hydroplan_core::{Error, Knots, PlanOptions, PlanRequest, Preset, Progress, plan};

fn run(knots: Knots, payload: f64) -> Result<hydroplan_core::Plan, Error> {
    plan(
        &common::machine(),
        &PlanRequest {
            knots,
            payload_kg: payload,
            options: PlanOptions {
                runs: 1,
                max_evaluations: 50,
                ..PlanOptions::default()
            },
            ..PlanRequest::default()
        },
        &Progress::none(),
    )
}

#[test]
fn unreachable_knot() {
    let mut k = common::example1_xyz();
    k[3] = [15.0, 0.0, 0.0];
    let e = run(Knots::Cartesian(k), 0.0).unwrap_err();
    assert!(matches!(e, Error::Unreachable { knot: 3, .. }), "{e}");
    assert!(e.to_string().contains("knot 3"));
}

#[test]
fn joint_limit() {
    let e = run(Knots::Joint(vec![[0.0, -0.3, -1.9], [0.0, 1.2, -1.0]]), 0.0).unwrap_err();
    assert!(
        matches!(
            e,
            Error::JointLimit {
                knot: 1,
                joint: "boom",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn too_few_knots_and_duplicates() {
    assert!(matches!(
        run(Knots::Cartesian(vec![common::example1_xyz()[0]]), 0.0),
        Err(Error::TooFewKnots { count: 1 })
    ));
    let mut k = common::example1_xyz();
    k[2] = k[1];
    assert!(matches!(
        run(Knots::Cartesian(k), 0.0),
        Err(Error::DuplicateKnot { first: 1, second: 2 })
    ));
}

#[test]
fn nan_and_infinite_numbers() {
    let mut k = common::example1_xyz();
    k[4][1] = f64::NAN;
    assert!(matches!(
        run(Knots::Cartesian(k.clone()), 0.0),
        Err(Error::NotFinite { .. })
    ));
    k[4][1] = f64::INFINITY;
    assert!(matches!(run(Knots::Cartesian(k), 0.0), Err(Error::NotFinite { .. })));
    assert!(matches!(
        run(Knots::Cartesian(common::example1_xyz()), f64::NAN),
        Err(Error::NotFinite { .. })
    ));
}

#[test]
fn negative_payload() {
    assert!(matches!(
        run(Knots::Cartesian(common::example1_xyz()), -1.0),
        Err(Error::NegativePayload { .. })
    ));
}

#[test]
fn payload_the_machine_cannot_lift() {
    let e = run(Knots::Cartesian(common::example1_xyz()), 40_000.0).unwrap_err();
    match &e {
        Error::PayloadTooHeavy {
            pressure_mpa,
            relief_mpa,
            ..
        } => assert!(pressure_mpa > relief_mpa),
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("MPa"));
}

#[test]
fn missing_preset_file() {
    let e = Preset::load(Path::new("/nonexistent/p.toml")).unwrap_err();
    assert!(matches!(e, Error::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/p.toml"));
}

#[test]
fn bad_options() {
    let r = plan(
        &common::machine(),
        &PlanRequest {
            knots: Knots::Cartesian(common::example1_xyz()),
            payload_kg: 0.0,
            options: PlanOptions {
                mu: -1.0,
                ..PlanOptions::default()
            },
            ..PlanRequest::default()
        },
        &Progress::none(),
    );
    assert!(matches!(r, Err(Error::BadOption { name: "mu", .. })));
}

#[test]
fn crossover_asked_of_a_machine_without_crossover_valves() {
    let mut m = common::machine();
    m.hydraulics.crossover = None;
    let req = PlanRequest {
        knots: Knots::Cartesian(common::example1_xyz()),
        payload_kg: 0.0,
        options: PlanOptions {
            crossover: Some(true),
            ..PlanOptions::default()
        },
        ..PlanRequest::default()
    };
    let e = plan(&m, &req, &Progress::none()).unwrap_err();
    assert!(matches!(e, Error::BadOption { name: "crossover", .. }), "{e}");
    assert!(e.to_string().contains("[crossover]"), "{e}");
}
