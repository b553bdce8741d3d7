//! Command shaping near the fences (see the module header of `fences/`): a joint-velocity command
//! towards a fence scaled by d / b and stopped within the stop tolerance, for the jog of teach and
//! the spools of teleop.

use crate::dynamics::Chain;
use crate::kinematics::Joints;
use crate::machine::Machine;
use crate::teleop::{JogStep, TeleopState, jog};

use super::{Fences, SWING_MIN};

/// How much of a joint-velocity command is left near the fences (see the module header).
#[derive(Debug, Clone, PartialEq)]
pub struct CommandScale {
    /// Factor in [0, 1] the command is multiplied by.
    pub factor: f64,
    /// The fence that sets it, where it is below 1.
    pub fence: Option<String>,
}

/// Largest joint step (rad) over which [`Fences::command_scale`] tells approach from retreat:
/// the farthest arm point moves about a tenth of a millimetre.
const PROBE_STEP_RAD: f64 = 1e-5;
/// A distance change smaller than this over the probe step is neither approach nor retreat (m).
const PROBE_NOISE_M: f64 = 1e-10;
/// Longest joint step of one unscaled sub-step of [`Fences::jog`] (rad): the farthest arm point
/// moves a few centimetres, well within any braking distance, and scaled by d / b a small share
/// of the distance d left.
const JOG_SUBSTEP_RAD: f64 = 0.002;

/// Halvings of the spool factor in [`Fences::teleop_spools`]: σ to 2⁻²⁰ of the stroke.
const TELEOP_BISECTIONS: usize = 20;

impl Fences {
    /// The factor in [0, 1] a joint-velocity command `qd` (rad/s, any scale: only its direction
    /// matters) at joint angles `q` is scaled by (see the module header): the least over the
    /// fences it approaches of d / b, 0 within the stop tolerance or beyond; 1 far from every
    /// fence or moving away.
    pub fn command_scale(&self, machine: &Machine, q: &Joints, qd: &Joints) -> CommandScale {
        let mut out = CommandScale {
            factor: 1.0,
            fence: None,
        };
        let fastest = qd.iter().map(|v| v.abs()).fold(0.0, f64::max);
        if !(fastest > 0.0 && fastest.is_finite()) {
            return out;
        }
        let h = PROBE_STEP_RAD / fastest;
        let ahead: Joints = std::array::from_fn(|j| q[j] + h * qd[j]);
        let (b, tol) = (self.braking_distance_m, self.stop_tolerance_m);
        let mut take = |d: f64, approaching: bool, name: &str| {
            if !approaching {
                return;
            }
            let f = if d <= tol { 0.0 } else { (d / b).min(1.0) };
            if f < out.factor {
                out = CommandScale {
                    factor: f,
                    fence: Some(name.to_string()),
                };
            }
        };
        let (geometry, chain) = (&machine.geometry, &machine.chain);
        let here = self.pair_distances(geometry, chain, q);
        let there = self.pair_distances(geometry, chain, &ahead);
        for ((wall, _, d), (_, _, d_ahead)) in here.iter().zip(&there) {
            if *d < b {
                take(*d, *d_ahead < *d - PROBE_NOISE_M, &self.walls[*wall].name);
            }
        }
        for now in self.swing_distances(machine, q) {
            // Towards the limit is the angle's own direction, whatever the radius does.
            let towards = if now.name == SWING_MIN {
                qd[0] < 0.0
            } else {
                qd[0] > 0.0
            };
            if now.distance_m < b {
                take(now.distance_m, towards, &now.name);
            }
        }
        out
    }

    /// [`teleop::jog`](crate::teleop::jog) within the fences: the end-effector velocity `v` (m/s)
    /// for `dt` s from `q`, in sub-steps each scaled by [`Fences::command_scale`] of the joint
    /// rates the jog takes there, so the arm slows near a fence and stops at it. Returns the step
    /// and the least scale met.
    pub fn jog(
        &self,
        machine: &Machine,
        q: &Joints,
        v: [f64; 3],
        dt: f64,
        max_rate: [f64; 3],
    ) -> (JogStep, CommandScale) {
        let kin = &machine.kinematics;
        let mut least = CommandScale {
            factor: 1.0,
            fence: None,
        };
        let mut step = JogStep {
            q: *q,
            xyz: kin.forward(q),
            blocked: [false; 3],
        };
        if !(dt > 0.0 && dt.is_finite()) {
            return (step, least);
        }
        let mut blocked = [false; 3];
        let mut left = dt;
        while left > 1e-12 {
            // The joint rates the jog would take here, over a short probe.
            let probe = jog(kin, &step.q, v, 1e-3, max_rate);
            let rate: Joints = std::array::from_fn(|j| (probe.q[j] - step.q[j]) / 1e-3);
            let fastest = rate.iter().map(|r| r.abs()).fold(0.0, f64::max);
            if !(fastest > 1e-12) {
                // Held by a joint limit, not a fence: say which, as the plain jog does.
                for j in 0..3 {
                    blocked[j] |= probe.blocked[j];
                }
                break;
            }
            let scale = self.command_scale(machine, &step.q, &rate);
            if scale.factor < least.factor {
                least = scale.clone();
            }
            if scale.factor <= 0.0 {
                break;
            }
            // The sub-step's length from the unscaled rate: near a fence each moves the arm a
            // small share of the distance left.
            let sub = left.min(JOG_SUBSTEP_RAD / fastest);
            let next = jog(kin, &step.q, v.map(|c| c * scale.factor), sub, max_rate);
            for j in 0..3 {
                blocked[j] |= next.blocked[j];
            }
            step = next;
            left -= sub;
        }
        step.blocked = blocked;
        (step, least)
    }

    /// Spool commands for teleop within the fences: the levers' `spools` (as
    /// [`teleop_step`](crate::teleop::teleop_step) takes them) scaled by one factor σ ∈ [0, 1],
    /// the largest whose joint velocity from the valves (the forward solve at the present loads)
    /// is no faster than [`Fences::command_scale`] of the unscaled one allows. The velocity, not
    /// the spool, is scaled: an open-centre valve moves nothing below a part of its stroke, so a
    /// spool scaled by d / b would stop the arm well before the fence. Returns the spools and the
    /// scale.
    pub fn teleop_spools(
        &self,
        machine: &Machine,
        chain: &Chain,
        state: &TeleopState,
        spools: [f64; 3],
    ) -> ([f64; 3], CommandScale) {
        let hyd = &machine.hydraulics;
        let q = state.q;
        let torque = chain.inverse_dynamics(&q, &state.qd, &[0.0; 3], 1.0);
        let velocity = |sigma: f64| {
            let s = spools.map(|v| v * sigma);
            hyd.forward(s, &hyd.unit_demands(s, &q, &torque)).joint_velocity
        };
        let full = velocity(1.0);
        let scale = self.command_scale(machine, &q, &full);
        if scale.factor >= 1.0 {
            return (spools, scale);
        }
        if scale.factor <= 0.0 {
            return ([0.0; 3], scale);
        }
        let speed = |v: &Joints| v.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let target = scale.factor * speed(&full);
        // The delivered speed grows with the spools' stroke: bisect for the largest σ within it.
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..TELEOP_BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if speed(&velocity(mid)) <= target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (spools.map(|v| v * lo), scale)
    }
}
