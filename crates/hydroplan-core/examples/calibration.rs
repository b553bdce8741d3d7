//! Prints the figures the machine data is calibrated on — V0' of Table 4.2's knots against the
//! thesis's [0.43 0.42 0.67 0.75 0.81 0.6 0.43] s and the first feasible vertex against Table
//! 4.3's 13.71 s under both feasible-solution converters (exact λ and the thesis's one-shot λ) —
//! with the linkage figures (J_max / J_min, strokes, holding capacity at reach).
//!
//! `cargo run -p hydroplan-core --example calibration --release [MACHINE_DIR]` reports;
//! `... --example calibration --release -- --search` also runs the systematic search over boom and
//! stick mount geometry that chose the bundled numbers: for each cylinder a grid over the shape
//! (l_r / l_p, δ), scaled so that min J gives the v_max that V0' asks (eq. 3.49, 3.50), kept when
//! J_max / J_min ≤ 1.5, the pins fit the links and the dead length is a real cylinder's; the
//! candidates are ranked by the first feasible vertex with the exact λ.
//!
//! `... -- --one-shot-search` calibrates what has neither a thesis nor a published figure (the
//! valve areas and the boom's mount geometry) on Table 4.3's 13.71 s under the thesis's own
//! converter (the one-shot λ), within the plausible ranges stated in `hydraulics.toml`: the
//! inlet and outlet areas scaled together so that the full-open inlet drop at Q_max lies in
//! 0.3 .. 2 MPa, the open-centre areas so that the stand-by pressure at Q_max lies in
//! 0.5 .. 2.5 MPa, the boom shapes of `--search`. It then reports the pump power W that a
//! constant-power curve would need for 13.71 s with the rest of the machine as it is.

use hydroplan_core::actuator::Cylinder;
use hydroplan_core::kinematics::Limit;
use hydroplan_core::planner::v0_lower_bound;
use hydroplan_core::scaling::{LambdaOptions, Prepared};
use hydroplan_core::{Machine, Trajectory};

/// J over a joint's range: (min |J|, max |J|, sign), 400 points.
fn j_range(c: &Cylinder, lim: Limit) -> (f64, f64, f64) {
    let js: Vec<f64> = (0..=400)
        .map(|i| c.jacobian(lim.min + (lim.max - lim.min) * i as f64 / 400.0))
        .collect();
    let sign = if js.iter().all(|j| *j > 0.0) {
        1.0
    } else if js.iter().all(|j| *j < 0.0) {
        -1.0
    } else {
        0.0
    };
    let a: Vec<f64> = js.iter().map(|j| j.abs()).collect();
    (
        a.iter().copied().fold(f64::INFINITY, f64::min),
        a.iter().copied().fold(0.0, f64::max),
        sign,
    )
}

/// Largest payload (kg) every actuator can hold within relief at pose q (gravity only).
fn holding_capacity(m: &Machine, q: &[f64; 3]) -> f64 {
    let h = &m.hydraulics;
    let holds = |kg: f64| {
        let g = m.chain_with_payload(kg).inverse_dynamics(q, &[0.0; 3], &[0.0; 3], 1.0);
        h.boom.demand(q[1], 0.0, g[1], h.p_tank).p_hold <= h.main_relief
            && h.stick.demand(q[2], 0.0, g[2], h.p_tank).p_hold <= h.main_relief
    };
    if !holds(0.0) {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0, 50_000.0);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if holds(mid) { lo = mid } else { hi = mid }
    }
    lo
}

/// First feasible vertex V0 = λ V0' (s): exact λ on the planner's reported grid (72 samples per
/// segment for 7 segments), one-shot λ on its search grid (8 per segment), as `plan` makes them.
fn first_vertex(m: &Machine, payload: f64) -> (f64, f64) {
    let knots = hydroplan_core::reference::table_4_2();
    let v0 = v0_lower_bound(m, &knots);
    let total: f64 = v0.iter().sum();
    let chain = m.chain_with_payload(payload);
    let tr = Trajectory::new(&knots, &v0);
    let exact = Prepared::new(&chain, &m.hydraulics, &tr, &tr.sample_points(72))
        .exact_lambda_with(&m.hydraulics, LambdaOptions::default())
        .found()
        .unwrap_or(f64::NAN);
    let one = Prepared::new(&chain, &m.hydraulics, &tr, &tr.sample_points(8)).one_shot_lambda(&m.hydraulics);
    (exact * total, one * total)
}

