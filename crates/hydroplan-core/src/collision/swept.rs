//! The check of a whole motion that misses no contact between its samples: between two samples
//! every point of the arm moves at most Σ_j R_j · max|Δθ_j|, so a sample pair whose clearances
//! exceed the margin by that sweep is clear all along; a pair that does not is split in two at the
//! motion's own state until it is clear or a sample inside touches.

use crate::dynamics::Chain;
use crate::kinematics::Joints;
use crate::spline::JointState;

use super::{ArmGeometry, Cell, Clearance};

/// A contact of the motion: the first instant found where the clearance falls below the margin.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Time (s).
    pub t: f64,
    /// The clearance there.
    pub clearance: Clearance,
}

impl ArmGeometry {
    /// The most any arm point can move between two states of a motion Δt apart (m): each
    /// joint's travel bounded by Δt · (max endpoint speed + Δt/2 · max endpoint acceleration),
    /// times R_j, half of it since every instant is within Δt/2 of one of the two.
    pub fn sweep_bound(&self, a: &JointState, b: &JointState, dt: f64) -> f64 {
        let half = half_travel(a, b, dt);
        (0..3).map(|j| self.reach[j] * half[j]).sum()
    }

    /// Checks a motion: its clearance stays ≥ `margin_m` at every instant between the first and
    /// the last of `samples` (time and state, sorted by time); `state_at` evaluates the motion
    /// anywhere, for the spans the sweep bound cannot clear. Returns the first contact.
    pub fn check_motion(
        &self,
        chain: &Chain,
        cell: &Cell,
        margin_m: f64,
        samples: &[(f64, JointState)],
        state_at: &dyn Fn(f64) -> JointState,
    ) -> Option<Contact> {
        self.check_measured_motion(chain, cell, margin_m, &self.measure(chain, cell, samples), state_at)
    }

    /// Each of `samples` (time and state) with its clearance ([`ArmGeometry::clearance`]), as
    /// [`ArmGeometry::check_measured_motion`] takes them.
    pub fn measure(
        &self,
        chain: &Chain,
        cell: &Cell,
        samples: &[(f64, JointState)],
    ) -> Vec<(f64, JointState, Option<Clearance>)> {
        samples
            .iter()
            .map(|&(t, s)| (t, s, self.clearance(chain, cell, &s.pos)))
            .collect()
    }

    /// [`ArmGeometry::check_motion`] on samples whose clearances ([`ArmGeometry::clearance`])
    /// are already known (a caller that reports them measures each sample once).
    pub fn check_measured_motion(
        &self,
        chain: &Chain,
        cell: &Cell,
        margin_m: f64,
        samples: &[(f64, JointState, Option<Clearance>)],
        state_at: &dyn Fn(f64) -> JointState,
    ) -> Option<Contact> {
        first_below(
            samples,
            margin_m,
            &|c: &Clearance| c.distance_m,
            &|s: &JointState| self.clearance(chain, cell, &s.pos),
            &|a, b, dt| self.sweep_bound(a, b, dt),
            state_at,
        )
        .map(|(t, clearance)| Contact { t, clearance })
    }
}

/// Half of each joint's travel between two states of a motion Δt apart (rad): the travel bounded
/// by Δt · (max endpoint speed + Δt/2 · max endpoint acceleration) or the change itself, halved
/// since every instant is within Δt/2 of one of the two.
pub(crate) fn half_travel(a: &JointState, b: &JointState, dt: f64) -> Joints {
    std::array::from_fn(|j| {
        let v = a.vel[j].abs().max(b.vel[j].abs()) + 0.5 * dt * a.acc[j].abs().max(b.acc[j].abs());
        0.5 * (dt * v).max((b.pos[j] - a.pos[j]).abs())
    })
}

/// The first instant of a sampled motion where a distance falls below `floor`: `samples` (time,
/// state and what `measure` gave there, sorted by time) are checked in turn, and each span
/// between two clear samples whose distances do not exceed the floor by `sweep` (the most the
/// distance can change between them) is halved at the motion's own state (`state_at`) until it
/// is clear or a state inside falls below. The one check behind the clearance of the cell and the
/// fences; `measure` giving `None` means nothing there to come near.
pub(crate) fn first_below<T: Clone>(
    samples: &[(f64, JointState, Option<T>)],
    floor: f64,
    distance: &dyn Fn(&T) -> f64,
    measure: &dyn Fn(&JointState) -> Option<T>,
    sweep: &dyn Fn(&JointState, &JointState, f64) -> f64,
    state_at: &dyn Fn(f64) -> JointState,
) -> Option<(f64, T)> {
    let probe = Probe {
        floor,
        distance,
        measure,
        sweep,
        state_at,
    };
    let mut prev: Option<(f64, JointState, Option<&T>)> = None;
    for (t, s, c) in samples {
        let (t, s, c) = (*t, *s, c.as_ref());
        if let Some(c) = c
            && distance(c) < floor
        {
            return Some((t, c.clone()));
        }
        if let Some((t0, s0, c0)) = prev.take()
            && let Some(hit) = probe.span(
                (t0, s0, c0.map_or(f64::INFINITY, distance)),
                (t, s, c.map_or(f64::INFINITY, distance)),
                0,
            )
        {
            return Some(hit);
        }
        prev = Some((t, s, c));
    }
    None
}

