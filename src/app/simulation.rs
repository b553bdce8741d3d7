//! The dynamic twin in the app: switched on, the active plan is flown through the core's dynamic
//! model ([`hydroplan_core::twin::fly`]) as a background [`Job`] whenever the plan changes; the
//! simulated machine is drawn as a ghost beside the planned one at the playback time, and the
//! panel shows the grapple's deviation, its trace, and the energy and fuel of the plan (the
//! steady-state estimate, always), of the flight, and of the operator's last recorded run.

use std::sync::Arc;

use bevy::prelude::*;
use hydroplan_core::energy::{PlanEnergy, plan_energy};
use hydroplan_core::twin::{Feedback, Flight, FlightSample, fly};
use hydroplan_core::{Error, Machine, Plan};

use super::drawing::arm_points;
use super::frames::bevy_from_base;
use super::job::Job;
use super::planning::ActivePlan;
use super::playback::{MachinePose, Playback, PoseSource};
use super::{AppSystems, MachineRes, Notices};

/// What the simulation panel (or a test) asks for.
#[derive(Message, Debug, Clone, Copy, PartialEq)]
pub enum SimulationCommand {
    /// Fly every plan shown (true) or stop (false).
    SetEnabled(bool),
    /// How the spools are driven.
    SetFeedback(Feedback),
}

/// Where the flight of the active plan stands.
#[derive(Debug, Clone, Default)]
pub enum SimulationStatus {
    /// Switched off, or no plan to fly.
    #[default]
    Off,
    /// Flying.
    Running,
    /// Flown.
    Done(Arc<Flight>),
    /// The solver's reason it could not fly the plan.
    Failed(String),
}

/// The dynamic twin's state in the app.
#[derive(Resource)]
pub struct Simulation {
    /// Whether every plan shown is flown.
    pub enabled: bool,
    /// How the spools are driven.
    pub feedback: Feedback,
    /// The active plan's flight.
    pub status: SimulationStatus,
    /// The active plan's steady-state energy and fuel (`plan --json`'s figures).
    pub plan_energy: Option<PlanEnergy>,
    /// The plan the energy was computed for.
    energy_of: Option<Arc<Plan>>,
    /// The plan flown (or being flown), with its feedback.
    flown: Option<(Arc<Plan>, Feedback)>,
    task: Option<Job<Result<Flight, Error>>>,
}

impl Default for Simulation {
    /// On: every plan shown is flown, with the tracking controller.
    fn default() -> Self {
        Self {
            enabled: true,
            feedback: Feedback::default(),
            status: SimulationStatus::default(),
            plan_energy: None,
            energy_of: None,
            flown: None,
            task: None,
        }
    }
}

impl Simulation {
    /// The flight's sample at or just before time `t`.
    pub fn sample_at(&self, t: f64) -> Option<FlightSample> {
        let SimulationStatus::Done(f) = &self.status else {
            return None;
        };
        let i = f.samples.partition_point(|s| s.t <= t).saturating_sub(1);
        f.samples.get(i).copied()
    }

    /// When the machine arrives at the last knot flying `plan` (its flight done, with any
    /// feedback), if it does.
    pub fn arrival_of(&self, plan: &Plan) -> Option<f64> {
        match (&self.status, &self.flown) {
            (SimulationStatus::Done(f), Some((p, _))) if std::ptr::eq(Arc::as_ptr(p), plan) => f.arrival_time_s,
            _ => None,
        }
    }

    fn start(&mut self, plan: Arc<Plan>, machine: Arc<Machine>) {
        let feedback = self.feedback;
        let flying = plan.clone();
        let job = Job::spawn("hydroplan-twin", move |_| fly(&machine, &flying, feedback));
        self.flown = Some((plan, feedback));
        match job {
            Ok(job) => {
                self.status = SimulationStatus::Running;
                self.task = Some(job);
            }
            Err(e) => self.status = SimulationStatus::Failed(format!("could not start the simulation: {e}")),
        }
    }
}

pub(super) fn plugin(app: &mut App) {
    app.add_message::<SimulationCommand>()
        .init_resource::<Simulation>()
        .add_systems(
            Update,
            (handle_commands, follow_plan, poll_flight)
                .chain()
                .in_set(AppSystems::Plan),
        );
}

