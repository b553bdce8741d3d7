//! Teaching and teleoperation (ours, not the thesis's): resolved-rate jogging of the end-effector
//! through the Jacobian of eq. (A.2), and the machine driven by spool commands through the
//! circuit's forward steady-state solve ([`Hydraulics::forward`], Sec. 3.2.1 run the other way).

use nalgebra::{Matrix3, Vector3};

use crate::dynamics::Chain;
use crate::hydraulics::{ForwardState, Hydraulics, scaling_factors};
use crate::kinematics::{Joints, Kinematics};

/// Damping ρ of the least-squares jog (m): θ̇ = Jᵀ (J Jᵀ + ρ² I)⁻¹ v. It only matters within
/// about ρ of a singular pose (the end-effector over the swing axis); elsewhere J is inverted.
pub const JOG_DAMPING_M: f64 = 0.02;

/// Largest joint step of one jog sub-step (rad), so a long frame never jumps.
const MAX_SUBSTEP_RAD: f64 = 0.01;

/// Within this angle of a limit (rad, 3°) a joint driven towards it slows the whole jog in
/// proportion to what is left, down to `JOG_CREEP` of the speed, so the arm eases onto the
/// limit instead of hitting it at full speed.
pub const JOG_SLOW_ZONE_RAD: f64 = 3.0 * std::f64::consts::PI / 180.0;
/// Fraction of the jog speed kept at the very limit, so the limit is reached in finite time.
const JOG_CREEP: f64 = 0.2;

/// One resolved-rate jog: where the arm went and which joints a limit stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JogStep {
    /// Joint angles after the step (rad), always within the limits.
    pub q: Joints,
    /// End-effector position after the step (m), eq. (A.2).
    pub xyz: [f64; 3],
    /// Joints held at a limit during the step.
    pub blocked: [bool; 3],
}

/// Damped least-squares joint rates for end-effector velocity `v`, using only the joints in
/// `free`: θ̇ = Jᵀ (J Jᵀ + ρ² I)⁻¹ v with the held joints' columns zeroed.
fn resolved_rates(kin: &Kinematics, q: &Joints, v: &[f64; 3], free: [bool; 3]) -> Joints {
    let jac = kin.jacobian(q);
    let mut j = Matrix3::from_fn(|r, c| jac[r][c]);
    for (c, f) in free.iter().enumerate() {
        if !f {
            j.set_column(c, &Vector3::zeros());
        }
    }
    let a = j * j.transpose() + Matrix3::identity() * JOG_DAMPING_M * JOG_DAMPING_M;
    let Some(inv) = a.try_inverse() else { return [0.0; 3] };
    let qd = j.transpose() * inv * Vector3::from(*v);
    [qd[0], qd[1], qd[2]]
}

