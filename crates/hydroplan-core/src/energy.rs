//! Ours: the steady-state energy of a motion and the fuel it burns. The thesis limits the pumps'
//! power (eq. 3.23) and never counts it; here the same operating points (Sec. 3.2.1) are
//! integrated in time.
//!
//! - (E1) pump hydraulic power P_h = (P1 + P2) Q: both pumps deliver Q of eq. (3.23), each at its
//!   own pressure;
//! - (E2) engine brake power P_b = P_h / η_pump + (1 − share) P_rated: the pumps' shaft power plus
//!   the loads that are not the pumps (fan, pilot pump, alternator), which run all the time;
//! - (E3) fuel rate ṁ_f = f(P_b), the engine's map (a table with the no-load point at 0 kW);
//! - (E4) energy and fuel ∫ P_h dt, ∫ ṁ_f dt by the trapezoid over the reported samples.
//!
//! Where the pump power goes, (E5): into the actuators Σ (p_in q_in − p_out q_out) (negative where
//! the load drives the actuator), through the open centres to tank (the line pressure times the
//! flow that leaves the last centre of each line), over the relief valves (the pump pressure
//! times the vented flow), and the rest in the valves: meter-in and meter-out drops, the swing
//! valve's centre in series ahead of the stick valve, the return-line back-pressure.
//!
//! The engine of (E2)–(E3) is the machine's data ([`Engine`](crate::machine::Engine), read from
//! `engine.toml`); [`study`] is the time–fuel study of a plan.

pub mod study;

use serde::Serialize;

use crate::hydraulics::OperatingPoint;
use crate::machine::Machine;
use crate::planner::{Plan, Sample};

pub use study::{EnergyStudy, EnergyStudyRow, STUDY_STRETCHES, study_energy};

/// Both pumps' hydraulic power (P1 + P2) Q at an operating point (W), (E1).
pub fn pump_power_w(op: &OperatingPoint) -> f64 {
    (op.p1 + op.p2) * op.q_pump
}

/// The steady-state energy of a motion, (E4), and where it goes, (E5) (kJ, g).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PlanEnergy {
    /// ∫ (P1 + P2) Q dt, both pumps' hydraulic energy (kJ).
    pub energy_kj: f64,
    /// Fuel the engine burns over the motion (g), (E2)–(E4).
    pub fuel_g: f64,
    /// Into the actuators, ∫ Σ (p_in q_in − p_out q_out) dt (kJ); negative where loads overrun.
    pub actuators_kj: f64,
    /// Through the open centres to tank (kJ).
    pub open_centre_kj: f64,
    /// Over the main relief valves (kJ).
    pub relief_kj: f64,
    /// The rest, lost in the valves: meter-in and meter-out, the series centre, the return line (kJ).
    pub valves_kj: f64,
}

impl PlanEnergy {
    /// Share of the pump energy lost through the open centres (0 with no energy).
    pub fn share_open_centre(&self) -> f64 {
        if self.energy_kj > 0.0 {
            self.open_centre_kj / self.energy_kj
        } else {
            0.0
        }
    }
}

/// The energy of a plan's reported motion, (E1)–(E5) over [`Plan::samples`] (on the circuit the
/// plan was made on: its cross-over override applied).
pub fn plan_energy(machine: &Machine, plan: &Plan) -> PlanEnergy {
    samples_energy(&plan.circuit_machine(machine), plan.samples())
}

/// (E1)–(E5) over samples in time order, each as [`crate::planner::evaluate_state`] makes them.
pub fn samples_energy(machine: &Machine, samples: &[Sample]) -> PlanEnergy {
    let parts: Vec<[f64; 4]> = samples.iter().map(|s| power_split(machine, s)).collect();
    let mut e = [0.0; 4];
    for (w, p) in samples.windows(2).zip(parts.windows(2)) {
        let dt = w[1].t - w[0].t;
        for k in 0..4 {
            e[k] += 0.5 * dt * (p[0][k] + p[1][k]);
        }
    }
    let power: Vec<(f64, f64)> = samples.iter().map(|s| (s.t, pump_power_w(&s.hydraulics))).collect();
    let [pump, actuators, open_centre, relief] = e.map(|v| v / 1e3);
    PlanEnergy {
        energy_kj: pump,
        fuel_g: machine.engine.fuel_g(&power),
        actuators_kj: actuators,
        open_centre_kj: open_centre,
        relief_kj: relief,
        valves_kj: pump - actuators - open_centre - relief,
    }
}

/// Pump, actuator, open-centre and relief power at one sample (W), (E1) and (E5).
fn power_split(machine: &Machine, s: &Sample) -> [f64; 4] {
    let hyd = &machine.hydraulics;
    let op = &s.hydraulics;
    let d = hyd.demands(&s.state.pos, &s.state.vel, &s.torque);
    let actuators: f64 = (0..3)
        .filter(|&a| d[a].moving)
        .map(|a| op.valves[a].p_in * d[a].q_in - op.valves[a].p_out * d[a].q_out)
        .sum();
    // The flow leaving each line's last open centre: the boom valve's (line 1) and the stick
    // valve's (line 2), or with the cross-overs in play theirs, which sit at the lines' ends.
    let to_tank = if hyd.crossover_on() {
        [op.crossover.valves[1].q_bypass, op.crossover.valves[0].q_bypass]
    } else {
        [op.valves[1].q_bypass, op.valves[2].q_bypass]
    };
    let open_centre = op.p1 * to_tank[0] + op.p2 * to_tank[1];
    let relief = op.p1 * op.q_relief[0] + op.p2 * op.q_relief[1];
    [pump_power_w(op), actuators, open_centre, relief]
}
