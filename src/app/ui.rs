//! The panels (bevy_egui) and plots (egui_plot). They only draw the logic's values and turn
//! clicks into the same messages the tests send; drawing functions take `&mut egui::Ui` and end
//! in `_ui`. Left: path and planning. Right: gauges and what-if. Bottom: playback and plots.
//! The 3D camera's viewport is whatever the panels leave free.

use std::path::PathBuf;

use bevy::camera::{CameraOutputMode, Viewport};
use bevy::camera::visibility::RenderLayers;
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy::render::render_resource::BlendState;
use bevy::window::PrimaryWindow;
use bevy_egui::{EguiContexts, EguiGlobalSettings, EguiPlugin, EguiPrimaryContextPass, PrimaryEguiContext, egui};
use egui::{Color32, RichText};
use egui_plot::{HLine, Legend, Line, LineStyle, Plot, PlotPoints, Points, VLine};
use hydroplan_core::{LambdaMethod, Plan, PlanOptions, Preset, Sample, Trajectory, export};

use super::camera::OrbitCamera;
use super::controller::{ControlMode, OperatorInput, SetMode};
use super::teach::Teach;
use super::teleop::{ARRIVE_TOLERANCE_M, LeverPattern, Recording, Teleop, TeleopCommand};
use super::gauges::{GaugeReading, Gauges};
use super::knots::{EditOutcome, PathEdit, PathPreview, RESAMPLE_RANGE, TaughtPath};
use super::planning::{ActivePlan, PlanCommand, PlanStatus, Planner, WhatIf};
use super::playback::{PlaybackCommand, Playback, SPEED_RANGE};
use super::scene::{KnotMarker, bevy_from_base};
use super::units::{deg, lpm, mpa};
use super::{JOINT_COLORS, MachineRes, Notices, presets_dir};

const JOINTS: [&str; 3] = ["swing", "boom", "stick"];
const AVAILABLE: Color32 = Color32::from_rgb(20, 20, 20);
const BAD: Color32 = Color32::from_rgb(220, 40, 40);
const WARN: Color32 = Color32::from_rgb(230, 140, 0);

fn joint_color(j: usize) -> Color32 {
    let [r, g, b] = JOINT_COLORS[j];
    Color32::from_rgb(r, g, b)
}

/// The panels' own edit buffers.
#[derive(Resource, Debug)]
struct UiState {
    presets: Vec<PathBuf>,
    file: String,
    export: String,
    what_if_on: bool,
    what_if_kg: f64,
    resample: usize,
    quantity: usize,
    overlay: usize,
    styled: bool,
}

impl Default for UiState {
    fn default() -> Self {
        let mut presets: Vec<PathBuf> = std::fs::read_dir(presets_dir())
            .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "toml")).collect())
            .unwrap_or_default();
        presets.sort();
        let home = std::env::var_os("HOME").map(PathBuf::from).unwrap_or_else(std::env::temp_dir);
        Self {
            presets,
            file: home.join("hydroplan_path.toml").display().to_string(),
            export: home.join("hydroplan_plan").display().to_string(),
            what_if_on: false,
            what_if_kg: 5000.0,
            resample: 8,
            quantity: 1,
            overlay: 0,
            styled: false,
        }
    }
}

/// Everything the panels read.
#[derive(SystemParam)]
struct View<'w> {
    machine: Res<'w, MachineRes>,
    path: Res<'w, TaughtPath>,
    outcome: Res<'w, EditOutcome>,
    preview: Res<'w, PathPreview>,
    planner: Res<'w, Planner>,
    active: Res<'w, ActivePlan>,
    what_if: Res<'w, WhatIf>,
    playback: Res<'w, Playback>,
    gauges: Res<'w, Gauges>,
    mode: Res<'w, ControlMode>,
    input: Res<'w, OperatorInput>,
    teach: Res<'w, Teach>,
    teleop: Res<'w, Teleop>,
}

/// Everything the panels send.
#[derive(SystemParam)]
struct Out<'w> {
    edit: MessageWriter<'w, PathEdit>,
    plan: MessageWriter<'w, PlanCommand>,
    play: MessageWriter<'w, PlaybackCommand>,
    mode: MessageWriter<'w, SetMode>,
    teleop: MessageWriter<'w, TeleopCommand>,
}

pub(super) fn plugin(app: &mut App) {
    app.add_plugins(EguiPlugin::default()).init_resource::<UiState>().add_systems(Startup, setup_ui).add_systems(EguiPrimaryContextPass, panels);
}

/// egui gets its own camera on top, so the 3D camera's viewport can be the free area.
fn setup_ui(mut commands: Commands, mut settings: ResMut<EguiGlobalSettings>) {
    settings.auto_create_primary_context = false;
    commands.spawn((
        PrimaryEguiContext,
        Camera2d,
        RenderLayers::none(),
        Camera {
            order: 1,
            output_mode: CameraOutputMode::Write { blend_state: Some(BlendState::ALPHA_BLENDING), clear_color: ClearColorConfig::None },
            clear_color: ClearColorConfig::Custom(Color::NONE),
            ..default()
        },
    ));
}

/// Light theme and larger type, readable on a projector.
fn style(ctx: &egui::Context) {
    use egui::{FontFamily, FontId, TextStyle};
    ctx.set_theme(egui::Theme::Light);
    ctx.all_styles_mut(|s| {
        s.text_styles = [
            (TextStyle::Heading, FontId::new(19.0, FontFamily::Proportional)),
            (TextStyle::Body, FontId::new(14.5, FontFamily::Proportional)),
            (TextStyle::Button, FontId::new(14.5, FontFamily::Proportional)),
            (TextStyle::Monospace, FontId::new(13.5, FontFamily::Monospace)),
            (TextStyle::Small, FontId::new(12.0, FontFamily::Proportional)),
        ]
        .into();
        s.spacing.item_spacing = egui::vec2(6.0, 4.0);
    });
}

