//! Teach mode: the left stick jogs the end-effector in the horizontal plane of the cab (forward =
//! away from the swing axis, right = clockwise seen from above), the right stick up and down,
//! the trigger from fine to fast; resolved-rate through the core's Jacobian ([`jog`]), so the arm
//! slows and stops at joint limits instead of jumping. South captures a knot where the
//! end-effector is (re-captures the selected one), East deletes the last, the D-pad selects.

use bevy::prelude::*;
use hydroplan_core::planner::v_max;
use hydroplan_core::teleop::jog;
use hydroplan_core::{JOINT_NAMES, Joints};

use super::controller::{ControlMode, ControllerFrame, ControllerRead, OperatorInput, Press};
use super::fences::ActiveFences;
use super::knots::{PathEdit, TaughtPath};
use super::planning::PlanCommand;
use super::playback::{MachinePose, PlaybackCommand, PoseSource, start_pose};
use super::{AppSystems, MachineRes};

/// Jog speed of the end-effector with the trigger released (m/s): centimetre placement.
pub const FINE_SPEED_M_S: f64 = 0.15;
/// Jog speed with the trigger fully pressed (m/s), about a fast operator's grapple speed.
pub const FAST_SPEED_M_S: f64 = 0.8;

/// The jogged arm.
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct Teach {
    /// Joint angles of the jogged arm (rad); always within the limits.
    pub q: Joints,
    /// End-effector position (m), eq. (A.2).
    pub xyz: [f64; 3],
    /// Joints a limit held during the last jog.
    pub blocked: [bool; 3],
    /// Whether `q` has been taken from the drawn pose since teach mode was entered.
    pub started: bool,
}

impl Teach {
    /// Which limits stopped the jog, in words.
    pub fn status(&self, machine: &hydroplan_core::Machine) -> Option<String> {
        let parts: Vec<String> = (0..3)
            .filter(|&j| self.blocked[j])
            .filter_map(|j| {
                let lim = machine.kinematics.limits[j]?;
                let (which, v) = if (self.q[j] - lim.max).abs() < (self.q[j] - lim.min).abs() {
                    ("upper", lim.max)
                } else {
                    ("lower", lim.min)
                };
                Some(format!(
                    "{} at its {which} limit ({:.0}°)",
                    JOINT_NAMES[j],
                    v.to_degrees()
                ))
            })
            .collect();
        (!parts.is_empty()).then(|| format!("{}: the jog slides along it or stops", parts.join(", ")))
    }
}

pub(super) fn plugin(app: &mut App) {
    app.init_resource::<Teach>().add_systems(
        Update,
        (teach, common_buttons).in_set(AppSystems::Input).in_set(ControllerRead),
    );
}

/// End-effector velocity (m/s, base frame) for the sticks at swing angle `swing`.
pub fn jog_velocity(input: &OperatorInput, swing: f64) -> [f64; 3] {
    let speed = FINE_SPEED_M_S + (FAST_SPEED_M_S - FINE_SPEED_M_S) * f64::from(input.fast.clamp(0.0, 1.0));
    let (s, c) = swing.sin_cos();
    // A diagonal of the left stick is no faster than straight.
    let horizontal = input.left.clamp_length_max(1.0);
    let (fwd, right, up) = (
        f64::from(horizontal.y),
        f64::from(horizontal.x),
        f64::from(input.right.y),
    );
    // Forward = radial (cos, sin); right = clockwise tangent (sin, −cos).
    [speed * (fwd * c + right * s), speed * (fwd * s - right * c), speed * up]
}

fn teach(
    controller: ControllerFrame,
    machine: Res<MachineRes>,
    path: Res<TaughtPath>,
    fences: Res<ActiveFences>,
    mut state: ResMut<Teach>,
    mut pose: ResMut<MachinePose>,
    mut edit: MessageWriter<PathEdit>,
) {
    let ControllerFrame { mode, input, time } = controller;
    if *mode != ControlMode::Teach {
        if state.started {
            state.started = false;
        }
        return;
    }
    if !state.started {
        // Pick up the arm where it is drawn: no jump.
        let q = start_pose(&machine, &pose, &path);
        *state = Teach {
            q,
            xyz: machine.forward(&q),
            blocked: [false; 3],
            started: true,
        };
        pose.source = PoseSource::Live;
    }
    let dt = time.delta_secs_f64().min(0.25);
    if input.moving() && dt > 0.0 {
        let v = jog_velocity(&input, state.q[0]);
        // Within the fences: slowed near one, stopped at it.
        let step = match fences.fences.as_ref() {
            Some(f) => f.jog(&machine.0, &state.q, v, dt, v_max(&machine)).0,
            None => jog(&machine.kinematics, &state.q, v, dt, v_max(&machine)),
        };
        state.q = step.q;
        state.xyz = step.xyz;
        state.blocked = step.blocked;
        pose.source = PoseSource::Live;
    }
    if pose.source == PoseSource::Live && pose.joints != state.q {
        pose.joints = state.q;
    }
    let n = path.knots.len();
    for p in &input.pressed {
        match p {
            Press::Capture => {
                edit.write(PathEdit::Capture {
                    at: state.xyz,
                    replace: path.selected,
                });
            }
            Press::DeleteLast if n > 0 => {
                // Then nothing is selected, so the next capture appends again.
                edit.write(PathEdit::Delete(n - 1));
                edit.write(PathEdit::Select(None));
            }
            Press::SelectPrevious if n > 0 => {
                edit.write(PathEdit::Select(Some(
                    path.selected.map_or(n - 1, |k| k.saturating_sub(1)),
                )));
            }
            Press::SelectNext if n > 0 => {
                edit.write(PathEdit::Select(Some(path.selected.map_or(0, |k| (k + 1).min(n - 1)))));
            }
            Press::SelectNone => {
                edit.write(PathEdit::Select(None));
            }
            _ => {}
        }
    }
}

/// Start plans and Select plays, in every mode.
fn common_buttons(
    input: Res<OperatorInput>,
    mut plan: MessageWriter<PlanCommand>,
    mut play: MessageWriter<PlaybackCommand>,
) {
    if input.just(Press::Plan) {
        plan.write(PlanCommand::Start);
    }
    if input.just(Press::Play) {
        play.write(PlaybackCommand::Toggle);
    }
}
