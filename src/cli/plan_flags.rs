//! The flags every planning command reads (`plan`, `figure`, `route`, `simulate`, `study …`), the
//! plan options they set, and the machine and presets they name: the leaf of the CLI, which reads
//! no other command's file.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use hydroplan_core::hydraulics::Braking;
use hydroplan_core::preset::KnotTolerance;
use hydroplan_core::{
    BoxLimits, Intervals, JerkLimit, Knots, LambdaMethod, Machine, Plan, PlanOptions, PlanRequest, Preset, Progress,
    Search, Timing, plan, resample_knots,
};

use super::progress::plan_with_progress;
use crate::load_machine;

#[derive(Debug, Args)]
pub(super) struct Common {
    /// Use the thesis's one-shot λ = 1/min k instead of the exact feasible scaling.
    #[arg(long)]
    one_shot_lambda: bool,
    /// Least tip-over margin every sample keeps (1 = fully stable, 0 = on a tipping line);
    /// default 0.1.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    min_tip_margin: Option<f64>,
    /// Plan without the tip-over stability constraint.
    #[arg(long, conflicts_with = "min_tip_margin")]
    no_tip_constraint: bool,
    /// Cross-over valves (Sec. 2.1) on or off, overriding the machine file's `[crossover] enabled`.
    #[arg(long, value_enum, value_name = "on|off")]
    pub(super) crossover: Option<OnOff>,
    /// How an overrunning load is braked: ports (the outlet orifice holds it, within the port
    /// reliefs and the make-up valves' reach) or free (the thesis's reading: the inlet clamped at
    /// tank pressure, braking unbounded).
    #[arg(long, value_enum, default_value_t = BrakingArg::Ports)]
    pub(super) braking: BrakingArg,
}

/// `--braking` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(super) enum BrakingArg {
    Ports,
    Free,
}

/// `--crossover` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(super) enum OnOff {
    On,
    Off,
}

#[derive(Debug, Args)]
pub(super) struct PlanArgs {
    /// Preset: a file, or a bundled name (`hydroplan presets` lists them).
    pub(super) preset: String,
    /// How far the planner may move each inner knot (m) to shorten the motion and keep it clear
    /// of the work cell; overrides the preset's `knot_tolerance_m`.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    knot_tolerance: Option<f64>,
    /// Payload at the grapple (kg); overrides the preset's.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub(super) payload: Option<f64>,
    /// Re-sample the path to this many knots (equal arc length).
    #[arg(long, value_name = "N")]
    knots: Option<usize>,
    /// Write the plan as JSON here.
    #[arg(long, value_name = "FILE")]
    pub(super) json: Option<PathBuf>,
    /// Write the plan's samples as CSV here.
    #[arg(long, value_name = "FILE")]
    pub(super) csv: Option<PathBuf>,
    /// Timing of the reported motion: optimal (time-optimal along the spline) or constant (λ).
    #[arg(long, value_enum, default_value_t = TimingArg::Optimal)]
    timing: TimingArg,
    /// Search over the intervals: default (restarts while a run gains 1 % of the time) or simplex (the thesis's).
    #[arg(long, value_enum, default_value_t = SearchArg::Default)]
    search: SearchArg,
    /// Plan the spline with these intervals h_i (s), one per pair of knots; skips the search.
    #[arg(long, value_name = "H1,…,Hn", value_delimiter = ',', allow_hyphen_values = true)]
    intervals: Option<Vec<f64>>,
    /// Joint boxes replacing the hydraulic model: velocities (deg/s) : accelerations (deg/s²).
    #[arg(long, value_name = "V1,V2,V3:A1,A2,A3", allow_hyphen_values = true)]
    box_limits: Option<String>,
    /// Grid intervals of the optimal parameterization (at least 10).
    #[arg(long, value_name = "N")]
    grid: Option<usize>,
    /// Joint jerk bound of the optimal timing: none, machine (motion.toml), or deg/s³.
    #[arg(long, value_name = "none|machine|DEG_S3", allow_hyphen_values = true)]
    jerk_limit: Option<String>,
    #[command(flatten)]
    pub(super) reserve: ReserveArg,
    #[command(flatten)]
    common: Common,
}

