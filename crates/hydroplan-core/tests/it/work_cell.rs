//! The work cell: a taught path through an obstacle is a collision error naming the link, the
//! obstacle and the nearest knot; a plan in a cell keeps the margin at every sample, in its
//! samples and in the exports.

use crate::common;

use hydroplan_core::export::{CSV_COLUMNS, to_json, write_csv};
use hydroplan_core::path::distance;
use hydroplan_core::{Error, Knots, Obstacle, PlanOptions, PlanRequest, Progress, Scene, validate};
use nalgebra::Point3;

/// The request planned in the work cell `scene`.
fn in_cell(req: &PlanRequest, scene: &Scene) -> PlanRequest {
    PlanRequest {
        scene: scene.clone(),
        ..req.clone()
    }
}

#[test]
fn a_box_across_the_path_is_reported_with_the_link_and_the_obstacle() {
    let m = common::machine();
    let p = common::preset("example1_pick_and_place.toml");
    let req = PlanRequest {
        knots: p.knots.clone(),
        payload_kg: 0.0,
        options: PlanOptions::default(),
        ..PlanRequest::default()
    };
    let clean = hydroplan_core::plan(&m, &in_cell(&req, &Scene::default()), &Progress::none()).unwrap();
    // A 0.4 m crate where the grapple hangs at knot 4 (1.15 m below the tip along the stick's z,
    // inside the grapple's capsule and 0.75 m clear of the stick's box): the grapple must hit it.
    let k = 4;
    let q = clean.knots_joint[k];
    let stick = m.chain.world_from_moving(&q)[2];
    let c = stick * Point3::new(m.kinematics.a3, 0.0, -1.15);
    let scene = Scene {
        obstacles: vec![Obstacle::boxed("crate", [c.x, c.y, c.z], [0.4, 0.4, 0.4], 20.0)],
        ground_z_m: None,
        ..Scene::default()
    };
    match hydroplan_core::plan(&m, &in_cell(&req, &scene), &Progress::none()) {
        Err(e @ Error::Collision { .. }) => {
            let Error::Collision {
                link,
                obstacle,
                knot,
                t_s,
                clearance_m,
                margin_m,
            } = &e
            else {
                unreachable!()
            };
            assert_eq!((link.as_str(), obstacle.as_str()), ("end_effector", "crate"), "{e}");
            assert_eq!(*knot, k, "{e}");
            assert!(*clearance_m < *margin_m && *t_s > 0.0, "{e}");
            let msg = e.to_string();
            assert!(
                msg.contains("crate") && msg.contains("end_effector") && msg.contains("knot 4"),
                "{msg}"
            );
        }
        other => panic!("expected a collision, got {other:?}"),
    }
    // The same crate behind the machine is no obstacle: the timing is unchanged.
    let far = Scene {
        obstacles: vec![Obstacle::boxed("crate", [-c.x, -c.y, c.z], [0.4, 0.4, 0.4], 20.0)],
        ground_z_m: None,
        ..Scene::default()
    };
    let ok = hydroplan_core::plan(&m, &in_cell(&req, &far), &Progress::none()).unwrap();
    assert_eq!(
        ok.duration(),
        clean.duration(),
        "an obstacle that is not hit changes nothing in the timing"
    );
}

#[test]
fn truck_loading_keeps_the_margin_at_every_sample_and_exports_it() {
    let m = common::machine();
    let p = common::preset("truck_loading.toml");
    assert!(p.scene.obstacles.len() >= 3 && p.scene.ground_z_m == Some(-2.0));
    let opts = PlanOptions::default();
    let req = PlanRequest {
        knots: p.knots.clone(),
        payload_kg: p.payload_kg,
        options: opts,
        ..PlanRequest::default()
    };
    let plan = hydroplan_core::plan(&m, &in_cell(&req, &p.scene), &Progress::none()).unwrap();
    let least = plan
        .samples()
        .iter()
        .map(|s| s.clearance_m)
        .fold(f64::INFINITY, f64::min);
    assert!(
        least >= opts.clearance_margin_m && least.is_finite(),
        "least clearance {least}"
    );
    // Exports: the clearance comes after the 29 columns before it (the grapple's velocity
    // after it), and JSON carries it by name.
    assert_eq!(CSV_COLUMNS.len(), 40);
    assert_eq!(CSV_COLUMNS[28], "tip_margin");
    assert_eq!(CSV_COLUMNS[29], "clearance_m");
    let mut csv = Vec::new();
    write_csv(&plan, &mut csv).unwrap();
    let csv = String::from_utf8(csv).unwrap();
    let last: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(29).unwrap().parse().unwrap())
        .collect();
    assert_eq!(last.len(), plan.samples().len());
    assert!(
        last.iter()
            .zip(plan.samples())
            .all(|(c, s)| (c - s.clearance_m).abs() < 1e-8)
    );
    let json = to_json(&plan);
    assert_eq!(
        json["samples"]["clearance_m"].as_array().unwrap().len(),
        plan.samples().len()
    );
    // Lowering the place knot into the truck bed makes the same path a collision with the bed.
    let Knots::Cartesian(mut k) = p.knots.clone() else {
        panic!("truck_loading has Cartesian knots")
    };
    let n = k.len() - 1;
    k[n][2] = -0.2;
    let low = PlanRequest {
        knots: Knots::Cartesian(k),
        ..req
    };
    match hydroplan_core::plan(&m, &in_cell(&low, &p.scene), &Progress::none()) {
        Err(Error::Collision { obstacle, knot, .. }) => assert_eq!((obstacle.as_str(), knot), ("truck bed", n)),
        other => panic!("expected a collision with the truck bed, got {other:?}"),
    }
}

