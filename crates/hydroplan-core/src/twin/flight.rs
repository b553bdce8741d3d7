//! Flying a plan: the plan's open-loop valve voltages (u = (x_s + τ ẋ_s) / K of its spools, the
//! remark closing Sec. 3.2.1) drive the dynamic model from the plan's start at rest, alone, with
//! a PI correction of each spool on its joint's angle, or as the feedforward of the tracking
//! controller ([`super::track`]); the flight runs on past the plan's end until the grapple
//! settles ([`MAX_SETTLE_S`] at most), the planned position held at the last knot. The simulated
//! motion is compared with the planned one sample by sample ([`super::metrics`]), and the
//! pumps' work is accounted for.

use diffsol::{NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod};

use super::metrics::{
    CONTOUR_WINDOW_S, MAX_SETTLE_S, PlannedPath, VALVE_PASSING_M3_S, arrival_time, distance, settle_index,
    swing_overrun, time_passing,
};
use super::model::{Drive, Model, drop_for, holding_pressures, ix, relief_settings, scales};
use super::track::Tracker;
use super::{EnergyBudget, EnergyTerm};
use crate::error::{Error, Result};
use crate::kinematics::Joints;
use crate::machine::Machine;
use crate::planner::{Plan, Sample, evaluate_state, input_voltages, valve_voltages};

/// Spacing of the grid the plan's valve voltages are taken on (s).
const DRIVE_STEP_S: f64 = 0.005;
/// Spacing of the reported samples (s).
const OUTPUT_STEP_S: f64 = 0.01;
/// Relative tolerance of the integration (every state, the energy quadratures included).
const RTOL: f64 = 1e-7;
/// Most solver steps per second of motion (a stalled integration stops with an error).
const MAX_STEPS_PER_S: f64 = 20_000.0;
/// Length of each stretch the flight is run on by past the plan's end while it waits to settle (s).
const SETTLE_CHUNK_S: f64 = 0.5;

/// How the spools are driven: open loop, or open loop with feedback (Sec. 2.2, 3.2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Feedback {
    /// The plan's open-loop voltages alone.
    None,
    /// The open-loop voltages plus a PI correction on each joint's angle error.
    Pi,
    /// The tracking controller (`twin/track.rs`): the open-loop voltages as feedforward plus
    /// feedback on the joints' angles, velocities and hydraulic torques, measured with a delay,
    /// the reference's clock slowed while the grapple lags.
    #[default]
    Track,
}

impl Feedback {
    /// The CLI's name: `none`, `pi` or `track`.
    pub fn name(self) -> &'static str {
        match self {
            Feedback::None => "none",
            Feedback::Pi => "pi",
            Feedback::Track => "track",
        }
    }
}

/// One reported instant of a flight (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlightSample {
    /// Time (s).
    pub t: f64,
    /// Simulated joint angles (rad).
    pub joints: Joints,
    /// Simulated grapple position (m), eq. (A.2).
    pub xyz: [f64; 3],
    /// Planned grapple position at the same time (m).
    pub planned_xyz: [f64; 3],
    /// Distance between the two (m).
    pub deviation_m: f64,
    /// Pump 1 and pump 2 pressures (Pa).
    pub p1: f64,
    /// Pump 2 pressure (Pa).
    pub p2: f64,
    /// Each pump's flow (m³/s).
    pub q_pump: f64,
    /// Flow of all relief valves together (m³/s).
    pub relief_flow: f64,
    /// Power of both pumps, (P1 + P2) Q (W).
    pub pump_power_w: f64,
    /// Highest pressure of any node: pump lines, passages, actuator ports (Pa).
    pub max_pressure: f64,
    /// Actuator port pressures (Pa): swing A (drives the swing left), swing B, boom cap, boom
    /// rod, stick cap, stick rod.
    pub chambers: [f64; 6],
    /// Simulated spools, signed (swing, boom, stick).
    pub spools: [f64; 3],
    /// Planned joint angles at the same time (rad; the last knot's past the plan's end).
    pub planned_joints: Joints,
    /// The reference's progress along the plan (s of planned time): the time itself, clamped
    /// to the plan's end, but for the tracking controller's slowed clock.
    pub progress_s: f64,
    /// Simulated grapple speed (m/s), eq. (A.2) differentiated.
    pub speed_m_s: f64,
    /// Contour deviation: distance to the nearest planned grapple point within
    /// [`CONTOUR_WINDOW_S`] of the progress (m).
    pub contour_m: f64,
    /// Flow of the make-up check valve that passes most (m³/s).
    pub makeup_flow: f64,
    /// Flow of the port relief valve that passes most (m³/s).
    pub port_relief_flow: f64,
}

