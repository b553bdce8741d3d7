//! The fences' distances and command shaping against the grapple's geometry worked by hand.

use super::*;
use crate::kinematics::Joints;
use crate::scene::FenceSpec;
use crate::teleop::TeleopState;

fn machine() -> Machine {
    Machine::bundled().unwrap()
}

fn fenced(m: &Machine, spec: FenceSpec) -> Fences {
    Fences::new(
        m,
        &Scene {
            fences: spec,
            ..Scene::default()
        },
    )
    .unwrap()
}

fn ceiling(m: &Machine, z: f64) -> Fences {
    fenced(
        m,
        FenceSpec {
            ceiling_z_m: Some(z),
            ..FenceSpec::default()
        },
    )
}

/// Height of the arm's highest point at `q` (m), from a ceiling far above.
fn top(m: &Machine, q: &Joints) -> f64 {
    100.0 - ceiling(m, 100.0).nearest(m, q).unwrap().distance_m
}

#[test]
fn the_nearest_fence_matches_the_grapple_geometry_by_hand() {
    let m = machine();
    // Boom up, stick 0.1 rad above the horizontal: the grapple's top sphere (radius 0.35 m,
    // centred on the tip) is the arm's highest point, and its bottom sphere (0.9 m down the
    // end-effector's z axis, which leans back by the stick's angle φ) the lowest.
    let q = [0.3, 0.7, -0.6];
    let tip = m.forward(&q);
    // Boom down, stick steeply down: the bottom sphere is the lowest point.
    let q_low = [0.3, -0.3, -1.0];
    let (tip_low, phi_low) = (m.forward(&q_low), q_low[1] + q_low[2]);
    let spec = FenceSpec {
        ceiling_z_m: Some(tip[2] + 0.35 + 0.7),
        floor_z_m: Some(tip_low[2] - 0.9 * phi_low.cos() - 0.35 - 0.4),
        swing_deg: Some([-10.0, 30.0]),
        ..FenceSpec::default()
    };
    let f = fenced(&m, spec);
    let all = f.distances(&m, &q);
    let by = |n: &str| all.iter().find(|d| d.name == n).unwrap().clone();
    let c = by(CEILING);
    assert!((c.distance_m - 0.7).abs() < 1e-9 && c.link == "end_effector", "{c:?}");
    let fl = f.distances(&m, &q_low).into_iter().find(|d| d.name == FLOOR).unwrap();
    assert!(
        (fl.distance_m - 0.4).abs() < 1e-9 && fl.link == "end_effector",
        "{fl:?}"
    );
    // The swing sector: the angle left times the grapple's radius from the swing axis.
    let radius = tip[0].hypot(tip[1]);
    let sw = by(SWING_MAX);
    assert!(
        (sw.distance_m - radius * (30.0_f64.to_radians() - q[0])).abs() < 1e-12,
        "{sw:?}"
    );
    assert_eq!(f.nearest(&m, &q).unwrap().name, CEILING);
    assert!(f.breached(&m, &q).is_empty());
    // The ceiling lowered through the grapple: breached, by how far.
    let low = ceiling(&m, tip[2] + 0.35 - 0.1);
    let b = low.breached(&m, &q);
    assert_eq!(b.len(), 1);
    assert!((b[0].distance_m + 0.1).abs() < 1e-6, "{b:?}");
}

#[test]
fn the_command_scale_is_one_far_linear_in_the_braking_zone_zero_at_the_fence_and_free_going_away() {
    let m = machine();
    let q = [0.3, 0.3, -1.0];
    let up = [0.0, 0.2, 0.0];
    let down = [0.0, -0.2, 0.0];
    let h = top(&m, &q);
    let b = m.fence_defaults.braking_distance_m;
    let tol = m.fence_defaults.stop_tolerance_m;
    let at = |d: f64, qd: &Joints| ceiling(&m, h + d).command_scale(&m, &q, qd);
    assert_eq!(at(2.0 * b, &up).factor, 1.0);
    for share in [0.25, 0.5, 0.75] {
        let s = at(share * b, &up);
        assert!((s.factor - share).abs() < 1e-9, "{share}: {s:?}");
        assert_eq!(s.fence.as_deref(), Some(CEILING));
    }
    assert_eq!(at(0.5 * tol, &up).factor, 0.0);
    assert_eq!(at(-0.1, &up).factor, 0.0);
    for d in [0.5 * b, 0.5 * tol, -0.1] {
        assert_eq!(at(d, &down).factor, 1.0, "moving away from {d} m");
    }
    assert_eq!(at(0.5 * b, &[0.0; 3]).factor, 1.0);
    // The swing sector, in metres of the grapple's arc.
    let tip = m.forward(&q);
    let radius = tip[0].hypot(tip[1]);
    let hi = q[0] + 0.5 * b / radius;
    let sector = fenced(
        &m,
        FenceSpec {
            swing_deg: Some([-10.0, hi.to_degrees()]),
            ..FenceSpec::default()
        },
    );
    let s = sector.command_scale(&m, &q, &[0.1, 0.0, 0.0]);
    assert!(
        (s.factor - 0.5).abs() < 1e-9 && s.fence.as_deref() == Some(SWING_MAX),
        "{s:?}"
    );
    assert_eq!(sector.command_scale(&m, &q, &[-0.1, 0.0, 0.0]).factor, 1.0);
}

