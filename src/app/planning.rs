//! Planning in the background: the core's `plan` as a [`Job`] (its own thread at a low OS
//! priority, its progress drained every frame, cancelled by the flag the simplex checks between
//! evaluations, a panic caught with its message); the finished plan and the what-if evaluation
//! (same timing, another payload, no re-plan; Figs. 4.23–4.29), both on the circuit the plan was
//! made for.
//!
//! Live re-planning: while a knot is dragged every new path revision is planned at once,
//! warm-started from the last plan's intervals, the stale run cancelled; each plan that arrives
//! during the drag is the [`LivePlan`] (its motion time and trail are shown at once), and the one
//! for the final revision becomes the [`ActivePlan`] that playback follows when the drag ends.

use std::sync::Arc;
use std::time::Instant;

use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use hydroplan_core::{
    Error, Intervals, Knots, Machine, Plan, PlanOptions, PlanRequest, Progress, ProgressEvent, Sample, Trajectory,
};

use super::evaluation::one_shot_lambda;
use super::job::{Crash, Job};
use super::knots::{PathEdit, TaughtPath};
use super::{AppSystems, MachineRes, Notices};

/// Live re-planning on or off (the planning panel's switch).
#[derive(Message, Debug, Clone, Copy, PartialEq, Eq)]
pub struct LiveCommand(pub bool);

/// What the planning panel (or a test) asks for.
#[derive(Message, Debug, Clone, PartialEq)]
pub enum PlanCommand {
    /// Plan the taught path as it is now (a run in progress is cancelled first).
    Start,
    /// Cancel the run in progress.
    Cancel,
    /// Optimizer options for the next run.
    SetOptions(PlanOptions),
    /// How far the next run may move every inner knot (m); 0 keeps the preset's tolerance.
    SetKnotTolerance(f64),
    /// Evaluate the current plan's timing with another payload (kg), or stop doing so.
    WhatIf(Option<f64>),
    /// Play one of the thesis's actuator demonstrations of Sec. 3.2.1 (the core's
    /// `demos::presets()` by index) as it is, not planned: k < 1 shows where the pumps fall short.
    ShowDemo(usize),
}

/// Where planning stands.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum PlanStatus {
    /// Nothing planned yet.
    #[default]
    Idle,
    /// A run is in progress for this path revision.
    Running {
        /// Path revision being planned.
        revision: u64,
    },
    /// The last run finished.
    Finished {
        /// Planner wall-clock time (ms).
        planning_ms: f64,
    },
    /// The last run failed; the core's sentence (or the panic message).
    Failed(String),
    /// The last run was cancelled, and why.
    Cancelled(String),
}

/// The planner's settings, state and live progress.
#[derive(Resource, Debug, Default)]
pub struct Planner {
    /// Options of the next run.
    pub options: PlanOptions,
    /// The planning panel's radius for every inner knot (m, [`TaughtPath::tolerances_m`]); 0
    /// keeps the preset's per-knot tolerance.
    pub knot_tolerance_m: f64,
    /// Where planning stands.
    pub status: PlanStatus,
    /// Progress events of the run in progress (or the last one), in order.
    pub progress: Vec<ProgressEvent>,
}

impl Planner {
    /// Whether a run is in progress.
    pub fn is_running(&self) -> bool {
        matches!(self.status, PlanStatus::Running { .. })
    }

    /// Fraction of the evaluation budget used by the run in progress (0..1).
    pub fn fraction(&self) -> f32 {
        self.progress.last().map_or(0.0, |e| {
            (e.evaluations as f32 / e.max_evaluations.max(1) as f32).min(1.0)
        })
    }
}

/// The plan being shown, with the curves the trainer's overlays need.
#[derive(Resource, Debug, Default)]
pub struct ActivePlan {
    /// The plan.
    pub plan: Option<Arc<Plan>>,
    /// Path revision it was made for (older than the path's: the path was edited since).
    pub revision: u64,
    /// The same timing with no payload (Fig. 4.23's comparison), when the plan carries one.
    pub unloaded: Vec<Sample>,
    /// The planner's starting point before scaling, V0' (eq. 3.48), for Fig. 4.22.
    pub unscaled: Option<Trajectory>,
    /// λ = 1 / min k(t) of the plan's samples, the core's one-shot rule (Fig. 3.26): 1 when the
    /// pumps keep up everywhere.
    pub lambda: f64,
    /// The demonstration shown instead of a plan of the taught path, by name.
    pub demo: Option<String>,
    /// The planner refused the taught path's motion because it collides (its sentence): this is
    /// that motion, timed without the work cell, shown so the user can scrub to the contact.
    pub collides: Option<String>,
}

