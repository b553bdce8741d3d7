//! The work-cell figures: motion time, least clearance and planning time of Example 1 and the
//! truck-loading preset, and the collision check's cost against samples and obstacles.
//! `cargo run -p hydroplan-core --release --example work_cell`

use std::time::Instant;

use hydroplan_core::collision::Cell;
use hydroplan_core::preset::KnotTolerance;
use hydroplan_core::{Machine, Obstacle, PlanOptions, PlanRequest, Preset, Progress, Scene, plan};

fn main() -> Result<(), hydroplan_core::Error> {
    let m = Machine::bundled()?;
    for name in ["example1_pick_and_place", "truck_loading"] {
        let p = Preset::open(name, None)?;
        for tol in [0.0, 0.1, 0.3, 0.5] {
            let req = PlanRequest {
                knots: p.knots.clone(),
                payload_kg: p.payload_kg,
                options: PlanOptions::default(),
                scene: p.scene.clone(),
                knot_tolerance_m: KnotTolerance::Inner(tol).per_knot(p.knots.len()),
                ..PlanRequest::default()
            };
            match plan(&m, &req, &Progress::none()) {
                Ok(plan) => {
                    let least = plan
                        .samples()
                        .iter()
                        .map(|s| s.clearance_m)
                        .fold(f64::INFINITY, f64::min);
                    let at = plan
                        .samples()
                        .iter()
                        .min_by(|a, b| a.clearance_m.total_cmp(&b.clearance_m))
                        .map_or(0.0, |s| s.t);
                    let moved = plan
                        .knots_xyz
                        .iter()
                        .zip(&plan.taught_knots_xyz)
                        .map(|(a, b)| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt())
                        .fold(0.0, f64::max);
                    println!(
                        "{name} tol {tol:.1} m: motion {:.3} s, least clearance {least:.3} m at t = {at:.2} s, planning {:.0} ms, {} samples, largest knot move {moved:.3} m",
                        plan.duration(),
                        plan.planning_ms,
                        plan.samples().len()
                    );
                }
                Err(e) => println!("{name} tol {tol:.1} m: {e}"),
            }
        }
    }
    // Cost of the check: distance queries per pose grow with parts × (obstacles + ground + base).
    let g = &m.geometry;
    let truck = Preset::open("truck_loading", None)?;
    let req = PlanRequest {
        knots: truck.knots.clone(),
        payload_kg: truck.payload_kg,
        options: PlanOptions::default(),
        scene: truck.scene.clone(),
        ..PlanRequest::default()
    };
    let plan = plan(&m, &req, &Progress::none())?;
    for obstacles in [0usize, 1, 4, 16, 64] {
        let scene = Scene {
            obstacles: (0..obstacles)
                .map(|i| Obstacle::boxed(&format!("b{i}"), [-8.0 - i as f64, 9.0, 0.0], [0.5, 0.5, 0.5], 0.0))
                .collect(),
            ground_z_m: Some(-2.0),
            ..Scene::default()
        };
        let cell = Cell::new(&scene)?;
        for samples in [100usize, 500, 2000] {
            let t_end = plan.duration();
            let pts: Vec<_> = (0..samples)
                .map(|i| {
                    let t = t_end * i as f64 / (samples - 1) as f64;
                    (t, plan.at(t))
                })
                .collect();
            let reps = 5;
            let t0 = Instant::now();
            for _ in 0..reps {
                std::hint::black_box(g.check_motion(&m.chain, &cell, 0.2, &pts, &|t| plan.at(t)));
            }
            let ms = t0.elapsed().as_secs_f64() * 1e3 / reps as f64;
            println!(
                "check: {obstacles:3} obstacles (+ground, +undercarriage), {samples:5} samples: {ms:8.2} ms ({:.2} us per sample)",
                ms * 1e3 / samples as f64
            );
        }
    }
    Ok(())
}
