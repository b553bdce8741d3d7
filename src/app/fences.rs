//! Virtual fences in teach and teleop: the core's [`Fences`] of the taught path's cell (the
//! preset's `[fences]` and the cell's obstacles grown by the clearance margin), rebuilt when the
//! cell changes, and the nearest fence to the drawn pose for the gauge. Teach jogs and teleop
//! levers go through them, so the arm slows near a fence and stops at it.

use std::sync::Arc;

use bevy::prelude::*;
use hydroplan_core::Scene;
use hydroplan_core::fences::{FenceDistance, Fences};

use super::knots::TaughtPath;
use super::planning::Planner;
use super::playback::MachinePose;
use super::{AppSystems, MachineRes};

/// The fences of the taught path's cell and the drawn pose's distance to the nearest.
#[derive(Resource, Default)]
pub struct ActiveFences {
    /// The fences (none where the cell's fences do not build: the reason is in `error`).
    pub fences: Option<Arc<Fences>>,
    /// Why the fences could not be built.
    pub error: Option<String>,
    /// The nearest fence to the drawn pose and its distance (m; negative past it).
    pub nearest: Option<FenceDistance>,
    /// The cell and margin they were built for.
    built_for: Option<(Scene, f64)>,
}

pub(super) fn plugin(app: &mut App) {
    app.init_resource::<ActiveFences>()
        .add_systems(Update, rebuild.in_set(AppSystems::Edit))
        .add_systems(Update, nearest.in_set(AppSystems::Gauges));
}

fn rebuild(mut active: ResMut<ActiveFences>, path: Res<TaughtPath>, planner: Res<Planner>, machine: Res<MachineRes>) {
    let margin = planner.options.clearance_margin_m;
    if active
        .built_for
        .as_ref()
        .is_some_and(|(s, m)| *s == path.scene && *m == margin)
    {
        return;
    }
    match Fences::with_cell(&machine.0, &path.scene, margin) {
        Ok(f) => {
            active.fences = Some(Arc::new(f));
            active.error = None;
        }
        Err(e) => {
            active.fences = None;
            active.error = Some(e.to_string());
        }
    }
    active.built_for = Some((path.scene.clone(), margin));
}

fn nearest(mut active: ResMut<ActiveFences>, pose: Res<MachinePose>, machine: Res<MachineRes>) {
    let near = active.fences.as_ref().and_then(|f| f.nearest(&machine.0, &pose.joints));
    if active.nearest != near {
        active.nearest = near;
    }
}

/// Draws the fences in the 3D view: the ceiling and the virtual floor as a square of lines
/// around the machine, each keep-out as a wire box (red, translucent).
pub(super) fn draw_plugin(app: &mut App) {
    app.add_systems(Update, draw_fences.in_set(AppSystems::Draw));
}

/// Half the side of the square drawn for a ceiling or floor (m): the arm's reach and more.
const PLANE_HALF_SIDE_M: f64 = 12.0;
/// Lines per side of that square.
const PLANE_LINES: usize = 9;

fn draw_fences(mut gizmos: Gizmos, path: Res<TaughtPath>) {
    use super::frames::{bevy_from_base, bevy_from_base_rotation};
    let color = Color::srgba(0.9, 0.15, 0.1, 0.45);
    let f = &path.scene.fences;
    for z in [f.ceiling_z_m, f.floor_z_m].into_iter().flatten() {
        let h = PLANE_HALF_SIDE_M;
        for i in 0..PLANE_LINES {
            let u = -h + 2.0 * h * i as f64 / (PLANE_LINES - 1) as f64;
            gizmos.line(bevy_from_base([u, -h, z]), bevy_from_base([u, h, z]), color);
            gizmos.line(bevy_from_base([-h, u, z]), bevy_from_base([h, u, z]), color);
        }
    }
    for k in &f.keep_out {
        let b = &k.cuboid;
        let rotation = bevy_from_base_rotation() * Quat::from_rotation_z(b.yaw_deg.to_radians() as f32);
        let size = Vec3::new(b.size_m[0] as f32, b.size_m[1] as f32, b.size_m[2] as f32);
        gizmos.cube(
            Transform::from_translation(bevy_from_base(b.center_m))
                .with_rotation(rotation)
                .with_scale(size),
            color,
        );
    }
}
