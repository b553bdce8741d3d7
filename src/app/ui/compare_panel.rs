//! The comparison panel: compare the active plan with the same path at another payload, with
//! the cross-overs the other way, or with the operator's last run; the other is drawn as a blue
//! ghost in sync with playback and overlaid on the last plot ("comparison").

use bevy_egui::egui::{self, Color32};
use egui_plot::{Line, LineStyle, Plot, PlotPoints};

use crate::app::comparison::{CompareCommand, CompareWith};
use crate::units::deg;

use super::plots::{cursor, key_ui};
use super::{BAD, JOINTS, Out, View, joint_color};

pub(super) fn compare_panel(ui: &mut egui::Ui, view: &View, out: &mut Out) {
    ui.heading("Compare");
    let c = &*view.comparison;
    let other_kg = if view.path.payload_kg > 0.0 { 0.0 } else { 5000.0 };
    ui.horizontal_wrapped(|ui| {
        if ui
            .add_enabled(!c.running, egui::Button::new(format!("{other_kg:.0} kg")))
            .on_hover_text("The same path planned at this payload")
            .clicked()
        {
            out.compare.write(CompareCommand::Start(CompareWith::Payload(other_kg)));
        }
        if ui
            .add_enabled(!c.running, egui::Button::new("cross-overs flipped"))
            .on_hover_text("The same path planned with the cross-over valves the other way round")
            .clicked()
        {
            out.compare.write(CompareCommand::Start(CompareWith::CrossoversFlipped));
        }
        if ui
            .add_enabled(!view.teleop.run.samples.is_empty(), egui::Button::new("operator's run"))
            .on_hover_text("The last recorded teleop run, from its first lever movement")
            .clicked()
        {
            out.compare.write(CompareCommand::Start(CompareWith::OperatorRun));
        }
        if c.other.is_some() && ui.button("clear").clicked() {
            out.compare.write(CompareCommand::Clear);
        }
    });
    if c.running {
        ui.label(format!("planning {}…", c.label));
    } else if let Some(e) = &c.error {
        ui.colored_label(BAD, format!("{}: {e}", c.label));
    } else if let (Some(o), Some(p)) = (&c.other, &view.active.plan) {
        ui.label(format!(
            "shown {:.2} s · {} {:.2} s (blue ghost; plot: comparison)",
            p.duration(),
            c.label,
            o.duration()
        ));
    }
}

/// Joint angles of the active plan (solid) and the comparison (dashed), in sync from their starts.
pub(super) fn comparison_overlay_ui(ui: &mut egui::Ui, view: &View, t: f64, height: f32) {
    let c = &*view.comparison;
    let shown = "shown".to_string();
    let other = if c.label.is_empty() {
        "none yet".to_string()
    } else {
        c.label.clone()
    };
    let used = key_ui(
        ui,
        &[
            (JOINTS[0], joint_color(0), false),
            (JOINTS[1], joint_color(1), false),
            (JOINTS[2], joint_color(2), false),
            (shown.as_str(), Color32::DARK_GRAY, false),
            (other.as_str(), Color32::DARK_GRAY, true),
        ],
    );
    Plot::new("comparison")
        .height((height - used).max(80.0))
        .x_axis_label("t (s)")
        .y_axis_label("deg")
        .allow_scroll(false)
        .show(ui, |pu| {
            if let Some(p) = &view.active.plan {
                for j in 0..3 {
                    let pts: Vec<[f64; 2]> = p.samples().iter().map(|s| [s.t, deg(s.state.pos[j])]).collect();
                    pu.line(Line::new(JOINTS[j], PlotPoints::from(pts)).color(joint_color(j)));
                }
            }
            if let Some(o) = &c.other {
                let series = o.joint_series();
                for j in 0..3 {
                    let pts: Vec<[f64; 2]> = series.iter().map(|(t, q)| [*t, deg(q[j])]).collect();
                    pu.line(
                        Line::new(format!("{} ({})", JOINTS[j], c.label), PlotPoints::from(pts))
                            .color(joint_color(j))
                            .style(LineStyle::dashed_loose()),
                    );
                }
            }
            pu.vline(cursor(t));
        });
}
