//! Forward steady state of the circuit (ours, for teleoperation): given spool displacements
//! and the actuators' loads, the flows, pressures and joint velocities the valves deliver, the
//! inverse of the planner's solve ([`Hydraulics::operating_point`]), with the pump curve, the
//! swing's priority over the stick and both lines coupled through the common pump flow.
//!
//! With cross-overs, each cross-over spool follows its actuator's lever (when that delivers
//! more flow to the actuators than keeping both closed), and the five node pressures (P1, past
//! the boom valve, P2, the stick valve's supply, past the stick valve) solve their flow balances
//! by nonlinear Gauss–Seidel with a root finder per node — each balance falls with its own
//! pressure and rises with its neighbours', so the sweeps rise monotonically from tank pressure
//! towards the one solution; Newton steps on the five balances finish it — inside the root on
//! the common pump flow.

use super::{CircuitDemand, CrossoverState, Hydraulics, ValveState};
use crate::numeric::brent;

/// Most Gauss–Seidel sweeps of one node solve with cross-overs.
const SWEEPS: usize = 500;

/// Joint velocities θ̇ from the actuators' inflows `q_in`: each inflow over the unit-speed one,
/// in the direction its spool commands.
fn joint_velocities(spools: [f64; 3], unit: &CircuitDemand, q_in: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| {
        if unit[i].q_in > 0.0 {
            spools[i].signum() * q_in[i] / unit[i].q_in
        } else {
            0.0
        }
    })
}

/// `root`, or `end` where the solve named `what` found no sign change in its bracket (a debug
/// event says so): the fallback of each one-dimensional solve below.
fn or_end(root: Option<f64>, end: f64, what: &'static str) -> f64 {
    root.unwrap_or_else(|| {
        tracing::debug!(end, "forward solve: {what} not bracketed, taking the end");
        end
    })
}

/// Forward steady state of the circuit (ours, for teleoperation): the flows, pressures and joint
/// velocities that given spool displacements deliver, the inverse of [`Hydraulics::operating_point`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForwardState {
    /// Joint velocities θ̇ the valves deliver (rad/s).
    pub joint_velocity: [f64; 3],
    /// Actuator inflows (m³/s), swing, boom, stick.
    pub q_in: [f64; 3],
    /// Flow of each pump (m³/s), on the pump curve.
    pub q_pump: f64,
    /// P1, P2 (Pa).
    pub p1: f64,
    /// Pump 2 pressure (Pa).
    pub p2: f64,
    /// Pressure between the swing and stick valves (Pa).
    pub p_stick_supply: f64,
    /// Valve states, swing, boom, stick (spool as commanded, magnitude).
    pub valves: [ValveState; 3],
    /// Cross-over flows and valves (zero when the cross-overs are off or absent).
    pub crossover: CrossoverState,
}

impl Hydraulics {
    /// The three valves' states once the forward solve has found the inflows `q_in`, the parts
    /// `fed` of them the supply feeds (the rest the make-up's), and the supply and downstream
    /// pressures of each valve (Pa): outlet pressure from the return flow,
    /// inlet pressure from the load (eq. 2.3/2.7), open-centre bypass flow.
    fn valve_states(
        &self,
        unit: &CircuitDemand,
        x: [f64; 3],
        q_in: [f64; 3],
        fed: [f64; 3],
        supply: [f64; 3],
        down: [f64; 3],
    ) -> [ValveState; 3] {
        let (k, pt) = (self.k, self.p_tank);
        std::array::from_fn(|i| {
            let speed = if unit[i].q_in > 0.0 {
                q_in[i] / unit[i].q_in
            } else {
                0.0
            };
            let p_out = pt + (unit[i].q_out * speed / (k * self.valves[i].outlet.eval(x[i]).max(1e-30))).powi(2);
            ValveState {
                spool: x[i],
                p_supply: supply[i],
                p_in: if q_in[i] > 0.0 {
                    (unit[i].p_load + unit[i].area_ratio * p_out).max(pt)
                } else {
                    unit[i].p_hold
                },
                p_out: if q_in[i] > 0.0 { p_out } else { pt },
                q_bypass: k * self.valves[i].bypass.eval(x[i]) * (supply[i] - down[i]).max(0.0).sqrt(),
                q_makeup: q_in[i] - fed[i],
            }
        })
    }

