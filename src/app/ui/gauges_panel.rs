//! The gauges panel: pump flows against demand, pressures, braking at the outlets, the pump
//! curve, k1/k2/k, spools, what-if.

use bevy_egui::egui::{self, Color32, RichText};
use egui_plot::{Line, Plot, PlotPoints, Points};
use hydroplan_core::Sample;

use crate::app::gauges::GaugeReading;
use crate::app::knots::PathEdit;
use crate::app::planning::PlanCommand;
use crate::units::{lpm, mpa};

use super::plots::legend;
use super::{AVAILABLE, BAD, JOINTS, Out, TIP, UiState, View, WARN, joint_color};

pub(super) fn gauges_panel(ui: &mut egui::Ui, view: &View, out: &mut Out, state: &mut UiState) {
    let Some(g) = &view.gauges.reading else {
        ui.heading("Gauges");
        ui.label("Plan the path to see the pumps at work.");
        return;
    };
    if g.live {
        ui.heading("Live gauges (teleop)");
        ui.label(format!(
            "Payload {:.0} kg; demand = what each lever asks on its own",
            g.payload_kg
        ));
    } else {
        ui.heading(format!("Gauges at t = {:.2} s", g.t));
        if g.what_if {
            ui.colored_label(WARN, format!("What-if: the plan's timing with {:.0} kg", g.payload_kg));
        } else {
            ui.label(format!("Payload {:.0} kg", g.payload_kg));
        }
    }
    fence_gauge_ui(ui, view);
    let h = &g.sample.hydraulics;
    pump_gauge_ui(
        ui,
        "Pump 1, line 1 (boom)",
        &[(JOINTS[1], g.sample.q_desired[1], joint_color(1))],
        h.q_available,
    );
    pump_gauge_ui(
        ui,
        "Pump 2, line 2 (swing + stick)",
        &[
            (JOINTS[0], g.sample.q_desired[0], joint_color(0)),
            (JOINTS[2], g.sample.q_desired[2], joint_color(2)),
        ],
        h.q_available,
    );
    crossover_ui(ui, &view.machine, h);
    pressures_ui(ui, g);
    braking_ui(ui, &view.machine.hydraulics, &g.sample);
    tip_margin_ui(ui, g.sample.tip_margin, view.planner.options.min_tip_margin);
    clearance_ui(ui, g.sample.clearance_m, view.planner.options.clearance_margin_m);
    pump_curve_ui(ui, &view.machine.hydraulics.pump.table.points().collect::<Vec<_>>(), g);
    // A plan timed by the optimal law (not by one λ): what it shows is that law, not a scaling.
    let optimal = !g.what_if && view.active.is_optimal_timing();
    factors_ui(ui, g, optimal);
    spools_ui(ui, &g.sample);
    if g.live {
        return;
    }
    ui.separator();
    ui.label(RichText::new("What-if: same timing, another payload").strong());
    ui.horizontal(|ui| {
        let mut on = state.what_if_on;
        let c1 = ui.checkbox(&mut on, "payload").changed();
        let c2 = ui
            .add(
                egui::DragValue::new(&mut state.what_if_kg)
                    .speed(50.0)
                    .range(0.0..=20_000.0)
                    .suffix(" kg"),
            )
            .changed();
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
            format!(
                "Infeasible: min k = {:.3}, needs λ = {:.2} (the pumps fall short where k < 1)",
                w.min_k, w.lambda
            )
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
pub(super) fn pump_gauge_ui(ui: &mut egui::Ui, title: &str, demand: &[(&str, f64, Color32)], available: f64) {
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
        p.rect_filled(
            egui::Rect::from_min_size(egui::pos2(x, rect.top() + 3.0), egui::vec2(w, rect.height() - 6.0)),
            0.0,
            *c,
        );
        x += w;
    }
    let xa = rect.left() + (available / full) as f32 * rect.width();
    p.line_segment(
        [egui::pos2(xa, rect.top()), egui::pos2(xa, rect.bottom())],
        egui::Stroke::new(3.0, AVAILABLE),
    );
    let short = total > available * (1.0 + 1e-6);
    let parts: Vec<String> = demand.iter().map(|d| format!("{} {:.0}", d.0, lpm(d.1))).collect();
    let text = format!(
        "demand {:.0} ({}) / available {:.0} L/min",
        lpm(total),
        parts.join(" + "),
        lpm(available)
    );
    ui.label(RichText::new(text).color(if short { BAD } else { ui.visuals().text_color() }));
}

pub(super) fn pressures_ui(ui: &mut egui::Ui, g: &GaugeReading) {
    let h = &g.sample.hydraulics;
    ui.label(
        RichText::new(format!(
            "P1 {:.1} MPa   P2 {:.1} MPa   P1+P2 {:.1} MPa",
            mpa(h.p1),
            mpa(h.p2),
            mpa(g.p_sum)
        ))
        .monospace(),
    );
}

/// Each actuator's outlet pressure against its port relief (what brakes an overrunning load),
/// and the oil the make-up valves feed from tank where the outlet holds the load back.
pub(super) fn braking_ui(ui: &mut egui::Ui, hyd: &hydroplan_core::hydraulics::Hydraulics, s: &Sample) {
    ui.label(RichText::new("Outlet pressure (braking) against the port relief").strong())
        .on_hover_text(
            "Where a load runs ahead of the oil (a swing slowing down, a stick swinging down), \
             the valve's outlet holds it back: this is that pressure, limited by each port's \
             relief valve",
        );
    let reliefs = [hyd.swing.relief, hyd.boom.port_relief, hyd.stick.port_relief];
    for (j, v) in s.hydraulics.valves.iter().enumerate() {
        let share = (v.p_out / reliefs[j]).clamp(0.0, 1.0);
        ui.horizontal(|ui| {
            ui.label(
                RichText::new(format!("{:<5}", JOINTS[j]))
                    .monospace()
                    .color(joint_color(j)),
            );
            ui.add(
                egui::ProgressBar::new(share as f32)
                    .fill(if share > 0.95 { BAD } else { joint_color(j) })
                    .desired_width(120.0),
            );
            ui.label(format!("{:.1} of {:.1} MPa", mpa(v.p_out), mpa(reliefs[j])));
        });
    }
    let makeup: f64 = s.hydraulics.valves.iter().map(|v| v.q_makeup).sum();
    if makeup > 0.0 {
        ui.label(format!("make-up valves feed {:.0} L/min from tank", lpm(makeup)));
    }
}

/// The pump limit curve Q = f(P1 + P2) and where the motion is on it now (Fig. 3.3).
pub(super) fn pump_curve_ui(ui: &mut egui::Ui, curve: &[(f64, f64)], g: &GaugeReading) {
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
            pu.line(
                Line::new("pump limit", PlotPoints::from(pts))
                    .color(AVAILABLE)
                    .width(2.0),
            );
            pu.points(
                Points::new("available now", vec![[mpa(g.p_sum), lpm(h.q_available)]])
                    .radius(6.0)
                    .color(Color32::from_rgb(200, 0, 120)),
            );
            pu.points(
                Points::new("needed now", vec![[mpa(g.p_sum), lpm(h.q_need)]])
                    .radius(4.0)
                    .shape(egui_plot::MarkerShape::Diamond)
                    .color(Color32::from_rgb(40, 90, 200)),
            );
        });
}