#[test]
fn a_jog_of_scaled_joint_velocities_stops_at_the_ceiling_within_the_tolerance() {
    let m = machine();
    let q0 = [0.3, 0.2, -1.0];
    let raised = [0.3, 0.7, -1.0];
    // Halfway between the arm's top now and with the boom raised: unfenced, the jog crosses it.
    let z = 0.5 * (top(&m, &q0) + top(&m, &raised));
    let f = ceiling(&m, z);
    assert!(f.nearest(&m, &raised).unwrap().distance_m < -0.3);
    let qd = [0.0, 0.15, 0.0];
    let dt = 0.01;
    let mut q = q0;
    let mut least = f64::INFINITY;
    let mut last = 1.0;
    for _ in 0..3000 {
        let s = f.command_scale(&m, &q, &qd);
        last = s.factor;
        for j in 0..3 {
            q[j] += s.factor * qd[j] * dt;
        }
        least = least.min(f.nearest(&m, &q).unwrap().distance_m);
    }
    let stop = f.nearest(&m, &q).unwrap().distance_m;
    eprintln!(
        "joint jog: stopped {stop:.5} m from the ceiling (tolerance {:.3} m)",
        f.stop_tolerance_m()
    );
    assert_eq!(last, 0.0);
    assert!(
        least >= 0.0 && stop >= 0.0 && stop <= f.stop_tolerance_m(),
        "{stop} {least}"
    );
    assert!(q[1] < raised[1]);
}

#[test]
fn a_cartesian_jog_within_the_fences_stops_at_the_ceiling_within_the_tolerance() {
    let m = machine();
    let q0 = [0.3, 0.2, -1.0];
    let z = top(&m, &q0) + 1.5;
    let f = ceiling(&m, z);
    let rate = crate::planner::v_max(&m);
    let mut q = q0;
    let mut least = f64::INFINITY;
    let mut scale = None;
    for _ in 0..1200 {
        let (step, s) = f.jog(&m, &q, [0.0, 0.0, 0.8], 1.0 / 60.0, rate);
        q = step.q;
        scale = Some(s);
        least = least.min(f.nearest(&m, &q).unwrap().distance_m);
    }
    let stop = f.nearest(&m, &q).unwrap().distance_m;
    eprintln!(
        "Cartesian jog: stopped {stop:.5} m from the ceiling (tolerance {:.3} m)",
        f.stop_tolerance_m()
    );
    assert!(least >= 0.0 && stop <= f.stop_tolerance_m(), "{stop} {least}");
    let s = scale.unwrap();
    assert_eq!((s.factor, s.fence.as_deref()), (0.0, Some(CEILING)));
    // Going down again the grapple leaves the ceiling (another part rising towards it may
    // still slow the jog).
    let (away, s) = f.jog(&m, &q, [0.0, 0.0, -0.8], 0.5, rate);
    assert!(s.factor > 0.0, "{s:?}");
    assert!(m.forward(&away.q)[2] < m.forward(&q)[2] - 0.05);
    assert!(f.nearest(&m, &away.q).unwrap().distance_m > stop);
}

#[test]
fn a_teleop_boom_lever_held_up_stops_at_the_ceiling_within_the_tolerance() {
    let m = machine();
    let chain = m.chain_with_payload(0.0);
    let q0 = [0.3, 0.2, -1.0];
    let f = ceiling(&m, top(&m, &q0) + 1.5);
    let mut state = TeleopState { q: q0, qd: [0.0; 3] };
    let mut least = f64::INFINITY;
    let mut scale = None;
    for _ in 0..480 {
        let (spools, s) = f.teleop_spools(&m, &chain, &state, [0.0, 1.0, 0.0]);
        state = crate::teleop::teleop_step(&m.hydraulics, &m.kinematics, &chain, &state, spools, 1.0 / 60.0).state;
        scale = Some(s);
        least = least.min(f.nearest(&m, &state.q).unwrap().distance_m);
    }
    let stop = f.nearest(&m, &state.q).unwrap().distance_m;
    eprintln!(
        "teleop lever: stopped {stop:.5} m from the ceiling (tolerance {:.3} m)",
        f.stop_tolerance_m()
    );
    assert!(least >= 0.0 && stop <= f.stop_tolerance_m(), "{stop} {least}");
    assert_eq!(scale.unwrap().factor, 0.0);
    // Lowering the boom from there is not held back.
    let (down, s) = f.teleop_spools(&m, &chain, &state, [0.0, -1.0, 0.0]);
    assert_eq!((down, s.factor), ([0.0, -1.0, 0.0], 1.0));
}

#[test]
fn the_cell_grown_by_the_margin_is_a_fence_for_teach_and_teleop() {
    let m = machine();
    let q = [0.3, 0.3, -1.0];
    let tip = m.forward(&q);
    let scene = Scene {
        obstacles: vec![Obstacle::boxed(
            "crate",
            [tip[0], tip[1], tip[2] - 3.0],
            [1.0, 1.0, 1.0],
            0.0,
        )],
        ground_z_m: Some(tip[2] - 6.0),
        ..Scene::default()
    };
    let cell = crate::collision::Cell::new(&scene).unwrap();
    let clearance = m.geometry.clearance(&m.chain, &cell, &q).unwrap();
    let f = Fences::with_cell(&m, &scene, 0.2).unwrap();
    let n = f.nearest(&m, &q).unwrap();
    assert_eq!(n.name, "crate");
    assert!(
        (n.distance_m - (clearance.distance_m - 0.2)).abs() < 1e-9,
        "{n:?} {clearance:?}"
    );
    assert!(f.distances(&m, &q).iter().any(|d| d.name == GROUND));
    // The planner's own fences leave the cell to the collision check.
    assert!(Fences::new(&m, &scene).unwrap().is_empty());
}
