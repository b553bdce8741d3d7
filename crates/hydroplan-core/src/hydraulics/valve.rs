//! One open-centre spool valve and its actuator in steady state, eqs. (3.12)–(3.22) of
//! Sec. 3.2.1: the orifice areas versus spool displacement (Fig. 3.5), the flow balance
//! Q_supply = Q_i + Q_e solved for the spool (the planner's inverse solve), a cheap bound on
//! that solve, and the closed-form inflow at a given supply pressure (the forward solve's).
//!
//! Ours, not the thesis's: the spool is found by a root finder on the displacement (not fixed
//! spool increments).

use super::{MakeUp, Table};
use crate::actuator::Demand;

/// Most safeguarded Newton steps of [`Valve::solve`] on the piece holding the root.
const NEWTON_STEPS: usize = 100;

/// Orifice areas of one open-centre spool valve versus spool displacement, Fig. 3.5 (m²).
#[derive(Debug, Clone, PartialEq)]
pub struct Valve {
    /// Inlet a_i(x), pump to actuator.
    pub inlet: Table,
    /// Outlet a_o(x), actuator to tank.
    pub outlet: Table,
    /// Open-centre bypass a_e(x).
    pub bypass: Table,
    /// Displacement at which both the inlet and the outlet have begun to open (end of dead band).
    pub open_at: f64,
    /// Table breakpoints beyond `open_at`, sorted: between two of them every area is linear.
    breaks: Vec<f64>,
    /// Inlet, outlet and bypass areas at each breakpoint (precomputed for the hot path).
    areas_at_breaks: Vec<[f64; 3]>,
    /// Inlet, outlet and bypass areas just past the dead band, at `open_at` + 1e-9 (hot path).
    lo_areas: [f64; 3],
    /// Bypass area at neutral, x = 0 (hot path).
    neutral_bypass: f64,
    /// 1 / a² of the inlet, outlet and bypass areas at each breakpoint (∞ where shut), for the
    /// sign tests of [`Valve::solve`].
    inv2_at_breaks: Vec<[f64; 3]>,
    /// The same just past the dead band.
    lo_inv2: [f64; 3],
    /// Whether inlet and outlet never close and the bypass never opens as the spool moves out
    /// (what [`Valve::solve`]'s bracketing assumes, and what makes its bounds sound).
    monotone: bool,
}

/// Steady state of one valve and its actuator: the spool and the pressures about it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ValveState {
    /// Spool displacement x, 0 neutral … 1 fully open.
    pub spool: f64,
    /// Pressure upstream of the valve (Pa): P1, P2 or the stick valve's P.
    pub p_supply: f64,
    /// Actuator inlet line pressure P_i (Pa); the holding pressure when still.
    pub p_in: f64,
    /// Actuator outlet line pressure P_o (Pa).
    pub p_out: f64,
    /// Flow through the open centre to the next valve or tank, Q_e (m³/s).
    pub q_bypass: f64,
    /// Inflow the make-up check feeds from tank where the valve brakes an overrunning load
    /// (m³/s; [`super::braking`]); the rest of the actuator's inflow comes from the supply.
    pub q_makeup: f64,
}

/// The valve's first-order input stage, the remark closing Sec. 3.2.1: the thesis's
/// τ ẋ_s + x_s = K u between the input voltage u and the spool displacement x_s, with our gain K
/// and time constant τ (`[valve_input]` of the hydraulics file).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveInput {
    /// Gain K: spool stroke per volt (1/V).
    pub gain_per_volt: f64,
    /// Time constant τ (s).
    pub time_constant_s: f64,
}

impl ValveInput {
    /// Open-loop input voltage u = (x_s + τ ẋ_s) / K of the first-order model (V), from the spool
    /// displacement x_s and its rate ẋ_s (1/s).
    pub fn voltage(&self, spool: f64, spool_rate: f64) -> f64 {
        (spool + self.time_constant_s * spool_rate) / self.gain_per_volt
    }
}

