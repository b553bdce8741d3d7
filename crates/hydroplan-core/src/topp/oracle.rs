//! What a path point admits (ours): the limits of the motion — the circuit of Sec. 3.2.1 with
//! the tip-over margin of Sec. 5.2, or plain joint boxes — the path quantities of (T1)–(T2) at a
//! grid point, and the one oracle, g(x, u) ≤ 0 of (T4), that every search along the path calls.

use crate::dynamics::{Chain, Wrench};
use crate::hydraulics::{CircuitDemand, Hydraulics};
use crate::kinematics::Joints;
use crate::spline::{JointState, Trajectory};
use crate::stability::Stability;

/// How far inside the circuit's and the tip-over limits of (T4) (in their margins' units,
/// relative) the jerk-bounded law is planned: they are checked at five points of each step, and
/// between those the motion can bend past them; the planner's final exact time scaling slows the
/// whole motion for any excess at a reported sample, and a law scaled 1e-3 off its limits no
/// longer counts as on them, so the reserve stays well below that.
pub const LIMIT_RESERVE: f64 = 3e-4;

/// Joint boxes |θ̇_j| ≤ v_j, |θ̈_j| ≤ a_j of (T4)'s box mode (rad/s, rad/s²): the plain limits
/// robotics planners such as TOPP-RA take.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BoxLimits {
    /// v_j (rad/s).
    pub velocity: Joints,
    /// a_j (rad/s²).
    pub acceleration: Joints,
}

impl BoxLimits {
    /// Whether every v_j and a_j of (T4)'s box mode is a positive finite number.
    pub fn is_valid(&self) -> bool {
        self.velocity
            .iter()
            .chain(&self.acceleration)
            .all(|v| *v > 0.0 && v.is_finite())
    }

    /// The smallest λ of eq. (3.6) (c = 1/λ) making the spline scaled by λ satisfy the boxes at
    /// every given state (θ̇ goes as 1/λ, θ̈ as 1/λ²).
    pub fn exact_lambda<'a>(&self, states: impl IntoIterator<Item = &'a JointState>) -> f64 {
        let mut lam = 0.0f64;
        for s in states {
            for j in 0..3 {
                lam = lam
                    .max(s.vel[j].abs() / self.velocity[j])
                    .max((s.acc[j].abs() / self.acceleration[j]).sqrt());
            }
        }
        lam
    }
}

/// What limits the motion, the g of (T4): the steady-state circuit (Sec. 3.2.1) or plain boxes.
#[derive(Debug, Clone, Copy)]
pub enum Limits<'a> {
    /// The hydraulic model with the arm's dynamics (payload included in the chain), and the
    /// tip-over constraint (Sec. 5.2) with its minimum margin when given.
    Hydraulic {
        /// The circuit of Sec. 3.2.1.
        hyd: &'a Hydraulics,
        /// The arm's dynamics, eq. (2.1), payload included.
        chain: &'a Chain,
        /// The tip-over data (Sec. 5.2) and the least tip margin allowed.
        tip: Option<(&'a Stability, f64)>,
    },
    /// Joint boxes, (T4)'s box mode.
    Box(BoxLimits),
}

/// The path quantities of (T1)–(T2) at one grid point, those that do not depend on the timing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPoint {
    /// s (spline time, s), a grid point of (T3).
    pub s: f64,
    /// θ, θ' = dθ/ds, θ'' = d²θ/ds² of (T1).
    pub state: JointState,
    /// M θ' of (T2): the torque per unit s̈ (N m s²).
    pub t_u: Joints,
    /// M θ'' + C(θ, θ') of (T2): the torque per unit ṡ² (N m).
    pub t_x: Joints,
    /// G(θ) of (T2) (N m).
    pub t_g: Joints,
    /// J(θ) of the boom and stick cylinders, eq. (2.8).
    pub jacobians: [f64; 2],
    /// Base wrench w_u, w_x, w_g of (T2): of the arm on the undercarriage per unit s̈, per unit ṡ²,
    /// and of the weights (`stability.rs`), when the tip-over constraint applies.
    pub base: Option<[Wrench; 3]>,
    /// With the continuity bound J of (T8): the bound (rad/s³) and θ''' here (the spline piece that
    /// follows, at a knot), for the jerk state constraint of [`super::jerk`] (T8).
    pub jerk: Option<(Joints, Joints)>,
}

