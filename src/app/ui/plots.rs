//! The plots under the 3D view (egui_plot), with a cursor at the playback time.

use bevy_egui::egui::{self, Color32, RichText};
use egui_plot::{HLine, Legend, Line, LineStyle, Plot, PlotPoints, VLine};
use hydroplan_core::{Sample, Trajectory};

use crate::units::{deg, lpm, mpa};

use super::compare_panel::comparison_overlay_ui;
use super::{AVAILABLE, CLEARANCE, JOINTS, LINE2, TIP, UiState, View, color32, joint_color};
use crate::palette;

/// The samples the gauges and plots show: the what-if's when one is on, else the plan's.
pub(super) fn shown_samples<'a>(view: &'a View) -> &'a [Sample] {
    match (&view.what_if.current, &view.active.plan) {
        (Some(w), _) => &w.samples,
        (None, Some(p)) => p.samples(),
        _ => &[],
    }
}

pub(super) fn plots_ui(ui: &mut egui::Ui, view: &View, state: &mut UiState) {
    let samples = shown_samples(view);
    let t = view.playback.t;
    let h = (ui.available_height() - 30.0).max(120.0);
    let w = (ui.available_width() / 4.0 - 8.0).max(150.0);
    ui.horizontal(|ui| {
        ui.vertical(|ui| {
            ui.horizontal(|ui| {
                for (i, name) in ["position (deg)", "velocity (deg/s)", "acceleration (deg/s²)"]
                    .iter()
                    .enumerate()
                {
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
            ui.label(RichText::new("Scaling factors k1, k2, k; tip margin; clearance").strong());
            ui.set_width(w);
            k_plot_ui(ui, samples, t, h, view.planner.options.min_tip_margin);
        });
        ui.vertical(|ui| {
            ui.horizontal(|ui| {
                ui.selectable_value(&mut state.overlay, 0, "timings");
                ui.selectable_value(&mut state.overlay, 1, "payload vs none");
                ui.selectable_value(&mut state.overlay, 2, "comparison");
            });
            ui.set_width(w);
            match state.overlay {
                0 => scaling_overlay_ui(ui, view, t, h),
                1 => payload_overlay_ui(ui, view, t, h),
                _ => comparison_overlay_ui(ui, view, t, h),
            }
        });
    });
}

/// Small, see-through legends, so the curves stay readable on small plots.
pub(super) fn legend() -> Legend {
    Legend::default()
        .text_style(egui::TextStyle::Small)
        .background_alpha(0.55)
        .follow_insertion_order(true)
}

/// A colour key above a plot, in place of a legend drawn over its curves: each entry a short
/// stroke ("—" solid, "- -" dashed) and its name, in the curve's colour. Returns the height it
/// took, which the plot below gives up.
pub(super) fn key_ui(ui: &mut egui::Ui, entries: &[(&str, Color32, bool)]) -> f32 {
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 8.0;
        for (name, color, dashed) in entries {
            let stroke = if *dashed { "- -" } else { "—" };
            ui.label(RichText::new(format!("{stroke} {name}")).small().color(*color));
        }
    })
    .response
    .rect
    .height()
        + ui.spacing().item_spacing.y
}

pub(super) fn cursor(t: f64) -> VLine {
    VLine::new("", t).color(color32(palette::CURSOR)).width(1.5)
}

/// θ, θ̇ or θ̈ of each joint over the motion, in the joint's colour.
pub(super) fn joint_plot_ui(ui: &mut egui::Ui, samples: &[Sample], quantity: usize, t: f64, height: f32) {
    Plot::new("joints")
        .height(height)
        .legend(legend())
        .x_axis_label("t (s)")
        .allow_scroll(false)
        .show(ui, |pu| {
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
                pu.line(
                    Line::new(JOINTS[j], PlotPoints::from(pts))
                        .color(joint_color(j))
                        .width(2.0),
                );
            }
            pu.vline(cursor(t));
        });
}

/// Q_d of each actuator, the line-2 sum and the available pump flow (Figs. 4.18, 4.19, 4.25).
pub(super) fn flow_plot_ui(ui: &mut egui::Ui, samples: &[Sample], t: f64, height: f32) {
    let key = key_ui(
        ui,
        &[
            ("Q swing", joint_color(0), false),
            ("Q boom", joint_color(1), false),
            ("Q stick", joint_color(2), false),
            ("line 2 = swing + stick", LINE2, true),
            ("available (each pump)", AVAILABLE, false),
        ],
    );
    Plot::new("flows")
        .height((height - key).max(60.0))
        .x_axis_label("t (s)")
        .allow_scroll(false)
        .show(ui, |pu| {
            for j in 0..3 {
                let pts: Vec<[f64; 2]> = samples.iter().map(|s| [s.t, lpm(s.q_desired[j])]).collect();
                pu.line(
                    Line::new(format!("Q {}", JOINTS[j]), PlotPoints::from(pts))
                        .color(joint_color(j))
                        .width(2.0),
                );
            }
            let line2: Vec<[f64; 2]> = samples
                .iter()
                .map(|s| [s.t, lpm(s.q_desired[0] + s.q_desired[2])])
                .collect();
            pu.line(
                Line::new("line 2 (swing + stick)", PlotPoints::from(line2))
                    .color(LINE2)
                    .style(LineStyle::dashed_loose())
                    .width(1.5),
            );
            let avail: Vec<[f64; 2]> = samples.iter().map(|s| [s.t, lpm(s.hydraulics.q_available)]).collect();
            pu.line(
                Line::new("available Q (each pump)", PlotPoints::from(avail))
                    .color(AVAILABLE)
                    .width(2.5),
            );
            pu.vline(cursor(t));
        });
}

