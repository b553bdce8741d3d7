//! The planning panel: options, progress, the convergence plot and the exports.

use std::path::PathBuf;

use bevy_egui::egui::{self, Color32};
use egui_plot::{Line, Plot, PlotPoints};
use hydroplan_core::{LambdaMethod, Plan, PlanOptions, export};

use crate::app::Notices;
use crate::app::planning::{LiveCommand, PlanCommand};

use super::plots::legend;
use super::{Out, UiState, View};

pub(super) fn planning_panel(
    ui: &mut egui::Ui,
    view: &View,
    out: &mut Out,
    state: &mut UiState,
    notices: &mut Notices,
) {
    ui.heading("Planning");
    let mut o = view.planner.options;
    egui::CollapsingHeader::new("Optimizer options")
        .default_open(false)
        .show(ui, |ui| {
            options_ui(ui, &mut o);
        });
    if o != view.planner.options {
        out.plan.write(PlanCommand::SetOptions(o));
    }
    let mut live = view.live.enabled;
    if ui
        .checkbox(&mut live, "Re-plan while a knot is dragged")
        .on_hover_text(
            "Each position of the drag is planned in the background, starting from the last plan's intervals",
        )
        .changed()
    {
        out.live.write(LiveCommand(live));
    }
    if let Some(plan) = &view.active.plan {
        ui.label(format!(
            "Start V0 {:.2} s, λ(V0') {:.2}, {} evaluations",
            plan.start_time_s,
            plan.lambda_v0,
            plan.evaluations()
        ));
    }
    let points: Vec<(usize, usize, f64)> = if view.planner.is_running() || view.active.plan.is_none() {
        view.planner
            .progress
            .iter()
            .map(|e| (e.run, e.evaluations, e.best_time_s))
            .collect()
    } else {
        view.active
            .plan
            .as_ref()
            .map(|p| p.history.iter().map(|h| (h.run, h.evaluation, h.best_time_s)).collect())
            .unwrap_or_default()
    };
    convergence_plot_ui(ui, &points);
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut state.export).desired_width(170.0));
        let plan = view.active.plan.clone();
        if ui
            .add_enabled(plan.is_some(), egui::Button::new("CSV"))
            .on_hover_text("Writes <name>.csv")
            .clicked()
            && let Some(p) = &plan
        {
            notices.push(export_csv(p, &state.export));
        }
        if ui
            .add_enabled(plan.is_some(), egui::Button::new("JSON"))
            .on_hover_text("Writes <name>.json")
            .clicked()
            && let Some(p) = &plan
        {
            notices.push(export_json(p, &state.export));
        }
    });
    ui.horizontal(|ui| {
        use crate::figure::PlotKind;
        let plan = view.active.plan.clone();
        egui::ComboBox::from_id_salt("export plot")
            .selected_text(PlotKind::ALL[state.export_plot].name())
            .show_ui(ui, |ui| {
                for (i, k) in PlotKind::ALL.iter().enumerate() {
                    ui.selectable_value(&mut state.export_plot, i, k.name());
                }
            });
        for ext in ["png", "svg"] {
            if ui
                .add_enabled(plan.is_some(), egui::Button::new(ext.to_uppercase()))
                .on_hover_text(format!(
                    "Writes <name>_<plot>.{ext}: the plot as `hydroplan figure` draws it, at the playback time"
                ))
                .clicked()
                && let Some(p) = &plan
            {
                let kind = PlotKind::ALL[state.export_plot];
                let file = PathBuf::from(format!("{}_{}.{ext}", state.export, kind.name()));
                let name = view.path.name.clone().unwrap_or_else(|| "taught path".into());
                let at = (kind == PlotKind::Gauges).then_some(view.playback.t);
                notices.push(match crate::figure::draw(kind, p, &view.machine.0, &name, at, &file) {
                    Ok(_) => format!("exported {}", file.display()),
                    Err(e) => format!("could not export {}: {e}", file.display()),
                });
            }
        }
        if ui
            .button("3D view PNG")
            .on_hover_text("Writes <name>_view.png: the 3D view as it is now")
            .clicked()
        {
            out.save_view
                .write(super::super::screenshot::SaveView(PathBuf::from(format!(
                    "{}_view.png",
                    state.export
                ))));
        }
    });
}

