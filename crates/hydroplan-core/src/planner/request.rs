//! What to plan and how: the request (knots, payload, work cell, where the intervals come from,
//! knot tolerance), the options of the thesis's method and of ours, progress and cancellation,
//! and [`validate`], which checks a request against the machine before anything is planned
//! (with the checks that need the loaded chain, fences and cell, the planner's first stage).

use std::sync::atomic::AtomicBool;

use serde::{Deserialize, Serialize};

use crate::collision::Cell;
use crate::dynamics::Chain;
use crate::error::{Error, Result};
use crate::fences::{Fences, knot_error};
use crate::kinematics::{Joints, unwrap_near};
use crate::machine::Machine;
pub use crate::path::Knots;
use crate::scene::Scene;
use crate::spline::JointState;
use crate::topp::BoxLimits;

use super::converter::ACTUATORS;

/// How each candidate timing is made feasible (the feasible solution converter, Sec. 3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LambdaMethod {
    /// Ours: the smallest λ making the scaled motion feasible at every sample (speeds up too).
    Exact,
    /// The thesis's λ = 1 / min k(t), k capped at 1, from the unscaled motion (Fig. 3.26).
    OneShot,
}

impl LambdaMethod {
    /// Short name used in exports.
    pub fn name(self) -> &'static str {
        match self {
            LambdaMethod::Exact => "exact",
            LambdaMethod::OneShot => "one-shot",
        }
    }
}

/// How the reported motion is timed along the best spline.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Timing {
    /// Ours: the time-optimal parameterization s(t) under the limits ([`crate::topp`]).
    #[default]
    Optimal,
    /// The thesis's: the spline scaled by one constant λ (Sec. 3.2.2).
    Constant,
}

impl Timing {
    /// Short name used in exports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Timing::Optimal => "optimal",
            Timing::Constant => "constant",
        }
    }
}

/// How the intervals h_i are searched (Sec. 3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Search {
    /// Ours: the thesis's simplex runs, then restarts at the best point while the last run still
    /// gained [`RESTART_GAIN`](super::RESTART_GAIN) of the motion time (or ε2, at most `runs` + [`EXTRA_RESTARTS`](super::EXTRA_RESTARTS)
    /// runs): never worse than `Simplex`.
    #[default]
    Default,
    /// The thesis's downhill simplex, `runs` runs (Sec. 3.3, App. C).
    Simplex,
}

impl Search {
    /// Short name used in exports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Search::Default => "default",
            Search::Simplex => "simplex",
        }
    }
}
/// The continuity bound of the optimal timing: a joint jerk limit (Sec. 2.2.2's reason for C²).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum JerkLimit {
    /// The machine file's `motion.toml` value.
    #[default]
    Machine,
    /// No bound: the pure second-order optimum (bang-bang accelerations).
    Off,
    /// This bound for every joint (rad/s³).
    Value(f64),
}

/// Optimizer and sampling settings; `Default` is the thesis's (μ = 0.05, ε1 = ε2 = 1e-4, 2 runs)
/// plus ours: the optimal timing on a 200-interval grid under the machine's jerk bound, and the
/// tip-over constraint of Sec. 5.2 at a minimum margin of 0.1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlanOptions {
    /// μ of eq. (3.47), relative to each interval.
    pub mu: f64,
    /// ε1: tolerance on the distance moved in a step (s).
    pub eps1: f64,
    /// ε2: tolerance on the decrease of the motion time in a step (s).
    pub eps2: f64,
    /// Simplex runs: the first plus restarts at the claimed minimum (Sec. 3.3).
    pub runs: usize,
    /// Most evaluations per run.
    pub max_evaluations: usize,
    /// Feasible solution converter.
    pub lambda: LambdaMethod,
    /// Samples per segment at which each candidate is checked during the search.
    pub samples_per_segment: usize,
    /// Least number of samples in the reported plan; the final timing is re-made exactly
    /// feasible on this finer grid, which contains the search grid.
    pub output_samples: usize,
    /// Timing of the reported motion.
    pub timing: Timing,
    /// Search over h_i.
    pub search: Search,
    /// Joint boxes replacing the hydraulic model (search, scaling and timing alike).
    pub box_limits: Option<BoxLimits>,
    /// Grid intervals N of the optimal parameterization (≥ 10).
    pub grid: usize,
    /// Continuity bound of the optimal timing.
    pub jerk_limit: JerkLimit,
    /// Least tip-over margin every sample must keep (`stability.rs`: 1 fully stable, 0 on a
    /// tipping line), 0 ≤ m < 1; `None` plans without the stability constraint.
    #[serde(default = "default_min_tip_margin")]
    pub min_tip_margin: Option<f64>,
    /// Cross-over valves (Sec. 2.1) on or off, overriding the machine file; `None` keeps the file's.
    #[serde(default)]
    pub crossover: Option<bool>,
    /// How overrunning loads are braked: within the port reliefs (ours, the default) or free
    /// (the thesis's reading).
    #[serde(default)]
    pub braking: crate::hydraulics::Braking,
    /// The reserve r held back for the tracking feedback (0 ≤ r < 0.5): (1 − r) of the pump flow
    /// and of each relief's setting above tank pressure ([`DEFAULT_RESERVE`] unless set).
    #[serde(default = "default_reserve")]
    pub reserve: f64,
    /// Least distance every arm part must keep from the obstacles, the ground and the machine's
    /// undercarriage along the whole motion (m, `collision/`).
    #[serde(default = "default_clearance_margin_m")]
    pub clearance_margin_m: f64,
}

