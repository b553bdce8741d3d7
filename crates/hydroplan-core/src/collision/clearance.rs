//! The clearance of one pose: the least distance between the arm's parts and the cell (its
//! obstacles, the ground, and for the stick and the grapple the undercarriage), from parry3d's
//! GJK on the convex primitives.

use nalgebra::{Isometry3, Vector3};
use parry3d_f64::query;
use parry3d_f64::shape::{HalfSpace, Shape, SharedShape};

use crate::dynamics::Chain;
use crate::error::Result;
use crate::kinematics::Joints;
use crate::scene::Scene;

use super::ArmGeometry;

/// Name of the ground in contacts.
pub const GROUND: &str = "ground";

/// The least distance between the arm and the cell at one pose, and which pair gave it.
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// Least distance (m); 0 when touching or overlapping.
    pub distance_m: f64,
    /// The arm's link (URDF name).
    pub link: String,
    /// The obstacle's name, [`GROUND`], or the undercarriage's link name.
    pub obstacle: String,
}

impl ArmGeometry {
    /// The least distance from any arm part to any obstacle, the ground or (for the stick and the
    /// grapple) the undercarriage at joint angles `q`; `None` when the cell holds nothing the arm
    /// can reach. `cell` comes from [`Cell::new`].
    pub fn clearance(&self, chain: &Chain, cell: &Cell, q: &Joints) -> Option<Clearance> {
        let mut best: Option<(f64, usize, String)> = None;
        self.each_distance(chain, cell, q, |d, part, other| {
            if best.as_ref().is_none_or(|b| d < b.0) {
                best = Some((d, part, other.to_string()));
            }
        });
        best.map(|(d, pi, obstacle)| Clearance {
            distance_m: d.max(0.0),
            link: self.parts[pi].link.clone(),
            obstacle,
        })
    }

    /// [`ArmGeometry::clearance`] of each arm link on its own (in the URDF's order of its
    /// collision elements): what the app colours, where several links may be too close at once.
    pub fn link_clearances(&self, chain: &Chain, cell: &Cell, q: &Joints) -> Vec<Clearance> {
        let mut out: Vec<Clearance> = Vec::new();
        self.each_distance(chain, cell, q, |d, part, other| {
            let link = &self.parts[part].link;
            match out.iter_mut().find(|c| &c.link == link) {
                Some(c) if d.max(0.0) < c.distance_m => (c.distance_m, c.obstacle) = (d.max(0.0), other.to_string()),
                Some(_) => {}
                None => out.push(Clearance {
                    distance_m: d.max(0.0),
                    link: link.clone(),
                    obstacle: other.to_string(),
                }),
            }
        });
        out
    }

    /// How far the arm at joint angles `q` falls short of the clearance `margin_m` (m): over every
    /// pair of an arm part and what it could hit, the sum of margin − signed distance where that is
    /// positive, the distance counted negative by the penetration depth inside an obstacle, so the
    /// shortfall keeps falling while a part is pulled out (what a search for a clear placement of
    /// the knots minimises). 0 when every pair keeps the margin.
    pub fn clearance_shortfall(&self, chain: &Chain, cell: &Cell, q: &Joints, margin_m: f64) -> f64 {
        let mut sum = 0.0;
        self.each_pair(chain, cell, q, |a_pose, a, b_pose, b, _, _| {
            // parry answers every pair of convex primitives used here; where they overlap, its
            // contact gives the penetration depth.
            let d = query::distance(a_pose, a, b_pose, b).unwrap_or(0.0);
            if d >= margin_m {
                return;
            }
            sum += margin_m - signed_distance(a_pose, a, b_pose, b, d);
        });
        sum
    }

    /// Calls `f(distance, part, other)` for every pair of an arm part and what it could hit.
    fn each_distance(&self, chain: &Chain, cell: &Cell, q: &Joints, mut f: impl FnMut(f64, usize, &str)) {
        self.each_pair(chain, cell, q, |a_pose, a, b_pose, b, part, other| {
            // parry answers every pair of convex primitives used here.
            f(query::distance(a_pose, a, b_pose, b).unwrap_or(0.0), part, other);
        });
    }

    /// Calls `f(part pose, part shape, other pose, other shape, part, other)` for every pair of an
    /// arm part and what it could hit (obstacles, the undercarriage for the stick and the grapple,
    /// the ground), in that order.
    fn each_pair(
        &self,
        chain: &Chain,
        cell: &Cell,
        q: &Joints,
        mut f: impl FnMut(&Isometry3<f64>, &dyn Shape, &Isometry3<f64>, &dyn Shape, usize, &str),
    ) {
        let poses = chain.world_from_moving(q);
        for (pi, p) in self.parts.iter().enumerate() {
            let world_from_shape = poses[p.moving] * p.moving_from_shape;
            for (name, pose, shape) in &cell.obstacles {
                f(&world_from_shape, p.shape.as_ref(), pose, shape.as_ref(), pi, name);
            }
            if p.against_base {
                for (name, pose, shape) in &self.base {
                    f(&world_from_shape, p.shape.as_ref(), pose, shape.as_ref(), pi, name);
                }
            }
            if let Some((pose, ground)) = &cell.ground {
                f(&world_from_shape, p.shape.as_ref(), pose, ground, pi, GROUND);
            }
        }
    }
}

