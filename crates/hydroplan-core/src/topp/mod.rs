//! Ours: time-optimal parameterization s(t) of a fixed joint path θ(s) under the hydraulic limits
//! of Sec. 3.2.1 (or plain joint velocity/acceleration boxes), by reachability analysis.
//!
//! **What is the thesis's and what is ours.** The thesis times its spline by one constant factor,
//! r(t) = ct, eq. (3.6), with c from the worst sample of the circuit (Sec. 3.2.1), and searches
//! the knot intervals with the simplex (Sec. 3.3). Here the spline's shape is kept and its speed
//! varies along it: the circuit of Sec. 3.2.1, the dynamics of eq. (2.1) and the tip-over margin
//! of Sec. 5.2 are the thesis's (the limits); the parameterization, its equations (T1)–(T9)
//! below and both passes are ours, after TOPP-RA (H. Pham and Q.-C. Pham, "A new approach to
//! time-optimal path parameterization based on reachability analysis", IEEE T-RO 34(3), 2018).
//!
//! **The path.** θ(s) is the thesis's spline with s its own time, so θ' and θ'' are the spline's
//! velocity and acceleration. Along s(t), with x = ṡ² and u = s̈,
//! - (T1) θ̇ = θ' ṡ, θ̈ = θ' u + θ'' x: the thesis's eqs. (3.3), (3.4) with r = s;
//! - (T2) the joint torques of eq. (2.1), T = (M θ') u + (M θ'' + C(θ, θ')) x + G, are linear in
//!   (u, x), as in Bobrow's constraints (3.5); the desired flows θ' ṡ J A are linear in ṡ = √x,
//!   and the base wrench w_u u + w_x x + w_g of the tip-over margin in (u, x) ([`PathPoint`]
//!   carries each split so).
//!
//! **Second order** ([`reachability`]). On a grid s_0 … s_N with u constant on each interval,
//! - (T3) x_{i+1} = x_i + 2 Δ_i u_i, Δ_i = s_{i+1} − s_i;
//! - (T4) the oracle g_i(x, u) ≤ 0 at grid point i ([`Limits::margin`]); in box mode
//!   g = max_j(|θ̇_j| / v_j, |θ̈_j| / a_j) − 1;
//! - (T5) the controllable sets, backwards: K_N = {0} (rest at the end), K_i = [0, k_i], the x_i
//!   from which some admissible u_i leads into K_{i+1};
//! - (T6) the forward pass from rest: u_i the largest admissible u with x_i + 2 Δ_i u ∈ K_{i+1};
//! - (T7) the times t_{i+1} = t_i + 2 Δ_i / (ṡ_i + ṡ_{i+1}) ([`TimeLaw::from_grid`]).
//!
//! The result is the greedy (bang-bang) profile: at every grid point some limit binds, as Bobrow
//! et al. (1985), reviewed in the thesis's Sec. 2.2.2, showed the optimum must. We follow TOPP-RA
//! rather than Bobrow-style switching-point integration because it needs no switching-point search
//! and is robust where the maximum-velocity curve is non-smooth (the pump curve and the
//! open-centre valves make it so).
//!
//! TOPP-RA proper assumes polytopic constraints at each grid point and solves two small LPs
//! there. The steady-state circuit is not polytopic in (x, u): pressures follow orifice equations
//! and the pump curve couples the lines. So the hydraulic per-point oracle is the planner's own
//! feasibility test ([`crate::hydraulics::Hydraulics::solve_margin`]: k = 1 and every pressure
//! within its relief) and the LPs become one-dimensional searches on it. What that assumes, stated
//! once:
//! - (A1) at each grid point the feasible x form an interval [0, x_max] (holding still is feasible:
//!   the planner checks it first), found by bisection from a bracket around the neighbouring
//!   point's answer;
//! - (A2) at given x the feasible u form an interval, located from a feasible u found by trying
//!   a short list of candidates (the previous point's answer first, then 0 and ± steps) and
//!   bounded by Brent's method on the margin. A feasible sliver narrower than that list's spacing
//!   may be missed; that only makes the result slower, never infeasible.
//!
//! Constraints are enforced at both ends of every grid interval (TOPP-RA's first-order
//! interpolation scheme, the default of its joint-acceleration constraint) and, in hydraulic mode,
//! at its midpoint. The planner then re-samples the law in time, splits the grid intervals where
//! a sample still leaves the limits (a joint reversing inside one makes the circuit's feasibility
//! jump) and recomputes, and finally time-scales the whole law by the exact factor of
//! [`crate::scaling::Prepared::exact_lambda_with`] (T(λ) = T_dyn/λ² + G holds for any s(t)), so every
//! reported sample is feasible. In box mode the joint accelerations are polynomials in s on each
//! interval, so [`box_lambdas`] finds exactly how far the motion leaves the boxes anywhere inside
//! one: the planner splits the intervals where it does, recomputes, and time-scales by that
//! factor, so the reported motion keeps the boxes at every instant, not only at the grid points
//! (where TOPP-RA holds them).
//!
//! [`Limits::margin`] is the one per-point oracle ([`oracle`]) and every search calls only it (or
//! [`Limits::admits`], its sign found for less work from cheap bounds on the circuit): the
//! tip-over margin of Sec. 5.2 (`stability.rs`) is one `max` term there; a further limit joins
//! the same way. Plain-box mode replaces the oracle by |θ̇_j| ≤ v_j, |θ̈_j| ≤ a_j, which is
//! polytopic: there the interval bounds are exact (closed form), as TOPP-RA's LPs would give.
//!
//! **Third order** ([`jerk`]). The continuity bound |θ⃛_j| ≤ J_j on the joint jerk
//! - (T8) θ⃛ = θ' s⃛ + 3 θ'' ṡ s̈ + θ''' ṡ³ (the timing's own term and the path's shape terms)
//!
//! makes the problem third order: s̈ continuous, s⃛ linear in time on each grid interval,
//! - (T9) a step from (ṡ, s̈) with s⃛ from j₀ to j₁ over τ, j₀ and j₁ at the same fraction
//!   (μ + 1) / 2, μ ∈ [−1, 1], of the s⃛ window at the step's start and end,
//!
//! and a look-ahead that brakes early enough. Third-order TOPP is open in general (H. Pham and
//! Q.-C. Pham, "On the structure of the time-optimal path parameterization problem with
//! third-order constraints", ICRA 2017: after Tarkiainen and Shiller's integration in (s, ṡ, s̈),
//! maximum- and minimum-jerk profiles do not meet, and singularities — θ'_j = 0 — stop the
//! integration). Ours is a greedy forward pass on the grid in s with a braking look-ahead, the way
//! jerk-limited feed-rate planners look ahead, on the second-order pass's controllable sets; the
//! steps are in [`jerk`]'s header. The law's form is [`TimeLaw`]'s ([`law`]) either way.
//!
//! **Least energy** ([`least_energy`]). For a given duration instead of the least one: on the same
//! grid and oracle, the second-order law of least pump energy ∫ (P1 + P2) Q dt, by dynamic
//! programming over (grid point, speed level, time spent).