    /// Forward solve: spool displacements `spools` (signed, −1 … 1, positive moves the joint
    /// towards larger θ) with the actuators' loads `unit` (their demands at unit joint speed in
    /// the commanded directions, see [`Hydraulics::unit_demands`]) → flows, pressures, velocities,
    /// with the pump curve, the swing's priority over the stick and both lines coupled.
    ///
    /// With cross-overs enabled they open "depending on the demands" (Sec. 2.1): each cross-over
    /// spool follows its actuator's lever when that delivers more flow to the actuators in all
    /// than keeping both closed (combining raises pump 2's line to the boom's pressure, so under
    /// the power limit it can deliver less); see [`Hydraulics::forward_crossover`].
    pub fn forward(&self, spools: [f64; 3], unit: &CircuitDemand) -> ForwardState {
        if self.crossover_on() {
            let closed = self.forward_crossover(spools, [0.0; 2], unit);
            let open = self.forward_crossover(spools, [spools[1].abs(), spools[2].abs()], unit);
            let delivered = |f: &ForwardState| f.q_in.iter().sum::<f64>();
            return if delivered(&open) > delivered(&closed) {
                open
            } else {
                closed
            };
        }
        let x = spools.map(|s| s.abs().min(1.0));
        let (k, pt) = (self.k, self.p_tank);
        let relief = self.main_relief;
        // Line 1 at pump flow q: P1 from q = q_in + q_e (monotone in P1).
        let line1 = |q: f64| -> f64 {
            let total = |p: f64| self.valves[1].uptake(&unit[1], x[1], p, pt, k, pt, self.ports()) - q;
            or_end(brent(pt, 4.0 * relief, total, 1e-3, 0.0), 4.0 * relief, "P1")
        };
        // Stick valve consumption at its supply pressure P.
        let stick_take = |p: f64| self.valves[2].uptake(&unit[2], x[2], p, pt, k, pt, self.ports());
        // P between the valves for swing supply P2: centre flow of the swing valve = stick uptake.
        let p_between = |p2: f64| -> f64 {
            let a_e = self.valves[0].bypass.eval(x[0]);
            or_end(
                brent(
                    pt,
                    p2.max(pt),
                    |p| k * a_e * (p2 - p).max(0.0).sqrt() - stick_take(p),
                    1e-3,
                    0.0,
                ),
                pt,
                "stick supply",
            )
        };
        // Line 2 at pump flow q: P2 from q = swing inflow + stick-valve uptake.
        let line2 = |q: f64| -> (f64, f64) {
            let total = |p2: f64| {
                let p = p_between(p2);
                self.valves[0].fed(&unit[0], x[0], p2, k, pt, self.ports()) + stick_take(p) - q
            };
            let p2 = or_end(brent(pt, 4.0 * relief, total, 1e-3, 0.0), 4.0 * relief, "P2");
            (p2, p_between(p2))
        };
        let q_max = self.pump.max_flow();
        let q = or_end(
            brent(
                1e-12,
                q_max,
                |q| {
                    let (p1, (p2, _)) = (line1(q), line2(q));
                    q - self.pump.flow(p1 + p2)
                },
                1e-13,
                0.0,
            ),
            q_max,
            "pump flow",
        );
        let (p1, (p2, p)) = (line1(q), line2(q));
        let supply = [p2, p1, p];
        let split: [(f64, f64); 3] =
            std::array::from_fn(|i| self.valves[i].inflow_split(&unit[i], x[i], supply[i], k, pt, self.ports()));
        let (q_in, fed) = (split.map(|s| s.0), split.map(|s| s.1));
        let down = [p, pt, pt];
        let valves = self.valve_states(unit, x, q_in, fed, supply, down);
        ForwardState {
            joint_velocity: joint_velocities(spools, unit, q_in),
            q_in,
            q_pump: q,
            p1,
            p2,
            p_stick_supply: p,
            valves,
            crossover: CrossoverState::default(),
        }
    }