/// The default clearance margin: 0.2 m between any arm part and anything it could hit.
fn default_clearance_margin_m() -> f64 {
    0.2
}

/// The default minimum tip-over margin: a tenth of the way from the tipping line to the centre.
fn default_min_tip_margin() -> Option<f64> {
    Some(0.1)
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            mu: 0.05,
            eps1: 1e-4,
            eps2: 1e-4,
            runs: 2,
            max_evaluations: 4000,
            lambda: LambdaMethod::Exact,
            samples_per_segment: 8,
            output_samples: 500,
            timing: Timing::Optimal,
            search: Search::Default,
            box_limits: None,
            grid: 200,
            jerk_limit: JerkLimit::Machine,
            min_tip_margin: default_min_tip_margin(),
            crossover: None,
            braking: crate::hydraulics::Braking::Ports,
            reserve: DEFAULT_RESERVE,
            clearance_margin_m: default_clearance_margin_m(),
        }
    }
}

impl PlanOptions {
    /// The machine as these options ask: [`Machine::for_crossover`], then overrunning loads
    /// braked as [`PlanOptions::braking`] says and [`PlanOptions::reserve`] held back.
    pub fn circuit<'m>(&self, machine: &'m Machine) -> std::borrow::Cow<'m, Machine> {
        let m = machine.for_crossover(self.crossover);
        if m.hydraulics.braking == self.braking && m.hydraulics.reserve == self.reserve {
            return m;
        }
        let mut owned = m.into_owned();
        owned.hydraulics.braking = self.braking;
        owned.hydraulics.reserve = self.reserve;
        std::borrow::Cow::Owned(owned)
    }
}

/// The reserve plans hold back for the tracking feedback unless a request sets one: the least
/// that lets the bundled cases be flown within the figures docs/method.md names.
pub const DEFAULT_RESERVE: f64 = 0.0;

/// [`DEFAULT_RESERVE`], for a request saved before the reserve existed.
fn default_reserve() -> f64 {
    DEFAULT_RESERVE
}

/// Where the intervals h_i of the planned spline come from (Sec. 3.3).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub enum Intervals {
    /// Searched from the thesis's first feasible vertex V0 = λ V0′ (eq. 3.48).
    #[default]
    Search,
    /// Searched from these intervals (s), made feasible by λ first: for example the previous
    /// plan's while a knot is dragged, where nearby paths converge in a fraction of the
    /// evaluations. Of the wrong count, not positive or without a feasible scaling, the search
    /// starts from V0.
    Warm(Vec<f64>),
    /// Given (s), one per pair of consecutive knots: no search, this spline is planned.
    Given(Vec<f64>),
}

/// What to plan: the path, the payload, the cell it moves in, where the intervals come from, how
/// far the knots may move, and the options. Everything but the knots and the payload has a
/// default, so a request saved before a field existed still loads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRequest {
    /// The taught path.
    pub knots: Knots,
    /// Payload at the end-effector (kg).
    pub payload_kg: f64,
    /// Settings.
    #[serde(default)]
    pub options: PlanOptions,
    /// The work cell: the motion keeps `options.clearance_margin_m` from its obstacles and
    /// ground (and, as always, from the undercarriage).
    #[serde(default)]
    pub scene: Scene,
    /// Where the intervals come from.
    #[serde(default)]
    pub intervals: Intervals,
    /// How far each knot may move from where it was taught (m, one per knot; thesis Sec. 5.2's
    /// candidate paths, ours): empty or all zero plans the taught knots. The preset's
    /// [`KnotTolerance::per_knot`](crate::preset::KnotTolerance::per_knot) gives these.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub knot_tolerance_m: Vec<f64>,
}

