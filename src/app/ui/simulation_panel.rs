//! The simulation panel: the dynamic twin on or off and its feedback, the grapple's deviation
//! now (mm) and its trace over the motion, and the energy and fuel of the plan, of the
//! simulated flight and of the operator's last recorded run.

use bevy_egui::egui::{self, Color32, RichText};
use egui_plot::{Line, Plot, PlotPoints, VLine};
use hydroplan_core::twin::Feedback;

use crate::app::simulation::{SimulationCommand, SimulationStatus};
use crate::app::teleop::Recording;
use crate::units::mpa;

use super::{BAD, Out, View};

/// Deviation above which the gauge warns (mm): a grapple this far off misses a truck's bed.
const DEVIATION_WARN_MM: f64 = 100.0;

pub(super) fn simulation_panel(ui: &mut egui::Ui, view: &View, out: &mut Out) {
    ui.heading("Simulation");
    let sim = &*view.sim;
    let mut on = sim.enabled;
    if ui
        .checkbox(&mut on, "Simulate (dynamic twin)")
        .on_hover_text(
            "Fly each plan through the machine with its oil compressibility, valve lags, pump \
             regulator and relief valves (ours: the thesis plans on the steady state); the \
             simulated arm is drawn orange beside the planned one",
        )
        .changed()
    {
        out.sim.write(SimulationCommand::SetEnabled(on));
    }
    if sim.enabled {
        ui.horizontal(|ui| {
            ui.label("Spools:");
            for (f, name, tip) in [
                (Feedback::None, "open loop", "the plan's open-loop valve voltages alone"),
                (
                    Feedback::Pi,
                    "PI on the angles",
                    "plus a PI correction of each spool on its joint's angle",
                ),
                (
                    Feedback::Track,
                    "tracking",
                    "the open-loop voltages as feedforward of a tracking controller on the joints' angles, velocities and pressures",
                ),
            ] {
                if ui
                    .selectable_label(sim.feedback == f, name)
                    .on_hover_text(tip)
                    .clicked()
                    && sim.feedback != f
                {
                    out.sim.write(SimulationCommand::SetFeedback(f));
                }
            }
        });
    }
    match &sim.status {
        SimulationStatus::Off if sim.enabled => {
            ui.label("Plan the path to fly it.");
        }
        SimulationStatus::Off => {}
        SimulationStatus::Running => {
            ui.label("flying the plan…");
        }
        SimulationStatus::Failed(reason) => {
            ui.colored_label(BAD, format!("simulation failed: {reason}"));
        }
        SimulationStatus::Done(f) => {
            if let Some(s) = sim.sample_at(view.playback.t) {
                let mm = s.contour_m * 1e3;
                let color = if mm > DEVIATION_WARN_MM {
                    BAD
                } else {
                    Color32::from_rgb(20, 120, 40)
                };
                ui.label(
                    RichText::new(format!("{mm:.0} mm off the path at t = {:.2} s", s.t))
                        .strong()
                        .size(16.0)
                        .color(color),
                );
            }
            ui.label(RichText::new(f.summary()).strong());
            ui.label(format!(
                "off the path: max {:.0} mm, rms {:.0} mm; rests {:.0} mm from the last knot{}",
                f.max_contour_m * 1e3,
                f.rms_contour_m * 1e3,
                f.end_error_m * 1e3,
                f.arrival_time_s
                    .map_or(" (never comes to rest there)".to_string(), |t| format!(
                        ", arrives at {t:.2} s"
                    ))
            ))
            .on_hover_text(
                "Off the path: the grapple's distance to the planned path (not to where the plan is at \
                 the same instant, which a machine that runs a little late would exaggerate)",
            );
            ui.label(format!(
                "behind the plan's clock: max {:.0} mm, at its end {:.0} mm; swing overrun {:.1}°; highest pressure {:.1} MPa",
                f.max_deviation_m * 1e3,
                f.end_deviation_m * 1e3,
                f.swing_overrun_rad.to_degrees(),
                mpa(f.max_pressure_pa)
            ));
            if f.makeup_s > 0.0 || f.port_relief_s > 0.0 {
                ui.label(
                    RichText::new(format!(
                        "make-up valves feed the braking actuators for {:.1} s; port reliefs open for {:.1} s",
                        f.makeup_s, f.port_relief_s
                    ))
                    .small(),
                );
            }
            deviation_trace_ui(ui, f, view.playback.t);
        }
    }
    ui.label(RichText::new("Energy and fuel").strong());
    egui::Grid::new("energy").num_columns(3).show(ui, |ui| {
        if let Some(e) = &sim.plan_energy {
            ui.label("plan (steady state)");
            ui.label(format!("{:.0} kJ", e.energy_kj));
            ui.label(format!("{:.1} g", e.fuel_g));
            ui.end_row();
        }
        if let SimulationStatus::Done(f) = &sim.status {
            ui.label("simulated flight");
            ui.label(format!("{:.0} kJ", f.energy.pump_work_j / 1e3));
            ui.label(format!("{:.1} g", f.fuel_g(&view.machine.0.engine)));
            ui.end_row();
        }
        if let Recording::Done {
            energy_j,
            fuel_g,
            operator_s,
            ..
        } = &view.teleop.recording
        {
            ui.label(format!("operator's run ({operator_s:.1} s)"));
            ui.label(format!("{:.0} kJ", energy_j / 1e3));
            ui.label(format!("{fuel_g:.1} g"));
            ui.end_row();
        }
    });
    if let Some(e) = &sim.plan_energy {
        ui.label(
            RichText::new(format!(
                "{:.0} % of the plan's pump energy goes through the open centres",
                100.0 * e.share_open_centre()
            ))
            .small(),
        );
    }
}

/// The grapple's deviation over the motion (mm), with the playback time marked.
fn deviation_trace_ui(ui: &mut egui::Ui, f: &hydroplan_core::twin::Flight, t: f64) {
    let points: PlotPoints = f.samples.iter().map(|s| [s.t, s.deviation_m * 1e3]).collect();
    let contour: PlotPoints = f.samples.iter().map(|s| [s.t, s.contour_m * 1e3]).collect();
    Plot::new("deviation")
        .height(110.0)
        .x_axis_label("t (s)")
        .y_axis_label("deviation (mm)")
        .allow_scroll(false)
        .allow_drag(false)
        .include_y(0.0)
        .legend(super::plots::legend())
        .show(ui, |p| {
            p.line(Line::new("behind the plan's clock", points).color(Color32::from_rgb(240, 115, 15)));
            p.line(Line::new("off the path", contour).color(Color32::from_rgb(20, 120, 40)));
            p.vline(VLine::new("now", t).color(Color32::GRAY));
        });
}
