//! The reported timing along the best spline (ours): the time-optimal parameterization s(t) of
//! [`crate::topp`] under the same limits as the search, on a grid refined where the law leaves
//! them, time-scaled exactly so that every reported sample is feasible (under plain boxes, every
//! instant of the motion).

use std::sync::atomic::{AtomicBool, Ordering};

use crate::dynamics::Chain;
use crate::error::{Error, Result};
use crate::kinematics::Joints;
use crate::machine::Machine;
use crate::scaling::{LambdaOptions, Prepared, PreparedSample};
use crate::spline::{JointState, Trajectory};
use crate::stability::TipPrepared;
use crate::topp::{self, BoxLimits, Grid, Limits, TimeLaw, TimingOptions};

use super::request::PlanInput;
use super::search::Searched;
use super::{JerkLimit, PlanOptions, Progress, Sample, Timing, evaluate, evaluate_state};

/// Rounds of local grid refinement of the optimal timing.
const REFINE_ROUNDS: usize = 2;
/// Rounds of local grid refinement of the jerk-bounded timing, and the parts each interval near a
/// sample past the limits is split into: the jerk-bounded law checks the limits at five points
/// of each grid interval, and where the circuit's margin bends sharply between them a finer grid
/// there brings the final time scaling back close to 1, which keeps the law on its limits
/// (activity) at the reported samples.
const JERK_REFINE_ROUNDS: usize = 1;
const JERK_SPLIT: usize = 4;
/// Plain boxes: how far past 1 the exact λ of a grid interval's motion may be before the interval
/// is split, the rounds of that refinement, and the parts each such interval is split into.
const BOX_EXCESS: f64 = 1e-7;
const BOX_REFINE_ROUNDS: usize = 4;
const BOX_SPLIT: usize = 32;
/// Parts each grid interval is split into where a reported sample inside it is off every limit
/// (margin below −1e-3): with s̈ constant on an interval the law falls off a curved limit inside
/// it, and a finer grid there follows the limit more closely.
const SLACK_SPLIT: usize = 8;

/// The best spline and its reported motion, as the time stage leaves them.
pub(super) struct Timed {
    /// The best spline at its constant scaling λ.
    pub(super) trajectory: Trajectory,
    /// Its motion time under that scaling (s).
    pub(super) constant_time: f64,
    /// The reported timing law s(t) along it.
    pub(super) law: TimeLaw,
    /// The reported samples.
    pub(super) samples: Vec<Sample>,
    /// The time each knot is passed (s).
    pub(super) knot_times: Vec<f64>,
}

/// Stage 3, time (Sec. 3.1.2; ours, [`crate::topp`]): the best spline at its constant scaling λ,
/// and as `options.timing` says its time-optimal law where that is faster, with the samples.
pub(super) fn time_motion(input: &PlanInput, searched: &Searched, progress: &Progress) -> Result<Timed> {
    // The best spline at its constant scaling, exactly feasible on the fine grid.
    let h_final: Vec<f64> = searched.best.iter().map(|h| h * searched.best_lambda).collect();
    let trajectory = Trajectory::new(&input.path.joints, &h_final);
    let constant_time = trajectory.duration();
    let optimal = match input.req.options.timing {
        Timing::Constant => None,
        Timing::Optimal => optimal_motion(input, &trajectory, progress)?,
    };
    let (law, samples) = optimal.unwrap_or_else(|| {
        (
            TimeLaw::identity(constant_time),
            evaluate(
                input.machine,
                &trajectory,
                input.req.payload_kg,
                input.output_per_segment(),
            ),
        )
    });
    let knot_times: Vec<f64> = trajectory.knot_times().iter().map(|&s| law.time_at(s)).collect();
    Ok(Timed {
        trajectory,
        constant_time,
        law,
        samples,
        knot_times,
    })
}