/// What [`first_below`] checks a motion with.
struct Probe<'a, T> {
    floor: f64,
    distance: &'a dyn Fn(&T) -> f64,
    measure: &'a dyn Fn(&JointState) -> Option<T>,
    sweep: &'a dyn Fn(&JointState, &JointState, f64) -> f64,
    state_at: &'a dyn Fn(f64) -> JointState,
}

impl<T> Probe<'_, T> {
    /// One span between two clear samples: clear when both distances exceed the floor by the
    /// sweep bound, else split at the middle (at most `MAX_SPLITS` deep, then the middle sample
    /// decides).
    fn span(&self, a: (f64, JointState, f64), b: (f64, JointState, f64), depth: usize) -> Option<(f64, T)> {
        let dt = b.0 - a.0;
        if a.2.min(b.2) - (self.sweep)(&a.1, &b.1, dt) >= self.floor || dt <= 0.0 {
            return None;
        }
        let tm = 0.5 * (a.0 + b.0);
        let sm = (self.state_at)(tm);
        let cm = (self.measure)(&sm)?;
        let dm = (self.distance)(&cm);
        if dm < self.floor {
            return Some((tm, cm));
        }
        if depth >= MAX_SPLITS {
            return None;
        }
        let mid = (tm, sm, dm);
        self.span(a, mid, depth + 1).or_else(|| self.span(mid, b, depth + 1))
    }
}

/// Deepest halving of a sample span in [`ArmGeometry::check_motion`]: 2^-12 of the span.
const MAX_SPLITS: usize = 12;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::machine::Machine;
    use crate::scene::{Obstacle, Scene};
    use nalgebra::Vector3;

    fn machine() -> Machine {
        Machine::bundled().unwrap()
    }

    #[test]
    fn sweep_bound_covers_the_true_displacement() {
        // Finite motion of the farthest point: the tip moves no more than twice the half-span bound.
        let m = machine();
        let g = m.geometry.clone();
        let a = JointState {
            pos: [0.0, 0.1, -1.0],
            vel: [0.5, 0.2, -0.3],
            acc: [0.0; 3],
        };
        let dt = 0.05;
        let b = JointState {
            pos: [a.pos[0] + 0.5 * dt, a.pos[1] + 0.2 * dt, a.pos[2] - 0.3 * dt],
            ..a
        };
        let moved = Vector3::from(m.forward(&b.pos)) - Vector3::from(m.forward(&a.pos));
        assert!(moved.norm() <= 2.0 * g.sweep_bound(&a, &b, dt) + 1e-12);
    }

    #[test]
    fn a_thin_plate_crossed_between_two_samples_is_caught() {
        // Swing at 0.6 rad/s for 1 s, sampled only at its ends; a 2 cm plate stands across the
        // tip's arc at swing 0.3 rad. Both samples are clear, the motion between them is not.
        let m = machine();
        let g = m.geometry.clone();
        let q0 = [0.0, 0.1, -1.0];
        let state_at = |t: f64| JointState {
            pos: [0.6 * t, q0[1], q0[2]],
            vel: [0.6, 0.0, 0.0],
            acc: [0.0; 3],
        };
        let tip = m.forward(&state_at(0.5).pos);
        // Its thin side faces along the arc: yaw = swing + 90 deg.
        let plate = Obstacle::boxed("plate", tip, [0.02, 3.0, 3.0], 0.3_f64.to_degrees() + 90.0);
        let cell = Cell::new(&Scene {
            obstacles: vec![plate],
            ground_z_m: None,
            ..Scene::default()
        })
        .unwrap();
        let ends = [(0.0, state_at(0.0)), (1.0, state_at(1.0))];
        for (_, s) in &ends {
            assert!(g.clearance(&m.chain, &cell, &s.pos).unwrap().distance_m > 0.5);
        }
        let hit = g
            .check_motion(&m.chain, &cell, 0.2, &ends, &state_at)
            .expect("the sweep crosses the plate");
        assert_eq!(hit.clearance.obstacle, "plate");
        assert!((hit.t - 0.5).abs() < 0.25, "{hit:?}");
        // Without the plate the same two samples are clear all along.
        let empty = Cell::new(&Scene::default()).unwrap();
        assert_eq!(g.check_motion(&m.chain, &empty, 0.2, &ends, &state_at), None);
    }
}