/// Resolved-rate jog of the end-effector at velocity `v` (m/s, base frame) for `dt` s from `q`:
/// joint rates from the inverse of the Jacobian of eq. (A.2), scaled so no joint exceeds
/// `max_rate` (rad/s), integrated in small sub-steps; within [`JOG_SLOW_ZONE_RAD`] of a limit
/// the jog slows, a joint that reaches its limit is held there and the others carry on as well
/// as they can, so the arm slows and stops at limits and never leaves the workspace.
pub fn jog(kin: &Kinematics, q: &Joints, v: [f64; 3], dt: f64, max_rate: [f64; 3]) -> JogStep {
    let mut q = *q;
    let mut blocked = [false; 3];
    let speed = v.iter().map(|c| c * c).sum::<f64>().sqrt();
    if dt.is_nan() || dt <= 0.0 || !speed.is_finite() || speed == 0.0 {
        return JogStep {
            q,
            xyz: kin.forward(&q),
            blocked,
        };
    }
    let mut left = dt;
    while left > 1e-12 {
        // Joints that sit at a limit and would be driven past it are held.
        let mut free = [true; 3];
        let mut qd = resolved_rates(kin, &q, &v, free);
        for _ in 0..3 {
            let mut changed = false;
            for j in 0..3 {
                if free[j] && kin.limits[j].is_some_and(|lim| lim.holds(q[j], qd[j])) {
                    free[j] = false;
                    blocked[j] = true;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
            qd = resolved_rates(kin, &q, &v, free);
        }
        // No joint faster than its rate limit.
        let over = (0..3).map(|j| qd[j].abs() / max_rate[j].max(1e-9)).fold(1.0, f64::max);
        // Ease onto a limit a joint is approaching.
        let ease = (0..3)
            .filter_map(|j| {
                let lim = kin.limits[j]?;
                let left = if qd[j] > 0.0 {
                    lim.max - q[j]
                } else if qd[j] < 0.0 {
                    q[j] - lim.min
                } else {
                    return None;
                };
                Some((left / JOG_SLOW_ZONE_RAD).clamp(JOG_CREEP, 1.0))
            })
            .fold(1.0, f64::min);
        qd = qd.map(|r| r * ease / over);
        let fastest = qd.iter().map(|r| r.abs()).fold(0.0, f64::max);
        if fastest < 1e-12 {
            break;
        }
        let mut step = left.min(MAX_SUBSTEP_RAD / fastest);
        // Stop exactly at the first limit reached in this sub-step.
        for j in 0..3 {
            if let Some(lim) = kin.limits[j] {
                let to = if qd[j] > 0.0 { lim.max } else { lim.min };
                if qd[j] != 0.0 {
                    let t = (to - q[j]) / qd[j];
                    if t >= 0.0 && t < step {
                        step = t.max(0.0);
                    }
                }
            }
        }
        for j in 0..3 {
            q[j] += qd[j] * step;
            if let Some(lim) = kin.limits[j] {
                q[j] = q[j].clamp(lim.min, lim.max);
            }
        }
        left -= step.max(1e-6);
    }
    JogStep {
        q,
        xyz: kin.forward(&q),
        blocked,
    }
}

/// The machine's state in teleoperation: joint angles and the velocities the valves deliver.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TeleopState {
    /// θ (rad).
    pub q: Joints,
    /// θ̇ (rad/s) of the last step.
    pub qd: Joints,
}

/// One teleoperation step: the state after it and the circuit's operating point during it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeleopStep {
    /// State after the step.
    pub state: TeleopState,
    /// Spool commands as applied (a lever pushing a joint into its limit counts as neutral).
    pub spools: [f64; 3],
    /// Joint torques the actuators hold, eq. (2.1) with θ̈ = 0 (quasi-steady), N m.
    pub torque: Joints,
    /// The circuit at these spools and loads: flows, pressures, velocities.
    pub circuit: ForwardState,
    /// Joint velocity each lever would give on its own, the others neutral (rad/s): what the
    /// operator asks of that joint.
    pub alone: Joints,
    /// Inflow each lever would take on its own (m³/s): the operator's desired flows.
    pub q_alone: [f64; 3],
    /// Joints stopped at a limit during the step.
    pub blocked: [bool; 3],
}

impl TeleopStep {
    /// The thesis's scaling factors k1, k2, k (eqs. 3.8–3.11) of the operator's desired flows
    /// ([`TeleopStep::q_alone`]) against the pump flow at the present pressures.
    pub fn k_factors(&self) -> (f64, f64, f64) {
        let q = &self.q_alone;
        scaling_factors(self.circuit.q_pump, q[0], q[1], q[2])
    }
}

/// The torque range each actuator can apply at θ (N m), from its relief pressure: swing
/// ±η (P_relief,swing − P_tank) D_m n (eqs. 2.19–2.20 with the drive's mechanical efficiency η:
/// the torque it delivers), cylinders F·J with F from the main relief
/// on the cap side (extending) or the rod side (retracting), eqs. (2.3) and (2.8).
pub fn torque_range(hyd: &Hydraulics, q: &Joints) -> [(f64, f64); 3] {
    let sw = &hyd.swing;
    let t_sw = sw.mechanical_efficiency * (sw.relief - hyd.p_tank) * sw.displacement * sw.gear_ratio;
    let cyl = |c: &crate::actuator::Cylinder, theta: f64| {
        let j = c.jacobian(theta);
        let extend = (hyd.main_relief * c.area_cap - hyd.p_tank * c.area_rod) * j;
        let retract = -(hyd.main_relief * c.area_rod - hyd.p_tank * c.area_cap) * j;
        (extend.min(retract), extend.max(retract))
    };
    [(-t_sw, t_sw), cyl(&hyd.boom, q[1]), cyl(&hyd.stick, q[2])]
}