impl Valve {
    /// A valve from its three area tables (Fig. 3.5).
    pub fn new(inlet: Table, outlet: Table, bypass: Table) -> Self {
        let opens = |t: &Table| t.points().take_while(|&(_, a)| a <= 0.0).last().map_or(0.0, |(x, _)| x);
        let open_at = opens(&inlet).max(opens(&outlet));
        let mut breaks: Vec<f64> = inlet
            .points()
            .chain(outlet.points())
            .chain(bypass.points())
            .map(|(x, _)| x)
            .filter(|x| *x > open_at && *x < 1.0)
            .collect();
        breaks.push(1.0);
        breaks.sort_by(f64::total_cmp);
        breaks.dedup();
        let areas_at_breaks: Vec<[f64; 3]> = breaks
            .iter()
            .map(|&x| [inlet.eval(x), outlet.eval(x), bypass.eval(x)])
            .collect();
        let lo = open_at + 1e-9;
        let lo_areas = [inlet.eval(lo), outlet.eval(lo), bypass.eval(lo)];
        let neutral_bypass = bypass.eval(0.0);
        let monotone = inlet.non_decreasing() && outlet.non_decreasing() && bypass.non_increasing();
        let inv2 = |a: &[f64; 3]| a.map(|v| 1.0 / (v * v));
        let inv2_at_breaks = areas_at_breaks.iter().map(inv2).collect();
        let lo_inv2 = inv2(&lo_areas);
        Self {
            inlet,
            outlet,
            bypass,
            open_at,
            breaks,
            areas_at_breaks,
            lo_areas,
            neutral_bypass,
            inv2_at_breaks,
            lo_inv2,
            monotone,
        }
    }

    /// Inlet, outlet and bypass areas at spool x in [`open_at` + 1e-9, 1], interpolated between
    /// the same piece ends [`Valve::solve`] uses.
    fn areas_at(&self, x: f64) -> [f64; 3] {
        let i = self
            .breaks
            .iter()
            .map(|&b| usize::from(b < x))
            .sum::<usize>()
            .min(self.breaks.len() - 1);
        let (a, end_a) = if i == 0 {
            (self.open_at + 1e-9, self.lo_areas)
        } else {
            (self.breaks[i - 1], self.areas_at_breaks[i - 1])
        };
        let (b, end_b) = (self.breaks[i], self.areas_at_breaks[i]);
        let w = ((x - a) / (b - a)).clamp(0.0, 1.0);
        std::array::from_fn(|j| end_a[j] + w * (end_b[j] - end_a[j]))
    }

    /// Upper bounds on the supply, inlet and outlet pressures that [`Valve::solve`] gives, from
    /// any guess `x` of its spool displacement (one evaluation, no root finding); exact where
    /// the solve is (neutral or saturated spool). `None` when no bound follows.
    ///
    /// Why sound: past the dead band the supply pressure the actuator side needs, A(x) (inlet and
    /// outlet drops, eqs. 3.20–3.22), falls with x, and the one the open centre needs to pass the
    /// rest of the flow, B(x) = P_down + (Q_e / k a_e(x))², rises; the solve is where they cross.
    /// If A(x) > B(x) the root lies beyond x, so A(x) and the line pressures at x bound it; else
    /// it lies before x, so B(x) bounds the supply, B(x) less the inlet drop at x the inlet, and
    /// the force balance P_i = P_load + ratio · P_o the outlet.
    pub(super) fn solve_bound(
        &self,
        d: &Demand,
        q_supply: f64,
        p_down: f64,
        k: f64,
        p_tank: f64,
        x: f64,
    ) -> Option<ValveState> {
        if !d.moving || d.q_in <= 0.0 {
            return Some(self.solve(d, q_supply, p_down, k, p_tank));
        }
        if q_supply <= d.q_in * (1.0 + 1e-12) {
            // Saturated: the solve's pressures at full stroke (its bypass flow is not needed).
            let full = self.areas_at_breaks[self.breaks.len() - 1];
            let (p_supply, p_in, p_out) = Self::pressures(d, full[0], full[1], k, p_tank);
            return Some(ValveState {
                spool: 1.0,
                p_supply,
                p_in,
                p_out,
                q_bypass: 0.0,
                q_makeup: 0.0,
            });
        }
        if !self.monotone || !x.is_finite() {
            return None;
        }
        let x = x.clamp(self.open_at + 1e-9, 1.0);
        let [ai, ao, ae] = self.areas_at(x);
        if !(ae > 0.0) {
            return None;
        }
        // The pressure drops (q / k a)² from independent reciprocals (a bound needs no more than
        // a few ulps, and the divisions then run side by side).
        let (ii, io, ie, ir) = (1.0 / (k * ai), 1.0 / (k * ao), 1.0 / (k * ae), 1.0 / d.area_ratio);
        let drop_in = (d.q_in * ii).powi(2);
        let p_out = p_tank + (d.q_out * io).powi(2);
        let p_in = (d.p_load + d.area_ratio * p_out).max(p_tank);
        let p_s = p_in + drop_in;
        let b = p_down + ((q_supply - d.q_in) * ie).powi(2);
        let state = if p_s > b {
            ValveState {
                spool: x,
                p_supply: p_s,
                p_in,
                p_out,
                q_bypass: 0.0,
                q_makeup: 0.0,
            }
        } else {
            let p_in = (b - drop_in).max(p_tank);
            ValveState {
                spool: x,
                p_supply: b,
                p_in,
                p_out: ((p_in - d.p_load) * ir).max(p_tank),
                q_bypass: 0.0,
                q_makeup: 0.0,
            }
        };
        (state.p_supply.is_finite() && state.p_in.is_finite() && state.p_out.is_finite()).then_some(state)
    }