/// `--reserve`: the share of the pump flow and of each relief's setting a plan leaves to the
/// tracking feedback.
#[derive(Debug, Args, Clone, Copy, Default)]
pub(super) struct ReserveArg {
    /// Fraction held back for the feedback, 0 ≤ f < 0.5: plans use (1 − f) of the pump flow and
    /// of each relief's setting above tank pressure (default: the planner's).
    #[arg(long, value_name = "FRACTION", value_parser = parse_reserve, allow_hyphen_values = true)]
    pub(super) reserve: Option<f64>,
}

impl ReserveArg {
    /// The reserve the flag gives, or the planner's default.
    pub(super) fn or_default(self) -> f64 {
        self.reserve.unwrap_or(hydroplan_core::DEFAULT_RESERVE)
    }
}

/// Parses one reserve fraction, 0 ≤ f < 0.5.
pub(super) fn parse_reserve(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(f) if (0.0..0.5).contains(&f) => Ok(f),
        _ => Err(format!(
            "--reserve needs a fraction of at least 0 and below 0.5 (0.1 holds back a tenth), got {text:?}"
        )),
    }
}

/// `--timing` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TimingArg {
    Optimal,
    Constant,
}

/// `--search` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum SearchArg {
    Default,
    Simplex,
}

/// `--box-limits V1,V2,V3:A1,A2,A3` (deg/s, deg/s²) as rad/s, rad/s².
fn parse_box_limits(text: &str) -> Result<BoxLimits> {
    let usage = "--box-limits needs V1,V2,V3:A1,A2,A3 (three positive velocities in deg/s, a colon, three positive accelerations in deg/s²)";
    let Some((v, a)) = text.split_once(':') else {
        bail!("{usage}, got {text:?}")
    };
    let three = |part: &str| -> Result<[f64; 3]> {
        let vals: Vec<f64> = part
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| anyhow::anyhow!("{usage}, got {text:?}"))?;
        match vals.as_slice() {
            &[x, y, z] if [x, y, z].iter().all(|v| v.is_finite() && *v > 0.0) => Ok([x, y, z].map(f64::to_radians)),
            _ => bail!("{usage}, got {text:?}"),
        }
    };
    Ok(BoxLimits {
        velocity: three(v)?,
        acceleration: three(a)?,
    })
}

/// `--jerk-limit none|machine|DEG_S3`.
fn parse_jerk_limit(text: &str) -> Result<JerkLimit> {
    match text.trim() {
        "none" => Ok(JerkLimit::Off),
        "machine" => Ok(JerkLimit::Machine),
        v => match v.parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => Ok(JerkLimit::Value(x.to_radians())),
            _ => bail!("--jerk-limit needs none, machine or a positive number of deg/s³, got {text:?}"),
        },
    }
}

/// The plan options the `plan` flags set, on top of the common ones.
fn plan_options(a: &PlanArgs) -> Result<PlanOptions> {
    let base = options(&a.common);
    Ok(PlanOptions {
        timing: match a.timing {
            TimingArg::Optimal => Timing::Optimal,
            TimingArg::Constant => Timing::Constant,
        },
        search: match a.search {
            SearchArg::Default => Search::Default,
            SearchArg::Simplex => Search::Simplex,
        },
        box_limits: a.box_limits.as_deref().map(parse_box_limits).transpose()?,
        grid: a.grid.unwrap_or(base.grid),
        reserve: a.reserve.or_default(),
        jerk_limit: a
            .jerk_limit
            .as_deref()
            .map(parse_jerk_limit)
            .transpose()?
            .unwrap_or(base.jerk_limit),
        ..base
    })
}

