//! Exports of a plan: CSV (one row per sample, the project's 28 columns exactly, then the tip-over
//! margin, the clearance to the work cell, the grapple's Cartesian velocity and the valves'
//! open-loop input voltages) and JSON (summary + the same columns by name). Friction is neglected (as in the
//! thesis), so there are no friction columns.

use std::io::Write;

use serde_json::{Map, Value, json};

use crate::energy::PlanEnergy;
use crate::planner::{Plan, Sample};
use crate::route::Route;

/// CSV column names, in order (the project's export contract of 28, then `tip_margin`,
/// `clearance_m` and the grapple's Cartesian velocity J(θ) θ̇ of Fig. 4.40, `x_vel_m_s`,
/// `y_vel_m_s`, `z_vel_m_s`, then the valves' open-loop input voltages of the first-order model
/// closing Sec. 3.2.1, [`Plan::valve_voltages`]); new columns go after the last.
pub const CSV_COLUMNS: [&str; 40] = [
    "t_s",
    "swing_deg",
    "boom_deg",
    "stick_deg",
    "swing_vel_deg_s",
    "boom_vel_deg_s",
    "stick_vel_deg_s",
    "swing_acc_deg_s2",
    "boom_acc_deg_s2",
    "stick_acc_deg_s2",
    "swing_torque_nm",
    "boom_torque_nm",
    "stick_torque_nm",
    "x_m",
    "y_m",
    "z_m",
    "q_swing_lpm",
    "q_boom_lpm",
    "q_stick_lpm",
    "q_pump_lpm",
    "p1_mpa",
    "p2_mpa",
    "spool_swing",
    "spool_boom",
    "spool_stick",
    "k1",
    "k2",
    "k",
    "tip_margin",
    "clearance_m",
    "x_vel_m_s",
    "y_vel_m_s",
    "z_vel_m_s",
    "swing_voltage_v",
    "boom_voltage_v",
    "stick_voltage_v",
    "swing_out_mpa",
    "boom_out_mpa",
    "stick_out_mpa",
    "makeup_lpm",
];

const LPM: f64 = 60_000.0;

/// The values of one sample in `CSV_COLUMNS` order (degrees, L/min, MPa as the names say), with
/// its valve input voltages `volts` (swing, boom, stick; V).
pub fn row(s: &Sample, volts: &[f64; 3]) -> [f64; 40] {
    let d = |v: f64| v.to_degrees();
    let h = &s.hydraulics;
    [
        s.t,
        d(s.state.pos[0]),
        d(s.state.pos[1]),
        d(s.state.pos[2]),
        d(s.state.vel[0]),
        d(s.state.vel[1]),
        d(s.state.vel[2]),
        d(s.state.acc[0]),
        d(s.state.acc[1]),
        d(s.state.acc[2]),
        s.torque[0],
        s.torque[1],
        s.torque[2],
        s.xyz[0],
        s.xyz[1],
        s.xyz[2],
        s.q_desired[0] * LPM,
        s.q_desired[1] * LPM,
        s.q_desired[2] * LPM,
        h.q_pump * LPM,
        h.p1 / 1e6,
        h.p2 / 1e6,
        h.valves[0].spool,
        h.valves[1].spool,
        h.valves[2].spool,
        h.k1,
        h.k2,
        h.k,
        s.tip_margin,
        s.clearance_m,
        s.xyz_vel[0],
        s.xyz_vel[1],
        s.xyz_vel[2],
        volts[0],
        volts[1],
        volts[2],
        h.valves[0].p_out / 1e6,
        h.valves[1].p_out / 1e6,
        h.valves[2].p_out / 1e6,
        h.valves.iter().map(|v| v.q_makeup).sum::<f64>() * LPM,
    ]
}

/// Writes the plan's samples as CSV with a header row.
pub fn write_csv(plan: &Plan, mut w: impl Write) -> std::io::Result<()> {
    writeln!(w, "{}", CSV_COLUMNS.join(","))?;
    for (s, u) in plan.samples().iter().zip(plan.valve_voltages()) {
        let cells: Vec<String> = row(s, &u).iter().map(|v| format!("{v:.9}")).collect();
        writeln!(w, "{}", cells.join(","))?;
    }
    Ok(())
}

/// The plan as JSON: summary fields and `samples` as the CSV columns by name.
pub fn to_json(plan: &Plan) -> Value {
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(plan.samples().len()); CSV_COLUMNS.len()];
    for (s, u) in plan.samples().iter().zip(plan.valve_voltages()) {
        for (c, v) in row(s, &u).iter().enumerate() {
            cols[c].push(*v);
        }
    }
    let mut samples = Map::new();
    for (name, col) in CSV_COLUMNS.iter().zip(cols) {
        samples.insert((*name).to_string(), json!(col));
    }
    json!({
        "motion_time_s": plan.duration(),
        "start_time_s": plan.start_time_s,
        "one_shot_start_time_s": plan.one_shot_start_time_s,
        "pump_power_kw": plan.pump_power_kw,
        "v0_lower_bound_s": plan.v0_lower_bound,
        "lambda_v0": plan.lambda_v0,
        "intervals_s": plan.intervals(),
        "knot_times_s": plan.knot_times(),
        "payload_kg": plan.payload_kg,
        "knots_xyz_m": plan.knots_xyz,
        "taught_knots_xyz_m": plan.taught_knots_xyz,
        "knots_joint_deg": plan.knots_joint.iter().map(|q| q.map(f64::to_degrees)).collect::<Vec<_>>(),
        "runs": plan.runs.iter().map(|r| json!({
            "start_time_s": r.start_time_s,
            "final_time_s": r.final_time_s,
            "evaluations": r.evaluations,
            "converged": r.converged,
        })).collect::<Vec<_>>(),
        "lambda_method": plan.lambda_method.name(),
        "braking": plan.options.braking.name(),
        "reserve": plan.options.reserve,
        "timing": plan.timing.name(),
        "search": plan.search.name(),
        "constant_scaling_time_s": plan.constant_scaling_time_s,
        "grid": plan.grid,
        "planning_ms": plan.planning_ms,
        "history": plan.history.iter().map(|h| json!({"run": h.run, "evaluation": h.evaluation, "best_time_s": h.best_time_s})).collect::<Vec<_>>(),
        "samples": Value::Object(samples),
    })
}

