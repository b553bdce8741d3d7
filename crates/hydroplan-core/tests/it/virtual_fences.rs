//! Virtual fences as constraints: a plan that crosses one is refused naming it, as an obstacle
//! is; the route search keeps out of them; a preset with fences plans inside them.

use crate::common;

use hydroplan_core::fences::{CEILING, Fences, SWING_MAX};
use hydroplan_core::scene::{FenceSpec, KeepOut};
use hydroplan_core::{Error, Plan, PlanRequest, Preset, Progress, RouteProgress, RouteRequest, Scene, plan, route};

fn request(p: &Preset, fences: FenceSpec) -> PlanRequest {
    PlanRequest {
        scene: Scene {
            fences,
            ..p.scene.clone()
        },
        ..PlanRequest::new(p.knots.clone(), p.payload_kg)
    }
}

/// Whether a plan's whole motion, between its samples too, stays inside the fences of `scene`.
fn inside(m: &hydroplan_core::Machine, scene: &Scene, p: &Plan) -> bool {
    let f = Fences::new(m, scene).unwrap();
    let samples: Vec<_> = p.samples().iter().map(|s| (s.t, s.state)).collect();
    f.check_motion(m, &samples, &|t| p.at(t)).is_none()
        && p.samples().iter().all(|s| f.breached(m, &s.state.pos).is_empty())
}

#[test]
fn a_plan_through_a_fence_is_refused_naming_the_fence() {
    let m = common::machine();
    let p = common::preset("example1_pick_and_place.toml");
    // Example 1 lifts the grapple to 3.3 m at its last knot: a ceiling at 3 m is crossed.
    let low = FenceSpec {
        ceiling_z_m: Some(3.0),
        ..FenceSpec::default()
    };
    match plan(&m, &request(&p, low), &Progress::none()) {
        Err(e @ Error::FenceCrossed { .. }) => {
            let Error::FenceCrossed {
                ref fence, beyond_m, ..
            } = e
            else {
                unreachable!()
            };
            assert_eq!(fence, CEILING);
            assert!(beyond_m > 0.0, "{e}");
            assert!(e.to_string().contains("'ceiling'"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // A swing sector narrower than the path's 90 degrees.
    let narrow = FenceSpec {
        swing_deg: Some([-10.0, 60.0]),
        ..FenceSpec::default()
    };
    match plan(&m, &request(&p, narrow), &Progress::none()) {
        Err(Error::FenceCrossed { fence, .. }) => assert_eq!(fence, SWING_MAX),
        other => panic!("{other:?}"),
    }
    // A keep-out between two knots, clear of both: the motion crosses it between samples' knots.
    let (a, b) = ([4.012367, 4.595066, -0.622189], [2.340251, 6.078929, 0.993782]);
    let mid: [f64; 3] = std::array::from_fn(|i| 0.5 * (a[i] + b[i]));
    let boxed = FenceSpec {
        keep_out: vec![KeepOut {
            name: "scaffold".into(),
            cuboid: hydroplan_core::scene::BoxObstacle {
                center_m: mid,
                size_m: [0.6, 0.6, 0.6],
                yaw_deg: 0.0,
            },
        }],
        ..FenceSpec::default()
    };
    match plan(&m, &request(&p, boxed), &Progress::none()) {
        Err(e @ Error::FenceCrossed { .. }) => {
            let Error::FenceCrossed {
                ref fence, t_s, knot, ..
            } = e
            else {
                unreachable!()
            };
            assert_eq!(fence, "scaffold");
            assert!(t_s.is_some() && (knot == 4 || knot == 5), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_fenced_cell_preset_plans_inside_its_fences() {
    let m = common::machine();
    let p = Preset::open("fenced_cell", None).unwrap();
    assert!(p.scene.fences.ceiling_z_m.is_some() && !p.scene.fences.keep_out.is_empty());
    let req = PlanRequest {
        scene: p.scene.clone(),
        ..PlanRequest::new(p.knots.clone(), p.payload_kg)
    };
    let planned = plan(&m, &req, &Progress::none()).unwrap();
    assert!(inside(&m, &p.scene, &planned));
}

#[test]
fn a_route_keeps_out_of_a_keep_out_across_the_taught_path() {
    let m = common::machine();
    // The walled cell, its wall a keep-out volume instead of an obstacle.
    let p = common::preset("walled_cell.toml");
    let wall = p.scene.obstacles[0].clone();
    let scene = Scene {
        obstacles: Vec::new(),
        ground_z_m: p.scene.ground_z_m,
        fences: FenceSpec {
            keep_out: vec![KeepOut {
                name: "wall keep-out".into(),
                cuboid: wall.cuboid.clone().unwrap(),
            }],
            ..FenceSpec::default()
        },
    };
    let req = PlanRequest {
        scene: scene.clone(),
        ..PlanRequest::new(p.knots.clone(), p.payload_kg)
    };
    match plan(&m, &req, &Progress::none()) {
        Err(Error::FenceCrossed { fence, .. }) => assert_eq!(fence, "wall keep-out"),
        other => panic!("the taught path should cross the keep-out: {other:?}"),
    }
    let found = route(
        &m,
        &RouteRequest {
            resolution_deg: 20.0,
            time_budget_s: 2.0,
            polish_tolerance_m: 0.0,
            ..RouteRequest::new(req, true)
        },
        &RouteProgress::none(),
    );
    match found {
        Ok(r) => {
            eprintln!("route around the keep-out: {:.3} s", r.plan.duration());
            assert_eq!(r.taught_time_s, None);
            assert!(inside(&m, &scene, &r.plan));
        }
        Err(Error::NoRoute { reason }) => assert!(reason.contains("wall keep-out"), "{reason}"),
        Err(e) => panic!("{e}"),
    }
}
