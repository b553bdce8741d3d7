//! The second-order passes (ours, after TOPP-RA): the one-dimensional searches that stand in for
//! TOPP-RA's LPs on a grid interval (A1, A2 of the module header), the maximum-velocity curve,
//! the controllable sets K_i of (T5), the greedy forward pass of (T6), and the grids s_0 … s_N
//! of (T3) the planner uses.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, Result};
use crate::hydraulics::Hydraulics;
use crate::numeric::brent_from;
use crate::spline::Trajectory;

use super::law::TimeLaw;
use super::oracle::{Limits, PathPoint, SpoolHint, no_hint};

/// One grid interval of (T3): its start, midpoint and end points and its length Δ_i.
#[derive(Clone, Copy)]
struct Span<'a> {
    p: &'a PathPoint,
    m: &'a PathPoint,
    q: &'a PathPoint,
    ds: f64,
    /// The spool hints of p, m and q ([`Limits::admits`]).
    hints: [&'a SpoolHint; 3],
}

/// Candidate accelerations s̈ tried, after the previous point's answer, to find a feasible one at
/// given x (assumption A2); spline-time units, 1/s² around the constant plan's 0.
const U_CANDIDATES: [f64; 7] = [0.0, 0.3, -0.3, 3.0, -3.0, 30.0, -30.0];
/// Bisection steps on x and on u: 2⁻³⁰ of the bracket, far below the 1e-3 activity threshold.
const BISECTIONS: usize = 30;
/// Relative width to which the bounds on ṡ² (the maximum-velocity curve, the controllable sets)
/// are bisected: ṡ within 5e-6 of its bound, far below the 1e-3 activity threshold, and always on
/// the feasible side of it.
const X_REL_TOL: f64 = 1e-5;
/// ṡ² no grid point may exceed (the flow bound is infinite where θ' = 0, at rest-to-rest ends).
const X_CAP: f64 = 1e6;
/// First step of [`boundary`]'s bracket around its guess, as a share of the guess.
const GUESS_STEP: f64 = 0.005;
/// Least distance, relative to the path's length S, of a knot [`with_knots`] adds from a grid point.
const KNOT_GAP: f64 = 1e-9;
/// Parts each end interval of [`refined_grid`] and [`jerk_grid`] is split in.
const END_SPLIT: usize = 8;

