//! The path panel: presets, file, payload, re-sample, undo/redo and the knot table.

use bevy_egui::egui::{self, RichText};
use hydroplan_core::Preset;

use crate::app::Notices;
use crate::app::knots::{PathEdit, RESAMPLE_RANGE, TaughtPath};
use crate::app::planning::PlanCommand;
use crate::app::playback::PlaybackCommand;
use crate::units::deg;

use super::{BAD, Out, UiState, View, WARN};

pub(super) fn path_panel(ui: &mut egui::Ui, view: &View, out: &mut Out, state: &mut UiState, notices: &mut Notices) {
    let path = &view.path;
    ui.heading("Taught path");
    ui.label(RichText::new(path.name.clone().unwrap_or_else(|| "(unnamed path)".into())).strong());
    egui::ComboBox::from_id_salt("preset")
        .selected_text("Open a preset…")
        .width(300.0)
        .show_ui(ui, |ui| {
            for name in state.presets.clone() {
                if ui.selectable_label(false, &name).clicked() {
                    match Preset::open(&name, view.presets_dir.0.as_deref()) {
                        Ok(pr) => open_preset(view, out, state, notices, name, pr),
                        Err(e) => notices.push(e.to_string()),
                    }
                }
            }
        });
    egui::ComboBox::from_id_salt("demo")
        .selected_text(
            view.active
                .demo
                .clone()
                .unwrap_or_else(|| "Play a demonstration (Sec. 3.2.1)…".into()),
        )
        .width(300.0)
        .show_ui(ui, |ui| {
            for (i, d) in state.demos.iter().enumerate() {
                if ui
                    .selectable_label(view.active.demo.as_deref() == Some(d.as_str()), d)
                    .clicked()
                {
                    out.plan.write(PlanCommand::ShowDemo(i));
                }
            }
        });
    ui.horizontal(|ui| {
        ui.label("Payload");
        let mut kg = path.payload_kg;
        let r = ui.add(
            egui::DragValue::new(&mut kg)
                .speed(10.0)
                .range(0.0..=20_000.0)
                .suffix(" kg"),
        );
        if r.changed() {
            out.edit.write(PathEdit::SetPayload(kg));
        }
    });
    ui.label(RichText::new("Knots: drag a sphere to move it across, drag the arrow above the selected knot to move it up or down (or Shift+drag). Positions in m, angles in deg.").small());
    knot_table_ui(ui, path, out);
    ui.horizontal_wrapped(|ui| {
        let sel = path.selected;
        if ui
            .add_enabled(sel.is_some(), egui::Button::new("Insert after"))
            .clicked()
            && let Some(k) = sel
        {
            out.edit.write(PathEdit::InsertAfter(k));
        }
        if ui.button("Append").clicked() {
            out.edit.write(PathEdit::Append);
        }
        if ui
            .add_enabled(sel.is_some() && path.knots.len() > 2, egui::Button::new("Delete"))
            .clicked()
            && let Some(k) = sel
        {
            out.edit.write(PathEdit::Delete(k));
        }
        if ui.add_enabled(path.can_undo(), egui::Button::new("Undo")).clicked() {
            out.edit.write(PathEdit::Undo);
        }
        if ui.add_enabled(path.can_redo(), egui::Button::new("Redo")).clicked() {
            out.edit.write(PathEdit::Redo);
        }
        if ui
            .add_enabled(sel.is_some(), egui::Button::new("Pose at knot"))
            .clicked()
            && let Some(k) = sel
        {
            out.play.write(PlaybackCommand::PoseAtKnot(k));
        }
    });
    if let Some(k) = path.selected
        && let Some(p) = path.knots.get(k)
    {
        ui.horizontal(|ui| {
            ui.label(format!("Knot {k}"));
            let mut q = *p;
            let mut changed = false;
            let mut released = false;
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                let r = ui.add(
                    egui::DragValue::new(&mut q[i])
                        .speed(0.02)
                        .prefix(format!("{axis} "))
                        .suffix(" m")
                        .max_decimals(2),
                );
                changed |= r.changed();
                released |= r.drag_stopped() || r.lost_focus();
            }
            if changed {
                out.edit.write(PathEdit::Move {
                    knot: k,
                    to: q,
                    drag: true,
                });
            }
            if released {
                out.edit.write(PathEdit::EndDrag);
            }
        });
    }
    if let Some(r) = &view.outcome.refusal {
        ui.colored_label(BAD, format!("Refused: {}", r.reason));
    }
    if let Some(p) = &view.preview.problem {
        ui.colored_label(WARN, format!("Cannot plan yet: {p}"));
    }
    ui.horizontal(|ui| {
        ui.add(
            egui::DragValue::new(&mut state.resample)
                .range(RESAMPLE_RANGE)
                .suffix(" knots"),
        );
        if ui
            .button("Re-sample path")
            .on_hover_text("Equal arc length along the path, ends kept")
            .clicked()
        {
            out.edit.write(PathEdit::Resample(state.resample));
        }
    });
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut state.file).desired_width(190.0));
        if ui.button("Save").clicked() {
            match path.preset().save(std::path::Path::new(&state.file)) {
                Ok(()) => {
                    out.edit.write(PathEdit::Saved);
                    notices.push(format!("saved the path to {}", state.file));
                }
                Err(e) => notices.push(e.to_string()),
            }
        }
        if ui.button("Load").clicked() {
            match Preset::load(std::path::Path::new(&state.file)) {
                Ok(pr) => open_preset(view, out, state, notices, state.file.clone(), pr),
                Err(e) => notices.push(e.to_string()),
            }
        }
    });
}