fn report(m: &Machine) {
    let knots = hydroplan_core::reference::table_4_2();
    let v = hydroplan_core::planner::v_max(m);
    println!(
        "v_max (3.49): swing {:.1}, boom {:.1}, stick {:.1} deg/s",
        v[0].to_degrees(),
        v[1].to_degrees(),
        v[2].to_degrees()
    );
    let v0 = v0_lower_bound(m, &knots);
    for (i, (a, b)) in v0.iter().zip(hydroplan_core::reference::V0_LOWER_BOUND_S).enumerate() {
        println!("V0'[{i}] = {a:.3} s (thesis {b}, {:+.1} %)", 100.0 * (a / b - 1.0));
    }
    let h = &m.hydraulics;
    for (name, c, j) in [("boom", &h.boom, 1), ("stick", &h.stick, 2)] {
        let lim = m.kinematics.limits[j].expect("boom and stick have limits");
        let (lo, hi, _) = j_range(c, lim);
        let (x0, x1) = (c.displacement(lim.min), c.displacement(lim.max));
        println!(
            "{name}: J {lo:.3} .. {hi:.3} m/rad, J_max/J_min = {:.3}; X over the range {:.3} .. {:.3} m (stroke {:.3} m, file {:.2} m), pin-to-pin {:.3} .. {:.3} m",
            hi / lo,
            x0.min(x1),
            x0.max(x1),
            (x1 - x0).abs(),
            c.stroke,
            c.length(lim.min).min(c.length(lim.max)),
            c.length(lim.min).max(c.length(lim.max))
        );
    }
    let reach = [0.0, 0.0, m.kinematics.limits[2].map_or(0.0, |l| l.max)];
    let far = knots
        .iter()
        .copied()
        .max_by(|a, b| {
            m.forward(a)[0]
                .hypot(m.forward(a)[1])
                .total_cmp(&m.forward(b)[0].hypot(m.forward(b)[1]))
        })
        .unwrap_or(reach);
    let r = |q: &[f64; 3]| m.forward(q)[0].hypot(m.forward(q)[1]);
    println!(
        "holding capacity: {:.0} kg at full reach ({:.2} m, boom 0, stick at its upper limit); {:.0} kg at Example 1's farthest knot ({:.2} m)",
        holding_capacity(m, &reach),
        r(&reach),
        holding_capacity(m, &far),
        r(&far)
    );
    for payload in hydroplan_core::planner::STUDY_PAYLOADS_KG {
        let (e, o) = first_vertex(m, payload);
        let t = hydroplan_core::reference::FIRST_FEASIBLE_VERTEX_S;
        println!(
            "payload {payload:>6} kg: first feasible vertex, exact λ {e:.2} s ({:+.1} %), one-shot λ {o:.2} s ({:+.1} %) (thesis 13.71 s at 0 kg)",
            100.0 * (e / t - 1.0),
            100.0 * (o / t - 1.0)
        );
    }
}

/// Grid search over one cylinder's shape; returns candidates (lp, lr, δ, ratio, stroke, dead).
fn shapes(
    c: &Cylinder,
    lim: Limit,
    sign: f64,
    min_j: f64,
    lp_range: (f64, f64),
    lr_range: (f64, f64),
    dead_range: (f64, f64),
) -> Vec<Cylinder> {
    let mut out = Vec::new();
    for ir in 0..=60 {
        let rho = 0.2 * (30.0f64).powf(ir as f64 / 60.0); // lr / lp from 0.2 to 6
        for id in 0..360 {
            let delta = (id as f64 - 180.0).to_radians();
            let unit = Cylinder {
                lp: 1.0,
                lr: rho,
                delta1: c.delta1,
                delta2: delta - c.delta1,
                ..*c
            };
            let (lo, hi, s) = j_range(&unit, lim);
            if s != sign || hi / lo > 1.5 {
                continue;
            }
            let scale = min_j / lo;
            let mut cand = Cylinder {
                lp: scale,
                lr: scale * rho,
                ..unit
            };
            let (l0, l1) = (cand.length(lim.min), cand.length(lim.max));
            let (lmin, lmax) = (l0.min(l1), l0.max(l1));
            let stroke = lmax - lmin;
            let dead = lmin - stroke;
            let inside = |v: f64, r: (f64, f64)| v >= r.0 && v <= r.1;
            if inside(cand.lp, lp_range) && inside(cand.lr, lr_range) && inside(dead, dead_range) {
                cand.retracted_length = lmin;
                cand.stroke = stroke;
                out.push(cand);
            }
        }
    }
    out
}

