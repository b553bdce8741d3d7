//! The interactive Bevy app: the log loader in 3D, knots dragged by mouse, planning in
//! the background, animated playback with live pump-flow and scaling-factor gauges.
//!
//! Data flows one way, in the order of [`AppSystems`]: gestures become messages
//! ([`knots::PathEdit`], [`planning::PlanCommand`], [`playback::PlaybackCommand`]) → the taught
//! path ([`knots::TaughtPath`]) → the plan ([`planning::ActivePlan`]) → playback
//! ([`playback::MachinePose`]) → gauges ([`gauges::Gauges`]) → what is drawn.
//!
//! The controller ([`controller::OperatorInput`], gamepads and keys) drives teach mode
//! ([`teach`]: jog and capture knots, sent as the same path edits) and teleop mode ([`teleop`]:
//! the sticks are valve levers; the pose comes from the core's forward solve, the gauges from its
//! steady operating point for what the levers ask).
//!
//! Everything up to the gauges is [`LogicPlugin`] and runs under `MinimalPlugins` without a
//! window, so `tests/` drive the same code the mouse does. The window adds `scene`, `camera`,
//! `picking` and `ui`, which only draw and turn gestures into those messages.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use bevy::prelude::*;
use hydroplan_core::{Machine, Preset};

use crate::load_machine;

mod camera;
pub mod cell;
mod cell_view;
pub mod comparison;
pub mod controller;
pub mod drawing;
pub mod evaluation;
pub mod fences;
mod frame_time;
mod frames;
pub mod gauges;
mod input;
pub mod job;
pub mod knots;
mod markers;
mod picking;
pub mod planning;
pub mod playback;
pub mod replay;
pub mod routing;
mod scene;
mod screenshot;
pub mod simulation;
pub mod teach;
pub mod teleop;
pub mod trainee;
mod ui;

/// How the window is opened.
#[derive(Debug, Clone, Default)]
pub struct GuiOptions {
    /// Preset to open instead of the last saved path: a file or a bundled name.
    pub preset: Option<String>,
    /// Save a screenshot here and exit.
    pub screenshot: Option<PathBuf>,
    /// Playback time of the screenshot (s).
    pub at: Option<f64>,
    /// Control mode at start.
    pub mode: controller::ControlMode,
    /// Teleop's mouse levers at start (swing, boom, stick; −1 … 1).
    pub levers: [f64; 3],
    /// Machine folder instead of the bundled machine.
    pub machine_dir: Option<PathBuf>,
    /// Folder of extra presets, offered and opened by name before the bundled ones.
    pub presets_dir: Option<PathBuf>,
    /// The trainee records instead of `records.sqlite` in the state folder.
    pub records: Option<PathBuf>,
}

/// The order of one frame: input → edits → planning → playback → gauges → drawing.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AppSystems {
    /// Gestures (mouse, keyboard, gamepad) turned into messages; teach and teleop steps.
    Input,
    /// Path edits applied, autosave, path preview.
    Edit,
    /// Planning tasks started, polled, cancelled; what-if evaluation.
    Plan,
    /// Playback clock and the machine pose.
    Playback,
    /// Gauge values at the playback time.
    Gauges,
    /// Scene transforms and gizmos from the values above.
    Draw,
}

/// The folder of extra presets (`--presets DIR`), if any; the bundled ones are always offered.
#[derive(Resource, Clone, Debug, Default)]
pub struct PresetsDir(pub Option<PathBuf>);

/// The machine, loaded once and shared with planning tasks.
#[derive(Resource, Clone, Deref)]
pub struct MachineRes(pub Arc<Machine>);

/// Messages for the user: file errors, planner panics, refused edits (newest last).
#[derive(Resource, Default, Debug)]
pub struct Notices {
    /// The most recent notices, at most [`Notices::KEEP`].
    pub items: Vec<String>,
}

impl Notices {
    /// How many notices are kept.
    pub const KEEP: usize = 6;

    /// Records a notice and logs it.
    pub fn push(&mut self, text: impl Into<String>) {
        let text = text.into();
        info!("{text}");
        self.items.push(text);
        if self.items.len() > Self::KEEP {
            self.items.remove(0);
        }
    }
}

/// The logic of the app, windowless: machine, taught path, planning, playback, gauges.
#[derive(Debug, Clone, Default)]
pub struct LogicPlugin {
    /// Preset to open (a file or a bundled name); `None` restores the last taught path (or
    /// the bundled example).
    pub preset: Option<PathBuf>,
    /// Machine folder; `None` = the bundled machine.
    pub machine_dir: Option<PathBuf>,
    /// Folder of extra presets; `None` = only the bundled ones.
    pub presets_dir: Option<PathBuf>,
    /// Where the taught path is autosaved; `None` = [`default_state_dir`].
    pub state_dir: Option<PathBuf>,
    /// Start planning the opened path at once.
    pub plan_at_start: bool,
    /// The trainee records; `None` = `records.sqlite` in the state folder.
    pub records: Option<PathBuf>,
}