impl ActivePlan {
    /// Whether the motion shown is timed by the optimal law (a plan, not a demonstration), so no
    /// one λ describes it.
    pub fn is_optimal_timing(&self) -> bool {
        self.demo.is_none()
            && self
                .plan
                .as_ref()
                .is_some_and(|p| p.timing == hydroplan_core::Timing::Optimal)
    }

    /// Whether the path changed after this plan was made.
    pub fn is_stale(&self, path: &TaughtPath) -> bool {
        self.plan.is_some() && self.revision != path.revision
    }
}

/// The what-if: the active plan's timing carrying another payload (no re-plan).
#[derive(Resource, Debug, Default)]
pub struct WhatIf {
    /// The evaluation, when one is asked for.
    pub current: Option<WhatIfResult>,
}

/// The active plan's samples re-evaluated with another payload.
#[derive(Debug, Clone)]
pub struct WhatIfResult {
    /// Payload evaluated (kg).
    pub payload_kg: f64,
    /// Samples at the plan's times.
    pub samples: Vec<Sample>,
    /// c = min k(t): below 1, the pumps fall short somewhere (Fig. 4.26).
    pub min_k: f64,
    /// λ = 1 / c, the time scaling that would make this timing feasible (Sec. 3.2.2, Fig. 4.29).
    pub lambda: f64,
}

/// The planning function (the core's `plan`); tests replace it (e.g. with one that panics).
#[derive(Resource, Clone)]
#[allow(clippy::type_complexity, reason = "one boxed planning function")]
pub struct PlannerFn(pub Arc<dyn Fn(&Machine, &PlanRequest, &Progress) -> Result<Plan, Error> + Send + Sync>);

impl Default for PlannerFn {
    fn default() -> Self {
        Self(Arc::new(hydroplan_core::plan))
    }
}

/// Live re-planning while a knot is dragged.
#[derive(Resource, Debug)]
pub struct LivePlan {
    /// Re-plan on every revision of a drag (the planning panel's switch).
    pub enabled: bool,
    /// The newest plan that arrived during the drag, and the revision it was made for.
    pub plan: Option<(Arc<Plan>, u64)>,
    /// Newest revision a live run was started for.
    pub requested: Option<u64>,
    /// Live plans that arrived since the app started (for the status line and the tests).
    pub arrived: usize,
}

impl Default for LivePlan {
    fn default() -> Self {
        Self {
            enabled: true,
            plan: None,
            requested: None,
            arrived: 0,
        }
    }
}

/// A planning run in progress.
#[derive(Component)]
pub struct PlanningTask {
    /// The run: the core's answer, its progress, its cancel flag.
    job: Job<Result<Plan, Error>, ProgressEvent>,
    /// Path revision being planned.
    pub revision: u64,
    /// Started by a drag (live re-planning) rather than by Plan.
    pub live: bool,
    /// The refused motion of a path that collides, planned without the work cell, and the
    /// refusal's sentence.
    pub collision_preview: Option<String>,
    started: Instant,
}

impl PlanningTask {
    /// Whether the run was asked to stop.
    pub fn is_cancelled(&self) -> bool {
        self.job.is_cancelled()
    }
}

pub(super) fn plugin(app: &mut App) {
    app.add_message::<PlanCommand>()
        .init_resource::<Planner>()
        .init_resource::<ActivePlan>()
        .init_resource::<WhatIf>()
        .init_resource::<PlannerFn>()
        .init_resource::<LivePlan>()
        .add_message::<LiveCommand>()
        .add_systems(
            Update,
            (
                handle_commands,
                cancel_stale,
                live_replan,
                poll_tasks,
                promote_live,
                update_what_if,
            )
                .chain()
                .in_set(AppSystems::Plan),
        );
}

/// What a planning run is started from: the taught path, the machine, the planning function.
#[derive(SystemParam)]
struct PlanSource<'w> {
    path: Res<'w, TaughtPath>,
    machine: Res<'w, MachineRes>,
    planner_fn: Res<'w, PlannerFn>,
}

/// What a finished run updates: the plan shown, the live plan of a drag, the what-if.
#[derive(SystemParam)]
struct PlanResults<'w> {
    active: ResMut<'w, ActivePlan>,
    live: ResMut<'w, LivePlan>,
    what_if: ResMut<'w, WhatIf>,
}

