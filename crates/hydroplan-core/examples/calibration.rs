//! Prints the figures the machine data is calibrated on (the project's issue allows exactly
//! two): V0' of Table 4.2's knots against the thesis's [0.43 0.42 0.67 0.75 0.81 0.6 0.43] s,
//! and the first feasible vertex against Table 4.3's 13.71 s.
//!
//! `cargo run -p hydroplan-core --example calibration --release`

use hydroplan_core::planner::{v0_lower_bound, v_max};
use hydroplan_core::scaling::Prepared;
use hydroplan_core::{Machine, Trajectory};

fn main() -> Result<(), hydroplan_core::Error> {
    let m = match std::env::args().nth(1) { Some(dir) => Machine::load_dir(dir)?, None => Machine::bundled()? };
    let knots = hydroplan_core::reference::table_4_2();
    let v = v_max(&m);
    println!("v_max (3.49): swing {:.1}, boom {:.1}, stick {:.1} deg/s", v[0].to_degrees(), v[1].to_degrees(), v[2].to_degrees());
    let thesis = hydroplan_core::reference::V0_LOWER_BOUND_S;
    let v0 = v0_lower_bound(&m, &knots);
    for (i, (a, b)) in v0.iter().zip(thesis).enumerate() {
        println!("V0'[{i}] = {a:.3} s (thesis {b}, {:+.1} %)", 100.0 * (a / b - 1.0));
    }
    for payload in [0.0, 500.0, 5000.0] {
        let chain = m.chain_with_payload(payload);
        let tr = Trajectory::new(&knots, &v0);
        let p = Prepared::new(&chain, &m.hydraulics, &tr, &tr.sample_points(12));
        let exact = p.exact_lambda(&m.hydraulics).unwrap_or(f64::NAN);
        let one = p.one_shot_lambda(&m.hydraulics);
        let total: f64 = v0.iter().sum();
        println!(
            "payload {payload:>6} kg: exact λ = {exact:.3} → V0 total {:.2} s; one-shot λ = {one:.3} → {:.2} s (thesis 13.71 s at 0 kg)",
            exact * total,
            one * total
        );
        // Where it binds: the sample with the largest margin at the exact scale.
        let scaled = tr.scaled(exact);
        let ev = hydroplan_core::evaluate(&m, &scaled, payload, 12);
        let worst = ev.iter().max_by(|a, b| (a.hydraulics.q_need / a.hydraulics.q_available).total_cmp(&(b.hydraulics.q_need / b.hydraulics.q_available))).unwrap();
        let h = &worst.hydraulics;
        println!(
            "    binds at t = {:.2} s: Q_need {:.0} L/min, Q_avail {:.0}, P1 {:.1} MPa, P2 {:.1} MPa, spools {:.2} {:.2} {:.2}",
            worst.t,
            h.q_need * 6e4,
            h.q_available * 6e4,
            h.p1 / 1e6,
            h.p2 / 1e6,
            h.valves[0].spool,
            h.valves[1].spool,
            h.valves[2].spool
        );
    }
    Ok(())
}