/// One row per knot: index, position (m), joint angles (deg); click selects.
pub(super) fn knot_table_ui(ui: &mut egui::Ui, path: &TaughtPath, out: &mut Out) {
    egui::ScrollArea::vertical()
        .id_salt("knots")
        .max_height(170.0)
        .show(ui, |ui| {
            egui::Grid::new("knot_grid")
                .striped(true)
                .num_columns(3)
                .show(ui, |ui| {
                    ui.label(RichText::new("#").strong());
                    ui.label(RichText::new("x, y, z (m)").strong());
                    ui.label(RichText::new("swing, boom, stick (deg)").strong());
                    ui.end_row();
                    for (i, p) in path.knots.iter().enumerate() {
                        if ui.selectable_label(path.selected == Some(i), format!("{i}")).clicked() {
                            out.edit.write(PathEdit::Select(Some(i)));
                        }
                        ui.monospace(format!("{:5.2} {:5.2} {:5.2}", p[0], p[1], p[2]));
                        match &path.joints[i] {
                            Ok(q) => ui.monospace(format!("{:6.1} {:5.1} {:6.1}", deg(q[0]), deg(q[1]), deg(q[2]))),
                            Err(e) => ui.colored_label(BAD, "unreachable").on_hover_text(e),
                        };
                        ui.end_row();
                    }
                });
        });
}

/// Opens a preset at once when the path has nothing unsaved; otherwise asks first.
fn open_preset(view: &View, out: &mut Out, state: &mut UiState, notices: &mut Notices, name: String, preset: Preset) {
    if view.path.has_unsaved_edits() {
        state.pending_open = Some((name, preset));
    } else {
        out.edit.write(PathEdit::Load(preset));
        notices.push(format!("opened {name} (Ctrl+Z brings the previous path back)"));
    }
}

/// The question before a preset replaces a path with unsaved edits: open, save first, or keep.
pub(super) fn confirm_open_ui(
    ctx: &egui::Context,
    view: &View,
    out: &mut Out,
    state: &mut UiState,
    notices: &mut Notices,
) {
    let Some((name, _)) = &state.pending_open else { return };
    let mut answer = None;
    egui::Window::new("Replace the taught path?")
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_CENTER, [0.0, 0.0])
        .show(ctx, |ui| {
            ui.label(format!(
                "The taught path has edits that are not saved to a file. Opening {name} replaces it."
            ));
            ui.label(RichText::new("Undo (Ctrl+Z) brings it back afterwards.").small());
            ui.horizontal(|ui| {
                if ui.button(RichText::new("Open it").strong()).clicked() {
                    answer = Some(true);
                }
                if ui.button(format!("Save to {} first, then open", state.file)).clicked() {
                    match view.path.preset().save(std::path::Path::new(&state.file)) {
                        Ok(()) => {
                            notices.push(format!("saved the path to {}", state.file));
                            answer = Some(true);
                        }
                        Err(e) => notices.push(format!("not opened: {e}")),
                    }
                }
                if ui.button("Keep my path").clicked() {
                    answer = Some(false);
                }
            });
        });
    match answer {
        Some(true) => {
            if let Some((_, preset)) = state.pending_open.take() {
                out.edit.write(PathEdit::Load(preset));
            }
        }
        Some(false) => state.pending_open = None,
        None => {}
    }
}
