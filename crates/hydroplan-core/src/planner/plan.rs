//! A finished plan and the samples it reports: [`Plan`] answers queries along the motion
//! ([`Plan::at`], [`Plan::duration`], [`Plan::samples`]); [`evaluate`] and [`evaluate_state`] run
//! a state through the linkage dynamics (2.1), the actuators (2.3–2.25), the steady-state circuit
//! (Sec. 3.2.1) and the tip-over margin; the planner's last stage, `check_motion`, holds a
//! plan's motion against the work cell and the fences.

use std::borrow::Cow;

use serde::Serialize;

use crate::collision::{Cell, Clearance, Contact};
use crate::dynamics::Chain;
use crate::error::{Error, Result};
use crate::fences::crossing_error;
use crate::hydraulics::{OperatingPoint, ValveInput};
use crate::kinematics::Joints;
use crate::machine::Machine;
use crate::path::Knots;
use crate::scene::Scene;
use crate::spline::{JointState, Trajectory, nearest_knot};
use crate::topp::{self, TimeLaw};

use super::request::PlanInput;
use super::timing::Timed;
use super::{LambdaMethod, PlanOptions, Search, Timing, v0_lower_bound};

/// One simplex run: where it started and ended (Table 4.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunSummary {
    /// Motion time of the run's starting vertex (s).
    pub start_time_s: f64,
    /// Motion time of the run's best vertex (s).
    pub final_time_s: f64,
    /// Objective evaluations in the run.
    pub evaluations: usize,
    /// Whether the run met both tolerances (false: evaluation cap).
    pub converged: bool,
}

/// One point of the convergence history (Figs. 4.2, 4.6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HistoryPoint {
    /// Run number, 1-based.
    pub run: usize,
    /// Evaluations so far, all runs together.
    pub evaluation: usize,
    /// Best motion time in the simplex after this step (s).
    pub best_time_s: f64,
    /// Distance moved in the step (s), Fig. 4.3a.
    pub distance: f64,
    /// Decrease of the motion time in the step (s), Fig. 4.3b.
    pub decrease: f64,
}

/// Every quantity of the plan at one instant (SI units; the CSV export converts).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// θ, θ̇, θ̈.
    pub state: JointState,
    /// Joint torques of eq. (2.1), gravity and payload included (N m; swing at the cab).
    pub torque: Joints,
    /// End-effector position (m), eq. (A.2).
    pub xyz: [f64; 3],
    /// End-effector velocity ṗ = J(θ) θ̇ (m/s), Fig. 4.40 ([`Kinematics::velocity`](crate::kinematics::Kinematics::velocity)).
    pub xyz_vel: [f64; 3],
    /// Desired flows Q_d of eq. (2.25) to swing, boom, stick (m³/s).
    pub q_desired: [f64; 3],
    /// Circuit operating point: pump flow, pressures, spools, k1, k2, k.
    pub hydraulics: OperatingPoint,
    /// Tip-over margin with the motion's inertial loads (`stability.rs`): 1 fully stable, 0 on a
    /// tipping line, negative tips.
    pub tip_margin: f64,
    /// Least distance from any arm part to any obstacle, the ground or the undercarriage (m,
    /// `collision/`); 0 where they touch, and 0 in samples made without a scene check.
    pub clearance_m: f64,
}