#[test]
fn a_larger_margin_turns_a_clear_plan_into_a_collision_and_bad_margins_are_errors() {
    let m = common::machine();
    let p = common::preset("truck_loading.toml");
    let req = PlanRequest {
        knots: p.knots.clone(),
        payload_kg: p.payload_kg,
        options: PlanOptions::default(),
        ..PlanRequest::default()
    };
    let plan = hydroplan_core::plan(&m, &in_cell(&req, &p.scene), &Progress::none()).unwrap();
    let least = plan
        .samples()
        .iter()
        .map(|s| s.clearance_m)
        .fold(f64::INFINITY, f64::min);
    let wide = PlanRequest {
        options: PlanOptions {
            clearance_margin_m: least + 0.05,
            ..req.options
        },
        ..req.clone()
    };
    assert!(matches!(
        hydroplan_core::plan(&m, &in_cell(&wide, &p.scene), &Progress::none()),
        Err(Error::Collision { .. })
    ));
    let bad = PlanRequest {
        options: PlanOptions {
            clearance_margin_m: -1.0,
            ..req.options
        },
        ..req
    };
    assert!(matches!(
        hydroplan_core::plan(&m, &in_cell(&bad, &p.scene), &Progress::none()),
        Err(Error::BadOption {
            name: "clearance_margin_m",
            ..
        })
    ));
}

#[test]
fn knots_moved_within_their_tolerance_give_a_motion_never_slower_and_still_clear() {
    let m = common::machine();
    let p = common::preset("truck_loading.toml");
    let req = PlanRequest {
        knots: p.knots.clone(),
        payload_kg: p.payload_kg,
        options: PlanOptions::default(),
        ..PlanRequest::default()
    };
    let taught = hydroplan_core::plan(&m, &in_cell(&req, &p.scene), &Progress::none()).unwrap();
    let r = 0.3;
    let n = req.knots.len();
    let moved = hydroplan_core::plan(
        &m,
        &PlanRequest {
            scene: p.scene.clone(),
            knot_tolerance_m: (0..n).map(|k| if k == 0 || k + 1 == n { 0.0 } else { r }).collect(),
            ..req.clone()
        },
        &Progress::none(),
    )
    .unwrap();
    assert!(
        moved.duration() <= taught.duration() + 1e-9,
        "{} > {}",
        moved.duration(),
        taught.duration()
    );
    assert_eq!(moved.taught_knots_xyz, taught.knots_xyz);
    let n = moved.knots_xyz.len();
    for (k, (a, b)) in moved.knots_xyz.iter().zip(&moved.taught_knots_xyz).enumerate() {
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        let tol = if k == 0 || k + 1 == n { 0.0 } else { r };
        assert!(d <= tol + 1e-9, "knot {k} moved {d} m, tolerance {tol}");
    }
    assert!(
        moved
            .samples()
            .iter()
            .all(|s| s.clearance_m >= req.options.clearance_margin_m)
    );
    let json = to_json(&moved);
    assert_eq!(json["taught_knots_xyz_m"].as_array().unwrap().len(), n);
    assert_eq!(json["knots_xyz_m"].as_array().unwrap().len(), n);
    // The per-knot form with zero everywhere is the taught plan itself.
    let zero = hydroplan_core::plan(
        &m,
        &PlanRequest {
            scene: p.scene.clone(),
            knot_tolerance_m: vec![0.0; n],
            ..req.clone()
        },
        &Progress::none(),
    )
    .unwrap();
    assert_eq!(zero.duration(), taught.duration());
    assert!(
        hydroplan_core::plan(
            &m,
            &PlanRequest {
                scene: p.scene.clone(),
                knot_tolerance_m: vec![0.1],
                ..req.clone()
            },
            &Progress::none()
        )
        .is_err()
    );
}