impl Plugin for LogicPlugin {
    fn build(&self, app: &mut App) {
        app.configure_sets(
            Update,
            (
                AppSystems::Input,
                AppSystems::Edit,
                AppSystems::Plan,
                AppSystems::Playback,
                AppSystems::Gauges,
                AppSystems::Draw,
            )
                .chain(),
        );
        let mut notices = Notices::default();
        // `run_gui` and `run_replay` load the machine first and say what fails; a test that
        // builds the plugin by hand with a bad folder gets the same sentence.
        let machine = match load_machine(self.machine_dir.as_deref()) {
            Ok(m) => m,
            Err(e) => panic!("{e:#}"),
        };
        let state_dir = self.state_dir.clone().unwrap_or_else(default_state_dir);
        let autosave = state_dir.join("last_path.toml");
        let records = self.records.clone().unwrap_or_else(|| state_dir.join("records.sqlite"));
        let (preset, source) = initial_preset(
            self.preset.as_deref(),
            self.presets_dir.as_deref(),
            &autosave,
            &mut notices,
        );
        notices.push(format!("opened {source}"));
        app.insert_resource(MachineRes(Arc::new(machine)))
            .insert_resource(notices)
            .insert_resource(PresetsDir(self.presets_dir.clone()))
            .insert_resource(knots::Autosave { path: autosave })
            .insert_resource(trainee::TraineeRecords::new(records));
        knots::insert_path(app, preset);
        app.add_plugins((
            controller::plugin,
            teach::plugin,
            teleop::plugin,
            knots::plugin,
            planning::plugin,
            routing::plugin,
            simulation::plugin,
            comparison::plugin,
            playback::plugin,
            gauges::plugin,
            cell::plugin,
            fences::plugin,
            trainee::plugin,
        ));
        if self.plan_at_start {
            app.world_mut().write_message(planning::PlanCommand::Start);
        }
    }
}

/// The per-user state folder (the autosaved path, the trainee records), shared with the
/// headless commands.
pub use crate::default_state_dir;

/// The path to open: the named preset (a file or a bundled name), else the autosaved one, else
/// the bundled Example 1; with a phrase saying where it came from.
fn initial_preset(
    preset: Option<&Path>,
    presets_dir: Option<&Path>,
    autosave: &Path,
    notices: &mut Notices,
) -> (Preset, String) {
    if let Some(p) = preset {
        match Preset::open(&p.to_string_lossy(), presets_dir) {
            Ok(pr) => return (pr, p.display().to_string()),
            Err(e) => notices.push(format!("could not open the preset: {e}")),
        }
    }
    if preset.is_none() && autosave.exists() {
        match Preset::load(autosave) {
            Ok(pr) => return (pr, format!("the last taught path ({})", autosave.display())),
            Err(e) => notices.push(format!("could not restore the last path: {e}")),
        }
    }
    match Preset::open(BUNDLED_EXAMPLE, None) {
        Ok(pr) => (pr, format!("the bundled {BUNDLED_EXAMPLE}")),
        // The bundled presets are checked by the core's tests; this cannot fail in a release.
        Err(e) => panic!("the bundled example does not parse: {e}"),
    }
}

/// The path a first start opens: the thesis's Example 1.
pub const BUNDLED_EXAMPLE: &str = "example1_pick_and_place";

/// Opens the app window (or, with `screenshot`, renders one frame to a PNG and exits).
pub fn run_gui(opts: GuiOptions) -> anyhow::Result<()> {
    use bevy::window::{PresentMode, WindowResolution};
    // Say what is missing before a window opens, rather than panicking inside the plugin.
    if let Err(e) = load_machine(opts.machine_dir.as_deref()) {
        anyhow::bail!("{e:#}, so the app cannot start");
    }
    let screenshot = opts.screenshot.is_some();
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .set(WindowPlugin {
                primary_window: Some(Window {
                    title: "Hydroplan: minimum-time planning for a hydraulic log loader".into(),
                    resolution: WindowResolution::new(1280, 800),
                    present_mode: if screenshot {
                        PresentMode::AutoNoVsync
                    } else {
                        PresentMode::AutoVsync
                    },
                    ..default()
                }),
                ..default()
            })
            .set(bevy::log::LogPlugin {
                filter: "wgpu=error,naga=warn,bevy_render=warn,hydroplan=info".into(),
                ..default()
            }),
    );
    app.add_plugins(LogicPlugin {
        preset: opts.preset.clone().map(PathBuf::from),
        machine_dir: opts.machine_dir.clone(),
        presets_dir: opts.presets_dir.clone(),
        state_dir: None,
        plan_at_start: true,
        records: opts.records.clone(),
    });
    app.insert_resource(opts.mode);
    app.world_mut()
        .write_message(teleop::TeleopCommand::SetPanelLevers(opts.levers));
    app.add_plugins((
        scene::plugin,
        routing::draw_plugin,
        simulation::draw_plugin,
        comparison::draw_plugin,
        fences::draw_plugin,
        cell_view::plugin,
        camera::plugin,
        input::plugin,
        picking::plugin,
        ui::plugin,
        frame_time::plugin,
        screenshot::plugin_seek,
    ));
    if let Some(path) = opts.screenshot.clone() {
        app.add_plugins(screenshot::ScreenshotPlugin {
            path,
            at: opts.at.unwrap_or(0.0),
        });
    } else if let Some(at) = opts.at {
        app.insert_resource(screenshot::SeekAfterPlan(at));
    }
    match app.run() {
        AppExit::Success => Ok(()),
        AppExit::Error(code) => anyhow::bail!("the app stopped with an error (code {code}); see the log above"),
    }
}
