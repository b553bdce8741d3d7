//! The playback bar: play/pause, the time slider and the speed.

use bevy_egui::egui::{self, RichText};

use crate::app::playback::{PlaybackCommand, SPEED_RANGE};

use super::{Out, View};

pub(super) fn playback_bar(ui: &mut egui::Ui, view: &View, out: &mut Out) {
    let duration = view.active.plan.as_ref().map_or(0.0, |p| p.duration());
    ui.horizontal(|ui| {
        let pb = &view.playback;
        let label = if pb.playing { "Pause" } else { "▶ Play" };
        if ui
            .add_enabled(
                view.active.plan.is_some(),
                egui::Button::new(RichText::new(label).strong()),
            )
            .clicked()
        {
            out.play.write(PlaybackCommand::Toggle);
        }
        let mut t = pb.t;
        ui.spacing_mut().slider_width = (ui.available_width() - 520.0).max(120.0);
        if ui
            .add_enabled(
                duration > 0.0,
                egui::Slider::new(&mut t, 0.0..=duration.max(1e-3)).show_value(false),
            )
            .changed()
        {
            out.play.write(PlaybackCommand::Seek(t));
        }
        ui.label(
            RichText::new(format!("t = {:6.2} / {:.2} s", pb.t, duration))
                .monospace()
                .strong(),
        );
        ui.spacing_mut().slider_width = 120.0;
        let mut speed = pb.speed;
        if ui
            .add(
                egui::Slider::new(&mut speed, SPEED_RANGE)
                    .logarithmic(true)
                    .text("speed ×")
                    .max_decimals(2),
            )
            .changed()
        {
            out.play.write(PlaybackCommand::SetSpeed(speed));
        }
        let mut looping = pb.looping;
        if ui.checkbox(&mut looping, "loop").changed() {
            out.play.write(PlaybackCommand::SetLooping(looping));
        }
    });
}