impl Default for PlanRequest {
    /// No knots (a request to fill in: `PlanRequest { knots, ..PlanRequest::default() }`).
    fn default() -> Self {
        Self::new(Knots::Cartesian(Vec::new()), 0.0)
    }
}

impl PlanRequest {
    /// A request for `knots` carrying `payload_kg`, with the default options, no work cell, the
    /// intervals searched from V0 and the knots fixed.
    pub fn new(knots: Knots, payload_kg: f64) -> Self {
        Self {
            knots,
            payload_kg,
            options: PlanOptions::default(),
            scene: Scene::default(),
            intervals: Intervals::Search,
            knot_tolerance_m: Vec::new(),
        }
    }
}

/// A request checked against the machine: joint knots (swing unwrapped) and their positions.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidPath {
    /// Joint knots θ (rad).
    pub joints: Vec<Joints>,
    /// End-effector knots (m).
    pub xyz: Vec<[f64; 3]>,
}

/// Progress of a running plan, reported after every simplex step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProgressEvent {
    /// Run number, 1-based.
    pub run: usize,
    /// Evaluations so far, all runs together.
    pub evaluations: usize,
    /// Evaluation budget, all runs together.
    pub max_evaluations: usize,
    /// Best motion time so far in this run (s).
    pub best_time_s: f64,
}

/// Where progress goes and how cancellation comes in: plain references, no shared state.
pub struct Progress<'a> {
    /// Set to stop the search between two evaluations.
    pub cancel: &'a AtomicBool,
    /// Called after every step.
    pub on_event: &'a (dyn Fn(&ProgressEvent) + Sync),
}

static NEVER: AtomicBool = AtomicBool::new(false);

impl Progress<'static> {
    /// No reporting, no cancellation.
    pub fn none() -> Self {
        Progress {
            cancel: &NEVER,
            on_event: &|_| {},
        }
    }
}

/// The knot tolerance is empty or one radius of 0 m or more per knot.
pub(super) fn check_knot_tolerance(req: &PlanRequest) -> Result<()> {
    if !req.knot_tolerance_m.is_empty() && req.knot_tolerance_m.len() != req.knots.len() {
        return Err(Error::BadOption {
            name: "knot_tolerance_m",
            value: req.knot_tolerance_m.len() as f64,
            reason: "give one tolerance per knot",
        });
    }
    if let Some(v) = req.knot_tolerance_m.iter().find(|v| !(**v >= 0.0 && v.is_finite())) {
        return Err(Error::BadOption {
            name: "knot_tolerance_m",
            value: *v,
            reason: "give a radius of 0 m or more",
        });
    }
    Ok(())
}

