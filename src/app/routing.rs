//! Find route: the core's route search ([`hydroplan_core::route()`]) from the taught path's
//! first knot to its last through the work cell, as a background [`Job`] like planning. The
//! candidates it tries are kept as they come (the scene draws them faintly, the best in bold),
//! with the best time and the bound. Accept replaces the taught path by the route's knots (one
//! undo step) and plans it; reject keeps the taught path. A route on show is
//! searched again when the cell changes (an obstacle dragged, added or removed), once the drag
//! has ended.

use std::sync::Arc;

use bevy::prelude::*;
use hydroplan_core::{
    Error, Joints, Knots, Machine, PlanRequest, Route, RouteEvent, RouteProgress, RouteRequest, Scene,
};

use super::frames::bevy_from_base;
use super::job::Job;
use super::knots::{PathEdit, TaughtPath};
use super::planning::{PlanCommand, Planner};
use super::{AppSystems, MachineRes, Notices};

/// Points drawn per straight joint-space segment of a candidate (its grapple path).
const POINTS_PER_SEGMENT: usize = 8;

/// What the route panel and the scene ask of the route search.
#[derive(Message, Debug, Clone, Copy, PartialEq)]
pub enum RouteCommand {
    /// Search a route between the taught path's ends, in its cell, at its payload.
    Find,
    /// Replace the taught path by the route found (one undo step).
    Accept,
    /// Keep the taught path and forget the route.
    Reject,
}

/// One candidate the search planned: the grapple along its knots, and its motion time.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Grapple positions along the straight joint-space segments between its knots (m, base frame).
    pub points: Vec<[f64; 3]>,
    /// Motion time (s); `None` where it could not be planned (a limit, a collision).
    pub time_s: Option<f64>,
}

/// Where the route search stands.
#[derive(Debug, Clone, Default)]
pub enum RouteStatus {
    /// No route asked for, or the last one accepted or rejected.
    #[default]
    Idle,
    /// Searching.
    Running,
    /// Found: the route, to accept or reject.
    Done(Arc<Route>),
    /// The core's reason there is none (or the search's crash).
    Failed(String),
}

/// The route search: its state, the candidates tried so far, and the running task.
#[derive(Resource, Default)]
pub struct RouteSearch {
    /// Where it stands.
    pub status: RouteStatus,
    /// Candidates in the order they were planned.
    pub candidates: Vec<Candidate>,
    /// Index of the fastest candidate so far.
    pub best: Option<usize>,
    /// Best motion time so far (s); infinite while none is feasible.
    pub best_time_s: f64,
    /// The least time a candidate not yet planned can have (s).
    pub bound_s: f64,
    /// The cell the route was searched in: a different one starts the search again.
    scene: Option<Scene>,
    task: Option<Job<Result<Route, Error>, RouteEvent>>,
}

impl RouteSearch {
    /// Whether a route is being searched or shown (and so follows the cell).
    pub fn is_active(&self) -> bool {
        matches!(self.status, RouteStatus::Running | RouteStatus::Done(_))
    }

    fn stop(&mut self) {
        if let Some(t) = self.task.take() {
            t.cancel();
        }
    }

    fn clear(&mut self) {
        self.stop();
        *self = Self::default();
    }

    /// Starts a search for `path` as it is, planned with `planner`'s options.
    fn start(&mut self, path: &TaughtPath, machine: &Arc<Machine>, planner: &Planner) {
        self.clear();
        let req = RouteRequest::new(
            PlanRequest {
                knots: Knots::Cartesian(path.knots.clone()),
                payload_kg: path.payload_kg,
                options: planner.options,
                scene: path.scene.clone(),
                ..PlanRequest::default()
            },
            true,
        );
        let machine = machine.clone();
        let job = Job::spawn("hydroplan-route", move |cx| {
            let on_event = |e: &RouteEvent| cx.report(e.clone());
            let progress = RouteProgress {
                cancel: cx.cancel_flag(),
                on_event: &on_event,
            };
            hydroplan_core::route(&machine, &req, &progress)
        });
        match job {
            Ok(job) => {
                self.status = RouteStatus::Running;
                self.best_time_s = f64::INFINITY;
                self.scene = Some(path.scene.clone());
                self.task = Some(job);
            }
            Err(e) => self.status = RouteStatus::Failed(format!("could not start the route search: {e}")),
        }
    }
}