/// The spool displacements (swing, boom, stick, Sec. 3.2.1) the last circuit solve at one path
/// point found: the guess [`Limits::admits`] bounds the next margin there from (NaN: none yet).
pub type SpoolHint = std::cell::Cell<[f64; 3]>;

/// A fresh hint (no solve yet).
pub(super) fn no_hint() -> SpoolHint {
    std::cell::Cell::new([f64::NAN; 3])
}

/// How far below zero [`Hydraulics::margin_bound`] must lie for [`Limits::admits`] to take a
/// demand as feasible without solving the circuit: far beyond the solves' rounding.
const BOUND_PROOF: f64 = 1e-9;

impl Limits<'_> {
    /// The path point of (T1)–(T2) at spline time s.
    pub fn point(&self, tr: &Trajectory, s: f64) -> PathPoint {
        let (seg, tau) = tr.locate(s);
        let state = tr.at_segment(seg, tau);
        match self {
            Limits::Hydraulic { hyd, chain, tip } => {
                let ((t_u, _), (w_u, _)) = chain.split_with_base(&state.pos, &[0.0; 3], &state.vel);
                let ((t_x, t_g), (w_x, w_g)) = chain.split_with_base(&state.pos, &state.vel, &state.acc);
                let jacobians = [hyd.boom.jacobian(state.pos[1]), hyd.stick.jacobian(state.pos[2])];
                let base = tip.map(|_| [w_u, w_x, w_g]);
                PathPoint {
                    s,
                    state,
                    t_u,
                    t_x,
                    t_g,
                    jacobians,
                    base,
                    jerk: None,
                }
            }
            Limits::Box(_) => PathPoint {
                s,
                state,
                t_u: [0.0; 3],
                t_x: [0.0; 3],
                t_g: [0.0; 3],
                jacobians: [0.0; 2],
                base: None,
                jerk: None,
            },
        }
    }

    /// The per-grid-point feasibility oracle g(x, u) of (T4): ≤ 0 when (x = ṡ², u = s̈) is
    /// admissible at `p`.
    ///
    /// Every constraint of the motion lives here and only here (the interval searches below call
    /// nothing else): hydraulic mode is the planner's own test, [`Hydraulics::solve_margin`] —
    /// k = 1 and all pressures within relief — on the demand of torques T = t_u u + t_x x + G and
    /// flows θ' √x; box mode is max_j(|θ̇_j|/v_j, |θ̈_j|/a_j) − 1. A further limit (a tip-over margin,
    /// for instance) is one more `max` term in the hydraulic arm. With the continuity bound at
    /// `p`, so is its state constraint (some s⃛ keeps every joint's jerk (T8) within its bound);
    /// how s̈ may change is the jerk pass's ([`super::jerk`]).
    pub fn margin(&self, p: &PathPoint, x: f64, u: f64) -> f64 {
        let sd = x.max(0.0).sqrt();
        let base = match self {
            Limits::Hydraulic { hyd, .. } => {
                let (d, tipping) = self.hydraulic_demand(p, x, u);
                hyd.solve_margin(&d, None).value.max(tipping) + Self::reserve(p)
            }
            Limits::Box(b) => (0..3)
                .map(|j| {
                    let vel = (p.state.vel[j] * sd).abs() / b.velocity[j];
                    let acc = (p.state.vel[j] * u + p.state.acc[j] * x).abs() / b.acceleration[j];
                    vel.max(acc) - 1.0
                })
                .fold(f64::NEG_INFINITY, f64::max),
        };
        Self::with_jerk_state(base, Self::jerk_state(p, sd, u))
    }

    /// How far inside the circuit's and the tip-over limits `p` is planned: [`LIMIT_RESERVE`]
    /// with the continuity bound, else 0.
    fn reserve(p: &PathPoint) -> f64 {
        if p.jerk.is_some() { LIMIT_RESERVE } else { 0.0 }
    }

    /// The continuity bound's state constraint at `p` (the jerk window of (T8) not empty), if it
    /// has one.
    fn jerk_state(p: &PathPoint, sd: f64, u: f64) -> Option<f64> {
        p.jerk
            .map(|(b, d3)| jerk_state_margin(&p.state.vel, &p.state.acc, &d3, sd, u, &b))
    }

    /// The oracle's margin `base` with the jerk state constraint, if any, added.
    fn with_jerk_state(base: f64, jerk_state: Option<f64>) -> f64 {
        match jerk_state {
            // (`f64::max` would drop a NaN margin, which must stay infeasible.)
            Some(m) if !base.is_nan() => base.max(m),
            _ => base,
        }
    }

    /// Hydraulic mode: the circuit's demand at (x, u) at `p` — torques T = t_u u + t_x x + G,
    /// flows θ' √x — and the tip-over term (its minimum less the margin of the base wrench
    /// w_u u + w_x x + w_g; −∞ without the constraint). Box mode: nothing to demand.
    pub(super) fn hydraulic_demand(&self, p: &PathPoint, x: f64, u: f64) -> (CircuitDemand, f64) {
        let Limits::Hydraulic { hyd, chain, tip } = self else {
            return (CircuitDemand::default(), f64::NEG_INFINITY);
        };
        let sd = x.max(0.0).sqrt();
        let tipping = match (tip, &p.base) {
            (Some((st, min)), Some([w_u, w_x, w_g])) => {
                min - st.margin(&w_u.scaled_plus(u, &w_x.scaled_plus(x, w_g)), &chain.gravity)
            }
            _ => f64::NEG_INFINITY,
        };
        let t: Joints = std::array::from_fn(|j| p.t_u[j] * u + p.t_x[j] * x + p.t_g[j]);
        let v = p.state.vel.map(|v| v * sd);
        (hyd.demands_with_jacobians(p.jacobians, &v, &t), tipping)
    }

    /// Whether g(x, u) ≤ 0 of (T4) ([`Limits::margin`]): the same answer, for less work where the
    /// circuit has room to spare or none. In hydraulic mode the cheap terms (the jerk state,
    /// tip-over) come first, then [`Hydraulics::margin_bound`] from the spools `hint` holds (those
    /// the last solve at this point found), which proves the demand feasible without solving the
    /// circuit where it lies `BOUND_PROOF` below zero, and
    /// [`Hydraulics::margin_floor`], which proves it infeasible where it lies above zero; only
    /// otherwise is the circuit solved, and its spools kept in `hint`. The hint decides the cost,
    /// never the answer (a NaN margin, from a failed solve, is inadmissible here).
    pub fn admits(&self, p: &PathPoint, x: f64, u: f64, hint: &SpoolHint) -> bool {
        let Limits::Hydraulic { hyd, .. } = self else {
            return self.margin(p, x, u) <= 0.0;
        };
        let sd = x.max(0.0).sqrt();
        // The jerk state term first: past it, the margin is past zero (or NaN) whatever the rest.
        let jerk_state = Self::jerk_state(p, sd, u);
        if jerk_state.is_some_and(|m| m > 0.0) {
            return false;
        }
        let reserve = Self::reserve(p);
        let (d, tipping) = self.hydraulic_demand(p, x, u);
        if tipping + reserve > 0.0 {
            return false;
        }
        if !tipping.is_nan() {
            let guess = hint.get();
            if guess.iter().all(|g| g.is_finite()) && hyd.margin_bound(&d, &guess) + reserve < -BOUND_PROOF {
                return true;
            }
        }
        if hyd.margin_floor(&d) + reserve > 0.0 {
            return false;
        }
        let solved = hyd.solve_margin(&d, None);
        let (m, spools) = (solved.value, solved.spools);
        hint.set(spools);
        Self::with_jerk_state(m.max(tipping) + reserve, jerk_state) <= 0.0
    }

    /// Box mode of (T4), closed form: the admissible u interval at x, or `None` if empty.
    pub(super) fn box_u_interval(b: &BoxLimits, p: &PathPoint, x: f64) -> Option<(f64, f64)> {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for j in 0..3 {
            let (d1, d2, a) = (p.state.vel[j], p.state.acc[j], b.acceleration[j]);
            if (d1 * x.sqrt()).abs() > b.velocity[j] * (1.0 + 1e-12) {
                return None;
            }
            if d1.abs() < 1e-12 {
                if (d2 * x).abs() > a {
                    return None;
                }
                continue;
            }
            let (e1, e2) = ((-a - d2 * x) / d1, (a - d2 * x) / d1);
            lo = lo.max(e1.min(e2));
            hi = hi.min(e1.max(e2));
        }
        (lo <= hi).then_some((lo, hi))
    }

    /// Box mode of (T4): the u interval admissible at both ends of grid interval [p, q] of length
    /// ds (x at q by (T3)).
    pub(super) fn box_interval(b: &BoxLimits, p: &PathPoint, q: &PathPoint, ds: f64, x: f64) -> Option<(f64, f64)> {
        let (mut lo, mut hi) = Self::box_u_interval(b, p, x)?;
        for j in 0..3 {
            // |θ'_j(q) u + θ''_j(q) (x + 2 ds u)| ≤ a_j at the interval's far end.
            let (c, d, a) = (
                q.state.vel[j] + 2.0 * ds * q.state.acc[j],
                q.state.acc[j] * x,
                b.acceleration[j],
            );
            if c.abs() < 1e-12 {
                if d.abs() > a {
                    return None;
                }
                continue;
            }
            let (e1, e2) = ((-a - d) / c, (a - d) / c);
            lo = lo.max(e1.min(e2));
            hi = hi.min(e1.max(e2));
        }
        (lo <= hi).then_some((lo, hi))
    }
}

