//! The jerk-bounded pass (ours): the law of (T9) under the continuity bound |θ⃛_j| ≤ J_j of (T8)
//! along the whole motion (the timing's own term and the path's shape terms together), so the
//! joint accelerations are continuous. A greedy forward pass on the grid in s with a braking
//! look-ahead, on the second-order pass's controllable sets K_i = [0, k_i] of (T5):
//! - the spline's knots join the grid (θ''' jumps there), and each grid step carries s⃛ linear in
//!   time from j₀ to j₁ (s̈ continuous, the step's time from ṡ, s̈ and Δs, `step_time`), chosen
//!   by one number μ ∈ [−1, 1] that puts j₀ and j₁ at the same fraction of the s⃛ window at the
//!   step's start and end (`jerk_window`): μ = ±1 holds the limiting joint's jerk on its bound
//!   through the step. The first step runs at a constant ṡ(0) (θ' = θ'' = 0 at the spline's
//!   rest-to-rest ends, so the joints start at rest whatever ṡ is; likewise the motion may end
//!   with ṡ > 0);
//! - a step is admissible where the jerk bound holds at nine points of it (its ends, midpoint and
//!   every eighth of its time), the oracle ([`Limits::margin`], with its jerk state constraint)
//!   at its end, midpoint and quarter points, ṡ² stays in K_{i+1}
//!   (necessary, not sufficient, with s̈ continuous), and it brakes no harder than the s⃛ allowed
//!   can end before the motion stops (s̈ < 0 needs ṡ ≥ s̈² / 2 s⃛_max);
//! - the pass takes the largest admissible μ (bisection from a bracket around the last step's,
//!   as TOPP-RA takes the largest u) if its end state is safe: ramping s̈ down from it at the
//!   full bound (μ = −1, or the lowest admissible μ where a lower limit stops that) reaches a
//!   settled state — one that could hold its s̈ for `SETTLE_STEPS` grid points within K, the
//!   oracle and the jerk bound — before a point where no step is admissible: a third-order
//!   counterpart of TOPP-RA's controllability test. Otherwise it ramps down (the lowest
//!   admissible μ), the ramp's start placed inside the first such step by bisection on μ;
//! - the look-ahead is a heuristic: where it fails after all, the states it passed were too fast,
//!   so K's bounds along its path are lowered below them (`BACKOFF` of ṡ² where it failed,
//!   doubling where that point fails again) and the pass goes back to its last greedy step. A
//!   pass that takes more than `WORK_PER_POINT` N steps in all, or lowers one bound more than
//!   `STUCK_LIMIT` times, gives up rather than crawl (`Err`, and a `debug` event; the planner
//!   then keeps an earlier law or the constant scaling).
//!
//! The bound is planned [`JERK_RESERVE`] inside, the circuit's limits
//! [`LIMIT_RESERVE`](super::LIMIT_RESERVE) inside, for what happens between the checked points;
//! [`super::jerk_ratio`] measures the jerk the law reached. The law is slower than the
//! second-order optimum mostly in the spline's first and last segments, where the shape terms
//! alone hold ṡ near its cruise limit |θ'''| ṡ³ ≤ J.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, Result};
use crate::kinematics::Joints;
use crate::spline::Trajectory;

use super::law::{NEWTON_TOL, TimeLaw, bracketed_newton, quartic_time};
use super::oracle::{Limits, PathPoint, SpoolHint, joint_s3_window, no_hint, shape_jerk};
use super::reachability::{controllable, with_knots};

