//! Braking an overrunning load in the steady-state model (ours, completing eqs. 3.20–3.22 and
//! 3.40–3.46 of Sec. 3.2.1).
//!
//! The thesis's valve equations hold the inlet at the pressure the force balance (3.21) gives,
//! and where an overrunning load (a decelerating swing, a stick swinging down) would pull it
//! below tank pressure the model so far clamped it there and asked nothing of the outlet: the
//! load was braked for free. Here the outlet orifice does the braking. The spool is
//! x = min(x_fb, x*), where x_fb solves the flow balance (3.12) as before and x* is the spool at
//! which the outlet alone holds the load at the desired velocity, the inlet just below tank
//! pressure: P_out = P_tank + (Q_out / k a_o(x*))², P_load + (A_o / A_i) P_out = P_in. At x* the
//! inlet orifice a_i(x*) takes from the supply what its pressure pushes through it,
//! q_p = k a_i √(P_s − P_in); the make-up check from tank feeds the rest, q_in − q_p, through
//! its own area with the drop P_tank − P_in = (q_mu / k a_mu)², which may not pull the inlet
//! below the oil's vapour pressure; the open centre passes Q_s − q_p on to the next valve or to
//! tank. [`Braking::Free`] keeps the thesis's reading: the clamp, no braking bound.

use super::{Valve, ValveState};
use crate::actuator::Demand;
use crate::numeric::brent;

/// Absolute tolerance of the braking solves' pressures (Pa): far below the 1e-12 relative of
/// the planner's margins at working pressures of 1e5–4e7 Pa.
const PRESSURE_TOL: f64 = 1e-6;

/// How the steady-state model brakes an overrunning load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Braking {
    /// Ours: the outlet orifice holds the load (x = min(x_fb, x*)), the make-up check feeds the
    /// inlet, the outlet pressure bounded by the port relief.
    #[default]
    Ports,
    /// The thesis's reading: an overrunning load's inlet clamped at tank pressure, the outlet
    /// asked for nothing, no braking bound.
    Free,
}

impl Braking {
    /// The CLI's name: `ports` or `free`.
    pub fn name(self) -> &'static str {
        match self {
            Braking::Ports => "ports",
            Braking::Free => "free",
        }
    }
}

/// The make-up check valves that feed a braking actuator's inlet from tank (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MakeUp {
    /// Area of one port's make-up check valve (m²).
    pub area: f64,
    /// The lowest pressure an inlet may reach, the oil's vapour pressure (Pa, gauge like every
    /// pressure of the model).
    pub p_vapour: f64,
}

impl MakeUp {
    /// The inlet pressure P_tank − (q_mu / k a_mu)² at which the make-up check passes `q_mu`
    /// (eq. 2.10 through the check's area), unbounded below.
    pub fn inlet_pressure(&self, q_mu: f64, k: f64, p_tank: f64) -> f64 {
        p_tank - (q_mu / (k * self.area)).powi(2)
    }

    /// How much of the make-up's reach a braking state uses: (P_tank − P_in) / (P_tank − P_vap),
    /// above 1 where the inlet would fall below the vapour pressure.
    pub fn ratio(&self, state: &ValveState, k: f64, p_tank: f64) -> f64 {
        if state.q_makeup > 0.0 {
            (p_tank - self.inlet_pressure(state.q_makeup, k, p_tank)) / (p_tank - self.p_vapour)
        } else {
            0.0
        }
    }
}

/// The smallest x in [0, 1] at which a non-decreasing table reaches `a` (its first crossing),
/// or `None` where it stays below `a`.
fn first_reaching(table: &super::Table, a: f64) -> Option<f64> {
    let points: Vec<(f64, f64)> = table.points().collect();
    if a <= points[0].1 {
        return Some(points[0].0.max(0.0));
    }
    points.windows(2).find_map(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        (y1 >= a && y1 > y0).then(|| (x0 + (a - y0) / (y1 - y0) * (x1 - x0)).clamp(0.0, 1.0))
    })
}

impl Valve {
    /// Whether the thesis's clamp acts at spool x: the force balance (3.21) with the outlet's
    /// back-pressure P_tank + (Q_out / k a_o(x))² (3.20) puts the inlet below tank pressure.
    pub fn overruns_at(&self, d: &Demand, x: f64, k: f64, p_tank: f64) -> bool {
        if !d.moving || d.q_out <= 0.0 {
            return false;
        }
        let ao = self.outlet.eval(x);
        let p_out = p_tank + (d.q_out / (k * ao)).powi(2);
        d.p_load + d.area_ratio * p_out < p_tank
    }

