//! `hydroplan study energy`: the time–fuel study of a plan's motion (the core's
//! `energy::study`), printed as a table on stdout, progress on stderr.

use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};
use clap::Args;
use hydroplan_core::energy::{EnergyStudyRow, study_energy};

use crate::cli::plan_flags::{Files, PlanArgs, plan_from_args, plan_request};

/// `study energy` arguments: every `plan` flag (its --json writes the study), and the stretches.
#[derive(Debug, Args)]
pub(in crate::cli) struct EnergyStudyArgs {
    #[command(flatten)]
    plan: PlanArgs,
    /// Stretches σ of the minimum time (each at least 1).
    #[arg(long, value_name = "S,…", value_delimiter = ',', default_value = "1.0,1.1,1.25,1.5")]
    stretch: Vec<f64>,
}

/// Plans the preset as `plan` would, then the study at each stretch.
pub(super) fn study_energy_cmd(files: &Files, a: &EnergyStudyArgs) -> Result<()> {
    if let Some(s) = a.stretch.iter().find(|s| !(**s >= 1.0 && s.is_finite())) {
        bail!("--stretch {s}: every stretch must be a number of at least 1 (σ times the minimum time)");
    }
    let (machine, preset, req) = plan_request(files, &a.plan)?;
    let p = plan_from_args(&machine, &req, &a.plan)?;
    eprintln!(
        "minimum time {:.3} s; least-energy timing at {} stretches ...",
        p.duration(),
        a.stretch.len()
    );
    let progress = |r: &EnergyStudyRow| eprintln!("  stretch {} done", r.stretch);
    let study = study_energy(&machine, &p, &a.stretch, &AtomicBool::new(false), &progress)?;
    outln!("{}", preset.name.clone().unwrap_or_else(|| a.plan.preset.clone()))?;
    outln!(
        "  payload {} kg, minimum time {:.3} s; least-energy graph {} grid points, {} edges",
        p.payload_kg,
        study.minimum_time_s,
        study.grid_points,
        study.edges
    )?;
    outln!(
        "{:>7} | {:>21} | {:>34} | {:>34}",
        "",
        "",
        "uniform stretch",
        "least-energy timing"
    )?;
    outln!(
        "{:>7} | {:>9} | {:>9} | {:>9} | {:>8} | {:>12} | {:>9} | {:>9} | {:>8} | {:>12}",
        "stretch",
        "T s",
        "T_le s",
        "E kJ",
        "fuel g",
        "open centre",
        "E kJ",
        "fuel g",
        "change",
        "open centre"
    )?;
    let mut csv = String::from(
        "stretch,baseline_motion_time_s,motion_time_s,baseline_energy_kj,baseline_fuel_g,energy_kj,fuel_g,baseline_share_open_centre,share_open_centre\n",
    );
    for r in &study.rows {
        outln!(
            "{:>7.3} | {:>9.3} | {:>9.3} | {:>9.1} | {:>8.1} | {:>10.1} % | {:>9.1} | {:>8.1} | {:>+6.1} % | {:>10.1} %",
            r.stretch,
            r.baseline_motion_time_s,
            r.motion_time_s,
            r.baseline_energy_kj,
            r.baseline_fuel_g,
            100.0 * r.baseline_share_open_centre,
            r.energy_kj,
            r.fuel_g,
            100.0 * (r.energy_kj / r.baseline_energy_kj - 1.0),
            100.0 * r.share_open_centre
        )?;
        csv.push_str(&format!(
            "{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}\n",
            r.stretch,
            r.baseline_motion_time_s,
            r.motion_time_s,
            r.baseline_energy_kj,
            r.baseline_fuel_g,
            r.energy_kj,
            r.fuel_g,
            r.baseline_share_open_centre,
            r.share_open_centre
        ));
    }
    if let Some(path) = &a.plan.csv {
        std::fs::write(path, csv).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("wrote {}", path.display())?;
    }
    if let Some(path) = &a.plan.json {
        let text = serde_json::to_string_pretty(&study)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        outln!("wrote {}", path.display())?;
    }
    Ok(())
}