/// k1's colour in the factors plot.
const K1: Color32 = color32(palette::K1);
/// k2's colour in the factors plot.
const K2: Color32 = color32(palette::K2);

/// k1 (availability), k2 (priority) and k = k1 k2 over the motion (Fig. 4.20, 4.27).
/// With the tip-over margin of each sample (1 = resultant through the footprint's centre, 0 = on
/// a tipping line) and the planner's minimum: both live on the same 0…1 scale as k.
pub(super) fn k_plot_ui(ui: &mut egui::Ui, samples: &[Sample], t: f64, height: f32, min_tip: Option<f64>) {
    let key = key_ui(
        ui,
        &[
            ("k1 availability", K1, false),
            ("k2 priority", K2, false),
            ("k", AVAILABLE, false),
            ("tip margin", TIP, true),
            ("clearance m", CLEARANCE, false),
        ],
    );
    Plot::new("k")
        .height((height - key).max(60.0))
        .x_axis_label("t (s)")
        .include_y(0.0)
        .include_y(1.1)
        .allow_scroll(false)
        .show(ui, |pu| {
            let series = [
                ("k1 availability", 0usize, K1),
                ("k2 priority", 1, K2),
                ("k = k1 k2", 2, AVAILABLE),
            ];
            for (name, i, c) in series {
                let pts: Vec<[f64; 2]> = samples
                    .iter()
                    .map(|s| {
                        let h = &s.hydraulics;
                        [s.t, [h.k1, h.k2, h.k][i]]
                    })
                    .collect();
                pu.line(
                    Line::new(name, PlotPoints::from(pts))
                        .color(c)
                        .width(if i == 2 { 2.5 } else { 1.5 }),
                );
            }
            pu.hline(
                HLine::new("k = 1", 1.0)
                    .color(Color32::GRAY)
                    .style(LineStyle::dashed_dense()),
            );
            let tip: Vec<[f64; 2]> = samples.iter().map(|s| [s.t, s.tip_margin]).collect();
            // Clearance to the work cell (m), on the same axis: a value below 1 m reads directly.
            let clear: Vec<[f64; 2]> = samples
                .iter()
                .filter(|s| s.clearance_m.is_finite())
                .map(|s| [s.t, s.clearance_m.min(1.5)])
                .collect();
            if !clear.is_empty() {
                pu.line(
                    Line::new("clearance (m, ≤ 1.5 shown)", PlotPoints::from(clear))
                        .color(CLEARANCE)
                        .width(1.5),
                );
            }
            pu.line(
                Line::new("tip margin", PlotPoints::from(tip))
                    .color(TIP)
                    .width(1.5)
                    .style(LineStyle::dashed_loose()),
            );
            if let Some(m) = min_tip {
                pu.hline(
                    HLine::new("least tip margin allowed", m)
                        .color(TIP)
                        .style(LineStyle::dotted_dense()),
                );
            }
            pu.vline(cursor(t));
        });
}

pub(super) fn trajectory_velocities(tr: &Trajectory, n: usize, j: usize) -> Vec<[f64; 2]> {
    let d = tr.duration();
    (0..=n)
        .map(|i| {
            let t = d * i as f64 / n as f64;
            [t, deg(tr.at(t).vel[j])]
        })
        .collect()
}