fn search(base: &Machine) {
    let h = &base.hydraulics;
    let q_max = h.pump.max_flow();
    // v_max that centres V0' on the thesis's figures (boom-limited segments 0, 3, 5; stick-limited 1, 2, 4, 6).
    let (v_boom, v_stick) = (19.0f64.to_radians(), 22.6f64.to_radians());
    let lim_b = base.kinematics.limits[1].expect("boom limit");
    let lim_s = base.kinematics.limits[2].expect("stick limit");
    // Pins must fit the links (boom foot bracket, 5.19 m boom; stick tail) and the dead length
    // (retracted pin-to-pin minus stroke) be that of a real cylinder of this size, 0.45 .. 1.0 m.
    let booms = shapes(
        &h.boom,
        lim_b,
        1.0,
        q_max / (h.boom.area_cap * v_boom),
        (0.6, 1.6),
        (1.5, 3.2),
        (0.45, 1.0),
    );
    let sticks = shapes(
        &h.stick,
        lim_s,
        -1.0,
        q_max / (h.stick.area_cap * v_stick),
        (1.5, 4.2),
        (0.4, 1.4),
        (0.5, 1.2),
    );
    println!("{} boom shapes, {} stick shapes pass", booms.len(), sticks.len());
    // No linkage of eq. (2.5) can do better than J_max / J_min = 1 / cos(range / 2): the moment
    // arm l_p l_r sin(θ + δ) / l is largest with the cylinder square to the lever and falls at
    // least as the cosine of the angle turned from there.
    for (name, lim) in [("boom", lim_b), ("stick", lim_s)] {
        println!(
            "{name}: range {:.0} deg, best possible J_max/J_min = {:.3}",
            (lim.max - lim.min).to_degrees(),
            1.0 / (0.5 * (lim.max - lim.min)).cos()
        );
    }
    let sticks = if sticks.is_empty() { vec![h.stick] } else { sticks };
    // Thin each family to a spread of J ratios (the part that matters for the flows).
    let thin = |v: Vec<Cylinder>, lim: Limit| -> Vec<Cylinder> {
        let mut v = v;
        v.sort_by(|a, b| (j_range(a, lim).1 / j_range(a, lim).0).total_cmp(&(j_range(b, lim).1 / j_range(b, lim).0)));
        let n = v.len();
        (0..n).step_by((n / 12).max(1)).map(|i| v[i]).collect()
    };
    let (booms, sticks) = (thin(booms, lim_b), thin(sticks, lim_s));
    let mut results = Vec::new();
    for b in &booms {
        for s in &sticks {
            let mut m = base.clone();
            m.hydraulics.boom = *b;
            m.hydraulics.stick = *s;
            let (e, o) = first_vertex(&m, 0.0);
            let (e5, _) = first_vertex(&m, 5000.0);
            let reach = [0.0, 0.0, lim_s.max];
            results.push((e, o, e5, holding_capacity(&m, &reach), *b, *s));
        }
    }
    // Example 1 must stay plannable with 5000 kg (the thesis plans it).
    results.retain(|r| r.2.is_finite());
    results.sort_by(|a, b| (a.0 - 13.71).abs().total_cmp(&(b.0 - 13.71).abs()));
    for (e, o, e5, cap, b, s) in results.iter().take(6) {
        println!(
            "exact {e:.2} s, one-shot {o:.2} s, 5000 kg exact {e5:.2} s, capacity at reach {cap:.0} kg | boom lp {:.3} lr {:.3} δ {:.1}° J ratio {:.3} stroke {:.3} | stick lp {:.3} lr {:.3} δ {:.1}° J ratio {:.3} stroke {:.3}",
            b.lp,
            b.lr,
            (b.delta1 + b.delta2).to_degrees(),
            j_range(b, lim_b).1 / j_range(b, lim_b).0,
            b.stroke,
            s.lp,
            s.lr,
            (s.delta1 + s.delta2).to_degrees(),
            j_range(s, lim_s).1 / j_range(s, lim_s).0,
            s.stroke
        );
    }
}

