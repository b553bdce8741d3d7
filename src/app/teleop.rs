//! Teleop mode: the sticks are the valve levers (ISO or SAE pattern) and the machine moves with
//! the velocities the core's forward steady-state solve delivers for those spools, reached at
//! the accelerations the relief-limited actuators allow ([`teleop_step`]: pump limit,
//! swing-over-stick priority, payload, inertia), so full swing plus full stick shows the stick
//! slowing (Fig. 3.17). North records a run from the path's first knot until the machine stops
//! at its last and compares its time with the planned optimum ("operator vs optimum").

use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use hydroplan_core::dynamics::Chain;
use hydroplan_core::path::distance;
use hydroplan_core::spline::JointState;
use hydroplan_core::teleop::{TeleopState, TeleopStep, teleop_step};
use hydroplan_core::{Optimum, RecordedRun, RunSample, ScoreCard, ScoreOptions, score};

use super::controller::{ControlMode, ControllerFrame, ControllerRead, OperatorInput, Press};
use super::evaluation::CrossoverMachine;
use super::fences::ActiveFences;
use super::knots::TaughtPath;
use super::planning::{ActivePlan, Planner};
use super::playback::{MachinePose, PoseSource, start_pose};
use super::simulation::Simulation;
use super::{AppSystems, MachineRes, Notices};

/// A recorded run has arrived when the end-effector is this close to the last knot (m): about
/// a grapple's opening, where an operator would start to close it...
pub const ARRIVE_TOLERANCE_M: f64 = 0.25;
/// ... and every joint has come to rest, slower than this (rad/s, 0.5°/s), as the planned
/// rest-to-rest motion does.
pub const REST_SPEED_RAD_S: f64 = 0.5 * std::f64::consts::PI / 180.0;
/// Longest teleop integration step (s); longer frames are split so a slow frame never jumps.
const MAX_STEP_S: f64 = 0.02;
/// Longest frame integrated at all (s): after a stall the machine does not leap.
const MAX_FRAME_S: f64 = 0.25;

/// Which stick moves which joint, as on real excavators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LeverPattern {
    /// ISO (excavator): left stick swing (x) and stick (y, forward = out); right stick boom
    /// (y, forward = down).
    #[default]
    Iso,
    /// SAE (backhoe): left stick swing (x) and boom (y, forward = down); right stick stick
    /// (y, forward = out).
    Sae,
}

impl LeverPattern {
    /// Name shown in the panel.
    pub fn label(self) -> &'static str {
        match self {
            Self::Iso => "ISO (left: swing + stick, right: boom)",
            Self::Sae => "SAE (left: swing + boom, right: stick)",
        }
    }

    /// Spool commands (swing, boom, stick; −1 … 1, positive towards larger θ) for the sticks.
    /// Stick right swings right (clockwise from above, θ1 falling); forward on the boom lever
    /// lowers the boom (θ2 falling); forward on the stick lever swings the stick out (θ3 rising).
    pub fn spools(self, input: &OperatorInput) -> [f64; 3] {
        let (lx, ly, ry) = (
            f64::from(input.left.x),
            f64::from(input.left.y),
            f64::from(input.right.y),
        );
        match self {
            Self::Iso => [-lx, -ry, ly],
            Self::Sae => [-lx, -ly, ry],
        }
    }
}

/// Where a recorded run stands.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Recording {
    /// Not recording.
    #[default]
    Off,
    /// The machine waits at the first knot; the clock starts with the first lever movement.
    Armed {
        /// The last knot (m).
        target: [f64; 3],
    },
    /// The clock runs until the machine stops at the last knot.
    Running {
        /// Teleop clock at the start (s).
        start_t: f64,
        /// The last knot (m).
        target: [f64; 3],
        /// Pump work so far, ∫ (P1 + P2) Q dt of the steady-state circuit at the levers (J).
        energy_j: f64,
        /// Fuel so far, from the engine's map at that pump power (g).
        fuel_g: f64,
    },
    /// The run arrived.
    Done {
        /// The operator's time from first lever movement to arrival (s).
        operator_s: f64,
        /// The planned optimum on the same knots, if the active plan is for this path (s).
        optimum_s: Option<f64>,
        /// Pump work over the run (J).
        energy_j: f64,
        /// Fuel over the run (g).
        fuel_g: f64,
    },
}

/// What the teleop panel (or a test) asks for.
#[derive(Message, Debug, Clone, Copy, PartialEq)]
pub enum TeleopCommand {
    /// Use this lever pattern.
    SetPattern(LeverPattern),
    /// The panel's lever sliders (swing, boom, stick; −1 … 1), added to the sticks: a trainer
    /// without a gamepad drives with the mouse.
    SetPanelLevers([f64; 3]),
    /// Start recording (the machine goes to the first knot), or stop the run in progress.
    ToggleRecording,
}

