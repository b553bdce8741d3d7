//! Drawn over the 3D view: knot indices, the refusal reason at a refused knot, the big
//! time and k for the back of the room, and the mouse hints.

use bevy::prelude::{Camera, GlobalTransform, Query, Vec3};
use bevy_egui::egui::{self, Color32};

use crate::app::controller::ControlMode;
use crate::app::frames::bevy_from_base;
use crate::app::markers::KnotMarker;

use super::{BAD, View, WARN};

/// Knot indices beside the spheres, and the refusal reason at a refused knot.
pub(super) fn knot_labels(
    ctx: &egui::Context,
    cam: &Camera,
    cam_tf: &GlobalTransform,
    knots: &Query<(&KnotMarker, &GlobalTransform)>,
    view: &View,
    clip: egui::Rect,
) {
    let painter = ctx.layer_painter(egui::LayerId::background()).with_clip_rect(clip);
    for (k, tf) in knots {
        let Ok(p) = cam.world_to_viewport(cam_tf, tf.translation() + Vec3::Y * 0.35) else {
            continue;
        };
        let at = egui::pos2(p.x, p.y);
        let bad = view.path.joints.get(k.0).is_some_and(Result::is_err);
        let text = format!("{}", k.0);
        let font = egui::FontId::proportional(17.0);
        let galley = painter.layout_no_wrap(text, font, if bad { BAD } else { Color32::WHITE });
        let rect = egui::Rect::from_center_size(at, galley.size() + egui::vec2(8.0, 2.0));
        painter.rect_filled(rect, 4.0, Color32::from_black_alpha(150));
        painter.galley(rect.min + egui::vec2(4.0, 1.0), galley, Color32::WHITE);
    }
    // The refusal at the knot while the drag that caused it goes on (the path panel keeps the
    // sentence afterwards), wrapped to fit the view and moved inside it at its edges.
    if view.path.is_dragging()
        && let Some(r) = &view.outcome.refusal
        && let Some(p) = r.attempted
        && let Ok(s) = cam.world_to_viewport(cam_tf, bevy_from_base(p))
    {
        let galley = painter.layout(
            r.reason.clone(),
            egui::FontId::proportional(14.0),
            Color32::WHITE,
            320.0f32.min(clip.width() - 24.0).max(80.0),
        );
        let size = galley.size() + egui::vec2(10.0, 6.0);
        let x = (s.x + 14.0).min(clip.right() - size.x - 4.0).max(clip.left() + 4.0);
        let y = (s.y - 10.0).min(clip.bottom() - size.y - 4.0).max(clip.top() + 4.0);
        let rect = egui::Rect::from_min_size(egui::pos2(x, y), size);
        painter.rect_filled(rect, 4.0, Color32::from_rgba_unmultiplied(170, 20, 20, 220));
        painter.galley(rect.min + egui::vec2(5.0, 3.0), galley, Color32::WHITE);
    }
}

/// Big time and k in the 3D view's corner (for the back of the room), and the mouse hints.
pub(super) fn view_overlay(ctx: &egui::Context, view: &View, free: egui::Rect) {
    let painter = ctx.layer_painter(egui::LayerId::background()).with_clip_rect(free);
    let mut y = free.top() + 8.0;
    let mut line = |text: String, size: f32, color: Color32| {
        let g = painter.layout_no_wrap(text, egui::FontId::proportional(size), color);
        let rect = egui::Rect::from_min_size(egui::pos2(free.left() + 8.0, y), g.size() + egui::vec2(10.0, 4.0));
        painter.rect_filled(rect, 4.0, Color32::from_white_alpha(190));
        painter.galley(rect.min + egui::vec2(5.0, 2.0), g, color);
        y = rect.bottom() + 4.0;
    };
    match *view.mode {
        ControlMode::Teach => line(
            "TEACH: sticks jog the grapple, South captures".into(),
            18.0,
            Color32::from_rgb(0, 90, 170),
        ),
        ControlMode::Teleop => {
            line(
                "TELEOP: sticks are the valve levers".into(),
                18.0,
                Color32::from_rgb(150, 0, 120),
            );
            if let Some(g) = view.gauges.reading.as_ref().filter(|g| g.live) {
                let k = g.sample.hydraulics.k;
                line(
                    format!("k = {k:.2}"),
                    22.0,
                    if k < 1.0 - 1e-9 { BAD } else { Color32::DARK_GREEN },
                );
            }
        }
        ControlMode::Mouse => {}
    }
    if let (Some(plan), Some(g)) = (&view.active.plan, view.gauges.reading.as_ref().filter(|g| !g.live)) {
        line(
            format!("t = {:.2} s of {:.2} s", g.t, plan.duration()),
            22.0,
            Color32::BLACK,
        );
        let k = g.sample.hydraulics.k;
        line(
            format!("k = {k:.2}"),
            22.0,
            if k < 1.0 - 1e-9 { BAD } else { Color32::DARK_GREEN },
        );
        if g.what_if {
            line(format!("what-if: {:.0} kg on this timing", g.payload_kg), 16.0, WARN);
        }
        // While a drag re-plans live, the top bar shows the live time instead.
        if view.active.is_stale(&view.path) && !(view.live.enabled && view.path.is_dragging()) {
            line("path edited since this plan: press Plan".into(), 16.0, WARN);
        }
    }
    let hint = match *view.mode {
        ControlMode::Mouse => {
            "drag a knot: move it across · drag the yellow arrow above the selected knot (or Shift+drag): up/down · drag empty space or right-drag: orbit · middle-drag: pan · wheel: zoom · camera keys: J L I K orbit, U O zoom, Home reset"
        }
        _ => {
            "camera: drag empty space or right-drag to orbit · middle-drag: pan · wheel: zoom · J L I K orbit, U O zoom, Home reset"
        }
    };
    let g = painter.layout(
        hint.into(),
        egui::FontId::proportional(12.5),
        Color32::from_gray(30),
        free.width() - 20.0,
    );
    let rect = egui::Rect::from_min_size(
        egui::pos2(free.left() + 8.0, free.bottom() - g.size().y - 10.0),
        g.size() + egui::vec2(8.0, 4.0),
    );
    painter.rect_filled(rect, 3.0, Color32::from_white_alpha(170));
    painter.galley(rect.min + egui::vec2(4.0, 2.0), g, Color32::BLACK);
}
