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
    let mut points = table.points();
    let (mut x0, mut y0) = points.next()?;
    if a <= y0 {
        return Some(x0.max(0.0));
    }
    for (x1, y1) in points {
        if y1 >= a && y1 > y0 {
            return Some((x0 + (a - y0) / (y1 - y0) * (x1 - x0)).clamp(0.0, 1.0));
        }
        (x0, y0) = (x1, y1);
    }
    None
}

/// Most secant steps of [`solve_inlet`] before it falls back on bisection-safe Brent.
const SECANT_STEPS: usize = 12;

/// The root in [floor, top] of g, which rises there and is ≥ 0 at `top` (g(P_in) = P_in less
/// the inlet pressure the make-up's drop gives): secant steps from the top, where the root
/// lies within the make-up's small drop, Brent where they leave the bracket; `floor` where g is
/// still positive there (the make-up cannot feed the inlet).
pub(crate) fn solve_inlet(floor: f64, top: f64, g: impl Fn(f64) -> f64) -> f64 {
    let g_top = g(top);
    if !(g_top > 0.0) {
        return top;
    }
    let (mut x0, mut g0) = (top, g_top);
    let mut x1 = (top - g_top).max(floor);
    for _ in 0..SECANT_STEPS {
        let g1 = g(x1);
        if !g1.is_finite() {
            break;
        }
        if g1.abs() <= PRESSURE_TOL || (x1 - x0).abs() <= PRESSURE_TOL {
            return x1;
        }
        let next = x1 - g1 * (x1 - x0) / (g1 - g0);
        if !(next >= floor && next <= top) {
            break;
        }
        (x0, g0, x1) = (x1, g1, next);
    }
    let g_floor = g(floor);
    if g_floor.is_nan() || g_floor > 0.0 {
        return floor;
    }
    crate::numeric::brent_from(floor, g_floor, top, g_top, g, PRESSURE_TOL, 0.0).unwrap_or(top)
}

impl Valve {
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
    /// centre (from P_s to `p_down`) together pass `q_supply` at areas a_i, a_e (eq. 2.10):
    /// with u = √(P_s − P_in), a_i u + a_e √(u² + P_in − P_down) = Q_s / k, a quadratic in u on
    /// the branch where both orifices pass flow, in closed form.
    fn split_supply(q_supply: f64, ai: f64, ae: f64, p_in: f64, p_down: f64, k: f64) -> f64 {
        let r = q_supply / k;
        if r <= 0.0 || ai + ae <= 0.0 {
            return p_in.max(p_down);
        }
        let c = p_in - p_down;
        // Where one orifice alone passes the whole flow before the other opens.
        if ae > 0.0 && c >= 0.0 && ae * c.sqrt() >= r {
            return p_down + (r / ae).powi(2);
        }
        if ai > 0.0 && c < 0.0 && ai * (-c).sqrt() >= r {
            return p_in + (r / ai).powi(2);
        }
        if ae <= 0.0 {
            return p_in + (r / ai).powi(2);
        }
        if ai <= 0.0 {
            return p_down + (r / ae).powi(2);
        }
        // (a² − b²) u² − 2 a r u + r² − b² c = 0 with a u ≤ r; the root with a u ≤ r, u ≥ 0.
        let (a2, b2) = (ai * ai, ae * ae);
        let qa = a2 - b2;
        let u = if qa.abs() <= 1e-12 * a2 {
            (r * r - b2 * c) / (2.0 * ai * r)
        } else {
            let disc = (ai * ai * r * r - qa * (r * r - b2 * c)).max(0.0).sqrt();
            // Of (a r ± disc) / qa the root with a u ≤ r; in the cancellation-free form for '−'.
            let minus = (r * r - b2 * c) / (ai * r + disc);
            let plus = (ai * r + disc) / qa;
            if minus >= 0.0 && ai * minus <= r * (1.0 + 1e-12) {
                minus
            } else {
                plus
            }
        };
        p_in + u.max(0.0).powi(2)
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
        let p_in = solve_inlet(floor, p_tank, g);
        at(p_in).or(Some(top))
    }