use std::sync::atomic::AtomicBool;

use crate::error::{Error, Result};
use crate::kinematics::Joints;
use crate::spline::Trajectory;

pub mod jerk;
pub mod law;
pub mod least_energy;
pub mod oracle;
pub mod reachability;

pub use jerk::JERK_RESERVE;
pub use law::{TimeLaw, box_lambdas, jerk_at, jerk_ratio, state_at};
pub use least_energy::{EnergyGraph, LeastEnergyLaw};
pub use oracle::{BoxLimits, LIMIT_RESERVE, Limits, PathPoint, SpoolHint};
pub use reachability::{jerk_grid, refined_grid, uniform_grid, with_knots};

/// The grid s_0 … s_N of (T3) that [`parameterize`] works on (ours).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Grid<'a> {
    /// N equal intervals of [0, S] ([`uniform_grid`]).
    Uniform(usize),
    /// Given points 0 = s_0 < … < s_N = S ([`refined_grid`] and [`jerk_grid`] make the planner's).
    Points(&'a [f64]),
}

/// What [`parameterize`] is asked for: the grid of (T3), the jerk bound of (T8), a cancel flag
/// (ours).
#[derive(Debug, Clone, Copy)]
pub struct TimingOptions<'a> {
    /// The grid the passes work on.
    pub grid: Grid<'a>,
    /// The continuity bound J_j of (T8) (rad/s³); `None`: the second-order law of (T3)–(T7).
    pub jerk: Option<&'a Joints>,
    /// Once set, [`parameterize`] stops with [`Error::Cancelled`]: the jerk pass looks at it every
    /// step, the second-order passes between them (a background planner whose path changed drops
    /// the stale timing within a step).
    pub cancel: Option<&'a AtomicBool>,
}

impl<'a> TimingOptions<'a> {
    /// The second-order law of (T3)–(T7) on `grid`, not cancellable.
    pub fn new(grid: Grid<'a>) -> Self {
        Self {
            grid,
            jerk: None,
            cancel: None,
        }
    }
}

/// The time-optimal law s(t) along `tr` under `limits`, rest to rest: the second-order law of
/// (T3)–(T7) (TOPP-RA: backward controllable sets, then the greedy forward pass), or with
/// `opts.jerk` the jerk-bounded law of (T8)–(T9), whose grid has the spline's knots added.
pub fn parameterize(tr: &Trajectory, limits: &Limits, opts: &TimingOptions) -> Result<TimeLaw> {
    let uniform;
    let grid = match opts.grid {
        Grid::Uniform(n) => {
            uniform = uniform_grid(tr.duration(), n);
            &uniform[..]
        }
        Grid::Points(points) => points,
    };
    let never = AtomicBool::new(false);
    let cancel = opts.cancel.unwrap_or(&never);
    let n = grid.len().saturating_sub(1);
    if n < 1 {
        return Err(Error::BadOption {
            name: "grid",
            value: n as f64,
            reason: "needs at least one interval",
        });
    }
    match opts.jerk {
        None => reachability::second_order(tr, limits, grid, cancel),
        Some(bound) => jerk::jerk_bounded(tr, limits, grid, bound, cancel),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_grids_are_given_points_and_a_grid_needs_an_interval() {
        let tr = Trajectory::new(&crate::reference::table_4_2(), &[1.0; 7]);
        let boxes = Limits::Box(BoxLimits {
            velocity: [1.0; 3],
            acceleration: [1.0; 3],
        });
        let g = uniform_grid(tr.duration(), 50);
        assert_eq!((g.len(), g[0], g[50]), (51, 0.0, tr.duration()));
        let uniform = parameterize(&tr, &boxes, &TimingOptions::new(Grid::Uniform(50))).unwrap();
        let points = parameterize(&tr, &boxes, &TimingOptions::new(Grid::Points(&g))).unwrap();
        assert_eq!(uniform, points);
        assert!(matches!(
            parameterize(&tr, &boxes, &TimingOptions::new(Grid::Points(&[0.0]))),
            Err(Error::BadOption { name: "grid", .. })
        ));
    }
}