/// Checks a request and turns its knots into joint knots: count, finite numbers, reach, limits,
/// consecutive duplicates, payload and options; names the first problem found.
pub fn validate(machine: &Machine, req: &PlanRequest) -> Result<ValidPath> {
    let o = &req.options;
    let positive = |name: &'static str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(Error::BadOption {
                name,
                value: v,
                reason: "must be a positive number",
            })
        }
    };
    positive("mu", o.mu)?;
    positive("eps1", o.eps1)?;
    positive("eps2", o.eps2)?;
    if o.runs == 0 {
        return Err(Error::BadOption {
            name: "runs",
            value: 0.0,
            reason: "at least one run is needed",
        });
    }
    if o.grid < 10 {
        return Err(Error::BadOption {
            name: "grid",
            value: o.grid as f64,
            reason: "the parameterization needs at least 10 grid intervals",
        });
    }
    if let Some(b) = &o.box_limits
        && let Some(v) = b
            .velocity
            .iter()
            .chain(&b.acceleration)
            .find(|v| !(**v > 0.0 && v.is_finite()))
    {
        return Err(Error::BadOption {
            name: "box_limits",
            value: *v,
            reason: "every velocity and acceleration limit must be a positive number",
        });
    }
    if let JerkLimit::Value(v) = o.jerk_limit
        && !(v > 0.0 && v.is_finite())
    {
        return Err(Error::BadOption {
            name: "jerk_limit",
            value: v,
            reason: "must be a positive number (or none)",
        });
    }
    if let Some(m) = o.min_tip_margin
        && !(0.0..1.0).contains(&m)
    {
        return Err(Error::BadOption {
            name: "min_tip_margin",
            value: m,
            reason: "must be at least 0 (on the tipping line) and below 1 (fully stable)",
        });
    }
    if o.samples_per_segment < 2 {
        return Err(Error::BadOption {
            name: "samples_per_segment",
            value: o.samples_per_segment as f64,
            reason: "must be at least 2",
        });
    }
    if !(o.reserve >= 0.0 && o.reserve < 0.5) {
        return Err(Error::BadOption {
            name: "reserve",
            value: o.reserve,
            reason: "give a fraction of at least 0 and below 0.5",
        });
    }
    if o.crossover == Some(true) && machine.hydraulics.crossover.is_none() {
        return Err(Error::BadOption {
            name: "crossover",
            value: 1.0,
            reason: "this machine's hydraulics file has no [crossover] section",
        });
    }
    if !(o.clearance_margin_m >= 0.0 && o.clearance_margin_m.is_finite()) {
        return Err(Error::BadOption {
            name: "clearance_margin_m",
            value: o.clearance_margin_m,
            reason: "give a distance of 0 m or more",
        });
    }
    check_knot_tolerance(req)?;
    if !req.payload_kg.is_finite() {
        return Err(Error::NotFinite {
            what: "payload".into(),
            value: req.payload_kg,
        });
    }
    if req.payload_kg < 0.0 {
        return Err(Error::NegativePayload {
            payload_kg: req.payload_kg,
        });
    }
    if req.knots.len() < 2 {
        return Err(Error::TooFewKnots { count: req.knots.len() });
    }
    let (mut joints, xyz) = match &req.knots {
        Knots::Cartesian(pts) => {
            let mut joints = Vec::with_capacity(pts.len());
            for (i, p) in pts.iter().enumerate() {
                if let Some(v) = p.iter().find(|v| !v.is_finite()) {
                    return Err(Error::NotFinite {
                        what: format!("knot {i} coordinate"),
                        value: *v,
                    });
                }
                joints.push(machine.solve_knot(p, i)?);
            }
            (joints, pts.clone())
        }
        Knots::Joint(qs) => {
            for (i, q) in qs.iter().enumerate() {
                if let Some(v) = q.iter().find(|v| !v.is_finite()) {
                    return Err(Error::NotFinite {
                        what: format!("knot {i} joint angle"),
                        value: *v,
                    });
                }
                machine.kinematics.check_limits(q, i)?;
            }
            (qs.clone(), req.knots.xyz(&machine.kinematics))
        }
    };
    for i in 1..joints.len() {
        joints[i][0] = unwrap_near(joints[i][0], joints[i - 1][0]);
    }
    for i in 1..joints.len() {
        let d: f64 = (0..3)
            .map(|j| (joints[i][j] - joints[i - 1][j]).abs())
            .fold(0.0, f64::max);
        if d < 1e-6 {
            return Err(Error::DuplicateKnot {
                first: i - 1,
                second: i,
            });
        }
    }
    Ok(ValidPath { joints, xyz })
}

/// A request ready to plan on one machine (its cross-over override applied): the path, the work
/// cell, the fences and the chain carrying the payload, as [`validate_input`] leaves them.
pub(super) struct PlanInput<'a> {
    pub(super) machine: &'a Machine,
    pub(super) req: &'a PlanRequest,
    pub(super) path: ValidPath,
    pub(super) cell: Cell,
    pub(super) fences: Fences,
    pub(super) chain: Chain,
    /// The tip-over constraint (Sec. 5.2): the machine's; plain boxes replace the machine by
    /// joint limits, so none under them.
    pub(super) min_tip_margin: Option<f64>,
}

impl PlanInput<'_> {
    /// Samples per segment of the reported grid: a multiple of the search grid, so the search's
    /// samples are among the reported.
    pub(super) fn output_per_segment(&self) -> usize {
        let opts = &self.req.options;
        let segs = self.path.joints.len() - 1;
        let mult = opts.output_samples.div_ceil(segs * opts.samples_per_segment).max(1);
        opts.samples_per_segment * mult
    }
}