/// A flown plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    /// Samples every 10 ms from the start to the plan's end, then on until the grapple settles
    /// (at most [`MAX_SETTLE_S`] more).
    pub samples: Vec<FlightSample>,
    /// The plan's motion time (s).
    pub motion_time_s: f64,
    /// How the spools were driven.
    pub feedback: Feedback,
    /// Largest grapple deviation from the plan over the plan's motion (m).
    pub max_deviation_m: f64,
    /// Root mean square of the deviation over the plan's motion (m).
    pub rms_deviation_m: f64,
    /// Deviation at the plan's end time (m).
    pub end_deviation_m: f64,
    /// Largest contour deviation, [`FlightSample::contour_m`] (m).
    pub max_contour_m: f64,
    /// Root mean square of the contour deviation over the samples (m).
    pub rms_contour_m: f64,
    /// First time the grapple is at the last knot and at rest ([`arrival_time`]; s).
    pub arrival_time_s: Option<f64>,
    /// When the grapple had settled past the reference's end ([`settle_index`]; s).
    pub settled_at_s: Option<f64>,
    /// Distance from the last knot once settled, or at the last sample if it never settles (m).
    pub end_error_m: f64,
    /// Largest swing overrun past the end of a monotone stretch of the planned swing
    /// ([`swing_overrun`]; rad).
    pub swing_overrun_rad: f64,
    /// Samples where a make-up check valve passes more than [`VALVE_PASSING_M3_S`].
    pub makeup_samples: usize,
    /// Samples where a port relief valve passes more than [`VALVE_PASSING_M3_S`].
    pub port_relief_samples: usize,
    /// Time a make-up check valve passes more than [`VALVE_PASSING_M3_S`] (s).
    pub makeup_s: f64,
    /// Time a port relief valve passes more than [`VALVE_PASSING_M3_S`] (s).
    pub port_relief_s: f64,
    /// Highest pressure anywhere in the circuit (Pa).
    pub max_pressure_pa: f64,
    /// Largest excess of any node's pressure over its relief setting (Pa; negative: never reached).
    pub max_over_relief_pa: f64,
    /// Where the pumps' work went over the plan's motion.
    pub energy: EnergyBudget,
    /// Solver steps taken.
    pub steps: usize,
}

/// The cross-over spools' open-loop voltages (boom cross-over, stick cross-over) at each sample.
fn cross_over_voltages(machine: &Machine, samples: &[Sample]) -> Vec<[f64; 2]> {
    let x: Vec<[f64; 2]> = samples
        .iter()
        .map(|s| std::array::from_fn(|i| s.hydraulics.crossover.valves[i].spool.clamp(0.0, 1.0)))
        .collect();
    let times: Vec<f64> = samples.iter().map(|s| s.t).collect();
    input_voltages(&machine.hydraulics.valve_input, &times, &x)
}

/// The compliance C = V / β of each pressure node (eq. 2.11): pump lines, passages, then each
/// actuator port, its hose plus the chamber at mid-stroke (the swing motor's own volume is in
/// its hose figure).
pub(super) fn compliances(machine: &Machine) -> [f64; ix::PRESSURES] {
    let h = &machine.hydraulics;
    let d = &h.dynamics;
    let beta = d.bulk_modulus;
    let (line, passage) = (d.pump_line_volume / beta, d.valve_passage_volume / beta);
    let port = |hose: f64, area: f64, stroke: f64| (hose + 0.5 * area * stroke) / beta;
    [
        line,
        line,
        passage,
        passage,
        passage,
        d.hose_volume[0] / beta,
        d.hose_volume[0] / beta,
        port(d.hose_volume[1], h.boom.area_cap, h.boom.stroke),
        port(d.hose_volume[1], h.boom.area_rod, h.boom.stroke),
        port(d.hose_volume[2], h.stick.area_cap, h.stick.stroke),
        port(d.hose_volume[2], h.stick.area_rod, h.stick.stroke),
    ]
}

