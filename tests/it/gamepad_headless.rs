//! Teach and teleop under `MinimalPlugins` + Bevy's input plugin, driven by a synthetic gamepad
//! (a spawned entity, its connection event and raw axis/button events, as gilrs sends them) or
//! by keyboard events, and checked against the core's kinematics and forward hydraulic solve.

// The app (Bevy) is behind the default `gui` feature.
#![cfg(feature = "gui")]

use std::time::Duration;

use approx::assert_relative_eq;
use bevy::input::ButtonState;
use bevy::input::gamepad::{
    GamepadConnection, GamepadConnectionEvent, RawGamepadAxisChangedEvent, RawGamepadButtonChangedEvent,
    RawGamepadEvent,
};
use bevy::input::keyboard::{Key, KeyboardInput};
use bevy::prelude::*;
use hydroplan::app::LogicPlugin;
use hydroplan::app::controller::{ControlMode, OperatorInput, STICK_DEADZONE, SetMode, deadzone};
use hydroplan::app::fences::ActiveFences;
use hydroplan::app::gauges::Gauges;
use hydroplan::app::knots::{EditOutcome, PathEdit, TaughtPath};
use hydroplan::app::planning::{ActivePlan, PlanCommand, PlanStatus, Planner};
use hydroplan::app::playback::{MachinePose, PlaybackCommand};
use hydroplan::app::simulation::{Simulation, SimulationStatus};
use hydroplan::app::teach::{FINE_SPEED_M_S, Teach};
use hydroplan::app::teleop::{Recording, Teleop, TeleopCommand, substeps};
use hydroplan::app::trainee::{TraineeCommand, TraineeRecords};
use hydroplan_core::path::distance;
use hydroplan_core::planner::evaluate_state;
use hydroplan_core::teleop::{TeleopState, teleop_step};
use hydroplan_core::{JointState, Knots, Machine, Preset};

use crate::common::app::{FRAME_S, logic_app, send};
use crate::common::{Scratch, example1};

