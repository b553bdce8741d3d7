//! `hydroplan simulate`: plans a preset as `plan` does, then flies the plan through the core's
//! dynamic twin and reports the grapple's deviation, the pressures and the pumps' energy.

use anyhow::{Context, Result};
use clap::Args;
use hydroplan_core::twin::Feedback;

use super::flight::{Flown, write_csv};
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

/// `hydroplan simulate`.
pub(super) fn simulate_cmd(files: &Files, a: &SimulateArgs) -> Result<()> {
    let (machine, preset, p) = planned(files, &a.plan)?;
    let feedback = match a.feedback {
        FeedbackArg::None => Feedback::None,
        FeedbackArg::Pi => Feedback::Pi,
        FeedbackArg::Track => Feedback::Track,
    };
    let flown = Flown::fly(&machine, &p, feedback)?;
    let (flight, fuel, wall_ms) = (&flown.flight, flown.fuel_g, flown.wall_ms);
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
        write_csv(flight, std::io::BufWriter::new(f)).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("  wrote {} ({} rows)", path.display(), flight.samples.len())?;
    }
    if let Some(path) = &a.plan.json {
        let text = serde_json::to_string_pretty(&flown.to_json())?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("  wrote {}", path.display())?;
    }
    Ok(())
}