/// The state at the plan's start: at rest, spools as planned, every open centre passing the
/// pumps' flow (the stand-by pressures), each actuator holding its load on one side.
pub(super) fn initial_state(machine: &Machine, model: &Model, first: &Sample) -> [f64; ix::N] {
    let h = &machine.hydraulics;
    let (k, pt, lam) = (h.k, h.p_tank, h.dynamics.laminar_below);
    let mut y = [0.0; ix::N];
    let theta = first.state.pos;
    for j in 0..3 {
        y[ix::THETA + j] = theta[j];
        // The plan's own spool: at rest, in the dead band (the voltage there also carries the
        // rate that takes the spool out of it).
        let v = first.state.vel[j];
        y[ix::SPOOL + j] = if v == 0.0 {
            0.0
        } else {
            v.signum() * first.hydraulics.valves[j].spool
        };
    }
    let centre = |j: usize| k * h.valves[j].bypass.eval(y[ix::SPOOL + j].abs().min(1.0));
    let xo_centre = |i: usize| {
        h.crossover
            .as_ref()
            .filter(|_| model.crossover)
            .map_or(f64::INFINITY, |xo| k * xo.valves[i].bypass.eval(0.0))
    };
    // Pumps on their curve at the stand-by pressures: q = f(P1 + P2), a fixed point.
    let mut q = h.pump.max_flow();
    let mut nodes = [pt; 5];
    for _ in 0..100 {
        let past_boom = pt + drop_for(q, xo_centre(1), lam);
        let past_stick = pt + drop_for(q, xo_centre(0), lam);
        let p_stick = past_stick + drop_for(q, centre(2), lam);
        let p2 = p_stick + drop_for(q, centre(0), lam);
        let p1 = past_boom + drop_for(q, centre(1), lam);
        // A centre shut at the start (a spool at full stroke) leaves the pumps at relief.
        let cap = |p: f64| p.min(h.main_relief);
        nodes = [
            cap(p1),
            cap(p2),
            cap(p_stick),
            if model.crossover { cap(past_boom) } else { pt },
            if model.crossover { cap(past_stick) } else { pt },
        ];
        let next = h.pump.flow(p1 + p2);
        if (next - q).abs() <= 1e-15 {
            break;
        }
        q = next;
    }
    y[ix::Q_PUMP] = q;
    let hold = model.chain.inverse_dynamics(&theta, &[0.0; 3], &[0.0; 3], 1.0);
    let chambers = holding_pressures(h, &theta, &hold);
    for (i, p) in nodes.iter().chain(chambers.iter()).enumerate() {
        y[ix::PRESSURE + i] = *p;
    }
    let sc = scales();
    std::array::from_fn(|i| y[i] / sc[i])
}