/// The jerk-bounded law of (T9) on `grid` (at least one interval) with the spline's knots added,
/// under the bound J of (T8); [`Error::Cancelled`] once `cancel` is set.
pub(super) fn jerk_bounded(
    tr: &Trajectory,
    limits: &Limits,
    grid: &[f64],
    bound: &Joints,
    cancel: &AtomicBool,
) -> Result<TimeLaw> {
    let cancelled = || cancel.load(Ordering::Relaxed);
    let grid = with_knots(grid, tr);
    let n = grid.len() - 1;
    if n < 2 {
        return Err(Error::BadOption {
            name: "grid",
            value: n as f64,
            reason: "needs at least two intervals with the jerk bound",
        });
    }
    // θ''' at each step's start, midpoint and end, from the spline piece the step lies on.
    let d3: Vec<[Joints; 3]> = grid
        .windows(2)
        .map(|w| {
            let (seg, _) = tr.locate(0.5 * (w[0] + w[1]));
            let start = tr.knot_times()[seg];
            [w[0], 0.5 * (w[0] + w[1]), w[1]].map(|s| third_derivative(tr, seg, s - start))
        })
        .collect();
    let planned = bound.map(|b| b * (1.0 - JERK_RESERVE));
    let points: Vec<PathPoint> = grid
        .iter()
        .enumerate()
        .map(|(i, &s)| PathPoint {
            jerk: Some((planned, if i < n { d3[i][0] } else { d3[n - 1][2] })),
            ..limits.point(tr, s)
        })
        .collect();
    let mids: Vec<PathPoint> = grid
        .windows(2)
        .enumerate()
        .map(|(i, w)| PathPoint {
            jerk: Some((planned, d3[i][1])),
            ..limits.point(tr, 0.5 * (w[0] + w[1]))
        })
        .collect();
    // Spool hints of the grid points, the midpoints and the quarter points, in that order.
    let hints: Vec<SpoolHint> = (0..4 * n + 1).map(|_| no_hint()).collect();
    let k = controllable(limits, &points, &mids, &hints, true);
    if cancelled() {
        return Err(Error::Cancelled);
    }
    let v0_top = k[0].sqrt();
    if !(v0_top > 0.0 && v0_top.is_finite()) {
        return Err(Error::Infeasible {
            reason: "the path cannot be started (no admissible speed just after its start)".into(),
        });
    }
    let pieces: Vec<(usize, f64)> = grid
        .windows(2)
        .map(|w| tr.locate(0.5 * (w[0] + w[1])))
        .map(|(seg, _)| (seg, tr.knot_times()[seg]))
        .collect();
    let quarters = grid
        .windows(2)
        .zip(&pieces)
        .map(|(w, &(seg, start))| {
            [0.25, 0.75].map(|f| {
                let s = w[0] + f * (w[1] - w[0]);
                PathPoint {
                    jerk: Some((planned, third_derivative(tr, seg, s - start))),
                    ..limits.point(tr, s)
                }
            })
        })
        .collect();
    let mut pass = JerkPass {
        tr,
        pieces,
        quarters,
        limits,
        points: &points,
        mids: &mids,
        d3: &d3,
        k,
        bound: planned,
        v0_top,
        failed: std::cell::RefCell::new(Vec::new()),
        hints,
        last_top: std::cell::Cell::new(None),
        last_bottom: std::cell::Cell::new(None),
        extremes: (0..n).map(|_| std::cell::Cell::new([None; 2])).collect(),
    };
    // (ṡ, s̈) at each grid point (the first step sets ṡ(0)); the steps; which took the largest
    // admissible μ; how often the pass got stuck at each point.
    let mut state = vec![(0.0, 0.0); n + 1];
    let mut steps = vec![Step::default(); n];
    let mut greedy = vec![false; n];
    let mut stuck = vec![0u32; n + 1];
    let mut work = 0;
    // How often the pass backed up (lowering K), and slowed its first step.
    let (mut backups, mut slower_starts) = (0usize, 0usize);
    let mut i = 0;
    while i < n {
        if cancelled() {
            return Err(Error::Cancelled);
        }
        // A pass that keeps backing up is lowering bounds into a crawl: give up instead (the
        // planner keeps an earlier law or the constant scaling).
        work += 1;
        if work > WORK_PER_POINT * n {
            tracing::debug!(
                steps = n,
                at = i,
                backups,
                slower_starts,
                "topp: jerk pass gave up: too many steps backing up"
            );
            return Err(Error::Infeasible {
                reason: "no timing within the jerk bound was found along the path".into(),
            });
        }
        let (v, a) = state[i];
        let took = pass.step(i, v, a, i == 0 || greedy[i - 1]);
        match took {
            Some((st, g)) => {
                if i == 0 {
                    state[0] = (st.v, st.a);
                }
                steps[i] = st;
                state[i + 1] = st.end();
                greedy[i] = g;
                i += 1;
            }
            None => {
                if i == 0 {
                    tracing::trace!(v0 = pass.v0_top, "topp: no safe first step; slowing it");
                    slower_starts += 1;
                    pass.v0_top *= V0_SHRINK;
                    continue;
                }
                // The look-ahead braked as hard as it could and still met a limit no step meets:
                // every state it passed after its first was too fast. Hardest-braking paths from
                // nearby states run about parallel in ṡ², so the bounds along its path go below
                // it by one amount (BACKOFF of ṡ² where it failed, doubling where that point
                // fails again), and the approach is redone from the last greedy step, whose
                // look-ahead now sees them.
                let mut path = pass.failed.take();
                if path.is_empty() {
                    path.push((i, v * v));
                }
                let (f, xf) = path[path.len() - 1];
                stuck[f] += 1;
                if stuck[f] > STUCK_LIMIT {
                    tracing::debug!(
                        s = pass.points[f].s,
                        backups,
                        slower_starts,
                        "topp: jerk pass gave up: one point's bound lowered too often"
                    );
                    return Err(Error::Infeasible {
                        reason: "no timing within the jerk bound was found along the path".into(),
                    });
                }
                tracing::trace!(
                    at = i,
                    s = pass.points[f].s,
                    "topp: look-ahead failed; lowering K and backing up"
                );
                backups += 1;
                let cut = BACKOFF * f64::from(1u32 << (stuck[f] - 1).min(BACKOFF_DOUBLINGS)) * xf;
                for &(m, xm) in &path[(path.len() > 1) as usize..] {
                    pass.k[m] = pass.k[m].min((xm - cut).max(0.0));
                }
                let mut b = i - 1;
                while b > 0 && !greedy[b] {
                    b -= 1;
                }
                i = b;
            }
        }
    }
    let x: Vec<f64> = state.iter().map(|(v, _)| v * v).collect();
    let mut t = Vec::with_capacity(n + 1);
    t.push(0.0);
    for st in &steps {
        t.push(t[t.len() - 1] + st.tau);
    }
    let quartic = steps.iter().map(|st| [st.a, st.j0, (st.j1 - st.j0) / st.tau]).collect();
    let law = TimeLaw::jerk_bounded(grid, x, t, quartic);
    if backups > 0 || slower_starts > 0 {
        tracing::debug!(
            steps = n,
            backups,
            slower_starts,
            "topp: jerk pass backed up where its look-ahead failed"
        );
    }
    if law.times_finite() {
        Ok(law)
    } else {
        tracing::debug!("topp: jerk pass gave up: a step's time is not finite");
        Err(Error::Infeasible {
            reason: "no timing within the jerk bound was found along the path".into(),
        })
    }
}

