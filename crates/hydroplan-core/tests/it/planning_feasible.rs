//! A planned motion passes every knot, rests at both ends and is feasible at every reported
//! sample; the optimizer improves on its start; re-sampled and payload variants behave.

use crate::common;

use hydroplan_core::{
    Error, Intervals, Knots, LambdaMethod, PlanOptions, PlanRequest, Progress, evaluate, plan, resample_knots,
};

#[test]
fn example1_plan_is_feasible_passes_every_knot_and_beats_its_start() {
    let p = common::example1(0.0, PlanOptions::default()).unwrap();
    assert!(p.samples().len() >= 500);
    // t = 0, every knot time and T are samples.
    for t in p.knot_times() {
        assert!(
            p.samples().iter().any(|s| (s.t - t).abs() < 1e-12),
            "no sample at knot time {t}"
        );
    }
    for s in p.samples() {
        assert!(s.hydraulics.k >= 1.0 - 1e-9, "k = {} at t = {}", s.hydraulics.k, s.t);
        assert!(s.hydraulics.within_relief, "relief exceeded at t = {}", s.t);
        assert!(s.hydraulics.q_need <= s.hydraulics.q_pump * (1.0 + 1e-9));
    }
    // A limit binds at least once (the plan is as fast as this timing shape allows): the pump, or
    // the default jerk bound, which the final time scaling of the optimal timing can meet first
    // (its law is planned 3e-4 inside the circuit's limits).
    let tightest = p
        .samples()
        .iter()
        .map(|s| s.hydraulics.q_need / s.hydraulics.q_available)
        .fold(0.0, f64::max);
    let bound = common::machine().joint_jerk_limit;
    let jerk = p
        .samples()
        .iter()
        .map(|s| {
            let jk = p.jerk_at(s.t);
            (0..3).map(|j| jk[j].abs() / bound[j]).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(
        tightest > 1.0 - 1e-6 || jerk > 1.0 - 1e-5,
        "limit never binds: max Q_need/Q_avail = {tightest}, jerk / bound {jerk}"
    );
    for (k, t) in p.knot_times().iter().enumerate() {
        let s = p.at(*t);
        for j in 0..3 {
            assert!((s.pos[j] - p.knots_joint[k][j]).abs() < 1e-9);
        }
    }
    let (first, last) = (p.at(0.0), p.at(p.duration()));
    assert!(first.vel.iter().chain(last.vel.iter()).all(|v| v.abs() < 1e-9));
    assert!(
        p.duration() < p.start_time_s,
        "optimum {} not below start {}",
        p.duration(),
        p.start_time_s
    );
    // The thesis's two runs at least (the default search restarts while a restart helps); each
    // restarts at the previous run's result and never ends worse.
    assert!(p.runs.len() >= 2);
    for w in p.runs.windows(2) {
        assert!((w[1].start_time_s - w[0].final_time_s).abs() < 1e-6);
        assert!(w[1].final_time_s <= w[0].final_time_s + 1e-9);
    }
    // Convergence history is monotone within a run.
    for w in p.history.windows(2).filter(|w| w[0].run == w[1].run) {
        assert!(w[1].best_time_s <= w[0].best_time_s + 1e-12);
    }
}

#[test]
fn heavier_payload_is_slower_and_the_light_plan_is_infeasible_with_it() {
    let light = common::example1(0.0, PlanOptions::default()).unwrap();
    let heavy = common::example1(5000.0, PlanOptions::default()).unwrap();
    assert!(heavy.duration() > light.duration());
    // What-if (Figs. 4.23-4.29): the no-payload timing carrying 5000 kg has k < 1 somewhere.
    let m = common::machine();
    let what_if = evaluate(&m, &light.trajectory, 5000.0, 20);
    assert!(what_if.iter().any(|s| s.hydraulics.k < 0.99));
    // The same timing without payload is feasible on the plan's own grid (to the planner's 1e-9).
    let per = light.samples().len() / light.intervals().len();
    assert!(
        evaluate(&m, &light.trajectory, 0.0, per)
            .iter()
            .all(|s| s.hydraulics.k >= 1.0 - 1e-9)
    );
    // Between its samples k may dip, but only as far as a smooth function feasible at both ends
    // can: below the chord by at most h²/8 · max |k''| (the linear interpolation error bound), h
    // the sample spacing. On a grid R times finer, whose every R-th row is a grid sample, |k''|
    // is the second difference over (h/R)², so the bound reads R²/8 · max |Δ²k| per interval; a
    // narrow infeasible spike between two samples would break it.
    const R: usize = 8;
    let fine: Vec<f64> = evaluate(&m, &light.trajectory, 0.0, per * R)
        .iter()
        .map(|s| s.hydraulics.k)
        .collect();
    for (i, w) in fine.windows(R + 1).step_by(R).enumerate() {
        let ends = w[0].min(w[R]).min(1.0);
        let curvature = fine[(i * R).saturating_sub(1)..(i * R + R + 2).min(fine.len())]
            .windows(3)
            .map(|c| (c[0] - 2.0 * c[1] + c[2]).abs())
            .fold(0.0, f64::max);
        let dip = ends - w.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            dip <= (R * R) as f64 / 8.0 * curvature + 1e-9,
            "interval {i}: k dips {dip} below its ends, curvature bound {}",
            (R * R) as f64 / 8.0 * curvature
        );
    }
}

#[test]
fn one_shot_lambda_is_the_thesis_definition() {
    let p = common::example1(
        0.0,
        PlanOptions {
            lambda: LambdaMethod::OneShot,
            runs: 1,
            max_evaluations: 30,
            ..PlanOptions::default()
        },
    )
    .unwrap();
    // λ = 1 / min k(t) over the V0' motion (k capped at 1), recomputed here from evaluated samples.
    let m = common::machine();
    let tr = hydroplan_core::Trajectory::new(&p.knots_joint, &p.v0_lower_bound);
    let min_k = evaluate(&m, &tr, 0.0, 12)
        .iter()
        .map(|s| s.hydraulics.k)
        .fold(1.0, f64::min);
    assert!(
        (p.lambda_v0 - 1.0 / min_k).abs() < 1e-9 * p.lambda_v0,
        "{} vs {}",
        p.lambda_v0,
        1.0 / min_k
    );
}

#[test]
fn resampled_paths_keep_their_ends_and_plan() {
    let m = common::machine();
    let p = common::preset("example1_pick_and_place.toml");
    for n in [4, 6, 10] {
        let Knots::Cartesian(k) = resample_knots(&m, &p.knots, n) else {
            panic!()
        };
        assert_eq!(k.len(), n);
        let Knots::Cartesian(orig) = &p.knots else { panic!() };
        assert_eq!(k[0], orig[0]);
        assert_eq!(k[n - 1], orig[orig.len() - 1]);
        let req = PlanRequest {
            knots: Knots::Cartesian(k),
            payload_kg: 0.0,
            options: PlanOptions {
                runs: 1,
                max_evaluations: 200,
                ..PlanOptions::default()
            },
            ..PlanRequest::default()
        };
        let plan = plan(&m, &req, &Progress::none()).unwrap();
        assert!(plan.samples().iter().all(|s| s.hydraulics.k >= 1.0 - 1e-9));
    }
}

#[test]
fn cancellation_returns_cancelled() {
    let m = common::machine();
    let p = common::preset("example1_pick_and_place.toml");
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let on = |e: &hydroplan_core::ProgressEvent| {
        if e.evaluations > 30 {
            cancel.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    };
    let r = plan(
        &m,
        &PlanRequest {
            knots: p.knots,
            payload_kg: 0.0,
            options: PlanOptions::default(),
            ..PlanRequest::default()
        },
        &Progress {
            cancel: &cancel,
            on_event: &on,
        },
    );
    assert_eq!(r.unwrap_err(), Error::Cancelled);
}

#[test]
fn example2_straight_line_plans_with_4_and_8_knots() {
    let m = common::machine();
    for f in ["example2_straight_line.toml", "example2_8_knots.toml"] {
        let p = common::preset(f);
        let plan = plan(
            &m,
            &PlanRequest {
                knots: p.knots,
                payload_kg: 0.0,
                options: PlanOptions::default(),
                ..PlanRequest::default()
            },
            &Progress::none(),
        )
        .unwrap();
        assert!(plan.duration() > 0.0 && plan.samples().iter().all(|s| s.hydraulics.k >= 1.0 - 1e-9));
        // Swing does not move on this path.
        assert!(plan.samples().iter().all(|s| s.state.vel[0].abs() < 1e-12));
    }
}

#[test]
fn crossover_lets_the_boom_take_more_than_one_pump_and_the_study_compares_both_circuits() {
    // A boom-only lift: with the cross-overs pump 2's idle flow joins the boom.
    let m = common::machine();
    let knots = Knots::Joint(vec![[0.0, -0.4, -1.6], [0.0, 0.7, -1.6]]);
    let run = |on: bool| {
        // Constant scaling: the comparison of the thesis's method with and without the valves.
        let opts = PlanOptions {
            runs: 1,
            max_evaluations: 60,
            crossover: Some(on),
            timing: hydroplan_core::Timing::Constant,
            ..PlanOptions::default()
        };
        plan(
            &m,
            &PlanRequest {
                knots: knots.clone(),
                payload_kg: 0.0,
                options: opts,
                ..PlanRequest::default()
            },
            &Progress::none(),
        )
        .unwrap()
    };
    let (off, on) = (run(false), run(true));
    assert!(
        on.duration() < 0.9 * off.duration(),
        "with {:.3} s, without {:.3} s",
        on.duration(),
        off.duration()
    );
    assert!(
        on.samples()
            .iter()
            .all(|s| s.hydraulics.k >= 1.0 - 1e-9 && s.hydraulics.within_relief)
    );
    // Where the boom's inflow exceeds one pump's flow (the CSV's q_boom_lpm > q_pump_lpm), the
    // difference comes from pump 2 through the boom cross-over; without them it never does.
    let over = on
        .samples()
        .iter()
        .filter(|s| s.q_desired[1] > s.hydraulics.q_pump * (1.0 + 1e-6))
        .collect::<Vec<_>>();
    assert!(!over.is_empty(), "no sample with Q_boom > Q_pump");
    for s in over {
        approx::assert_relative_eq!(
            s.q_desired[1],
            s.hydraulics.q_pump + s.hydraulics.crossover.q[0],
            max_relative = 1e-9
        );
    }
    assert!(
        off.samples()
            .iter()
            .all(|s| s.q_desired[1] <= s.hydraulics.q_pump * (1.0 + 1e-9))
    );
    // The study plans Example 1 at each payload with both circuits.
    let p = common::preset("example1_pick_and_place.toml");
    let rows = hydroplan_core::planner::crossover_study(
        &m,
        &PlanRequest {
            knots: p.knots.clone(),
            options: PlanOptions {
                runs: 1,
                max_evaluations: 30,
                ..PlanOptions::default()
            },
            ..PlanRequest::default()
        },
        &Progress::none(),
    )
    .unwrap();
    assert_eq!(
        rows.iter().map(|r| r.payload_kg).collect::<Vec<_>>(),
        hydroplan_core::planner::STUDY_PAYLOADS_KG.to_vec()
    );
    // Each row is the plan of that payload with the valves off and on, planned anew here.
    let study_options = PlanOptions {
        runs: 1,
        max_evaluations: 30,
        ..PlanOptions::default()
    };
    for r in &rows {
        let time = |on: bool| {
            let options = PlanOptions {
                crossover: Some(on),
                ..study_options
            };
            let req = PlanRequest {
                knots: p.knots.clone(),
                payload_kg: r.payload_kg,
                options,
                ..PlanRequest::default()
            };
            hydroplan_core::plan(&m, &req, &Progress::none()).unwrap().duration()
        };
        assert_eq!(
            (r.without_s, r.with_s),
            (time(false), time(true)),
            "{} kg",
            r.payload_kg
        );
    }
}

#[test]
fn a_warm_start_at_the_optimum_starts_there_and_needs_fewer_evaluations() {
    let m = common::machine();
    let req = PlanRequest {
        knots: common::preset("example1_pick_and_place.toml").knots,
        payload_kg: 0.0,
        options: PlanOptions::default(),
        ..PlanRequest::default()
    };
    let cold = hydroplan_core::plan(&m, &req, &Progress::none()).unwrap();
    let warm = plan(
        &m,
        &PlanRequest {
            intervals: Intervals::Warm(cold.intervals().to_vec()),
            ..req.clone()
        },
        &Progress::none(),
    )
    .unwrap();
    // The search starts at the cold plan's spline, already feasible, and cannot end above it.
    assert!(
        (warm.start_time_s - cold.constant_scaling_time_s).abs() < 1e-6 * cold.constant_scaling_time_s,
        "{} vs {}",
        warm.start_time_s,
        cold.constant_scaling_time_s
    );
    assert!(warm.constant_scaling_time_s <= cold.constant_scaling_time_s + 1e-9);
    assert!(
        warm.evaluations() < cold.evaluations(),
        "{} vs {}",
        warm.evaluations(),
        cold.evaluations()
    );
    // Intervals of the wrong count fall back to the cold start.
    let fallback = plan(
        &m,
        &PlanRequest {
            intervals: Intervals::Warm(cold.intervals()[1..].to_vec()),
            ..req.clone()
        },
        &Progress::none(),
    )
    .unwrap();
    assert!((fallback.start_time_s - cold.start_time_s).abs() < 1e-12);
}

#[test]
fn a_replayed_demonstration_is_its_trajectory_sample_by_sample() {
    let m = common::machine();
    let demo = hydroplan_core::demos::presets()
        .into_iter()
        .find(|d| d.payload_kg > 0.0)
        .expect("a loaded demonstration");
    let p = hydroplan_core::Plan::replay(&m, demo.trajectory.clone(), demo.payload_kg, 12);
    approx::assert_relative_eq!(p.duration(), demo.trajectory.duration(), epsilon = 1e-12);
    // 12 samples a segment and the end; each the spline's state at its time, its torques those
    // of eq. (2.1) at that state, its position the forward kinematics of its angles.
    let segments = demo.trajectory.knots().len() - 1;
    assert_eq!(p.samples().len(), 12 * segments + 1);
    let chain = m.chain_with_payload(demo.payload_kg);
    for w in p.samples().windows(2) {
        assert!(w[1].t > w[0].t);
    }
    for s in p.samples() {
        let at = demo.trajectory.at(s.t);
        for j in 0..3 {
            approx::assert_relative_eq!(s.state.pos[j], at.pos[j], epsilon = 1e-9);
            approx::assert_relative_eq!(s.state.vel[j], at.vel[j], epsilon = 1e-9);
        }
        let torque = chain.inverse_dynamics(&s.state.pos, &s.state.vel, &s.state.acc, 1.0);
        for j in 0..3 {
            approx::assert_relative_eq!(s.torque[j], torque[j], epsilon = 1e-6, max_relative = 1e-9);
        }
        let xyz = m.forward(&s.state.pos);
        for i in 0..3 {
            approx::assert_relative_eq!(s.xyz[i], xyz[i], epsilon = 1e-9);
        }
    }
    for t in [0.0, 0.3 * p.duration(), p.duration()] {
        let (a, b) = (p.at(t), demo.trajectory.at(t));
        for j in 0..3 {
            approx::assert_relative_eq!(a.pos[j], b.pos[j], epsilon = 1e-12);
        }
    }
    assert_eq!(p.knot_times(), demo.trajectory.knot_times());
}

/// The one-shot first vertex a plan reports is the start of the same request planned with the
/// thesis's converter, and no faster than the exact converter's start.
#[test]
fn the_reported_one_shot_start_is_the_one_shot_plans_start() {
    let m = common::machine();
    let knots = common::preset("example1_pick_and_place.toml").knots;
    for payload_kg in hydroplan_core::planner::STUDY_PAYLOADS_KG {
        let options = PlanOptions {
            runs: 1,
            max_evaluations: 20,
            timing: hydroplan_core::Timing::Constant,
            ..PlanOptions::default()
        };
        let req = PlanRequest {
            knots: knots.clone(),
            payload_kg,
            options,
            ..PlanRequest::default()
        };
        let exact = plan(&m, &req, &Progress::none()).unwrap();
        let one = PlanRequest {
            options: PlanOptions {
                lambda: LambdaMethod::OneShot,
                ..options
            },
            ..req.clone()
        };
        let one = plan(&m, &one, &Progress::none()).unwrap();
        assert_eq!(exact.one_shot_start_time_s, one.start_time_s, "{payload_kg} kg");
        assert_eq!(one.one_shot_start_time_s, one.start_time_s, "{payload_kg} kg");
        assert!(exact.start_time_s <= exact.one_shot_start_time_s, "{payload_kg} kg");
        assert_eq!(exact.pump_power_kw, m.hydraulics.pump.power() / 1e3);
    }
}