/// The time-optimal law along `tr` and its samples, where it is faster than the constant
/// scaling and feasible at every reported sample; `None` (and why, through `tracing`) where the
/// constant scaling is reported instead.
fn optimal_motion(input: &PlanInput, tr: &Trajectory, progress: &Progress) -> Result<Option<(TimeLaw, Vec<Sample>)>> {
    let (machine, chain, opts) = (input.machine, &input.chain, &input.req.options);
    let constant_time = tr.duration();
    let limits = match opts.box_limits {
        Some(b) => Limits::Box(b),
        None => Limits::Hydraulic {
            hyd: &machine.hydraulics,
            chain,
            tip: input.min_tip_margin.map(|m| (&machine.stability, m)),
        },
    };
    // Plain boxes are the robotics planners' second-order problem: no continuity bound.
    let jerk = match opts.jerk_limit {
        _ if opts.box_limits.is_some() => None,
        JerkLimit::Off => None,
        JerkLimit::Value(v) => Some([v; 3]),
        JerkLimit::Machine => Some(machine.joint_jerk_limit),
    };
    let found = optimal_law(chain, tr, &limits, opts, jerk, progress.cancel);
    // A cancel during the timing ends the plan here too (the timing stopped short).
    if progress.cancel.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    Ok(match found {
        Some((law, times)) if law.duration() <= constant_time => {
            match feasible_samples(machine, chain, tr, law, times, opts.box_limits.is_none()) {
                Some((law, samples)) if law.duration() <= constant_time => Some((law, samples)),
                Some((law, _)) => {
                    tracing::info!(
                        optimal_s = law.duration(),
                        constant_s = constant_time,
                        "the optimal timing, made feasible at every reported sample, is no faster than \
                         the constant scaling: the constant scaling is reported"
                    );
                    None
                }
                None => {
                    tracing::info!(
                        "the optimal timing leaves the limits at a reported sample beyond rounding: \
                         the constant scaling is reported"
                    );
                    None
                }
            }
        }
        Some((law, _)) => {
            tracing::info!(
                optimal_s = law.duration(),
                constant_s = constant_time,
                jerk_bound = jerk.is_some(),
                "the optimal timing is no faster than the constant scaling: the constant scaling is reported"
            );
            None
        }
        None => {
            tracing::info!(
                jerk_bound = jerk.is_some(),
                "the time-optimal parameterization failed on this spline: the constant scaling is reported"
            );
            None
        }
    })
}

/// The times a law is reported at: `rows` evenly spaced from 0 to T, and every knot's time.
pub(crate) fn reported_times(tr: &Trajectory, law: &TimeLaw, rows: usize) -> Vec<f64> {
    let t_end = law.duration();
    let mut t: Vec<f64> = (0..rows).map(|i| t_end * i as f64 / (rows - 1) as f64).collect();
    t.extend(tr.knot_times().iter().map(|&s| law.time_at(s)));
    t.sort_by(f64::total_cmp);
    t.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    t
}

