//! The swept check that every collision guarantee rests on (`ArmGeometry::check_motion` and its
//! bound `ArmGeometry::sweep_bound`), on seeded random motions between two states: anywhere
//! between them the clearance is within the bound of the nearer end's, and the check never passes
//! a motion that dense sampling finds closer than the margin. Cases: `PROPTEST_CASES` (default
//! 256), always the same ones (a fixed seed), each a cubic motion past a random box.

use std::sync::atomic::{AtomicUsize, Ordering};

use hydroplan_core::collision::Cell;
use hydroplan_core::{JointState, Machine, Obstacle, Scene};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

use crate::common;

/// A motion of constant jerk from state `a`: θ(t) = θ + θ̇ t + θ̈ t²/2 + j t³/6. Its acceleration
/// is linear in time, so between the two ends no joint's exceeds the larger end's: the premise of
/// the sweep bound, as on the planner's cubic spline between two samples close together.
#[derive(Debug, Clone)]
struct Motion {
    a: JointState,
    jerk: [f64; 3],
    dt: f64,
}

impl Motion {
    fn at(&self, t: f64) -> JointState {
        let a = &self.a;
        JointState {
            pos: std::array::from_fn(|j| {
                a.pos[j] + a.vel[j] * t + 0.5 * a.acc[j] * t * t + self.jerk[j] * t * t * t / 6.0
            }),
            vel: std::array::from_fn(|j| a.vel[j] + a.acc[j] * t + 0.5 * self.jerk[j] * t * t),
            acc: std::array::from_fn(|j| a.acc[j] + self.jerk[j] * t),
        }
    }
}

/// One case: a motion inside the joints' ranges at the start, a box near the grapple somewhere
/// along it (centre up to 1.5 m off, 0.02–1.5 m sides), with or without the ground, and a margin.
#[derive(Debug, Clone)]
struct Case {
    motion: Motion,
    obstacle: Obstacle,
    ground_z_m: Option<f64>,
    margin_m: f64,
}

fn case(m: &Machine) -> impl Strategy<Value = Case> + use<> {
    let ranges: Vec<(f64, f64)> = (0..3)
        .map(|j| {
            let r = m.kinematics.range(j);
            (r.min, r.max)
        })
        .collect();
    let m = m.clone();
    let joint = |lo: f64, hi: f64| prop::array::uniform3(lo..hi);
    (
        (
            ranges[0].0..ranges[0].1,
            ranges[1].0..ranges[1].1,
            ranges[2].0..ranges[2].1,
        ),
        joint(-1.0, 1.0),
        joint(-2.0, 2.0),
        joint(-8.0, 8.0),
        0.005f64..0.6,
        0.0f64..1.0,
        prop::array::uniform3(-1.5f64..1.5),
        prop::array::uniform3(0.02f64..1.5),
        0.0f64..180.0,
        prop::option::of(-3.0f64..0.0),
        0.0f64..0.4,
    )
        .prop_map(
            move |(pos, vel, acc, jerk, dt, along, offset, size, yaw, ground_z_m, margin_m)| {
                let a = JointState {
                    pos: [pos.0, pos.1, pos.2],
                    vel,
                    acc,
                };
                let motion = Motion { a, jerk, dt };
                let near = m.forward(&motion.at(along * dt).pos);
                let center = std::array::from_fn(|i| near[i] + offset[i]);
                Case {
                    motion,
                    obstacle: Obstacle::boxed("box", center, size, yaw),
                    ground_z_m,
                    margin_m,
                }
            },
        )
}

/// Dense samples per motion for the reference: far more than the check's two.
const DENSE: usize = 200;

#[test]
fn the_swept_check_never_misses_what_dense_sampling_finds() {
    let m = common::machine();
    let (g, chain) = (&m.geometry, &m.chain);
    let config = Config {
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let (collisions, near) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let result = runner.run(&case(&m), |c| {
        let motion = &c.motion;
        let scene = Scene {
            obstacles: vec![c.obstacle.clone()],
            ground_z_m: c.ground_z_m,
            ..Scene::default()
        };
        let cell = Cell::new(&scene).unwrap();
        let distance = |t: f64| {
            g.clearance(chain, &cell, &motion.at(t).pos)
                .map_or(f64::INFINITY, |c| c.distance_m)
        };
        let (a, b) = (motion.at(0.0), motion.at(motion.dt));
        let (da, db) = (distance(0.0), distance(motion.dt));
        let bound = g.sweep_bound(&a, &b, motion.dt);
        // The bound: every point of the arm moves at most `bound` from where it is at the nearer
        // end, so the clearance (a distance between rigid shapes) changes by at most that much.
        let mut least = da.min(db);
        for i in 1..DENSE {
            let t = motion.dt * i as f64 / DENSE as f64;
            let d = distance(t);
            least = least.min(d);
            let end = if 2 * i <= DENSE { da } else { db };
            if end.is_finite() {
                prop_assert!(
                    (d - end).abs() <= bound + 1e-9,
                    "t = {t}: clearance {d} m, {end} m at the nearer end, bound {bound} m"
                );
            }
        }
        let samples = [(0.0, a), (motion.dt, b)];
        let hit = g.check_motion(chain, &cell, c.margin_m, &samples, &|t| motion.at(t));
        if least < c.margin_m {
            collisions.fetch_add(1, Ordering::Relaxed);
            prop_assert!(
                hit.is_some(),
                "dense sampling finds {least} m < margin {} m; the check passes the motion",
                c.margin_m
            );
        } else if least < c.margin_m + bound {
            near.fetch_add(1, Ordering::Relaxed);
        }
        // What the check reports is a real state of the motion closer than the margin.
        if let Some(hit) = hit {
            prop_assert!((0.0..=motion.dt).contains(&hit.t), "{hit:?}");
            prop_assert!(hit.clearance.distance_m < c.margin_m, "{hit:?}");
            prop_assert_eq!(hit.clearance.distance_m, distance(hit.t));
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    // The cases must exercise both sides: motions into the box, and clear ones the bound alone
    // cannot clear (the check splits them).
    let (collisions, near) = (collisions.into_inner(), near.into_inner());
    println!("swept check: {collisions} collisions, {near} near misses");
    assert!(
        collisions > 0 && near > 0,
        "{collisions} collisions, {near} near misses"
    );
}
