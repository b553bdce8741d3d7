//! The time-optimal parameterization (ours, `topp`): agreement with TOPP-RA on stored figures,
//! never slower than the constant scaling, feasible at every reported sample, and how often
//! some limit is active; bad input to the new options.

use crate::common;
use hydroplan_core::hydraulics::Braking;

use approx::assert_relative_eq;
use hydroplan_core::topp::{self, BoxLimits, Grid, Limits, TimingOptions};
use hydroplan_core::{
    Error, Intervals, Machine, Plan, PlanOptions, PlanRequest, Progress, Search, Timing, Trajectory, plan, reference,
    study_knots,
};

/// The request with the intervals `h` given: no search.
fn given(req: &PlanRequest, h: &[f64]) -> PlanRequest {
    PlanRequest {
        intervals: Intervals::Given(h.to_vec()),
        ..req.clone()
    }
}

/// Table 4.3's V0 intervals (s), the spline toppra 0.6 was fed.
const V0_INTERVALS: [f64; 7] = [1.44, 1.40, 2.23, 2.51, 2.70, 1.99, 1.43];
/// toppra 0.6.10 (TOPP-RA, Pham & Pham 2018), velocity 40/19/23 deg/s and acceleration
/// 20/10/12 deg/s² on that spline: duration at 1000 and at 100 grid intervals (s), as measured
/// with `benches/toppra_compare.py`. toppra holds the boxes at its grid points only.
const TOPPRA_1000_S: f64 = 8.5676;
const TOPPRA_100_S: f64 = 9.0745;

fn boxes() -> BoxLimits {
    BoxLimits {
        velocity: [40f64, 19.0, 23.0].map(f64::to_radians),
        acceleration: [20f64, 10.0, 12.0].map(f64::to_radians),
    }
}

#[test]
fn box_limits_agree_with_toppra() {
    let tr = Trajectory::new(&reference::table_4_2(), &V0_INTERVALS);
    let uniform = |n| topp::parameterize(&tr, &Limits::Box(boxes()), &TimingOptions::new(Grid::Uniform(n)));
    let t1000 = uniform(1000).unwrap().duration();
    let t100 = uniform(100).unwrap().duration();
    assert_relative_eq!(t1000, TOPPRA_1000_S, max_relative = 0.005);
    assert_relative_eq!(t100, TOPPRA_100_S, max_relative = 0.005);
}

#[test]
fn box_law_respects_the_boxes_and_passes_every_knot() {
    let knots = reference::table_4_2();
    let tr = Trajectory::new(&knots, &V0_INTERVALS);
    let law = topp::parameterize(&tr, &Limits::Box(boxes()), &TimingOptions::new(Grid::Uniform(1000))).unwrap();
    let b = boxes();
    let n = 4000;
    let mut worst = 0.0f64;
    for i in 0..=n {
        let s = topp::state_at(&tr, &law, law.duration() * i as f64 / n as f64);
        for ((v, a), (vl, al)) in s.vel.iter().zip(&s.acc).zip(b.velocity.iter().zip(&b.acceleration)) {
            worst = worst.max(v.abs() / vl).max(a.abs() / al);
        }
    }
    // Enforced at both ends of every grid interval. Inside one, the law's own states ask at most
    // the λ of eq. (3.6) that `box_lambdas` gives for that interval (a velocity ratio ≤ λ, an
    // acceleration ratio ≤ λ², as `box_lambdas_are_the_motions_own_inside_every_grid_interval`
    // checks): the discretization's own error bound, not a figure from one run.
    let lambda = topp::box_lambdas(&tr, &law, &b)
        .unwrap()
        .into_iter()
        .fold(1.0, f64::max);
    assert!(
        worst <= lambda * lambda * (1.0 + 1e-9),
        "worst box ratio {worst} beyond λ² = {}",
        lambda * lambda
    );
    for (k, s) in tr.knot_times().iter().enumerate() {
        let q = topp::state_at(&tr, &law, law.time_at(*s)).pos;
        for j in 0..3 {
            assert_relative_eq!(q[j], knots[k][j], epsilon = 1e-6);
        }
    }
}

/// Example 1 at `payload` kg with `timing`.
fn timed(payload: f64, timing: Timing) -> Plan {
    let options = PlanOptions {
        timing,
        ..PlanOptions::default()
    };
    common::example1(payload, options).unwrap()
}

