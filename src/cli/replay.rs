//! `hydroplan replay`: a script of path edits and plan commands through the app's own logic; the
//! app runs it, so without the `gui` feature it answers that it needs it.

use std::path::PathBuf;

use anyhow::Result;
#[cfg(not(feature = "gui"))]
use anyhow::bail;
use clap::Args;

use super::plan_flags::Files;

/// `replay` arguments.
#[derive(Debug, Args)]
#[command(
    after_help = "Script lines (# starts a comment): move K X Y Z (m) · payload KG · append · delete K · select K · undo · redo · plan · wait-plan · frames N (1/60 s each) · trainee NAME · mode teleop|teach|mouse · record · levers S B T (held until the next levers line) · wait-stop.\nThe path is the autosaved one ($HYDROPLAN_STATE_DIR, else ~/.local/state/hydroplan) unless --preset is given; every edit is autosaved there."
)]
pub(super) struct ReplayArgs {
    /// The script file.
    script: PathBuf,
    /// Start from this preset (a file or a bundled name) instead of the autosaved path.
    #[arg(long)]
    preset: Option<String>,
    /// Store the runs a `trainee` line signs in for here instead of `records.sqlite` in the state folder.
    #[arg(long, value_name = "FILE")]
    records: Option<PathBuf>,
}

/// `hydroplan replay`: runs the script in the app's logic, headless.
#[cfg(feature = "gui")]
pub(super) fn run_replay(files: Files, a: ReplayArgs) -> Result<()> {
    crate::app::replay::run_replay(a.script, a.preset, files.machine, files.presets, a.records)
}

/// `hydroplan replay` without the app: the error that says so.
#[cfg(not(feature = "gui"))]
pub(super) fn run_replay(_files: Files, a: ReplayArgs) -> Result<()> {
    let _start = (a.preset, a.records);
    bail!(
        "replay {} runs the app's logic and needs the `gui` feature, which this hydroplan was built without: build it with that feature (the default), e.g. `cargo install --path .`",
        a.script.display()
    )
}