/// θ''' at local time τ of spline segment `seg`, from that piece's own polynomial (so one-sided
/// at a knot).
pub(super) fn third_derivative(tr: &Trajectory, seg: usize, tau: f64) -> Joints {
    tr.shape_at_segment(seg, tau)[2]
}

/// Share of the jerk bound J of (T8) held back when planning, for the jerk between the points
/// each step checks (second order in the step's length).
pub const JERK_RESERVE: f64 = 2e-4;
/// Share of ṡ² by which a failed look-ahead lowers K's bound where it failed, the first time.
const BACKOFF: f64 = 0.005;
/// Times [`BACKOFF`] doubles at most, for a point that fails again and again.
const BACKOFF_DOUBLINGS: u32 = 7;
/// Factor on the first step's largest ṡ where no first step is safe.
const V0_SHRINK: f64 = 0.9;
/// Largest |s⃛| a jerk window reaches (spline-time units, 1/s³): where every θ'_j ≈ 0 the
/// window is unbounded.
const S3_CAP: f64 = 1e7;
/// Steps the forward pass may take per grid point, backing up included, before it gives up.
const WORK_PER_POINT: usize = 12;
/// Times one point's bound may be lowered ([`BACKOFF`] of ṡ², doubling) before the pass gives up.
const STUCK_LIMIT: u32 = 10;
/// Share of |s̈| + ṡ/τ by which s̈ may change over one step where the jerk window allows more.
const CAP_SHARE: f64 = 0.25;
/// First step (in μ) by which [`JerkPass::extreme`] grows a bracket from the last answer.
const BRACKET_STEP: f64 = 1.0 / 1024.0;
/// Bisection steps on μ for the largest admissible step (2⁻¹⁶ of [−1, 1]).
const MU_BISECTIONS: usize = 16;
/// Bisection steps on μ placing a ramp's start inside its first step.
const RAMP_BISECTIONS: usize = 3;
/// Bisection steps on μ where the look-ahead follows a lower limit.
const LOOKAHEAD_BISECTIONS: usize = 8;
/// Grid points ahead over which a look-ahead's state must be holdable to count as settled.
const SETTLE_STEPS: usize = 8;
/// Steps a braking look-ahead runs before it counts as safe.
const LOOKAHEAD_STEPS: usize = 400;