/// Share of samples at which some limit is active: the pump flow within 0.1 % of what the pump
/// curve gives, or a pressure within 0.1 % of its relief (margin ≥ −1e-3), or, with a jerk bound,
/// some joint's jerk (exact, along the timing law) at ≥ 99.9 % of it.
/// How close to a limit a sample counts as on it (relative margin).
const ACTIVE_WINDOW: f64 = 1e-3;

fn active_share(m: &Machine, p: &Plan, jerk: Option<[f64; 3]>) -> f64 {
    let hyd = &m.hydraulics;
    let chain = m.chain_with_payload(p.payload_kg);
    let active = p
        .samples()
        .iter()
        .filter(|s| {
            let t = chain.inverse_dynamics(&s.state.pos, &s.state.vel, &s.state.acc, 1.0);
            let d = hyd.demands(&s.state.pos, &s.state.vel, &t);
            let on_jerk = jerk.is_some_and(|b| {
                let jk = p.jerk_at(s.t);
                (0..3).any(|j| jk[j].abs() >= 0.999 * b[j])
            });
            hyd.solve_margin(&d, None).value >= -ACTIVE_WINDOW || on_jerk
        })
        .count();
    active as f64 / p.samples().len() as f64
}

#[test]
fn optimal_timing_is_faster_feasible_and_resampled_in_time() {
    for kg in hydroplan_core::planner::STUDY_PAYLOADS_KG {
        let (m, p) = (common::machine(), timed(kg, Timing::Optimal));
        assert_eq!(p.timing, Timing::Optimal);
        assert!(
            p.duration() < 0.98 * p.constant_scaling_time_s,
            "{kg} kg: optimal {} vs constant {}",
            p.duration(),
            p.constant_scaling_time_s
        );
        let s = p.samples();
        assert!(s.len() >= 500);
        assert_eq!(s[0].t, 0.0);
        assert_relative_eq!(s[s.len() - 1].t, p.duration(), epsilon = 1e-9);
        for t in p.knot_times() {
            assert!(
                s.iter().any(|r| (r.t - t).abs() < 1e-9),
                "{kg} kg: knot time {t} not among the samples"
            );
        }
        for (k, t) in p.knot_times().iter().enumerate() {
            for (q, want) in p.at(*t).pos.iter().zip(&p.knots_joint[k]) {
                assert_relative_eq!(*q, *want, epsilon = 1e-6);
            }
        }
        let min_tip = p.options.min_tip_margin.unwrap_or(f64::NEG_INFINITY);
        for r in s {
            assert!(
                r.hydraulics.k >= 1.0 - 1e-6 && r.hydraulics.within_relief,
                "{kg} kg: infeasible at t = {}",
                r.t
            );
            assert!(
                r.tip_margin >= min_tip - 1e-9,
                "{kg} kg: tip margin {} below {min_tip} at t = {}",
                r.tip_margin,
                r.t
            );
        }
        // Uniform in time: the motion is re-sampled, not reported on the s grid.
        let dt = s[1].t - s[0].t;
        assert!(s.windows(2).all(|w| w[1].t - w[0].t <= dt * 1.0001));
        let _ = m;
    }
}

#[test]
fn some_limit_is_active_most_of_the_time_unloaded() {
    // Second-order optimum (no jerk bound) on the default 200-interval grid, refined where a
    // reported sample (evenly spaced or at a knot) is off every limit or past one: s̈ is constant
    // on each grid interval, so inside a coarse one the motion falls off a curved limit. The
    // constant scaling is on its limit at one instant only.
    let m = common::machine();
    let knots = common::preset("example1_pick_and_place.toml").knots;
    // Under the braking model the margin need not rise monotonically with s̈ where a swing eases
    // its braking: it then takes more of pump 2 from the stick's line, P2 falls while P1 rises,
    // and P1 + P2 peaks inside the braking range (docs/method.md). Example 1 at 500 kg has such a
    // ridge, which the parameterization's single-crossing search cannot follow, and the final
    // exact scaling slows the whole motion for it: that case is checked under the thesis's
    // reading only.
    for (kg, braking) in [
        (0.0, Braking::Ports),
        (5000.0, Braking::Ports),
        (0.0, Braking::Free),
        (500.0, Braking::Free),
        (5000.0, Braking::Free),
    ] {
        let off = PlanOptions {
            jerk_limit: hydroplan_core::JerkLimit::Off,
            braking,
            ..PlanOptions::default()
        };
        let p = plan(
            &m,
            &PlanRequest {
                knots: knots.clone(),
                payload_kg: kg,
                options: off,
                ..PlanRequest::default()
            },
            &Progress::none(),
        )
        .unwrap();
        let a_opt = active_share(&off.circuit(&m), &p, None);
        assert!(a_opt >= 0.8, "{kg} kg, {braking:?}: active share {a_opt}");
    }
    let c = timed(0.0, Timing::Constant);
    let a_const = active_share(&m, &c, None);
    assert!(a_const < 0.05, "constant scaling active share {a_const}");
}