/// The grapple along the straight joint-space segments between `knots` (the roadmap's edges).
pub fn grapple_points(machine: &Machine, knots: &[Joints]) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(knots.len() * POINTS_PER_SEGMENT + 1);
    for w in knots.windows(2) {
        for i in 0..POINTS_PER_SEGMENT {
            let f = i as f64 / POINTS_PER_SEGMENT as f64;
            let q: Joints = std::array::from_fn(|j| w[0][j] + f * (w[1][j] - w[0][j]));
            out.push(machine.forward(&q));
        }
    }
    if let Some(last) = knots.last() {
        out.push(machine.forward(last));
    }
    out
}

pub(super) fn plugin(app: &mut App) {
    app.add_message::<RouteCommand>()
        .init_resource::<RouteSearch>()
        .add_systems(
            Update,
            (handle_route_commands, poll_route).chain().in_set(AppSystems::Plan),
        );
}

fn handle_route_commands(
    mut cmds: MessageReader<RouteCommand>,
    mut search: ResMut<RouteSearch>,
    path: Res<TaughtPath>,
    machine: Res<MachineRes>,
    planner: Res<Planner>,
    mut edits: MessageWriter<PathEdit>,
    mut plan: MessageWriter<PlanCommand>,
) {
    for cmd in cmds.read() {
        match cmd {
            RouteCommand::Find => search.start(&path, &machine.0, &planner),
            RouteCommand::Accept => {
                if let RouteStatus::Done(route) = &search.status {
                    // Both are read next frame, the edit (AppSystems::Edit) before the plan.
                    edits.write(PathEdit::ReplaceKnots(route.plan.knots_xyz.clone()));
                    plan.write(PlanCommand::Start);
                }
                search.clear();
            }
            RouteCommand::Reject => search.clear(),
        }
    }
    // The cell changed under a route on show: search again once the drag is over.
    if search.is_active() && !path.is_dragging() && search.scene.as_ref() != Some(&path.scene) {
        search.start(&path, &machine.0, &planner);
    }
}

fn poll_route(mut search: ResMut<RouteSearch>, machine: Res<MachineRes>, mut notices: ResMut<Notices>) {
    let Some(task) = search.task.as_ref() else {
        return;
    };
    let events: Vec<RouteEvent> = task.progress().collect();
    let done = task.poll().map(|outcome| match outcome {
        Ok(r) => r.map_err(|e| e.to_string()),
        Err(crash) => Err(format!("the route search stopped on an internal error ({crash})")),
    });
    for e in events {
        let candidate = Candidate {
            points: grapple_points(&machine.0, &e.knots),
            time_s: e.time_s,
        };
        if e.time_s.is_some_and(|t| t <= e.best_time_s) {
            search.best = Some(search.candidates.len());
        }
        search.candidates.push(candidate);
        search.best_time_s = e.best_time_s;
        search.bound_s = e.bound_s;
    }
    if let Some(outcome) = done {
        search.task = None;
        search.status = match outcome {
            Ok(route) => {
                notices.push(format!(
                    "route found: {:.2} s ({} candidates, bound {:.2} s); accept or reject it",
                    route.plan.duration(),
                    route.candidates_planned,
                    route.lower_bound_s
                ));
                search.bound_s = route.lower_bound_s;
                RouteStatus::Done(Arc::new(route))
            }
            Err(reason) => {
                notices.push(format!("no route: {reason}"));
                RouteStatus::Failed(reason)
            }
        };
    }
}

/// Draws the candidates in the 3D view: each tried one faint, the best so far (or the route
/// found) bold; infeasible ones in red.
pub(super) fn draw_plugin(app: &mut App) {
    app.add_systems(Update, draw_candidates.in_set(AppSystems::Draw));
}

fn draw_candidates(mut gizmos: Gizmos, search: Res<RouteSearch>) {
    if !search.is_active() {
        return;
    }
    for (i, c) in search.candidates.iter().enumerate() {
        let best = search.best == Some(i);
        let color = match (best, c.time_s) {
            (true, _) => Color::srgb(0.05, 0.35, 0.95),
            (false, Some(_)) => Color::srgba(0.2, 0.45, 0.9, 0.25),
            (false, None) => Color::srgba(0.9, 0.2, 0.2, 0.2),
        };
        let points = c.points.iter().map(|p| bevy_from_base(*p));
        gizmos.linestrip(points, color);
        if best {
            // Bold: the same line twice more, a hair apart.
            for dz in [0.02f32, -0.02] {
                gizmos.linestrip(c.points.iter().map(|p| bevy_from_base(*p) + Vec3::Y * dz), color);
            }
        }
    }
}