    /// Supply, inlet and outlet pressures needed with inlet and outlet areas a_i, a_o:
    /// eqs. (3.20)–(3.22) / (3.40)–(3.46).
    ///
    /// Ours: an overrunning load that would pull the inlet below tank pressure is clamped there
    /// (the line would cavitate; the meter-out orifice holds the load back).
    fn pressures(d: &Demand, ai: f64, ao: f64, k: f64, p_tank: f64) -> (f64, f64, f64) {
        let p_out = p_tank + (d.q_out / (k * ao)).powi(2);
        let p_in = (d.p_load + d.area_ratio * p_out).max(p_tank);
        let p_s = p_in + (d.q_in / (k * ai)).powi(2);
        (p_s, p_in, p_out)
    }

    /// The valve's state at spool x with inlet, outlet and bypass areas `a`: the pressures of
    /// eqs. (3.20)–(3.22) and the open centre's flow Q_e = k a_e √(P_s − P_down).
    #[inline]
    fn at_spool(d: &Demand, x: f64, a: [f64; 3], k: f64, p_tank: f64, p_down: f64) -> ValveState {
        let (p_s, p_in, p_out) = Self::pressures(d, a[0], a[1], k, p_tank);
        let q_e = k * a[2] * (p_s - p_down).max(0.0).sqrt();
        ValveState {
            spool: x,
            p_supply: p_s,
            p_in,
            p_out,
            q_bypass: q_e,
            q_makeup: 0.0,
        }
    }

    /// The two cases of the flow balance with no root to find: a neutral spool (the load held
    /// by the closed valve, all flow through the centre) and a saturated one (a supply no larger
    /// than the actuator's inflow, also when the excess is rounding noise of Q_need − Q_sw, opens
    /// it fully). `None` otherwise.
    #[inline]
    fn neutral_or_saturated(&self, d: &Demand, q_supply: f64, p_down: f64, k: f64, p_tank: f64) -> Option<ValveState> {
        if !d.moving || d.q_in <= 0.0 {
            let p_supply = p_down + (q_supply / (k * self.neutral_bypass)).powi(2);
            return Some(ValveState {
                spool: 0.0,
                p_supply,
                p_in: d.p_hold,
                p_out: p_tank,
                q_bypass: q_supply,
                q_makeup: 0.0,
            });
        }
        (q_supply <= d.q_in * (1.0 + 1e-12))
            .then(|| Self::at_spool(d, 1.0, self.areas_at_breaks[self.breaks.len() - 1], k, p_tank, p_down))
    }

