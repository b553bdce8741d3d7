//! The app's logic under `MinimalPlugins`, no window: the same messages the mouse and the panels
//! send, and the values the scene and the gauges show, checked against the core.

// The app (Bevy) is behind the default `gui` feature.
#![cfg(feature = "gui")]

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use approx::assert_relative_eq;
use bevy::prelude::*;
use hydroplan::app::LogicPlugin;
use hydroplan::app::comparison::{CompareCommand, CompareWith, Comparison, Other};
use hydroplan::app::gauges::Gauges;
use hydroplan::app::knots::{EditOutcome, PathEdit, PathPreview, TaughtPath};
use hydroplan::app::planning::{ActivePlan, PlanCommand, PlanStatus, Planner, PlannerFn, PlanningTask, WhatIf};
use hydroplan::app::playback::{MachinePose, Playback, PlaybackCommand};
use hydroplan::app::routing::{RouteCommand, RouteSearch, RouteStatus, grapple_points};
use hydroplan::app::simulation::{Simulation, SimulationCommand, SimulationStatus};
use hydroplan_core::{Knots, Machine, PlanOptions, Preset};

use crate::common::app::{FRAME_S, logic_app, send};
use crate::common::{Scratch, example1};

/// The app's logic on `preset` with its state in `state_dir`, after its first frame.
fn app(preset: Option<PathBuf>, state_dir: &Path) -> App {
    let logic = LogicPlugin {
        preset,
        state_dir: Some(state_dir.to_path_buf()),
        ..default()
    };
    let mut app = logic_app(logic, false);
    app.update();
    app
}

