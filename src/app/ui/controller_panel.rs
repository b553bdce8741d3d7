//! The control-mode panel: mode, gamepads, the bindings of the mode, teach and teleop read-outs.

use bevy_egui::egui::{self, RichText};

use crate::app::controller::{ControlMode, SetMode};
use crate::app::teleop::{ARRIVE_TOLERANCE_M, LeverPattern, Recording, TeleopCommand};
use crate::units::deg;

use super::{BAD, JOINTS, Out, View, WARN, joint_color};

/// Mode, gamepads, the bindings of the mode, and teach or teleop read-outs.
pub(super) fn controller_panel(ui: &mut egui::Ui, view: &View, out: &mut Out) {
    ui.heading("Control");
    ui.horizontal(|ui| {
        for (m, key) in [
            (ControlMode::Mouse, "F1"),
            (ControlMode::Teach, "F2"),
            (ControlMode::Teleop, "F3"),
        ] {
            let text = m.label().split(' ').next().unwrap_or("");
            if ui
                .selectable_label(*view.mode == m, format!("{text} ({key})"))
                .on_hover_text(m.label())
                .clicked()
                && *view.mode != m
            {
                out.mode.write(SetMode(m));
            }
        }
    });
    let pads = &view.input.gamepads;
    if pads.is_empty() {
        ui.label(RichText::new("No gamepad: the keys in brackets do the same.").small());
    } else {
        ui.label(RichText::new(format!("Gamepad: {}", pads.join(", "))).small());
    }
    match *view.mode {
        ControlMode::Mouse => {
            ui.label(
                RichText::new("Drag knots with the mouse; F2 teaches with a gamepad or keys, F3 drives the valves.")
                    .small(),
            );
        }
        ControlMode::Teach => teach_ui(ui, view),
        ControlMode::Teleop => teleop_ui(ui, view, out),
    }
}

/// One binding per row: what it does, gamepad, keyboard.
pub(super) fn bindings_ui(ui: &mut egui::Ui, id: &str, rows: &[(&str, &str, &str)]) {
    egui::Grid::new(id)
        .num_columns(3)
        .spacing([8.0, 2.0])
        .striped(true)
        .show(ui, |ui| {
            for (what, pad, key) in rows {
                ui.label(RichText::new(*what).small());
                ui.label(RichText::new(*pad).small().strong());
                ui.label(RichText::new(*key).small().monospace());
                ui.end_row();
            }
        });
}

pub(super) fn teach_ui(ui: &mut egui::Ui, view: &View) {
    let p = view.teach.xyz;
    ui.label(RichText::new(format!("End-effector x {:.2}  y {:.2}  z {:.2} m", p[0], p[1], p[2])).monospace());
    let q = view.teach.q;
    ui.label(
        RichText::new(format!(
            "swing {:.1}°  boom {:.1}°  stick {:.1}°",
            deg(q[0]),
            deg(q[1]),
            deg(q[2])
        ))
        .monospace(),
    );
    if let Some(s) = view.teach.status(&view.machine) {
        ui.colored_label(WARN, s);
    }
    let target = match view.path.selected {
        Some(k) => format!("Capture re-captures knot {k} (D-pad down or \\: append instead)"),
        None => format!("Capture appends knot {}", view.path.knots.len()),
    };
    ui.label(RichText::new(target).strong());
    bindings_ui(
        ui,
        "teach_bindings",
        &[
            ("jog forward/back, left/right", "left stick", "W A S D"),
            ("jog up/down", "right stick ↕", "↑ ↓"),
            ("fine to fast", "right trigger", "Shift"),
            ("capture knot", "South (A)", "Enter"),
            ("delete last knot", "East (B)", "Backspace"),
            ("select previous/next", "D-pad ◀ ▶", "[ ]"),
            ("select none", "D-pad down", "\\"),
            ("plan / play", "Start / Select", "P / Space"),
            ("teleop", "West (X)", "F3"),
        ],
    );
}