/// Stage 1, validate (Sec. 3.2.2, A.2): [`validate`], then what needs the loaded machine: the
/// given intervals h_i, no knot beyond a fence, and the payload held (and standing) at every knot.
pub(super) fn validate_input<'a>(
    machine: &'a Machine,
    req: &'a PlanRequest,
    intervals: Option<&[f64]>,
) -> Result<PlanInput<'a>> {
    let path = validate(machine, req)?;
    let opts = &req.options;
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
                    reserve: hyd.reserve,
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
    let min_tip_margin = if opts.box_limits.is_some() {
        None
    } else {
        opts.min_tip_margin
    };
    Ok(PlanInput {
        machine,
        req,
        path,
        cell,
        fences,
        chain,
        min_tip_margin,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req() -> PlanRequest {
        PlanRequest::new(
            Knots::Joint(vec![[0.0, -0.3, -1.9], [0.5, 0.0, -1.5], [1.0, 0.3, -1.0]]),
            0.0,
        )
    }

    fn bad_option(machine: &Machine, r: &PlanRequest) -> &'static str {
        match validate(machine, r) {
            Err(Error::BadOption { name, .. }) => name,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn validate_names_the_option_that_is_out_of_range() {
        let m = Machine::bundled().unwrap();
        let with = |o: PlanOptions| PlanRequest { options: o, ..req() };
        let d = PlanOptions::default();
        assert_eq!(bad_option(&m, &with(PlanOptions { runs: 0, ..d })), "runs");
        assert_eq!(bad_option(&m, &with(PlanOptions { grid: 9, ..d })), "grid");
        assert_eq!(bad_option(&m, &with(PlanOptions { mu: f64::NAN, ..d })), "mu");
        assert_eq!(
            bad_option(
                &m,
                &with(PlanOptions {
                    min_tip_margin: Some(1.0),
                    ..d
                })
            ),
            "min_tip_margin"
        );
        assert_eq!(
            bad_option(
                &m,
                &with(PlanOptions {
                    clearance_margin_m: -0.1,
                    ..d
                })
            ),
            "clearance_margin_m"
        );
        let tol = |t: Vec<f64>| PlanRequest {
            knot_tolerance_m: t,
            ..req()
        };
        assert_eq!(bad_option(&m, &tol(vec![0.1])), "knot_tolerance_m");
        assert_eq!(bad_option(&m, &tol(vec![0.0, -0.1, 0.0])), "knot_tolerance_m");
        assert!(validate(&m, &tol(vec![0.0, 0.2, 0.0])).is_ok());
    }

    #[test]
    fn validate_refuses_bad_paths_and_payloads_with_their_own_errors() {
        let m = Machine::bundled().unwrap();
        let one = PlanRequest::new(Knots::Joint(vec![[0.0, -0.3, -1.9]]), 0.0);
        assert!(matches!(validate(&m, &one), Err(Error::TooFewKnots { count: 1 })));
        let twice = PlanRequest::new(Knots::Joint(vec![[0.0, -0.3, -1.9], [0.0, -0.3, -1.9]]), 0.0);
        assert!(matches!(
            validate(&m, &twice),
            Err(Error::DuplicateKnot { first: 0, second: 1 })
        ));
        let heavy = PlanRequest {
            payload_kg: -1.0,
            ..req()
        };
        assert!(matches!(validate(&m, &heavy), Err(Error::NegativePayload { .. })));
        let nan = PlanRequest {
            payload_kg: f64::NAN,
            ..req()
        };
        assert!(matches!(validate(&m, &nan), Err(Error::NotFinite { .. })));
    }

    #[test]
    fn validate_gives_joint_knots_their_positions_and_unwraps_the_swing() {
        let m = Machine::bundled().unwrap();
        let r = PlanRequest::new(Knots::Joint(vec![[3.0, -0.3, -1.9], [-3.0, 0.0, -1.5]]), 0.0);
        let p = validate(&m, &r).unwrap();
        for (q, x) in p.joints.iter().zip(&p.xyz) {
            let f = m.forward(q);
            assert!((0..3).all(|i| (f[i] - x[i]).abs() < 1e-9), "{f:?} vs {x:?}");
        }
        // −3 rad after 3 rad is the short way round: 2π − 6 rad on.
        assert!((p.joints[1][0] - (-3.0 + std::f64::consts::TAU)).abs() < 1e-12);
    }

    #[test]
    fn an_old_request_without_the_new_fields_still_loads() {
        let text = r#"{"knots":{"Joint":[[0.0,-0.3,-1.9],[0.5,0.0,-1.5]]},"payload_kg":500.0,"options":{"runs":3}}"#;
        let r: PlanRequest = serde_json::from_str(text).unwrap();
        assert_eq!(r.options.runs, 3);
        assert_eq!(r.intervals, Intervals::Search);
        assert!(r.knot_tolerance_m.is_empty() && r.scene == Scene::default());
        let back: PlanRequest = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
        assert_eq!(back, r);
    }
}
