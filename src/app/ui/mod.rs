//! The panels (bevy_egui) and plots (egui_plot). They only draw the logic's values and turn
//! clicks into the same messages the tests send; drawing functions take `&mut egui::Ui` and end
//! in `_ui`. Left: path and planning. Right: gauges and what-if. Bottom: playback and plots.
//! The 3D camera's viewport is whatever the panels leave free.

use std::path::PathBuf;

use bevy::camera::visibility::RenderLayers;
use bevy::camera::{CameraOutputMode, Viewport};
use bevy::ecs::system::SystemParam;
use bevy::prelude::*;
use bevy::render::render_resource::BlendState;
use bevy::window::PrimaryWindow;
use bevy_egui::{EguiContexts, EguiGlobalSettings, EguiPlugin, EguiPrimaryContextPass, PrimaryEguiContext, egui};
use egui::{Color32, RichText};
use hydroplan_core::Preset;

use super::camera::OrbitCamera;
use super::comparison::{CompareCommand, Comparison};
use super::controller::{ControlMode, OperatorInput, SetMode};
use super::fences::ActiveFences;
use super::gauges::Gauges;
use super::knots::{Autosave, EditOutcome, PathEdit, PathPreview, TaughtPath};
use super::markers::KnotMarker;
use super::planning::{ActivePlan, LiveCommand, LivePlan, PlanCommand, Planner, WhatIf};
use super::playback::{Playback, PlaybackCommand};
use super::routing::{RouteCommand, RouteSearch};
use super::simulation::{Simulation, SimulationCommand};
use super::teach::Teach;
use super::teleop::{Teleop, TeleopCommand};
use super::trainee::{TraineeCommand, TraineeRecords};
use super::{MachineRes, Notices, PresetsDir};
use crate::palette::{self, Rgb};

mod cell_panel;
mod compare_panel;
mod controller_panel;
mod gauges_panel;
mod overlay;
mod path_panel;
mod planning_panel;
mod playback_bar;
mod plots;
mod presentation;
mod route_panel;
mod simulation_panel;
mod top_bar;
mod trainee_panel;

use cell_panel::cell_panel;
use compare_panel::compare_panel;
use controller_panel::controller_panel;
use gauges_panel::gauges_panel;
use overlay::{knot_labels, view_overlay};
use path_panel::{confirm_open_ui, path_panel};
use planning_panel::planning_panel;
use playback_bar::playback_bar;
use plots::plots_ui;
use presentation::{presentation_style, presentation_ui};
use route_panel::route_panel;
use simulation_panel::simulation_panel;
use top_bar::top_bar_ui;
use trainee_panel::trainee_panel;

const JOINTS: [&str; 3] = ["swing", "boom", "stick"];
const AVAILABLE: Color32 = color32(palette::AVAILABLE);
/// Line 2's demand (swing + stick) in the flow plot.
const LINE2: Color32 = color32(palette::LINE2);
/// Clearance to the work cell in the factors plot.
const CLEARANCE: Color32 = color32(palette::CLEARANCE);
const BAD: Color32 = color32(palette::BAD);
const WARN: Color32 = color32(palette::WARN);
/// The tip-over margin's colour in the plots and the gauge.
const TIP: Color32 = color32(palette::TIP);

/// A palette colour as egui's.
pub(super) const fn color32(c: Rgb) -> Color32 {
    Color32::from_rgb(c.0, c.1, c.2)
}

fn joint_color(j: usize) -> Color32 {
    color32(palette::JOINTS[j])
}

/// The panels' own edit buffers.
#[derive(Resource, Debug)]
struct UiState {
    /// Preset names offered (bundled and `--presets DIR`), read once at the first frame.
    presets: Vec<String>,
    /// Names of the thesis's actuator demonstrations, in `demos::presets()` order.
    demos: Vec<String>,
    file: String,
    export: String,
    what_if_on: bool,
    what_if_kg: f64,
    resample: usize,
    quantity: usize,
    overlay: usize,
    styled: bool,
    /// A preset the user picked while the path had unsaved edits: (name, preset), awaiting an answer.
    pending_open: Option<(String, Preset)>,
    /// The trainee name being typed.
    trainee_name: String,
    /// Presentation mode (F11): large type, the 3D view and two plots.
    presentation: bool,
    /// The two plots presentation mode shows ([`PRESENTABLE`] indices).
    presented: [usize; 2],
    /// The plot the export row writes (`hydroplan_figure`'s kinds).
    export_plot: usize,
    /// What the last score-card export did.
    trainee_note: Option<String>,
}

impl Default for UiState {
    fn default() -> Self {
        let home = std::env::var_os("HOME")
            .map(PathBuf::from)
            .unwrap_or_else(std::env::temp_dir);
        Self {
            presets: Vec::new(),
            demos: hydroplan_core::demos::presets().into_iter().map(|d| d.name).collect(),
            file: home.join("hydroplan_path.toml").display().to_string(),
            export: home.join("hydroplan_plan").display().to_string(),
            what_if_on: false,
            what_if_kg: 5000.0,
            resample: 8,
            quantity: 1,
            overlay: 0,
            styled: false,
            pending_open: None,
            trainee_name: String::new(),
            presentation: false,
            presented: [1, 2],
            export_plot: 0,
            trainee_note: None,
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
    autosave: Res<'w, Autosave>,
    presets_dir: Res<'w, PresetsDir>,
    live: Res<'w, LivePlan>,
    route: Res<'w, RouteSearch>,
    sim: Res<'w, Simulation>,
    records: Res<'w, TraineeRecords>,
    fences: Res<'w, ActiveFences>,
    comparison: Res<'w, Comparison>,
}

/// Everything the panels send.
#[derive(SystemParam)]
struct Out<'w> {
    edit: MessageWriter<'w, PathEdit>,
    plan: MessageWriter<'w, PlanCommand>,
    route: MessageWriter<'w, RouteCommand>,
    play: MessageWriter<'w, PlaybackCommand>,
    mode: MessageWriter<'w, SetMode>,
    teleop: MessageWriter<'w, TeleopCommand>,
    live: MessageWriter<'w, LiveCommand>,
    sim: MessageWriter<'w, SimulationCommand>,
    trainee: MessageWriter<'w, TraineeCommand>,
    save_view: MessageWriter<'w, super::screenshot::SaveView>,
    compare: MessageWriter<'w, CompareCommand>,
}

pub(super) fn plugin(app: &mut App) {
    app.add_plugins(EguiPlugin::default())
        .init_resource::<UiState>()
        .add_systems(Startup, setup_ui)
        .add_systems(EguiPrimaryContextPass, panels);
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
            output_mode: CameraOutputMode::Write {
                blend_state: Some(BlendState::ALPHA_BLENDING),
                clear_color: ClearColorConfig::None,
            },
            clear_color: ClearColorConfig::Custom(Color::NONE),
            ..default()
        },
    ));
}

