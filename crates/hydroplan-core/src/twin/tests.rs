//! The dynamic twin against what its equations predict: a slowed motion tracks the plan, a
//! spool step follows the valve's lag and eq. (2.11), the pumps' work is accounted for, relief
//! bounds every pressure.

use approx::assert_relative_eq;

use super::model::{Drive, Model, ix, scales};
use super::{Feedback, fly};
use crate::machine::Machine;
use crate::planner::Plan;
use crate::spline::Trajectory;
use crate::{Joints, PlanRequest, Preset, validate};

/// Example 1's first three knots, timed by hand (s per segment), as a plan shown as it is.
fn short_plan(m: &Machine, interval_s: f64, payload_kg: f64) -> Plan {
    let p = Preset::open("example1_pick_and_place", None).unwrap();
    let joints: Vec<Joints> = validate(m, &PlanRequest::new(p.knots, payload_kg)).unwrap().joints[..3].to_vec();
    let tr = Trajectory::new(&joints, &vec![interval_s; joints.len() - 1]);
    Plan::replay(m, tr, payload_kg, 40)
}

#[test]
fn a_motion_slowed_down_tracks_the_plan_ever_closer() {
    let m = Machine::bundled().unwrap();
    let mut last = f64::INFINITY;
    let mut first = f64::NAN;
    for interval in [1.5, 3.0, 6.0] {
        let plan = short_plan(&m, interval, 0.0);
        assert!(
            plan.samples().iter().all(|s| s.hydraulics.k >= 1.0 - 1e-9),
            "the slow plan is feasible"
        );
        let f = fly(&m, &plan, Feedback::None).unwrap();
        eprintln!("interval {interval} s: max deviation {:.2} mm", f.max_deviation_m * 1e3);
        assert!(f.max_deviation_m < last, "{} after {last}", f.max_deviation_m);
        if first.is_nan() {
            first = f.max_deviation_m;
        }
        last = f.max_deviation_m;
    }
    // Four times slower, the grapple strays less than half as far: the dynamic terms the
    // steady-state model leaves out fall at least as the speed does (to a quarter), and what
    // does not fall is the models' static difference at a crawl (the twin's swing drive losses
    // fade out below a small speed, its orifices turn laminar at small drops).
    assert!(last < 0.5 * first, "{last} against {first}");
}

#[test]
fn a_spool_step_follows_the_valve_lag_and_builds_pressure_by_eq_2_11() {
    let m = Machine::bundled().unwrap();
    let plan = short_plan(&m, 3.0, 0.0);
    let chain = m.chain_with_payload(0.0);
    let h = &m.hydraulics;
    let u = 6.0; // V on the boom: a 0.6 spool
    let model = Model {
        hyd: h,
        chain: &chain,
        drive: Drive {
            times: vec![0.0, 1.0],
            volts: vec![[0.0, u, 0.0, 0.0, 0.0]; 2],
        },
        reference: None,
        track: None,
        compliance: super::flight::compliances(&m),
        crossover: false,
    };
    let first = crate::planner::evaluate_state(&m, &chain, 0.0, plan.at(0.0));
    let y0 = super::flight::initial_state(&m, &model, &first);
    let times: Vec<f64> = (0..=40).map(|i| f64::from(i) * 0.005).collect();
    let (ys, _, _) = super::flight::integrate(&model, &y0, &times, &|_, _| Some(0)).unwrap();
    let (gain, tau) = (h.valve_input.gain_per_volt, h.valve_input.time_constant_s);
    for (t, y) in times.iter().zip(&ys) {
        // τ ẋ + x = K u from rest: x = K u (1 − e^(−t/τ)).
        assert_relative_eq!(y[ix::SPOOL + 1], gain * u * (1.0 - (-t / tau).exp()), epsilon = 1e-6);
    }
    // The boom's cap pressure between two outputs rises as eq. (2.11) says at the midpoint,
    // (Q_in − Ẋ A_cap) / C with Q_in through the inlet orifice.
    let sc = scales();
    let cap = ix::PRESSURE + 7;
    for i in [10, 20, 30] {
        let dt = times[i + 1] - times[i - 1];
        let rate = (ys[i + 1][cap] - ys[i - 1][cap]) * sc[cap] / dt;
        let y = &ys[i];
        let p_cap = y[cap] * sc[cap];
        let p1 = y[ix::PRESSURE] * sc[ix::PRESSURE];
        let x = y[ix::SPOOL + 1].abs();
        let q_in =
            super::orifice::checked_orifice(h.k * h.valves[1].inlet.eval(x), p1 - p_cap, h.dynamics.laminar_below);
        let x_dot = h.boom.jacobian(y[ix::THETA + 1]) * y[ix::OMEGA + 1];
        let predicted = (q_in - h.boom.area_cap * x_dot) / model.compliance[7];
        assert_relative_eq!(rate, predicted, max_relative = 0.05, epsilon = 1e4);
    }
    // And it did build: the spool opened the inlet, the cap side rose above its holding pressure.
    assert!(ys[40][cap] > y0[cap] + 0.1, "{} MPa after {} MPa", ys[40][cap], y0[cap]);
}

