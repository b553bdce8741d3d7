//! The pumps' energy of a plan and the least-pump-energy timing of its path: the energy is the
//! trapezoid of (P1 + P2) Q over the reported samples, the actuators' share is the linkage's
//! mechanical work, and the least-energy law keeps the limits at every grid point, lasts the
//! duration asked for and spends no more than the uniformly stretched law.

use crate::common;

use std::sync::atomic::AtomicBool;

use approx::assert_relative_eq;
use hydroplan_core::energy::study::{TIME_BUCKETS, energy_graph, law_energy};
use hydroplan_core::energy::{STUDY_STRETCHES, plan_energy, pump_power_w, study_energy};
use hydroplan_core::topp::Limits;
use hydroplan_core::{PlanOptions, PlanRequest, Progress, plan};

#[test]
fn plan_energy_is_the_trapezoid_of_pump_power_and_driving_actuators_get_the_linkage_work() {
    let (m, p) = (
        common::machine(),
        common::example1(500.0, PlanOptions::default()).unwrap(),
    );
    let e = plan_energy(&m, &p);
    let s = p.samples();
    let (mut hand, mut fuel) = (0.0, 0.0);
    for w in s.windows(2) {
        let dt = w[1].t - w[0].t;
        let power = |x: &hydroplan_core::Sample| (x.hydraulics.p1 + x.hydraulics.p2) * x.hydraulics.q_pump;
        hand += 0.5 * dt * (power(&w[0]) + power(&w[1]));
        fuel += 0.5 * dt * (m.engine.fuel_rate_g_per_s(power(&w[0])) + m.engine.fuel_rate_g_per_s(power(&w[1])));
    }
    // Every moving actuator's ports, p_in q_in − p_out q_out, carry the linkage's T θ̇ (eqs. 2.3,
    // 2.20 in steady state): where it drives its load and, with the outlet braking, where the
    // load overruns. The swing drive's mechanical efficiency η sits between: its ports carry
    // T θ̇ / η driving and T θ̇ η braking.
    let (mut driving, mut braking) = (0, 0);
    let eta = m.hydraulics.swing.mechanical_efficiency;
    for x in s {
        let d = m.hydraulics.demands(&x.state.pos, &x.state.vel, &x.torque);
        for a in (0..3).filter(|&a| d[a].moving) {
            let v = &x.hydraulics.valves[a];
            let ports = v.p_in * d[a].q_in - v.p_out * d[a].q_out;
            let work = x.torque[a] * x.state.vel[a];
            let drive = if a > 0 {
                1.0
            } else if work >= 0.0 {
                1.0 / eta
            } else {
                eta
            };
            assert_relative_eq!(ports, work * drive, max_relative = 1e-6, epsilon = 1e-3);
            if work >= 0.0 { driving += 1 } else { braking += 1 }
        }
    }
    assert!(
        driving > s.len() / 2 && braking > 20,
        "{driving} driving and {braking} braking actuator samples of {}",
        s.len()
    );
    assert_relative_eq!(e.energy_kj, hand / 1e3, max_relative = 1e-12);
    assert_relative_eq!(e.fuel_g, fuel, max_relative = 1e-12);
    // Every loss is a loss, and the pumps' energy covers them and the work.
    assert!(
        e.open_centre_kj > 0.0 && e.relief_kj >= 0.0 && e.valves_kj > 0.0,
        "{e:?}"
    );
    assert!(e.actuators_kj < e.energy_kj);
    // Fuel at least the engine's rate with idle pumps over the whole motion, at most its rate at
    // the pumps' rating.
    let t = p.duration();
    assert!(e.fuel_g >= m.engine.fuel_rate_g_per_s(0.0) * t * (1.0 - 1e-12));
    assert!(e.fuel_g <= m.engine.fuel_rate_g_per_s(m.engine.pump_hydraulic_rating_w() * 1.01) * t);
    // The uniform stretch by 1 is the plan's own motion at its own samples.
    let same = law_energy(&m, &p, p.timing_law(), Some(1.0));
    assert_relative_eq!(same.energy_kj, e.energy_kj, max_relative = 1e-9);
    assert!(s.iter().all(|x| pump_power_w(&x.hydraulics) > 0.0));
}

#[test]
fn least_energy_law_keeps_the_limits_lasts_the_duration_and_spends_no_more_than_the_uniform_stretch() {
    for payload_kg in [0.0, 5000.0] {
        least_energy_case(payload_kg);
    }
}

