//! Virtual fences (ours, not the thesis's; excavator machine control's "e-fence"): a ceiling, a
//! floor, a swing sector and keep-out volumes set per preset (`[fences]`), which the arm slows
//! near and stops at in teach and teleop, and which the planner and the route search treat as
//! constraints, as the work cell's obstacles (`collision/`).
//!
//! Distance to a fence: the ceiling, the floor and every keep-out box are shapes, and the arm's
//! distance to one is the least signed distance of the arm's collision parts (the grapple and the
//! links, [`ArmGeometry`](crate::collision::ArmGeometry)) to it, negative by the penetration depth beyond it. The swing sector is
//! an angle: its distance is the angle left to the limit times the grapple's radius from the swing
//! axis (m), so one braking distance holds for every fence. For teach and teleop the cell's
//! obstacles and its ground, grown by the clearance margin, are fences too ([`Fences::with_cell`]);
//! the planner checks those with the margin already ([`crate::collision`]). The ceiling, the
//! floor and the ground are not checked against the upper structure (house, counterweight, cab),
//! which swings at a fixed height and so can neither approach nor leave them.
//!
//! Command scaling: a joint-velocity command θ̇ that brings a part closer to a fence is scaled by
//! d / b (d the distance left, b the braking distance), 1 beyond b, and cut to 0 within the stop
//! tolerance of the fence (the ramp alone only approaches it: d' = −(v/b)·d); a command that
//! moves away from every fence it is near is not scaled. Whether θ̇ approaches is the sign of the
//! distance's change over a small step along θ̇.
//!
//! [`FenceSpec`](crate::scene::FenceSpec) (in [`Scene::fences`]) → [`Fences::with_cell`] for
//! teach and teleop, or [`Fences::new`] for the planner's constraint → queries: [`distance`]
//! ([`Fences::nearest`] for a gauge, [`Fences::breached`] for a score card), [`shaping`]
//! ([`Fences::jog`] in place of [`jog`](crate::teleop::jog), [`Fences::teleop_spools`] before
//! [`teleop_step`](crate::teleop::teleop_step)) and [`check`] ([`Fences::check_motion`] for a
//! plan).

pub mod check;
pub mod distance;
pub mod shaping;
#[cfg(test)]
mod tests;

pub use check::FenceCrossing;
pub(crate) use check::{crossing_error, knot_error};
pub use distance::FenceDistance;
pub use shaping::CommandScale;

use nalgebra::{Isometry3, Vector3};
use parry3d_f64::shape::{HalfSpace, SharedShape};

use crate::collision::GROUND;
use crate::error::{Error, Result};
use crate::machine::Machine;
use crate::scene::{Obstacle, Scene};

/// Name of the ceiling fence in distances and errors.
pub const CEILING: &str = "ceiling";
/// Name of the floor fence.
pub const FLOOR: &str = "floor";
/// Name of the swing sector's lower limit.
pub const SWING_MIN: &str = "swing min";
/// Name of the swing sector's upper limit.
pub const SWING_MAX: &str = "swing max";
/// What the swing sector's distances are measured on (the swing joint, at the grapple's radius).
pub const SWING_LINK: &str = "swing";

/// One fence shape: a half-space or a box, how far it is grown (m), and whether it is a
/// horizontal plane (which the upper structure, swinging at a fixed height, never comes nearer).
#[derive(Debug, Clone)]
struct Wall {
    name: String,
    pose: Isometry3<f64>,
    shape: SharedShape,
    grown_m: f64,
    plane: bool,
}

impl Wall {
    /// Whether an arm part riding on moving link `moving` (0 the upper structure) is checked
    /// against this wall.
    fn applies_to(&self, moving: usize) -> bool {
        !(self.plane && moving == 0)
    }
}

/// Fences made ready for distance queries: the walls (ceiling, floor, keep-outs and, with the
/// cell, its obstacles and ground grown by the margin), the swing sector (rad), the braking
/// distance and the stop tolerance.
#[derive(Debug, Clone)]
pub struct Fences {
    walls: Vec<Wall>,
    swing: Option<[f64; 2]>,
    braking_distance_m: f64,
    stop_tolerance_m: f64,
}