    /// The valve's state under `braking`: x = min(x_fb, x*), [`Valve::solve_near`]'s x_fb where
    /// the thesis's clamp would not act there, else the braking state at x*
    /// ([`Valve::braking_state`]); a supply short of the actuator's inflow saturates the spool
    /// only where the load does not overrun.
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
        if braking == Braking::Ports
            && d.moving
            && d.q_in > 0.0
            && let Some(x) = self.braking_spool(d, p_tank, k, p_tank)
        {
            // The clamp acts at x_fb exactly where x_fb > x*: at x* (the inlet at tank pressure)
            // the supply pressure the actuator side needs, A(x*), is still above the one the
            // open centre needs to pass the rest, B(x*) (Valve::solve's A − B falls through its
            // root once). A supply short of the inflow brakes whatever the centre.
            let short = q_supply <= d.q_in * (1.0 + 1e-12);
            let a = p_tank + (d.q_in / (k * self.inlet.eval(x))).powi(2);
            let b = p_down + ((q_supply - d.q_in) / (k * self.bypass.eval(x))).powi(2);
            if (short || a > b)
                && let Some(st) = self.braking_state(d, q_supply, p_down, k, p_tank, makeup)
            {
                return st;
            }
        }
        self.solve_near(d, q_supply, p_down, k, p_tank, guess)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hydraulics::{Hydraulics, OperatingPoint};
    use crate::machine::Machine;

    /// The bundled machine's circuit, with the file's braking (ports).
    fn bundled() -> Hydraulics {
        Machine::bundled().unwrap().hydraulics
    }

    #[test]
    fn the_supply_split_closed_form_passes_the_supply() {
        // Random areas, supplies and pressures on either side: both orifices of eq. (2.10)
        // together pass the supply at the closed form's P_s, to rounding.
        let mut rnd = crate::test_support::lcg(11);
        let k = 0.02973;
        for _ in 0..20000 {
            let (ai, ae) = (2e-4 * rnd() * rnd(), 2e-4 * rnd() * rnd());
            let q = 4e-3 * rnd();
            let (p_in, p_down) = (0.3e6 - 0.3e6 * rnd(), 0.3e6 + 2e7 * rnd() * rnd());
            let (p_in, p_down) = if rnd() < 0.5 { (p_in, p_down) } else { (p_down, p_in) };
            let p = Valve::split_supply(q, ai, ae, p_in, p_down, k);
            let passed = k * ai * (p - p_in).max(0.0).sqrt() + k * ae * (p - p_down).max(0.0).sqrt();
            assert!(
                (passed - q).abs() <= 1e-9 * q + 1e-15,
                "{passed} vs {q} (ai {ai}, ae {ae}, {p_in}, {p_down})"
            );
        }
    }