    /// Solves Q_supply = Q_i + Q_e, eq. (3.12)/(3.25)/(3.31), for the spool displacement, with
    /// the open centre discharging to `p_down` (tank, or the next valve in series).
    ///
    /// A supply no larger than the actuator's inflow opens the spool fully (it saturates).
    ///
    /// The balance is solved as the supply pressure the actuator side needs, A(x) (eqs.
    /// 3.20–3.22), against the one the open centre needs to pass the rest of the flow, B(x) =
    /// P_down + (Q_e / k a_e(x))²: A falls with x and B rises, so A − B changes sign once. Its sign
    /// at the table breakpoints (three products with the areas' inverse squares kept per valve)
    /// finds the piece where every area is linear, and safeguarded Newton steps on A − B, whose
    /// derivative is in closed form there, find the root to 1e-13 in x (a hundred times finer
    /// than the 1e-12 the planner's margins are computed to).
    pub fn solve(&self, d: &Demand, q_supply: f64, p_down: f64, k: f64, p_tank: f64) -> ValveState {
        self.solve_near(d, q_supply, p_down, k, p_tank, f64::NAN)
    }

    /// [`Valve::solve`] with Newton started at `guess`, the spool of a nearby demand's solve,
    /// where it lies on the piece the root is on (else, as without one, at the secant point):
    /// the same root to the same 1e-13, in fewer steps when the guess is close (a root search
    /// solving one sample at nearby speeds).
    pub fn solve_near(&self, d: &Demand, q_supply: f64, p_down: f64, k: f64, p_tank: f64, guess: f64) -> ValveState {
        if let Some(st) = self.neutral_or_saturated(d, q_supply, p_down, k, p_tank) {
            return st;
        }
        let state = |x: f64, ai: f64, ao: f64, ae: f64| Self::at_spool(d, x, [ai, ao, ae], k, p_tank, p_down);
        // A − B from the areas' inverse squares: (q / k a)² = (q / k)² / a².
        let (qi, qo, qe) = (
            (d.q_in / k).powi(2),
            (d.q_out / k).powi(2),
            ((q_supply - d.q_in) / k).powi(2),
        );
        let gap = |inv: &[f64; 3]| {
            (d.p_load + d.area_ratio * (p_tank + qo * inv[1])).max(p_tank) + qi * inv[0] - p_down - qe * inv[2]
        };
        let lo = self.open_at + 1e-9;
        let lo_areas = self.lo_areas;
        let g_lo = gap(&self.lo_inv2);
        if !(g_lo > 0.0) {
            return state(lo, lo_areas[0], lo_areas[1], lo_areas[2]);
        }
        // The first breakpoint where the gap is no longer positive (bisection over them).
        let (mut i_lo, mut i_hi) = (0usize, self.breaks.len() - 1);
        while i_hi > i_lo {
            let mid = (i_lo + i_hi) / 2;
            if gap(&self.inv2_at_breaks[mid]) > 0.0 {
                i_lo = mid + 1;
            } else {
                i_hi = mid;
            }
        }
        let (a, end_a, g_a) = if i_hi == 0 {
            (lo, lo_areas, g_lo)
        } else {
            (
                self.breaks[i_hi - 1],
                self.areas_at_breaks[i_hi - 1],
                gap(&self.inv2_at_breaks[i_hi - 1]),
            )
        };
        let (b, end_b, g_b) = (
            self.breaks[i_hi],
            self.areas_at_breaks[i_hi],
            gap(&self.inv2_at_breaks[i_hi]),
        );
        let span = b - a;
        let slope: [f64; 3] = std::array::from_fn(|j| end_b[j] - end_a[j]);
        let areas = |w: f64| -> [f64; 3] { std::array::from_fn(|j| end_a[j] + w * slope[j]) };
        // A − B and its derivative in w = (x − a) / (b − a) on this piece.
        let gap_slope = |w: f64| {
            let [ai, ao, ae] = areas(w);
            let (ii, io, ie) = (1.0 / ai, 1.0 / ao, 1.0 / ae);
            let (ii2, io2, ie2) = (ii * ii, io * io, ie * ie);
            let p_in = d.p_load + d.area_ratio * (p_tank + qo * io2);
            let (p_in, dp_in) = if p_in > p_tank {
                (p_in, -2.0 * d.area_ratio * qo * io2 * io * slope[1])
            } else {
                (p_tank, 0.0)
            };
            (
                p_in + qi * ii2 - p_down - qe * ie2,
                dp_in - 2.0 * qi * ii2 * ii * slope[0] + 2.0 * qe * ie2 * ie * slope[2],
            )
        };
        // Safeguarded Newton from the secant point, keeping a bracket [wl, wr] of the sign change.
        let (mut wl, mut wr) = (0.0f64, 1.0f64);
        let mut w = if guess >= a && guess <= b {
            (guess - a) / span
        } else if g_b.is_finite() && g_a.is_finite() {
            (g_a / (g_a - g_b)).clamp(0.0, 1.0)
        } else {
            0.5
        };
        let mut converged = false;
        for _ in 0..NEWTON_STEPS {
            let (g, dg) = gap_slope(w);
            if g == 0.0 {
                converged = true;
                break;
            }
            if g > 0.0 {
                wl = w;
            } else {
                wr = w;
            }
            let newton = w - g / dg;
            let next = if newton >= wl && newton <= wr {
                newton
            } else {
                0.5 * (wl + wr)
            };
            let step = (next - w).abs() * span;
            w = next;
            if step <= 1e-13 || (wr - wl) * span <= 1e-13 {
                converged = true;
                break;
            }
        }
        if !converged {
            tracing::debug!(
                spool = a + w * span,
                bracket = (wr - wl) * span,
                "valve solve: Newton not converged in {NEWTON_STEPS} steps, taking the last step"
            );
        }
        let [ai, ao, ae] = areas(w);
        state(a + w * span, ai, ao, ae)
    }

