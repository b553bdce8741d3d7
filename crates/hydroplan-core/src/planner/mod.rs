//! The planner (Sec. 3.2.2, 3.3, Ch. 4): Cartesian knots → inverse kinematics → joint splines over
//! h_i → dynamics → hydraulics → feasible solution converter λ → downhill simplex over h_i.
//!
//! Ours on top: the motion reported is the time-optimal parameterization s(t) of the best spline
//! under the same limits ([`crate::topp`]), never slower than its constant scaling; the work cell
//! and the tip-over margin are constraints of every candidate; knots may move within a tolerance.
//!
//! [`PlanRequest`] → [`validate`] → [`plan()`] → [`Plan`], a value that answers queries. The parts:
//! [`request`] (what to plan), [`converter`] (λ, Sec. 3.3), [`search`] (the simplex over h_i),
//! [`timing`] (the reported timing), [`tolerance`] (moving knots), [`studies`] (the thesis's
//! tables and studies) and [`plan`](mod@plan) (the result).

pub mod converter;
pub mod plan;
pub mod request;
pub mod search;
pub mod studies;
pub mod timing;
pub mod tolerance;

use std::cell::RefCell;
use std::time::Instant;

use crate::collision::{Cell, Contact};
use crate::error::{Error, Result};
use crate::fences::{Fences, crossing_error, knot_error};
use crate::machine::Machine;
use crate::scaling;
use crate::spline::{JointState, Trajectory};
use crate::topp::{self, Limits, TimeLaw};

use converter::{ACTUATORS, Converter, Reject, reject_error};
use search::{Searched, search_intervals};
use timing::{feasible_samples, optimal_law};

pub use crate::path::Knots;
pub(crate) use plan::measure_clearance;
pub use plan::{
    HistoryPoint, Plan, RunSummary, Sample, evaluate, evaluate_state, input_voltages, sample_at, valve_voltages,
};
pub use request::{
    Intervals, JerkLimit, LambdaMethod, PlanOptions, PlanRequest, Progress, ProgressEvent, Search, Timing, ValidPath,
    validate,
};
pub use search::{EXTRA_RESTARTS, RESTART_GAIN, v_max, v0_lower_bound};
pub use studies::{
    CrossoverStudyRow, KnotStudyRow, PATH_ERROR_SAMPLES, PathErrorRow, PayloadStart, PayloadStudyRow,
    STUDY_PAYLOADS_KG, crossover_study, grapple_path, resample_knots, study_knots, study_path_error, study_payload,
};
pub use tolerance::{FREEING_EVALUATIONS, TOLERANCE_EVALUATIONS};

/// Plans the minimum-time motion the request describes (Fig. 3.28, Ch. 4): validates it, finds
/// the intervals h_i as `req.intervals` says (searched from V0, from a warm start, or given),
/// moves the knots within `req.knot_tolerance_m` where that is not zero (out of a collision
/// first, where the taught path's motion collides), times the best spline
/// as `options.timing` says, and checks the whole motion against `req.scene`
/// ([`Error::Collision`] names the link, the obstacle, the time and the nearest knot;
/// [`Error::FenceCrossed`] the fence of its `[fences]`, as an obstacle).
pub fn plan(machine: &Machine, req: &PlanRequest, progress: &Progress) -> Result<Plan> {
    if req.knot_tolerance_m.iter().any(|r| *r > 0.0) {
        return tolerance::plan_within_tolerance(machine, req, progress);
    }
    plan_path(machine, req, start_of(req), progress)
}

/// Where the search over h_i starts, or the intervals that replace it.
#[derive(Debug, Clone, Copy)]
enum Start<'a> {
    /// V0 = λ V0′, the thesis's first feasible vertex (eq. 3.48).
    LowerBound,
    /// These intervals, made feasible by λ first.
    Warm(&'a [f64]),
    /// No search: plan this spline.
    Fixed(&'a [f64]),
}

/// Where the search starts for a request's [`Intervals`]: a warm start of the wrong count or
/// not positive starts at V0.
fn start_of(req: &PlanRequest) -> Start<'_> {
    match &req.intervals {
        Intervals::Search => Start::LowerBound,
        Intervals::Warm(warm) => {
            let ok = warm.len() + 1 == req.knots.len() && warm.iter().all(|h| *h > 0.0 && h.is_finite());
            if ok { Start::Warm(warm) } else { Start::LowerBound }
        }
        Intervals::Given(h) => Start::Fixed(h),
    }
}

