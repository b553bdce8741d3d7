//! The tip-over constraint in the planner (`stability.rs`, the thesis's Sec. 5.2): every reported
//! sample keeps the minimum margin, a payload that tips the machine at rest is a typed error
//! naming the knot, and the option is checked.

use crate::common;

use hydroplan_core::{Error, JointState, Knots, LambdaMethod, PlanOptions, PlanRequest, Progress, plan, validate};

fn min_margin(p: &hydroplan_core::Plan) -> f64 {
    p.samples().iter().map(|s| s.tip_margin).fold(f64::INFINITY, f64::min)
}

#[test]
fn the_margin_holds_at_every_sample_of_a_5000_kg_plan() {
    // Example 1 at 5000 kg. Unconstrained, swinging the load out lowers the margin below what
    // the knots have at rest; a minimum between the two must then bind somewhere, yet be
    // feasible. It must hold at every reported sample, with either converter, and the pumps'
    // limits must still hold.
    let m = common::machine();
    let quick = PlanOptions {
        runs: 1,
        max_evaluations: 150,
        ..PlanOptions::default()
    };
    let free = common::example1(
        5000.0,
        PlanOptions {
            min_tip_margin: None,
            ..quick
        },
    )
    .unwrap();
    let chain = m.chain_with_payload(5000.0);
    let at_rest = free
        .knots_joint
        .iter()
        .map(|q| {
            m.stability.margin_at(
                &chain,
                &JointState {
                    pos: *q,
                    ..JointState::default()
                },
            )
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        min_margin(&free) < at_rest,
        "the motion never lowers the margin: {} vs {at_rest} at rest",
        min_margin(&free)
    );
    let min = min_margin(&free) + 0.25 * (at_rest - min_margin(&free));
    for lambda in [LambdaMethod::Exact, LambdaMethod::OneShot] {
        let p = common::example1(
            5000.0,
            PlanOptions {
                min_tip_margin: Some(min),
                lambda,
                ..quick
            },
        )
        .unwrap();
        assert!(p.samples().len() >= 500);
        for s in p.samples() {
            assert!(
                s.tip_margin >= min - 1e-9,
                "{lambda:?}: margin {} at t = {}, minimum {min}",
                s.tip_margin,
                s.t
            );
            assert!(s.hydraulics.k >= 1.0 - 1e-9 || lambda == LambdaMethod::OneShot);
        }
        if lambda == LambdaMethod::Exact {
            // The exact λ makes the fastest feasible motion: the margin binds, or the pumps do.
            let pumps_bind = p
                .samples()
                .iter()
                .any(|s| s.hydraulics.q_need > 0.0 && s.hydraulics.q_need >= s.hydraulics.q_available * (1.0 - 1e-6));
            assert!(
                (min_margin(&p) - min).abs() < 1e-3 || pumps_bind,
                "neither the margin ({}) nor the pumps bind",
                min_margin(&p)
            );
        }
    }
    // The default minimum, 0.1, at the same payload.
    let p = common::example1(5000.0, quick).unwrap();
    assert!(min_margin(&p) >= 0.1 - 1e-9);
}

#[test]
fn a_payload_that_tips_the_machine_at_rest_names_the_knot_and_the_margin() {
    // On the bundled machine (tipping about the outer shoe edges, 3.17 m apart) the boom
    // cylinders reach their relief before the machine tips at every pose over the side, so this
    // case tips it about the track centrelines, 2.38 m apart (the ISO 10567 rating convention,
    // stability.toml): a knot over the side with the boom level and the stick half out, 6.5 m
    // from the swing axis. 5200 kg is within the cylinders' holding there (5.6 t) but puts the
    // zero-moment point beyond the left track (it tips at 4.7 t), so the margin, computed
    // directly, is negative.
    let mut m = common::machine();
    let (half_l, half_w) = (3.65 / 2.0, 2.38 / 2.0);
    m.stability = hydroplan_core::stability::Stability::new(
        m.stability.undercarriage_mass,
        m.stability.undercarriage_com,
        m.stability.ground_z,
        vec![
            [half_l, -half_w],
            [half_l, half_w],
            [-half_l, half_w],
            [-half_l, -half_w],
        ],
    )
    .unwrap();
    let start = common::TABLE_4_2[0].map(f64::to_radians);
    let knots = Knots::Joint(vec![start, [90f64.to_radians(), 0.0, -1.0]]);
    let req = PlanRequest {
        knots,
        payload_kg: 5200.0,
        options: PlanOptions::default(),
        ..PlanRequest::default()
    };
    let joints = validate(&m, &req).unwrap().joints;
    let chain = m.chain_with_payload(5200.0);
    let margins: Vec<f64> = joints
        .iter()
        .map(|q| {
            m.stability.margin_at(
                &chain,
                &JointState {
                    pos: *q,
                    ..JointState::default()
                },
            )
        })
        .collect();
    // The first knot below the minimum is the one named; with this data it is knot 1, tipped.
    let first = margins.iter().position(|v| *v < 0.1).unwrap();
    let at_rest = margins[first];
    assert_eq!(first, 1, "margins at the knots {margins:?}");
    assert!(at_rest < 0.0);
    match plan(&m, &req, &Progress::none()) {
        Err(Error::TipOver {
            knot,
            margin,
            min_margin,
        }) => {
            assert_eq!(knot, first);
            assert!((margin - at_rest).abs() < 1e-12);
            assert_eq!(min_margin, 0.1);
            let text = Error::TipOver {
                knot,
                margin,
                min_margin,
            }
            .to_string();
            assert!(
                text.contains(&format!("knot {first}"))
                    && text.contains("tips over")
                    && text.contains(&format!("{at_rest:.3}")),
                "{text}"
            );
        }
        other => panic!("expected TipOver, got {other:?}"),
    }
}

#[test]
fn the_minimum_margin_option_is_checked_and_defaults_to_a_tenth() {
    assert_eq!(PlanOptions::default().min_tip_margin, Some(0.1));
    let knots = Knots::Joint(vec![[0.0, 0.0, -1.5], [0.5, 0.2, -1.2]]);
    for bad in [-0.1, 1.0, f64::NAN] {
        let req = PlanRequest {
            knots: knots.clone(),
            payload_kg: 0.0,
            options: PlanOptions {
                min_tip_margin: Some(bad),
                ..PlanOptions::default()
            },
            ..PlanRequest::default()
        };
        assert!(
            matches!(
                plan(&common::machine(), &req, &Progress::none()),
                Err(Error::BadOption {
                    name: "min_tip_margin",
                    ..
                })
            ),
            "{bad}"
        );
    }
    // Options saved before the field existed read back with the default.
    let mut v = serde_json::to_value(PlanOptions::default()).unwrap();
    v.as_object_mut().unwrap().remove("min_tip_margin");
    let back: PlanOptions = serde_json::from_value(v).unwrap();
    assert_eq!(back, PlanOptions::default());
}
