//! `hydroplan figure`: plans as `plan` does, then draws one of the app's plots to a file.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use super::plan::write_exports;
use super::plan_flags::{Files, PlanArgs, planned};

/// `figure` arguments: `plan`'s, the plot, the file, the instant.
#[derive(Debug, Args)]
pub(super) struct FigureArgs {
    #[command(flatten)]
    plan: PlanArgs,
    /// The plot: flows (desired flows and pump flow), scaling (k1, k2, k, λ), velocities (joint
    /// velocities) or gauges (the state at --at as bars).
    #[arg(long, value_name = "NAME")]
    plot: crate::figure::PlotKind,
    /// The file to write: .png (1280×720 pixels) or .svg.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Instant (s) the gauges show, or the time plots' cursor; default for gauges: the busiest
    /// instant (the most flow demanded of one pump).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    at: Option<f64>,
}

/// `figure`: the plan, then the plot; the file's extension is checked before planning.
pub(super) fn figure_cmd(files: &Files, a: &FigureArgs) -> Result<()> {
    crate::figure::Format::of(&a.out)?;
    let (machine, preset, p) = planned(files, &a.plan)?;
    let name = preset.name.clone().unwrap_or_else(|| a.plan.preset.clone());
    let drawn = crate::figure::draw(a.plot, &p, &machine, &name, a.at, &a.out)?;
    match drawn.at_s {
        Some(t) if drawn.busiest => outln!(
            "wrote {} ({} at t = {t:.3} s, the busiest instant)",
            a.out.display(),
            a.plot
        )?,
        Some(t) => outln!("wrote {} ({} at t = {t:.3} s)", a.out.display(), a.plot)?,
        None => outln!("wrote {} ({})", a.out.display(), a.plot)?,
    }
    write_exports(&machine, &p, &a.plan)
}