/// The s⃛ window at a path point with derivatives θ', θ'', θ''' and (ṡ, s̈): the s⃛ keeping
/// |θ'_j s⃛ + 3 θ''_j ṡ s̈ + θ'''_j ṡ³| ≤ bound_j for every joint, `None` where the shape terms
/// alone exceed a joint's bound where it does not move along the path (θ'_j = 0).
fn jerk_window(d1: &Joints, d2: &Joints, d3: &Joints, v: f64, a: f64, bound: &Joints) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (-S3_CAP, S3_CAP);
    for j in 0..3 {
        let c = shape_jerk(d2[j], d3[j], v, a);
        if d1[j].abs() < 1e-12 {
            if c.abs() > bound[j] {
                return None;
            }
            continue;
        }
        let (l, h) = joint_s3_window(d1[j], c, bound[j]);
        lo = lo.max(l);
        hi = hi.min(h);
    }
    (lo <= hi).then_some((lo, hi))
}

/// One grid step of the jerk-bounded law: from ṡ = v, s̈ = a, s⃛ linear in time from j0 to j1
/// over τ.
#[derive(Debug, Clone, Copy, Default)]
struct Step {
    v: f64,
    a: f64,
    j0: f64,
    j1: f64,
    tau: f64,
}

impl Step {
    /// (s − s_i, ṡ, s̈, s⃛) at local time t.
    fn at(&self, t: f64) -> [f64; 4] {
        let q = (self.j1 - self.j0) / self.tau;
        [
            t * (self.v + t * (0.5 * self.a + t * (self.j0 / 6.0 + t * q / 24.0))),
            self.v + t * (self.a + t * (0.5 * self.j0 + t * q / 6.0)),
            self.a + t * (self.j0 + 0.5 * q * t),
            self.j0 + q * t,
        ]
    }

    /// The local time at which the step has moved ds along the path ([`quartic_time`]).
    fn time_at(&self, ds: f64) -> f64 {
        quartic_time(self.v, self.a, self.j0, (self.j1 - self.j0) / self.tau, ds, self.tau)
    }

    /// (ṡ, s̈) at the step's end.
    fn end(&self) -> (f64, f64) {
        let t = self.tau;
        (
            self.v + self.a * t + (2.0 * self.j0 + self.j1) * t * t / 6.0,
            self.a + 0.5 * (self.j0 + self.j1) * t,
        )
    }
}

/// The step time τ of (T9) over which ds is covered from ṡ = v, s̈ = a with s⃛ linear from j0 to
/// j1: the smallest positive root of v τ + a τ²/2 + (3 j0 + j1) τ³/24 = ds, `None` if the motion
/// stops short of it.
fn step_time(v: f64, a: f64, j0: f64, j1: f64, ds: f64) -> Option<f64> {
    let c = (3.0 * j0 + j1) / 24.0;
    let f = |t: f64| t * (v + t * (0.5 * a + t * c)) - ds;
    let df = |t: f64| v + t * (a + 3.0 * c * t);
    let guess = if v > 0.0 {
        ds / v
    } else if a > 0.0 {
        (2.0 * ds / a).sqrt()
    } else if c > 0.0 {
        (ds / c).cbrt()
    } else {
        return None;
    };
    // A bracket [lo, hi] with f(lo) < 0 ≤ f(hi), grown from the guess.
    let (mut lo, mut hi) = (0.0, guess.min(1e6));
    let mut grown = 0;
    while f(hi) < 0.0 {
        if df(hi) <= 0.0 && c <= 0.0 || grown > 60 {
            return None;
        }
        lo = hi;
        hi *= 2.0;
        grown += 1;
    }
    let (t, converged) = bracketed_newton(f, df, (lo, hi), hi, |hi| NEWTON_TOL * hi);
    if !converged {
        tracing::debug!(
            ds,
            t,
            "topp: a jerk step's time did not converge; taking the last iterate"
        );
    }
    Some(t).filter(|t| *t > 0.0 && t.is_finite())
}

/// Why a step is not admissible: it goes too high (ṡ² beyond K, jerk above its window), brakes
/// so hard it stops, has its jerk below the window, or the oracle fails (either side).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Miss {
    High,
    Stop,
    Low,
    Other,
}

