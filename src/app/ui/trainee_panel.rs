//! The trainee panel: sign a trainee in, the last run's score card against the optimum, and the
//! trainee's history: the ratio to the optimum over sessions (a plot), best and last runs.

use std::path::PathBuf;

use bevy_egui::egui::{self, Color32, RichText};
use egui_plot::{HLine, Line, Plot, PlotPoints};

use crate::app::trainee::{TraineeCommand, TraineeRecords};

use super::{BAD, Out, UiState, View};

pub(super) fn trainee_panel(ui: &mut egui::Ui, view: &View, out: &mut Out, state: &mut UiState) {
    ui.heading("Trainee");
    let r = &*view.records;
    match &r.trainee {
        None => {
            ui.horizontal(|ui| {
                ui.label("Name:");
                ui.text_edit_singleline(&mut state.trainee_name);
                let ok = !state.trainee_name.trim().is_empty();
                if ui
                    .add_enabled(ok, egui::Button::new("Sign in"))
                    .on_hover_text(format!("Store each recorded teleop run in {}", r.path.display()))
                    .clicked()
                {
                    out.trainee
                        .write(TraineeCommand::SignIn(state.trainee_name.trim().to_string()));
                }
            });
        }
        Some(name) => {
            ui.horizontal(|ui| {
                ui.label(RichText::new(name).strong());
                ui.label(format!("({} runs stored this session)", r.stored));
                if ui.button("Sign out").clicked() {
                    out.trainee.write(TraineeCommand::SignOut);
                }
            });
        }
    }
    if let Some(e) = &r.error {
        ui.colored_label(BAD, e);
    }
    // The run just recorded, else the trainee's last stored one.
    if let Some(card) = view.teleop.score.as_ref().or(r.last.as_ref().map(|l| &l.score)) {
        score_card_ui(ui, card);
        if ui
            .button("Export score card")
            .on_hover_text(format!("Writes {0}.json and {0}.csv", state.export))
            .clicked()
        {
            out_score(card, &state.export, &mut state.trainee_note);
        }
        if let Some(note) = &state.trainee_note {
            ui.label(RichText::new(note).small());
        }
    }
    if r.trainee.is_some() {
        history_ui(ui, r);
    }
}

/// The last run's score card: time against the optimum, per segment, deviation, saturation,
/// relief, tip-over and fence events, lever reversals, energy.
fn score_card_ui(ui: &mut egui::Ui, c: &hydroplan_core::ScoreCard) {
    ui.label(
        RichText::new(format!(
            "Last run {:.2} s = {:.2} × the optimum {:.2} s",
            c.time_s, c.ratio, c.optimal_time_s
        ))
        .strong(),
    );
    egui::Grid::new("segments").num_columns(3).striped(true).show(ui, |ui| {
        ui.label("segment");
        ui.label("run");
        ui.label("optimum");
        ui.end_row();
        for s in &c.segments {
            ui.label(format!("{} to {}", s.from_knot, s.to_knot));
            ui.label(s.time_s.map_or("not reached".to_string(), |t| format!("{t:.2} s")));
            ui.label(format!("{:.2} s", s.optimal_time_s));
            ui.end_row();
        }
    });
    ui.label(format!(
        "grapple off the planned path: mean {:.0} mm, largest {:.0} mm",
        c.mean_deviation_m * 1e3,
        c.max_deviation_m * 1e3
    ));
    ui.label(format!(
        "pumps saturated {:.0} % of the time; relief events {}; tip-margin breaches {}; fence breaches {}",
        100.0 * c.saturated_share,
        c.relief_events,
        c.tip_margin_breaches,
        c.fence_breaches
    ));
    ui.label(format!(
        "lever reversals: swing {}, boom {}, stick {}{}",
        c.lever_reversals[0],
        c.lever_reversals[1],
        c.lever_reversals[2],
        c.energy_j
            .map_or(String::new(), |e| format!("; pump energy {:.0} kJ", e / 1e3))
    ));
}

/// The trainee's best ratio per session, and their best and last runs.
fn history_ui(ui: &mut egui::Ui, r: &TraineeRecords) {
    let points: PlotPoints = r
        .history
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.best_ratio.map(|b| [(i + 1) as f64, b]))
        .collect();
    Plot::new("history")
        .height(110.0)
        .x_axis_label("session")
        .y_axis_label("best time / optimum")
        .allow_scroll(false)
        .allow_drag(false)
        .include_y(1.0)
        .show(ui, |p| {
            p.line(Line::new("best ratio", points).color(Color32::from_rgb(30, 90, 200)));
            p.hline(HLine::new("optimum", 1.0).color(Color32::GRAY));
        });
    for (what, run) in [("best", &r.best), ("last", &r.last)] {
        if let Some(run) = run {
            ui.label(format!(
                "{what}: {:.2} s ({:.2} × the optimum) on {}, {}",
                run.time_s, run.ratio, run.preset, run.started_at
            ));
        }
    }
}

/// Writes the score card as `<stem>_score.json` and `<stem>_score.csv`; what happened, for the panel.
fn out_score(card: &hydroplan_core::ScoreCard, stem: &str, note: &mut Option<String>) {
    let json = PathBuf::from(format!("{stem}_score.json"));
    let csv = PathBuf::from(format!("{stem}_score.csv"));
    let result = std::fs::write(&json, card.to_json()).and_then(|()| std::fs::write(&csv, card.to_csv()));
    *note = Some(match result {
        Ok(()) => format!("wrote {} and {}", json.display(), csv.display()),
        Err(e) => format!("could not write the score card: {e}"),
    });
}
