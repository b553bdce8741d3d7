//! The figures of the thesis the machine data is calibrated on (and only these): V0' of Table
//! 4.2's knots (eq. 3.48) and the first feasible vertex of Table 4.3 (13.71 s) under the
//! thesis's own converter, which no plausible machine reaches (the pump power stands in the
//! way); and the linkage of Fig. 2.5 (J of eq. 2.8, nearly constant).

use crate::common;

use hydroplan_core::planner::v0_lower_bound;
use hydroplan_core::{Knots, LambdaMethod, PlanOptions, PlanRequest, Progress, Trajectory, evaluate, plan};

#[test]
fn v0_lower_bound_is_within_5_percent_of_the_thesis_elementwise() {
    let m = common::machine();
    let q: Vec<[f64; 3]> = common::TABLE_4_2.iter().map(|r| r.map(f64::to_radians)).collect();
    let v0 = v0_lower_bound(&m, &q);
    let thesis = hydroplan_core::reference::V0_LOWER_BOUND_S;
    for (i, (a, b)) in v0.iter().zip(thesis).enumerate() {
        assert!((a / b - 1.0).abs() <= 0.05, "V0'[{i}] = {a:.3} s, thesis {b} s");
    }
}

fn first_vertex(method: LambdaMethod) -> f64 {
    first_vertex_plan(method).start_time_s
}

fn first_vertex_plan(method: LambdaMethod) -> hydroplan_core::Plan {
    let m = common::machine();
    let p = common::preset("example1_pick_and_place.toml");
    let req = PlanRequest {
        knots: p.knots,
        payload_kg: 0.0,
        options: PlanOptions {
            runs: 1,
            max_evaluations: 20,
            lambda: method,
            ..PlanOptions::default()
        },
        ..PlanRequest::default()
    };
    plan(&m, &req, &Progress::none()).unwrap()
}

#[test]
fn the_one_shot_start_is_set_by_both_pumps_at_relief_so_the_pump_power_stands_in_the_way() {
    // Table 4.3's 13.71 s is the thesis's one-shot figure. On the machine of published ratings
    // the sample that sets the one-shot λ asks more than the pumps can give with every spool
    // saturated, and the pressures of eq. (3.22) at the desired velocity pass both reliefs, so
    // the pumps deliver f(2 P_relief) = W / (2 P_relief) there (eq. 3.23): no valve area and no
    // mount geometry enters, and only the pump power W could bring the start to 13.71 s.
    let m = common::machine();
    let h = &m.hydraulics;
    let knots: Vec<[f64; 3]> = common::TABLE_4_2.iter().map(|r| r.map(f64::to_radians)).collect();
    let v0 = v0_lower_bound(&m, &knots);
    let samples = evaluate(&m, &Trajectory::new(&knots, &v0), 0.0, 8);
    let worst = samples
        .iter()
        .min_by(|a, b| a.hydraulics.k.total_cmp(&b.hydraulics.k))
        .unwrap();
    let op = &worst.hydraulics;
    assert!(op.valves.iter().all(|v| v.spool >= 1.0 - 1e-9), "{:?}", op.valves);
    assert!(
        op.p1 + op.p2 >= 2.0 * h.main_relief,
        "P1 + P2 = {} MPa",
        (op.p1 + op.p2) / 1e6
    );
    approx::assert_relative_eq!(op.q_pump, h.pump.flow(2.0 * h.main_relief), max_relative = 1e-9);
    approx::assert_relative_eq!(op.k, op.q_pump / op.q_need, max_relative = 1e-9);
    // The start that gives, Σ V0' / k, is far from 13.71 s; the exact λ is faster still.
    let one_shot = v0.iter().sum::<f64>() / op.k;
    assert!(one_shot > 1.5 * hydroplan_core::reference::FIRST_FEASIBLE_VERTEX_S);
    assert!(first_vertex(LambdaMethod::Exact) < one_shot);
}