/// The machine with every main valve's inlet and outlet areas scaled by `io` and bypass by `by`.
fn scaled_valves(base: &Machine, io: f64, by: f64) -> Machine {
    use hydroplan_core::hydraulics::{Table, Valve};
    let scale = |t: &Table, f: f64| {
        let pts: Vec<[f64; 2]> = t.points().map(|(x, a)| [x, a * f]).collect();
        Table::new(&pts).expect("same breakpoints")
    };
    let mut m = base.clone();
    for v in m.hydraulics.valves.iter_mut() {
        *v = Valve::new(scale(&v.inlet, io), scale(&v.outlet, io), scale(&v.bypass, by));
    }
    m
}

/// A constant-power pump curve Q (P1 + P2) = W above the flow limit (W in kW), sampled up to
/// both pumps at relief (the bundled table's span; past it the table holds its last flow).
fn constant_power(m: &mut Machine, kw: f64) {
    let q = m.hydraulics.pump.max_flow();
    let corner = kw * 1e3 / q;
    let top = (2.0 * m.hydraulics.main_relief).max(1.01 * corner);
    let pts: Vec<[f64; 2]> = std::iter::once([0.0, q])
        .chain(
            (0..=60)
                .map(|i| corner * (top / corner).powf(i as f64 / 60.0))
                .map(|p| [p, kw * 1e3 / p]),
        )
        .collect();
    m.hydraulics.pump.table = hydroplan_core::hydraulics::Table::new(&pts).expect("increasing pressures");
}