#[allow(clippy::too_many_arguments, reason = "the panels read the whole app")]
fn panels(
    mut contexts: EguiContexts,
    view: View,
    mut out: Out,
    mut state: ResMut<UiState>,
    mut notices: ResMut<Notices>,
    mut camera: Query<(&mut Camera, &GlobalTransform), With<OrbitCamera>>,
    knots: Query<(&KnotMarker, &GlobalTransform)>,
    window: Query<&Window, With<PrimaryWindow>>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    if !state.styled {
        style(&ctx);
        state.styled = true;
    }
    let mut root = egui::Ui::new(ctx.clone(), "root".into(), egui::UiBuilder::new().layer_id(egui::LayerId::background()).max_rect(ctx.viewport_rect()));
    egui::Panel::bottom("playback").resizable(true).default_size(300.0).min_size(260.0).show(&mut root, |ui| {
        playback_bar(ui, &view, &mut out);
        ui.separator();
        plots_ui(ui, &view, &mut state);
    });
    egui::Panel::left("path").resizable(true).default_size(330.0).show(&mut root, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| {
            controller_panel(ui, &view, &mut out);
            ui.separator();
            path_panel(ui, &view, &mut out, &mut state, &mut notices);
            ui.separator();
            planning_panel(ui, &view, &mut out, &mut state, &mut notices);
        });
    });
    egui::Panel::right("gauges").resizable(true).default_size(350.0).show(&mut root, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| {
            gauges_panel(ui, &view, &mut out, &mut state);
            ui.separator();
            for n in notices.items.iter().rev().take(3) {
                ui.label(RichText::new(n).small());
            }
        });
    });
    let free = root.available_rect_before_wrap();
    // The 3D view fills what the panels leave.
    if let (Ok((mut cam, cam_tf)), Ok(win)) = (camera.single_mut(), window.single()) {
        let scale = win.scale_factor() * ctx.zoom_factor();
        let pos = UVec2::new((free.min.x * scale) as u32, (free.min.y * scale) as u32);
        let size = UVec2::new((free.width() * scale).max(1.0) as u32, (free.height() * scale).max(1.0) as u32);
        let size = size.min(UVec2::new(win.physical_width(), win.physical_height()).saturating_sub(pos)).max(UVec2::ONE);
        if cam.viewport.as_ref().is_none_or(|v| v.physical_position != pos || v.physical_size != size) {
            cam.viewport = Some(Viewport { physical_position: pos, physical_size: size, ..default() });
        }
        knot_labels(&ctx, &cam, cam_tf, &knots, &view, free);
    }
    view_overlay(&ctx, &view, free);
    Ok(())
}

/// Knot indices beside the spheres, and the refusal reason at a refused knot.
fn knot_labels(ctx: &egui::Context, cam: &Camera, cam_tf: &GlobalTransform, knots: &Query<(&KnotMarker, &GlobalTransform)>, view: &View, clip: egui::Rect) {
    let painter = ctx.layer_painter(egui::LayerId::background()).with_clip_rect(clip);
    for (k, tf) in knots {
        let Ok(p) = cam.world_to_viewport(cam_tf, tf.translation() + Vec3::Y * 0.35) else { continue };
        let at = egui::pos2(p.x, p.y);
        let bad = view.path.joints.get(k.0).is_some_and(Result::is_err);
        let text = format!("{}", k.0);
        let font = egui::FontId::proportional(17.0);
        let galley = painter.layout_no_wrap(text, font, if bad { BAD } else { Color32::WHITE });
        let rect = egui::Rect::from_center_size(at, galley.size() + egui::vec2(8.0, 2.0));
        painter.rect_filled(rect, 4.0, Color32::from_black_alpha(150));
        painter.galley(rect.min + egui::vec2(4.0, 1.0), galley, Color32::WHITE);
    }
    if let Some(r) = &view.outcome.refusal
        && let Some(p) = r.attempted
        && let Ok(s) = cam.world_to_viewport(cam_tf, bevy_from_base(p))
    {
        let galley = painter.layout(r.reason.clone(), egui::FontId::proportional(14.0), Color32::WHITE, 320.0);
        let rect = egui::Rect::from_min_size(egui::pos2(s.x + 14.0, s.y - 10.0), galley.size() + egui::vec2(10.0, 6.0));
        painter.rect_filled(rect, 4.0, Color32::from_rgba_unmultiplied(170, 20, 20, 220));
        painter.galley(rect.min + egui::vec2(5.0, 3.0), galley, Color32::WHITE);
    }
}

/// Big time and k in the 3D view's corner (for the back of the room), and the mouse hints.
fn view_overlay(ctx: &egui::Context, view: &View, free: egui::Rect) {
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
        ControlMode::Teach => line("TEACH: sticks jog the grapple, South captures".into(), 18.0, Color32::from_rgb(0, 90, 170)),
        ControlMode::Teleop => {
            line("TELEOP: sticks are the valve levers".into(), 18.0, Color32::from_rgb(150, 0, 120));
            if let Some(g) = view.gauges.reading.as_ref().filter(|g| g.live) {
                let k = g.sample.hydraulics.k;
                line(format!("k = {k:.2}"), 22.0, if k < 1.0 - 1e-9 { BAD } else { Color32::DARK_GREEN });
            }
        }
        ControlMode::Mouse => {}
    }
    if let (Some(plan), Some(g)) = (&view.active.plan, view.gauges.reading.as_ref().filter(|g| !g.live)) {
        line(format!("t = {:.2} s of {:.2} s", g.t, plan.duration()), 22.0, Color32::BLACK);
        let k = g.sample.hydraulics.k;
        line(format!("k = {k:.2}"), 22.0, if k < 1.0 - 1e-9 { BAD } else { Color32::DARK_GREEN });
        if g.what_if {
            line(format!("what-if: {:.0} kg on this timing", g.payload_kg), 16.0, WARN);
        }
        if view.active.is_stale(&view.path) {
            line("path edited since this plan: press Plan".into(), 16.0, WARN);
        }
    }
    let hint = "drag a knot: move it · Shift+drag: up/down · drag empty space or right-drag: orbit · middle-drag: pan · wheel: zoom · Home: reset view";
    let g = painter.layout(hint.into(), egui::FontId::proportional(12.5), Color32::from_gray(30), free.width() - 20.0);
    let rect = egui::Rect::from_min_size(egui::pos2(free.left() + 8.0, free.bottom() - g.size().y - 10.0), g.size() + egui::vec2(8.0, 4.0));
    painter.rect_filled(rect, 3.0, Color32::from_white_alpha(170));
    painter.galley(rect.min + egui::vec2(4.0, 2.0), g, Color32::BLACK);
}

