//! Presentation mode (F11), for a projector: large type in high contrast, the 3D view and two
//! chosen plots, the playback bar; the editing panels are put away until F11 again.

use bevy_egui::egui::{self, Color32, RichText};

use super::playback_bar::playback_bar;
use super::plots::{flow_plot_ui, joint_plot_ui, k_plot_ui, scaling_overlay_ui, shown_samples};
use super::top_bar::top_bar_ui;
use super::{Out, UiState, View};

/// The plots presentation mode can show.
pub(super) const PRESENTABLE: [&str; 4] = [
    "joint velocities (deg/s)",
    "desired flows vs available (L/min)",
    "scaling factors and tip margin",
    "timings: optimal vs constant λ",
];

/// Text sizes and strokes for a projector (on), or the desk's (off).
pub(super) fn presentation_style(ctx: &egui::Context, on: bool) {
    use egui::{FontFamily, FontId, TextStyle};
    let k = if on { 1.6 } else { 1.0 };
    ctx.all_styles_mut(|s| {
        s.text_styles = [
            (TextStyle::Heading, FontId::new(19.0 * k, FontFamily::Proportional)),
            (TextStyle::Body, FontId::new(14.5 * k, FontFamily::Proportional)),
            (TextStyle::Button, FontId::new(14.5 * k, FontFamily::Proportional)),
            (TextStyle::Monospace, FontId::new(13.5 * k, FontFamily::Monospace)),
            (TextStyle::Small, FontId::new(12.0 * k, FontFamily::Proportional)),
        ]
        .into();
        // High contrast: black text, stronger lines.
        s.visuals.override_text_color = on.then_some(Color32::BLACK);
        s.visuals.widgets.noninteractive.fg_stroke.width = if on { 2.0 } else { 1.0 };
    });
}

/// The presentation layout: the status line, the playback bar and two plots under the 3D view.
pub(super) fn presentation_ui(root: &mut egui::Ui, view: &View, out: &mut Out, state: &mut UiState) {
    egui::Panel::top("status").show(root, |ui| {
        ui.horizontal(|ui| {
            top_bar_ui(ui, view, out);
            ui.separator();
            ui.label(RichText::new("F11: leave presentation").small());
        });
    });
    egui::Panel::bottom("playback")
        .resizable(true)
        .default_size(360.0)
        .min_size(300.0)
        .show(root, |ui| {
            playback_bar(ui, view, out);
            ui.separator();
            let samples = shown_samples(view);
            let t = view.playback.t;
            let h = (ui.available_height() - 40.0).max(150.0);
            let w = (ui.available_width() / 2.0 - 24.0).max(200.0);
            ui.horizontal(|ui| {
                for slot in 0..2 {
                    ui.vertical(|ui| {
                        ui.set_width(w);
                        egui::ComboBox::from_id_salt(("present", slot))
                            .selected_text(PRESENTABLE[state.presented[slot]])
                            .show_ui(ui, |ui| {
                                for (i, name) in PRESENTABLE.iter().enumerate() {
                                    ui.selectable_value(&mut state.presented[slot], i, *name);
                                }
                            });
                        match state.presented[slot] {
                            0 => joint_plot_ui(ui, samples, 1, t, h),
                            1 => flow_plot_ui(ui, samples, t, h),
                            2 => k_plot_ui(ui, samples, t, h, view.planner.options.min_tip_margin),
                            _ => scaling_overlay_ui(ui, view, t, h),
                        }
                    });
                }
            });
        });
}