#[test]
fn the_pumps_work_is_the_losses_plus_the_energy_stored() {
    let m = Machine::bundled().unwrap();
    for (payload, feedback) in [(0.0, Feedback::None), (2000.0, Feedback::Pi)] {
        let plan = short_plan(&m, 2.0, payload);
        let f = fly(&m, &plan, feedback).unwrap();
        let e = f.energy;
        eprintln!("{payload} kg {feedback:?}: {e:?}");
        assert!(e.pump_work_j > 1e4, "{e:?}");
        assert!(
            e.residual_j().abs() <= 1e-4 * e.pump_work_j,
            "residual {} J of {} J",
            e.residual_j(),
            e.pump_work_j
        );
        // Every loss is a loss.
        for loss in [
            e.metering_j,
            e.open_centres_j,
            e.relief_j,
            e.make_up_j,
            e.return_line_j,
            e.damping_j,
        ] {
            assert!(loss >= -1e-9 * e.pump_work_j, "{e:?}");
        }
    }
}

#[test]
fn no_pressure_passes_its_relief_by_more_than_the_override() {
    let m = Machine::bundled().unwrap();
    // Fast enough that the pumps and the swing's relief are reached.
    let plan = short_plan(&m, 0.9, 2000.0);
    let f = fly(&m, &plan, Feedback::None).unwrap();
    eprintln!(
        "max over relief {:.3} MPa, max pressure {:.2} MPa",
        f.max_over_relief_pa / 1e6,
        f.max_pressure_pa / 1e6
    );
    assert!(
        f.max_over_relief_pa <= m.hydraulics.dynamics.relief_override,
        "{}",
        f.max_over_relief_pa
    );
}

#[test]
fn feedback_brings_the_grapple_closer_to_the_plan() {
    let m = Machine::bundled().unwrap();
    let plan = short_plan(&m, 1.5, 1000.0);
    let open = fly(&m, &plan, Feedback::None).unwrap();
    let closed = fly(&m, &plan, Feedback::Pi).unwrap();
    eprintln!(
        "open loop {:.1} mm (end {:.1}), PI {:.1} mm (end {:.1})",
        open.max_deviation_m * 1e3,
        open.end_deviation_m * 1e3,
        closed.max_deviation_m * 1e3,
        closed.end_deviation_m * 1e3
    );
    assert!(closed.end_deviation_m < open.end_deviation_m);
    assert!(closed.rms_deviation_m < open.rms_deviation_m);
}

#[test]
fn the_pump_energy_agrees_with_the_steady_state_estimate() {
    // Two ways to the same work: the twin's quadrature of (P1 + P2) Q over its own states, and
    // the trapezoid over the plan's steady-state operating points. Slow enough that the fluid
    // dynamics add little.
    let m = Machine::bundled().unwrap();
    for payload in [0.0, 2000.0] {
        let plan = short_plan(&m, 3.0, payload);
        let twin = fly(&m, &plan, Feedback::None).unwrap().energy.pump_work_j;
        let steady = crate::energy::plan_energy(&m, &plan).energy_kj * 1e3;
        eprintln!("{payload} kg: twin {twin:.0} J, steady state {steady:.0} J");
        assert_relative_eq!(twin, steady, max_relative = 0.02);
    }
}

