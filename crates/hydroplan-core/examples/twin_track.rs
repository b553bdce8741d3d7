//! Flies a preset's default plan (planned as `hydroplan plan PRESET` plans it) with each feedback and prints what each flight reports:
//! `cargo run -p hydroplan-core --release --example twin_track -- [preset] [payload_kg] [none,pi,track]`.
//! `TRACKING="kp_v_per_deg = [1, 1, 1]; kt_v_per_knm = [0, 0, 0]"` replaces those lines of the
//! hydraulics file's `[tracking]` (a what-if of the gains, for tuning on the model).
//! `VERBOSE=N` prints every N-th sample of each flight (25 when N is not a number).

use std::time::Instant;

use hydroplan_core::machine::HYDRAULICS_FILE;
use hydroplan_core::twin::{Feedback, fly};
use hydroplan_core::{Machine, MachineSources, PlanRequest, Preset, Progress, plan};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let preset = args.get(1).map_or("example1_pick_and_place", String::as_str);
    let p = Preset::open(preset, None)?;
    let payload: f64 = args.get(2).map_or(Ok(p.payload_kg), |a| a.parse())?;
    let which = args.get(3).map_or("none,pi,track", String::as_str);
    let mut sources = MachineSources::bundled();
    if let Ok(over) = std::env::var("TRACKING") {
        let mut text = sources.text(HYDRAULICS_FILE)?.to_string();
        let start = text.find("[tracking]").ok_or("no [tracking]")?;
        for line in over.split(';').map(str::trim).filter(|l| !l.is_empty()) {
            let key = line.split('=').next().unwrap_or("").trim();
            let at = text[start..]
                .find(&format!("\n{key} ="))
                .ok_or(format!("no key {key}"))?
                + start
                + 1;
            let end = text[at..].find('\n').map_or(text.len(), |e| at + e);
            text.replace_range(at..end, line);
        }
        sources = sources.with(HYDRAULICS_FILE, text);
    }
    let m = Machine::parse(&sources)?;
    // As `hydroplan plan PRESET` plans it: the preset's work cell and knot tolerance, the
    // default options.
    let req = PlanRequest {
        scene: p.scene.clone(),
        knot_tolerance_m: p
            .knot_tolerance_m
            .as_ref()
            .map_or_else(Vec::new, |t| t.per_knot(p.knots.len())),
        ..PlanRequest::new(p.knots.clone(), payload)
    };
    let planned = plan(&m, &req, &Progress::none())?;
    println!("{preset} at {payload} kg: motion {:.3} s", planned.duration());
    for name in which.split(',') {
        let feedback = match name {
            "none" => Feedback::None,
            "pi" => Feedback::Pi,
            _ => Feedback::Track,
        };
        let started = Instant::now();
        let f = fly(&m, &planned, feedback)?;
        let ms = started.elapsed().as_secs_f64() * 1e3;
        let arrival = f.arrival_time_s.map_or("never".to_string(), |a| {
            format!("{a:.3} s ({:.3}x)", a / f.motion_time_s)
        });
        println!(
            "  {:5} max dev {:7.1} mm, end dev {:7.1} mm, max contour {:7.1} mm, rms contour {:6.1} mm, end error {:6.1} mm, arrival {arrival}, settled {:?}, swing overrun {:.2} deg, make-up {:.2} s, port relief {:.2} s, {} steps, {ms:.0} ms",
            feedback.name(),
            f.max_deviation_m * 1e3,
            f.end_deviation_m * 1e3,
            f.max_contour_m * 1e3,
            f.rms_contour_m * 1e3,
            f.end_error_m * 1e3,
            f.settled_at_s,
            f.swing_overrun_rad.to_degrees(),
            f.makeup_s,
            f.port_relief_s,
            f.steps
        );
        if std::env::var("VERBOSE").is_ok() {
            let every = std::env::var("VERBOSE").ok().and_then(|v| v.parse().ok()).unwrap_or(25);
            for s in f.samples.iter().step_by(every) {
                let at = planned.at(s.progress_s).pos;
                let e: [f64; 3] = std::array::from_fn(|j| (at[j] - s.joints[j]).to_degrees());
                println!(
                    "    t {:6.2} s {:6.2} joints {:8.2} {:8.2} {:8.2} planned {:8.2} {:8.2} {:8.2} spools {:6.3} {:6.3} {:6.3} dev {:6.0} contour {:6.0} speed {:5.2} error at s {:6.2} {:6.2} {:6.2} deg",
                    s.t,
                    s.progress_s,
                    s.joints[0].to_degrees(),
                    s.joints[1].to_degrees(),
                    s.joints[2].to_degrees(),
                    s.planned_joints[0].to_degrees(),
                    s.planned_joints[1].to_degrees(),
                    s.planned_joints[2].to_degrees(),
                    s.spools[0],
                    s.spools[1],
                    s.spools[2],
                    s.deviation_m * 1e3,
                    s.contour_m * 1e3,
                    s.speed_m_s,
                    e[0],
                    e[1],
                    e[2]
                );
            }
        }
    }
    Ok(())
}
