//! Randomized: on any reachable path and payload, the optimal timing is never slower than the
//! constant scaling of the same spline, and feasible at every reported sample.

use crate::common;

use hydroplan_core::{Intervals, Knots, PlanOptions, PlanRequest, Progress, Timing, plan};
use proptest::prelude::*;

/// The request with the intervals `h` given: no search.
fn given(req: &PlanRequest, h: &[f64]) -> PlanRequest {
    PlanRequest {
        intervals: Intervals::Given(h.to_vec()),
        ..req.clone()
    }
}

proptest! {
    // Cases: `PROPTEST_CASES` (CI sets 256), proptest's default otherwise.
    #![proptest_config(ProptestConfig::default())]

    #[test]
    fn optimal_timing_is_never_slower(
        deg in prop::collection::vec((-170.0f64..170.0, -15.0f64..33.0, -145.0f64..-37.0), 3..=8),
        stretch in prop::collection::vec(0.7f64..1.4, 7),
        payload in 0.0f64..5000.0,
    ) {
        let m = common::machine();
        let q: Vec<[f64; 3]> = deg.iter().map(|(a, b, c)| [a.to_radians(), b.to_radians(), c.to_radians()]).collect();
        // Knots 12° inside the joint limits and intervals like V0' (3.48), each stretched at
        // random: the spline's shape varies while it rarely overshoots a joint limit between knots.
        let h: Vec<f64> = q.windows(2).zip(&stretch).map(|(w, f)| f * (0..3).map(|j| (w[1][j] - w[0][j]).abs()).fold(0.05, f64::max) * 2.0).collect();
        let h = &h[..];
        let req = PlanRequest { knots: Knots::Joint(q), payload_kg: payload, options: PlanOptions { grid: 60, output_samples: 200, ..PlanOptions::default() }, ..PlanRequest::default() };
        let opt = match plan(&m, &given(&req, h), &Progress::none()) {
            Ok(p) => p,
            Err(e) => {
                // A refusal must have its reason on the path (or be the arm meeting the undercarriage).
                // The path as planned: the swing unwrapped from knot to knot.
                let q = hydroplan_core::validate(&m, &req).map(|p| p.joints).unwrap_or_default();
                let fine = 8 * 200usize.div_ceil(h.len() * 8).max(1);
                let reason = common::refusal_reason(&m, &q, h, payload, req.options.min_tip_margin, fine);
                prop_assert!(reason.is_some() || matches!(e, hydroplan_core::Error::Collision { .. }), "refused without a reason on the path: {e}");
                return Ok(());
            }
        };
        let req_c = PlanRequest { options: PlanOptions { timing: Timing::Constant, ..req.options }, ..req.clone() };
        let con = plan(&m, &given(&req_c, h), &Progress::none()).unwrap();
        prop_assert!(opt.duration() <= con.duration() + 1e-9, "optimal {} > constant {}", opt.duration(), con.duration());
        for s in opt.samples() {
            prop_assert!(s.hydraulics.k >= 1.0 - 1e-6 && s.hydraulics.within_relief, "infeasible at t = {}", s.t);
        }
    }
}

/// The property above is only worth something if random cases plan: every case whose path
/// holds nothing that forbids a motion (`common::refusal_reason`, recomputed from the model)
/// must plan, and the generator must give some such cases.
#[test]
fn random_cases_plan_unless_their_path_forbids_it() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let m = common::machine();
    let mut runner = TestRunner::deterministic();
    let strat = prop::collection::vec((-170.0f64..170.0, -15.0f64..33.0, -145.0f64..-37.0), 3..=8);
    let (mut clear, mut planned) = (0, 0);
    for _ in 0..12 {
        let deg = strat.new_tree(&mut runner).unwrap().current();
        let q: Vec<[f64; 3]> = deg
            .iter()
            .map(|(a, b, c)| [a.to_radians(), b.to_radians(), c.to_radians()])
            .collect();
        let h: Vec<f64> = q
            .windows(2)
            .map(|w| (0..3).map(|j| (w[1][j] - w[0][j]).abs()).fold(0.05, f64::max) * 2.0)
            .collect();
        let options = PlanOptions {
            grid: 60,
            output_samples: 200,
            ..PlanOptions::default()
        };
        let fine = 8 * 200usize.div_ceil(h.len() * 8).max(1);
        let req = PlanRequest {
            knots: Knots::Joint(q),
            payload_kg: 0.0,
            options,
            ..PlanRequest::default()
        };
        // The path as planned: the swing unwrapped from knot to knot.
        let q = hydroplan_core::validate(&m, &req).unwrap().joints;
        let reason = common::refusal_reason(&m, &q, &h, 0.0, options.min_tip_margin, fine);
        let result = plan(&m, &given(&req, &h), &Progress::none());
        if reason.is_none() {
            clear += 1;
            match &result {
                Ok(_) | Err(hydroplan_core::Error::Collision { .. }) => {}
                Err(e) => panic!("a path with nothing against it was refused: {e}"),
            }
        }
        planned += result.is_ok() as usize;
    }
    assert!(clear > 0, "the generator gave no path the planner must plan");
    assert!(planned > 0, "no random path planned");
}