#[test]
fn with_cross_overs_the_twin_flies_the_plan_and_keeps_its_energy_account() {
    // The cross-over circuit: two more passages and two more spools, driven by the plan's own
    // cross-over spools; the same balance must hold and the holding start must not move.
    let m = Machine::bundled().unwrap().with_crossover(true);
    let plan = short_plan(&m, 2.0, 1000.0);
    assert!(plan.samples().iter().all(|s| s.hydraulics.k >= 1.0 - 1e-9));
    let f = fly(&m, &plan, Feedback::None).unwrap();
    let e = f.energy;
    assert!(e.residual_j().abs() <= 1e-4 * e.pump_work_j, "{e:?}");
    let first = f.samples[0];
    assert_eq!(first.deviation_m, 0.0);
    // The ports hold the load at the start: some side above tank pressure on the boom.
    assert!(first.chambers[2].max(first.chambers[3]) > m.hydraulics.p_tank);
    assert!(f.max_over_relief_pa <= m.hydraulics.dynamics.relief_override);
}

/// Example 1's default plan at `payload_kg`, as the CLI plans it.
fn example1_plan(m: &Machine, payload_kg: f64) -> Plan {
    let p = Preset::open("example1_pick_and_place", None).unwrap();
    crate::plan(m, &PlanRequest::new(p.knots, payload_kg), &crate::Progress::none()).unwrap()
}

#[test]
fn track_with_the_measurement_delay_settles_without_a_limit_cycle() {
    // The hydraulics file's 10 ms delay, and twice it: the loop keeps its margin.
    let base = Machine::bundled().unwrap();
    let plan = short_plan(&base, 1.5, 1000.0);
    for scale in [1.0, 2.0] {
        let mut m = base.clone();
        m.hydraulics.tracking.measurement_delay_s *= scale;
        let f = fly(&m, &plan, Feedback::Track).unwrap();
        let settled = f.settled_at_s;
        eprintln!(
            "delay x{scale}: settled at {settled:?} s, end error {:.1} mm",
            f.end_error_m * 1e3
        );
        assert!(settled.is_some(), "never settled");
        if scale > 1.0 {
            // Twice the delay: it still settles (the loop keeps a margin); its spools may still
            // be creeping as the flight ends at the settling instant.
            continue;
        }
        // No limit cycle: after settling no spool swings across its dead band: the spread of
        // each spool over the flight's last 0.3 s stays inside the band's width.
        let band = super::track::dead_bands(&m.hydraulics);
        let end = f.samples[f.samples.len() - 1].t;
        let tail: Vec<_> = f.samples.iter().filter(|s| s.t >= end - 0.3).collect();
        for j in 0..3 {
            let (lo, hi) = tail.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s.spools[j]), b.max(s.spools[j]))
            });
            assert!(hi - lo < band[j], "spool {j} swings {lo}..{hi}");
        }
        // And the speed decays: slower over the last 0.3 s than anywhere in the motion.
        let fastest = f.samples.iter().fold(0.0_f64, |m, s| m.max(s.speed_m_s));
        assert!(tail.iter().all(|s| s.speed_m_s < 0.1 * fastest));
    }
}

#[test]
fn track_follows_example1_closer_than_pi_and_open_loop() {
    let m = Machine::bundled().unwrap();
    let plan = example1_plan(&m, 0.0);
    let fly_with = |f: Feedback| fly(&m, &plan, f).unwrap();
    let (none, pi, track) = (
        fly_with(Feedback::None),
        fly_with(Feedback::Pi),
        fly_with(Feedback::Track),
    );
    for f in [&none, &pi, &track] {
        eprintln!(
            "{}: max contour {:.1} mm, end error {:.1} mm, arrival {:?}",
            f.feedback.name(),
            f.max_contour_m * 1e3,
            f.end_error_m * 1e3,
            f.arrival_time_s
        );
    }
    for other in [&none, &pi] {
        assert!(track.max_contour_m < other.max_contour_m);
        assert!(track.rms_contour_m < other.rms_contour_m);
        assert!(track.end_error_m < other.end_error_m);
    }
    assert!(track.arrival_time_s.is_some());
    // Its energy account still balances with the controller's states in the solve.
    let e = track.energy;
    assert!(e.residual_j().abs() <= 1e-4 * e.pump_work_j, "{e:?}");
}

#[test]
fn the_default_feedback_is_the_tracking_controller() {
    assert_eq!(Feedback::default(), Feedback::Track);
    assert_eq!(Feedback::Track.name(), "track");
}