/// The time-optimal law along `tr` (jerk-bounded when `jerk` is given), time-scaled exactly so
/// that it is feasible at every reported time, with those times: ≥ `output_samples` evenly
/// spaced, t = 0, every knot time and T among them. `None` when the parameterization fails.
fn optimal_law(
    chain: &Chain,
    tr: &Trajectory,
    limits: &Limits,
    opts: &PlanOptions,
    jerk: Option<Joints>,
    cancel: &AtomicBool,
) -> Option<(TimeLaw, Vec<f64>)> {
    let rows = opts.output_samples.max(2);
    let jerk = jerk.as_ref();
    let (law, lambda_inside) = match limits {
        Limits::Box(b) => box_law(tr, b, opts.grid, cancel)?,
        Limits::Hydraulic { .. } => {
            // Adaptive grid: where a reported sample inside a grid interval leaves the limits,
            // that interval and its neighbours are split in 8, and where one is off every limit
            // (margin < −1e-3) its interval is split in SLACK_SPLIT, and the law recomputed (at
            // most REFINE_ROUNDS times): the final exact time scaling then costs next to nothing,
            // and the law follows its limits between the first grid's points.
            // With the jerk bound, only where a sample leaves the limits: the law is off the
            // circuit's limits where the bound holds it, and following them there is not wanted.
            let mut grid = if jerk.is_some() {
                topp::jerk_grid(tr.duration(), opts.grid)
            } else {
                topp::refined_grid(tr.duration(), opts.grid)
            };
            let mut law = topp::parameterize(
                tr,
                limits,
                &TimingOptions {
                    grid: Grid::Points(&grid),
                    jerk,
                    cancel: Some(cancel),
                },
            )
            .ok()?;
            for _ in 0..if jerk.is_some() {
                JERK_REFINE_ROUNDS
            } else {
                REFINE_ROUNDS
            } {
                // The jerk-bounded law's grid has the spline's knots added.
                grid = law.grid().to_vec();
                let mut bad = vec![false; grid.len() - 1];
                let mut slack = vec![false; grid.len() - 1];
                for t in reported_times(tr, &law, rows) {
                    let (s, sd, sdd) = law.at(t);
                    let margin = limits.margin(&limits.point(tr, s), sd * sd, sdd);
                    let k = grid.partition_point(|g| *g <= s).saturating_sub(1).min(grid.len() - 2);
                    if margin > 1e-6 {
                        bad[k.saturating_sub(2)..(k + 3).min(grid.len() - 1)]
                            .iter_mut()
                            .for_each(|b| *b = true);
                    } else if margin < -1e-3 && jerk.is_none() {
                        slack[k] = true;
                    }
                }
                if !bad.contains(&true) && !slack.contains(&true) {
                    break;
                }
                let parts: Vec<usize> = (0..grid.len() - 1)
                    .map(|k| {
                        if bad[k] {
                            if jerk.is_some() { JERK_SPLIT } else { 8 }
                        } else if slack[k] {
                            SLACK_SPLIT
                        } else {
                            1
                        }
                    })
                    .collect();
                let finer = subdivided(&grid, &parts);
                // A finer grid that fails (the jerk band's backtracking can) keeps the last law.
                // With the jerk bound, a finer grid can also change the pass's course (where it
                // backs up); a law much slower than the last is not kept.
                match topp::parameterize(
                    tr,
                    limits,
                    &TimingOptions {
                        grid: Grid::Points(&finer),
                        jerk,
                        cancel: Some(cancel),
                    },
                ) {
                    Ok(l) if jerk.is_none() || l.duration() <= 1.01 * law.duration() => law = l,
                    Ok(l) => {
                        tracing::debug!(
                            finer_s = l.duration(),
                            kept_s = law.duration(),
                            "the jerk-bounded law on the refined grid is much slower: the last law is kept"
                        );
                        break;
                    }
                    Err(e) => {
                        tracing::debug!(error = ?e, "the law on the refined grid failed: the last law is kept");
                        break;
                    }
                }
            }
            (law, 0.0)
        }
    };
    let t0 = reported_times(tr, &law, rows);
    let states: Vec<JointState> = t0.iter().map(|&t| topp::state_at(tr, &law, t)).collect();
    // The exact λ of the reported samples: any s(t) time-scales as T = T_dyn / λ² + G. With plain
    // boxes, also that of the motion between them.
    let lambda = match limits {
        Limits::Box(b) => b.exact_lambda(&states).max(lambda_inside),
        Limits::Hydraulic { hyd, tip, .. } => {
            let samples = t0
                .iter()
                .zip(&states)
                .map(|(&t, s)| {
                    let ((t_dyn, t_grav), (base_dyn, base_stat)) = chain.split_with_base(&s.pos, &s.vel, &s.acc);
                    PreparedSample {
                        seg: 0,
                        tau: t,
                        state: *s,
                        t_dyn,
                        t_grav,
                        jacobians: [hyd.boom.jacobian(s.pos[1]), hyd.stick.jacobian(s.pos[2])],
                        base_dyn,
                        base_stat,
                    }
                })
                .collect();
            let prepared = Prepared { samples };
            // The tip-over margin scales the same way (u² · inertial + weights): its closed-form
            // speed limit caps the exact λ, as in the search.
            let u_tip = match tip {
                Some((st, min)) => TipPrepared::from_prepared(st, &chain.gravity, &prepared)
                    .speed_limit(st, *min)
                    .ok()?,
                None => f64::INFINITY,
            };
            let ok = |lam: f64| {
                prepared
                    .samples
                    .iter()
                    .all(|s| hyd.solve_margin(&s.demand(hyd, 1.0 / lam), None).value <= 0.0)
                    && 1.0 / lam <= u_tip
            };
            match prepared
                .exact_lambda_with(
                    hyd,
                    LambdaOptions {
                        u_cap: u_tip,
                        ..LambdaOptions::default()
                    },
                )
                .found()
            {
                Some(l) => l,
                // The exact search gave up (it re-checks at most 8 passes): bisect on λ instead,
                // between a speed found feasible at every sample and one that is not.
                None => {
                    tracing::debug!("the exact λ search gave up on the reported samples: λ is bisected instead");
                    let mut hi = 1.0;
                    while !ok(hi) && hi < 64.0 {
                        hi *= 1.25;
                    }
                    if !ok(hi) {
                        return None;
                    }
                    let mut lo = hi / 1.25;
                    for _ in 0..40 {
                        let mid = 0.5 * (lo + hi);
                        if ok(mid) { hi = mid } else { lo = mid }
                    }
                    hi
                }
            }
        }
    };
    // Faster than the law (λ < 1) would raise the jerk as 1/λ³: the bound caps it (to 1e-6 inside,
    // for the jerk between the points `jerk_ratio` evaluates).
    let lambda = match jerk {
        Some(b) => lambda.max((topp::jerk_ratio(tr, &law, b) / (1.0 - 1e-6)).cbrt()),
        None => lambda,
    };
    if !(lambda > 0.0 && lambda.is_finite()) {
        return None;
    }
    let law = law.scaled(lambda);
    Some((law, t0.iter().map(|t| t * lambda).collect()))
}

