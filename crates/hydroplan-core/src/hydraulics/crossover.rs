//! Cross-over valves (Sec. 2.1; the thesis describes them but models Fig. 3.1 without them; ours
//! when [`Crossover::enabled`]). Each is an open-centre spool at the end of one line: the boom
//! cross-over after the stick valve on pump 2's line, the stick cross-over after the boom valve on
//! pump 1's line. Its inlet joins the other line's valve supply (flow combining upstream of the
//! boom or stick spool, through a check valve), its centre returns to tank. The priority order of
//! Sec. 2.1 follows from the series order: pump 1 serves the boom, then the stick cross-over; pump
//! 2 the swing, the stick, then the boom cross-over.
//!
//! The planner (inverse) solve at common pump flow Q: the boom takes
//! min(Q_bo, Q) from pump 1 and the rest, Q_bo − Q, from pump 2's remainder Q − Q_sw − Q_st;
//! the stick takes min(Q_st, Q − Q_sw) from pump 2 and the rest from pump 1's remainder
//! Q − Q_bo. A deficit on one side means the other side has none left over, so at most one
//! cross-over carries flow, its receiving spool is then fully open (it takes its whole supply),
//! and every pressure follows downstream-to-upstream with the same per-valve root finding; the
//! pumps need Q ≥ max(Q_sw, (Q_bo + Q_sw + Q_st) / 2) instead of max(Q_bo, Q_sw + Q_st). The
//! planner sets each cross-over spool to the flow it needs (as an electro-hydraulic valve would).
//! The valves open "depending on the demands" (Sec. 2.1), so a motion is feasible with cross-overs
//! when it is with them closed (their open centres still in series at the line ends) or with them
//! combining; the operating point keeps them closed when that meets the demand. Combining is not
//! free: pump 2's whole line must rise to the boom's pressure to feed it, so where the power limit
//! binds it can need more power than leaving the other line's surplus to tank.

use super::circuit::Lines;
use super::{CircuitDemand, Hydraulics, Valve, ValveState};
use crate::actuator::Demand;

/// Cross-over valves of Sec. 2.1 (see the module header): index 0 feeds pump 2's remaining flow
/// to the boom valve's supply, index 1 pump 1's remaining flow to the stick valve's supply.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossover {
    /// Whether the cross-overs combine flows; off, the circuit is exactly Fig. 3.1.
    pub enabled: bool,
    /// Boom cross-over (on pump 2's line, after the stick valve) and stick cross-over (on pump 1's
    /// line, after the boom valve): inlet to the receiving valve's supply, open centre to tank.
    pub valves: [Valve; 2],
}

/// Steady state of the two cross-over valves: [boom cross-over, stick cross-over].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CrossoverState {
    /// Flow combined into the boom from pump 2, and into the stick from pump 1 (m³/s).
    pub q: [f64; 2],
    /// Valve states; `p_supply` is the pressure past the stick valve (boom cross-over) and past
    /// the boom valve (stick cross-over).
    pub valves: [ValveState; 2],
}

/// k1, k2, k with cross-overs (ours, generalising 3.8–3.11): k1 scales all flows so that each
/// actuator gets no more than can reach it (swing Q, boom and stick 2Q), k2 then so that the
/// three together fit both pumps, Q_sw + Q_bo + Q_st ≤ 2Q.
pub fn scaling_factors_crossover(q_available: f64, q_swing: f64, q_boom: f64, q_stick: f64) -> (f64, f64, f64) {
    let worst = q_swing.max(0.5 * q_boom).max(0.5 * q_stick);
    let k1 = if worst > q_available { q_available / worst } else { 1.0 };
    let total = k1 * (q_swing + q_boom + q_stick);
    let k2 = if total > 2.0 * q_available {
        2.0 * q_available / total
    } else {
        1.0
    };
    (k1, k2, k1 * k2)
}

/// What a cross-over valve's inlet feeds: `q` into a valve supply held at `p` (no outlet of its own).
fn crossover_demand(q: f64, p: f64) -> Demand {
    Demand {
        q_in: q,
        q_out: 0.0,
        p_load: p,
        area_ratio: 0.0,
        moving: q > 0.0,
        p_hold: p,
    }
}