    /// Forward solve with the cross-over spools set on their own (`crossover_spools`: boom
    /// cross-over, stick cross-over, 0 … 1): the node balances of the module header by nonlinear
    /// Gauss–Seidel, finished by Newton steps, inside the root on the common pump flow. Without cross-over valves in the
    /// machine this is [`Hydraulics::forward`].
    pub fn forward_crossover(
        &self,
        spools: [f64; 3],
        crossover_spools: [f64; 2],
        unit: &CircuitDemand,
    ) -> ForwardState {
        let Some(xo) = self.crossover.as_ref() else {
            return self.forward(spools, unit);
        };
        let x = spools.map(|s| if s.is_finite() { s.abs().min(1.0) } else { 0.0 });
        let y = crossover_spools.map(|s| if s.is_finite() { s.abs().min(1.0) } else { 0.0 });
        let (k, pt) = (self.k, self.p_tank);
        let top = 4.0 * self.main_relief;
        let orifice = |a: f64, up: f64, down: f64| k * a * (up - down).max(0.0).sqrt();
        let centre = [
            self.valves[0].bypass.eval(x[0]),
            self.valves[1].bypass.eval(x[1]),
            self.valves[2].bypass.eval(x[2]),
        ];
        let (xb_in, xb_c) = (xo.valves[0].inlet.eval(y[0]), xo.valves[0].bypass.eval(y[0]));
        let (xs_in, xs_c) = (xo.valves[1].inlet.eval(y[1]), xo.valves[1].bypass.eval(y[1]));
        let inflow = |i: usize, p: f64| self.valves[i].fed(&unit[i], x[i], p, k, pt, self.ports());
        // Node pressures [P1, past the boom valve, P2, stick supply, past the stick valve] at pump flow q.
        // Flow balance of node i at pressure v, the others at p: inflows − outflows, falling in v.
        let balance = |q: f64, i: usize, v: f64, p: &[f64; 5]| match i {
            0 => q + orifice(xb_in, p[4], v) - inflow(1, v) - orifice(centre[1], v, p[1]),
            1 => orifice(centre[1], p[0], v) - orifice(xs_in, v, p[3]) - orifice(xs_c, v, pt),
            2 => q - inflow(0, v) - orifice(centre[0], v, p[3]),
            3 => orifice(centre[0], p[2], v) + orifice(xs_in, p[1], v) - inflow(2, v) - orifice(centre[2], v, p[4]),
            _ => orifice(centre[2], p[3], v) - orifice(xb_in, v, p[0]) - orifice(xb_c, v, pt),
        };
        // No node rises above its highest neighbour feeding it (pumps: four times the relief).
        let upper = |i: usize, p: &[f64; 5]| match i {
            0 | 2 => top,
            1 => p[0].max(pt),
            3 => p[2].max(p[1]).max(pt),
            _ => p[3].max(pt),
        };
        let residual = |q: f64, p: &[f64; 5]| -> [f64; 5] { std::array::from_fn(|i| balance(q, i, p[i], p)) };
        let norm = |r: &[f64; 5]| r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tol = 1e-10 * self.pump.max_flow();
        // One Gauss–Seidel sweep: each node's balance solved for its pressure, the others held.
        let sweep = |q: f64, p: &mut [f64; 5]| {
            for i in 0..5 {
                let hi = upper(i, p);
                let f = |v: f64| balance(q, i, v, p);
                // Without a sign change the node sits at an end of its range: at tank pressure
                // where even that lets more out than in, else at its highest neighbour's (a
                // clamp of the physics, not a failed solve).
                let clamp = if f(pt) <= 0.0 { pt } else { hi };
                p[i] = brent(pt, hi, f, 1e-3, 0.0).unwrap_or(clamp);
            }
        };
        // Node pressures [P1, past the boom valve, P2, stick supply, past the stick valve] at pump
        // flow q. The first call runs Gauss–Seidel sweeps from tank pressure; later calls (the root
        // on q probes nearby flows) start from the last solution. Newton steps with a backtracking
        // line search on the balances finish it; where Newton stalls (a check valve at its kink)
        // sweeps go on to convergence.
        let last = std::cell::Cell::new(None::<[f64; 5]>);
        let nodes = |q: f64| -> [f64; 5] {
            let mut p = match last.get() {
                Some(p) => p,
                None => {
                    let mut p = [pt; 5];
                    let settled = (0..SWEEPS).any(|_| {
                        let before = p;
                        sweep(q, &mut p);
                        (0..5).all(|i| (p[i] - before[i]).abs() <= 1.0)
                    });
                    if !settled {
                        tracing::debug!(
                            q,
                            "forward solve: first Gauss–Seidel sweeps not settled in {SWEEPS}, going on from there"
                        );
                    }
                    p
                }
            };
            let p = 'solve: {
                let mut r = residual(q, &p);
                for _newton in 0..40 {
                    if norm(&r) <= tol {
                        break 'solve p;
                    }
                    let mut jac = nalgebra::Matrix5::<f64>::zeros();
                    for j in 0..5 {
                        let h = 1e-7 * p[j].abs().max(1e5);
                        let mut pj = p;
                        pj[j] += h;
                        let rj = residual(q, &pj);
                        for i in 0..5 {
                            jac[(i, j)] = (rj[i] - r[i]) / h;
                        }
                    }
                    // A node no flow reaches (all its orifices shut) has a zero column: keep it where
                    // the sweeps put it (a conductance far below any open orifice's, ~1e-6 m³/s/Pa).
                    for i in 0..5 {
                        jac[(i, i)] -= 1e-18;
                    }
                    let Some(step) = jac.lu().solve(&nalgebra::Vector5::from_row_slice(&r)) else {
                        tracing::debug!(q, "forward solve: singular Newton system, going on with sweeps");
                        break;
                    };
                    let mut alpha = 1.0;
                    let mut improved = false;
                    for _ in 0..30 {
                        let trial: [f64; 5] = std::array::from_fn(|i| (p[i] - alpha * step[i]).clamp(pt, top));
                        let rt = residual(q, &trial);
                        if norm(&rt) < norm(&r) * (1.0 - 1e-4 * alpha) {
                            (p, r, improved) = (trial, rt, true);
                            break;
                        }
                        alpha *= 0.5;
                    }
                    if !improved {
                        tracing::debug!(
                            q,
                            residual = norm(&r),
                            "forward solve: Newton stalled, going on with sweeps"
                        );
                        break;
                    }
                }
                let settled = (0..SWEEPS).any(|_| {
                    let before = p;
                    sweep(q, &mut p);
                    norm(&residual(q, &p)) <= tol || (0..5).all(|i| (p[i] - before[i]).abs() <= 1e-3)
                });
                if !settled {
                    tracing::debug!(
                        q,
                        residual = norm(&residual(q, &p)),
                        "forward solve: sweeps not converged in {SWEEPS}, taking the last"
                    );
                }
                p
            };
            last.set(Some(p));
            p
        };
        let q_max = self.pump.max_flow();
        let q = or_end(
            brent(
                1e-12,
                q_max,
                |q| {
                    let p = nodes(q);
                    q - self.pump.flow(p[0] + p[2])
                },
                1e-13,
                0.0,
            ),
            q_max,
            "pump flow with cross-overs",
        );
        let p = nodes(q);
        let supply = [p[2], p[0], p[3]];
        let split: [(f64, f64); 3] =
            std::array::from_fn(|i| self.valves[i].inflow_split(&unit[i], x[i], supply[i], k, pt, self.ports()));
        let (q_in, fed) = (split.map(|s| s.0), split.map(|s| s.1));
        let down = [p[3], p[1], p[4]];
        let valves = self.valve_states(unit, x, q_in, fed, supply, down);
        let to = [orifice(xb_in, p[4], p[0]), orifice(xs_in, p[1], p[3])];
        let xo_state = |i: usize, supply: f64, into: f64, centre: f64| ValveState {
            spool: y[i],
            p_supply: supply,
            p_in: into,
            p_out: pt,
            q_bypass: orifice(centre, supply, pt),
            q_makeup: 0.0,
        };
        let crossover = CrossoverState {
            q: to,
            valves: [xo_state(0, p[4], p[0], xb_c), xo_state(1, p[1], p[3], xs_c)],
        };
        ForwardState {
            joint_velocity: joint_velocities(spools, unit, q_in),
            q_in,
            q_pump: q,
            p1: p[0],
            p2: p[2],
            p_stick_supply: p[3],
            valves,
            crossover,
        }
    }

    /// Each actuator's demand at unit joint speed in the direction its spool commands, against
    /// joint torques `torque` at joint angles `q` (J from eq. 2.8): the loads [`Hydraulics::forward`] needs.
    pub fn unit_demands(&self, spools: [f64; 3], q: &[f64; 3], torque: &[f64; 3]) -> CircuitDemand {
        let dir = spools.map(|s| if s < 0.0 { -1.0 } else { 1.0 });
        self.demands(q, &dir, torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydraulics::with_crossover;
    use approx::assert_relative_eq;

    /// Round trip at joint angles `q` against `torque`: desired velocities `qd` → inverse solve
    /// (spools, and the cross-over spools where they are on) → forward solve → the same
    /// velocities, pump flow, pressures and cross-over flows.
    fn assert_round_trip(h: &Hydraulics, q: [f64; 3], torque: [f64; 3], qd: [f64; 3]) {
        let op = h.operating_point(&h.demands(&q, &qd, &torque));
        assert_eq!(op.k, 1.0, "test demand must be feasible");
        let spools: [f64; 3] = std::array::from_fn(|i| op.valves[i].spool * if qd[i] < 0.0 { -1.0 } else { 1.0 });
        let unit = h.unit_demands(spools, &q, &torque);
        let fw = if h.crossover_on() {
            h.forward_crossover(spools, op.crossover.valves.map(|v| v.spool), &unit)
        } else {
            h.forward(spools, &unit)
        };
        for i in 0..3 {
            assert_relative_eq!(fw.joint_velocity[i], qd[i], epsilon = 1e-6, max_relative = 1e-5);
        }
        for i in 0..2 {
            assert_relative_eq!(
                fw.crossover.q[i],
                op.crossover.q[i],
                epsilon = 1e-9,
                max_relative = 1e-5
            );
        }
        assert_relative_eq!(fw.q_pump, op.q_pump, max_relative = 1e-5);
        assert_relative_eq!(fw.p1, op.p1, max_relative = 1e-5);
        assert_relative_eq!(fw.p2, op.p2, max_relative = 1e-5);
    }

    #[test]
    fn forward_solve_inverts_the_planner_solve() {
        // Round trip: desired velocities → inverse solve (spools) → forward solve → velocities.
        let m = crate::machine::Machine::bundled().unwrap();
        let h = &m.hydraulics;
        let q = [0.3, 0.1, -1.4];
        let torque = [3e4, 1e5, -3e4];
        for qd in [[0.1, 0.06, -0.04], [-0.15, -0.05, 0.06], [0.0, 0.08, 0.0]] {
            assert_round_trip(h, q, torque, qd);
        }
    }

    #[test]
    fn forward_swing_priority_starves_the_stick_and_payload_slows_everything() {
        let m = crate::machine::Machine::bundled().unwrap();
        let h = &m.hydraulics;
        let q = [0.0, 0.2, -1.3];
        // The stick driven against its load (positive torque along its motion).
        let torque = [0.0, 1.2e5, 2e4];
        let stick_speed = |swing: f64, torque: &[f64; 3]| {
            let s = [swing, 0.0, 1.0];
            h.forward(s, &h.unit_demands(s, &q, torque)).joint_velocity[2]
        };
        // Full stick alone moves fastest; adding swing demand slows it (Fig. 3.17); full swing stops it.
        let (alone, half, full) = (
            stick_speed(0.0, &torque),
            stick_speed(0.5, &torque),
            stick_speed(1.0, &torque),
        );
        assert!(alone > half && half > full, "{alone} {half} {full}");
        assert!(full.abs() < 1e-9);
        // An overrunning stick (its load pulling it along) runs on the make-up valves with the
        // pump's flow all taken by the swing: its outlet alone holds it back (Braking::Ports);
        // with the thesis's clamp it would stop.
        let overrun = [0.0, 1.2e5, -2e4];
        assert!(stick_speed(1.0, &overrun) > 0.0);
        let free = h.with_braking(crate::hydraulics::Braking::Free);
        let s = [1.0, 0.0, 1.0];
        assert!(free.forward(s, &free.unit_demands(s, &q, &overrun)).joint_velocity[2].abs() < 1e-9);
        // A heavier load (larger boom torque) lowers the boom's speed at the same spool.
        let boom = |t: f64| {
            let s = [0.0, 0.8, 0.0];
            h.forward(s, &h.unit_demands(s, &q, &[0.0, t, 0.0])).joint_velocity[1]
        };
        assert!(boom(1e5) > boom(3e5));
    }

    #[test]
    fn forward_solve_inverts_the_planner_solve_with_crossovers() {
        let m = with_crossover();
        let h = &m.hydraulics;
        let q = [0.3, 0.1, -1.4];
        let torque = [3e4, 3e4, -3e4];
        let q_max = h.pump.max_flow();
        let boom = 1.3 * q_max / (h.boom.jacobian(q[1]) * h.boom.area_cap);
        let stick = 1.1 * q_max / (h.stick.jacobian(q[2]).abs() * h.stick.area_rod);
        // Boom beyond one pump (cross-over from pump 2), stick beyond what the swing leaves, and none.
        for qd in [[0.0, boom, 0.0], [0.1, 0.0, stick], [0.1, 0.06, -0.04]] {
            assert_round_trip(h, q, torque, qd);
        }
    }

    #[test]
    fn forward_with_crossovers_gives_a_lone_boom_lever_both_pumps() {
        // Teleop: full boom-up lever, the others neutral; the boom cross-over follows the lever.
        let on = with_crossover();
        let off = on.with_crossover(false);
        let (q, torque) = ([0.0, 0.1, -1.4], [0.0, 3e4, -2e4]);
        let speed = |h: &Hydraulics| {
            let s = [0.0, 1.0, 0.0];
            h.forward(s, &h.unit_demands(s, &q, &torque))
        };
        let (a, b) = (speed(&off.hydraulics), speed(&on.hydraulics));
        assert!(
            b.joint_velocity[1] > 1.2 * a.joint_velocity[1],
            "{} vs {}",
            b.joint_velocity[1],
            a.joint_velocity[1]
        );
        // Pump 2's flow reaches the boom through the cross-over: boom inflow = Q + cross-over flow.
        assert!(b.crossover.q[0] > 0.0 && b.crossover.q[1] == 0.0);
        assert_relative_eq!(b.q_in[1], b.q_pump + b.crossover.q[0], max_relative = 1e-6);
        assert!(b.q_in[1] > b.q_pump);
    }
}
