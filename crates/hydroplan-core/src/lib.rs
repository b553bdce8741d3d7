//! Minimum-time trajectory planning for a hydraulic log loader under pump power limits, after
//! M.-M. Dilimot, *Optimal Trajectory Planning for Hydraulic Manipulators with Power
//! Limitations*, M.Sc. thesis, University of Manitoba, 1999.
//!
//! One module per concept of the thesis: [`kinematics`] (App. A), [`spline`] (Sec. 3.1.1,
//! App. B), [`dynamics`] (eq. 2.1), [`actuator`] (eqs. 2.3–2.25), [`hydraulics`] (Sec. 3.2.1),
//! [`scaling`] (Sec. 3.2.2), [`simplex`] (Sec. 3.3, App. C), [`planner`] (Ch. 4); [`stability`]
//! (Sec. 5.2's tip-over constraint), [`demos`] (Sec. 3.2.1's demonstrations) and (ours) [`topp`]:
//! the time-optimal parameterization along the path, and [`energy`]: the pumps' energy and the
//! engine's fuel over a motion; plus [`machine`] loading, [`preset`] files, [`path`] (the knots
//! and their re-sampling), [`export`], and (ours) [`scene`]: the work cell's obstacles, ground and
//! fences as a preset gives them, [`collision`]: the arm's clearance to that cell,
//! [`teleop`]: jogging and driving the valves, [`fences`]: the virtual fences teach and teleop
//! stop at and plans keep inside, [`route`](mod@route): the fastest path through the work cell
//! (Sec. 5.2's candidate paths), [`twin`]: the dynamic simulation that flies a plan (eq. 2.11's
//! fluid dynamics, which the thesis leaves out), and [`score`](mod@score): an operator's run
//! scored against the optimum.
//!
//! The modules form layers, each reading only those below it (`tests/it/module_graph.rs` keeps the
//! graph free of circles): the data and the mathematics (`error`, `reference`, `numeric`,
//! `simplex`, `kinematics`, `spline`, `dynamics`, `actuator`, `path`, `scene`, `preset`); the
//! circuit, its limits and the arm's geometry (`hydraulics`, `scaling`, `stability`, `teleop`,
//! `collision`); the machine that holds them; `fences` and `topp` on the machine; the planner;
//! and what works on plans (`energy`, `twin`, `route`, `check`, `score`, `export`, `demos`).
//!
//! ```
//! use hydroplan_core::{Machine, PlanRequest, PlanOptions, Knots, Progress, plan};
//! let machine = Machine::bundled()?;
//! let req = PlanRequest {
//!     knots: Knots::Joint(vec![[0.0, -0.3, -1.9], [0.5, 0.0, -1.5], [1.0, 0.3, -1.0]]),
//!     payload_kg: 0.0,
//!     options: PlanOptions::default(),
//!     ..PlanRequest::default()
//! };
//! let p = plan(&machine, &req, &Progress::none())?;
//! assert!(p.duration() > 0.0);
//! assert!(p.samples().iter().all(|s| s.hydraulics.k >= 1.0 - 1e-9));
//! # Ok::<(), hydroplan_core::Error>(())
//! ```

pub mod actuator;
pub mod check;
pub mod collision;
pub mod demos;
pub mod dynamics;
pub mod energy;
pub mod error;
pub mod export;
pub mod fences;
pub mod hydraulics;
pub mod kinematics;
pub mod machine;
pub(crate) mod numeric;
pub mod path;
pub mod planner;
pub mod preset;
pub mod reference;
pub mod route;
pub mod scaling;
pub mod scene;
pub mod score;
pub mod simplex;
pub mod spline;
pub mod stability;
pub mod teleop;
pub mod topp;
pub mod twin;

pub use check::{CheckReport, check_path};
pub use error::{Error, Result};
pub use fences::{CommandScale, FenceDistance, Fences};
pub use kinematics::{JOINT_NAMES, Joints};
pub use machine::{Machine, MachineSources};
pub use path::Knots;
pub use planner::{
    DEFAULT_RESERVE, Intervals, JerkLimit, KnotStudyRow, LambdaMethod, Plan, PlanOptions, PlanRequest, Progress,
    ProgressEvent, Sample, Search, Timing, evaluate, evaluate_state, plan, resample_knots, study_knots, validate,
};
pub use preset::Preset;
pub use route::{Route, RouteEvent, RouteProgress, RouteRequest, route};
pub use scene::{FenceSpec, Obstacle, Scene};
pub use score::{Optimum, RecordedRun, RunSample, ScoreCard, ScoreOptions, score};
pub use spline::{JointState, Trajectory};
pub use topp::BoxLimits;

/// Helpers the unit tests of several modules share.
#[cfg(test)]
pub(crate) mod test_support {
    /// Uniform numbers in [0, 1) from a fixed seed (a linear congruential generator), so that a
    /// randomized test checks the same cases every run.
    pub(crate) fn lcg(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        }
    }
}
