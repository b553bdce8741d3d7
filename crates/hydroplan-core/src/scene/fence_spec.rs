//! A preset's `[fences]` table as it is written: the ceiling, the floor, the swing sector and the
//! keep-out volumes, and the braking distance and stop tolerance that override the machine's;
//! what `fences/` makes ready for its queries.

use serde::{Deserialize, Serialize};

use crate::error::Error;

use super::{BoxObstacle, Obstacle};

/// A keep-out volume of a preset's `[fences]`: a name and a box in the obstacles' format.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeepOut {
    /// Name used in distances and errors ("operator cabin").
    pub name: String,
    /// The volume: centre, full sizes and yaw as an obstacle's box.
    #[serde(rename = "box")]
    pub cuboid: BoxObstacle,
}

/// A preset's `[fences]` table: every fence optional; the braking distance and the stop
/// tolerance default to the machine's (`motion.toml`'s `[fences]`, read into `FenceDefaults`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FenceSpec {
    /// No arm part above this height (m, base frame).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ceiling_z_m: Option<f64>,
    /// No arm part below this height (m, base frame): a virtual floor at or above the ground.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floor_z_m: Option<f64>,
    /// The swing joint's angle stays within [min, max] (deg, as the joint reports it, unwrapped).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swing_deg: Option<[f64; 2]>,
    /// Volumes no arm part enters.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub keep_out: Vec<KeepOut>,
    /// Distance from a fence within which a command towards it is scaled down (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub braking_distance_m: Option<f64>,
    /// Distance from a fence within which a command towards it is stopped (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_tolerance_m: Option<f64>,
}

/// A `[fences]` value that cannot be used: the key and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct FenceKeyError {
    /// The key in the `[fences]` table.
    pub key: &'static str,
    /// What to change, naming the key.
    pub msg: String,
}

impl FenceSpec {
    /// Whether the table sets nothing at all.
    pub fn is_unset(&self) -> bool {
        *self == Self::default()
    }

    /// Checks the table against the cell's ground `ground_z_m`: finite numbers, the swing's min
    /// below its max, the floor below the ceiling and at or above the ground, positive braking
    /// distance and a stop tolerance below it; the first problem names its key.
    pub fn validate(&self, ground_z_m: Option<f64>) -> std::result::Result<(), FenceKeyError> {
        let bad = |key: &'static str, msg: String| Err(FenceKeyError { key, msg });
        for (key, v) in [("ceiling_z_m", self.ceiling_z_m), ("floor_z_m", self.floor_z_m)] {
            if let Some(v) = v
                && !v.is_finite()
            {
                return bad(key, format!("fences.{key} = {v} must be a finite height in m"));
            }
        }
        if let (Some(f), Some(c)) = (self.floor_z_m, self.ceiling_z_m)
            && !(f < c)
        {
            return bad(
                "floor_z_m",
                format!("fences.floor_z_m = {f} must be below fences.ceiling_z_m = {c}"),
            );
        }
        if let (Some(f), Some(g)) = (self.floor_z_m, ground_z_m)
            && !(f >= g)
        {
            return bad(
                "floor_z_m",
                format!("fences.floor_z_m = {f} must be at or above the ground, ground_z_m = {g}"),
            );
        }
        if let Some([lo, hi]) = self.swing_deg
            && !(lo.is_finite() && hi.is_finite() && lo < hi)
        {
            return bad(
                "swing_deg",
                format!("fences.swing_deg = [{lo}, {hi}] must be two finite angles in deg, min below max"),
            );
        }
        for k in &self.keep_out {
            let as_obstacle = Obstacle {
                name: k.name.clone(),
                cuboid: Some(k.cuboid.clone()),
                cylinder: None,
            };
            if let Err(e) = as_obstacle.shape() {
                let why = match e {
                    Error::BadScene { msg } => msg,
                    other => other.to_string(),
                };
                return bad("keep_out", format!("fences.keep_out '{}': {why}", k.name));
            }
        }
        let braking = self.braking_distance_m;
        if let Some(b) = braking
            && !(b > 0.0 && b.is_finite())
        {
            return bad(
                "braking_distance_m",
                format!("fences.braking_distance_m = {b} must be a positive distance in m"),
            );
        }
        if let Some(t) = self.stop_tolerance_m
            && !(t >= 0.0 && t.is_finite() && braking.is_none_or(|b| t < b))
        {
            return bad(
                "stop_tolerance_m",
                format!(
                    "fences.stop_tolerance_m = {t} must be a distance in m, 0 or more and below the braking distance"
                ),
            );
        }
        Ok(())
    }
}