    /// x*: the spool at which the outlet alone holds the load at the desired velocity with the
    /// inlet at `p_in` (3.20, 3.21): a_o(x*) = Q_out / (k √(P_out − P_tank)), P_out =
    /// (P_in − P_load) / (A_o / A_i). `None` where that needs no outlet back-pressure (the load
    /// does not overrun) or where even the fully open outlet builds more (the clamp never acts).
    pub fn braking_spool(&self, d: &Demand, p_in: f64, k: f64, p_tank: f64) -> Option<f64> {
        if !d.moving || d.q_out <= 0.0 {
            return None;
        }
        let dp = (p_in - d.p_load) / d.area_ratio - p_tank;
        if !(dp > 0.0) {
            return None;
        }
        first_reaching(&self.outlet, d.q_out / (k * dp.sqrt()))
    }

    /// The supply pressure P_s at which the inlet orifice (from P_s to `p_in`) and the open
    /// centre (from P_s to `p_down`) together pass `q_supply` at areas a_i, a_e (eq. 2.10).
    fn split_supply(q_supply: f64, ai: f64, ae: f64, p_in: f64, p_down: f64, k: f64) -> f64 {
        let take = |p: f64| k * ai * (p - p_in).max(0.0).sqrt() + k * ae * (p - p_down).max(0.0).sqrt();
        let lo = p_in.min(p_down);
        if q_supply <= 0.0 || ai + ae <= 0.0 {
            return p_down.max(lo);
        }
        if p_in == p_down {
            return p_in + (q_supply / (k * (ai + ae))).powi(2);
        }
        let hi = p_in.max(p_down) + (q_supply / (k * ai.max(ae))).powi(2);
        brent(lo, hi, |p| take(p) - q_supply, PRESSURE_TOL, 0.0).unwrap_or(hi)
    }

    /// The valve braking at the spool where the outlet holds the load with the inlet at P_in,
    /// the inlet fed by the supply through a_i and by the make-up check for the rest: P_in
    /// solved so that the make-up's own drop (q_mu / k a_mu)² is what the inlet sits below tank.
    /// `None` where the load does not overrun at tank pressure on the inlet.
    pub fn braking_state(
        &self,
        d: &Demand,
        q_supply: f64,
        p_down: f64,
        k: f64,
        p_tank: f64,
        makeup: &MakeUp,
    ) -> Option<ValveState> {
        self.braking_spool(d, p_tank, k, p_tank)?;
        let at = |p_in: f64| -> Option<ValveState> {
            let x = self.braking_spool(d, p_in, k, p_tank)?;
            let (ai, ae) = (self.inlet.eval(x), self.bypass.eval(x));
            let p_s = Self::split_supply(q_supply, ai, ae, p_in, p_down, k);
            let q_p = (k * ai * (p_s - p_in).max(0.0).sqrt())
                .min(d.q_in)
                .min(q_supply.max(0.0));
            Some(ValveState {
                spool: x,
                p_supply: p_s,
                p_in,
                p_out: (p_in - d.p_load) / d.area_ratio,
                q_bypass: (q_supply - q_p).max(0.0),
                q_makeup: d.q_in - q_p,
            })
        };
        // g(P_in) = P_in − (P_tank − drop(q_mu(P_in))) rises with P_in (a lower inlet opens the
        // spool further, the inlet takes more from the supply, the make-up less): ≥ 0 at tank.
        let g = |p_in: f64| at(p_in).map_or(f64::NAN, |s| p_in - makeup.inlet_pressure(s.q_makeup, k, p_tank));
        let top = at(p_tank)?;
        if top.q_makeup <= 0.0 {
            return Some(top);
        }
        let floor = makeup.p_vapour.max(d.p_load + d.area_ratio * p_tank + PRESSURE_TOL);
        let g_floor = g(floor);
        let p_in = if g_floor.is_nan() || g_floor > 0.0 {
            // The make-up cannot feed the inlet even at the floor: the state there, whose
            // make-up ratio says by how much it falls short.
            floor
        } else {
            crate::numeric::brent_from(floor, g_floor, p_tank, g(p_tank), g, PRESSURE_TOL, 0.0).unwrap_or(p_tank)
        };
        at(p_in).or(Some(top))
    }

    /// The valve's state under `braking`: [`Valve::solve_near`]'s x_fb where the clamp does not
    /// act there, else the braking state at x* ([`Valve::braking_state`]); a supply short of
    /// the actuator's inflow saturates the spool only where the load does not overrun.
    #[allow(clippy::too_many_arguments)]
    pub fn solve_with(
        &self,
        d: &Demand,
        q_supply: f64,
        p_down: f64,
        k: f64,
        p_tank: f64,
        guess: f64,
        braking: Braking,
        makeup: &MakeUp,
    ) -> ValveState {
        if braking == Braking::Ports && d.moving && d.q_in > 0.0 && q_supply <= d.q_in * (1.0 + 1e-12) {
            if let Some(st) = self.braking_state(d, q_supply, p_down, k, p_tank, makeup) {
                return st;
            }
        }
        let fb = self.solve_near(d, q_supply, p_down, k, p_tank, guess);
        if braking == Braking::Free || !self.overruns_at(d, fb.spool, k, p_tank) {
            return fb;
        }
        self.braking_state(d, q_supply, p_down, k, p_tank, makeup).unwrap_or(fb)
    }
}
