//! Checking a taught path without planning it (as an offline robot programming tool checks a
//! taught program against its cell): each knot's reach and joint limits (eq. A.6, Table A.1),
//! the joint spline between the knots against the limits, and the whole motion against the work
//! cell (`collision/`) and its fences (`fences/`). The spline is the planner's first one, over the lower bound V0′ of
//! eq. (3.48); the planner's search re-shapes it (other h_i ratios), so a clean check is a
//! strong hint, not a guarantee, and the plan itself is checked again.

use crate::collision::Cell;
use crate::error::{Error, Result};
use crate::fences::{Fences, crossing_error, knot_error};
use crate::kinematics::{JOINT_NAMES, Joints};
use crate::machine::Machine;
use crate::path::Knots;
use crate::planner::{PlanRequest, collision_error, v0_lower_bound, validate};
use crate::spline::{JointState, Trajectory, nearest_knot};

/// One knot of the checked path: where it is, its joint angles, and what is wrong with it.
#[derive(Debug, Clone, PartialEq)]
pub struct KnotCheck {
    /// End-effector position (m), as taught or by eq. (A.2).
    pub xyz: [f64; 3],
    /// Joint angles (rad), when the knot is reachable.
    pub joints: Option<Joints>,
    /// Unreachable or out of its joint limits.
    pub problem: Option<Error>,
}

/// The result of [`check_path`]: per knot, along the path, and against the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// Every knot, in order.
    pub knots: Vec<KnotCheck>,
    /// A problem of the path as a whole (too few or duplicate knots, a bad option or payload, the
    /// spline leaving a joint limit between knots); `None` when it has none.
    pub path: Option<Error>,
    /// The first contact closer than the margin, as [`Error::Collision`], or else the first
    /// crossing of a fence of the scene's `[fences]`, as [`Error::FenceCrossed`].
    pub collision: Option<Error>,
    /// Least clearance along the checked motion (m); `None` when the path could not be built.
    pub least_clearance_m: Option<f64>,
    /// Samples checked (before any halving of a span).
    pub samples: usize,
}

impl CheckReport {
    /// No knot, path or collision problem: the exit code 0 of `hydroplan check`.
    pub fn is_clean(&self) -> bool {
        self.knots.iter().all(|k| k.problem.is_none()) && self.path.is_none() && self.collision.is_none()
    }
}