/// Drives the machine for `dt` s with spool commands `spools` (−1 … 1, swing, boom, stick;
/// positive moves a joint towards larger θ). The valves' steady-state velocities come from the
/// forward solve (pump limit, swing-over-stick priority, payload in `chain`) against the loads
/// C(θ, θ̇) + G(θ) of eq. (2.1); each joint's velocity approaches its steady-state one no faster
/// than the relief-limited actuator torque ([`torque_range`]) can accelerate the link inertia
/// M_jj(θ); then θ += θ̇ dt, each joint held at its limits.
pub fn teleop_step(
    hyd: &Hydraulics,
    kin: &Kinematics,
    chain: &Chain,
    state: &TeleopState,
    spools: [f64; 3],
    dt: f64,
) -> TeleopStep {
    let q = state.q;
    let mut spools = spools.map(|s| if s.is_finite() { s.clamp(-1.0, 1.0) } else { 0.0 });
    for j in 0..3 {
        if kin.limits[j].is_some_and(|lim| lim.holds(q[j], spools[j])) {
            spools[j] = 0.0;
        }
    }
    let torque = chain.inverse_dynamics(&q, &state.qd, &[0.0; 3], 1.0);
    let circuit = hyd.forward(spools, &hyd.unit_demands(spools, &q, &torque));
    let mut alone = [0.0; 3];
    let mut q_alone = [0.0; 3];
    for j in 0..3 {
        if spools[j] != 0.0 {
            let mut only = [0.0; 3];
            only[j] = spools[j];
            let f = hyd.forward(only, &hyd.unit_demands(only, &q, &torque));
            alone[j] = f.joint_velocity[j];
            q_alone[j] = f.q_in[j];
        }
    }
    let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
    let mut qd = state.qd;
    if dt > 0.0 {
        let m = chain.mass_matrix(&q);
        let range = torque_range(hyd, &q);
        for j in 0..3 {
            let inertia = m[j][j].max(1e-9);
            let a_max = ((range[j].1 - torque[j]) / inertia).max(0.0);
            let a_min = ((range[j].0 - torque[j]) / inertia).min(0.0);
            qd[j] += ((circuit.joint_velocity[j] - qd[j]) / dt).clamp(a_min, a_max) * dt;
        }
    }
    let mut next = q;
    let mut blocked = [false; 3];
    for j in 0..3 {
        next[j] += qd[j] * dt;
        if let Some(lim) = kin.limits[j]
            && (next[j] < lim.min || next[j] > lim.max)
        {
            next[j] = next[j].clamp(lim.min, lim.max);
            qd[j] = 0.0;
            blocked[j] = true;
        }
    }
    TeleopStep {
        state: TeleopState { q: next, qd },
        spools,
        torque,
        circuit,
        alone,
        q_alone,
        blocked,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::machine::Machine;
    use approx::assert_relative_eq;

    const RATES: [f64; 3] = [1.0, 1.0, 1.0];

    #[test]
    fn jog_moves_the_end_effector_along_the_commanded_velocity() {
        let m = Machine::bundled().unwrap();
        let q0 = [0.3, 0.1, -1.4];
        let p0 = m.forward(&q0);
        let v = [0.2, -0.1, 0.05];
        let s = jog(&m.kinematics, &q0, v, 0.5, RATES);
        assert_eq!(s.blocked, [false; 3]);
        for i in 0..3 {
            assert_relative_eq!(s.xyz[i], p0[i] + v[i] * 0.5, epsilon = 2e-3);
        }
        // The jogged pose is one IK recovers (elbow up, within limits): a capturable knot.
        let back = m.solve_knot(&s.xyz, 0).unwrap();
        for j in 0..3 {
            assert_relative_eq!(back[j], s.q[j], epsilon = 1e-9);
        }
    }

    #[test]
    fn jog_stops_at_a_joint_limit_and_never_passes_it() {
        let m = Machine::bundled().unwrap();
        let lim = m.kinematics.limits[1].unwrap();
        // Straight up for a long time: the boom reaches its upper limit and stays there.
        let mut q = [0.0, 0.3, -1.0];
        for _ in 0..400 {
            let s = jog(&m.kinematics, &q, [0.0, 0.0, 0.5], 0.05, RATES);
            for j in 1..3 {
                let l = m.kinematics.limits[j].unwrap();
                assert!(s.q[j] >= l.min && s.q[j] <= l.max);
            }
            q = s.q;
        }
        assert_relative_eq!(q[1], lim.max, epsilon = 1e-12);
        let s = jog(&m.kinematics, &q, [0.0, 0.0, 0.5], 0.05, RATES);
        assert!(s.blocked[1]);
    }

    #[test]
    fn jog_slows_down_in_the_last_degrees_before_a_limit() {
        let m = Machine::bundled().unwrap();
        let lim = m.kinematics.limits[1].unwrap();
        // Boom 20° below its upper limit, jogging up: steps shrink inside the last 3°.
        let mut q = [0.0, lim.max - 20f64.to_radians(), -1.0];
        let mut steps = Vec::new();
        for _ in 0..1500 {
            let s = jog(&m.kinematics, &q, [0.0, 0.0, 0.3], 0.02, RATES);
            steps.push(((s.q[1] - q[1]).abs(), lim.max - s.q[1]));
            q = s.q;
        }
        let far = steps.iter().find(|(_, left)| *left > 10f64.to_radians()).unwrap().0;
        let near = steps.iter().find(|(_, left)| *left < 1f64.to_radians()).unwrap().0;
        assert!(near < 0.5 * far, "near the limit {near} rad/step, far from it {far}");
        assert_relative_eq!(q[1], lim.max, epsilon = 1e-12);
    }

    #[test]
    fn jog_respects_the_rate_limit() {
        let m = Machine::bundled().unwrap();
        let q0 = [0.0, 0.1, -1.4];
        let rates = [0.05, 0.05, 0.05];
        let s = jog(&m.kinematics, &q0, [5.0, 0.0, 0.0], 0.1, rates);
        for j in 0..3 {
            assert!((s.q[j] - q0[j]).abs() <= 0.05 * 0.1 + 1e-12);
        }
    }

    fn stick_velocity(m: &Machine, swing: f64, payload: f64) -> f64 {
        let chain = m.chain_with_payload(payload);
        let st = TeleopState {
            q: [0.0, 0.2, -1.3],
            qd: [0.0; 3],
        };
        teleop_step(&m.hydraulics, &m.kinematics, &chain, &st, [swing, 0.0, 1.0], 0.05)
            .circuit
            .joint_velocity[2]
    }

    #[test]
    fn swing_demand_starves_the_stick_and_payload_slows_it() {
        let m = Machine::bundled().unwrap();
        let (alone, half, full) = (
            stick_velocity(&m, 0.0, 0.0),
            stick_velocity(&m, 0.5, 0.0),
            stick_velocity(&m, 1.0, 0.0),
        );
        assert!(alone > half && half > full, "{alone} {half} {full}");
        // Raising the boom at full spool: a payload lowers its speed.
        let chain0 = m.chain_with_payload(0.0);
        let chain5 = m.chain_with_payload(2000.0);
        let st = TeleopState {
            q: [0.0, 0.0, -1.5],
            qd: [0.0; 3],
        };
        let up0 = teleop_step(&m.hydraulics, &m.kinematics, &chain0, &st, [0.0, 1.0, 0.0], 0.05)
            .circuit
            .joint_velocity[1];
        let up5 = teleop_step(&m.hydraulics, &m.kinematics, &chain5, &st, [0.0, 1.0, 0.0], 0.05)
            .circuit
            .joint_velocity[1];
        assert!(up0 > up5 && up5 > 0.0, "{up0} {up5}");
    }

    #[test]
    fn teleop_holds_joints_at_their_limits() {
        let m = Machine::bundled().unwrap();
        let lim = m.kinematics.limits[1].unwrap();
        let mut st = TeleopState {
            q: [0.0, lim.max - 0.01, -1.2],
            qd: [0.0; 3],
        };
        for _ in 0..40 {
            st = teleop_step(&m.hydraulics, &m.kinematics, &m.chain, &st, [0.0, 1.0, 0.0], 0.05).state;
            assert!(st.q[1] <= lim.max);
        }
        assert_relative_eq!(st.q[1], lim.max);
        let s = teleop_step(&m.hydraulics, &m.kinematics, &m.chain, &st, [0.0, 1.0, 0.0], 0.05);
        assert_eq!(s.spools[1], 0.0);
        assert_eq!(s.state.qd[1], 0.0);
    }

    #[test]
    fn the_swing_accelerates_at_the_relief_torque_over_its_inertia_then_holds_its_speed() {
        let m = Machine::bundled().unwrap();
        let mut st = TeleopState {
            q: [0.0, 0.2, -1.3],
            qd: [0.0; 3],
        };
        let dt = 0.01;
        let first = teleop_step(&m.hydraulics, &m.kinematics, &m.chain, &st, [1.0, 0.0, 0.0], dt);
        let (lo, hi) = torque_range(&m.hydraulics, &st.q)[0];
        assert_relative_eq!(lo, -hi);
        let a = (hi - first.torque[0]) / m.chain.mass_matrix(&st.q)[0][0];
        let v_ss = first.circuit.joint_velocity[0];
        assert!(a * dt < v_ss, "one step does not reach full speed");
        assert_relative_eq!(first.state.qd[0], a * dt, max_relative = 1e-9);
        // Held full on, it reaches the valve's steady speed and stays there.
        let mut t = 0.0;
        for _ in 0..500 {
            st = teleop_step(&m.hydraulics, &m.kinematics, &m.chain, &st, [1.0, 0.0, 0.0], dt).state;
            t += dt;
        }
        let last = teleop_step(&m.hydraulics, &m.kinematics, &m.chain, &st, [1.0, 0.0, 0.0], dt);
        assert_relative_eq!(last.state.qd[0], last.circuit.joint_velocity[0], max_relative = 1e-9);
        assert!(t > v_ss / a);
        // Released, it brakes within the relief torque as well: not in one step.
        let brake = teleop_step(&m.hydraulics, &m.kinematics, &m.chain, &st, [0.0; 3], dt);
        assert!(brake.state.qd[0] > 0.0 && brake.state.qd[0] < st.qd[0]);
    }

    #[test]
    fn neutral_levers_hold_the_machine_still() {
        let m = Machine::bundled().unwrap();
        let st = TeleopState {
            q: [0.4, 0.2, -1.3],
            qd: [0.0; 3],
        };
        let s = teleop_step(&m.hydraulics, &m.kinematics, &m.chain, &st, [0.0; 3], 0.1);
        assert_eq!(s.state.q, st.q);
        assert_eq!(s.k_factors(), (1.0, 1.0, 1.0));
    }

    #[test]
    fn the_operators_desired_flows_exceed_the_pump_when_swing_and_stick_are_both_full() {
        // Full swing plus full stick asks line 2 for more than the pump gives: k < 1 by the
        // thesis's rule, and the stick gets less than its lever alone would.
        let m = Machine::bundled().unwrap();
        let st = TeleopState {
            q: [0.0, 0.2, -1.3],
            qd: [0.0; 3],
        };
        let s = teleop_step(&m.hydraulics, &m.kinematics, &m.chain, &st, [1.0, 0.0, 1.0], 0.05);
        assert!(s.k_factors().2 < 1.0, "{:?}", s.k_factors());
        assert!(s.circuit.joint_velocity[2] < s.alone[2]);
        assert_relative_eq!(s.circuit.joint_velocity[0], s.alone[0], max_relative = 0.05);
    }
}
