//! The work cell as a preset gives it (the collision constraint the thesis names in Sec. 2.2.1,
//! ours): obstacles and ground in the Appendix A base frame, and the virtual fences. Plain data,
//! read by the clearance checks of `collision/`, the fences of `fences/` and the preset files.

mod fence_spec;
mod obstacle;

pub use fence_spec::{FenceKeyError, FenceSpec, KeepOut};
pub use obstacle::{BoxObstacle, CylinderObstacle, Obstacle};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The work cell around the machine: obstacles, an optional ground plane z = `ground_z_m`
/// (base frame) and the virtual fences of `fences/`. The machine's own undercarriage is always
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
