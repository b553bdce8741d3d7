//! The braking model in whole plans: every reported sample balances its forces with the outlet
//! holding the load, the port reliefs bound the braking on a fast swing stop and on a heavy
//! payload lowered fast, and the twin flies the braking spools closer than the thesis's.

use hydroplan_core::hydraulics::Braking;
use hydroplan_core::twin::{Feedback, fly};
use hydroplan_core::{Knots, Plan, PlanOptions, PlanRequest, Progress, plan};

use crate::common::{example1, machine};

/// The options of these tests: no reserve (the plans may use the full settings), `braking`.
fn options(braking: Braking) -> PlanOptions {
    PlanOptions {
        braking,
        reserve: 0.0,
        ..PlanOptions::default()
    }
}

/// For each sample and moving actuator, the force balance (3.21) with the reported pressures,
/// P_in − (A_o/A_i) P_out − P_load, relative to the larger pressure; and whether it brakes.
fn balances(plan: &Plan) -> Vec<(f64, bool)> {
    let m = machine();
    let h = &plan.options.circuit(&m).hydraulics;
    let mut out = Vec::new();
    for s in plan.samples() {
        let d = h.demands(&s.state.pos, &s.state.vel, &s.torque);
        for (a, v) in d.iter().zip(&s.hydraulics.valves) {
            if a.moving && a.q_in > 0.0 {
                let off = v.p_in - a.area_ratio * v.p_out - a.p_load;
                out.push((off.abs() / v.p_in.abs().max(v.p_out).max(1e5), v.q_makeup > 0.0));
            }
        }
    }
    out
}

#[test]
fn every_reported_sample_balances_its_forces_where_the_outlet_brakes() {
    // Example 1 at 500 kg swings out and back and swings its stick down: with the braking
    // model the outlet holds every overrunning load (the force balance exact at every sample,
    // the make-up feeding the braking inlets); the thesis's clamp leaves it unbalanced.
    let ports = example1(500.0, options(Braking::Ports)).unwrap();
    let b = balances(&ports);
    let braking = b.iter().filter(|(_, brakes)| *brakes).count();
    assert!(braking > 20, "only {braking} braking actuator samples");
    let worst = b.iter().map(|(off, _)| *off).fold(0.0, f64::max);
    assert!(worst <= 1e-9, "force balance off by {worst} of the pressure");
    let free = example1(500.0, options(Braking::Free)).unwrap();
    let worst_free = balances(&free).iter().map(|(off, _)| *off).fold(0.0, f64::max);
    assert!(
        worst_free > 0.1,
        "the clamp should leave a braking load unbalanced ({worst_free})"
    );
}

/// The largest outlet pressure of actuator `a` over the plan's samples (Pa).
fn max_outlet(plan: &Plan, a: usize) -> f64 {
    plan.samples()
        .iter()
        .map(|s| s.hydraulics.valves[a].p_out)
        .fold(0.0, f64::max)
}

/// The largest braking pressure P_tank + (P_tank − P_load) / (A_o/A_i) − P_tank the plan's
/// motion asks of actuator `a` at its overrunning samples (Pa): the outlet pressure that would
/// hold the load with the inlet at tank pressure.
fn braking_needed(plan: &Plan, a: usize) -> f64 {
    let m = machine();
    let h = &m.hydraulics;
    plan.samples()
        .iter()
        .map(|s| h.demands(&s.state.pos, &s.state.vel, &s.torque)[a])
        .filter(|d| d.moving)
        .map(|d| (h.p_tank - d.p_load) / d.area_ratio)
        .fold(0.0, f64::max)
}

#[test]
fn the_swing_port_relief_binds_on_a_fast_swing_stop() {
    // Example 1 at 5000 kg stops a heavy swing: the thesis's reading asks more braking than
    // the 25 MPa port relief holds; ours brakes at that relief and no more.
    let m = machine();
    let relief = m.hydraulics.swing.relief;
    let free = example1(5000.0, options(Braking::Free)).unwrap();
    assert!(braking_needed(&free, 0) > 1.2 * relief, "{}", braking_needed(&free, 0));
    let ports = example1(5000.0, options(Braking::Ports)).unwrap();
    let peak = max_outlet(&ports, 0);
    assert!(peak <= relief * (1.0 + 1e-9), "swing outlet {peak} above the relief");
    assert!(peak >= 0.99 * relief, "the relief should bind: peak {peak}");
    // The braking asked with the inlet at tank pressure exceeds the outlet's by at most the
    // make-up's drop below tank, P_tank − P_vapour.
    let makeup_drop = m.hydraulics.p_tank - m.hydraulics.makeup.p_vapour;
    assert!(braking_needed(&ports, 0) <= relief + makeup_drop);
}

#[test]
fn the_boom_port_relief_binds_on_a_heavy_payload_lowered_fast() {
    // A path built for it: 4 t lowered 4 m straight down at 6.5 m reach, where the boom
    // cylinders' cap side holds the load and brakes it at the bottom. Example 1 never brakes
    // the boom.
    let m = machine();
    let relief = m.hydraulics.boom.port_relief;
    let req = |braking| PlanRequest {
        knots: Knots::Cartesian(vec![[6.5, 0.0, 2.5], [6.5, 0.0, 0.5], [6.5, 0.0, -1.5]]),
        payload_kg: 4000.0,
        options: options(braking),
        ..PlanRequest::default()
    };
    let ports = plan(&m, &req(Braking::Ports), &Progress::none()).unwrap();
    let peak = max_outlet(&ports, 1);
    assert!(
        peak <= relief * (1.0 + 1e-9),
        "boom outlet {peak} above its port relief"
    );
    assert!(peak >= 0.99 * relief, "the port relief should bind: peak {peak}");
    let braking_samples = ports
        .samples()
        .iter()
        .filter(|s| s.hydraulics.valves[1].q_makeup > 0.0)
        .count();
    assert!(
        braking_samples > 50,
        "only {braking_samples} samples with the boom on its make-up"
    );
}

#[test]
fn the_twin_flies_the_braking_spools_closer_than_the_thesis_clamp() {
    // Flown open-loop, the thesis's spools do not brake the swing (it overruns); the braking
    // model's do.
    let m = machine();
    let end_error = |braking| {
        let p = example1(0.0, options(braking)).unwrap();
        fly(&m, &p, Feedback::None).unwrap().end_error_m
    };
    let (ports, free) = (end_error(Braking::Ports), end_error(Braking::Free));
    assert!(ports < 0.25 * free, "open-loop end error {ports} m against {free} m");
}