/// Flies `plan` through the dynamic model (with the cross-overs as the plan was made), its
/// spools driven by the plan's open-loop voltages, with `feedback`; past the plan's end it
/// runs on until the grapple settles, [`MAX_SETTLE_S`] at most.
pub fn fly(machine: &Machine, plan: &Plan, feedback: Feedback) -> Result<Flight> {
    let machine = &*plan.circuit_machine(machine);
    let h = &machine.hydraulics;
    let chain = machine.chain_with_payload(plan.payload_kg.max(0.0));
    let duration = plan.duration();
    let grid = (duration / DRIVE_STEP_S).ceil().max(1.0) as usize;
    let times: Vec<f64> = (0..=grid).map(|i| duration * i as f64 / grid as f64).collect();
    let samples: Vec<Sample> = times
        .iter()
        .map(|&t| evaluate_state(machine, &chain, t, plan.at(t)))
        .collect();
    let main = valve_voltages(&h.valve_input, &samples);
    let xo = cross_over_voltages(machine, &samples);
    let mut volts: Vec<[f64; 5]> = main
        .iter()
        .zip(&xo)
        .map(|(m, x)| [m[0], m[1], m[2], x[0], x[1]])
        .collect();
    // At and past the plan's end the spools hold where the plan left them, x_s / K without the
    // one-sided rate term of the last step (held, that lead would drive the closed spools open
    // the other way).
    if let (Some(end), Some(last)) = (samples.last(), volts.last_mut()) {
        let gain = h.valve_input.gain_per_volt;
        let main_end: [f64; 3] = std::array::from_fn(|j| {
            let v = end.state.vel[j];
            if v == 0.0 {
                0.0
            } else {
                v.signum() * end.hydraulics.valves[j].spool / gain
            }
        });
        let xo_end: [f64; 2] = std::array::from_fn(|i| end.hydraulics.crossover.valves[i].spool.clamp(0.0, 1.0) / gain);
        *last = [main_end[0], main_end[1], main_end[2], xo_end[0], xo_end[1]];
    }
    let reference = |t: f64| plan.at(t.clamp(0.0, duration));
    let tracker = Tracker {
        hyd: h,
        reference: &reference,
        kinematics: &machine.kinematics,
        duration,
        times: times.clone(),
        torques: samples.iter().map(|s| s.torque).collect(),
    };
    let model = Model {
        hyd: h,
        chain: &chain,
        drive: Drive {
            times: times.clone(),
            volts,
        },
        reference: (feedback == Feedback::Pi).then_some(&reference as _),
        track: (feedback == Feedback::Track).then_some(&tracker),
        compliance: compliances(machine),
        crossover: h.crossover_on(),
    };
    let mut y0 = initial_state(machine, &model, &samples[0]);
    let sc = scales();
    if feedback == Feedback::Track {
        let si: Vec<f64> = (0..ix::N).map(|i| y0[i] * sc[i]).collect();
        for (i, m) in tracker.initial_delay_states(&si).iter().enumerate() {
            y0[ix::MEASURED + i] = m / sc[ix::MEASURED + i];
        }
    }
    let outputs = (duration / OUTPUT_STEP_S).ceil().max(1.0) as usize;
    let t_out: Vec<f64> = (0..=outputs).map(|i| duration * i as f64 / outputs as f64).collect();
    let kin = &machine.kinematics;
    let progress = |t: f64, y: &[f64; ix::N]| {
        if feedback == Feedback::Track {
            y[ix::PROGRESS].min(duration)
        } else {
            t.min(duration)
        }
    };
    let speed = |y: &[f64; ix::N]| {
        let theta: Joints = std::array::from_fn(|j| y[ix::THETA + j]);
        let omega: Joints = std::array::from_fn(|j| y[ix::OMEGA + j]);
        let v = kin.velocity(&theta, &omega);
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
    };
    // The flight may stop once the grapple has been at rest for the hold past the reference's end.
    let settled = |ts: &[f64], ys: &[[f64; ix::N]]| {
        let end = ts
            .iter()
            .zip(ys)
            .find(|(t, y)| progress(**t, y) >= duration)
            .map(|(t, _)| *t);
        let still: Vec<FlightSample> = ts
            .iter()
            .zip(ys)
            .map(|(t, y)| FlightSample {
                t: *t,
                speed_m_s: speed(y),
                ..FlightSample::default()
            })
            .collect();
        end.and_then(|from| settle_index(&still, from.max(duration)))
    };
    let (mut columns, steps, mut t_all) = integrate(&model, &y0, &t_out, &settled)?;
    if let Some(last) = settled(&t_all, &columns) {
        columns.truncate(last + 1);
        t_all.truncate(last + 1);
    }
    let mut out = Vec::with_capacity(columns.len());
    let mut max_over_relief = f64::NEG_INFINITY;
    let reliefs = relief_settings(h);
    let path = PlannedPath::new(times.clone(), samples.iter().map(|s| s.xyz).collect());
    for (t, y) in t_all.iter().zip(&columns) {
        let mut dy = [0.0; ix::N];
        let aux = model.rhs(*t, y, &mut dy);
        let joints: Joints = std::array::from_fn(|j| y[ix::THETA + j]);
        let xyz = machine.kinematics.forward(&joints);
        let planned_joints = plan.at(t.min(duration)).pos;
        let planned_xyz = machine.kinematics.forward(&planned_joints);
        let pressures: Vec<f64> = (0..ix::PRESSURES)
            .map(|i| y[ix::PRESSURE + i] * sc[ix::PRESSURE + i])
            .collect();
        for (p, r) in pressures.iter().zip(&reliefs) {
            max_over_relief = max_over_relief.max(p - r);
        }
        let progress_s = progress(*t, y);
        out.push(FlightSample {
            t: *t,
            joints,
            xyz,
            planned_xyz,
            deviation_m: distance(&xyz, &planned_xyz),
            p1: pressures[0],
            p2: pressures[1],
            q_pump: y[ix::Q_PUMP] * sc[ix::Q_PUMP],
            relief_flow: aux.relief_flow,
            pump_power_w: aux.pump_power,
            max_pressure: pressures.iter().fold(f64::NEG_INFINITY, |m, p| m.max(*p)),
            chambers: std::array::from_fn(|c| pressures[ix::PRESSURES - 6 + c]),
            spools: std::array::from_fn(|j| y[ix::SPOOL + j]),
            planned_joints,
            progress_s,
            speed_m_s: speed(y),
            contour_m: path.contour_distance(&xyz, progress_s, CONTOUR_WINDOW_S),
            makeup_flow: aux.makeup_max,
            port_relief_flow: aux.port_relief_max,
        });
    }
    // The energy account and the deviation are the plan's motion's, as before the run-on.
    let motion = &out[..=outputs.min(out.len() - 1)];
    let (first, last) = (&columns[0], &columns[outputs.min(columns.len() - 1)]);
    let term = |e: EnergyTerm| (last[ix::ENERGY + e as usize] - first[ix::ENERGY + e as usize]) * 1e3;
    let ((k0, u0), (k1, u1)) = (model.mechanical_energy(first), model.mechanical_energy(last));
    let energy = EnergyBudget {
        pump_work_j: term(EnergyTerm::PumpWork),
        metering_j: term(EnergyTerm::Metering),
        open_centres_j: term(EnergyTerm::OpenCentres),
        relief_j: term(EnergyTerm::Relief),
        make_up_j: term(EnergyTerm::MakeUp),
        return_line_j: term(EnergyTerm::ReturnLine),
        damping_j: term(EnergyTerm::Damping),
        oil_stored_j: model.oil_energy(last) - model.oil_energy(first),
        kinetic_j: k1 - k0,
        potential_j: u1 - u0,
    };
    let rms = |v: &mut dyn Iterator<Item = f64>| {
        let (sum, n) = v.fold((0.0, 0usize), |(s, n), d| (s + d * d, n + 1));
        (sum / n.max(1) as f64).sqrt()
    };
    let max = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0_f64, f64::max);
    let end_knot = machine.kinematics.forward(&plan.at(duration).pos);
    let settle = settled(&t_all, &columns);
    let at_rest = settle.map_or(&out[out.len() - 1], |i| &out[i]);
    let (makeup_samples, makeup_s) = time_passing(&out, |s| s.makeup_flow > VALVE_PASSING_M3_S);
    let (port_relief_samples, port_relief_s) = time_passing(&out, |s| s.port_relief_flow > VALVE_PASSING_M3_S);
    Ok(Flight {
        motion_time_s: duration,
        feedback,
        max_deviation_m: max(&mut motion.iter().map(|s| s.deviation_m)),
        rms_deviation_m: rms(&mut motion.iter().map(|s| s.deviation_m)),
        end_deviation_m: motion.last().map_or(0.0, |s| s.deviation_m),
        max_contour_m: max(&mut out.iter().map(|s| s.contour_m)),
        rms_contour_m: rms(&mut out.iter().map(|s| s.contour_m)),
        arrival_time_s: arrival_time(&out, &end_knot),
        settled_at_s: settle.map(|i| out[i].t),
        end_error_m: distance(&at_rest.xyz, &end_knot),
        swing_overrun_rad: swing_overrun(&out),
        makeup_samples,
        port_relief_samples,
        makeup_s,
        port_relief_s,
        max_pressure_pa: out.iter().fold(f64::NEG_INFINITY, |m, s| m.max(s.max_pressure)),
        max_over_relief_pa: max_over_relief,
        energy,
        steps,
        samples: out,
    })
}

