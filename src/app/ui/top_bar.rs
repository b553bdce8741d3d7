//! The status bar along the top of the window, always in view: plan and cancel, what the
//! planner is doing, the motion time, and whether the plan is stale. Everything a first-time
//! user needs to plan stays visible whatever the window size and however far the panels scroll.

use bevy_egui::egui::{self, Color32, RichText};

use crate::app::planning::{PlanCommand, PlanStatus};
use crate::app::simulation::SimulationStatus;

use super::{BAD, Out, View, WARN};

/// Colour of a plan the machine flies (arrives and rests at its last knot).
const FLIES: Color32 = Color32::from_rgb(20, 120, 40);

/// Plan / Cancel, the planner's status and the motion time, on one line.
pub(super) fn top_bar_ui(ui: &mut egui::Ui, view: &View, out: &mut Out) {
    ui.horizontal(|ui| {
        let running = view.planner.is_running();
        if ui
            .add_enabled(!running, egui::Button::new(RichText::new("▶ Plan").strong()))
            .on_hover_text("P")
            .clicked()
        {
            out.plan.write(PlanCommand::Start);
        }
        if ui
            .add_enabled(running, egui::Button::new("Cancel"))
            .on_hover_text("Esc")
            .clicked()
        {
            out.plan.write(PlanCommand::Cancel);
        }
        ui.separator();
        plan_status_ui(ui, view);
        ui.separator();
        let live = view.live.plan.as_ref().filter(|_| view.path.is_dragging());
        match (&view.active.plan, live) {
            (_, Some((plan, _))) => {
                ui.label(
                    RichText::new(format!("Motion time {:.2} s", plan.duration()))
                        .strong()
                        .size(17.0),
                );
                ui.label(RichText::new("live, while you drag").color(Color32::from_rgb(0, 110, 160)));
            }
            (Some(plan), None) if view.active.collides.is_some() => {
                ui.label(
                    RichText::new(format!("Refused motion: {:.2} s", plan.duration()))
                        .strong()
                        .size(17.0)
                        .color(BAD),
                );
                ui.label("scrub it: links too close turn red").on_hover_text(
                    "move a knot or the obstacle, or allow a knot tolerance (Work cell panel), then plan again",
                );
            }
            (Some(plan), None) if view.active.demo.is_some() => {
                ui.label(
                    RichText::new(format!(
                        "Demonstration {}: {:.2} s",
                        view.active.demo.as_deref().unwrap_or(""),
                        plan.duration()
                    ))
                    .strong()
                    .size(17.0),
                );
                ui.label("shown as it is, not planned: k < 1 where the pumps fall short");
            }
            (Some(plan), None) => {
                ui.label(
                    RichText::new(format!("Motion time {:.2} s", plan.duration()))
                        .strong()
                        .size(17.0),
                );
                flight_words_ui(ui, view);
                if view.active.is_stale(&view.path) {
                    ui.colored_label(WARN, "path edited since this plan: press Plan");
                }
            }
            (None, None) => {
                ui.label("no plan yet");
            }
        }
        if view.path.has_unsaved_edits() {
            ui.separator();
            ui.label(RichText::new("path not saved to a file (autosaved)").small())
                .on_hover_text(format!("Autosaved on every edit to {}", view.autosave.path.display()));
        }
    });
}

/// Whether the machine would fly the plan, in words, beside its motion time: the dynamic twin's
/// flight of it (Simulation panel), while it flies, once flown, or why it could not be.
fn flight_words_ui(ui: &mut egui::Ui, view: &View) {
    match &view.sim.status {
        SimulationStatus::Off => {}
        SimulationStatus::Running => {
            ui.label(RichText::new("flying it through the machine…").italics());
        }
        SimulationStatus::Done(f) => {
            let flies = f.arrival_time_s.is_some();
            ui.label(RichText::new(f.summary()).color(if flies { FLIES } else { BAD }))
                .on_hover_text(
                    "The dynamic twin flew this plan with its tracking controller: how far the grapple \
                     strays from the planned path, and when it comes to rest at the last knot",
                );
        }
        SimulationStatus::Failed(reason) => {
            ui.colored_label(BAD, format!("cannot be flown: {reason}"));
        }
    }
}

/// What the planner is doing now: a progress bar while it runs, else its last outcome.
pub(super) fn plan_status_ui(ui: &mut egui::Ui, view: &View) {
    match &view.planner.status {
        PlanStatus::Idle => ui.label("Not planned yet."),
        PlanStatus::Running { .. } => {
            let last = view.planner.progress.last();
            let text = last.map_or("starting…".to_string(), |e| {
                format!(
                    "run {} · {} evaluations · best {:.2} s",
                    e.run, e.evaluations, e.best_time_s
                )
            });
            ui.add(
                egui::ProgressBar::new(view.planner.fraction())
                    .text(text)
                    .desired_width(320.0),
            )
        }
        PlanStatus::Finished { planning_ms } => ui.label(format!("Planned in {:.2} s.", planning_ms / 1000.0)),
        PlanStatus::Failed(e) => ui.colored_label(BAD, e),
        PlanStatus::Cancelled(why) => ui.colored_label(WARN, format!("Cancelled: {why}")),
    };
}