/// The driven machine.
#[derive(Resource, Debug, Clone, Default)]
pub struct Teleop {
    /// Joint angles and velocities.
    pub state: TeleopState,
    /// Teleop clock (s).
    pub t: f64,
    /// The last step: spools, loads, circuit, what each lever alone would give.
    pub last: Option<TeleopStep>,
    /// Lever pattern.
    pub pattern: LeverPattern,
    /// The panel's lever sliders (swing, boom, stick; −1 … 1), added to the sticks' commands.
    pub panel_levers: [f64; 3],
    /// Operator-versus-optimum run.
    pub recording: Recording,
    /// The run being recorded (or the last one): one sample per drive step, and its fence
    /// breaches (entries past a fence).
    pub run: RecordedRun,
    /// Whether the arm was past a fence at the last frame (a breach is counted on entry).
    in_breach: bool,
    /// The last arrived run's score card against the plan of its path (none without a current plan).
    pub score: Option<ScoreCard>,
    /// The levers as the operator holds them (swing, boom, stick; −1 … 1), before the fences.
    pub levers: [f64; 3],
    /// The fence that scales the levers down now, if any.
    pub fence: Option<String>,
    /// Whether `state` has been taken from the drawn pose since teleop was entered.
    pub started: bool,
}

pub(super) fn plugin(app: &mut App) {
    app.init_resource::<Teleop>()
        .add_message::<TeleopCommand>()
        .add_systems(
            Update,
            (commands, drive)
                .chain()
                .in_set(AppSystems::Input)
                .in_set(ControllerRead),
        );
}

/// Equal integration steps a frame of `frame` s is split into (none for an empty frame).
pub fn substeps(frame: f64) -> usize {
    if frame > 0.0 {
        (frame / MAX_STEP_S).ceil() as usize
    } else {
        0
    }
}

fn commands(
    mut cmds: MessageReader<TeleopCommand>,
    input: Res<OperatorInput>,
    mode: Res<ControlMode>,
    path: Res<TaughtPath>,
    mut teleop: ResMut<Teleop>,
    mut pose: ResMut<MachinePose>,
    mut notices: ResMut<Notices>,
) {
    let mut toggle = *mode == ControlMode::Teleop && input.just(Press::Record);
    for c in cmds.read() {
        match c {
            TeleopCommand::SetPattern(p) => teleop.pattern = *p,
            TeleopCommand::SetPanelLevers(l) => {
                teleop.panel_levers = l.map(|v| if v.is_finite() { v.clamp(-1.0, 1.0) } else { 0.0 })
            }
            TeleopCommand::ToggleRecording => toggle = !toggle,
        }
    }
    if !toggle {
        return;
    }
    if *mode != ControlMode::Teleop {
        notices.push("switch to Teleop mode (F3) to record a run");
        return;
    }
    if matches!(teleop.recording, Recording::Armed { .. } | Recording::Running { .. }) {
        teleop.recording = Recording::Off;
        notices.push("recording stopped");
        return;
    }
    let (Some(Ok(first)), Some(target)) = (path.joints.first(), path.knots.last().copied()) else {
        notices.push("cannot record: the path's first knot has no valid joint angles");
        return;
    };
    if path.knots.len() < 2 {
        notices.push("cannot record: the path needs a first and a last knot");
        return;
    }
    teleop.state = TeleopState {
        q: *first,
        qd: [0.0; 3],
    };
    teleop.started = true;
    teleop.recording = Recording::Armed { target };
    pose.source = PoseSource::Live;
    pose.joints = *first;
    notices.push(format!(
        "recording: drive from knot 0 to knot {} (within {:.0} mm); the clock starts with your first move",
        path.knots.len() - 1,
        ARRIVE_TOLERANCE_M * 1e3
    ));
}

/// What the drive reads besides the controller: the machine, the path, the plan to compare with,
/// the planning options (the cross-overs on or off).
#[derive(SystemParam)]
struct DriveContext<'w> {
    machine: Res<'w, MachineRes>,
    path: Res<'w, TaughtPath>,
    active: Res<'w, ActivePlan>,
    planner: Res<'w, Planner>,
    fences: Res<'w, ActiveFences>,
    /// The dynamic twin's flight of the active plan: the optimum a run is scored against is
    /// the plan as flown.
    sim: Res<'w, Simulation>,
}

/// The chain for the payload and the circuit for the cross-over setting last driven with, kept
/// between frames and rebuilt when either changes.
#[derive(Default)]
struct DriveCache {
    chain: Option<(f64, Chain)>,
    circuit: CrossoverMachine,
}

