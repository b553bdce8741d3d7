//! The two-line circuit of Fig. 3.1 at the demand the planner asks (the inverse solve of
//! Sec. 3.2.1): the common pump flow, the operating point, the feasibility margin and its cheap
//! bounds, the scaling factors k1, k2, k (3.8)–(3.11).
//!
//! Ours, not the thesis's: the two lines are coupled consistently through the one swash plate
//! (a root on the common pump flow Q, not the previous instant's Q). With cross-overs on, both
//! ways of running them ([`super::crossover`]) are tried.
//!
//! Where the pumps cannot deliver the need, the thesis has each pump deliver Q = f(P1 + P2)
//! (3.23), each spool moved until Q = Q_i + Q_e (3.12) at that Q, and in three-link actuation
//! the pressures at t_n taken at the flow delivered at t_(n−1) (Sec. 3.2.1 c). Ours is the
//! consistent form of that one-step lag: the fixed point q = f(P1(q) + P2(q)) (the received
//! flow), each spool passing what its actuator asks where q allows and saturated (centre
//! closed) where it does not, P1 and P2 from eq. (3.22) at the desired velocity as the thesis
//! writes it; k1, k2, k then at that q. Relief is checked at the need, as the feasibility test
//! does ([`OperatingPoint::within_relief`]).

use super::{Braking, CircuitDemand, CrossoverState, Hydraulics, ValveState, scaling_factors_crossover};
use crate::actuator::Demand;
use crate::numeric::{brent_from, largest_within};

/// Tolerance on the pumps' own flow at [`Hydraulics::received_flow`]'s fixed point (m³/s; a
/// pump flow is of order 1e-3, so 1e-12 of it).
const RECEIVED_FLOW_TOL: f64 = 1e-15;

/// Tolerance on the pump-fed inflow of a braking swing in [`Hydraulics::line2`]'s coupled
/// solve (m³/s; 1e-12 of a pump flow).
const SPLIT_TOL: f64 = 1e-15;

/// Most secant steps of that coupled solve before it falls back on Brent.
const SPLIT_SECANT_STEPS: usize = 12;

/// The feasibility margin of one instant and the spools its solve found
/// ([`Hydraulics::solve_margin`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margin {
    /// ≤ 0 feasible (k = 1, every pressure within relief), > 0 infeasible.
    pub value: f64,
    /// Spool displacements solved, swing, boom, stick (NaN with cross-overs).
    pub spools: [f64; 3],
}

/// Steady operating point of the circuit at one instant, with the scaling factors of Sec. 3.2.1.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OperatingPoint {
    /// Flow each pump delivers (m³/s), on its curve Q = f(P1 + P2) (3.23). Where the demand is
    /// met, at least [`OperatingPoint::q_need`]; where it is not (k < 1), the received flow: the
    /// pumps' own flow at the fixed point q = f(P1(q) + P2(q)) (ours, see [`Hydraulics::k_factor`]),
    /// below the desired [`OperatingPoint::q_need`].
    pub q_pump: f64,
    /// Flow the pumps deliver at the pressures of this state, Q = f(P1 + P2) (3.23), the Q of
    /// k1 and k2 (m³/s): [`OperatingPoint::q_pump`], met or not.
    pub q_available: f64,
    /// Flow the motion needs of each pump, the desired flow: max(Q_boom, Q_swing + Q_stick)
    /// (m³/s).
    pub q_need: f64,
    /// Pump 1 pressure P1 (Pa); where k < 1, at the received flow, eq. (3.22) at the desired
    /// velocity for a saturated spool.
    pub p1: f64,
    /// Pump 2 pressure P2 (Pa); as [`OperatingPoint::p1`].
    pub p2: f64,
    /// Pressure between the swing and stick valves, P of eq. (3.28) (Pa).
    pub p_stick_supply: f64,
    /// Valve states, swing, boom, stick.
    pub valves: [ValveState; 3],
    /// Maximum availability factor k1, eqs. (3.8)–(3.10).
    pub k1: f64,
    /// Priority (interconnection) factor k2, eq. (3.11).
    pub k2: f64,
    /// k = k1 k2.
    pub k: f64,
    /// Whether every pressure of the desired motion, solved at its need (the feasibility test's
    /// state, also where k < 1), is within its relief setting.
    pub within_relief: bool,
    /// Cross-over flows and valves (zero when the cross-overs are off or absent).
    pub crossover: CrossoverState,
    /// Flow each pump's main relief valve vents, pump 1 and pump 2 (m³/s): the part of the pump
    /// flow past the need that would raise that pump's pressure above the setting (ours). Zero
    /// with the cross-overs in play (the relief valves are not modelled there), when k < 1 (the
    /// pumps deliver no more than the need), and when the demand is not within relief at its
    /// need (infeasible; the state is reported as solved).
    pub q_relief: [f64; 2],
}

/// k1 and k2 of Sec. 3.2.1 from the available flow and the desired flows: (k1, k2, k1·k2).
///
/// k1 scales all flows so none exceeds Q (3.8)–(3.10); k2 then scales them so the swing leaves
/// the stick enough, Q − Q_sw ≥ Q_st (3.11).
pub fn scaling_factors(q_available: f64, q_swing: f64, q_boom: f64, q_stick: f64) -> (f64, f64, f64) {
    let worst = q_swing.max(q_boom).max(q_stick);
    let k1 = if worst > q_available { q_available / worst } else { 1.0 };
    let line2 = k1 * (q_swing + q_stick);
    let k2 = if line2 > q_available { q_available / line2 } else { 1.0 };
    (k1, k2, k1 * k2)
}

/// How the circuit is run at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// Fig. 3.1: no cross-over valves.
    Thesis,
    /// Cross-over valves present, both closed (their open centres in series at the line ends).
    Closed,
    /// Cross-over valves combining flows by the priority order of Sec. 2.1.
    Combining,
}

/// The circuit solved at one pump flow: valve states, cross-overs, P1 + P2.
#[derive(Clone, Copy)]
pub(super) struct Lines {
    pub(super) valves: [ValveState; 3],
    pub(super) crossover: CrossoverState,
    pub(super) sum: f64,
}

/// The pumps' own operating point where they cannot deliver the need ([`Hydraulics::received_flow`]).
#[derive(Clone, Copy)]
struct Received {
    /// Flow each pump delivers, q = f(P1(q) + P2(q)) (m³/s).
    q: f64,
    /// The circuit at that flow.
    lines: Lines,
    /// Circuit solves the root finder took (each one evaluation of q − f(P1(q) + P2(q))).
    #[cfg_attr(not(test), expect(dead_code, reason = "the tests' iteration counts"))]
    evaluations: usize,
    /// Whether the root was found (else the fallback: f at the need's pressures, the circuit at
    /// the need, as a debug event says).
    #[cfg_attr(not(test), expect(dead_code, reason = "the tests' convergence check"))]
    converged: bool,
}