/// Where the machine and the presets come from: the bundled ones unless overridden.
#[derive(Debug, Clone, Default)]
pub(super) struct Files {
    pub(super) machine: Option<PathBuf>,
    pub(super) presets: Option<PathBuf>,
}

/// The request a command plans: the preset's knots and work cell, at `payload_kg`, with `options`.
pub(super) fn preset_request(preset: &Preset, payload_kg: f64, options: PlanOptions) -> PlanRequest {
    PlanRequest {
        options,
        scene: preset.scene.clone(),
        ..PlanRequest::new(preset.knots.clone(), payload_kg)
    }
}

/// The machine and the preset `files` name.
pub(super) fn load(files: &Files, preset: &str) -> Result<(Machine, Preset)> {
    let machine = load_machine(files.machine.as_deref())?;
    let preset = Preset::open(preset, files.presets.as_deref())?;
    Ok((machine, preset))
}

/// The plan options the common flags set, on the defaults.
pub(super) fn options(common: &Common) -> PlanOptions {
    let d = PlanOptions::default();
    PlanOptions {
        lambda: if common.one_shot_lambda {
            LambdaMethod::OneShot
        } else {
            LambdaMethod::Exact
        },
        min_tip_margin: if common.no_tip_constraint {
            None
        } else {
            common.min_tip_margin.or(d.min_tip_margin)
        },
        crossover: common.crossover.map(|c| c == OnOff::On),
        braking: match common.braking {
            BrakingArg::Ports => Braking::Ports,
            BrakingArg::Free => Braking::Free,
        },
        ..d
    }
}

/// The preset's knots, or `--knots N` of them re-sampled at equal arc length.
fn knots_for(machine: &Machine, preset: &Preset, n: Option<usize>) -> Result<Knots> {
    match n {
        None => Ok(preset.knots.clone()),
        Some(n) if n < 2 => bail!("--knots {n}: a path needs at least 2 knots"),
        Some(n) if n == preset.knots.len() => Ok(preset.knots.clone()),
        Some(n) => Ok(resample_knots(machine, &preset.knots, n)),
    }
}

/// The machine, the preset and the request the `plan` flags describe.
pub(super) fn plan_request(files: &Files, a: &PlanArgs) -> Result<(Machine, Preset, PlanRequest)> {
    let (machine, preset) = load(files, &a.preset)?;
    let payload = a.payload.unwrap_or(preset.payload_kg);
    let knots = knots_for(&machine, &preset, a.knots)?;
    let n = knots.len();
    // Given intervals are planned as they are; otherwise the knots move within --knot-tolerance,
    // else within the preset's per-knot tolerance.
    let (intervals, knot_tolerance_m) = match &a.intervals {
        Some(h) => (Intervals::Given(h.clone()), Vec::new()),
        None => (
            Intervals::Search,
            match (a.knot_tolerance, &preset.knot_tolerance_m) {
                (Some(r), _) => KnotTolerance::Inner(r).per_knot(n),
                (None, Some(t)) => t.per_knot(n),
                (None, None) => Vec::new(),
            },
        ),
    };
    let req = PlanRequest {
        knots,
        payload_kg: payload,
        options: plan_options(a)?,
        scene: preset.scene.clone(),
        intervals,
        knot_tolerance_m,
    };
    Ok((machine, preset, req))
}

/// Plans a preset as `plan` does with its flags: the machine, the preset, the plan.
pub(super) fn planned(files: &Files, a: &PlanArgs) -> Result<(Machine, Preset, Plan)> {
    let (machine, preset, req) = plan_request(files, a)?;
    let p = plan_from_args(&machine, &req, a)?;
    Ok((machine, preset, p))
}

/// Plans what the `plan` flags describe, with a progress line unless the intervals are given.
pub(super) fn plan_from_args(machine: &Machine, req: &PlanRequest, a: &PlanArgs) -> Result<Plan> {
    match &a.intervals {
        Some(_) => Ok(plan(machine, req, &Progress::none())?),
        None => plan_with_progress(machine, req, "planning"),
    }
}