/// The grid and bounds of one jerk-bounded pass.
struct JerkPass<'a> {
    tr: &'a Trajectory,
    /// The spline segment each step lies on and the segment's start.
    pieces: Vec<(usize, f64)>,
    limits: &'a Limits<'a>,
    points: &'a [PathPoint],
    mids: &'a [PathPoint],
    /// The points a quarter and three quarters along each step, where the oracle holds too.
    quarters: Vec<[PathPoint; 2]>,
    d3: &'a [[Joints; 3]],
    k: Vec<f64>,
    bound: Joints,
    /// Largest ṡ of the first step (μ = 1); μ spans 2⁻²⁰ of it to it, geometrically.
    v0_top: f64,
    /// The (point, ṡ²) of the last look-ahead that failed, up to where it found no admissible step.
    failed: std::cell::RefCell<Vec<(usize, f64)>>,
    /// Spool guesses of the oracle's points ([`Limits::admits`]): the N + 1 grid points, the N
    /// midpoints, then each step's two quarter points.
    hints: Vec<SpoolHint>,
    /// The point and μ of the last largest and of the last smallest admissible step found
    /// ([`JerkPass::extreme`]'s starting brackets).
    last_top: std::cell::Cell<Option<(usize, f64)>>,
    last_bottom: std::cell::Cell<Option<(usize, f64)>>,
    /// Per grid point, the last largest and smallest admissible steps [`JerkPass::extreme_at`]
    /// found there, with the (ṡ, s̈, k_{i+1}) they were found at.
    extremes: Vec<std::cell::Cell<[KeptExtreme; 2]>>,
}

/// The inputs a kept [`JerkPass::extreme`] answer was found at: ṡ, s̈ and K's bound ahead.
type Extremes = (f64, f64, f64);

/// A kept [`JerkPass::extreme`] answer at one grid point: where it was found, and the step.
type KeptExtreme = Option<(Extremes, Option<(f64, Step)>)>;

