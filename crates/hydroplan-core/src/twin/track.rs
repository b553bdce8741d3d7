//! The twin's tracking controller (ours; the thesis applies its open-loop voltages "in
//! conjunction with feedback control", Sec. 3.2.1, and leaves that control open).
//!
//! Per joint, around the plan's open-loop voltage u_plan taken at the reference's progress s:
//!
//! u = u_plan(s) + kp e + ki ∫e + kv (ṡ θ̇_ref − θ̇) − kt (T − T_ref),  e = θ_ref(s) − θ,
//!
//! with T the hydraulic torque the chamber pressures put on the joint (eqs. 2.3, 2.20) and
//! T_ref the plan's torque (eq. 2.1) at s. The torque term is the load-pressure feedback of a
//! valve-controlled actuator: it damps the oil column's spring against the link's inertia, which
//! the angle and velocity terms alone cannot do through the valve's lag. Every measurement is
//! the joint's as it was [`TrackingGains::measurement_delay_s`] ago, through a first-order Padé
//! all-pass (one state per signal). The sum is taken in the spool's flow-making stroke (past
//! the dead band; that part scaled by ṡ, the flow the reference's slowed clock asks for) and
//! brought back through a smoothed dead-band inverse, so that a small
//! correction about neutral opens the valve; the integrators are held back by back-calculation
//! while a spool is at full stroke (anti-windup). The reference's clock runs at
//! ṡ = 1 / (1 + (lag / L)²) ≤ 1, lag the grapple's distance behind the reference along the
//! planned path: a machine that falls behind is waited for, on the path, at the price of
//! arriving later. Past the plan's end s stays at its end: the reference holds the last knot.

use super::model::{Drive, Reference, ix};
use crate::hydraulics::{Hydraulics, TrackingGains};
use crate::kinematics::{Joints, Kinematics};

/// Planned grapple speed (m/s) below which the direction of the lag fades out: a smooth
/// stand-in for "no direction" where the plan is at rest, a numerical choice of the controller.
const LAG_SPEED_FLOOR_M_S: f64 = 0.01;

/// What the controller reads: its gains, the plan as a reference, the plan's torques.
pub(super) struct Tracker<'a> {
    /// The circuit (for the valves' dead bands, the input stage and the actuators).
    pub hyd: &'a Hydraulics,
    /// The planned joint state at a planned time.
    pub reference: Reference<'a>,
    /// The arm's forward kinematics (for the lag along the path).
    pub kinematics: &'a Kinematics,
    /// The plan's motion time (s): the progress stops there.
    pub duration: f64,
    /// Times of the planned torques (s), increasing.
    pub times: Vec<f64>,
    /// The plan's joint torques at those times (N m), eq. (2.1).
    pub torques: Vec<Joints>,
}

/// The stroke where each valve's inlet starts to open (its dead band): the last point of the
/// inlet table's leading run of zero area.
pub(super) fn dead_bands(h: &Hydraulics) -> [f64; 3] {
    std::array::from_fn(|j| {
        h.valves[j]
            .inlet
            .points()
            .take_while(|&(_, a)| a <= 0.0)
            .last()
            .map_or(0.0, |(x, _)| x)
    })
}

/// At rest past the plan's end, the dead-band inverse's width as a share of the moving one's:
/// a numerical choice of the controller, chosen on the model like the width itself (narrower
/// hunts across the band with the measurement delay).
const HOLD_WIDTH_SHARE: f64 = 0.6;

/// The measured signals the controller reads: angles, velocities, hydraulic torques.
fn measured(h: &Hydraulics, y: &[f64]) -> [f64; 9] {
    let theta: Joints = std::array::from_fn(|j| y[ix::THETA + j]);
    let chambers: Vec<f64> = (0..6).map(|c| y[ix::PRESSURE + ix::PRESSURES - 6 + c]).collect();
    let jacobians = [h.boom.jacobian(theta[1]), h.stick.jacobian(theta[2])];
    let torque = super::model::actuator_torques(h, jacobians, y[ix::OMEGA], &chambers);
    std::array::from_fn(|i| match i {
        0..3 => theta[i],
        3..6 => y[ix::OMEGA + i - 3],
        _ => torque[i - 6],
    })
}