/// The app's state folder, kept as long as the app (removed with it when the test passes).
#[derive(Resource)]
struct StateDir(#[allow(dead_code)] Scratch);

/// Example 1 in the app's logic with Bevy's input plugin, its state in a folder of its own
/// (`mode` inserted before the first frame where given), after two frames.
fn app_in(name: &str, mode: Option<ControlMode>) -> App {
    let dir = Scratch::new(&format!("pad-{name}"));
    let logic = LogicPlugin {
        preset: Some(example1()),
        state_dir: Some(dir.to_path_buf()),
        ..default()
    };
    let mut app = logic_app(logic, true);
    if let Some(mode) = mode {
        app.insert_resource(mode);
    }
    app.insert_resource(StateDir(dir));
    app.update();
    app.update();
    app
}

/// [`app_in`] in the default mode.
fn app(name: &str) -> App {
    app_in(name, None)
}

fn connect(app: &mut App) -> Entity {
    let pad = app.world_mut().spawn_empty().id();
    let connected = GamepadConnection::Connected {
        name: "Test pad".into(),
        vendor_id: None,
        product_id: None,
    };
    send(app, GamepadConnectionEvent::new(pad, connected));
    pad
}

fn axis(app: &mut App, pad: Entity, a: GamepadAxis, v: f32) {
    app.world_mut()
        .write_message(RawGamepadEvent::Axis(RawGamepadAxisChangedEvent::new(pad, a, v)));
}

fn button(app: &mut App, pad: Entity, b: GamepadButton, v: f32) {
    app.world_mut()
        .write_message(RawGamepadEvent::Button(RawGamepadButtonChangedEvent::new(pad, b, v)));
}

/// Press and release a button: one frame with it down, one with it up.
fn tap(app: &mut App, pad: Entity, b: GamepadButton) {
    button(app, pad, b, 1.0);
    app.update();
    button(app, pad, b, 0.0);
    app.update();
}

fn key(app: &mut App, code: KeyCode, key: Key, state: ButtonState) {
    app.world_mut().write_message(KeyboardInput {
        key_code: code,
        logical_key: key,
        state,
        text: None,
        repeat: false,
        window: Entity::PLACEHOLDER,
    });
}

fn teach_at_knot(app: &mut App, k: usize) {
    send(app, PlaybackCommand::PoseAtKnot(k));
    send(app, SetMode(ControlMode::Teach));
}

fn horizontal_reach(p: &[f64; 3]) -> f64 {
    (p[0] * p[0] + p[1] * p[1]).sqrt()
}

#[test]
fn a_captured_knot_lands_where_the_jog_took_the_end_effector() {
    let mut app = app("capture");
    let machine = Machine::bundled().unwrap();
    let pad = connect(&mut app);
    assert_eq!(
        app.world().resource::<OperatorInput>().gamepads,
        vec!["Test pad".to_string()]
    );
    teach_at_knot(&mut app, 3);
    let start = app.world().resource::<Teach>().xyz;
    let knot3 = app.world().resource::<TaughtPath>().knots[3];
    for i in 0..3 {
        assert_relative_eq!(start[i], knot3[i], epsilon = 1e-9);
    }
    // Full left stick forward for 1 s at fine speed: 0.15 m straight out from the swing axis.
    axis(&mut app, pad, GamepadAxis::LeftStickY, 1.0);
    for _ in 0..20 {
        app.update();
    }
    axis(&mut app, pad, GamepadAxis::LeftStickY, 0.0);
    app.update();
    let teach = app.world().resource::<Teach>().clone();
    assert_eq!(teach.blocked, [false; 3]);
    let moved = horizontal_reach(&teach.xyz) - horizontal_reach(&start);
    assert_relative_eq!(moved, FINE_SPEED_M_S * 20.0 * FRAME_S, max_relative = 0.02);
    assert_relative_eq!(teach.xyz[2], start[2], epsilon = 2e-3);
    assert_relative_eq!(
        teach.xyz[1].atan2(teach.xyz[0]),
        start[1].atan2(start[0]),
        epsilon = 2e-3
    );
    // The drawn machine is the jogged arm.
    assert_eq!(app.world().resource::<MachinePose>().joints, teach.q);
    // South captures it as a new last knot, exactly there, and the core's IK agrees.
    let n = app.world().resource::<TaughtPath>().knots.len();
    tap(&mut app, pad, GamepadButton::South);
    let path = app.world().resource::<TaughtPath>();
    assert_eq!(path.knots.len(), n + 1);
    assert_eq!(path.knots[n], teach.xyz);
    let q = machine.solve_knot(&teach.xyz, n).unwrap();
    for j in 0..3 {
        assert_relative_eq!(q[j], teach.q[j], epsilon = 1e-9);
    }
    // A second press at the same place is refused: too close to the knot just captured.
    tap(&mut app, pad, GamepadButton::South);
    assert_eq!(app.world().resource::<TaughtPath>().knots.len(), n + 1);
    let refusal = app.world().resource::<EditOutcome>().refusal.clone().expect("refused");
    assert!(refusal.reason.contains("mm from knot"), "{}", refusal.reason);
    // East deletes the last knot again (and leaves nothing selected: the next capture appends).
    tap(&mut app, pad, GamepadButton::East);
    assert_eq!(app.world().resource::<TaughtPath>().knots.len(), n);
    assert_eq!(app.world().resource::<TaughtPath>().selected, None);
    // D-pad selects knot 0, and South re-captures it at the jogged point.
    tap(&mut app, pad, GamepadButton::DPadRight);
    assert_eq!(app.world().resource::<TaughtPath>().selected, Some(0));
    tap(&mut app, pad, GamepadButton::South);
    let path = app.world().resource::<TaughtPath>();
    assert_eq!(path.knots.len(), n);
    assert_eq!(path.knots[0], teach.xyz);
}

#[test]
fn jogging_into_a_joint_limit_stops_at_the_limit_without_jumping() {
    let mut app = app("limit");
    let machine = Machine::bundled().unwrap();
    let pad = connect(&mut app);
    teach_at_knot(&mut app, 4);
    // Straight up, trigger fully pressed, for 12 s.
    axis(&mut app, pad, GamepadAxis::RightStickY, 1.0);
    button(&mut app, pad, GamepadButton::RightTrigger2, 1.0);
    let mut last = app.world().resource::<Teach>().xyz;
    let mut still = 0;
    for _ in 0..240 {
        app.update();
        let t = app.world().resource::<Teach>();
        for j in 1..3 {
            let lim = machine.kinematics.limits[j].unwrap();
            assert!(
                t.q[j] >= lim.min && t.q[j] <= lim.max,
                "joint {j} left its limits: {}",
                t.q[j]
            );
        }
        let step = distance(&t.xyz, &last);
        // At most the fast jog speed (0.8 m/s) times the frame, give or take the curvature of
        // the arc the linearised rates trace.
        assert!(
            step <= 0.8 * FRAME_S * 1.01,
            "the end-effector jumped {step} m in one frame"
        );
        still = if step < 1e-9 { still + 1 } else { 0 };
        last = t.xyz;
    }
    let t = app.world().resource::<Teach>().clone();
    let boom = machine.kinematics.limits[1].unwrap();
    assert_relative_eq!(t.q[1], boom.max, epsilon = 1e-9);
    assert!(t.blocked[1]);
    assert!(still > 20, "the arm came to rest against the limits");
    assert!(t.status(&machine).unwrap().contains("boom at its upper limit"));
    // Its position is still a knot the core accepts.
    assert!(machine.solve_knot(&t.xyz, 0).is_ok());
}

#[test]
fn unplugging_the_gamepad_mid_jog_stops_the_motion() {
    let mut app = app("unplug");
    let pad = connect(&mut app);
    teach_at_knot(&mut app, 3);
    axis(&mut app, pad, GamepadAxis::LeftStickX, 1.0);
    for _ in 0..5 {
        app.update();
    }
    let moving = app.world().resource::<Teach>().xyz;
    app.update();
    assert_ne!(app.world().resource::<Teach>().xyz, moving, "the jog was under way");
    send(
        &mut app,
        GamepadConnectionEvent::new(pad, GamepadConnection::Disconnected),
    );
    let stopped = app.world().resource::<Teach>().xyz;
    for _ in 0..10 {
        app.update();
    }
    assert_eq!(app.world().resource::<Teach>().xyz, stopped);
    assert!(app.world().resource::<OperatorInput>().gamepads.is_empty());
    // Plugged in again (a new gamepad entity): it jogs again without a restart.
    let pad = connect(&mut app);
    axis(&mut app, pad, GamepadAxis::LeftStickX, -1.0);
    for _ in 0..3 {
        app.update();
    }
    assert_ne!(app.world().resource::<Teach>().xyz, stopped);
}

#[test]
fn the_keyboard_does_what_the_gamepad_does() {
    let mut app = app("keys");
    teach_at_knot(&mut app, 3);
    let start = app.world().resource::<Teach>().xyz;
    key(
        &mut app,
        KeyCode::KeyW,
        Key::Character("w".into()),
        ButtonState::Pressed,
    );
    for _ in 0..20 {
        app.update();
    }
    key(
        &mut app,
        KeyCode::KeyW,
        Key::Character("w".into()),
        ButtonState::Released,
    );
    app.update();
    let teach = app.world().resource::<Teach>().clone();
    assert_relative_eq!(
        horizontal_reach(&teach.xyz) - horizontal_reach(&start),
        FINE_SPEED_M_S * 20.0 * FRAME_S,
        max_relative = 0.02
    );
    let n = app.world().resource::<TaughtPath>().knots.len();
    key(&mut app, KeyCode::Enter, Key::Enter, ButtonState::Pressed);
    app.update();
    key(&mut app, KeyCode::Enter, Key::Enter, ButtonState::Released);
    app.update();
    let path = app.world().resource::<TaughtPath>();
    assert_eq!(path.knots.len(), n + 1);
    assert_eq!(path.knots[n], teach.xyz);
}

/// Teleop at knot 3 for one frame with these stick values and payload; the steady-state joint
/// velocities the valves deliver (rad/s) and the app, for more checks.
fn teleop_once(payload_kg: f64, left: Vec2, right: Vec2) -> (App, [f64; 3]) {
    let mut app = app("teleop");
    let pad = connect(&mut app);
    send(&mut app, PathEdit::SetPayload(payload_kg));
    send(&mut app, PlaybackCommand::PoseAtKnot(3));
    axis(&mut app, pad, GamepadAxis::LeftStickX, left.x);
    axis(&mut app, pad, GamepadAxis::LeftStickY, left.y);
    axis(&mut app, pad, GamepadAxis::RightStickY, right.y);
    send(&mut app, SetMode(ControlMode::Teleop));
    let qd = app
        .world()
        .resource::<Teleop>()
        .last
        .as_ref()
        .expect("a teleop step")
        .circuit
        .joint_velocity;
    (app, qd)
}

#[test]
fn the_panels_mouse_levers_drive_like_the_sticks() {
    let (_, by_stick) = teleop_once(0.0, Vec2::new(0.0, 1.0), Vec2::ZERO);
    let mut app = app("levers");
    send(&mut app, PlaybackCommand::PoseAtKnot(3));
    send(&mut app, TeleopCommand::SetPanelLevers([0.0, 0.0, 1.0]));
    send(&mut app, SetMode(ControlMode::Teleop));
    let by_mouse = app.world().resource::<Teleop>().last.as_ref().unwrap().state.qd;
    assert_eq!(by_mouse, by_stick);
    assert!(by_mouse[2] > 0.0);
}

#[test]
fn in_teleop_swing_demand_slows_the_stick_and_payload_slows_the_boom() {
    // ISO: left stick y = stick (forward = out), left x = swing; right y = boom (back = up).
    let stick = |swing: f32| teleop_once(0.0, Vec2::new(swing, 1.0), Vec2::ZERO).1[2];
    let (alone, half, full) = (stick(0.0), stick(-0.6), stick(-1.0));
    assert!(alone > 0.0, "stick out moves θ3 up: {alone}");
    assert!(
        alone > half && half > full,
        "more swing, slower stick: {alone} {half} {full}"
    );
    let boom = |kg: f64| teleop_once(kg, Vec2::ZERO, Vec2::new(0.0, -1.0)).1[1];
    let (empty, loaded) = (boom(0.0), boom(3000.0));
    assert!(
        empty > loaded && loaded > 0.0,
        "payload slows the boom: {empty} {loaded}"
    );
}

#[test]
fn teleop_velocities_are_the_cores_forward_solve_and_the_gauges_its_operating_point() {
    let machine = Machine::bundled().unwrap();
    let (app, _) = teleop_once(500.0, Vec2::new(-1.0, 0.8), Vec2::new(0.0, -0.5));
    let tp = app.world().resource::<Teleop>();
    let step = tp.last.unwrap();
    // The same step computed by the core directly from the state before it.
    let q0 = machine
        .solve_knot(&app.world().resource::<TaughtPath>().knots[3], 3)
        .unwrap();
    let chain = machine.chain_with_payload(500.0);
    let mut st = TeleopState { q: q0, qd: [0.0; 3] };
    // The sticks after their deadzone, through the ISO pattern: swing, boom, stick.
    let dz = |v: f32| f64::from(deadzone(Vec2::new(v, 0.0), STICK_DEADZONE).x);
    let spools = [1.0, dz(0.5), dz(0.8)];
    let n = substeps(FRAME_S);
    assert!(n >= 2, "a frame is split into steps");
    let mut expected = None;
    for _ in 0..n {
        let s = teleop_step(
            &machine.hydraulics,
            &machine.kinematics,
            &chain,
            &st,
            spools,
            FRAME_S / n as f64,
        );
        st = s.state;
        expected = Some(s);
    }
    let expected = expected.unwrap();
    assert_eq!(step.spools, spools);
    for j in 0..3 {
        assert_relative_eq!(step.state.qd[j], expected.state.qd[j], epsilon = 1e-12);
        assert_relative_eq!(step.state.q[j], expected.state.q[j], epsilon = 1e-12);
    }
    assert_eq!(app.world().resource::<MachinePose>().joints, step.state.q);
    // The gauges show that step through the core's model: the arm as the valves move it, and
    // the circuit's operating point for what the levers ask (each lever's velocity on its own),
    // quasi-steady like the step's loads.
    let g = app.world().resource::<Gauges>().reading.clone().expect("live gauges");
    assert!(g.live);
    let moving = JointState {
        pos: step.state.q,
        vel: step.state.qd,
        acc: [0.0; 3],
    };
    let asked = evaluate_state(
        &machine,
        &chain,
        g.t,
        JointState {
            vel: step.alone,
            ..moving
        },
    );
    assert_eq!(g.sample.state, moving);
    assert_eq!(g.sample.hydraulics, asked.hydraulics);
    assert_eq!(g.sample.q_desired, asked.q_desired);
    // Those desired flows are the ones the step found for each lever alone.
    for j in 0..3 {
        assert_relative_eq!(
            g.sample.q_desired[j],
            step.q_alone[j],
            epsilon = 1e-12,
            max_relative = 1e-9
        );
    }
    assert_eq!(g.payload_kg, 500.0);
}

#[test]
fn a_recorded_teleop_run_is_timed_and_compared_with_the_optimum() {
    let mut app = app("record");
    let machine = Machine::bundled().unwrap();
    // A swing-only path of 0.6 rad: drive it with full swing.
    let q0 = [0.0, 0.1, -1.4];
    let q1 = [0.6, 0.1, -1.4];
    let preset = Preset {
        name: None,
        description: None,
        payload_kg: 0.0,
        knots: Knots::Joint(vec![q0, q1]),
        scene: Default::default(),
        knot_tolerance_m: None,
    };
    send(&mut app, PathEdit::Load(preset));
    send(&mut app, PlanCommand::Start);
    let mut frames = 0;
    while !matches!(app.world().resource::<Planner>().status, PlanStatus::Finished { .. }) {
        frames += 1;
        assert!(frames < 4000, "planning did not finish");
        std::thread::sleep(Duration::from_millis(5));
        app.update();
    }
    // The twin flies every plan: the run is scored against the plan as the machine flies it.
    while !matches!(
        app.world().resource::<Simulation>().status,
        SimulationStatus::Done(_) | SimulationStatus::Failed(_)
    ) {
        frames += 1;
        assert!(frames < 8000, "the flight did not finish");
        std::thread::sleep(Duration::from_millis(5));
        app.update();
    }
    let optimum = {
        let plan = app.world().resource::<ActivePlan>().plan.clone().unwrap();
        // Where the flight never comes to rest at the last knot, the plan's own time.
        app.world()
            .resource::<Simulation>()
            .arrival_of(&plan)
            .unwrap_or(plan.duration())
    };
    let pad = connect(&mut app);
    send(&mut app, TraineeCommand::SignIn("Ada".into()));
    send(&mut app, SetMode(ControlMode::Teleop));
    send(&mut app, TeleopCommand::ToggleRecording);
    assert!(matches!(
        app.world().resource::<Teleop>().recording,
        Recording::Armed { .. }
    ));
    let start = app.world().resource::<Teleop>().state.q;
    for j in 0..3 {
        assert_relative_eq!(start[j], q0[j], epsilon = 1e-9);
    }
    // An operator easing in: swing lever proportional to what is left (θ1 rising = stick left).
    let mut frames = 0;
    while !matches!(app.world().resource::<Teleop>().recording, Recording::Done { .. }) {
        frames += 1;
        assert!(
            frames < 600,
            "the run never arrived: {:?} {:?}",
            app.world().resource::<Teleop>().state,
            app.world().resource::<Teleop>().recording
        );
        let left = q1[0] - app.world().resource::<Teleop>().state.q[0];
        axis(
            &mut app,
            pad,
            GamepadAxis::LeftStickX,
            (-10.0 * left).clamp(-1.0, 1.0) as f32,
        );
        app.update();
    }
    let Recording::Done {
        operator_s,
        optimum_s,
        energy_j,
        fuel_g,
    } = app.world().resource::<Teleop>().recording.clone()
    else {
        unreachable!()
    };
    // The run's pump work lies between the open centres' stand-by (both pumps at full flow through
    // the neutral centres) and the pumps' power limit, over the run; its fuel between the
    // engine's rates at those two powers.
    let h = &machine.hydraulics;
    let standby = h.pump.max_flow() * 2.0 * 1.0e6;
    let (low, high) = (standby * operator_s, h.pump.power() * operator_s);
    assert!(
        energy_j > low && energy_j <= high * 1.001,
        "{energy_j} J outside {low} .. {high}"
    );
    let (f_low, f_high) = (
        machine.engine.fuel_rate_g_per_s(standby) * operator_s,
        machine.engine.fuel_rate_g_per_s(h.pump.power()) * operator_s,
    );
    assert!(
        fuel_g > f_low && fuel_g <= f_high * 1.001,
        "{fuel_g} g outside {f_low} .. {f_high}"
    );
    eprintln!("swing-only run of 0.6 rad: operator {operator_s:.2} s, planned optimum {optimum:.2} s");
    assert_eq!(optimum_s, Some(optimum));
    // The clock ran from the first move to the stop within the tolerance: frames × frame time.
    assert_relative_eq!(operator_s, f64::from(frames - 1) * FRAME_S, epsilon = FRAME_S + 1e-9);
    assert!(
        app.world()
            .resource::<Teleop>()
            .state
            .qd
            .iter()
            .all(|v| v.abs() < hydroplan::app::teleop::REST_SPEED_RAD_S)
    );
    let end = machine.forward(&app.world().resource::<Teleop>().state.q);
    let target = machine.forward(&q1);
    assert!(distance(&end, &target) <= hydroplan::app::teleop::ARRIVE_TOLERANCE_M);
    // Its score card: the run's samples from the first drive step after the clock started, so
    // its time is the operator's less at most two frames, set against the plan's optimum.
    let card = app.world().resource::<Teleop>().score.clone().expect("a score card");
    assert!(
        (card.time_s - operator_s).abs() <= 2.0 * FRAME_S + 1e-9,
        "{} vs {operator_s}",
        card.time_s
    );
    assert_relative_eq!(card.optimal_time_s, optimum, max_relative = 1e-9);
    assert_relative_eq!(card.ratio, card.time_s / optimum, max_relative = 1e-12);
    assert!(card.arrived);
    assert_eq!(card.lever_reversals[1], 0, "the boom lever never moved");
    // Stored under the trainee signed in, and read back from the file.
    app.update();
    let records = app.world().resource::<TraineeRecords>();
    assert_eq!(records.stored, 1);
    let db = hydroplan::records::Records::open(&records.path).unwrap();
    let runs = db.runs_of("Ada").unwrap();
    assert_eq!(runs.len(), 1);
    assert_relative_eq!(runs[0].ratio, card.ratio, max_relative = 1e-12);
    assert_eq!(records.history.len(), 1);
}

/// Example 1 under a ceiling 1.5 m above the arm's highest part at the first knot: the fences'
/// braking distance and stop tolerance are the machine's defaults.
fn under_a_ceiling(machine: &Machine) -> Preset {
    let mut p = Preset::open("example1_pick_and_place", None).unwrap();
    let high = 100.0;
    p.scene.fences = hydroplan_core::FenceSpec {
        ceiling_z_m: Some(high),
        ..Default::default()
    };
    let first = machine.solve_knot(&p.knots.xyz(&machine.kinematics)[0], 0).unwrap();
    let fences = hydroplan_core::fences::Fences::new(machine, &p.scene).unwrap();
    let top = high - fences.nearest(machine, &first).unwrap().distance_m;
    p.scene.fences.ceiling_z_m = Some(top + 1.5);
    p
}

/// Updates until the drawn pose has stayed put for 20 frames; the frames taken.
fn until_still(app: &mut App, limit: usize) -> usize {
    let mut still = 0;
    let mut last = app.world().resource::<MachinePose>().joints;
    for frame in 0..limit {
        app.update();
        let now = app.world().resource::<MachinePose>().joints;
        still = if now == last { still + 1 } else { 0 };
        last = now;
        if still >= 20 {
            return frame;
        }
    }
    panic!("the arm never stopped in {limit} frames");
}

#[test]
fn a_fence_stops_a_teleop_lever_and_a_jog_within_the_stop_tolerance() {
    let machine = Machine::bundled().unwrap();
    let tol = machine.fence_defaults.stop_tolerance_m;
    for mode in [ControlMode::Teleop, ControlMode::Teach] {
        let mut app = app("fence");
        send(&mut app, PathEdit::Load(under_a_ceiling(&machine)));
        let pad = connect(&mut app);
        send(&mut app, SetMode(mode));
        let before = app.world().resource::<ActiveFences>().nearest.clone().expect("a fence");
        assert_eq!(before.name, "ceiling");
        assert!(before.distance_m > 1.0, "{before:?}");
        match mode {
            // Boom up at full lever.
            ControlMode::Teleop => send(&mut app, TeleopCommand::SetPanelLevers([0.0, 1.0, 0.0])),
            // The grapple straight up at full speed.
            _ => axis(&mut app, pad, GamepadAxis::RightStickY, 1.0),
        }
        let frames = until_still(&mut app, 2000);
        let near = app.world().resource::<ActiveFences>().nearest.clone().unwrap();
        eprintln!(
            "{mode:?}: stopped {:.4} m below the {} after {frames} frames",
            near.distance_m, near.name
        );
        assert_eq!(near.name, "ceiling");
        assert!(
            near.distance_m >= 0.0 && near.distance_m <= tol + 1e-3,
            "{near:?}, tolerance {tol}"
        );
    }
}

#[test]
fn opening_in_teach_or_teleop_starts_from_a_valid_pose() {
    let machine = Machine::bundled().unwrap();
    for mode in [ControlMode::Teach, ControlMode::Teleop] {
        let app = app_in(&format!("open-{mode:?}"), Some(mode));
        let first = machine
            .solve_knot(&app.world().resource::<TaughtPath>().knots[0], 0)
            .unwrap();
        let q = match mode {
            ControlMode::Teach => app.world().resource::<Teach>().q,
            _ => app.world().resource::<Teleop>().state.q,
        };
        assert_eq!(
            q, first,
            "{mode:?} starts at the first knot, not at an out-of-limit default"
        );
        assert_eq!(app.world().resource::<MachinePose>().joints, first);
    }
}

#[test]
fn back_in_mouse_mode_the_drawn_pose_follows_the_knots_again() {
    let mut app = app("back");
    let machine = Machine::bundled().unwrap();
    let pad = connect(&mut app);
    teach_at_knot(&mut app, 3);
    axis(&mut app, pad, GamepadAxis::LeftStickY, 1.0);
    for _ in 0..5 {
        app.update();
    }
    axis(&mut app, pad, GamepadAxis::LeftStickY, 0.0);
    app.update();
    assert_eq!(
        app.world().resource::<MachinePose>().joints,
        app.world().resource::<Teach>().q
    );
    send(&mut app, SetMode(ControlMode::Mouse));
    send(&mut app, PathEdit::Select(Some(5)));
    let knot5 = machine
        .solve_knot(&app.world().resource::<TaughtPath>().knots[5], 5)
        .unwrap();
    assert_eq!(app.world().resource::<MachinePose>().joints, knot5);
}
