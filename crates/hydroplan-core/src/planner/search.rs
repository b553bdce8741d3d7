//! The search over the intervals h_i (Sec. 3.3, App. C): the first feasible vertex from the lower
//! bound V0′ of eq. (3.48), the thesis's downhill simplex runs from it, and (ours, the default
//! search) restarts at the best point while the last run still gained enough.

use std::cell::RefCell;
use std::sync::atomic::Ordering;

use crate::actuator::Cylinder;
use crate::error::{Error, Result};
use crate::kinematics::Joints;
use crate::machine::Machine;
use crate::scaling::LambdaHints;
use crate::simplex::{self, SimplexOptions, Stop};

use super::converter::{Converter, Reject, reject_error};
use super::request::PlanInput;
use super::{HistoryPoint, LambdaMethod, PlanOptions, Progress, ProgressEvent, RunSummary, Search, Start};

/// Restarts the default search may add after the thesis's runs.
pub const EXTRA_RESTARTS: usize = 6;
/// Share of the motion time the last run must have gained for the default search to restart
/// again: a restart after a smaller gain rarely finds more, at the cost of a whole run.
pub const RESTART_GAIN: f64 = 0.01;

/// Highest joint velocities v_max of eq. (3.49) with Ẋ_max = Q_max / A_i (3.50), rad/s;
/// min J over each joint's range; swing from Q = D_m n θ̇ (2.18, 2.21).
pub fn v_max(machine: &Machine) -> Joints {
    let h = &machine.hydraulics;
    let q_max = h.pump.max_flow();
    let swing = q_max / (h.swing.displacement * h.swing.gear_ratio);
    let cyl = |c: &Cylinder, j: usize| {
        let lim = machine.kinematics.range(j);
        let min_j = (0..=1000)
            .map(|i| c.jacobian(lim.min + (lim.max - lim.min) * i as f64 / 1000.0).abs())
            .fold(f64::INFINITY, f64::min);
        q_max / c.area_cap / min_j
    };
    [swing, cyl(&h.boom, 1), cyl(&h.stick, 2)]
}

/// Lower bound of the intervals, eq. (3.48): h_i ≥ max_j |θ_j,i+1 − θ_j,i| / v_max,j.
pub fn v0_lower_bound(machine: &Machine, joints: &[Joints]) -> Vec<f64> {
    let v = v_max(machine);
    joints
        .windows(2)
        .map(|w| (0..3).map(|j| (w[1][j] - w[0][j]).abs() / v[j]).fold(0.0, f64::max))
        .collect()
}

/// Result of the search over h_i: the best intervals (before the fine-grid λ) and its record.
pub(super) struct Searched {
    pub(super) best: Vec<f64>,
    pub(super) best_lambda: f64,
    pub(super) start_time_s: f64,
    pub(super) runs: Vec<RunSummary>,
    pub(super) history: Vec<HistoryPoint>,
}

/// What the search stage found: the lower bound V0′ (eq. 3.48), the λ that made it V0 (Table 4.3),
/// V0's time under the thesis's one-shot converter, and the search's result.
pub(super) struct Found {
    pub(super) v0_lower: Vec<f64>,
    pub(super) lambda_v0: f64,
    pub(super) one_shot_start_time_s: f64,
    pub(super) searched: Searched,
}

