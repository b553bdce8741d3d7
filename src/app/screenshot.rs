//! `--screenshot FILE [--at SECONDS]`: wait for the plan (and its flight), show playback time `at` (in mouse mode;
//! teach and teleop are drawn live), let the renderer settle, save the window as a PNG and exit.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use bevy::prelude::*;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};

use super::AppSystems;
use super::controller::ControlMode;
use super::planning::{PlanStatus, Planner};
use super::playback::PlaybackCommand;
use super::simulation::{Simulation, SimulationStatus};

/// Frames rendered after the seek before capturing (pipelines compile, egui lays out twice).
const SETTLE_FRAMES: u32 = 20;
/// Frames at the least before capturing at all.
const MIN_FRAMES: u32 = 40;

/// Seek to this time (s) once the first plan is ready (`--at` without `--screenshot`).
#[derive(Resource, Debug, Clone, Copy)]
pub(super) struct SeekAfterPlan(pub f64);

pub(super) struct ScreenshotPlugin {
    pub path: PathBuf,
    pub at: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    WaitPlan,
    Settle(u32),
    Capturing,
}

#[derive(Resource)]
struct Job {
    path: PathBuf,
    at: f64,
    phase: Phase,
    frames: u32,
    error: Arc<Mutex<Option<String>>>,
}

impl Plugin for ScreenshotPlugin {
    fn build(&self, app: &mut App) {
        app.insert_resource(Job {
            path: self.path.clone(),
            at: self.at,
            phase: Phase::WaitPlan,
            frames: 0,
            error: Arc::default(),
        })
        .add_systems(Update, drive.after(AppSystems::Gauges).before(AppSystems::Draw));
    }
}

pub(super) fn plugin_seek(app: &mut App) {
    app.add_message::<SaveView>()
        .add_systems(Update, seek_after_plan.in_set(AppSystems::Input))
        .add_systems(Update, save_view.in_set(AppSystems::Draw));
}

/// Save the 3D view (the window's free area, without the panels) as a PNG here.
#[derive(Message, Debug, Clone, PartialEq)]
pub struct SaveView(pub PathBuf);

/// Captures the window at the end of the frame and saves the 3D camera's viewport of it.
fn save_view(
    mut commands: Commands,
    mut asks: MessageReader<SaveView>,
    cameras: Query<&Camera, With<super::camera::OrbitCamera>>,
) {
    for SaveView(path) in asks.read() {
        let rect = cameras
            .single()
            .ok()
            .and_then(|c| c.viewport.as_ref())
            .map(|v| (v.physical_position, v.physical_size));
        let path = path.clone();
        commands.spawn(Screenshot::primary_window()).observe(
            move |ev: On<ScreenshotCaptured>, mut notices: ResMut<super::Notices>| {
                let result = ev
                    .image
                    .clone()
                    .try_into_dynamic()
                    .map_err(|e| e.to_string())
                    .and_then(|img| {
                        let img = match rect {
                            Some((p, s)) => img.crop_imm(p.x, p.y, s.x, s.y),
                            None => img,
                        };
                        img.to_rgb8().save(&path).map_err(|e| e.to_string())
                    });
                notices.push(match result {
                    Ok(()) => format!("saved the 3D view to {}", path.display()),
                    Err(e) => format!("could not save the 3D view to {}: {e}", path.display()),
                });
            },
        );
    }
}

fn seek_after_plan(
    mut commands: Commands,
    seek: Option<Res<SeekAfterPlan>>,
    planner: Res<Planner>,
    mut play: MessageWriter<PlaybackCommand>,
) {
    if let Some(s) = seek
        && matches!(planner.status, PlanStatus::Finished { .. })
    {
        play.write(PlaybackCommand::Seek(s.0));
        play.write(PlaybackCommand::Pause);
        commands.remove_resource::<SeekAfterPlan>();
    }
}

fn drive(
    mut commands: Commands,
    mut job: ResMut<Job>,
    planner: Res<Planner>,
    sim: Res<Simulation>,
    mode: Res<ControlMode>,
    mut play: MessageWriter<PlaybackCommand>,
    mut exit: MessageWriter<AppExit>,
) {
    job.frames += 1;
    // In teach and teleop the machine is drawn live, not at a playback time.
    let seek = *mode == ControlMode::Mouse;
    match job.phase {
        Phase::WaitPlan => {
            // The plan, and the twin's flight of it (shown beside its motion time).
            let flying = matches!(sim.status, SimulationStatus::Running);
            let done = !planner.is_running() && !flying && job.frames > 2;
            if done {
                if let PlanStatus::Failed(e) = &planner.status {
                    warn!("planning failed, the screenshot shows the error: {e}");
                }
                if seek {
                    play.write(PlaybackCommand::Seek(job.at));
                    play.write(PlaybackCommand::Pause);
                }
                job.phase = Phase::Settle(0);
            }
        }
        Phase::Settle(n) => {
            // Keep the time pinned: a new plan starts playing from 0.
            if seek {
                play.write(PlaybackCommand::Seek(job.at));
                play.write(PlaybackCommand::Pause);
            }
            if n >= SETTLE_FRAMES && job.frames >= MIN_FRAMES {
                let path = job.path.clone();
                let error = job.error.clone();
                commands.spawn(Screenshot::primary_window()).observe(
                    move |ev: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>| {
                        let result = ev
                            .image
                            .clone()
                            .try_into_dynamic()
                            .map_err(|e| e.to_string())
                            .and_then(|img| img.to_rgb8().save(&path).map_err(|e| e.to_string()));
                        match result {
                            Ok(()) => {
                                info!("screenshot saved to {}", path.display());
                                exit.write(AppExit::Success);
                            }
                            Err(e) => {
                                error!("could not save the screenshot to {}: {e}", path.display());
                                if let Ok(mut slot) = error.lock() {
                                    *slot = Some(e);
                                }
                                exit.write(AppExit::error());
                            }
                        }
                    },
                );
                job.phase = Phase::Capturing;
            } else {
                job.phase = Phase::Settle(n + 1);
            }
        }
        Phase::Capturing => {
            // Give up rather than hang if the capture never arrives.
            if job.frames > MIN_FRAMES + SETTLE_FRAMES + 600 {
                error!("the screenshot was never captured");
                exit.write(AppExit::error());
            }
        }
    }
}
