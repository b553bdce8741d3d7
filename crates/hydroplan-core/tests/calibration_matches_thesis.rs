//! The two figures of the thesis the machine data is calibrated on (and only these): V0' of
//! Table 4.2's knots (eq. 3.48) and the first feasible vertex of Table 4.3 (13.71 s).

mod common;

use hydroplan_core::planner::v0_lower_bound;
use hydroplan_core::{Knots, PlanOptions, PlanRequest, Progress, plan};

#[test]
fn v0_lower_bound_is_within_15_percent_of_the_thesis_elementwise() {
    let m = common::machine();
    let q: Vec<[f64; 3]> = common::TABLE_4_2.iter().map(|r| r.map(f64::to_radians)).collect();
    let v0 = v0_lower_bound(&m, &q);
    let thesis = hydroplan_core::reference::V0_LOWER_BOUND_S;
    for (i, (a, b)) in v0.iter().zip(thesis).enumerate() {
        assert!((a / b - 1.0).abs() <= 0.15, "V0'[{i}] = {a:.3} s, thesis {b} s");
    }
}

#[test]
fn first_feasible_vertex_is_within_15_percent_of_13_71_s() {
    let m = common::machine();
    let p = common::preset("example1_pick_and_place.toml");
    let req = PlanRequest { knots: p.knots, payload_kg: 0.0, options: PlanOptions { runs: 1, max_evaluations: 20, ..PlanOptions::default() } };
    let plan = plan(&m, &req, &Progress::none()).unwrap();
    assert!((plan.start_time_s / hydroplan_core::reference::FIRST_FEASIBLE_VERTEX_S - 1.0).abs() <= 0.15, "first feasible vertex {:.2} s", plan.start_time_s);
}

#[test]
fn example1_preset_is_forward_kinematics_of_table_4_2() {
    let m = common::machine();
    let Knots::Cartesian(k) = common::preset("example1_pick_and_place.toml").knots else { panic!("Cartesian knots expected") };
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