/// The stop test of [`integrate`]'s run-on: given the output times and states so far, the
/// index of the output where the flight may end, if it may.
pub(super) type Settled<'a> = &'a dyn Fn(&[f64], &[[f64; ix::N]]) -> Option<usize>;

/// Integrates `model` from `y0` (scaled state) at `t_out[0]` and reports the state at each of
/// `t_out` (increasing, the first the start), then on in stretches of [`SETTLE_CHUNK_S`] at the
/// same spacing until `settled` says the flight may end or [`MAX_SETTLE_S`] have passed; with
/// the solver's step count and every output time.
pub(super) fn integrate(
    model: &Model,
    y0: &[f64; ix::N],
    t_out: &[f64],
    settled: Settled,
) -> Result<(Vec<[f64; ix::N]>, usize, Vec<f64>)> {
    let atol: Vec<f64> = (0..ix::N)
        .map(|i| match i {
            i if i < ix::SPOOL => 1e-8,
            i if i < ix::PRESSURE => 1e-7,
            i if i < ix::INTEGRAL => 1e-6,
            i if i < ix::ENERGY => 1e-9,
            i if i < ix::PROGRESS => 1e-7,
            ix::PROGRESS => 1e-8,
            i if i < ix::MEASURED + 3 => 1e-8,
            i if i < ix::MEASURED + 6 => 1e-7,
            _ => 1e-6,
        })
        .collect();
    // Columns of the Jacobian that nothing reads are zero: the energy quadratures always, the
    // controller's states when it is off.
    let unread_from = if model.track.is_some() { ix::ENERGY } else { ix::UNREAD };
    let unread = |i: usize| (ix::ENERGY..ix::PROGRESS).contains(&i) || i >= unread_from;
    let jacobian_base = std::cell::RefCell::new((Vec::<f64>::new(), vec![0.0; ix::N]));
    let rhs = |x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| {
        model.rhs(t, x, y);
    };
    // Jacobian–vector product by a forward difference, the base point's value kept between the
    // columns diffsol asks for at one point.
    let jvp = |x: &[f64], _p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
        let vmax = v
            .iter()
            .enumerate()
            .filter(|(i, _)| !unread(*i))
            .fold(0.0f64, |m, (_, a)| m.max(a.abs()));
        if vmax == 0.0 {
            y.fill(0.0);
            return;
        }
        let mut base = jacobian_base.borrow_mut();
        if base.0.as_slice() != x {
            base.0 = x.to_vec();
            model.rhs(t, x, &mut base.1);
        }
        let xmax = x.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        let eps = 1.5e-8 * (1.0 + xmax) / vmax;
        let shifted: Vec<f64> = x
            .iter()
            .zip(v)
            .enumerate()
            .map(|(i, (a, b))| if unread(i) { *a } else { a + eps * b })
            .collect();
        let mut f = vec![0.0; ix::N];
        model.rhs(t, &shifted, &mut f);
        for i in 0..ix::N {
            y[i] = (f[i] - base.1[i]) / eps;
        }
    };
    let t0 = t_out[0];
    let stop = |t: f64, reason: String| Error::Simulation { t_s: t, reason };
    let start = *y0;
    let mut problem = OdeBuilder::<NalgebraMat<f64>>::new()
        .t0(t0)
        .rtol(RTOL)
        .atol(atol)
        .h0(1e-5)
        .rhs_implicit(rhs, jvp)
        .init(move |_p, _t, y: &mut [f64]| y.copy_from_slice(&start), ix::N)
        .build()
        .map_err(|e| stop(t0, e.to_string()))?;
    let end = t_out.last().copied().unwrap_or(t0);
    let span = end - t0 + MAX_SETTLE_S;
    problem.ode_options.max_number_timesteps = (MAX_STEPS_PER_S * span.max(1.0)) as usize;
    let mut solver = problem.bdf::<NalgebraLU<f64>>().map_err(|e| stop(t0, e.to_string()))?;
    let mut columns: Vec<[f64; ix::N]> = vec![*y0];
    let mut times: Vec<f64> = vec![t0];
    let mut next: Vec<f64> = t_out[1..].to_vec();
    let chunk = (SETTLE_CHUNK_S / OUTPUT_STEP_S).round() as usize;
    let last_out = (MAX_SETTLE_S / OUTPUT_STEP_S).round() as usize;
    let mut run_on = 0;
    while !next.is_empty() {
        let (ys, _) = solver
            .solve_dense(&next)
            .map_err(|e| stop(solver.state().t, e.to_string()))?;
        columns.extend((0..next.len()).map(|c| std::array::from_fn(|i| ys[(i, c)])));
        times.append(&mut next);
        if run_on >= last_out || settled(&times, &columns).is_some() {
            break;
        }
        let upto = (run_on + chunk).min(last_out);
        next = (run_on + 1..=upto).map(|k| end + k as f64 * OUTPUT_STEP_S).collect();
        run_on = upto;
    }
    let steps = solver.get_statistics().number_of_steps;
    Ok((columns, steps, times))
}

impl Flight {
    /// Fuel the engine burns over the plan's motion (g): the pumps' power at each sample through
    /// the engine's fuel map.
    pub fn fuel_g(&self, engine: &crate::machine::Engine) -> f64 {
        let power: Vec<(f64, f64)> = self
            .samples
            .iter()
            .take_while(|s| s.t <= self.motion_time_s + 1e-9)
            .map(|s| (s.t, s.pump_power_w))
            .collect();
        engine.fuel_g(&power)
    }
}