/// A finished plan: the fastest feasible timing found and everything about it. Immutable.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Knots as end-effector positions (m): the ones planned (moved within their tolerance).
    pub knots_xyz: Vec<[f64; 3]>,
    /// The taught knots (m), as given; equal to `knots_xyz` unless knots were allowed to move.
    pub taught_knots_xyz: Vec<[f64; 3]>,
    /// Knots as joint angles (rad).
    pub knots_joint: Vec<Joints>,
    /// Payload (kg).
    pub payload_kg: f64,
    /// The best spline θ(s), timed by the constant scaling λ; the reported motion follows this
    /// path with the timing law of [`Plan::at`] (identical to it when `timing` is `Constant`).
    pub trajectory: Trajectory,
    /// The lower bound V0' of eq. (3.48) (s).
    pub v0_lower_bound: Vec<f64>,
    /// λ that turned V0' into the first feasible vertex V0 (Table 4.3); NaN where the intervals were
    /// given and V0' has no feasible scaling.
    pub lambda_v0: f64,
    /// Motion time of the first feasible vertex V0 (s).
    pub start_time_s: f64,
    /// Motion time of the first feasible vertex under the thesis's one-shot converter
    /// (λ = 1 / min k of the unscaled V0′ motion, Fig. 3.26), whichever converter planned (s);
    /// NaN where V0′ has no feasible scaling.
    pub one_shot_start_time_s: f64,
    /// The most hydraulic power the pump curve delivers, both pumps together (kW, eq. 3.23).
    pub pump_power_kw: f64,
    /// The machine's valve input stage, for [`Plan::valve_voltages`].
    pub valve_input: ValveInput,
    /// One entry per simplex run.
    pub runs: Vec<RunSummary>,
    /// Best motion time after every step, all runs.
    pub history: Vec<HistoryPoint>,
    /// Feasible solution converter used.
    pub lambda_method: LambdaMethod,
    /// Wall-clock planning time (ms).
    pub planning_ms: f64,
    /// Options the plan was made with.
    pub options: PlanOptions,
    /// Timing asked for; with `Optimal`, where the optimum found is no faster than the constant
    /// scaling (it can be, with the jerk bound), the constant scaling is what is reported.
    pub timing: Timing,
    /// Search asked for over h_i (none ran when the intervals were given: `runs` is empty).
    pub search: Search,
    /// Motion time of the same spline under the constant scaling λ (s): `trajectory.duration()`.
    pub constant_scaling_time_s: f64,
    /// Grid intervals of the optimal parameterization.
    pub grid: usize,
    pub(super) law: TimeLaw,
    pub(super) knot_times: Vec<f64>,
    pub(super) samples: Vec<Sample>,
}

impl Plan {
    /// Measures every sample's `clearance_m` against `scene` instead of the cell it was planned
    /// in: a motion planned without its work cell, to show where it would collide.
    pub fn measure_clearance(&mut self, machine: &Machine, scene: &Scene) -> Result<()> {
        let cell = Cell::new(scene)?;
        measure_clearance(machine, &cell, &mut self.samples);
        Ok(())
    }

    /// A motion shown as it is, not planned: `trajectory` at its own timing, evaluated through
    /// the steady-state model at `per_segment` samples per segment (the thesis's demonstrations
    /// of Sec. 3.2.1, where k < 1 marks where the pumps fall short). No search, no scaling.
    pub fn replay(machine: &Machine, trajectory: Trajectory, payload_kg: f64, per_segment: usize) -> Self {
        let knots_joint = trajectory.knots().to_vec();
        let duration = trajectory.duration();
        let samples = evaluate(machine, &trajectory, payload_kg, per_segment.max(1));
        let options = PlanOptions {
            timing: Timing::Constant,
            ..PlanOptions::default()
        };
        let knots_xyz = Knots::Joint(knots_joint.clone()).xyz(&machine.kinematics);
        Plan {
            taught_knots_xyz: knots_xyz.clone(),
            knots_xyz,
            v0_lower_bound: v0_lower_bound(machine, &knots_joint),
            knots_joint,
            payload_kg,
            knot_times: trajectory.knot_times().to_vec(),
            trajectory,
            lambda_v0: 1.0,
            start_time_s: duration,
            one_shot_start_time_s: f64::NAN,
            pump_power_kw: machine.hydraulics.pump.power() / 1e3,
            valve_input: machine.hydraulics.valve_input,
            runs: Vec::new(),
            history: Vec::new(),
            lambda_method: options.lambda,
            planning_ms: 0.0,
            options,
            timing: Timing::Constant,
            search: options.search,
            constant_scaling_time_s: duration,
            grid: options.grid,
            law: TimeLaw::identity(duration),
            samples,
        }
    }