/// Light theme and larger type, readable on a projector.
fn style(ctx: &egui::Context) {
    ctx.set_theme(egui::Theme::Light);
    presentation_style(ctx, false);
    ctx.all_styles_mut(|s| s.spacing.item_spacing = egui::vec2(6.0, 4.0));
}

/// The 3D view the panels frame: its camera (whose viewport is the free area), the knot spheres
/// (labelled on top), the window.
#[derive(SystemParam)]
struct View3d<'w, 's> {
    camera: Query<'w, 's, (&'static mut Camera, &'static GlobalTransform), With<OrbitCamera>>,
    knots: Query<'w, 's, (&'static KnotMarker, &'static GlobalTransform)>,
    window: Query<'w, 's, &'static Window, With<PrimaryWindow>>,
}

fn panels(
    mut contexts: EguiContexts,
    view: View,
    mut out: Out,
    mut state: ResMut<UiState>,
    mut notices: ResMut<Notices>,
    view_3d: View3d,
) -> Result {
    let View3d {
        mut camera,
        knots,
        window,
    } = view_3d;
    let ctx = contexts.ctx_mut()?.clone();
    if !state.styled {
        style(&ctx);
        state.styled = true;
        state.presets = hydroplan_core::preset::names(view.presets_dir.0.as_deref());
    }
    if ctx.input(|i| i.key_pressed(egui::Key::F11)) {
        state.presentation = !state.presentation;
        presentation_style(&ctx, state.presentation);
    }
    let mut root = egui::Ui::new(
        ctx.clone(),
        "root".into(),
        egui::UiBuilder::new()
            .layer_id(egui::LayerId::background())
            .max_rect(ctx.viewport_rect()),
    );
    if state.presentation {
        presentation_ui(&mut root, &view, &mut out, &mut state);
    } else {
        desk_ui(&mut root, &view, &mut out, &mut state, &mut notices);
    }
    let free = root.available_rect_before_wrap();
    // The 3D view fills what the panels leave.
    if let (Ok((mut cam, cam_tf)), Ok(win)) = (camera.single_mut(), window.single()) {
        let scale = win.scale_factor() * ctx.zoom_factor();
        let pos = UVec2::new((free.min.x * scale) as u32, (free.min.y * scale) as u32);
        let size = UVec2::new(
            (free.width() * scale).max(1.0) as u32,
            (free.height() * scale).max(1.0) as u32,
        );
        let size = size
            .min(UVec2::new(win.physical_width(), win.physical_height()).saturating_sub(pos))
            .max(UVec2::ONE);
        if cam
            .viewport
            .as_ref()
            .is_none_or(|v| v.physical_position != pos || v.physical_size != size)
        {
            cam.viewport = Some(Viewport {
                physical_position: pos,
                physical_size: size,
                ..default()
            });
        }
        knot_labels(&ctx, &cam, cam_tf, &knots, &view, free);
    }
    view_overlay(&ctx, &view, free);
    confirm_open_ui(&ctx, &view, &mut out, &mut state, &mut notices);
    Ok(())
}

/// The desk layout: status line, playback and plots below, path and planning left, gauges right.
fn desk_ui(root: &mut egui::Ui, view: &View, out: &mut Out, state: &mut UiState, notices: &mut Notices) {
    egui::Panel::top("status").show(root, |ui| top_bar_ui(ui, view, out));
    egui::Panel::bottom("playback")
        .resizable(true)
        .default_size(300.0)
        .min_size(260.0)
        .show(root, |ui| {
            playback_bar(ui, view, out);
            ui.separator();
            plots_ui(ui, view, state);
        });
    egui::Panel::left("path")
        .resizable(true)
        .default_size(330.0)
        .show(root, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                controller_panel(ui, view, out);
                ui.separator();
                trainee_panel(ui, view, out, state);
                ui.separator();
                path_panel(ui, view, out, state, notices);
                ui.separator();
                planning_panel(ui, view, out, state, notices);
                ui.separator();
                route_panel(ui, view, out);
                ui.separator();
                compare_panel(ui, view, out);
                ui.separator();
                cell_panel(ui, view, out);
            });
        });
    egui::Panel::right("gauges")
        .resizable(true)
        .default_size(350.0)
        .show(root, |ui| {
            egui::ScrollArea::vertical().show(ui, |ui| {
                gauges_panel(ui, view, out, state);
                ui.separator();
                simulation_panel(ui, view, out);
                ui.separator();
                for n in notices.items.iter().rev().take(3) {
                    ui.label(RichText::new(n).small());
                }
            });
        });
}