#[test]
fn some_limit_is_active_most_of_the_time_with_the_jerk_bound() {
    // The default timing (the machine's jerk bound): the law is on the circuit's limits or the
    // jerk on its bound (after its 2e-4 planning reserve, within the 0.1 % that counts) at half
    // the samples or more (docs/validation.md has the shares). Off both are the stretches near
    // the spline's rest-to-rest ends, where the shape terms θ''' ṡ³ + 3 θ'' ṡ s̈ alone hold the
    // speed down (the cruise and runaway limits of `topp::jerk`), the steps where s⃛ turns from
    // one side of its window to the other, and, with the swing's published torque, the long
    // swing accelerations the bound ramps into and out of.
    let m = common::machine();
    let bound = m.joint_jerk_limit;
    for kg in hydroplan_core::planner::STUDY_PAYLOADS_KG {
        let p = timed(kg, Timing::Optimal);
        assert!(
            p.timing_law().is_jerk_bounded(),
            "{kg} kg: the jerk-bounded law was not the one reported"
        );
        let a = active_share(&m, &p, Some(bound));
        assert!(a >= 0.5, "{kg} kg: active share {a}");
    }
}

#[test]
fn never_slower_than_the_constant_scaling_on_given_intervals() {
    let m = common::machine();
    let p = common::preset("example1_pick_and_place.toml");
    for h in [
        V0_INTERVALS.to_vec(),
        vec![0.6; 7],
        vec![3.0, 0.5, 2.0, 0.7, 1.5, 0.9, 2.5],
    ] {
        for kg in [0.0, 3000.0] {
            let req = PlanRequest {
                knots: p.knots.clone(),
                payload_kg: kg,
                options: PlanOptions::default(),
                ..PlanRequest::default()
            };
            let opt = plan(&m, &given(&req, &h), &Progress::none()).unwrap();
            let req_c = PlanRequest {
                options: PlanOptions {
                    timing: Timing::Constant,
                    ..req.options
                },
                ..req.clone()
            };
            let con = plan(&m, &given(&req_c, &h), &Progress::none()).unwrap();
            assert!(
                opt.duration() <= con.duration() + 1e-9,
                "{h:?} {kg} kg: {} > {}",
                opt.duration(),
                con.duration()
            );
            assert_relative_eq!(opt.constant_scaling_time_s, con.duration(), max_relative = 1e-12);
            assert!(opt.runs.is_empty(), "given intervals are not searched");
        }
    }
}

/// The largest ratio |θ̇_j| / v_j, |θ̈_j| / a_j of `boxes()` over `n` + 1 evenly spaced times of a
/// motion whose positions `pos` gives, from central differences: (q(t + h) − q(t − h)) / 2h and
/// (q(t + h) − 2 q(t) + q(t − h)) / h² are weighted means of θ̇ and θ̈ over [t − h, t + h], so
/// they stay within the boxes wherever the motion does (to rounding), between the reported samples
/// too.
fn worst_box_ratio_between(pos: impl Fn(f64) -> [f64; 3], duration: f64, n: usize) -> f64 {
    let (b, h) = (boxes(), duration / n as f64);
    let mut worst = 0.0f64;
    for i in 1..n {
        let t = h * i as f64;
        let (q0, q1, q2) = (pos(t - h), pos(t), pos(t + h));
        for j in 0..3 {
            let vel = (q2[j] - q0[j]) / (2.0 * h);
            let acc = (q2[j] - 2.0 * q1[j] + q0[j]) / (h * h);
            worst = worst.max(vel.abs() / b.velocity[j]).max(acc.abs() / b.acceleration[j]);
        }
    }
    worst
}