    /// A bracketing solve (Brent on the flow balance), the reference [`Valve::solve`] is checked
    /// against: solves Q_supply = Q_i + Q_e, eq. (3.12)/(3.25)/(3.31), for the spool displacement, with
    /// the open centre discharging to `p_down` (tank, or the next valve in series).
    ///
    /// A supply no larger than the actuator's inflow opens the spool fully (it saturates).
    #[cfg(test)]
    pub(crate) fn solve_reference(&self, d: &Demand, q_supply: f64, p_down: f64, k: f64, p_tank: f64) -> ValveState {
        if let Some(st) = self.neutral_or_saturated(d, q_supply, p_down, k, p_tank) {
            return st;
        }
        let state = |x: f64, ai: f64, ao: f64, ae: f64| Self::at_spool(d, x, [ai, ao, ae], k, p_tank, p_down);
        let lo = self.open_at + 1e-9;
        let lo_areas = self.lo_areas;
        let residual = |x: f64, ar: &[f64; 3]| state(x, ar[0], ar[1], ar[2]).q_bypass + d.q_in - q_supply;
        let r_lo = residual(lo, &lo_areas);
        if r_lo <= 0.0 {
            return state(lo, lo_areas[0], lo_areas[1], lo_areas[2]);
        }
        // The residual falls monotonically with x; bracket the root between two table breakpoints
        // (bisection over them). There every area is linear, so the root finder below evaluates
        // them from two end values instead of searching the tables.
        let (mut i_lo, mut i_hi) = (0usize, self.breaks.len() - 1);
        let (mut a, mut end_a, mut r_a) = (lo, lo_areas, r_lo);
        // The residual at the upper end, computed only where the bisection leaves it unknown.
        let mut r_b = None;
        while i_hi > i_lo {
            let mid = (i_lo + i_hi) / 2;
            let r = residual(self.breaks[mid], &self.areas_at_breaks[mid]);
            if r > 0.0 {
                (a, end_a, r_a) = (self.breaks[mid], self.areas_at_breaks[mid], r);
                i_lo = mid + 1;
            } else {
                i_hi = mid;
                r_b = Some(r);
            }
        }
        let (b, end_b) = (self.breaks[i_hi], self.areas_at_breaks[i_hi]);
        let r_b = r_b.unwrap_or_else(|| residual(b, &end_b));
        let ((ia, ib), (oa, ob), (ea, eb)) = ((end_a[0], end_b[0]), (end_a[1], end_b[1]), (end_a[2], end_b[2]));
        let piece = |x: f64| {
            let w = (x - a) / (b - a);
            state(x, ia + w * (ib - ia), oa + w * (ob - oa), ea + w * (eb - ea))
        };
        // The last states evaluated, so that the root's is not computed a second time.
        let mut seen = [(f64::NAN, ValveState::default()); 3];
        let x = crate::numeric::brent_from(
            a,
            r_a,
            b,
            r_b,
            |x| {
                let st = piece(x);
                seen = [seen[1], seen[2], (x, st)];
                st.q_bypass + d.q_in - q_supply
            },
            1e-12,
            0.0,
        )
        .unwrap_or_else(|| {
            tracing::debug!(
                a,
                b,
                "reference valve solve: no root on the piece, taking its upper end"
            );
            b
        });
        seen.iter()
            .rev()
            .find(|(sx, _)| *sx == x)
            .map_or_else(|| piece(x), |(_, st)| *st)
    }