/// What asks for planning: the commands, and the path's edits (an opened preset is planned at
/// once, as the start-up path is).
#[derive(SystemParam)]
struct Requests<'w, 's> {
    cmds: MessageReader<'w, 's, PlanCommand>,
    edits: MessageReader<'w, 's, PathEdit>,
}

fn handle_commands(
    mut commands: Commands,
    requests: Requests,
    mut planner: ResMut<Planner>,
    mut what_if: ResMut<WhatIf>,
    mut active: ResMut<ActivePlan>,
    source: PlanSource,
    tasks: Query<&PlanningTask>,
) {
    let PlanSource {
        path,
        machine,
        planner_fn,
    } = source;
    let Requests { mut cmds, mut edits } = requests;
    let opened = edits.read().any(|e| matches!(e, PathEdit::Load(_)));
    let mut started = false;
    for cmd in cmds.read() {
        match cmd {
            PlanCommand::Start => {
                cancel_all(&tasks);
                spawn_plan(&mut commands, &mut planner, &path, &machine, &planner_fn, None);
                started = true;
            }
            PlanCommand::Cancel => {
                if planner.is_running() {
                    cancel_all(&tasks);
                    planner.status = PlanStatus::Cancelled("cancelled".into());
                }
            }
            PlanCommand::SetOptions(o) => planner.options = *o,
            PlanCommand::SetKnotTolerance(r) => planner.knot_tolerance_m = *r,
            PlanCommand::ShowDemo(i) => {
                let Some(d) = hydroplan_core::demos::presets().into_iter().nth(*i) else {
                    continue;
                };
                cancel_all(&tasks);
                what_if.current = None;
                let plan = Plan::replay(&machine, d.trajectory, d.payload_kg, DEMO_SAMPLES_PER_SEGMENT);
                *active = ActivePlan {
                    demo: Some(d.name),
                    ..active_plan_of(&machine, Arc::new(plan), path.revision)
                };
                planner.status = PlanStatus::Idle;
            }
            PlanCommand::WhatIf(kg) => {
                what_if.current = match (kg, &active.plan) {
                    (Some(kg), Some(plan)) if kg.is_finite() && *kg >= 0.0 => Some(what_if_of(&machine, plan, *kg)),
                    _ => None,
                };
            }
        }
    }
    // The edits were applied earlier this frame (AppSystems::Edit runs before Plan).
    if opened && !started {
        cancel_all(&tasks);
        spawn_plan(&mut commands, &mut planner, &path, &machine, &planner_fn, None);
    }
}

/// Asks every running planning task to stop.
fn cancel_all(tasks: &Query<&PlanningTask>) {
    for t in tasks {
        t.job.cancel();
    }
}

/// Starts a planning task for the path as it is; `warm`: the intervals a live run starts from.
fn spawn_plan(
    commands: &mut Commands,
    planner: &mut Planner,
    path: &TaughtPath,
    machine: &MachineRes,
    planner_fn: &PlannerFn,
    warm: Option<Vec<f64>>,
) {
    let live = warm.is_some();
    // A live run plans the taught knots (a knot search takes seconds); the plan after the drag
    // uses the tolerance.
    // One rule decides the tolerance per knot: the panel's radius, else the preset's.
    let knot_tolerance_m = if live {
        Vec::new()
    } else {
        path.tolerances_m(planner.knot_tolerance_m)
    };
    let req = PlanRequest {
        knots: Knots::Cartesian(path.knots.clone()),
        payload_kg: path.payload_kg,
        options: planner.options,
        scene: path.scene.clone(),
        intervals: match warm.filter(|h| !h.is_empty()) {
            Some(h) => Intervals::Warm(h),
            None => Intervals::Search,
        },
        knot_tolerance_m,
    };
    let task = planning_task(path, req, machine, planner_fn);
    planner.status = PlanStatus::Running {
        revision: path.revision,
    };
    planner.progress.clear();
    commands.spawn(PlanningTask { live, ..task });
}

/// A task planning `req`, made for the path as it is.
fn planning_task(path: &TaughtPath, req: PlanRequest, machine: &MachineRes, planner_fn: &PlannerFn) -> PlanningTask {
    let (machine, f) = (machine.0.clone(), planner_fn.0.clone());
    let job = Job::spawn("hydroplan-planner", move |cx| {
        let on_event = |e: &ProgressEvent| cx.report(*e);
        let progress = Progress {
            cancel: cx.cancel_flag(),
            on_event: &on_event,
        };
        f(&machine, &req, &progress)
    })
    .unwrap_or_else(|e| {
        // The poll reports a job that never started like a crash.
        error!("could not start a planner thread: {e}");
        Job::abandoned()
    });
    PlanningTask {
        job,
        revision: path.revision,
        live: false,
        collision_preview: None,
        started: Instant::now(),
    }
}