#[test]
fn box_plan_is_within_half_a_percent_of_toppra_and_inside_the_boxes_throughout() {
    // The request `hydroplan plan example1_pick_and_place --intervals 1.44,1.40,2.23,2.51,2.70,
    // 1.99,1.43 --box-limits 40,19,23:20,10,12 --grid 1000 --jerk-limit none` makes.
    let m = common::machine();
    let preset = common::preset("example1_pick_and_place.toml");
    let req = PlanRequest {
        knots: preset.knots.clone(),
        payload_kg: preset.payload_kg,
        scene: preset.scene.clone(),
        intervals: Intervals::Given(V0_INTERVALS.to_vec()),
        options: PlanOptions {
            box_limits: Some(boxes()),
            grid: 1000,
            jerk_limit: hydroplan_core::JerkLimit::Off,
            ..PlanOptions::default()
        },
        ..PlanRequest::default()
    };
    let p = plan(&m, &req, &Progress::none()).unwrap();
    assert!(
        p.duration() < p.constant_scaling_time_s,
        "the optimal timing is reported, not the constant scaling"
    );
    assert_relative_eq!(p.duration(), TOPPRA_1000_S, max_relative = 0.005);
    let b = boxes();
    for s in p.samples() {
        for j in 0..3 {
            assert!(
                s.state.vel[j].abs() <= b.velocity[j] * (1.0 + 1e-9)
                    && s.state.acc[j].abs() <= b.acceleration[j] * (1.0 + 1e-9),
                "t {} joint {j}: {} rad/s, {} rad/s²",
                s.t,
                s.state.vel[j],
                s.state.acc[j]
            );
        }
    }
    let worst = worst_box_ratio_between(|t| p.at(t).pos, p.duration(), 10_000);
    assert!(worst <= 1.0 + 1e-6, "worst box ratio between the samples {worst}");
    // The same check catches the grid-only law on the same spline, which leaves the boxes inside
    // its grid intervals.
    let grid_only =
        topp::parameterize(&p.trajectory, &Limits::Box(b), &TimingOptions::new(Grid::Uniform(1000))).unwrap();
    let worst = worst_box_ratio_between(
        |t| topp::state_at(&p.trajectory, &grid_only, t).pos,
        grid_only.duration(),
        10_000,
    );
    assert!(worst > 1.001, "the grid-only law's worst box ratio {worst}");
}

#[test]
fn box_lambdas_are_the_motions_own_inside_every_grid_interval() {
    // The grid-only law (boxes held at the grid points) on Table 4.2's spline (quartic end pieces,
    // cubic ones between) and on the quintic through its first and last knots alone: per
    // interval, the λ of eq. (3.6) that dense samples of the law's own joint states ask, its ends
    // included, never exceeds `box_lambdas`' and, over the whole motion, comes within the
    // sampling's resolution of it; and that law leaves the boxes inside some interval.
    let knots = reference::table_4_2();
    let b = boxes();
    for tr in [
        Trajectory::new(&knots, &V0_INTERVALS),
        Trajectory::new(&[knots[0], knots[7]], &[8.0]),
    ] {
        let law = topp::parameterize(&tr, &Limits::Box(b), &TimingOptions::new(Grid::Uniform(200))).unwrap();
        let lambdas = topp::box_lambdas(&tr, &law, &b).unwrap();
        let grid = law.grid();
        assert_eq!(lambdas.len(), grid.len() - 1);
        let parts = 512;
        let mut sampled_worst = 0.0f64;
        for (i, lambda) in lambdas.iter().enumerate() {
            let (t0, t1) = (law.time_at(grid[i]), law.time_at(grid[i + 1]));
            let mut sampled = 0.0f64;
            for k in 0..=parts {
                // The interval's own end from inside (s̈ jumps there).
                let t = t0 + (t1 - t0) * (k as f64 / parts as f64).min(1.0 - 1e-9);
                let st = topp::state_at(&tr, &law, t);
                for j in 0..3 {
                    sampled = sampled
                        .max(st.vel[j].abs() / b.velocity[j])
                        .max((st.acc[j].abs() / b.acceleration[j]).sqrt());
                }
            }
            assert!(
                sampled <= lambda * (1.0 + 1e-9),
                "interval {i}: sampled {sampled}, λ {lambda}"
            );
            sampled_worst = sampled_worst.max(sampled);
        }
        let worst = lambdas.iter().copied().fold(0.0, f64::max);
        assert_relative_eq!(sampled_worst, worst, max_relative = 1e-4);
        assert!(
            worst > 1.001,
            "the grid-only law leaves the boxes inside an interval: λ {worst}"
        );
    }
}