/// Mode, gamepads, the bindings of the mode, and teach or teleop read-outs.
fn controller_panel(ui: &mut egui::Ui, view: &View, out: &mut Out) {
    ui.heading("Control");
    ui.horizontal(|ui| {
        for (m, key) in [(ControlMode::Mouse, "F1"), (ControlMode::Teach, "F2"), (ControlMode::Teleop, "F3")] {
            let text = m.label().split(' ').next().unwrap_or("");
            if ui.selectable_label(*view.mode == m, format!("{text} ({key})")).on_hover_text(m.label()).clicked() && *view.mode != m {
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
            ui.label(RichText::new("Drag knots with the mouse; F2 teaches with a gamepad or keys, F3 drives the valves.").small());
        }
        ControlMode::Teach => teach_ui(ui, view),
        ControlMode::Teleop => teleop_ui(ui, view, out),
    }
}

/// One binding per row: what it does, gamepad, keyboard.
fn bindings_ui(ui: &mut egui::Ui, id: &str, rows: &[(&str, &str, &str)]) {
    egui::Grid::new(id).num_columns(3).spacing([8.0, 2.0]).striped(true).show(ui, |ui| {
        for (what, pad, key) in rows {
            ui.label(RichText::new(*what).small());
            ui.label(RichText::new(*pad).small().strong());
            ui.label(RichText::new(*key).small().monospace());
            ui.end_row();
        }
    });
}

fn teach_ui(ui: &mut egui::Ui, view: &View) {
    let p = view.teach.xyz;
    ui.label(RichText::new(format!("End-effector x {:.2}  y {:.2}  z {:.2} m", p[0], p[1], p[2])).monospace());
    let q = view.teach.q;
    ui.label(RichText::new(format!("swing {:.1}°  boom {:.1}°  stick {:.1}°", deg(q[0]), deg(q[1]), deg(q[2]))).monospace());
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

fn teleop_ui(ui: &mut egui::Ui, view: &View, out: &mut Out) {
    let tp = &view.teleop;
    ui.horizontal(|ui| {
        ui.label("Levers");
        for p in [LeverPattern::Iso, LeverPattern::Sae] {
            if ui.selectable_label(tp.pattern == p, if p == LeverPattern::Iso { "ISO" } else { "SAE" }).on_hover_text(p.label()).clicked() && tp.pattern != p {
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
    .on_hover_text("mouse levers, −1 … 1, positive towards larger angles (swing left, boom up, stick out); added to the sticks");
    if levers != tp.panel_levers {
        out.teleop.write(TeleopCommand::SetPanelLevers(levers));
    }
    if let Some(step) = &tp.last {
        ui.label(RichText::new("Joint speed: delivered / lever alone (deg/s)").strong());
        for j in 0..3 {
            let (got, alone) = (step.state.qd[j], step.alone[j]);
            let neutral = alone.abs() < 1e-9;
            let share = if neutral { 0.0 } else { (got / alone).clamp(0.0, 1.0) };
            ui.horizontal(|ui| {
                ui.label(RichText::new(format!("{:<5}", JOINTS[j])).monospace().color(joint_color(j)));
                let text = if neutral {
                    "lever neutral".to_string()
                } else {
                    format!("{:+.1} / {:+.1}  lever {:+.0} %", deg(got), deg(alone), step.spools[j] * 100.0)
                };
                let bar = egui::ProgressBar::new(share as f32).fill(if !neutral && share < 0.999 { BAD } else { joint_color(j) }).text(text).desired_width(240.0);
                ui.add(bar).on_hover_text("the bar is the share of its lever's own speed the joint gets: below full, the pumps or the swing's priority hold it back");
            });
        }
    }
    let rec = match &tp.recording {
        Recording::Off => "Record: drive from the first knot to the last, timed".to_string(),
        Recording::Armed { .. } => "Recording armed at knot 0: move a lever to start the clock".to_string(),
        Recording::Running { start_t, .. } => format!("Recording: {:.1} s (stop within {:.0} mm of the last knot)", tp.t - start_t, ARRIVE_TOLERANCE_M * 1e3),
        Recording::Done { operator_s, optimum_s: Some(o) } => format!("Operator {operator_s:.2} s vs optimum {o:.2} s ({:+.0} %)", (operator_s / o - 1.0) * 100.0),
        Recording::Done { operator_s, optimum_s: None } => format!("Operator {operator_s:.2} s (plan this path to compare)"),
    };
    ui.horizontal(|ui| {
        let running = matches!(tp.recording, Recording::Armed { .. } | Recording::Running { .. });
        if ui.button(if running { "Stop" } else { "Record" }).clicked() {
            out.teleop.write(TeleopCommand::ToggleRecording);
        }
        ui.label(rec);
    });
    let (swing_y, boom_y) = if tp.pattern == LeverPattern::Iso { ("left stick ↔", "right stick ↕") } else { ("left stick ↔", "left stick ↕") };
    let stick_y = if tp.pattern == LeverPattern::Iso { "left stick ↕" } else { "right stick ↕" };
    let (kb_boom, kb_stick) = if tp.pattern == LeverPattern::Iso { ("↑ ↓", "W S") } else { ("W S", "↑ ↓") };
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

fn path_panel(ui: &mut egui::Ui, view: &View, out: &mut Out, state: &mut UiState, notices: &mut Notices) {
    let path = &view.path;
    ui.heading("Taught path");
    ui.label(RichText::new(path.name.clone().unwrap_or_else(|| "(unnamed path)".into())).strong());
    egui::ComboBox::from_id_salt("preset").selected_text("Open a preset…").width(300.0).show_ui(ui, |ui| {
        for p in &state.presets {
            let name = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            if ui.selectable_label(false, name).clicked() {
                match Preset::load(p) {
                    Ok(pr) => {
                        out.edit.write(PathEdit::Load(pr));
                    }
                    Err(e) => notices.push(e.to_string()),
                }
            }
        }
    });
    ui.horizontal(|ui| {
        ui.label("Payload");
        let mut kg = path.payload_kg;
        let r = ui.add(egui::DragValue::new(&mut kg).speed(10.0).range(0.0..=20_000.0).suffix(" kg"));
        if r.changed() {
            out.edit.write(PathEdit::SetPayload(kg));
        }
    });
    ui.label(RichText::new("Knots: drag a sphere (Shift: up/down). Positions in m, angles in deg.").small());
    knot_table_ui(ui, path, out);
    ui.horizontal_wrapped(|ui| {
        let sel = path.selected;
        if ui.add_enabled(sel.is_some(), egui::Button::new("Insert after")).clicked()
            && let Some(k) = sel
        {
            out.edit.write(PathEdit::InsertAfter(k));
        }
        if ui.button("Append").clicked() {
            out.edit.write(PathEdit::Append);
        }
        if ui.add_enabled(sel.is_some() && path.knots.len() > 2, egui::Button::new("Delete")).clicked()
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
        if ui.add_enabled(sel.is_some(), egui::Button::new("Pose at knot")).clicked()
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
                let r = ui.add(egui::DragValue::new(&mut q[i]).speed(0.02).prefix(format!("{axis} ")).suffix(" m").max_decimals(2));
                changed |= r.changed();
                released |= r.drag_stopped() || r.lost_focus();
            }
            if changed {
                out.edit.write(PathEdit::Move { knot: k, to: q, drag: true });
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
        ui.add(egui::DragValue::new(&mut state.resample).range(RESAMPLE_RANGE).suffix(" knots"));
        if ui.button("Re-sample path").on_hover_text("Equal arc length along the path, ends kept").clicked() {
            out.edit.write(PathEdit::Resample(state.resample));
        }
    });
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut state.file).desired_width(190.0));
        if ui.button("Save").clicked() {
            match path.preset().save(std::path::Path::new(&state.file)) {
                Ok(()) => notices.push(format!("saved the path to {}", state.file)),
                Err(e) => notices.push(e.to_string()),
            }
        }
        if ui.button("Load").clicked() {
            match Preset::load(std::path::Path::new(&state.file)) {
                Ok(pr) => {
                    out.edit.write(PathEdit::Load(pr));
                }
                Err(e) => notices.push(e.to_string()),
            }
        }
    });
}

/// One row per knot: index, position (m), joint angles (deg); click selects.
fn knot_table_ui(ui: &mut egui::Ui, path: &TaughtPath, out: &mut Out) {
    egui::ScrollArea::vertical().id_salt("knots").max_height(170.0).show(ui, |ui| {
        egui::Grid::new("knot_grid").striped(true).num_columns(3).show(ui, |ui| {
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

fn planning_panel(ui: &mut egui::Ui, view: &View, out: &mut Out, state: &mut UiState, notices: &mut Notices) {
    ui.heading("Planning");
    let mut o = view.planner.options;
    egui::CollapsingHeader::new("Optimizer options").default_open(false).show(ui, |ui| {
        options_ui(ui, &mut o);
    });
    if o != view.planner.options {
        out.plan.write(PlanCommand::SetOptions(o));
    }
    ui.horizontal(|ui| {
        let running = view.planner.is_running();
        if ui.add_enabled(!running, egui::Button::new(RichText::new("▶ Plan").strong())).clicked() {
            out.plan.write(PlanCommand::Start);
        }
        if ui.add_enabled(running, egui::Button::new("Cancel")).clicked() {
            out.plan.write(PlanCommand::Cancel);
        }
    });
    match &view.planner.status {
        PlanStatus::Idle => ui.label("Not planned yet."),
        PlanStatus::Running { .. } => {
            let last = view.planner.progress.last();
            let text = last.map_or("starting…".to_string(), |e| format!("run {} · {} evaluations · best {:.2} s", e.run, e.evaluations, e.best_time_s));
            ui.add(egui::ProgressBar::new(view.planner.fraction()).text(text))
        }
        PlanStatus::Finished { planning_ms } => ui.label(format!("Planned in {:.1} s.", planning_ms / 1000.0)),
        PlanStatus::Failed(e) => ui.colored_label(BAD, e),
        PlanStatus::Cancelled(why) => ui.colored_label(WARN, format!("Cancelled: {why}")),
    };
    if let Some(plan) = &view.active.plan {
        let stale = if view.active.is_stale(&view.path) { " (path edited since: press Plan)" } else { "" };
        ui.label(RichText::new(format!("Motion time {:.2} s, start V0 {:.2} s, λ(V0') {:.2}{stale}", plan.duration(), plan.start_time_s, plan.lambda_v0)).strong());
    }
    let points: Vec<(usize, usize, f64)> = if view.planner.is_running() || view.active.plan.is_none() {
        view.planner.progress.iter().map(|e| (e.run, e.evaluations, e.best_time_s)).collect()
    } else {
        view.active.plan.as_ref().map(|p| p.history.iter().map(|h| (h.run, h.evaluation, h.best_time_s)).collect()).unwrap_or_default()
    };
    convergence_plot_ui(ui, &points);
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut state.export).desired_width(170.0));
        let plan = view.active.plan.clone();
        if ui.add_enabled(plan.is_some(), egui::Button::new("CSV")).on_hover_text("Writes <name>.csv").clicked()
            && let Some(p) = &plan
        {
            notices.push(export_csv(p, &state.export));
        }
        if ui.add_enabled(plan.is_some(), egui::Button::new("JSON")).on_hover_text("Writes <name>.json").clicked()
            && let Some(p) = &plan
        {
            notices.push(export_json(p, &state.export));
        }
    });
}

fn export_csv(plan: &Plan, stem: &str) -> String {
    let path = PathBuf::from(format!("{stem}.csv"));
    let r = std::fs::File::create(&path).and_then(|f| export::write_csv(plan, std::io::BufWriter::new(f)));
    match r {
        Ok(()) => format!("exported {}", path.display()),
        Err(e) => format!("could not export {}: {e}", path.display()),
    }
}

fn export_json(plan: &Plan, stem: &str) -> String {
    let path = PathBuf::from(format!("{stem}.json"));
    match std::fs::write(&path, format!("{:#}", export::to_json(plan))) {
        Ok(()) => format!("exported {}", path.display()),
        Err(e) => format!("could not export {}: {e}", path.display()),
    }
}

/// μ, ε1, ε2, runs, evaluation cap, feasible solution converter.
fn options_ui(ui: &mut egui::Ui, o: &mut PlanOptions) {
    egui::Grid::new("options").num_columns(2).show(ui, |ui| {
        ui.label("μ (eq. 3.47)");
        ui.add(egui::DragValue::new(&mut o.mu).speed(0.005).range(0.001..=1.0));
        ui.end_row();
        ui.label("ε1 (s)");
        ui.add(egui::DragValue::new(&mut o.eps1).speed(1e-5).range(1e-8..=1.0).custom_formatter(|v, _| format!("{v:.0e}")));
        ui.end_row();
        ui.label("ε2 (s)");
        ui.add(egui::DragValue::new(&mut o.eps2).speed(1e-5).range(1e-8..=1.0).custom_formatter(|v, _| format!("{v:.0e}")));
        ui.end_row();
        ui.label("Runs (1 + restarts)");
        ui.add(egui::DragValue::new(&mut o.runs).range(1..=10));
        ui.end_row();
        ui.label("Evaluations per run");
        ui.add(egui::DragValue::new(&mut o.max_evaluations).speed(50).range(10..=100_000));
        ui.end_row();
        ui.label("λ");
        ui.horizontal(|ui| {
            ui.radio_value(&mut o.lambda, LambdaMethod::Exact, "exact");
            ui.radio_value(&mut o.lambda, LambdaMethod::OneShot, "one-shot 1/min k");
        });
        ui.end_row();
    });
}

/// Best motion time against evaluations, one line per simplex run (Figs. 4.2, 4.6).
fn convergence_plot_ui(ui: &mut egui::Ui, points: &[(usize, usize, f64)]) {
    let runs = points.iter().map(|p| p.0).max().unwrap_or(0);
    Plot::new("convergence")
        .height(140.0)
        .legend(legend())
        .x_axis_label("evaluations")
        .y_axis_label("best motion time (s)")
        .allow_scroll(false)
        .show(ui, |pu| {
            for run in 1..=runs {
                let pts: Vec<[f64; 2]> = points.iter().filter(|p| p.0 == run).map(|p| [p.1 as f64, p.2]).collect();
                let c = if run % 2 == 1 { Color32::from_rgb(40, 90, 200) } else { Color32::from_rgb(200, 60, 40) };
                pu.line(Line::new(format!("run {run}"), PlotPoints::from(pts)).color(c).width(2.0));
            }
        });
}

fn playback_bar(ui: &mut egui::Ui, view: &View, out: &mut Out) {
    let duration = view.active.plan.as_ref().map_or(0.0, |p| p.duration());
    ui.horizontal(|ui| {
        let pb = &view.playback;
        let label = if pb.playing { "Pause" } else { "▶ Play" };
        if ui.add_enabled(view.active.plan.is_some(), egui::Button::new(RichText::new(label).strong())).clicked() {
            out.play.write(PlaybackCommand::Toggle);
        }
        let mut t = pb.t;
        ui.spacing_mut().slider_width = (ui.available_width() - 520.0).max(120.0);
        if ui.add_enabled(duration > 0.0, egui::Slider::new(&mut t, 0.0..=duration.max(1e-3)).show_value(false)).changed() {
            out.play.write(PlaybackCommand::Seek(t));
        }
        ui.label(RichText::new(format!("t = {:6.2} / {:.2} s", pb.t, duration)).monospace().strong());
        ui.spacing_mut().slider_width = 120.0;
        let mut speed = pb.speed;
        if ui.add(egui::Slider::new(&mut speed, SPEED_RANGE).logarithmic(true).text("speed ×").max_decimals(2)).changed() {
            out.play.write(PlaybackCommand::SetSpeed(speed));
        }
        let mut looping = pb.looping;
        if ui.checkbox(&mut looping, "loop").changed() {
            out.play.write(PlaybackCommand::SetLooping(looping));
        }
    });
}

/// The samples the gauges and plots show: the what-if's when one is on, else the plan's.
fn shown_samples<'a>(view: &'a View) -> &'a [Sample] {
    match (&view.what_if.current, &view.active.plan) {
        (Some(w), _) => &w.samples,
        (None, Some(p)) => p.samples(),
        _ => &[],
    }
}

fn plots_ui(ui: &mut egui::Ui, view: &View, state: &mut UiState) {
    let samples = shown_samples(view);
    let t = view.playback.t;
    let h = (ui.available_height() - 30.0).max(120.0);
    let w = (ui.available_width() / 4.0 - 8.0).max(150.0);
    ui.horizontal(|ui| {
        ui.vertical(|ui| {
            ui.horizontal(|ui| {
                for (i, name) in ["position (deg)", "velocity (deg/s)", "acceleration (deg/s²)"].iter().enumerate() {
                    ui.selectable_value(&mut state.quantity, i, *name);
                }
            });
            ui.set_width(w);
            joint_plot_ui(ui, samples, state.quantity, t, h);
        });
        ui.vertical(|ui| {
            ui.label(RichText::new("Desired flows vs available (L/min)").strong());
            ui.set_width(w);
            flow_plot_ui(ui, samples, t, h);
        });
        ui.vertical(|ui| {
            ui.label(RichText::new("Scaling factors k1, k2, k").strong());
            ui.set_width(w);
            k_plot_ui(ui, samples, t, h);
        });
        ui.vertical(|ui| {
            ui.horizontal(|ui| {
                ui.selectable_value(&mut state.overlay, 0, "unscaled vs scaled");
                ui.selectable_value(&mut state.overlay, 1, "payload vs none");
            });
            ui.set_width(w);
            match state.overlay {
                0 => scaling_overlay_ui(ui, view, t, h),
                _ => payload_overlay_ui(ui, view, t, h),
            }
        });
    });
}

/// Small, see-through legends, so the curves stay readable on small plots.
fn legend() -> Legend {
    Legend::default().text_style(egui::TextStyle::Small).background_alpha(0.55).follow_insertion_order(true)
}

fn cursor(t: f64) -> VLine {
    VLine::new("", t).color(Color32::from_rgb(200, 0, 120)).width(1.5)
}

/// θ, θ̇ or θ̈ of each joint over the motion, in the joint's colour.
fn joint_plot_ui(ui: &mut egui::Ui, samples: &[Sample], quantity: usize, t: f64, height: f32) {
    Plot::new("joints").height(height).legend(legend()).x_axis_label("t (s)").allow_scroll(false).show(ui, |pu| {
        for j in 0..3 {
            let pts: Vec<[f64; 2]> = samples
                .iter()
                .map(|s| {
                    let v = match quantity {
                        0 => s.state.pos[j],
                        1 => s.state.vel[j],
                        _ => s.state.acc[j],
                    };
                    [s.t, deg(v)]
                })
                .collect();
            pu.line(Line::new(JOINTS[j], PlotPoints::from(pts)).color(joint_color(j)).width(2.0));
        }
        pu.vline(cursor(t));
    });
}

/// Q_d of each actuator, the line-2 sum and the available pump flow (Figs. 4.18, 4.19, 4.25).
fn flow_plot_ui(ui: &mut egui::Ui, samples: &[Sample], t: f64, height: f32) {
    Plot::new("flows").height(height).legend(legend()).x_axis_label("t (s)").allow_scroll(false).show(ui, |pu| {
        for j in 0..3 {
            let pts: Vec<[f64; 2]> = samples.iter().map(|s| [s.t, lpm(s.q_desired[j])]).collect();
            pu.line(Line::new(format!("Q {}", JOINTS[j]), PlotPoints::from(pts)).color(joint_color(j)).width(2.0));
        }
        let line2: Vec<[f64; 2]> = samples.iter().map(|s| [s.t, lpm(s.q_desired[0] + s.q_desired[2])]).collect();
        pu.line(Line::new("line 2 (swing + stick)", PlotPoints::from(line2)).color(Color32::from_rgb(130, 60, 160)).style(LineStyle::dashed_loose()).width(1.5));
        let avail: Vec<[f64; 2]> = samples.iter().map(|s| [s.t, lpm(s.hydraulics.q_available)]).collect();
        pu.line(Line::new("available Q (each pump)", PlotPoints::from(avail)).color(AVAILABLE).width(2.5));
        pu.vline(cursor(t));
    });
}

/// k1 (availability), k2 (priority) and k = k1 k2 over the motion (Fig. 4.20, 4.27).
fn k_plot_ui(ui: &mut egui::Ui, samples: &[Sample], t: f64, height: f32) {
    Plot::new("k").height(height).legend(legend()).x_axis_label("t (s)").include_y(0.0).include_y(1.1).allow_scroll(false).show(ui, |pu| {
        let series = [("k1 availability", 0usize, Color32::from_rgb(40, 120, 220)), ("k2 priority", 1, Color32::from_rgb(230, 130, 0)), ("k = k1 k2", 2, Color32::from_rgb(20, 20, 20))];
        for (name, i, c) in series {
            let pts: Vec<[f64; 2]> = samples
                .iter()
                .map(|s| {
                    let h = &s.hydraulics;
                    [s.t, [h.k1, h.k2, h.k][i]]
                })
                .collect();
            pu.line(Line::new(name, PlotPoints::from(pts)).color(c).width(if i == 2 { 2.5 } else { 1.5 }));
        }
        pu.hline(HLine::new("k = 1", 1.0).color(Color32::GRAY).style(LineStyle::dashed_dense()));
        pu.vline(cursor(t));
    });
}

fn trajectory_velocities(tr: &Trajectory, n: usize, j: usize) -> Vec<[f64; 2]> {
    let d = tr.duration();
    (0..=n)
        .map(|i| {
            let t = d * i as f64 / n as f64;
            [t, deg(tr.at(t).vel[j])]
        })
        .collect()
}

/// Unscaled versus scaled joint velocities (Fig. 4.22): the planner's V0' and λV0'; with a
/// what-if payload, the plan's timing and the same path slowed by λ = 1/min k (Fig. 4.29).
fn scaling_overlay_ui(ui: &mut egui::Ui, view: &View, t: f64, height: f32) {
    let pair: Option<(Trajectory, Trajectory, f64)> = match (&view.active.plan, &view.what_if.current, &view.active.unscaled) {
        (Some(p), Some(w), _) => Some((p.trajectory.clone(), p.trajectory.scaled(w.lambda), w.lambda)),
        (Some(p), None, Some(u)) => Some((u.clone(), u.scaled(p.lambda_v0), p.lambda_v0)),
        _ => None,
    };
    Plot::new("scaling").height(height).legend(legend()).x_axis_label("t (s)").y_axis_label("deg/s").allow_scroll(false).show(ui, |pu| {
        if let Some((unscaled, scaled, lambda)) = &pair {
            for j in 0..3 {
                pu.line(Line::new(format!("{} unscaled", JOINTS[j]), PlotPoints::from(trajectory_velocities(unscaled, 300, j))).color(joint_color(j)).style(LineStyle::dashed_loose()).width(1.5));
                pu.line(Line::new(format!("{} scaled λ={lambda:.2}", JOINTS[j]), PlotPoints::from(trajectory_velocities(scaled, 300, j))).color(joint_color(j)).width(2.0));
            }
        }
        pu.vline(cursor(t));
    });
}

/// Available pump flow and P1 + P2 with this payload against another (Fig. 4.23): the plan
/// against 0 kg, or against the what-if payload.
fn payload_overlay_ui(ui: &mut egui::Ui, view: &View, t: f64, height: f32) {
    let Some(plan) = &view.active.plan else {
        Plot::new("payload").height(height).show(ui, |pu| pu.vline(cursor(t)));
        return;
    };
    let other: Option<(String, &[Sample])> = match (&view.what_if.current, view.active.unloaded.is_empty()) {
        (Some(w), _) => Some((format!("{:.0} kg", w.payload_kg), &w.samples)),
        (None, false) => Some(("0 kg".into(), &view.active.unloaded)),
        _ => None,
    };
    Plot::new("payload").height(height).legend(legend()).x_axis_label("t (s)").y_axis_label("L/min · MPa").allow_scroll(false).show(ui, |pu| {
        let mut series = vec![(format!("{:.0} kg", plan.payload_kg), plan.samples(), false)];
        if let Some((name, s)) = &other {
            series.push((name.clone(), s, true));
        }
        for (name, s, dashed) in series {
            let style = if dashed { LineStyle::dashed_loose() } else { LineStyle::Solid };
            let q: Vec<[f64; 2]> = s.iter().map(|s| [s.t, lpm(s.hydraulics.q_available)]).collect();
            let p: Vec<[f64; 2]> = s.iter().map(|s| [s.t, mpa(s.hydraulics.p1 + s.hydraulics.p2)]).collect();
            pu.line(Line::new(format!("available Q, {name} (L/min)"), PlotPoints::from(q)).color(AVAILABLE).style(style).width(2.0));
            pu.line(Line::new(format!("P1+P2, {name} (MPa)"), PlotPoints::from(p)).color(Color32::from_rgb(190, 40, 40)).style(style).width(2.0));
        }
        pu.vline(cursor(t));
    });
}

fn gauges_panel(ui: &mut egui::Ui, view: &View, out: &mut Out, state: &mut UiState) {
    let Some(g) = &view.gauges.reading else {
        ui.heading("Gauges");
        ui.label("Plan the path to see the pumps at work.");
        return;
    };
    if g.live {
        ui.heading("Live gauges (teleop)");
        ui.label(format!("Payload {:.0} kg; demand = what each lever asks on its own", g.payload_kg));
    } else {
        ui.heading(format!("Gauges at t = {:.2} s", g.t));
        if g.what_if {
            ui.colored_label(WARN, format!("What-if: the plan's timing with {:.0} kg", g.payload_kg));
        } else {
            ui.label(format!("Payload {:.0} kg", g.payload_kg));
        }
    }
    let h = &g.sample.hydraulics;
    pump_gauge_ui(ui, "Pump 1, line 1 (boom)", &[(JOINTS[1], g.sample.q_desired[1], joint_color(1))], h.q_available);
    pump_gauge_ui(ui, "Pump 2, line 2 (swing + stick)", &[(JOINTS[0], g.sample.q_desired[0], joint_color(0)), (JOINTS[2], g.sample.q_desired[2], joint_color(2))], h.q_available);
    pressures_ui(ui, g);
    pump_curve_ui(ui, &view.machine.hydraulics.pump.table.points().collect::<Vec<_>>(), g);
    factors_ui(ui, g);
    spools_ui(ui, &g.sample);
    if g.live {
        return;
    }
    ui.separator();
    ui.label(RichText::new("What-if: same timing, another payload").strong());
    ui.horizontal(|ui| {
        let mut on = state.what_if_on;
        let c1 = ui.checkbox(&mut on, "payload").changed();
        let c2 = ui.add(egui::DragValue::new(&mut state.what_if_kg).speed(50.0).range(0.0..=20_000.0).suffix(" kg")).changed();
        state.what_if_on = on;
        if c1 || (c2 && on) {
            out.plan.write(PlanCommand::WhatIf(on.then_some(state.what_if_kg)));
        }
    });
    if let Some(w) = &view.what_if.current {
        let feasible = w.min_k >= 1.0 - 1e-9;
        let text = if feasible {
            format!("Feasible: min k = {:.3}", w.min_k)
        } else {
            format!("Infeasible: min k = {:.3}, needs λ = {:.2} (the pumps fall short where k < 1)", w.min_k, w.lambda)
        };
        ui.colored_label(if feasible { Color32::DARK_GREEN } else { BAD }, text);
        if ui.button(format!("Re-plan with {:.0} kg", w.payload_kg)).clicked() {
            out.edit.write(PathEdit::SetPayload(w.payload_kg));
            out.plan.write(PlanCommand::WhatIf(None));
            out.plan.write(PlanCommand::Start);
            state.what_if_on = false;
        }
    }
}

/// One pump: the flow its line demands (stacked per actuator) against the flow available.
fn pump_gauge_ui(ui: &mut egui::Ui, title: &str, demand: &[(&str, f64, Color32)], available: f64) {
    let total: f64 = demand.iter().map(|d| d.1).sum();
    ui.label(RichText::new(title).strong());
    let width = ui.available_width().min(320.0);
    let (rect, _) = ui.allocate_exact_size(egui::vec2(width, 22.0), egui::Sense::hover());
    let p = ui.painter();
    let full = available.max(total).max(1e-9) * 1.1;
    p.rect_filled(rect, 3.0, Color32::from_gray(225));
    let mut x = rect.left();
    for (_, q, c) in demand {
        let w = (q.max(0.0) / full) as f32 * rect.width();
        p.rect_filled(egui::Rect::from_min_size(egui::pos2(x, rect.top() + 3.0), egui::vec2(w, rect.height() - 6.0)), 0.0, *c);
        x += w;
    }
    let xa = rect.left() + (available / full) as f32 * rect.width();
    p.line_segment([egui::pos2(xa, rect.top()), egui::pos2(xa, rect.bottom())], egui::Stroke::new(3.0, AVAILABLE));
    let short = total > available * (1.0 + 1e-6);
    let parts: Vec<String> = demand.iter().map(|d| format!("{} {:.0}", d.0, lpm(d.1))).collect();
    let text = format!("demand {:.0} ({}) / available {:.0} L/min", lpm(total), parts.join(" + "), lpm(available));
    ui.label(RichText::new(text).color(if short { BAD } else { ui.visuals().text_color() }));
}

fn pressures_ui(ui: &mut egui::Ui, g: &GaugeReading) {
    let h = &g.sample.hydraulics;
    ui.label(RichText::new(format!("P1 {:.1} MPa   P2 {:.1} MPa   P1+P2 {:.1} MPa", mpa(h.p1), mpa(h.p2), mpa(g.p_sum))).monospace());
}

/// The pump limit curve Q = f(P1 + P2) and where the motion is on it now (Fig. 3.3).
fn pump_curve_ui(ui: &mut egui::Ui, curve: &[(f64, f64)], g: &GaugeReading) {
    let pts: Vec<[f64; 2]> = curve.iter().map(|(p, q)| [mpa(*p), lpm(*q)]).collect();
    let h = &g.sample.hydraulics;
    Plot::new("pump_curve")
        .height(125.0)
        .legend(legend())
        .x_axis_label("P1 + P2 (MPa)")
        .y_axis_label("Q (L/min)")
        .allow_scroll(false)
        .allow_drag(false)
        .show(ui, |pu| {
            pu.line(Line::new("pump limit", PlotPoints::from(pts)).color(AVAILABLE).width(2.0));
            pu.points(Points::new("available now", vec![[mpa(g.p_sum), lpm(h.q_available)]]).radius(6.0).color(Color32::from_rgb(200, 0, 120)));
            pu.points(Points::new("needed now", vec![[mpa(g.p_sum), lpm(h.q_need)]]).radius(4.0).shape(egui_plot::MarkerShape::Diamond).color(Color32::from_rgb(40, 90, 200)));
        });
}

fn factors_ui(ui: &mut egui::Ui, g: &GaugeReading) {
    let h = &g.sample.hydraulics;
    let big = |v: f64, name: &str| {
        let c = if v < 1.0 - 1e-9 { BAD } else { Color32::DARK_GREEN };
        RichText::new(format!("{name} {v:.3}")).size(18.0).color(c).strong()
    };
    ui.horizontal(|ui| {
        ui.label(big(h.k1, "k1")).on_hover_text("availability: no flow above the pumps' (3.8–3.10)");
        ui.label(big(h.k2, "k2")).on_hover_text("priority: swing before stick on line 2 (3.11)");
        ui.label(big(h.k, "k")).on_hover_text("k = k1 k2");
    });
    if g.live {
        ui.label(RichText::new("k of the levers' demand against the pump flow now (3.8–3.11)").small());
        return;
    }
    let lc = if g.lambda > 1.0 + 1e-9 { BAD } else { Color32::DARK_GREEN };
    ui.label(RichText::new(format!("λ = 1 / min k = {:.3}", g.lambda)).size(16.0).color(lc)).on_hover_text("time scaling that makes the whole motion feasible (Sec. 3.2.2)");
}

/// Spool displacement of each valve, 0 (closed) to 1 (fully open), in the joint colours.
fn spools_ui(ui: &mut egui::Ui, s: &Sample) {
    ui.label(RichText::new("Spool displacement").strong());
    for (j, v) in s.hydraulics.valves.iter().enumerate() {
        ui.horizontal(|ui| {
            ui.label(RichText::new(format!("{:<5}", JOINTS[j])).monospace().color(joint_color(j)));
            ui.add(egui::ProgressBar::new(v.spool.clamp(0.0, 1.0) as f32).fill(joint_color(j)).text(format!("{:.2}", v.spool)).desired_width(220.0));
        });
    }
}