/// The pipeline on one path: validate, search h_i (or take them), time the best spline, check the
/// whole motion against the cell.
fn plan_path(machine: &Machine, req: &PlanRequest, start: Start, progress: &Progress) -> Result<Plan> {
    let intervals = match start {
        Start::Fixed(h) => Some(h),
        _ => None,
    };
    let started = Instant::now();
    let machine = &*machine.for_crossover(req.options.crossover);
    let path = validate(machine, req)?;
    let opts = req.options;
    let cell = Cell::new(&req.scene)?;
    let fences = Fences::new(machine, &req.scene)?;
    let chain = machine.chain_with_payload(req.payload_kg);
    let hyd = &machine.hydraulics;
    let joints = &path.joints;
    if let Some(h) = intervals {
        if h.len() + 1 != joints.len() {
            return Err(Error::BadIntervals {
                count: h.len(),
                expected: joints.len() - 1,
                reason: "one interval per pair of consecutive knots",
            });
        }
        if let Some(v) = h.iter().find(|v| !(**v > 0.0 && v.is_finite())) {
            return Err(Error::BadIntervals {
                count: h.len(),
                expected: joints.len() - 1,
                reason: if v.is_nan() {
                    "an interval is NaN"
                } else {
                    "every interval must be a positive number of seconds"
                },
            });
        }
    }
    // No knot beyond a fence: said before anything is planned.
    if let Some(e) = joints
        .iter()
        .enumerate()
        .find_map(|(k, q)| knot_error(&fences, machine, k, q))
    {
        return Err(e);
    }
    // Holding the payload at the knots themselves must be possible at all.
    if opts.box_limits.is_none() {
        for (k, q) in joints.iter().enumerate() {
            let g = chain.inverse_dynamics(q, &[0.0; 3], &[0.0; 3], 1.0);
            if let Some(v) = hyd.hold_violation(&hyd.demands(q, &[0.0; 3], &g)) {
                return Err(Error::PayloadTooHeavy {
                    knot: k,
                    actuator: ACTUATORS[v.actuator],
                    pressure_mpa: v.pressure / 1e6,
                    relief_mpa: v.relief / 1e6,
                });
            }
            // The machine must stand at every knot with the payload held still (Sec. 5.2).
            if let Some(min) = opts.min_tip_margin {
                let margin = machine.stability.margin_at(
                    &chain,
                    &JointState {
                        pos: *q,
                        ..JointState::default()
                    },
                );
                if !(margin >= min) {
                    return Err(Error::TipOver {
                        knot: k,
                        margin,
                        min_margin: min,
                    });
                }
            }
        }
    }
    // The tip-over constraint is the machine's; plain boxes replace the machine by joint limits.
    let min_tip_margin = if opts.box_limits.is_some() {
        None
    } else {
        opts.min_tip_margin
    };
    let (search_hints, fine_hints) = (
        RefCell::new(scaling::LambdaHints::default()),
        RefCell::new(scaling::LambdaHints::default()),
    );
    let search = Converter {
        machine,
        chain: &chain,
        joints,
        per_segment: opts.samples_per_segment,
        method: opts.lambda,
        boxes: opts.box_limits,
        min_tip_margin,
        hints: &search_hints,
    };
    // Output grid: a multiple of the search grid, so the search's samples are among the reported.
    let segs = joints.len() - 1;
    let mult = opts.output_samples.div_ceil(segs * opts.samples_per_segment).max(1);
    let fine = Converter {
        per_segment: opts.samples_per_segment * mult,
        hints: &fine_hints,
        ..search
    };

    // V0' (3.48) and the first feasible vertex V0 = λ V0'.
    // With the intervals given, V0 is only reported: its spline (another shape through the same
    // knots) may leave a joint's range where the given one does not, and is then reported as NaN.
    let v0_lower = v0_lower_bound(machine, joints);
    let lambda_v0 = match search.lambda(&v0_lower) {
        Ok((l, _)) => l,
        Err(r) if intervals.is_some() => {
            tracing::debug!(reason = ?r, "V0' has no feasible scaling; the given intervals are planned without it");
            f64::NAN
        }
        Err(r) => return Err(reject_error(r, &search, &v0_lower)),
    };
    let v0: Vec<f64> = v0_lower.iter().map(|h| h * lambda_v0).collect();
    // The same vertex under the thesis's converter, made as a one-shot plan makes it (its own
    // hints, so the search's are untouched).
    let one_shot_start_time_s = {
        let hints = (
            RefCell::new(scaling::LambdaHints::default()),
            RefCell::new(scaling::LambdaHints::default()),
        );
        let coarse = Converter {
            method: LambdaMethod::OneShot,
            hints: &hints.0,
            ..search
        };
        let fine = Converter {
            method: LambdaMethod::OneShot,
            hints: &hints.1,
            ..fine
        };
        let at = |l: f64| -> std::result::Result<f64, Reject> {
            let v: Vec<f64> = v0_lower.iter().map(|h| h * l).collect();
            let scale = if opts.box_limits.is_some() {
                fine.lambda(&v)?.0
            } else {
                fine.one_shot_tip_lambda(&v)?
            };
            Ok(scale * v.iter().sum::<f64>())
        };
        coarse.lambda(&v0_lower).and_then(|(l, _)| at(l)).unwrap_or(f64::NAN)
    };
    // λ on the fine grid (for the one-shot method, whose result is reported as it is, only what
    // the tip-over constraint needs there, else 1) and the motion time it gives: every reported
    // time is measured there.
    // The exact λ on the pumps' limits is taken a part in 10¹² slower: it puts a sample on its
    // limit to the last bit for the λ-scaled states, and the reported samples, recomputed from
    // the scaled spline, differ from those in the last bits (k could read 1 − 1e-15 there).
    let fine_scale = |h: &[f64]| -> std::result::Result<(f64, f64), Reject> {
        let l = match (opts.lambda, opts.box_limits) {
            (_, Some(_)) => fine.lambda(h)?.0,
            (LambdaMethod::Exact, None) => fine.lambda(h)?.0 * (1.0 + 1e-12),
            (LambdaMethod::OneShot, None) => fine.one_shot_tip_lambda(h)?,
        };
        Ok((l, l * h.iter().sum::<f64>()))
    };
    let searched = match intervals {
        Some(h) => {
            let (l, t) = fine_scale(h).map_err(|r| reject_error(r, &fine, h))?;
            Searched {
                best: h.to_vec(),
                best_lambda: l,
                start_time_s: t,
                runs: Vec::new(),
                history: Vec::new(),
            }
        }
        None => {
            // A warm start that has a feasible scaling replaces V0; otherwise the search starts at V0.
            let warm = match start {
                Start::Warm(h) => search
                    .lambda(h)
                    .ok()
                    .map(|(l, _)| h.iter().map(|v| v * l).collect::<Vec<f64>>()),
                _ => None,
            };
            let from = warm.as_deref().and_then(|w| fine_scale(w).ok().map(|s| (w, s)));
            match from {
                Some((w, s)) => search_intervals(&search, &fine_scale, w, s, &opts, progress)?,
                None => {
                    let s = fine_scale(&v0).map_err(|r| reject_error(r, &fine, &v0))?;
                    search_intervals(&search, &fine_scale, &v0, s, &opts, progress)?
                }
            }
        }
    };

    // A cancel that came after the search ends the plan here, before the timing and the fine evaluation.
    if progress.cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    // The best spline at its constant scaling, exactly feasible on the fine grid.
    let h_final: Vec<f64> = searched.best.iter().map(|h| h * searched.best_lambda).collect();
    let trajectory = Trajectory::new(joints, &h_final);
    let constant_time = trajectory.duration();
    let limits = match opts.box_limits {
        Some(b) => Limits::Box(b),
        None => Limits::Hydraulic {
            hyd,
            chain: &chain,
            tip: min_tip_margin.map(|m| (&machine.stability, m)),
        },
    };
    let constant = || {
        (
            TimeLaw::identity(constant_time),
            evaluate(machine, &trajectory, req.payload_kg, fine.per_segment),
        )
    };
    let (law, samples) = match opts.timing {
        Timing::Constant => constant(),
        Timing::Optimal => {
            // Plain boxes are the robotics planners' second-order problem: no continuity bound.
            let jerk = match opts.jerk_limit {
                _ if opts.box_limits.is_some() => None,
                JerkLimit::Off => None,
                JerkLimit::Value(v) => Some([v; 3]),
                JerkLimit::Machine => Some(machine.joint_jerk_limit),
            };
            let found = optimal_law(&chain, &trajectory, &limits, &opts, jerk, progress.cancel);
            // A cancel during the timing ends the plan here too (the timing stopped short).
            if progress.cancel.load(std::sync::atomic::Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            match found {
                Some((law, times)) if law.duration() <= constant_time => {
                    match feasible_samples(machine, &chain, &trajectory, law, times, opts.box_limits.is_none()) {
                        Some((law, samples)) if law.duration() <= constant_time => (law, samples),
                        Some((law, _)) => {
                            tracing::info!(
                                optimal_s = law.duration(),
                                constant_s = constant_time,
                                "the optimal timing, made feasible at every reported sample, is no faster than \
                                 the constant scaling: the constant scaling is reported"
                            );
                            constant()
                        }
                        None => {
                            tracing::info!(
                                "the optimal timing leaves the limits at a reported sample beyond rounding: \
                                 the constant scaling is reported"
                            );
                            constant()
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
                    constant()
                }
                None => {
                    tracing::info!(
                        jerk_bound = jerk.is_some(),
                        "the time-optimal parameterization failed on this spline: the constant scaling is reported"
                    );
                    constant()
                }
            }
        }
    };
    let knot_times: Vec<f64> = trajectory.knot_times().iter().map(|&s| law.time_at(s)).collect();
    // The whole motion against the work cell: the clearance of every reported sample, and no
    // contact between them (`collision/swept.rs` bounds the sweep).
    let mut samples = samples;
    let measured = measure_clearance(machine, &cell, &mut samples);
    if let Some(hit) =
        machine
            .geometry
            .check_measured_motion(&machine.chain, &cell, opts.clearance_margin_m, &measured, &|t| {
                topp::state_at(&trajectory, &law, t)
            })
    {
        return Err(collision_error(hit, &knot_times, opts.clearance_margin_m));
    }
    // And against the preset's fences, as against an obstacle.
    if !fences.is_empty() {
        let states: Vec<(f64, JointState)> = measured.iter().map(|&(t, s, _)| (t, s)).collect();
        if let Some(c) = fences.check_motion(machine, &states, &|t| topp::state_at(&trajectory, &law, t)) {
            return Err(crossing_error(c, &knot_times));
        }
    }
    Ok(Plan {
        taught_knots_xyz: path.xyz.clone(),
        knots_xyz: path.xyz,
        knots_joint: path.joints.clone(),
        payload_kg: req.payload_kg,
        trajectory,
        v0_lower_bound: v0_lower,
        lambda_v0,
        start_time_s: searched.start_time_s,
        one_shot_start_time_s,
        pump_power_kw: hyd.pump.power() / 1e3,
        valve_input: hyd.valve_input,
        runs: searched.runs,
        history: searched.history,
        lambda_method: opts.lambda,
        planning_ms: started.elapsed().as_secs_f64() * 1e3,
        options: opts,
        timing: opts.timing,
        search: opts.search,
        constant_scaling_time_s: constant_time,
        grid: opts.grid,
        law,
        knot_times,
        samples,
    })
}
/// The error of a contact at time `hit.t` of a motion whose knots are passed at `knot_times`.
pub(crate) fn collision_error(hit: Contact, knot_times: &[f64], margin_m: f64) -> Error {
    let knot = knot_times
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - hit.t).abs().total_cmp(&(b.1 - hit.t).abs()))
        .map_or(0, |(k, _)| k);
    Error::Collision {
        link: hit.clearance.link,
        obstacle: hit.clearance.obstacle,
        t_s: hit.t,
        knot,
        clearance_m: hit.clearance.distance_m,
        margin_m,
    }
}