/// Editing the path or payload while planning cancels the stale run (a drag's live re-plan
/// takes its place at once, so it says nothing).
fn cancel_stale(path: Res<TaughtPath>, tasks: Query<&PlanningTask>, mut planner: ResMut<Planner>, live: Res<LivePlan>) {
    let replaced = live.enabled && path.is_dragging();
    for t in &tasks {
        if t.revision != path.revision && !t.is_cancelled() {
            t.job.cancel();
            if planner.status == (PlanStatus::Running { revision: t.revision }) && !replaced {
                planner.status =
                    PlanStatus::Cancelled("the path or payload was edited while planning; press Plan again".into());
            }
        }
    }
}

/// While a knot is dragged: plans each new revision at once, warm-started from the newest plan
/// of the same knot count (the stale run is cancelled by [`cancel_stale`]).
fn live_replan(
    mut commands: Commands,
    mut cmds: MessageReader<LiveCommand>,
    mut live: ResMut<LivePlan>,
    mut planner: ResMut<Planner>,
    active: Res<ActivePlan>,
    source: PlanSource,
) {
    let PlanSource {
        path,
        machine,
        planner_fn,
    } = source;
    for c in cmds.read() {
        live.enabled = c.0;
    }
    if !live.enabled
        || !path.is_dragging()
        || live.requested == Some(path.revision)
        || path.joints.iter().any(Result::is_err)
    {
        return;
    }
    let newest = live
        .plan
        .as_ref()
        .map(|(p, _)| p.clone())
        .or_else(|| active.plan.clone());
    let warm = newest
        .filter(|p| p.knots_joint.len() == path.knots.len())
        .map_or_else(Vec::new, |p| p.intervals().to_vec());
    live.requested = Some(path.revision);
    spawn_plan(&mut commands, &mut planner, &path, &machine, &planner_fn, Some(warm));
}

/// When the drag has ended and the newest live plan is for the path as it is, playback takes it.
/// With a knot tolerance, the live plans kept the taught knots: the path is planned again in full.
fn promote_live(
    mut live: ResMut<LivePlan>,
    path: Res<TaughtPath>,
    mut active: ResMut<ActivePlan>,
    machine: Res<MachineRes>,
    planner: Res<Planner>,
    mut again: MessageWriter<PlanCommand>,
) {
    if path.is_dragging() {
        return;
    }
    if let Some((plan, rev)) = live.plan.take()
        && rev == path.revision
        && active.revision != rev
    {
        *active = active_plan_of(&machine, plan, rev);
        if path.tolerances_m(planner.knot_tolerance_m).iter().any(|r| *r > 0.0) {
            again.write(PlanCommand::Start);
        }
    }
}