/// k1, k2, k of the sample, and the time scaling of the motion: λ = 1 / min k for a motion
/// timed by one λ (the thesis's), none for the optimal timing (`optimal`), whose speed varies.
pub(super) fn factors_ui(ui: &mut egui::Ui, g: &GaugeReading, optimal: bool) {
    let h = &g.sample.hydraulics;
    let big = |v: f64, name: &str| {
        let c = if v < 1.0 - 1e-9 { BAD } else { Color32::DARK_GREEN };
        RichText::new(format!("{name} {v:.3}")).size(18.0).color(c).strong()
    };
    ui.horizontal(|ui| {
        ui.label(big(h.k1, "k1"))
            .on_hover_text("availability: no flow above the pumps' (3.8–3.10)");
        ui.label(big(h.k2, "k2"))
            .on_hover_text("priority: swing before stick on line 2 (3.11)");
        ui.label(big(h.k, "k")).on_hover_text("k = k1 k2");
    });
    if g.live {
        ui.label(
            RichText::new("k of the levers' demand against the pump flow at the pressures it needs (3.8–3.11)").small(),
        );
        return;
    }
    if optimal {
        ui.label(
            RichText::new("optimal timing: k = 1 at every sample, no one λ")
                .size(16.0)
                .color(Color32::DARK_GREEN),
        )
        .on_hover_text(
            "the speed along the spline varies so that some limit is reached at most instants; \
             the constant scaling (one λ, Sec. 3.2.2) is the slower motion of `--timing constant`",
        );
        return;
    }
    let lc = if g.lambda > 1.0 + 1e-9 {
        BAD
    } else {
        Color32::DARK_GREEN
    };
    ui.label(
        RichText::new(format!("λ = 1 / min k = {:.3}", g.lambda))
            .size(16.0)
            .color(lc),
    )
    .on_hover_text("time scaling that makes the whole motion feasible (Sec. 3.2.2)");
}