impl Limits<'_> {
    /// The oracle (T4) over one grid interval (TOPP-RA's first-order interpolation scheme): u must
    /// be admissible at p with x and at the next point q with x + 2 ds u, so the motion is feasible
    /// at both ends of every interval, not only at its start. Hydraulic mode also checks the
    /// interval's midpoint m (x + ds u there): where a joint reverses inside an interval the
    /// circuit's feasibility is not monotone along it, and both ends can pass while the middle
    /// fails.
    pub(super) fn interval_margin(&self, p: &PathPoint, m: &PathPoint, q: &PathPoint, ds: f64, x: f64, u: f64) -> f64 {
        let ends = self.margin(p, x, u).max(self.margin(q, (x + 2.0 * ds * u).max(0.0), u));
        match self {
            Limits::Box(_) => ends,
            Limits::Hydraulic { .. } => ends.max(self.margin(m, (x + ds * u).max(0.0), u)),
        }
    }

    /// Whether `interval_margin(…) <= 0.0`, stopping at the first of its points that fails (the
    /// same answer for less work where only the sign is needed). In hydraulic mode each point is
    /// [`Limits::admits`]'s test, where a NaN margin is inadmissible. (Box mode: `f64::max` skips a
    /// NaN term, so a NaN fails only when every term is NaN, as there.)
    fn interval_ok(&self, sp: Span, x: f64, u: f64) -> bool {
        let Span { p, m, q, ds, hints } = sp;
        if let Limits::Hydraulic { .. } = self {
            return self.admits(p, x, u, hints[0])
                && self.admits(q, (x + 2.0 * ds * u).max(0.0), u, hints[2])
                && self.admits(m, (x + ds * u).max(0.0), u, hints[1]);
        }
        let a = self.margin(p, x, u);
        if a > 0.0 {
            return false;
        }
        let b = self.margin(q, (x + 2.0 * ds * u).max(0.0), u);
        if b > 0.0 {
            return false;
        }
        let c = match self {
            Limits::Box(_) => f64::NAN,
            Limits::Hydraulic { .. } => self.margin(m, (x + ds * u).max(0.0), u),
        };
        // Admissible: not above zero (a NaN margin is not a violation here) unless all three are NaN.
        let all_nan = a.is_nan() && b.is_nan() && c.is_nan();
        !(c > 0.0 || all_nan)
    }

    /// Some admissible u at x over [p, q] (hydraulic mode), trying `hint` first.
    fn find_feasible(&self, sp: Span, x: f64, hint: f64) -> Option<f64> {
        std::iter::once(hint)
            .chain(U_CANDIDATES)
            .find(|&u| self.interval_ok(sp, x, u))
    }

    /// Whether some admissible u ≤ `cap` exists at x (the backward pass's test).
    fn reaches(&self, sp: Span, x: f64, cap: f64, hint: &mut f64) -> bool {
        let Span { p, q, ds, .. } = sp;
        match self {
            Limits::Box(b) => Self::box_interval(b, p, q, ds, x).is_some_and(|(lo, _)| lo <= cap),
            Limits::Hydraulic { .. } => {
                if self.interval_ok(sp, x, cap) {
                    *hint = cap;
                    return true;
                }
                // Infeasible at cap: by A2 the admissible interval lies wholly below or above it.
                match self.find_feasible(sp, x, *hint) {
                    Some(u) => {
                        *hint = u;
                        u < cap
                    }
                    None => false,
                }
            }
        }
    }

    /// The largest admissible u ≤ `cap` at x (the forward pass's choice), `None` if none.
    fn largest_below(&self, sp: Span, x: f64, cap: f64, hint: &mut f64) -> Option<f64> {
        let Span { p, m, q, ds, .. } = sp;
        match self {
            Limits::Box(b) => Self::box_interval(b, p, q, ds, x)
                .filter(|(lo, _)| *lo <= cap)
                .map(|(_, hi)| hi.min(cap)),
            Limits::Hydraulic { .. } => {
                if self.interval_ok(sp, x, cap) {
                    return Some(cap);
                }
                let u0 = self.find_feasible(sp, x, *hint)?;
                if u0 >= cap {
                    return None;
                }
                let f = |u: f64| self.interval_margin(p, m, q, ds, x, u);
                let ok = feasible_edge(u0, f(u0), cap, f(cap), f);
                *hint = ok;
                Some(ok)
            }
        }
    }

    /// The maximum-velocity curve at `p`: the largest x with some admissible u (A1).
    fn x_max(&self, p: &PathPoint, spools: &SpoolHint, hint: &mut f64, guess: f64) -> f64 {
        let upper = match self {
            Limits::Box(b) => (0..3)
                .filter(|&j| p.state.vel[j].abs() > 1e-12)
                .map(|j| (b.velocity[j] / p.state.vel[j]).powi(2))
                .fold(X_CAP, f64::min),
            Limits::Hydraulic { hyd, .. } => {
                // Flows are linear in ṡ, so Q_need(ṡ) = ṡ Q_need(1) ≤ Q_max bounds x from above.
                let d1 = hyd.demands_with_jacobians(p.jacobians, &p.state.vel, &[0.0; 3]);
                let q = Hydraulics::flow_needed_thesis(&d1);
                if q > 0.0 {
                    ((1.0 - hyd.reserve) * hyd.pump.max_flow() / q).powi(2).min(X_CAP)
                } else {
                    X_CAP
                }
            }
        };
        let ok = |x: f64, hint: &mut f64| match self {
            Limits::Box(b) => Self::box_u_interval(b, p, x).is_some(),
            Limits::Hydraulic { .. } => std::iter::once(*hint)
                .chain(U_CANDIDATES)
                .find(|&u| self.admits(p, x, u, spools))
                .inspect(|u| *hint = *u)
                .is_some(),
        };
        if ok(upper, hint) {
            return upper;
        }
        boundary(|x| ok(x, hint), upper, guess)
    }
}

/// The largest x in [0, hi] passing a test that holds at 0 and fails at `hi` (and is assumed to
/// hold on an interval from 0, A1): a bracket grown from `guess` (the neighbouring grid point's
/// answer, usually close), then bisection to [`X_REL_TOL`].
fn boundary(mut pass: impl FnMut(f64) -> bool, hi: f64, guess: f64) -> f64 {
    let (mut good, mut bad) = (0.0, hi);
    if guess > 0.0 && guess < hi {
        let mut d = GUESS_STEP * guess;
        if pass(guess) {
            good = guess;
            while good + d < bad {
                if pass(good + d) {
                    good += d;
                    d *= 4.0
                } else {
                    bad = good + d;
                    break;
                }
            }
        } else {
            bad = guess;
            while bad - d > 0.0 {
                if pass(bad - d) {
                    good = bad - d;
                    break;
                } else {
                    bad -= d;
                    d *= 4.0
                }
            }
        }
    }
    for _ in 0..60 {
        if bad - good <= X_REL_TOL * bad {
            break;
        }
        let mid = 0.5 * (good + bad);
        if pass(mid) { good = mid } else { bad = mid }
    }
    good
}