/// Checks the request's path in its cell without planning: every knot's reach and limits, the V0′
/// spline's joint limits at `options.output_samples` samples, and its motion against the cell
/// with `options.clearance_margin_m`. Errors only for an unusable scene.
pub fn check_path(machine: &Machine, req: &PlanRequest) -> Result<CheckReport> {
    let cell = Cell::new(&req.scene)?;
    let fences = Fences::new(machine, &req.scene)?;
    let geometry = &machine.geometry;
    let knots: Vec<KnotCheck> = match &req.knots {
        Knots::Cartesian(pts) => pts
            .iter()
            .enumerate()
            .map(|(i, p)| match machine.solve_knot(p, i) {
                Ok(q) => KnotCheck {
                    xyz: *p,
                    joints: Some(q),
                    problem: None,
                },
                Err(e) => KnotCheck {
                    xyz: *p,
                    joints: None,
                    problem: Some(e),
                },
            })
            .collect(),
        Knots::Joint(qs) => qs
            .iter()
            .enumerate()
            .map(|(i, q)| KnotCheck {
                xyz: machine.forward(q),
                joints: Some(*q),
                problem: machine.kinematics.check_limits(q, i).err(),
            })
            .collect(),
    };
    let mut report = CheckReport {
        knots,
        path: None,
        collision: None,
        least_clearance_m: None,
        samples: 0,
    };
    // A reachable knot beyond a fence.
    for (i, k) in report.knots.iter_mut().enumerate() {
        if k.problem.is_none()
            && let Some(q) = k.joints
        {
            k.problem = knot_error(&fences, machine, i, &q);
        }
    }
    if report.knots.iter().any(|k| k.problem.is_some()) {
        return Ok(report);
    }
    let path = match validate(machine, req) {
        Ok(p) => p,
        Err(e) => {
            report.path = Some(e);
            return Ok(report);
        }
    };
    let h = v0_lower_bound(machine, &path.joints);
    let tr = Trajectory::new(&path.joints, &h);
    let per_segment = req.options.output_samples.div_ceil(path.joints.len() - 1).max(2);
    let samples: Vec<(f64, JointState)> = tr
        .sample_points(per_segment)
        .into_iter()
        .map(|(s, tau)| (tr.time_of(s, tau), tr.at_segment(s, tau)))
        .collect();
    report.samples = samples.len();
    let knot_times = tr.knot_times().to_vec();
    let nearest = |t: f64| nearest_knot(&knot_times, t);
    // The spline between knots may overshoot a limit the knots keep.
    'limits: for (t, s) in &samples {
        for (j, lim) in machine.kinematics.limits.iter().enumerate() {
            if let Some(l) = lim
                && (s.pos[j] < l.min - 1e-9 || s.pos[j] > l.max + 1e-9)
            {
                report.path = Some(Error::JointLimit {
                    knot: nearest(*t),
                    joint: JOINT_NAMES[j],
                    value: s.pos[j].to_degrees(),
                    min: l.min.to_degrees(),
                    max: l.max.to_degrees(),
                });
                break 'limits;
            }
        }
    }
    let measured = geometry.measure(&machine.chain, &cell, &samples);
    report.least_clearance_m = measured
        .iter()
        .filter_map(|(_, _, c)| c.as_ref())
        .map(|c| c.distance_m)
        .reduce(f64::min);
    report.collision = geometry
        .check_measured_motion(&machine.chain, &cell, req.options.clearance_margin_m, &measured, &|t| {
            tr.at(t)
        })
        .map(|hit| collision_error(hit, &knot_times, req.options.clearance_margin_m))
        .or_else(|| {
            fences
                .check_motion(machine, &samples, &|t| tr.at(t))
                .map(|c| crossing_error(c, &knot_times))
        });
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::PlanOptions;
    use crate::preset::Preset;
    use crate::scene::{Obstacle, Scene};

    #[test]
    fn a_knot_beyond_a_fence_and_a_motion_across_one_are_reported_naming_it() {
        let m = Machine::bundled().unwrap();
        let p = Preset::open("fenced_cell", None).unwrap();
        let req = PlanRequest {
            scene: p.scene.clone(),
            ..PlanRequest::new(p.knots.clone(), p.payload_kg)
        };
        assert!(check_path(&m, &req).unwrap().is_clean());
        // The ceiling lowered below the last knot's grapple.
        let mut low = req.clone();
        low.scene.fences.ceiling_z_m = Some(3.0);
        let r = check_path(&m, &low).unwrap();
        let last = r.knots.last().unwrap();
        assert!(
            matches!(&last.problem, Some(Error::FenceCrossed { fence, t_s: None, .. }) if fence == "ceiling"),
            "{last:?}"
        );
        // A keep-out between two knots, clear of both.
        let Knots::Cartesian(k) = &p.knots else { panic!() };
        let mid: [f64; 3] = std::array::from_fn(|i| 0.5 * (k[4][i] + k[5][i]));
        let mut boxed = req.clone();
        boxed.scene.fences.keep_out = vec![crate::scene::KeepOut {
            name: "scaffold".into(),
            cuboid: crate::scene::BoxObstacle {
                center_m: mid,
                size_m: [0.6; 3],
                yaw_deg: 0.0,
            },
        }];
        let r = check_path(&m, &boxed).unwrap();
        assert!(r.knots.iter().all(|k| k.problem.is_none()));
        assert!(
            matches!(&r.collision, Some(Error::FenceCrossed { fence, t_s: Some(_), .. }) if fence == "scaffold"),
            "{:?}",
            r.collision
        );
    }

    #[test]
    fn truck_loading_checks_clean_and_a_lowered_place_knot_hits_the_bed() {
        let m = Machine::bundled().unwrap();
        let p = Preset::open("truck_loading", None).unwrap();
        let req = PlanRequest {
            knots: p.knots.clone(),
            payload_kg: p.payload_kg,
            options: PlanOptions::default(),
            scene: p.scene.clone(),
            ..PlanRequest::default()
        };
        let r = check_path(&m, &req).unwrap();
        assert!(r.is_clean(), "{r:?}");
        assert!(r.least_clearance_m.unwrap() >= 0.2 && r.samples >= 500);
        let Knots::Cartesian(mut k) = p.knots.clone() else {
            panic!()
        };
        let n = k.len() - 1;
        k[n][2] = -0.2;
        let r = check_path(
            &m,
            &PlanRequest {
                knots: Knots::Cartesian(k),
                ..req.clone()
            },
        )
        .unwrap();
        // The first contact in time: on the way down to the place knot, past knot n - 1.
        assert!(
            matches!(&r.collision, Some(Error::Collision { obstacle, knot, .. }) if obstacle == "truck bed" && *knot + 1 >= n),
            "{r:?}"
        );
        assert_eq!(r.least_clearance_m, Some(0.0));
        assert!(!r.is_clean());
    }

    #[test]
    fn every_bad_knot_is_listed_not_only_the_first() {
        let m = Machine::bundled().unwrap();
        let knots = Knots::Cartesian(vec![
            [5.0, 0.0, 0.0],
            [40.0, 0.0, 0.0],
            [5.0, 2.0, 0.0],
            [0.0, 0.0, 30.0],
        ]);
        let r = check_path(
            &m,
            &PlanRequest {
                knots,
                payload_kg: 0.0,
                options: PlanOptions::default(),
                ..PlanRequest::default()
            },
        )
        .unwrap();
        let bad: Vec<usize> = r
            .knots
            .iter()
            .enumerate()
            .filter(|(_, k)| k.problem.is_some())
            .map(|(i, _)| i)
            .collect();
        assert_eq!(bad, vec![1, 3]);
        assert!(matches!(r.knots[1].problem, Some(Error::Unreachable { knot: 1, .. })));
        assert_eq!(r.least_clearance_m, None);
    }

    #[test]
    fn a_bad_scene_is_an_error_and_a_duplicate_knot_a_path_problem() {
        let m = Machine::bundled().unwrap();
        let req = PlanRequest {
            knots: Knots::Cartesian(vec![[5.0, 0.0, 0.0], [5.0, 0.0, 0.0]]),
            payload_kg: 0.0,
            options: PlanOptions::default(),
            ..PlanRequest::default()
        };
        assert!(matches!(
            check_path(&m, &req).unwrap().path,
            Some(Error::DuplicateKnot { .. })
        ));
        let bad = Scene {
            obstacles: vec![Obstacle::boxed("x", [0.0; 3], [0.0; 3], 0.0)],
            ground_z_m: None,
            ..Scene::default()
        };
        let in_bad = PlanRequest { scene: bad, ..req };
        assert!(matches!(check_path(&m, &in_bad), Err(Error::BadScene { .. })));
    }
}
