//! A plan's motion against the fences: the first instant it crosses one, with the swept check of
//! `collision/` between samples, and the errors that name the fence.

use crate::collision::{first_below, half_travel};
use crate::error::Error;
use crate::kinematics::Joints;
use crate::machine::Machine;
use crate::spline::{JointState, nearest_knot};

use super::{FenceDistance, Fences};

/// Where a motion crosses a fence first: the time and how far beyond the fence the arm is there.
#[derive(Debug, Clone, PartialEq)]
pub struct FenceCrossing {
    /// Time (s).
    pub t: f64,
    /// The fence and the arm's distance to it there (negative).
    pub fence: FenceDistance,
}

impl Fences {
    /// The first instant a motion crosses a fence (distance below 0): `samples` (time and state,
    /// sorted by time) and every instant between them, `state_at` evaluating the motion where the
    /// sweep bound of `collision/swept.rs` cannot clear a span (for the walls the arm's sweep, for the
    /// swing sector the swing's own travel).
    pub fn check_motion(
        &self,
        machine: &Machine,
        samples: &[(f64, JointState)],
        state_at: &dyn Fn(f64) -> JointState,
    ) -> Option<FenceCrossing> {
        let (geometry, chain) = (&machine.geometry, &machine.chain);
        let walls = if self.walls.is_empty() {
            None
        } else {
            let measure = |s: &JointState| self.nearest_wall(geometry, chain, &s.pos);
            let measured: Vec<_> = samples.iter().map(|&(t, s)| (t, s, measure(&s))).collect();
            first_below(
                &measured,
                0.0,
                &|d: &FenceDistance| d.distance_m,
                &measure,
                &|a, b, dt| geometry.sweep_bound(a, b, dt),
                state_at,
            )
        };
        // The sector on the swing angle itself: its slack (rad) against the swing's travel.
        let swing = self.swing.and_then(|[lo, hi]| {
            let slack = |s: &JointState| Some((s.pos[0] - lo).min(hi - s.pos[0]));
            let measured: Vec<_> = samples.iter().map(|&(t, s)| (t, s, slack(&s))).collect();
            first_below(
                &measured,
                0.0,
                &|v: &f64| *v,
                &slack,
                &|a, b, dt| half_travel(a, b, dt)[0],
                state_at,
            )
        });
        let swing = swing.and_then(|(t, _)| {
            let q = state_at(t).pos;
            self.swing_distances(machine, &q)
                .into_iter()
                .min_by(|a, b| a.distance_m.total_cmp(&b.distance_m))
                .map(|fence| FenceCrossing { t, fence })
        });
        let walls = walls.map(|(t, fence)| FenceCrossing { t, fence });
        match (walls, swing) {
            (Some(a), Some(b)) => Some(if b.t < a.t { b } else { a }),
            (a, b) => a.or(b),
        }
    }
}

/// The error of a knot `knot` at joint angles `q` beyond a fence, the farthest beyond; `None`
/// where the knot is inside every fence.
pub(crate) fn knot_error(fences: &Fences, machine: &Machine, knot: usize, q: &Joints) -> Option<Error> {
    let d = fences
        .breached(machine, q)
        .into_iter()
        .min_by(|a, b| a.distance_m.total_cmp(&b.distance_m))?;
    Some(Error::FenceCrossed {
        fence: d.name,
        link: d.link,
        t_s: None,
        knot,
        beyond_m: -d.distance_m,
    })
}

/// The error of a fence crossing at time `c.t` of a motion whose knots are passed at `knot_times`.
pub(crate) fn crossing_error(c: FenceCrossing, knot_times: &[f64]) -> Error {
    Error::FenceCrossed {
        fence: c.fence.name,
        link: c.fence.link,
        t_s: Some(c.t),
        knot: nearest_knot(knot_times, c.t),
        beyond_m: -c.fence.distance_m,
    }
}