/// Spool displacement of each valve, 0 (closed) to 1 (fully open), in the joint colours.
pub(super) fn spools_ui(ui: &mut egui::Ui, s: &Sample) {
    ui.label(RichText::new("Spool displacement").strong());
    for (j, v) in s.hydraulics.valves.iter().enumerate() {
        ui.horizontal(|ui| {
            ui.label(
                RichText::new(format!("{:<5}", JOINTS[j]))
                    .monospace()
                    .color(joint_color(j)),
            );
            ui.add(
                egui::ProgressBar::new(v.spool.clamp(0.0, 1.0) as f32)
                    .fill(joint_color(j))
                    .text(format!("{:.2}", v.spool))
                    .desired_width(220.0),
            );
        });
    }
}

/// Flow crossing between the lines through the cross-over valves (Sec. 2.1): pump 2's flow into
/// the boom, pump 1's into the stick. Shown when the circuit has them switched on.
pub(super) fn crossover_ui(
    ui: &mut egui::Ui,
    machine: &hydroplan_core::Machine,
    h: &hydroplan_core::hydraulics::OperatingPoint,
) {
    let q = h.crossover.q;
    if !machine.hydraulics.crossover.as_ref().is_some_and(|c| c.enabled) && q.iter().all(|v| v.abs() < 1e-9) {
        return;
    }
    ui.label(RichText::new("Cross-over (flow between the lines)").strong());
    for (text, v, j) in [("pump 2 → boom", q[0], 1), ("pump 1 → stick", q[1], 2)] {
        ui.horizontal(|ui| {
            ui.label(RichText::new(format!("{text:<15}")).monospace().color(joint_color(j)));
            let frac = (v / h.q_available.max(1e-9)).clamp(0.0, 1.0) as f32;
            ui.add(
                egui::ProgressBar::new(frac)
                    .fill(joint_color(j))
                    .text(format!("{:.0} L/min", lpm(v)))
                    .desired_width(200.0),
            );
        });
    }
}

/// The tip-over stability margin now: 1 = fully stable, 0 = on a tipping line, below 0 tips.
pub(super) fn tip_margin_ui(ui: &mut egui::Ui, margin: f64, min: Option<f64>) {
    let floor = min.unwrap_or(0.0);
    // Light fills, so the value written on the bar stays readable.
    let c = if margin < floor - 1e-9 {
        Color32::from_rgb(240, 110, 110)
    } else if margin < floor + 0.1 {
        Color32::from_rgb(245, 190, 90)
    } else {
        Color32::from_rgb(130, 205, 130)
    };
    ui.horizontal(|ui| {
        ui.label(RichText::new("tip margin").strong().color(TIP));
        ui.add(egui::ProgressBar::new(margin.clamp(0.0, 1.0) as f32).fill(c).text(format!("{margin:.2}")).desired_width(150.0))
            .on_hover_text("1 = the load passes through the middle of the tracks' footprint, 0 = on a tipping line (ZMP margin over the tipping lines)");
        ui.label(match min {
            Some(m) => format!("least allowed {m:.2}"),
            None => "no constraint".into(),
        });
    });
}

/// The least distance from any arm part to the work cell (obstacles, ground, the tracks) now.
pub(super) fn clearance_ui(ui: &mut egui::Ui, clearance_m: f64, margin_m: f64) {
    if !clearance_m.is_finite() {
        return;
    }
    let c = if clearance_m < margin_m - 1e-9 {
        BAD
    } else if clearance_m < 2.0 * margin_m {
        WARN
    } else {
        Color32::DARK_GREEN
    };
    ui.label(RichText::new(format!("clearance {clearance_m:.2} m (margin {margin_m:.2} m)")).color(c))
        .on_hover_text(
            "least distance from the upper structure, boom, stick or grapple to an obstacle, the ground or the tracks",
        );
}

/// The nearest virtual fence to the drawn arm and its distance (red past it, amber within the
/// braking distance).
fn fence_gauge_ui(ui: &mut egui::Ui, view: &View) {
    if let Some(e) = &view.fences.error {
        ui.colored_label(BAD, format!("fences: {e}"));
    }
    let Some(near) = &view.fences.nearest else {
        return;
    };
    let braking = view.machine.0.fence_defaults.braking_distance_m;
    let color = if near.distance_m < 0.0 {
        BAD
    } else if near.distance_m < braking {
        WARN
    } else {
        Color32::from_rgb(20, 120, 40)
    };
    ui.colored_label(
        color,
        format!(
            "nearest fence: {} {:.2} m from the {}",
            near.name, near.distance_m, near.link
        ),
    );
}