/// Example 1 and a 0.4 m crate where its grapple hangs at knot `k` (1.15 m below the tip along
/// the stick's z, inside the grapple's capsule): the request without a cell and the cell.
fn example1_with_a_crate_at_knot(k: usize) -> (PlanRequest, Scene) {
    let m = common::machine();
    let p = common::preset("example1_pick_and_place.toml");
    let req = PlanRequest {
        knots: p.knots.clone(),
        payload_kg: 0.0,
        options: PlanOptions::default(),
        ..PlanRequest::default()
    };
    let q = validate(&m, &req).unwrap().joints[k];
    let stick = m.chain.world_from_moving(&q)[2];
    let c = stick * Point3::new(m.kinematics.a3, 0.0, -1.15);
    let scene = Scene {
        obstacles: vec![Obstacle::boxed("crate", [c.x, c.y, c.z], [0.4, 0.4, 0.4], 20.0)],
        ground_z_m: None,
        ..Scene::default()
    };
    (req, scene)
}

/// Tolerance `r` (m) on the inner knots of an `n`-knot path, none on the pick and the place.
fn inner(n: usize, r: f64) -> Vec<f64> {
    (0..n).map(|k| if k == 0 || k + 1 == n { 0.0 } else { r }).collect()
}

#[test]
fn a_tolerance_moves_the_knots_of_a_blocked_path_out_of_the_way() {
    let m = common::machine();
    let k = 4;
    let (req, scene) = example1_with_a_crate_at_knot(k);
    let blocked = in_cell(&req, &scene);
    match hydroplan_core::plan(&m, &blocked, &Progress::none()) {
        Err(Error::Collision { obstacle, knot, .. }) => assert_eq!((obstacle.as_str(), knot), ("crate", k)),
        other => panic!("expected a collision with the crate, got {other:?}"),
    }
    let n = req.knots.len();
    let r = 1.0;
    let freed = hydroplan_core::plan(
        &m,
        &PlanRequest {
            knot_tolerance_m: inner(n, r),
            ..blocked.clone()
        },
        &Progress::none(),
    )
    .unwrap();
    let margin = req.options.clearance_margin_m;
    for s in freed.samples() {
        assert!(s.clearance_m >= margin, "clearance {} m at t = {}", s.clearance_m, s.t);
        assert!(
            s.hydraulics.k >= 1.0 - 1e-6 && s.hydraulics.within_relief,
            "infeasible at t = {}",
            s.t
        );
    }
    assert_eq!(freed.taught_knots_xyz, validate(&m, &req).unwrap().xyz);
    for (j, (a, b)) in freed.knots_xyz.iter().zip(&freed.taught_knots_xyz).enumerate() {
        let tol = if j == 0 || j + 1 == n { 0.0 } else { r };
        assert!(
            distance(a, b) <= tol + 1e-9,
            "knot {j} moved {} m, tolerance {tol}",
            distance(a, b)
        );
    }
    // The taught path collides, so some knot has moved; the plan is the same as planning the
    // knots it reports without a tolerance: nothing but the knots changed.
    assert!(
        freed
            .knots_xyz
            .iter()
            .zip(&freed.taught_knots_xyz)
            .any(|(a, b)| distance(a, b) > 1e-6)
    );
    let again = hydroplan_core::plan(
        &m,
        &PlanRequest {
            knots: Knots::Cartesian(freed.knots_xyz.clone()),
            ..blocked
        },
        &Progress::none(),
    )
    .unwrap();
    assert!(
        again.samples().iter().all(|s| s.clearance_m >= margin),
        "the reported knots plan clear on their own"
    );
}

#[test]
fn a_blocked_path_no_tolerance_can_free_is_refused_naming_the_knot_and_the_obstacle() {
    let m = common::machine();
    // A crate at the place knot: the place never moves.
    let last = common::preset("example1_pick_and_place.toml").knots.len() - 1;
    let (req, scene) = example1_with_a_crate_at_knot(last);
    let n = req.knots.len();
    // A crate at an inner knot, with a tolerance too small to leave it.
    let (req4, scene4) = example1_with_a_crate_at_knot(4);
    for (req, scene, knot, r) in [(req, scene, last, 1.0), (req4, scene4, 4, 0.05)] {
        let e = hydroplan_core::plan(
            &m,
            &PlanRequest {
                scene,
                knot_tolerance_m: inner(n, r),
                ..req
            },
            &Progress::none(),
        )
        .unwrap_err();
        match &e {
            Error::Collision {
                obstacle,
                knot: k,
                clearance_m,
                margin_m,
                ..
            } => {
                assert_eq!((obstacle.as_str(), *k), ("crate", knot), "{e}");
                assert!(clearance_m < margin_m, "{e}");
            }
            other => panic!("expected a collision with the crate, got {other:?}"),
        }
        let msg = e.to_string();
        assert!(msg.contains("crate") && msg.contains(&format!("knot {knot}")), "{msg}");
    }
}
