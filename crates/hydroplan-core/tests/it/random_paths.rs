//! Randomized invariant: any reachable path of 3–12 knots, payload 0–5000 kg and options inside
//! their valid ranges gives either a motion that passes every knot and is feasible at every
//! sample (the tip-over margin included) — checked independently from the exported samples (`common/random_case.rs`) — or a
//! typed error of an expected kind; never a panic. Cases: `PROPTEST_CASES` (proptest's default
//! 256). The 10 000-case run is `cargo run -p hydroplan-core --release --example random_paths_long -- 10000`.

use crate::common;

use common::random_case::{case, check_error, check_plan, error_kind, expected_error};
use hydroplan_core::{Progress, plan};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn plan_is_feasible_or_a_typed_error(c in case()) {
        let m = common::machine();
        let req = c.request(&m);
        match plan(&m, &req, &Progress::none()) {
            Ok(p) => {
                if let Err(why) = check_plan(&m, &req, &p) {
                    prop_assert!(false, "{why}");
                }
            }
            Err(e) => {
                prop_assert!(expected_error(&e), "unexpected error {} ({e})", error_kind(&e));
                if let Err(why) = check_error(&m, &req, &e) {
                    prop_assert!(false, "{why}");
                }
            }
        }
    }
}

/// The property above passes for a planner that refuses everything; this one does not. Of the
/// generator's cases, every one whose path holds nothing that forbids a motion (no joint leaves
/// its range along the spline, the payload can be held everywhere, the machine stands at rest:
/// `common::refusal_reason`, recomputed from the model) must plan, short of the arm meeting the
/// undercarriage; and the generator must give such cases, so the share that must plan comes from
/// the generator itself.
#[test]
fn every_random_case_with_nothing_against_it_plans() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let m = common::machine();
    let mut runner = TestRunner::deterministic();
    let strategy = case();
    let (mut clear, mut planned) = (0usize, 0usize);
    let cases = 64;
    for _ in 0..cases {
        let c = strategy.new_tree(&mut runner).unwrap().current();
        let req = c.request(&m);
        let result = plan(&m, &req, &Progress::none());
        let Ok(path) = hydroplan_core::validate(&m, &req) else {
            assert!(result.is_err(), "a request validate refuses planned");
            continue;
        };
        let h = hydroplan_core::planner::v0_lower_bound(&m, &path.joints);
        let sps = req.options.samples_per_segment;
        let fine = sps * req.options.output_samples.div_ceil(h.len() * sps).max(1);
        let reason = common::refusal_reason(&m, &path.joints, &h, req.payload_kg, req.options.min_tip_margin, fine);
        if reason.is_none() {
            clear += 1;
            match &result {
                Ok(_) | Err(hydroplan_core::Error::Collision { .. }) => {}
                Err(e) => panic!("{c:?}: nothing on the path forbids a motion, yet: {e}"),
            }
        }
        planned += result.is_ok() as usize;
    }
    assert!(
        clear > 0 && planned > 0,
        "{clear} of {cases} cases clear, {planned} planned"
    );
}