    /// Total motion time T_f (s).
    pub fn duration(&self) -> f64 {
        self.law.duration()
    }

    /// The spline's intervals h_i (s), λ-scaled: the shape of the path; see [`Plan::knot_times`].
    pub fn intervals(&self) -> &[f64] {
        self.trajectory.intervals()
    }

    /// Time each knot is passed in the reported motion (s).
    pub fn knot_times(&self) -> &[f64] {
        &self.knot_times
    }

    /// Exact joint state at time t: the spline θ(s(t)) under the timing law (clamped to [0, T_f]).
    pub fn at(&self, t: f64) -> JointState {
        topp::state_at(&self.trajectory, &self.law, t)
    }

    /// Joint jerk θ⃛ at time t (rad/s³), exact along the timing law (see [`topp::jerk_at`]).
    pub fn jerk_at(&self, t: f64) -> Joints {
        topp::jerk_at(&self.trajectory, &self.law, t)
    }

    /// The timing law s(t) along `trajectory`.
    pub fn timing_law(&self) -> &TimeLaw {
        &self.law
    }

    /// `machine` on the circuit this plan was made on: its cross-over override applied
    /// ([`Machine::for_crossover`]), so whatever is evaluated on it is evaluated as planned.
    pub fn circuit_machine<'m>(&self, machine: &'m Machine) -> Cow<'m, Machine> {
        self.options.circuit(machine)
    }

    /// The reported motion re-evaluated with another payload at the same sample times (what-if),
    /// on the circuit the plan was made on ([`Plan::circuit_machine`]).
    pub fn evaluate_with_payload(&self, machine: &Machine, payload_kg: f64) -> Vec<Sample> {
        let machine = &*self.circuit_machine(machine);
        let chain = machine.chain_with_payload(payload_kg.max(0.0));
        self.samples
            .iter()
            .map(|s| evaluate_state(machine, &chain, s.t, self.at(s.t)))
            .collect()
    }

    /// The reported samples, in time order (t = 0, every knot time and T_f among them).
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The sample at or just before time t (the gauges' value at a playback time; see
    /// [`sample_at`]).
    pub fn sample_at(&self, t: f64) -> &Sample {
        sample_at(&self.samples, t).unwrap_or(&self.samples[0])
    }

    /// Each sample's open-loop valve input voltages (swing, boom, stick; V), u = (x_s + τ ẋ_s) / K
    /// of the first-order valve model the remark closing Sec. 3.2.1 names ([`valve_voltages`]).
    pub fn valve_voltages(&self) -> Vec<[f64; 3]> {
        valve_voltages(&self.valve_input, &self.samples)
    }

    /// Total objective evaluations over all runs.
    pub fn evaluations(&self) -> usize {
        self.runs.iter().map(|r| r.evaluations).sum()
    }
}

/// The sample at or just before time t among `samples` (sorted by time; the first before it
/// starts, the last after it ends); `None` only when there are none.
pub fn sample_at(samples: &[Sample], t: f64) -> Option<&Sample> {
    samples.get(samples.partition_point(|s| s.t <= t).saturating_sub(1))
}

/// Open-loop input voltages u = (x_s + τ ẋ_s) / K of the first-order valve model (the remark
/// closing Sec. 3.2.1) at each of `samples` (swing, boom, stick; V). The spool displacement is a
/// magnitude (0 neutral … 1 fully open), so x_s here carries the sign of the joint velocity (0
/// where the joint is still), and so does u; ẋ_s is the central difference of x_s over the
/// neighbouring samples' times, one-sided at the ends (0 with a single sample).
pub fn valve_voltages(input: &ValveInput, samples: &[Sample]) -> Vec<[f64; 3]> {
    let signed = |s: &Sample| -> [f64; 3] {
        std::array::from_fn(|j| {
            let v = s.state.vel[j];
            let x = s.hydraulics.valves[j].spool;
            if v > 0.0 {
                x
            } else if v < 0.0 {
                -x
            } else {
                0.0
            }
        })
    };
    let x: Vec<[f64; 3]> = samples.iter().map(signed).collect();
    let times: Vec<f64> = samples.iter().map(|s| s.t).collect();
    input_voltages(input, &times, &x)
}

