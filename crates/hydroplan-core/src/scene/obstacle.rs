//! The work cell's obstacles as a preset gives them (base frame of Appendix A): boxes and
//! vertical cylinders, each with its parry shape for the distance queries of `collision/`.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::shape::{Cuboid, Cylinder, SharedShape};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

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
