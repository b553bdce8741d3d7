//! The route search (Sec. 5.2's candidate paths): global on its roadmap, never slower than the
//! taught path, and able to find a way where the taught path collides.

use crate::common;

use hydroplan_core::collision::Cell;
use hydroplan_core::kinematics::Joints;
use hydroplan_core::route::{Clearances, Lattice, Roadmap, joint_speed_bound, knots_of, search_roadmap};
use hydroplan_core::{
    Error, Knots, Obstacle, Plan, PlanRequest, Progress, RouteProgress, RouteRequest, Scene, plan, route,
};
use proptest::prelude::*;

/// Every simple path from node 0 to node 1 of a roadmap, as node lists.
fn simple_paths(r: &Roadmap) -> Vec<Vec<usize>> {
    fn walk(r: &Roadmap, path: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        let here = *path.last().unwrap();
        if here == 1 {
            out.push(path.clone());
            return;
        }
        for &n in &r.edges[here] {
            if !path.contains(&n) {
                path.push(n);
                walk(r, path, out);
                path.pop();
            }
        }
    }
    let mut out = Vec::new();
    walk(r, &mut vec![0], &mut out);
    out
}

#[test]
fn on_a_roadmap_small_enough_to_enumerate_the_search_finds_the_best_of_all_simple_paths() {
    let m = common::machine();
    let scene = Scene::default();
    let cell = Cell::new(&scene).unwrap();
    let clear = Clearances {
        geometry: &m.geometry,
        chain: &m.chain,
        cell: &cell,
        margin_m: 0.2,
        fences: None,
    };
    let (start, goal): (Joints, Joints) = ([0.0, -0.3, -1.9], [1.0, 0.3, -1.5]);
    // A 2 × 2 × 1 lattice between them: four nodes, all joined, and the start and the goal.
    let lattice = Lattice {
        lo: [0.0, -0.3, -1.7],
        hi: [1.0, 0.3, -1.7],
        step: [1.0, 0.6, 1.0],
    };
    let roadmap = Roadmap::build(&clear, &lattice, &start, &goal);
    // In the empty cell all six are joined (15 edges), so the simple paths from the start to the
    // goal are 1 + 4 + 12 + 24 + 24 = 65 (through 0 to 4 of the lattice nodes, in any order).
    assert_eq!((roadmap.nodes.len(), roadmap.edge_count()), (6, 15));
    let paths = simple_paths(&roadmap);
    assert_eq!(paths.len(), 65);
    let plan_knots = |k: &[Joints]| plan(&m, &PlanRequest::new(Knots::Joint(k.to_vec()), 0.0), &Progress::none());
    let mut all: Vec<(f64, Vec<Joints>)> = paths
        .iter()
        .map(|p| knots_of(&p.iter().map(|&n| roadmap.nodes[n]).collect::<Vec<_>>()))
        .filter_map(|k| plan_knots(&k).ok().map(|p| (p.duration(), k)))
        .collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    let v = joint_speed_bound(&m);
    let found = search_roadmap(&roadmap, &v, None, plan_knots, f64::INFINITY, &|_| {}).unwrap();
    eprintln!(
        "{} of {} paths planned, {} feasible",
        found.candidates_planned,
        paths.len(),
        all.len()
    );
    let (best, knots) = found.best.unwrap();
    assert!(found.proved);
    assert!(found.candidates_planned <= paths.len());
    approx::assert_relative_eq!(best.duration(), all[0].0, max_relative = 1e-12);
    assert_eq!(knots, all[0].1, "{} simple paths, {} feasible", paths.len(), all.len());
    // The bound never exceeds the planned time of any path.
    for (t, k) in &all {
        assert!(hydroplan_core::route::path_bound(&v, k) <= *t);
    }
}