fn drive(
    controller: ControllerFrame,
    context: DriveContext,
    mut teleop: ResMut<Teleop>,
    mut pose: ResMut<MachinePose>,
    mut notices: ResMut<Notices>,
    mut cache: Local<DriveCache>,
) {
    let ControllerFrame { mode, input, time } = controller;
    let DriveContext {
        machine,
        path,
        active,
        planner,
        fences,
        sim,
    } = context;
    let DriveCache { chain, circuit } = &mut *cache;
    if *mode != ControlMode::Teleop {
        if teleop.started {
            teleop.started = false;
            teleop.last = None;
            teleop.recording = Recording::Off;
        }
        return;
    }
    if !teleop.started {
        teleop.state = TeleopState {
            q: start_pose(&machine, &pose, &path),
            qd: [0.0; 3],
        };
        teleop.started = true;
    }
    if chain.as_ref().is_none_or(|(kg, _)| *kg != path.payload_kg) {
        *chain = Some((path.payload_kg, machine.chain_with_payload(path.payload_kg)));
    }
    let Some((_, chain)) = chain.as_ref() else { return };
    // The circuit as the planning options say: the cross-overs on or off overrides the file.
    let hydraulics = &circuit.get(&machine.0, planner.options.crossover).hydraulics;
    let sticks = teleop.pattern.spools(&input);
    let levers: [f64; 3] = std::array::from_fn(|j| (sticks[j] + teleop.panel_levers[j]).clamp(-1.0, 1.0));
    // Within the fences: the valves deliver less near one and nothing towards it at it.
    let (spools, fence) = match fences.fences.as_ref() {
        Some(f) => {
            let (s, scale) = f.teleop_spools(&machine.0, chain, &teleop.state, levers);
            (s, scale.fence.filter(|_| scale.factor < 1.0))
        }
        None => (levers, None),
    };
    teleop.levers = levers;
    teleop.fence = fence;
    let frame = time.delta_secs_f64().min(MAX_FRAME_S);
    let steps = substeps(frame);
    let dt = frame / steps as f64;
    let mut last = None;
    for _ in 0..steps {
        let before = teleop.state;
        let step = teleop_step(hydraulics, &machine.kinematics, chain, &teleop.state, spools, dt);
        teleop.state = step.state;
        teleop.t += dt;
        let tp = &mut *teleop;
        if let Recording::Running { energy_j, fuel_g, .. } = &mut tp.recording {
            let c = &step.circuit;
            let power = (c.p1 + c.p2) * c.q_pump;
            *energy_j += power * dt;
            *fuel_g += machine.engine.fuel_rate_g_per_s(power) * dt;
            let state = JointState {
                pos: step.state.q,
                vel: step.state.qd,
                acc: std::array::from_fn(|j| (step.state.qd[j] - before.qd[j]) / dt),
            };
            let tip = machine.stability.margin_at(chain, &state);
            let at = machine.forward(&step.state.q);
            let sample = RunSample::from_teleop(tp.t, &step, levers, at, tip, hydraulics);
            tp.run.samples.push(sample);
        }
        last = Some(step);
    }
    // An empty frame still shows the circuit at these levers.
    teleop.last =
        Some(last.unwrap_or_else(|| teleop_step(hydraulics, &machine.kinematics, chain, &teleop.state, spools, 0.0)));
    pose.source = PoseSource::Live;
    if pose.joints != teleop.state.q {
        pose.joints = teleop.state.q;
    }
    // Operator versus optimum.
    let xyz = machine.forward(&teleop.state.q);
    let t = teleop.t;
    match teleop.recording.clone() {
        Recording::Armed { target } if levers.iter().any(|s| *s != 0.0) => {
            teleop.run = RecordedRun::default();
            teleop.score = None;
            teleop.recording = Recording::Running {
                start_t: t,
                target,
                energy_j: 0.0,
                fuel_g: 0.0,
            }
        }
        Recording::Running {
            start_t,
            target,
            energy_j,
            fuel_g,
        } => {
            if let Some(f) = fences.fences.as_ref() {
                let past = !f.breached(&machine.0, &teleop.state.q).is_empty();
                if past && !teleop.in_breach {
                    teleop.run.fence_breaches += 1;
                }
                teleop.in_breach = past;
            }
            let d = distance(&xyz, &target);
            let at_rest = teleop.state.qd.iter().all(|v| v.abs() < REST_SPEED_RAD_S);
            if d <= ARRIVE_TOLERANCE_M && at_rest {
                let operator_s = t - start_t;
                let current = active
                    .plan
                    .as_ref()
                    .filter(|_| !active.is_stale(&path) && active.demo.is_none());
                let optimum = current.map(|p| Optimum::of_plan(p).with_flown_arrival(sim.arrival_of(p)));
                let optimum_s = optimum.as_ref().map(Optimum::target_time_s);
                teleop.score = optimum.as_ref().and_then(|o| {
                    score(&teleop.run, o, &ScoreOptions::default())
                        .map_err(|e| notices.push(format!("the run could not be scored: {e}")))
                        .ok()
                });
                notices.push(match (optimum_s, current) {
                    (Some(o), Some(p)) if sim.arrival_of(p).is_some() => format!(
                        "arrived in {operator_s:.2} s; the machine flies the optimum in {o:.2} s ({:+.0} %; planned {:.2} s)",
                        (operator_s / o - 1.0) * 100.0,
                        p.duration()
                    ),
                    (Some(o), _) => format!(
                        "arrived in {operator_s:.2} s; the planned optimum is {o:.2} s ({:+.0} %)",
                        (operator_s / o - 1.0) * 100.0
                    ),
                    (None, _) => format!("arrived in {operator_s:.2} s; plan this path to compare with the optimum"),
                });
                teleop.recording = Recording::Done {
                    operator_s,
                    optimum_s,
                    energy_j,
                    fuel_g,
                };
            }
        }
        _ => {}
    }
}
