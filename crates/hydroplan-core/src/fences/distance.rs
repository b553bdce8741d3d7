//! The arm's distance to each fence (see the module header of `fences/`): the least signed
//! distance of its collision parts to a wall, and the swing sector's angle left times the
//! grapple's radius.

use nalgebra::Isometry3;
use parry3d_f64::query;
use parry3d_f64::shape::Shape;

use crate::collision::{ArmGeometry, signed_distance};
use crate::dynamics::Chain;
use crate::kinematics::Joints;
use crate::machine::Machine;

use super::{Fences, SWING_LINK, SWING_MAX, SWING_MIN, Wall};

/// The distance from the arm to one fence (m), and the arm part nearest it.
#[derive(Debug, Clone, PartialEq)]
pub struct FenceDistance {
    /// The fence: [`CEILING`](super::CEILING), [`FLOOR`](super::FLOOR), [`SWING_MIN`], [`SWING_MAX`], a keep-out's name, or
    /// (with the cell, [`Fences::with_cell`]) an obstacle's name or [`GROUND`](crate::collision::GROUND).
    pub name: String,
    /// The arm's link nearest it (URDF name), or [`SWING_LINK`] for the swing sector.
    pub link: String,
    /// Distance left (m): negative beyond the fence, by how far.
    pub distance_m: f64,
}

impl Fences {
    /// The distance from the arm at joint angles `q` to every fence (see the module header), in
    /// the order ceiling, floor, keep-outs, the cell's obstacles and ground, swing min, swing max.
    pub fn distances(&self, machine: &Machine, q: &Joints) -> Vec<FenceDistance> {
        let mut out = self.wall_distances(&machine.geometry, &machine.chain, q);
        out.extend(self.swing_distances(machine, q));
        out
    }

    /// The fence nearest the arm at joint angles `q` and its distance (what the gauge shows);
    /// `None` when there are no fences.
    pub fn nearest(&self, machine: &Machine, q: &Joints) -> Option<FenceDistance> {
        self.distances(machine, q)
            .into_iter()
            .min_by(|a, b| a.distance_m.total_cmp(&b.distance_m))
    }

    /// The fences the arm at joint angles `q` is beyond (distance below 0), for the score card.
    pub fn breached(&self, machine: &Machine, q: &Joints) -> Vec<FenceDistance> {
        self.distances(machine, q)
            .into_iter()
            .filter(|d| d.distance_m < 0.0)
            .collect()
    }

    /// The wall (ceiling, floor, keep-out, grown obstacle or ground) nearest the arm at `q`:
    /// what the route's roadmap keeps clear beside the cell's clearance.
    pub fn nearest_wall(&self, geometry: &ArmGeometry, chain: &Chain, q: &Joints) -> Option<FenceDistance> {
        self.wall_distances(geometry, chain, q)
            .into_iter()
            .min_by(|a, b| a.distance_m.total_cmp(&b.distance_m))
    }

    /// Each wall's least distance to the arm at `q`, and the link that gives it.
    fn wall_distances(&self, geometry: &ArmGeometry, chain: &Chain, q: &Joints) -> Vec<FenceDistance> {
        let mut out: Vec<FenceDistance> = self
            .walls
            .iter()
            .map(|w| FenceDistance {
                name: w.name.clone(),
                link: String::new(),
                distance_m: f64::INFINITY,
            })
            .collect();
        geometry.each_part(chain, q, |pose, shape, link, moving| {
            for (w, o) in self
                .walls
                .iter()
                .zip(out.iter_mut())
                .filter(|(w, _)| w.applies_to(moving))
            {
                let d = wall_distance(w, pose, shape);
                if d < o.distance_m {
                    o.distance_m = d;
                    o.link = link.to_string();
                }
            }
        });
        out.retain(|o| o.distance_m.is_finite());
        out
    }

    /// (wall, link, distance) for every pair of a wall and an arm part at `q`, in a fixed order.
    pub(super) fn pair_distances(
        &self,
        geometry: &ArmGeometry,
        chain: &Chain,
        q: &Joints,
    ) -> Vec<(usize, String, f64)> {
        let mut out = Vec::new();
        geometry.each_part(chain, q, |pose, shape, link, moving| {
            for (i, w) in self.walls.iter().enumerate().filter(|(_, w)| w.applies_to(moving)) {
                out.push((i, link.to_string(), wall_distance(w, pose, shape)));
            }
        });
        out
    }

    /// The swing sector's two distances at `q`: the angle left to each limit times the grapple's
    /// radius from the swing axis (m), negative beyond it.
    pub(super) fn swing_distances(&self, machine: &Machine, q: &Joints) -> Vec<FenceDistance> {
        let Some([lo, hi]) = self.swing else { return Vec::new() };
        let p = machine.forward(q);
        let radius = p[0].hypot(p[1]);
        [(SWING_MIN, q[0] - lo), (SWING_MAX, hi - q[0])]
            .into_iter()
            .map(|(name, angle)| FenceDistance {
                name: name.to_string(),
                link: SWING_LINK.to_string(),
                distance_m: radius * angle,
            })
            .collect()
    }
}

/// The signed distance of one arm part to a wall, less the wall's growth (m).
fn wall_distance(w: &Wall, pose: &Isometry3<f64>, shape: &dyn Shape) -> f64 {
    // parry answers every pair of convex primitives used here.
    let d = query::distance(pose, shape, &w.pose, w.shape.as_ref()).unwrap_or(0.0);
    signed_distance(pose, shape, &w.pose, w.shape.as_ref(), d) - w.grown_m
}
