//! The work cell (the collision constraint the thesis names in Sec. 2.2.1, ours): obstacles and
//! ground of a preset in the Appendix A base frame, the arm's collision geometry from the URDF's
//! `<collision>` elements, the clearance of a pose, and a check of a whole motion that misses no
//! contact between its samples.
//!
//! Distances come from parry3d (GJK on the convex primitives). Between two samples every point of
//! the arm moves at most Σ_j R_j · max|Δθ_j| (R_j: a bound on the distance of any arm point from
//! joint j's axis, from the link lengths by the triangle inequality), so a sample pair whose
//! clearances exceed the margin by that sweep is clear all along; a pair that does not is split
//! in two at the motion's own state until it is clear or a sample inside touches.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, HalfSpace, Shape, SharedShape};
use serde::{Deserialize, Serialize};

use crate::dynamics::Chain;
use crate::error::{Error, Result};
use crate::fences::FenceSpec;
use crate::kinematics::Joints;
use crate::spline::JointState;

/// A box obstacle: centre (m, base frame), full sizes along its own x, y, z (m), and its rotation
/// about the vertical (deg, counter-clockwise seen from above).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxObstacle {
    /// Centre in the base frame (m).
    pub center_m: [f64; 3],
    /// Full sizes along the box's x, y, z (m).
    pub size_m: [f64; 3],
    /// Rotation about the vertical z0 (deg).
    #[serde(default)]
    pub yaw_deg: f64,
}

/// A vertical cylinder obstacle (a post, a stake, a standing log): centre (m), radius, height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderObstacle {
    /// Centre in the base frame (m).
    pub center_m: [f64; 3],
    /// Radius (m).
    pub radius_m: f64,
    /// Height along z0 (m).
    pub height_m: f64,
}

/// One named obstacle of the scene: exactly one of `box` or `cylinder`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Name used in messages ("truck bed").
    pub name: String,
    /// Box shape.
    #[serde(rename = "box", default, skip_serializing_if = "Option::is_none")]
    pub cuboid: Option<BoxObstacle>,
    /// Vertical cylinder shape.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cylinder: Option<CylinderObstacle>,
}

impl Obstacle {
    /// A box obstacle.
    pub fn boxed(name: &str, center_m: [f64; 3], size_m: [f64; 3], yaw_deg: f64) -> Self {
        Self {
            name: name.to_string(),
            cuboid: Some(BoxObstacle {
                center_m,
                size_m,
                yaw_deg,
            }),
            cylinder: None,
        }
    }

    /// Its centre (m, base frame), whichever its shape.
    pub fn center_m(&self) -> Option<[f64; 3]> {
        self.cuboid
            .as_ref()
            .map(|b| b.center_m)
            .or(self.cylinder.as_ref().map(|c| c.center_m))
    }

    /// The same obstacle with its centre at `c` (m, base frame).
    pub fn moved_to(&self, c: [f64; 3]) -> Self {
        let mut o = self.clone();
        if let Some(b) = &mut o.cuboid {
            b.center_m = c;
        }
        if let Some(cy) = &mut o.cylinder {
            cy.center_m = c;
        }
        o
    }

    /// Its pose in the base frame and its parry shape; [`Error::BadScene`] when the sizes or the
    /// shape choice are wrong.
    pub fn shape(&self) -> Result<(Isometry3<f64>, SharedShape)> {
        self.shape_or_why().map_err(|msg| Error::BadScene { msg })
    }

    fn shape_or_why(&self) -> std::result::Result<(Isometry3<f64>, SharedShape), String> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        match (&self.cuboid, &self.cylinder) {
            (Some(b), None) => {
                if !finite(&b.center_m) || !finite(&[b.yaw_deg]) || !b.size_m.iter().all(|s| *s > 0.0 && s.is_finite())
                {
                    return Err(format!(
                        "obstacle '{}': box center_m and yaw_deg must be finite and size_m three positive numbers",
                        self.name
                    ));
                }
                let pose = Isometry3::from_parts(
                    Translation3::from(Vector3::from(b.center_m)),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), b.yaw_deg.to_radians()),
                );
                Ok((pose, SharedShape::new(Cuboid::new(Vector3::from(b.size_m) * 0.5))))
            }
            (None, Some(c)) => {
                let positive = |v: f64| v > 0.0 && v.is_finite();
                if !(finite(&c.center_m) && positive(c.radius_m) && positive(c.height_m)) {
                    return Err(format!(
                        "obstacle '{}': cylinder center_m must be finite, radius_m and height_m positive",
                        self.name
                    ));
                }
                // parry's cylinders stand along their y axis: turn it onto z0.
                let pose = Isometry3::from_parts(
                    Translation3::from(Vector3::from(c.center_m)),
                    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
                );
                Ok((pose, SharedShape::new(Cylinder::new(0.5 * c.height_m, c.radius_m))))
            }
            _ => Err(format!(
                "obstacle '{}': give exactly one of box = {{ center_m, size_m, yaw_deg }} or cylinder = {{ center_m, radius_m, height_m }}",
                self.name
            )),
        }
    }
}

