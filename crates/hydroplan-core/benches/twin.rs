//! Dynamic twin speed: Example 1's default plan (about 7 s of motion at 0 kg) flown open-loop, with
//! the PI correction and with the tracking controller, one thread, release; the goal is ≤ 1 s each. Each flight prints its
//! solver steps and the deviation it found.
// criterion's macros generate the entry points, without docs.
#![allow(missing_docs)]

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hydroplan_core::twin::{Feedback, fly};
use hydroplan_core::{Machine, PlanRequest, Preset, Progress, plan};

fn bench(c: &mut Criterion) {
    let m = Machine::bundled().unwrap();
    let p = Preset::open("example1_pick_and_place", None).unwrap();
    let planned = plan(&m, &PlanRequest::new(p.knots.clone(), 0.0), &Progress::none()).unwrap();
    let mut g = c.benchmark_group("twin");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(20))
        .warm_up_time(Duration::from_secs(1));
    for feedback in [Feedback::None, Feedback::Pi, Feedback::Track] {
        g.bench_function(format!("example1_{}", feedback.name()), |b| {
            b.iter(|| {
                let f = fly(&m, &planned, feedback).unwrap();
                println!(
                    "example1 ({:.3} s of motion), feedback {}: {} steps, max deviation {:.1} mm",
                    f.motion_time_s,
                    feedback.name(),
                    f.steps,
                    f.max_deviation_m * 1e3
                );
                f
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