/// Adds a plan's steady-state energy (`energy.rs`) to its JSON: `energy_kj` (both pumps'
/// hydraulic energy), `fuel_g`, and where the energy goes, `energy_actuators_kj`,
/// `energy_open_centre_kj`, `energy_relief_kj`, `energy_valves_kj`.
pub fn insert_energy(v: &mut Value, e: &PlanEnergy) {
    if let Value::Object(map) = v {
        map.insert("energy_kj".into(), json!(e.energy_kj));
        map.insert("fuel_g".into(), json!(e.fuel_g));
        map.insert("energy_actuators_kj".into(), json!(e.actuators_kj));
        map.insert("energy_open_centre_kj".into(), json!(e.open_centre_kj));
        map.insert("energy_relief_kj".into(), json!(e.relief_kj));
        map.insert("energy_valves_kj".into(), json!(e.valves_kj));
    }
}

/// A route as JSON: every key of [`to_json`] for the reported motion (after the polish), plus
/// `route_knots_xyz_m` (the route's knots before the polish), `route_time_s` (its time),
/// `taught_time_s` (null where the taught path is infeasible or none was given),
/// `lower_bound_s`, `candidates_planned`, `proved_best_on_roadmap`, `search_time_s` and the
/// roadmap's `roadmap_nodes` and `roadmap_edges`.
pub fn route_to_json(route: &Route) -> Value {
    let mut v = to_json(&route.plan);
    if let Value::Object(map) = &mut v {
        map.insert("route_knots_xyz_m".into(), json!(route.route_knots_xyz));
        map.insert("route_time_s".into(), json!(route.route_time_s));
        map.insert("taught_time_s".into(), json!(route.taught_time_s));
        map.insert("lower_bound_s".into(), json!(route.lower_bound_s));
        map.insert("candidates_planned".into(), json!(route.candidates_planned));
        map.insert("proved_best_on_roadmap".into(), json!(route.proved_best_on_roadmap));
        map.insert("search_time_s".into(), json!(route.search_time_s));
        map.insert("roadmap_nodes".into(), json!(route.roadmap_size.0));
        map.insert("roadmap_edges".into(), json!(route.roadmap_size.1));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tip_margin_follows_the_28_contract_columns() {
        assert_eq!(CSV_COLUMNS[..28].last(), Some(&"k"));
        assert_eq!(CSV_COLUMNS[27], "k");
        assert_eq!(CSV_COLUMNS[28], "tip_margin");
        let s = Sample {
            tip_margin: 0.375,
            t: 1.5,
            ..Sample::default()
        };
        let r = row(&s, &[0.0; 3]);
        assert_eq!(r[0], 1.5);
        assert_eq!(r[28], 0.375);
        assert_eq!(CSV_COLUMNS[29], "clearance_m");
        assert_eq!(
            row(
                &Sample {
                    clearance_m: 0.25,
                    ..Sample::default()
                },
                &[0.0; 3]
            )[29],
            0.25
        );
        assert_eq!(CSV_COLUMNS[30..33], ["x_vel_m_s", "y_vel_m_s", "z_vel_m_s"]);
        assert_eq!(
            row(
                &Sample {
                    xyz_vel: [0.5, -1.5, 2.5],
                    ..Sample::default()
                },
                &[0.0; 3]
            )[30..33],
            [0.5, -1.5, 2.5]
        );
        assert_eq!(
            CSV_COLUMNS[33..36],
            ["swing_voltage_v", "boom_voltage_v", "stick_voltage_v"]
        );
        assert_eq!(row(&Sample::default(), &[1.0, -2.0, 3.0])[33..36], [1.0, -2.0, 3.0]);
        // Each actuator's outlet pressure and the make-up flow, after the voltages.
        assert_eq!(
            CSV_COLUMNS[36..],
            ["swing_out_mpa", "boom_out_mpa", "stick_out_mpa", "makeup_lpm"]
        );
        let mut braking = Sample::default();
        braking.hydraulics.valves[0].p_out = 12.5e6;
        braking.hydraulics.valves[2].p_out = 3e6;
        braking.hydraulics.valves[0].q_makeup = 1e-3;
        braking.hydraulics.valves[2].q_makeup = 0.5e-3;
        for (got, want) in row(&braking, &[0.0; 3])[36..].iter().zip([12.5, 0.0, 3.0, 90.0]) {
            assert!((got - want).abs() <= 1e-9 * want.max(1.0), "{got} vs {want}");
        }
    }
}