/// The work cell around the machine: obstacles, an optional ground plane z = `ground_z_m`
/// (base frame) and the virtual fences of `fences.rs`. The machine's own undercarriage is always
/// part of the check.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Scene {
    /// Obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Height of the ground (m, base frame); `None`: no ground (the path may reach below the tracks).
    pub ground_z_m: Option<f64>,
    /// Virtual fences (a preset's `[fences]`): constraints of every plan, and where teach and
    /// teleop slow down and stop.
    #[serde(default, skip_serializing_if = "FenceSpec::is_unset")]
    pub fences: FenceSpec,
}

impl Scene {
    /// Checks every obstacle's shape and the ground height; the first problem as
    /// [`Error::BadScene`].
    pub fn validate(&self) -> Result<()> {
        for o in &self.obstacles {
            o.shape()?;
        }
        if let Some(g) = self.ground_z_m
            && !g.is_finite()
        {
            return Err(Error::BadScene {
                msg: format!("ground_z_m = {g} must be a finite height in m"),
            });
        }
        self.fences
            .validate(self.ground_z_m)
            .map_err(|e| Error::BadScene { msg: e.msg })
    }
}

/// Name of the ground in contacts.
pub const GROUND: &str = "ground";

/// One collision shape of the arm, attached to a moving link.
#[derive(Debug, Clone)]
struct Part {
    /// URDF link the `<collision>` element belongs to.
    link: String,
    /// Index of the moving link (0 swing/upper structure, 1 boom, 2 stick).
    moving: usize,
    /// Pose of the shape in the moving link's frame.
    moving_from_shape: Isometry3<f64>,
    shape: SharedShape,
    /// Whether it can touch the machine's own undercarriage (stick and grapple: links two joints
    /// or more from the base).
    against_base: bool,
}

/// The arm's collision geometry from the URDF: moving parts, the fixed undercarriage, and the
/// sweep bounds R_j (m) of each joint.
#[derive(Debug, Clone)]
pub struct ArmGeometry {
    parts: Vec<Part>,
    base: Vec<(String, Isometry3<f64>, SharedShape)>,
    reach: Joints,
}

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

/// A contact of the motion: the first instant found where the clearance falls below the margin.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Time (s).
    pub t: f64,
    /// The clearance there.
    pub clearance: Clearance,
}

fn urdf_pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [r, pt, y] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::from(Vector3::from(p.xyz.0)),
        UnitQuaternion::from_euler_angles(r, pt, y),
    )
}

/// A URDF collision geometry as a parry shape in the element's frame (URDF cylinders and
/// capsules run along z, parry's along y).
fn urdf_shape(g: &urdf_rs::Geometry, link: &str) -> std::result::Result<(Isometry3<f64>, SharedShape), GeometryError> {
    let along_z = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
    let pos = |v: &[f64]| v.iter().all(|x| *x > 0.0 && x.is_finite());
    match g {
        urdf_rs::Geometry::Box { size } if pos(&size.0) => Ok((
            Isometry3::identity(),
            SharedShape::new(Cuboid::new(Vector3::from(size.0) * 0.5)),
        )),
        urdf_rs::Geometry::Cylinder { radius, length } if pos(&[*radius, *length]) => {
            Ok((along_z, SharedShape::new(Cylinder::new(0.5 * length, *radius))))
        }
        urdf_rs::Geometry::Capsule { radius, length } if pos(&[*radius, *length]) => Ok((
            Isometry3::identity(),
            SharedShape::new(Capsule::new_z(0.5 * length, *radius)),
        )),
        urdf_rs::Geometry::Sphere { radius } if pos(&[*radius]) => {
            Ok((Isometry3::identity(), SharedShape::new(Ball::new(*radius))))
        }
        urdf_rs::Geometry::Mesh { .. } => Err(GeometryError::Mesh { link: link.to_string() }),
        _ => Err(GeometryError::Size { link: link.to_string() }),
    }
}

/// Why the URDF's `<collision>` elements give no usable arm geometry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// A link with collision geometry is not on the arm's chain.
    #[error("link '{link}' has collision geometry but is not on the arm's chain")]
    OffChain {
        /// Name of the link.
        link: String,
    },
    /// A mesh, which the distance queries do not take.
    #[error("link '{link}': mesh collision geometry is not supported; use a box, cylinder, capsule or sphere")]
    Mesh {
        /// Name of the link with the mesh.
        link: String,
    },
    /// A size that is not a positive number.
    #[error("link '{link}': collision geometry sizes must be positive numbers")]
    Size {
        /// Name of the link with the bad size.
        link: String,
    },
}