    /// Actuator inflow through this valve at spool x when the supply pressure is `p_s`: the
    /// inverse of the supply-pressure law of [`Valve::solve`] (eqs. 3.20–3.22), in closed form.
    /// `unit` is the actuator's demand at unit speed in the commanded direction. Returns the
    /// actuator's inflow and the part of it the supply feeds.
    ///
    /// Where the inlet would fall below tank pressure (an overrunning load): without `makeup`
    /// ([`Braking::Free`](super::Braking::Free)) the inlet is clamped at tank pressure and passes
    /// k a_i √(P_s − P_tank), the thesis's reading; with it ([`Braking::Ports`](super::Braking::Ports))
    /// the outlet holds the load ([`super::braking`]): the velocity is the outlet's with the
    /// inlet at P_in, q_in = k a_o √((P_in − P_load) / (A_o/A_i) − P_tank) / (Q_o/Q_i), the supply
    /// feeds k a_i √(P_s − P_in) of it and the make-up the rest, P_in solved so that the
    /// make-up's own drop is P_tank − P_in.
    pub(super) fn inflow_split(
        &self,
        unit: &Demand,
        x: f64,
        p_s: f64,
        k: f64,
        p_tank: f64,
        makeup: Option<&MakeUp>,
    ) -> (f64, f64) {
        let (ai, ao) = (self.inlet.eval(x), self.outlet.eval(x));
        if unit.q_in <= 0.0 || ao <= 0.0 || (ai <= 0.0 && makeup.is_none()) {
            return (0.0, 0.0);
        }
        let r = unit.q_out / unit.q_in; // outflow per inflow
        let p0 = unit.p_load + unit.area_ratio * p_tank;
        // Branch without cavitation: P_s = p0 + ratio (r q / k a_o)² + (q / k a_i)².
        if ai > 0.0 {
            let c = 1.0 / (k * ai).powi(2) + unit.area_ratio * (r / (k * ao)).powi(2);
            let q = ((p_s - p0).max(0.0) / c).sqrt();
            if p0 + unit.area_ratio * (r * q / (k * ao)).powi(2) >= p_tank {
                return (q, q);
            }
        }
        let Some(makeup) = makeup else {
            // Inlet clamped at tank pressure: P_s = P_tank + (q / k a_i)².
            let fed = k * ai * (p_s - p_tank).max(0.0).sqrt();
            return (fed, fed);
        };
        let at = |p_in: f64| {
            let q_in = k * ao * ((p_in - unit.p_load) / unit.area_ratio - p_tank).max(0.0).sqrt() / r;
            (q_in, (k * ai * (p_s - p_in).max(0.0).sqrt()).min(q_in))
        };
        let g = |p_in: f64| {
            let (q_in, fed) = at(p_in);
            p_in - makeup.inlet_pressure(q_in - fed, k, p_tank)
        };
        // g rises with P_in (the outlet passes more, the make-up must feed more): ≥ 0 at tank.
        let floor = makeup.p_vapour.max(unit.p_load + unit.area_ratio * p_tank);
        at(super::braking::solve_inlet(floor, p_tank, g))
    }

    /// [`Valve::inflow_split`]'s supply-fed inflow: what the valve takes from its supply for the actuator.
    pub(super) fn fed(&self, unit: &Demand, x: f64, p_s: f64, k: f64, p_tank: f64, makeup: Option<&MakeUp>) -> f64 {
        self.inflow_split(unit, x, p_s, k, p_tank, makeup).1
    }