#[test]
fn bad_new_options_are_typed_errors() {
    let m = common::machine();
    let p = common::preset("example1_pick_and_place.toml");
    let req = PlanRequest {
        knots: p.knots,
        payload_kg: 0.0,
        options: PlanOptions::default(),
        ..PlanRequest::default()
    };
    let run = |h: &[f64]| plan(&m, &given(&req, h), &Progress::none());
    assert!(matches!(
        run(&[1.0; 6]),
        Err(Error::BadIntervals {
            count: 6,
            expected: 7,
            ..
        })
    ));
    assert!(matches!(
        run(&[1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0]),
        Err(Error::BadIntervals { .. })
    ));
    assert!(matches!(
        run(&[1.0, 1.0, f64::NAN, 1.0, 1.0, 1.0, 1.0]),
        Err(Error::BadIntervals { .. })
    ));
    assert!(matches!(
        run(&[1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0]),
        Err(Error::BadIntervals { .. })
    ));
    let with = |o: PlanOptions| {
        plan(
            &m,
            &PlanRequest {
                options: o,
                ..req.clone()
            },
            &Progress::none(),
        )
    };
    assert!(matches!(
        with(PlanOptions {
            grid: 9,
            ..PlanOptions::default()
        }),
        Err(Error::BadOption { name: "grid", .. })
    ));
    let bad_box = BoxLimits {
        velocity: [1.0, 0.0, 1.0],
        acceleration: [1.0; 3],
    };
    assert!(matches!(
        with(PlanOptions {
            box_limits: Some(bad_box),
            ..PlanOptions::default()
        }),
        Err(Error::BadOption { name: "box_limits", .. })
    ));
    let nan_box = BoxLimits {
        velocity: [1.0; 3],
        acceleration: [1.0, f64::NAN, 1.0],
    };
    assert!(matches!(
        with(PlanOptions {
            box_limits: Some(nan_box),
            ..PlanOptions::default()
        }),
        Err(Error::BadOption { name: "box_limits", .. })
    ));
    assert!(matches!(
        with(PlanOptions {
            jerk_limit: hydroplan_core::JerkLimit::Value(-1.0),
            ..PlanOptions::default()
        }),
        Err(Error::BadOption { name: "jerk_limit", .. })
    ));
}

#[test]
fn default_search_is_never_worse_than_the_simplex_and_the_study_reports_it() {
    let m = common::machine();
    let p = common::preset("example1_pick_and_place.toml");
    let req = PlanRequest {
        knots: p.knots,
        payload_kg: 0.0,
        options: PlanOptions::default(),
        ..PlanRequest::default()
    };
    let simplex = PlanRequest {
        options: PlanOptions {
            search: Search::Simplex,
            ..req.options
        },
        ..req.clone()
    };
    let counts = [4, 6];
    let rows = study_knots(&m, &req, &counts, &Progress::none()).unwrap();
    let thesis = study_knots(&m, &simplex, &counts, &Progress::none()).unwrap();
    for (r, t) in rows.iter().zip(&thesis) {
        assert_eq!(r.knots, t.knots);
        assert!(r.converged, "{} knots: a run hit the evaluation cap", r.knots);
        assert!(
            r.constant_scaling_time_s <= t.constant_scaling_time_s + 1e-9,
            "{} knots: default {} worse than simplex {}",
            r.knots,
            r.constant_scaling_time_s,
            t.constant_scaling_time_s
        );
        assert!(r.final_time_s <= r.constant_scaling_time_s + 1e-9 && r.final_time_s < r.start_time_s);
        assert!(r.evaluations >= t.evaluations);
    }
}

/// Largest |Δθ̈ / Δt| between consecutive samples per joint (rad/s³). Rows can be milliseconds
/// apart (a knot-time row beside a regular one), which is no loophole either way: where θ̈ is
/// continuous, a difference quotient is the mean of θ⃛ between the rows, so it stays within any
/// bound θ⃛ keeps, however close the rows; a jump of θ̈ shows as jump / Δt.
fn max_jerk(p: &Plan) -> [f64; 3] {
    let mut out = [0.0f64; 3];
    for w in p.samples().windows(2) {
        let dt = w[1].t - w[0].t;
        if dt > 1e-6 {
            for (j, o) in out.iter_mut().enumerate() {
                *o = o.max(((w[1].state.acc[j] - w[0].state.acc[j]) / dt).abs());
            }
        }
    }
    out
}

