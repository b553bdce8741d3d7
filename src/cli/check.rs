//! `hydroplan check`: the taught path checked without planning; exit code 1 when it has problems.

use anyhow::{Result, bail};
use clap::Args;
use hydroplan_core::PlanOptions;

use super::plan_flags::{Files, load, preset_request};

/// `check` arguments.
#[derive(Debug, Args)]
pub(super) struct CheckArgs {
    /// Preset: a file, or a bundled name (`hydroplan presets` lists them).
    preset: String,
    /// Payload at the grapple (kg); overrides the preset's.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    payload: Option<f64>,
}

/// `hydroplan check`: reach and limits of each knot, the path, the work cell.
pub(super) fn check_cmd(files: &Files, a: &CheckArgs) -> Result<()> {
    let (machine, preset) = load(files, &a.preset)?;
    let req = preset_request(&preset, a.payload.unwrap_or(preset.payload_kg), PlanOptions::default());
    let r = hydroplan_core::check_path(&machine, &req)?;
    outln!("{}", preset.name.clone().unwrap_or_else(|| a.preset.clone()))?;
    for (k, c) in r.knots.iter().enumerate() {
        match (&c.problem, &c.joints) {
            (Some(e), _) => outln!(
                "  knot {k} at ({:.2}, {:.2}, {:.2}) m: {e}",
                c.xyz[0],
                c.xyz[1],
                c.xyz[2]
            )?,
            (None, Some(q)) => outln!(
                "  knot {k} at ({:.2}, {:.2}, {:.2}) m: reachable, swing {:.1} boom {:.1} stick {:.1} deg",
                c.xyz[0],
                c.xyz[1],
                c.xyz[2],
                q[0].to_degrees(),
                q[1].to_degrees(),
                q[2].to_degrees()
            )?,
            (None, None) => outln!("  knot {k}: not checked")?,
        }
    }
    if let Some(e) = &r.path {
        outln!("  along the path: {e}")?;
    }
    match (&r.collision, r.least_clearance_m) {
        (Some(e), _) => outln!("  collision: {e}")?,
        (None, Some(c)) => outln!("  no collision: least clearance {c:.3} m over {} samples", r.samples)?,
        (None, None) => {}
    }
    if r.is_clean() {
        outln!("  clean")?;
        Ok(())
    } else {
        bail!("the taught path has the problems listed above")
    }
}