/// Joint velocities of two timings of the plan's path. For a plan timed by one λ (the thesis's,
/// Fig. 4.22): the planner's V0' unscaled and scaled by λ. For the optimal timing: the motion
/// shown against the constant scaling of the same spline. With a what-if payload: the plan's
/// timing and the same path slowed by λ = 1/min k (Fig. 4.29).
pub(super) fn scaling_overlay_ui(ui: &mut egui::Ui, view: &View, t: f64, height: f32) {
    // The optimal timing: its own samples' velocities beside the constant scaling's.
    let optimal: Option<(Vec<Sample>, Trajectory)> = match (&view.active.plan, &view.what_if.current) {
        (Some(p), None) if view.active.is_optimal_timing() => Some((p.samples().to_vec(), p.trajectory.clone())),
        _ => None,
    };
    let pair: Option<(Trajectory, Trajectory, f64)> =
        match (&view.active.plan, &view.what_if.current, &view.active.unscaled) {
            (Some(p), Some(w), _) => Some((p.trajectory.clone(), p.trajectory.scaled(w.lambda), w.lambda)),
            (Some(p), None, Some(u)) => Some((u.clone(), u.scaled(p.lambda_v0), p.lambda_v0)),
            _ => None,
        };
    let (dashed, solid) = match (&optimal, &pair) {
        (Some(_), _) => ("constant λ", "optimal (shown)"),
        (None, Some((_, _, lambda))) if view.what_if.current.is_some() => {
            ("plan's timing", if *lambda > 1.0 { "slowed by λ" } else { "λ = 1" })
        }
        _ => ("unscaled V0'", "scaled λV0'"),
    };
    let key = key_ui(
        ui,
        &[
            ("swing", joint_color(0), false),
            ("boom", joint_color(1), false),
            ("stick", joint_color(2), false),
            (dashed, Color32::GRAY, true),
            (solid, Color32::GRAY, false),
        ],
    );
    Plot::new("scaling")
        .height((height - key).max(60.0))
        .x_axis_label("t (s)")
        .y_axis_label("deg/s")
        .allow_scroll(false)
        .show(ui, |pu| {
            if let Some((samples, constant)) = &optimal {
                for j in 0..3 {
                    pu.line(
                        Line::new(
                            format!("{} constant λ", JOINTS[j]),
                            PlotPoints::from(trajectory_velocities(constant, 300, j)),
                        )
                        .color(joint_color(j))
                        .style(LineStyle::dashed_loose())
                        .width(1.5),
                    );
                    let pts: Vec<[f64; 2]> = samples.iter().map(|s| [s.t, s.state.vel[j].to_degrees()]).collect();
                    pu.line(
                        Line::new(format!("{} optimal (shown)", JOINTS[j]), PlotPoints::from(pts))
                            .color(joint_color(j))
                            .width(2.0),
                    );
                }
            } else if let Some((unscaled, scaled, lambda)) = &pair {
                for j in 0..3 {
                    pu.line(
                        Line::new(
                            format!("{} unscaled", JOINTS[j]),
                            PlotPoints::from(trajectory_velocities(unscaled, 300, j)),
                        )
                        .color(joint_color(j))
                        .style(LineStyle::dashed_loose())
                        .width(1.5),
                    );
                    pu.line(
                        Line::new(
                            format!("{} scaled λ={lambda:.2}", JOINTS[j]),
                            PlotPoints::from(trajectory_velocities(scaled, 300, j)),
                        )
                        .color(joint_color(j))
                        .width(2.0),
                    );
                }
            }
            pu.vline(cursor(t));
        });
}

/// Available pump flow and P1 + P2 with this payload against another (Fig. 4.23): the plan
/// against 0 kg, or against the what-if payload.
pub(super) fn payload_overlay_ui(ui: &mut egui::Ui, view: &View, t: f64, height: f32) {
    let Some(plan) = &view.active.plan else {
        Plot::new("payload").height(height).show(ui, |pu| pu.vline(cursor(t)));
        return;
    };
    let other: Option<(String, &[Sample])> = match (&view.what_if.current, view.active.unloaded.is_empty()) {
        (Some(w), _) => Some((format!("{:.0} kg", w.payload_kg), &w.samples)),
        (None, false) => Some(("0 kg".into(), &view.active.unloaded)),
        _ => None,
    };
    Plot::new("payload")
        .height(height)
        .legend(legend())
        .x_axis_label("t (s)")
        .y_axis_label("L/min · MPa")
        .allow_scroll(false)
        .show(ui, |pu| {
            let mut series = vec![(format!("{:.0} kg", plan.payload_kg), plan.samples(), false)];
            if let Some((name, s)) = &other {
                series.push((name.clone(), s, true));
            }
            for (name, s, dashed) in series {
                let style = if dashed {
                    LineStyle::dashed_loose()
                } else {
                    LineStyle::Solid
                };
                let q: Vec<[f64; 2]> = s.iter().map(|s| [s.t, lpm(s.hydraulics.q_available)]).collect();
                let p: Vec<[f64; 2]> = s
                    .iter()
                    .map(|s| [s.t, mpa(s.hydraulics.p1 + s.hydraulics.p2)])
                    .collect();
                pu.line(
                    Line::new(format!("available Q, {name} (L/min)"), PlotPoints::from(q))
                        .color(AVAILABLE)
                        .style(style)
                        .width(2.0),
                );
                pu.line(
                    Line::new(format!("P1+P2, {name} (MPa)"), PlotPoints::from(p))
                        .color(color32(palette::PRESSURE))
                        .style(style)
                        .width(2.0),
                );
            }
            pu.vline(cursor(t));
        });
}
