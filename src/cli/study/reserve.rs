//! `hydroplan study reserve`: the price of flying, a plan per reserve held back for the
//! feedback, each flown with the tracking controller (the core's `twin::study_reserve`).

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use hydroplan_core::twin::{ReserveRow, study_reserve};

use super::write_rows_json;
use crate::cli::plan_flags::{Common, Files, load, options, parse_reserve, preset_request};

/// `study reserve` arguments.
#[derive(Debug, Args)]
pub(in crate::cli) struct ReserveStudyArgs {
    /// Preset: a file, or a bundled name (`hydroplan presets` lists them).
    preset: String,
    /// Reserves to plan with, each a fraction of at least 0 and below 0.5.
    #[arg(long, value_name = "R,…", value_delimiter = ',', default_value = "0,0.05,0.1,0.2", value_parser = parse_reserve)]
    reserve: Vec<f64>,
    /// Payload (kg); overrides the preset's.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    payload: Option<f64>,
    /// Also write the study as JSON here: {"rows": [...]}.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    #[command(flatten)]
    common: Common,
}

/// Plans the preset with each reserve, flies each plan with `track`, prints a row per reserve.
pub(super) fn study_reserve_cmd(files: &Files, a: &ReserveStudyArgs) -> Result<()> {
    if a.reserve.is_empty() {
        bail!("--reserve needs at least one fraction");
    }
    let (machine, preset) = load(files, &a.preset)?;
    let payload = a.payload.unwrap_or(preset.payload_kg);
    let req = preset_request(&preset, payload, options(&a.common));
    eprintln!("planning and flying {} reserves ...", a.reserve.len());
    let progress = |r: &ReserveRow| eprintln!("  reserve {} done", r.reserve);
    let rows = study_reserve(&machine, &req, &a.reserve, &progress)?;
    outln!("{}", preset.name.clone().unwrap_or_else(|| a.preset.clone()))?;
    outln!("  payload {payload} kg, flown with the tracking controller")?;
    outln!(
        "{:>8} | {:>13} | {:>14} | {:>8} | {:>18} | {:>12}",
        "reserve",
        "motion time s",
        "arrival s",
        "late",
        "max contour mm",
        "end error mm"
    )?;
    let zero = rows.iter().find(|r| r.reserve == 0.0).and_then(|r| r.motion_time_s);
    for r in &rows {
        let (Some(motion), Some(contour), Some(end)) = (r.motion_time_s, r.max_contour_mm, r.end_error_mm) else {
            outln!(
                "{:>8.3} | cannot be planned: {}",
                r.reserve,
                r.error.as_deref().unwrap_or("no plan")
            )?;
            continue;
        };
        let (arrival, late) = match r.arrival_time_s {
            Some(t) => (format!("{t:.3}"), format!("{:+.1} %", 100.0 * (t / motion - 1.0))),
            None => ("never".to_string(), "-".to_string()),
        };
        outln!(
            "{:>8.3} | {:>13.3} | {:>14} | {:>8} | {:>18.1} | {:>12.1}",
            r.reserve,
            motion,
            arrival,
            late,
            contour,
            end
        )?;
    }
    if let Some(t0) = zero {
        outln!("  (late: the arrival against the row's own motion time; the zero-reserve plan takes {t0:.3} s)")?;
    }
    write_rows_json(a.json.as_deref(), &rows)
}