impl JerkPass<'_> {
    /// The jerk bound at path point `p` (θ''' = `d3`) at (ṡ, s̈, s⃛): `Ok`, or which side it
    /// leaves.
    fn jerk_ok(&self, p: &PathPoint, d3: &Joints, v: f64, a: f64, s3: f64) -> std::result::Result<(), Miss> {
        self.jerk_ok_with(&p.state.vel, &p.state.acc, d3, v, a, s3)
    }

    /// [`JerkPass::jerk_ok`] where the path's θ', θ'', θ''' are given.
    fn jerk_ok_with(
        &self,
        d1: &Joints,
        d2: &Joints,
        d3: &Joints,
        v: f64,
        a: f64,
        s3: f64,
    ) -> std::result::Result<(), Miss> {
        let (lo, hi) = jerk_window(d1, d2, d3, v, a, &self.bound).ok_or(Miss::Other)?;
        let tol = 1e-9 * (hi - lo).abs().max(1.0);
        if s3 > hi + tol {
            Err(Miss::High)
        } else if s3 < lo - tol {
            Err(Miss::Low)
        } else {
            Ok(())
        }
    }

    /// What every step checks beyond its start: ṡ² within K at its end, ṡ ≥ 0 inside, the jerk
    /// bound at nine points, the oracle at its end, midpoint and quarter points, and no braking
    /// harder than s⃛ can end before the motion stops.
    fn check(&self, i: usize, st: &Step) -> std::result::Result<Step, Miss> {
        let (p, m, q) = (&self.points[i], &self.mids[i], &self.points[i + 1]);
        let (v1, a1) = st.end();
        if v1 * v1 > self.k[i + 1] * (1.0 + 1e-12) {
            return Err(Miss::High);
        }
        if v1 < -1e-9 * (st.v + 1.0) || [0.25, 0.5, 0.75].iter().any(|f| st.at(f * st.tau)[1] < 0.0) {
            return Err(Miss::Stop);
        }
        let [_, vm, am, jm] = st.at(st.time_at(m.s - p.s));
        self.jerk_ok(m, &self.d3[i][1], vm, am, jm)?;
        // And at every eighth of the step's time, on the spline piece itself: where θ' changes
        // fast (near the spline's ends) the jerk between the points above bends away from them.
        let (seg, start) = self.pieces[i];
        for k in 1..8 {
            let [sq, vq, aq, jq] = st.at(st.tau * k as f64 / 8.0);
            let tau = p.s + sq - start;
            let [d1, d2, d3] = self.tr.shape_at_segment(seg, tau);
            self.jerk_ok_with(&d1, &d2, &d3, vq, aq, jq)?;
        }
        self.jerk_ok(q, &self.d3[i][2], v1, a1, st.j1)?;
        // Braking no harder than s⃛ can end before the motion stops: bringing s̈ from a1 < 0 up to
        // 0 at the most s⃛ allowed there costs a1² / (2 s⃛) of ṡ. Harder braking is no braking
        // maneuver but a stop (which the law cannot make inside the path).
        if a1 < 0.0 && i + 1 < self.points.len() - 1 {
            let up =
                jerk_window(&q.state.vel, &q.state.acc, &self.d3[i + 1][0], v1, a1, &self.bound).map_or(0.0, |w| w.1);
            let cap = CAP_SHARE * (a1.abs() + v1 / st.tau) / st.tau;
            if !(v1 * 2.0 * up.min(cap) >= a1 * a1) {
                return Err(Miss::Stop);
            }
        }
        let n = self.points.len() - 1;
        if !self.limits.admits(q, (v1 * v1).max(0.0), a1, &self.hints[i + 1])
            || !self.limits.admits(m, vm * vm, am, &self.hints[n + 1 + i])
        {
            return Err(Miss::Other);
        }
        for (k, p4) in self.quarters[i].iter().enumerate() {
            let [_, v4, a4, _] = st.at(st.time_at(p4.s - p.s));
            if !self.limits.admits(p4, v4 * v4, a4, &self.hints[2 * n + 1 + 2 * i + k]) {
                return Err(Miss::Other);
            }
        }
        Ok(*st)
    }

    /// The step from point i at (ṡ, s̈) = (v, a) chosen by μ.
    fn eval(&self, i: usize, v: f64, a: f64, mu: f64) -> std::result::Result<Step, Miss> {
        let (p, q) = (&self.points[i], &self.points[i + 1]);
        let ds = q.s - p.s;
        if i == 0 {
            // θ' = θ'' = 0 at the spline's start, so the joints start at rest whatever ṡ(0) is:
            // the first step runs at a constant ṡ(0) = v0, where the shape term θ''' ṡ³ alone
            // makes joint jerk (k_0 bounds it).
            let v0 = self.v0_top * (10.0 * (mu - 1.0)).exp2();
            return self.check(
                0,
                &Step {
                    v: v0,
                    a: 0.0,
                    j0: 0.0,
                    j1: 0.0,
                    tau: ds / v0,
                },
            );
        }
        let w = 0.5 * (mu + 1.0);
        // Where θ' ≈ 0 (near the spline's ends) the windows are far wider than any useful s⃛:
        // each is clamped to what changes s̈ by a share of |s̈| + ṡ/τ (which would stop the motion)
        // over a step of about τ, so μ keeps its resolution there. Elsewhere the clamp lies far
        // outside the window.
        let tau = ds / (v + (ds * a.abs()).sqrt() + 1e-300);
        let cap = CAP_SHARE * (a.abs() + v / tau) / tau;
        let clamp = |(lo, hi): (f64, f64)| (lo.max(-cap).min(hi), hi.min(cap).max(lo));
        let (lo, hi) =
            clamp(jerk_window(&p.state.vel, &p.state.acc, &self.d3[i][0], v, a, &self.bound).ok_or(Miss::Other)?);
        let j0 = lo + w * (hi - lo);
        // j1 at the same fraction of the end's window, which depends on the end state: a fixed
        // point, contracting where θ'' ṡ τ ≪ θ' (a few iterations).
        let mut j1 = j0;
        let mut st = Step { v, a, j0, j1, tau: 0.0 };
        for _ in 0..4 {
            st = Step {
                v,
                a,
                j0,
                j1,
                tau: step_time(v, a, j0, j1, ds).ok_or(Miss::Stop)?,
            };
            let (v1, a1) = st.end();
            let Some((lo, hi)) =
                jerk_window(&q.state.vel, &q.state.acc, &self.d3[i][2], v1.max(0.0), a1, &self.bound).map(clamp)
            else {
                return Err(Miss::Other);
            };
            let next = lo + w * (hi - lo);
            if (next - j1).abs() <= 1e-12 * (1.0 + j1.abs()) {
                break;
            }
            j1 = next;
        }
        self.check(i, &st)
    }

    /// The μ at which s⃛ starts at 0 (s̈ held: admissible where the limits change little over a
    /// step, so the first guess for an admissible μ where their window is narrow), if in the
    /// window.
    fn flat(&self, i: usize, v: f64, a: f64) -> Option<f64> {
        if i == 0 {
            return None;
        }
        let p = &self.points[i];
        let (lo, hi) = jerk_window(&p.state.vel, &p.state.acc, &self.d3[i][0], v, a, &self.bound)?;
        (lo < 0.0 && hi > 0.0).then(|| -1.0 - 2.0 * lo / (hi - lo))
    }

    /// The largest (`top`) or smallest admissible μ and its step (A2: the admissible μ form an
    /// interval), to 2 · 2⁻`iters` of [−1, 1]: the end of [−1, 1] if admissible; else a bracket
    /// from the last answer of the same kind (`top` or not) at the previous point, grown towards
    /// the end — the law changes little from one grid step to the next, so the bracket is
    /// narrow — or, where that one is not admissible, from the held s̈ and a list from the end
    /// inwards; then bisection towards the end.
    fn extreme(&self, i: usize, v: f64, a: f64, top: bool, iters: usize) -> Option<(f64, Step)> {
        let end = if top { 1.0 } else { -1.0 };
        if let Ok(st) = self.eval(i, v, a, end) {
            return Some((end, st));
        }
        let last = if top { &self.last_top } else { &self.last_bottom };
        let guess = last
            .get()
            .filter(|&(j, mu)| j + 1 == i && mu.abs() < 1.0)
            .and_then(|(_, mu)| self.eval(i, v, a, mu).ok().map(|st| (mu, st)));
        let (mut ok, mut bad) = match guess {
            Some(found) => {
                // Grown towards the end in steps that quadruple.
                let (mut ok, mut bad, mut d) = (found, end, BRACKET_STEP * end);
                while (ok.0 + d - end) * end < 0.0 {
                    match self.eval(i, v, a, ok.0 + d) {
                        Ok(st) => ok = (ok.0 + d, st),
                        Err(_) => {
                            bad = ok.0 + d;
                            break;
                        }
                    }
                    d *= 4.0;
                }
                (ok, bad)
            }
            None => {
                let mut tries: Vec<f64> = self.flat(i, v, a).into_iter().collect();
                // Just inside `end` first: where s⃛ at the ends is on the window's edge the jerk
                // inside the step can leave it.
                tries.extend(
                    [
                        0.99, 0.95, 0.9, 0.75, 0.5, 0.25, 0.0, -0.25, -0.5, -0.75, -0.9, -0.95, -0.99, -1.0,
                    ]
                    .map(|m| m * end),
                );
                (
                    tries
                        .into_iter()
                        .find_map(|mu| self.eval(i, v, a, mu).ok().map(|st| (mu, st)))?,
                    end,
                )
            }
        };
        // The admissible end nearest `end`: bisection between it and the admissible μ found.
        let tol = 2.0 * 0.5f64.powi(iters as i32);
        while (bad - ok.0).abs() > tol {
            let mid = 0.5 * (ok.0 + bad);
            match self.eval(i, v, a, mid) {
                Ok(st) => ok = (mid, st),
                Err(_) => bad = mid,
            }
        }
        last.set(Some((i, ok.0)));
        Some(ok)
    }

    /// The forward pass's [`JerkPass::extreme`] at point i, kept per point: a pass that backs up
    /// to i comes back in the same state, and while K_{i+1} (the only bound a step's check reads
    /// that backing up changes) is as it was, the answer is too.
    fn extreme_at(&self, i: usize, v: f64, a: f64, top: bool) -> Option<(f64, Step)> {
        let key = (v, a, self.k[i + 1]);
        let cache = &self.extremes[i];
        let slot = usize::from(!top);
        if let Some((k, found)) = cache.get()[slot]
            && k == key
        {
            return found;
        }
        let found = self.extreme(i, v, a, top, MU_BISECTIONS);
        let mut c = cache.get();
        c[slot] = Some((key, found));
        cache.set(c);
        found
    }

    /// Whether, from point i at (v, a), ramping s̈ down at the full bound step after step (or,
    /// where a lower limit stops that, the lowest admissible step) reaches a settled state before
    /// it meets a limit no step meets: ṡ² within K_i, s̈ no larger than the slope of K's bound
    /// there (braking at least as the second-order boundary does, so it can follow it down) and
    /// s̈ holdable (the jerk window contains s⃛ = 0, so no runaway of the shape terms).
    fn safe(&self, mut i: usize, mut v: f64, mut a: f64) -> bool {
        let n = self.points.len() - 1;
        let mut path = Vec::new();
        for _ in 0..LOOKAHEAD_STEPS {
            if i >= n {
                return true;
            }
            if self.settled(i, v, a) {
                return true;
            }
            path.push((i, v * v));
            let next = match self.eval(i, v, a, -1.0) {
                Ok(st) => Some(st),
                Err(Miss::High) => None,
                Err(_) => self.extreme(i, v, a, false, LOOKAHEAD_BISECTIONS).map(|(_, st)| st),
            };
            let Some(st) = next else {
                self.failed.replace(path);
                return false;
            };
            (v, a) = st.end();
            i += 1;
        }
        true
    }

    /// The look-ahead's end condition at point i < N: the motion could hold s̈ = a from here
    /// for the next [`SETTLE_STEPS`] grid points (ṡ² from ṡ² + 2 a Δs) within K, the oracle,
    /// and the jerk bound with s⃛ = 0 — no limit ahead is closing in faster than it can ramp.
    fn settled(&self, i: usize, v: f64, a: f64) -> bool {
        let n = self.points.len() - 1;
        // The cheap tests (K, the jerk window) at every point first, the oracle after.
        let cheap = |j: usize, x: f64| {
            let p = &self.points[j];
            let d3 = if j < n { &self.d3[j][0] } else { &self.d3[n - 1][2] };
            x <= self.k[j]
                && jerk_window(&p.state.vel, &p.state.acc, d3, x.max(0.0).sqrt(), a, &self.bound)
                    .is_some_and(|(lo, hi)| lo <= 0.0 && hi >= 0.0)
        };
        let mut ahead = vec![(i, v * v)];
        for j in i + 1..=(i + SETTLE_STEPS).min(n) {
            let x = ahead[ahead.len() - 1].1 + 2.0 * a * (self.points[j].s - self.points[j - 1].s);
            // Held, the deceleration would stop the motion inside the horizon; the steps' no-stop
            // rule keeps it one that s⃛ can still end in time.
            if x <= 0.0 {
                break;
            }
            ahead.push((j, x));
        }
        ahead.iter().all(|&(j, x)| cheap(j, x))
            && ahead
                .iter()
                .all(|&(j, x)| self.limits.admits(&self.points[j], x, a, &self.hints[j]))
    }

    fn safe_after(&self, i: usize, st: &Step) -> bool {
        let (v, a) = st.end();
        self.safe(i + 1, v, a)
    }

    /// The forward pass's step from point i (not the last): the largest admissible μ if safe,
    /// else the ramp down (placed by bisection after a greedy step). `None`: back up. The flag
    /// says whether the largest admissible μ was taken.
    fn step(&self, i: usize, v: f64, a: f64, after_greedy: bool) -> Option<(Step, bool)> {
        let Some(hi) = self.extreme_at(i, v, a, true) else {
            self.failed.replace(vec![(i, v * v)]);
            return None;
        };
        if self.safe_after(i, &hi.1) {
            return Some((hi.1, true));
        }
        let mut lo = self.extreme_at(i, v, a, false)?;
        if i == 0 && !self.safe_after(0, &lo.1) {
            // The first step's μ spans s̈ geometrically, down to no motion to speak of: the
            // safe ones lie below the largest admissible, found by stepping down from it.
            let mut mu = hi.0;
            while mu > -1.0 {
                mu -= 0.1;
                if let Ok(st) = self.eval(0, v, a, mu)
                    && self.safe_after(0, &st)
                {
                    lo = (mu, st);
                    break;
                }
            }
        }
        if !self.safe_after(i, &lo.1) {
            return None;
        }
        if !after_greedy || lo.0 >= hi.0 {
            return Some((lo.1, false));
        }
        let mut ok = lo;
        let mut bad = hi.0;
        for _ in 0..RAMP_BISECTIONS {
            let mid = 0.5 * (ok.0 + bad);
            match self.eval(i, v, a, mid) {
                Ok(st) if self.safe_after(i, &st) => ok = (mid, st),
                _ => bad = mid,
            }
        }
        Some((ok.1, false))
    }
}