pub(super) fn teleop_ui(ui: &mut egui::Ui, view: &View, out: &mut Out) {
    let tp = &view.teleop;
    ui.horizontal(|ui| {
        ui.label("Levers");
        for p in [LeverPattern::Iso, LeverPattern::Sae] {
            if ui
                .selectable_label(tp.pattern == p, if p == LeverPattern::Iso { "ISO" } else { "SAE" })
                .on_hover_text(p.label())
                .clicked()
                && tp.pattern != p
            {
                out.teleop.write(TeleopCommand::SetPattern(p));
            }
        }
    });
    ui.label(RichText::new(tp.pattern.label()).small());
    // Mouse levers, for a trainer without a gamepad; they add to the sticks.
    let mut levers = tp.panel_levers;
    ui.horizontal(|ui| {
        for (j, l) in levers.iter_mut().enumerate() {
            ui.label(RichText::new(JOINTS[j]).small().color(joint_color(j)));
            ui.add(egui::DragValue::new(l).speed(0.02).range(-1.0..=1.0).fixed_decimals(2));
        }
        if ui.small_button("centre").clicked() {
            levers = [0.0; 3];
        }
    })
    .response
    .on_hover_text(
        "mouse levers, −1 … 1, positive towards larger angles (swing left, boom up, stick out); added to the sticks",
    );
    if levers != tp.panel_levers {
        out.teleop.write(TeleopCommand::SetPanelLevers(levers));
    }
    if let Some(step) = &tp.last {
        ui.label(RichText::new("Joint speed: delivered / lever alone (deg/s)").strong());
        for j in 0..3 {
            let (got, alone) = (step.state.qd[j], step.alone[j]);
            // The lever at neutral, or off it while its valve alone moves nothing (inside the
            // dead band, or an open centre that builds too little pressure to move the load).
            let neutral = step.spools[j] == 0.0;
            let still = !neutral && alone.abs() < 1e-9;
            let share = if neutral || still {
                0.0
            } else {
                (got / alone).clamp(0.0, 1.0)
            };
            ui.horizontal(|ui| {
                ui.label(RichText::new(format!("{:<5}", JOINTS[j])).monospace().color(joint_color(j)));
                let fill = if !neutral && share < 0.999 { BAD } else { joint_color(j) };
                ui.add(egui::ProgressBar::new(share as f32).fill(fill).desired_width(90.0))
                    .on_hover_text("the share of its lever's own speed the joint gets: below full, the pumps or the swing's priority hold it back");
                // The figures beside the bar, not on it, where a short fill would hide them.
                let lever = step.spools[j] * 100.0;
                let held = tp.levers[j] != 0.0 && neutral;
                let text = if let (true, Some(f)) = (held, &tp.fence) {
                    format!("lever {:+.0} %: held at the fence '{f}'", tp.levers[j] * 100.0)
                } else if neutral {
                    "lever neutral".to_string()
                } else if still {
                    format!("lever {lever:+.0} %: moves nothing")
                } else {
                    format!("{:+.1} / {:+.1}, lever {lever:+.0} %", deg(got), deg(alone))
                };
                let label = ui.label(RichText::new(text).small());
                if still {
                    label.on_hover_text(
                        "the valve passes its flow through the open centre: inside the dead band, or too little pressure to move the load",
                    );
                }
            });
        }
    }
    let rec = match &tp.recording {
        Recording::Off => "Record: drive from the first knot to the last, timed".to_string(),
        Recording::Armed { .. } => "Recording armed at knot 0: move a lever to start the clock".to_string(),
        Recording::Running { start_t, .. } => format!(
            "Recording: {:.1} s (stop within {:.0} mm of the last knot)",
            tp.t - start_t,
            ARRIVE_TOLERANCE_M * 1e3
        ),
        Recording::Done {
            operator_s,
            optimum_s: Some(o),
            energy_j,
            fuel_g,
        } => format!(
            "Operator {operator_s:.2} s vs optimum {o:.2} s ({:+.0} %); {:.0} kJ, {fuel_g:.1} g",
            (operator_s / o - 1.0) * 100.0,
            energy_j / 1e3
        ),
        Recording::Done {
            operator_s,
            optimum_s: None,
            energy_j,
            fuel_g,
        } => format!(
            "Operator {operator_s:.2} s, {:.0} kJ, {fuel_g:.1} g (plan this path to compare)",
            energy_j / 1e3
        ),
    };
    ui.horizontal(|ui| {
        let running = matches!(tp.recording, Recording::Armed { .. } | Recording::Running { .. });
        if ui.button(if running { "Stop" } else { "Record" }).clicked() {
            out.teleop.write(TeleopCommand::ToggleRecording);
        }
        ui.label(rec);
    });
    let (swing_y, boom_y) = if tp.pattern == LeverPattern::Iso {
        ("left stick ↔", "right stick ↕")
    } else {
        ("left stick ↔", "left stick ↕")
    };
    let stick_y = if tp.pattern == LeverPattern::Iso {
        "left stick ↕"
    } else {
        "right stick ↕"
    };
    let (kb_boom, kb_stick) = if tp.pattern == LeverPattern::Iso {
        ("↑ ↓", "W S")
    } else {
        ("W S", "↑ ↓")
    };
    bindings_ui(
        ui,
        "teleop_bindings",
        &[
            ("swing left/right", swing_y, "A D"),
            ("boom down/up", boom_y, kb_boom),
            ("stick out/in", stick_y, kb_stick),
            ("record / stop", "North (Y)", "R"),
            ("plan / play", "Start / Select", "P / Space"),
            ("teach", "West (X)", "F2"),
        ],
    );
}
