//! Virtual fences (ours, not the thesis's; excavator machine control's "e-fence"): a ceiling, a
//! floor, a swing sector and keep-out volumes set per preset (`[fences]`), which the arm slows
//! near and stops at in teach and teleop, and which the planner and the route search treat as
//! constraints, as the work cell's obstacles (`collision.rs`).
//!
//! Distance to a fence: the ceiling, the floor and every keep-out box are shapes, and the arm's
//! distance to one is the least signed distance of the arm's collision parts (the grapple and the
//! links, [`ArmGeometry`]) to it, negative by the penetration depth beyond it. The swing sector is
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
//! [`FenceSpec`] (in [`Scene::fences`]) → [`Fences::with_cell`] for teach and teleop, or
//! [`Fences::new`] for the planner's constraint → queries: [`Fences::jog`] in place of
//! [`jog`], [`Fences::teleop_spools`] before [`teleop_step`](crate::teleop::teleop_step),
//! [`Fences::nearest`] for a gauge, [`Fences::breached`] for a score card,
//! [`Fences::check_motion`] for a plan.

use nalgebra::{Isometry3, Vector3};
use parry3d_f64::query;
use parry3d_f64::shape::{HalfSpace, Shape, SharedShape};
use serde::{Deserialize, Serialize};

use crate::collision::{ArmGeometry, BoxObstacle, GROUND, Obstacle, Scene, first_below, half_travel, signed_distance};
use crate::dynamics::Chain;
use crate::error::{Error, Result};
use crate::kinematics::Joints;
use crate::machine::Machine;
use crate::spline::JointState;
use crate::teleop::{JogStep, TeleopState, jog};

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
/// tolerance default to the machine's (`motion.toml`, [`FenceDefaults`]).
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

/// The machine's braking distance and stop tolerance (`motion.toml`'s `[fences]`), which a
/// preset's `[fences]` may override.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FenceDefaults {
    /// Distance from a fence within which a command towards it is scaled down (m).
    pub braking_distance_m: f64,
    /// Distance from a fence within which a command towards it is stopped (m).
    pub stop_tolerance_m: f64,
}

impl FenceDefaults {
    /// Whether both are usable: a positive braking distance, a stop tolerance of 0 or more below it.
    pub fn is_valid(&self) -> bool {
        let (b, t) = (self.braking_distance_m, self.stop_tolerance_m);
        b > 0.0 && b.is_finite() && t >= 0.0 && t < b
    }
}

/// The distance from the arm to one fence (m), and the arm part nearest it.
#[derive(Debug, Clone, PartialEq)]
pub struct FenceDistance {
    /// The fence: [`CEILING`], [`FLOOR`], [`SWING_MIN`], [`SWING_MAX`], a keep-out's name, or
    /// (with the cell, [`Fences::with_cell`]) an obstacle's name or [`GROUND`].
    pub name: String,
    /// The arm's link nearest it (URDF name), or [`SWING_LINK`] for the swing sector.
    pub link: String,
    /// Distance left (m): negative beyond the fence, by how far.
    pub distance_m: f64,
}

/// How much of a joint-velocity command is left near the fences (see the module header).
#[derive(Debug, Clone, PartialEq)]
pub struct CommandScale {
    /// Factor in [0, 1] the command is multiplied by.
    pub factor: f64,
    /// The fence that sets it, where it is below 1.
    pub fence: Option<String>,
}

/// Where a motion crosses a fence first: the time and how far beyond the fence the arm is there.
#[derive(Debug, Clone, PartialEq)]
pub struct FenceCrossing {
    /// Time (s).
    pub t: f64,
    /// The fence and the arm's distance to it there (negative).
    pub fence: FenceDistance,
}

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

/// Largest joint step (rad) over which [`Fences::command_scale`] tells approach from retreat:
/// the farthest arm point moves about a tenth of a millimetre.
const PROBE_STEP_RAD: f64 = 1e-5;
/// A distance change smaller than this over the probe step is neither approach nor retreat (m).
const PROBE_NOISE_M: f64 = 1e-10;
/// Longest joint step of one unscaled sub-step of [`Fences::jog`] (rad): the farthest arm point
/// moves a few centimetres, well within any braking distance, and scaled by d / b a small share
/// of the distance d left.
const JOG_SUBSTEP_RAD: f64 = 0.002;