fn one_shot_search(base: &Machine) {
    let h = &base.hydraulics;
    let q_max = h.pump.max_flow();
    let v = &h.valves[0];
    let (a_in, a_by) = (v.inlet.eval(1.0), v.bypass.eval(0.0));
    // Areas giving the ends of the plausible ranges: a = Q / (k sqrt(dP)), eq. (2.10).
    let area = |dp_mpa: f64| q_max / (h.k * (dp_mpa * 1e6).sqrt());
    let io_range = (area(2.0) / a_in, area(0.3) / a_in);
    let by_range = (area(2.5) / a_by, area(0.5) / a_by);
    println!(
        "valve scales: inlet/outlet x{:.2} .. x{:.2} (full-open inlet {:.0} .. {:.0} mm^2), bypass x{:.2} .. x{:.2} (neutral {:.0} .. {:.0} mm^2)",
        io_range.0,
        io_range.1,
        io_range.0 * a_in * 1e6,
        io_range.1 * a_in * 1e6,
        by_range.0,
        by_range.1,
        by_range.0 * a_by * 1e6,
        by_range.1 * a_by * 1e6
    );
    let lim_b = base.kinematics.limits[1].expect("boom limit");
    let (lo, _, _) = j_range(&h.boom, lim_b);
    let mut booms = shapes(&h.boom, lim_b, 1.0, lo, (0.6, 1.6), (1.5, 3.2), (0.45, 1.0));
    booms.sort_by(|a, b| {
        (j_range(a, lim_b).1 / j_range(a, lim_b).0).total_cmp(&(j_range(b, lim_b).1 / j_range(b, lim_b).0))
    });
    let n = booms.len();
    let mut booms: Vec<Cylinder> = (0..n).step_by((n / 8).max(1)).map(|i| booms[i]).collect();
    booms.push(h.boom);
    let steps = 5;
    let at = |r: (f64, f64), i: usize| r.0 * (r.1 / r.0).powf(i as f64 / (steps - 1) as f64);
    let mut best: Option<(f64, f64, f64, f64, Cylinder)> = None;
    let (mut lo_o, mut hi_o, mut count) = (f64::INFINITY, 0.0f64, 0);
    for i in 0..steps {
        for j in 0..steps {
            let (io, by) = (at(io_range, i), at(by_range, j));
            let m0 = scaled_valves(base, io, by);
            for b in &booms {
                let mut m = m0.clone();
                m.hydraulics.boom = *b;
                let (e, o) = first_vertex(&m, 0.0);
                (lo_o, hi_o, count) = (lo_o.min(o), hi_o.max(o), count + 1);
                if best.as_ref().is_none_or(|x| (o - 13.71).abs() < (x.1 - 13.71).abs()) {
                    best = Some((e, o, io, by, *b));
                }
            }
        }
    }
    println!("{count} candidates: one-shot first vertex {lo_o:.2} .. {hi_o:.2} s");
    if let Some((e, o, io, by, b)) = best {
        println!(
            "closest to 13.71 s under the one-shot λ: one-shot {o:.2} s (exact {e:.2} s) at inlet/outlet x{io:.2}, bypass x{by:.2}, boom lp {:.3} lr {:.3} δ {:.1}° J ratio {:.3}",
            b.lp,
            b.lr,
            (b.delta1 + b.delta2).to_degrees(),
            j_range(&b, lim_b).1 / j_range(&b, lim_b).0
        );
    }
    let (_, o) = first_vertex(base, 0.0);
    println!(
        "bundled machine: one-shot {o:.2} s with W = {:.1} kW",
        h.pump.power() / 1e3
    );
    // The sample that sets the one-shot λ: the least k of the unscaled V0' motion (search grid).
    let knots = hydroplan_core::reference::table_4_2();
    let v0 = v0_lower_bound(base, &knots);
    let samples = hydroplan_core::evaluate(base, &Trajectory::new(&knots, &v0), 0.0, 8);
    if let Some(w) = samples.iter().min_by(|a, b| a.hydraulics.k.total_cmp(&b.hydraulics.k)) {
        let op = &w.hydraulics;
        println!(
            "least k of V0' at t = {:.2} s: k = {:.3}, pumps receive {:.1} L/min against {:.1} L/min asked, P1 {:.1} MPa, P2 {:.1} MPa, spools {:.2} / {:.2} / {:.2}",
            w.t,
            op.k,
            op.q_pump * 60_000.0,
            op.q_need * 60_000.0,
            op.p1 / 1e6,
            op.p2 / 1e6,
            op.valves[0].spool,
            op.valves[1].spool,
            op.valves[2].spool
        );
    }
    // Pump power a constant-power curve needs for 13.71 s, the rest as bundled (bisection in W).
    let one_shot_at = |kw: f64| {
        let mut m = base.clone();
        constant_power(&mut m, kw);
        first_vertex(&m, 0.0).1
    };
    let (mut lo_kw, mut hi_kw) = (h.pump.power() / 1e3, 1000.0);
    if one_shot_at(hi_kw) > 13.71 {
        println!("no W up to {hi_kw} kW gives 13.71 s under the one-shot λ");
        return;
    }
    for _ in 0..30 {
        let mid = 0.5 * (lo_kw + hi_kw);
        if one_shot_at(mid) > 13.71 {
            lo_kw = mid
        } else {
            hi_kw = mid
        }
    }
    println!("W for 13.71 s under the one-shot λ (constant power above Q_max): {hi_kw:.1} kW");
}

fn main() -> Result<(), hydroplan_core::Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = args.first().filter(|a| !a.starts_with("--"));
    let mut m = match dir {
        Some(d) => Machine::load(d)?,
        None => Machine::bundled()?,
    };
    // `--power KW`: try a constant-power pump curve Q (P1 + P2) = W above the flow limit instead.
    if let Some(kw) = args
        .iter()
        .position(|a| a == "--power")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse::<f64>().ok())
    {
        constant_power(&mut m, kw);
        println!(
            "pump: constant power {kw} kW above {:.1} MPa",
            kw * 1e3 / m.hydraulics.pump.max_flow() / 1e6
        );
    }
    report(&m);
    if args.iter().any(|a| a == "--search") {
        search(&m);
    }
    if args.iter().any(|a| a == "--one-shot-search") {
        one_shot_search(&m);
    }
    Ok(())
}