impl ArmGeometry {
    /// Collects the `<collision>` elements of the URDF `urdf` whose serial chain is `chain`: those
    /// of the base link are the undercarriage, the rest ride on their moving link. Errors name
    /// the link.
    pub fn new(chain: &Chain, urdf: &urdf_rs::Robot) -> std::result::Result<Self, GeometryError> {
        // Pose of every link in its moving link's frame (None: the base).
        let attach = |name: &str| -> Option<(Option<usize>, Isometry3<f64>)> {
            if let Some(i) = chain.link_names.iter().position(|n| n == name) {
                return Some((Some(i), Isometry3::identity()));
            }
            chain
                .fixed
                .iter()
                .find(|f| f.name == name)
                .map(|f| (f.parent, f.parent_from_link))
        };
        let mut parts = Vec::new();
        let mut base = Vec::new();
        for link in &urdf.links {
            for c in &link.collision {
                let Some((moving, from_link)) = attach(&link.name) else {
                    return Err(GeometryError::OffChain {
                        link: link.name.clone(),
                    });
                };
                let (fix, shape) = urdf_shape(&c.geometry, &link.name)?;
                let pose = from_link * urdf_pose(&c.origin) * fix;
                match moving {
                    None => base.push((link.name.clone(), pose, shape)),
                    Some(m) => parts.push(Part {
                        link: link.name.clone(),
                        moving: m,
                        moving_from_shape: pose,
                        shape,
                        against_base: m >= 2,
                    }),
                }
            }
        }
        // R_j: joint j's origin to joint k's origin is fixed per link (the URDF offsets), so any
        // point of a part on link m lies within Σ_{k=j}^{m-1} |offset_{k+1}| + |centre| + radius.
        let offsets: Vec<f64> = chain
            .joints
            .iter()
            .map(|j| j.parent_from_joint.translation.vector.norm())
            .collect();
        let mut reach = [0.0; 3];
        for (j, r) in reach.iter_mut().enumerate() {
            for p in parts.iter().filter(|p| p.moving >= j) {
                let sphere = p.shape.compute_local_bounding_sphere();
                let centre = p.moving_from_shape.transform_point(sphere.center()).coords.norm();
                let chain_len: f64 = offsets.iter().take(p.moving + 1).skip(j + 1).sum();
                *r = f64::max(*r, chain_len + centre + sphere.radius());
            }
        }
        Ok(Self { parts, base, reach })
    }

    /// Number of arm parts and of undercarriage parts.
    pub fn counts(&self) -> (usize, usize) {
        (self.parts.len(), self.base.len())
    }

    /// The sweep bounds R_j (m): no arm point lies farther than R_j from joint j's axis.
    pub fn reach(&self) -> Joints {
        self.reach
    }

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

    /// Calls `f(part pose, part shape, link, moving link index)` for every arm part at joint
    /// angles `q`: what a query against shapes of its own (the fences of `fences.rs`) runs over.
    pub(crate) fn each_part(
        &self,
        chain: &Chain,
        q: &Joints,
        mut f: impl FnMut(&Isometry3<f64>, &dyn Shape, &str, usize),
    ) {
        let poses = chain.world_from_moving(q);
        for p in &self.parts {
            f(
                &(poses[p.moving] * p.moving_from_shape),
                p.shape.as_ref(),
                &p.link,
                p.moving,
            );
        }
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

/// Deepest halving of a sample span in [`ArmGeometry::check_motion`]: 2^-12 of the span.
const MAX_SPLITS: usize = 12;

/// A scene made ready for distance queries: each obstacle's pose and shape, and the ground.
#[derive(Debug, Clone)]
pub struct Cell {
    obstacles: Vec<(String, Isometry3<f64>, SharedShape)>,
    ground: Option<(Isometry3<f64>, HalfSpace)>,
}

impl Cell {
    /// Builds the shapes of a scene; a bad obstacle is [`Error::BadScene`].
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
    use crate::machine::Machine;

    fn machine() -> Machine {
        Machine::bundled().unwrap()
    }

    #[test]
    fn urdf_collision_parts_cover_the_arm() {
        let m = machine();
        let g = m.geometry.clone();
        let links: Vec<&str> = g.parts.iter().map(|p| p.link.as_str()).collect();
        for l in ["upper_structure", "boom", "stick", "end_effector"] {
            assert!(links.contains(&l), "{links:?}");
        }
        assert_eq!(g.base.len(), 1);
        // R_1 reaches past the boom and the stick: at least a1 + a2 + a3.
        let k = &m.kinematics;
        assert!(g.reach[0] >= k.a1 + k.a2 + k.a3 && g.reach[2] >= k.a3, "{:?}", g.reach);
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
