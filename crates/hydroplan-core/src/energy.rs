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

use serde::Serialize;

use crate::hydraulics::{OperatingPoint, Table};
use crate::machine::Machine;
use crate::planner::{Plan, Sample};

/// The engine driving the pumps (`engine.toml`): its rating, the pumps' share of it and their
/// efficiency, and its fuel-rate map, (E2)–(E3).
#[derive(Debug, Clone, PartialEq)]
pub struct Engine {
    /// Rated brake power P_rated (W).
    pub rated_power_w: f64,
    /// Share of the rating left to the pumps; the rest drives the other loads, (E2).
    pub pump_share: f64,
    /// The pumps' overall efficiency η_pump, hydraulic over shaft power, (E2).
    pub pump_efficiency: f64,
    /// Fuel rate (g/s) against brake power (W), (E3): strictly increasing power from 0, fuel
    /// never falling.
    fuel_map: Table,
}

impl Engine {
    /// An engine from its rating (W), the pumps' share and efficiency, and its map as
    /// [brake power W, fuel g/s] points; `None` unless the map starts at 0 W with strictly
    /// increasing power and has at least two points (the loader checks the rest).
    pub fn new(rated_power_w: f64, pump_share: f64, pump_efficiency: f64, map: &[[f64; 2]]) -> Option<Self> {
        if map.first().map(|p| p[0]) != Some(0.0) {
            return None;
        }
        Some(Self {
            rated_power_w,
            pump_share,
            pump_efficiency,
            fuel_map: Table::new(map)?,
        })
    }

    /// The power the loads other than the pumps take all the time, (1 − share) P_rated (W), (E2).
    pub fn auxiliary_power_w(&self) -> f64 {
        (1.0 - self.pump_share) * self.rated_power_w
    }

    /// The hydraulic power the pumps deliver at the engine's rating, share · η_pump · P_rated (W):
    /// what the pump curve of eq. (3.23) is drawn at.
    pub fn pump_hydraulic_rating_w(&self) -> f64 {
        self.rated_power_w * self.pump_share * self.pump_efficiency
    }

    /// Brake power P_b = P_h / η_pump + (1 − share) P_rated (W) for both pumps' hydraulic power
    /// P_h (W, negative read as 0), (E2).
    pub fn brake_power_w(&self, pump_hydraulic_power_w: f64) -> f64 {
        pump_hydraulic_power_w.max(0.0) / self.pump_efficiency + self.auxiliary_power_w()
    }

    /// Fuel rate of the map at brake power P_b (W), (E3) (g/s): linear between its points, the
    /// last piece extended beyond the last one, the no-load rate at and below 0.
    pub fn fuel_rate_at_brake_power_g_per_s(&self, brake_power_w: f64) -> f64 {
        let pts: Vec<(f64, f64)> = self.fuel_map.points().collect();
        let n = pts.len();
        let ((p0, f0), (p1, f1)) = (pts[n - 2], pts[n - 1]);
        if brake_power_w > p1 {
            f1 + (brake_power_w - p1) * (f1 - f0) / (p1 - p0)
        } else {
            self.fuel_map.eval(brake_power_w)
        }
    }

    /// Fuel rate (g/s) at both pumps' hydraulic power P_h (W), (E2)–(E3): at P_h = 0 the engine
    /// still drives the other loads and burns the map's rate at that brake power.
    pub fn fuel_rate_g_per_s(&self, pump_hydraulic_power_w: f64) -> f64 {
        self.fuel_rate_at_brake_power_g_per_s(self.brake_power_w(pump_hydraulic_power_w))
    }

    /// Fuel (g) over samples (t in s, both pumps' hydraulic power in W), the trapezoid of (E4) on
    /// the fuel rate; 0 with fewer than two samples.
    pub fn fuel_g(&self, samples: &[(f64, f64)]) -> f64 {
        samples
            .windows(2)
            .map(|w| 0.5 * (w[1].0 - w[0].0) * (self.fuel_rate_g_per_s(w[0].1) + self.fuel_rate_g_per_s(w[1].1)))
            .sum()
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn engine() -> Engine {
        Machine::bundled().unwrap().engine
    }

    #[test]
    fn fuel_map_interpolates_and_idles_at_zero_pump_power() {
        let e = engine();
        let pts: Vec<(f64, f64)> = e.fuel_map.points().collect();
        let (idle, last) = (pts[0], pts[pts.len() - 1]);
        assert_eq!(idle.0, 0.0);
        // No hydraulic power: the other loads alone, on the map between its first two points.
        let aux = e.auxiliary_power_w();
        assert_relative_eq!(aux, (1.0 - e.pump_share) * e.rated_power_w, max_relative = 1e-15);
        let (p1, f1) = pts[1];
        let want = idle.1 + aux * (f1 - idle.1) / p1;
        assert_relative_eq!(e.fuel_rate_g_per_s(0.0), want, max_relative = 1e-12);
        assert_relative_eq!(e.fuel_rate_at_brake_power_g_per_s(0.0), idle.1, max_relative = 1e-15);
        // At the pumps' rating the engine gives its rating, and burns the map's last point.
        assert_relative_eq!(
            e.brake_power_w(e.pump_hydraulic_rating_w()),
            e.rated_power_w,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            e.fuel_rate_g_per_s(e.pump_hydraulic_rating_w()),
            last.1,
            max_relative = 1e-12
        );
        // Linear between points: the midpoint of a piece is the mean of its ends.
        for w in pts.windows(2) {
            let mid = e.fuel_rate_at_brake_power_g_per_s(0.5 * (w[0].0 + w[1].0));
            assert_relative_eq!(mid, 0.5 * (w[0].1 + w[1].1), max_relative = 1e-12);
        }
        // Never falling with power; negative power is read as none.
        let rates: Vec<f64> = (0..=100).map(|i| e.fuel_rate_g_per_s(i as f64 * 1e3)).collect();
        assert!(rates.windows(2).all(|w| w[1] >= w[0]));
        assert_eq!(e.fuel_rate_g_per_s(-5e3), e.fuel_rate_g_per_s(0.0));
    }

    #[test]
    fn fuel_of_constant_power_is_rate_times_time() {
        let e = engine();
        let p = 30e3;
        let samples: Vec<(f64, f64)> = (0..=10).map(|i| (0.3 * i as f64, p)).collect();
        assert_relative_eq!(e.fuel_g(&samples), 3.0 * e.fuel_rate_g_per_s(p), max_relative = 1e-12);
        assert_eq!(e.fuel_g(&samples[..1]), 0.0);
    }
}
