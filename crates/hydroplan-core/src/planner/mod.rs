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
//!
//! One path is planned in four stages, as a trajectory generator opens by validating its input:
//! validate (the request against the loaded machine, in [`request`]), search (h_i, in
//! [`search`]), time (the reported law, in [`timing`]) and check (the motion against the cell
//! and the fences, in [`plan`](mod@plan)).

pub mod converter;
pub mod plan;
pub mod request;
pub mod search;
pub mod studies;
pub mod timing;
pub mod tolerance;

use std::time::Instant;

use crate::error::Result;
use crate::machine::Machine;

use plan::check_motion;
use request::{PlanInput, validate_input};
use search::{Found, find_intervals};
use timing::{Timed, time_motion};

pub use crate::path::Knots;
pub(crate) use plan::collision_error;
pub use plan::{
    HistoryPoint, Plan, RunSummary, Sample, evaluate, evaluate_state, input_voltages, sample_at, valve_voltages,
};
pub use request::{
    DEFAULT_RESERVE, Intervals, JerkLimit, LambdaMethod, PlanOptions, PlanRequest, Progress, ProgressEvent, Search,
    Timing, ValidPath, validate,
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
/// ([`Error::Collision`](crate::error::Error::Collision) names the link, the obstacle, the time
/// and the nearest knot; [`Error::FenceCrossed`](crate::error::Error::FenceCrossed) the fence of
/// its `[fences]`, as an obstacle).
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

impl<'a> Start<'a> {
    /// The given intervals, where no search runs.
    fn given(self) -> Option<&'a [f64]> {
        match self {
            Start::Fixed(h) => Some(h),
            _ => None,
        }
    }
}

/// Where the search starts for a request's [`Intervals`]: a warm start of the wrong count or
/// not positive starts at V0, and says so.
fn start_of(req: &PlanRequest) -> Start<'_> {
    match &req.intervals {
        Intervals::Search => Start::LowerBound,
        Intervals::Warm(warm) => {
            if warm.len() + 1 != req.knots.len() {
                tracing::info!(
                    count = warm.len(),
                    knots = req.knots.len(),
                    "the warm start has not one interval per pair of consecutive knots: the search starts at V0"
                );
                Start::LowerBound
            } else if !warm.iter().all(|h| *h > 0.0 && h.is_finite()) {
                tracing::info!("the warm start has an interval that is not a positive number: the search starts at V0");
                Start::LowerBound
            } else {
                Start::Warm(warm)
            }
        }
        Intervals::Given(h) => Start::Fixed(h),
    }
}

/// The pipeline on one path, as the four stages: validate the request, search h_i (or take them),
/// time the best spline, check the whole motion against the cell.
fn plan_path(machine: &Machine, req: &PlanRequest, start: Start, progress: &Progress) -> Result<Plan> {
    let started = Instant::now();
    let machine = &*req.options.circuit(machine);
    tracing::debug!(
        braking = req.options.braking.name(),
        reserve = req.options.reserve,
        crossover = machine.hydraulics.crossover_on(),
        "planning on the circuit the options ask"
    );
    let input = validate_input(machine, req, start.given())?;
    let found = find_intervals(&input, start, progress)?;
    let mut timed = time_motion(&input, &found.searched, progress)?;
    check_motion(&input, &mut timed)?;
    Ok(planned(input, found, timed, started))
}

/// The plan the stages made, timed from `started`.
fn planned(input: PlanInput, found: Found, timed: Timed, started: Instant) -> Plan {
    let (opts, hyd, path) = (input.req.options, &input.machine.hydraulics, input.path);
    Plan {
        taught_knots_xyz: path.xyz.clone(),
        knots_xyz: path.xyz,
        knots_joint: path.joints,
        payload_kg: input.req.payload_kg,
        trajectory: timed.trajectory,
        v0_lower_bound: found.v0_lower,
        lambda_v0: found.lambda_v0,
        start_time_s: found.searched.start_time_s,
        one_shot_start_time_s: found.one_shot_start_time_s,
        pump_power_kw: hyd.pump.power() / 1e3,
        valve_input: hyd.valve_input,
        runs: found.searched.runs,
        history: found.searched.history,
        lambda_method: opts.lambda,
        planning_ms: started.elapsed().as_secs_f64() * 1e3,
        options: opts,
        timing: opts.timing,
        search: opts.search,
        constant_scaling_time_s: timed.constant_time,
        grid: opts.grid,
        law: timed.law,
        knot_times: timed.knot_times,
        samples: timed.samples,
    }
}