    /// Flow the valve takes at supply pressure `p_s`: the actuator's supply-fed inflow plus the
    /// open-centre flow to `p_down`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn uptake(
        &self,
        unit: &Demand,
        x: f64,
        p_s: f64,
        p_down: f64,
        k: f64,
        p_tank: f64,
        makeup: Option<&MakeUp>,
    ) -> f64 {
        self.fed(unit, x, p_s, k, p_tank, makeup) + k * self.bypass.eval(x) * (p_s - p_down).max(0.0).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydraulics::Hydraulics;

    /// Valve n % 3 with a random load, speed, direction, supply and downstream pressure.
    fn random_valve_case<'h>(
        h: &'h Hydraulics,
        n: usize,
        rnd: &mut impl FnMut() -> f64,
    ) -> (&'h Valve, Demand, f64, f64) {
        let speed = (rnd() - 0.5) * 0.6;
        let torque = (rnd() - 0.5) * 4e5;
        let d = match n % 3 {
            0 => h.swing.demand(speed, torque * 0.2, h.p_tank),
            1 => h.boom.demand(-0.4 + rnd(), speed, torque, h.p_tank),
            _ => h.stick.demand(-2.5 + 1.8 * rnd(), speed, torque * 0.5, h.p_tank),
        };
        let q_supply = d.q_in * (1.0 + 3.0 * rnd() * rnd()) + 1e-5 * rnd();
        let p_down = h.p_tank + 2e7 * rnd() * rnd();
        (&h.valves[n % 3], d, q_supply, p_down)
    }

    #[test]
    fn newton_valve_solve_agrees_with_the_bracketing_one() {
        // Every valve, random loads, speeds, directions and supplies: the same spool and pressures.
        let m = crate::machine::Machine::bundled().unwrap();
        let h = &m.hydraulics;
        let mut rnd = crate::test_support::lcg(42);
        let mut worst = 0.0f64;
        for n in 0..20000 {
            let (valve, d, q_supply, p_down) = random_valve_case(h, n, &mut rnd);
            let (a, b) = (
                valve.solve(&d, q_supply, p_down, h.k, h.p_tank),
                valve.solve_reference(&d, q_supply, p_down, h.k, h.p_tank),
            );
            assert!((a.spool - b.spool).abs() <= 1e-11, "spool {} vs {}", a.spool, b.spool);
            // Both balance the flows; where the bracketing solve does so to 1e-10 (it cannot just
            // past the dead band, where 1e-12 of spool is a large pressure step) both agree.
            let balance = |v: &ValveState| ((v.q_bypass + d.q_in) / q_supply - 1.0).abs();
            assert!(balance(&a) <= 1e-8, "flow balance off by {}", balance(&a));
            if balance(&b) <= 1e-10 {
                for (x, y) in [(a.p_supply, b.p_supply), (a.p_in, b.p_in), (a.p_out, b.p_out)] {
                    worst = worst.max((x - y).abs() / y.abs().max(1e5));
                }
            }
        }
        assert!(worst <= 1e-9, "largest relative pressure difference {worst}");
    }

    #[test]
    fn a_started_solve_finds_the_same_root_from_any_guess() {
        // Guesses near the root, anywhere on the stroke, outside it and NaN: the same spool to
        // the solve's tolerance.
        let m = crate::machine::Machine::bundled().unwrap();
        let h = &m.hydraulics;
        let mut rnd = crate::test_support::lcg(7);
        let mut warm_started = 0;
        for n in 0..20000 {
            let (valve, d, q_supply, p_down) = random_valve_case(h, n, &mut rnd);
            let cold = valve.solve(&d, q_supply, p_down, h.k, h.p_tank);
            let guess = match n % 4 {
                0 => cold.spool + (rnd() - 0.5) * 1e-3,
                1 => rnd(),
                2 => -1.0 + 3.0 * rnd(),
                _ => f64::NAN,
            };
            warm_started += usize::from(n % 4 == 0 && cold.spool > valve.open_at + 1e-6 && cold.spool < 1.0);
            let warm = valve.solve_near(&d, q_supply, p_down, h.k, h.p_tank, guess);
            assert!(
                (warm.spool - cold.spool).abs() <= 1e-12,
                "spool {} vs {} from {guess}",
                warm.spool,
                cold.spool
            );
            for (x, y) in [
                (warm.p_supply, cold.p_supply),
                (warm.p_in, cold.p_in),
                (warm.p_out, cold.p_out),
            ] {
                assert!((x - y).abs() <= 1e-9 * y.abs().max(1e5), "pressure {x} vs {y}");
            }
        }
        assert!(
            warm_started > 1000,
            "only {warm_started} solves started near their root"
        );
    }
}