pub(super) fn export_csv(plan: &Plan, stem: &str) -> String {
    let path = PathBuf::from(format!("{stem}.csv"));
    let r = std::fs::File::create(&path).and_then(|f| export::write_csv(plan, std::io::BufWriter::new(f)));
    match r {
        Ok(()) => format!("exported {}", path.display()),
        Err(e) => format!("could not export {}: {e}", path.display()),
    }
}

pub(super) fn export_json(plan: &Plan, stem: &str) -> String {
    let path = PathBuf::from(format!("{stem}.json"));
    match std::fs::write(&path, format!("{:#}", export::to_json(plan))) {
        Ok(()) => format!("exported {}", path.display()),
        Err(e) => format!("could not export {}: {e}", path.display()),
    }
}

/// μ, ε1, ε2, runs, evaluation cap, feasible solution converter.
pub(super) fn options_ui(ui: &mut egui::Ui, o: &mut PlanOptions) {
    egui::Grid::new("options").num_columns(2).show(ui, |ui| {
        ui.label("μ (eq. 3.47)");
        ui.add(egui::DragValue::new(&mut o.mu).speed(0.005).range(0.001..=1.0));
        ui.end_row();
        ui.label("ε1 (s)");
        ui.add(
            egui::DragValue::new(&mut o.eps1)
                .speed(1e-5)
                .range(1e-8..=1.0)
                .custom_formatter(|v, _| format!("{v:.0e}")),
        );
        ui.end_row();
        ui.label("ε2 (s)");
        ui.add(
            egui::DragValue::new(&mut o.eps2)
                .speed(1e-5)
                .range(1e-8..=1.0)
                .custom_formatter(|v, _| format!("{v:.0e}")),
        );
        ui.end_row();
        ui.label("Runs (1 + restarts)");
        ui.add(egui::DragValue::new(&mut o.runs).range(1..=10));
        ui.end_row();
        ui.label("Evaluations per run");
        ui.add(
            egui::DragValue::new(&mut o.max_evaluations)
                .speed(50)
                .range(10..=100_000),
        );
        ui.end_row();
        ui.label("λ");
        ui.horizontal(|ui| {
            ui.radio_value(&mut o.lambda, LambdaMethod::Exact, "exact");
            ui.radio_value(&mut o.lambda, LambdaMethod::OneShot, "one-shot 1/min k");
        });
        ui.end_row();
        ui.label("Cross-over valves");
        ui.horizontal(|ui| {
            ui.radio_value(&mut o.crossover, None, "as the machine file");
            ui.radio_value(&mut o.crossover, Some(true), "on");
            ui.radio_value(&mut o.crossover, Some(false), "off");
        });
        ui.end_row();
        ui.label("Least tip margin");
        ui.horizontal(|ui| {
            let mut on = o.min_tip_margin.is_some();
            let mut m = o
                .min_tip_margin
                .unwrap_or(PlanOptions::default().min_tip_margin.unwrap_or(0.1));
            ui.checkbox(&mut on, "");
            ui.add_enabled(on, egui::DragValue::new(&mut m).speed(0.01).range(0.0..=0.9));
            o.min_tip_margin = on.then_some(m);
        });
        ui.end_row();
    });
}

/// Best motion time against evaluations, one line per simplex run (Figs. 4.2, 4.6).
pub(super) fn convergence_plot_ui(ui: &mut egui::Ui, points: &[(usize, usize, f64)]) {
    let runs = points.iter().map(|p| p.0).max().unwrap_or(0);
    Plot::new("convergence")
        .height(140.0)
        .legend(legend())
        .x_axis_label("evaluations")
        .y_axis_label("best motion time (s)")
        .allow_scroll(false)
        .show(ui, |pu| {
            for run in 1..=runs {
                let pts: Vec<[f64; 2]> = points
                    .iter()
                    .filter(|p| p.0 == run)
                    .map(|p| [p.1 as f64, p.2])
                    .collect();
                let c = if run % 2 == 1 {
                    Color32::from_rgb(40, 90, 200)
                } else {
                    Color32::from_rgb(200, 60, 40)
                };
                pu.line(
                    Line::new(format!("run {run}"), PlotPoints::from(pts))
                        .color(c)
                        .width(2.0),
                );
            }
        });
}