/// Halvings of the spool factor in [`Fences::teleop_spools`]: σ to 2⁻²⁰ of the stroke.
const TELEOP_BISECTIONS: usize = 20;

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

    /// The factor in [0, 1] a joint-velocity command `qd` (rad/s, any scale: only its direction
    /// matters) at joint angles `q` is scaled by (see the module header): the least over the
    /// fences it approaches of d / b, 0 within the stop tolerance or beyond; 1 far from every
    /// fence or moving away.
    pub fn command_scale(&self, machine: &Machine, q: &Joints, qd: &Joints) -> CommandScale {
        let mut out = CommandScale {
            factor: 1.0,
            fence: None,
        };
        let fastest = qd.iter().map(|v| v.abs()).fold(0.0, f64::max);
        if !(fastest > 0.0 && fastest.is_finite()) {
            return out;
        }
        let h = PROBE_STEP_RAD / fastest;
        let ahead: Joints = std::array::from_fn(|j| q[j] + h * qd[j]);
        let (b, tol) = (self.braking_distance_m, self.stop_tolerance_m);
        let mut take = |d: f64, approaching: bool, name: &str| {
            if !approaching {
                return;
            }
            let f = if d <= tol { 0.0 } else { (d / b).min(1.0) };
            if f < out.factor {
                out = CommandScale {
                    factor: f,
                    fence: Some(name.to_string()),
                };
            }
        };
        let (geometry, chain) = (&machine.geometry, &machine.chain);
        let here = self.pair_distances(geometry, chain, q);
        let there = self.pair_distances(geometry, chain, &ahead);
        for ((wall, _, d), (_, _, d_ahead)) in here.iter().zip(&there) {
            if *d < b {
                take(*d, *d_ahead < *d - PROBE_NOISE_M, &self.walls[*wall].name);
            }
        }
        for now in self.swing_distances(machine, q) {
            // Towards the limit is the angle's own direction, whatever the radius does.
            let towards = if now.name == SWING_MIN {
                qd[0] < 0.0
            } else {
                qd[0] > 0.0
            };
            if now.distance_m < b {
                take(now.distance_m, towards, &now.name);
            }
        }
        out
    }

    /// [`teleop::jog`](crate::teleop::jog) within the fences: the end-effector velocity `v` (m/s)
    /// for `dt` s from `q`, in sub-steps each scaled by [`Fences::command_scale`] of the joint
    /// rates the jog takes there, so the arm slows near a fence and stops at it. Returns the step
    /// and the least scale met.
    pub fn jog(
        &self,
        machine: &Machine,
        q: &Joints,
        v: [f64; 3],
        dt: f64,
        max_rate: [f64; 3],
    ) -> (JogStep, CommandScale) {
        let kin = &machine.kinematics;
        let mut least = CommandScale {
            factor: 1.0,
            fence: None,
        };
        let mut step = JogStep {
            q: *q,
            xyz: kin.forward(q),
            blocked: [false; 3],
        };
        if !(dt > 0.0 && dt.is_finite()) {
            return (step, least);
        }
        let mut blocked = [false; 3];
        let mut left = dt;
        while left > 1e-12 {
            // The joint rates the jog would take here, over a short probe.
            let probe = jog(kin, &step.q, v, 1e-3, max_rate);
            let rate: Joints = std::array::from_fn(|j| (probe.q[j] - step.q[j]) / 1e-3);
            let fastest = rate.iter().map(|r| r.abs()).fold(0.0, f64::max);
            if !(fastest > 1e-12) {
                // Held by a joint limit, not a fence: say which, as the plain jog does.
                for j in 0..3 {
                    blocked[j] |= probe.blocked[j];
                }
                break;
            }
            let scale = self.command_scale(machine, &step.q, &rate);
            if scale.factor < least.factor {
                least = scale.clone();
            }
            if scale.factor <= 0.0 {
                break;
            }
            // The sub-step's length from the unscaled rate: near a fence each moves the arm a
            // small share of the distance left.
            let sub = left.min(JOG_SUBSTEP_RAD / fastest);
            let next = jog(kin, &step.q, v.map(|c| c * scale.factor), sub, max_rate);
            for j in 0..3 {
                blocked[j] |= next.blocked[j];
            }
            step = next;
            left -= sub;
        }
        step.blocked = blocked;
        (step, least)
    }

    /// Spool commands for teleop within the fences: the levers' `spools` (as
    /// [`teleop_step`](crate::teleop::teleop_step) takes them) scaled by one factor σ ∈ [0, 1],
    /// the largest whose joint velocity from the valves (the forward solve at the present loads)
    /// is no faster than [`Fences::command_scale`] of the unscaled one allows. The velocity, not
    /// the spool, is scaled: an open-centre valve moves nothing below a part of its stroke, so a
    /// spool scaled by d / b would stop the arm well before the fence. Returns the spools and the
    /// scale.
    pub fn teleop_spools(
        &self,
        machine: &Machine,
        chain: &Chain,
        state: &TeleopState,
        spools: [f64; 3],
    ) -> ([f64; 3], CommandScale) {
        let hyd = &machine.hydraulics;
        let q = state.q;
        let torque = chain.inverse_dynamics(&q, &state.qd, &[0.0; 3], 1.0);
        let velocity = |sigma: f64| {
            let s = spools.map(|v| v * sigma);
            hyd.forward(s, &hyd.unit_demands(s, &q, &torque)).joint_velocity
        };
        let full = velocity(1.0);
        let scale = self.command_scale(machine, &q, &full);
        if scale.factor >= 1.0 {
            return (spools, scale);
        }
        if scale.factor <= 0.0 {
            return ([0.0; 3], scale);
        }
        let speed = |v: &Joints| v.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let target = scale.factor * speed(&full);
        // The delivered speed grows with the spools' stroke: bisect for the largest σ within it.
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..TELEOP_BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if speed(&velocity(mid)) <= target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (spools.map(|v| v * lo), scale)
    }

    /// The first instant a motion crosses a fence (distance below 0): `samples` (time and state,
    /// sorted by time) and every instant between them, `state_at` evaluating the motion where the
    /// sweep bound of `collision.rs` cannot clear a span (for the walls the arm's sweep, for the
    /// swing sector the swing's own travel).
    pub fn check_motion(
        &self,
        machine: &Machine,
        samples: &[(f64, JointState)],
        state_at: &dyn Fn(f64) -> JointState,
    ) -> Option<FenceCrossing> {
        let (geometry, chain) = (&machine.geometry, &machine.chain);
        let walls = if self.walls.is_empty() {
            None
        } else {
            let measure = |s: &JointState| self.nearest_wall(geometry, chain, &s.pos);
            let measured: Vec<_> = samples.iter().map(|&(t, s)| (t, s, measure(&s))).collect();
            first_below(
                &measured,
                0.0,
                &|d: &FenceDistance| d.distance_m,
                &measure,
                &|a, b, dt| geometry.sweep_bound(a, b, dt),
                state_at,
            )
        };
        // The sector on the swing angle itself: its slack (rad) against the swing's travel.
        let swing = self.swing.and_then(|[lo, hi]| {
            let slack = |s: &JointState| Some((s.pos[0] - lo).min(hi - s.pos[0]));
            let measured: Vec<_> = samples.iter().map(|&(t, s)| (t, s, slack(&s))).collect();
            first_below(
                &measured,
                0.0,
                &|v: &f64| *v,
                &slack,
                &|a, b, dt| half_travel(a, b, dt)[0],
                state_at,
            )
        });
        let swing = swing.and_then(|(t, _)| {
            let q = state_at(t).pos;
            self.swing_distances(machine, &q)
                .into_iter()
                .min_by(|a, b| a.distance_m.total_cmp(&b.distance_m))
                .map(|fence| FenceCrossing { t, fence })
        });
        let walls = walls.map(|(t, fence)| FenceCrossing { t, fence });
        match (walls, swing) {
            (Some(a), Some(b)) => Some(if b.t < a.t { b } else { a }),
            (a, b) => a.or(b),
        }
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
    fn pair_distances(&self, geometry: &ArmGeometry, chain: &Chain, q: &Joints) -> Vec<(usize, String, f64)> {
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
    fn swing_distances(&self, machine: &Machine, q: &Joints) -> Vec<FenceDistance> {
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

/// The error of a knot `knot` at joint angles `q` beyond a fence, the farthest beyond; `None`
/// where the knot is inside every fence.
pub(crate) fn knot_error(fences: &Fences, machine: &Machine, knot: usize, q: &Joints) -> Option<Error> {
    let d = fences
        .breached(machine, q)
        .into_iter()
        .min_by(|a, b| a.distance_m.total_cmp(&b.distance_m))?;
    Some(Error::FenceCrossed {
        fence: d.name,
        link: d.link,
        t_s: None,
        knot,
        beyond_m: -d.distance_m,
    })
}

/// The error of a fence crossing at time `c.t` of a motion whose knots are passed at `knot_times`.
pub(crate) fn crossing_error(c: FenceCrossing, knot_times: &[f64]) -> Error {
    let knot = knot_times
        .iter()
        .enumerate()
        .min_by(|a, b| (a.1 - c.t).abs().total_cmp(&(b.1 - c.t).abs()))
        .map_or(0, |(k, _)| k);
    Error::FenceCrossed {
        fence: c.fence.name,
        link: c.fence.link,
        t_s: Some(c.t),
        knot,
        beyond_m: -c.fence.distance_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn machine() -> Machine {
        Machine::bundled().unwrap()
    }

    fn fenced(m: &Machine, spec: FenceSpec) -> Fences {
        Fences::new(
            m,
            &Scene {
                fences: spec,
                ..Scene::default()
            },
        )
        .unwrap()
    }

    fn ceiling(m: &Machine, z: f64) -> Fences {
        fenced(
            m,
            FenceSpec {
                ceiling_z_m: Some(z),
                ..FenceSpec::default()
            },
        )
    }

    /// Height of the arm's highest point at `q` (m), from a ceiling far above.
    fn top(m: &Machine, q: &Joints) -> f64 {
        100.0 - ceiling(m, 100.0).nearest(m, q).unwrap().distance_m
    }

    #[test]
    fn the_nearest_fence_matches_the_grapple_geometry_by_hand() {
        let m = machine();
        // Boom up, stick 0.1 rad above the horizontal: the grapple's top sphere (radius 0.35 m,
        // centred on the tip) is the arm's highest point, and its bottom sphere (0.9 m down the
        // end-effector's z axis, which leans back by the stick's angle φ) the lowest.
        let q = [0.3, 0.7, -0.6];
        let tip = m.forward(&q);
        // Boom down, stick steeply down: the bottom sphere is the lowest point.
        let q_low = [0.3, -0.3, -1.0];
        let (tip_low, phi_low) = (m.forward(&q_low), q_low[1] + q_low[2]);
        let spec = FenceSpec {
            ceiling_z_m: Some(tip[2] + 0.35 + 0.7),
            floor_z_m: Some(tip_low[2] - 0.9 * phi_low.cos() - 0.35 - 0.4),
            swing_deg: Some([-10.0, 30.0]),
            ..FenceSpec::default()
        };
        let f = fenced(&m, spec);
        let all = f.distances(&m, &q);
        let by = |n: &str| all.iter().find(|d| d.name == n).unwrap().clone();
        let c = by(CEILING);
        assert!((c.distance_m - 0.7).abs() < 1e-9 && c.link == "end_effector", "{c:?}");
        let fl = f.distances(&m, &q_low).into_iter().find(|d| d.name == FLOOR).unwrap();
        assert!(
            (fl.distance_m - 0.4).abs() < 1e-9 && fl.link == "end_effector",
            "{fl:?}"
        );
        // The swing sector: the angle left times the grapple's radius from the swing axis.
        let radius = tip[0].hypot(tip[1]);
        let sw = by(SWING_MAX);
        assert!(
            (sw.distance_m - radius * (30.0_f64.to_radians() - q[0])).abs() < 1e-12,
            "{sw:?}"
        );
        assert_eq!(f.nearest(&m, &q).unwrap().name, CEILING);
        assert!(f.breached(&m, &q).is_empty());
        // The ceiling lowered through the grapple: breached, by how far.
        let low = ceiling(&m, tip[2] + 0.35 - 0.1);
        let b = low.breached(&m, &q);
        assert_eq!(b.len(), 1);
        assert!((b[0].distance_m + 0.1).abs() < 1e-6, "{b:?}");
    }

    #[test]
    fn the_command_scale_is_one_far_linear_in_the_braking_zone_zero_at_the_fence_and_free_going_away() {
        let m = machine();
        let q = [0.3, 0.3, -1.0];
        let up = [0.0, 0.2, 0.0];
        let down = [0.0, -0.2, 0.0];
        let h = top(&m, &q);
        let b = m.fence_defaults.braking_distance_m;
        let tol = m.fence_defaults.stop_tolerance_m;
        let at = |d: f64, qd: &Joints| ceiling(&m, h + d).command_scale(&m, &q, qd);
        assert_eq!(at(2.0 * b, &up).factor, 1.0);
        for share in [0.25, 0.5, 0.75] {
            let s = at(share * b, &up);
            assert!((s.factor - share).abs() < 1e-9, "{share}: {s:?}");
            assert_eq!(s.fence.as_deref(), Some(CEILING));
        }
        assert_eq!(at(0.5 * tol, &up).factor, 0.0);
        assert_eq!(at(-0.1, &up).factor, 0.0);
        for d in [0.5 * b, 0.5 * tol, -0.1] {
            assert_eq!(at(d, &down).factor, 1.0, "moving away from {d} m");
        }
        assert_eq!(at(0.5 * b, &[0.0; 3]).factor, 1.0);
        // The swing sector, in metres of the grapple's arc.
        let tip = m.forward(&q);
        let radius = tip[0].hypot(tip[1]);
        let hi = q[0] + 0.5 * b / radius;
        let sector = fenced(
            &m,
            FenceSpec {
                swing_deg: Some([-10.0, hi.to_degrees()]),
                ..FenceSpec::default()
            },
        );
        let s = sector.command_scale(&m, &q, &[0.1, 0.0, 0.0]);
        assert!(
            (s.factor - 0.5).abs() < 1e-9 && s.fence.as_deref() == Some(SWING_MAX),
            "{s:?}"
        );
        assert_eq!(sector.command_scale(&m, &q, &[-0.1, 0.0, 0.0]).factor, 1.0);
    }

    #[test]
    fn a_jog_of_scaled_joint_velocities_stops_at_the_ceiling_within_the_tolerance() {
        let m = machine();
        let q0 = [0.3, 0.2, -1.0];
        let raised = [0.3, 0.7, -1.0];
        // Halfway between the arm's top now and with the boom raised: unfenced, the jog crosses it.
        let z = 0.5 * (top(&m, &q0) + top(&m, &raised));
        let f = ceiling(&m, z);
        assert!(f.nearest(&m, &raised).unwrap().distance_m < -0.3);
        let qd = [0.0, 0.15, 0.0];
        let dt = 0.01;
        let mut q = q0;
        let mut least = f64::INFINITY;
        let mut last = 1.0;
        for _ in 0..3000 {
            let s = f.command_scale(&m, &q, &qd);
            last = s.factor;
            for j in 0..3 {
                q[j] += s.factor * qd[j] * dt;
            }
            least = least.min(f.nearest(&m, &q).unwrap().distance_m);
        }
        let stop = f.nearest(&m, &q).unwrap().distance_m;
        eprintln!(
            "joint jog: stopped {stop:.5} m from the ceiling (tolerance {:.3} m)",
            f.stop_tolerance_m()
        );
        assert_eq!(last, 0.0);
        assert!(
            least >= 0.0 && stop >= 0.0 && stop <= f.stop_tolerance_m(),
            "{stop} {least}"
        );
        assert!(q[1] < raised[1]);
    }

    #[test]
    fn a_cartesian_jog_within_the_fences_stops_at_the_ceiling_within_the_tolerance() {
        let m = machine();
        let q0 = [0.3, 0.2, -1.0];
        let z = top(&m, &q0) + 1.5;
        let f = ceiling(&m, z);
        let rate = crate::planner::v_max(&m);
        let mut q = q0;
        let mut least = f64::INFINITY;
        let mut scale = None;
        for _ in 0..1200 {
            let (step, s) = f.jog(&m, &q, [0.0, 0.0, 0.8], 1.0 / 60.0, rate);
            q = step.q;
            scale = Some(s);
            least = least.min(f.nearest(&m, &q).unwrap().distance_m);
        }
        let stop = f.nearest(&m, &q).unwrap().distance_m;
        eprintln!(
            "Cartesian jog: stopped {stop:.5} m from the ceiling (tolerance {:.3} m)",
            f.stop_tolerance_m()
        );
        assert!(least >= 0.0 && stop <= f.stop_tolerance_m(), "{stop} {least}");
        let s = scale.unwrap();
        assert_eq!((s.factor, s.fence.as_deref()), (0.0, Some(CEILING)));
        // Going down again the grapple leaves the ceiling (another part rising towards it may
        // still slow the jog).
        let (away, s) = f.jog(&m, &q, [0.0, 0.0, -0.8], 0.5, rate);
        assert!(s.factor > 0.0, "{s:?}");
        assert!(m.forward(&away.q)[2] < m.forward(&q)[2] - 0.05);
        assert!(f.nearest(&m, &away.q).unwrap().distance_m > stop);
    }

    #[test]
    fn a_teleop_boom_lever_held_up_stops_at_the_ceiling_within_the_tolerance() {
        let m = machine();
        let chain = m.chain_with_payload(0.0);
        let q0 = [0.3, 0.2, -1.0];
        let f = ceiling(&m, top(&m, &q0) + 1.5);
        let mut state = TeleopState { q: q0, qd: [0.0; 3] };
        let mut least = f64::INFINITY;
        let mut scale = None;
        for _ in 0..480 {
            let (spools, s) = f.teleop_spools(&m, &chain, &state, [0.0, 1.0, 0.0]);
            state = crate::teleop::teleop_step(&m.hydraulics, &m.kinematics, &chain, &state, spools, 1.0 / 60.0).state;
            scale = Some(s);
            least = least.min(f.nearest(&m, &state.q).unwrap().distance_m);
        }
        let stop = f.nearest(&m, &state.q).unwrap().distance_m;
        eprintln!(
            "teleop lever: stopped {stop:.5} m from the ceiling (tolerance {:.3} m)",
            f.stop_tolerance_m()
        );
        assert!(least >= 0.0 && stop <= f.stop_tolerance_m(), "{stop} {least}");
        assert_eq!(scale.unwrap().factor, 0.0);
        // Lowering the boom from there is not held back.
        let (down, s) = f.teleop_spools(&m, &chain, &state, [0.0, -1.0, 0.0]);
        assert_eq!((down, s.factor), ([0.0, -1.0, 0.0], 1.0));
    }

    #[test]
    fn the_cell_grown_by_the_margin_is_a_fence_for_teach_and_teleop() {
        let m = machine();
        let q = [0.3, 0.3, -1.0];
        let tip = m.forward(&q);
        let scene = Scene {
            obstacles: vec![Obstacle::boxed(
                "crate",
                [tip[0], tip[1], tip[2] - 3.0],
                [1.0, 1.0, 1.0],
                0.0,
            )],
            ground_z_m: Some(tip[2] - 6.0),
            ..Scene::default()
        };
        let cell = crate::collision::Cell::new(&scene).unwrap();
        let clearance = m.geometry.clearance(&m.chain, &cell, &q).unwrap();
        let f = Fences::with_cell(&m, &scene, 0.2).unwrap();
        let n = f.nearest(&m, &q).unwrap();
        assert_eq!(n.name, "crate");
        assert!(
            (n.distance_m - (clearance.distance_m - 0.2)).abs() < 1e-9,
            "{n:?} {clearance:?}"
        );
        assert!(f.distances(&m, &q).iter().any(|d| d.name == GROUND));
        // The planner's own fences leave the cell to the collision check.
        assert!(Fences::new(&m, &scene).unwrap().is_empty());
    }
}