/// Open-loop input voltages u = (x_s + τ ẋ_s) / K of the first-order valve model for spool
/// displacements `x` at `times` (any number of valves; V), ẋ_s the central difference over the
/// neighbouring times, one-sided at the ends (0 with a single time).
pub fn input_voltages<const N: usize>(input: &ValveInput, times: &[f64], x: &[[f64; N]]) -> Vec<[f64; N]> {
    let last = times.len().saturating_sub(1);
    (0..times.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(last));
            let dt = times[b] - times[a];
            std::array::from_fn(|j| {
                let rate = if dt > 0.0 { (x[b][j] - x[a][j]) / dt } else { 0.0 };
                input.voltage(x[i][j], rate)
            })
        })
        .collect()
}

/// Evaluates a trajectory sample by sample: torques, flows, operating point, k — the what-if
/// tool (same timing, another payload) and the source of every reported sample.
pub fn evaluate(machine: &Machine, trajectory: &Trajectory, payload_kg: f64, per_segment: usize) -> Vec<Sample> {
    let chain = machine.chain_with_payload(payload_kg.max(0.0));
    trajectory
        .sample_points(per_segment)
        .into_iter()
        .map(|(seg, tau)| {
            evaluate_state(
                machine,
                &chain,
                trajectory.time_of(seg, tau),
                trajectory.at_segment(seg, tau),
            )
        })
        .collect()
}

/// One instant through the linkage dynamics (2.1), the actuators (2.3–2.25), the steady-state
/// circuit (Sec. 3.2.1) and the tip-over margin: the sample at time `t` of the state `state`,
/// for `chain` (payload included).
pub fn evaluate_state(machine: &Machine, chain: &Chain, t: f64, state: JointState) -> Sample {
    let hyd = &machine.hydraulics;
    // Torques and the tip margin's base wrench from one recursion (Stability::margin_at's numbers).
    let (torque, base) = chain.inverse_dynamics_with_base(&state.pos, &state.vel, &state.acc, 1.0);
    let tip_margin = machine.stability.margin(&base, &chain.gravity);
    let d = hyd.demands(&state.pos, &state.vel, &torque);
    Sample {
        t,
        state,
        torque,
        xyz: machine.forward(&state.pos),
        xyz_vel: machine.kinematics.velocity(&state.pos, &state.vel),
        q_desired: [d[0].q_in, d[1].q_in, d[2].q_in],
        hydraulics: hyd.operating_point(&d),
        tip_margin,
        clearance_m: 0.0,
    }
}

/// Each sample's `clearance_m`: the least distance of the arm to `cell` at its pose (∞ when the
/// cell holds nothing the arm can reach); returns the samples' times, states and clearances for
/// [`ArmGeometry::check_measured_motion`].
pub(crate) fn measure_clearance(
    machine: &Machine,
    cell: &Cell,
    samples: &mut [Sample],
) -> Vec<(f64, JointState, Option<Clearance>)> {
    samples
        .iter_mut()
        .map(|s| {
            let c = machine.geometry.clearance(&machine.chain, cell, &s.state.pos);
            s.clearance_m = c.as_ref().map_or(f64::INFINITY, |c| c.distance_m);
            (s.t, s.state, c)
        })
        .collect()
}

