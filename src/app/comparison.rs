//! A comparison of two motions on the taught path: the active plan and another (the same path
//! at another payload, with the cross-overs the other way, or the operator's last recorded run),
//! the other drawn as a ghost arm in sync with playback, its joint angles overlaid on the plots.

use std::sync::Arc;

use bevy::prelude::*;
use hydroplan_core::{Error, Joints, Knots, Plan, PlanRequest, Progress, RunSample};

use super::drawing::arm_points;
use super::frames::bevy_from_base;
use super::job::Job;
use super::knots::TaughtPath;
use super::planning::Planner;
use super::playback::{MachinePose, Playback, PoseSource};
use super::teleop::Teleop;
use super::{AppSystems, MachineRes, Notices};

/// What the other motion is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CompareWith {
    /// The taught path planned at this payload (kg).
    Payload(f64),
    /// The taught path planned with the cross-over valves the other way round.
    CrossoversFlipped,
    /// The operator's last recorded teleop run.
    OperatorRun,
}

/// What the comparison controls (or a test) ask for.
#[derive(Message, Debug, Clone, Copy, PartialEq)]
pub enum CompareCommand {
    /// Make the other motion and show it.
    Start(CompareWith),
    /// Stop comparing.
    Clear,
}

/// The other motion.
#[derive(Debug, Clone)]
pub enum Other {
    /// A plan of the taught path.
    Plan(Arc<Plan>),
    /// A recorded run's samples.
    Run(Arc<Vec<RunSample>>),
}

impl Other {
    /// Its joint angles at time `t` from its start (held at its end).
    pub fn joints_at(&self, t: f64) -> Option<Joints> {
        match self {
            Other::Plan(p) => Some(p.at(t.clamp(0.0, p.duration())).pos),
            Other::Run(s) => {
                let t0 = s.first()?.t;
                let i = s.partition_point(|x| x.t - t0 <= t).saturating_sub(1);
                s.get(i).map(|x| x.joints)
            }
        }
    }

    /// Its duration (s).
    pub fn duration(&self) -> f64 {
        match self {
            Other::Plan(p) => p.duration(),
            Other::Run(s) => s.last().map_or(0.0, |l| l.t) - s.first().map_or(0.0, |f| f.t),
        }
    }

    /// Joint angles over its time, from its start (s, rad).
    pub fn joint_series(&self) -> Vec<(f64, Joints)> {
        match self {
            Other::Plan(p) => p.samples().iter().map(|s| (s.t, s.state.pos)).collect(),
            Other::Run(s) => {
                let t0 = s.first().map_or(0.0, |f| f.t);
                s.iter().map(|x| (x.t - t0, x.joints)).collect()
            }
        }
    }
}

/// The comparison: what it is, and where it stands.
#[derive(Resource, Default)]
pub struct Comparison {
    /// Its label ("5000 kg", "cross-overs on", "operator's run").
    pub label: String,
    /// The other motion once ready.
    pub other: Option<Other>,
    /// Planning it.
    pub running: bool,
    /// Why it could not be made.
    pub error: Option<String>,
    task: Option<Job<Result<Plan, Error>>>,
}

pub(super) fn plugin(app: &mut App) {
    app.add_message::<CompareCommand>()
        .init_resource::<Comparison>()
        .add_systems(Update, (handle_commands, poll).chain().in_set(AppSystems::Plan));
}

fn handle_commands(
    mut cmds: MessageReader<CompareCommand>,
    mut cmp: ResMut<Comparison>,
    path: Res<TaughtPath>,
    planner: Res<Planner>,
    machine: Res<MachineRes>,
    teleop: Res<Teleop>,
) {
    for cmd in cmds.read() {
        *cmp = Comparison::default();
        let CompareCommand::Start(with) = *cmd else { continue };
        let mut req = PlanRequest {
            knots: Knots::Cartesian(path.knots.clone()),
            payload_kg: path.payload_kg,
            options: planner.options,
            scene: path.scene.clone(),
            ..PlanRequest::default()
        };
        match with {
            CompareWith::OperatorRun => {
                cmp.label = "operator's run".into();
                if teleop.run.samples.len() < 2 {
                    cmp.error = Some("record a teleop run first".into());
                } else {
                    cmp.other = Some(Other::Run(Arc::new(teleop.run.samples.clone())));
                }
                continue;
            }
            CompareWith::Payload(kg) => {
                cmp.label = format!("{kg:.0} kg");
                req.payload_kg = kg;
            }
            CompareWith::CrossoversFlipped => {
                let on = !planner.options.crossover.unwrap_or(machine.0.hydraulics.crossover_on());
                cmp.label = format!("cross-overs {}", if on { "on" } else { "off" });
                req.options.crossover = Some(on);
            }
        }
        let m = machine.0.clone();
        match Job::spawn("hydroplan-compare", move |_| {
            hydroplan_core::plan(&m, &req, &Progress::none())
        }) {
            Ok(job) => {
                cmp.running = true;
                cmp.task = Some(job);
            }
            Err(e) => cmp.error = Some(format!("could not start planning the comparison: {e}")),
        }
    }
}

fn poll(mut cmp: ResMut<Comparison>, mut notices: ResMut<Notices>) {
    let Some(outcome) = cmp.task.as_ref().and_then(Job::poll) else {
        return;
    };
    cmp.task = None;
    let outcome = match outcome {
        Ok(r) => r.map_err(|e| e.to_string()),
        Err(crash) => Err(format!(
            "planning the comparison stopped on an internal error ({crash})"
        )),
    };
    cmp.running = false;
    match outcome {
        Ok(p) => {
            notices.push(format!("comparison ({}): {:.2} s", cmp.label, p.duration()));
            cmp.other = Some(Other::Plan(Arc::new(p)));
        }
        Err(e) => {
            notices.push(format!("no comparison ({}): {e}", cmp.label));
            cmp.error = Some(e);
        }
    }
}

/// Draws the other motion's arm as a ghost at the playback time.
pub(super) fn draw_plugin(app: &mut App) {
    app.add_systems(Update, draw_other.in_set(AppSystems::Draw));
}

/// The comparison ghost's colour, apart from the simulation's orange.
const OTHER: Color = Color::srgba(0.2, 0.35, 0.95, 0.8);

fn draw_other(
    mut gizmos: Gizmos,
    cmp: Res<Comparison>,
    playback: Res<Playback>,
    pose: Res<MachinePose>,
    machine: Res<MachineRes>,
) {
    if pose.source != PoseSource::Plan {
        return;
    }
    let Some(q) = cmp.other.as_ref().and_then(|o| o.joints_at(playback.t)) else {
        return;
    };
    let points = arm_points(&machine.0, &q);
    gizmos.linestrip(points.iter().map(|p| bevy_from_base(*p)), OTHER);
    for p in &points {
        gizmos.sphere(Isometry3d::from_translation(bevy_from_base(*p)), 0.12, OTHER);
    }
}