/// Stage 2, search (Sec. 3.3, Fig. 3.28): the first feasible vertex V0 = λ V0′ (eq. 3.48), then
/// the simplex over h_i from V0 or from a warm start; given intervals are only scaled by λ.
pub(super) fn find_intervals(input: &PlanInput, start: Start, progress: &Progress) -> Result<Found> {
    let machine = input.machine;
    let opts = input.req.options;
    let joints = &input.path.joints[..];
    let intervals = start.given();
    let (search_hints, fine_hints) = fresh_hints();
    let search = Converter {
        machine,
        chain: &input.chain,
        joints,
        per_segment: opts.samples_per_segment,
        method: opts.lambda,
        boxes: opts.box_limits,
        min_tip_margin: input.min_tip_margin,
        hints: &search_hints,
    };
    let fine = Converter {
        per_segment: input.output_per_segment(),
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
    let one_shot_start_time_s = one_shot_start_time(&search, &fine, &v0_lower);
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
    let warm = match start {
        Start::Warm(h) => warm_start(&search, &fine, &fine_scale, h),
        _ => None,
    };
    let searched = match (intervals, warm) {
        (Some(h), _) => {
            let (l, t) = fine_scale(h).map_err(|r| reject_error(r, &fine, h))?;
            Searched {
                best: h.to_vec(),
                best_lambda: l,
                start_time_s: t,
                runs: Vec::new(),
                history: Vec::new(),
            }
        }
        (None, Some((w, s))) => search_intervals(&search, &fine_scale, &w, s, &opts, progress)?,
        (None, None) => {
            let s = fine_scale(&v0).map_err(|r| reject_error(r, &fine, &v0))?;
            search_intervals(&search, &fine_scale, &v0, s, &opts, progress)?
        }
    };
    // A cancel that came after the search ends the plan here, before the timing and the fine evaluation.
    if progress.cancel.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    Ok(Found {
        v0_lower,
        lambda_v0,
        one_shot_start_time_s,
        searched,
    })
}

/// Empty spool guesses for a search-grid and a fine-grid converter.
fn fresh_hints() -> (RefCell<LambdaHints>, RefCell<LambdaHints>) {
    (
        RefCell::new(LambdaHints::default()),
        RefCell::new(LambdaHints::default()),
    )
}

/// The vertex V0 under the thesis's one-shot converter (Fig. 3.26), made as a one-shot plan makes
/// it (its own hints, so the search's are untouched): its motion time on the fine grid, NaN
/// where V0′ has no feasible scaling.
fn one_shot_start_time(search: &Converter, fine: &Converter, v0_lower: &[f64]) -> f64 {
    let hints = fresh_hints();
    let coarse = Converter {
        method: LambdaMethod::OneShot,
        hints: &hints.0,
        ..*search
    };
    let fine = Converter {
        method: LambdaMethod::OneShot,
        hints: &hints.1,
        ..*fine
    };
    let at = |l: f64| -> std::result::Result<f64, Reject> {
        let v: Vec<f64> = v0_lower.iter().map(|h| h * l).collect();
        let scale = if fine.boxes.is_some() {
            fine.lambda(&v)?.0
        } else {
            fine.one_shot_tip_lambda(&v)?
        };
        Ok(scale * v.iter().sum::<f64>())
    };
    coarse.lambda(v0_lower).and_then(|(l, _)| at(l)).unwrap_or(f64::NAN)
}

/// A warm start h made feasible by λ, with its fine-grid λ and time, where both scalings exist;
/// otherwise the search starts at V0, and says why.
fn warm_start(
    search: &Converter,
    fine: &Converter,
    fine_scale: &FineScale,
    h: &[f64],
) -> Option<(Vec<f64>, (f64, f64))> {
    let l = match search.lambda(h) {
        Ok((l, _)) => l,
        Err(r) => {
            tracing::info!(
                reason = %reject_error(r, search, h),
                "the warm start has no feasible scaling: the search starts at V0"
            );
            return None;
        }
    };
    let w: Vec<f64> = h.iter().map(|v| v * l).collect();
    match fine_scale(&w) {
        Ok(s) => Some((w, s)),
        Err(r) => {
            tracing::info!(
                reason = %reject_error(r, fine, &w),
                "the warm start has no feasible scaling on the reported grid: the search starts at V0"
            );
            None
        }
    }
}

/// λ on the fine grid and the motion time it gives, for intervals h.
pub(super) type FineScale<'a> = dyn Fn(&[f64]) -> std::result::Result<(f64, f64), Reject> + 'a;

/// The search over h_i from V0 (Sec. 3.3): the thesis's simplex runs, and for the default search
/// restarts at the best point while they still improve by [`RESTART_GAIN`] of the time.
pub(super) fn search_intervals(
    search: &Converter,
    fine_scale: &FineScale,
    v0: &[f64],
    (mut best_lambda, start_time_s): (f64, f64),
    opts: &PlanOptions,
    progress: &Progress,
) -> Result<Searched> {
    let dim = v0.len();
    let sopts = SimplexOptions {
        eps1: opts.eps1,
        eps2: opts.eps2,
        max_evaluations: opts.max_evaluations.max(dim + 3),
        ..SimplexOptions::default()
    };
    let max_runs = match opts.search {
        Search::Simplex => opts.runs,
        Search::Default => opts.runs + EXTRA_RESTARTS,
    };
    let budget = sopts.max_evaluations * max_runs;
    let mut runs = Vec::new();
    let mut history = Vec::new();
    let mut total_evals = 0usize;
    let mut best = v0.to_vec();
    let mut best_time = start_time_s;
    for run in 1..=max_runs {
        let start = simplex::initial_simplex(&best, opts.mu);
        let base = total_evals;
        let mut hist_run = Vec::new();
        let result = simplex::minimize_with_cutoff(
            |h, cutoff| search.vertex(h, cutoff),
            &start,
            &sopts,
            progress.cancel,
            |s| {
                hist_run.push(HistoryPoint {
                    run,
                    evaluation: base + s.evaluations,
                    best_time_s: s.best,
                    distance: s.distance,
                    decrease: s.decrease,
                });
                (progress.on_event)(&ProgressEvent {
                    run,
                    evaluations: base + s.evaluations,
                    max_evaluations: budget,
                    best_time_s: s.best,
                });
            },
        );
        if result.stop == Stop::Cancelled {
            return Err(Error::Cancelled);
        }
        total_evals += result.evaluations;
        history.extend(hist_run);
        // Runs are compared on the fine grid.
        let start_time = best_time;
        if result.best.value.is_finite()
            && let Ok((l, t)) = fine_scale(&result.best.point)
            && t <= best_time
        {
            (best, best_lambda, best_time) = (result.best.point.clone(), l, t);
        }
        runs.push(RunSummary {
            start_time_s: start_time,
            final_time_s: best_time,
            evaluations: result.evaluations,
            converged: result.stop == Stop::Converged,
        });
        // The default search goes on after the thesis's runs only while a restart still helps.
        if opts.search == Search::Default
            && run >= opts.runs
            && start_time - best_time < opts.eps2.max(RESTART_GAIN * best_time)
        {
            break;
        }
    }
    Ok(Searched {
        best,
        best_lambda,
        start_time_s,
        runs,
        history,
    })
}