fn handle_commands(mut cmds: MessageReader<SimulationCommand>, mut sim: ResMut<Simulation>) {
    for cmd in cmds.read() {
        match *cmd {
            SimulationCommand::SetEnabled(on) => sim.enabled = on,
            SimulationCommand::SetFeedback(f) => sim.feedback = f,
        }
    }
}

/// A new plan gets its energy at once and, with the twin on, a flight.
fn follow_plan(mut sim: ResMut<Simulation>, active: Res<ActivePlan>, machine: Res<MachineRes>) {
    let plan = active.plan.clone().filter(|_| active.demo.is_none());
    let same = |a: &Option<Arc<Plan>>| match (a, &plan) {
        (Some(a), Some(b)) => Arc::ptr_eq(a, b),
        (None, None) => true,
        _ => false,
    };
    if !same(&sim.energy_of) {
        sim.plan_energy = plan.as_ref().map(|p| plan_energy(&machine.0, p));
        sim.energy_of = plan.clone();
    }
    let Some(plan) = plan.filter(|_| sim.enabled) else {
        if sim.flown.is_some() || !matches!(sim.status, SimulationStatus::Off) {
            sim.flown = None;
            sim.task = None;
            sim.status = SimulationStatus::Off;
        }
        return;
    };
    let wanted = sim.feedback;
    if sim
        .flown
        .as_ref()
        .is_none_or(|(p, f)| !Arc::ptr_eq(p, &plan) || *f != wanted)
    {
        sim.start(plan, machine.0.clone());
    }
}

fn poll_flight(mut sim: ResMut<Simulation>, mut notices: ResMut<Notices>) {
    let Some(outcome) = sim.task.as_ref().and_then(Job::poll) else {
        return;
    };
    sim.task = None;
    let outcome = match outcome {
        Ok(r) => r.map_err(|e| e.to_string()),
        Err(crash) => Err(format!("the simulation stopped on an internal error ({crash})")),
    };
    sim.status = match outcome {
        Ok(f) => {
            notices.push(format!(
                "flown through the machine: {}; {:.0} kJ",
                f.summary(),
                f.energy.pump_work_j / 1e3
            ));
            SimulationStatus::Done(Arc::new(f))
        }
        Err(reason) => {
            notices.push(format!("simulation failed: {reason}"));
            SimulationStatus::Failed(reason)
        }
    };
}

/// Draws the simulated machine as a ghost: its links as a translucent line through the joints to
/// the grapple, and the grapple's deviation as a line to where the plan has it.
pub(super) fn draw_plugin(app: &mut App) {
    app.init_gizmo_group::<GhostGizmos>()
        .add_systems(Startup, configure_ghost)
        .add_systems(Update, draw_ghost.in_set(AppSystems::Draw));
}

/// The ghost's lines: wider than the default gizmos and drawn over the machine's meshes, where the
/// simulated arm runs inside the planned one.
#[derive(Default, Reflect, GizmoConfigGroup)]
struct GhostGizmos;

fn configure_ghost(mut store: ResMut<GizmoConfigStore>) {
    let (config, _) = store.config_mut::<GhostGizmos>();
    config.line.width = 4.0;
    config.depth_bias = -1.0;
}

/// The ghost's colour: the simulated machine, translucent.
const GHOST: Color = Color::srgba(0.95, 0.45, 0.05, 0.75);

fn draw_ghost(
    mut gizmos: Gizmos<GhostGizmos>,
    sim: Res<Simulation>,
    playback: Res<Playback>,
    pose: Res<MachinePose>,
    machine: Res<MachineRes>,
) {
    if pose.source != PoseSource::Plan {
        return;
    }
    let Some(s) = sim.sample_at(playback.t) else {
        return;
    };
    let points = arm_points(&machine.0, &s.joints);
    gizmos.linestrip(points.iter().map(|p| bevy_from_base(*p)), GHOST);
    for p in &points {
        gizmos.sphere(Isometry3d::from_translation(bevy_from_base(*p)), 0.12, GHOST);
    }
    gizmos.line(
        bevy_from_base(s.xyz),
        bevy_from_base(s.planned_xyz),
        Color::srgb(0.85, 0.1, 0.1),
    );
}
