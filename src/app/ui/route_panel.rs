//! The route panel: Find route, the search's progress (candidates, best time, bound), and accept
//! or reject the route found.

use bevy_egui::egui::{self, RichText};

use crate::app::routing::{RouteCommand, RouteStatus};

use super::{BAD, Out, View};

pub(super) fn route_panel(ui: &mut egui::Ui, view: &View, out: &mut Out) {
    ui.heading("Route");
    let r = &*view.route;
    let running = matches!(r.status, RouteStatus::Running);
    ui.horizontal(|ui| {
        if ui
            .add_enabled(!running, egui::Button::new("Find route"))
            .on_hover_text(
                "The fastest motion from the first knot to the last through the work cell: \
                 candidate paths on a joint lattice, each fully planned (ours, after Sec. 5.2)",
            )
            .clicked()
        {
            out.route.write(RouteCommand::Find);
        }
        if running && ui.button("Stop").clicked() {
            out.route.write(RouteCommand::Reject);
        }
    });
    let feasible = r.candidates.iter().filter(|c| c.time_s.is_some()).count();
    match &r.status {
        RouteStatus::Idle => {
            ui.label(RichText::new("Searches the cell for a faster path than the taught one.").small());
        }
        RouteStatus::Running => {
            ui.label(format!(
                "searching: {} candidates ({feasible} feasible), best {}, bound {:.2} s",
                r.candidates.len(),
                seconds(r.best_time_s),
                r.bound_s
            ));
        }
        RouteStatus::Done(route) => {
            ui.label(
                RichText::new(format!("route {:.2} s", route.plan.duration()))
                    .strong()
                    .size(16.0),
            );
            ui.label(format!(
                "taught path {}; bound {:.2} s; {} candidates in {:.1} s",
                route
                    .taught_time_s
                    .map_or("infeasible".to_string(), |t| format!("{t:.2} s")),
                route.lower_bound_s,
                route.candidates_planned,
                route.search_time_s
            ));
            ui.label(
                RichText::new(if route.proved_best_on_roadmap {
                    "best on the roadmap at its resolution (before the polish)"
                } else {
                    "the search's time ran out: a faster roadmap route may exist"
                })
                .small(),
            );
            ui.horizontal(|ui| {
                if ui
                    .button("Accept")
                    .on_hover_text("Replace the taught path by the route's knots (Undo brings it back)")
                    .clicked()
                {
                    out.route.write(RouteCommand::Accept);
                }
                if ui.button("Reject").on_hover_text("Keep the taught path").clicked() {
                    out.route.write(RouteCommand::Reject);
                }
            });
        }
        RouteStatus::Failed(reason) => {
            ui.colored_label(BAD, format!("no route: {reason}"));
        }
    }
}

/// A time in seconds, or "none yet" while it is infinite.
fn seconds(t: f64) -> String {
    if t.is_finite() {
        format!("{t:.2} s")
    } else {
        "none yet".to_string()
    }
}