/// The plain-box law of (T3)–(T7) (TOPP-RA's problem), with the least λ of eq. (3.6) that keeps
/// its motion within the boxes everywhere ([`topp::box_lambdas`]). It starts from TOPP-RA's
/// uniform grid of `n` intervals with the spline's knots added (θ''' jumps there, and the joint
/// accelerations bend sharply with it). The first-order scheme of (T4) holds the boxes at the
/// ends of each interval only: inside, θ̈ = θ' s̈ + θ'' ṡ² of (T1) bends with θ'' and θ''', most
/// where ṡ² changes fastest, near the rest-to-rest ends. Where an interval's motion leaves the
/// boxes by more than BOX_EXCESS, it is split in BOX_SPLIT and the law
/// recomputed, at most BOX_REFINE_ROUNDS times: the time scaling by that λ then costs next to
/// nothing, where one uniform scaling for the worst interval slows the whole motion. `None` when
/// the parameterization fails.
fn box_law(tr: &Trajectory, b: &BoxLimits, n: usize, cancel: &AtomicBool) -> Option<(TimeLaw, f64)> {
    let on = |grid: &[f64]| {
        topp::parameterize(
            tr,
            &Limits::Box(*b),
            &TimingOptions {
                grid: Grid::Points(grid),
                jerk: None,
                cancel: Some(cancel),
            },
        )
    };
    let mut law = on(&topp::with_knots(&topp::uniform_grid(tr.duration(), n), tr)).ok()?;
    let mut lambdas = topp::box_lambdas(tr, &law, b)?;
    for _ in 0..BOX_REFINE_ROUNDS {
        if lambdas.iter().all(|l| *l <= 1.0 + BOX_EXCESS) {
            break;
        }
        let parts: Vec<usize> = lambdas
            .iter()
            .map(|l| if *l > 1.0 + BOX_EXCESS { BOX_SPLIT } else { 1 })
            .collect();
        match on(&subdivided(law.grid(), &parts)) {
            Ok(l) => law = l,
            Err(e) => {
                tracing::debug!(error = ?e, "the plain-box law on the refined grid failed: the last law is kept");
                break;
            }
        }
        lambdas = topp::box_lambdas(tr, &law, b)?;
    }
    Some((law, lambdas.into_iter().fold(0.0, f64::max)))
}

/// `grid` with its interval k split in `parts[k]` equal parts.
fn subdivided(grid: &[f64], parts: &[usize]) -> Vec<f64> {
    let mut finer = Vec::with_capacity(grid.len() + parts.iter().sum::<usize>());
    for (w, &p) in grid.windows(2).zip(parts) {
        finer.extend((0..p).map(|j| w[0] + (w[1] - w[0]) * j as f64 / p as f64));
    }
    finer.extend(grid.last());
    finer
}

/// The reported samples of `law` at `times`, evaluated as the export shows them, with the law
/// slowed by a few parts in 10⁹ when rounding leaves one of them a hair past a limit: the exact
/// λ puts an active sample on its limit to the last bit, and the scaled law's states (computed
/// anew, not as the λ search's u-scaled ones) differ from those in the last bits. `None` when
/// 1e-3 of slowing does not suffice (a real infeasibility, not rounding). With plain boxes
/// (`circuit` false) the circuit is not what limits the motion and the samples are as evaluated.
fn feasible_samples(
    machine: &Machine,
    chain: &Chain,
    tr: &Trajectory,
    mut law: TimeLaw,
    mut times: Vec<f64>,
    circuit: bool,
) -> Option<(TimeLaw, Vec<Sample>)> {
    let mut slow = 1e-9;
    loop {
        let samples: Vec<Sample> = times
            .iter()
            .map(|&t| evaluate_state(machine, chain, t, topp::state_at(tr, &law, t)))
            .collect();
        if !circuit
            || samples
                .iter()
                .all(|s| s.hydraulics.k >= 1.0 && s.hydraulics.within_relief)
        {
            return Some((law, samples));
        }
        if slow > 1e-3 {
            return None;
        }
        law = law.scaled(1.0 + slow);
        times.iter_mut().for_each(|t| *t *= 1.0 + slow);
        slow *= 10.0;
    }
}