impl Hydraulics {
    /// The ways the circuit may be run: with cross-overs, closed or combining (the valves are
    /// opened "depending on the demands", Sec. 2.1: a motion is feasible if either way makes it so).
    fn modes(&self) -> &'static [Mode] {
        if self.crossover_on() {
            &[Mode::Closed, Mode::Combining]
        } else {
            &[Mode::Thesis]
        }
    }

    /// Flow each pump must deliver in a mode: max(Q_bo, Q_sw + Q_st), or combining
    /// max(Q_sw, (Q_bo + Q_sw + Q_st) / 2).
    fn need(d: &CircuitDemand, mode: Mode) -> f64 {
        match mode {
            Mode::Combining => d[0].q_in.max(0.5 * (d[0].q_in + d[1].q_in + d[2].q_in)),
            _ => Self::flow_needed_thesis(d),
        }
    }

    /// The least flow each pump of this circuit must deliver for the desired motion:
    /// [`Hydraulics::flow_needed_thesis`] with the cross-overs off, and with them on the lesser of
    /// that and the combining need max(Q_sw, (Q_bo + Q_sw + Q_st) / 2).
    pub fn flow_needed_circuit(&self, d: &CircuitDemand) -> f64 {
        self.modes()
            .iter()
            .map(|&m| Self::need(d, m))
            .fold(f64::INFINITY, f64::min)
    }

    /// k1, k2, k in a mode: [`scaling_factors`], or [`scaling_factors_crossover`] when combining.
    fn scaling_in(mode: Mode, q_available: f64, q_swing: f64, q_boom: f64, q_stick: f64) -> (f64, f64, f64) {
        match mode {
            Mode::Combining => scaling_factors_crossover(q_available, q_swing, q_boom, q_stick),
            _ => scaling_factors(q_available, q_swing, q_boom, q_stick),
        }
    }

    /// Both lines at pump flow q in a mode.
    fn circuit(&self, d: &CircuitDemand, q: f64, mode: Mode) -> Lines {
        self.circuit_near(d, q, mode, &[f64::NAN; 3])
    }

    /// [`Hydraulics::circuit`] with the spools' solves started at `guess` (swing, boom, stick;
    /// [`Valve::solve_near`](super::Valve::solve_near)) where the cross-overs are out of play.
    fn circuit_near(&self, d: &CircuitDemand, q: f64, mode: Mode, guess: &[f64; 3]) -> Lines {
        match (self.crossover.as_ref(), mode) {
            (Some(xo), Mode::Closed | Mode::Combining) => self.lines_crossover(d, q, xo, mode == Mode::Combining),
            _ => {
                let (valves, sum) = self.lines_near(d, q, guess);
                Lines {
                    valves,
                    crossover: CrossoverState::default(),
                    sum,
                }
            }
        }
    }

    /// Pump 1 line at pump flow q: boom valve discharging to tank (Fig. 3.4); its spool's solve
    /// started at `guess` ([`Valve::solve_near`](super::Valve::solve_near); NaN for none).
    fn line1(&self, d: &CircuitDemand, q: f64, guess: f64) -> ValveState {
        self.valve_solve(1, &d[1], q, self.p_tank, guess)
    }

    /// Pump 2 line at pump flow q: swing valve first, its centre feeding the stick valve (Fig. 3.12);
    /// the spools' solves started at `guess` (swing, stick).
    ///
    /// A braking swing (its inlet partly fed by the make-up, [`super::braking`]) takes only
    /// q_p ≤ Q_sw from the pump, so its centre passes q − q_p to the stick valve, whose supply
    /// pressure is the swing valve's downstream pressure: q_p is then the root of
    /// q_p = pump-fed inflow of the swing at the stick valve's supply for q − q_p, which falls
    /// as q_p rises (less flow to the stick, a lower downstream pressure, a lower P2).
    fn line2(&self, d: &CircuitDemand, q: f64, guess: [f64; 2]) -> (ValveState, ValveState) {
        let swing_in = if d[0].moving { d[0].q_in } else { 0.0 };
        let q_stick_valve = (q - swing_in).max(0.0);
        let stick = self.valve_solve(2, &d[2], q_stick_valve, self.p_tank, guess[1]);
        let swing = self.valve_solve(0, &d[0], q, stick.p_supply, guess[0]);
        if swing.q_makeup <= 0.0 {
            return (swing, stick);
        }
        let at = |q_p: f64| {
            let stick = self.valve_solve(2, &d[2], (q - q_p).max(0.0), self.p_tank, stick.spool);
            (self.valve_solve(0, &d[0], q, stick.p_supply, swing.spool), stick)
        };
        let pumped = |s: &ValveState| swing_in - s.q_makeup;
        // f(q_p) = pumped(q_p) − q_p falls with q_p: < 0 at Q_sw (the first solve's, the swing
        // brakes there), ≥ 0 at 0. Secant steps from Q_sw and the first solve's pump-fed share,
        // which lies near the root (the stick's supply pressure moves the swing's share little);
        // Brent on [0, Q_sw] where a step leaves that bracket.
        let hi = swing_in.min(q);
        let (mut x0, mut f0) = (hi, pumped(&swing) - hi);
        let mut x1 = pumped(&swing).clamp(0.0, hi);
        for _ in 0..SPLIT_SECANT_STEPS {
            let state = at(x1);
            let f1 = pumped(&state.0) - x1;
            if f1.abs() <= SPLIT_TOL || (x1 - x0).abs() <= SPLIT_TOL {
                return state;
            }
            let next = x1 - f1 * (x1 - x0) / (f1 - f0);
            if !(next >= 0.0 && next <= hi) {
                break;
            }
            (x0, f0, x1) = (x1, f1, next);
        }
        let f = |q_p: f64| pumped(&at(q_p).0) - q_p;
        let f_lo = f(0.0);
        if !(f_lo > 0.0) {
            return at(0.0);
        }
        let q_p = brent_from(0.0, f_lo, hi, pumped(&swing) - hi, f, SPLIT_TOL, 0.0).unwrap_or(hi);
        at(q_p)
    }

    /// Flow each pump must deliver for the desired motion without cross-overs, the thesis's
    /// circuit (Fig. 3.1): max(Q_bo, Q_sw + Q_st).
    #[inline]
    pub fn flow_needed_thesis(d: &CircuitDemand) -> f64 {
        d[1].q_in.max(d[0].q_in + d[2].q_in)
    }

    /// Solves both lines at pump flow q, each spool's solve started at its guess (swing, boom,
    /// stick; NaN for none); returns the states and the pressure sum P1 + P2.
    fn lines_near(&self, d: &CircuitDemand, q: f64, guess: &[f64; 3]) -> ([ValveState; 3], f64) {
        let boom = self.line1(d, q, guess[1]);
        let (swing, stick) = self.line2(d, q, [guess[0], guess[2]]);
        let sum = boom.p_supply + swing.p_supply;
        ([swing, boom, stick], sum)
    }

    /// Largest pressure-to-relief ratio over the pump, line and motor pressures of the valve
    /// states `v` (swing, boom, stick; ≤ 1 is allowed).
    ///
    /// With [`Braking::Ports`] the cylinder lines are held to their port reliefs and a braking
    /// inlet to the make-up's reach ([`super::MakeUp::ratio`]): the braking bound. With
    /// [`Braking::Free`], the thesis's reading, every line to the main relief.
    pub fn relief_ratio(&self, v: &[ValveState; 3]) -> f64 {
        let pumps = v[1].p_supply.max(v[0].p_supply).max(v[2].p_supply) / self.usable(self.main_relief);
        let [swing_relief, boom_relief, stick_relief] = self.reliefs();
        let lines = (v[1].p_in.max(v[1].p_out) / boom_relief)
            .max(v[2].p_in.max(v[2].p_out) / stick_relief)
            .max(v[0].p_in.max(v[0].p_out) / swing_relief);
        let ratio = pumps.max(lines);
        match self.braking {
            Braking::Free => ratio,
            Braking::Ports => v
                .iter()
                .fold(ratio, |r, s| r.max(self.makeup.ratio(s, self.k, self.p_tank))),
        }
    }

    /// Feasibility margin of one instant, solved: ≤ 0 when the pumps can deliver the desired
    /// flows at the pressures they need (k = 1) and every pressure is within relief; > 0
    /// otherwise. With it the spool displacements solved (swing, boom, stick), the guesses for
    /// [`Hydraulics::margin_bound`] and the next solve at a nearby demand.
    ///
    /// With both lines solved at the needed flow, feasibility is Q_need ≤ f(P1 + P2): P1, P2 rise
    /// with Q while f falls, so a consistent operating point exists iff this holds at Q_need.
    ///
    /// `guess` starts the spools' solves ([`Valve::solve_near`](super::Valve::solve_near)) at the
    /// spools a nearby demand gave: the same margin to the solves' 1e-13, found in fewer steps.
    /// With cross-overs, the smaller of the margins with them closed and combining, solved cold
    /// (the spools NaN).
    pub fn solve_margin(&self, d: &CircuitDemand, guess: Option<&[f64; 3]>) -> Margin {
        if self.crossover_on() {
            let value = self
                .modes()
                .iter()
                .map(|&m| self.margin_of(d, m, &self.circuit(d, Self::need(d, m), m)))
                .fold(f64::INFINITY, f64::min);
            return Margin {
                value,
                spools: [f64::NAN; 3],
            };
        }
        let c = self.circuit_near(
            d,
            Self::need(d, Mode::Thesis),
            Mode::Thesis,
            guess.unwrap_or(&[f64::NAN; 3]),
        );
        Margin {
            value: f64::INFINITY.min(self.margin_of(d, Mode::Thesis, &c)),
            spools: c.valves.map(|v| v.spool),
        }
    }

    /// An upper bound on [`Hydraulics::solve_margin`] from guessed spool displacements (swing,
    /// boom, stick; each valve's own bound from its guess, `Valve::solve_bound`) at the cost of
    /// about one evaluation of each valve's flow balance instead of a root find per valve: a
    /// bound below zero proves the demand feasible without solving the circuit. +∞ where no
    /// bound follows (cross-overs on, a pump flow that rises with pressure somewhere, a guess
    /// missing).
    pub fn margin_bound(&self, d: &CircuitDemand, spools: &[f64; 3]) -> f64 {
        if !self.bounds_apply() {
            return f64::INFINITY;
        }
        let (k, pt) = (self.k, self.p_tank);
        // A valve that may brake an overrunning load is solved on another branch than the
        // bound's argument covers: no bound there.
        if self.braking == Braking::Ports && (0..3).any(|i| self.valves[i].braking_spool(&d[i], pt, k, pt).is_some()) {
            return f64::INFINITY;
        }
        let q = Self::flow_needed_thesis(d);
        let bound = || -> Option<f64> {
            let boom = self.valves[1].solve_bound(&d[1], q, pt, k, pt, spools[1])?;
            let q_stick_valve = (q - if d[0].moving { d[0].q_in } else { 0.0 }).max(0.0);
            let stick = self.valves[2].solve_bound(&d[2], q_stick_valve, pt, k, pt, spools[2])?;
            // The swing valve's supply rises with its downstream pressure: bound it at the stick's bound.
            let swing = self.valves[0].solve_bound(&d[0], q, stick.p_supply, k, pt, spools[0])?;
            let flow = q / self.usable_flow(boom.p_supply + swing.p_supply) - 1.0;
            Some(flow.max(self.relief_ratio(&[swing, boom, stick]) - 1.0))
        };
        bound().filter(|m| !m.is_nan()).unwrap_or(f64::INFINITY)
    }

    /// A lower bound on [`Hydraulics::solve_margin`] without solving any valve (−∞ where no bound
    /// follows: cross-overs on, a pump flow that rises with pressure somewhere). A moving
    /// actuator's inlet needs at least P_load + (A_o/A_i) P_tank (eqs. 3.21, 3.45, the outlet at
    /// tank) and its valve's supply at least that; a still one's line holds its holding pressure,
    /// and its valve's supply is at least the pressure downstream of it (tank, or the stick
    /// valve's supply for the swing valve, Fig. 3.12). The pumps then deliver no more than f at the
    /// sum of those (f never rises with pressure). Above zero it proves a demand infeasible: a
    /// speed far past the limits costs one pass over the demands instead of a solve.
    pub fn margin_floor(&self, d: &CircuitDemand) -> f64 {
        if !self.bounds_apply() {
            return f64::NEG_INFINITY;
        }
        let pt = self.p_tank;
        let moving = |x: &Demand| x.moving && x.q_in > 0.0;
        // A braking inlet sits below tank pressure, at most down to the vapour pressure, and its
        // valve's supply may too (Braking::Ports).
        let lowest = match self.braking {
            Braking::Ports => self.makeup.p_vapour.min(pt),
            Braking::Free => pt,
        };
        let line = |x: &Demand| {
            if moving(x) {
                let p = x.p_load + x.area_ratio * pt;
                if p >= pt { p } else { lowest }
            } else {
                x.p_hold
            }
        };
        let supply = |x: &Demand, down: f64| if moving(x) { line(x) } else { down };
        let stick = supply(&d[2], pt);
        let (p1, p2) = (supply(&d[1], pt), supply(&d[0], stick));
        let [swing_relief, boom_relief, stick_relief] = self.reliefs();
        let relief = (p1.max(p2).max(stick) / self.usable(self.main_relief))
            .max(line(&d[1]) / boom_relief)
            .max(line(&d[2]) / stick_relief)
            .max(line(&d[0]) / swing_relief)
            - 1.0;
        let flow = Self::flow_needed_thesis(d) / self.usable_flow(p1 + p2) - 1.0;
        let floor = flow.max(relief);
        if floor.is_nan() { f64::NEG_INFINITY } else { floor }
    }

    /// Whether [`Hydraulics::margin_bound`] and [`Hydraulics::margin_floor`] bound anything
    /// here: no cross-overs, and a pump whose flow never rises with pressure (a machine file's
    /// never does).
    #[inline]
    fn bounds_apply(&self) -> bool {
        !self.crossover_on() && self.pump.table.non_increasing()
    }

    /// k = k1 k2 of Sec. 3.2.1 at one instant (1 when the demand can be met), from the flow the
    /// pumps deliver: where Q_need ≤ f(P1 + P2) at the need, k = 1; else k1, k2 (3.8)–(3.11) at
    /// the pumps' own flow, the fixed point q = f(P1(q) + P2(q)) (3.23) with every spool solved
    /// by (3.12)/(3.25)/(3.31) at q and saturated where q is less than its actuator asks, P1, P2
    /// by eq. (3.22) at the desired velocity (ours: the consistent form of the thesis's one-step
    /// lag, Sec. 3.2.1 c).
    /// With cross-overs, the larger of k with them closed and combining.
    pub fn k_factor(&self, d: &CircuitDemand) -> f64 {
        let k_in = |mode: Mode| {
            let c = self.circuit(d, Self::need(d, mode), mode);
            let q_avail_need = self.pump.flow(c.sum);
            let q = if Self::need(d, mode) <= q_avail_need {
                q_avail_need
            } else {
                self.received_flow(d, mode, &c).q
            };
            Self::scaling_in(mode, q, d[0].q_in, d[1].q_in, d[2].q_in).2
        };
        self.modes().iter().map(|&m| k_in(m)).fold(0.0, f64::max)
    }

    /// The pumps' own flow where they cannot deliver the need, Q_need > f(P1 + P2) at the need
    /// (ours, the consistent form of the thesis's one-step lag of Sec. 3.2.1 c): the fixed point
    /// q = f(P1(q) + P2(q)) (3.23), with every spool solved at pump flow q by eq. (3.12)/(3.25)/
    /// (3.31), saturated (centre closed, eq. 3.22 at the desired velocity) where q is less than
    /// its actuator asks. `at_need` is the circuit solved at the mode's need.
    ///
    /// q − f(P1(q) + P2(q)) is > 0 at Q_need, ≤ 0 at 0 (f ≥ 0), and where the pressures do not
    /// fall with q (every valve of the thesis's circuit) ≤ 0 at f(P1 + P2) at the need too: Brent
    /// on [f at the need, Q_need], else on [0, Q_need]. Without a root (a NaN) it falls back to f
    /// at the need's pressures and the circuit at the need, and says so at debug level.
    ///
    /// P2 jumps where q passes Q_sw: below it the swing's saturated spool closes its centre and
    /// the stick gets nothing, so only the swing's pressure counts; above it the stick's
    /// desired-velocity pressure does. Where the sign change sits on that jump, there is no q
    /// with q = f(P1 + P2) exactly: the pumps deliver the flow at the jump's foot (the swing
    /// served, the stick not), the state there, q < f(P1 + P2) (the pump curve's pressure lies
    /// between the two sides'). The result is always the solved flow nearest the root with
    /// q ≤ f(P1 + P2).
    fn received_flow(&self, d: &CircuitDemand, mode: Mode, at_need: &Lines) -> Received {
        let q_need = Self::need(d, mode);
        let q_avail_need = self.pump.flow(at_need.sum);
        // The circuits the root finder solved, so that the root's is not solved again; each
        // solve starts from the last one's spools.
        let seen = std::cell::RefCell::new(Vec::with_capacity(16));
        let g = |q: f64| {
            let guess = seen
                .borrow()
                .last()
                .map_or(at_need.valves, |(_, c): &(f64, Lines)| c.valves)
                .map(|v| v.spool);
            let c = self.circuit_near(d, q, mode, &guess);
            let r = q - self.pump.flow(c.sum);
            seen.borrow_mut().push((q, c));
            r
        };
        let g_need = q_need - q_avail_need;
        let g_lo = g(q_avail_need);
        let root = if g_lo <= 0.0 {
            brent_from(q_avail_need, g_lo, q_need, g_need, &g, RECEIVED_FLOW_TOL, 0.0)
        } else {
            tracing::debug!(
                q_need,
                q_avail_need,
                "received flow: pressures fall with the pump flow here, bracketing from zero"
            );
            let g_0 = g(0.0);
            brent_from(0.0, g_0, q_need, g_need, &g, RECEIVED_FLOW_TOL, 0.0)
        };
        let seen = seen.into_inner();
        let evaluations = seen.len();
        let Some(root) = root else {
            tracing::debug!(
                q_need,
                q_avail_need,
                "received flow: no root, taking f at the need's pressures"
            );
            return Received {
                q: q_avail_need,
                lines: *at_need,
                evaluations,
                converged: false,
            };
        };
        // The solved flow nearest the root on its side q ≤ f(P1 + P2): the root itself where the
        // pressures are continuous in q, the foot of the jump where they are not.
        let foot = seen
            .iter()
            .filter(|(q, c)| *q - self.pump.flow(c.sum) <= 0.0)
            .min_by(|a, b| (a.0 - root).abs().total_cmp(&(b.0 - root).abs()))
            .copied();
        let (q, lines) = foot.unwrap_or_else(|| (root, self.circuit(d, root, mode)));
        Received {
            q,
            lines,
            evaluations,
            converged: true,
        }
    }

    /// The consistent steady operating point for the demand: the common pump flow Q solving
    /// Q = f(P1(Q) + P2(Q)) when the demand can be met, or, with k < 1, when it cannot, the pumps'
    /// own flow of [`Hydraulics::k_factor`] (the spools saturated where that flow is less than
    /// their actuators ask). Where the demand is within relief at its
    /// need, P1 and P2 are held at the main relief setting by its valve ([`OperatingPoint::q_relief`]).
    ///
    /// With cross-overs: closed when that meets the demand, else combining when that does, else
    /// whichever gives the larger k.
    pub fn operating_point(&self, d: &CircuitDemand) -> OperatingPoint {
        let modes = self.modes();
        // Each mode's circuit at its needed flow, solved once for the test and the operating point.
        let at_need = |m: Mode| self.circuit(d, Self::need(d, m), m);
        let feasible = modes
            .iter()
            .copied()
            .map(|m| (m, at_need(m)))
            .find(|(m, c)| self.margin_of(d, *m, c) <= 0.0);
        match feasible {
            Some((mode, c)) => self.op_in(d, mode, c),
            None => {
                let mode = modes
                    .iter()
                    .copied()
                    .map(|m| (m, self.op_in(d, m, at_need(m)).k))
                    .fold((modes[0], f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a })
                    .0;
                self.op_in(d, mode, at_need(mode))
            }
        }
    }

    /// The margin of [`Hydraulics::solve_margin`] in one mode, from the circuit already solved
    /// at the mode's needed flow.
    fn margin_of(&self, d: &CircuitDemand, mode: Mode, c: &Lines) -> f64 {
        let flow = Self::need(d, mode) / self.usable_flow(c.sum) - 1.0;
        flow.max(self.relief_ratio(&c.valves) - 1.0)
    }

    /// [`Hydraulics::operating_point`] in one mode, from the circuit solved at its needed flow.
    fn op_in(&self, d: &CircuitDemand, mode: Mode, at_need: Lines) -> OperatingPoint {
        let q_need = Self::need(d, mode);
        let (v_need, sum_need) = (at_need.valves, at_need.sum);
        let q_avail_need = self.pump.flow(sum_need);
        let met = q_need <= q_avail_need;
        let received = (!met).then(|| self.received_flow(d, mode, &at_need));
        let q_available = received.map_or(q_avail_need, |r| r.q);
        let (k1, k2, k) = Self::scaling_in(mode, q_available, d[0].q_in, d[1].q_in, d[2].q_in);
        let within_relief = self.relief_ratio(&v_need) <= 1.0;
        // Ours: on the thesis's circuit, a pump pressure that the flow past the need would raise
        // above the main relief setting is held there by the relief valve, which vents the rest;
        // the pumps then see P1 + P2 with that pressure capped. (A demand not within relief at
        // its need is infeasible anyway, and is reported as solved.)
        let relieve = mode == Mode::Thesis && within_relief;
        let relief = self.main_relief;
        let pump_sum = |c: &Lines| {
            if relieve {
                c.valves[1].p_supply.min(relief) + c.valves[0].p_supply.min(relief)
            } else {
                c.sum
            }
        };
        let (q, c) = if met {
            // q − f(P1 + P2) rises with q (the pressures rise, f falls): ≤ 0 at Q_need, and ≥ 0
            // at f's value there, so the operating point lies between the two.
            // The circuits the root finder solved, so that the root's is not solved again; each
            // solve starts from the last one's spools.
            let seen = std::cell::RefCell::new(Vec::with_capacity(8));
            let g = |q: f64| {
                let guess = seen
                    .borrow()
                    .last()
                    .map_or(v_need, |(_, c): &(f64, Lines)| c.valves)
                    .map(|v| v.spool);
                let c = self.circuit_near(d, q, mode, &guess);
                let r = q - self.pump.flow(pump_sum(&c));
                seen.borrow_mut().push((q, c));
                r
            };
            let q = if q_need == q_avail_need {
                q_need
            } else {
                brent_from(
                    q_need,
                    q_need - q_avail_need,
                    q_avail_need,
                    g(q_avail_need),
                    g,
                    1e-12,
                    1e-14,
                )
                .unwrap_or_else(|| {
                    tracing::debug!(
                        q_need,
                        q_avail_need,
                        "operating point: pump flow not bracketed, taking the need"
                    );
                    q_need
                })
            };
            let c = seen.borrow().iter().rev().find(|(x, _)| *x == q).map(|(_, c)| *c);
            (q, c.unwrap_or_else(|| self.circuit(d, q, mode)))
        } else {
            received.map_or((q_need, at_need), |r| (r.q, r.lines))
        };
        let mut v = c.valves;
        let mut q_relief = [0.0; 2];
        if relieve && q > q_need {
            // A relieving line passes the largest supply flow that keeps it at the setting.
            if v[1].p_supply > relief {
                let q1 = largest_within(q_need, q, |qs| self.line1(d, qs, v[1].spool).p_supply - relief);
                (v[1], q_relief[0]) = (self.line1(d, q1, v[1].spool), q - q1);
            }
            if v[0].p_supply > relief {
                let q2 = largest_within(q_need, q, |qs| {
                    self.line2(d, qs, [v[0].spool, v[2].spool]).0.p_supply - relief
                });
                ((v[0], v[2]), q_relief[1]) = (self.line2(d, q2, [v[0].spool, v[2].spool]), q - q2);
            }
        }
        OperatingPoint {
            q_pump: q,
            q_available: if met { q } else { q_available },
            q_need,
            p1: v[1].p_supply,
            p2: v[0].p_supply,
            p_stick_supply: v[2].p_supply,
            valves: v,
            k1,
            k2,
            k,
            within_relief,
            crossover: c.crossover,
            q_relief,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn operating_point_satisfies_the_flow_balances_and_the_pump_curve() {
        // Eqs. (3.12), (3.25), (3.31) and (3.23) at the solved point, for a mid-motion demand.
        let m = crate::machine::Machine::bundled().unwrap();
        let h = &m.hydraulics;
        let d = h.demands(&[0.0, 0.1, -1.4], &[0.1, 0.06, -0.04], &[3e4, 1e5, -3e4]);
        let op = h.operating_point(&d);
        assert!(op.k == 1.0 && op.q_pump >= op.q_need);
        let [sw, bo, st] = op.valves;
        assert_relative_eq!(bo.q_bypass + d[1].q_in, op.q_pump, max_relative = 1e-9); // (3.12)
        assert_relative_eq!(sw.q_bypass + d[0].q_in, op.q_pump, max_relative = 1e-9); // (3.25)
        assert_relative_eq!(st.q_bypass + d[2].q_in, sw.q_bypass, max_relative = 1e-9); // (3.31)
        assert_relative_eq!(op.q_pump, h.pump.flow(op.p1 + op.p2), max_relative = 1e-9); // (3.23)
        // Orifice law (3.26) across the swing valve's inlet.
        let ai = h.valves[0].inlet.eval(sw.spool);
        assert_relative_eq!(d[0].q_in, h.k * ai * (op.p2 - sw.p_in).sqrt(), max_relative = 1e-9);
    }

    #[test]
    fn a_pump_pressure_the_spare_flow_would_raise_past_relief_is_held_there() {
        // Boom and stick lifting slowly with loads that put P1, P2 or both at the need a hair
        // under relief: the pump delivers more than the need, and that flow would raise them past
        // the setting. The relief valves hold them at the setting and vent the rest; the pump
        // curve sees the held pressures.
        let m = crate::machine::Machine::bundled().unwrap();
        let h = &m.hydraulics;
        let demand = |boom: f64, stick: f64| h.demands(&[0.0, 0.1, -1.4], &[0.0, 0.02, -0.02], &[0.0, boom, stick]);
        let at_need = |d: &CircuitDemand| h.circuit(d, Hydraulics::flow_needed_thesis(d), Mode::Thesis).valves;
        // The load that puts a pump pressure 1e-6 under relief at the need (bisection).
        let just_under = |pressure: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64| {
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if pressure(mid) < h.main_relief * (1.0 - 1e-6) {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            lo
        };
        let (boom_easy, stick_easy) = (1e5, -3e4);
        let boom_near = just_under(&|t| at_need(&demand(t, stick_easy))[1].p_supply, 1e4, 2e6);
        let stick_near = just_under(&|t| at_need(&demand(boom_easy, t))[0].p_supply, -1e4, -2e6);
        for (boom, stick, held) in [
            (boom_near, stick_easy, [true, false]),
            (boom_easy, stick_near, [false, true]),
            (boom_near, stick_near, [true, true]),
        ] {
            let d = demand(boom, stick);
            let op = h.operating_point(&d);
            assert!(
                op.within_relief && op.k == 1.0 && op.q_pump > op.q_need * 1.01,
                "{op:?}"
            );
            let unrelieved = h.circuit(&d, op.q_pump, Mode::Thesis).valves;
            let [p1, p2] = [op.p1, op.p2];
            for (line, (p, was)) in [(p1, unrelieved[1].p_supply), (p2, unrelieved[0].p_supply)]
                .into_iter()
                .enumerate()
            {
                assert!(p <= h.main_relief, "line {line}: {p} above relief");
                if held[line] {
                    assert!(
                        was > h.main_relief,
                        "line {line}: the spare flow must push it past relief for this test ({was})"
                    );
                    assert!(
                        p > h.main_relief * (1.0 - 1e-9) && op.q_relief[line] > 0.0,
                        "line {line}: {p}, vented {:?}",
                        op.q_relief
                    );
                } else {
                    assert_eq!(op.q_relief[line], 0.0);
                }
            }
            // Each line passes the pump's flow less what its relief valve vents: (3.12), (3.25)
            // and (3.31) with the relief.
            let [sw, bo, st] = op.valves;
            assert_relative_eq!(bo.q_bypass + d[1].q_in + op.q_relief[0], op.q_pump, max_relative = 1e-9);
            assert_relative_eq!(sw.q_bypass + d[0].q_in + op.q_relief[1], op.q_pump, max_relative = 1e-9);
            assert_relative_eq!(st.q_bypass + d[2].q_in, sw.q_bypass, max_relative = 1e-9);
            // The pump curve at the held pressures (3.23).
            assert_relative_eq!(op.q_pump, h.pump.flow(op.p1 + op.p2), max_relative = 1e-9);
        }
        // Far from relief nothing is vented.
        let easy = h.operating_point(&demand(boom_easy, stick_easy));
        assert_eq!(easy.q_relief, [0.0; 2]);
        assert_relative_eq!(easy.q_pump, h.pump.flow(easy.p1 + easy.p2), max_relative = 1e-9);
        // A demand over relief at its need is infeasible, and nothing is held or vented.
        let over = h.operating_point(&demand(boom_near * 1.01, stick_easy));
        assert!(!over.within_relief && over.q_relief == [0.0; 2]);
    }

    #[test]
    fn margin_bound_never_falls_below_the_margin_whatever_the_guess() {
        // Random demands (speeds, loads, directions) and random spool guesses: the bound is an
        // upper bound of the solved margin, exact-ish at the solved spools, and it proves
        // feasibility of most feasible demands from the solved spools of a nearby one.
        let m = crate::machine::Machine::bundled().unwrap();
        let h = &m.hydraulics;
        let mut rnd = crate::test_support::lcg(1999);
        let (mut proved, mut feasible) = (0, 0);
        for _ in 0..4000 {
            let (q1, q2) = (-0.4 + 1.0 * rnd(), -2.5 + 1.8 * rnd());
            let qd = [0.6 * rnd() - 0.3, 0.5 * rnd() - 0.25, 0.8 * rnd() - 0.4]
                .map(|v: f64| if v.abs() < 0.02 { 0.0 } else { v });
            let t = [8e4 * rnd() - 4e4, 4e5 * rnd() - 1e5, 2e5 * rnd() - 1.5e5];
            let d = h.demands(&[0.0, q1, q2], &qd, &t);
            let Margin { value: exact, spools } = h.solve_margin(&d, None);
            let guess = [rnd(), rnd(), rnd()];
            let bound = h.margin_bound(&d, &guess);
            assert!(
                bound >= exact - 1e-12 * (1.0 + exact.abs()),
                "bound {bound} below margin {exact} for guess {guess:?}"
            );
            let at_solution = h.margin_bound(&d, &spools);
            assert!(
                at_solution >= exact - 1e-12 * (1.0 + exact.abs()),
                "{at_solution} vs {exact}"
            );
            // A 1 % faster demand from the solved spools.
            let d2 = h.demands(&[0.0, q1, q2], &qd.map(|v| 1.01 * v), &t);
            let exact2 = h.solve_margin(&d2, None).value;
            let bound2 = h.margin_bound(&d2, &spools);
            assert!(
                bound2 >= exact2 - 1e-12 * (1.0 + exact2.abs()),
                "bound {bound2} below margin {exact2}"
            );
            // A demand with a valve that may brake has no bound (Braking::Ports); the rest must be proved.
            let brakes = (0..3).any(|i| h.valves[i].braking_spool(&d2[i], h.p_tank, h.k, h.p_tank).is_some());
            if exact2 < -0.05 && !brakes {
                feasible += 1;
                proved += usize::from(bound2 < 0.0);
            }
        }
        assert!(
            feasible > 100 && proved * 10 >= feasible * 9,
            "{proved} of {feasible} proved feasible"
        );
    }

    #[test]
    fn margin_floor_never_rises_above_the_margin_and_proves_far_demands_infeasible() {
        // Random demands, from slow to far past the pumps' flow: the floor is a lower bound of
        // the solved margin, and it proves most demands with a margin above 1 infeasible.
        let m = crate::machine::Machine::bundled().unwrap();
        let h = &m.hydraulics;
        let mut rnd = crate::test_support::lcg(7);
        let (mut far, mut proved, mut feasible) = (0, 0, 0);
        for _ in 0..4000 {
            let (q1, q2) = (-0.4 + 1.0 * rnd(), -2.5 + 1.8 * rnd());
            let scale = 4.0 * rnd();
            let qd = [0.6 * rnd() - 0.3, 0.5 * rnd() - 0.25, 0.8 * rnd() - 0.4]
                .map(|v: f64| if v.abs() < 0.02 { 0.0 } else { scale * v });
            let t = [8e4 * rnd() - 4e4, 4e5 * rnd() - 1e5, 2e5 * rnd() - 1.5e5].map(|v| scale * v);
            let d = h.demands(&[0.0, q1, q2], &qd, &t);
            let (exact, floor) = (h.solve_margin(&d, None).value, h.margin_floor(&d));
            assert!(
                floor <= exact + 1e-12 * (1.0 + exact.abs()),
                "floor {floor} above margin {exact}"
            );
            feasible += usize::from(exact <= 0.0);
            if exact > 1.0 {
                far += 1;
                proved += usize::from(floor > 0.0);
            }
        }
        assert!(
            feasible > 100 && far > 100 && proved * 2 >= far,
            "{proved} of {far} proved infeasible ({feasible} feasible)"
        );
    }

    #[test]
    fn k_factors_follow_3_8_to_3_11() {
        // All demands met: k = 1.
        assert_eq!(scaling_factors(3.0, 1.0, 2.0, 1.0), (1.0, 1.0, 1.0));
        // Boom alone over the limit: k1 = Q / Q_bo, then the line-2 sum fits.
        let (k1, k2, k) = scaling_factors(2.0, 0.5, 4.0, 0.5);
        assert_relative_eq!(k1, 0.5);
        assert_relative_eq!(k2, 1.0);
        assert_relative_eq!(k, 0.5);
        // Swing + stick over the limit (each alone within): k1 = 1, k2 = Q / (Q_sw + Q_st).
        let (k1, k2, _) = scaling_factors(2.0, 1.5, 1.0, 1.5);
        assert_relative_eq!(k1, 1.0);
        assert_relative_eq!(k2, 2.0 / 3.0);
        // k·max(Q_bo, Q_sw + Q_st) never exceeds Q.
        for (q, a, b, c) in [(1.0, 2.0, 0.3, 0.9), (2.0, 0.1, 5.0, 3.0), (0.7, 0.7, 0.7, 0.7)] {
            let (_, _, k) = scaling_factors(q, a, b, c);
            assert!(k * f64::max(b, a + c) <= q * (1.0 + 1e-12));
        }
    }

    /// Today's k before the pumps' own flow (the reference of the k = 1 sweep): k1, k2 at f of
    /// P1 + P2 with both lines solved at the need.
    fn k_factor_at_need(h: &Hydraulics, d: &CircuitDemand) -> f64 {
        let k_in = |mode: Mode| {
            let sum = h.circuit(d, Hydraulics::need(d, mode), mode).sum;
            Hydraulics::scaling_in(mode, h.pump.flow(sum), d[0].q_in, d[1].q_in, d[2].q_in).2
        };
        h.modes().iter().map(|&m| k_in(m)).fold(0.0, f64::max)
    }

    /// A random instant: joint angles within their ranges, velocities up to `speed` times a
    /// brisk motion, loads from holding to heavy.
    fn random_demand(h: &Hydraulics, rnd: &mut impl FnMut() -> f64, speed: f64) -> CircuitDemand {
        let pos = [0.0, -0.4 + rnd(), -2.5 + 1.8 * rnd()];
        let vel = [0.6 * rnd() - 0.3, 0.5 * rnd() - 0.25, 0.8 * rnd() - 0.4]
            .map(|v: f64| if v.abs() < 0.02 { 0.0 } else { speed * v });
        let torque = [8e4 * rnd() - 4e4, 4e5 * rnd() - 1e5, 2e5 * rnd() - 1.5e5];
        h.demands(&pos, &vel, &torque)
    }

    #[test]
    fn where_the_pumps_deliver_the_need_k_is_todays() {
        // Scaled versions of feasible demands, from a crawl to far past the pumps, on the
        // thesis's circuit and with cross-overs: wherever today's reading gives k = 1 the new k
        // and the operating point's are exactly 1; elsewhere the pumps' own flow gives no less.
        let m = crate::machine::Machine::bundled().unwrap();
        let mut rnd = crate::test_support::lcg(315);
        let (mut one, mut below) = (0, 0);
        for machine in [m.clone(), m.with_crossover(true)] {
            let h = &machine.hydraulics;
            for _ in 0..40 {
                let pos = [0.0, -0.4 + rnd(), -2.5 + 1.8 * rnd()];
                let vel = [0.6 * rnd() - 0.3, 0.5 * rnd() - 0.25, 0.8 * rnd() - 0.4];
                let torque = [8e4 * rnd() - 4e4, 4e5 * rnd() - 1e5, 2e5 * rnd() - 1.5e5];
                for i in 1..=60 {
                    let s = 0.1 * f64::from(i);
                    let d = h.demands(&pos, &vel.map(|v| s * v), &torque);
                    let (today, k) = (k_factor_at_need(h, &d), h.k_factor(&d));
                    if today == 1.0 {
                        one += 1;
                        assert_eq!(k, 1.0, "{d:?}");
                        assert_eq!(h.operating_point(&d).k, 1.0, "{d:?}");
                    } else {
                        below += 1;
                        assert!(k < 1.0 && k >= today, "k {k} vs today's {today} for {d:?}");
                    }
                }
            }
        }
        assert!(one > 500 && below > 500, "{one} at k = 1, {below} below");
    }

    #[test]
    fn below_k_1_the_pumps_deliver_their_own_flow_and_every_line_balances() {
        // Random demands the pumps cannot meet: at the operating point q = f(P1 + P2) (3.23), or
        // q at the foot of P2's jump at Q_sw (the swing served, the stick cut off, just past it
        // q > f); and each line passes the pump's own q, Q = Q_i + Q_e (3.12), (3.25), (3.31),
        // with Q_i what the actuator receives (all of q where its spool saturates); k1, k2 at q.
        let m = crate::machine::Machine::bundled().unwrap();
        let h = &m.hydraulics;
        let mut rnd = crate::test_support::lcg(2315);
        let (mut tested, mut at_jump) = (0, 0);
        while tested < 500 {
            let speed = 1.0 + 5.0 * rnd();
            let d = random_demand(h, &mut rnd, speed);
            let op = h.operating_point(&d);
            if op.k >= 1.0 {
                continue;
            }
            tested += 1;
            let q = op.q_pump;
            assert!(q < op.q_need && q == op.q_available, "{op:?}");
            if on_curve_or_at_jump(h, &d, Mode::Thesis, q, op.p1 + op.p2) {
                at_jump += 1;
                assert!((q - d[0].q_in).abs() <= 1e-12, "a jump off Q_sw: {q} vs {}", d[0].q_in);
            }
            let asked = |i: usize| if d[i].moving { d[i].q_in } else { 0.0 };
            let [sw, bo, st] = op.valves;
            let balance = |v: &ValveState, i: usize, supply: f64| {
                // A braking actuator's make-up feeds what the supply does not (never saturated).
                let fed = asked(i) - v.q_makeup;
                let received = fed.min(supply);
                if received < fed && v.q_makeup == 0.0 {
                    assert!(v.spool == 1.0 && v.q_bypass == 0.0, "{i}: saturated {v:?}");
                }
                assert_relative_eq!(received + v.q_bypass, supply, max_relative = 1e-9, epsilon = 1e-15);
            };
            balance(&bo, 1, q); // (3.12)
            balance(&sw, 0, q); // (3.25)
            balance(&st, 2, sw.q_bypass); // (3.31)
            let (k1, k2, k) = scaling_factors(q, d[0].q_in, d[1].q_in, d[2].q_in);
            assert_eq!((op.k1, op.k2, op.k), (k1, k2, k));
            assert!(op.k * op.q_need <= q * (1.0 + 1e-12));
        }
        println!("{tested} demands past the pumps, {at_jump} at the jump of P2");
    }

    /// Asserts eq. (3.23), q = f(P1 + P2) to 1e-9, at pump flow `q` with pressure sum `sum`, or
    /// that q is the foot of a jump in the pressures (q < f there, q > f just past it); whether
    /// it was a jump.
    fn on_curve_or_at_jump(h: &Hydraulics, d: &CircuitDemand, mode: Mode, q: f64, sum: f64) -> bool {
        let residual = q - h.pump.flow(sum);
        if residual.abs() <= 1e-9 * q.max(1e-6) {
            return false;
        }
        let past = q + 1e-13;
        let g_past = past - h.pump.flow(h.circuit(d, past, mode).sum);
        assert!(
            residual < 0.0 && g_past > 0.0,
            "neither on the pump curve nor at a jump: q {q}, q − f {residual}, just past {g_past}"
        );
        true
    }

    #[test]
    fn a_still_boom_and_swing_with_a_fast_stick_get_the_hand_computed_k() {
        // Boom and swing still, the stick asking Q_st past the pumps. Below Q_st the stick spool
        // saturates, so its supply is P_sat of eq. (3.22) at the desired velocity (full-stroke
        // areas), whatever q; the still boom and swing spools sit at neutral, their centres
        // passing the whole q: P1 = P_e + (q / k a_e,bo(0))², P2 = P_sat + (q / k a_e,sw(0))².
        // So P1 + P2 = c + β q² with c = P_e + P_sat, β = 1/(k a_e,bo(0))² + 1/(k a_e,sw(0))².
        // On the pump curve's piece [p_a, p_b] where f = f_a + s (P − p_a), q = f(c + β q²) is the
        // quadratic s β q² − q + f_a + s (c − p_a) = 0, whose positive root is
        // q = 2 c0 / (1 + √(1 − 4 s β c0)) with c0 = f_a + s (c − p_a); the right piece is the one
        // holding c + β q². Then k1 = q / Q_st and k2 = 1, so k = q / Q_st. Today's reading solves
        // the lines at Q_st: the centres pass Q_st, P1 + P2 = c + β Q_st², k = f(that) / Q_st.
        let m = crate::machine::Machine::bundled().unwrap();
        let h = &m.hydraulics;
        let (pt, kk) = (h.p_tank, h.k);
        let q_st = 5e-3;
        let stick = Demand {
            q_in: q_st,
            q_out: 0.5 * q_st,
            p_load: 15e6,
            area_ratio: 0.5,
            moving: true,
            p_hold: 15e6,
        };
        let d = [Demand::default(), Demand::default(), stick];
        let v = &h.valves[2];
        let p_out = pt + (stick.q_out / (kk * v.outlet.eval(1.0))).powi(2);
        let p_sat = stick.p_load + stick.area_ratio * p_out + (q_st / (kk * v.inlet.eval(1.0))).powi(2);
        let c = pt + p_sat;
        let beta = (kk * h.valves[1].bypass.eval(0.0)).powi(-2) + (kk * h.valves[0].bypass.eval(0.0)).powi(-2);
        let pts: Vec<(f64, f64)> = h.pump.table.points().collect();
        let q_hand = pts
            .windows(2)
            .find_map(|w| {
                let ((pa, fa), (pb, fb)) = (w[0], w[1]);
                let s = (fb - fa) / (pb - pa);
                let c0 = fa + s * (c - pa);
                let q = 2.0 * c0 / (1.0 + (1.0 - 4.0 * s * beta * c0).sqrt());
                let p = c + beta * q * q;
                (p >= pa && p <= pb).then_some(q)
            })
            .unwrap();
        let k_hand = q_hand / q_st;
        let k_today = h.pump.flow(c + beta * q_st * q_st) / q_st;
        assert!(k_today < k_hand - 0.05, "today's {k_today} vs {k_hand}");
        assert_relative_eq!(k_factor_at_need(h, &d), k_today, max_relative = 1e-12);
        assert_relative_eq!(h.k_factor(&d), k_hand, max_relative = 1e-9);
        let op = h.operating_point(&d);
        assert_relative_eq!(op.k, k_hand, max_relative = 1e-9);
        assert_relative_eq!(op.q_pump, q_hand, max_relative = 1e-9);
        assert_relative_eq!(op.p1 + op.p2, c + beta * q_hand * q_hand, max_relative = 1e-9);
    }

    #[test]
    fn the_pumps_own_flow_is_found_for_every_random_demand() {
        // 100 000 random demands the pumps cannot meet (run with --nocapture for the counts):
        // the fixed point is always bracketed and found, q = f(P1 + P2) there or q at the foot
        // of a jump in the pressures, within a bounded number of circuit solves; with
        // cross-overs, in both ways of running them.
        let m = crate::machine::Machine::bundled().unwrap();
        let xo = m.with_crossover(true);
        let mut rnd = crate::test_support::lcg(100_000);
        for (h, modes, wanted) in [
            (&m.hydraulics, &[Mode::Thesis][..], 100_000),
            (&xo.hydraulics, &[Mode::Closed, Mode::Combining][..], 10_000),
        ] {
            for &mode in modes {
                let (mut solved, mut drawn, mut total, mut most, mut jumps) = (0usize, 0usize, 0usize, 0usize, 0usize);
                while solved < wanted {
                    drawn += 1;
                    let speed = 1.0 + 5.0 * rnd();
                    let d = random_demand(h, &mut rnd, speed);
                    let q_need = Hydraulics::need(&d, mode);
                    let at_need = h.circuit(&d, q_need, mode);
                    if q_need <= h.pump.flow(at_need.sum) {
                        continue;
                    }
                    solved += 1;
                    let r = h.received_flow(&d, mode, &at_need);
                    assert!(r.converged, "{mode:?} {d:?}");
                    assert!(r.q >= 0.0 && r.q < q_need, "{} of {q_need}", r.q);
                    jumps += usize::from(on_curve_or_at_jump(h, &d, mode, r.q, r.lines.sum));
                    total += r.evaluations;
                    most = most.max(r.evaluations);
                }
                println!(
                    "{mode:?}: {solved} demands past the pumps (of {drawn} drawn), {jumps} at a jump of \
                     the pressures; circuit solves per fixed point: max {most}, mean {:.2}",
                    total as f64 / solved as f64
                );
                assert!(most <= crate::numeric::MAX_STEPS + 3, "{most}");
            }
        }
    }

    #[test]
    fn a_started_margin_is_the_cold_one() {
        // Random instants, the solves started near the cold spools or anywhere on the stroke:
        // the same margin and spools to the solves' tolerance.
        let m = crate::machine::Machine::bundled().unwrap();
        let h = &m.hydraulics;
        let mut rnd = crate::test_support::lcg(7);
        let chain = m.chain_with_payload(500.0);
        for n in 0..2000 {
            let s = crate::spline::JointState {
                pos: [rnd() * 3.0, -0.4 + rnd(), -2.5 + 1.8 * rnd()],
                vel: [(rnd() - 0.5) * 0.8, (rnd() - 0.5) * 0.4, (rnd() - 0.5) * 0.6],
                acc: [(rnd() - 0.5), (rnd() - 0.5), (rnd() - 0.5)],
            };
            let t = chain.inverse_dynamics(&s.pos, &s.vel, &s.acc, 1.0);
            let d = h.demands(&s.pos, &s.vel, &t);
            let Margin { value: m_cold, spools } = h.solve_margin(&d, None);
            let guess = if n % 2 == 0 {
                spools.map(|x| x + (rnd() - 0.5) * 1e-2)
            } else {
                [rnd(), rnd(), rnd()]
            };
            let Margin {
                value: m_warm,
                spools: warm_spools,
            } = h.solve_margin(&d, Some(&guess));
            assert!((m_warm - m_cold).abs() <= 1e-10, "margin {m_warm} vs {m_cold}");
            for (a, b) in warm_spools.iter().zip(&spools) {
                assert!((a - b).abs() <= 1e-12, "spool {a} vs {b}");
            }
        }
    }
}