impl Fences {
    /// The preset's fences of `scene` (what the planner and the route search check on top of the
    /// cell's own clearance); a bad `[fences]` value is [`Error::BadScene`] naming its key.
    pub fn new(machine: &Machine, scene: &Scene) -> Result<Self> {
        Self::build(machine, scene, None)
    }

    /// The preset's fences of `scene` and the cell's obstacles and ground grown by `margin_m`
    /// (the plan's clearance margin): what teach and teleop slow down near and stop at.
    pub fn with_cell(machine: &Machine, scene: &Scene, margin_m: f64) -> Result<Self> {
        if !(margin_m >= 0.0 && margin_m.is_finite()) {
            return Err(Error::BadOption {
                name: "clearance_margin_m",
                value: margin_m,
                reason: "give a distance of 0 m or more",
            });
        }
        Self::build(machine, scene, Some(margin_m))
    }

    fn build(machine: &Machine, scene: &Scene, cell_margin_m: Option<f64>) -> Result<Self> {
        scene.validate()?;
        let f = &scene.fences;
        let plane = |name: &str, z: f64, up: bool| Wall {
            name: name.to_string(),
            pose: Isometry3::translation(0.0, 0.0, z),
            // parry's half-space is the solid below its plane, against its normal.
            shape: SharedShape::new(HalfSpace::new(if up { Vector3::z_axis() } else { -Vector3::z_axis() })),
            grown_m: 0.0,
            plane: true,
        };
        let mut walls = Vec::new();
        if let Some(z) = f.ceiling_z_m {
            walls.push(plane(CEILING, z, false));
        }
        if let Some(z) = f.floor_z_m {
            walls.push(plane(FLOOR, z, true));
        }
        for k in &f.keep_out {
            let (pose, shape) = Obstacle {
                name: k.name.clone(),
                cuboid: Some(k.cuboid.clone()),
                cylinder: None,
            }
            .shape()?;
            walls.push(Wall {
                name: k.name.clone(),
                pose,
                shape,
                grown_m: 0.0,
                plane: false,
            });
        }
        if let Some(margin) = cell_margin_m {
            for o in &scene.obstacles {
                let (pose, shape) = o.shape()?;
                walls.push(Wall {
                    name: o.name.clone(),
                    pose,
                    shape,
                    grown_m: margin,
                    plane: false,
                });
            }
            if let Some(g) = scene.ground_z_m {
                walls.push(Wall {
                    grown_m: margin,
                    ..plane(GROUND, g, true)
                });
            }
        }
        let d = machine.fence_defaults;
        let (braking_distance_m, stop_tolerance_m) = (
            f.braking_distance_m.unwrap_or(d.braking_distance_m),
            f.stop_tolerance_m.unwrap_or(d.stop_tolerance_m),
        );
        // Each may come from the machine: only together can they be checked against each other.
        if !(stop_tolerance_m < braking_distance_m) {
            return Err(Error::BadScene {
                msg: format!(
                    "fences.stop_tolerance_m = {stop_tolerance_m} must be below the braking distance {braking_distance_m} m"
                ),
            });
        }
        Ok(Self {
            walls,
            swing: f.swing_deg.map(|s| s.map(f64::to_radians)),
            braking_distance_m,
            stop_tolerance_m,
        })
    }

    /// Whether there is no fence at all.
    pub fn is_empty(&self) -> bool {
        self.walls.is_empty() && self.swing.is_none()
    }

    /// Distance from a fence within which a command towards it is scaled down (m).
    pub fn braking_distance_m(&self) -> f64 {
        self.braking_distance_m
    }

    /// Distance from a fence within which a command towards it is stopped (m).
    pub fn stop_tolerance_m(&self) -> f64 {
        self.stop_tolerance_m
    }

    /// The swing sector [min, max] (rad), where there is one.
    pub fn swing_sector(&self) -> Option<[f64; 2]> {
        self.swing
    }
}