/// The signed distance between two shapes whose distance `d` parry gave: `d` apart, and where
/// they touch or overlap, minus the penetration depth (asked with the second shape, the cell's,
/// first: parry's contact of a shape against a half-space in the second place does not hold).
pub(crate) fn signed_distance(
    a_pose: &Isometry3<f64>,
    a: &dyn Shape,
    b_pose: &Isometry3<f64>,
    b: &dyn Shape,
    d: f64,
) -> f64 {
    match query::contact(b_pose, b, a_pose, a, 0.0) {
        Ok(Some(c)) if d <= 0.0 => c.dist.min(0.0),
        _ => d,
    }
}

/// A scene made ready for distance queries: each obstacle's pose and shape, and the ground.
#[derive(Debug, Clone)]
pub struct Cell {
    obstacles: Vec<(String, Isometry3<f64>, SharedShape)>,
    ground: Option<(Isometry3<f64>, HalfSpace)>,
}

impl Cell {
    /// Builds the shapes of a scene; a bad obstacle is [`Error::BadScene`](crate::error::Error::BadScene).
    pub fn new(scene: &Scene) -> Result<Self> {
        scene.validate()?;
        let obstacles = scene
            .obstacles
            .iter()
            .map(|o| o.shape().map(|(p, s)| (o.name.clone(), p, s)))
            .collect::<Result<Vec<_>>>()?;
        let ground = scene
            .ground_z_m
            .map(|z| (Isometry3::translation(0.0, 0.0, z), HalfSpace::new(Vector3::z_axis())));
        Ok(Self { obstacles, ground })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;
    use crate::machine::Machine;
    use crate::scene::{CylinderObstacle, Obstacle};

    fn machine() -> Machine {
        Machine::bundled().unwrap()
    }

    #[test]
    fn clearance_matches_the_grapple_height_above_the_ground() {
        let m = machine();
        let g = m.geometry.clone();
        // Arm far out and low, the ground just below: the lowest part sets the distance, and
        // lowering the ground by 0.5 m adds exactly 0.5 m.
        let q = [0.0, -0.3, -1.0];
        let tip_z = m.forward(&q)[2];
        let c1 = g
            .clearance(
                &m.chain,
                &Cell::new(&Scene {
                    obstacles: vec![],
                    ground_z_m: Some(tip_z - 0.8),
                    ..Scene::default()
                })
                .unwrap(),
                &q,
            )
            .unwrap();
        let c2 = g
            .clearance(
                &m.chain,
                &Cell::new(&Scene {
                    obstacles: vec![],
                    ground_z_m: Some(tip_z - 1.3),
                    ..Scene::default()
                })
                .unwrap(),
                &q,
            )
            .unwrap();
        assert!((c2.distance_m - c1.distance_m - 0.5).abs() < 1e-9, "{c1:?} {c2:?}");
        assert_eq!((c1.obstacle.as_str(), c1.link.as_str()), (GROUND, "end_effector"));
        // The grapple (a cylinder capped by two spheres) hangs 0.9 m + 0.35 m below the tip along the stick's z axis:
        // its lowest point is within that of the tip.
        assert!(c1.distance_m > 0.0 && c1.distance_m < 0.8, "{c1:?}");
    }

    #[test]
    fn the_shortfall_is_zero_beyond_the_margin_and_keeps_growing_inside_an_obstacle() {
        let m = machine();
        let g = m.geometry.clone();
        let q = [0.0, -0.3, -1.0];
        let tip_z = m.forward(&q)[2];
        let at = |ground: f64| {
            Cell::new(&Scene {
                obstacles: vec![],
                ground_z_m: Some(tip_z - ground),
                ..Scene::default()
            })
            .unwrap()
        };
        let clear = g.clearance(&m.chain, &at(0.8), &q).unwrap().distance_m;
        assert_eq!(g.clearance_shortfall(&m.chain, &at(0.8), &q, clear - 0.01), 0.0);
        // The nearest part alone falls 0.1 m short; any other part near the ground adds to it.
        assert!(g.clearance_shortfall(&m.chain, &at(0.8), &q, clear + 0.1) >= 0.1 - 1e-9);
        // The ground raised through the grapple: the distance stays 0 and the shortfall grows.
        let raised: Vec<f64> = [0.2, 0.4, 0.6]
            .iter()
            .map(|up| {
                let cell = at(0.8 - clear - up);
                assert_eq!(g.clearance(&m.chain, &cell, &q).unwrap().distance_m, 0.0);
                g.clearance_shortfall(&m.chain, &cell, &q, 0.2)
            })
            .collect();
        assert!(
            raised[0] > 0.2 && raised[0] < raised[1] && raised[1] < raised[2],
            "{raised:?}"
        );
        // A crate pushed sideways into the grapple (its centre 1.15 m below the tip along the
        // stick's z): the same.
        let c = m.chain.world_from_moving(&q)[2] * nalgebra::Point3::new(m.kinematics.a3, 0.0, -1.15);
        let pushed: Vec<f64> = [0.6, 0.5, 0.4]
            .iter()
            .map(|dx| {
                let cell = Cell::new(&Scene {
                    obstacles: vec![Obstacle::boxed("crate", [c.x, c.y + dx, c.z], [0.5, 0.5, 0.5], 0.0)],
                    ground_z_m: None,
                    ..Scene::default()
                })
                .unwrap();
                g.clearance_shortfall(&m.chain, &cell, &q, 0.2)
            })
            .collect();
        assert!(
            pushed[0] > 0.0 && pushed[0] < pushed[1] && pushed[1] < pushed[2],
            "{pushed:?}"
        );
    }

    #[test]
    fn each_link_has_its_own_clearance_and_the_least_is_the_arms() {
        let m = machine();
        let g = m.geometry.clone();
        let q = [0.4, 0.2, -1.3];
        let tip = m.forward(&q);
        let cell = Cell::new(&Scene {
            obstacles: vec![Obstacle::boxed(
                "crate",
                [tip[0], tip[1], tip[2] - 1.5],
                [0.5, 0.5, 0.5],
                0.0,
            )],
            ground_z_m: None,
            ..Scene::default()
        })
        .unwrap();
        let per_link = g.link_clearances(&m.chain, &cell, &q);
        let links: Vec<&str> = per_link.iter().map(|c| c.link.as_str()).collect();
        for l in ["upper_structure", "boom", "stick", "end_effector"] {
            assert_eq!(links.iter().filter(|n| **n == l).count(), 1, "{links:?}");
        }
        let least = g.clearance(&m.chain, &cell, &q).unwrap();
        let min = per_link
            .iter()
            .min_by(|a, b| a.distance_m.total_cmp(&b.distance_m))
            .unwrap();
        assert_eq!(
            (min.distance_m, &min.link, &min.obstacle),
            (least.distance_m, &least.link, &least.obstacle)
        );
        // The upper structure sits far above the crate: its own clearance is the larger one.
        let upper = per_link.iter().find(|c| c.link == "upper_structure").unwrap();
        assert!(upper.distance_m > least.distance_m + 0.5, "{per_link:?}");
    }

    #[test]
    fn a_box_on_the_tip_is_touched_by_the_grapple_or_stick() {
        let m = machine();
        let g = m.geometry.clone();
        let q = [0.4, 0.2, -1.3];
        let tip = m.forward(&q);
        let cell = Cell::new(&Scene {
            obstacles: vec![Obstacle::boxed("crate", tip, [0.5, 0.5, 0.5], 30.0)],
            ground_z_m: None,
            ..Scene::default()
        })
        .unwrap();
        let c = g.clearance(&m.chain, &cell, &q).unwrap();
        assert_eq!(c.distance_m, 0.0);
        assert_eq!(c.obstacle, "crate");
        assert!(c.link == "end_effector" || c.link == "stick", "{c:?}");
    }

    #[test]
    fn bad_obstacles_are_errors() {
        let bad = Scene {
            obstacles: vec![Obstacle::boxed("flat", [1.0, 0.0, 0.0], [1.0, 0.0, 1.0], 0.0)],
            ground_z_m: None,
            ..Scene::default()
        };
        assert!(matches!(Cell::new(&bad), Err(Error::BadScene { .. })));
        let both = Obstacle {
            cylinder: Some(CylinderObstacle {
                center_m: [0.0; 3],
                radius_m: 1.0,
                height_m: 1.0,
            }),
            ..Obstacle::boxed("x", [0.0; 3], [1.0; 3], 0.0)
        };
        assert!(matches!(
            Cell::new(&Scene {
                obstacles: vec![both],
                ground_z_m: None,
                ..Scene::default()
            }),
            Err(Error::BadScene { .. })
        ));
        assert!(matches!(
            Cell::new(&Scene {
                obstacles: vec![],
                ground_z_m: Some(f64::NAN),
                ..Scene::default()
            }),
            Err(Error::BadScene { .. })
        ));
    }
}