fn least_energy_case(payload_kg: f64) {
    let (m, p) = (
        common::machine(),
        common::example1(payload_kg, PlanOptions::default()).unwrap(),
    );
    let cancel = AtomicBool::new(false);
    let stretches = STUDY_STRETCHES;
    let graph = energy_graph(&m, &p, &stretches, &cancel).unwrap();
    let t_min = p.duration();
    let durations: Vec<f64> = stretches.iter().map(|s| s * t_min).collect();
    let laws = graph.for_durations(&durations, TIME_BUCKETS, &cancel).unwrap();
    let width = durations.iter().copied().fold(0.0, f64::max) * (1.0 + 1.0 / TIME_BUCKETS as f64) / TIME_BUCKETS as f64;
    let chain = m.chain_with_payload(p.payload_kg);
    let limits = Limits::Hydraulic {
        hyd: &m.hydraulics,
        chain: &chain,
        tip: p.options.min_tip_margin.map(|t| (&m.stability, t)),
    };
    for ((&sigma, &d), law) in stretches.iter().zip(&durations).zip(&laws) {
        // The duration asked for, σ = 1 the minimum time among them, to within two time buckets.
        assert!(
            (law.duration() - d).abs() <= 2.0 * width,
            "σ = {sigma}: {} s for {d} s (bucket {width} s)",
            law.duration()
        );
        // Inside the same limits as the optimal law at every grid point, with the s̈ of the
        // interval before it and after it, and at every interval's midpoint.
        let (s, x) = (law.law.grid(), law.law.speeds_squared());
        for i in 0..s.len() - 1 {
            let ds = s[i + 1] - s[i];
            let u = (x[i + 1] - x[i]) / (2.0 * ds);
            for (at, xx) in [
                (s[i], x[i]),
                (s[i + 1], x[i + 1]),
                (0.5 * (s[i] + s[i + 1]), x[i] + ds * u),
            ] {
                let g = limits.margin(&limits.point(&p.trajectory, at), xx, u);
                assert!(g <= 1e-9, "σ = {sigma}: margin {g} at s = {at}");
            }
        }
        // Stretched (σ > 1), the uniform law is a path of the graph: its levels include 1/σ, and
        // with s̈ constant on each interval it keeps the limits (σ = 1, the plan's own law on its
        // limits, needs its jerk-bounded s̈ there). At its own duration the least-energy law
        // spends no more on the graph's measure, up to the drift of paths replaced within a time
        // bucket (module header of topp::least_energy): 1e-3.
        if sigma == 1.0 {
            continue;
        }
        let (t_u, e_u) = graph
            .uniform(1.0 / sigma)
            .expect("the stretched law is a path of the graph");
        let at_u = &graph.for_durations(&[t_u], TIME_BUCKETS, &cancel).unwrap()[0];
        assert!(
            at_u.energy_j <= e_u * (1.0 + 1e-3),
            "σ = {sigma}: {} J > {e_u} J",
            at_u.energy_j
        );
    }
    // Evaluated as plans are (samples of the circuit), for σ > 1 the least-energy law spends no
    // more than the uniform stretch, to 1 %: it minimizes the grid's trapezoid with s̈ constant on
    // each interval, while the plan's law is jerk-bounded (s̈ varies inside an interval) and both
    // are measured on the reported samples, not the grid.
    let study = study_energy(&m, &p, &stretches, &cancel, &|_| {}).unwrap();
    for r in study.rows.iter().filter(|r| r.stretch > 1.0) {
        assert!(r.energy_kj <= r.baseline_energy_kj * 1.01, "{r:?}");
        assert!(r.fuel_g <= r.baseline_fuel_g * 1.01, "{r:?}");
    }
    assert_relative_eq!(
        study.rows[0].baseline_energy_kj,
        plan_energy(&m, &p).energy_kj,
        max_relative = 1e-9
    );
}

#[test]
fn stretches_below_one_and_plain_boxes_are_refused() {
    let (m, p) = (
        common::machine(),
        common::example1(0.0, PlanOptions::default()).unwrap(),
    );
    let cancel = AtomicBool::new(false);
    let err = study_energy(&m, &p, &[1.0, 0.9], &cancel, &|_| {}).unwrap_err();
    assert!(err.to_string().contains("stretch"), "{err}");
    let boxes = hydroplan_core::BoxLimits {
        velocity: [0.5; 3],
        acceleration: [1.0; 3],
    };
    let mut req = PlanRequest::new(common::preset("example1_pick_and_place.toml").knots, 0.0);
    req.options.box_limits = Some(boxes);
    let boxed = plan(&m, &req, &Progress::none()).unwrap();
    let err = study_energy(&m, &boxed, &[1.0], &cancel, &|_| {}).unwrap_err();
    assert!(err.to_string().contains("box_limits"), "{err}");
}