fn poll_tasks(
    mut commands: Commands,
    tasks: Query<(Entity, &PlanningTask)>,
    mut planner: ResMut<Planner>,
    results: PlanResults,
    mut notices: ResMut<Notices>,
    source: PlanSource,
) {
    let PlanResults {
        mut active,
        mut live,
        mut what_if,
    } = results;
    let PlanSource {
        path,
        machine,
        planner_fn,
    } = source;
    for (entity, t) in &tasks {
        let current = planner.status == PlanStatus::Running { revision: t.revision }
            && !t.is_cancelled()
            && t.collision_preview.is_none();
        let events: Vec<ProgressEvent> = t.job.progress().collect();
        if current {
            planner.progress.extend(events);
        }
        let Some(outcome) = t.job.poll() else {
            continue;
        };
        commands.entity(entity).despawn();
        // The refused motion of a colliding path arrives: shown if the path is still as it was.
        if let Some(why) = &t.collision_preview {
            if let Ok(Ok(mut plan)) = outcome
                && t.revision == path.revision
                && planner.status == PlanStatus::Failed(why.clone())
            {
                // Its clearance against the cell it was refused in (the path's scene was
                // checked when it was edited, so this does not fail).
                let _ = plan.measure_clearance(&machine, &path.scene);
                *active = ActivePlan {
                    collides: Some(why.clone()),
                    ..active_plan_of(&machine, Arc::new(plan), t.revision)
                };
            }
            continue;
        }
        // A live run that finished before it was cancelled still shows its revision during the drag.
        if t.live
            && let Ok(Ok(plan)) = &outcome
            && path.is_dragging()
            && live.plan.as_ref().is_none_or(|(_, r)| *r < t.revision)
        {
            live.plan = Some((Arc::new(plan.clone()), t.revision));
            live.arrived += 1;
            if current {
                planner.status = PlanStatus::Finished {
                    planning_ms: plan.planning_ms,
                };
            }
            continue;
        }
        if !current {
            continue;
        }
        match outcome {
            Ok(Ok(plan)) => {
                let plan = Arc::new(plan);
                if t.live {
                    live.arrived += 1;
                }
                info!(
                    "planned {:.3} s in {:.0} ms ({} evaluations)",
                    plan.duration(),
                    t.started.elapsed().as_secs_f64() * 1e3,
                    plan.evaluations()
                );
                planner.status = PlanStatus::Finished {
                    planning_ms: plan.planning_ms,
                };
                what_if.current = what_if
                    .current
                    .as_ref()
                    .map(|w| what_if_of(&machine, &plan, w.payload_kg));
                *active = active_plan_of(&machine, plan, t.revision);
            }
            Ok(Err(Error::Cancelled)) => planner.status = PlanStatus::Cancelled("cancelled".into()),
            Ok(Err(e @ Error::Collision { .. })) => {
                let why = e.to_string();
                planner.status = PlanStatus::Failed(why.clone());
                // The same path without the work cell: the motion that was refused, to scrub to
                // the contact (links too close are drawn red). Not while dragging: the next
                // revision comes at once.
                if !t.live {
                    let req = PlanRequest {
                        knots: Knots::Cartesian(path.knots.clone()),
                        payload_kg: path.payload_kg,
                        options: planner.options,
                        ..PlanRequest::default()
                    };
                    let task = planning_task(&path, req, &machine, &planner_fn);
                    commands.spawn(PlanningTask {
                        collision_preview: Some(why),
                        ..task
                    });
                }
            }
            Ok(Err(e)) => planner.status = PlanStatus::Failed(e.to_string()),
            Err(crash) => {
                let msg = match crash {
                    Crash::Panicked(msg) => msg,
                    Crash::NoAnswer => "the planner thread ended without an answer".into(),
                };
                let text = format!("the planner crashed ({msg}); the path is kept, please report this");
                notices.push(text.clone());
                planner.status = PlanStatus::Failed(text);
            }
        }
    }
}

/// Samples per spline segment of a replayed demonstration.
const DEMO_SAMPLES_PER_SEGMENT: usize = 32;

/// The plan shown, with its unloaded comparison and its λ, each on the circuit it was made for.
fn active_plan_of(machine: &Machine, plan: Arc<Plan>, revision: u64) -> ActivePlan {
    let circuit = plan.circuit_machine(machine);
    let unloaded = if plan.payload_kg > 0.0 {
        plan.evaluate_with_payload(&circuit, 0.0)
    } else {
        Vec::new()
    };
    let unscaled = Some(Trajectory::new(&plan.knots_joint, &plan.v0_lower_bound));
    let lambda = one_shot_lambda(
        &machine.chain_with_payload(plan.payload_kg),
        &circuit.hydraulics,
        plan.samples(),
    );
    ActivePlan {
        plan: Some(plan),
        revision,
        unloaded,
        unscaled,
        lambda,
        demo: None,
        collides: None,
    }
}

/// The plan's timing (as reported: the optimal one when planned so) evaluated with `payload_kg`
/// on the circuit the plan was made for (its cross-over setting, not only the file's).
pub fn what_if_of(machine: &Machine, plan: &Plan, payload_kg: f64) -> WhatIfResult {
    let circuit = plan.circuit_machine(machine);
    let samples = plan.evaluate_with_payload(&circuit, payload_kg);
    let min_k = samples.iter().map(|s| s.hydraulics.k).fold(f64::INFINITY, f64::min);
    let lambda = one_shot_lambda(
        &machine.chain_with_payload(payload_kg.max(0.0)),
        &circuit.hydraulics,
        &samples,
    );
    WhatIfResult {
        payload_kg,
        samples,
        min_k,
        lambda,
    }
}

/// Keeps the what-if in step with the plan (dropped when the plan is gone).
fn update_what_if(active: Res<ActivePlan>, mut what_if: ResMut<WhatIf>) {
    if active.plan.is_none() && what_if.current.is_some() {
        what_if.current = None;
    }
}