#[test]
fn first_feasible_vertex_with_the_one_shot_lambda_is_sum_v0_over_min_k_and_never_faster_than_exact() {
    // The thesis's converter (Fig. 3.26): λ = 1 / min k(t) of the unscaled V0' motion. Checked
    // against a second computation of min k through `evaluate` on the planner's search grid
    // (8 samples per segment). On this machine it does NOT give 13.71 s (see the test above):
    // the test pins what it gives and that it is no faster than the exact λ. min k is
    // taken on the planner's own joint knots (the preset's, as planned): the worst sample's k
    // depends on its pressures, so the preset's knots rounded apart from Table 4.2's would move
    // it past the 1e-6.
    let m = common::machine();
    let planned = first_vertex_plan(LambdaMethod::OneShot);
    let knots = planned.knots_joint.clone();
    let v0 = v0_lower_bound(&m, &knots);
    let min_k = evaluate(&m, &Trajectory::new(&knots, &v0), 0.0, 8)
        .iter()
        .map(|s| s.hydraulics.k)
        .fold(1.0f64, f64::min);
    let expected = v0.iter().sum::<f64>() / min_k;
    let one_shot = planned.start_time_s;
    assert!(
        (one_shot / expected - 1.0).abs() < 1e-6,
        "one-shot {one_shot:.3} s, Σ V0' / min k = {expected:.3} s"
    );
    assert!(one_shot >= first_vertex(LambdaMethod::Exact));
}

#[test]
fn jacobian_of_eq_2_8_is_the_derivative_of_x_of_theta_and_the_boom_is_nearly_linear() {
    let m = common::machine();
    let h = &m.hydraulics;
    for (cyl, j) in [(&h.boom, 1), (&h.stick, 2)] {
        let lim = m.kinematics.limits[j].unwrap();
        let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
        for i in 0..=200 {
            let th = lim.min + (lim.max - lim.min) * i as f64 / 200.0;
            let e = 1e-6;
            let fd = (cyl.displacement(th + e) - cyl.displacement(th - e)) / (2.0 * e);
            approx::assert_relative_eq!(cyl.jacobian(th), fd, epsilon = 1e-7, max_relative = 1e-7);
            lo = lo.min(fd.abs());
            hi = hi.max(fd.abs());
        }
        // No linkage of eq. (2.5) beats J_max / J_min = 1 / cos(range / 2); the boom meets 1.5,
        // the stick's 132 deg of Table A.1 allow no better than 2.46, and it sits at that bound.
        let floor = 1.0 / (0.5 * (lim.max - lim.min)).cos();
        assert!(
            hi / lo >= floor * (1.0 - 1e-3),
            "joint {j}: J ratio {} below the bound {floor}",
            hi / lo
        );
        let allowed = if j == 1 { 1.5 } else { floor * 1.01 };
        assert!(
            hi / lo <= allowed,
            "joint {j}: J_max / J_min = {:.3}, allowed {allowed:.3}",
            hi / lo
        );
    }
}

#[test]
fn example1_is_plannable_with_5000_kg() {
    let m = common::machine();
    let p = common::preset("example1_pick_and_place.toml");
    let req = PlanRequest {
        knots: p.knots,
        payload_kg: 5000.0,
        options: PlanOptions {
            runs: 1,
            max_evaluations: 20,
            ..PlanOptions::default()
        },
        ..PlanRequest::default()
    };
    let plan = plan(&m, &req, &Progress::none()).unwrap();
    assert!(
        plan.samples()
            .iter()
            .all(|s| s.hydraulics.k >= 1.0 - 1e-9 && s.hydraulics.within_relief)
    );
}

#[test]
fn example1_preset_is_forward_kinematics_of_table_4_2() {
    let m = common::machine();
    let Knots::Cartesian(k) = common::preset("example1_pick_and_place.toml").knots else {
        panic!("Cartesian knots expected")
    };
    assert_eq!(k.len(), 8);
    for (p, q) in k.iter().zip(common::TABLE_4_2) {
        let fk = m.forward(&q.map(f64::to_radians));
        for j in 0..3 {
            assert!((p[j] - fk[j]).abs() < 1e-6, "{p:?} vs {fk:?}");
        }
        // And back through IK to Table 4.2's angles.
        let back = m.solve_knot(p, 0).unwrap();
        for j in 0..3 {
            assert!((back[j].to_degrees() - q[j]).abs() < 1e-4);
        }
    }
}
