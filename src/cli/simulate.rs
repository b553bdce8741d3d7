//! `hydroplan simulate`: plans a preset as `plan` does, then flies the plan through the core's
//! dynamic twin and reports the grapple's deviation, the pressures and the pumps' energy.

use std::io::Write;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use hydroplan_core::twin::{Feedback, Flight, fly};

use super::plan_flags::{Files, PlanArgs, planned};

/// `simulate` arguments: `plan`'s, with --csv and --json for the simulation's output.
#[derive(Debug, Args)]
pub(super) struct SimulateArgs {
    /// How the spools are driven: track (the default: the plan's open-loop voltages as
    /// feedforward of a tracking controller on the joints' angles, velocities and pressures,
    /// gains in the hydraulics file's [tracking]), none (the open-loop voltages alone) or pi
    /// (plus a PI correction of each spool on its joint's angle, gains in [feedback]).
    #[arg(long, value_enum, default_value_t = FeedbackArg::Track)]
    feedback: FeedbackArg,
    #[command(flatten)]
    plan: PlanArgs,
}

/// `--feedback` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum FeedbackArg {
    None,
    Pi,
    Track,
}

/// The simulation's CSV columns, one row per sample (units in the names).
pub const CSV_COLUMNS: &[&str] = &[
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
pub fn write_csv(flight: &Flight, mut w: impl Write) -> std::io::Result<()> {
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
pub fn to_json(flight: &Flight, fuel_g: f64, wall_ms: f64) -> serde_json::Value {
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

/// `hydroplan simulate`.
pub(super) fn simulate_cmd(files: &Files, a: &SimulateArgs) -> Result<()> {
    let (machine, preset, p) = planned(files, &a.plan)?;
    let feedback = match a.feedback {
        FeedbackArg::None => Feedback::None,
        FeedbackArg::Pi => Feedback::Pi,
        FeedbackArg::Track => Feedback::Track,
    };
    let started = Instant::now();
    let flight = fly(&machine, &p, feedback)?;
    let wall_ms = started.elapsed().as_secs_f64() * 1e3;
    let e = &flight.energy;
    let name = preset.name.clone().unwrap_or_else(|| a.plan.preset.clone());
    outln!("{name}")?;
    outln!(
        "  plan: {:.3} s, payload {} kg, {} timing; flown with feedback {}",
        p.duration(),
        p.payload_kg,
        p.timing.name(),
        feedback.name()
    )?;
    outln!(
        "  grapple deviation:  max {:.1} mm, rms {:.1} mm, at the end {:.1} mm",
        flight.max_deviation_m * 1e3,
        flight.rms_deviation_m * 1e3,
        flight.end_deviation_m * 1e3
    )?;
    let arrival = flight
        .arrival_time_s
        .map_or_else(|| "never".to_string(), |t| format!("at {t:.3} s"));
    outln!(
        "  contour deviation:  max {:.1} mm, rms {:.1} mm; arrival {arrival}; end error {:.1} mm{}; swing overrun {:.2} deg",
        flight.max_contour_m * 1e3,
        flight.rms_contour_m * 1e3,
        flight.end_error_m * 1e3,
        if flight.settled_at_s.is_some() {
            " (settled)"
        } else {
            " (not settled)"
        },
        flight.swing_overrun_rad.to_degrees()
    )?;
    outln!(
        "  make-up checks passing {:.2} s, port reliefs {:.2} s",
        flight.makeup_s,
        flight.port_relief_s
    )?;
    outln!(
        "  highest pressure:   {:.2} MPa ({:+.2} MPa from its relief setting)",
        flight.max_pressure_pa / 1e6,
        flight.max_over_relief_pa / 1e6
    )?;
    let share = |x: f64| {
        if e.pump_work_j > 0.0 {
            100.0 * x / e.pump_work_j
        } else {
            0.0
        }
    };
    let fuel = flight.fuel_g(&machine.engine);
    outln!("  pump energy:        {:.1} kJ, fuel {fuel:.1} g", e.pump_work_j / 1e3)?;
    outln!(
        "    lost in metering {:.1} kJ ({:.0} %), open centres {:.1} kJ ({:.0} %), relief {:.1} kJ ({:.0} %), return line {:.1} kJ ({:.0} %), damping {:.1} kJ ({:.0} %), make-up {:.2} kJ",
        e.metering_j / 1e3,
        share(e.metering_j),
        e.open_centres_j / 1e3,
        share(e.open_centres_j),
        e.relief_j / 1e3,
        share(e.relief_j),
        e.return_line_j / 1e3,
        share(e.return_line_j),
        e.damping_j / 1e3,
        share(e.damping_j),
        e.make_up_j / 1e3
    )?;
    outln!(
        "    stored: potential {:.1} kJ, kinetic {:.2} kJ, oil {:.2} kJ (balance residual {:.2e} of the pump work)",
        e.potential_j / 1e3,
        e.kinetic_j / 1e3,
        e.oil_stored_j / 1e3,
        if e.pump_work_j > 0.0 {
            e.residual_j() / e.pump_work_j
        } else {
            0.0
        }
    )?;
    outln!("  simulated in {wall_ms:.0} ms ({} solver steps)", flight.steps)?;
    if let Some(path) = &a.plan.csv {
        let f = std::fs::File::create(path).with_context(|| format!("cannot write {}", path.display()))?;
        write_csv(&flight, std::io::BufWriter::new(f)).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("  wrote {} ({} rows)", path.display(), flight.samples.len())?;
    }
    if let Some(path) = &a.plan.json {
        let text = serde_json::to_string_pretty(&to_json(&flight, fuel, wall_ms))?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("  wrote {}", path.display())?;
    }
    Ok(())
}