    #[test]
    fn a_braking_swing_alone_matches_the_hand_computation() {
        // The swing alone at 0.3 rad/s braking 50 kN m at the cab, boom and stick still.
        // By hand: Q = n D_m θ̇; the motor's pressure rise at the cab torque −50 kN m is
        // ΔP = −T η / (n D_m) (braking takes n D_m ΔP / η); the outlet holds the load with the
        // inlet at P_in: P_out = P_in − ΔP, a_o(x) = Q / (k √(P_out − P_tank)); the inlet takes
        // q_p = k a_i(x) √(P2 − P_in) from pump 2, the make-up the rest, q_mu = Q − q_p, through
        // its area with P_tank − P_in = (q_mu / k a_mu)²; the swing's centre passes q − q_p on to
        // the stick's neutral centre and tank: P_stick = P_tank + ((q − q_p) / k a_e,st(0))²,
        // P2 = P_stick + ((q − q_p) / k a_e,sw(x))². Today's reading (free) opens the spool
        // further, leaves the outlet near tank pressure and sends only q − Q to the stick.
        let h = bundled();
        let (k, pt) = (h.k, h.p_tank);
        let nd = h.swing.displacement * h.swing.gear_ratio;
        let eta = h.swing.mechanical_efficiency;
        let (w, t) = (0.3, -50e3);
        let d = h.demands(&[0.0, 0.2, -1.4], &[w, 0.0, 0.0], &[t, 0.0, 0.0]);
        let op: OperatingPoint = h.operating_point(&d);
        let sw = op.valves[0];
        let q_in = nd * w;
        let dp = -t * eta / nd;
        assert!((d[0].q_in - q_in).abs() <= 1e-15 && (d[0].p_load + dp).abs() <= 1e-6);
        let q_mu = sw.q_makeup;
        let q_p = q_in - q_mu;
        assert!(q_mu > 0.0 && q_p > 0.0, "pump-fed {q_p}, make-up {q_mu}");
        let x = sw.spool;
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e5);
        // Force balance (eq. 2.20 with η): P_in − P_out = ΔP.
        assert!(
            rel(sw.p_in - sw.p_out, -dp) <= 1e-9,
            "{} vs {}",
            sw.p_in - sw.p_out,
            -dp
        );
        // The outlet orifice passes Q at that drop (eq. 3.20).
        let q_out = k * h.valves[0].outlet.eval(x) * (sw.p_out - pt).sqrt();
        assert!((q_out / q_in - 1.0).abs() <= 1e-6, "outlet passes {q_out} of {q_in}");
        // The make-up's own drop.
        let p_in = pt - (q_mu / (k * h.makeup.area)).powi(2);
        assert!((sw.p_in - p_in).abs() <= 1e-3, "{} vs {p_in}", sw.p_in);
        // Pump-fed inflow through a_i at P2, and the centre flow on to the stick's neutral centre.
        let fed = k * h.valves[0].inlet.eval(x) * (op.p2 - sw.p_in).sqrt();
        assert!((fed / q_p - 1.0).abs() <= 1e-6, "inlet passes {fed} vs {q_p}");
        let q = op.q_pump;
        assert!(
            (sw.q_bypass - (q - q_p)).abs() <= 1e-12,
            "centre {} vs {}",
            sw.q_bypass,
            q - q_p
        );
        let p_stick = pt + ((q - q_p) / (k * h.valves[2].bypass.eval(0.0))).powi(2);
        let p2 = p_stick + ((q - q_p) / (k * h.valves[0].bypass.eval(x))).powi(2);
        assert!(rel(op.p_stick_supply, p_stick) <= 1e-6 && rel(op.p2, p2) <= 1e-6);
        // Against the thesis's reading: a wider spool, an outlet that does not brake, less
        // centre flow freed for the stick valve.
        let free = h.with_braking(Braking::Free).operating_point(&d);
        let fs = free.valves[0];
        assert!(fs.spool > x && fs.q_makeup == 0.0);
        assert!(fs.p_out < 0.2 * sw.p_out, "free outlet {} vs {}", fs.p_out, sw.p_out);
        assert!((fs.q_bypass - (free.q_pump - q_in)).abs() <= 1e-12);
        assert!(sw.q_bypass > fs.q_bypass + 0.5 * q_p * (q / free.q_pump));
        println!(
            "ports: spool {x:.4}, P_out {:.2} MPa, pump-fed {:.1} L/min, make-up {:.1} L/min, to the stick {:.1} L/min; free: spool {:.4}, P_out {:.2} MPa, to the stick {:.1} L/min",
            sw.p_out / 1e6,
            q_p * 6e4,
            q_mu * 6e4,
            sw.q_bypass * 6e4,
            fs.spool,
            fs.p_out / 1e6,
            fs.q_bypass * 6e4
        );
    }

    #[test]
    fn a_high_downstream_pressure_keeps_the_braking_swing_pump_fed_above_its_holding_pressure() {
        // The swing braking mildly while the stick lifts hard downstream of it: the stick's
        // supply pressure, the swing valve's downstream pressure, pushes more than the swing's
        // inflow through its inlet at x*, so x_fb < x* stands: no make-up, the inlet above tank
        // pressure and the outlet above the bare holding pressure P_tank − ΔP, the force balance
        // still exact.
        let h = bundled();
        let pt = h.p_tank;
        let d = h.demands(&[0.0, 0.2, -1.4], &[0.1, 0.0, -0.25], &[-3e3, 0.0, -2e5]);
        assert!(
            h.valves[0].braking_spool(&d[0], pt, h.k, pt).is_some(),
            "the swing load overruns"
        );
        let op = h.operating_point(&d);
        let sw = op.valves[0];
        assert!(op.p_stick_supply > 5e6, "stick supply {}", op.p_stick_supply);
        assert_eq!(sw.q_makeup, 0.0, "{op:?}");
        assert!(sw.p_in > pt && sw.p_out > pt - d[0].p_load, "{sw:?}");
        assert!((sw.p_in - sw.p_out - d[0].p_load).abs() <= 1e-6 * sw.p_out);
    }

    #[test]
    fn states_without_an_overrunning_load_are_unchanged_bit_for_bit() {
        // Random demands whose loads never pull an inlet below tank pressure at any spool: the
        // operating point under the braking model is the thesis's reading's, bit for bit.
        let h = bundled();
        let free = h.with_braking(Braking::Free);
        let (k, pt) = (h.k, h.p_tank);
        let mut rnd = crate::test_support::lcg(25);
        let mut compared = 0;
        for _ in 0..3000 {
            let pos = [0.0, -0.4 + rnd(), -2.5 + 1.8 * rnd()];
            let vel = [0.6 * rnd() - 0.3, 0.5 * rnd() - 0.25, 0.8 * rnd() - 0.4];
            let t = [8e4 * rnd() - 4e4, 4e5 * rnd() - 1e5, 2e5 * rnd() - 1.5e5];
            let d = h.demands(&pos, &vel, &t);
            let overruns = (0..3).any(|i| h.valves[i].braking_spool(&d[i], pt, k, pt).is_some());
            // A still load held between the main relief and its port relief is refused by one
            // reading only.
            let held_high = d.iter().any(|x| !x.moving && x.p_hold > h.main_relief);
            if overruns || held_high {
                continue;
            }
            compared += 1;
            assert_eq!(h.operating_point(&d), free.operating_point(&d), "{d:?}");
            assert_eq!(h.solve_margin(&d, None), free.solve_margin(&d, None));
        }
        assert!(compared > 300, "only {compared} demands without an overrunning load");
    }

    #[test]
    fn braking_past_the_swing_port_relief_is_infeasible_at_any_flow() {
        // A swing stop asking more braking torque than the 25 MPa port relief holds: infeasible
        // under the braking model however slow (the braking pressure is the torque's), feasible
        // under the thesis's reading.
        let h = bundled();
        let nd = h.swing.displacement * h.swing.gear_ratio;
        let eta = h.swing.mechanical_efficiency;
        let limit = (h.swing.relief - h.p_tank) * nd / eta;
        for (t, infeasible) in [(-0.9 * limit, false), (-1.05 * limit, true)] {
            let d = h.demands(&[0.0, 0.2, -1.4], &[0.05, 0.0, 0.0], &[t, 0.0, 0.0]);
            let m = h.solve_margin(&d, None).value;
            assert_eq!(m > 0.0, infeasible, "torque {t}: margin {m}");
            assert!(h.with_braking(Braking::Free).solve_margin(&d, None).value <= 0.0);
        }
    }
}