/// The continuity bound holds along the reported motion: the joint jerk, exact along the timing
/// law and as the samples' difference quotients, within the bound of `motion.toml`.
#[test]
fn jerk_bound_keeps_accelerations_continuous_and_still_beats_the_constant_scaling() {
    let m = common::machine();
    let bound = m.joint_jerk_limit;
    let p = common::preset("example1_pick_and_place.toml");
    for kg in hydroplan_core::planner::STUDY_PAYLOADS_KG {
        let req = PlanRequest {
            knots: p.knots.clone(),
            payload_kg: kg,
            options: PlanOptions {
                jerk_limit: hydroplan_core::JerkLimit::Machine,
                ..PlanOptions::default()
            },
            ..PlanRequest::default()
        };
        let smooth = plan(&m, &req, &Progress::none()).unwrap();
        let free = plan(
            &m,
            &PlanRequest {
                options: PlanOptions {
                    jerk_limit: hydroplan_core::JerkLimit::Off,
                    ..req.options
                },
                ..req.clone()
            },
            &Progress::none(),
        )
        .unwrap();
        // Strictly faster: the jerk-bounded law was kept, not the constant-scaling fallback.
        assert!(
            smooth.duration() < smooth.constant_scaling_time_s && smooth.timing_law().is_jerk_bounded(),
            "{kg} kg: {} vs constant {}",
            smooth.duration(),
            smooth.constant_scaling_time_s
        );
        assert!(
            smooth.duration() >= free.duration(),
            "a bound cannot make the motion faster"
        );
        for r in smooth.samples() {
            assert!(
                r.hydraulics.k >= 1.0 - 1e-6 && r.hydraulics.within_relief,
                "{kg} kg: infeasible at t = {}",
                r.t
            );
        }
        let (js, jf) = (max_jerk(&smooth), max_jerk(&free));
        let exact = topp::jerk_ratio(&smooth.trajectory, smooth.timing_law(), &bound);
        assert!(exact <= 1.0 + 1e-9, "{kg} kg: jerk along the law {exact} × the bound");
        for j in 0..3 {
            // The law is planned inside the bound, and the final time scaling may speed it up to
            // the bound, never past it.
            assert!(
                js[j] <= bound[j] * (1.0 + 1e-9),
                "{kg} kg joint {j}: jerk {:.3} deg/s³ over the {:.0} bound",
                js[j].to_degrees(),
                bound[j].to_degrees()
            );
        }
        // The comparison means something only where the bound binds: the second-order optimum's
        // bang-bang accelerations break it on some joint, and the bound is then what slows it.
        assert!(
            (0..3).any(|j| jf[j] > bound[j] * (1.0 + 1e-6)),
            "{kg} kg: the unbounded law keeps the jerk bound ({jf:?} vs {bound:?}); the bound tests nothing"
        );
        assert!(
            smooth.duration() > free.duration(),
            "{kg} kg: a binding bound must cost time"
        );
    }
}

#[test]
fn a_cancel_stops_the_timing_itself() {
    // The jerk-bounded pass and the second-order one on Example 1's spline: with the flag set
    // they stop with Cancelled; with it clear they run to the end of the path, and the law they
    // give keeps the jerk bound and is no faster than the second-order optimum on the same grid.
    let m = Machine::bundled().unwrap();
    let chain = m.chain_with_payload(0.0);
    let limits = Limits::Hydraulic {
        hyd: &m.hydraulics,
        chain: &chain,
        tip: Some((&m.stability, 0.1)),
    };
    let tr = Trajectory::new(&reference::table_4_2(), &V0_INTERVALS);
    let grid = topp::jerk_grid(tr.duration(), 100);
    let set = std::sync::atomic::AtomicBool::new(true);
    let clear = std::sync::atomic::AtomicBool::new(false);
    let opts = |jerk, cancel| TimingOptions {
        grid: Grid::Points(&grid),
        jerk,
        cancel,
    };
    let bound = m.joint_jerk_limit;
    let free = topp::parameterize(&tr, &limits, &opts(None, Some(&clear))).unwrap();
    let smooth = topp::parameterize(&tr, &limits, &opts(Some(&bound), Some(&clear))).unwrap();
    for (law, jerk) in [(&free, None), (&smooth, Some(&bound))] {
        assert!(matches!(
            topp::parameterize(&tr, &limits, &opts(jerk, Some(&set))),
            Err(Error::Cancelled)
        ));
        let end = *law.grid().last().unwrap();
        approx::assert_relative_eq!(end, tr.duration(), max_relative = 1e-12);
        assert!(law.duration().is_finite() && law.duration() > 0.0);
    }
    assert!(smooth.is_jerk_bounded() && topp::jerk_ratio(&tr, &smooth, &bound) <= 1.0 + 1e-9);
    assert!(
        smooth.duration() >= free.duration() * (1.0 - 1e-9),
        "{} < {}",
        smooth.duration(),
        free.duration()
    );
}