/// A short taught path with a box somewhere near it.
fn cell_request(obstacle: [f64; 3], size: f64) -> RouteRequest {
    let knots = Knots::Cartesian(vec![[5.5, 0.0, -0.5], [4.5, 2.5, 0.0], [2.5, 4.5, -0.5]]);
    let scene = Scene {
        ground_z_m: Some(-2.0),
        obstacles: vec![Obstacle::boxed("box", obstacle, [size; 3], 0.0)],
        ..Scene::default()
    };
    // No polish: the property holds before it (the taught path is a candidate), and the
    // polish's own plans would dominate the test's time.
    RouteRequest {
        resolution_deg: 30.0,
        time_budget_s: 0.5,
        polish_tolerance_m: 0.0,
        ..RouteRequest::new(
            PlanRequest {
                scene,
                ..PlanRequest::new(knots, 500.0)
            },
            true,
        )
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3, failure_persistence: None, .. ProptestConfig::default() })]

    #[test]
    fn the_route_is_never_slower_than_the_taught_path_when_that_is_feasible(
        x in 2.0f64..7.0, y in -1.0f64..6.0, z in -2.0f64..1.0, size in 0.3f64..1.2,
    ) {
        let m = common::machine();
        let req = cell_request([x, y, z], size);
        let taught = plan(&m, &req.plan, &Progress::none());
        match (taught, route(&m, &req, &RouteProgress::none())) {
            (Ok(t), Ok(r)) => {
                prop_assert_eq!(r.taught_time_s, Some(t.duration()));
                prop_assert!(r.route_time_s <= t.duration());
                prop_assert!(r.plan.duration() <= t.duration());
                prop_assert!(r.lower_bound_s <= r.route_time_s);
            }
            (Ok(t), Err(e)) => prop_assert!(false, "taught path feasible ({:.3} s) but no route: {}", t.duration(), e),
            (Err(_), Ok(r)) => prop_assert_eq!(r.taught_time_s, None),
            (Err(_), Err(_)) => {}
        }
    }
}

/// The least clearance over a plan's samples (m).
fn least_clearance(p: &Plan) -> f64 {
    p.samples().iter().map(|s| s.clearance_m).fold(f64::INFINITY, f64::min)
}

#[test]
fn in_the_walled_cell_the_taught_path_collides_and_the_route_goes_over_the_wall() {
    let m = common::machine();
    let p = common::preset("walled_cell.toml");
    let req = PlanRequest {
        scene: p.scene.clone(),
        ..PlanRequest::new(p.knots.clone(), p.payload_kg)
    };
    match plan(&m, &req, &Progress::none()) {
        Err(Error::Collision { obstacle, .. }) => assert_eq!(obstacle, "wall"),
        other => panic!("the taught path should hit the wall: {other:?}"),
    }
    let r = route(
        &m,
        &RouteRequest {
            resolution_deg: 20.0,
            time_budget_s: 2.0,
            ..RouteRequest::new(req, true)
        },
        &RouteProgress::none(),
    )
    .unwrap();
    assert_eq!(r.taught_time_s, None);
    assert!(least_clearance(&r.plan) >= 0.2 - 1e-9, "{}", least_clearance(&r.plan));
    // Checked again here, between the samples too, against the preset's own cell.
    let cell = Cell::new(&p.scene).unwrap();
    let samples: Vec<_> = r.plan.samples().iter().map(|s| (s.t, s.state)).collect();
    assert_eq!(
        m.geometry
            .check_motion(&m.chain, &cell, 0.2, &samples, &|t| r.plan.at(t)),
        None
    );
    // Its ends are the taught pick and place.
    let (a, b) = (r.plan.knots_xyz[0], *r.plan.knots_xyz.last().unwrap());
    let taught = r.plan.taught_knots_xyz.clone();
    assert!((0..3).all(|i| (a[i] - taught[0][i]).abs() < 1e-6 && (b[i] - taught[2][i]).abs() < 1e-6));
    // Over the wall: somewhere the grapple is above the wall's top.
    assert!(r.plan.samples().iter().any(|s| s.xyz[2] > 0.5));
}

#[test]
fn a_goal_inside_a_box_is_no_route_naming_the_box() {
    let m = common::machine();
    let mut req = cell_request([2.5, 4.5, -0.5], 0.8);
    req.taught = false;
    match route(&m, &req, &RouteProgress::none()) {
        Err(Error::NoRoute { reason }) => assert!(reason.contains("goal") && reason.contains("'box'"), "{reason}"),
        other => panic!("{other:?}"),
    }
}
