//! The collision constraint the thesis names in Sec. 2.2.1 (ours), on the work cell of
//! [`crate::scene`]: the arm's collision geometry from the URDF's `<collision>` elements
//! ([`arm`]), the clearance of a pose ([`clearance`]), and a check of a whole motion that misses
//! no contact between its samples ([`swept`]).
//!
//! Distances come from parry3d (GJK on the convex primitives). Between two samples every point of
//! the arm moves at most Σ_j R_j · max|Δθ_j| (R_j: a bound on the distance of any arm point from
//! joint j's axis, from the link lengths by the triangle inequality), so a sample pair whose
//! clearances exceed the margin by that sweep is clear all along; a pair that does not is split
//! in two at the motion's own state until it is clear or a sample inside touches.

pub mod arm;
pub mod clearance;
pub mod swept;

pub use arm::{ArmGeometry, GeometryError};
pub(crate) use clearance::signed_distance;
pub use clearance::{Cell, Clearance, GROUND};
pub use swept::Contact;
pub(crate) use swept::{first_below, half_travel};