#[cfg(test)]
mod continuity {
    use crate::machine::Machine;

    #[test]
    fn the_margin_is_continuous_through_the_braking_switch() {
        // Each joint's torque swept from driving to braking at fixed speeds, the others
        // moving: the margin and the operating point move continuously (no jump larger than the
        // sweep's step could make).
        let h = Machine::bundled().unwrap().hydraulics;
        let mut rnd = crate::test_support::lcg(3);
        let mut worst = (0.0f64, String::new());
        for case in 0..300 {
            let pos = [0.0, -0.4 + rnd(), -2.5 + 1.8 * rnd()];
            let vel = [0.8 * rnd() - 0.4, 0.5 * rnd() - 0.25, 0.8 * rnd() - 0.4];
            let base = [8e4 * rnd() - 4e4, 4e5 * rnd() - 1e5, 2e5 * rnd() - 1.5e5];
            let j = case % 3;
            let span = [8e4, 4e5, 2e5][j];
            let n = 2000;
            let mut last: Option<f64> = None;
            for i in 0..=n {
                let mut t = base;
                t[j] = -span + 2.0 * span * i as f64 / n as f64;
                let m = h.solve_margin(&h.demands(&pos, &vel, &t), None).value;
                if let Some(l) = last {
                    let jump = (m - l).abs();
                    if jump > worst.0 {
                        worst = (
                            jump,
                            format!(
                                "case {case} joint {j} torque {} pos {pos:?} vel {vel:?} base {base:?}: {l} -> {m}",
                                t[j]
                            ),
                        );
                    }
                }
                last = Some(m);
            }
        }
        assert!(worst.0 < 0.05, "largest jump {}: {}", worst.0, worst.1);
    }
}