/// Updates until `done` holds, sleeping a little so the planner thread gets the CPU.
fn update_until(app: &mut App, what: &str, limit: Duration, done: impl Fn(&mut App) -> bool) {
    let start = Instant::now();
    while !done(app) {
        assert!(start.elapsed() < limit, "timed out after {limit:?} waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
        app.update();
    }
}

fn tasks(app: &mut App) -> usize {
    app.world_mut().query::<&PlanningTask>().iter(app.world()).count()
}

/// Options that keep the simplex busy for a long time, for the cancellation tests.
fn slow_options() -> PlanOptions {
    PlanOptions {
        eps1: 1e-14,
        eps2: 1e-14,
        runs: 8,
        max_evaluations: 1_000_000,
        ..PlanOptions::default()
    }
}

#[test]
fn a_loaded_preset_gives_its_knots_solved_by_the_core() {
    let dir = Scratch::new("app-load");
    let mut app = app(Some(example1()), &dir);
    let machine = Machine::bundled().unwrap();
    let Knots::Cartesian(expected) = Preset::load(&example1()).unwrap().knots else {
        panic!("example 1 is Cartesian")
    };
    let path = app.world().resource::<TaughtPath>();
    assert_eq!(path.knots, expected);
    for (i, p) in expected.iter().enumerate() {
        assert_eq!(path.joints[i].as_ref().unwrap(), &machine.solve_knot(p, i).unwrap());
    }
    // The preview runs from the first knot to the last.
    let preview = app.world().resource::<PathPreview>();
    assert!(preview.problem.is_none(), "{:?}", preview.problem);
    assert!(preview.points.len() > expected.len());
    assert_relative_eq!(preview.points[0][0], expected[0][0], epsilon = 1e-9);
    let last = preview.points[preview.points.len() - 1];
    assert_relative_eq!(last[2], expected[expected.len() - 1][2], epsilon = 1e-9);
    // Opening is not an edit: nothing is autosaved yet.
    assert!(!dir.join("last_path.toml").exists());
    // The pose shown before planning is the first knot's.
    app.update();
    assert_eq!(
        app.world().resource::<MachinePose>().joints,
        machine.solve_knot(&expected[0], 0).unwrap()
    );
}

#[test]
fn dragging_a_knot_moves_it_saves_it_and_undoes_in_one_step() {
    let dir = Scratch::new("app-drag");
    let mut app = app(Some(example1()), &dir);
    let machine = Machine::bundled().unwrap();
    let original = app.world().resource::<TaughtPath>().knots[3];
    let mut to = original;
    for _ in 0..4 {
        to[0] += 0.1;
        to[1] -= 0.05;
        send(
            &mut app,
            PathEdit::Move {
                knot: 3,
                to,
                drag: true,
            },
        );
    }
    send(&mut app, PathEdit::EndDrag);
    let path = app.world().resource::<TaughtPath>();
    assert_eq!(path.knots[3], to);
    assert_eq!(path.joints[3].as_ref().unwrap(), &machine.solve_knot(&to, 3).unwrap());
    assert_eq!(path.selected, Some(3));
    // The machine is shown at the dragged knot.
    assert_eq!(
        app.world().resource::<MachinePose>().joints,
        machine.solve_knot(&to, 3).unwrap()
    );
    // Saved on the edit, in the preset format.
    let saved = Preset::load(&dir.join("last_path.toml")).unwrap();
    let Knots::Cartesian(k) = saved.knots else {
        panic!("saved as Cartesian")
    };
    assert_eq!(k[3], to);
    // The whole drag is one undo step.
    send(&mut app, PathEdit::Undo);
    assert_eq!(app.world().resource::<TaughtPath>().knots[3], original);
    let Knots::Cartesian(k) = Preset::load(&dir.join("last_path.toml")).unwrap().knots else {
        panic!()
    };
    assert_eq!(k[3], original, "undo is saved too");
    send(&mut app, PathEdit::Redo);
    assert_eq!(app.world().resource::<TaughtPath>().knots[3], to);
}

#[test]
fn unreachable_and_out_of_limit_moves_are_refused_and_the_knot_stays() {
    let dir = Scratch::new("app-refuse");
    let mut app = app(Some(example1()), &dir);
    let machine = Machine::bundled().unwrap();
    let before = app.world().resource::<TaughtPath>().knots.clone();
    let revision = app.world().resource::<TaughtPath>().revision;
    // Beyond the arm's reach, then within reach but with the boom above its 45° limit.
    for bad in [[20.0, 0.0, 0.0], [1.0, 0.0, 6.0]] {
        let expected = machine.solve_knot(&bad, 2).unwrap_err().to_string();
        send(
            &mut app,
            PathEdit::Move {
                knot: 2,
                to: bad,
                drag: true,
            },
        );
        let path = app.world().resource::<TaughtPath>();
        assert_eq!(path.knots, before, "the knot stays at its last valid point");
        assert_eq!(path.revision, revision);
        let refusal = app
            .world()
            .resource::<EditOutcome>()
            .refusal
            .clone()
            .expect("a refusal is recorded");
        assert_eq!(refusal.knot, Some(2));
        assert_eq!(refusal.attempted, Some(bad));
        assert_eq!(refusal.reason, expected);
    }
    let reason = app.world().resource::<EditOutcome>().refusal.clone().unwrap().reason;
    assert!(reason.contains("boom") && reason.contains("limits"), "{reason}");
    // A valid move afterwards is accepted and clears the refusal.
    let mut ok = before[2];
    ok[2] += 0.2;
    send(
        &mut app,
        PathEdit::Move {
            knot: 2,
            to: ok,
            drag: true,
        },
    );
    assert_eq!(app.world().resource::<TaughtPath>().knots[2], ok);
    assert!(app.world().resource::<EditOutcome>().refusal.is_none());
    assert!(
        !dir.join("last_path.toml.tmp").exists(),
        "the atomic save leaves no temporary file"
    );
}

#[test]
fn the_last_taught_path_is_restored_at_the_next_start() {
    let dir = Scratch::new("app-restore");
    let moved = {
        let mut first = app(Some(example1()), &dir);
        send(&mut first, PathEdit::Append);
        send(&mut first, PathEdit::SetPayload(750.0));
        let p = first.world().resource::<TaughtPath>();
        (p.knots.clone(), p.payload_kg)
    };
    let second = app(None, &dir);
    let p = second.world().resource::<TaughtPath>();
    assert_eq!(p.knots.len(), 9);
    assert_eq!((p.knots.clone(), p.payload_kg), moved);
}

#[test]
fn opening_a_preset_plans_it_at_once_and_plays_its_motion() {
    // Opened as the preset menu opens one (a Load alone, no Plan): the new path is planned, and
    // playback takes that plan, not the previous path's.
    let dir = Scratch::new("app-open");
    let mut app = app(Some(example1()), &dir);
    send(
        &mut app,
        PlanCommand::SetOptions(PlanOptions {
            runs: 1,
            max_evaluations: 30,
            ..PlanOptions::default()
        }),
    );
    let truck = Preset::open("truck_loading", None).unwrap();
    send(&mut app, PathEdit::Load(truck));
    assert_eq!(tasks(&mut app), 1, "opening a preset starts its plan");
    let revision = app.world().resource::<TaughtPath>().revision;
    update_until(&mut app, "the opened preset's plan", Duration::from_secs(300), |a| {
        a.world().resource::<ActivePlan>().revision == revision && !a.world().resource::<Planner>().is_running()
    });
    let plan = app.world().resource::<ActivePlan>().plan.clone().expect("a plan");
    let path = app.world().resource::<TaughtPath>();
    let first = *path.joints[0].as_ref().expect("the first knot solves");
    let start = plan.at(0.0).pos;
    for j in 0..3 {
        assert_relative_eq!(start[j], first[j], epsilon = 1e-9);
    }
}

#[test]
fn find_route_shows_its_candidates_and_accept_replaces_the_path_in_one_undo_step() {
    // The walled cell: the taught path collides, the route goes over the wall.
    let dir = Scratch::new("app-route");
    let walled = Path::new(env!("CARGO_MANIFEST_DIR")).join("presets/walled_cell.toml");
    let mut app = app(Some(walled), &dir);
    let machine = Machine::bundled().unwrap();
    let taught = app.world().resource::<TaughtPath>().knots.clone();
    send(&mut app, RouteCommand::Find);
    assert!(matches!(
        app.world().resource::<RouteSearch>().status,
        RouteStatus::Running
    ));
    update_until(&mut app, "the route", Duration::from_secs(300), |a| {
        !matches!(a.world().resource::<RouteSearch>().status, RouteStatus::Running)
    });
    let search = app.world().resource::<RouteSearch>();
    let RouteStatus::Done(route) = &search.status else {
        panic!("no route: {:?}", search.status)
    };
    let route = route.clone();
    // Every candidate planned is shown, the taught one (infeasible here) first.
    assert_eq!(search.candidates.len(), route.candidates_planned);
    assert!(search.candidates[0].time_s.is_none());
    assert_eq!(route.taught_time_s, None);
    // The bold one is the route before the polish, drawn from the pick to the place.
    let best = &search.candidates[search.best.expect("a best candidate")];
    assert_relative_eq!(best.time_s.unwrap(), route.route_time_s, epsilon = 1e-9);
    assert_eq!(best.points, grapple_points(&machine, &route.route_knots_joint));
    let (first, last) = (best.points[0], best.points[best.points.len() - 1]);
    for j in 0..3 {
        assert_relative_eq!(first[j], taught[0][j], epsilon = 1e-6);
        assert_relative_eq!(last[j], taught[taught.len() - 1][j], epsilon = 1e-6);
    }
    assert!(search.bound_s <= route.route_time_s + 1e-9);
    // Accept: the path is the route's knots, planned; one undo brings the taught path back.
    send(&mut app, RouteCommand::Accept);
    app.update();
    assert_eq!(app.world().resource::<TaughtPath>().knots, route.plan.knots_xyz);
    assert!(matches!(
        app.world().resource::<RouteSearch>().status,
        RouteStatus::Idle
    ));
    send(&mut app, PathEdit::Undo);
    assert_eq!(app.world().resource::<TaughtPath>().knots, taught);
    // A route on show follows the cell: moving the wall starts the search again.
    send(&mut app, RouteCommand::Find);
    update_until(&mut app, "the route again", Duration::from_secs(300), |a| {
        matches!(a.world().resource::<RouteSearch>().status, RouteStatus::Done(_))
    });
    let wall = &app.world().resource::<TaughtPath>().scene.obstacles[0];
    let c = wall.center_m().expect("the wall is a box");
    let wall = wall.moved_to([c[0], c[1], c[2] + 0.05]);
    send(
        &mut app,
        PathEdit::SetObstacle {
            index: 0,
            obstacle: wall,
            drag: false,
        },
    );
    app.update();
    assert!(matches!(
        app.world().resource::<RouteSearch>().status,
        RouteStatus::Running
    ));
    // Reject keeps the taught path.
    send(&mut app, RouteCommand::Reject);
    assert!(matches!(
        app.world().resource::<RouteSearch>().status,
        RouteStatus::Idle
    ));
    assert!(app.world().resource::<RouteSearch>().candidates.is_empty());
    assert_eq!(app.world().resource::<TaughtPath>().knots, taught);
}

#[test]
fn plan_in_the_background_then_playback_and_gauges_equal_the_plan() {
    let dir = Scratch::new("app-plan");
    let mut app = app(Some(example1()), &dir);
    send(&mut app, PlanCommand::Start);
    assert!(app.world().resource::<Planner>().is_running());
    assert_eq!(tasks(&mut app), 1);
    update_until(&mut app, "the plan", Duration::from_secs(300), |a| {
        !a.world().resource::<Planner>().is_running()
    });
    let status = app.world().resource::<Planner>().status.clone();
    assert!(matches!(status, PlanStatus::Finished { .. }), "{status:?}");
    assert_eq!(tasks(&mut app), 0);
    // Progress came over the channel, evaluations rising.
    let progress = app.world().resource::<Planner>().progress.clone();
    assert!(!progress.is_empty());
    assert!(progress.windows(2).all(|w| w[1].evaluations >= w[0].evaluations));
    let plan = app.world().resource::<ActivePlan>().plan.clone().expect("a plan");
    assert!(progress.last().is_some_and(|e| e.evaluations <= plan.evaluations()));

    // Scrubbing: the pose is the plan's exact spline; the gauges are the plan's samples.
    send(&mut app, PlaybackCommand::Pause);
    let d = plan.duration();
    for t in [0.0, 0.13 * d, 0.5 * d, 0.77 * d, d] {
        send(&mut app, PlaybackCommand::Seek(t));
        assert_eq!(app.world().resource::<Playback>().t, t);
        let pose = app.world().resource::<MachinePose>().joints;
        let want = plan.at(t).pos;
        for j in 0..3 {
            assert_relative_eq!(pose[j], want[j], epsilon = 1e-12);
        }
        let g = app
            .world()
            .resource::<Gauges>()
            .reading
            .clone()
            .expect("gauges with a plan");
        let s = plan.sample_at(t);
        assert_eq!(g.sample, *s);
        assert!(!g.what_if);
        assert_relative_eq!(g.sample.hydraulics.k, s.hydraulics.k);
        assert_eq!(g.line_demand, [s.q_desired[1], s.q_desired[0] + s.q_desired[2]]);
        assert_relative_eq!(g.p_sum, s.hydraulics.p1 + s.hydraulics.p2);
        assert_relative_eq!(g.lambda, 1.0, epsilon = 1e-6);
    }

    // Playing: the clock advances by frame time × speed, the pose follows.
    send(&mut app, PlaybackCommand::Seek(0.0));
    send(&mut app, PlaybackCommand::SetSpeed(2.0));
    send(&mut app, PlaybackCommand::Play);
    let t0 = app.world().resource::<Playback>().t;
    for _ in 0..10 {
        app.update();
    }
    let pb = app.world().resource::<Playback>().clone();
    assert_relative_eq!(pb.t - t0, 10.0 * FRAME_S * 2.0, epsilon = 1e-9);
    let pose = app.world().resource::<MachinePose>().joints;
    let want = plan.at(pb.t).pos;
    for j in 0..3 {
        assert_relative_eq!(pose[j], want[j], epsilon = 1e-12);
    }
    send(&mut app, PlaybackCommand::SetSpeed(100.0));
    assert_eq!(app.world().resource::<Playback>().speed, 4.0, "speed is clamped to 4x");

    // What-if: the same timing with 5000 kg is too fast for the pumps somewhere.
    send(&mut app, PlaybackCommand::Pause);
    send(&mut app, PlanCommand::WhatIf(Some(5000.0)));
    let machine = Machine::bundled().unwrap();
    let expected = plan.evaluate_with_payload(&machine, 5000.0);
    {
        let w = app.world().resource::<WhatIf>().current.clone().expect("a what-if");
        assert_eq!(w.samples, expected);
        assert_eq!(w.samples.len(), plan.samples().len());
        assert!(
            w.min_k < 1.0,
            "5000 kg makes the 0 kg timing infeasible (Fig. 4.26), min k = {}",
            w.min_k
        );
        // The core's one-shot rule recomputes k from the samples' states: the same to rounding.
        assert_relative_eq!(w.lambda, 1.0 / w.min_k, max_relative = 1e-9);
    }
    let t = 0.4 * d;
    send(&mut app, PlaybackCommand::Seek(t));
    let g = app.world().resource::<Gauges>().reading.clone().unwrap();
    assert!(g.what_if);
    assert_eq!(g.payload_kg, 5000.0);
    let i = expected.partition_point(|s| s.t <= t) - 1;
    assert_eq!(g.sample, expected[i]);
    // The plan itself is untouched: no re-plan happened.
    assert!(Arc::ptr_eq(
        &plan,
        app.world().resource::<ActivePlan>().plan.as_ref().unwrap()
    ));
    assert!(!app.world().resource::<Planner>().is_running());
    send(&mut app, PlanCommand::WhatIf(None));
    assert_eq!(
        app.world().resource::<Gauges>().reading.clone().unwrap().sample,
        *plan.sample_at(t)
    );
}

#[test]
fn cancel_stops_a_run_mid_way() {
    let dir = Scratch::new("app-cancel");
    let mut app = app(Some(example1()), &dir);
    send(&mut app, PlanCommand::SetOptions(slow_options()));
    send(&mut app, PlanCommand::Start);
    update_until(&mut app, "the first progress event", Duration::from_secs(120), |a| {
        !a.world().resource::<Planner>().progress.is_empty()
    });
    send(&mut app, PlanCommand::Cancel);
    // The wait is the check: it fails if the task has not stopped within its limit.
    update_until(&mut app, "the task to stop", Duration::from_secs(30), |a| tasks(a) == 0);
    // Stopped by the cancel, not by the search running out of its budget.
    let last = *app.world().resource::<Planner>().progress.last().unwrap();
    assert!(last.evaluations < slow_options().max_evaluations, "{last:?}");
    assert!(matches!(
        app.world().resource::<Planner>().status,
        PlanStatus::Cancelled(_)
    ));
    assert!(app.world().resource::<ActivePlan>().plan.is_none());
}

#[test]
fn editing_the_path_or_payload_while_planning_cancels_the_stale_run() {
    let dir = Scratch::new("app-stale");
    let mut app = app(Some(example1()), &dir);
    send(&mut app, PlanCommand::SetOptions(slow_options()));
    let edits = [
        PathEdit::Move {
            knot: 1,
            to: {
                let mut p = app.world().resource::<TaughtPath>().knots[1];
                p[2] += 0.1;
                p
            },
            drag: false,
        },
        PathEdit::SetPayload(300.0),
    ];
    for edit in edits {
        send(&mut app, PlanCommand::Start);
        update_until(&mut app, "progress", Duration::from_secs(120), |a| {
            !a.world().resource::<Planner>().progress.is_empty()
        });
        send(&mut app, edit.clone());
        update_until(&mut app, "the stale task to stop", Duration::from_secs(30), |a| {
            tasks(a) == 0
        });
        let status = app.world().resource::<Planner>().status.clone();
        let PlanStatus::Cancelled(why) = status else {
            panic!("{edit:?} should cancel, got {status:?}")
        };
        assert!(why.contains("edited"), "{why}");
        assert!(app.world().resource::<ActivePlan>().plan.is_none());
    }
}

#[test]
fn a_planner_panic_is_reported_and_the_app_keeps_running() {
    let dir = Scratch::new("app-panic");
    let mut app = app(Some(example1()), &dir);
    app.insert_resource(PlannerFn(Arc::new(|_, _, _| panic!("simulated planner bug"))));
    let knots = app.world().resource::<TaughtPath>().knots.clone();
    send(&mut app, PlanCommand::Start);
    update_until(&mut app, "the panicking task", Duration::from_secs(30), |a| {
        tasks(a) == 0
    });
    let PlanStatus::Failed(msg) = app.world().resource::<Planner>().status.clone() else {
        panic!("a panic is a failure")
    };
    assert!(msg.contains("simulated planner bug"), "{msg}");
    assert_eq!(app.world().resource::<TaughtPath>().knots, knots, "the path is kept");
    // Still alive: edits work and the real planner can run again.
    send(&mut app, PathEdit::Append);
    assert_eq!(app.world().resource::<TaughtPath>().knots.len(), knots.len() + 1);
    app.insert_resource(PlannerFn::default());
    send(&mut app, PlanCommand::Start);
    assert!(app.world().resource::<Planner>().is_running());
    send(&mut app, PlanCommand::Cancel);
}

#[test]
fn a_core_error_is_shown_and_the_path_kept() {
    let dir = Scratch::new("app-error");
    let mut app = app(Some(example1()), &dir);
    send(&mut app, PathEdit::SetPayload(60_000.0));
    let knots = app.world().resource::<TaughtPath>().knots.clone();
    send(&mut app, PlanCommand::Start);
    update_until(&mut app, "the failing plan", Duration::from_secs(120), |a| {
        tasks(a) == 0
    });
    let PlanStatus::Failed(msg) = app.world().resource::<Planner>().status.clone() else {
        panic!("60 t cannot be held")
    };
    assert!(msg.contains("payload too heavy"), "{msg}");
    assert_eq!(app.world().resource::<TaughtPath>().knots, knots);
    assert!(app.world().resource::<ActivePlan>().plan.is_none());
}

#[test]
fn dragging_a_knot_replans_live_and_the_final_plan_matches_the_final_path() {
    use hydroplan::app::planning::LivePlan;
    let dir = Scratch::new("app-live");
    let mut app = app(Some(example1()), &dir);
    send(&mut app, PlanCommand::Start);
    update_until(&mut app, "the first plan", Duration::from_secs(300), |a| {
        a.world().resource::<ActivePlan>().plan.is_some()
    });
    let before = app.world().resource::<ActivePlan>().revision;
    let cold_evals = app
        .world()
        .resource::<ActivePlan>()
        .plan
        .as_ref()
        .unwrap()
        .evaluations();
    let base = app.world().resource::<TaughtPath>().knots[3];
    // Two moves in consecutive frames: the first live run is cancelled for the second.
    send(
        &mut app,
        PathEdit::Move {
            knot: 3,
            to: [base[0] + 0.02, base[1], base[2]],
            drag: true,
        },
    );
    send(
        &mut app,
        PathEdit::Move {
            knot: 3,
            to: [base[0] + 0.04, base[1], base[2]],
            drag: true,
        },
    );
    let running = app
        .world_mut()
        .query::<&PlanningTask>()
        .iter(app.world())
        .filter(|t| !t.is_cancelled())
        .count();
    assert_eq!(
        running, 1,
        "one live run per drag position; the stale ones are cancelled"
    );
    let mut live_evals = Vec::new();
    for i in 1..=3 {
        let to = [base[0] + 0.04 + 0.05 * i as f64, base[1] - 0.03 * i as f64, base[2]];
        send(
            &mut app,
            PathEdit::Move {
                knot: 3,
                to,
                drag: true,
            },
        );
        let rev = app.world().resource::<TaughtPath>().revision;
        update_until(
            &mut app,
            "a live plan for this drag position",
            Duration::from_secs(300),
            |a| {
                a.world()
                    .resource::<LivePlan>()
                    .plan
                    .as_ref()
                    .is_some_and(|(_, r)| *r == rev)
            },
        );
        let (plan, _) = app.world().resource::<LivePlan>().plan.clone().unwrap();
        // The live plan is for the knot where the mouse is now.
        assert_relative_eq!(plan.knots_xyz[3][0], to[0], epsilon = 1e-12);
        live_evals.push(plan.evaluations());
        // Playback keeps the plan from before the drag until the drag ends.
        assert_eq!(app.world().resource::<ActivePlan>().revision, before);
    }
    send(&mut app, PathEdit::EndDrag);
    let final_rev = app.world().resource::<TaughtPath>().revision;
    update_until(&mut app, "the final plan in playback", Duration::from_secs(300), |a| {
        a.world().resource::<ActivePlan>().revision == final_rev
    });
    let active = app.world().resource::<ActivePlan>();
    let plan = active.plan.as_ref().unwrap();
    assert_eq!(plan.knots_xyz, app.world().resource::<TaughtPath>().knots);
    assert!(!active.is_stale(app.world().resource::<TaughtPath>()));
    assert!(app.world().resource::<LivePlan>().arrived >= 3);
    // Warm-started from the previous intervals, a nearby path needs fewer evaluations than the cold plan.
    assert!(
        live_evals.iter().all(|&e| e < cold_evals),
        "live {live_evals:?} vs cold {cold_evals}"
    );
}

#[test]
fn a_demonstration_plays_as_it_is_with_its_own_k() {
    let dir = Scratch::new("app-demo");
    let mut app = app(Some(example1()), &dir);
    let demos = hydroplan_core::demos::presets();
    let i = demos.iter().position(|d| d.payload_kg > 0.0).unwrap();
    send(&mut app, PlanCommand::ShowDemo(i));
    let active = app.world().resource::<ActivePlan>();
    assert_eq!(active.demo.as_deref(), Some(demos[i].name.as_str()));
    let plan = active.plan.clone().unwrap();
    assert_relative_eq!(plan.duration(), demos[i].trajectory.duration(), epsilon = 1e-12);
    // Playback follows the demonstration's own timing.
    send(&mut app, PlaybackCommand::Pause);
    send(&mut app, PlaybackCommand::Seek(0.5 * plan.duration()));
    let pose = app.world().resource::<MachinePose>().joints;
    let want = demos[i].trajectory.at(0.5 * plan.duration()).pos;
    for j in 0..3 {
        assert_relative_eq!(pose[j], want[j], epsilon = 1e-9);
    }
    // The gauges read the demonstration's samples, evaluated through the model.
    let g = app.world().resource::<Gauges>().reading.clone().unwrap();
    assert_eq!(&g.sample, plan.sample_at(0.5 * plan.duration()));
}

#[test]
fn a_box_across_the_path_is_refused_its_motion_shown_with_the_links_in_red_and_moving_it_clears() {
    use hydroplan::app::cell::LinkClearances;
    use hydroplan_core::Obstacle;
    let dir = Scratch::new("app-collide");
    let mut app = app(Some(example1()), &dir);
    send(&mut app, PlanCommand::Start);
    update_until(&mut app, "the clear plan", Duration::from_secs(300), |a| tasks(a) == 0);
    let clear = app
        .world()
        .resource::<ActivePlan>()
        .plan
        .clone()
        .expect("Example 1 plans");
    // A crate where the grapple is half-way through the motion.
    let t_hit = 0.5 * clear.duration();
    let at = clear.sample_at(t_hit).xyz;
    send(
        &mut app,
        PathEdit::AddObstacle(Obstacle::boxed("crate", at, [0.6, 0.6, 0.6], 0.0)),
    );
    send(&mut app, PlanCommand::Start);
    update_until(
        &mut app,
        "the refusal and the refused motion",
        Duration::from_secs(300),
        |a| tasks(a) == 0,
    );
    let PlanStatus::Failed(msg) = app.world().resource::<Planner>().status.clone() else {
        panic!("the crate is in the way")
    };
    assert!(msg.contains("crate"), "{msg}");
    let active = app.world().resource::<ActivePlan>();
    assert_eq!(active.collides.as_deref(), Some(msg.as_str()));
    let shown = active.plan.clone().expect("the refused motion is shown");
    // The same spline timed the same way: the motion planned before the crate was added.
    assert_relative_eq!(shown.duration(), clear.duration(), max_relative = 1e-9);
    send(&mut app, PlaybackCommand::Pause);
    send(&mut app, PlaybackCommand::Seek(t_hit));
    let lc = app.world().resource::<LinkClearances>().clone();
    let red: Vec<&str> = lc.colliding().map(|c| c.link.as_str()).collect();
    assert!(red.contains(&"end_effector") || red.contains(&"stick"), "{lc:?}");
    assert!(
        lc.colliding()
            .all(|c| c.obstacle == "crate" || c.distance_m < lc.margin_m),
        "{lc:?}"
    );
    // The gauges and the clearance trace measure the refused motion against the crate.
    let least = lc.links.iter().map(|c| c.distance_m).fold(f64::INFINITY, f64::min);
    assert!(
        shown
            .samples()
            .iter()
            .map(|s| s.clearance_m)
            .fold(f64::INFINITY, f64::min)
            < 0.2,
        "the shown samples' clearance is to the crate"
    );
    assert!(least < 0.2, "{lc:?}");
    send(&mut app, PlaybackCommand::Seek(0.0));
    assert!(
        !app.world()
            .resource::<LinkClearances>()
            .colliding()
            .any(|c| c.obstacle == "crate"),
        "the start is clear of the crate"
    );
    // Dragged out of the way (one undo step), the path plans again.
    let crate_ = app.world().resource::<TaughtPath>().scene.obstacles[0].clone();
    for x in [2.0, 8.0, 14.0] {
        send(
            &mut app,
            PathEdit::SetObstacle {
                index: 0,
                obstacle: crate_.moved_to([at[0] + x, at[1] + x, at[2]]),
                drag: true,
            },
        );
    }
    send(&mut app, PathEdit::EndDrag);
    send(&mut app, PlanCommand::Start);
    update_until(
        &mut app,
        "the plan around the moved crate",
        Duration::from_secs(300),
        |a| tasks(a) == 0,
    );
    assert!(matches!(
        app.world().resource::<Planner>().status,
        PlanStatus::Finished { .. }
    ));
    let active = app.world().resource::<ActivePlan>();
    assert!(active.collides.is_none());
    assert!(
        active
            .plan
            .as_ref()
            .unwrap()
            .samples()
            .iter()
            .all(|s| s.clearance_m >= 0.2 - 1e-9)
    );
    // The moved crate was autosaved with the path.
    let saved = hydroplan_core::Preset::load(&dir.join("last_path.toml")).unwrap();
    assert_eq!(
        saved.scene.obstacles[0].center_m(),
        Some([at[0] + 14.0, at[1] + 14.0, at[2]])
    );
}

#[test]
fn the_presets_knot_tolerance_reaches_the_planner_but_not_a_live_run() {
    use hydroplan_core::PlanRequest;
    use hydroplan_core::preset::KnotTolerance;
    use std::sync::Mutex;
    let dir = Scratch::new("app-tolerance");
    let mut preset = Preset::load(&example1()).unwrap();
    preset.knot_tolerance_m = Some(KnotTolerance::Inner(0.25));
    let file = dir.join("tolerant.toml");
    std::fs::create_dir_all(&dir).unwrap();
    preset.save(&file).unwrap();
    let mut app = app(Some(file), &dir);
    let seen: Arc<Mutex<Vec<PlanRequest>>> = Arc::default();
    let log = seen.clone();
    app.insert_resource(PlannerFn(Arc::new(move |_, req, _| {
        log.lock().unwrap().push(req.clone());
        Err(hydroplan_core::Error::Cancelled)
    })));
    send(&mut app, PlanCommand::Start);
    update_until(&mut app, "the recorded run", Duration::from_secs(60), |a| tasks(a) == 0);
    let n = preset.knots.len();
    let want: Vec<f64> = (0..n).map(|k| if k == 0 || k + 1 == n { 0.0 } else { 0.25 }).collect();
    assert_eq!(seen.lock().unwrap()[0].knot_tolerance_m, want);
    // A drag's live run plans the taught knots (a knot search takes seconds).
    let k1 = app.world().resource::<TaughtPath>().knots[1];
    send(
        &mut app,
        PathEdit::Move {
            knot: 1,
            to: [k1[0] + 0.05, k1[1], k1[2]],
            drag: true,
        },
    );
    update_until(&mut app, "the live run", Duration::from_secs(60), |a| tasks(a) == 0);
    let runs = seen.lock().unwrap();
    assert_eq!(runs.len(), 2, "{runs:?}");
    assert!(runs[1].knot_tolerance_m.is_empty(), "{runs:?}");
}

/// The planner runs on its own thread at a lower OS priority than the UI, which keeps its own.
#[cfg(target_os = "linux")]
#[test]
#[allow(unsafe_code)]
fn the_planner_runs_below_the_ui_thread_priority() {
    use hydroplan::app::job::JOB_NICE;
    use std::sync::Mutex;
    let dir = Scratch::new("app-nice");
    let mut app = app(Some(example1()), &dir);
    // SAFETY: getpriority only reads; errno is not needed for nice values in 0..=19.
    let nice_here = || unsafe { libc::getpriority(libc::PRIO_PROCESS, 0) };
    let ui = nice_here();
    // The planner thread's nice value and name, as it saw them.
    type Seen = Option<(i32, Option<String>)>;
    let seen: Arc<Mutex<Seen>> = Arc::default();
    let log = seen.clone();
    app.insert_resource(PlannerFn(Arc::new(move |_, _, _| {
        *log.lock().unwrap() = Some((nice_here(), std::thread::current().name().map(str::to_string)));
        Err(hydroplan_core::Error::Cancelled)
    })));
    send(&mut app, PlanCommand::Start);
    update_until(&mut app, "the recorded run", Duration::from_secs(60), |a| tasks(a) == 0);
    let (nice, name) = seen.lock().unwrap().clone().expect("the planner ran");
    assert_eq!(nice, (ui + JOB_NICE).min(19), "planner thread nice {nice}, UI {ui}");
    assert_eq!(name.as_deref(), Some("hydroplan-planner"));
    assert_eq!(nice_here(), ui, "the UI thread keeps its priority");
}

#[test]
fn dragging_an_obstacle_replans_live_refuses_while_it_collides_and_plays_the_final_plan() {
    use hydroplan::app::planning::LivePlan;
    use hydroplan_core::Obstacle;
    let dir = Scratch::new("app-live-obstacle");
    let mut app = app(Some(example1()), &dir);
    let far = [12.0, -8.0, -1.5];
    send(
        &mut app,
        PathEdit::AddObstacle(Obstacle::boxed("crate", far, [0.6, 0.6, 0.6], 0.0)),
    );
    send(&mut app, PlanCommand::Start);
    update_until(&mut app, "the first plan", Duration::from_secs(300), |a| tasks(a) == 0);
    let first = app
        .world()
        .resource::<ActivePlan>()
        .plan
        .clone()
        .expect("the crate is out of the way");
    let crate_ = app.world().resource::<TaughtPath>().scene.obstacles[0].clone();
    // Onto the grapple's path half-way through the motion: the live run refuses it.
    let hit = first.sample_at(0.5 * first.duration()).xyz;
    send(
        &mut app,
        PathEdit::SetObstacle {
            index: 0,
            obstacle: crate_.moved_to(hit),
            drag: true,
        },
    );
    assert!(app.world().resource::<TaughtPath>().is_dragging());
    update_until(&mut app, "the live refusal", Duration::from_secs(300), |a| {
        tasks(a) == 0
    });
    let PlanStatus::Failed(msg) = app.world().resource::<Planner>().status.clone() else {
        panic!("the crate is in the way")
    };
    assert!(msg.contains("crate"), "{msg}");
    // On to a clear place: a live plan arrives for it, and becomes the plan when the drag ends.
    let clear = [hit[0] + 6.0, hit[1] - 6.0, hit[2]];
    send(
        &mut app,
        PathEdit::SetObstacle {
            index: 0,
            obstacle: crate_.moved_to(clear),
            drag: true,
        },
    );
    let rev = app.world().resource::<TaughtPath>().revision;
    update_until(&mut app, "the live plan", Duration::from_secs(300), |a| {
        a.world()
            .resource::<LivePlan>()
            .plan
            .as_ref()
            .is_some_and(|(_, r)| *r == rev)
    });
    send(&mut app, PathEdit::EndDrag);
    update_until(&mut app, "the final plan in playback", Duration::from_secs(300), |a| {
        a.world().resource::<ActivePlan>().revision == rev
    });
    assert!(matches!(
        app.world().resource::<Planner>().status,
        PlanStatus::Finished { .. }
    ));
    assert!(
        app.world()
            .resource::<ActivePlan>()
            .plan
            .as_ref()
            .unwrap()
            .samples()
            .iter()
            .all(|s| s.clearance_m >= 0.2)
    );
    // One undo step takes the crate back to where the drag started.
    send(&mut app, PathEdit::Undo);
    assert_eq!(
        app.world().resource::<TaughtPath>().scene.obstacles[0].center_m(),
        Some(far)
    );
}

#[test]
fn simulate_flies_the_plan_shown_and_its_energy_is_the_cores() {
    let dir = Scratch::new("app-simulate");
    let mut app = app(Some(example1()), &dir);
    send(
        &mut app,
        PlanCommand::SetOptions(PlanOptions {
            runs: 1,
            max_evaluations: 30,
            ..PlanOptions::default()
        }),
    );
    send(&mut app, PlanCommand::Start);
    update_until(&mut app, "the plan", Duration::from_secs(300), |a| {
        a.world().resource::<ActivePlan>().plan.is_some() && !a.world().resource::<Planner>().is_running()
    });
    // The frame after the plan arrives shows its energy.
    app.update();
    let machine = Machine::bundled().unwrap();
    let plan = app.world().resource::<ActivePlan>().plan.clone().unwrap();
    // The plan's energy is shown without the twin, and is the core's figure.
    let shown = app
        .world()
        .resource::<Simulation>()
        .plan_energy
        .expect("the plan's energy");
    assert_eq!(shown, hydroplan_core::energy::plan_energy(&machine, &plan));
    // The twin is on by default and flies every plan; switched off, it stops.
    assert!(app.world().resource::<Simulation>().enabled);
    send(&mut app, SimulationCommand::SetEnabled(false));
    assert!(matches!(
        app.world().resource::<Simulation>().status,
        SimulationStatus::Off
    ));
    send(&mut app, SimulationCommand::SetEnabled(true));
    update_until(&mut app, "the flight", Duration::from_secs(120), |a| {
        matches!(
            a.world().resource::<Simulation>().status,
            SimulationStatus::Done(_) | SimulationStatus::Failed(_)
        )
    });
    let SimulationStatus::Done(flight) = app.world().resource::<Simulation>().status.clone() else {
        panic!("the flight failed: {:?}", app.world().resource::<Simulation>().status)
    };
    // The same flight the core gives for that plan, with the tracking controller (the default).
    let direct = hydroplan_core::twin::fly(&machine, &plan, hydroplan_core::twin::Feedback::Track).unwrap();
    assert_eq!(flight.samples.len(), direct.samples.len());
    assert_relative_eq!(flight.max_deviation_m, direct.max_deviation_m, max_relative = 1e-12);
    assert_relative_eq!(flight.motion_time_s, plan.duration(), max_relative = 1e-12);
    // The ghost's sample at a playback time is the flight's sample at or before it.
    let t = 0.5 * plan.duration();
    let s = app.world().resource::<Simulation>().sample_at(t).unwrap();
    assert!(s.t <= t && t - s.t < 0.011, "{} for {t}", s.t);
    // Switching the feedback flies again; switching off clears the flight.
    send(
        &mut app,
        SimulationCommand::SetFeedback(hydroplan_core::twin::Feedback::Pi),
    );
    update_until(
        &mut app,
        "the PI flight",
        Duration::from_secs(120),
        |a| matches!(&a.world().resource::<Simulation>().status, SimulationStatus::Done(f) if f.feedback == hydroplan_core::twin::Feedback::Pi),
    );
    send(&mut app, SimulationCommand::SetEnabled(false));
    assert!(matches!(
        app.world().resource::<Simulation>().status,
        SimulationStatus::Off
    ));
}

#[test]
fn a_comparison_plans_the_path_at_another_payload_and_plays_in_sync() {
    let dir = Scratch::new("app-compare");
    let mut app = app(Some(example1()), &dir);
    send(
        &mut app,
        PlanCommand::SetOptions(PlanOptions {
            runs: 1,
            max_evaluations: 30,
            ..PlanOptions::default()
        }),
    );
    // No run recorded yet: the operator's comparison says so.
    send(&mut app, CompareCommand::Start(CompareWith::OperatorRun));
    let c = app.world().resource::<Comparison>();
    assert!(c.other.is_none() && c.error.as_deref() == Some("record a teleop run first"));
    send(&mut app, CompareCommand::Start(CompareWith::Payload(5000.0)));
    update_until(&mut app, "the comparison", Duration::from_secs(300), |a| {
        let c = a.world().resource::<Comparison>();
        c.other.is_some() || c.error.is_some()
    });
    let c = app.world().resource::<Comparison>();
    let Some(Other::Plan(other)) = &c.other else {
        panic!("no comparison plan: {:?}", c.error)
    };
    assert_eq!(other.payload_kg, 5000.0);
    assert_eq!(c.label, "5000 kg");
    // In sync: the ghost's joints at a time are the other plan's, held at its end.
    let other = other.clone();
    let o = c.other.clone().unwrap();
    for t in [0.0, 1.0, 0.5 * other.duration(), other.duration() + 3.0] {
        let q = o.joints_at(t).unwrap();
        let want = other.at(t.min(other.duration())).pos;
        for j in 0..3 {
            assert_relative_eq!(q[j], want[j], epsilon = 1e-12);
        }
    }
    send(&mut app, CompareCommand::Clear);
    assert!(app.world().resource::<Comparison>().other.is_none());
}

/// The what-if evaluates the plan's timing on the circuit the plan was made for: with the
/// cross-overs switched on in the options (the file has them off), the what-if at the plan's own
/// payload gives back the plan's samples, and at another payload it is the core's evaluation on
/// the switched circuit, not on the file's.
#[test]
fn the_what_if_evaluates_on_the_circuit_the_plan_was_made_for() {
    let dir = Scratch::new("app-what-if-crossover");
    let mut app = app(Some(example1()), &dir);
    let file = Machine::bundled().unwrap();
    let on = !file.hydraulics.crossover_on();
    send(
        &mut app,
        PlanCommand::SetOptions(PlanOptions {
            runs: 1,
            max_evaluations: 30,
            crossover: Some(on),
            // The spline's own timing: its samples are the spline read at each segment's local
            // time, which the what-if reads back at each sample's time.
            timing: hydroplan_core::Timing::Constant,
            ..PlanOptions::default()
        }),
    );
    send(&mut app, PlanCommand::Start);
    update_until(&mut app, "the plan", Duration::from_secs(300), |a| {
        !a.world().resource::<Planner>().is_running()
    });
    let status = app.world().resource::<Planner>().status.clone();
    assert!(matches!(status, PlanStatus::Finished { .. }), "{status:?}");
    let active = app.world().resource::<ActivePlan>();
    let plan = active.plan.clone().expect("a plan");
    let plan_lambda = active.lambda;
    assert_eq!(plan.options.crossover, Some(on));
    let switched = file.with_crossover(on);

    // At the plan's own payload: the plan's own samples and λ, to rounding.
    send(&mut app, PlanCommand::WhatIf(Some(plan.payload_kg)));
    let w = app.world().resource::<WhatIf>().current.clone().expect("a what-if");
    assert_eq!(w.samples.len(), plan.samples().len());
    for (a, b) in w.samples.iter().zip(plan.samples()) {
        let (ha, hb) = (&a.hydraulics, &b.hydraulics);
        let (qa, qb) = (ha.crossover.q, hb.crossover.q);
        for (x, y) in [
            (ha.k, hb.k),
            (ha.p1, hb.p1),
            (ha.p2, hb.p2),
            (qa[0], qb[0]),
            (qa[1], qb[1]),
        ] {
            assert_relative_eq!(x, y, max_relative = 1e-9, epsilon = 1e-12);
        }
    }
    assert_relative_eq!(w.lambda, plan_lambda, max_relative = 1e-9);
    // The file's circuit gives other figures for the same motion: the override matters here.
    // (A plan evaluates on its own circuit whatever machine it is given, so the file's circuit is
    // reached through the same motion with the override taken away.)
    let mut on_the_file = (*plan).clone();
    on_the_file.options.crossover = None;
    let on_file = on_the_file.evaluate_with_payload(&file, plan.payload_kg);
    assert!(
        on_file
            .iter()
            .zip(&w.samples)
            .any(|(a, b)| a.hydraulics != b.hydraulics),
        "the cross-overs change nothing on this motion"
    );

    // At another payload: the core's evaluation on the switched circuit.
    send(&mut app, PlanCommand::WhatIf(Some(5000.0)));
    let w = app.world().resource::<WhatIf>().current.clone().expect("a what-if");
    assert_eq!(w.samples, plan.evaluate_with_payload(&switched, 5000.0));
    assert_ne!(w.samples, on_the_file.evaluate_with_payload(&file, 5000.0));
}
