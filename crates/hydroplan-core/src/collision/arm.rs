//! The arm's collision geometry from the URDF's `<collision>` elements: each shape on its moving
//! link or on the fixed undercarriage, and the sweep bounds R_j by the triangle inequality.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder, Shape, SharedShape};

use crate::dynamics::Chain;
use crate::kinematics::Joints;

/// One collision shape of the arm, attached to a moving link.
#[derive(Debug, Clone)]
pub(super) struct Part {
    /// URDF link the `<collision>` element belongs to.
    pub(super) link: String,
    /// Index of the moving link (0 swing/upper structure, 1 boom, 2 stick).
    pub(super) moving: usize,
    /// Pose of the shape in the moving link's frame.
    pub(super) moving_from_shape: Isometry3<f64>,
    pub(super) shape: SharedShape,
    /// Whether it can touch the machine's own undercarriage (stick and grapple: links two joints
    /// or more from the base).
    pub(super) against_base: bool,
}

/// The arm's collision geometry from the URDF: moving parts, the fixed undercarriage, and the
/// sweep bounds R_j (m) of each joint.
#[derive(Debug, Clone)]
pub struct ArmGeometry {
    pub(super) parts: Vec<Part>,
    pub(super) base: Vec<(String, Isometry3<f64>, SharedShape)>,
    pub(super) reach: Joints,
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

    /// Calls `f(part pose, part shape, link, moving link index)` for every arm part at joint
    /// angles `q`: what a query against shapes of its own (the fences of `fences/`) runs over.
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
}

#[cfg(test)]
mod tests {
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
}