/// The feasible end of a sign change of f: from `ok` (f ≤ 0) towards `bad` (f > 0), the point
/// next to the root on the feasible side (Brent's method, then steps back until f ≤ 0). Assumes
/// one crossing between them (A2); a second one inside is found by the caller's final check.
fn feasible_edge(ok: f64, f_ok: f64, bad: f64, f_bad: f64, f: impl Fn(f64) -> f64) -> f64 {
    let tol = 1e-9 * (bad - ok).abs().max(1e-12);
    let root = brent_from(ok, f_ok, bad, f_bad, &f, tol, 0.0).unwrap_or_else(|| {
        tracing::debug!(ok, bad, "topp: Brent's method found no root between a feasible and an infeasible point; stepping back from the feasible one");
        ok
    });
    let mut r = root;
    for _ in 0..8 {
        if f(r) <= 0.0 {
            return r;
        }
        r = ok + (r - ok) * (1.0 - 1e-6);
    }
    // Fall back to bisection from the last feasible point.
    tracing::debug!(
        ok,
        root,
        "topp: the root's feasible side was not found by stepping back; bisecting from the feasible point"
    );
    let (mut good, mut worse) = (ok, r);
    for _ in 0..BISECTIONS {
        let mid = 0.5 * (good + worse);
        if f(mid) <= 0.0 { good = mid } else { worse = mid }
    }
    good
}

/// The grid of (T3) for [`super::Grid::Uniform`]: `grid` (at least 1) equal intervals of
/// [0, `total`].
pub fn uniform_grid(total: f64, grid: usize) -> Vec<f64> {
    let n = grid.max(1);
    (0..=n)
        .map(|i| if i == n { total } else { total * i as f64 / n as f64 })
        .collect()
}

/// The grid of (T3) the hydraulic planner uses: `grid` equal intervals, the first and last
/// `grid / 20` (at least 2) each split in `END_SPLIT`. At a rest-to-rest spline's ends θ' → 0,
/// so ṡ is large there and changes fast; a coarse grid leaves the motion inside those intervals
/// off its limits, which the final exact time scaling would charge to the whole motion.
pub fn refined_grid(total: f64, grid: usize) -> Vec<f64> {
    refined_ends(total, grid, grid.max(1) / 20)
}

/// The grid of (T3) for the jerk-bounded law (T8): [`refined_grid`] with half as many split
/// intervals at each end (`grid / 40`, at least 2). Near the rest-to-rest ends the bound, not the
/// circuit, holds the law (its cruise limit |θ'''| ṡ³ ≤ J), so the circuit's limits need
/// following over fewer intervals there, for less work at next to the same motion time.
pub fn jerk_grid(total: f64, grid: usize) -> Vec<f64> {
    refined_ends(total, grid, grid.max(1) / 40)
}

/// `grid` with the spline's interior knots added (those more than 1e-9 S from a grid point):
/// θ''' jumps at a knot, so there the joint accelerations (T1) of a law bend sharply, and a grid
/// point on the knot checks them where they peak.
pub fn with_knots(grid: &[f64], tr: &Trajectory) -> Vec<f64> {
    let tol = KNOT_GAP * tr.duration();
    let mut g = grid.to_vec();
    for &kt in &tr.knot_times()[1..tr.knot_times().len() - 1] {
        let i = g.partition_point(|v| *v < kt);
        let near = |j: usize| g.get(j).is_some_and(|v| (v - kt).abs() <= tol);
        let near_either = near(i) || (i > 0 && near(i - 1));
        if !near_either {
            g.insert(i, kt);
        }
    }
    g
}

/// `grid` equal intervals, the first and last `ends` (at least 2) each split in [`END_SPLIT`].
fn refined_ends(total: f64, grid: usize, ends: usize) -> Vec<f64> {
    let n = grid.max(1);
    let ends = ends.max(2).min(n / 2);
    let mut s = Vec::new();
    for i in 0..n {
        let (a, b) = (total * i as f64 / n as f64, total * (i + 1) as f64 / n as f64);
        let parts = if i < ends || i >= n - ends { END_SPLIT } else { 1 };
        for k in 0..parts {
            s.push(a + (b - a) * k as f64 / parts as f64);
        }
    }
    s.push(total);
    s
}