impl Hydraulics {
    /// Both lines at pump flow q with the cross-overs (module header): flows split by the priority
    /// order, then every valve solved downstream to upstream.
    pub(super) fn lines_crossover(&self, d: &CircuitDemand, q: f64, xo: &Crossover, combine: bool) -> Lines {
        let (k, pt) = (self.k, self.p_tank);
        let q_sw = if d[0].moving { d[0].q_in } else { 0.0 };
        let q_bo = if d[1].moving { d[1].q_in } else { 0.0 };
        let q_st = if d[2].moving { d[2].q_in } else { 0.0 };
        let from_1 = if combine { q_bo.min(q) } else { q_bo };
        let to_boom = q_bo - from_1;
        let from_2 = if combine { q_st.min((q - q_sw).max(0.0)) } else { q_st };
        let to_stick = q_st - from_2;
        let left_1 = (q - from_1).max(0.0); // past the boom valve
        let left_2 = (q - q_sw - from_2).max(0.0); // past the stick valve
        let neutral = |v: &Valve, supply: f64| v.solve(&Demand::default(), supply, pt, k, pt);
        let (boom, stick, xb, xs);
        if to_boom > 0.0 {
            // The boom valve takes its whole supply Q + (Q_bo − Q): fully open, P1 set by the boom.
            boom = self.valve_solve(1, &d[1], q + to_boom, pt, f64::NAN);
            xb = xo.valves[0].solve(&crossover_demand(to_boom, boom.p_supply), left_2, pt, k, pt);
            stick = self.valve_solve(2, &d[2], (q - q_sw).max(0.0), xb.p_supply, f64::NAN);
            xs = neutral(&xo.valves[1], left_1);
        } else {
            xb = neutral(&xo.valves[0], left_2);
            stick = self.valve_solve(2, &d[2], (q - q_sw).max(0.0) + to_stick, xb.p_supply, f64::NAN);
            xs = if to_stick > 0.0 {
                xo.valves[1].solve(&crossover_demand(to_stick, stick.p_supply), left_1, pt, k, pt)
            } else {
                neutral(&xo.valves[1], left_1)
            };
            boom = self.valve_solve(1, &d[1], q, xs.p_supply, f64::NAN);
        }
        let swing = self.valve_solve(0, &d[0], q, stick.p_supply, f64::NAN);
        Lines {
            valves: [swing, boom, stick],
            crossover: CrossoverState {
                q: [to_boom, to_stick],
                valves: [xb, xs],
            },
            sum: boom.p_supply + swing.p_supply,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydraulics::with_crossover;
    use approx::assert_relative_eq;

    #[test]
    fn crossover_operating_point_satisfies_every_flow_balance() {
        // The boom asks 1.6 pump flows (only possible with pump 2's help), then the stick does
        // with the swing moving: each valve's Q_supply = Q_i + Q_e, the cross-over carries the
        // deficit, the pump is on its curve.
        let m = with_crossover();
        let h = &m.hydraulics;
        let q_max = h.pump.max_flow();
        let boom_rate = 1.6 * q_max / (h.boom.jacobian(0.1) * h.boom.area_cap);
        let stick_rate = 1.3 * q_max / (h.stick.jacobian(-1.4).abs() * h.stick.area_rod);
        for d in [
            h.demands(&[0.0, 0.1, -1.4], &[0.0, boom_rate, 0.0], &[0.0, 3e4, -3e4]),
            h.demands(&[0.0, 0.1, -1.4], &[0.05, 0.0, stick_rate], &[2e4, 6e4, -3e4]),
        ] {
            let op = h.operating_point(&d);
            assert!(op.k == 1.0, "feasible demand expected, k = {}", op.k);
            let [sw, bo, st] = op.valves;
            let [xb, xs] = op.crossover.valves;
            let [to_boom, to_stick] = op.crossover.q;
            assert!(to_boom.max(to_stick) > 0.0 && to_boom.min(to_stick) == 0.0);
            // Pump 1 line: boom valve supply = Q + boom cross-over; its centre feeds the stick cross-over.
            assert_relative_eq!(bo.q_bypass + d[1].q_in, op.q_pump + to_boom, max_relative = 1e-9);
            assert_relative_eq!(
                xs.q_bypass + to_stick,
                bo.q_bypass,
                max_relative = 1e-9,
                epsilon = 1e-12
            );
            // Pump 2 line: swing valve; stick valve supply = swing centre + stick cross-over; its centre feeds the boom cross-over.
            assert_relative_eq!(sw.q_bypass + d[0].q_in, op.q_pump, max_relative = 1e-9);
            assert_relative_eq!(st.q_bypass + d[2].q_in, sw.q_bypass + to_stick, max_relative = 1e-9);
            assert_relative_eq!(xb.q_bypass + to_boom, st.q_bypass, max_relative = 1e-9, epsilon = 1e-12);
            // All flow of both pumps goes to the actuators or to tank through the last spools.
            assert_relative_eq!(
                2.0 * op.q_pump,
                d[0].q_in + d[1].q_in + d[2].q_in + xb.q_bypass + xs.q_bypass,
                max_relative = 1e-9
            );
            // The cross-over's orifice law into the receiving valve's supply.
            let (x, into, q) = if to_boom > 0.0 {
                (xb, bo.p_supply, to_boom)
            } else {
                (xs, st.p_supply, to_stick)
            };
            let v = &h.crossover.as_ref().unwrap().valves[0];
            assert_relative_eq!(
                q,
                h.k * v.inlet.eval(x.spool) * (x.p_supply - into).sqrt(),
                max_relative = 1e-9
            );
            assert_relative_eq!(op.q_pump, h.pump.flow(op.p1 + op.p2), max_relative = 1e-9); // (3.23)
        }
    }

    #[test]
    fn crossover_never_slows_the_boom_alone_and_lets_it_pass_one_pump() {
        // Fastest feasible boom speed alone (the exact-λ root on one sample) with and without.
        let on = with_crossover();
        let off = on.with_crossover(false);
        let fastest = |h: &Hydraulics, q: f64, t: f64| {
            let m = |v: f64| {
                h.solve_margin(&h.demands(&[0.0, q, -1.4], &[0.0, v, 0.0], &[0.0, t, -3e4]), None)
                    .value
            };
            crate::numeric::brent(1e-4, 5.0, m, 1e-12, 0.0).unwrap()
        };
        for (q, t) in [(-0.3, 5e4), (0.1, 1e5), (0.6, 2.5e5), (0.3, -5e4)] {
            let (a, b) = (fastest(&off.hydraulics, q, t), fastest(&on.hydraulics, q, t));
            assert!(
                b >= a * (1.0 - 1e-9),
                "boom at {q} rad, {t} N m: {b} rad/s with cross-over, {a} without"
            );
        }
        // Light load: the flow limit binds, and with pump 2's help the boom takes more than one pump.
        let h = &on.hydraulics;
        let v = fastest(h, 0.1, 5e4);
        let q_in = h.boom.demand(0.1, v, 5e4, h.p_tank).q_in;
        assert!(
            q_in > 1.2 * h.pump.max_flow(),
            "boom inflow {q_in} vs one pump {}",
            h.pump.max_flow()
        );
    }

    #[test]
    fn crossover_k_factors_generalise_3_8_to_3_11() {
        // Boom alone at 1.5 Q fits both pumps; at 3 Q it is scaled to 2 Q.
        assert_eq!(scaling_factors_crossover(1.0, 0.0, 1.5, 0.0), (1.0, 1.0, 1.0));
        let (_, _, k) = scaling_factors_crossover(1.0, 0.0, 3.0, 0.0);
        assert_relative_eq!(k, 2.0 / 3.0);
        // Swing can only take pump 2.
        let (k1, _, _) = scaling_factors_crossover(1.0, 2.0, 0.0, 0.0);
        assert_relative_eq!(k1, 0.5);
        for (q, a, b, c) in [(1.0, 0.7, 0.9, 0.8), (2.0, 0.1, 5.0, 3.0), (0.7, 0.7, 0.7, 0.7)] {
            let (_, _, k) = scaling_factors_crossover(q, a, b, c);
            assert!(k * f64::max(a, 0.5 * (a + b + c)) <= q * (1.0 + 1e-12));
        }
    }
}