impl Tracker<'_> {
    /// The delay states at rest: each equal to its signal (SI state `y`).
    pub(super) fn initial_delay_states(&self, y: &[f64]) -> [f64; 9] {
        measured(self.hyd, y)
    }

    /// The plan's torque at planned time s, linearly interpolated (held at the ends).
    fn planned_torque(&self, s: f64) -> Joints {
        let i = self.times.partition_point(|&x| x <= s);
        if i == 0 {
            return self.torques[0];
        }
        if i >= self.times.len() {
            return self.torques[self.torques.len() - 1];
        }
        let (a, b) = (self.times[i - 1], self.times[i]);
        let w = (s - a) / (b - a);
        std::array::from_fn(|j| self.torques[i - 1][j] + w * (self.torques[i][j] - self.torques[i - 1][j]))
    }

    /// The controller at SI state `y`: writes the rates of its own states (integrators, progress,
    /// delay states) into `dy` and returns the open-loop voltages at the progress (for the
    /// cross-overs) and the main spools' targets (−1 … 1).
    pub(super) fn spool_targets(&self, y: &[f64], drive: &Drive, dy: &mut [f64]) -> ([f64; 5], [f64; 3]) {
        let g: &TrackingGains = &self.hyd.tracking;
        let input = &self.hyd.valve_input;
        // Padé (1,1) of e^(−sT): (T/2) ż = m − z, delayed m ≈ 2z − m.
        let now = measured(self.hyd, y);
        let half = 0.5 * g.measurement_delay_s;
        let mut seen = [0.0; 9];
        for i in 0..9 {
            let z = y[ix::MEASURED + i];
            dy[ix::MEASURED + i] = (now[i] - z) / half;
            seen[i] = 2.0 * z - now[i];
        }
        let theta: Joints = std::array::from_fn(|j| seen[j]);
        let omega: Joints = std::array::from_fn(|j| seen[3 + j]);
        let s = y[ix::PROGRESS].clamp(0.0, self.duration);
        let r = (self.reference)(s);
        // Progress: slow the reference's clock by the grapple's lag along the planned path.
        let rate = if y[ix::PROGRESS] < self.duration {
            let here = self.kinematics.forward(&theta);
            let there = self.kinematics.forward(&r.pos);
            let v = self.kinematics.velocity(&r.pos, &r.vel);
            let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let lag = (0..3).map(|i| (there[i] - here[i]) * v[i]).sum::<f64>() / (speed + LAG_SPEED_FLOOR_M_S);
            let x = lag.max(0.0) / g.lag_at_half_speed_m;
            1.0 / (1.0 + x * x)
        } else {
            0.0
        };
        dy[ix::PROGRESS] = rate;
        let torque_ref = self.planned_torque(s);
        let volts = drive.at(s);
        let band = dead_bands(self.hyd);
        let k = input.gain_per_volt;
        let mut targets = [0.0; 3];
        for j in 0..3 {
            let e = r.pos[j] - theta[j];
            let de = rate * r.vel[j] - omega[j];
            let dt = seen[6 + j] - torque_ref[j];
            let correction = g.kp[j] * e + g.kv[j] * de - g.kt[j] * dt;
            // The feedforward's flow-making stroke at the reference's pace (the plan's flow
            // times ṡ, as the velocity term's reference is), plus the correction and the
            // integral (in spool stroke), back through the smoothed dead-band inverse.
            let ff = k * volts[j];
            let ff_flow = rate * ff.signum() * (ff.abs() - band[j]).max(0.0);
            let v = ff_flow + k * correction + y[ix::INTEGRAL + j];
            // Past the plan's end (the clock stopped) the inverse narrows towards a step, so that
            // the small corrections that hold the grapple at its last knot leave the dead band
            // at once rather than creeping through its smoothed edge.
            let width = g.deadband_width * rate.max(HOLD_WIDTH_SHARE);
            let x = v + band[j] * (v / width).tanh();
            let x_sat = x.clamp(-1.0, 1.0);
            dy[ix::INTEGRAL + j] = k * g.ki[j] * e + (x_sat - x) / g.anti_windup_s;
            targets[j] = x_sat;
        }
        (volts, targets)
    }
}