/// The second-order backward pass: the maximum-velocity curve and the controllable sets
/// K_i = [0, k_i] of (T5) (0 is in every K_i: holding still is admissible). The motion stops at s_N
/// (k_N = 0) unless `free_end`: then ṡ(S) may be up to the maximum-velocity curve there.
///
/// `hints` holds a spool hint per grid point, then per midpoint ([`Limits::admits`]).
pub(super) fn controllable(
    limits: &Limits,
    points: &[PathPoint],
    mids: &[PathPoint],
    hints: &[SpoolHint],
    free_end: bool,
) -> Vec<f64> {
    let n = points.len() - 1;
    let mut hint = 0.0;
    let mut guess = 0.0;
    let x_max: Vec<f64> = points
        .iter()
        .zip(hints)
        .map(|(p, h)| {
            guess = limits.x_max(p, h, &mut hint, guess);
            guess
        })
        .collect();
    let mut k = vec![0.0; n + 1];
    if free_end {
        k[n] = x_max[n];
    }
    let mut hint = 0.0;
    for i in (0..n).rev() {
        let p = &points[i];
        let ds = points[i + 1].s - p.s;
        let cap = |x: f64| (k[i + 1] - x) / (2.0 * ds);
        let q = &points[i + 1];
        let sp = Span {
            p,
            m: &mids[i],
            q,
            ds,
            hints: [&hints[i], &hints[n + 1 + i], &hints[i + 1]],
        };
        if limits.reaches(sp, x_max[i], cap(x_max[i]), &mut hint) {
            k[i] = x_max[i];
            continue;
        }
        // Where the bound is the largest deceleration at the edge (u = cap(x) itself admissible),
        // the margin along u = cap(x) changes sign there: Brent; otherwise bisection on the test.
        let g = |x: f64| limits.interval_margin(p, &mids[i], q, ds, x, cap(x));
        let (g0, g1) = (g(0.0), g(x_max[i]));
        k[i] = if g0 <= 0.0 && g1 > 0.0 {
            feasible_edge(0.0, g0, x_max[i], g1, g)
        } else {
            boundary(
                |x| limits.reaches(sp, x, cap(x), &mut hint),
                x_max[i],
                k[i + 1].min(x_max[i]),
            )
        };
    }
    k
}

/// The second-order forward pass (T6) from rest: the largest admissible u keeping x_{i+1}
/// controllable; where none is found, u = cap (the largest that stays in K_{i+1}).
fn second_order_forward(
    limits: &Limits,
    points: &[PathPoint],
    mids: &[PathPoint],
    hints: &[SpoolHint],
    k: &[f64],
) -> Result<TimeLaw> {
    let n = points.len() - 1;
    let mut x = vec![0.0; n + 1];
    let mut hint = 0.0;
    for i in 0..n {
        let ds = points[i + 1].s - points[i].s;
        let cap = (k[i + 1] - x[i]) / (2.0 * ds);
        let sp = Span {
            p: &points[i],
            m: &mids[i],
            q: &points[i + 1],
            ds,
            hints: [&hints[i], &hints[n + 1 + i], &hints[i + 1]],
        };
        let u = limits.largest_below(sp, x[i], cap, &mut hint).unwrap_or_else(|| {
            tracing::debug!(
                s = points[i].s,
                x = x[i],
                "topp: forward pass found no admissible acceleration into K_i+1; taking the largest that stays in it"
            );
            cap
        });
        x[i + 1] = (x[i] + 2.0 * ds * u).clamp(0.0, k[i + 1]);
    }
    x[n] = 0.0;
    let s: Vec<f64> = points.iter().map(|p| p.s).collect();
    TimeLaw::from_grid(s, x).ok_or_else(|| {
        tracing::debug!("topp: the second-order law stops inside the path; no timing");
        Error::Infeasible {
            reason: "the path cannot be followed without stopping at some point (no admissible speed there)".into(),
        }
    })
}

/// The second-order law of (T3)–(T7) on `grid` (at least one interval): the grid's points and
/// midpoints, K of (T5), then the forward pass (T6); [`Error::Cancelled`] once `cancel` is set.
pub(super) fn second_order(tr: &Trajectory, limits: &Limits, grid: &[f64], cancel: &AtomicBool) -> Result<TimeLaw> {
    let n = grid.len() - 1;
    let points: Vec<PathPoint> = grid.iter().map(|&s| limits.point(tr, s)).collect();
    let mids: Vec<PathPoint> = match limits {
        Limits::Box(_) => points[..n].to_vec(),
        Limits::Hydraulic { .. } => grid.windows(2).map(|w| limits.point(tr, 0.5 * (w[0] + w[1]))).collect(),
    };
    let hints: Vec<SpoolHint> = (0..2 * n + 1).map(|_| no_hint()).collect();
    let k = controllable(limits, &points, &mids, &hints, false);
    if cancel.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    second_order_forward(limits, &points, &mids, &hints, &k)
}
