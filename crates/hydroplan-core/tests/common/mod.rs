//! Shared helpers for the core's integration tests.
#![allow(dead_code, unused_imports)]

use std::path::PathBuf;

use hydroplan_core::{Error, Knots, Machine, Plan, PlanOptions, PlanRequest, Preset, Progress};

pub mod random_case;

/// The workspace's `presets/` folder.
pub fn presets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../presets")
}

/// Loads a preset by file name.
pub fn preset(name: &str) -> Preset {
    Preset::load(&presets().join(name)).unwrap()
}

/// The bundled machine.
pub fn machine() -> Machine {
    Machine::bundled().unwrap()
}

/// Example 1's knots (m), the thesis's pick and place (Table 4.2) as its preset gives them.
pub fn example1_xyz() -> Vec<[f64; 3]> {
    let Knots::Cartesian(k) = preset("example1_pick_and_place.toml").knots else {
        panic!("example 1 is Cartesian")
    };
    k
}

/// Example 1 planned on the bundled machine at `payload_kg` with `options`.
pub fn example1(payload_kg: f64, options: PlanOptions) -> Result<Plan, Error> {
    let req = PlanRequest {
        knots: preset("example1_pick_and_place.toml").knots,
        payload_kg,
        options,
        ..PlanRequest::default()
    };
    hydroplan_core::plan(&machine(), &req, &Progress::none())
}

/// Table 4.2 of the thesis (deg).
pub use hydroplan_core::reference::TABLE_4_2_DEG as TABLE_4_2;

/// Why the planner may rightly refuse the spline through `joints` over intervals `h` (s) at
/// `payload_kg`, recomputed here from the model's own functions, or `None` when nothing on the
/// path forbids a motion: a joint leaving its range between knots (Table A.1) on the grid of
/// `per_segment` samples, holding the payload still needing more than a relief pressure, or the
/// machine at rest tipping past `min_tip_margin` (Sec. 5.2). Positions along a spline do not
/// depend on its time scale, so this holds for every λ the planner may try.
pub fn refusal_reason(
    m: &Machine,
    joints: &[hydroplan_core::Joints],
    h: &[f64],
    payload_kg: f64,
    min_tip_margin: Option<f64>,
    per_segment: usize,
) -> Option<String> {
    let tr = hydroplan_core::Trajectory::new(joints, h);
    let chain = m.chain_with_payload(payload_kg);
    let hyd = &m.hydraulics;
    let at_rest: Vec<[f64; 3]> = tr
        .sample_points(per_segment)
        .into_iter()
        .map(|(s, tau)| tr.at_segment(s, tau).pos)
        .chain(joints.iter().copied())
        .collect();
    for q in &at_rest {
        for j in 0..3 {
            if let Some(lim) = m.kinematics.limits[j]
                && (q[j] < lim.min - 1e-9 || q[j] > lim.max + 1e-9)
            {
                return Some(format!("joint {j} at {:.2}° outside its range", q[j].to_degrees()));
            }
        }
        let g = chain.inverse_dynamics(q, &[0.0; 3], &[0.0; 3], 1.0);
        if let Some(v) = hyd.hold_violation(&hyd.demands(q, &[0.0; 3], &g)) {
            return Some(format!(
                "holding {payload_kg:.0} kg needs {:.1} MPa, relief {:.1}",
                v.pressure / 1e6,
                v.relief / 1e6
            ));
        }
        if let Some(min) = min_tip_margin {
            let state = hydroplan_core::JointState {
                pos: *q,
                vel: [0.0; 3],
                acc: [0.0; 3],
            };
            let margin = m.stability.margin_at(&chain, &state);
            if margin < min + 1e-9 {
                return Some(format!("tip margin {margin:.3} at rest below {min}"));
            }
        }
    }
    None
}