/// The shape terms of one joint's jerk, 3 θ'' ṡ s̈ + θ''' ṡ³ (what θ' s⃛ adds to).
pub(super) fn shape_jerk(d2: f64, d3: f64, v: f64, a: f64) -> f64 {
    3.0 * d2 * v * a + d3 * v * v * v
}

/// The s⃛ keeping one joint's jerk θ' s⃛ + c within ±bound (θ' ≠ 0): (lowest, highest).
pub(super) fn joint_s3_window(d1: f64, c: f64, bound: f64) -> (f64, f64) {
    let (e1, e2) = ((-bound - c) / d1, (bound - c) / d1);
    (e1.min(e2), e1.max(e2))
}

/// The state constraint of (T8): ≤ 0 where the jerk window at (ṡ, s̈) is not empty
/// ([`super::jerk::jerk_window`]): for every pair of joints j, k the s⃛ bounds overlap,
/// (lo_j − hi_k) / (width_j + width_k) ≤ 0, and a joint with θ'_j = 0 has
/// |3 θ''_j ṡ s̈ + θ'''_j ṡ³| ≤ bound_j. Near a joint's reversal (θ'_j → 0) this bounds s̈: Pham and
/// Pham's (2017) singularities of third-order TOPP, here a limit like any other.
///
/// A joint slowing along the path (θ'_j θ''_j < 0) must also keep its shape terms alone within
/// the bound, |3 θ''_j ṡ s̈ + θ'''_j ṡ³| ≤ bound_j: beyond it the s⃛ the bound forces drives those
/// terms further out (their rate has θ''_j ṡ s⃛, of the other sign), a runaway that no step can
/// stop once θ'_j is small — it ends every jerk-bounded approach to the spline's rest-to-rest end
/// that does not keep it, where θ' → 0 and θ'' → 0 with opposite signs.
///
/// Also ṡ within the cruise limit |θ'''_j| ṡ³ ≤ bound_j, where the motion could hold s̈ = s⃛ = 0
/// within the bound. It is the exact limit where θ' = θ'' = 0 (the spline's rest-to-rest ends)
/// and, near those ends, where θ' is small, what the jerk bound leaves of the speed the circuit
/// would allow (there ṡ can only be shed through θ' s⃛, which is small): there the second-order
/// controllable sets would otherwise promise speeds from which no jerk-bounded braking
/// arrives.
pub(super) fn jerk_state_margin(d1: &Joints, d2: &Joints, d3: &Joints, v: f64, a: f64, bound: &Joints) -> f64 {
    let mut w = [(0.0, 0.0, 0.0); 3];
    let mut m = (0..3)
        .map(|j| d3[j].abs() * v * v * v / bound[j] - 1.0)
        .fold(f64::NEG_INFINITY, f64::max);
    for j in 0..3 {
        let c = shape_jerk(d2[j], d3[j], v, a);
        if d1[j] * d2[j] < 0.0 {
            m = m.max(c.abs() / bound[j] - 1.0);
        }
        if d1[j].abs() < 1e-12 {
            m = m.max(c.abs() / bound[j] - 1.0);
            w[j] = (f64::NEG_INFINITY, f64::INFINITY, f64::INFINITY);
            continue;
        }
        let (lo, hi) = joint_s3_window(d1[j], c, bound[j]);
        w[j] = (lo, hi, 2.0 * bound[j] / d1[j].abs());
    }
    for (lo, _, wl) in &w {
        for (_, hi, wh) in &w {
            if wl.is_finite() && wh.is_finite() {
                m = m.max((lo - hi) / (wl + wh));
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::machine::Machine;
    use crate::topp::jerk::third_derivative;

    #[test]
    fn admits_gives_the_oracles_answer_whatever_its_hint() {
        // Example 1's first knots at 5000 kg (the circuit and the tip-over margin both bind
        // somewhere), with and without the continuity bound's state term: over a sweep of
        // (ṡ², s̈), `admits` answers as `margin <= 0` from no hint, from the last solve's spools
        // and from another point's.
        let m = Machine::bundled().unwrap();
        let p = crate::Preset::open("example1_pick_and_place", None).unwrap();
        let joints = crate::validate(
            &m,
            &crate::PlanRequest {
                knots: p.knots,
                payload_kg: 5000.0,
                options: Default::default(),
                ..crate::PlanRequest::default()
            },
        )
        .unwrap()
        .joints;
        let chain = m.chain_with_payload(5000.0);
        let tr = Trajectory::new(&joints, &vec![1.5; joints.len() - 1]);
        let limits = Limits::Hydraulic {
            hyd: &m.hydraulics,
            chain: &chain,
            tip: Some((&m.stability, 0.1)),
        };
        let stranger = no_hint();
        let (mut yes, mut no) = (0, 0);
        for k in 1..40 {
            let s = tr.duration() * k as f64 / 40.0;
            let plain = limits.point(&tr, s);
            let bounded = PathPoint {
                jerk: Some(([2.0; 3], third_derivative(&tr, tr.locate(s).0, tr.locate(s).1))),
                ..plain
            };
            for p in [plain, bounded] {
                let hint = no_hint();
                for xi in 0..12 {
                    for ui in -6..=6 {
                        let (x, u) = (0.05 * xi as f64 * xi as f64, 0.4 * ui as f64);
                        let want = limits.margin(&p, x, u) <= 0.0;
                        assert_eq!(limits.admits(&p, x, u, &hint), want, "s {s}, x {x}, u {u}");
                        assert_eq!(limits.admits(&p, x, u, &stranger), want, "s {s}, x {x}, u {u}");
                        if want { yes += 1 } else { no += 1 }
                    }
                }
            }
        }
        assert!(
            yes > 100 && no > 100,
            "the sweep must cross the limits: {yes} admitted, {no} not"
        );
    }
}