/// Stage 4, check (ours, after Sec. 5.2's work cell): every reported sample's clearance, no
/// contact between them (`collision::swept` bounds the sweep), and no fence crossed.
pub(super) fn check_motion(input: &PlanInput, timed: &mut Timed) -> Result<()> {
    let (machine, margin_m) = (input.machine, input.req.options.clearance_margin_m);
    let (trajectory, law) = (&timed.trajectory, &timed.law);
    let measured = measure_clearance(machine, &input.cell, &mut timed.samples);
    if let Some(hit) = machine
        .geometry
        .check_measured_motion(&machine.chain, &input.cell, margin_m, &measured, &|t| {
            topp::state_at(trajectory, law, t)
        })
    {
        return Err(collision_error(hit, &timed.knot_times, margin_m));
    }
    // And against the preset's fences, as against an obstacle.
    if !input.fences.is_empty() {
        let states: Vec<(f64, JointState)> = measured.iter().map(|&(t, s, _)| (t, s)).collect();
        if let Some(c) = input
            .fences
            .check_motion(machine, &states, &|t| topp::state_at(trajectory, law, t))
        {
            return Err(crossing_error(c, &timed.knot_times));
        }
    }
    Ok(())
}

/// The error of a contact at time `hit.t` of a motion whose knots are passed at `knot_times`.
pub(crate) fn collision_error(hit: Contact, knot_times: &[f64], margin_m: f64) -> Error {
    Error::Collision {
        link: hit.clearance.link,
        obstacle: hit.clearance.obstacle,
        t_s: hit.t,
        knot: nearest_knot(knot_times, hit.t),
        clearance_m: hit.clearance.distance_m,
        margin_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The model's step response from rest, x_s(t) = 1 − e^{−t/τ} under a constant u = 1/K, gives
    /// back u = 1/K: to O(Δt²) inside (central differences), to O(Δt) at the ends (one-sided).
    #[test]
    fn step_response_gives_back_its_constant_voltage() {
        let input = ValveInput {
            gain_per_volt: 0.1,
            time_constant_s: 0.05,
        };
        let tau = input.time_constant_s;
        let dt = tau / 100.0;
        let samples: Vec<Sample> = (0..=500)
            .map(|i| {
                let t = i as f64 * dt;
                let mut s = Sample { t, ..Sample::default() };
                // Moving forward (the first sample from rest), the spool following the step response.
                s.state.vel = if i == 0 { [0.0; 3] } else { [1.0, 1.0, 1.0] };
                for v in &mut s.hydraulics.valves {
                    v.spool = 1.0 - (-t / tau).exp();
                }
                s
            })
            .collect();
        let u = valve_voltages(&input, &samples);
        let want = 1.0 / input.gain_per_volt;
        let central = (dt / tau).powi(2) / 6.0 / input.gain_per_volt;
        let one_sided = (dt / tau) / 2.0 / input.gain_per_volt;
        for (i, ui) in u.iter().enumerate() {
            let tol = if i == 0 || i == u.len() - 1 {
                1.5 * one_sided
            } else {
                1.5 * central
            };
            for v in ui {
                assert!((v - want).abs() <= tol, "sample {i}: {v} V, want {want} ± {tol}");
            }
        }
        // Moving the other way, the voltage changes sign.
        let back: Vec<Sample> = samples
            .iter()
            .map(|s| {
                let mut s = *s;
                s.state.vel = s.state.vel.map(|v| -v);
                s
            })
            .collect();
        let ub = valve_voltages(&input, &back);
        assert!((ub[250][1] + want).abs() <= 1.5 * central, "{}", ub[250][1]);
        // A spool standing still (saturated) over its neighbours: u = x_s / K exactly.
        let saturated: Vec<Sample> = back[..3]
            .iter()
            .map(|s| {
                let mut s = *s;
                s.state.vel = [-1.0, 1.0, 1.0];
                for v in &mut s.hydraulics.valves {
                    v.spool = 1.0;
                }
                s
            })
            .collect();
        assert_eq!(valve_voltages(&input, &saturated)[1], [-want, want, want]);
    }
}
