//! A flown plan as the CLI reports it: the flight's samples as CSV and its summary as JSON, one
//! builder each, read by `simulate`, `plan --fly` and `route`, so that every command that flies a
//! plan writes the same keys from the same computation.

use std::io::Write;
use std::time::Instant;

use anyhow::Result;
use hydroplan_core::twin::{Feedback, Flight, fly};
use hydroplan_core::{Machine, Plan};

/// A plan flown through the dynamic twin, with the figures the JSON adds to the flight.
#[derive(Debug, Clone)]
pub(super) struct Flown {
    /// The flight.
    pub(super) flight: Flight,
    /// The engine's fuel for the pumps' work over the plan's motion (g).
    pub(super) fuel_g: f64,
    /// Wall-clock time of the simulation (ms).
    pub(super) wall_ms: f64,
}

impl Flown {
    /// Flies `plan` on `machine` with `feedback`, timing the simulation.
    pub(super) fn fly(machine: &Machine, plan: &Plan, feedback: Feedback) -> Result<Self> {
        let started = Instant::now();
        let flight = fly(machine, plan, feedback)?;
        let wall_ms = started.elapsed().as_secs_f64() * 1e3;
        let fuel_g = flight.fuel_g(&machine.engine);
        Ok(Flown {
            flight,
            fuel_g,
            wall_ms,
        })
    }

    /// The flight's summary as JSON ([`to_json`]).
    pub(super) fn to_json(&self) -> serde_json::Value {
        to_json(&self.flight, self.fuel_g, self.wall_ms)
    }
}

/// The simulation's CSV columns, one row per sample (units in the names).
pub(super) const CSV_COLUMNS: &[&str] = &[
    "t_s",
    "swing_deg",
    "boom_deg",
    "stick_deg",
    "x_m",
    "y_m",
    "z_m",
    "deviation_mm",
    "p1_mpa",
    "p2_mpa",
    "q_pump_lpm",
    "relief_lpm",
    "planned_x_m",
    "planned_y_m",
    "planned_z_m",
    "pump_power_kw",
    "max_pressure_mpa",
    "swing_spool",
    "boom_spool",
    "stick_spool",
    "swing_a_mpa",
    "swing_b_mpa",
    "boom_cap_mpa",
    "boom_rod_mpa",
    "stick_cap_mpa",
    "stick_rod_mpa",
    "contour_mm",
    "speed_m_s",
    "progress_s",
    "makeup_lpm",
    "port_relief_lpm",
];

/// Writes the flight's samples as CSV ([`CSV_COLUMNS`]).
pub(super) fn write_csv(flight: &Flight, mut w: impl Write) -> std::io::Result<()> {
    writeln!(w, "{}", CSV_COLUMNS.join(","))?;
    for s in &flight.samples {
        let row = [
            s.t,
            s.joints[0].to_degrees(),
            s.joints[1].to_degrees(),
            s.joints[2].to_degrees(),
            s.xyz[0],
            s.xyz[1],
            s.xyz[2],
            s.deviation_m * 1e3,
            s.p1 / 1e6,
            s.p2 / 1e6,
            s.q_pump * 60_000.0,
            s.relief_flow * 60_000.0,
            s.planned_xyz[0],
            s.planned_xyz[1],
            s.planned_xyz[2],
            s.pump_power_w / 1e3,
            s.max_pressure / 1e6,
            s.spools[0],
            s.spools[1],
            s.spools[2],
            s.chambers[0] / 1e6,
            s.chambers[1] / 1e6,
            s.chambers[2] / 1e6,
            s.chambers[3] / 1e6,
            s.chambers[4] / 1e6,
            s.chambers[5] / 1e6,
            s.contour_m * 1e3,
            s.speed_m_s,
            s.progress_s,
            s.makeup_flow * 60_000.0,
            s.port_relief_flow * 60_000.0,
        ];
        let text: Vec<String> = row.iter().map(|v| format!("{v:.6}")).collect();
        writeln!(w, "{}", text.join(","))?;
    }
    w.flush()
}

/// The flight's summary as JSON: the contract keys first, then the energy account.
pub(super) fn to_json(flight: &Flight, fuel_g: f64, wall_ms: f64) -> serde_json::Value {
    let e = &flight.energy;
    serde_json::json!({
        "motion_time_s": flight.motion_time_s,
        "max_deviation_mm": flight.max_deviation_m * 1e3,
        "rms_deviation_mm": flight.rms_deviation_m * 1e3,
        "end_deviation_mm": flight.end_deviation_m * 1e3,
        "max_pressure_mpa": flight.max_pressure_pa / 1e6,
        "energy_kj": e.pump_work_j / 1e3,
        "fuel_g": fuel_g,
        "feedback": flight.feedback.name(),
        "max_over_relief_mpa": flight.max_over_relief_pa / 1e6,
        "energy_budget_j": e,
        "energy_balance_residual_j": e.residual_j(),
        "solver_steps": flight.steps,
        "simulation_ms": wall_ms,
        "samples": flight.samples.len(),
        "max_contour_mm": flight.max_contour_m * 1e3,
        "rms_contour_mm": flight.rms_contour_m * 1e3,
        "arrival_time_s": flight.arrival_time_s,
        "settled_at_s": flight.settled_at_s,
        "end_error_mm": flight.end_error_m * 1e3,
        "swing_overrun_deg": flight.swing_overrun_rad.to_degrees(),
        "makeup_samples": flight.makeup_samples,
        "port_relief_samples": flight.port_relief_samples,
        "makeup_s": flight.makeup_s,
        "port_relief_s": flight.port_relief_s,
    })
}
